"""Cross-track statistics, checked on the authors' own field logs."""
import numpy as np
import pytest
import yaml

from p2p_nav_core.geo.waypoints import load_waypoints
from p2p_nav_core.runs.evaluation import EvaluationError, error_stats, evaluate_latlon, evaluate_xy

# The figures published with the data (README.upstream.md), measured as: cross-track
# distance of each logged fix to the track polyline, fixes beyond the track ends dropped.
PUBLISHED = {
    'line1.1': (0.345, 0.108),
    'line1.3': (0.198, 0.103),
    'line1.8': (0.359, 0.172),
    'slinger7.1': (0.477, 0.193),
    'slinger8.1': (0.316, 0.190),
}


@pytest.mark.parametrize('run', sorted(PUBLISHED))
def test_authors_logs_reproduce_published_errors(field_data, run):
    runs = yaml.safe_load((field_data / 'runs.yaml').read_text())['runs']
    track = load_waypoints(field_data / 'tracks' / runs[run]['track'])
    log = load_waypoints(field_data / 'logs' / f'{run}.log')
    s = evaluate_latlon(track.latlon, log.latlon, max_plausible_error_m=5.0)
    max_ref, rms_ref = PUBLISHED[run]
    assert s.max_abs_error_m == pytest.approx(max_ref, abs=0.0015)   # published to 1 mm
    assert s.rms_error_m == pytest.approx(rms_ref, abs=0.0015)
    assert s.p95_abs_error_m <= s.max_abs_error_m
    assert 0 < s.n_samples <= len(log)
    assert 0.5 < s.covered_fraction <= 1.0


def test_stats_hand_worked():
    s = error_stats([0.1, -0.2, 0.3, -0.4])
    assert s.max_abs_error_m == pytest.approx(0.4)
    assert s.mean_abs_error_m == pytest.approx(0.25)
    assert s.rms_error_m == pytest.approx(np.sqrt((0.01 + 0.04 + 0.09 + 0.16) / 4))
    assert s.n_samples == 4


def test_positions_beyond_the_ends_are_left_out():
    track = [[0, 0], [10, 0]]
    pos = [[-1, 5.0], [2, 0.1], [5, -0.2], [12, 7.0]]
    s = evaluate_xy(track, pos)
    assert s.n_samples == 2 and s.max_abs_error_m == pytest.approx(0.2)
    assert s.covered_fraction == pytest.approx(0.3)
    assert s.track_length_m == pytest.approx(10.0)


def test_wrong_track_is_reported_not_scored(field_data):
    line = load_waypoints(field_data / 'tracks/track_18mm_line.csv')
    far = line.latlon + [0.00055, 0.00113]       # shifted ~100 m square to the line (NE)
    with pytest.raises(EvaluationError, match='does not lie near'):
        evaluate_latlon(line.latlon, far, max_plausible_error_m=5.0)
    with pytest.raises(EvaluationError):
        evaluate_xy([[0, 0], [1, 0]], [[5, 0], [6, 0]])   # nothing projects onto it
