"""Speed caps on a controller's command: one rule to cap, one for the end of the line.

A cap must not change where the robot goes, only how fast: :func:`limit_speed` scales the
forward speed and the turn rate by the same factor, so the path's curvature omega / v is
kept. :func:`approach_speed` is the cap on the approach to the track's last point: a
constant deceleration down to a floor above the DAC dead band (below about 0.17 m/s both
wheels get 0 and the robot stops short), then the stop at the point itself (point_creator's
``~end_tolerance_m``).
"""
import math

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
