"""Speed caps on a controller's command: one rule to cap, one for the end of the line.

A cap must not change where the robot goes, only how fast: :func:`limit_speed` scales the
forward speed and the turn rate by the same factor, so the path's curvature omega / v is
kept. :func:`approach_speed` is the cap on the approach to the track's last point: a
constant deceleration down to a floor above the DAC dead band (below about 0.17 m/s both
wheels get 0 and the robot stops short), then the stop at the point itself (point_creator's
``~end_tolerance_m``).
"""
import math

# The curvature caps (curvature_speed): the lateral acceleration of a light robot on grass
# that keeps its wheels from side-slipping, and the pivot's own turn rate (the wheels at
# -/+ 0.23 m/s); with v_r 0.3 m/s they bind only on bends tighter than 0.3 m radius, and
# at fuzzy_pid's up to 0.88 m/s on bends tighter than 2.6 m (v^2 / a).
DEFAULT_MAX_LATERAL_ACCEL_MPS2 = 0.3
DEFAULT_MAX_TURN_RATE_RADPS = 1.0
DEFAULT_CURVATURE_PREVIEW_S = 1.5

DEFAULT_END_DECEL_MPS2 = 0.1
DEFAULT_END_SPEED_MPS = 0.2


def limit_speed(v_mps, omega_radps, v_max_mps):
    """(v, omega) with |v| at most ``v_max_mps`` (>= 0; inf: no cap), the curvature kept."""
    if not v_max_mps >= 0.0:
        raise ValueError(f'v_max_mps must be >= 0, got {v_max_mps}')
    if abs(v_mps) <= v_max_mps:
        return v_mps, omega_radps
    k = v_max_mps / abs(v_mps)
    return v_mps * k, omega_radps * k


def approach_speed(remaining_m, decel_mps2=DEFAULT_END_DECEL_MPS2,
                   floor_mps=DEFAULT_END_SPEED_MPS):
    """The speed cap (m/s) ``remaining_m`` (m, along the track) before its last point.

    sqrt(floor^2 + 2 a d): the speed from which a constant deceleration ``decel_mps2``
    reaches ``floor_mps`` at the point. With v_r 0.3 m/s, 0.1 m/s^2 and 0.2 m/s the robot
    starts slowing 0.25 m before the end. NaN remaining (no track known): no cap."""
    if not decel_mps2 > 0.0 or not floor_mps > 0.0:
        raise ValueError(f'decel_mps2 and floor_mps must be > 0, got {decel_mps2}, {floor_mps}')
    if math.isnan(remaining_m):
        return float('inf')
    return math.sqrt(floor_mps ** 2 + 2.0 * decel_mps2 * max(remaining_m, 0.0))


def curvature_speed_limit(curvature_1pm, max_lateral_accel_mps2=math.inf,
                          max_turn_rate_radps=math.inf):
    """The highest speed (m/s) on a bend of curvature ``curvature_1pm`` (1/m).

    It keeps the lateral acceleration v^2 |k| within ``max_lateral_accel_mps2`` (m/s^2)
    and the turn rate v |k| within ``max_turn_rate_radps`` (rad/s); inf on a straight
    (k = 0) or with both limits inf (off)."""
    for name, value in (('max_lateral_accel_mps2', max_lateral_accel_mps2),
                        ('max_turn_rate_radps', max_turn_rate_radps)):
        if not value > 0.0:
            raise ValueError(f'{name} must be > 0 (inf: no limit), got {value}')
    k = abs(curvature_1pm)
    if not k > 0.0:
        return math.inf
    return min(math.sqrt(max_lateral_accel_mps2 / k), max_turn_rate_radps / k)


def curvature_speed(preview, v_mps, max_lateral_accel_mps2=math.inf,
                    max_turn_rate_radps=math.inf, preview_s=DEFAULT_CURVATURE_PREVIEW_S):
    """The speed cap (m/s) the curvature ahead of the robot needs.

    :func:`curvature_speed_limit` of the largest |curvature| on the path from the robot's
    station to where it will be in ``preview_s`` (s) at ``v_mps`` (m/s; at least 0.1 m/s, so
    that a robot starting from rest sees its first bend too). Looking ahead, not at the
    station alone, is what lets it slow down before a bend rather than in it; on a straight
    it never caps. ``preview``: a :class:`p2p_nav_core.control.path.PathPreview`, or None
    (no path: no cap).
    """
    if preview is None or (math.isinf(max_lateral_accel_mps2)
                           and math.isinf(max_turn_rate_radps)):
        return math.inf
    s0 = preview.station_m
    k = preview.max_abs_curvature(s0, s0 + max(abs(v_mps), 0.1) * preview_s)
    return curvature_speed_limit(k, max_lateral_accel_mps2, max_turn_rate_radps)
