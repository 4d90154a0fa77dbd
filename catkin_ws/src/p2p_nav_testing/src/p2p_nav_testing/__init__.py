"""Test-only helpers of p2p_nav: a test-owned ROS clock, the rostest harness, sim checkers."""
