"""Successive-loop PID autopilot: pole placement in closed form, law, and a REMUS mission.

Truth: the placed poles (the roots of the desired polynomials, in closed form) against
the eigenvalues of the companion matrix of the reduced loop built from the gains; the
law against the formulas of the docstring evaluated by hand; the paper's step mission on
REMUS 100 at 1.5 m/s for settling (2 % band, auvcas.sim.metrics).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import auvcas
from auvcas.control.base import ControlContext
from auvcas.control.guidance import Guidance
from auvcas.control.pid import PIDAutopilot, PIDDesignError, pid_law
from auvcas.model.presets import remus100
from auvcas.model.trim import TrimError
from auvcas.sim.metrics import mission_metrics


@pytest.mark.parametrize("U", [0.5, 1.5, 2.5])
@pytest.mark.parametrize("reduction", ["residualize", "neglect"])
def test_inner_loop_poles_are_the_placed_poles(U, reduction):
    v = remus100()
    pid = PIDAutopilot.tuned(
        v, U, omega_n=1.2, zeta=0.7, reduction=reduction, depth_ratio=5.0, require_stable=False
    )
    d = pid.design
    # closed form: -zeta wn +/- j wn sqrt(1 - zeta^2) and -wn / 10
    wn, z = 1.2, 0.7
    want = sorted(
        [complex(-z * wn, -wn * math.sqrt(1 - z * z)), complex(-z * wn, wn * math.sqrt(1 - z * z)),
         complex(-wn / 10, 0)],
        key=lambda c: (c.real, c.imag),
    )  # fmt: skip
    # the reduced loop theta'' = a22 q + a23 theta + b2 delta, delta = -Kp e - Kd q - Ki xi,
    # as a state matrix in (xi, theta, q): independent of the polynomial used in tuned()
    M = np.array(
        [
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [-d.b2 * pid.Ki, d.a23 - d.b2 * pid.Kp, d.a22 - d.b2 * pid.Kd],
        ]
    )
    got = sorted(np.linalg.eigvals(M), key=lambda c: (c.real, c.imag))
    np.testing.assert_allclose(got, want, atol=1e-9)  # eigenvalue round-off of a 3x3
    np.testing.assert_allclose(d.achieved_inner, want, atol=1e-9)
    # outer loop s^2 + U Kpz s + U Kiz with omega_z = wn / 5, zeta_z = 1 (double pole)
    assert U * pid.Kpz == pytest.approx(2 * wn / 5, rel=1e-14)
    assert U * pid.Kiz == pytest.approx((wn / 5) ** 2, rel=1e-14)


def test_residualised_design_stabilises_the_coupled_loop():
    # REMUS is open-loop unstable in pitch (Munk moment); neglecting the heave coupling
    # leaves the coupled linear loop unstable at 1.5 m/s, residualising it does not
    v = remus100()
    good = PIDAutopilot.tuned(v, 1.5).design
    bad = PIDAutopilot.tuned(v, 1.5, reduction="neglect", depth_ratio=5.0, require_stable=False)
    assert good.stable and not bad.design.stable
    with pytest.raises(PIDDesignError, match="not Hurwitz"):
        PIDAutopilot.tuned(v, 1.5, reduction="neglect", depth_ratio=5.0)


@pytest.mark.parametrize("vehicle, U", [(remus100(), 1.5), (auvcas.paper_vehicle(), 2.0)])
def test_full_loop_matrix_is_the_linearised_closed_loop(vehicle, U):
    # truth: central differences of the nonlinear closed loop (model + law) about the trim,
    # state (w, q, theta, xi, z, xi_z), z_ref = 0; h = 1e-6 keeps clamp and saturation off.
    # q = 0 is a kink of q|q| (error <= h |Minv| |M_qq| ~ 3e-5), hence atol 5e-5.
    v = vehicle
    pid = PIDAutopilot.tuned(v, U)
    model = auvcas.DivingPlaneModel(v)
    ctx = ControlContext(model=model, surge=U, guidance=Guidance(), stern_limit=v.stern_limit)
    p, law = pid.parameters(ctx), pid_law()
    w0, _, th0 = pid.design.point

    def f(s):
        x = [s[0], s[1], s[2], s[4]]
        delta, xc_dot, _ = law(0.0, x, [s[3], s[5]], 0.0, U, p)
        xd = np.asarray(model.dynamics(x, delta, U)).ravel()
        xc_dot = np.asarray(xc_dot).ravel()
        return np.array([xd[0], xd[1], xd[2], xc_dot[0], xd[3], xc_dot[1]])

    s0 = np.array([w0, 0.0, th0, 0.0, 0.0, 0.0])
    assert np.abs(f(s0)).max() < 1e-12  # the trim is the loop's equilibrium
    h = 1e-6
    J = np.column_stack([(f(s0 + h * e) - f(s0 - h * e)) / (2 * h) for e in np.eye(6)])
    plant = model.linearize(surge=U, point=pid.design.point)
    np.testing.assert_allclose(pid.closed_loop_matrix(plant), J, atol=5e-5)
    # the shipped design's running loop is Hurwitz by numpy's eigenvalues of the FD Jacobian
    assert pid.design.stable and np.max(np.linalg.eigvals(J).real) < 0


def test_every_shipped_vehicle_gets_a_stable_pid():
    # paper vehicle at 2 m/s: the textbook ratio 5 is unstable (+0.036 1/s, its own
    # evidence), so the tuning widens the loop separation; REMUS keeps ratio 5.
    paper = PIDAutopilot.tuned(auvcas.paper_vehicle(), 2.0).design
    assert paper.tried[0][0] == 5.0 and paper.tried[0][1] == pytest.approx(0.0362, abs=1e-4)
    assert paper.stable and paper.depth_ratio == 8.0
    remus = PIDAutopilot.tuned(remus100(), 1.5).design
    assert remus.stable and remus.depth_ratio == 5.0


def test_tuning_rules_are_enforced():
    v = remus100()
    with pytest.raises(ValueError, match="at least 5x slower"):
        PIDAutopilot.tuned(v, 1.5, depth_ratio=3)
    with pytest.raises(TrimError, match="U = 1 m/s"):
        PIDAutopilot.tuned(v, 1.0)  # no level trim within the stern limit at 1 m/s
    pid = PIDAutopilot.tuned(v, 1.0, point=(0.0, 0.0, 0.0))  # explicit point: fine
    assert pid.delta0 == 0.0


def test_law_matches_formulas():
    v = remus100()
    pid = PIDAutopilot.tuned(v, 1.5)
    ctx = ControlContext(
        model=auvcas.DivingPlaneModel(v), surge=1.5, guidance=Guidance(), stern_limit=v.stern_limit
    )
    p = pid.parameters(ctx)
    law = pid_law()
    assert law.name() == "pid_successive_loop"
    x, xc, z_ref = [0.01, 0.02, -0.03, 4.9], [0.1, -0.2], 5.0
    delta, xc_dot, theta_ref = (np.asarray(o).ravel() for o in law(0.0, x, xc, z_ref, 1.5, p))
    e_z = x[3] - z_ref
    th_u = pid.theta0 + pid.Kpz * e_z + pid.Kiz * xc[1]
    assert abs(th_u) < pid.theta_max  # unclamped case
    e = x[2] - th_u
    u = pid.delta0 - pid.Kp * e - pid.Kd * x[1] - pid.Ki * xc[0]
    assert abs(u) < v.stern_limit
    assert theta_ref[0] == pytest.approx(th_u, abs=1e-15)
    assert delta[0] == pytest.approx(u, abs=1e-15)
    np.testing.assert_allclose(xc_dot, [e, e_z], atol=1e-15)
    # far too deep: pitch command clamped nose-up; back-calculation pulls xi_z so that the
    # unclamped command tracks the clamp: xi_z' = e_z + (theta_max - theta_u) / (Kiz T_tz)
    xs = [0.0, 0.0, -0.5, 50.0]  # and pitched nose-down by 0.5 rad
    delta, xc_dot, theta_ref = (np.asarray(o).ravel() for o in law(0.0, xs, xc, 0.0, 1.5, p))
    assert theta_ref[0] == pid.theta_max
    th_u = pid.theta0 + pid.Kpz * 50.0 + pid.Kiz * xc[1]
    want = 50.0 + (pid.theta_max - th_u) / (pid.Kiz * pid.tracking_time_z)
    assert xc_dot[1] == pytest.approx(want, rel=1e-14)
    # and the stern is saturated with xi' = e - (sat(u) - u) / (Ki T_t)
    e = xs[2] - pid.theta_max
    u = pid.delta0 - pid.Kp * e - pid.Ki * xc[0]
    assert abs(u) > v.stern_limit and abs(delta[0]) == v.stern_limit
    want = e - (delta[0] - u) / (pid.Ki * pid.tracking_time)
    assert xc_dot[0] == pytest.approx(want, rel=1e-12)


@pytest.mark.slow
def test_remus_step_mission_settles():
    # the paper's mission (2, 8, 6 m at 0, 200, 400 s) on REMUS 100 at 1.5 m/s
    v = remus100()
    pid = PIDAutopilot.tuned(v, 1.5)
    sc = auvcas.scenario("nominal", vehicle=v, surge=1.5, gain=(0.0, 0.0, 0.0))
    res = auvcas.simulate(sc, controller=pid, backend="rk4", dt=0.02)
    # the anti-windup keeps the right-hand side continuous: CVODES (rtol 1e-10) runs it
    # and agrees with RK4 (dt = 0.02: global error ~dt^4 ~ 1e-7 on these slow dynamics)
    ref = auvcas.simulate(sc, controller=pid, backend="cvodes", dt=0.02, duration=200.0)
    np.testing.assert_allclose(res.x[: ref.t.size], ref.x, atol=1e-5)
    m = mission_metrics(res)
    for s in m.steps:
        assert s.settling_time_s is not None and s.settling_time_s < 150.0, s
        assert s.sse_pct < 0.1, s  # integral action: no standing error despite W != B
    assert np.abs(res.delta).max() <= v.stern_limit + 1e-15
    assert np.abs(res.theta_d).max() <= pid.theta_max + 1e-15
    assert res.xc.shape == (res.t.size, 2)
