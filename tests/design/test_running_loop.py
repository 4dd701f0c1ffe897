"""The running loop (w, q, theta, z) with the guidance closed: its Jacobian and its check.

Truth sources, all independent of :mod:`auvcas.design.running_loop`:

- the closed-loop right-hand side that flies, i.e. the model's CasADi dynamics composed
  with :class:`HinfController`'s CasADi law (the exact nonlinear loop, saturation
  included), differentiated by CasADi (exact Jacobian) and by central finite differences;
- the growth rate of an explicit nonlinear simulation (scipy ``solve_ivp`` of that loop);
- the eigenvalues of the finite-difference Jacobian by numpy.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import find_peaks

from auvcas.control.base import ControlContext
from auvcas.control.guidance import Guidance
from auvcas.control.hinf import HinfController
from auvcas.core.errors import SynthesisError
from auvcas.design.options import LMIOptions
from auvcas.design.policy import design
from auvcas.design.running_loop import RUNNING_LOOP, running_loop_matrix
from auvcas.design.schedule import dense_check, performance_channel
from auvcas.model.disturbance import DisturbanceModel
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.presets import remus100
from auvcas.model.trim import trim
from auvcas.model.vehicle import paper_vehicle

#: The gain ``auvcas design --scenario uncertain --feasibility-alpha 167.8`` found before
#: the running loop was checked (Theorem 4 at the paper's printed alpha): A + B K T is
#: Hurwitz (max Re -0.050), the running loop is not.
K_PRINTED_ALPHA = np.array([1.2584, 9.9039, 28.0054])


def _closed_loop_rhs(model, K, surge, guidance, point=(0.0, 0.0, 0.0), trim_delta=None):
    ctx = ControlContext(
        model=model, surge=surge, guidance=guidance, stern_limit=0.4,
        point=tuple(point), trim_delta=trim_delta,
    )  # fmt: skip
    ctrl = HinfController(K)
    p, law = ctrl.parameters(ctx), ctrl.law()

    def rhs(_t, x):
        delta = float(law(0.0, x, np.zeros(0), 0.0, surge, p)[0])
        return np.asarray(model.dynamics(x, delta, surge), dtype=float).ravel()

    x = ca.SX.sym("x", 4)
    f = model.dynamics(x, law(0.0, x, ca.SX(0, 1), 0.0, surge, p)[0], surge)
    rhs.jacobian = ca.Function("J", [x], [ca.jacobian(f, x)])
    rhs.fast = ca.Function("f", [x], [f])  # one graph call per evaluation (for solve_ivp)
    return rhs


def _fd_jacobian(rhs, x0, h=1e-8):
    # Central differences.  The model's q|q| damping makes the error O(h) at q = 0 (the
    # difference quotient of q|q| is h), so h is small: error ~ 1e-2 h + eps |f| / h ~ 1e-8.
    return np.column_stack(
        [(rhs(0.0, x0 + h * e) - rhs(0.0, x0 - h * e)) / (2 * h) for e in np.eye(4)]
    )


def _check_jacobian(A_run, rhs, x0):
    # CasADi's exact Jacobian of the composed loop: agreement to rounding (entries ~30).
    np.testing.assert_allclose(A_run, np.asarray(rhs.jacobian(x0)), rtol=0, atol=1e-12)
    # Finite differences: the error budget of _fd_jacobian, with a factor 100 of room.
    np.testing.assert_allclose(A_run, _fd_jacobian(rhs, x0), rtol=0, atol=1e-6)


@pytest.mark.parametrize("theta_I, K_z", [(0.1, 0.4), (0.3, 0.2)])
def test_running_loop_matrix_is_the_jacobian_of_the_loop_that_flies(theta_I, K_z):
    model = DivingPlaneModel(paper_vehicle())
    g = Guidance(theta_I=theta_I, K_z=K_z)
    rhs = _closed_loop_rhs(model, K_PRINTED_ALPHA, 2.0, g)
    A_run = running_loop_matrix(model.linearize(surge=2.0), K_PRINTED_ALPHA, g)
    _check_jacobian(A_run, rhs, np.zeros(4))


def test_running_loop_about_a_trim_matches_finite_differences():
    # REMUS 100 flies about its level trim (w0, theta0 != 0, delta0 != 0): the exact
    # atan(w/U) slope and the depth row at theta0 matter there.
    v = remus100()
    model = DivingPlaneModel(v)
    tr = trim(v, 1.5)
    K = np.array([0.5, 2.0, 3.0])
    rhs = _closed_loop_rhs(model, K, 1.5, Guidance(), tr.point, tr.delta)
    x0 = np.array(tr.x0)
    assert np.max(np.abs(rhs(0.0, x0))) < 1e-9  # the trim is an equilibrium of the loop
    _check_jacobian(running_loop_matrix(tr.plant(), K, Guidance()), rhs, x0)


def test_printed_alpha_gain_grows_as_the_running_loop_predicts():
    # Nonlinear simulation of the loop from a small pitch offset: the oscillation's peaks
    # grow at the real part of the running loop's complex pair (+0.0069 1/s).
    model = DivingPlaneModel(paper_vehicle())
    rhs = _closed_loop_rhs(model, K_PRINTED_ALPHA, 2.0, Guidance())
    sol = solve_ivp(lambda _t, x: np.asarray(rhs.fast(x)).ravel(), (0.0, 400.0),
                    [0.0, 0.0, 1e-3, 0.0], method="DOP853", rtol=1e-8, atol=1e-12,
                    dense_output=True)  # fmt: skip
    t = np.linspace(100.0, 400.0, 30001)  # after the -0.08 1/s depth mode has decayed
    theta = sol.sol(t)[2]
    peaks, _ = find_peaks(theta)
    rate = np.polyfit(t[peaks], np.log(theta[peaks]), 1)[0]
    eig = np.linalg.eigvals(running_loop_matrix(model.linearize(surge=2.0), K_PRINTED_ALPHA))
    assert rate > 0.005  # growing, i.e. unstable: the issue's ~0.006 1/s
    # Within 5 %: the amplitude stays ~1e-3 rad (linear regime), the fit spans 95 periods.
    assert rate == pytest.approx(float(np.max(eig.real)), rel=0.05)


def test_design_refuses_a_gain_whose_running_loop_is_unstable():
    plant = DivingPlaneModel(paper_vehicle()).linearize(surge=2.0)
    with pytest.raises(SynthesisError) as info:
        design("uncertain", plant, LMIOptions(objective="feasibility", alpha=167.8),
               coordinates="x")  # fmt: skip
    assert info.value.status == "unstable-running-loop"
    assert "running loop" in str(info.value)


def test_default_design_certifies_its_running_loop():
    model = DivingPlaneModel(paper_vehicle())
    plant = model.linearize(surge=2.0)
    res = design("perturbed", plant)
    chk = res.certificate.loops[RUNNING_LOOP]
    rhs = _closed_loop_rhs(model, res.K.ravel(), 2.0, Guidance())
    truth = np.linalg.eigvals(np.asarray(rhs.jacobian(np.zeros(4))))
    np.testing.assert_allclose(np.sort_complex(chk.eigenvalues), np.sort_complex(truth),
                               atol=1e-6)  # fmt: skip
    assert chk.hurwitz and np.max(truth.real) < 0
    assert res.certificate.to_dict()["loops"]["running_loop"]["hurwitz"] is True


def test_dense_check_refuses_an_unstable_running_loop():
    # A + B K T of this gain is Hurwitz (max Re -0.0503 at 2 m/s, inside the 0.05 margin)
    # and the bound is loose, so only the running loop can fail the interval.
    model = DivingPlaneModel(paper_vehicle())
    plants = {}

    def plant_at(U):
        return plants.setdefault(U, model.linearize(surge=U))

    def channel_at(plant, k, U):
        return performance_channel("perturbed", plant, DisturbanceModel())

    dc = dense_check([2.0], [K_PRINTED_ALPHA], 1e3, channel_at, plant_at)
    assert dc.failed_intervals == ((2.0, 2.0),)
    i = 0
    rhs = _closed_loop_rhs(model, K_PRINTED_ALPHA, 2.0, Guidance())
    truth = float(np.max(np.linalg.eigvals(np.asarray(rhs.jacobian(np.zeros(4)))).real))
    assert dc.running_max_real[i] == pytest.approx(truth, abs=1e-10)  # eig of equal matrices
    assert truth > 0 and np.all(dc.max_real < -0.05)


def _late_fin(rate_hz, dt):
    # the nonlinear sampled-data loop that flies (auvcas.sim.sampled, ZOH at rate_hz, no
    # servo), holding depth 0 from a small pitch offset: (fraction of t > 30 s with the fin
    # at its limit, max |delta| / limit there).  A linearly unstable sampled loop cannot
    # grow past the stern limit: it bangs between the limits instead.
    from auvcas.core.paper import paper_gain
    from auvcas.sim.sampled import Realism, simulate_realistic
    from auvcas.sim.scenarios import DepthCommand, scenario

    sc = scenario("nominal", gain=paper_gain("perturbed"), x0=(0.0, 0.0, 0.01, 0.0),
                  depth_steps=DepthCommand(times=(0.0,), depths=(0.0,)), duration=40.0)  # fmt: skip
    res = simulate_realistic(sc, realism=Realism(control_rate=rate_hz), dt=dt)
    limit = sc.vehicle.stern_limit
    late = np.abs(res.delta[res.t > 30.0])
    return float(np.mean(late >= limit * (1 - 1e-12))), float(np.max(late) / limit)


@pytest.mark.slow
def test_max_stable_period_matches_the_sampled_loop_that_flies():
    from auvcas.core.paper import paper_gain
    from auvcas.design.running_loop import max_stable_period

    plant = DivingPlaneModel(paper_vehicle()).linearize(surge=2.0)
    T = max_stable_period(plant, paper_gain("perturbed"))
    # the external check's measurement of the case-2 gain: 8.66 Hz (3 digits given)
    assert 1.0 / T == pytest.approx(8.66, abs=0.005)
    # truth: the nonlinear sampled simulation, 8 % on either side of 1 / T
    sat, _ = _late_fin(8.0, 0.005)  # 0.125 s > T: the fin bangs between its limits
    assert sat > 0.25  # measured 0.5; a calm fin: 0 (below)
    sat, peak = _late_fin(10.0, 0.01)  # 0.1 s < T: the fin comes to rest
    assert sat == 0.0 and peak < 0.05
    # the default nominal design: 1.68 Hz in the external check
    res = design("nominal", plant)
    sdm = res.extras["sampled_data_margin"]
    assert sdm["min_stable_rate_hz"] == pytest.approx(1.68, abs=0.005)
    assert sdm["min_stable_rate_with_servo_hz"] < sdm["min_stable_rate_hz"]


def test_dense_check_holds_each_point_to_its_local_alpha():
    # Two grid points whose alphas differ by 10x: with the global bound (the larger) the
    # in-between norms pass; held to the alpha interpolated between the neighbours they do
    # not.  Truth: the norms of the interpolated gain's loop, recomputed here directly.
    from auvcas.design.certificate import hinf_norm
    from auvcas.design.schedule import closed_loop

    model = DivingPlaneModel(paper_vehicle())
    res = design("perturbed", model.linearize(surge=2.0))
    K = res.K.ravel()

    def plant_at(U):
        return model.linearize(surge=U)

    def channel_at(plant, k, U):
        return performance_channel("perturbed", plant, DisturbanceModel())

    norms = []
    for U in (1.8, 2.2):
        p = plant_at(U)
        ch = channel_at(p, K, U)
        norms.append(hinf_norm(closed_loop(p.A, p.B, K, U), ch.B_w, ch.C_z, ch.D_zw))
    big = 10 * max(norms)
    glob = dense_check([1.8, 2.2], [K, K], big, channel_at, plant_at)
    assert glob.passed and glob.local_bounds is None
    # local alphas: 0.5 x the true norm at 1.8 m/s, 10 x max at 2.2 m/s
    loc = dense_check([1.8, 2.2], [K, K], big, channel_at, plant_at,
                      local_alpha=[0.5 * norms[0], big])  # fmt: skip
    assert not loc.passed and loc.failed_intervals == ((1.8, 2.2),)
    assert loc.local_bounds[0] == pytest.approx(0.5 * norms[0], rel=1e-12)
