<?xml version="1.0"?>
<!--
  Robots k, k - 1, ..., 1 of a fleet (launch/fleet.launch includes it with k = n; run that,
  not this). Each level starts robot k with launch/sim.launch in the namespace robotk and,
  while k > 1, includes itself with k - 1: roslaunch has no loop, and its eval has no
  range(), so the levels also carry down the names the clock owner (robot 1, the deepest
  level) must wait for at the start (every sim_monitor, and every other fake_robot's
  sim_ready: its own start gate passed) and pace on: every robot's steering_topic and fix
  (a robot whose graph lags sends them late) and ground_truth (the follower fake_robot's
  own pace, 50 Hz: without it a follower that lagged 0.2 s of sim
  time behind the clock made its imu_driver call the IMU stale, measured at 3 robots,
  speedup 3); the clock waits for the latest of them.
-->
<launch>
  <arg name="k" default="1" doc="the robot this level starts (robotk)"/>
  <arg name="track_dir" doc="robotK.csv for every K (scripts/fleet_tracks)"/>
  <arg name="seed" default="1" doc="robot k gets seed + k - 1"/>
  <arg name="speedup" default="1.0" doc="sim time runs this many times faster than wall time"/>
  <arg name="timeout_s" default="600" doc="each sim_monitor ends its robot's run after this much sim time [s]"/>
  <arg name="gps_port_base" default="21000" doc="robot k's NMEA port is gps_port_base + k"/>
  <arg name="robot_summary_dir" default="none" doc="each sim_monitor writes robotk.yaml here; none: nowhere"/>
  <arg name="master_lost_after_s" default="10.0" doc="every node's ~master_lost_after_s [s]"/>
  <arg name="start_wait_s" default="10.0" doc="every fake_robot's ~wait_for_subscribers_s: how long its start gate waits [s, wall time]"/>
  <arg name="more_wait" default="" doc="', /robotj/sim_monitor' for every robot j above k (and a test's nodes)"/>
  <arg name="more_sync" default="" doc="', /robotj/steering_topic, /robotj/fix, /robotj/ground_truth' for every robot j above k"/>
  <arg name="more_adv" default="" doc="', /robotj/sim_ready' for every robot j above k"/>

  <arg name="name" value="robot$(arg k)"/>
  <arg name="owner" value="$(eval k == 1)"/>

  <include file="$(find p2p_nav)/launch/sim.launch">
    <arg name="ns" value="$(arg name)"/>
    <arg name="track" value="$(arg track_dir)/$(arg name).csv"/>
    <arg name="seed" value="$(eval seed + k - 1)"/>
    <arg name="speedup" value="$(arg speedup)"/>
    <arg name="timeout_s" value="$(arg timeout_s)"/>
    <arg name="gps_port" value="$(eval gps_port_base + k)"/>
    <arg name="frame_prefix" value="$(arg name)/"/>
    <arg name="shutdown_on_end" value="false"/>
    <arg name="summary_file" value="$(eval 'none' if robot_summary_dir == 'none' else robot_summary_dir + '/' + name + '.yaml')"/>
    <arg name="publish_clock" value="$(arg owner)"/>
    <!-- the clock owner: its own sync topics (config/sim.yaml) and every other robot's -->
    <arg if="$(arg owner)" name="sync_topics" value="[steering_topic, cmd_vel, fix$(arg more_sync)]"/>
    <arg if="$(arg owner)" name="wait_for_subscribers" value="[sim_monitor$(arg more_wait)]"/>
    <!-- the clock owner: its own graph (sim.launch's default) and every other robot's
         fake_robot ready (its own start gate passed: its graph up, its GPS link live) -->
    <arg if="$(arg owner)" name="more_advertised" value="$(arg more_adv)"/>
  </include>

  <!-- The master watch of every node (p2p_nav_runtime.master_watch, default 1 s): while a
       fleet of 12 starts ~100 processes on 2 cores, the master answered a ping after more
       than 1.3 s, and the watch ended the run -->
  <group ns="$(arg name)">
    <param name="fake_robot/master_lost_after_s" type="double" value="$(arg master_lost_after_s)"/>
    <!-- after the include, so that it overrides config/sim.yaml's 10 s: no robot gives up
         its gate before the owner does -->
    <param name="fake_robot/wait_for_subscribers_s" type="double" value="$(arg start_wait_s)"/>
    <param name="reach_rs_driver/master_lost_after_s" type="double" value="$(arg master_lost_after_s)"/>
    <param name="imu_driver/master_lost_after_s" type="double" value="$(arg master_lost_after_s)"/>
    <param name="point_creator/master_lost_after_s" type="double" value="$(arg master_lost_after_s)"/>
    <param name="odometry_source/master_lost_after_s" type="double" value="$(arg master_lost_after_s)"/>
    <param name="drive_controller/master_lost_after_s" type="double" value="$(arg master_lost_after_s)"/>
    <param name="sim_monitor/master_lost_after_s" type="double" value="$(arg master_lost_after_s)"/>
  </group>

  <include if="$(eval k > 1)" file="$(find p2p_nav)/launch/fleet_robots.launch">
    <arg name="master_lost_after_s" value="$(arg master_lost_after_s)"/>
    <arg name="start_wait_s" value="$(arg start_wait_s)"/>
    <arg name="k" value="$(eval k - 1)"/>
    <arg name="track_dir" value="$(arg track_dir)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="speedup" value="$(arg speedup)"/>
    <arg name="timeout_s" value="$(arg timeout_s)"/>
    <arg name="gps_port_base" value="$(arg gps_port_base)"/>
    <arg name="robot_summary_dir" value="$(arg robot_summary_dir)"/>
    <arg name="more_wait" value="$(arg more_wait), /$(arg name)/sim_monitor"/>
    <arg name="more_sync" value="$(arg more_sync), /$(arg name)/steering_topic, /$(arg name)/fix, /$(arg name)/ground_truth"/>
    <arg name="more_adv" value="$(arg more_adv), /$(arg name)/sim_ready"/>
  </include>
</launch>
