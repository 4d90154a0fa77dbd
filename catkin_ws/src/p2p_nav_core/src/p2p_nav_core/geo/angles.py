"""Planar angles in the REP 103 convention: yaw about z, counter-clockwise positive, 0 = east.

Written once here for every package: :func:`wrap_angle` for every heading difference, and
:func:`yaw_to_quaternion` for every message that carries a planar orientation (odom, TF,
the IMU and ground truth of fake_robot, the poses of reference_path).
"""
import math


def wrap_angle(a):
    """Wrap an angle (rad) to (-pi, pi]."""
    w = math.fmod(a + math.pi, 2.0 * math.pi)
    if w <= 0.0:
        w += 2.0 * math.pi
    return w - math.pi


def yaw_to_quaternion(yaw_rad):
    """(x, y, z, w) of a rotation by ``yaw_rad`` (rad) about z, with roll = pitch = 0."""
    return 0.0, 0.0, math.sin(0.5 * yaw_rad), math.cos(0.5 * yaw_rad)
