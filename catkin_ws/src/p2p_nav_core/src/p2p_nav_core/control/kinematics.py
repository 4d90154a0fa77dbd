"""Differential-drive (skid-steer) kinematics and the authors' wheel-speed -> DAC fit.

Wheel speeds: the paper gives v_l = 2 v / ((R + a)/(R - a) + 1), v_r = 2 v / ((R - a)/(R + a) + 1)
with R = v / omega and a = half the wheel track. Both reduce to v_l = v - a*omega and
v_r = v + a*omega, which has no singularity at R = a (one wheel still) or v = 0 (a pivot);
that form is used, and :func:`wheel_speeds_paper` keeps the printed one for comparison.

DAC: the authors' tachometer fit DAC = 421.3 * v - 71.43 (v in m/s), capped at 300. Speeds
below 71.43 / 421.3 = 0.1695 m/s give DAC 0: the wheel stops (a deadband).
"""
from dataclasses import dataclass
import math

import numpy as np

WHEEL_TRACK_M = 0.46        # distance between left and right wheels of the authors' robot
DAC_GAIN_PER_MPS = 421.3    # DAC counts per m/s of wheel speed (authors' fit)
DAC_OFFSET = -71.43         # DAC counts at 0 m/s (authors' fit)
DAC_MAX = 300               # the authors' cap
DAC_FULL_SCALE = 1023       # the LTC1661 is a 10-bit DAC


#: Below this turn rate (rad/s) :func:`unicycle_arc` moves on a straight line (v / omega
#: would lose every digit).
ARC_MIN_OMEGA_RADPS = 1e-9


def unicycle_arc(x_m, y_m, theta_rad, v_mps, omega_radps, dt_s):
    """Exact motion of a unicycle at a constant twist for ``dt_s``: (x, y, theta).

    The returned theta is not wrapped. x' = v cos(theta), y' = v sin(theta), theta' = omega,
    integrated in closed form (an arc of radius v / omega; a straight line when
    |omega| <= :data:`ARC_MIN_OMEGA_RADPS`), so a straight line never drifts and a circle
    closes, whatever the step. The one integration of the plant, the paper's study and the
    Kalman scenario. ``dt_s`` may be a numpy array (the states at several times from one
    start)."""
    trig = (np.sin, np.cos) if isinstance(dt_s, np.ndarray) else (math.sin, math.cos)
    sin, cos = trig
    theta1 = theta_rad + omega_radps * dt_s
    if abs(omega_radps) > ARC_MIN_OMEGA_RADPS:
        r = v_mps / omega_radps
        return (x_m + r * (sin(theta1) - math.sin(theta_rad)),
                y_m - r * (cos(theta1) - math.cos(theta_rad)), theta1)
    return (x_m + v_mps * dt_s * math.cos(theta_rad), y_m + v_mps * dt_s * math.sin(theta_rad),
            theta1)


def wheel_speeds(v_mps, omega_radps, wheel_track_m=WHEEL_TRACK_M):
    """Body twist -> (left, right) wheel speeds in m/s.

    ``v_mps`` forward, ``omega_radps`` counter-clockwise; v_l = v - a*omega and
    v_r = v + a*omega, a = ``wheel_track_m`` / 2 (module doc).
    """
    if not wheel_track_m > 0:
        raise ValueError(f'wheel_track_m must be > 0, got {wheel_track_m}')
    a = 0.5 * wheel_track_m
    return v_mps - a * omega_radps, v_mps + a * omega_radps


def wheel_speeds_paper(v_mps, omega_radps, wheel_track_m=WHEEL_TRACK_M):
    """The paper's printed form of the wheel speeds (m/s), with R = v / omega.

    Undefined at omega = 0 (returned as (v, v) here) and at R = +-a (ZeroDivisionError);
    kept to compare with :func:`wheel_speeds`.
    """
    a = 0.5 * wheel_track_m
    if omega_radps == 0.0:
        return v_mps, v_mps
    r = v_mps / omega_radps
    v_l = 2.0 * v_mps / ((r + a) / (r - a) + 1.0)
    v_r = 2.0 * v_mps / ((r - a) / (r + a) + 1.0)
    return v_l, v_r


def body_twist(v_left_mps, v_right_mps, wheel_track_m=WHEEL_TRACK_M):
    """(left, right) wheel speeds -> (v, omega): the inverse of :func:`wheel_speeds`.

    Wheel speeds in m/s; returns v (m/s) and omega (rad/s, counter-clockwise).
    """
    if not wheel_track_m > 0:
        raise ValueError(f'wheel_track_m must be > 0, got {wheel_track_m}')
    return 0.5 * (v_left_mps + v_right_mps), (v_right_mps - v_left_mps) / wheel_track_m


@dataclass(frozen=True)
class DacFit:
    """Linear wheel-speed <-> DAC-value map with a cap (the authors' tachometer fit)."""

    gain_per_mps: float = DAC_GAIN_PER_MPS
    offset: float = DAC_OFFSET
    dac_max: int = DAC_MAX

    def __post_init__(self):
        if not self.gain_per_mps > 0:
            raise ValueError(f'DAC gain must be > 0, got {self.gain_per_mps}')
        if not 0 < self.dac_max <= DAC_FULL_SCALE:
            raise ValueError(f'dac_max must be in 1..{DAC_FULL_SCALE}, got {self.dac_max}')

    def to_dac(self, speed_mps, allow_reverse=False):
        """Wheel speed -> (dac_value 0..dac_max, forward: bool).

        As the authors did, speed <= 0 gives 0 unless ``allow_reverse``; then the magnitude
        sets the value and ``forward`` the direction. Non-finite speed gives 0, and so does
        a speed of exactly 0 whatever the offset (a positive one would drive the motor at
        a held zero command).
        """
        if not math.isfinite(speed_mps) or speed_mps == 0.0:
            return 0, True
        forward = speed_mps >= 0.0
        if not forward and not allow_reverse:
            return 0, True
        raw = self.gain_per_mps * abs(speed_mps) + self.offset
        value = int(round(min(max(raw, 0.0), float(self.dac_max))))
        return value, forward

    def to_speed(self, dac_value):
        """DAC value -> wheel speed magnitude in m/s (0 at DAC <= 0; capped at dac_max)."""
        d = min(float(dac_value), float(self.dac_max))
        if d <= 0.0:
            return 0.0
        return (d - self.offset) / self.gain_per_mps

    @property
    def min_speed_mps(self):
        """Smallest speed that moves the wheel (DAC 1 after rounding: 0.5 counts)."""
        return (0.5 - self.offset) / self.gain_per_mps

    @property
    def max_speed_mps(self):
        """Wheel speed (m/s) at ``dac_max``: the fastest this fit commands."""
        return self.to_speed(self.dac_max)


ZERO = (0, 0)


def is_pivot(v_mps, omega_radps):
    """Whether (v, omega) asks to turn in place.

    v exactly 0 (odometry_source's pivot, keyboard_steering's turn from a stop), omega
    not."""
    return v_mps == 0.0 and omega_radps != 0.0


def dac_pair(v_mps, omega_radps, fit, wheel_track_m, allow_reverse=False, allow_pivot=False):
    """(v, omega) -> (left, right) DAC values, negative for reverse.

    Reverse only with allow_reverse, or for a pivot with allow_pivot.

    Wheel speeds by v -/+ a*omega (a = wheel_track_m / 2; p2p_nav_core.control.kinematics), each
    through the DAC fit (``fit``: a :class:`p2p_nav_core.control.kinematics.DacFit`): capped at
    dac_max, 0 for a speed <= 0 unless allow_reverse. A pivot (:func:`is_pivot`) may reverse
    one wheel with ``allow_pivot`` even without ``allow_reverse``: a robot that must never
    back up can still turn on the spot, which moves no wheel's contact point backwards
    along the track. Each wheel still needs a speed above the dead band.
    """
    if not (math.isfinite(v_mps) and math.isfinite(omega_radps)):
        return ZERO
    reverse = allow_reverse or (allow_pivot and is_pivot(v_mps, omega_radps))
    out = []
    for speed in wheel_speeds(v_mps, omega_radps, wheel_track_m):
        value, forward = fit.to_dac(speed, reverse)
        out.append(value if forward else -value)
    return tuple(out)
