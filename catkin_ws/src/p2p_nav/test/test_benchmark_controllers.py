"""scripts/benchmark_controllers on a short run: its table, JSON and tuning score (no ROS).

The full benchmark (5 tracks, 7 controllers, seeds 1-5) is a script that prints tables
(docs/benchmark.md); this checks its behaviour on one short track and one seed.
"""
import json
import math
import os

import pytest

from p2p_nav_testing.script_module import load_script

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, '..', '..', '..', '..', 'scripts', 'benchmark_controllers')


@pytest.fixture(scope='module')
def bench():
    return load_script(SCRIPT)


def test_a_short_benchmark_writes_its_table_and_json(bench, tmp_path, capsys):
    out = tmp_path / 'b.json'
    rc = bench.main(['--tracks', 'corner', '--controllers', 'pure_pursuit,mpc', '--seeds', '1',
                     '--jobs', '1', '--json', str(out), '--plot-dir', str(tmp_path)])
    text = capsys.readouterr().out
    assert rc == 0                                  # every run finished
    assert '### corner' in text and '| mpc | 1/1 |' in text
    assert 'mpc solve time (osqp)' in text
    data = json.loads(out.read_text())
    assert data['twin'] == 'default' and data['seeds'] == [1]
    runs = {r['controller']: r for r in data['runs']}
    assert set(runs) == {'pure_pursuit', 'mpc'}
    for r in runs.values():
        assert r['finished']
        # an 8 m leg, the turn in place, an 8 m leg: 16 m at 0.3 m/s, and the pivot
        assert 50.0 < r['time_s'] < 80.0
        assert 0.0 < r['rms_m'] <= r['max_m'] < 0.3
        assert r['compute_us_p50'] > 0.0
        assert len(r['profile']['along_m']) == len(r['profile']['error_m']) > 100
    assert runs['mpc']['solve_us']['p50'] > 0.0 and 'solve_us' not in runs['pure_pursuit']
    assert (tmp_path / 'corner.png').stat().st_size > 1000
    # the ratio column is pure pursuit's own 1.00
    assert '| 1.00 | 1.00 |' in text


def test_smoothness_counts_only_tracking_cycles(bench):
    import numpy as np
    # t, v, omega: two pivot cycles (v = 0) and four tracking ones
    c = np.array([[0.0, 0.0, 1.0], [0.05, 0.0, 1.0], [0.1, 0.3, 0.0], [0.15, 0.3, 1.5],
                  [0.2, 0.3, 0.0], [0.25, 0.3, 0.0]])
    rms, share = bench.smoothness(c, 0.0, 1.0)
    assert rms == pytest.approx(math.sqrt((1.5 ** 2 + 1.5 ** 2 + 0.0) / 3))
    assert share == pytest.approx(0.25)


def test_the_tuning_score_penalises_an_unfinished_run(bench):
    rows = [{'finished': True, 'rms_m': 0.02, 'settled_max_m': 0.05},
            {'finished': False, 'rms_m': 0.1, 'settled_max_m': 0.3}]
    assert bench.score(rows) == pytest.approx((0.07 + 1.1) / 2)


def test_an_unknown_track_or_controller_is_named(bench):
    with pytest.raises(SystemExit, match='unknown track'):
        bench.main(['--tracks', 'moon', '--controllers', 'smc', '--seeds', '1'])
    with pytest.raises(ValueError, match='unknown controller'):
        bench.main(['--tracks', 'line', '--controllers', 'nope', '--seeds', '1'])


def test_the_benchmark_runs_on_a_twin_file(bench, tmp_path, capsys):
    # a twin of a robot pulling hard to one side: the benchmark says so and does worse
    twin = tmp_path / 'twin.yaml'
    twin.write_text('motor_gain_mismatch_frac: 0.05\nimu_heading_bias_rad: 0.05\n')
    out_default, out_twin = tmp_path / 'd.json', tmp_path / 't.json'
    for out, extra in ((out_default, []), (out_twin, ['--twin', str(twin)])):
        rc = bench.main(['--tracks', 'corner', '--controllers', 'smc', '--seeds', '1',
                         '--jobs', '1', '--json', str(out)] + extra)
        assert rc == 0
    assert f'Twin {twin}' in capsys.readouterr().out
    d, t = (json.loads(p.read_text()) for p in (out_default, out_twin))
    assert d['twin'] == 'default' and t['twin'] == str(twin)
    assert t['runs'][0]['rms_m'] > d['runs'][0]['rms_m']


def test_a_misspelt_twin_parameter_is_refused(bench, tmp_path):
    twin = tmp_path / 'twin.yaml'
    twin.write_text('motor_gain_mismatch: 0.05\n')
    with pytest.raises(SystemExit):
        bench.main(['--tracks', 'corner', '--controllers', 'smc', '--twin', str(twin)])
