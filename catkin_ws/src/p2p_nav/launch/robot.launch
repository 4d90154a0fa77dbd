<?xml version="1.0"?>
<!--
  The whole real robot (paper Fig. 8):
    reach_rs_driver, IMU publisher (razor_imu_9dof, optional), imu_driver, point_creator,
    odometry_source, drive_controller, motor_driver, measure_gps_pos (optional),
    ntrip_client (optional, ntrip:=true).

    roslaunch p2p_nav robot.launch waypoint_file:=/path/track.csv
    roslaunch p2p_nav robot.launch waypoint_file:=... dry_run:=true     # no SPI/GPIO, no Razor
    roslaunch p2p_nav robot.launch waypoint_file:=... ns:=robot1 gps_host:=192.168.42.1

  Parameters come from config/robot.yaml (one section per node, loaded inside the robot
  namespace so each section is that node's ~params). An argument left empty ('') keeps the
  yaml value; a given argument overrides it.

  imu_source: roslaunch cannot test whether a package is installed, so the IMU publisher is an
  argument: 'razor' includes razor_imu_9dof's razor-pub.launch (which must be installed and
  configured: its config/my_razor.yaml sets the serial port), 'none' starts no IMU publisher
  (something else must publish `imu`; imu_driver's Angle fails until it does, and the robot
  does not move). Default: 'none' with dry_run:=true, else 'razor'.

  respawn (default true): reach_rs_driver, imu_driver, odometry_source, drive_controller,
  motor_driver, measure_gps_pos and ntrip_client are restarted 1 s (respawn_delay) after they exit. Every
  node exits on its own (exit code 3) when it loses the ROS master: ~master_lost_after_s,
  1.0 s without an answer (2.0 s for one that has the request: docs/interfaces.md); it commands zero first. point_creator is
  NOT respawned: it does not keep its progress along the track, so a new one would aim at
  the first waypoint again and turn the robot back. It is required instead: when it exits
  (a missing or bad waypoint file, a bad parameter) the launch ends, its FATAL message
  saying why, and every node commands zero on the way down. The razor include
  is not ours and has no respawn. A lost master ends the launch too: a master that
  roslaunch started itself is required, and with a master run apart (roscore, another
  machine) point_creator exits on its loss like every node (exit code 3), which, being
  required, ends the launch. That is on purpose: a new master has none of this file's
  parameters, so nodes respawned against it would run on their defaults (motor_driver
  without dry_run); relaunch after a master restart. respawn covers the nodes' own
  failures. respawn:=false for tests that must see a node die.

  /rosout_disable_topics_generation is set (to its default, false) because while it is
  unset every rospy log call asks the master for it, and hangs with a master that accepts
  connections and never answers; set, it is read once.
-->
<launch>
  <arg name="waypoint_file" doc="required: track file (lat,lon per line) for point_creator ('' with autopilot:=false)"/>
  <arg name="autopilot" default="true"
       doc="false: no point_creator and no odometry_source; keyboard_steering drives (teach.launch)"/>
  <arg name="teach" default="false" doc="true: record_run prints the make_track command for the bag at the end (teach.launch)"/>
  <arg name="ns" default="/" doc="robot namespace; every node, topic and service lives in it"/>
  <arg name="config" default="$(find p2p_nav)/config/robot.yaml" doc="parameter file"/>

  <arg name="dry_run" default="yaml" doc="true: motor_driver logs the frames instead of using SPI/GPIO (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="imu_source" default="$(eval 'none' if str(arg('dry_run')).lower() in ('true', '1') else 'razor')"
       doc="razor | none (see above)"/>

  <arg name="gps_host" default="yaml" doc="Reach host for NMEA over TCP (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="gps_port" default="yaml" doc="Reach NMEA TCP port (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="gps_serial_port" default="yaml" doc="serial device instead of TCP (yaml: keep config/robot.yaml's, where '' = TCP)"/>

  <arg name="controller" default="yaml" doc="odometry_source controller name (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="k1" default="yaml" doc="SMC gain k1 [m/s] (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="k2" default="yaml" doc="SMC gain k2 [rad/s] (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="k3" default="yaml" doc="SMC gain k3 [1/s] (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="vr" default="yaml" doc="reference speed [m/s] (yaml: keep config/robot.yaml's; '' too)"/>

  <arg name="d_switch" default="yaml" doc="point_creator switch distance [m] (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="d_e_switch" default="yaml" doc="point_creator stall count [calls] (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="arrlength" default="yaml" doc="point_creator window length [points] (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="authors_axes" default="yaml" doc="true: eq. 1 in the authors' axes (x_e right, y_e ahead), set on point_creator and odometry_source alike (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="start_at" default="yaml" doc="point_creator start: first | nearest (the nearest point ahead) (yaml: keep config/robot.yaml's; '' too)"/>

  <arg name="respawn" default="true" doc="restart the nodes (not point_creator) 1 s after they exit (see above)"/>

  <arg name="log_gps" default="false" doc="true: start measure_gps_pos"/>
  <arg name="gps_log_file" default="$(optenv HOME /tmp)/p2p_nav_gps_log.csv"
       doc="measure_gps_pos log file (with log_gps:=true)"/>
  <arg name="ntrip" default="false"
       doc="true: start ntrip_client (RTCM from a caster to a receiver that does not fetch its own; docs/ntrip.md)"/>
  <arg name="record" default="false"
       doc="true: record the run with launch/record.launch (named topics, split bags, parameters) into bag_dir"/>
  <arg name="bag_dir" default="$(optenv HOME /tmp)/.ros/p2p_runs" doc="where record:=true puts the bags"/>

  <param name="/rosout_disable_topics_generation" type="bool" value="false"/>

  <group ns="$(arg ns)">
    <rosparam command="load" file="$(arg config)"/>

    <node pkg="reach_rs_driver" type="reach_rs_driver" name="reach_rs_driver" output="screen"
          respawn="$(arg respawn)" respawn_delay="1">
      <param if="$(eval arg('gps_host') not in ('', 'yaml'))" name="host" type="str" value="$(arg gps_host)"/>
      <param if="$(eval arg('gps_port') not in ('', 'yaml'))" name="port" type="int" value="$(arg gps_port)"/>
      <param if="$(eval arg('gps_serial_port') not in ('', 'yaml'))" name="serial_port" type="str"
             value="$(arg gps_serial_port)"/>
    </node>

    <include if="$(eval arg('imu_source') == 'razor')"
             file="$(find razor_imu_9dof)/launch/razor-pub.launch"/>

    <node pkg="imu_driver" type="imu_driver" name="imu_driver" output="screen"
          respawn="$(arg respawn)" respawn_delay="1"/>

    <node if="$(arg autopilot)" pkg="point_creator" type="point_creator" name="point_creator" output="screen"
          required="true">
      <param name="waypoint_file" type="str" value="$(arg waypoint_file)"/>
      <param if="$(eval arg('d_switch') not in ('', 'yaml'))" name="d_switch" type="double" value="$(arg d_switch)"/>
      <param if="$(eval arg('d_e_switch') not in ('', 'yaml'))" name="d_e_switch" type="int" value="$(arg d_e_switch)"/>
      <param if="$(eval arg('arrlength') not in ('', 'yaml'))" name="arrlength" type="int" value="$(arg arrlength)"/>
      <param if="$(eval arg('start_at') not in ('', 'yaml'))" name="start_at" type="str" value="$(arg start_at)"/>
      <param if="$(eval arg('authors_axes') not in ('', 'yaml'))" name="authors_axes" type="bool" value="$(arg authors_axes)"/>
    </node>

    <node if="$(arg autopilot)" pkg="odometry_source" type="odometry_source" name="odometry_source" output="screen"
          respawn="$(arg respawn)" respawn_delay="1">
      <param if="$(eval arg('controller') not in ('', 'yaml'))" name="controller" type="str" value="$(arg controller)"/>
      <param if="$(eval arg('authors_axes') not in ('', 'yaml'))" name="authors_axes" type="bool" value="$(arg authors_axes)"/>
      <param if="$(eval arg('k1') not in ('', 'yaml'))" name="k1" type="double" value="$(arg k1)"/>
      <param if="$(eval arg('k2') not in ('', 'yaml'))" name="k2" type="double" value="$(arg k2)"/>
      <param if="$(eval arg('k3') not in ('', 'yaml'))" name="k3" type="double" value="$(arg k3)"/>
      <param if="$(eval arg('vr') not in ('', 'yaml'))" name="vr" type="double" value="$(arg vr)"/>
    </node>

    <node pkg="drive_controller" type="drive_controller" name="drive_controller" output="screen"
          respawn="$(arg respawn)" respawn_delay="1"/>

    <node pkg="motor_driver" type="motor_driver" name="motor_driver" output="screen"
          respawn="$(arg respawn)" respawn_delay="1">
      <param if="$(eval arg('dry_run') not in ('', 'yaml'))" name="dry_run" type="bool" value="$(arg dry_run)"/>
    </node>

    <node if="$(arg log_gps)" pkg="measure_gps_pos" type="measure_gps_pos" name="measure_gps_pos"
          output="screen" respawn="$(arg respawn)" respawn_delay="1">
      <param name="log_file" type="str" value="$(arg gps_log_file)"/>
    </node>

    <!-- not required: losing the corrections must not end the launch; the fix type drops
         to float or single and odometry_source acts on that -->
    <node if="$(arg ntrip)" pkg="ntrip_client" type="ntrip_client" name="ntrip_client"
          output="screen" respawn="$(arg respawn)" respawn_delay="1"/>

    <include if="$(arg record)" file="$(find p2p_nav)/launch/record.launch">
      <arg name="sim" value="false"/>
      <arg name="bag_dir" value="$(arg bag_dir)"/>
      <arg name="track" value="$(eval arg('waypoint_file') or 'teach')"/>
      <arg name="teach" value="$(arg teach)"/>
    </include>
  </group>
</launch>
