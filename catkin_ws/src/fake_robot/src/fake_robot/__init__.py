"""Hardware stand-in for simulation: differential-drive plant driven by the DAC values, Reach-like NMEA over TCP, Razor-like IMU, ground truth, sim clock."""
