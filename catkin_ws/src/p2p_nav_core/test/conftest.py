"""Shared fixtures of the p2p_nav_core unit tests (no ROS master needed)."""
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[4]
FIELD_DATA = REPO / 'data' / 'field-data'


@pytest.fixture(scope='session')
def field_data():
    """The copy of the authors' field data shipped in data/field-data."""
    assert FIELD_DATA.is_dir(), f'missing {FIELD_DATA}'
    return FIELD_DATA


class LineRun:
    """What :func:`run_on_line` recorded, one row per 20 Hz cycle."""

    def __init__(self, station_m, cross_track_m, v, omega, ctrl):
        self.station_m, self.cross_track_m = station_m, cross_track_m
        self.v, self.omega, self.ctrl = v, omega, ctrl

    def final_offset_m(self, last_m=2.0):
        """The largest |cross-track| (m) over the last ``last_m`` of the run."""
        import numpy as np
        tail = self.station_m >= self.station_m[-1] - last_m
        return float(np.max(np.abs(self.cross_track_m[tail])))


def run_on_line(ctrl, length_m=16.0, start=(0.0, -0.3, -0.1745), with_path=True,
                omega_bias_per_v=0.0, heading_bias_rad=0.0, dt=0.05, max_s=200.0):
    """Drive ``ctrl`` along the straight line (0, 0) -> (length_m, 0) in a unicycle loop.

    The node's loop without ROS: 20 Hz, the command held over the cycle and integrated
    exactly (unicycle_arc); eq. 1's errors from the authors' point tracker on the line
    resampled every 2 cm (30 points, d_switch 0.5 m, as the study's 'ros' targeting), the
    PathPreview from a PathTracker (``with_path`` False: ControlInput.path is None). The
    default start is 0.3 m right of the line heading 10 deg further right. A wheel
    mismatch: the robot turns at omega + ``omega_bias_per_v`` * v (3 % of the wheel speeds:
    0.03 / 0.46 m). ``heading_bias_rad``: the heading the trackers and the controller see
    is the true one plus this (an IMU bias); the recorded cross-track error is the true
    one. The measured turn rate and speed are the true ones of the last cycle.
    Runs until the tracker completes the line (or ``max_s``).
    """
    import numpy as np
    from p2p_nav_core.control import ControlInput
    from p2p_nav_core.control.kinematics import unicycle_arc
    from p2p_nav_core.control.path import PathTracker
    from p2p_nav_core.control.trajectory import PointTracker, TrackComplete
    from p2p_nav_core.geo.polyline import resample
    pts = resample(np.array([(0.0, 0.0), (length_m, 0.0)]), 0.02)
    points, path = PointTracker(pts, 30, 0.5), PathTracker(pts)
    x, y, th = start
    v_meas = w_meas = 0.0
    rows = []
    for _ in range(int(max_s / dt)):
        seen = th + heading_bias_rad
        pv = path.preview(x, y, seen)
        try:
            x_e, y_e, theta_e = points.update(x, y, seen)
        except TrackComplete:
            break
        c = ctrl.compute(ControlInput(x_e, y_e, theta_e, omega=w_meas, v=v_meas, dt=dt,
                                      cross_track_m=pv.cross_track_m,
                                      path=pv if with_path else None))
        w = c.omega + omega_bias_per_v * c.v
        rows.append((pv.station_m, pv.cross_track_m, c.v, c.omega))
        x, y, th = unicycle_arc(x, y, th, c.v, w, dt)
        v_meas, w_meas = c.v, w
    r = np.array(rows)
    return LineRun(r[:, 0], r[:, 1], r[:, 2], r[:, 3], ctrl)


@pytest.fixture
def line_loop():
    """:func:`run_on_line`, the closed-loop check of the path-tracking controllers."""
    return run_on_line
