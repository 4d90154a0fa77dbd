"""What scripts/heading_check reads from a recorded run: IMU yaw, GPS course, the yaw offset.

From the bag (one file, a comma-separated list or a split set's PREFIX, as
:func:`p2p_nav_core.runs.bagio.expand_bag_paths`):

* ``imu`` (sensor_msgs/Imu, the raw IMU topic imu_driver reads): the yaw of each reading
  imu_driver would use (:func:`p2p_nav_core.estimation.imu.heading_from_imu`'s checks: a
  usable quaternion, orientation provided), by its formula without an offset, at the
  header stamp; a stamp that does not increase is dropped, as imu_driver drops it;
* ``vel`` (geometry_msgs/TwistStamped from reach_rs_driver: linear.x east, linear.y
  north) and ``fix`` (sensor_msgs/NavSatFix; fixes without a position skipped), at their
  header stamps.

The yaw offset the run used is imu_driver's ``yaw_offset_rad`` in the parameters record_run
saved beside the bag (``<prefix>_params.yaml``, :func:`run_yaw_offset`).
"""
from dataclasses import dataclass
import math
import os
import re

import numpy as np

from p2p_nav_core.estimation.imu import quaternion_problem, yaw_from_quaternion
from p2p_nav_core.runs.bagio import (FIX_TYPE, bag_topics, expand_bag_paths, match_topic,
                                     message_stamp, open_bags, valid_fix)
from p2p_nav_core.runs.run import RunError

IMU_TYPE = 'sensor_msgs/Imu'
VEL_TYPE = 'geometry_msgs/TwistStamped'
_SUFFIX_RE = re.compile(r'(_\d+)?\.bag$')


@dataclass(frozen=True)
class HeadingSeries:
    """The time series of one run: IMU yaw (rad, without offset), vel, fixes; s stamps.

    ``vel_*`` and ``fix_*`` are empty arrays when the bag has none; ``where`` names the bag.
    """

    where: str
    imu_t_s: np.ndarray
    imu_yaw_rad: np.ndarray
    vel_t_s: np.ndarray
    vel_east_mps: np.ndarray
    vel_north_mps: np.ndarray
    fix_t_s: np.ndarray
    fix_lat_deg: np.ndarray
    fix_lon_deg: np.ndarray


def _typed_topic(topics, name, mtype, where):
    full = match_topic(topics, name)
    if full is None:
        return None
    if topics[full][0] != mtype:
        raise RunError(f'{where}: topic {full} is {topics[full][0]}, expected {mtype}')
    return full


def read_heading_series(spec, imu_topic='imu', vel_topic='vel', fix_topic='fix'):
    """The :class:`HeadingSeries` of a bag (see the module doc); :class:`RunError` if unusable."""
    paths = expand_bag_paths(spec) if isinstance(spec, (str, os.PathLike)) else list(spec)
    paths = [os.fspath(p) for p in paths]
    where = paths[0] if len(paths) == 1 else f'{paths[0]} (+{len(paths) - 1} split files)'
    bags = open_bags(paths)
    try:
        topics = bag_topics(bags)
        listing = ', '.join(sorted(topics)) or 'none'
        imu = _typed_topic(topics, imu_topic, IMU_TYPE, where)
        if imu is None or topics[imu][1] == 0:
            raise RunError(f'{where}: no messages on {imu_topic!r} ({IMU_TYPE}) in the bag '
                           f'(it has: {listing})')
        vel = _typed_topic(topics, vel_topic, VEL_TYPE, where)
        fix = _typed_topic(topics, fix_topic, FIX_TYPE, where)
        imu_rows, vel_rows, fix_rows = [], [], []
        wanted = [t for t in (imu, vel, fix) if t]
        for b in bags:
            for topic, msg, t in b.read_messages(topics=wanted):
                stamp = message_stamp(msg, t)
                if topic == imu:
                    q = msg.orientation
                    if (msg.orientation_covariance[0] == -1.0
                            or quaternion_problem(q.w, q.x, q.y, q.z)):
                        continue
                    imu_rows.append((stamp, yaw_from_quaternion(q.w, q.x, q.y, q.z)))
                elif topic == vel:
                    v = msg.twist.linear
                    if math.isfinite(v.x) and math.isfinite(v.y):
                        vel_rows.append((stamp, v.x, v.y))
                elif valid_fix(msg):
                    fix_rows.append((stamp, msg.latitude, msg.longitude))
    finally:
        for b in bags:
            b.close()
    if not imu_rows:
        raise RunError(f'{where}: {imu} has no usable IMU reading (every quaternion invalid '
                       'or the orientation not provided)')
    imu_arr = np.array(sorted(imu_rows), dtype=float)      # split files: by stamp
    keep = np.concatenate([[True], np.diff(imu_arr[:, 0]) > 0.0])
    imu_arr = imu_arr[keep]

    def cols(rows, k):
        a = np.array(sorted(rows), dtype=float).reshape(-1, k)
        return [a[:, i] for i in range(k)]

    vt, ve, vn = cols(vel_rows, 3)
    ft, flat, flon = cols(fix_rows, 3)
    return HeadingSeries(where, imu_arr[:, 0], imu_arr[:, 1], vt, ve, vn, ft, flat, flon)


def params_file(spec):
    """The ``<prefix>_params.yaml`` record_run writes beside the bag ``spec`` (may not exist)."""
    first = (expand_bag_paths(spec) if isinstance(spec, (str, os.PathLike)) else list(spec))[0]
    return _SUFFIX_RE.sub('', os.fspath(first)) + '_params.yaml'


def run_yaw_offset(path):
    """imu_driver's ``yaw_offset_rad`` in a saved parameter file; :class:`RunError` if none.

    The file is ``rosparam get`` of the robot's namespace (record_run): the value is
    ``imu_driver: {yaw_offset_rad: ...}``.
    """
    import yaml
    try:
        with open(path, encoding='utf-8') as f:
            params = yaml.safe_load(f)
    except OSError as e:
        raise RunError(f'{path}: cannot read the run\'s parameters: {e.strerror or e}') from None
    except yaml.YAMLError as e:
        raise RunError(f'{path}: not YAML: {e}') from None
    node = params.get('imu_driver') if isinstance(params, dict) else None
    value = node.get('yaw_offset_rad') if isinstance(node, dict) else None
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise RunError(f'{path}: no numeric imu_driver/yaw_offset_rad in the saved parameters '
                       f'(found {value!r})')
    return float(value)
