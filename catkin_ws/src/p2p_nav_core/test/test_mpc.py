"""The LTV MPC (control/mpc.py): signs, the arc's feed-forward, constraints, warm start,
reset, the path-less fallback, parameters, and a closed loop in a ROS-free unicycle.

Hand-worked figures: wheel track b = 0.46 m, vr = 0.3 m/s, the dead band 0.171 m/s and the
cap 0.882 m/s. On an arc of radius R at zero error the reference is omega = vr / R. At
v = vr the dead band bounds |omega| <= 2 (0.3 - 0.171) / 0.46 = 0.561 rad/s; at any v the
two wheel limits bound it by (0.882 - 0.171) / 0.46 = 1.546 rad/s.
"""
import math

import numpy as np
import pytest

from p2p_nav_core.control import ControlInput, make_controller
from p2p_nav_core.control.kinematics import WHEEL_TRACK_M
from p2p_nav_core.control.mpc import SolveStats
from p2p_nav_core.control.path import PathTracker

HB = 0.5 * WHEEL_TRACK_M


def straight(length=16.0, y=0.0, step=0.02):
    n = int(round(length / step)) + 1
    return np.column_stack((np.linspace(0.0, length, n), np.full(n, y)))


def arc(radius, angle=math.pi, n=600):
    th = np.linspace(0.0, angle, n)
    return np.column_stack((radius * np.sin(th), radius - radius * np.cos(th)))


def preview_at(points, station, offset=0.0, heading_off=0.0):
    """A fresh tracker's preview of a pose ``offset`` m left of the path at ``station``,
    heading ``heading_off`` rad left of the path's direction."""
    tr = PathTracker(points)
    x, y = tr.point_at(station)
    h = tr.heading_at(station)
    return tr.preview(x - offset * math.sin(h), y + offset * math.cos(h), h + heading_off)


def inp(path=None, **kw):
    base = dict(x_e=0.5, y_e=0.0, theta_e=0.0, omega=0.0, v=0.3, dt=0.05)
    base.update(kw)
    return ControlInput(path=path, **base)


def wheels(cmd):
    return cmd.v + HB * cmd.omega, cmd.v - HB * cmd.omega


def test_straight_path_zero_error_drives_at_vr_straight():
    cmd = make_controller('mpc').compute(inp(preview_at(straight(), 5.0)))
    assert cmd.v == pytest.approx(0.3, abs=1e-6)
    assert cmd.omega == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize('offset', [0.05, 0.3])
def test_left_of_the_path_turns_right_and_right_turns_left(offset):
    left = make_controller('mpc').compute(inp(preview_at(straight(), 5.0, offset)))
    right = make_controller('mpc').compute(inp(preview_at(straight(), 5.0, -offset)))
    assert left.omega < -0.01 and right.omega > 0.01
    # the problem is symmetric about the path
    assert left.omega == pytest.approx(-right.omega, abs=1e-4)
    assert left.v == pytest.approx(right.v, abs=1e-4)


def test_heading_left_of_the_path_turns_right():
    cmd = make_controller('mpc').compute(inp(preview_at(straight(), 5.0, 0.0, 0.2)))
    assert cmd.omega < -0.01


@pytest.mark.parametrize('radius', [2.0, 5.0, -5.0])
def test_arc_at_zero_error_turns_at_vr_over_r(radius):
    # a right-hand arc: the same points mirrored (curvature -1/5)
    pts = arc(abs(radius)) * np.array([1.0, math.copysign(1.0, radius)])
    cmd = make_controller('mpc').compute(inp(preview_at(pts, 3.0)))
    assert cmd.omega == pytest.approx(0.3 / radius, abs=2e-3)
    assert cmd.v == pytest.approx(0.3, abs=2e-3)


def test_a_curve_tighter_than_the_dead_band_allows_is_cut_at_the_wheel_limits():
    # R 0.3 m: omega_ref 1.0 rad/s, above the 0.561 rad/s the dead band allows at vr
    cmd = make_controller('mpc').compute(inp(preview_at(arc(0.3, n=300), 0.3)))
    r, lft = wheels(cmd)
    assert 0.5 < cmd.omega <= 1.546 + 1e-9
    assert lft == pytest.approx(0.171, abs=1e-3)          # the inner wheel at the dead band


def test_constraints_hold_on_every_solution():
    rng = np.random.default_rng(3)
    paths = [straight(), arc(5.0), arc(1.0), arc(0.4, n=300)]
    ctrl = make_controller('mpc')
    for k in range(300):
        pts = paths[k % len(paths)]
        length = PathTracker(pts).length_m
        pv = preview_at(pts, rng.uniform(0.0, 0.8 * length), rng.uniform(-0.5, 0.5),
                        rng.uniform(-0.8, 0.8))
        cmd = ctrl.compute(inp(pv))
        for w in wheels(cmd):
            assert 0.171 - 1e-9 <= w <= 0.882 + 1e-9, (k, cmd)
    assert ctrl.stats.failures == 0


def test_warm_start_gives_the_cold_start_answer():
    warm = make_controller('mpc')
    tr = PathTracker(arc(3.0))
    x, y, th = 0.0, 0.2, 0.1
    for k in range(40):
        pv = tr.preview(x, y, th)
        cold = make_controller('mpc')
        cold._u_prev = None if warm._u_prev is None else warm._u_prev.copy()
        a, b = warm.compute(inp(pv)), cold.compute(inp(pv))
        assert a.v == pytest.approx(b.v, abs=1e-4) and a.omega == pytest.approx(b.omega,
                                                                                 abs=1e-4)
        x, y, th = x + a.v * math.cos(th) * 0.05, y + a.v * math.sin(th) * 0.05, \
            th + a.omega * 0.05


def test_reset_answers_exactly_as_a_fresh_one():
    pv = preview_at(arc(4.0), 2.0, 0.1, -0.2)
    fresh = make_controller('mpc').compute(inp(pv))
    used = make_controller('mpc')
    for k in range(50):
        used.compute(inp(preview_at(straight(), 1.0 + 0.05 * k, 0.2 * math.sin(0.3 * k))))
    assert used.compute(inp(pv)) != fresh                 # the previous command counts
    used.reset()
    assert used.compute(inp(pv)) == fresh


def test_without_a_path_the_reference_is_the_line_through_the_target():
    ctrl = make_controller('mpc')
    # target 1 m ahead, 0.2 m left, the line parallel to the heading: 0.2 m right of it
    e_y, e_psi, kappa = ctrl.errors(inp(None, x_e=1.0, y_e=0.2, theta_e=0.0))
    assert (e_y, e_psi) == pytest.approx((-0.2, 0.0)) and not kappa.any()
    # the line through (1, 0) at 0.3 rad to the heading: the robot is left of it
    e_y, e_psi, _ = ctrl.errors(inp(None, x_e=1.0, y_e=0.0, theta_e=0.3))
    assert (e_y, e_psi) == pytest.approx((math.sin(0.3), -0.3))
    # the same answer as a straight path 0.2 m to the robot's left
    no_path = ctrl.compute(inp(None, x_e=1.0, y_e=0.2, theta_e=0.0))
    tr = PathTracker(straight(y=0.2))
    with_path = make_controller('mpc').compute(inp(tr.preview(3.0, 0.0, 0.0)))
    assert no_path.omega > 0.01
    assert no_path.omega == pytest.approx(with_path.omega, abs=1e-6)
    assert no_path.v == pytest.approx(with_path.v, abs=1e-6)


@pytest.mark.parametrize('bad', [dict(horizon=10.5), dict(vr=0.9), dict(vr=0.15),
                                 dict(wheel_min=0.35), dict(r_w=0.0, rd_w=0.0),
                                 dict(r_v=0.0, rd_v=0.0), dict(step_s=0.0),
                                 dict(horizon=61.0)])
def test_invalid_parameters_are_refused(bad):
    ctrl = make_controller('mpc')
    before = dict(ctrl.params)
    with pytest.raises(ValueError):
        ctrl.set_params(**bad)
    assert ctrl.params == before


def test_a_parameter_change_rebuilds_the_problem():
    ctrl = make_controller('mpc')
    pv = preview_at(straight(), 5.0, 0.1)
    ctrl.compute(inp(pv))
    assert ctrl._qp.n == 20
    ctrl.set_params(horizon=30.0, q_ey=20.0)
    ctrl.compute(inp(pv))
    assert ctrl._qp.n == 30 and ctrl._plan.shape == (30, 2)
    fresh = make_controller('mpc', horizon=30.0, q_ey=20.0).compute(inp(pv))
    ctrl.reset()
    assert ctrl.compute(inp(pv)) == fresh


class _Failed:
    def __init__(self, real):
        self.real = real

    def update(self, **kw):
        self.real.update(**kw)

    def solve(self, raise_error=False):
        res = self.real.solve(raise_error=False)
        res.info.status_val = -2                          # OSQP_MAX_ITER_REACHED
        return res


def test_a_failed_solve_uses_the_plan_then_stops_with_nan():
    pv = preview_at(straight(), 5.0, 0.2)
    ctrl = make_controller('mpc')
    first = ctrl.compute(inp(pv))
    plan = ctrl._plan.copy()
    ctrl._solver = _Failed(ctrl._solver)
    # the plan's rows are step_s (0.1 s) apart, the cycles dt (0.05 s): by elapsed time,
    # the first failed cycle (0.05 s after the plan) is still row 0, the second row 1
    dt, step = inp(pv).dt, ctrl.params['step_s']
    assert dt == pytest.approx(0.05) and step == pytest.approx(0.1)
    second = ctrl.compute(inp(pv))
    assert (second.v, second.omega) == pytest.approx(ctrl.project(*plan[0]))
    third = ctrl.compute(inp(pv))
    assert (third.v, third.omega) == pytest.approx(ctrl.project(*plan[1]))
    assert ctrl.stats.failures == 2
    cycles = int(round(len(plan) * step / dt))            # 2 s of plan: 40 cycles
    for _ in range(cycles - 3):
        assert math.isfinite(ctrl.compute(inp(pv)).v)
    out = ctrl.compute(inp(pv))                           # the plan is used up
    assert math.isnan(out.v) and math.isnan(out.omega)
    assert first.v > 0.0
    other = make_controller('mpc')
    other.compute(inp(pv))                                # builds the solver
    other._solver, other._plan = _Failed(other._solver), None
    assert math.isnan(other.compute(inp(pv)).omega)      # no plan: stop at once


def test_solve_stats():
    s = SolveStats()
    assert math.isnan(s.median_s)
    for t in (1e-3, 2e-3, 3e-3):
        s.add(t)
    assert s.median_s == pytest.approx(2e-3) and s.max_s == 3e-3
    assert '3 solves' in s.summary()


def unicycle(ctrl, points, x, y, th, dt=0.05, seconds=None):
    """20 Hz, each command held for a period (exact integration of the arc)."""
    tr = PathTracker(points)
    log = []
    steps = int(round((seconds or tr.length_m / 0.3) / dt))
    for _ in range(steps):
        pv = tr.preview(x, y, th)
        if pv.remaining_m < 0.7:                          # the node's end-of-track stop
            break
        cmd = ctrl.compute(inp(pv, omega=0.0, v=0.3))
        log.append((pv.station_m, pv.cross_track_m, cmd.v, cmd.omega))
        if abs(cmd.omega) > 1e-9:
            r = cmd.v / cmd.omega
            x += r * (math.sin(th + cmd.omega * dt) - math.sin(th))
            y -= r * (math.cos(th + cmd.omega * dt) - math.cos(th))
        else:
            x, y = x + cmd.v * dt * math.cos(th), y + cmd.v * dt * math.sin(th)
        th += cmd.omega * dt
    return np.array(log)


def test_closed_loop_on_a_straight_line_converges():
    ctrl = make_controller('mpc')
    log = unicycle(ctrl, straight(16.0), 0.0, 0.3, math.radians(10.0))
    station, e, w = log[:, 0], log[:, 1], log[:, 3]
    settled = station[np.argmax(np.abs(e) < 0.02)]
    print(f'\nmpc closed loop, 16 m line from 0.3 m off and 10 deg: |e| < 2 cm from '
          f'{settled:.2f} m on, max |e| after {np.abs(e[station > 3.0]).max() * 1e3:.3f} mm, '
          f'overshoot {max(-e.min(), 0.0) * 1e3:.2f} mm, RMS d(omega) '
          f'{np.sqrt(np.mean(np.diff(w) ** 2)):.4f} rad/s, {np.sum(np.abs(w) > 1.0)} cycles '
          f'|omega| > 1, max |omega| {np.abs(w).max():.2f} rad/s; {ctrl.stats.summary()}')
    assert station[-1] > 15.0
    assert settled < 4.0
    assert np.all(np.abs(e[station > 4.0]) < 0.02)
    assert abs(e[-1]) < 0.02
    assert ctrl.stats.failures == 0
    assert ctrl.stats.median_s < 0.020


def test_one_step_of_the_linear_model_by_hand():
    # vr 0.3, step 0.1 s, kappa 0.5; from e_y 0.1, e_psi 0.05, e_s 0 with dv 0.02, dw 0.1:
    # e_y   0.1 + 0.1 (0.3 * 0.05)                          = 0.1015
    # e_psi 0.05 + 0.1 (0.1 - 0.5 * 0.02 - 0.25 * 0.3 * 0.1) = 0.05825
    # e_s   0 + 0.1 (0.02 + 0.5 * 0.3 * 0.1)                = 0.0035
    from p2p_nav_core.control.mpc import _Qp
    ctrl = make_controller('mpc', horizon=2.0)
    qp = _Qp(ctrl.params)
    kappa = np.array([0.5, 0.5])
    x1 = np.array([0.1015, 0.05825, 0.0035])
    z = np.zeros(qp.nz)
    z[0:3], z[3:6], z[qp.ui(0, 0):qp.ui(0, 0) + 2] = (0.1, 0.05, 0.0), x1, (0.02, 0.1)
    a = qp.A.copy()
    a.data = qp.vectors(np.zeros(3), kappa, np.zeros(2))[3]
    r = a @ z
    assert r[3:6] == pytest.approx(np.zeros(3), abs=1e-12)
    # the wheel rows: dv +- b/2 dw, against vr +- b/2 (0.3 * 0.5) in the bounds
    assert r[qp.nxv:qp.nxv + 2] == pytest.approx([0.02 + HB * 0.1, 0.02 - HB * 0.1])
    _, lo, hi, _ = qp.vectors(np.zeros(3), kappa, np.zeros(2))
    assert lo[qp.nxv] == pytest.approx(0.171 - (0.3 + HB * 0.15))
    assert hi[qp.nxv + 1] == pytest.approx(0.882 - (0.3 - HB * 0.15))


def test_an_unknown_error_stops_at_once_not_on_the_old_plan():
    pv = preview_at(straight(), 5.0, 0.2)
    ctrl = make_controller('mpc')
    assert math.isfinite(ctrl.compute(inp(pv)).v)          # a plan exists
    nan = ControlInput(x_e=math.nan, y_e=0.0, theta_e=0.0, v=0.3, dt=0.05)
    out = ctrl.compute(nan)
    assert math.isnan(out.v) and math.isnan(out.omega)
    assert ctrl.stats.failures == 0                        # no solve was tried
