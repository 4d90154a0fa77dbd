"""The ROS-free closed loop (p2p_nav_core.sim.closed_loop): it drives, it stops when unsure,
and a seed is a run."""
import math

import numpy as np
import pytest

from p2p_nav_core.control import Command, Controller, register
from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.sim.closed_loop import LoopSettings, run_loop
from p2p_nav_core.sim.plant import GpsParams, ImuParams, PlantParams


def straight(length_m=8.0):
    s = np.linspace(0.0, length_m, int(round(length_m / 0.02)) + 1)
    return np.column_stack([s, np.zeros_like(s)])


def corner():
    a = straight(4.0)
    b = np.column_stack([np.full(200, 4.0), np.linspace(0.02, 4.0, 200)])
    return np.vstack([a, b])


def cross_track(result):
    """|y| of the true positions on the first leg (the straight line along x)."""
    t = result.truth
    return np.abs(t[(t[:, 1] > 1.0) & (t[:, 1] < 3.9), 2])


def test_the_authors_smc_drives_a_line_to_its_end():
    r = run_loop(straight(), (0.0, 0.0, 0.0), LoopSettings(), seed=1)
    assert r.finished and r.reason == 'complete'
    end = r.truth[-1]
    assert end[1] == pytest.approx(8.0, abs=0.1)           # stopped at the end line
    assert abs(end[3]) < 0.01                               # and standing
    # the core's model defaults are ideal (no mismatch, slip or IMU bias; config/sim.yaml
    # adds them): what is left is the GPS and IMU noise's, millimetres
    assert cross_track(r).max() < 0.02
    # stamps: 20 Hz commands from the first fixes on; 50 Hz truth
    assert np.diff(r.commands[:, 0]) == pytest.approx(0.05)
    assert np.diff(r.truth[:, 0]) == pytest.approx(0.02)
    assert r.t_motion_s < 1.0                               # three consistent fixes, then go
    # the fixes as a field log has them: 10 Hz, lat/lon of the antenna (here the centre)
    assert np.diff(r.fixes[:, 0]) == pytest.approx(0.1)
    frame = LocalFrame(LoopSettings().datum_lat, LoopSettings().datum_lon)
    xy = frame.points_to_local(r.fixes[:, 1:3])
    truth_at = np.interp(r.fixes[:, 0] - GpsParams().latency_s, r.truth[:, 0], r.truth[:, 1])
    assert np.abs(xy[:, 0] - truth_at).max() < 0.1          # GPS noise and 50 Hz truth


def test_a_seed_is_a_run():
    a = run_loop(straight(), (0.0, 0.0, 0.0), seed=3)
    b = run_loop(straight(), (0.0, 0.0, 0.0), seed=3)
    c = run_loop(straight(), (0.0, 0.0, 0.0), seed=4)
    assert np.array_equal(a.truth, b.truth)
    assert not np.array_equal(a.truth, c.truth)


@pytest.mark.parametrize('start_at', ['first', 'nearest'])
def test_a_start_mid_line_drives_on_with_start_at_nearest(start_at):
    # 3 m along the 8 m line, facing along it: start_at first aims at point 0 behind the
    # robot, which turns round for it; nearest locks on to the point ahead and drives on
    settings = LoopSettings(start_at=start_at)
    r = run_loop(straight(), (3.0, 0.0, 0.0), settings, seed=1)
    assert r.finished
    least_x = r.truth[:, 1].min()
    if start_at == 'nearest':
        assert least_x > 2.95
    else:
        assert least_x < 1.0


def test_one_point_per_call_paces_the_robot():
    # k1 0.6 at vr 0.4 asks for ~0.7 m/s with the target d_switch ahead; dropped one
    # point per call (2 cm at 20 Hz: 0.4 m/s) the target holds the robot near that pace
    gains = {'k1': 0.6, 'k2': 0.6, 'k3': 0.0, 'vr': 0.4}
    free = run_loop(straight(), (0.0, 0.0, 0.0), LoopSettings(gains=gains), seed=1)
    paced = run_loop(straight(), (0.0, 0.0, 0.0),
                     LoopSettings(gains=gains, max_advance_per_call=1), seed=1)
    assert free.finished and paced.finished

    def cruise(r):
        t = r.truth
        return float(np.median(t[(t[:, 1] > 2.0) & (t[:, 1] < 6.0), 3]))
    assert cruise(free) > 0.6
    assert cruise(paced) == pytest.approx(0.4, abs=0.04)


def test_mpc_turns_a_corner_in_place_and_finishes():
    r = run_loop(corner(), (0.0, 0.0, 0.0), LoopSettings(controller='mpc'), seed=1)
    assert r.finished
    end = r.truth[-1]
    assert (end[1], end[2]) == pytest.approx((4.0, 4.0), abs=0.1)
    # the turn in place: commands with v = 0 and the pivot's turn rate
    pivots = r.commands[(r.commands[:, 1] == 0.0) & (r.commands[:, 2] != 0.0)]
    assert len(pivots) > 10
    assert np.abs(pivots[:, 2]) == pytest.approx(1.0)


@register
class _NanController(Controller):
    """A controller that never knows (test)."""

    name = '_nan'

    def compute(self, inp):
        """NaN."""
        return Command(v=math.nan, omega=0.0)


def test_a_non_finite_command_stands_the_robot_still():
    r = run_loop(straight(), (0.0, 0.0, 0.0), LoopSettings(controller='_nan', max_time_s=5.0))
    assert not r.finished and r.reason == 'timeout'
    assert math.isnan(r.t_motion_s)
    assert np.all(r.commands[:, 1:] == 0.0)
    assert np.abs(r.truth[:, 1]).max() < 1e-9


def test_with_stale_fixes_the_robot_never_moves():
    # every fix GNSS-stamped 0.2 s before its receipt (reach_rs_driver takes the GNSS time
    # up to 0.25 s back) against a fix timeout of 0.2 s: stale by the next cycle, always
    r = run_loop(straight(), (0.0, 0.0, 0.0), LoopSettings(max_time_s=3.0, fix_timeout_s=0.2),
                 gps_params=GpsParams(latency_s=0.2))
    assert math.isnan(r.t_motion_s)


def test_a_latency_beyond_the_gnss_window_falls_back_to_the_receipt_time():
    # 0.6 s is beyond reach_rs_driver's 0.25 s: the fix is stamped at its receipt (the
    # driver warns), so it is fresh and the robot drives, as the graph's does
    r = run_loop(straight(), (0.0, 0.0, 0.0), LoopSettings(max_time_s=3.0),
                 gps_params=GpsParams(latency_s=0.6))
    assert r.t_motion_s < 1.0


def test_a_period_off_the_plant_step_is_refused():
    with pytest.raises(ValueError, match='whole number of plant steps'):
        run_loop(straight(), (0.0, 0.0, 0.0), LoopSettings(control_period_s=0.055))


def test_models_are_the_ones_given():
    # no mismatch, no slip, no bias: the SMC's offset is the noise's alone
    ideal = run_loop(straight(), (0.0, 0.0, 0.0), LoopSettings(),
                     plant_params=PlantParams(motor_gain_mismatch_frac=0.0),
                     imu_params=ImuParams(heading_bias_rad=0.0), seed=1)
    biased = run_loop(straight(), (0.0, 0.0, 0.0), LoopSettings(),
                      plant_params=PlantParams(motor_gain_mismatch_frac=0.06),
                      imu_params=ImuParams(heading_bias_rad=0.05), seed=1)
    assert cross_track(ideal).max() < cross_track(biased).max()


def test_the_heading_bias_estimate_converges_to_a_5_degree_imu_bias():
    """Issue 14: the IMU heading bias estimated online from the GPS course, shown in the
    sim with a 5 deg bias. Chords of >= 1 m at 0.3 m/s; the first chords take the
    estimate most of the way (a per-fix gain), the 20 s time constant then averages. Seed 1
    measured: 0 until 2 s, 5.22 deg at 5 s, 5.02 at 10 s, 4.98 at 20 s, 4.99 at 40 s."""
    bias = math.radians(5.0)
    r = run_loop(straight(16.0), (0.0, 0.0, 0.0), LoopSettings(),
                 imu_params=ImuParams(heading_bias_rad=bias), seed=1)
    assert r.finished
    h = r.bias_history

    def at(t_s):
        return h[np.searchsorted(h[:, 0], t_s), 1]

    assert at(1.0) == 0.0                                   # nothing before the first chord
    assert abs(at(10.0) - bias) < math.radians(1.0)
    assert abs(at(40.0) - bias) < math.radians(0.5)
    assert abs(r.bias_rad - bias) < math.radians(0.5)
    # with the bias removed, the robot holds the line as without one
    assert cross_track(r).max() < 0.1


@pytest.mark.parametrize('controller', ['smc', 'fuzzy_pid', 'pid', 'smc_i', 'pure_pursuit',
                                        'stanley', 'mpc'])
@pytest.mark.parametrize('error_rad', [math.pi / 2, -math.pi / 2, math.pi])
def test_an_imu_heading_a_quarter_turn_off_stops_the_robot(error_rad, controller):
    """razor_imu_9dof's compass yaw taken for ENU (no yaw_offset_rad): the heading is a
    quarter turn off, and the robot drove across its line and away, 320 m in 10 min, the
    bias estimate learning nothing (every chord beyond its cap and gate). Now it stops once
    3 s of chords (net turn rate up to 0.2 rad/s), or of GPS velocities, disagreed, and
    stays stopped, saying why. Measured (seed 1, every controller): 0.9-9.1 m driven,
    never more than 6.5 m from the start, the last move by 5.9-19.6 s (fuzzy_pid 180 deg,
    whose filter kept restarting and forgetting its chords, drove 96 m on the chords
    alone, 1.6 m now)."""
    r = run_loop(straight(20.0), (0.0, 0.0, 0.0),
                 LoopSettings(controller=controller, max_time_s=30.0),
                 imu_params=ImuParams(heading_bias_rad=error_rad), seed=1)
    assert not r.finished
    moving = r.commands[np.abs(r.commands[:, 1]) + np.abs(r.commands[:, 2]) > 0]
    assert moving[-1, 0] < 24.0                     # the last command that moved it
    t = r.truth
    driven = np.sum(np.hypot(np.diff(t[:, 1]), np.diff(t[:, 2])))
    assert driven < 12.0 and np.all(np.abs(t[t[:, 0] > 27.0, 3]) < 1e-3)
    assert 'the IMU heading disagrees with the GPS course by' in r.held
    assert 'yaw_offset_rad' in r.held


def test_drive_controller_converts_with_its_own_fit_not_the_motors():
    # drive_controller's DAC fit is the robot's belief (robot.yaml); a twin's true motors
    # may differ: 10 % more counts per m/s make every wheel ~10-15 % slower than asked
    # (speed = (DAC - offset) / gain), so the same track takes longer
    same = run_loop(straight(), (0.0, 0.0, 0.0), LoopSettings(), seed=1)
    slow = run_loop(straight(), (0.0, 0.0, 0.0), LoopSettings(),
                    PlantParams(dac_gain_per_mps=1.1 * 421.3), seed=1)
    assert same.finished and slow.finished
    t_same = same.t_complete_s - same.t_motion_s
    t_slow = slow.t_complete_s - slow.t_motion_s
    assert t_slow > 1.05 * t_same
