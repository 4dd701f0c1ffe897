"""KF and EKF of the augmented model.

Truth sources: scipy's ``solve_discrete_are`` (the steady-state gain), numerical
quadrature (Van Loan's Q), python-control's ``obsv`` (observability rank), central finite
differences (the EKF's Jacobian), the KF itself (EKF on the linear model), and the model's
own equations and the H-inf law Function (the offset-free target).
"""

from __future__ import annotations

import math

import casadi as ca
import control
import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from auvcas.control.base import CONTEXT_LAYOUT, ControlContext
from auvcas.control.guidance import Guidance
from auvcas.control.hinf import HinfController
from auvcas.estimation.kalman import EstimatorDivergence, KalmanFilter, kalman_design
from auvcas.estimation.model import augmented_rhs, discretize, rk4_step
from auvcas.estimation.sensors import parse_sensors
from auvcas.estimation.target import law_offsets, trim_target
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.presets import remus100
from auvcas.model.vehicle import paper_vehicle

MODELS = {"remus100": (DivingPlaneModel(remus100()), 1.5),
          "paper": (DivingPlaneModel(paper_vehicle()), 2.0)}  # fmt: skip


@pytest.mark.parametrize("vehicle", list(MODELS))
@pytest.mark.parametrize("sensors", ["depth,pitch,pitch_rate", "depth,pitch,pitch_rate,heave"])
def test_steady_state_gain_equals_scipy_dare(vehicle, sensors) -> None:
    model, U = MODELS[vehicle]
    d = kalman_design("kf", model, U, 10.0, parse_sensors(sensors))
    P = scipy.linalg.solve_discrete_are(d.model.Phi.T, d.C.T, d.model.Q, d.R)
    L = P @ d.C.T @ np.linalg.inv(d.C @ P @ d.C.T + d.R)
    # the recursion stops at a relative change of 1e-14 and the DARE is well conditioned
    # here (R, Q > 0): agreement to 1e-9 relative leaves five orders for its conditioning
    assert np.max(np.abs(d.L - L)) <= 1e-9 * np.max(np.abs(L))
    assert np.max(np.abs(d.P - P)) <= 1e-9 * np.max(np.abs(P))


@pytest.mark.slow
def test_van_loan_q_equals_quadrature() -> None:
    model, U = MODELS["remus100"]
    h = 0.1
    dm = discretize(model, U, h)
    S = np.diag([1e-4, 1e-4, 0, 0, 4e-5, 4e-5])
    Q = scipy.integrate.quad_vec(
        lambda s: (E := scipy.linalg.expm(dm.A * s)) @ S @ E.T, 0.0, h, epsabs=1e-16
    )[0]
    # quad_vec's adaptive Gauss-Kronrod rule on a smooth integrand: ~1e-12 relative
    np.testing.assert_allclose(dm.Q, Q, rtol=1e-9, atol=1e-18)
    # and Phi is the flow of A: expm written out as a Taylor series to 30 terms
    T = sum(np.linalg.matrix_power(dm.A * h, k) / float(math.factorial(k)) for k in range(30))
    np.testing.assert_allclose(dm.Phi, T, rtol=0, atol=1e-13)


@pytest.mark.parametrize(
    ("sensors", "named"),
    [("pitch,pitch_rate", "z [m]"), ("heave,pitch,pitch_rate", "z [m]"), ("depth", "d_q")],
)
def test_unobservable_sets_are_refused_with_the_direction(sensors, named) -> None:
    model, U = MODELS["remus100"]
    dm = discretize(model, U, 0.1)
    s = parse_sensors(sensors)
    C = np.hstack([s.C, np.zeros((len(s.channels), 2))])
    assert np.linalg.matrix_rank(control.obsv(dm.Phi, C), tol=1e-10) < 6  # python-control
    with pytest.raises(ValueError, match="unobservable") as exc:
        kalman_design("kf", model, U, 10.0, s)
    assert named in str(exc.value) and sensors in str(exc.value)


def test_ekf_jacobian_matches_finite_differences() -> None:
    model, U = MODELS["remus100"]
    step = rk4_step()
    xa = np.array([0.05, -0.02, 0.08, 3.0, 0.01, -0.004])
    _, J = step(xa, 0.05, U, 0.1, model.coefficients)
    J = np.asarray(J)
    eps = 1e-6
    fd = np.column_stack([
        (np.asarray(step(xa + e, 0.05, U, 0.1, model.coefficients)[0])
         - np.asarray(step(xa - e, 0.05, U, 0.1, model.coefficients)[0])).ravel() / (2 * eps)
        for e in np.eye(6) * eps
    ])  # fmt: skip
    # central differences: truncation ~ eps^2 |f'''| ~ 1e-12, round-off ~ 1e-16 / eps
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-8)


def test_ekf_on_the_linear_model_equals_the_kf() -> None:
    model, U = MODELS["paper"]
    kf = KalmanFilter(kalman_design("kf", model, U, 10.0))
    ekf = KalmanFilter(kalman_design("ekf", model, U, 10.0))
    m = kf.design.model
    xa, d, u, h, v = (ca.SX.sym(n, k) for n, k in (("xa", 6), ("d", 1), ("U", 1), ("h", 1),
                                                   ("v", model.coefficients.size)))  # fmt: skip
    nxt = ca.mtimes(ca.DM(m.Phi), xa) + ca.DM(m.Gamma) * d + ca.DM(m.c)
    ekf._step = ca.Function("lin", [xa, d, u, h, v], [nxt, ca.jacobian(nxt, xa)])
    rng = np.random.default_rng(1)
    for k in range(50):
        y = rng.normal(size=3) * 0.01 + [2.0, 0.0, 0.0]
        a, b = kf.correct(0.1 * k, y), ekf.correct(0.1 * k, y)
        # same arithmetic in another order (CasADi's product): round-off only
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
        np.testing.assert_allclose(kf.P, ekf.P, rtol=1e-12, atol=1e-18)
        kf.predict(0.1 * k, 0.01 * np.sin(k), U)
        ekf.predict(0.1 * k, 0.01 * np.sin(k), U)


def test_non_finite_measurement_is_estimator_divergence() -> None:
    model, U = MODELS["paper"]
    f = KalmanFilter(kalman_design("kf", model, U, 10.0))
    with pytest.raises(EstimatorDivergence, match="at t = 3.5 s") as exc:
        f.correct(3.5, np.array([np.nan, 0.0, 0.0]))
    assert exc.value.time == 3.5


@pytest.mark.parametrize("kind", ["kf", "ekf"])
def test_target_is_a_rest_point_and_the_law_returns_its_trim(kind) -> None:
    model, U = MODELS["remus100"]
    design = kalman_design(kind, model, U, 10.0)
    dist = np.array([0.02, -0.01])
    tg = trim_target(design, dist, U)
    xa = np.array([tg.w0, 0.0, tg.theta0, 5.0, *dist])
    if kind == "ekf":  # the nonlinear equations themselves at U
        r = np.asarray(augmented_rhs()(xa, tg.delta0, U, model.coefficients)).ravel()
    else:  # the linear model the KF predicts with
        r = design.model.A @ xa + design.model.B * tg.delta0 + design.model.f0
    assert np.max(np.abs(r[[0, 1, 3]])) < 1e-12  # Newton to round-off
    # the H-inf law Function, fed the offsets, commands delta0 at the trim state at depth
    ctx = ControlContext(model=model, surge=U, guidance=Guidance(), stern_limit=10.0)
    hinf = HinfController([-1.0, 2.0, 3.0])
    p = hinf.parameters(ctx)
    p[CONTEXT_LAYOUT.slice("e0")], p[CONTEXT_LAYOUT.slice("c_off")] = law_offsets(
        tg, model, (0.0, 0.0, 0.0), U
    )
    delta, _, _ = hinf.law()(0.0, xa[:4], [], 5.0, U, p)
    assert float(delta) == pytest.approx(tg.delta0, abs=1e-12)
