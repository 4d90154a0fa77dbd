"""ROS-free core library of p2p_nav, one subpackage per concern of the paper's Figure 8.

* ``geo``: angles, geodesy, polylines, waypoint files, tracks (point_creator's input);
* ``nmea``: the Reach's NMEA sentences, written and parsed (reach_rs_driver);
* ``estimation``: the Kalman filter, IMU heading and the fix checks (odometry_source,
  imu_driver);
* ``control``: the controller interface, SMC, PID and Fuzzy PID, the trajectory points of
  eq. 1 (point_creator) and the differential-drive kinematics (drive_controller);
* ``hw``: the LTC1661 DAC (motor_driver);
* ``sim``: the plant, sensors and faults of fake_robot, and the paper's study;
* ``runs``: logs and bags as runs, and their evaluation.

Nothing here imports rospy (a unit test enforces it): the ROS side of the nodes lives in
``p2p_nav_runtime`` and in the node packages.
"""
