# Groups of /diagnostics for diagnostic_aggregator (its GenericAnalyzer), and for
# scripts/rosdiagnostic, which prints the latest status of every node in these groups.
# A status name is "<node>: <task>"; a group takes the names that contain one of its words.
#
# On Debian 12/13 the aggregator cannot run: Debian packages its node
# (libdiagnostic-aggregator-tools) but no package.xml of diagnostic_aggregator, and pluginlib
# needs one to load the analyzers ("[rospack] Error: package 'diagnostic_aggregator' not
# found"). Where it runs (Ubuntu 20.04 + Noetic), start it next to the robot's launch:
#   rosparam load config/diagnostics.yaml /diagnostic_aggregator
#   rosrun diagnostic_aggregator aggregator_node
# and rqt_robot_monitor shows these groups; scripts/rosdiagnostic reads /diagnostics and
# needs none of it.
analyzers:
  gps:
    type: diagnostic_aggregator/GenericAnalyzer
    path: GPS
    contains: ['reach_rs_driver', 'ntrip_client']
  imu:
    type: diagnostic_aggregator/GenericAnalyzer
    path: IMU
    contains: ['imu_driver']
  control:
    type: diagnostic_aggregator/GenericAnalyzer
    path: Control
    contains: ['odometry_source', 'point_creator']
  motors:
    type: diagnostic_aggregator/GenericAnalyzer
    path: Motors
    contains: ['drive_controller', 'motor_driver']
