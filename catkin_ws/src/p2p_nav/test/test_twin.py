"""The calibrated twin: field runs, predictions, twin_predict and calibrate_twin (no ROS).

The full fit (scripts/calibrate_twin, ~40 min on 2 cores) is a script that writes
config/twin_field.yaml and docs/twin.md; these tests check its pieces and a tiny fit.
"""
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from p2p_nav import twin as T
from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.runs.run import load_log
from p2p_nav_testing.script_module import load_script

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..', '..', '..'))
SCRIPTS = os.path.join(REPO, 'scripts')
LINE = os.path.join(T.FIELD_DIR, 'tracks', 'track_18mm_line.csv')
LOG = os.path.join(T.FIELD_DIR, 'logs', 'line1.1.log')


def test_the_ten_field_runs_and_their_parameters():
    runs = T.load_field_runs()
    assert [r.name for r in runs][:2] == ['line1.1', 'line1.2'] and len(runs) == 10
    r = runs[0]
    assert r.gains == {'k1': 0.6, 'k2': 0.6, 'k3': 0.0, 'vr': 0.4}
    assert r.point == {'d_switch': 0.5, 'd_e_switch': 100, 'arrlength': 30}
    assert os.path.isfile(r.track_file) and os.path.isfile(r.log_file)


def test_field_scores_are_evaluate_runs():
    # evaluate_run --track track_18mm_line.csv --log line1.1.log: max 0.345, RMS 0.108 m;
    # the error swings with a 5.3 m wavelength (issue 13: 3-8 m on this run)
    stats, err, along = T.field_scores(T.load_field_runs()[0])
    assert stats['max_abs_error_m'] == pytest.approx(0.3453, abs=1e-3)
    assert stats['rms_error_m'] == pytest.approx(0.1080, abs=1e-3)
    assert 3.0 <= stats['wavelength_m'] <= 8.0
    # 4.1 cm per fix over one-second windows: 0.41 m/s at the logs' 10 Hz, vr 0.4
    assert stats['fix_step_m'] == pytest.approx(0.0414, abs=1e-3)
    assert len(err) == len(along) == 410


def test_the_start_pose_is_the_logs():
    frame = LocalFrame(50.98, 3.78)
    x, y, theta = T.log_start(LOG, frame)
    first = frame.points_to_local(load_log(LOG).latlon[:1])[0]
    assert math.hypot(x - first[0], y - first[1]) < 0.02
    # the field line runs north-west (127 deg ENU): its heading from first to last point
    track = frame.points_to_local(np.loadtxt(LINE, delimiter=','))
    line_heading = math.atan2(*(track[-1] - track[0])[::-1])
    assert abs(math.remainder(theta - line_heading, 2 * math.pi)) < 0.15


@pytest.mark.parametrize('gains', [{'k1': 0.6, 'k2': 0.6, 'k3': 0.0, 'vr': 0.4},
                                   {'k1': 0.2, 'k2': 0.2, 'k3': 0.05, 'vr': 0.3}])
def test_the_twin_without_its_errors_sits_where_the_authors_axes_put_it(gains):
    # the calibrated twin with no heading error, no GPS noise and matched motors: what is
    # left of its mean offset is the authors' software (software_offset_m)
    twin = dict(T.load_twin(), imu_heading_wander_rad=0.0, imu_heading_drift_rad_per_sqrt_s=0.0,
                imu_heading_bias_rad=0.0, imu_heading_hard_iron_rad=0.0,
                imu_gyro_noise_radps=0.0, gps_fix_noise_m=0.0, motor_gain_mismatch_frac=0.0)
    _, err, along, _ = T.predict_once(LINE, None, twin, 1, gains=gains)
    run = T.FieldRun('line', LINE, LOG, gains, {'d_switch': 0.5, 'arrlength': 30})
    expected = T.software_offset_m(run)
    # (on line1.1's gains 0.157 m, on line1.7's 0.087 m)
    assert 0.05 < expected < 0.2
    mid = (along > 6.0) & (along < 14.0)
    assert float(np.mean(err[mid])) == pytest.approx(expected, abs=0.01)


def test_a_prediction_scores_the_twins_fixes_like_a_field_log():
    stats, err, along, result = T.predict_once(LINE, LOG, {}, 1, gains={'k1': 0.6, 'k2': 0.6,
                                                                     'k3': 0.0, 'vr': 0.4})
    assert stats['finished'] and result.finished
    # 10 Hz fixes over a ~26 s run, the ends trimmed
    assert 200 < len(err) < len(result.fixes)
    assert stats['rms_error_m'] == pytest.approx(float(np.sqrt(np.mean(err ** 2))))
    # the authors' software (their eq. 1 axes) holds even the default sim (config/sim.yaml)
    # to the left of the line: eq. 5's omega is zero at a heading error of -0.156 rad to
    # the look-ahead point, the target's standing k2 atan(v_r d) (d = y_e, the target about
    # d_switch ahead) against k2 + k3 + v_r^2 / (1 + (v_r d)^2), which on the line is
    # -atan(e / L) with L 1.007 m (the target and 29 points of 1.78 cm): e = 0.157 m
    # (software_offset_m; the default sim's errors move it a little)
    mid = (along > 3.0) & (along < 14.0)
    assert float(np.mean(err[mid])) == pytest.approx(0.157, abs=0.03)
    # ... and the SMC's k1 sat(x_e) is then k1 e: v = 0.4 + 0.6 * 0.16 = 0.50 m/s,
    # 4.8 cm per 10 Hz fix after sim.yaml's 3 % slip and motor gains
    assert stats['fix_step_m'] == pytest.approx(0.048, abs=0.004)
    # today's software holds the line within a few cm, at v_r + k1 d_switch (0.7 m/s)
    today = T.predict_once(LINE, LOG, {}, 1, gains={'k1': 0.6, 'k2': 0.6, 'k3': 0.0,
                                                     'vr': 0.4}, software={})[0]
    assert today['max_abs_error_m'] < 0.1 and today['fix_step_m'] > 0.06
    # a twin with a wandering compass swings about that offset, from the same start
    wander = T.predict_once(LINE, LOG, {'imu_heading_wander_rad': 0.15,
                                        'imu_heading_wander_time_s': 2.0}, 1,
                            gains={'k1': 0.6, 'k2': 0.6, 'k3': 0.0, 'vr': 0.4})[1]
    assert np.std(wander) > 2 * np.std(err)


def test_every_fitted_parameter_is_one_of_fake_robots():
    from fake_robot.config import GPS_PARAMS, IMU_PARAMS, PLANT_PARAMS
    known = set(PLANT_PARAMS) | set(GPS_PARAMS) | set(IMU_PARAMS)
    assert {p.name for p in T.PARAMETERS} <= known
    for p in T.PARAMETERS:
        assert p.bound and p.unit, p.name


def test_twin_field_yaml_is_inside_its_bounds():
    with open(T.TWIN_YAML) as f:
        twin = yaml.safe_load(f)
    bounds = {p.name: p for p in T.PARAMETERS}
    assert set(twin) == set(bounds)
    for name, value in twin.items():
        assert bounds[name].lo <= value <= bounds[name].hi, name


def test_a_design_stays_in_its_bounds_and_its_box():
    twins = T.design(8, 3)
    for p in T.PARAMETERS:
        v = [t[p.name] for t in twins]
        assert min(v) >= p.lo and max(v) <= p.hi
    local = T.design(8, 4, centre=twins[0], half_width=0.1)
    for p in T.PARAMETERS:
        for t in local:
            d = t[p.name] - twins[0][p.name]
            if p.periodic:      # an angle: the box wraps round the circle
                d = math.remainder(d, p.hi - p.lo)
                assert p.lo <= t[p.name] <= p.hi
            assert abs(d) <= 0.1 * (p.hi - p.lo) + 1e-12


def _run(*args):
    env = dict(os.environ, OPENBLAS_NUM_THREADS='1')
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env,
                          timeout=300)


def test_twin_predict_json(tmp_path):
    p = _run(os.path.join(SCRIPTS, 'twin_predict'), '--track', LINE, '--start-from-log', LOG,
             '--k1', '0.6', '--k2', '0.6', '--k3', '0', '--vr', '0.4', '--seeds', '3',
             '--jobs', '2', '--json')
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert set(out) == {'max_abs_error_m', 'rms_error_m', 'p95_abs_error_m', 'wavelength_m',
                        'fix_step_m', 'finished', 'seeds'}
    assert out['seeds'] == 3 and out['finished'] is True
    for k in ('max_abs_error_m', 'rms_error_m', 'p95_abs_error_m', 'wavelength_m',
              'fix_step_m'):
        b = out[k]
        assert set(b) == {'median', 'p05', 'p95', 'min', 'max'}
        assert b['min'] <= b['p05'] <= b['median'] <= b['p95'] <= b['max']
    assert out['rms_error_m']['median'] <= out['max_abs_error_m']['median']


def test_loop_speed_reports_cpu_and_sim_time_of_both_sims():
    p = _run(os.path.join(SCRIPTS, 'loop_speed'), '--seeds', '1', '--json')
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out['seeds'] == 1 and out['track'] == LINE
    for sim in ('default', 'twin'):
        r = out[sim]
        assert 0.0 < r['best_s'] <= r['median_s']
        assert 40.0 < r['sim_s'] < 50.0          # the field line: about 43-46 s to its end
        assert r['x_real_time'] == pytest.approx(r['sim_s'] / r['best_s'])
    p = _run(os.path.join(SCRIPTS, 'loop_speed'), '--seeds', '0')
    assert p.returncode == 2 and 'must be >= 1' in p.stderr
    p = _run(os.path.join(SCRIPTS, 'loop_speed'), '--track', '/nonexistent/track.csv')
    assert p.returncode == 2 and 'no such file: /nonexistent/track.csv' in p.stderr


def test_twin_predict_refuses_bad_input(tmp_path):
    bad = tmp_path / 'bad.log'
    bad.write_text('50.98,3.78\nnot a position\n')
    p = _run(os.path.join(SCRIPTS, 'twin_predict'), '--track', LINE, '--start-from-log',
             str(bad), '--seeds', '1', '--jobs', '1')
    assert p.returncode == 1 and 'bad.log:2' in p.stderr
    p = _run(os.path.join(SCRIPTS, 'twin_predict'), '--track', str(tmp_path / 'none.csv'),
             '--start-from-log', LOG)
    assert p.returncode == 2 and 'none.csv' in p.stderr


def test_a_tiny_calibration_writes_a_twin_inside_its_bounds(tmp_path, capsys):
    # two of the field runs (the full fit on ten takes ~42 min; this checks the behaviour)
    field = tmp_path / 'field'
    field.mkdir()
    for d in ('tracks', 'logs'):
        (field / d).symlink_to(os.path.join(T.FIELD_DIR, d))
    with open(T.RUNS_YAML) as f:
        runs = yaml.safe_load(f)
    runs['runs'] = {k: runs['runs'][k] for k in ('line1.1', 'line1.7')}
    (field / 'runs.yaml').write_text(yaml.safe_dump(runs))
    cal = load_script(os.path.join(SCRIPTS, 'calibrate_twin'))
    out_yaml, out_doc = tmp_path / 'twin.yaml', tmp_path / 'twin.md'
    out_doc.write_text('old tables\n' + cal.KEEP_MARKER + '\nmy reading\n')
    rc = cal.main(['--runs', str(field / 'runs.yaml'), '--design', '3', '--local', '2',
                   '--fit-seeds', '1', '--seeds', '2', '--no-ablation', '--jobs', '2',
                   '--out-yaml', str(out_yaml), '--out-doc', str(out_doc),
                   '--plot-dir', str(tmp_path / 'plots')])
    assert rc == 0
    twin = yaml.safe_load(out_yaml.read_text())
    for p in T.PARAMETERS:
        assert p.lo <= twin[p.name] <= p.hi
    doc = out_doc.read_text()
    assert '## Leave-one-out' in doc and '| line1.1 |' in doc and '| line1.7 |' in doc
    # the hand-written part is kept, the old tables are not
    assert doc.endswith(cal.KEEP_MARKER + '\nmy reading\n') and 'old tables' not in doc
    assert len(list((tmp_path / 'plots').glob('*.png'))) == 2
    assert 'runs pass all three' in capsys.readouterr().out


def test_a_leave_one_out_fit_never_looks_at_its_held_out_run():
    cal = load_script(os.path.join(SCRIPTS, 'calibrate_twin'))
    rng = np.random.default_rng(2)
    losses = rng.random((20, 10))
    keep = [j for j in range(10) if j != 3]
    best = cal.fit_index(losses, keep)
    assert best == int(np.argmin(losses[:, keep].sum(axis=1)))
    worse = losses.copy()
    worse[best, 3] = 1e9            # the held-out run's column can say anything
    worse[:, 3] = rng.random(20) * 100
    assert cal.fit_index(worse, keep) == best


def test_load_twin_refuses_a_misspelt_parameter(tmp_path):
    bad = tmp_path / 'twin.yaml'
    bad.write_text('imu_heading_wandr_rad: 0.1\n')
    with pytest.raises(T.TwinError, match='imu_heading_wandr_rad'):
        T.load_twin(str(bad))


def test_load_field_runs_names_the_run_and_the_field(tmp_path):
    bad = tmp_path / 'runs.yaml'
    bad.write_text('runs:\n  r1: {track: a.csv, k1: 0.6, k2: fast, k3: 0, vr: 0.4}\n')
    with pytest.raises(T.TwinError, match="run 'r1': k2 is not a number"):
        T.load_field_runs(str(bad))
    bad.write_text('runs:\n  r1: {track: a.csv, k1: 0.6}\n')
    with pytest.raises(T.TwinError, match="run 'r1' has no k2"):
        T.load_field_runs(str(bad))


def test_sim_launch_twin_field_loads_the_twin_over_sim_yaml():
    # roslaunch's own loader, no master: twin:=field gives fake_robot the twin's values and
    # keeps config/sim.yaml's for the rest; the default twin is config/sim.yaml alone
    xmlloader = pytest.importorskip('roslaunch.xmlloader')
    from roslaunch.config import ROSLaunchConfig
    launch = os.path.join(REPO, 'catkin_ws', 'src', 'p2p_nav', 'launch', 'sim.launch')

    def params(*argv):
        cfg = ROSLaunchConfig()
        xmlloader.XmlLoader().load(launch, cfg, argv=['sim.launch', *argv], verbose=False)
        return {k: p.value for k, p in cfg.params.items()}

    twin = T.load_twin()
    with open(os.path.join(REPO, 'config', 'sim.yaml')) as f:
        sim = yaml.safe_load(f)
    field, default = params('twin:=field'), params()
    for name, value in twin.items():
        assert field[f'/fake_robot/{name}'] == pytest.approx(value), name
        assert default[f'/fake_robot/{name}'] == pytest.approx(sim[name]), name
    assert field['/fake_robot/step_s'] == sim['step_s']
    # the nodes keep robot.yaml: today's software on the twin
    assert field['/odometry_source/heading_bias_time_constant_s'] == \
        default['/odometry_source/heading_bias_time_constant_s']


def test_the_authors_axes_must_be_set_on_both_nodes():
    from p2p_nav import loop_setup
    from p2p_nav_runtime.params import ParamError
    # point_creator answering in the authors' axes to an odometry_source that rebuilds the
    # target in the paper's: the loop refuses it, naming the parameter
    with pytest.raises(ParamError, match='authors_axes'):
        loop_setup.setup(LINE, 1, {'point_creator': {'authors_axes': True}})
    assert T.AUTHORS_SOFTWARE['odometry_source']['authors_axes'] is True
    assert T.AUTHORS_SOFTWARE['point_creator']['authors_axes'] is True


def test_the_authors_pose_reaches_the_loop():
    from p2p_nav import loop_setup
    settings = loop_setup.setup(LINE, 1, None)[2]
    assert settings.authors_pose is False                # robot.yaml: today's filter
    settings = loop_setup.setup(LINE, 1, {'odometry_source': {'authors_pose': True}})[2]
    assert settings.authors_pose is True
    # the fit with it predicted the held-out runs worse: kept as an option, not in the twin
    assert 'authors_pose' not in T.AUTHORS_SOFTWARE['odometry_source']


def test_the_authors_omega_reaches_the_loop():
    from p2p_nav import loop_setup
    assert loop_setup.setup(LINE, 1, None)[2].authors_omega is False     # robot.yaml
    over = {'odometry_source': {'authors_omega': True}}
    assert loop_setup.setup(LINE, 1, over)[2].authors_omega is True
    # the fit with it found a worse twin: kept as an option, not in the twin
    assert 'authors_omega' not in T.AUTHORS_SOFTWARE['odometry_source']


def test_a_run_from_its_log_is_abandoned_at_three_times_the_log():
    # line1.1's log: its fixes at 10 Hz; the loop gives up at 3 times that (at least 60 s)
    n = len(load_log(LOG).latlon)
    over = json.dumps({'fake_robot': {}}, sort_keys=True)
    settings = T._prepare(LINE, LOG, over)[2]
    assert settings.max_time_s == pytest.approx(max(60.0, 3.0 * n / 10.0))
    assert settings.max_time_s < 600.0
    assert T._prepare(LINE, None, over)[2].max_time_s == 600.0     # sim.launch's start
