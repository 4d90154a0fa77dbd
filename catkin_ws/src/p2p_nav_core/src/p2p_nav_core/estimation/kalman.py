"""Kalman filter of the paper's eqs. 6-9, and the paper's Kalman scenario.

State x = [X, vX, Y, vY, theta, omega] in the ``map`` frame (m, m/s, m, m/s, rad ENU,
rad/s); input u = [v, omega] of the last command; observation H = I (eq. 9), applied *by
parts*: a GPS fix updates (X, Y), a GPS velocity (vX, vY), the IMU ``Angle`` (theta, omega),
each only when it actually arrived and with its own covariance. (The authors' C++ filled
the observation vector with the previous estimate when nothing arrived, which pulls the
filter towards itself with a fake confidence; that is not done here.) The heading residual
is wrapped to (-pi, pi] and theta is kept wrapped.

Two process models:

``paper`` -- eq. 7 exactly as printed::

    F = [[1, Ts, 0, 0,  0, 0 ],       B(theta) = [[cos(theta)*Ts, 0 ],
         [0, 1,  0, 0,  0, 0 ],                   [cos(theta),    0 ],
         [0, 0,  1, Ts, 0, 0 ],                   [sin(theta)*Ts, 0 ],
         [0, 0,  0, 1,  0, 0 ],                   [sin(theta),    0 ],
         [0, 0,  0, 0,  1, Ts],                   [0,             Ts],
         [0, 0,  0, 0,  0, 1 ]]                   [0,             1 ]]

  so every step *adds* cos(theta)*v to vX (and sin(theta)*v to vY, omega_cmd to omega):
  the predicted velocity grows without bound between measurements, and the position
  counts the motion twice (Ts*vX plus Ts*cos(theta)*v).

``cv`` -- the consistent variant (default, see :data:`DEFAULT_MODEL`): constant-velocity
  kinematics in which the command *sets* the velocities instead of adding to them::

    X_k     = X_{k-1} + Ts*vX_{k-1}          vX_k    = v*cos(theta_{k-1})
    Y_k     = Y_{k-1} + Ts*vY_{k-1}          vY_k    = v*sin(theta_{k-1})
    theta_k = theta_{k-1} + Ts*omega_{k-1}   omega_k = omega_cmd

  i.e. eq. 7's F without the velocity self-transitions and only the velocity rows of
  eq. 7's B. Why this form: it is the Euler step of the unicycle model the controller
  assumes (x' = v cos(theta), y' = v sin(theta), theta' = omega), each motion is counted
  once, the velocities stay bounded by the commanded speed, and it stays linear (theta in
  B is the prior estimate, as in eq. 7), so the linear filter applies. The command
  is only a prior for the velocities: the process noise Q on vX, vY, omega lets the GPS
  velocity and the IMU turn rate correct it (the real robot does not drive exactly at the
  commanded speed -- the DAC fit has a dead band below 0.17 m/s).

The measured comparison of the two on the paper's scenario is in ``docs/kalman.md``
(:func:`kalman_scenario` reproduces it).

The predict and update steps are :func:`kf_predict` and :func:`kf_update`, filterpy's
``KalmanFilter.predict`` and ``filterpy.kalman.update`` (Joseph form) written out in a few
lines of numpy (test_kalman checks them against filterpy). Why not filterpy itself: its
package imports scipy.stats on import (0.24 s of odometry_source's 0.59 s start-up here, on
the sim's critical path at every launch), and its KalmanFilter object copies the prior at
every predict; the twin runs this filter thousands of times per simulated run.
"""
from dataclasses import dataclass
import functools
import math

import numpy as np

from p2p_nav_core.control.kinematics import unicycle_arc
from p2p_nav_core.geo.angles import wrap_angle

MODELS = ('paper', 'cv')
DEFAULT_MODEL = 'cv'
IX, IVX, IY, IVY, ITH, IOM = range(6)
DIM_X = 6


def transition_matrix(ts, model='paper'):
    """F of the process model (eq. 7 for ``paper``) for a step of ``ts`` seconds."""
    _check_model(model)
    return _transition(float(ts), model).copy()


@functools.lru_cache(maxsize=64)
def _transition(ts, model):
    """F for (``ts``, ``model``), read-only and shared.

    The filter steps mostly by whole cycles, so building F once per step length saves a
    seventh of a predict; the split steps around a fix's stamp miss the cache."""
    f = np.eye(DIM_X)
    f[IX, IVX] = ts
    f[IY, IVY] = ts
    f[ITH, IOM] = ts
    if model == 'cv':
        f[IVX, IVX] = f[IVY, IVY] = f[IOM, IOM] = 0.0
    f.setflags(write=False)
    return f


def control_matrix(theta, ts, model='paper'):
    """B(theta) of the process model (eq. 7 for ``paper``); u = [v, omega].

    ``theta``: the heading (rad) of the prior estimate; ``ts``: the step (s).
    """
    _check_model(model)
    c, s = math.cos(theta), math.sin(theta)
    b = np.zeros((DIM_X, 2))
    b[IVX, 0] = c
    b[IVY, 0] = s
    b[IOM, 1] = 1.0
    if model == 'paper':
        b[IX, 0] = c * ts
        b[IY, 0] = s * ts
        b[ITH, 1] = ts
    return b


def _finite(v):
    """Whether every value of the small array ``v`` is finite.

    Without numpy's dispatch, which costs more than the check for the 2 to 6 values of a
    measurement."""
    isfinite = math.isfinite
    for e in v.tolist():
        if not isfinite(e):
            return False
    return True


def _check_model(model):
    if model not in MODELS:
        raise ValueError(f'unknown Kalman model {model!r}; available: {list(MODELS)}')


def _as_cov(cov, n, what):
    """A scalar variance, a length-n list of variances or an n x n matrix -> n x n matrix."""
    if isinstance(cov, float) and 0.0 <= cov < math.inf:
        return _eye(n) * cov            # one variance for every component
    if isinstance(cov, (list, tuple)) and len(cov) == n and all(
            isinstance(v, float) and 0.0 <= v < math.inf for v in cov):
        return _diag(tuple(cov))        # the common case, checked without numpy
    if type(cov) is np.ndarray and cov.shape == (n, n) and n <= 2:
        # a fix's or a velocity's covariance: checked element by element (numpy's checks
        # cost more than the update for 2 x 2)
        values = cov.ravel().tolist()
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f'{what}: covariance must be finite')
        if any(values[i * (n + 1)] < 0.0 for i in range(n)):
            raise ValueError(f'{what}: variances must be >= 0')
        return cov.astype(float, copy=False)
    c = np.asarray(cov, dtype=float)
    if c.ndim == 0:
        c = np.eye(n) * float(c)
    elif c.ndim == 1:
        if c.shape != (n,):
            raise ValueError(f'{what}: expected {n} variances, got shape {c.shape}')
        c = np.diag(c)
    elif c.shape != (n, n):
        raise ValueError(f'{what}: expected a {n}x{n} covariance, got shape {c.shape}')
    if not np.all(np.isfinite(c)):
        raise ValueError(f'{what}: covariance must be finite')
    if np.any(np.diag(c) < 0.0):
        raise ValueError(f'{what}: variances must be >= 0')
    return c


def kf_predict(x, p, f, b, u, q):
    """Eq. 6: the prior (F x + B u, F P F' + Q) of state ``x`` and covariance ``p``."""
    return f @ x + b @ u, f @ p @ f.T + q


def kf_update(x, p, z, r, h):
    """The linear update of (``x``, ``p``) by measurement ``z`` = H x + noise of covariance R.

    K = P H' S^-1 with S = H P H' + R, x + K (z - H x), and P in Joseph form,
    (I - K H) P (I - K H)' + K R K', which stays symmetric and positive semi-definite with
    rounding (filterpy.kalman.update's choice too). The gain is :func:`_gain`'s (how it
    applies S^-1 is said there)."""
    pht = p @ h.T
    k = _gain(pht, h @ pht + r)
    i_kh = _eye(len(x)) - k @ h
    return x + k @ (z - h @ x), i_kh @ p @ i_kh.T + k @ r @ k.T


def _gain(pht, s):
    """The Kalman gain K = P H' S^-1 of ``pht`` = P H' and the innovation covariance S.

    For a fix or a velocity (2x2) the inverse is written out (numpy's solve costs more than
    the rest of the update for this size); otherwise a solve: S is symmetric, so
    P H' S^-1 = (S^-1 H P)'."""
    if len(s) == 2:
        a, b, c, d = s[0, 0], s[0, 1], s[1, 0], s[1, 1]
        det = a * d - b * c
        if det == 0.0:                  # singular: numpy's inverse refuses it too
            raise np.linalg.LinAlgError('singular innovation covariance')
        return pht @ (np.array([[d, -b], [-c, a]]) / det)
    return np.linalg.solve(s, pht.T).T


def _kf_update_rows(x, p, z, r, rows):
    """:func:`kf_update` for H the selector of the state components ``rows`` (a slice).

    The same numbers to the bit: P H', H P H', H x and K H are taken by indexing instead of
    multiplied out (each product with a row of zeros and one 1 adds only exact zeros), and
    P H' is copied into the contiguous array the product would have made, so that what is
    computed from it takes the same path."""
    pht = p[:, rows].copy()
    k = _gain(pht, pht[rows] + r)
    kh = np.zeros((len(x), len(x)))
    kh[:, rows] = k
    i_kh = _eye(len(x)) - kh
    return x + k @ (z - x[rows]), i_kh @ p @ i_kh.T + k @ r @ k.T


@functools.lru_cache(maxsize=16)
def _rows(idx):
    """The slice of the state components ``idx``, or None unless they are an ascending
    arithmetic progression of indices >= 0 (a tuple)."""
    if not idx or idx[0] < 0:
        return None
    step = idx[1] - idx[0] if len(idx) > 1 else 1
    if step < 1 or list(idx) != list(range(idx[0], idx[-1] + 1, step)):
        return None
    return slice(idx[0], idx[-1] + 1, step)


@functools.lru_cache(maxsize=64)
def _diag(variances):
    """The diagonal matrix of a tuple of variances, read-only and shared.

    A sensor's variances repeat from message to message, so the matrix is built once."""
    d = np.diag(variances)
    d.setflags(write=False)
    return d


@functools.lru_cache(maxsize=8)
def _eye(n):
    """The n x n identity, read-only and shared."""
    e = np.eye(n)
    e.setflags(write=False)
    return e


@functools.lru_cache(maxsize=8)
def _selector(idx):
    """H of a measurement of the state components ``idx`` (a tuple): read-only, shared."""
    h = np.zeros((len(idx), DIM_X))
    for row, i in enumerate(idx):
        h[row, i] = 1.0
    h.setflags(write=False)
    return h


class _Gaussian:
    """The filter's state: mean ``x`` (6) and covariance ``P`` (6x6)."""

    __slots__ = ('x', 'P')

    def __init__(self, x, p):
        self.x = x
        self.P = p


class PoseKalman:
    """The eqs. 6-9 filter of the state [X, vX, Y, vY, theta, omega] (module doc).

    Call :meth:`initialize` first (from the first fix + heading), then per cycle
    :meth:`predict` with the last command and the ``update_*`` methods for whatever
    measurements arrived. ``model``: ``'paper'`` or ``'cv'``; ``q``: the process noise Q
    per cycle (one variance, 6 variances or a 6x6 matrix).
    """

    def __init__(self, model=DEFAULT_MODEL, q=1.0):
        _check_model(model)
        self.model = model
        self.q = _as_cov(q, DIM_X, 'process noise Q')
        self._q_cache = (None, None)        # (q_scale, its Q) of the last scaled predict
        # the components whose Q scales with the step (module doc of predict), and Q's
        # diagonal when Q is diagonal
        self._q_scaled = np.ones(DIM_X, dtype=bool)
        if model == 'cv':
            self._q_scaled[[IVX, IVY, IOM]] = False
        diag = np.diag(self.q)
        self._q_diag = diag.copy() if np.array_equal(self.q, np.diag(diag)) else None
        # a diagonal Q at scale k: _q_fixed + k * _q_scaling
        self._q_fixed = np.where(self._q_scaled, 0.0, diag)
        self._q_scaling = np.where(self._q_scaled, diag, 0.0)
        self._kf = None

    @property
    def initialized(self):
        """Whether :meth:`initialize` was called since creation or the last :meth:`reset`."""
        return self._kf is not None

    def reset(self):
        """Forget the state (after a fix loss); :meth:`initialize` must be called again."""
        self._kf = None

    def initialize(self, x0, p0=1.0):
        """Start from state ``x0`` (6 values) with covariance ``p0`` (paper: P0 = I).

        ``x0``: [X m, vX m/s, Y m, vY m/s, theta rad, omega rad/s]; ``p0``: one variance, 6
        variances or a 6x6 matrix.
        """
        x0 = np.asarray(x0, dtype=float).reshape(DIM_X)
        if not np.all(np.isfinite(x0)):
            raise ValueError('initial state must be finite')
        kf = _Gaussian(x0.copy(), _as_cov(p0, DIM_X, 'initial covariance P0'))
        kf.x[ITH] = wrap_angle(kf.x[ITH])
        self._kf = kf

    def _require(self):
        if self._kf is None:
            raise RuntimeError('PoseKalman used before initialize()')
        return self._kf

    def predict(self, ts, u, q_scale=1.0):
        """Eq. 6 over ``ts`` (s) with the last command u = (v m/s, omega rad/s).

        ``q_scale`` scales the process noise Q (a variance per control cycle) to a step of
        that fraction of a cycle: the integrated components (X, Y, theta) random-walk, so
        they get ``q_scale`` times their Q; in the ``cv`` model the velocities and the turn
        rate are set by the command at every step, so their Q (how wrong the command may be)
        is added whole whatever the step. In the ``paper`` model every component is
        scaled."""
        kf = self._require()
        if not (ts >= 0.0 and math.isfinite(ts)):
            raise ValueError(f'prediction step must be finite and >= 0 s, got {ts}')
        if not (q_scale >= 0.0 and math.isfinite(q_scale)):
            raise ValueError(f'q_scale must be finite and >= 0, got {q_scale}')
        u = np.asarray(u, dtype=float).reshape(2)
        if not _finite(u):
            raise ValueError('command u must be finite')
        theta = kf.x[ITH]
        kf.x, kf.P = kf_predict(kf.x, kf.P, _transition(float(ts), self.model),
                                control_matrix(theta, ts, self.model), u,
                                self._scaled_q(q_scale))
        kf.x[ITH] = wrap_angle(kf.x[ITH])

    def _scaled_q(self, q_scale):
        if q_scale == 1.0:
            return self.q
        if self._q_cache[0] == q_scale:     # the few scales of a cycle's parts recur
            return self._q_cache[1]
        if self._q_diag is not None:        # a diagonal Q (the default): scale its diagonal
            q = np.diag(self._q_fixed + q_scale * self._q_scaling)
        else:
            d = np.where(self._q_scaled, math.sqrt(q_scale), 1.0)
            q = self.q * np.outer(d, d)
        self._q_cache = (q_scale, q)
        return q

    def state(self):
        """A copy of (x, P), to :meth:`restore` later (the history of fusion at stamps)."""
        kf = self._require()
        return kf.x.copy(), kf.P.copy()

    def restore(self, state):
        """Go back to a (x, P) from :meth:`state`."""
        kf = self._require()
        x, p = state
        kf.x = x.copy()
        kf.P = p.copy()

    def _update(self, idx, z, cov, what):
        kf = self._require()
        z = np.asarray(z, dtype=float).reshape(len(idx))
        if not _finite(z):
            raise ValueError(f'{what}: measurement must be finite')
        r = _as_cov(cov, len(idx), what)
        for row, i in enumerate(idx):
            if i == ITH:
                # Wrapped heading residual: move z next to the estimate so that
                # z - H x = wrap(z - theta) inside the update.
                z[row] = kf.x[ITH] + wrap_angle(z[row] - kf.x[ITH])
        rows = _rows(idx)
        if rows is not None:
            kf.x, kf.P = _kf_update_rows(kf.x, kf.P, z, r, rows)
        else:
            kf.x, kf.P = kf_update(kf.x, kf.P, z, r, _selector(idx))
        kf.x[ITH] = wrap_angle(kf.x[ITH])

    def update_position(self, x, y, cov, antenna=(0.0, 0.0)):
        """GPS fix in the map frame (m) with its 2x2 (or 2 variances) covariance (m^2).

        ``antenna``: the antenna's (forward, left) offset from the turning centre in the
        robot frame (m). The fix is then where the antenna is, (X, Y) + R(theta) offset,
        and the update is the extended filter's: the residual against that prediction and
        the Jacobian's theta column, so a fix also tells the heading a little."""
        z, h_x, h = self._antenna_model(x, y, antenna)
        kf = self._require()
        r = _as_cov(cov, 2, 'position')
        kf.x, kf.P = kf_update(kf.x, kf.P, z - h_x + h @ kf.x, r, h)
        kf.x[ITH] = wrap_angle(kf.x[ITH])

    def _antenna_model(self, x, y, antenna):
        """(z, h(x), H) of a fix at the antenna: the measurement, its prediction and the
        Jacobian (2 x 6)."""
        kf = self._require()
        z = np.asarray((x, y), dtype=float)
        if not _finite(z):
            raise ValueError('position: measurement must be finite')
        fx, ly = float(antenna[0]), float(antenna[1])
        c, s = math.cos(kf.x[ITH]), math.sin(kf.x[ITH])
        h_x = np.array([kf.x[IX] + fx * c - ly * s, kf.x[IY] + fx * s + ly * c])
        h = np.zeros((2, DIM_X))
        h[0, IX] = h[1, IY] = 1.0
        h[0, ITH] = -fx * s - ly * c
        h[1, ITH] = fx * c - ly * s
        return z, h_x, h

    def position_nis(self, x, y, cov, antenna=(0.0, 0.0)):
        """Normalised innovation squared of a fix, without using it.

        ``x``, ``y``: the fix in the map frame (m); ``cov``: its covariance R (m^2), as in
        :meth:`update_position`; ``antenna`` as there. d^2 = r' S^-1 r with r the fix
        minus its prediction and S = H P H' + R, the squared Mahalanobis distance of the
        fix from the prediction. Chi-square with 2 degrees of freedom when the filter is
        consistent (mean 2; P(d^2 > 18.4) = 1e-4), so it gates outliers.
        """
        z, h_x, h = self._antenna_model(x, y, antenna)
        kf = self._require()
        r = z - h_x
        s = h @ kf.P @ h.T + _as_cov(cov, 2, 'position')
        # r' S^-1 r for the 2x2 S written out (numpy's solve costs more than the rest here)
        a, b, c, d = s[0, 0], s[0, 1], s[1, 0], s[1, 1]
        det = a * d - b * c
        if det == 0.0:                  # singular: numpy's solve refuses it too
            raise np.linalg.LinAlgError('singular innovation covariance')
        return float((r[0] * (d * r[0] - b * r[1]) + r[1] * (a * r[1] - c * r[0])) / det)

    def update_velocity(self, vx, vy, cov, antenna=(0.0, 0.0)):
        """GPS velocity east/north (m/s) with its covariance ((m/s)^2).

        ``antenna`` as in :meth:`update_position`: the antenna moves at the centre's
        velocity plus omega x R(theta) offset (a turn in place moves it sideways), the
        extended filter's update again; (0, 0) is the plain update of (vX, vY)."""
        if antenna[0] == 0.0 and antenna[1] == 0.0:
            self._update((IVX, IVY), (vx, vy), cov, 'velocity')
            return
        kf = self._require()
        z = np.asarray((vx, vy), dtype=float)
        if not _finite(z):
            raise ValueError('velocity: measurement must be finite')
        fx, ly = float(antenna[0]), float(antenna[1])
        c, s = math.cos(kf.x[ITH]), math.sin(kf.x[ITH])
        om = kf.x[IOM]
        ox, oy = fx * c - ly * s, fx * s + ly * c       # the offset in the map frame
        h_x = np.array([kf.x[IVX] - om * oy, kf.x[IVY] + om * ox])
        h = np.zeros((2, DIM_X))
        h[0, IVX] = h[1, IVY] = 1.0
        h[0, ITH], h[1, ITH] = -om * ox, -om * oy       # d(-om oy)/dth, d(om ox)/dth
        h[0, IOM], h[1, IOM] = -oy, ox
        r = _as_cov(cov, 2, 'velocity')
        kf.x, kf.P = kf_update(kf.x, kf.P, z - h_x + h @ kf.x, r, h)
        kf.x[ITH] = wrap_angle(kf.x[ITH])

    def update_heading(self, theta, var_theta, omega=None, var_omega=None):
        """IMU heading (rad ENU) and, when given, turn rate (rad/s) with their variances.

        ``var_theta``: rad^2; ``var_omega``: (rad/s)^2.
        """
        if omega is None:
            self._update((ITH,), (theta,), [var_theta], 'heading')
        else:
            self._update((ITH, IOM), (theta, omega), [var_theta, var_omega], 'heading')

    @property
    def x(self):
        """A copy of the state [X, vX, Y, vY, theta, omega]."""
        return self._require().x.copy()

    @property
    def P(self):
        """A copy of the 6x6 state covariance P."""
        return self._require().P.copy()

    @property
    def pose(self):
        """(X, Y, theta) of the estimate."""
        x = self._require().x
        return float(x[IX]), float(x[IY]), float(x[ITH])


# --- the paper's Kalman scenario (Figs. 5-6; data/field-data/README.upstream.md) ---------

SCENARIO_TS_S = 0.1
SCENARIO_DURATION_S = 10.0
SCENARIO_START = (2.0, -1.0, math.pi)        # true (x, y, theta) at t = 0
SCENARIO_SPEED_MPS = 1.0                     # vx0 = -1 at theta = pi
SCENARIO_OMEGA_RADPS = -0.8727
SCENARIO_X0 = (2.0, -1.0, -1.0, 0.0, math.pi, -0.8727)
SCENARIO_STD = (0.02, 0.1, 0.02, 0.1, math.radians(10.0), math.radians(4.0))


@dataclass
class ScenarioResult:
    """The time series and RMS errors of one :func:`kalman_scenario` run."""

    t: np.ndarray          # (N,) s, the measurement instants k*Ts, k = 1..N
    truth: np.ndarray      # (N, 6) true state
    meas: np.ndarray       # (N, 6) noisy observations (GPS ones used every gps_every steps)
    est: np.ndarray        # (N, 6) filter estimates after each update
    held: np.ndarray       # (N, 6) latest observations held (= meas when gps_every = 1)
    rms_est_x: float       # RMS of est - truth in X (m)
    rms_est_y: float
    rms_raw_x: float       # RMS of the (last held) GPS position - truth in X (m)
    rms_raw_y: float


def scenario_truth(t, start=SCENARIO_START, v=SCENARIO_SPEED_MPS, omega=SCENARIO_OMEGA_RADPS):
    """Exact unicycle motion with constant v and omega: (len(t), 6) states.

    ``t``: the times (s) from the start; ``start``: (x m, y m, theta rad); ``v``: m/s;
    ``omega``: rad/s.
    """
    t = np.asarray(t, dtype=float)
    x, y, th = unicycle_arc(*start, v, omega, t)
    om = np.full_like(t, omega)
    return np.column_stack([x, v * np.cos(th), y, v * np.sin(th),
                            [wrap_angle(a) for a in th], om])


def kalman_scenario(model=DEFAULT_MODEL, seed=0, noise_scale=1.0, q=1.0,
                    ts=SCENARIO_TS_S, duration_s=SCENARIO_DURATION_S, gps_every=1,
                    x0=SCENARIO_X0):
    """Run the paper's Kalman scenario (Figs. 5-6) and return a :class:`ScenarioResult`.

    Every Ts the filter predicts with the true command (v = 1 m/s, omega = -0.8727 rad/s)
    and updates with all six observations (truth + Gaussian noise of the README's standard
    deviations times ``noise_scale``; the filter's R uses the same deviations). ``x0``
    (README: [2, -1, -1, 0, pi, -0.8727]), P0 = I and Q = ``q`` (paper: I) as in the
    README. ``ts``: the step Ts (s); ``seed``: the seed of the noise generator.

    ``gps_every`` > 1 feeds the GPS observations (position and velocity) only every
    ``gps_every``-th step, as on the robot (10 Hz GPS, 20 Hz filter); the IMU observations
    still arrive every step. The RMS figures cover every step, measured or not; "raw" is
    then the last GPS position held (what a controller without the filter would use).
    """
    if int(gps_every) < 1:
        raise ValueError(f'gps_every must be >= 1, got {gps_every}')
    std = np.asarray(SCENARIO_STD) * float(noise_scale)
    n = int(round(duration_s / ts))
    t = ts * np.arange(1, n + 1)
    truth = scenario_truth(t)
    rng = np.random.default_rng(seed)
    meas = truth + rng.standard_normal(truth.shape) * std
    meas[:, ITH] = [wrap_angle(a) for a in meas[:, ITH]]
    var = std ** 2
    kf = PoseKalman(model, q=q)
    kf.initialize(x0, 1.0)
    u = (SCENARIO_SPEED_MPS, SCENARIO_OMEGA_RADPS)
    est = np.empty_like(truth)
    held = np.empty_like(truth)      # the observations a filter-less controller would hold
    last = np.asarray(x0, dtype=float)
    for k in range(n):
        kf.predict(ts, u)
        z = meas[k]
        if (k + 1) % int(gps_every) == 0:
            kf.update_position(z[IX], z[IY], [var[IX], var[IY]])
            kf.update_velocity(z[IVX], z[IVY], [var[IVX], var[IVY]])
            last = z
        kf.update_heading(z[ITH], var[ITH], z[IOM], var[IOM])
        est[k] = kf.x
        held[k] = last

    def rms(a):
        return float(np.sqrt(np.mean(np.square(a))))

    return ScenarioResult(t, truth, meas, est, held,
                          rms(est[:, IX] - truth[:, IX]), rms(est[:, IY] - truth[:, IY]),
                          rms(held[:, IX] - truth[:, IX]), rms(held[:, IY] - truth[:, IY]))
