# Parameters of the real robot, one section per node (docs/interfaces.md): the one place
# where their values live. launch/robot.launch and launch/sim.launch load this file inside
# the robot's namespace, so each section becomes that node's private parameters (~name);
# launch arguments given on the command line override the matching keys (an empty argument
# keeps the value here). Every value here is also the node's default in code (<pkg>.config),
# so a node respawned on a master without this file runs the same; a unit test
# (p2p_nav/test/test_defaults.py) fails when the two differ.
# Each key: meaning [unit].

reach_rs_driver:
  host: reach.local          # Reach RS hostname or IP for the NMEA TCP stream [-]; arg gps_host
  port: 9001                 # NMEA TCP port on the Reach [-]; arg gps_port
  serial_port: ''            # serial device instead of TCP, '' = use TCP [-]; arg gps_serial_port
  baud: 115200               # serial baud rate [bit/s]
  frame_id: gps              # frame_id of fix, vel, time_reference [-]
  epe_quality0: 1000000.0    # position error estimate for GGA quality 0 (no fix) [m]
  epe_quality1: 4.0          # ... quality 1, autonomous GPS [m]
  epe_quality2: 0.1          # ... quality 2, DGPS/SBAS [m]
  epe_quality4: 0.02         # ... quality 4, RTK fixed [m]
  epe_quality5: 4.0          # ... quality 5, RTK float [m]
  epe_quality9: 3.0          # ... quality 9, WAAS [m]; covariance = (HDOP * epe)^2
  read_timeout_s: 1.0        # a link silent this long is re-opened [s]; at least twice the
                             # receiver's output period (a receiver set to 1 Hz needs 2.0)
  reconnect_max_backoff_s: 2.0   # longest wait between reconnection attempts [s]
  time_ref_source: gps       # source field of time_reference [-]
  stamp_source: receipt      # header.stamp of fix and vel: receipt (arrival) | gnss (the sentence's UTC time; needs a GNSS-synced clock) [-]
  gst_max_age_s: 1.1         # a fix takes its covariance from the latest GST at most this much older (UTC) than its GGA and sent after a GGA of the same quality (the previous epoch's: GST follows GGA), else the HDOP mapping; 1.0 s at 1 Hz + rounding [s]

imu_driver:
  # added to the IMU yaw to get the ENU heading (0 facing east, counter-clockwise) [rad]:
  # razor_imu_9dof (robot.launch's imu_source razor, its imu_yaw_calibration 0) publishes
  # the compass, 0 facing magnetic north, hence +pi/2; less the magnetic declination
  # (east positive: about +1.5 deg = 0.026 rad in Belgium) for a heading against true
  # north; scripts/heading_check measures what is left from a run. An IMU that publishes
  # ENU yaw (REP 145): 0. sim.launch sets 0 (fake_robot publishes ENU yaw).
  yaw_offset_rad: 1.5707963267949
  omega_axis: z              # IMU axis whose angular velocity is the turn rate, x|y|z [-]; the authors' imu_driver took y, on their level robot a pitch rate (odometry_source authors_omega)
  default_std_dev_ang_rad: 0.01745       # heading std dev when the covariance is unknown [rad] (1 deg)
  default_std_dev_omega_radps: 0.0698    # turn-rate std dev when unknown [rad/s] (4 deg/s)
  timeout_s: 0.2             # Angle fails when no valid imu message came this long [s]
  max_quaternion_norm_error: 0.1   # Angle fails when | |q| - 1 | exceeds this [-]

point_creator:
  # waypoint_file: required, no default; set by robot.launch's waypoint_file arg [path]
  arrlength: 30              # window of upcoming points; theta_e aims at its last point [points]; arg arrlength
  d_switch: 0.5              # advance the target when the robot is this close [m]; arg d_switch
  d_e_switch: 100            # ... or when the distance did not change for this many calls [calls]; arg d_e_switch
  d_traject: 0.0             # 0 = the file's points; > 0 = resample to this spacing (with corner_angle_rad > 0: each corner kept, each leg in equal steps of at most this) [m]
  max_gap_m: 50.0            # refuse a file with consecutive points farther apart [m]
  # datum_lat: 50.98         # map origin latitude [deg] (unset = first waypoint; set with datum_lon)
  # datum_lon: 3.78          # map origin longitude [deg] (unset = first waypoint; set with datum_lat)
  frame_id: map              # frame of reference_path and target_point [-]
  start_at: first            # first = point 0; nearest = the nearest point ahead of the robot at the first call [-]; arg start_at
  line_offset_m: 0.0         # shift the whole line sideways, left positive, live (dynamic_reconfigure), within +-2 [m]
  end_tolerance_m: 0.05      # the last point is reached this far before it along the track, or past it [m]; the robot's stop covers the rest (docs/interfaces.md)
  corner_angle_rad: 0.785    # a track vertex turning more than this is a corner: the robot stops there and turns in place (odometry_source pivot_*); 0 = no corners, the window cuts them by an arc as the authors' did [rad] (45 deg)
  max_advance_per_call: 0    # at most this many points dropped per call; 0 = no limit (all within d_switch at once), 1 = the authors' point_creator, which caps the target's pace at one spacing per call [points]
  authors_axes: false        # true = eq. 1 as the authors' point_creator computed it with their north-based IMU yaw: x_e = the target's offset to the right, y_e its distance ahead (docs/twin.md; the twin drives their runs so) [-]
  corner_simplify_m: 0.05    # corners are found on the track simplified by Douglas-Peucker at this tolerance: only curves tighter than ~0.65 m radius have one [m]

odometry_source:
  rate_hz: 20.0              # Kalman prediction and control rate [Hz]
  controller: smc            # smc | pid | fuzzy_pid | smc_i | pure_pursuit | stanley | mpc (README: The controllers; their gains: each class's PARAMS, ~<ROS_PREFIX><name>) [-]; arg controller
  k1: 0.2                    # SMC gain on sat(x_e) [m/s]; arg k1
  k2: 0.12                   # SMC gain on sat(theta_e + atan(v_r y_e)) [rad/s]; arg k2
  k3: 0.0                    # omega_r = k3 * theta_e [1/s]; arg k3
  vr: 0.3                    # reference speed v_r [m/s]; arg vr
  kalman_model: cv           # Kalman process model, cv (constant velocity) | paper (eq. 7 as printed) [-]
  fix_timeout_s: 0.5         # fix older than this = stale -> zero command [s]
  # Process noise Q per cycle, variances of [X m2, vX (m/s)2, Y m2, vY (m/s)2, theta rad2,
  # omega (rad/s)2]; 1.0 everywhere = the paper's Q = I, which makes P ~ 1 m2 so that no
  # fix can be gated.
  process_noise: [1.0e-4, 0.25, 1.0e-4, 0.25, 1.0, 1.0]
  gate_chi2: 18.42           # reject a fix whose squared Mahalanobis distance exceeds this; 0 = off [-]
  max_rejected_s: 1.0        # fixes rejected this long -> filter re-initialised, robot stops [s]
  consistent_fixes: 3        # accepted fixes in a row before motion after a (re)start [-]
  service_timeout_s: 0.2     # wait for the point/Angle services per call [s]
  map_frame: map             # parent frame of odom and TF [-]
  base_frame: base_link      # child frame of odom and TF [-]
  publish_tf: true           # publish TF map -> base_link [-]
  # What to do per GNSS fix type (reach_rs_driver's gnss_status; without it, what the
  # NavSatFix covariance shows): stop | slow (speed capped at float_speed_mps, the same
  # curvature) | continue. RTK fixed always continues; no fix always stops.
  on_float: slow             # on RTK float [-]
  on_dgps: stop              # on DGPS / SBAS [-]
  on_single: stop            # on a single (autonomous) fix [-]
  float_speed_mps: 0.2       # the 'slow' speed cap; above the DAC dead band of 0.17 m/s [m/s]
  fix_type_hold_s: 2.0       # a worse fix type acts at once; a better one must hold this long (flicker under trees) [s]
  end_decel_mps2: 0.1        # slow down on the approach to the track's last point at this deceleration [m/s2]
  end_speed_mps: 0.2         # ... down to this speed at the point (above the dead band) [m/s]
  max_lateral_accel_mps2: 0.3  # slow down where the path ahead bends: v^2 * curvature at most this (p2p_nav_core/control/speed.py curvature_speed) [m/s2]
  max_turn_rate_radps: 1.0   # ... and v * curvature at most this; with v_r 0.3 m/s both bind only on bends under 0.3 m radius [rad/s]
  curvature_preview_s: 1.5   # ... over the path the robot covers in this time (at least 0.15 m), so it slows before the bend [s]
  antenna_x_m: 0.0           # GNSS antenna ahead of the turning centre, in base_link [m]
  antenna_y_m: 0.0           # GNSS antenna left of the turning centre, in base_link [m]
  authors_axes: false        # point's x_e, y_e are in the authors' axes: must be point_creator's authors_axes (robot.launch's authors_axes arg sets both) [-]
  authors_pose: false        # true = ask point with the authors' pose: the last fix (not the estimate) rounded to the single-precision UTM grid their Eigen::MatrixXf filter held (0.0625 m east, 0.5 m north on their field; p2p_nav_core/geo/geodesy.py Float32Utm) and the heading as corrected (the IMU's yaw when heading_bias_time_constant_s is 0); an option for reproducing their runs (tried in the twin, not kept: docs/twin.md), never for driving [-]
  authors_omega: false       # true = the controller's measured turn rate (every controller's) is 0, as the authors' imu_driver.cpp answered Angle's omega with the gyro's y axis (a level robot's pitch rate, about 0): eq. 5's y_e omega speed term gone; the filter and the turn in place keep the yaw rate; an option for reproducing their runs; without that term the speed on a bend can fall low enough that neither wheel overcomes the motors' dead band, and the robot stands (the twin did, on some seeds) (tried in the twin, not kept: docs/twin.md stops 26-27) [-]
  # Turning in place (p2p_nav_core/control/pivot.py): v = 0, the wheels in opposite
  # directions (drive_controller allow_pivot), at a start far off the line and at the
  # track's corners (point_creator corner_angle_rad).
  pivot_enter_rad: 1.0       # turn in place when |theta_e| exceeds this; 0 = never [rad] (57 deg)
  pivot_exit_rad: 0.15       # ... until |theta_e| is below this; the rest is the controller's [rad] (8.6 deg)
  pivot_omega_radps: 1.0     # the pivot's turn rate: wheels -/+ 0.23 m/s on the 0.46 m track, above the dead band of 0.17 m/s [rad/s]
  pivot_max_omega_radps: 2.0 # a pivot that stalls (the gyro under a quarter of the rate for 1 s: a dead band the fit does not know) raises its rate by 0.5 rad/s per s up to this, and keeps the rate that turned it; = pivot_omega_radps: no ramp [rad/s]
  heading_bias_time_constant_s: 20.0   # the IMU heading bias is estimated from the GPS course while driving (chords of >= 1 m of RTK-fixed, accepted fixes against the IMU yaw averaged over them by distance, p2p_nav_core/estimation/heading_bias.py) with this time constant, and removed; 0 = trust the IMU heading [s]
  heading_bias_max_rad: 0.35 # cap of that estimate: a larger IMU error is a calibration to redo (scripts/heading_check) [rad] (20 deg)

drive_controller:
  wheel_track_m: 0.46        # distance between left and right wheels [m]
  dac_gain_per_mps: 421.3    # tachometer fit DAC = gain * v + offset [counts per m/s]
  dac_offset: -71.43         # ... offset [counts]
  dac_max: 300               # cap of the DAC value [counts, 1..1023]
  allow_reverse: false       # negative wheel speeds reverse (else 0) [-]
  allow_pivot: true          # a command with v = 0 turns in place, one wheel reversed, even without allow_reverse (odometry_source pivot_*) [-]
  cmd_timeout_s: 0.5         # no cmd_vel this long -> zero output [s]
  rate_hz: 20.0              # steering_topic publish rate [Hz]

motor_driver:
  spi_bus: 0                 # SPI bus of the LTC1661, /dev/spidev<bus>.<device> [-]
  spi_device: 0              # SPI device (chip-select number of the kernel driver) [-]
  spi_speed_hz: 1000000      # SPI clock [Hz]; the LTC1661 takes up to 16700000
  # GPIO pins in BCM numbering [-]; the authors' wiringPi numbers in brackets
  cs_pin: 26                 # LTC1661 chip select, driven around each frame [wPi 25]
  enable_pin: 4              # motor drivers' enable, HIGH while running [wPi 7]
  dir_front_left_pin: 23     # direction front-left, HIGH = forward [wPi 4]
  dir_front_right_pin: 24    # direction front-right, LOW = forward [wPi 5]
  dir_rear_left_pin: 6       # direction rear-left, HIGH = forward [wPi 22]
  dir_rear_right_pin: 13     # direction rear-right, LOW = forward [wPi 23]
  stop_front_left_pin: 17    # stop front-left, HIGH = stopped [wPi 0]
  stop_front_right_pin: 27   # stop front-right, HIGH = stopped [wPi 2]
  stop_rear_left_pin: 22     # stop rear-left, HIGH = stopped [wPi 3]
  stop_rear_right_pin: 5     # stop rear-right, HIGH = stopped [wPi 21]
  timeout_s: 0.5             # steering_topic silent this long -> DAC 0 and stop pins HIGH [s]
  rate_hz: 50.0              # apply/watchdog timer rate [Hz]
  dac_max: 300               # largest DAC code written, whoever publishes steering_topic; the same cap as drive_controller's [counts, 1..1023]
  dry_run: false             # log frames and pin levels instead of using SPI/GPIO [-]; arg dry_run

measure_gps_pos:
  # log_file: required, no default; set by robot.launch's gps_log_file arg [path]
  with_stamp: false          # add a stamp column to each lat,lon line [-]

ntrip_client:
  # started by robot.launch ntrip:=true, for a receiver that does not fetch its own RTCM
  # corrections (a u-blox on serial); the Emlid Reach fetches its own (docs/ntrip.md)
  host: caster.example.org   # NTRIP caster host [-]; from the correction service
  port: 2101                 # caster TCP port [-]
  mountpoint: MOUNTPOINT     # mount point (stream) on the caster [-]
  username: ''               # caster user, '' = no Authorization header [-]
  password: ''               # caster password [-]
  ntrip_version: 2           # NTRIP protocol version, 1 | 2 [-]
  send_gga: false            # send the latest fix as a GGA to the caster (VRS mount points) [-]
  gga_interval_s: 10.0       # GGA period with send_gga [s]
  output: serial             # where the RTCM goes (the receiver): serial | tcp [-]
  output_serial_port: /dev/ttyACM0   # receiver's serial device with output serial [-]
  output_baud: 115200        # its baud rate [bit/s]
  output_host: 127.0.0.1     # receiver's RTCM TCP input host with output tcp [-]
  output_port: 9002          # ... and port [-]
  connect_timeout_s: 5.0     # TCP connect (caster, receiver); serial write timeout [s]
  read_timeout_s: 10.0       # a caster silent this long is reconnected [s]
  reconnect_max_backoff_s: 30.0   # longest wait between reconnection attempts (doubling from 0.25 s) [s]
  max_correction_age_s: 5.0  # diagnostics WARN when the last RTCM frame is older [s]
