"""The curvature speed cap (p2p_nav_core.control.speed), worked out by hand."""
import math

import numpy as np
import pytest

from p2p_nav_core.control.path import PathTracker
from p2p_nav_core.control.speed import curvature_speed, curvature_speed_limit


def test_curvature_speed_limit_by_hand():
    # radius 0.25 m: lateral 0.3 m/s^2 allows sqrt(0.3 * 0.25) = 0.274 m/s, turn rate
    # 1 rad/s allows 0.25 m/s: the lower one
    assert curvature_speed_limit(4.0, 0.3, 1.0) == pytest.approx(0.25)
    assert curvature_speed_limit(-1.0, 0.3, 1.0) == pytest.approx(math.sqrt(0.3))
    assert curvature_speed_limit(0.0, 0.3, 1.0) == math.inf
    assert curvature_speed_limit(2.0) == math.inf
    with pytest.raises(ValueError, match='max_turn_rate_radps'):
        curvature_speed_limit(1.0, 0.3, 0.0)


def test_curvature_speed_looks_ahead_and_not_on_straights():
    # 10 m east, then a quarter circle of radius 0.5 m to the left
    s = np.linspace(0.0, 10.0, 501)
    th = np.linspace(-math.pi / 2, 0.0, 80)
    pts = np.vstack([np.column_stack([s, np.zeros_like(s)]),
                     np.column_stack([10.0 + 0.5 * np.cos(th), 0.5 + 0.5 * np.sin(th)])[1:]])
    t = PathTracker(pts)
    far = t.preview(5.0, 0.0, 0.0)
    assert curvature_speed(far, 0.3, 0.3, 1.0) == math.inf          # 1.5 s ahead: straight
    # the bend 0.1 m ahead; the 0.5 m chord reaches the full 1 / 0.5 m 0.25 m into it
    near = t.preview(9.9, 0.0, 0.0)
    assert curvature_speed(near, 0.3, 0.3, 1.0) == pytest.approx(math.sqrt(0.3 * 0.5), rel=0.05)
    assert curvature_speed(near, 0.3) == math.inf                   # no limits: off
    assert curvature_speed(None, 0.3, 0.3, 1.0) == math.inf         # no path: no cap
