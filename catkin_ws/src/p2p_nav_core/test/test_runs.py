"""Run evaluation (p2p_nav_core.runs.run, .bagio and scripts/evaluate_run), on the authors'
field logs and on small bags written here with rosbag's Python API (no master needed)."""
import json
import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import yaml

from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.geo.polyline import resample
from p2p_nav_core.geo.waypoints import load_waypoints
from p2p_nav_core.runs.evaluation import EvaluationError, evaluate_latlon
from p2p_nav_core.runs.run import JSON_KEYS, RunError, evaluate_run, load_log, markdown_table

REPO = pathlib.Path(__file__).resolve().parents[4]
EVALUATE = REPO / 'scripts' / 'evaluate_run'

# The table published with the data (data/field-data/README.upstream.md): max abs, RMS (m).
PUBLISHED = {
    'line1.1': (0.345, 0.108),
    'line1.3': (0.198, 0.103),
    'line1.8': (0.359, 0.172),
    'slinger7.1': (0.477, 0.193),
    'slinger8.1': (0.316, 0.190),
}


def run_script(*args, env=None):
    return subprocess.run([sys.executable, str(EVALUATE), *map(str, args)],
                          capture_output=True, text=True, env=env, timeout=120)


def _track_of(field_data, run):
    runs = yaml.safe_load((field_data / 'runs.yaml').read_text())['runs']
    return field_data / 'tracks' / runs[run]['track']


# ----------------------------------------------------------------------------- field logs

@pytest.mark.parametrize('run', sorted(PUBLISHED))
def test_published_table_through_the_script(field_data, run):
    r = run_script('--track', _track_of(field_data, run),
                   '--log', field_data / 'logs' / f'{run}.log', '--json')
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 1
    d = json.loads(lines[0])
    assert tuple(d) == JSON_KEYS
    max_ref, rms_ref = PUBLISHED[run]
    assert d['max_abs_error_m'] == pytest.approx(max_ref, abs=0.002)
    assert d['rms_error_m'] == pytest.approx(rms_ref, abs=0.002)
    assert d['mean_abs_error_m'] <= d['rms_error_m'] <= d['max_abs_error_m']
    assert d['p95_abs_error_m'] <= d['max_abs_error_m']
    assert d['duration_s'] is None                  # the authors' logs have no stamps
    assert 0.5 < d['covered_fraction'] <= 1.0


def test_line1_1_without_the_workspace_sourced(field_data):
    # logs and CSV tracks need no ROS: the script finds the core next to itself
    env = {'PATH': '/usr/bin:/bin', 'HOME': os.environ.get('HOME', '/tmp'), 'LANG': 'C.UTF-8'}
    r = subprocess.run(['/usr/bin/python3', str(EVALUATE),
                        '--track', field_data / 'tracks/track_18mm_line.csv',
                        '--log', field_data / 'logs/line1.1.log', '--json'],
                       capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d['max_abs_error_m'] == pytest.approx(0.345, abs=0.002)
    assert d['rms_error_m'] == pytest.approx(0.108, abs=0.002)


def test_core_path_equals_evaluate_latlon(field_data):
    track = load_waypoints(field_data / 'tracks/slinger7.csv').latlon
    run = load_log(field_data / 'logs/slinger7.1.log')
    ev = evaluate_run(track, run)
    ref = evaluate_latlon(track, run.latlon, max_plausible_error_m=5.0)
    assert ev.stats == ref
    assert ev.name == 'slinger7.1'
    assert len(ev.errors_m) == ev.stats.n_samples == int(ev.on_track.sum())


def test_several_runs_give_one_json_line_each_in_order(field_data):
    logs = [field_data / 'logs' / f'{r}.log' for r in ('line1.8', 'line1.1', 'line1.3')]
    r = run_script('--track', field_data / 'tracks/track_18mm_line.csv', '--json',
                   '--log', logs[0], logs[1], '--log', logs[2])
    assert r.returncode == 0, r.stderr
    rows = [json.loads(x) for x in r.stdout.splitlines()]
    assert [round(d['max_abs_error_m'], 3) for d in rows] == [0.359, 0.345, 0.198]
    assert all(tuple(d) == JSON_KEYS for d in rows)


def test_markdown_table_one_row_per_run(field_data):
    r = run_script('--track', field_data / 'tracks/track_18mm_line.csv',
                   '--log', field_data / 'logs/line1.1.log',
                   '--log', field_data / 'logs/line1.3.log')
    assert r.returncode == 0, r.stderr
    rows = [x for x in r.stdout.splitlines() if x.startswith('|')]
    assert len(rows) == 4                           # header, rule, two runs
    assert rows[1].startswith('|---')
    cells = [c.strip() for c in rows[2].strip('|').split('|')]
    assert cells[:3] == ['line1.1', '0.345', '0.108']
    assert cells[-1] == 'log'                       # what was scored: a position log
    assert rows[3].split('|')[1].strip() == 'line1.3'


def test_plot_is_a_real_two_panel_figure(field_data, tmp_path):
    import matplotlib.image as mpimg
    out = tmp_path / 's7.png'
    r = run_script('--track', field_data / 'tracks/slinger7.csv',
                   '--log', field_data / 'logs/slinger7.1.log', '--plot', out)
    assert r.returncode == 0, r.stderr
    img = mpimg.imread(str(out))
    h, w = img.shape[:2]
    assert w >= 1000 and 400 <= h < w               # a wide figure, two panels side by side
    rgb = img[..., :3]
    ink = np.any(rgb < 0.9, axis=2)                 # anything not (near) white
    left, right = ink[:, :w // 2], ink[:, w // 2:]
    assert left.mean() > 0.02 and right.mean() > 0.02      # both panels drawn on
    # the red start star: saturated red pixels, in panel (a) only
    red = (rgb[..., 0] > 0.8) & (rgb[..., 1] < 0.25) & (rgb[..., 2] < 0.25)
    assert red[:, :w // 2].sum() > 30
    assert red[:, w // 2:].sum() == 0
    # many distinct colours: lines, text, antialiasing (not a blank or flat image)
    assert len(np.unique((rgb * 255).astype(np.uint8).reshape(-1, 3), axis=0)) > 50


def test_plot_overlays_runs_with_a_legend(field_data, tmp_path):
    from p2p_nav_core.runs.run import plot_evaluations
    track = load_waypoints(field_data / 'tracks/track_18mm_line.csv').latlon
    evs = [evaluate_run(track, load_log(field_data / 'logs' / f'{r}.log'))
           for r in ('line1.1', 'line1.8')]
    out = tmp_path / 'two.png'
    plot_evaluations(evs, out)
    assert out.stat().st_size > 20000


def test_log_of_another_place_is_refused_not_scored(field_data, tmp_path):
    log = load_waypoints(field_data / 'logs/line1.1.log').latlon
    far = tmp_path / 'far.log'                       # the same run 100 m further north-east
    far.write_text(''.join(f'{a + 0.00055},{b + 0.00113}\n' for a, b in log))
    r = run_script('--track', field_data / 'tracks/track_18mm_line.csv', '--log', far, '--json')
    assert r.returncode == 1
    assert r.stdout == ''
    assert 'does not lie near' in r.stderr or 'no position projects' in r.stderr
    assert 'far' in r.stderr


def test_log_in_another_zone_is_refused(field_data, tmp_path):
    log = load_waypoints(field_data / 'logs/line1.1.log').latlon
    other = tmp_path / 'zone.log'                    # 6 degrees east: the next UTM zone
    other.write_text(''.join(f'{a},{b + 6.0}\n' for a, b in log))
    r = run_script('--track', field_data / 'tracks/track_18mm_line.csv', '--log', other)
    assert r.returncode == 1
    assert 'near' in r.stderr or 'projects' in r.stderr


def test_stamped_log_gives_the_duration(tmp_path):
    # a straight 10 m track east; the run drives it 0.05 m left, one fix per 0.5 m, 1 s apart
    f = LocalFrame(50.98, 3.77)
    lat, lon = f.to_geodetic(np.array([0.0, 10.0]), np.array([0.0, 0.0]))
    track = np.column_stack([lat, lon])
    x = np.arange(-1.0, 11.01, 0.5)                  # 25 fixes, 2 before / 2 after the ends
    la, lo = f.to_geodetic(x, np.full_like(x, 0.05))
    stamps = 1000.0 + np.arange(len(x))
    p = tmp_path / 'stamped.log'
    p.write_text(''.join(f'{a:.12f},{b:.12f},{t:.3f}\n' for a, b, t in zip(la, lo, stamps)))
    run = load_log(p)
    assert run.stamps_s is not None and len(run) == 25
    ev = evaluate_run(track, run)
    # kept: x = 0 .. 10 (21 fixes, at stamps 1002 .. 1022) -> 20 s
    assert ev.stats.n_samples == 21
    assert ev.duration_s == pytest.approx(20.0)
    assert ev.stats.max_abs_error_m == pytest.approx(0.05, abs=1e-6)
    assert np.all(ev.errors_m > 0)                   # left of travel is positive
    assert ev.stats.covered_fraction == pytest.approx(1.0)
    assert '| 20.0 |' in markdown_table([ev])
    # a comment with a form feed or a line separator in it is one line, as the waypoint
    # parser reads it: the stamps were read back from lines split elsewhere, and the log
    # was refused ('some lines have a stamp and others not')
    for odd in ('\x0c', '\u2028'):
        q = tmp_path / 'odd.log'
        q.write_text(f'# run notes{odd} page two\n' + p.read_text(), encoding='utf-8')
        assert np.array_equal(load_log(q).stamps_s, run.stamps_s)


def test_mixed_stamps_and_bad_logs_are_refused(tmp_path):
    p = tmp_path / 'mixed.log'
    p.write_text('50.98,3.77,10.0\n50.9801,3.77\n')
    with pytest.raises(RunError, match='some lines have a stamp'):
        load_log(p)
    p.write_text('50.98,3.77,10.0\n50.9801,3.77,9.0\n')
    with pytest.raises(RunError, match='back in time'):
        load_log(p)
    p.write_text('')
    with pytest.raises(RunError, match='empty'):
        load_log(p)
    p.write_text('50.98248-3.77793\n50.98249-3.77794\n')
    with pytest.raises(RunError, match='glued'):
        load_log(p)


def test_usage_errors_exit_2(field_data):
    assert run_script('--track', field_data / 'tracks/slinger7.csv').returncode == 2
    r = run_script('--log', field_data / 'logs/line1.1.log')      # a log needs --track
    assert r.returncode == 2 and '--track' in r.stderr
    r = run_script('--track', field_data / 'tracks/slinger7.csv',
                   '--log', field_data / 'logs/slinger7.1.log', '--plot', 'x.pdf')
    assert r.returncode == 2
    # a figure in a folder that does not exist: said before the work, not a traceback
    # after the table
    r = run_script('--track', field_data / 'tracks/slinger7.csv', '--log',
                   field_data / 'logs/slinger7.1.log', '--plot', '/nonexistent_dir/p.png')
    assert r.returncode == 2 and 'the folder /nonexistent_dir does not exist' in r.stderr
    assert 'Traceback' not in r.stderr and not r.stdout


# ----------------------------------------------------------------------------- recording

def test_record_topic_list():
    from p2p_nav_core.runs.run import record_topics
    robot = record_topics(sim=False)
    for t in ('fix', 'vel', 'imu', 'cmd_vel', 'steering_topic', 'odom', 'reference_path',
              'target_point', 'map_datum', 'track_complete', '/tf', '/diagnostics',
              'run_status', 'gnss_status'):
        assert t in robot
    for node in ('odometry_source', 'point_creator', 'drive_controller'):   # live tuning
        assert f'{node}/parameter_descriptions' in robot
        assert f'{node}/parameter_updates' in robot
    assert 'ground_truth' not in robot                # the truth is the sim's only
    sim = record_topics(sim=True, extra='rosout  /clock fix')
    assert 'ground_truth' in sim and sim[-2:] == ['rosout', '/clock']
    assert sim.count('fix') == 1                       # no duplicates
    with pytest.raises(ValueError):
        record_topics(extra=['~private'])


def test_bag_names_carry_date_time_and_track():
    import datetime
    from p2p_nav_core.runs.run import bag_prefix, safe_name
    when = datetime.datetime(2019, 8, 23, 11, 12, 5)
    p = bag_prefix('/data/runs', '/srv/field/tracks/track 18mm_line.csv', when)
    assert p == '/data/runs/2019-08-23-11-12-05_track_18mm_line'
    assert bag_prefix('~/x', 'slinger7', when).startswith(os.path.expanduser('~/x/'))
    assert safe_name('') == 'run' and safe_name('../..') == 'run'
    assert safe_name('line1.1') == 'line1.1'           # only track-file extensions go
    assert safe_name('a/b/c.waypoint') == 'c'


# ----------------------------------------------------------------------------- bags

try:                     # the bag tests need ROS's Python packages; the rest does not
    import rosbag
    import genpy
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Odometry, Path
    from sensor_msgs.msg import NavSatFix, NavSatStatus
    from std_msgs.msg import Bool
    HAVE_ROS = True
except ImportError:
    HAVE_ROS = False
needs_ros = pytest.mark.skipif(not HAVE_ROS, reason='python3-rosbag is not available')

T0 = 100.0


def _straight_track(tmp_path, length_m=10.0):
    """A 10 m track due north-east at the datum; its file and local frame."""
    datum = (50.9824501559, 3.7779337071)
    f = LocalFrame(*datum)
    xy = np.array([[0.0, 0.0], [length_m / math.sqrt(2), length_m / math.sqrt(2)]])
    lat, lon = f.to_geodetic(xy[:, 0], xy[:, 1])
    path = tmp_path / 'track.csv'
    path.write_text(''.join(f'{a:.12f},{b:.12f}\n' for a, b in zip(lat, lon)))
    return path, f, xy


def _left_offset_points(xy, offset_m, spacing_m=0.1):
    """Points every ``spacing_m`` along the line from spacing_m/2 (none exactly at an end,
    where rounding decides "beyond the end"), ``offset_m`` to its left. Hand calc: the error
    of each is +offset_m exactly; the left normal of direction (1, 1)/sqrt2 is (-1, 1)/sqrt2."""
    length = np.hypot(*(xy[-1] - xy[0]))
    s = np.arange(0.5 * spacing_m, length, spacing_m)
    u = (xy[-1] - xy[0]) / length
    pts = xy[0] + s[:, None] * u
    d = (xy[1] - xy[0]) / np.hypot(*(xy[1] - xy[0]))
    return pts + offset_m * np.array([-d[1], d[0]])


def _odom(x, y, t, frame='map'):
    m = Odometry()
    m.header.stamp = genpy.Time.from_sec(t)
    m.header.frame_id = frame
    m.child_frame_id = 'base_link'
    m.pose.pose.position.x, m.pose.pose.position.y = x, y
    m.pose.pose.orientation.w = 1.0
    return m


def _fix(lat, lon, t, status=2):          # 2 = NavSatStatus.STATUS_GBAS_FIX
    m = NavSatFix()
    m.header.stamp = genpy.Time.from_sec(t)
    m.header.frame_id = 'gps'
    m.status.status = status
    m.latitude, m.longitude = lat, lon
    return m


def write_bag(path, frame, xy, gt_offset=0.1, fix_offset=-0.2, ns='', with_gt=True,
              with_fix=True, with_datum=True, with_path=True, complete_at=None,
              after_complete_offset=None, t0=T0, gt_latency_s=0.0):
    """A bag like a sim run: ground_truth (map, 10 Hz) gt_offset left of the track, fix
    fix_offset left (negative: right), latched map_datum and reference_path, track_complete.
    ground_truth is received gt_latency_s after its stamp.
    Returns the number of position messages written per topic."""
    gt = _left_offset_points(xy, gt_offset)
    fx = _left_offset_points(xy, fix_offset)
    counts = {}
    with rosbag.Bag(str(path), 'w') as bag:
        t_first = genpy.Time.from_sec(t0)
        if with_datum:
            d = _fix(frame.datum_lat, frame.datum_lon, t0)
            bag.write(f'{ns}/map_datum', d, t_first)
        if with_path:
            p = Path()
            p.header.frame_id = 'map'
            p.header.stamp = t_first
            for x, y in resample(xy, 0.5):
                ps = PoseStamped()
                ps.header.frame_id = 'map'
                ps.pose.position.x, ps.pose.position.y = x, y
                ps.pose.orientation.w = 1.0
                p.poses.append(ps)
            bag.write(f'{ns}/reference_path', p, t_first)
        if complete_at is not None:
            bag.write(f'{ns}/track_complete', Bool(False), t_first)
        n = len(gt)
        for i in range(n):
            t = t0 + 0.1 * i
            if with_gt:
                bag.write(f'{ns}/ground_truth', _odom(gt[i, 0], gt[i, 1], t),
                          genpy.Time.from_sec(t + gt_latency_s))
                counts['ground_truth'] = counts.get('ground_truth', 0) + 1
            if with_fix:
                lat, lon = frame.to_geodetic(fx[i, 0], fx[i, 1])
                bag.write(f'{ns}/fix', _fix(lat, lon, t), genpy.Time.from_sec(t))
                counts['fix'] = counts.get('fix', 0) + 1
        if with_fix:                              # a NO_FIX message is skipped, not counted
            bad = _fix(float('nan'), float('nan'), t0 + 0.1 * n, NavSatStatus.STATUS_NO_FIX)
            bag.write(f'{ns}/fix', bad, genpy.Time.from_sec(t0 + 0.1 * n))
        if complete_at is not None:
            tc = genpy.Time.from_sec(t0 + complete_at)
            bag.write(f'{ns}/track_complete', Bool(True), tc)
            if after_complete_offset is not None:
                # the robot sits 1 m off the line after the end: must not be scored
                for k in range(20):
                    t = t0 + complete_at + 0.05 + 0.1 * k
                    x, y = xy[0] + 0.5 * (xy[1] - xy[0])
                    bag.write(f'{ns}/ground_truth', _odom(x - after_complete_offset, y, t),
                              genpy.Time.from_sec(t))
    return counts


@pytest.fixture
def sim_bag(tmp_path):
    track, frame, xy = _straight_track(tmp_path)
    bag = tmp_path / 'run.bag'
    counts = write_bag(bag, frame, xy)
    return track, bag, frame, xy, counts


@needs_ros
def test_bag_ground_truth_is_preferred(sim_bag):
    track, bag, _, _, counts = sim_bag
    r = run_script('--track', track, '--bag', bag, '--json')
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    # every ground-truth position lies 0.10 m left of the line: max = RMS = mean = 0.10
    assert d['max_abs_error_m'] == pytest.approx(0.1, abs=1e-6)
    assert d['rms_error_m'] == pytest.approx(0.1, abs=1e-6)
    assert d['mean_abs_error_m'] == pytest.approx(0.1, abs=1e-6)
    # 100 positions at 0.05, 0.15 .. 9.95 m along, all projecting onto the 10 m line
    assert d['n_samples'] == counts['ground_truth'] == 100
    assert d['duration_s'] == pytest.approx(9.9, abs=1e-6)     # 100 positions at 10 Hz
    assert d['covered_fraction'] == pytest.approx(0.99, abs=1e-6)
    assert d['track_length_m'] == pytest.approx(10.0, abs=1e-6)


@needs_ros
def test_bag_fix_topic_by_choice(sim_bag):
    from p2p_nav_core.runs.bagio import read_bag_run
    track, bag, _, _, counts = sim_bag
    run = read_bag_run(str(bag), topic='fix')
    assert run.topic == '/fix'
    assert len(run) == counts['fix']                  # the NO_FIX message is skipped
    ev = evaluate_run(load_waypoints(track).latlon, run)
    assert ev.stats.max_abs_error_m == pytest.approx(0.2, abs=1e-6)
    assert np.all(ev.errors_m < 0)                    # right of travel is negative


@needs_ros
def test_bag_without_track_uses_its_reference_path(sim_bag):
    _, bag, _, _, _ = sim_bag
    r = run_script('--bag', bag, '--json')
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d['max_abs_error_m'] == pytest.approx(0.1, abs=1e-5)
    assert d['track_length_m'] == pytest.approx(10.0, abs=1e-5)


@needs_ros
def test_bag_positions_after_track_complete_left_out(tmp_path):
    from p2p_nav_core.runs.bagio import read_bag_run
    track, frame, xy = _straight_track(tmp_path)
    bag = tmp_path / 'done.bag'
    counts = write_bag(bag, frame, xy, complete_at=10.0, after_complete_offset=1.0)
    run = read_bag_run(str(bag))
    assert len(run) == counts['ground_truth']
    ev = evaluate_run(load_waypoints(track).latlon, run)
    assert ev.stats.max_abs_error_m == pytest.approx(0.1, abs=1e-6)
    untrimmed = read_bag_run(str(bag), trim_at_complete=False)
    assert len(untrimmed) == counts['ground_truth'] + 20
    assert evaluate_run(load_waypoints(track).latlon, untrimmed).stats.max_abs_error_m > 0.7


@needs_ros
def test_bag_standstill_before_the_first_motion_left_out(tmp_path):
    from p2p_nav_core.runs.bagio import read_bag_run
    track, frame, xy = _straight_track(tmp_path)
    pts = _left_offset_points(xy, 0.1)
    bag = tmp_path / 'start.bag'
    with rosbag.Bag(str(bag), 'w') as b:
        b.write('/map_datum', _fix(frame.datum_lat, frame.datum_lon, T0), genpy.Time.from_sec(T0))
        for i in range(30):              # 3 s held at the start, 0.5 m left of the line
            m = _odom(pts[0, 0] - 0.5 / math.sqrt(2), pts[0, 1] + 0.5 / math.sqrt(2), T0 + 0.1 * i)
            b.write('/ground_truth', m, genpy.Time.from_sec(T0 + 0.1 * i))
        for i, (x, y) in enumerate(pts):
            t = T0 + 3.0 + 0.1 * i
            m = _odom(x, y, t)
            m.twist.twist.linear.x = 1.0  # moving
            b.write('/ground_truth', m, genpy.Time.from_sec(t))
    ev = evaluate_run(load_waypoints(track).latlon, read_bag_run(str(bag)))
    assert ev.stats.n_samples == len(pts)
    assert ev.stats.max_abs_error_m == pytest.approx(0.1, abs=1e-6)
    full = evaluate_run(load_waypoints(track).latlon, read_bag_run(str(bag),
                                                                   trim_at_complete=False))
    assert full.stats.n_samples == len(pts) + 30
    assert full.stats.max_abs_error_m == pytest.approx(0.6, abs=1e-6)


@needs_ros
def test_bag_in_a_namespace_and_several_robots(tmp_path):
    from p2p_nav_core.runs.bagio import read_bag_run
    track, frame, xy = _straight_track(tmp_path)
    bag = tmp_path / 'ns.bag'
    write_bag(bag, frame, xy, ns='/robot1')
    run = read_bag_run(str(bag))
    assert run.topic == '/robot1/ground_truth' and run.track_latlon is not None
    two = tmp_path / 'two.bag'
    write_bag(two, frame, xy, ns='/robot1')
    with rosbag.Bag(str(two), 'a') as b:
        b.write('/robot2/fix', _fix(frame.datum_lat, frame.datum_lon, 1.0),
                genpy.Time.from_sec(1.0))
    with pytest.raises(RunError, match='several topics match'):
        read_bag_run(str(two), topic='fix')
    assert read_bag_run(str(two), topic='/robot1/fix').topic == '/robot1/fix'


@needs_ros
def test_split_set_is_read_as_one_run(tmp_path):
    from p2p_nav_core.runs.bagio import expand_bag_paths, read_bag_run
    track, frame, xy = _straight_track(tmp_path)
    first = np.array([xy[0], xy[0] + 0.5 * (xy[1] - xy[0])])
    second = np.array([first[1], xy[1]])
    c0 = write_bag(tmp_path / 'run_0.bag', frame, first, with_fix=False)
    c1 = write_bag(tmp_path / 'run_1.bag', frame, second, with_fix=False, with_datum=False,
                   with_path=False, t0=T0 + 100)
    assert expand_bag_paths(str(tmp_path / 'run')) == [str(tmp_path / 'run_0.bag'),
                                                       str(tmp_path / 'run_1.bag')]
    run = read_bag_run(str(tmp_path / 'run'))
    assert len(run) == c0['ground_truth'] + c1['ground_truth']
    assert run.name == 'run'
    ev = evaluate_run(load_waypoints(track).latlon, run)
    # 0.05 .. 4.95 m and 5.05 .. 9.95 m along: 9.9 of 10 m; stamps 100 .. 204.9 s
    assert ev.stats.covered_fraction == pytest.approx(0.99, abs=1e-6)
    assert ev.duration_s == pytest.approx(104.9, abs=1e-6)


@needs_ros
def test_bag_missing_topic_is_reported(sim_bag):
    track, bag, _, _, _ = sim_bag
    r = run_script('--track', track, '--bag', bag, '--topic', 'gps_fix')
    assert r.returncode == 1
    assert "no topic 'gps_fix'" in r.stderr and '/ground_truth' in r.stderr   # lists topics


@needs_ros
def test_bag_without_positions_is_reported(tmp_path):
    track, frame, xy = _straight_track(tmp_path)
    bag = tmp_path / 'nopos.bag'
    write_bag(bag, frame, xy, with_gt=False, with_fix=False)
    r = run_script('--track', track, '--bag', bag)
    assert r.returncode == 1
    assert 'neither ground_truth nor fix' in r.stderr


@needs_ros
def test_empty_bag_is_reported(tmp_path):
    track, _, _ = _straight_track(tmp_path)
    bag = tmp_path / 'empty.bag'
    rosbag.Bag(str(bag), 'w').close()
    r = run_script('--track', track, '--bag', bag, '--json')
    assert r.returncode == 1 and r.stdout == ''
    assert 'empty bag' in r.stderr


@needs_ros
def test_ground_truth_without_datum_is_refused_unless_given(tmp_path):
    from p2p_nav_core.runs.bagio import read_bag_run
    track, frame, xy = _straight_track(tmp_path)
    bag = tmp_path / 'nodatum.bag'
    write_bag(bag, frame, xy, with_datum=False, with_fix=False)
    with pytest.raises(RunError, match='no map_datum'):
        read_bag_run(str(bag))
    run = read_bag_run(str(bag), datum=(frame.datum_lat, frame.datum_lon))
    ev = evaluate_run(load_waypoints(track).latlon, run)
    assert ev.stats.max_abs_error_m == pytest.approx(0.1, abs=1e-6)


@needs_ros
def test_ground_truth_in_another_frame_is_refused(tmp_path):
    from p2p_nav_core.runs.bagio import read_bag_run
    _, frame, _ = _straight_track(tmp_path)
    bag = tmp_path / 'odomframe.bag'
    with rosbag.Bag(str(bag), 'w') as b:
        b.write('/map_datum', _fix(frame.datum_lat, frame.datum_lon, 1.0),
                genpy.Time.from_sec(1.0))
        b.write('/ground_truth', _odom(1.0, 1.0, 1.0, frame='odom'), genpy.Time.from_sec(1.0))
    with pytest.raises(RunError, match="frame 'odom'"):
        read_bag_run(str(bag))


@needs_ros
def test_unclosed_and_missing_bags_are_reported(tmp_path):
    from p2p_nav_core.runs.bagio import read_bag_run
    active = tmp_path / 'x.bag.active'
    active.write_bytes(b'#ROSBAG V2.0\n')
    with pytest.raises(RunError, match='reindex'):
        read_bag_run(str(active))
    with pytest.raises(RunError, match='no such bag'):
        read_bag_run(str(tmp_path / 'nothing'))
    junk = tmp_path / 'junk.bag'
    junk.write_text('not a bag\n')
    with pytest.raises(RunError, match='not a readable rosbag'):
        read_bag_run(str(junk))
    assert issubclass(RunError, EvaluationError)


@needs_ros
@pytest.mark.parametrize('latency_s', [0.0, 0.5])
def test_live_parameter_changes_are_placed_along_the_track(tmp_path, latency_s):
    # the sim's bag with odometry_source's parameter_updates: the latched start, then k2
    # at 3.0 s and vr at 6.0 s; ground truth moves 0.1 m per 0.1 s from 0.05 m along, so the
    # changes land at 3.05 and 6.05 m (the positions received nearest in time). With the
    # positions received 0.5 s after their stamps, a change received at 3.0 s meets the
    # position stamped 2.5 s (2.55 m): it is placed by receipt, as it was recorded.
    from dynamic_reconfigure.msg import Config, DoubleParameter, StrParameter

    from p2p_nav_core.runs.bagio import read_bag_run
    track, frame, xy = _straight_track(tmp_path)
    bag_path = tmp_path / 'tuned.bag'
    write_bag(bag_path, frame, xy, gt_latency_s=latency_s)

    def config(k2, vr):
        c = Config()
        c.doubles = [DoubleParameter('k2', k2), DoubleParameter('vr', vr)]
        c.strs = [StrParameter('controller', 'smc')]
        return c

    with rosbag.Bag(str(bag_path), 'a') as bag:
        for t, k2, vr in ((T0, 0.12, 0.3), (T0 + 3.0, 0.3, 0.3), (T0 + 6.0, 0.3, 0.35)):
            bag.write('/odometry_source/parameter_updates', config(k2, vr),
                      genpy.Time.from_sec(t))
    run = read_bag_run(str(bag_path))
    assert [c.text() for c in run.parameter_changes] == [
        'odometry_source: k2 0.12 -> 0.3', 'odometry_source: vr 0.3 -> 0.35']
    ev = evaluate_run(load_waypoints(track).latlon, run)
    expected = [round(3.05 - latency_s, 2), round(6.05 - latency_s, 2)]
    assert [round(s, 2) for s, _ in ev.change_stations] == expected
    out = tmp_path / 'tuned.png'
    r = run_script('--track', track, '--bag', bag_path, '--plot', out)
    assert r.returncode == 0, r.stderr
    assert (f'at {expected[0]:.2f} m along the track (t {3.0 - latency_s:.1f} s into the run) '
            'odometry_source: k2 0.12 -> 0.3' in r.stdout), r.stdout
    assert '| /ground_truth |' in r.stdout             # the scored topic, in the table
    assert out.stat().st_size > 10000


def test_teach_command_names_the_bag_or_the_split_set_and_reads_fix():
    from p2p_nav_core.runs.run import teach_command
    p = '/runs/2026-12-15-19-40-02_teach'
    assert teach_command(p, [p + '.bag'], 'make_track') == (
        f'make_track -o {p}_track.csv --from-run {p}.bag --topic fix')
    # a split set is read by its prefix; a path with a space is quoted for the shell
    assert teach_command(p, [p + '_0.bag', p + '_1.bag'], '/my repo/scripts/make_track') == (
        f"'/my repo/scripts/make_track' -o {p}_track.csv --from-run {p} --topic fix")
    assert teach_command(p, []) is None
