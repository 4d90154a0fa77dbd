<?xml version="1.0"?>
<!--
  The whole graph headless, with fake_robot in place of the hardware:
    fake_robot (plant + Reach-like NMEA on 127.0.0.1:gps_port + imu + ground_truth + /clock)
    reach_rs_driver (connects to fake_robot), imu_driver, point_creator, odometry_source,
    drive_controller (the same nodes as robot.launch minus motor_driver), and sim_monitor,
    which ends the run (track complete / timeout_s / stuck) and prints the summary.

    roslaunch p2p_nav sim.launch
    roslaunch p2p_nav sim.launch track:=$(rospack find p2p_nav)/data/field-data/tracks/slinger8.csv speedup:=5
    roslaunch p2p_nav sim.launch start_yaw_rad:=1.5708 gui:=true
    roslaunch p2p_nav sim.launch twin:=field   (the calibrated twin of the authors' robot)
    roslaunch p2p_nav sim.launch gps_events:="[{type: no_fix, start_s: 15, duration_s: 5}]"
    roslaunch p2p_nav sim.launch imu_events:="[{type: silence, start_s: 10, duration_s: 1}]"
    rostopic pub -1 sim_fault std_msgs/String "data: '{type: jump, duration_s: 3, dx_m: 1.0}'"
    roslaunch p2p_nav sim.launch motor_driver:=true respawn:=true   (what the fault tests run)
    roslaunch p2p_nav sim.launch record:=true bag_dir:=/tmp/runs   (or bag:=/tmp/all.bag)
    ./scripts/sim.sh [the same arguments]       (exits non-zero when the track was not finished)

  Parameters: config/robot.yaml for the real nodes (the same file robot.launch uses),
  config/sim.yaml for fake_robot (with twin:=field, config/twin_field.yaml over it: the
  fitted robot, docs/twin.md); the arguments below override them (an empty one keeps
  the yaml). The real nodes get only what differs on the sim: the Reach is
  127.0.0.1:gps_port and stamps its fixes with their GNSS time (the sim clock is GNSS
  time), and the IMU publishes ENU yaw about z (yaw_offset_rad 0, omega_axis z).
-->
<launch>
  <arg name="track" default="$(find p2p_nav)/data/field-data/tracks/track_18mm_line.csv"
       doc="track file (lat,lon per line): point_creator follows it, fake_robot starts at its first point"/>
  <!-- An argument left empty keeps config/robot.yaml's value (robot.launch's rule), so the
       sim runs on what the robot runs on, and editing robot.yaml changes both. -->
  <arg name="controller" default="yaml" doc="odometry_source controller (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="k1" default="yaml" doc="SMC gain k1 [m/s] (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="k2" default="yaml" doc="SMC gain k2 [rad/s] (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="k3" default="yaml" doc="SMC gain k3 [1/s] (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="vr" default="yaml" doc="reference speed [m/s] (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="d_switch" default="yaml" doc="point_creator switch distance [m] (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="d_e_switch" default="yaml" doc="point_creator stall count [calls] (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="arrlength" default="yaml" doc="point_creator window [points] (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="start_at" default="yaml" doc="point_creator start: first | nearest (the nearest point ahead) (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="seed" default="1" doc="seed of every noise source of fake_robot"/>
  <arg name="speedup" default="1.0" doc="sim time runs this many times faster than wall time"/>
  <arg name="start_offset_m" default="0.0" doc="start this far LEFT of the track's start point (first point, or start_station_m) [m]"/>
  <arg name="start_yaw_rad" default="0.0" doc="start heading relative to the track's start heading, CCW [rad]"/>
  <arg name="start_station_m" default="0.0" doc="start this far along the track, with its heading there (0: its first point); start_offset_m, start_yaw_rad apply from there [m]"/>
  <arg name="autopilot" default="true"
       doc="false: no point_creator, odometry_source nor sim_monitor; keyboard_steering drives (teach.launch)"/>
  <arg name="teach" default="false" doc="true: record_run prints the make_track command for the bag at the end (teach.launch)"/>
  <arg name="gps_events" default="[]"
       doc="scheduled GPS windows from the first motion: [{type: float|flicker|jump|empty|no_fix|outage|disconnect, start_s: s, duration_s: s[, dx_m, dy_m][, float_s, min_gap_s, max_gap_s, seed]}]"/>
  <arg name="imu_events" default="[]"
       doc="scheduled IMU faults from the first motion: [{type: silence|stale_stamp|zero_quaternion|non_unit_quaternion|no_orientation, start_s: s, duration_s: s}]"/>
  <arg name="motor_driver" default="false"
       doc="true: also run motor_driver in dry run on steering_topic (its watchdog and motor_driver/output)"/>
  <arg name="respawn" default="false" doc="respawn the real nodes (not point_creator) when they die (fault tests kill them)"/>
  <arg name="pace_on_graph" default="true"
       doc="false: sim time never waits for lagging nodes (fake_robot ~sync_max_lag_s 0), as a real clock does not wait for a dead node"/>
  <arg name="input" default="steering" doc="fake_robot input: steering (DAC values) | cmd_vel"/>
  <arg name="gui" default="false" doc="true: open rviz with rviz/p2p_nav.rviz, the whole track in view (scripts/rviz_track)"/>
  <arg name="bag" default="none" doc="record every topic to this bag file (rosbag record --all); none: no such bag"/>
  <arg name="record" default="false"
       doc="true: record the run with launch/record.launch (the named topics + ground_truth, split bags, parameters) into bag_dir"/>
  <arg name="bag_dir" default="$(optenv HOME /tmp)/.ros/p2p_runs" doc="where record:=true puts the bags"/>
  <arg name="wait_for_subscribers"
       default="$(eval '[' + ', '.join((['sim_monitor'] if arg('autopilot') else []) + (['record_run_rosbag'] if arg('record') else []) + (['record'] if arg('bag') not in ('', 'none') else [])) + ']')"
       doc="fake_robot holds the clock at the start until these nodes are connected to ground_truth (sim_monitor and this launch file's recorders; add yours)"/>
  <arg name="more_advertised" default=""
       doc="appended to wait_for_advertised's default list, each name after a comma (', /robot2/sim_ready': a fleet's clock owner waits for that robot's start gate too); not used when wait_for_advertised is given"/>
  <arg name="wait_for_advertised"
       default="$(eval '[fix, Angle, drive_controller/set_parameters' + (', point, odometry_source/set_parameters' if arg('autopilot') else '') + arg('more_advertised') + ']')"
       doc="... and until these topics and services are advertised, one of each node this file starts, advertised late in its start-up (imu_driver's Angle, point_creator's point, the dynamic_reconfigure set_parameters service of odometry_source and drive_controller, which their server advertises last; reach_rs_driver's fix, advertised first, with wait_for_gps_client), so that the first motion does not move with their start-up in wall time (fake_robot ~wait_for_advertised, config/sim.yaml)"/>
  <arg name="wait_for_gps_client" default="true" doc="... and until a GPS driver is connected to fake_robot's NMEA port"/>
  <arg name="ns" default="/" doc="robot namespace"/>
  <arg name="timeout_s" default="600" doc="sim_monitor ends the run after this much sim time [s]"/>
  <arg name="stuck_timeout_s" default="30" doc="... or after this long without progress [s]"/>
  <arg name="settle_distance_m" default="0" doc="sim_monitor also reports errors after this station [m]"/>
  <arg name="summary_file" default="none" doc="sim_monitor writes its summary here (YAML, or JSON for *.json); none: nowhere"/>
  <arg name="shutdown_on_end" default="true" doc="false: sim_monitor stays up after the run (rostests)"/>
  <!-- A random port per launch (20000..31999, below the ephemeral range), so parallel runs
       do not collide; fake_robot refuses to start, naming ~gps_port, if it is taken. -->
  <arg name="gps_port" default="$(eval 20000 + int(anon('gps_port').split('_')[-1]) % 12000)"
       doc="TCP port of fake_robot's NMEA server on 127.0.0.1"/>
  <arg name="use_sim_time" default="true" doc="fake_robot owns /clock and paces it at speedup"/>
  <arg name="clock_period_s" default="yaml"
       doc="/clock every this much sim time, a whole number of plant steps (yaml: config/sim.yaml's 0.05; 0.01 to time latencies at every step) [s]"/>
  <!-- A fleet (fleet.launch) runs this file once per robot: one fake_robot owns /clock and
       paces it on every robot's outputs (sync_topics with the others' absolute names), the
       others follow it (publish_clock false); each robot's frames get frame_prefix. -->
  <arg name="publish_clock" default="true"
       doc="false: fake_robot follows /clock instead of publishing it (a fleet's other robots)"/>
  <arg name="sync_topics" default="yaml"
       doc="topics fake_robot paces sim time on, as a YAML list (yaml: keep config/sim.yaml's; '' too)"/>
  <arg name="frame_prefix" default=""
       doc="put before the robot's own frames (base_link, gps, imu_link), e.g. robot2/; map is shared"/>
  <arg name="robot_config" default="$(find p2p_nav)/config/robot.yaml" doc="parameters of the real nodes"/>
  <arg name="sim_config" default="$(find p2p_nav)/config/sim.yaml" doc="parameters of fake_robot"/>
  <arg name="twin" default="default"
       doc="the robot fake_robot simulates: default (config/sim.yaml) | field (the calibrated twin of the authors' robot, config/twin_field.yaml over sim_config; scripts/calibrate_twin, docs/twin.md; the nodes keep robot.yaml, i.e. today's software on the authors' robot) | NAME (config/twin_NAME.yaml)"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <!-- as robot.launch: while unset, every rospy log call asks the master for it (tens of
       ms under load, measured in imu_driver's stop latency; and a hang with a master that
       accepts connections and never answers) -->
  <param name="/rosout_disable_topics_generation" type="bool" value="false"/>

  <group ns="$(arg ns)">
    <rosparam command="load" file="$(arg robot_config)"/>

    <node pkg="fake_robot" type="fake_robot" name="fake_robot" output="screen" required="true">
      <rosparam command="load" file="$(arg sim_config)"/>
      <rosparam if="$(eval arg('twin') != 'default')" command="load"
                file="$(find p2p_nav)/config/twin_$(arg twin).yaml"/>
      <param name="track_file" type="str" value="$(arg track)"/>
      <param name="seed" type="int" value="$(arg seed)"/>
      <param name="speedup" type="double" value="$(arg speedup)"/>
      <param name="start_offset_m" type="double" value="$(arg start_offset_m)"/>
      <param name="start_yaw_rad" type="double" value="$(arg start_yaw_rad)"/>
      <param name="start_station_m" type="double" value="$(arg start_station_m)"/>
      <param name="gps_port" type="int" value="$(arg gps_port)"/>
      <param name="input" type="str" value="$(arg input)"/>
      <rosparam param="gps_events" subst_value="true">$(arg gps_events)</rosparam>
      <rosparam param="imu_events" subst_value="true">$(arg imu_events)</rosparam>
      <rosparam param="wait_for_subscribers" subst_value="true">$(arg wait_for_subscribers)</rosparam>
      <rosparam param="wait_for_advertised" subst_value="true">$(arg wait_for_advertised)</rosparam>
      <param name="wait_for_gps_client" type="bool" value="$(arg wait_for_gps_client)"/>
      <param unless="$(arg pace_on_graph)" name="sync_max_lag_s" type="double" value="0.0"/>
      <param if="$(eval arg('clock_period_s') not in ('', 'yaml'))" name="clock_period_s" type="double" value="$(arg clock_period_s)"/>
      <param name="publish_clock" type="bool" value="$(arg publish_clock)"/>
      <rosparam if="$(eval arg('sync_topics') not in ('', 'yaml'))" param="sync_topics"
                subst_value="true">$(arg sync_topics)</rosparam>
      <param if="$(eval arg('frame_prefix') != '')" name="base_frame" type="str"
             value="$(arg frame_prefix)base_link"/>
      <param if="$(eval arg('frame_prefix') != '')" name="imu_frame" type="str"
             value="$(arg frame_prefix)imu_link"/>
    </node>

    <node pkg="reach_rs_driver" type="reach_rs_driver" name="reach_rs_driver" output="screen"
          respawn="$(arg respawn)" respawn_delay="1" required="$(eval not arg('respawn'))">
      <param name="host" type="str" value="127.0.0.1"/>
      <param name="port" type="int" value="$(arg gps_port)"/>
      <param name="serial_port" type="str" value=""/>
      <!-- fake_robot's NMEA carries the UTC of the measurement on the sim clock itself, so
           fixes are stamped (and fused) at the instant they were taken -->
      <param name="stamp_source" type="str" value="gnss"/>
      <param if="$(eval arg('frame_prefix') != '')" name="frame_id" type="str"
             value="$(arg frame_prefix)gps"/>
    </node>

    <node pkg="imu_driver" type="imu_driver" name="imu_driver" output="screen"
          respawn="$(arg respawn)" respawn_delay="1" required="$(eval not arg('respawn'))">
      <param name="yaw_offset_rad" type="double" value="0.0"/>
      <param name="omega_axis" type="str" value="z"/>
    </node>

    <!-- never respawned (as in robot.launch): a new one would aim at the first waypoint.
         Without respawn every real node is required: one that exits (a bad parameter, a
         bad track file) ends the run at once, its FATAL message the last thing roslaunch
         printed before the shutdown (scripts/sim.sh repeats it) -->
    <node if="$(arg autopilot)" pkg="point_creator" type="point_creator" name="point_creator" output="screen"
          required="true">
      <param name="waypoint_file" type="str" value="$(arg track)"/>
      <param if="$(eval arg('d_switch') not in ('', 'yaml'))" name="d_switch" type="double" value="$(arg d_switch)"/>
      <param if="$(eval arg('d_e_switch') not in ('', 'yaml'))" name="d_e_switch" type="int" value="$(arg d_e_switch)"/>
      <param if="$(eval arg('arrlength') not in ('', 'yaml'))" name="arrlength" type="int" value="$(arg arrlength)"/>
      <param if="$(eval arg('start_at') not in ('', 'yaml'))" name="start_at" type="str" value="$(arg start_at)"/>
    </node>

    <node if="$(arg autopilot)" pkg="odometry_source" type="odometry_source" name="odometry_source" output="screen"
          respawn="$(arg respawn)" respawn_delay="1" required="$(eval not arg('respawn'))">
      <param if="$(eval arg('controller') not in ('', 'yaml'))" name="controller" type="str" value="$(arg controller)"/>
      <param if="$(eval arg('k1') not in ('', 'yaml'))" name="k1" type="double" value="$(arg k1)"/>
      <param if="$(eval arg('k2') not in ('', 'yaml'))" name="k2" type="double" value="$(arg k2)"/>
      <param if="$(eval arg('k3') not in ('', 'yaml'))" name="k3" type="double" value="$(arg k3)"/>
      <param if="$(eval arg('vr') not in ('', 'yaml'))" name="vr" type="double" value="$(arg vr)"/>
      <param if="$(eval arg('frame_prefix') != '')" name="base_frame" type="str"
             value="$(arg frame_prefix)base_link"/>
    </node>

    <node pkg="drive_controller" type="drive_controller" name="drive_controller" output="screen"
          respawn="$(arg respawn)" respawn_delay="1" required="$(eval not arg('respawn'))"/>

    <node if="$(arg motor_driver)" pkg="motor_driver" type="motor_driver" name="motor_driver"
          output="screen" respawn="$(arg respawn)" respawn_delay="1" required="$(eval not arg('respawn'))">
      <param name="dry_run" type="bool" value="true"/>
    </node>

    <node if="$(arg autopilot)" pkg="fake_robot" type="sim_monitor" name="sim_monitor" output="screen" required="true">
      <param name="timeout_s" type="double" value="$(arg timeout_s)"/>
      <param name="stuck_timeout_s" type="double" value="$(arg stuck_timeout_s)"/>
      <param name="settle_distance_m" type="double" value="$(arg settle_distance_m)"/>
      <param name="summary_file" type="str" value="$(eval '' if arg('summary_file') == 'none' else arg('summary_file'))"/>
      <param name="shutdown_on_end" type="bool" value="$(arg shutdown_on_end)"/>
      <param name="track_file" type="str" value="$(arg track)"/>
    </node>

    <!-- rviz/p2p_nav.rviz zoomed on the whole track; its follow-the-robot view saved -->
    <node if="$(arg gui)" pkg="p2p_nav" type="rviz_track" name="rviz"
          args="--track $(arg track) --config $(find p2p_nav)/rviz/p2p_nav.rviz"/>

    <node if="$(eval arg('bag') not in ('', 'none'))" pkg="rosbag" type="record" name="record"
          args="--all --output-name=$(arg bag)"/>

    <include if="$(arg record)" file="$(find p2p_nav)/launch/record.launch">
      <arg name="sim" value="true"/>
      <arg name="bag_dir" value="$(arg bag_dir)"/>
      <arg name="track" value="$(eval 'teach' if arg('teach') else arg('track'))"/>
      <arg name="teach" value="$(arg teach)"/>
    </include>
  </group>
</launch>
