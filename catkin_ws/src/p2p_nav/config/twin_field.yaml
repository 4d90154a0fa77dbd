# The calibrated twin of the authors' robot: fake_robot parameters over
# config/sim.yaml (sim.launch twin:=field loads this file after it; every parameter
# not here keeps its config/sim.yaml value). Written by scripts/calibrate_twin; do
# not edit by hand, re-run it:
#   scripts/calibrate_twin --design 128 --local 24 --fit-seeds 3 --seeds 20 --seed 1
# Identified: one set for all ten field logs (data/field-data/runs.yaml, each run
# with its own gains and track, its start pose from its first fixes); a Latin
# hypercube over the bounds, then one around its best (docs/twin.md). "rank corr."
# is the rank correlation of the value with the fit's loss over the first stage:
# large = the loss moves with it one way (well identified); near 0 = either the
# logs hardly constrain it or its best value lies inside the range (the loss rises
# on both sides): docs/twin.md's ablations tell which. Bounds:
# p2p_nav.twin.PARAMETERS.

# [0, 0.2] rad: the wandering yaw error of a magnetometer-fused AHRS on a mast: motor currents, iron in the soil, and the tilt-compensation error as the mast sways over rough ground; 5-10 deg is common for a Razor near motors, at most 11.5 deg. rank corr. +0.22
imu_heading_wander_rad: 0.0870484
# [0.5, 30] s: from half a second (the mast swaying, motor-current swings) to half a minute (iron along the field at 0.3-0.4 m/s). rank corr. +0.27
imu_heading_wander_time_s: 19.6017
# [0, 0.01] rad/sqrt(s): a random walk of the yaw between magnetometer corrections: at most 0.01, i.e. ~3.8 deg over a 45 s run (a trend over the whole line). rank corr. -0.03
imu_heading_drift_rad_per_sqrt_s: 0.0094974
# [-0.09, 0.09] rad: the constant yaw error left by a magnetometer calibration: +-5 deg. rank corr. +0.13
imu_heading_bias_rad: 0.0739735
# [0, 0.1] rad: residual hard-iron error after calibration, amplitude of sin(theta + phase): at most ~6 deg. rank corr. +0.03
imu_heading_hard_iron_rad: 0.0127858
# [-3.14159, 3.14159] rad: any phase. rank corr. -0.00
imu_heading_hard_iron_phase_rad: 2.4778
# [0, 1] s: the AHRS filter's lag of the yaw: up to a second. rank corr. +0.05
imu_heading_lag_s: 0.912539
# [0.001, 0.02] rad/s: a MEMS gyro with vibration: 0.06-1.1 deg/s at 50 Hz. rank corr. -0.09
imu_gyro_noise_radps: 0.00752044
# [-0.05, 0.05] -: left/right speed gain difference of two analogue drivers and tyres: 5 % is a bad case. rank corr. +0.28
motor_gain_mismatch_frac: -0.00988697
# [0.05, 0.6] s: speed-mode drivers with their ramp on a ~30 kg platform: tenths of a s. rank corr. -0.09
motor_time_constant_s: 0.288819
# [0, 40] counts: static friction: up to 40 counts (0.1 m/s of the authors' fit) more than the fit's own zero. rank corr. +0.34
dac_deadband: 27.977
# [380, 465] counts/(m/s): the true DAC-to-speed slope within +-10 % of the authors' tachometer fit (421.3). rank corr. -0.07
dac_gain_per_mps: 394.224
# [-90, -50] counts: the fit's offset (-71.43) within about +-20 counts (+-0.05 m/s at the wheel). rank corr. -0.07
dac_offset: -73.3737
# [0, 0.1] -: longitudinal slip on grass: 0-10 %. rank corr. +0.08
slip_frac: 0.0312557
# [0, 0.4] -: skid-steer turning loss: an effective track 1-1.67x the wheel track. rank corr. -0.07
turn_slip_frac: 0.234403
# [0.02, 0.3] s: RTK solution and NMEA over TCP/Wi-Fi: 20-300 ms. rank corr. -0.10 AT A BOUND
gps_latency_s: 0.295487
# [0.005, 0.04] m: RTK fixed per axis, 7 mm + 1 ppm of a 10-20 km FLEPOS baseline, up to 4 cm with multipath. rank corr. -0.10
gps_fix_noise_m: 0.0165849
# [0, 20] s: multipath and correction age make RTK errors wander for seconds. rank corr. +0.04
gps_noise_correlation_time_s: 12.6808
# [-0.3, 0.3] m: the antenna "on the electricity box": within the 0.6 m long body. rank corr. -0.06
antenna_offset_m: -0.202181
# [0, 0.3] m: the paper: "at the upper left side", so left of the centre line, within the half-width of the 0.6 m wide body. rank corr. +0.01
antenna_offset_left_m: 0.102383
