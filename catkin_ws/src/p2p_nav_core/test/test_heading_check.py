"""The heading check (p2p_nav_core.estimation.heading_check, runs.heading_bag and
scripts/heading_check) on synthetic runs whose IMU bias is known by construction.

A synthetic run: the robot's true heading theta(t), its speed v(t); the GPS velocity is
v (cos theta, sin theta) (a robot moves where it points), the IMU's ENU heading as the run
computed it is theta + BIAS. So the bias to find is BIAS and the offset that cancels it is
the run's offset - BIAS.
"""
import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from p2p_nav_core.estimation import heading_check as hc
from p2p_nav_core.estimation.heading_check import (HeadingCheckError, check_heading,
                                                   course_from_positions, course_from_velocity,
                                                   wrap_angles)
from p2p_nav_core.geo.angles import wrap_angle

REPO = pathlib.Path(__file__).resolve().parents[4]
SCRIPT = REPO / 'scripts' / 'heading_check'
BIAS = math.radians(3.0)


def synthetic(theta, speed, duration_s, imu_bias=BIAS, vel_hz=10.0, imu_hz=50.0,
              vel_noise_mps=0.0, imu_noise_rad=0.0, seed=0, course_error=None):
    """(vel course samples, imu t, imu ENU yaw) of a run with heading theta(t), speed(t).

    ``course_error(t)``: added to the GPS course (a lagging or wrong GPS), default none.
    """
    rng = np.random.default_rng(seed)
    tv = np.arange(0.0, duration_s, 1.0 / vel_hz)
    ti = np.arange(0.0, duration_s, 1.0 / imu_hz)
    c = theta(tv) + (course_error(tv) if course_error else 0.0)
    v = speed(tv)
    vx = v * np.cos(c) + vel_noise_mps * rng.standard_normal(len(tv))
    vy = v * np.sin(c) + vel_noise_mps * rng.standard_normal(len(tv))
    yaw = wrap_angles(theta(ti) + imu_bias + imu_noise_rad * rng.standard_normal(len(ti)))
    return course_from_velocity(tv, vx, vy), ti, yaw


def const(value):
    return lambda t: np.full(np.shape(t), float(value))


def test_wrap_angles_is_wrap_angle_on_arrays():
    a = np.array([-7.0, -math.pi, -1.0, 0.0, 1.0, math.pi, 3 * math.pi, 10.0])
    assert wrap_angles(a) == pytest.approx([wrap_angle(x) for x in a], abs=1e-12)
    assert wrap_angles([math.pi])[0] == pytest.approx(math.pi)      # (-pi, pi]


def test_straight_run_gives_the_bias_and_the_offset_that_cancels_it():
    # 60 s at 0.3 m/s heading 0.7 rad, no noise: the bias is BIAS exactly; the run used
    # offset 0.2, so the one to set is 0.2 - BIAS.
    course, ti, yaw = synthetic(const(0.7), const(0.3), 60.0)
    r = check_heading(course, ti, yaw, 0.2)
    assert r.bias_rad == pytest.approx(BIAS, abs=1e-9)
    assert r.yaw_offset_rad == pytest.approx(0.2 - BIAS, abs=1e-9)
    assert r.yaw_offset_used_rad == 0.2
    assert r.n_segments == 1
    # the first 2 s (settle_s) are left out, and the last 0.6 s: the IMU's turn window
    # (0.5 s either side) needs IMU data after them; so 2.0 .. 59.4 s
    assert r.straight_s == pytest.approx(57.4, abs=1e-6)
    assert r.n_samples == 575 and r.n_outliers == 0
    assert r.n_blocks == 12                            # 57.4 s in blocks of 5 s
    assert r.std_error_rad == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize('bias_deg', [-3.0, 3.0])
def test_the_sign_follows_the_bias(bias_deg):
    b = math.radians(bias_deg)
    course, ti, yaw = synthetic(const(-2.0), const(0.4), 40.0, imu_bias=b)
    r = check_heading(course, ti, yaw, 0.0)
    assert r.bias_rad == pytest.approx(b, abs=1e-9)
    assert r.yaw_offset_rad == pytest.approx(-b, abs=1e-9)
    # imu_driver's convention: the new offset added to the IMU yaw gives the GPS course
    raw_imu = yaw[0] - 0.0
    assert wrap_angle(raw_imu + r.yaw_offset_rad) == pytest.approx(-2.0, abs=1e-9)


def test_wrap_around_pi():
    # Heading west, weaving across +-pi (pi + 0.02 sin): the course and the IMU yaw both
    # jump between +pi and -pi; the bias is still +3 deg, not 3 deg - 360.
    theta = lambda t: math.pi + 0.02 * np.sin(2 * math.pi * t / 20.0)  # noqa: E731
    course, ti, yaw = synthetic(theta, const(0.3), 60.0)
    assert course.course_rad.min() < -3.0 and course.course_rad.max() > 3.0
    assert yaw.min() < -3.0
    r = check_heading(course, ti, yaw, -3.12)
    assert r.bias_rad == pytest.approx(BIAS, abs=1e-6)
    # -3.12 - 0.0524 = -3.172 wraps to +3.111
    assert r.yaw_offset_rad == pytest.approx(-3.12 - BIAS + 2 * math.pi, abs=1e-6)
    assert r.n_outliers == 0


def _turning_run(course_error_in_turn):
    # 30 s straight at heading 0, a 10 s turn at 0.3 rad/s, 30 s straight at heading 3.
    def theta(t):
        return np.clip(0.3 * (t - 30.0), 0.0, 3.0)
    err = lambda t: np.where((t > 30.0) & (t < 40.0), course_error_in_turn, 0.0)  # noqa: E731
    return synthetic(theta, const(0.3), 70.0, course_error=err)


def test_a_turn_is_left_out():
    # In the turn the GPS course lags by 0.015 rad (0.3 rad/s x 50 ms of GPS latency): were
    # the turn used, the bias would move; it is left out, so the bias is exact.
    course, ti, yaw = _turning_run(0.015)
    r = check_heading(course, ti, yaw, 0.0)
    assert r.bias_rad == pytest.approx(BIAS, abs=1e-9)
    assert r.n_segments == 2
    # the turn rate over the 1 s window is <= 0.05 rad/s while the window overlaps the
    # 0.3 rad/s turn by at most 1/6 s: 2.0 .. 29.6 s before, 40.4 .. 69.4 s after
    assert r.straight_s == pytest.approx(27.6 + 29.0, abs=1e-6)
    # the check can fail: with any turn rate allowed, the turn's samples move the estimate
    # by 0.015 rad x 10/67.4 s (the outlier rule keeps them: within its 0.02 rad floor)
    r_all = check_heading(course, ti, yaw, 0.0, max_turn_rate_radps=10.0)
    assert r_all.n_segments == 1 and r_all.n_outliers == 0
    assert BIAS - r_all.bias_rad == pytest.approx(0.015 * 10.0 / 67.4, rel=0.05)


def test_too_little_straight_driving_is_refused_naming_what_was_found():
    course, ti, yaw = synthetic(const(1.0), const(0.3), 15.0)
    # 15 s of driving, the first 2 s settling, the last 0.6 s without the IMU's turn
    # window: 2.0 .. 14.4 s
    with pytest.raises(HeadingCheckError, match=r'12\.4 s in 1 segments found, 20 s needed'):
        check_heading(course, ti, yaw, 0.0)
    r = check_heading(course, ti, yaw, 0.0, min_straight_s=10.0)   # enough for 10 s
    assert r.bias_rad == pytest.approx(BIAS, abs=1e-9)


def test_too_slow_is_refused():
    course, ti, yaw = synthetic(const(1.0), const(0.1), 60.0)     # below 0.15 m/s
    with pytest.raises(HeadingCheckError, match=r'0\.0 s in 0 segments found'):
        check_heading(course, ti, yaw, 0.0)
    r = check_heading(course, ti, yaw, 0.0, min_speed_mps=0.05)
    assert r.bias_rad == pytest.approx(BIAS, abs=1e-9)


def test_too_few_blocks_is_refused():
    course, ti, yaw = synthetic(const(1.0), const(0.3), 25.0)     # 2.0 .. 24.4 s
    with pytest.raises(HeadingCheckError, match='make 2 blocks of 12 s, 3 needed'):
        check_heading(course, ti, yaw, 0.0, block_s=12.0)
    assert check_heading(course, ti, yaw, 0.0, block_s=10.0).n_blocks == 3


def test_stops_start_each_segment_with_its_settling():
    # drive 20 s, stand 10 s, drive 20 s: 2.0 .. 19.9 s and 32.0 .. 49.4 s (the IMU's turn
    # window ends at the end of the data)
    speed = lambda t: np.where((t >= 20.0) & (t < 30.0), 0.0, 0.3)  # noqa: E731
    course, ti, yaw = synthetic(const(0.5), speed, 50.0)
    r = check_heading(course, ti, yaw, 0.0)
    assert r.n_segments == 2
    assert r.straight_s == pytest.approx(17.9 + 17.4, abs=1e-6)


def test_outliers_are_left_out():
    course, ti, yaw = synthetic(const(0.5), const(0.3), 60.0, imu_noise_rad=0.005, seed=4)
    c = course.course_rad.copy()
    c[[100, 200, 300]] += 1.0                          # three GPS glitches
    glitched = hc.CourseSamples(course.t0_s, course.t1_s, c, course.speed_mps)
    r = check_heading(glitched, ti, yaw, 0.0)
    assert r.n_outliers == 3
    assert r.bias_rad == pytest.approx(BIAS, abs=0.002)


def test_course_from_positions():
    # 0.3 m/s along 0.4 rad, fixes at 10 Hz: every course is 0.4 rad over the first fix
    # 1 m away or more (1.0 / 0.03 per fix = 33.3 -> 34 fixes, 3.4 s)
    t = np.arange(0.0, 30.0, 0.1)
    s = 0.3 * t
    x, y = s * math.cos(0.4), s * math.sin(0.4)
    c = course_from_positions(t, x, y, min_baseline_m=1.0)
    assert c.course_rad == pytest.approx(0.4, abs=1e-9)
    assert c.t1_s - c.t0_s == pytest.approx(3.4, abs=1e-9)
    assert c.speed_mps == pytest.approx(0.3, abs=1e-9)
    assert len(c.t0_s) == len(t) - 34
    # standing: no course at all
    assert len(course_from_positions(t, np.zeros_like(t), np.zeros_like(t)).t0_s) == 0


def test_check_from_positions():
    # weaving slowly (0.05 rad at 1/30 Hz): each course over 1 m is compared with the IMU's
    # mean over the same interval, so the bias comes out to a small fraction of a degree
    theta = lambda t: 1.0 + 0.05 * np.sin(2 * math.pi * t / 30.0)  # noqa: E731
    dt = 0.01
    t = np.arange(0.0, 90.0, dt)
    x = np.cumsum(0.3 * np.cos(theta(t))) * dt
    y = np.cumsum(0.3 * np.sin(theta(t))) * dt
    course = course_from_positions(t[::10], x[::10], y[::10], min_baseline_m=1.0)
    r = check_heading(course, t[::2], wrap_angles(theta(t[::2]) + BIAS), 0.0)
    assert r.source == 'fix'
    assert r.bias_rad == pytest.approx(BIAS, abs=math.radians(0.02))


def test_the_uncertainty_is_honest_with_correlated_noise():
    # The GPS course error wanders (AR(1), 2 s correlation time, 3 deg), the IMU has white
    # noise: over 300 runs the spread of the estimate must match the block standard error
    # (within 25 %), while the naive sample std / sqrt(n) is far too small.
    estimates, ses, naive = [], [], []
    for seed in range(300):
        rng = np.random.default_rng(seed)
        n = 600
        a = math.exp(-0.1 / 2.0)
        e = np.zeros(n)
        w = rng.standard_normal(n) * math.radians(3.0) * math.sqrt(1 - a * a)
        e[0] = rng.standard_normal() * math.radians(3.0)
        for i in range(1, n):
            e[i] = a * e[i - 1] + w[i]
        err = lambda t, e=e: np.interp(t, np.arange(n) * 0.1, e)  # noqa: E731
        course, ti, yaw = synthetic(const(0.3), const(0.3), 60.0, imu_noise_rad=0.0087,
                                    seed=1000 + seed, course_error=err)
        r = check_heading(course, ti, yaw, 0.0)
        estimates.append(r.bias_rad)
        ses.append(r.std_error_rad)
        naive.append(r.sample_std_rad / math.sqrt(r.n_samples))
    spread = float(np.std(estimates, ddof=1))
    assert np.mean(estimates) == pytest.approx(BIAS, abs=3 * spread / math.sqrt(300))
    assert 0.75 < float(np.sqrt(np.mean(np.square(ses)))) / spread < 1.25
    assert float(np.mean(naive)) < 0.5 * spread


def test_bad_parameters():
    course, ti, yaw = synthetic(const(1.0), const(0.3), 60.0)
    with pytest.raises(HeadingCheckError, match='block_s must be > 0'):
        check_heading(course, ti, yaw, 0.0, block_s=0.0)
    with pytest.raises(HeadingCheckError, match='yaw_offset_used_rad must be finite'):
        check_heading(course, ti, yaw, float('nan'))
    with pytest.raises(HeadingCheckError, match='1 IMU yaw samples'):
        check_heading(course, ti[:1], yaw[:1], 0.0)


# ------------------------------------------------------------------------ bags and the script

try:
    import rosbag
    import genpy
    from geometry_msgs.msg import TwistStamped
    from sensor_msgs.msg import Imu, NavSatFix
    HAVE_ROS = True
except ImportError:
    HAVE_ROS = False
needs_ros = pytest.mark.skipif(not HAVE_ROS, reason='python3-rosbag is not available')

T0 = 1535018400.0


def write_run(tmp_path, raw_bias_rad, heading=2.5, duration_s=40.0, offset_used=0.1,
              params=True, name='2018-08-23-10-00-00_line'):
    """A bag + saved parameters: the IMU's raw yaw = heading + raw_bias - offset_used (so
    the ENU heading the run computed is off by raw_bias), vel and fixes along ``heading``."""
    from p2p_nav_core.geo.angles import yaw_to_quaternion
    from p2p_nav_core.geo.geodesy import LocalFrame
    frame = LocalFrame(50.98, 3.78)
    bag = tmp_path / f'{name}.bag'
    with rosbag.Bag(str(bag), 'w') as b:
        for i in range(int(duration_s * 50)):
            t = T0 + i * 0.02
            m = Imu()
            m.header.stamp = genpy.Time.from_sec(t)
            qx, qy, qz, qw = yaw_to_quaternion(heading + raw_bias_rad - offset_used)
            m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = qx, qy, qz, qw
            b.write('/imu', m, genpy.Time.from_sec(t))
        for i in range(int(duration_s * 10)):
            t = T0 + i * 0.1
            v = TwistStamped()
            v.header.stamp = genpy.Time.from_sec(t)
            v.twist.linear.x, v.twist.linear.y = 0.3 * math.cos(heading), 0.3 * math.sin(heading)
            b.write('/vel', v, genpy.Time.from_sec(t))
            f = NavSatFix()
            f.header.stamp = v.header.stamp
            f.status.status = 2
            lat, lon = frame.to_geodetic(0.03 * i * math.cos(heading), 0.03 * i * math.sin(heading))
            f.latitude, f.longitude = float(lat), float(lon)
            b.write('/fix', f, genpy.Time.from_sec(t))
    if params:
        (tmp_path / f'{name}_params.yaml').write_text(
            f'# saved\nimu_driver:\n  omega_axis: z\n  yaw_offset_rad: {offset_used}\n')
    return bag


def run_script(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)],
                          capture_output=True, text=True, timeout=120)


@needs_ros
@pytest.mark.parametrize('source', ['vel', 'fix'])
def test_script_json(tmp_path, source):
    bag = write_run(tmp_path, BIAS)
    r = run_script(bag, '--json', '--source', source)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d['bias_rad'] == pytest.approx(BIAS, abs=1e-6)
    assert d['bias_deg'] == pytest.approx(3.0, abs=1e-4)
    assert d['yaw_offset_used_rad'] == 0.1
    assert d['yaw_offset_rad'] == pytest.approx(0.1 - BIAS, abs=1e-6)
    assert d['source'] == source
    assert d['yaw_offset_used_from'].endswith('_line_params.yaml')


@needs_ros
def test_script_text_and_the_line_to_paste(tmp_path):
    bag = write_run(tmp_path, -BIAS, offset_used=0.0)
    r = run_script(bag)
    assert r.returncode == 0, r.stderr
    assert '-3.00 deg = -0.05236 rad' in r.stdout
    assert '\n  yaw_offset_rad: 0.05236\n' in r.stdout
    assert 'GPS course from vel' in r.stdout


@needs_ros
def test_script_refuses_without_the_run_offset_and_takes_it_as_an_option(tmp_path):
    bag = write_run(tmp_path, BIAS, params=False)
    r = run_script(bag)
    assert r.returncode == 1
    assert '_params.yaml' in r.stderr and '--yaw-offset-rad' in r.stderr
    r = run_script(bag, '--yaw-offset-rad', '0.1', '--json')
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)['yaw_offset_rad'] == pytest.approx(0.1 - BIAS, abs=1e-6)


@needs_ros
def test_script_refuses_a_short_run(tmp_path):
    bag = write_run(tmp_path, BIAS, duration_s=10.0)
    r = run_script(bag)
    assert r.returncode == 1
    assert 'not enough straight driving: 7.4 s' in r.stderr and '20 s needed' in r.stderr
