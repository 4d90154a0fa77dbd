"""Linear time-varying MPC on the path error (Frenet frame), solved with OSQP.

Model. The robot's error to the path at its projection (station s): ``e_y`` the lateral
error (m, left of the path positive: ``PathPreview.cross_track_m``), ``e_psi`` the heading
error (rad, robot heading minus path direction: ``-PathPreview.heading_error_rad``), and
``e_s`` the along-track error (m) to a reference point that leaves the projection now and
moves along the path at ``vr``. The unicycle in this frame, with the path curvature kappa::

    e_y'   = v sin(e_psi)
    e_psi' = omega - kappa v cos(e_psi) / (1 - kappa e_y)
    e_s'   = v cos(e_psi) / (1 - kappa e_y) - vr

is linearised around the reference (zero error, v = vr, omega_ref = vr kappa) in the input
deviations dv = v - vr, dw = omega - omega_ref::

    e_y'   = vr e_psi
    e_psi' = dw - kappa dv - kappa^2 vr e_y
    e_s'   = dv + kappa vr e_y

with kappa_k = ``path.curvature_at(station + vr t_k)`` at t_k = k ``step_s`` along the
horizon (time-varying), and discretised by forward Euler at ``step_s`` (default 0.1 s, two
controller periods at 20 Hz: a 2 s, 0.6 m preview with the default ``horizon`` of 20).

Cost over the horizon: sum_k (q_ey e_y^2 + q_epsi e_psi^2 + q_es e_s^2) for k = 1..N-1,
``terminal`` times that at k = N, plus sum_k (r_v dv^2 + r_w dw^2) and the input changes
sum_k (rd_v (v_k - v_{k-1})^2 + rd_w (omega_k - omega_{k-1})^2), the first against the
previous command (a fresh or reset controller takes the reference as its previous command).
The changes are of the absolute inputs, so omega_ref's own change along a curve is not
penalised twice: it enters the linear term.

Constraints on every step: both wheel speeds v +- omega b/2 (b = ``WHEEL_TRACK_M``) within
[``wheel_min``, ``wheel_max``] (forward driving only). ``wheel_min`` is the DAC dead band
(``DacFit().min_speed_mps``, 0.171 m/s): below it a wheel stops, so the MPC keeps both
wheels turning. At v = vr this bounds |omega| <= 2 (vr - wheel_min) / b = 0.56 rad/s (vr
0.3; a radius of 0.53 m), and at most (wheel_max - wheel_min) / b = 1.55 rad/s at v =
(wheel_min + wheel_max) / 2. A tighter curve is not tracked at the reference: the MPC turns
as hard as the wheels allow (or speeds up to turn harder, at the cost of r_v) and the error
grows; the node turns in place at corners itself (control/pivot.py), so this is for
curves, not corners. The states are not constrained: the problem is always feasible.

Solver: the QP's sparsity pattern is built once (again when a parameter changes); each
cycle only q, l, u and the dynamics' values (Ax) change, and OSQP warm-starts from the
previous solution. ``adaptive_rho_interval`` is fixed so that a solve does not depend on
the wall clock (OSQP's default adapts rho on a time measure): two controllers given the
same inputs answer the same. :meth:`reset` drops the solver: the next cycle builds a
fresh one, and answers exactly as a fresh controller.

A solve that does not end OSQP_SOLVED: the previous plan's next input (the shifted plan,
while it lasts), counted in ``stats.failures``; without one, a NaN command, on which
odometry_source stops ('controller gave a non-finite command'). The command is projected
onto the wheel-speed box exactly (each wheel clipped) against the solver's tolerance.

Without a path (``ControlInput.path`` is None) the reference is the straight line through
eq. 1's target point (x_e ahead, y_e left) in the direction theta_e from the robot's
heading: e_psi = -theta_e, e_y = x_e sin(theta_e) - y_e cos(theta_e) (the robot's signed
distance to that line, left positive), kappa = 0.

Solve times (update and solve, wall clock) are kept in ``stats`` (:class:`SolveStats`).
"""
from collections import deque
import math
import time

import numpy as np

from p2p_nav_core.control.base import Command, Controller, register
from p2p_nav_core.control.kinematics import WHEEL_TRACK_M, DacFit

NX, NU = 3, 2                    # states (e_y, e_psi, e_s), inputs (dv, dw)
DEAD_BAND_MPS = round(DacFit().min_speed_mps, 3)      # 0.171
WHEEL_MAX_MPS = round(DacFit().max_speed_mps, 3)      # 0.882 (the DAC cap)


def _solver_libs():
    """(osqp, scipy.sparse), imported at the first QP build, not with the module: every
    controller module is imported to register it (odometry_source at start-up, the
    dynamic_reconfigure generator), and osqp and scipy.sparse take ~0.1 s of it."""
    import osqp
    import scipy.sparse
    return osqp, scipy.sparse


class SolveStats:
    """Wall-clock times of the last ``maxlen`` solves (s) and the count of failed ones."""

    def __init__(self, maxlen=100000):
        self.times_s = deque(maxlen=maxlen)
        self.failures = 0

    def add(self, seconds):
        """Record one solve's time (s)."""
        self.times_s.append(seconds)

    def _q(self, p):
        return float(np.percentile(self.times_s, p)) if self.times_s else float('nan')

    @property
    def median_s(self):
        """The median solve time (s); NaN before the first solve."""
        return self._q(50)

    @property
    def p99_s(self):
        """The 99th percentile of the solve times (s); NaN before the first solve."""
        return self._q(99)

    @property
    def max_s(self):
        """The longest solve (s); NaN before the first solve."""
        return max(self.times_s) if self.times_s else float('nan')

    def summary(self):
        """'n solves, median / p99 / max in ms, failures' in one line."""
        return (f'{len(self.times_s)} solves: median {1e3 * self.median_s:.3f} ms, '
                f'p99 {1e3 * self.p99_s:.3f} ms, max {1e3 * self.max_s:.3f} ms, '
                f'{self.failures} failed')


class _Qp:
    """The horizon's QP: z = (x_0..x_N, u_0..u_{N-1}), fixed pattern, values per cycle."""

    def __init__(self, p):
        _, sp = _solver_libs()
        self.n = n = int(round(p['horizon']))
        self.dt = p['step_s']
        self.vr = p['vr']
        self.half_b = 0.5 * WHEEL_TRACK_M
        nxv = NX * (n + 1)
        self.nxv, self.nz = nxv, nxv + NU * n
        xi = lambda k, i: NX * k + i          # noqa: E731
        ui = lambda k, j: nxv + NU * k + j    # noqa: E731
        self.xi, self.ui = xi, ui
        # --- cost: states, inputs, input changes (D z + c: the absolute input changes)
        q = np.array([p['q_ey'], p['q_epsi'], p['q_es']])
        pdiag = np.zeros(self.nz)
        for k in range(1, n + 1):
            pdiag[NX * k:NX * k + NX] = q * (p['terminal'] if k == n else 1.0)
        r, rd = np.array([p['r_v'], p['r_w']]), np.array([p['rd_v'], p['rd_w']])
        for k in range(n):
            pdiag[ui(k, 0):ui(k, 0) + NU] = r
        rows, cols, vals = [], [], []
        for k in range(n):
            for j in range(NU):
                rows.append(NU * k + j), cols.append(ui(k, j)), vals.append(1.0)
                if k > 0:
                    rows.append(NU * k + j), cols.append(ui(k - 1, j)), vals.append(-1.0)
        self.D = sp.csc_matrix((vals, (rows, cols)), shape=(NU * n, self.nz))
        self.rd_w = np.tile(rd, n)                          # weight per row of D
        P = sp.diags(pdiag) + self.D.T @ sp.diags(self.rd_w) @ self.D
        self.P = sp.triu(2.0 * P, format='csc')            # OSQP: 1/2 z'Pz + q'z
        # --- constraints: x_0 = x(0); x_{k+1} - A_k x_k - B_k u_k = 0; wheel speeds
        rows, cols, self.kind = [], [], []                  # kind: (tag, k) of each entry

        def entry(r_, c_, kind):
            rows.append(r_), cols.append(c_), self.kind.append(kind)
        for k in range(n + 1):
            for i in range(NX):
                entry(xi(k, i), xi(k, i), ('one', k))       # x_0 rows, and x_{k+1} terms
        for k in range(n):
            r0 = NX * (k + 1)                                # rows of step k's dynamics
            entry(r0 + 0, xi(k, 0), ('-1', k))               # e_y:   -e_y
            entry(r0 + 0, xi(k, 1), ('-vr dt', k))           #        -vr dt e_psi
            entry(r0 + 1, xi(k, 0), ('k2 vr dt', k))         # e_psi: +kappa^2 vr dt e_y
            entry(r0 + 1, xi(k, 1), ('-1', k))               #        -e_psi
            entry(r0 + 1, ui(k, 0), ('k dt', k))             #        +kappa dt dv
            entry(r0 + 1, ui(k, 1), ('-dt', k))              #        -dt dw
            entry(r0 + 2, xi(k, 0), ('-k vr dt', k))         # e_s:   -kappa vr dt e_y
            entry(r0 + 2, xi(k, 2), ('-1', k))               #        -e_s
            entry(r0 + 2, ui(k, 0), ('-dt', k))              #        -dt dv
        self.nw = nw = nxv + 2 * n                           # wheel rows after dynamics
        for k in range(n):
            entry(nxv + 2 * k, ui(k, 0), ('one', k))         # right: dv + b/2 dw
            entry(nxv + 2 * k, ui(k, 1), ('+hb', k))
            entry(nxv + 2 * k + 1, ui(k, 0), ('one', k))     # left:  dv - b/2 dw
            entry(nxv + 2 * k + 1, ui(k, 1), ('-hb', k))
        rows, cols = np.array(rows), np.array(cols)
        self.order = np.lexsort((rows, cols))                # CSC order: by column, row
        indptr = np.concatenate(([0], np.cumsum(np.bincount(cols, minlength=self.nz))))
        # the pattern, set up with ones: the first cycle's update sets the values
        self.A = sp.csc_matrix((np.ones(len(rows)), rows[self.order], indptr),
                               shape=(nw, self.nz))
        self.wheel_lo, self.wheel_hi = p['wheel_min'], p['wheel_max']
        # the entries' values: constants, and the three that follow the curvature
        fixed = {'one': 1.0, '-1': -1.0, '-vr dt': -self.vr * self.dt, '-dt': -self.dt,
                 '+hb': self.half_b, '-hb': -self.half_b}
        tags = [t for t, _ in self.kind]
        self._const = np.array([fixed.get(t, 0.0) for t in tags])
        self._step = np.array([k for _, k in self.kind])
        self._masks = {t: np.array([x == t for x in tags])
                       for t in ('k2 vr dt', 'k dt', '-k vr dt')}

    def a_values(self, kappa):
        """The constraint matrix's values in entry order for the curvatures ``kappa``."""
        kp = np.append(np.asarray(kappa, dtype=float), 0.0)[self._step]
        out = self._const.copy()
        m = self._masks
        out[m['k2 vr dt']] = kp[m['k2 vr dt']] ** 2 * self.vr * self.dt
        out[m['k dt']] = kp[m['k dt']] * self.dt
        out[m['-k vr dt']] = -kp[m['-k vr dt']] * self.vr * self.dt
        return out

    def vectors(self, x0, kappa, u_prev):
        """(q, l, u, Ax) for the state ``x0``, the curvatures and the previous command."""
        n, vr, hb = self.n, self.vr, self.half_b
        w_ref = vr * np.asarray(kappa)
        # absolute input changes: D z + c, c_k = ref_k - ref_{k-1} (k >= 1), ref_0 - u_prev
        ref = np.column_stack((np.full(n, vr), w_ref))
        c = np.zeros((n, NU))
        c[0] = ref[0] - u_prev
        c[1:] = ref[1:] - ref[:-1]
        q = 2.0 * self.D.T @ (self.rd_w * c.ravel())
        lo = np.zeros(self.nw)
        hi = np.zeros(self.nw)
        lo[:NX] = hi[:NX] = x0
        # wheels: lo <= v_ref + dv +- hb (w_ref + dw) <= hi
        right = vr + hb * w_ref
        left = vr - hb * w_ref
        lo[self.nxv::2], hi[self.nxv::2] = self.wheel_lo - right, self.wheel_hi - right
        lo[self.nxv + 1::2], hi[self.nxv + 1::2] = self.wheel_lo - left, self.wheel_hi - left
        return q, lo, hi, self.a_values(kappa)[self.order]


@register
class MpcController(Controller):
    """LTV MPC on the Frenet-frame path error with OSQP (module doc)."""

    name = 'mpc'
    ROS_PREFIX = 'mpc_'
    # scripts/benchmark_controllers --tune: each parameter's candidates, tried in this
    # order from the defaults (the same budget of evaluations for every controller)
    TUNE = {'q_ey': (5.0, 20.0, 40.0), 'q_epsi': (1.0, 5.0), 'rd_w': (2.0, 10.0)}
    # the defaults of the tuned parameters are scripts/benchmark_controllers --tune's result
    # (docs/benchmark.md: seeds 101-120, the field line and slinger8, 8 evaluations)
    PARAMS = {'vr': 0.3, 'horizon': 20.0, 'step_s': 0.1,
              'q_ey': 10.0, 'q_epsi': 5.0, 'q_es': 1.0, 'terminal': 5.0,
              'r_v': 10.0, 'r_w': 0.1, 'rd_v': 10.0, 'rd_w': 2.0,
              'wheel_min': DEAD_BAND_MPS, 'wheel_max': WHEEL_MAX_MPS}
    RANGES = {'vr': (0.05, 1.5), 'horizon': (2.0, 60.0), 'step_s': (0.02, 0.5),
              'q_ey': (0.0, 1e4), 'q_epsi': (0.0, 1e4), 'q_es': (0.0, 1e4),
              'terminal': (0.0, 100.0), 'r_v': (0.0, 1e4), 'r_w': (0.0, 1e4),
              'rd_v': (0.0, 1e4), 'rd_w': (0.0, 1e4),
              'wheel_min': (0.0, 1.0), 'wheel_max': (0.1, 2.6)}
    DOCS = {'vr': 'reference speed [m/s]',
            'horizon': 'prediction horizon, an integer number of steps [steps]',
            'step_s': 'prediction step (the discretisation) [s]',
            'q_ey': 'weight on the lateral error squared [1/m^2]',
            'q_epsi': 'weight on the heading error squared [1/rad^2]',
            'q_es': 'weight on the along-track error squared [1/m^2]',
            'terminal': 'the last step\'s state weights as a multiple of the others [1]',
            'r_v': 'weight on (v - vr) squared [s^2/m^2]',
            'r_w': 'weight on (omega - vr kappa) squared [s^2/rad^2]',
            'rd_v': 'weight on the change of v per step squared [s^2/m^2]',
            'rd_w': 'weight on the change of omega per step squared [s^2/rad^2]',
            'wheel_min': 'lowest wheel speed while driving, the DAC dead band [m/s]',
            'wheel_max': 'highest wheel speed, the DAC cap [m/s]'}

    def __init__(self, **params):
        self.stats = SolveStats()
        self._qp = None
        self._built_for = None
        super().__init__(**params)

    def validate(self, params):
        """Refuse a bad horizon, wheel limits or input weights (ValueError).

        The horizon must be a whole number of steps; wheel_min < vr < wheel_max (m/s), so
        that the reference drives both wheels on a straight; r_v + rd_v and r_w + rd_w
        must be > 0, else the QP is not strictly convex in the inputs."""
        h = params['horizon']
        if h != round(h):
            raise ValueError(f'mpc: horizon must be a whole number of steps, got {h}')
        if not params['wheel_min'] < params['vr'] < params['wheel_max']:
            raise ValueError(f'mpc: want wheel_min < vr < wheel_max, got {params["wheel_min"]}'
                             f', {params["vr"]}, {params["wheel_max"]} m/s')
        for a, b in (('r_v', 'rd_v'), ('r_w', 'rd_w')):
            if not params[a] + params[b] > 0.0:
                raise ValueError(f'mpc: {a} + {b} must be > 0')

    def reset(self):
        """Drop the solver, its warm start and the previous command and plan."""
        self._solver = None
        self._u_prev = None                  # previous command (v, omega)
        self._plan = None                    # previous plan's absolute inputs, (N, 2)
        self._plan_age = 0

    def _build(self):
        qp = _Qp(self.params)
        osqp, _ = _solver_libs()
        self._solved = osqp.SolverStatus.OSQP_SOLVED
        solver = osqp.OSQP()
        solver.setup(qp.P, np.zeros(qp.nz), qp.A, -np.ones(qp.nw), np.ones(qp.nw),
                     warm_starting=True, verbose=False, polishing=False,
                     eps_abs=1e-5, eps_rel=1e-5, max_iter=4000,
                     adaptive_rho=True, adaptive_rho_interval=25, check_termination=25)
        self._qp, self._solver, self._built_for = qp, solver, dict(self.params)

    def errors(self, inp):
        """(e_y m, e_psi rad, curvatures along the horizon 1/m) of one ControlInput."""
        path = inp.path
        n = int(round(self.params['horizon']))
        if path is None:
            th = inp.theta_e
            e_y = inp.x_e * math.sin(th) - inp.y_e * math.cos(th)
            return e_y, -th, np.zeros(n)
        ahead = np.arange(n) * self.params['step_s'] * self.params['vr']
        kappa = np.array([path.curvature_at(path.station_m + d) for d in ahead])
        return path.cross_track_m, -path.heading_error_rad, kappa

    def compute(self, inp):
        """One cycle: the QP for the current error, its first input as the command."""
        if self._solver is None or self._built_for != self.params:
            self._build()
            self._plan = None                # of the old horizon; the previous command stays
        qp, p = self._qp, self.params
        e_y, e_psi, kappa = self.errors(inp)
        if not (math.isfinite(e_y) and math.isfinite(e_psi) and np.all(np.isfinite(kappa))):
            # an unknown error is no reason to replay the old plan: NaN, the node stops
            return Command(v=float('nan'), omega=float('nan'))
        ref0 = np.array([p['vr'], p['vr'] * kappa[0]])
        u_prev = ref0 if self._u_prev is None else self._u_prev
        q, lo, hi, ax = qp.vectors(np.array([e_y, e_psi, 0.0]), kappa, u_prev)
        t0 = time.perf_counter()
        self._solver.update(q=q, l=lo, u=hi, Ax=ax)
        res = self._solver.solve(raise_error=False)
        self.stats.add(time.perf_counter() - t0)
        if res.info.status_val != self._solved or not np.all(np.isfinite(res.x)):
            self.stats.failures += 1
            # the plan's rows are step_s apart, the cycles dt: replay by elapsed time
            self._plan_age += inp.dt if math.isfinite(inp.dt) and inp.dt > 0.0 else 0.0
            row = int(self._plan_age / p['step_s'] + 1e-9)
            if self._plan is None or row >= len(self._plan):
                return Command(v=float('nan'), omega=float('nan'))
            v, w = self._plan[row]
        else:
            du = res.x[qp.nxv:].reshape(qp.n, NU)
            self._plan = du + np.column_stack((np.full(qp.n, p['vr']), p['vr'] * kappa))
            self._plan_age = 0.0             # time since the plan was made (s)
            v, w = self._plan[0]
        v, w = self.project(float(v), float(w))
        self._u_prev = np.array([v, w])
        return Command(v=v, omega=w)

    def project(self, v, w):
        """(v, omega) with each wheel speed clipped to [wheel_min, wheel_max] (m/s)."""
        hb = 0.5 * WHEEL_TRACK_M
        lo, hi = self.params['wheel_min'], self.params['wheel_max']
        right = min(max(v + hb * w, lo), hi)
        left = min(max(v - hb * w, lo), hi)
        return 0.5 * (right + left), (right - left) / WHEEL_TRACK_M
