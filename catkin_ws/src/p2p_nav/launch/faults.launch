<?xml version="1.0"?>
<!--
  The fault campaign of issue 7: the sim (sim.launch, on a 120 m straight line) with
  motor_driver in dry run beside fake_robot and every real node respawning, plus
  fault_campaign, which injects each fault ~trials times and measures the stops
  (scripts/fault_campaign's header lists the faults and what is measured).

    ./scripts/fault_report                       (every fault once, prints the table)
    roslaunch p2p_nav faults.launch trials:=20 results_file:=/tmp/faults.yaml
    roslaunch p2p_nav faults.launch faults:="[gps_silent, stop_topic]" trials:=5
    roslaunch p2p_nav faults.launch inject_when:=pivoting trials:=20 faults:="[stop_topic]"
      (mid-pivot, on data/tracks/corners_comb.csv; docs/safety.md "Mid-pivot")

  test/sim_faults.test includes this file with trials 20 and checks the bounds.
-->
<launch>
  <arg name="trials" default="1" doc="trials per fault kind"/>
  <arg name="faults" default="[gps_no_fix, gps_empty_fields, gps_silent, gps_disconnect, gps_jump_short, gps_jump_long, imu_invalid, cmd_vel_nan, stop_topic, kill_odometry_source, kill_drive_controller]"
       doc="the fault kinds to run, in this order"/>
  <arg name="trials_of" default="{}" doc="per-kind trial counts overriding trials, e.g. {gps_disconnect: 3}"/>
  <!-- Real time, and sim time never waits for a lagging node: with pacing, a killed node
       would hold the sim clock for fake_robot's ~sync_max_wait_s, so that in sim time it
       came back at once and its watchdogs never fired. -->
  <arg name="speedup" default="1.0" doc="sim time runs this many times faster than wall time"/>
  <arg name="seed" default="3" doc="seed of fake_robot's noise"/>
  <arg name="results_file" default="" doc="write the results (YAML) here"/>
  <arg name="required" default="true" doc="end the launch when the campaign ends (false in rostests)"/>
  <arg name="inject_when" default="driving" doc="inject while the robot drives (driving) or turns in place at a track corner (pivoting)"/>
  <arg name="pivot_for_s" default="0.3" doc="pivoting: inject once the turn in place has lasted this long (sim time) [s]"/>
  <!-- pivoting needs corners: the comb track (159 corners of 90 deg) unless track is given -->
  <arg name="track" default="$(eval find('p2p_nav') + '/data/tracks/' + ('corners_comb.csv' if arg('inject_when') == 'pivoting' else 'line_120m.csv'))"
       doc="a track long enough for the campaign (line_120m.csv; corners_comb.csv when pivoting)"/>
  <!-- the gains: config/robot.yaml's unless given -->
  <arg name="k1" default="" doc="SMC gain k1 [m/s] ('' = robot.yaml)"/>
  <arg name="k2" default="" doc="SMC gain k2 [rad/s] ('' = robot.yaml)"/>
  <arg name="k3" default="" doc="SMC gain k3 [1/s] ('' = robot.yaml)"/>

  <include file="$(find p2p_nav)/launch/sim.launch">
    <arg name="track" value="$(arg track)"/>
    <arg name="speedup" value="$(arg speedup)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="k1" value="$(arg k1)"/>
    <arg name="k2" value="$(arg k2)"/>
    <arg name="k3" value="$(arg k3)"/>
    <arg name="motor_driver" value="true"/>
    <arg name="respawn" value="true"/>
    <arg name="pace_on_graph" value="false"/>
    <!-- the campaign times stops from ROS time: with /clock at every 10 ms step, not the
         sim's default 50 ms tick, which would add up to 50 ms to every figure -->
    <arg name="clock_period_s" value="0.01"/>
    <arg name="shutdown_on_end" value="false"/>
    <arg name="timeout_s" value="3600"/>
    <!-- stops are the point here; the monitor must not end the run -->
    <arg name="stuck_timeout_s" value="3600"/>
  </include>

  <node pkg="p2p_nav" type="fault_campaign" name="fault_campaign" output="screen"
        required="$(arg required)">
    <param name="trials" type="int" value="$(arg trials)"/>
    <rosparam param="faults" subst_value="true">$(arg faults)</rosparam>
    <rosparam param="trials_of" subst_value="true">$(arg trials_of)</rosparam>
    <param name="results_file" type="str" value="$(arg results_file)"/>
    <param name="inject_when" type="str" value="$(arg inject_when)"/>
    <param name="pivot_for_s" type="double" value="$(arg pivot_for_s)"/>
    <!-- fake_robot's gps_rate_hz 10 -->
    <param name="gps_period_s" type="double" value="0.1"/>
  </node>
</launch>
