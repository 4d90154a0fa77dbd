<?xml version="1.0"?>
<!--
  Teach mode: drive the robot by keyboard along the line to repeat, with no autopilot, and
  record the run; at the end record_run prints the make_track command that turns the bag
  into a track (docs/field_runs.md, "Teach and repeat").

    roslaunch p2p_nav teach.launch                        # the robot (robot.launch's nodes
                                                          # without point_creator and
                                                          # odometry_source)
    roslaunch p2p_nav teach.launch sim:=true              # fake_robot at the field line's start
    rosrun keyboard_steering keyboard_steering            # in a second terminal: drive

  keyboard_steering needs a terminal of its own (roslaunch gives its nodes none). Its
  first key takes control; q ends the drive (the robot stays stopped); then Ctrl-C the
  launch: the bag is closed and the command printed: scripts/make_track with the bag as
  its from-run input and the track written beside it as <bag prefix>_track.csv (XML
  comments cannot hold its double-dash options; docs/field_runs.md shows it whole),
  and the taught track is driven with robot.launch waypoint_file:=... (or sim.launch
  track:=...). The track is made from `fix`, what the GPS saw, on the robot as in the sim.
-->
<launch>
  <arg name="sim" default="false" doc="true: fake_robot instead of the hardware"/>
  <arg name="ns" default="/" doc="robot namespace"/>
  <arg name="bag_dir" default="$(optenv HOME /tmp)/.ros/p2p_runs" doc="where the bag goes"/>
  <!-- the robot -->
  <arg name="config" default="$(find p2p_nav)/config/robot.yaml" doc="parameter file"/>
  <arg name="dry_run" default="yaml" doc="true: motor_driver logs the frames instead of using SPI/GPIO (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="gps_host" default="yaml" doc="Reach host for NMEA over TCP (yaml: keep config/robot.yaml's; '' too)"/>
  <arg name="gps_port" default="yaml" doc="Reach NMEA TCP port (yaml: keep config/robot.yaml's; '' too)"/>
  <!-- the sim -->
  <arg name="track" default="$(find p2p_nav)/data/field-data/tracks/track_18mm_line.csv"
       doc="sim: the field whose first point and heading the robot starts at (and the datum)"/>
  <arg name="speedup" default="1.0" doc="sim: sim time runs this many times faster than wall time"/>
  <arg name="seed" default="1" doc="sim: seed of fake_robot's noise"/>
  <arg name="wait_for_subscribers" default="[record_run_rosbag]"
       doc="sim: fake_robot holds the clock until these are connected (add a checker)"/>

  <include unless="$(arg sim)" file="$(find p2p_nav)/launch/robot.launch">
    <arg name="autopilot" value="false"/>
    <arg name="teach" value="true"/>
    <arg name="record" value="true"/>
    <arg name="waypoint_file" value=""/>
    <arg name="ns" value="$(arg ns)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="bag_dir" value="$(arg bag_dir)"/>
    <arg name="dry_run" value="$(arg dry_run)"/>
    <arg name="gps_host" value="$(arg gps_host)"/>
    <arg name="gps_port" value="$(arg gps_port)"/>
  </include>

  <include if="$(arg sim)" file="$(find p2p_nav)/launch/sim.launch">
    <arg name="autopilot" value="false"/>
    <arg name="teach" value="true"/>
    <arg name="record" value="true"/>
    <arg name="ns" value="$(arg ns)"/>
    <arg name="robot_config" value="$(arg config)"/>
    <arg name="bag_dir" value="$(arg bag_dir)"/>
    <arg name="track" value="$(arg track)"/>
    <arg name="speedup" value="$(arg speedup)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="wait_for_subscribers" value="$(arg wait_for_subscribers)"/>
  </include>
</launch>
