"""How well a run followed its track: cross-track error statistics.

The error of each position is its signed distance to the track polyline (left of travel
positive); positions whose projection falls before the start or beyond the end of the
track are left out, as in the authors' evaluation of their field logs.
"""
from dataclasses import asdict, dataclass

import numpy as np

from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.geo.polyline import Polyline


class EvaluationError(ValueError):
    """A run that cannot be evaluated against a track (no samples, wrong track)."""


@dataclass(frozen=True)
class ErrorStats:
    """Cross-track error statistics of one run (m), as :func:`error_stats` gives them.

    ``n_samples``: the positions evaluated; ``covered_fraction``: the share of the track's
    length between the first and the last of their stations.
    """

    max_abs_error_m: float
    rms_error_m: float
    mean_abs_error_m: float
    p95_abs_error_m: float
    n_samples: int
    track_length_m: float
    covered_fraction: float

    def as_dict(self):
        """The statistics as a plain dict, field name -> value."""
        return asdict(self)


def error_stats(errors_m, track_length_m=float('nan'), covered_fraction=float('nan')):
    """Statistics of an array of signed errors (metres)."""
    e = np.asarray(errors_m, dtype=float)
    if e.size == 0:
        raise EvaluationError('no samples to evaluate')
    a = np.abs(e)
    return ErrorStats(float(a.max()), float(np.sqrt(np.mean(e ** 2))), float(a.mean()),
                      float(np.percentile(a, 95)), int(e.size), float(track_length_m),
                      float(covered_fraction))


def cross_track_errors(track_xy, positions_xy):
    """Signed errors and along-track stations of the positions that project onto the track.

    ``track_xy``: (N, 2) m or a :class:`Polyline`; ``positions_xy``: (M, 2) m. Returns
    (errors_m, along_m) for the kept positions.
    """
    line = track_xy if isinstance(track_xy, Polyline) else Polyline(track_xy)
    pos = np.asarray(positions_xy, dtype=float).reshape(-1, 2)
    if len(pos) == 0:
        raise EvaluationError('no positions to evaluate')
    r = line.project_many(pos)
    keep = ~(r['before_start'] | r['after_end'])
    return r['cross_track_m'][keep], r['along_track_m'][keep]


def evaluate_xy(track_xy, positions_xy, max_plausible_error_m=None):
    """:class:`ErrorStats` of positions against a track, both in one metric frame.

    ``track_xy``: (N, 2) m or a :class:`Polyline`; ``positions_xy``: (M, 2) m.
    ``max_plausible_error_m``: refuse (instead of reporting a huge error) a run whose
    median error exceeds this, i.e. a log of another track or in another zone.
    """
    line = track_xy if isinstance(track_xy, Polyline) else Polyline(track_xy)
    err, along = cross_track_errors(line, positions_xy)
    if err.size == 0:
        raise EvaluationError('no position projects onto the track (wrong track?)')
    if max_plausible_error_m is not None and np.median(np.abs(err)) > max_plausible_error_m:
        raise EvaluationError(
            f'median distance to the track is {np.median(np.abs(err)):.1f} m: the run does not '
            f'lie near this track (wrong track, or wrong UTM zone?)')
    covered = (along.max() - along.min()) / line.length_m if line.length_m > 0 else 0.0
    return error_stats(err, line.length_m, covered)


def evaluate_latlon(track_latlon, positions_latlon, max_plausible_error_m=None):
    """:class:`ErrorStats` of lat/lon positions against a lat/lon track.

    ``track_latlon``, ``positions_latlon``: (N, 2) degrees, projected in a local frame at
    the track's first point; ``max_plausible_error_m`` as in :func:`evaluate_xy`.
    """
    frame = LocalFrame.from_points(track_latlon)
    return evaluate_xy(frame.points_to_local(track_latlon),
                       frame.points_to_local(positions_latlon), max_plausible_error_m)


def project_positions(track_xy, positions_xy, chunk_size=256):
    """Signed error, station and on-track flag of EVERY position, in chunks.

    The same projection as :func:`cross_track_errors`, but nothing is dropped and the
    memory stays bounded for long runs (a sim's ``ground_truth`` at 50 Hz for minutes).
    ``track_xy``: (N, 2) m or a :class:`Polyline`; ``positions_xy``: (M, 2) m. Returns
    (errors_m, along_m, on_track): on_track is False for positions that project before the
    start or beyond the end of the track.
    """
    line = track_xy if isinstance(track_xy, Polyline) else Polyline(track_xy)
    pos = np.asarray(positions_xy, dtype=float).reshape(-1, 2)
    if len(pos) == 0:
        raise EvaluationError('no positions to evaluate')
    err = np.empty(len(pos))
    along = np.empty(len(pos))
    on = np.empty(len(pos), dtype=bool)
    step = max(1, int(chunk_size))
    for i in range(0, len(pos), step):
        r = line.project_many(pos[i:i + step])
        err[i:i + step] = r['cross_track_m']
        along[i:i + step] = r['along_track_m']
        on[i:i + step] = ~(r['before_start'] | r['after_end'])
    return err, along, on


def evaluate_projected(track_length_m, errors_m, along_m, max_plausible_error_m=None):
    """:class:`ErrorStats` of the errors and stations of the positions kept on the track.

    The second half of :func:`evaluate_xy`, for callers that projected the positions
    themselves (:func:`project_positions`) and need the arrays too (plots, durations).
    """
    err = np.asarray(errors_m, dtype=float)
    along = np.asarray(along_m, dtype=float)
    if err.size == 0:
        raise EvaluationError('no position projects onto the track (wrong track?)')
    med = float(np.median(np.abs(err)))
    if max_plausible_error_m is not None and med > max_plausible_error_m:
        raise EvaluationError(
            f'median distance to the track is {med:.1f} m: the run does not lie near this '
            f'track (wrong track, or wrong UTM zone?)')
    covered = (along.max() - along.min()) / track_length_m if track_length_m > 0 else 0.0
    return error_stats(err, track_length_m, covered)
