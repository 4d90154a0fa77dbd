# fake_robot parameters (private ~params of the node), loaded by launch/sim.launch.
#
# Every disturbance is a separate physical parameter with its unit in its name, so the
# "calibrated twin" issue can fit each one to the authors' field logs. The values below
# are realistic guesses for the authors' robot (paper section 4: Maxon EC-max 40 motors on
# 4-Q-EC drivers, Emlid Reach RTK with FLEPOS corrections, Sparkfun 9DoF Razor M0), not
# fitted values. With the ideal plant (every disturbance below set to 0) the SMC holds the
# straight field line to under 1 mm (measured: max 0.000 m); the field logs show ~20 cm
# (data/field-data/README.upstream.md), so the defaults keep every disturbance small but
# non-zero. With them the line gives max ~0.08-0.095 m, RMS ~0.055 m (seeds 1-5), mostly
# the standing offset the 2 % gain mismatch needs against the weak k2 = 0.12 rad/s.
#
# Set by sim.launch's arguments instead of here: track_file, seed, speedup,
# start_offset_m, start_yaw_rad, gps_port, input ('steering' = DAC values on
# steering_topic, 'cmd_vel' = a body twist), gps_events, datum_lat/datum_lon, and
# start_station_m (m, default 0: the robot starts on the track this far along it, with the
# track's heading there; start_offset_m and start_yaw_rad apply relative to that pose).
#
# Stale commands: when steering_topic goes silent the simulated motors keep the last DAC
# values, as the real motor drivers hold their DAC input; what stops a robot whose
# command source died is drive_controller's cmd_timeout_s (and motor_driver's watchdog).
#
# gps_events (launch arg): a list of windows, timed from the first non-zero motor command:
#   [{type: float|flicker|jump|empty|no_fix|outage|disconnect, start_s: 15.0, duration_s: 5.0}, ...]
#   float = RTK float (GGA quality 5, gps_float_noise_m); flicker = RTK fixed broken by a
#   float_s (0.3 s) float every min_gap_s..max_gap_s (1-2 s, uniform from seed, default 0),
#   as under trees; jump = an RTK fix displaced by
#   dx_m (east) / dy_m (north) metres; empty = sentences with every field empty (valid
#   checksum); no_fix = sentences without a position (GGA quality 0, RMC status V);
#   outage = nothing sent, the connection stays open (a silent link); disconnect = the
#   NMEA server is gone (clients closed, connections refused; back on the same port).
# imu_events (launch arg): the same form for the IMU output:
#   silence = nothing published; stale_stamp = header stamps frozen; zero_quaternion;
#   non_unit_quaternion (the true one times scale, default 1.5); no_orientation =
#   orientation_covariance[0] = -1.
# Faults can also be injected while running: a YAML mapping on the sim_fault topic
# (std_msgs/String), e.g. {type: outage, duration_s: 1.0}; every window is announced on
# sim_fault_event (std_msgs/Header, frame_id "<type> start" / "<type> end").

# ---------------------------------------------------------------- plant
# Fixed integration step (s). 0.01 s = 100 Hz, 20x finer than the 0.05 s control cycle.
step_s: 0.01
# With /use_sim_time, /clock is published every this much sim time (s), a whole number of
# steps; default 0.05, the control cycle. Every node receives each /clock message (about
# 0.1-0.2 ms of CPU each here), so at 100 Hz the clock was a third of the graph's CPU.
# Between two ticks a node's ROS time stands at the last tick: timers whose period is a
# multiple of it (all of the graph's: 20, 5, 2, 1 Hz) fire exactly on time; a faster one
# (motor_driver's 50 Hz watchdog) fires in bursts at the ticks. Sensor stamps keep their
# own instants (IMU 50 Hz, GPS 10 Hz). 0.01 gives the old clock at every step.
clock_period_s: 0.05
# Distance between the left and right wheels (m); paper and the authors' launch files.
wheel_track_m: 0.46
# The motors' true DAC -> speed response: speed = (DAC - dac_offset) / dac_gain_per_mps
# (m/s), the inverse of the authors' tachometer fit DAC = 421.3 v - 71.43. Equal to
# drive_controller's defaults, i.e. the fit is assumed right; a twin may change these.
dac_gain_per_mps: 421.3     # DAC counts per m/s
dac_offset: -71.43          # DAC counts at 0 m/s
# Cap of the DAC value (counts); the authors' code never sends more than 300.
dac_max: 300
# |DAC| at or below this (counts) leaves the wheel standing (static friction). 0 = only
# the fit's own rule (DAC <= 0 stops): the fit gives 0.17 m/s at DAC 1, so the drivers
# already have a large built-in deadband in speed.
dac_deadband: 0.0
# Left/right offset mismatch (counts): the left driver's offset is dac_offset + m/2, the
# right one's dac_offset - m/2 (positive = the right wheel faster by m / dac_gain_per_mps
# m/s wherever both wheels turn = the robot pulls left; DAC commands only, not a twist). With the gain mismatch below the turn-rate
# error is a + b v. 0 = one fit for both.
dac_offset_mismatch: 0.0
# First-order motor lag, time constant (s): the 4-Q-EC drivers in speed mode with their
# acceleration ramp on a ~30 kg platform; a few tenths of a second.
motor_time_constant_s: 0.2
# Left/right gain mismatch (fraction): left runs at 1 - f/2, right at 1 + f/2 of the
# commanded speed (positive = right faster = the robot pulls left). Analogue set-values
# of four drivers and unequal tyre pressure: ~1-2 % is typical; 5 % is a bad case.
motor_gain_mismatch_frac: 0.02
# Longitudinal slip (fraction of wheel surface speed lost) on field soil / grass.
slip_frac: 0.03
# Skid-steer turning loss (fraction of the wheel-speed difference lost to skidding): a
# four-wheel skid-steer robot turns as if its track were wider (often 1.2-1.5x); 0.2 =
# a 1.25x effective track.
turn_slip_frac: 0.2
# A pivot (wheels in opposite directions, issue 15) scrubs all four tyres sideways on grass:
# a further fraction of the turn rate lost, in proportion to how opposite the wheels turn
# (sim/plant.py). 0.15: a 1 rad/s pivot command turns at 0.66 rad/s with turn_slip_frac.
pivot_slip_frac: 0.15
# Coulomb yaw friction of the four skidding tyres (rad/s): this much is taken off the turn
# rate, towards zero, so a wheel-speed difference that asks for less than this turn rate
# does not turn the robot at all (sim/plant.py). 0 = none.
turn_deadband_radps: 0.0

# ---------------------------------------------------------------- GPS (Reach RTK)
# Per-axis (east, north) position noise in RTK fix (m). Reach RTK spec: 7 mm + 1 ppm of
# the baseline horizontally; FLEPOS baselines of 10-20 km give ~1-2 cm.
gps_fix_noise_m: 0.015
# Per-axis position noise in RTK float (m): decimetres.
gps_float_noise_m: 0.25
# Correlation time of the position noise (s), first-order Gauss-Markov; 0 = white.
# Multipath and correction latency make RTK errors wander over seconds; white 10 Hz noise
# would be averaged away by the Kalman filter and be unrealistically benign.
gps_noise_correlation_time_s: 2.0
# Per-axis noise of the Doppler velocity (m/s); ~0.03-0.05 m/s for a u-blox M8T.
gps_velocity_noise_mps: 0.03
# Age of a fix when its sentences go out (s): RTK solution + TCP over Wi-Fi, tens of ms.
# The NMEA UTC time is the measurement epoch, as a receiver writes it.
gps_latency_s: 0.05
# Antenna position relative to the turning centre (m): forward, and to the left. The
# paper puts the antenna "on the electricity box at the upper left side" without a
# measurement, so 0 here until the twin fits it. No navigation node compensates an
# offset: a lateral offset shows up 1:1 as a constant cross-track offset of the centre.
antenna_offset_m: 0.0
antenna_offset_left_m: 0.0
# Output rate of GGA + RMC (Hz); the authors' Reach streamed at 10 Hz.
gps_rate_hz: 10.0
# Satellites used and HDOP written into GGA (reach_rs_driver scales its covariance by HDOP).
gps_num_sats: 18
gps_hdop: 0.6
# Send a GST after each epoch's GGA and RMC (true/false, default false): the noise sigma
# above of the fix type (gps_fix_noise_m or gps_float_noise_m, m) for latitude and
# longitude, twice it for the altitude; reach_rs_driver then takes the fix covariance from
# it instead of HDOP (false keeps today's runs unchanged).
gps_send_gst: false
# Address of the NMEA TCP server (the port comes from sim.launch's gps_port).
gps_host: 127.0.0.1

# ---------------------------------------------------------------- IMU (Razor 9DoF M0)
# White noise of the fused yaw (rad); 0.0087 = 0.5 deg per 50 Hz sample.
imu_heading_noise_rad: 0.0087
# Constant heading bias (rad); 0.0175 = 1 deg left after a magnetometer calibration
# (motor currents and the battery disturb the field; the paper mounts the IMU high up
# for this reason).
imu_heading_bias_rad: 0.0175
# The bias's spread over start-ups (rad): each start of fake_robot adds one draw of this
# standard deviation to imu_heading_bias_rad (the AHRS settles to another offset at every
# power-up); 0 = none, the same bias every run.
imu_heading_bias_sd_rad: 0.0
# Random-walk drift of the yaw (rad/sqrt(s)); 0.0005 wanders ~0.2 deg over a 60 s run.
imu_heading_drift_rad_per_sqrt_s: 0.0005
# White noise of the gyro z rate (rad/s); 0.005 = 0.3 deg/s with vibration.
imu_gyro_noise_radps: 0.005
# Gyro z bias (rad/s) after the startup calibration; 0.002 = 0.1 deg/s.
imu_gyro_bias_radps: 0.002
# A slowly wandering yaw error, first-order Gauss-Markov: its standard deviation (rad) and
# correlation time (s); 0 = none. Iron in the soil, a passing vehicle, the motors' changing
# currents move the magnetometer's north over metres of travel (the calibrated twin,
# config/twin_field.yaml, fits both to the field logs).
imu_heading_wander_rad: 0.0
imu_heading_wander_time_s: 10.0
# A magnetometer's residual calibration error as a function of the true heading theta:
# hard iron, amplitude (rad) * sin(theta + phase (rad)); soft iron, the same in 2 theta.
# 0 = none. A constant on a straight line; on a curve it swings the heading.
imu_heading_hard_iron_rad: 0.0
imu_heading_hard_iron_phase_rad: 0.0
imu_heading_soft_iron_rad: 0.0
imu_heading_soft_iron_phase_rad: 0.0
# The fused yaw lags the true heading by a first-order filter of this time constant (s);
# 0 = none. The Razor's AHRS fuses its gyro with a magnetometer it trusts slowly.
imu_heading_lag_s: 0.0
# Output rate of sensor_msgs/Imu (Hz); razor_imu_9dof publishes at 50 Hz.
imu_rate_hz: 50.0

# ---------------------------------------------------------------- outputs and frames
# Rate of ground_truth (nav_msgs/Odometry, Hz): evaluation only.
ground_truth_rate_hz: 50.0
# Sim time at start (UNIX s, UTC): 2018-08-23 10:00 UTC, the day of the authors' track
# files; NMEA UTC times and dates follow sim time. Must be > 0 (0 = "no clock" in ROS).
start_time_unix_s: 1535018400.0
map_frame: map              # frame of ground_truth
base_frame: base_link       # child frame of ground_truth
imu_frame: imu_link         # frame_id of imu

# ---------------------------------------------------------------- pacing (sim time only)
# At speedup x a node that gets the CPU 0.1 s (wall) late is 0.1 x s late in sim time and
# its timeouts fire; so sim time waits while one of these topics lags more than
# sync_max_lag_s (s, sim time) behind the clock, once the topic has published at all
# (0 = never wait: pure speedup pacing). A topic silent for sync_max_wait_s (s, WALL time;
# a node that stopped publishing, a GPS outage) is not waited for until it publishes again.
# 0.12 s = 2.4 cycles of the 20 Hz nodes, 1.2 fix periods at 10 Hz: a healthy graph only
# touches it when a fix is a little late, and then waits milliseconds.
sync_topics: [steering_topic, cmd_vel, fix]
sync_max_lag_s: 0.12
sync_max_wait_s: 1.0
# Publish /clock (true/false, default true). The sim clock is global, so in a fleet
# (launch/fleet.launch) only robot 1's fake_robot publishes it and paces it on every
# robot's sync topics (absolute names in its sync_topics); the others are set to false and
# step their plant as /clock advances (follower mode), all in lock step. Sim time only.
publish_clock: true

# ---------------------------------------------------------------- start
# The clock stays at the start until every node named here is connected to ground_truth,
# so that sim_monitor and a recorder see the run from its first motion; after
# wait_for_subscribers_s (s, WALL time) fake_robot warns and starts anyway. sim.launch sets
# the list (sim_monitor, plus record_run_rosbag with record:=true, record with bag:=...).
wait_for_subscribers: []    # node names, relative to the robot namespace ([])
# ... and until every topic or service named here is advertised (the nodes that start the
# motion are up: sim.launch names one name of each node it starts, advertised late in its
# start-up) and, when wait_for_gps_client is true, a GPS driver is connected to the NMEA
# port. (Whatever these are, the port gets a $GNTXT keep-alive line after 0.3 s of wall time
# without a sentence, as when the clock is held or the sim runs below speedup 0.33, but
# never in a GPS outage or disconnect fault; else the driver's read timeout would drop the
# link.) Then fake_robot advertises sim_ready (latched; a fleet's clock owner waits for the
# other robots' ones). Otherwise the sim time that passes before the first motion is the
# nodes' start-up in wall time times speedup: at speedup 2-3 a run started 0.5-2 s later
# against the seeded noise than at speedup 1, i.e. was another run (test/sim_speedup.test).
# sim.launch sets both for the graph it starts (its arguments of the same names).
wait_for_advertised: []     # topic and service names, relative to the robot namespace ([])
wait_for_gps_client: false  # (false)
wait_for_subscribers_s: 10.0
