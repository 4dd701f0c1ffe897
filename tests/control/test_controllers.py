"""H-infinity controller law (Eqs. 9-10, 15) against an independent numpy implementation."""

from __future__ import annotations

import numpy as np
import pytest

from auvcas.control.base import CONTEXT_LAYOUT, ControlContext, Controller
from auvcas.control.guidance import Guidance
from auvcas.control.hinf import HINF_LAYOUT, HinfController
from auvcas.core.paper import paper_gain
from auvcas.sim.controllers import make_controller
from auvcas.sim.scenarios import scenario


def _ctx(model, vehicle, surge=2.0):
    return ControlContext(
        model=model,
        surge=surge,
        guidance=Guidance(),
        stern_limit=vehicle.stern_limit,
    )


def _numpy_law(v, plant, K, x, z_ref, U, theta_I=0.1, K_z=0.4):
    """Eqs. 9-10 and 15 written from the paper with numpy (no CasADi)."""
    w, q, th, z = x
    theta_d = theta_I * np.tanh(K_z * (z - z_ref)) + np.arctan(w / U)
    F = np.array(
        [
            ((v.weight - v.buoyancy) * np.cos(th) + v.Z_uw * U * w + (v.mass + v.Z_uq) * U * q)
            / v.heave_mass,
            (v.z_B * v.buoyancy * np.sin(th) + v.M_uw * U * w + v.M_uq * U * q) / v.pitch_inertia,
            q,
        ]
    )
    f = F - plant.A @ x[:3]
    u = K @ np.array([w, q, th - theta_d]) - (np.linalg.pinv(plant.B) @ f).item()
    return float(np.clip(u, -v.stern_limit, v.stern_limit)), float(theta_d)


def test_protocol_and_parameters(model, vehicle):
    c = HinfController(paper_gain("perturbed"))
    assert isinstance(c, Controller) and c.name == "hinf" and c.n_states() == 0
    ctx = _ctx(model, vehicle)
    p = c.parameters(ctx)
    assert p.shape == (CONTEXT_LAYOUT.size + 3,) == (HINF_LAYOUT.size,)
    np.testing.assert_array_equal(HINF_LAYOUT.unpack(p).K, paper_gain("perturbed"))  # as is
    np.testing.assert_array_equal(p[HINF_LAYOUT.slice("K")], paper_gain("perturbed"))
    assert c.initial_state(np.zeros(4), ctx).shape == (0,)


@pytest.mark.parametrize("surge", [1.0, 2.0, 3.0])
def test_law_matches_numpy(model, vehicle, surge):
    rng = np.random.default_rng(3)
    K = paper_gain("perturbed")
    c = HinfController(K)
    ctx = _ctx(model, vehicle, surge)
    law, p = c.law(), c.parameters(ctx)
    n_sat = 0
    for _ in range(30):
        x = rng.normal(scale=[0.05, 0.02, 0.05, 1.0])
        z_ref = rng.uniform(-2, 2)
        delta, xc_dot, theta_d = law(0.0, x, np.zeros((0, 1)), z_ref, surge, p)
        d_ref, th_ref = _numpy_law(vehicle, model.linearize(surge=surge), K, x, z_ref, surge)
        # same formula, different arithmetic order: agreement to round-off (1e-12 abs on O(1))
        assert float(delta) == pytest.approx(d_ref, abs=1e-12)
        assert float(theta_d) == pytest.approx(th_ref, abs=1e-12)
        n_sat += abs(d_ref) == vehicle.stern_limit
    assert 0 < n_sat < 30  # the sample exercises both the linear and the saturated branch


def test_closed_loop_structure_without_saturation(model, vehicle):
    """Eq. 10: with |u| below the limit, x3' = A x3 + B K e + (I - B B+) f(x)."""
    K = np.array([0.1, 0.2, 0.3])  # small gain: no saturation at the test point
    c = HinfController(K)
    ctx = _ctx(model, vehicle)
    x = np.array([0.05, -0.02, 0.03, 1.0])
    z_ref = 1.2
    delta, _, theta_d = c.law()(0.0, x, np.zeros((0, 1)), z_ref, 2.0, c.parameters(ctx))
    assert abs(float(delta)) < vehicle.stern_limit
    xdot = np.asarray(model.dynamics(x, float(delta), 2.0)).ravel()[:3]
    plant = model.linearize(surge=2.0)
    A, B = plant.A, plant.B
    f = np.asarray(model.drift(x[:3], 2.0)).ravel() - A @ x[:3]
    e = np.array([x[0], x[1], x[2] - float(theta_d)])
    expect = A @ x[:3] + (B @ K.reshape(1, 3) @ e) + (np.eye(3) - B @ np.linalg.pinv(B)) @ f
    np.testing.assert_allclose(xdot, expect, atol=1e-14)  # algebraic identity, round-off only


@pytest.mark.parametrize("K", [(1.0, 2.0), (1.0, 2.0, float("nan")), "abc"])
def test_bad_gain(K):
    with pytest.raises(ValueError):
        HinfController(K)


def test_registry():
    sc = scenario("perturbed", gain=paper_gain("perturbed"))
    c = make_controller("hinf", sc)
    np.testing.assert_array_equal(c.K, paper_gain("perturbed"))
    c2 = make_controller("hinf", sc, gain=(1.0, 2.0, 3.0))
    np.testing.assert_array_equal(c2.K, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="hinf, foftsmc, pid, lqr, open-loop"):
        make_controller("lqg", sc)
    with pytest.raises(ValueError, match="'hinf' only"):
        make_controller("foftsmc", sc, gain=(1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="stern profile"):
        make_controller("open-loop", sc)
    assert make_controller("pid", sc).name == "pid"
    assert make_controller("lqr", sc).name == "lqr"
    assert make_controller("open-loop", sc, knots=((0.0, 0.05),)).name == "open-loop"
    try:
        import auvcas.control.foftsmc  # noqa: F401
    except ImportError:
        with pytest.raises(ValueError, match="not available"):
            make_controller("foftsmc", sc)
    else:
        assert make_controller("foftsmc", sc).name == "foftsmc"
