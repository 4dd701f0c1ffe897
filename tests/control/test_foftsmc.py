"""FOFTSMC comparison controller (paper-reading): the law, and the missions it must fly.

Truth sources: a numpy re-derivation of the reaching law solved for delta (vehicle fields
and the Oustaloup state-space matrices, not the CasADi graph); the chain rule by CasADi
AD for ``s'``; paper-reading's 2 % settling definition; physical bounds for chattering;
the other backends (rk4 vs generated C vs CVODES).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from auvcas.control.base import CONTEXT_LAYOUT, ControlContext, Controller
from auvcas.control.foftsmc import FOFTSMC
from auvcas.control.fractional import OustaloupFilter
from auvcas.control.guidance import Guidance

U = 2.0  # surge [m/s] of the paper's runs


@pytest.fixture(scope="module")
def ctx(model):
    return ControlContext(
        model=model,
        surge=U,
        guidance=Guidance(),
        stern_limit=model.vehicle.stern_limit,
    )


# ------------------------------------------------------------------ construction
def test_protocol_and_sizes(ctx):
    c = FOFTSMC()
    assert isinstance(c, Controller)
    assert c.name == "foftsmc"
    assert c.n_states() == 2 * 11 + 3  # two 11th-order Oustaloup filters + 3
    p = c.parameters(ctx)
    law = c.law()
    assert p.size == law.size1_in(5) == CONTEXT_LAYOUT.size + 14
    assert law.name_in() == ["t", "x", "xc", "z_ref", "U", "p"]
    assert law.name_out() == ["delta", "xc_dot", "theta_d"]
    assert law.size1_in(2) == c.n_states()
    assert c.parameters(ctx)[CONTEXT_LAYOUT.size] == c.a  # gains live in p, not the graph


def test_gains_are_not_baked_into_the_graph(ctx):
    """Two gain sets, one graph: the serialised Functions are identical."""
    assert FOFTSMC().law().serialize() == FOFTSMC(k1=3.0, a=0.6).law().serialize()


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"a": 0.0}, "a"),
        ({"a": 1.2}, "a"),
        ({"g": 1.0}, "g"),
        ({"r": 0.0}, "r"),
        ({"l1": float("nan")}, "l1"),
        ({"l2": 0.0}, "l2"),
        ({"k1": 0.0}, "k1"),
        ({"k2": -1.0}, "k2"),
        ({"eta": 0.0}, "eta"),
        ({"phi": float("inf")}, "phi"),
        ({"sig_eps": 0.0}, "sig_eps"),
        ({"tau_guidance": -2.0}, "tau_guidance"),
        ({"tau_command": 0.0}, "tau_command"),
        ({"band": (1e2, 1e-3)}, "band"),
        ({"N": 0}, "N"),
    ],
)
def test_invalid_gains(kwargs, field):
    with pytest.raises(ValueError, match=rf"FOFTSMC\.{field}"):
        FOFTSMC(**kwargs)


def test_initial_state_is_bumpless(ctx):
    c = FOFTSMC()
    x0 = np.array([0.1, 0.1, 0.1, 0.0])
    xc0 = c.initial_state(x0, ctx)
    diag = c.diagnostics()(0.0, x0, xc0, 2.0, U, c.parameters(ctx))
    s, e, e_dot = float(diag[0]), float(diag[2]), float(diag[3])
    assert (s, e, e_dot) == (0.0, 0.0, 0.0)  # exact: theta_D = theta0, theta_D' = q0, zero history


# ------------------------------------------------------------------ the law
def _sig(x, power, eps):
    return x * (x * x + eps * eps) ** ((power - 1) / 2)


def _numpy_law(c: FOFTSMC, vehicle, x, xc, z_ref, guidance):
    """Re-derivation of the law in numpy from the vehicle fields (Eq. 4) and (A, B, C, D)."""
    w, q, theta, z = x
    n = c.filter_order
    x1, x2 = xc[:n], xc[n : 2 * n]
    sigma_f, th_d, th_d_dot = xc[2 * n :]
    A, B, C, D = OustaloupFilter(alpha=c.a - 1, band=c.band, N=c.N).state_space()
    B, C, D = B[:, 0], C[0], D[0, 0]
    theta_r = guidance.theta_I * math.tanh(guidance.K_z * (z - z_ref)) + sigma_f
    wn = 1 / c.tau_command
    th_d_ddot = wn**2 * (theta_r - th_d) - 2 * wn * th_d_dot
    e, e_dot = theta - th_d, q - th_d_dot
    sg = _sig(e, c.g, c.sig_eps)
    h = 1e-6
    sg_dot = (_sig(e + h, c.g, c.sig_eps) - _sig(e - h, c.g, c.sig_eps)) / (2 * h) * e_dot
    x1_dot, x2_dot = A @ x1 + B * e, A @ x2 + B * sg
    I1, I2 = C @ x1 + D * e, C @ x2 + D * sg
    dI1, dI2 = C @ x1_dot + D * e_dot, C @ x2_dot + D * sg_dot
    s = e_dot + c.l1 * I1 + c.l2 * I2
    target = -c.k1 * s - c.k2 * _sig(s, c.r, c.sig_eps) - c.eta * math.tanh(s / c.phi)
    v = vehicle
    F_q = v.z_B * v.buoyancy * math.sin(theta) + v.M_uw * U * w + v.M_uq * U * q
    F_q /= v.pitch_inertia
    G_q = v.M_uuds * U**2 / v.pitch_inertia
    delta_eq = (target - F_q + th_d_ddot - c.l1 * dI1 - c.l2 * dI2) / G_q
    xc_dot = np.concatenate(
        [x1_dot, x2_dot, [(math.atan(w / U) - sigma_f) / c.tau_guidance, th_d_dot, th_d_ddot]]
    )
    return delta_eq, xc_dot, th_d, s, target


@pytest.mark.parametrize("scale", [1e-5, 3e-2])  # unsaturated and saturated
def test_law_matches_numpy_rederivation(ctx, vehicle, scale):
    c = FOFTSMC(a=0.7, k1=2.0)
    rng = np.random.default_rng(7)
    x = np.array([0.01, 0.005, 0.02, 1.9])
    xc = scale * rng.normal(size=c.n_states())
    xc[-3:] = [0.005, 0.018, 0.004]  # command filter near the vehicle's pitch and rate
    delta, xc_dot, theta_d = c.law()(3.0, x, xc, 2.0, U, c.parameters(ctx))
    d_eq, xc_dot_ref, th_ref, _, _ = _numpy_law(c, vehicle, x, xc, 2.0, ctx.guidance)
    lim = vehicle.stern_limit
    if scale == 1e-5:
        assert abs(d_eq) < lim  # the case is meant to be unsaturated
    else:
        assert abs(d_eq) > lim  # ... and this one saturated
    # Same formulas, different arithmetic (filter via matrices, sig' by central difference
    # with h = 1e-6: truncation ~h^2 |sig'''| ~ 1e-12 * 1e3, round-off ~1e-16/h): 1e-8 relative.
    assert float(delta) == pytest.approx(float(np.clip(d_eq, -lim, lim)), rel=1e-8)
    np.testing.assert_allclose(np.asarray(xc_dot).ravel(), xc_dot_ref, rtol=1e-10, atol=1e-12)
    assert float(theta_d) == th_ref


def test_reaching_law_holds_along_the_flow(ctx, model):
    """ds/dt by the chain rule (CasADi AD of s over (x, xc)) equals the reaching law."""
    c = FOFTSMC()
    p = c.parameters(ctx)
    law, diag = c.law(), c.diagnostics()
    x, xc = ca.SX.sym("x", 4), ca.SX.sym("xc", c.n_states())
    delta, xc_dot, _ = law(0.0, x, xc, 2.0, U, p)
    s = diag(0.0, x, xc, 2.0, U, p)[0]
    x_dot = model.dynamics(x, delta, U)
    s_dot = ca.jtimes(s, ca.vertcat(x, xc), ca.vertcat(x_dot, xc_dot))
    f = ca.Function("f", [x, xc], [s, s_dot, delta])
    rng = np.random.default_rng(3)
    for _ in range(5):
        xv = np.array([0.02, 0.01, 0.03, 1.8]) + 0.01 * rng.normal(size=4)
        xcv = 1e-5 * rng.normal(size=c.n_states())  # filter states small: unsaturated
        xcv[-3:] = [math.atan(xv[0] / U), xv[2] - 0.002, xv[1] - 0.001]  # near the vehicle
        sv, sdv, dv = (float(v) for v in f(xv, xcv))
        assert abs(dv) < ctx.stern_limit
        target = -c.k1 * sv - c.k2 * _sig(sv, c.r, c.sig_eps) - c.eta * math.tanh(sv / c.phi)
        # Exact identity up to round-off on O(1) terms.
        assert sdv == pytest.approx(target, abs=1e-10)


def test_no_nan_at_zero_error(ctx):
    """sig^g at e = 0 with g < 1: value and derivatives stay finite (smooth form)."""
    c = FOFTSMC()
    x0 = np.array([0.0, 0.0, 0.0, 2.0])
    xc0 = c.initial_state(x0, ctx)
    x, xc = ca.SX.sym("x", 4), ca.SX.sym("xc", c.n_states())
    delta, xc_dot, _ = c.law()(0.0, x, xc, 2.0, U, c.parameters(ctx))
    out = ca.vertcat(delta, xc_dot)
    J = ca.Function("J", [x, xc], [out, ca.jacobian(out, ca.vertcat(x, xc))])
    val, jac = J(x0, xc0)
    assert np.all(np.isfinite(np.asarray(val))) and np.all(np.isfinite(np.asarray(jac)))


# ------------------------------------------------------------------ missions
SCENARIOS = ("nominal", "perturbed", "uncertain")


@pytest.fixture(scope="module")
def missions():
    """One full 600-s rk4 run (dt = 0.01 s) per scenario, shared by the mission tests."""
    from auvcas.sim.scenarios import scenario
    from auvcas.sim.simulation import simulate

    return {name: simulate(scenario(name), FOFTSMC(), backend="rk4", dt=0.01) for name in SCENARIOS}


def _step_windows(res):
    return res.scenario.depth_steps.steps(float(res.t[-1]))


def _settling_time(t, z, step) -> float | None:
    """paper-reading: time after the step start from which |z - z_ref| stays in 2 % of it."""
    m = (t >= step.start) & (t < step.end)
    outside = np.flatnonzero(np.abs(z[m] - step.to_depth) > 0.02 * step.size)
    if outside.size == 0:
        return 0.0
    if outside[-1] == m.sum() - 1:
        return None
    return float(t[m][outside[-1] + 1] - step.start)


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIOS)
def test_every_step_settles(missions, name):
    res = missions[name]
    for step in _step_windows(res):
        ts = _settling_time(res.t, res.z, step)
        assert ts is not None, f"{name}: step to {step.to_depth} m never settled"
        # The guidance alone needs ~4 depth time constants 1/(U theta_I K_z) = 12.5 s plus the
        # approach at the maximum descent rate U theta_I = 0.2 m/s (6 m: ~30 s): well under
        # the 200 s of a step.  Measured 47-58 s.
        assert ts < 120.0
        m = (res.t >= step.start) & (res.t < step.end)
        direction = np.sign(step.to_depth - step.from_depth)
        overshoot = max(0.0, float(np.max(direction * (res.z[m] - step.to_depth))))
        assert overshoot < 0.02 * step.size  # never leaves the settling band on the far side


def _late_delta(res, step):
    m = (res.t >= step.start + 20.0) & (res.t < step.end)
    return np.diff(res.delta[m]), float(res.t[m][-1] - res.t[m][0])


def _disturbance_delta_amplitude(res) -> float:
    """Stern angle needed to cancel the sinusoidal disturbance in the pitch equation [rad].

    ``D_i omega`` pushes pitch directly with amplitude ``g2`` and through heave: ``w`` answers
    ``g1 sin t`` with at most its DC gain ``g1 / |Z_w U / m_h|``, which ``M_w U / I_p`` turns
    into a pitch moment.  The stern plane cancels both through ``G_q = M_ds U^2 / I_p``.
    """
    v = res.scenario.vehicle
    d = res.scenario.disturbance
    if d is None:
        return 0.0
    w_amp = abs(d.g1) / abs(v.Z_uw * U / v.heave_mass)
    moment = abs(d.g2) + abs(v.M_uw * U / v.pitch_inertia) * w_amp
    return moment / abs(v.M_uuds * U**2 / v.pitch_inertia)


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIOS)
def test_no_chattering(missions, name):
    """Stern plane smooth after each step's first 20 s.

    Chattering at the integration step would reverse delta every step or two (about 100
    reversals per second at dt = 0.01 s).  Physics allows: none but a few reversals for the
    nominal plant (a settling transient), and for the disturbed plants two per period of the
    fastest forcing harmonic (sin t, cos t, sin 2t times a state oscillating at 1 rad/s:
    at most 3 rad/s).  Total variation: at most two full periods' worth of the amplitude
    that cancels the disturbance (4 A per period, factor 2 margin for the uncertainty
    term), or one stern-limit range for the nominal plant.  Reversals smaller than
    1e-9 rad (round-off, far below any actuator resolution) are not counted.
    """
    res = missions[name]
    amp = _disturbance_delta_amplitude(res)
    for step in _step_windows(res):
        d_delta, span = _late_delta(res, step)
        big = d_delta[np.abs(d_delta) > 1e-9]
        reversals = int(np.sum(np.sign(big[1:]) != np.sign(big[:-1])))
        tv = float(np.sum(np.abs(d_delta)))
        if amp == 0.0:
            assert reversals <= 10
            assert tv <= res.scenario.vehicle.stern_limit
        else:
            assert reversals <= 2 * span * 3.0 / (2 * math.pi)
            assert tv <= 2 * 4 * amp * span / (2 * math.pi)


@pytest.mark.parametrize("name", SCENARIOS)
def test_saturation_only_at_start(missions, name):
    """The stern plane may hit its limit only during the first step's first seconds."""
    res = missions[name]
    lim = res.scenario.vehicle.stern_limit
    assert np.max(np.abs(res.delta)) <= lim + 1e-12
    saturated = res.t[np.abs(res.delta) >= lim - 1e-9]
    assert saturated.size == 0 or saturated.max() < 5.0


# ------------------------------------------------------------------ backends
@pytest.mark.slow
def test_backends_agree():
    """c vs rk4 to 1e-9 (same step, compiled); rk4 (dt 0.01) vs CVODES (rtol 1e-10) in depth.

    paper-reading bounds rk4 vs CVODES by 1e-4 m in depth; RK4's global error at
    dt = 0.01 s with poles up to ~53 rad/s (|lambda| dt = 0.53) is ~(lambda dt)^4 / 120 of
    the fast transients, far below that.
    """
    from auvcas.codegen import compiler as codegen
    from auvcas.sim.scenarios import scenario
    from auvcas.sim.simulation import simulate

    sc = scenario("perturbed")
    ref = simulate(sc, FOFTSMC(), backend="rk4", duration=30.0)
    cv = simulate(sc, FOFTSMC(), backend="cvodes", duration=30.0)
    assert np.max(np.abs(ref.z - cv.z)) < 1e-4
    np.testing.assert_allclose(ref.xc, cv.xc, atol=1e-4)
    if codegen.find_compiler() is None:
        pytest.skip("no C compiler: the c backend falls back to rk4")
    cc = simulate(sc, FOFTSMC(), backend="c", duration=30.0)
    assert cc.backend == "c"
    assert np.max(np.abs(cc.x - ref.x)) <= 1e-9
    assert np.max(np.abs(cc.delta - ref.delta)) <= 1e-9
