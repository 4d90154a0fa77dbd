"""The authors' point_creator algorithm (p2p_nav_core.control.trajectory), hand-worked values."""
import math

import numpy as np
import pytest

from p2p_nav_core.control.trajectory import (PointTracker, TrackComplete, authors_axes,
                                             nearest_ahead, tracking_errors)

LINE = [(float(i), 0.0) for i in range(5)]        # (0,0), (1,0), ..., (4,0)


def test_eq1_robot_facing_north():
    # robot (0, 0), theta = pi/2, target (1, 2): dX = 1, dY = 2
    # x_e =  cos(pi/2)*1 + sin(pi/2)*2 = 0 + 2 = 2     (2 m ahead)
    # y_e = -sin(pi/2)*1 + cos(pi/2)*2 = -1 + 0 = -1   (1 m to the right)
    # theta_e: bearing to (1, 2) = atan2(2, 1) = 1.10715; minus pi/2 = -0.46365
    e = tracking_errors(0.0, 0.0, math.pi / 2, (1.0, 2.0), (1.0, 2.0))
    assert e.x_e == pytest.approx(2.0, abs=1e-12)
    assert e.y_e == pytest.approx(-1.0, abs=1e-12)
    assert e.theta_e == pytest.approx(math.atan2(2, 1) - math.pi / 2, abs=1e-12)
    assert e.theta_e == pytest.approx(-0.463648, abs=1e-6)


def test_eq1_diagonal():
    # robot (1, 1), theta = pi/4, target (2, 2): dX = dY = 1
    # x_e = (sqrt2/2)*1 + (sqrt2/2)*1 = sqrt2; y_e = -(sqrt2/2) + (sqrt2/2) = 0
    # look-ahead (1, 3): bearing atan2(2, 0) = pi/2 -> theta_e = pi/2 - pi/4 = pi/4
    e = tracking_errors(1.0, 1.0, math.pi / 4, (2.0, 2.0), (1.0, 3.0))
    assert e == pytest.approx((math.sqrt(2), 0.0, math.pi / 4), abs=1e-12)


def test_first_call_target_and_lookahead():
    t = PointTracker(LINE, arrlength=3, d_switch=0.5, d_e_switch=100)
    # robot (-1, 1) facing east: target (0, 0): dX = 1, dY = -1 -> x_e = 1, y_e = -1;
    # window = points 0..2, look-ahead (2, 0): bearing atan2(-1, 3) = -0.32175
    e = t.update(-1.0, 1.0, 0.0)
    assert e == pytest.approx((1.0, -1.0, math.atan2(-1, 3)), abs=1e-12)
    assert t.index == 0 and t.target == (0.0, 0.0)
    assert t.lookahead_index == 2 and t.lookahead == (2.0, 0.0)
    assert len(t.window) == 3
    assert not t.complete


def test_advances_within_d_switch():
    t = PointTracker(LINE, arrlength=3, d_switch=0.5)
    assert t.update(-1.0, 0.0, 0.0).x_e == pytest.approx(1.0)
    # robot (0.3, 0): 0.3 m from (0, 0) < 0.5 -> target (1, 0), 0.7 m ahead;
    # window 1..3, look-ahead (3, 0) straight ahead -> theta_e = 0
    e = t.update(0.3, 0.0, 0.0)
    assert t.index == 1 and t.target == (1.0, 0.0) and t.lookahead == (3.0, 0.0)
    assert e == pytest.approx((0.7, 0.0, 0.0), abs=1e-12)
    # robot (0.5, 0) is exactly 0.5 m from the target (1, 0): not "within" (d < d_switch)
    e = t.update(0.5, 0.0, 0.0)
    assert t.index == 1 and e.x_e == pytest.approx(0.5)


def test_skips_every_point_inside_the_circle():
    pts = [(0.2 * i, 0.0) for i in range(11)]     # 0, 0.2, ..., 2.0
    t = PointTracker(pts, arrlength=4, d_switch=0.5)
    # robot at (0, 0): points 0 (0 m), 1 (0.2 m), 2 (0.4 m) are inside 0.5 m -> target 3 (0.6 m)
    e = t.update(0.0, 0.0, 0.0)
    assert t.index == 3
    assert e.x_e == pytest.approx(0.6)
    assert t.lookahead_index == 6


def test_the_authors_rule_drops_one_point_per_call():
    pts = [(0.2 * i, 0.0) for i in range(11)]     # 0, 0.2, ..., 2.0
    t = PointTracker(pts, arrlength=4, d_switch=0.5, max_advance_per_call=1)
    # robot at (0, 0): points 0, 1, 2 are inside 0.5 m; one is dropped per call, so the
    # target is point 1 (0.2 m ahead, inside the circle), then 2, then 3 (0.6 m) and stays
    e = t.update(0.0, 0.0, 0.0)
    assert t.index == 1 and e.x_e == pytest.approx(0.2)
    assert t.lookahead_index == 4
    t.update(0.0, 0.0, 0.0)
    assert t.index == 2
    e = t.update(0.0, 0.0, 0.0)
    assert t.index == 3 and e.x_e == pytest.approx(0.6)
    t.update(0.0, 0.0, 0.0)
    assert t.index == 3


def test_one_point_per_call_paces_the_target():
    # a robot that drives 3 cm per call along 2 cm spacing outruns a target dropped one
    # point per call: after 30 calls the target has moved 30 points (0.6 m) and the robot
    # 0.9 m, so it is 0.3 m past it (x_e < 0 slows the SMC down); without the limit the
    # target stays d_switch ahead
    pts = [(0.02 * i, 0.0) for i in range(301)]
    paced = PointTracker(pts, arrlength=30, d_switch=0.5, max_advance_per_call=1)
    free = PointTracker(pts, arrlength=30, d_switch=0.5)
    for k in range(1, 31):
        x = 0.03 * k
        e_paced = paced.update(x, 0.0, 0.0)
        e_free = free.update(x, 0.0, 0.0)
    assert paced.index == 30 and e_paced.x_e == pytest.approx(0.6 - 0.9)
    assert e_free.x_e == pytest.approx(0.5, abs=0.02)
    # once it is d_switch past, the target is left behind for good (the authors' rule has
    # no way back but the stagnation count): at call k the gap is 0.03 k - 0.02 (k - 1)
    # = 0.01 k + 0.02 m, which reaches 0.5 m at k = 48
    for k in range(31, 51):
        paced.update(0.03 * k, 0.0, 0.0)
    left_at = paced.index
    assert left_at in (47, 48)
    for k in range(51, 61):
        paced.update(0.03 * k, 0.0, 0.0)
    assert paced.index == left_at


def test_the_authors_axes_swap_x_e_and_y_e():
    # robot (0, 0) facing north (ENU pi/2), target (1, 2): the paper's eq. 1 gives x_e 2
    # (ahead) and y_e -1 (1 m to the right). The authors' point_creator rotated by their
    # north-based yaw, 0 here: x_e = dX = 1 (the target's offset to the right) and
    # y_e = dY = 2 (ahead); theta_e is the same in both
    paper = tracking_errors(0.0, 0.0, math.pi / 2, (1.0, 2.0), (1.0, 2.0))
    theirs = authors_axes(paper)
    assert theirs == pytest.approx((1.0, 2.0, paper.theta_e), abs=1e-12)
    t = PointTracker(LINE, arrlength=3, d_switch=0.5, authors_axes=True)
    # robot (-1, 1) facing east, target (0, 0): paper (1, -1); theirs (1, 1): the target
    # 1 m to the right, 1 m ahead
    assert t.update(-1.0, 1.0, 0.0) == pytest.approx((1.0, 1.0, math.atan2(-1, 3)),
                                                     abs=1e-12)


def test_advances_after_d_e_switch_unchanged_calls():
    t = PointTracker(LINE, arrlength=2, d_switch=0.5, d_e_switch=3)
    # robot parked at (-5, 0): distance to (0, 0) is 5 m every call.
    # call 1 sets the reference distance; calls 2, 3, 4 are unchanged (1, 2, 3):
    # the 3rd unchanged call advances -> target (1, 0), x_e = 6.
    for n in range(3):
        assert t.update(-5.0, 0.0, 0.0).x_e == pytest.approx(5.0)
        assert t.stagnant_calls == n
    assert t.update(-5.0, 0.0, 0.0).x_e == pytest.approx(6.0)
    assert t.index == 1 and t.stagnant_calls == 0
    # the counter restarted, and the advancing call gave the reference distance to (1, 0):
    # two more unchanged calls stay on (1, 0), the 3rd unchanged call advances to (2, 0)
    for _ in range(2):
        assert t.update(-5.0, 0.0, 0.0).x_e == pytest.approx(6.0)
    assert t.update(-5.0, 0.0, 0.0).x_e == pytest.approx(7.0)


def test_stagnation_tolerance_is_1mm():
    t = PointTracker(LINE, arrlength=2, d_switch=0.5, d_e_switch=3)
    # moving 0.5 mm per call counts as "not changed" -> advances on the 4th call
    xs = [-5.0, -5.0005, -5.0, -5.0005]
    for x in xs[:3]:
        t.update(x, 0.0, 0.0)
    t.update(xs[3], 0.0, 0.0)
    assert t.index == 1
    # moving 1 cm per call is progress -> never advances
    t = PointTracker(LINE, arrlength=2, d_switch=0.5, d_e_switch=3)
    for k in range(20):
        t.update(-5.0 + 0.01 * (k % 2), 0.0, 0.0)
    assert t.index == 0 and t.stagnant_calls == 0


def test_stagnation_never_drops_the_last_point():
    t = PointTracker([(0.0, 0.0), (1.0, 0.0)], arrlength=30, d_switch=0.5, d_e_switch=2)
    for _ in range(3):
        t.update(-5.0, 0.0, 0.0)
    assert t.index == 1          # advanced once to the last point
    for _ in range(50):
        e = t.update(-5.0, 0.0, 0.0)
    assert t.index == 1 and not t.complete
    assert e.x_e == pytest.approx(6.0)


def test_window_shrinks_near_the_end():
    # driving along the points: each call is on a point, so that point is dropped;
    # from (3, 0) the target is (4, 0) and the window holds (4, 0) alone
    t2 = PointTracker(LINE, arrlength=3, d_switch=0.5)
    for x in (0.0, 1.0, 2.0, 3.0):
        t2.update(x, 0.0, 0.0)
    assert t2.index == 4 and t2.lookahead_index == 4 and len(t2.window) == 1
    # robot at (3, 1) facing east: target = look-ahead = (4, 0): dX = 1, dY = -1
    # x_e = 1, y_e = -1, theta_e = atan2(-1, 1) = -pi/4
    assert t2.update(3.0, 1.0, 0.0) == pytest.approx((1.0, -1.0, -math.pi / 4), abs=1e-12)


def test_completion_at_the_last_point():
    t = PointTracker(LINE, arrlength=3, d_switch=0.5)
    for x in (0.0, 1.0, 2.0, 3.0):
        t.update(x, 0.0, 0.0)
    assert t.index == 4 and not t.complete
    with pytest.raises(TrackComplete):
        t.update(3.8, 0.0, 0.0)                  # 0.2 m from (4, 0)
    assert t.complete
    assert t.target == (4.0, 0.0)
    # stays complete, whatever the pose
    with pytest.raises(TrackComplete):
        t.update(-10.0, 0.0, 0.0)
    t.reset()
    assert not t.complete and t.index == 0
    assert t.update(-1.0, 0.0, 0.0).x_e == pytest.approx(1.0)


def test_completion_in_one_call_through_a_short_track():
    # both points within 0.5 m of (0.1, 0): skips (0, 0), then the last point completes
    t = PointTracker([(0.0, 0.0), (0.2, 0.0)], d_switch=0.5)
    with pytest.raises(TrackComplete):
        t.update(0.1, 0.0, 0.0)
    assert t.complete


@pytest.mark.parametrize('theta, look, expected', [
    # bearing -3pi/4 (to (-1, -1)) minus 3pi/4 = -3pi/2 -> +pi/2
    (3 * math.pi / 4, (-1.0, -1.0), math.pi / 2),
    # bearing 3pi/4 (to (-1, 1)) minus -3pi/4 = 3pi/2 -> -pi/2
    (-3 * math.pi / 4, (-1.0, 1.0), -math.pi / 2),
    # bearing -pi/2 minus pi/2 = -pi -> +pi (the interval is (-pi, pi])
    (math.pi / 2, (0.0, -1.0), math.pi),
    # bearing pi (to (-1, 0)) minus 0 = pi
    (0.0, (-1.0, 0.0), math.pi),
])
def test_theta_e_wraps(theta, look, expected):
    t = PointTracker([look, (look[0] * 2, look[1] * 2)], arrlength=1, d_switch=0.5)
    e = t.update(0.0, 0.0, theta)
    assert t.lookahead == look
    assert e.theta_e == pytest.approx(expected, abs=1e-12)
    assert -math.pi < e.theta_e <= math.pi


def test_non_finite_pose_is_refused_without_changing_state():
    t = PointTracker(LINE, arrlength=3, d_switch=0.5, d_e_switch=2)
    t.update(-5.0, 0.0, 0.0)
    for bad in ((float('nan'), 0.0, 0.0), (0.0, float('inf'), 0.0), (0.0, 0.0, float('nan'))):
        with pytest.raises(ValueError, match='finite'):
            t.update(*bad)
    assert t.index == 0 and t.stagnant_calls == 0


@pytest.mark.parametrize('kwargs', [
    {'arrlength': 0}, {'arrlength': 2.5}, {'d_switch': 0.0}, {'d_switch': float('nan')},
    {'d_e_switch': 0}, {'d_e_tol_m': -1.0}, {'max_advance_per_call': -1},
    {'max_advance_per_call': 1.5}, {'max_advance_per_call': True},
])
def test_parameter_validation(kwargs):
    with pytest.raises(ValueError):
        PointTracker(LINE, **kwargs)


def test_points_validation():
    with pytest.raises(ValueError):
        PointTracker(np.zeros((0, 2)))
    with pytest.raises(ValueError):
        PointTracker([(0.0, float('nan'))])


def test_end_tolerance_ends_at_the_line_across_the_last_point():
    # points every 0.1 m east to x = 2.0; d_switch 0.5, end tolerance 0.03 m
    pts = [(0.1 * i, 0.0) for i in range(21)]
    t = PointTracker(pts, arrlength=5, d_switch=0.5, end_tolerance_m=0.03)
    for x in np.arange(0.0, 1.55, 0.05):
        t.update(x, 0.0, 0.0)
    e = t.update(1.6, 0.0, 0.0)                 # 0.4 m short: within d_switch, not done
    assert t.index == 20 and not t.complete
    assert e.x_e == pytest.approx(0.4) and e.theta_e == pytest.approx(0.0)
    # close to the end, 2 cm to the left: the heading error aims along the track, not at
    # the point (atan(0.02 / 0.05) = 22 deg would be the bearing error)
    e = t.update(1.95, 0.02, 0.0)
    assert abs(e.theta_e) < math.radians(3.0)
    assert t.remaining_m(1.95, 0.02) == pytest.approx(0.05)
    with pytest.raises(TrackComplete, match='end_tolerance_m'):
        t.update(1.975, 0.02, 0.0)               # 0.025 m before it: reached
    assert t.complete


def test_end_tolerance_past_the_end_or_off_to_the_side_completes():
    pts = [(0.0, 0.0), (0.0, 1.0), (0.0, 2.0)]  # north
    t = PointTracker(pts, arrlength=3, d_switch=0.5, end_tolerance_m=0.0)
    for y in (0.0, 0.4, 0.8, 1.2, 1.6):
        t.update(0.0, y, math.pi / 2)
    assert t.index == 2
    with pytest.raises(TrackComplete):
        t.update(0.3, 2.01, math.pi / 2)        # 0.3 m to the side, 1 cm past the line
    with pytest.raises(ValueError, match='end_tolerance_m'):
        PointTracker(pts, end_tolerance_m=-0.1)
    # a one-point track keeps the d_switch rule
    one = PointTracker([(0.0, 0.0)], d_switch=0.5, end_tolerance_m=0.03)
    with pytest.raises(TrackComplete, match='d_switch'):
        one.update(0.4, 0.0, 0.0)


# --- start anywhere: nearest_ahead / lock_on -----------------------------------------
# A U: out east along y = 0 (points 0-4), up the east side (5: (4, 1)), back west along
# y = 2 (points 6-10). The chord (0.2 m) is shorter than every segment (1 m), so a point's
# track direction is that of the segment leaving it: 0-3 east, 4-5 north, 6-9 west, and
# the last point (10) keeps the way in, west.
U = ([(float(i), 0.0) for i in range(5)] + [(4.0, 1.0)]
     + [(float(4 - i), 2.0) for i in range(5)])


def test_lock_on_mid_line_starts_ahead_not_at_point_0():
    # robot (2.3, 0.1) facing east: nearest point 2 (hypot(0.3, 0.1) = 0.316 m) lies
    # behind it ((2, 0) - (2.3, 0.1) = (-0.3, -0.1), dot east = -0.3 < 0) -> start at 3
    lock = nearest_ahead(LINE, 2.3, 0.1, 0.0)
    assert (lock.index, lock.nearest, lock.behind) == (3, 2, True)
    assert lock.distance_m == pytest.approx(math.hypot(0.3, 0.1))
    assert lock.heading_diff_rad == pytest.approx(0.0) and lock.candidates == 5
    t = PointTracker(LINE, arrlength=3, d_switch=0.5)
    assert t.lock_on(2.3, 0.1, 0.0) == lock
    # target (3, 0), 0.707 m away (>= d_switch): x_e = 0.7, y_e = -0.1; look-ahead (4, 0):
    # bearing atan2(-0.1, 1.7)
    e = t.update(2.3, 0.1, 0.0)
    assert t.index == 3
    assert e == pytest.approx((0.7, -0.1, math.atan2(-0.1, 1.7)), abs=1e-12)


def test_lock_on_point_ahead_is_kept_and_d_switch_skips_near_points():
    # robot (1.8, 0) facing east: nearest point 2 (0.2 m) is ahead (dot = +0.2) -> start 2;
    # the first update skips it (0.2 m < d_switch 0.5): target 3, 1.2 m ahead
    t = PointTracker(LINE, arrlength=3, d_switch=0.5)
    lock = t.lock_on(1.8, 0.0, 0.0)
    assert (lock.index, lock.nearest, lock.behind) == (2, 2, False)
    assert t.update(1.8, 0.0, 0.0).x_e == pytest.approx(1.2) and t.index == 3


def test_lock_on_heading_limit_is_90_degrees():
    # the line runs east: 68.8 deg (1.2 rad) off is still "ahead", 97.4 deg (1.7 rad) not;
    # facing west no point is a candidate: None, and the tracker stays on point 0
    assert nearest_ahead(LINE, 2.3, 0.1, 1.2).heading_diff_rad == pytest.approx(-1.2)
    assert nearest_ahead(LINE, 2.3, 0.1, 1.7) is None
    t = PointTracker(LINE)
    assert t.lock_on(2.3, 0.1, math.pi) is None and t.index == 0
    # a tighter limit (0.5 rad) refuses the 1.2 rad robot
    assert nearest_ahead(LINE, 2.3, 0.1, 1.2, max_heading_diff_rad=0.5) is None


def test_lock_on_u_track_picks_the_leg_of_the_heading():
    # robot (2.2, 0.9): 0.922 m from (2, 0) on the outward leg, 1.118 m from (2, 2) on the
    # return leg. Facing west (pi): the outward leg (east, 180 deg off) is no candidate;
    # candidates 4 and 5 ((4, 0), (4, 1), heading north: 90 deg off, 1.99 and 1.80 m) and
    # 6-10 (west); nearest (2, 2) = point 8, ahead ((-0.2, 1.1) dot west = +0.2) -> start 8
    lock = nearest_ahead(U, 2.2, 0.9, math.pi)
    assert (lock.index, lock.nearest, lock.behind, lock.candidates) == (8, 8, False, 7)
    assert lock.distance_m == pytest.approx(math.hypot(0.2, 1.1))
    t = PointTracker(U, arrlength=2, d_switch=0.5)
    t.lock_on(2.2, 0.9, math.pi)
    # target (2, 2): dX = -0.2, dY = 1.1; theta = pi: x_e = 0.2 (ahead), y_e = -1.1 (the
    # return leg is on the right of a robot facing west)
    e = t.update(2.2, 0.9, math.pi)
    assert t.index == 8
    assert (e.x_e, e.y_e) == pytest.approx((0.2, -1.1), abs=1e-12)
    # facing east it takes the outward leg: nearest (2, 0) is behind (dot east = -0.2) -> 3
    # (points 4 and 5, heading north, are 90 deg off: candidates too, but farther)
    lock = nearest_ahead(U, 2.2, 0.9, 0.0)
    assert (lock.index, lock.nearest, lock.behind, lock.candidates) == (3, 2, True, 6)


def test_lock_on_past_the_end_completes_at_once():
    # robot (4.3, 0) facing east: the last point is no candidate while others are (a
    # closed loop); the nearest, (3, 0), is behind: start at the last point; 0.3 m <
    # d_switch completes the track
    t = PointTracker(LINE, d_switch=0.5)
    lock = t.lock_on(4.3, 0.0, 0.0)
    assert (lock.index, lock.nearest, lock.behind) == (4, 3, True)
    with pytest.raises(TrackComplete):
        t.update(4.3, 0.0, 0.0)


def test_lock_on_refuses_a_non_finite_pose():
    with pytest.raises(ValueError, match='finite'):
        nearest_ahead(LINE, float('nan'), 0.0, 0.0)


def test_set_points_keeps_the_target_index():
    t = PointTracker(LINE, arrlength=3, d_switch=0.5)
    t.update(0.3, 0.0, 0.0)                 # 0.3 m from (0, 0) < d_switch: target (1, 0)
    assert t.index == 1
    # the line shifted 0.1 m north: the target is the same point, moved: (1, 0.1);
    # robot (0.3, 0) facing east: x_e = 0.7, y_e = +0.1 (left)
    t.set_points([(x, y + 0.1) for x, y in LINE])
    assert t.index == 1 and t.target == pytest.approx((1.0, 0.1))
    e = t.update(0.3, 0.0, 0.0)
    assert t.index == 1 and (e.x_e, e.y_e) == pytest.approx((0.7, 0.1), abs=1e-12)
    with pytest.raises(ValueError, match='shape'):
        t.set_points(LINE[:-1])


def test_end_line_over_a_chord_not_a_noisy_last_segment():
    # a dense taught line east (2 cm steps) whose last point wiggles 3 cm north: the end
    # line stays across the track (the chord is 0.2 m), and a repeated last point is fine
    pts = [(0.02 * i, 0.0) for i in range(101)]
    pts[-1] = (2.0, 0.03)
    t = PointTracker(pts, d_switch=0.5, end_tolerance_m=0.05)
    assert t.remaining_m(1.9, 0.0) == pytest.approx(0.1, abs=0.01)
    rep = PointTracker([(0.02 * i, 0.0) for i in range(101)] + [(2.0, 0.0)],
                       d_switch=0.5, end_tolerance_m=0.05)
    assert rep.remaining_m(1.9, 0.0) == pytest.approx(0.1)


def test_a_stall_within_d_switch_of_the_end_completes():
    # the robot stops 0.2 m short of the end line (a speed cap in the dead band): after
    # d_e_switch calls without progress the track is complete, not stuck for ever
    pts = [(0.1 * i, 0.0) for i in range(21)]
    t = PointTracker(pts, arrlength=5, d_switch=0.5, d_e_switch=5, end_tolerance_m=0.05)
    for x in np.arange(0.0, 1.8, 0.05):
        t.update(x, 0.0, 0.0)
    for _ in range(5):
        t.update(1.8, 0.0, 0.0)
    with pytest.raises(TrackComplete, match='stalled'):
        t.update(1.8, 0.0, 0.0)


def test_lock_on_a_closed_loop_at_its_start_does_not_end_it():
    # 100 points on a circle of radius 5 m, CCW; the last point is 0.31 m before the first;
    # a robot 1 cm before the start, heading along the loop, starts at point 0 or 1, not 99
    a = np.linspace(0.0, 2 * math.pi, 100, endpoint=False)
    loop = np.c_[5 * np.cos(a), 5 * np.sin(a)]
    lock = nearest_ahead(loop, 5.0, -0.01, math.pi / 2)
    assert lock.index in (0, 1)
    t = PointTracker(loop, d_switch=0.5, end_tolerance_m=0.05)
    t.lock_on(5.0, -0.01, math.pi / 2)
    t.update(5.0, -0.01, math.pi / 2)
    assert not t.complete
    # an open line: a robot past its end still ends it at once
    line = [(float(i), 0.0) for i in range(5)]
    assert nearest_ahead(line, 4.3, 0.0, 0.0).index == 4


def test_start_at_nearest_locks_on_at_the_first_call_only():
    # the robot stands 2 m along the line facing east: nearest locks on there, once
    t = PointTracker(LINE, arrlength=3, d_switch=0.5, start_at='nearest')
    now, lock = t.lock_on_first_call(2.0, 0.1, 0.0)
    assert now and lock is not None and t.points[lock.index][0] >= 2.0 - 1e-9
    assert t.lock_on_first_call(0.0, 0.0, 0.0) == (False, None)
    first = PointTracker(LINE, arrlength=3, d_switch=0.5)          # start_at first
    assert first.lock_on_first_call(2.0, 0.1, 0.0) == (False, None)
    assert first.index == 0
    with pytest.raises(ValueError, match='start_at'):
        PointTracker(LINE, start_at='closest')


def test_update_locks_on_itself_and_reset_locks_on_again():
    t = PointTracker(LINE, arrlength=3, d_switch=0.5, start_at='nearest')
    t.update(2.2, 0.1, 0.0)                 # no lock_on_first_call: update makes it
    assert t.index >= 3
    assert t.lock_on_first_call(0.0, 0.0, 0.0) == (False, None)
    t.reset()
    now, lock = t.lock_on_first_call(1.2, 0.0, 0.0)
    assert now and lock.index == 2
