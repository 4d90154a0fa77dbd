"""odometry_source's cycle, ROS-free (control.autopilot): the reasons it stops for, the
order of its checks, the services' failures, and a drive to the end of a line."""
from types import SimpleNamespace
import math

import numpy as np
import pytest

from p2p_nav_core.control import make_controller
from p2p_nav_core.control.autopilot import (ZERO, Autopilot, CallFailed, GpsFix, GpsVelocity,
                                            TrackDone)
from p2p_nav_core.control.path import PathTracker
from p2p_nav_core.control.pivot import PivotTurn
from p2p_nav_core.control.trajectory import PointTracker, TrackComplete
from p2p_nav_core.estimation.estimator import PoseEstimator
from p2p_nav_core.estimation.fix_gate import FixGate
from p2p_nav_core.estimation.fix_policy import FixTypePolicy
from p2p_nav_core.estimation.heading_bias import HeadingBiasEstimator
from p2p_nav_core.geo.geodesy import Float32Utm, LocalFrame

FRAME = LocalFrame(50.98, 3.78)
# reach_rs_driver's RTK fixed: status GBAS (2), (0.6 x 0.02 m)^2 approximated (type 1)
RTK = (0.000144, 0.0, 0.0, 0.0, 0.000144, 0.0, 0.0, 0.0, 0.002304)


class RecordingLog:
    """The lines the cycle logs, by level."""

    def __init__(self):
        self.lines = []

    def info(self, text):
        self.lines.append(('info', text))

    def warn(self, text):
        self.lines.append(('warn', text))

    def debug(self, text):
        self.lines.append(('debug', text))

    def warn_throttle(self, kind, period_s, text):
        self.lines.append(('throttled ' + kind, text))


def pilot(log=None, authors_axes=False, authors_pose=False, authors_omega=False):
    gate = FixGate(18.42, 1.0, 3)
    est = PoseEstimator('cv', [1e-4, 0.25, 1e-4, 0.25, 1.0, 1.0], gate, 0.05)
    return Autopilot(est, gate, make_controller('smc'), PivotTurn(), FixTypePolicy(),
                     period_s=0.05, fix_timeout_s=0.5, log=log or RecordingLog(),
                     authors_axes=authors_axes, authors_pose=authors_pose,
                     authors_omega=authors_omega)


def gps_fix(t_s, x_m=0.0, y_m=0.0, status=2, cov=RTK, receipt_s=None):
    lat, lon = FRAME.to_geodetic(x_m, y_m)
    return GpsFix(t_s, t_s if receipt_s is None else receipt_s, status, lat, lon, cov, 1)


def heading(theta=0.0, omega=0.0):
    return lambda: SimpleNamespace(angle=theta, omega=omega, std_dev_ang=0.01,
                                   std_dev_omega=0.05)


def no_point(*_):
    raise AssertionError('the point service must not be called')


def test_waits_for_the_datum_then_for_a_fix():
    p = pilot()
    assert p.cycle(0.0, None, gps_fix(0.0), True, None, heading(), no_point) == \
        (ZERO, 'waiting for map_datum')
    assert p.cycle(0.0, FRAME, None, False, None, heading(), no_point) == \
        (ZERO, 'waiting for a GPS fix')


def test_a_fix_from_the_future_resets_the_filter():
    # stamped 1 s ahead of the cycle (ROS time went back): > one period ahead
    cmd, why = pilot().cycle(10.0, FRAME, gps_fix(11.0), True, None, heading(), no_point)
    assert cmd == ZERO and why.startswith('GPS fix stamped 1.00 s in the future')


def test_a_fix_stale_by_the_next_cycle_stops_and_the_policy_sees_none():
    # 0.46 s old + one period 0.05 > 0.5 s
    p = pilot()
    cmd, why = p.cycle(10.46, FRAME, gps_fix(10.0), False, None, heading(), no_point)
    assert cmd == ZERO and why == 'GPS fix older than 0.5 s'
    assert p.policy_type == 'none'


def test_three_consistent_fixes_then_the_point_service_is_asked():
    p = pilot()
    asked = []

    def point(x, y, theta):
        asked.append((x, y, theta))
        return SimpleNamespace(x_e=1.0, y_e=0.0, theta_e=0.0)

    reasons = []
    for k in range(8):                  # a fix every other cycle, standing at (0, 0)
        t = 0.05 * k
        fix = gps_fix(0.1 * (k // 2))
        reasons.append(p.cycle(t, FRAME, fix, k % 2 == 0, None, heading(), point)[1])
    assert reasons[0] == 'waiting for 3 consistent GPS fixes in a row'    # the first: init
    assert reasons[-1] == ''
    assert asked and abs(asked[-1][0]) < 0.05 and abs(asked[-1][1]) < 0.05
    assert ('info', 'odometry_source: filter initialised at x 0.000 y 0.000 theta 0.000') \
        in p.log.lines


@pytest.mark.parametrize('authors_axes', [False, True])
def test_the_target_is_rebuilt_in_the_axes_of_the_answer(authors_axes):
    # the robot stands at (0, 0) facing east; the target is (1, 2): 1 m ahead, 2 m left.
    # The paper's eq. 1 answers (1, 2); the authors' axes (x_e right, y_e ahead) (-2, 1)
    p = pilot(authors_axes=authors_axes)
    answer = (-2.0, 1.0) if authors_axes else (1.0, 2.0)
    _trusted(p, lambda *_: SimpleNamespace(x_e=answer[0], y_e=answer[1], theta_e=0.0))
    assert p.target == pytest.approx((1.0, 2.0), abs=0.05)


@pytest.mark.parametrize('grid', [False, True])
def test_the_authors_pose_is_the_last_fix_on_their_grid_and_the_imu_yaw(grid):
    # The robot stands at (0.1, 0.2) m of FRAME: UTM 31N easting ~554.7 km, northing
    # ~5647.9 km, where single precision steps by 2^-4 = 0.0625 m and 2^-1 = 0.5 m. Then a
    # fix 0.3 m east, 25 sigma off, which the gate rejects: the estimate stays, the
    # authors' pose (no gate, the last fix) takes it.
    p = pilot(authors_pose=grid)
    asked = []

    def point(x, y, theta):
        asked.append((x, y, theta))
        return SimpleNamespace(x_e=1.0, y_e=0.0, theta_e=0.0)

    for k in range(8):
        p.cycle(0.05 * k, FRAME, gps_fix(0.1 * (k // 2), 0.1, 0.2), k % 2 == 0, None,
                heading(0.01), point)
    p.cycle(0.4, FRAME, gps_fix(0.4, 0.4, 0.2), True, None, heading(0.01), point)
    x, y, theta = asked[-1]
    grid_of = Float32Utm(FRAME)
    e, n = grid_of.utm(x, y)
    on_grid = float(np.float32(e)) == pytest.approx(e, abs=1e-6) and \
        float(np.float32(n)) == pytest.approx(n, abs=1e-6)
    assert on_grid is grid
    if grid:
        assert (x, y) == pytest.approx(grid_of.round(0.4, 0.2), abs=1e-9)
        assert theta == 0.01                                # the IMU's yaw itself
    else:
        assert (x, y) == pytest.approx((0.1, 0.2), abs=0.03)  # the estimate
    # the target is rebuilt from the pose asked with
    assert p.target == pytest.approx((x + math.cos(theta), y + math.sin(theta)), abs=1e-9)


@pytest.mark.parametrize('authors_omega', [False, True])
def test_the_authors_omega_reaches_only_the_controller(authors_omega):
    # Their imu_driver answered omega with the gyro's y axis, a level robot's pitch rate:
    # the controller sees 0 instead of the gyro's 0.3 rad/s, the filter still fuses 0.3
    p = pilot(authors_omega=authors_omega)
    seen = []
    compute = p.controller.compute
    p.controller.compute = lambda inp: seen.append(inp.omega) or compute(inp)
    pivot_saw = []
    update = p.pivot.update
    p.pivot.update = lambda theta_e, now_s, omega: pivot_saw.append(omega) or \
        update(theta_e, now_s, omega)
    for k in range(8):
        p.cycle(0.05 * k, FRAME, gps_fix(0.1 * (k // 2)), k % 2 == 0, None,
                heading(omega=0.3), lambda *_: SimpleNamespace(x_e=1.0, y_e=0.0, theta_e=0.0))
    assert seen and seen == [0.0 if authors_omega else 0.3] * len(seen)
    assert pivot_saw and set(pivot_saw) == {0.3}         # the turn in place: the gyro
    assert p.estimator.x[5] > 0.2                       # the yaw rate, in the filter


def test_the_authors_grid_follows_a_new_map_frame():
    p = pilot(authors_pose=True)
    other = LocalFrame(50.99, 3.79)
    assert p._float32_grid(FRAME) is p._float32_grid(FRAME)
    assert p._float32_grid(other).origin_m == Float32Utm(other).origin_m


def _trusted(p, point):
    for k in range(8):
        p.cycle(0.05 * k, FRAME, gps_fix(0.1 * (k // 2)), k % 2 == 0, None, heading(), point)
    return 0.4


def test_an_angle_failure_stops_and_names_it():
    p = pilot()
    t = _trusted(p, lambda *_: SimpleNamespace(x_e=1.0, y_e=0.0, theta_e=0.0))

    def broken():
        raise CallFailed('Angle: timed out after 0.10 s')

    cmd, why = p.cycle(t, FRAME, gps_fix(0.4), True, None, broken, no_point)
    assert cmd == ZERO and why == 'Angle service failed: Angle: timed out after 0.10 s'


def test_the_end_of_the_track_and_a_point_failure():
    p = pilot()
    t = _trusted(p, lambda *_: SimpleNamespace(x_e=1.0, y_e=0.0, theta_e=0.0))

    def done(*_):
        raise TrackDone()

    def broken(*_):
        raise CallFailed('point: connection refused')

    assert p.cycle(t, FRAME, gps_fix(0.4), True, None, heading(), done) == \
        (ZERO, 'track complete')
    assert p.cycle(t + 0.05, FRAME, gps_fix(0.4), False, None, heading(), broken) == \
        (ZERO, 'point service failed: point: connection refused')


def test_held_by_a_stop_or_at_the_end_before_asking_for_a_point():
    p = pilot()
    t = _trusted(p, lambda *_: SimpleNamespace(x_e=1.0, y_e=0.0, theta_e=0.0))
    assert p.cycle(t, FRAME, gps_fix(0.4), True, None, heading(), no_point,
                   stopped='stop_topic is true') == (ZERO, 'stop_topic is true')
    assert p.cycle(t + 0.05, FRAME, gps_fix(0.4), False, None, heading(), no_point,
                   complete=True) == (ZERO, 'track complete')


def test_a_non_finite_velocity_is_ignored_with_a_throttled_warning():
    p = pilot()
    vel = GpsVelocity(0.0, 0.0, math.nan, 0.0)
    p.cycle(0.0, FRAME, gps_fix(0.0), True, vel, heading(), no_point)
    assert ('throttled non-finite vel', 'odometry_source: ignoring non-finite vel') \
        in p.log.lines


def test_the_receivers_float_status_slows_the_robot():
    # the fix shows RTK fixed by its covariance, gnss_status says float: the stricter
    p = pilot()
    point = lambda *_: SimpleNamespace(x_e=1.0, y_e=0.0, theta_e=0.0)   # noqa: E731
    t = _trusted(p, point)
    cmd, why = p.cycle(t, FRAME, gps_fix(0.4), True, None, heading(), point,
                       gnss=('rtk_float', t))
    assert p.policy_type == 'rtk_float'
    assert why == '' and 0.0 < cmd[0] <= 0.2 + 1e-9        # the float speed cap


def test_drives_a_line_to_its_end():
    """The whole cycle with point_creator's tracker and a unicycle that does what it is
    told: it reaches the end of a 4 m line (the authors' 18 mm point spacing)."""
    xy = [(0.018 * i, 0.0) for i in range(223)]     # 0 .. 3.996 m
    tracker = PointTracker(xy, 30, 0.5, 100, end_tolerance_m=0.05)   # as point_creator
    p = pilot()
    p.path = PathTracker(xy, stops_xy=[xy[-1]])
    p.stops = [(xy[-1][0], 0.0, 1.0, 0.0)]

    def point(x, y, theta):
        try:
            return tracker.update(x, y, theta)
        except TrackComplete:
            raise TrackDone() from None

    x, y, th, why, fix = 0.0, 0.05, 0.0, '', None
    for k in range(1200):
        t = 0.05 * k
        new = k % 2 == 0                # a fix at 10 Hz, the cycle at 20 Hz
        if new:
            fix = gps_fix(t, x, y)
        cmd, why = p.cycle(t, FRAME, fix, new, None, heading(th, 0.0), point)
        if why == 'track complete':
            break
        if why:
            p.reset()
        p.estimator.set_command(t, cmd)
        x += cmd[0] * math.cos(th) * 0.05
        y += cmd[0] * math.sin(th) * 0.05
        th += cmd[1] * 0.05
    assert why == 'track complete'
    assert x == pytest.approx(xy[-1][0], abs=0.15) and abs(y) < 0.05


def test_a_stalled_turn_in_place_ramps_and_says_so():
    # the target 86 deg to the left; the gyro shows no rotation: after STALL_S the rate
    # rises above pivot_omega_radps, with a (throttled) warning naming the stall
    p = pilot()
    ahead = lambda *_: SimpleNamespace(x_e=0.0, y_e=1.0, theta_e=1.5)     # noqa: E731
    t = _trusted(p, ahead)
    cmds = []
    for k in range(40):
        t = 0.4 + 0.05 * k
        cmds.append(p.cycle(t, FRAME, gps_fix(0.4 + 0.1 * (k // 2)), k % 2 == 0, None,
                            heading(0.0, 0.0), ahead))
    assert cmds[0] == ((0.0, 1.0), '')
    (v, omega), why = cmds[-1]
    assert why == '' and v == 0.0 and 1.2 < omega <= 2.0
    warned = [text for level, text in p.log.lines if level == 'throttled pivot stalled']
    assert warned and 'raising its rate up to 2 rad/s' in warned[0]


@pytest.mark.parametrize('resume_pivot', [True, False])
def test_a_stop_while_the_target_leaves_a_corner_still_turns_in_place(resume_pivot):
    """A corner of 50 deg (below pivot_enter_rad 57): the target's leaving it arms the turn
    in place. A fault stop (the node's reset with resume_pivot) while the robot coasts past
    the corner's end line, so that the target is on the next leg when it may move again,
    keeps that corner: the turn is still made in place. After teleop (resume_pivot False)
    the robot may be anywhere: no corner is kept, and the controller drives."""
    corner, turn = (1.0, 0.0), math.radians(50.0)
    end = (corner[0] + 2.0 * math.cos(turn), 2.0 * math.sin(turn))
    p = pilot()
    p.stops = [(corner[0], corner[1], 1.0, 0.0),
               (end[0], end[1], math.cos(turn), math.sin(turn))]
    target = [corner]

    def point(x, y, theta):
        c, s = math.cos(theta), math.sin(theta)
        dx, dy = target[0][0] - x, target[0][1] - y
        return SimpleNamespace(x_e=c * dx + s * dy, y_e=-s * dx + c * dy,
                               theta_e=math.atan2(dy, dx) - theta)

    t = _trusted(p, point)
    assert p._last_corner == corner
    p.reset(resume_pivot=resume_pivot)          # a cycle that commanded zero for a reason
    assert (p._last_corner == corner) == resume_pivot
    target[0] = (corner[0] + 1.0 * math.cos(turn), 1.0 * math.sin(turn))   # the next leg
    (v, omega), why = p.cycle(t, FRAME, gps_fix(0.4), True, None, heading(), point)
    assert why == ''
    if resume_pivot:
        assert v == 0.0 and omega > 0.0         # in place, to the left
    else:
        assert v > 0.0                          # the controller takes the 50 deg


def test_a_gps_jump_the_filter_restarts_on_does_not_become_heading_bias():
    """The heading bias learns from chords between fixes; a rejected fix ends them.

    The robot drives east at 0.3 m/s, the IMU without bias. The GPS solution then jumps
    25 cm north and stays there: the gate rejects two fixes, then the filter takes the
    jump. A chord from a fix before the jump to one after it read the jump as a heading
    error of up to 2.5 deg (and steered the robot off the line by it, decaying over the
    estimator's 20 s); after the rejection the chords start again."""
    gate = FixGate(18.42, 1.0, 3)
    est = PoseEstimator('cv', [1e-4, 0.25, 1e-4, 0.25, 1.0, 1.0], gate, 0.05)
    bias = HeadingBiasEstimator()
    p = Autopilot(est, gate, make_controller('smc'), PivotTurn(), FixTypePolicy(),
                  heading_bias=bias, period_s=0.05, fix_timeout_s=0.5, log=RecordingLog())
    ahead = lambda *_: SimpleNamespace(x_e=1.0, y_e=0.0, theta_e=0.0)     # noqa: E731
    reasons, worst_deg = [], 0.0
    for k in range(800):                        # 40 s of 20 Hz cycles, fixes at 10 Hz
        t = 0.05 * k
        t_fix = 0.1 * (k // 2)
        north = 0.25 if t_fix >= 20.0 else 0.0
        cmd, why = p.cycle(t, FRAME, gps_fix(t_fix, 0.3 * t_fix, north), k % 2 == 0, None,
                           heading(0.0, 0.0), ahead)
        reasons.append(why)
        if t >= 20.0:
            worst_deg = max(worst_deg, abs(math.degrees(bias.bias_rad)))
    assert gate.rejected_total >= 1 and set(reasons[-700:]) == {''}      # it drove on
    assert bias.updates > 0 and worst_deg < 0.5


@pytest.mark.parametrize('reverse_mps, stand_s', [(0.5, 0.0), (0.5, 1.0), (1.0, 2.0)])
def test_teleop_driving_backwards_is_no_wrong_imu(reverse_mps, stand_s):
    """Teleop backs the robot up, then hands back: no chord may span the reversing, or the
    chords from those fixes to the ones after (standing, then driving on) read the heading
    180 deg off for 3 s and more, and the robot was stopped for a wrong yaw_offset_rad (a
    reviewer: runs of 3.1-5.1 s). The pilot's heading bias is fed as cycle() feeds it, and
    each teleop cycle resets the pilot as odometry_source does (resume_pivot=False)."""
    p = pilot()
    p.heading_bias = est = HeadingBiasEstimator()
    x, t, dt = 0.0, 0.0, 0.02
    teleop_end = 20.0 + 4.0
    worst = 0.0
    for duration, v, teleop in ((20.0, 0.3, False), (4.0, -reverse_mps, True),
                                (stand_s, 0.0, False), (15.0, 0.3, False)):
        for _ in range(int(round(duration / dt))):
            t += dt
            x += v * dt
            est.add_heading(t, 0.0)
            if round(t / dt) % 5 == 0:                      # a fix per 0.1 s
                est.add_fix(t, x, 0.0, 0.02)
                if teleop:
                    p.reset(resume_pivot=False)
                elif t > teleop_end:
                    assert p._heading_wrong() == '', t
                    if est.disagreement is not None:
                        worst = max(worst, est.disagreement.duration_s)
    assert worst < 1.0
