<?xml version="1.0"?>
<!--
  A fleet of n simulated robots on one master and one /clock (issue 16):

    roslaunch p2p_nav fleet.launch n:=4
    roslaunch p2p_nav fleet.launch n:=3 speedup:=3 gui:=true
    roslaunch p2p_nav fleet.launch n:=2 tracks:="/path/a.csv /path/b.csv"
    ./scripts/fleet_sim.sh 4 [the same arguments]   (exits non-zero unless every robot finished)

  Robot K runs launch/sim.launch in the namespace robotK (fake_robot, its own NMEA port
  gps_port_base + K, reach_rs_driver, imu_driver, point_creator, odometry_source,
  drive_controller, sim_monitor), on its own track: parallel copies of `track`, robot K's
  (K - 1) * spacing_m to the left of it, or the K-th file of `tracks`. The track files and
  the shared datum are written by scripts/fleet_tracks while roslaunch reads this file (the
  <param command> below), before any node starts. Every robot has the same map frame (the
  datum: the first point of robot 1's track) and its own frames robotK/base_link,
  robotK/gps, robotK/imu_link (REP 105: one world frame, per-robot body frames), so tf has
  one tree map -> robotK/base_link and rviz shows every robot in map.

  The clock: robot 1's fake_robot owns /clock and paces it at speedup and on every robot's
  steering_topic, fix and ground_truth (so a robot that lags holds the clock for all: lock
  step; one silent for 1 s of wall time, fake_robot's ~sync_max_wait_s, is no longer waited
  for until it publishes again); the others follow /clock (fake_robot ~publish_clock false). fleet_monitor waits for every
  robot's sim_summary, prints the fleet table (finished, max and RMS cross-track error,
  the real-time factor achieved) and ends the launch.

  Why a recursive include (launch/fleet_robots.launch includes itself with k - 1 while
  k > 1) and not a generated launch file: `roslaunch p2p_nav fleet.launch n:=N` works as
  it is, roslaunch-check checks it, and roslaunch's own argument handling stays in charge.
  roslaunch's eval has no range(), so the clock owner's lists of the other robots' topics
  and monitors are built on the way down the recursion (robot 1 is the deepest level).
-->
<launch>
  <arg name="n" default="3" doc="number of robots (robot1 .. robotN)"/>
  <arg name="track" default="$(find p2p_nav)/data/field-data/tracks/track_18mm_line.csv"
       doc="robot 1's track; robot K drives a copy (K - 1) * spacing_m to its left"/>
  <arg name="spacing_m" default="2.0" doc="distance between the parallel tracks [m]"/>
  <arg name="tracks" default=""
       doc="instead of copies: one track file per robot, separated by spaces or commas"/>
  <arg name="seed" default="1" doc="robot K's fake_robot gets seed + K - 1"/>
  <arg name="speedup" default="1.0" doc="sim time runs this many times faster than wall time"/>
  <arg name="timeout_s" default="600" doc="each sim_monitor ends its robot's run after this much sim time [s]"/>
  <arg name="gui" default="false" doc="true: rviz with one display set per robot (a generated config)"/>
  <arg name="summary_file" default="none"
       doc="fleet_monitor writes the fleet summary here (YAML); none: nowhere"/>
  <arg name="robot_summary_dir" default="none"
       doc="each sim_monitor writes robotK.yaml here; none: nowhere"/>
  <arg name="shutdown_on_end" default="true" doc="false: fleet_monitor stays up after the run (rostests)"/>
  <arg name="master_lost_after_s" default="10.0"
       doc="every node's master watch (~master_lost_after_s) [s]: a fleet's start loads the master"/>
  <arg name="wait_for_subscribers" default=""
       doc="more nodes (absolute names) the clock waits for at the start, comma-separated (a test's checker)"/>
  <!-- A random base per launch (20000..30999), as sim.launch's gps_port: robot K listens
       on base + K. anon() is the same in every included file of one launch, so the
       ports are spread here rather than in sim.launch. -->
  <arg name="gps_port_base" default="$(eval 20000 + int(anon('fleet_gps_port').split('_')[-1]) % 11000)"
       doc="robot K's NMEA server listens on 127.0.0.1:gps_port_base + K"/>
  <arg name="track_dir" default="$(optenv HOME /tmp)/.ros/p2p_fleet/$(anon tracks)"
       doc="where fleet_tracks writes robotK.csv and datum.yaml"/>

  <param name="/use_sim_time" value="true"/>
  <param name="/rosout_disable_topics_generation" type="bool" value="false"/>
  <!-- runs now, while roslaunch reads this file; prints track_dir -->
  <param name="/fleet/track_dir" type="str"
         command="rosrun p2p_nav fleet_tracks --n $(arg n) --out-dir $(arg track_dir) --spacing-m $(arg spacing_m) --tracks '$(arg tracks)' $(arg track)"/>
  <param name="/fleet/n" type="int" value="$(arg n)"/>
  <rosparam command="load" file="$(arg track_dir)/datum.yaml"/>

  <include file="$(find p2p_nav)/launch/fleet_robots.launch">
    <arg name="k" value="$(arg n)"/>
    <arg name="track_dir" value="$(arg track_dir)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="speedup" value="$(arg speedup)"/>
    <arg name="timeout_s" value="$(arg timeout_s)"/>
    <arg name="gps_port_base" value="$(arg gps_port_base)"/>
    <arg name="robot_summary_dir" value="$(arg robot_summary_dir)"/>
    <arg name="master_lost_after_s" value="$(arg master_lost_after_s)"/>
    <!-- every fake_robot's start gate: the start grows with n (7 Python processes a robot
         on 2 cores), and the clock should not start before the last robot's graph is up
         (after this long it starts anyway, warning) -->
    <arg name="start_wait_s" value="$(eval 10.0 + 3.0 * n)"/>
    <arg name="more_wait" value="$(eval ''.join(', ' + w.strip() for w in arg('wait_for_subscribers').split(',') if w.strip()))"/>
  </include>

  <node pkg="fake_robot" type="fleet_monitor" name="fleet_monitor" output="screen" required="true">
    <param name="n" type="int" value="$(arg n)"/>
    <param name="master_lost_after_s" type="double" value="$(arg master_lost_after_s)"/>
    <param name="speedup" type="double" value="$(arg speedup)"/>
    <param name="summary_file" type="str" value="$(eval '' if arg('summary_file') == 'none' else arg('summary_file'))"/>
    <param name="shutdown_on_end" type="bool" value="$(arg shutdown_on_end)"/>
  </node>

  <node if="$(arg gui)" pkg="p2p_nav" type="rviz_fleet" name="rviz"
        args="--n $(arg n) --track-dir $(arg track_dir) --config $(find p2p_nav)/rviz/p2p_nav.rviz"/>
</launch>
