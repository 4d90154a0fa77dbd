"""PoseEstimator: fixes fused at their stamps (history replay), the gate's sequencing.

The hand-worked case: the robot drives east at 0.3 m/s; the filter, started at x = 0 with
the true velocity, predicts x = 0.3 t exactly (cv model). At t = 1.0 a fix stamped 0.95
(50 ms earlier, as a GPS fix arrives) says the robot was 2 cm further, at 0.305 m, with a
tiny covariance. Fused at its stamp the estimate at 1.0 is 0.305 + 0.3 * 0.05 = 0.320 m;
fused at the cycle, as before, it was 0.305 m: 1.5 cm behind, more than the RTK fix's
sigma of 2 cm allows to be thrown away.
"""
import math

import numpy as np
import pytest

from p2p_nav_core.estimation.estimator import Fix, Heading, PoseEstimator, Velocity
from p2p_nav_core.estimation.fix_gate import FixGate
from p2p_nav_core.estimation.kalman import PoseKalman
from p2p_nav_core.estimation.measurements import DEFAULT_PROCESS_NOISE

PERIOD = 0.05
HEADING = Heading(0.0, 1e-6, 0.0, 1e-6)
TIGHT = np.eye(2) * 1e-8


def driving(v=0.3, model='cv', gate=None, **kwargs):
    """An estimator started at x = 0, t = 0, driving east at v (command and velocity)."""
    est = PoseEstimator(model, gate=gate or FixGate(), period_s=PERIOD, **kwargs)
    r = est.step(0.0, Fix(0.0, 0.0, 0.0, TIGHT), True, Velocity(0.0, v, 0.0), HEADING)
    assert r.verdict == 'init'
    est.set_command(0.0, (v, 0.0))
    return est


def cycles(est, t_from, t_to, v=0.3):
    """Cycles without a fix from t_from (exclusive) to t_to (inclusive)."""
    t = t_from
    for k in range(1, int(round((t_to - t_from) / PERIOD)) + 1):
        t = t_from + k * PERIOD
        est.step(t, None, False, None, HEADING)
        est.set_command(t, (v, 0.0))
    return t


def test_without_fixes_the_prediction_is_the_motion():
    est = driving()
    cycles(est, 0.0, 1.0)
    assert est.x[0] == pytest.approx(0.3, abs=1e-9)
    assert est.time_s == pytest.approx(1.0)


def test_a_fix_stamped_50_ms_before_the_cycle_moves_the_estimate_where_it_should_be():
    est = driving()
    cycles(est, 0.0, 0.95)
    r = est.step(1.0, Fix(0.95, 0.305, 0.0, TIGHT), True, None, HEADING)
    assert r.verdict == 'accept'
    assert est.x[0] == pytest.approx(0.320, abs=0.002)
    # the same fix fused at the cycle time (the old behaviour, and the paper model's)
    old = driving()
    cycles(old, 0.0, 0.95)
    old.fuse_at_stamps = False
    old.step(1.0, Fix(0.95, 0.305, 0.0, TIGHT), True, None, HEADING)
    assert old.x[0] == pytest.approx(0.305, abs=0.002)


def reference(stamps_and_fixes, t_end, v=0.3):
    """The same filter run in time order by hand: predicts split at the stamps, Q scaled
    by dt / period, heading at every cycle, the fix at its stamp."""
    kf = PoseKalman('cv', q=DEFAULT_PROCESS_NOISE)
    kf.initialize([0.0, v, 0.0, 0.0, 0.0, 0.0], 1.0)
    kf.update_heading(0.0, 1e-6, 0.0, 1e-6)
    events = [(round(k * PERIOD, 9), 'cycle', None)
              for k in range(1, int(round(t_end / PERIOD)) + 1)]
    events += [(t, 'fix', xy) for t, xy in stamps_and_fixes]
    events.sort(key=lambda e: (e[0], e[1] == 'cycle'))
    t = 0.0
    for te, kind, xy in events:
        if te > t:
            kf.predict(te - t, (v, 0.0), q_scale=(te - t) / PERIOD)
            t = te
        if kind == 'fix':
            kf.update_position(xy[0], xy[1], TIGHT * 1e4)
        else:
            kf.update_heading(0.0, 1e-6, 0.0, 1e-6)
    return kf


def test_a_fix_three_cycles_late_equals_the_filter_run_in_time_order():
    est = driving()
    cycles(est, 0.0, 1.0)
    # the fix of 0.87 s (between cycles, 130 ms old) arrives at the cycle of 1.05
    est.step(1.05, Fix(0.87, 0.27, 0.01, TIGHT * 1e4), True, None, HEADING)
    est.set_command(1.05, (0.3, 0.0))
    ref = reference([(0.87, (0.27, 0.01))], 1.05)
    np.testing.assert_allclose(est.x, ref.x, atol=1e-9)
    np.testing.assert_allclose(est.P, ref.P, atol=1e-9)
    # and the history stays consistent for the next late fix
    cycles(est, 1.05, 1.2)
    est.step(1.25, Fix(1.13, 0.35, 0.0, TIGHT * 1e4), True, None, HEADING)
    ref = reference([(0.87, (0.27, 0.01)), (1.13, (0.35, 0.0))], 1.25)
    np.testing.assert_allclose(est.x, ref.x, atol=1e-9)


def test_a_late_velocity_re_applies_the_fix_fused_before_it():
    # GGA and RMC of one epoch, received on both sides of a cycle: the fix is fused at the
    # cycle of 1.0, the velocity at 1.05, both stamped 0.98; the fix must survive the replay
    est = driving()
    cycles(est, 0.0, 0.95)
    est.step(1.0, Fix(0.98, 0.31, 0.0, TIGHT), True, None, HEADING)
    est.set_command(1.0, (0.3, 0.0))
    est.step(1.05, None, False, Velocity(0.98, 0.3, 0.0), HEADING)
    # 0.31 at 0.98, then 0.07 s at 0.3 m/s
    assert est.x[0] == pytest.approx(0.31 + 0.3 * 0.07, abs=0.002)


def test_a_part_of_a_cycle_adds_that_part_of_the_random_walk():
    # from P = 0 and a zero step, P after the prediction is exactly the Q added: the
    # integrated components scaled, the command-set velocities and turn rate whole (cv)
    q = np.array([1e-4, 0.25, 2e-4, 0.3, 1.0, 0.5])
    for scale in (0.4, 1.0, 3.0):
        kf = PoseKalman('cv', q=q)
        kf.initialize([0, 0, 0, 0, 0, 0], 0.0)
        kf.predict(0.0, (0.0, 0.0), q_scale=scale)
        np.testing.assert_allclose(np.diag(kf.P), q * [scale, 1, scale, 1, scale, 1])
        paper = PoseKalman('paper', q=q)
        paper.initialize([0, 0, 0, 0, 0, 0], 0.0)
        paper.predict(0.0, (0.0, 0.0), q_scale=scale)
        np.testing.assert_allclose(np.diag(paper.P), q * scale)


def test_the_gate_judges_a_fix_at_its_stamp():
    # 1 m/s, a confident filter (small Q), a fix of 0.1 s ago at exactly the true position
    # then, 2 mm sigma: at its stamp it agrees; fused at the cycle it would be 0.1 m off,
    # about 20 of its sigmas
    def run(at_stamps):
        est = driving(v=1.0, q=1e-6)
        est.fuse_at_stamps = at_stamps
        est.step(0.05, Fix(0.05, 0.05, 0.0, TIGHT), True, None, HEADING)   # P0 = 1 m2 -> mm
        est.set_command(0.05, (1.0, 0.0))
        cycles(est, 0.05, 1.0, v=1.0)
        return est.step(1.05, Fix(0.95, 0.95, 0.0, np.eye(2) * 4e-6), True, None, HEADING)
    at_stamp, at_cycle = run(True), run(False)
    assert at_stamp.verdict == 'accept' and at_stamp.nis < 1.0
    assert at_cycle.verdict == 'reject' and at_cycle.nis > 100.0


def test_sequencing_trust_rejection_and_reinit():
    gate = FixGate(chi2=18.42, max_rejected_s=0.25, consistent_fixes=3)
    est = driving(gate=gate)
    assert est.initialized and not est.trusted           # the first fix counts as one
    t = 0.0
    for k in range(2):                                    # two more consistent fixes
        t = cycles(est, t, t + 0.1)
        assert est.step(t + 0.05, Fix(t + 0.05, 0.3 * (t + 0.05), 0.0, np.eye(2) * 4e-4),
                        True, None, HEADING).verdict == 'accept'
        est.set_command(t + 0.05, (0.3, 0.0))
        t += 0.05
    assert est.trusted and est.last_accepted_s == pytest.approx(t)
    # a 1 m jump: rejected, the estimate keeps predicting; after 0.25 s of it: reset
    verdicts = []
    while est.initialized:
        t += 0.1
        r = est.step(t, Fix(t, 0.3 * t, 1.0, np.eye(2) * 4e-4), True, None, HEADING)
        verdicts.append(r.verdict)
        est.set_command(t, (0.3, 0.0))
    assert verdicts == ['reject', 'reject', 'reject', 'reinit']
    assert r.reset and not est.trusted and est.last_accepted_s is None
    # the next fix initialises again
    assert est.step(t + 0.1, Fix(t + 0.1, 0.3 * t, 1.0, TIGHT), True, None,
                    HEADING).verdict == 'init'


def test_old_and_future_stamps_are_bounded():
    est = driving(history_s=0.2)
    cycles(est, 0.0, 1.0)
    # a stamp 0.5 s old is fused at the oldest cycle kept (0.2 s back), a future one now
    assert est._stamp(0.5, 1.0) == pytest.approx(0.8)
    assert est._stamp(1.5, 1.0) == 1.0
    assert len(est._snaps) <= 0.2 / PERIOD + 2


def test_the_paper_model_fuses_at_the_cycle():
    est = PoseEstimator('paper', period_s=PERIOD)
    assert not est.fuse_at_stamps
    assert est._stamp(0.5, 1.0) == 1.0


def test_a_clock_that_does_not_advance_predicts_nothing():
    est = driving()
    cycles(est, 0.0, 0.5)
    x = est.x
    est.step(0.5, None, False, None, None)
    np.testing.assert_allclose(est.x, x)


@pytest.mark.parametrize('kwargs', [{'period_s': 0.0}, {'history_s': 0.01}])
def test_bad_construction_is_refused(kwargs):
    with pytest.raises(ValueError):
        PoseEstimator(**kwargs)


def test_commands_of_one_cycle_keep_the_last():
    est = driving()
    est.set_command(0.0, (0.0, 0.0))
    assert est._command_at(0.01)[0] == (0.0, 0.0)
    assert math.isinf(est._command_at(0.01)[1])


def test_a_second_replay_keeps_what_the_first_re_applied():
    # a fix 5 cm north fused at 1.00 (stamp 0.98), its velocity a cycle later (replay), then
    # another measurement stamped before the fix (replay again): the fix must stay fused
    est = driving()
    cycles(est, 0.0, 0.95)
    est.step(1.00, Fix(0.98, 0.294, 0.05, np.eye(2) * 1e-6), True, None, HEADING)
    est.set_command(1.00, (0.3, 0.0))
    y = est.x[2]
    assert y == pytest.approx(0.05, abs=0.002)
    est.step(1.05, None, False, Velocity(0.98, 0.3, 0.0), HEADING)
    est.set_command(1.05, (0.3, 0.0))
    est.step(1.10, None, False, Velocity(0.97, 0.3, 0.0), HEADING)
    assert est.x[2] == pytest.approx(y, abs=0.002)
    assert sum(m[2] == 'pos' for m in est._meas) == 1


def test_a_measurement_fused_at_a_cycle_time_survives_a_later_replay():
    est = driving()
    t_cycle = cycles(est, 0.0, 0.95)                     # stamped exactly at that cycle
    est.step(1.00, Fix(t_cycle, 0.285, 0.05, np.eye(2) * 1e-6), True, None, HEADING)
    est.set_command(1.00, (0.3, 0.0))
    y = est.x[2]
    est.step(1.05, None, False, Velocity(0.97, 0.3, 0.0), HEADING)   # replays from 0.95
    assert est.x[2] == pytest.approx(y, abs=0.002)


def in_order(events, period=PERIOD, v=0.3, w=0.5):
    """The cv filter by hand over (t, kind, z, r) in time order (ties: fix, vel, heading),
    predicting with the command (v, w) between them."""
    kf = PoseKalman('cv', q=DEFAULT_PROCESS_NOISE)
    kf.initialize([0.0, v, 0.0, 0.0, 0.0, 0.3], 1.0)
    order = {'fix': 0, 'vel': 1, 'heading': 2}
    t = 0.0
    for te, kind, z, r in sorted(events, key=lambda e: (e[0], order[e[1]])):
        if te > t:
            kf.predict(te - t, (v, w), q_scale=(te - t) / period)
            t = te
        if kind == 'fix':
            kf.update_position(z[0], z[1], r)
        elif kind == 'vel':
            kf.update_velocity(z[0], z[1], r)
        else:
            kf.update_heading(z[0], r[0], z[1], r[1])
    return kf


@pytest.mark.parametrize('lag_s', [0.03, 0.08, 0.12])
def test_overlapping_replays_equal_the_filter_run_in_time_order(lag_s):
    # a turning robot; each GGA arrives lag_s after its epoch, its RMC one cycle later, so
    # replays overlap (the review's case: 39 mm apart before the history kept them)
    speed, w_true, r_fix = 0.3, 0.3, np.eye(2) * 4e-4
    est = PoseEstimator('cv', gate=FixGate(chi2=0.0), period_s=PERIOD)
    est.step(0.0, Fix(0.0, 0.0, 0.0, r_fix), True, Velocity(0.0, speed, 0.0),
             Heading(0.0, 1e-4, w_true, 1e-4))
    est.set_command(0.0, (speed, 0.5))

    def at(t):
        return (speed / w_true * math.sin(w_true * t),
                speed / w_true * (1 - math.cos(w_true * t)))

    epochs = [round(0.1 * j + 0.013, 9) for j in range(1, 40)]
    events = []
    for k in range(1, 81):
        t = round(k * PERIOD, 9)
        fix = vel = None
        for e in epochs:
            if t - PERIOD < e + lag_s <= t:
                fix = Fix(e, *at(e), r_fix)
                events.append((e, 'fix', at(e), r_fix))
            if t - 2 * PERIOD < e + lag_s <= t - PERIOD:
                z = (speed * math.cos(w_true * e), speed * math.sin(w_true * e))
                vel = Velocity(e, *z)
                events.append((e, 'vel', z, vel.var_m2ps2))
        est.step(t, fix, fix is not None, vel, Heading(w_true * t, 1e-4, w_true, 1e-4))
        est.set_command(t, (speed, 0.5))
        events.append((t, 'heading', (w_true * t, w_true), (1e-4, 1e-4)))
    ref = in_order(events)
    np.testing.assert_allclose(est.x, ref.x, atol=1e-9)


def test_time_going_back_is_refused_and_a_stalled_clock_fuses_no_second_heading():
    est = driving()
    cycles(est, 0.0, 0.5)
    p = est.P
    est.step(0.5, None, False, None, HEADING)             # the same instant again
    np.testing.assert_allclose(est.P, p)
    with pytest.raises(ValueError, match='time went back'):
        est.step(0.45, None, False, None, HEADING)


def _drive_with_antenna(antenna_true, antenna_model, v, omega, seconds=20.0, theta0=0.3):
    """A unicycle at (v, omega) from (1, 2, theta0); fixes (sigma 1 cm) and GPS velocity
    from an antenna at ``antenna_true``; the estimator told ``antenna_model``. Returns the
    largest error of the estimated centre (m) over the last half."""
    rng = np.random.default_rng(3)
    est = PoseEstimator('cv', gate=FixGate(), period_s=PERIOD, antenna=antenna_model)
    fx, ly = antenna_true
    x, y, th = 1.0, 2.0, theta0
    worst = 0.0
    for k in range(int(seconds / PERIOD) + 1):
        t = k * PERIOD
        c, s = math.cos(th), math.sin(th)
        ax, ay = x + fx * c - ly * s, y + fx * s + ly * c
        vx = v * c - omega * (fx * s + ly * c)
        vy = v * s + omega * (fx * c - ly * s)
        fix = Fix(t, ax + 0.01 * rng.standard_normal(), ay + 0.01 * rng.standard_normal(),
                  np.eye(2) * 1e-4)
        heading = Heading(th, 1e-4, omega, 1e-4)
        est.step(t, fix, k % 2 == 0, Velocity(t, vx, vy, 1e-3), heading)
        est.set_command(t, (v, omega))
        if t > seconds / 2:
            ex, ey, _ = est.pose
            worst = max(worst, math.hypot(ex - x, ey - y))
        x += v * math.cos(th) * PERIOD
        y += v * math.sin(th) * PERIOD
        th += omega * PERIOD
    return worst


@pytest.mark.parametrize('v, omega', [(0.3, 0.0), (0.3, 0.2), (0.0, 0.5)])
def test_antenna_lever_arm_is_compensated(v, omega):
    # an antenna 0.3 m ahead and 0.1 m left of the turning centre: without compensation the
    # estimate sits at the antenna (0.32 m off); with it, within the fix noise of the centre,
    # driving straight, on an arc and turning in place
    off = (0.3, 0.1)
    assert _drive_with_antenna(off, (0.0, 0.0), v, omega) > 0.25
    assert _drive_with_antenna(off, off, v, omega) < 0.03
    assert _drive_with_antenna((0.0, 0.0), (0.0, 0.0), v, omega) < 0.03


def test_antenna_offset_at_initialisation():
    est = PoseEstimator('cv', gate=FixGate(), period_s=PERIOD, antenna=(0.3, 0.0))
    est.step(0.0, Fix(0.0, 5.0, 5.0, TIGHT), True, None, Heading(math.pi / 2, 1e-6, 0.0, 1e-6))
    x, y, th = est.pose
    assert (x, y) == pytest.approx((5.0, 4.7))          # heading north: 0.3 m behind the fix
    with pytest.raises(ValueError, match='antenna'):
        PoseEstimator('cv', antenna=(math.nan, 0.0))


def test_a_cycle_that_raised_part_way_leaves_no_trace_in_the_next():
    # the cycle at 0.55 predicts, then its heading (a NaN variance) is refused: the filter
    # is left at 0.55 with no snapshot there. The next cycle starts again from the last
    # snapshot (0.5), as if the failed one had never run.
    est, ref = driving(), driving()
    cycles(est, 0.0, 0.5)
    cycles(ref, 0.0, 0.5)
    with pytest.raises(ValueError):
        est.step(0.55, None, False, None, Heading(0.0, math.nan, 0.0, 1e-6))
    est.step(0.6, None, False, None, HEADING)
    ref.step(0.6, None, False, None, HEADING)
    assert np.array_equal(est.x, ref.x) and np.array_equal(est.P, ref.P)
    # ... and the cycle after it, without a replay, continues from there
    est.step(0.65, None, False, None, HEADING)
    ref.step(0.65, None, False, None, HEADING)
    assert np.array_equal(est.x, ref.x) and np.array_equal(est.P, ref.P)


def test_a_replay_that_raised_part_way_keeps_the_history():
    # a late fix (0.87) and the heading of every cycle are in the history; at 1.25 a
    # velocity stamped 0.86 with a NaN variance starts a replay from the cycle of 0.85 and
    # is refused there, before the fix and the headings are re-applied. The history is
    # kept: the next cycle equals one whose failed cycle never ran. Before, the history was
    # cut back to 0.85 and the next cycle predicted from there with nothing fused since.
    est, ref = driving(), driving()
    for e in (est, ref):
        cycles(e, 0.0, 1.0)
        e.step(1.05, Fix(0.87, 0.27, 0.01, TIGHT * 1e4), True, None, HEADING)
        e.set_command(1.05, (0.3, 0.0))
        cycles(e, 1.05, 1.2)
    with pytest.raises(ValueError):
        est.step(1.25, None, False, Velocity(0.86, 0.3, 0.0, math.nan), HEADING)
    est.step(1.3, None, False, None, HEADING)
    ref.step(1.3, None, False, None, HEADING)
    assert np.array_equal(est.x, ref.x) and np.array_equal(est.P, ref.P)
