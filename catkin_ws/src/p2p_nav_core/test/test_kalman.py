"""Kalman filter of eqs. 6-9: matrices, the two process models, partial updates, heading
wrap, and the paper's Kalman scenario."""
import math

from filterpy.kalman import KalmanFilter
from filterpy.kalman import update as filterpy_update
import numpy as np
import pytest

from p2p_nav_core.estimation.kalman import (DEFAULT_MODEL, SCENARIO_STD, PoseKalman, control_matrix,
                                            kf_predict, kf_update,
                                            kalman_scenario, scenario_truth, transition_matrix)
from p2p_nav_core.geo.angles import wrap_angle


def test_eq7_matrices_paper():
    ts = 0.1
    f = np.array([[1, ts, 0, 0, 0, 0],
                  [0, 1, 0, 0, 0, 0],
                  [0, 0, 1, ts, 0, 0],
                  [0, 0, 0, 1, 0, 0],
                  [0, 0, 0, 0, 1, ts],
                  [0, 0, 0, 0, 0, 1]], dtype=float)
    np.testing.assert_allclose(transition_matrix(ts, 'paper'), f)
    # theta = pi/3: cos = 0.5, sin = 0.866025; rows cos*Ts, cos, sin*Ts, sin | Ts, 1
    b = np.array([[0.05, 0], [0.5, 0], [0.0866025, 0], [0.866025, 0], [0, 0.1], [0, 1]])
    np.testing.assert_allclose(control_matrix(math.pi / 3, ts, 'paper'), b, atol=1e-6)


def test_cv_matrices():
    ts = 0.05
    f = transition_matrix(ts, 'cv')
    # positions/heading integrate the state's velocities, velocities are replaced
    assert f[0, 1] == f[2, 3] == f[4, 5] == ts
    assert f[1, 1] == f[3, 3] == f[5, 5] == 0.0
    b = control_matrix(math.pi / 2, ts, 'cv')
    np.testing.assert_allclose(b, [[0, 0], [0, 0], [0, 0], [1, 0], [0, 0], [0, 1]], atol=1e-12)


def test_unknown_model_refused():
    with pytest.raises(ValueError, match='unknown Kalman model'):
        PoseKalman('ekf')


def _filter(model, x0=(0, 0, 0, 0, 0, 0)):
    kf = PoseKalman(model)
    kf.initialize(x0, 1.0)
    return kf


def test_paper_model_accumulates_velocity_as_printed():
    # theta = 0, u = (1 m/s, 0), Ts = 0.1, from rest: vX += cos(0)*1 each step and
    # X += Ts*vX_prev + Ts*cos(0)*1:
    #   k=1: X = 0 + 0 + 0.1 = 0.1, vX = 1;  k=2: X = 0.1 + 0.1 + 0.1 = 0.3, vX = 2;
    #   k=3: X = 0.3 + 0.2 + 0.1 = 0.6, vX = 3
    kf = _filter('paper')
    xs = []
    for _ in range(3):
        kf.predict(0.1, (1.0, 0.0))
        xs.append(kf.x)
    np.testing.assert_allclose([x[0] for x in xs], [0.1, 0.3, 0.6])
    np.testing.assert_allclose([x[1] for x in xs], [1.0, 2.0, 3.0])
    # the turn rate too: u = (0, 1): theta = 0 + 0 + 0.1, omega = 1; then 0.1 + 0.1 + 0.1, 2
    kf = _filter('paper')
    kf.predict(0.1, (0.0, 1.0))
    kf.predict(0.1, (0.0, 1.0))
    assert kf.x[4] == pytest.approx(0.3)
    assert kf.x[5] == pytest.approx(2.0)


def test_cv_model_sets_velocity_from_command():
    # theta = 0, u = (1, 0), Ts = 0.1, from rest: vX = 1 every step, X += Ts*vX_prev:
    #   X = 0, 0.1, 0.2; vX = 1, 1, 1
    kf = _filter('cv')
    xs = []
    for _ in range(3):
        kf.predict(0.1, (1.0, 0.0))
        xs.append(kf.x)
    np.testing.assert_allclose([x[0] for x in xs], [0.0, 0.1, 0.2], atol=1e-12)
    np.testing.assert_allclose([x[1] for x in xs], [1.0, 1.0, 1.0])
    # heading pi/2, u = (2, 0.5): vY = 2*sin(pi/2) = 2, vX = 0, omega = 0.5
    kf = _filter('cv', (0, 0, 0, 0, math.pi / 2, 0))
    kf.predict(0.1, (2.0, 0.5))
    np.testing.assert_allclose(kf.x, [0, 0, 0, 2, math.pi / 2, 0.5], atol=1e-12)


def test_partial_updates_touch_only_what_was_measured():
    kf = _filter('cv')
    # P = I, R = I: K = 1/2 -> X = 0.5, Y = 1.0; P_XX = 0.5; the rest untouched
    kf.update_position(1.0, 2.0, [1.0, 1.0])
    np.testing.assert_allclose(kf.x, [0.5, 0, 1.0, 0, 0, 0])
    np.testing.assert_allclose(np.diag(kf.P), [0.5, 1, 0.5, 1, 1, 1])
    # velocity with R = 3 I: K = 1/4 -> vX = 0.25*4 = 1, vY = 0.25*(-2) = -0.5
    kf.update_velocity(4.0, -2.0, 3.0)
    np.testing.assert_allclose(kf.x, [0.5, 1.0, 1.0, -0.5, 0, 0])
    # heading only (no omega): K = 1/(1 + 1) on theta
    kf.update_heading(0.4, 1.0)
    np.testing.assert_allclose(kf.x, [0.5, 1.0, 1.0, -0.5, 0.2, 0])
    kf.update_heading(0.2, 1.0, omega=0.9, var_omega=0.5)   # omega: K = 1/1.5 -> 0.6
    assert kf.x[5] == pytest.approx(0.6)
    with pytest.raises(ValueError):
        kf.update_position(float('nan'), 0.0, 1.0)
    np.testing.assert_allclose(kf.x[0], 0.5)                 # a refused update changes nothing


def test_full_covariance_accepted():
    kf = _filter('cv')
    kf.update_position(1.0, 0.0, [[1.0, 0.5], [0.5, 1.0]])
    # S = I + R = [[2, .5], [.5, 2]], K = S^-1 (P = I); x = S^-1 [1, 0] = [2, -0.5]/3.75
    np.testing.assert_allclose([kf.x[0], kf.x[2]], [2 / 3.75, -0.5 / 3.75])
    with pytest.raises(ValueError):
        kf.update_position(0, 0, [[1, 0, 0]])


def test_heading_residual_wrapped():
    # theta = 3.0, measured -3.1 (just across the +-pi seam), equal variances (K = 1/2):
    # residual = wrap(-3.1 - 3.0) = 2 pi - 6.1 = 0.183185 -> theta = 3.0916 (not -0.05)
    kf = _filter('cv', (0, 0, 0, 0, 3.0, 0))
    kf.update_heading(-3.1, 1.0)
    assert kf.x[4] == pytest.approx(3.0 + 0.5 * (2 * math.pi - 6.1))
    # theta kept wrapped after a prediction across pi: 3.1 + 0.1*1 = 3.2 -> 3.2 - 2 pi
    kf = _filter('cv', (0, 0, 0, 0, 3.1, 1.0))
    kf.predict(0.1, (0.0, 1.0))
    assert kf.x[4] == pytest.approx(3.2 - 2 * math.pi)
    # and after an update that lands across it
    kf = _filter('cv', (0, 0, 0, 0, 3.1, 0))
    kf.update_heading(-3.0, 1e-6)
    assert kf.x[4] == pytest.approx(-3.0, abs=1e-5)
    # initial heading wrapped too
    assert _filter('cv', (0, 0, 0, 0, 3 * math.pi, 0)).x[4] == pytest.approx(math.pi)


def test_reset_and_use_before_initialize():
    kf = _filter('cv')
    assert kf.initialized
    kf.reset()
    assert not kf.initialized
    with pytest.raises(RuntimeError):
        kf.predict(0.05, (0, 0))


def test_scenario_truth_is_the_unicycle():
    t = np.array([0.0, 1e-6, 1.0, 1.0 + 1e-6])
    s = scenario_truth(t)
    np.testing.assert_allclose(s[0], [2, -1, -1, 0, math.pi, -0.8727], atol=1e-12)
    for i in (0, 2):                 # finite-difference velocity = the vx, vy columns
        np.testing.assert_allclose((s[i + 1, 0] - s[i, 0]) / 1e-6, s[i, 1], atol=1e-5)
        np.testing.assert_allclose((s[i + 1, 2] - s[i, 2]) / 1e-6, s[i, 3], atol=1e-5)
    # after 1 s: heading pi - 0.8727; speed 1 m/s
    assert s[2, 4] == pytest.approx(math.pi - 0.8727)
    assert math.hypot(s[2, 1], s[2, 3]) == pytest.approx(1.0)


def test_scenario_noise_free_is_exact():
    # noise 0 -> R = 0 -> K = I on every measured component: the estimate is the truth
    r = kalman_scenario(DEFAULT_MODEL, seed=1, noise_scale=0.0)
    assert r.rms_est_x < 1e-9 and r.rms_est_y < 1e-9


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_scenario_default_model_tracks(seed):
    # Paper scenario, GPS every step, Q = I >> R: the filter follows the measurements; the
    # estimate's RMS error must not exceed the raw noise (sigma 0.02 m: RMS of 100 samples
    # lies within 0.02*(1 +- 0.2) with overwhelming probability), so the bound is 0.025 m.
    r = kalman_scenario(DEFAULT_MODEL, seed=seed)
    assert r.rms_raw_x == pytest.approx(SCENARIO_STD[0], rel=0.25)
    assert r.rms_est_x < 0.025 and r.rms_est_y < 0.025
    assert r.rms_est_x <= 1.001 * r.rms_raw_x and r.rms_est_y <= 1.001 * r.rms_raw_y


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_default_model_predicts_between_fixes(seed):
    # GPS only every second step (10 Hz GPS, 20 Hz filter in the field). At an unmeasured
    # step the cv prediction X + Ts*vX adds about Ts*sigma_v = 0.01 m to the 0.02 m of the
    # last fix: RMS ~ sqrt(0.02^2 + 0.01^2/2) = 0.021 -> bound 0.03 m. Holding the last fix
    # is off by ~Ts*1 m/s = 0.1 m every other step (RMS ~0.05); the printed paper model
    # double-counts the motion and is no better than holding.
    cv = kalman_scenario('cv', seed=seed, gps_every=2)
    paper = kalman_scenario('paper', seed=seed, gps_every=2)
    assert cv.rms_est_x < 0.03 and cv.rms_est_y < 0.03
    assert cv.rms_raw_x > 0.04
    assert cv.rms_est_x < 0.7 * paper.rms_est_x and cv.rms_est_y < 0.7 * paper.rms_est_y


def test_converges_from_a_wrong_start():
    # start 1 m off in X and Y, 0.5 rad off in heading, velocity zero: after 1 s (10 updates)
    # the position error is back to measurement noise (< 3 sigma = 0.06 m).
    r = kalman_scenario(DEFAULT_MODEL, seed=3, x0=(3.0, 0.0, -2.0, 0.0, math.pi - 0.5, 0.0))
    err = np.hypot(r.est[:, 0] - r.truth[:, 0], r.est[:, 2] - r.truth[:, 2])
    assert np.all(err[10:] < 0.06)
    th_err = np.array([wrap_angle(a) for a in r.est[10:, 4] - r.truth[10:, 4]])
    assert np.sqrt(np.mean(th_err ** 2)) < 1.5 * SCENARIO_STD[4]     # RMS ~ the IMU noise


def test_position_nis_by_hand():
    # P = I initially; predicted (X, Y) = (1, 2); fix (1.3, 1.6) with R = 0.25 I:
    # r = (0.3, -0.4), S = 1.25 I, d^2 = (0.09 + 0.16) / 1.25 = 0.2
    kf = PoseKalman('cv')
    kf.initialize([1.0, 0.0, 2.0, 0.0, 0.0, 0.0], 1.0)
    assert kf.position_nis(1.3, 1.6, 0.25) == pytest.approx(0.2)
    # a 1 m jump at RTK sigma 2 cm with P_xy = (2 cm)^2: d^2 = 1 / 8e-4 = 1250
    kf.initialize([0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [4e-4, 1, 4e-4, 1, 1, 1])
    assert kf.position_nis(1.0, 0.0, 4e-4) == pytest.approx(1250.0)
    # it only looks: the state is unchanged
    assert kf.x[0] == 0.0 and kf.P[0, 0] == pytest.approx(4e-4)
    with pytest.raises(ValueError):
        kf.position_nis(math.nan, 0.0, 4e-4)


def test_kf_update_scalar_by_hand():
    # one state, P = 4, R = 1, z - x = 5: S = 5, K = 0.8, x = 0 + 0.8 * 5 = 4,
    # P = (1 - 0.8)^2 * 4 + 0.8^2 * 1 = 0.16 + 0.64 = 0.8 (= (1 - K) P, Joseph or not)
    x, p = kf_update(np.array([0.0]), np.array([[4.0]]), np.array([5.0]),
                     np.array([[1.0]]), np.array([[1.0]]))
    assert x[0] == pytest.approx(4.0) and p[0, 0] == pytest.approx(0.8)


def test_kf_predict_by_hand():
    # x = [1, 2] with F = [[1, 0.5], [0, 1]], B u = [0, 3]: x' = [2, 5];
    # P = I: F P F' = [[1.25, 0.5], [0.5, 1]], + Q = 0.1 I
    x, p = kf_predict(np.array([1.0, 2.0]), np.eye(2), np.array([[1.0, 0.5], [0.0, 1.0]]),
                      np.array([[0.0], [1.0]]), np.array([3.0]), 0.1 * np.eye(2))
    assert x.tolist() == pytest.approx([2.0, 5.0])
    assert p.tolist() == [pytest.approx([1.35, 0.5]), pytest.approx([0.5, 1.1])]


@pytest.mark.parametrize('seed', range(5))
def test_kf_steps_match_filterpy(seed):
    # the written-out steps against the library they replace, on random full matrices
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(6, 6))
    p = a @ a.T + 0.1 * np.eye(6)
    x = rng.normal(size=6)
    f, b, u = rng.normal(size=(6, 6)), rng.normal(size=(6, 2)), rng.normal(size=2)
    q = np.diag(rng.uniform(0.01, 1.0, 6))
    kf = KalmanFilter(dim_x=6, dim_z=6, dim_u=2)
    kf.x, kf.P = x.copy(), p.copy()
    kf.predict(u=u, B=b, F=f, Q=q)
    mine = kf_predict(x, p, f, b, u, q)
    np.testing.assert_allclose(mine[0], kf.x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(mine[1], kf.P, rtol=1e-10, atol=1e-10)
    h = rng.normal(size=(2, 6))
    c = rng.normal(size=(2, 2))
    r, z = c @ c.T + 0.1 * np.eye(2), rng.normal(size=2)
    ref = filterpy_update(mine[0], mine[1], z, r, h)
    got = kf_update(mine[0], mine[1], z, r, h)
    np.testing.assert_allclose(got[0], ref[0], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(got[1], ref[1], rtol=1e-9, atol=1e-9)


def test_an_update_of_some_components_is_the_general_updates_to_the_bit():
    # PoseKalman's heading and velocity updates select state components: by indexing,
    # the same numbers as the product with the selector H, on random filters
    from p2p_nav_core.estimation.kalman import _kf_update_rows, _rows, _selector, kf_update
    rng = np.random.default_rng(11)
    assert _rows((4, 5)) == slice(4, 6, 1) and _rows((1, 3)) == slice(1, 4, 2)
    assert _rows((4,)) == slice(4, 5, 1) and _rows((0, 2, 3)) is None
    for idx in ((4, 5), (1, 3), (4,), (0, 1, 2)):
        for _ in range(200):
            a = rng.normal(size=(6, 6))
            p = a @ a.T * rng.uniform(1e-6, 1.0) + np.eye(6) * 1e-9
            x = rng.normal(size=6)
            z = rng.normal(size=len(idx))
            r = np.diag(rng.uniform(1e-6, 1.0, len(idx)))
            want_x, want_p = kf_update(x, p, z, r, _selector(idx))
            got_x, got_p = _kf_update_rows(x, p, z, r, _rows(idx))
            assert got_x.tobytes() == want_x.tobytes()
            assert got_p.tobytes() == want_p.tobytes()


def test_the_filters_updates_by_index_are_its_general_updates_to_the_bit(monkeypatch):
    # the real case: a cv-model PoseKalman from a diagonal P0 (its zero rows and columns),
    # predicted and updated by fixes, velocities and headings; the same run with the
    # selector product (_rows finds no slice) gives the same numbers to the bit
    from p2p_nav_core.estimation import kalman

    def run():
        rng = np.random.default_rng(5)
        k = PoseKalman()
        k.initialize([1.0, 0.0, 2.0, 0.0, 0.3, 0.0], [0.01, 0.0, 0.01, 0.0, 0.001, 0.0])
        out = []
        for i in range(300):
            k.predict(0.05, (0.4, 0.02 * math.sin(i / 10.0)))
            if i % 2 == 0:
                k.update_position(*rng.normal([0.02 * i, 0.01 * i], 0.02), [4e-4, 4e-4])
                k.update_velocity(*rng.normal([0.37, 0.15], 0.05), [2.5e-3, 2.5e-3])
            k.update_heading(0.3 + rng.normal(0.0, 0.01), 1e-4,
                             rng.normal(0.0, 0.01) if i % 3 else None,
                             1e-4 if i % 3 else None)
            out.append(np.concatenate([k.x, k.P.ravel()]).tobytes())
        return out

    fast = run()
    monkeypatch.setattr(kalman, '_rows', lambda idx: None)
    assert run() == fast
