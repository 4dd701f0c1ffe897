"""Gain scheduling: certificates at and between grid points, the polytopic LMI.

Truth sources: the independent H-inf norm (Hamiltonian, ``auvcas.hinf_norm``) and a plain
numpy frequency sweep of ``C (jwI - A_cl)^-1 B_w + D``; the closed loop rebuilt here from
``linearize`` and a hand-written ``T(U)``; ``numpy.interp`` semantics written out; the
Lyapunov decrease ``V(t) <= V(0) exp(-2 r t)`` of the common X along a scipy-integrated
trajectory of the linear time-varying loop.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import auvcas
from auvcas.design.policy import SCENARIO_DEFAULTS
from auvcas.design.schedule import (
    GainSchedule,
    ScheduleError,
    dense_check,
    design_schedule,
    interpolate_gain,
    load_schedule,
    performance_channel,
    polytopic_design,
)
from auvcas.model.disturbance import DisturbanceModel

GRID = np.linspace(0.5, 3.0, 26)
C = np.array([[0.0, 0.0, 1.0]])
#: Same tolerance as the certificates (auvcas.design.certificate.HINF_RTOL): the norm is computed to
#: ~1e-10 relative; the rest covers the solver's feasibility residuals at the margin eps.
RTOL = 1e-6


def T(U: float) -> np.ndarray:
    """e = (w, q, theta - w/U) = T x (Theorem 1, linearised), written out by hand."""
    return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0 / U, 0.0, 1.0]])


OMEGA = np.logspace(-4, 3, 4000)  # rad/s


def sweep_peak(A, B, Cz, D) -> float:
    """max_w sigma_max(G(jw)) on a frequency grid (a lower bound of the H-inf norm)."""
    out = 0.0
    for wk in OMEGA:
        G = Cz @ np.linalg.solve(1j * wk * np.eye(A.shape[0]) - A, B) + D
        out = max(out, float(np.linalg.svd(G, compute_uv=False)[0]))
    return out


@pytest.fixture(scope="module")
def model():
    return auvcas.DivingPlaneModel(auvcas.paper_vehicle())


@pytest.fixture(scope="module", params=["nominal", "perturbed"])
def grid_schedule(request):
    return design_schedule(request.param, GRID)


@pytest.fixture(scope="module")
def poly_schedule():
    return design_schedule("perturbed", GRID, method="polytopic")


@pytest.mark.slow
def test_every_grid_point_norm_below_alpha(grid_schedule):
    s = grid_schedule
    assert s.certified and s.method == "grid" and len(s.certificates) == GRID.size
    for c in s.certificates:
        norm = auvcas.hinf_norm(c.A_cl, c.B_w, c.C_z, c.D_zw)
        assert norm <= c.alpha * (1 + RTOL)
        peak = sweep_peak(c.A_cl, c.B_w, c.C_z, c.D_zw)
        assert peak <= c.alpha * (1 + RTOL)
        assert peak <= norm * (1 + 1e-9)  # a sweep can only under-estimate the norm
        assert peak >= norm * (1 - 1e-2)  # and the 4000-point grid resolves the peak to 1 %
        assert np.all(c.eigenvalues.real < -0.1 + 1e-6)  # decay_rate 0.1 imposed at the points


@pytest.mark.slow
def test_A_cl_is_the_jacobian_with_the_gain_in_guidance_coordinates(grid_schedule, model):
    dist = DisturbanceModel()
    for c in grid_schedule.certificates:
        plant = model.linearize(surge=c.surge)
        A_cl = plant.A + plant.B @ c.K.reshape(1, 3) @ T(c.surge)
        assert_allclose(c.A_cl, A_cl, rtol=0, atol=1e-13)  # same product, rounding only
        assert_allclose(np.sort_complex(c.eigenvalues), np.sort_complex(np.linalg.eigvals(A_cl)),
                        atol=1e-10)  # fmt: skip
        # the default design's output z = [C x; rho u] with u = K T x (auvcas.design.policy)
        rho = SCENARIO_DEFAULTS[grid_schedule.scenario]["effort_weight"]
        effort = rho * c.K.reshape(1, 3) @ T(c.surge)
        if grid_schedule.scenario == "nominal":  # D_i := B, D_o := 0
            assert_array_equal(c.B_w, plant.B)
            assert_array_equal(c.D_zw, np.zeros((2, 1)))
        else:
            assert_array_equal(c.B_w, dist.Di)
            assert_array_equal(c.D_zw, np.vstack([dist.Do, np.zeros((1, 3))]))
        assert_allclose(c.C_z, np.vstack([C, effort]), rtol=1e-12, atol=1e-15)


def test_interpolation_exact_at_points_linear_between_clamped_outside(grid_schedule):
    s = grid_schedule
    for i, u in enumerate(s.grid):
        assert_array_equal(s.gain(u), s.K[i])
    rng = np.random.default_rng(0)
    for _ in range(50):
        i = int(rng.integers(0, s.grid.size - 1))
        th = float(rng.random())
        u = s.grid[i] + th * (s.grid[i + 1] - s.grid[i])
        assert_allclose(s.gain(u), (1 - th) * s.K[i] + th * s.K[i + 1], rtol=1e-12, atol=1e-12)
    assert_array_equal(s.gain(0.1), s.K[0])
    assert_array_equal(s.gain(10.0), s.K[-1])
    assert "piecewise-linear" in s.to_dict()["interpolation"]


def test_runtime_table_law_matches_the_interpolation(grid_schedule):
    """The CasADi law of the table equals the fixed-gain law with K(U): exactly at the points."""
    from auvcas.control.base import ControlContext
    from auvcas.control.guidance import Guidance
    from auvcas.control.scheduled_hinf import ScheduledHinf

    s = grid_schedule
    ctrl = ScheduledHinf(s)
    ctx = ControlContext(model=auvcas.DivingPlaneModel(auvcas.paper_vehicle()), surge=2.0,
                         guidance=Guidance(), stern_limit=0.4363)  # fmt: skip
    x = np.array([0.05, -0.02, 0.03, 1.0])
    p = ctrl.parameters(ctx)
    for u in [*s.grid[::5], s.grid[-1]]:
        fixed = auvcas.HinfController(s.gain(u))
        a = ctrl.law()(0.0, x, np.zeros(0), 2.0, u, p)[0]
        b = fixed.law()(0.0, x, np.zeros(0), 2.0, u, fixed.parameters(ctx))[0]
        assert float(a) == float(b)
    for u in (0.61, 1.337, 2.99, 0.2, 5.0):  # between points, and clamped outside
        fixed = auvcas.HinfController(s.gain(u))
        a = ctrl.law()(0.0, x, np.zeros(0), 2.0, u, p)[0]
        b = fixed.law()(0.0, x, np.zeros(0), 2.0, u, fixed.parameters(ctx))[0]
        assert float(a) == pytest.approx(float(b), rel=1e-12, abs=1e-14)


def test_dense_check_is_ten_times_denser_and_its_worst_values_recompute(grid_schedule, model):
    s = grid_schedule
    dc = s.dense_check
    assert dc.passed and dc.density >= 10
    assert dc.surges.size >= 10 * (s.grid.size - 1)
    assert dc.worst_norm <= s.bound * (1 + RTOL)
    assert dc.worst_max_real_eigenvalue <= -dc.margin
    U = dc.worst_surge
    plant = model.linearize(surge=U)
    A_cl = plant.A + plant.B @ s.gain(U).reshape(1, 3) @ T(U)
    rho = SCENARIO_DEFAULTS[s.scenario]["effort_weight"]
    ch = performance_channel(s.scenario, plant, DisturbanceModel(), K=s.gain(U), surge=U, rho=rho)
    assert auvcas.hinf_norm(A_cl, ch.B_w, ch.C_z, ch.D_zw) == pytest.approx(dc.worst_norm, rel=1e-9)
    d = s.to_dict()["dense_check"]
    assert {"points", "worst_surge", "worst_norm", "worst_max_real_eigenvalue"} <= set(d)


def test_failing_interval_is_named_then_refined():
    # A 2-point nominal schedule on [0.5, 3] fails its dense check (the in-between norms
    # exceed the alpha interpolated between the two points); refining certifies it.
    # (On [0.3, 3] it is refused for good: the running loop (w, q, theta, z) at 0.3-0.47
    # m/s is unstable, +2.3e-5 1/s, whatever the refinement.)
    with pytest.raises(ScheduleError, match=r"interval \[0.5, 3\] m/s") as info:
        design_schedule("nominal", [0.5, 3.0], max_refinements=0)
    assert info.value.interval == (0.5, 3.0)
    assert info.value.schedule is not None and not info.value.schedule.certified
    s = design_schedule("nominal", [0.5, 3.0])
    assert s.certified and s.grid.size > 2 and s.grid[0] == 0.5 and s.grid[-1] == 3.0


def test_dense_check_flags_a_bad_table(model):
    """A table whose middle row is sign-flipped must fail on both intervals around it."""
    s = design_schedule("perturbed", [1.0, 2.0, 3.0])
    K = s.K.copy()
    K[1] = -K[1]
    rho = SCENARIO_DEFAULTS["perturbed"]["effort_weight"]

    def channel(p, k, u):
        return performance_channel("perturbed", p, DisturbanceModel(), K=k, surge=u, rho=rho)

    dc = dense_check(s.grid, K, s.bound, channel, lambda u: model.linearize(surge=u))
    assert not dc.passed
    assert (1.0, 2.0) in dc.failed_intervals and (2.0, 3.0) in dc.failed_intervals


def test_json_round_trip_and_bad_files(grid_schedule, tmp_path):
    path = grid_schedule.save(tmp_path / "schedule.json")
    data = json.loads(path.read_text())
    for key in ("grid", "K", "alpha", "interpolation", "bound", "dense_check", "certificates",
                "method", "options", "versions"):  # fmt: skip
        assert key in data
    for key in ("A_cl", "B_w", "C_z", "D_zw", "alpha", "eigenvalues"):
        assert key in data["certificates"][0]
    back = load_schedule(path)
    assert_array_equal(back.grid, grid_schedule.grid)
    assert_array_equal(back.K, grid_schedule.K)
    assert back.certified and back.certificates[3].hinf == grid_schedule.certificates[3].hinf
    (tmp_path / "bad.json").write_text('{"grid": [1, 2]}')
    with pytest.raises(ValueError, match="not a gain schedule"):
        load_schedule(tmp_path / "bad.json")
    (tmp_path / "bad.txt").write_text("not json")
    with pytest.raises(ValueError, match="not a schedule file"):
        load_schedule(tmp_path / "bad.txt")


@pytest.mark.slow
def test_one_point_schedule_reproduces_the_fixed_gain_bit_for_bit():
    from auvcas.codegen.compiler import find_compiler
    from auvcas.control.scheduled_hinf import ScheduledHinf

    sc = auvcas.scenario("perturbed")
    K = auvcas.resolve_gain(sc)
    one = design_schedule("perturbed", [2.0])
    assert_array_equal(one.K[0], K)  # the same LMI at the same speed (deterministic)
    for backend in ("rk4", "c") if find_compiler() else ("rk4",):
        a = auvcas.simulate(sc, auvcas.HinfController(K), backend=backend)
        b = auvcas.simulate(sc, ScheduledHinf(one), backend=backend)
        assert b.backend == backend
        assert_array_equal(a.x, b.x)
        assert_array_equal(a.delta, b.delta)
        # theta_D is recorded, not fed back: the output Function of the other graph may sum
        # its two terms in another order (measured: 1 ulp at one sample of 60001)
        np.testing.assert_array_max_ulp(a.theta_d, b.theta_d, maxulp=1)


@pytest.mark.slow
def test_backends_agree_on_a_speed_ramp(grid_schedule):
    from auvcas.codegen.compiler import find_compiler
    from auvcas.control.scheduled_hinf import ScheduledHinf

    if find_compiler() is None:
        pytest.skip("no C compiler")
    prof = auvcas.SpeedProfile(((0.0, 0.8), (10.0, 0.8), (40.0, 2.5)))
    sc = auvcas.scenario(grid_schedule.scenario, speed=prof, duration=60.0)
    ctrl = ScheduledHinf(grid_schedule)
    runs = {b: auvcas.simulate(sc, ctrl, backend=b) for b in ("c", "rk4", "cvodes")}
    # c vs rk4: the same RK4 step, so rounding only; cvodes (rtol 1e-10) vs RK4 at
    # dt = 0.01 s: the RK4 truncation error, well under 1e-4 m.
    assert np.max(np.abs(runs["c"].x - runs["rk4"].x)) <= 1e-9
    assert np.max(np.abs(runs["cvodes"].z - runs["rk4"].z)) <= 1e-4


# --------------------------------------------------------------------------- polytopic


@pytest.mark.slow
def test_polytopic_gain_at_random_speeds(poly_schedule, model):
    s = poly_schedule
    assert s.certified and s.method == "polytopic"
    P = s.polytopic
    X = np.array(P["X"])
    alpha = P["alpha"]
    poly = polytopic_design("perturbed", model, (0.5, 3.0))
    assert poly.alpha == pytest.approx(alpha, rel=1e-9)
    dist = DisturbanceModel()
    rng = np.random.default_rng(1)
    for U in rng.uniform(0.5, 3.0, 40):
        plant = model.linearize(surge=U)
        K = poly.gain(U)
        A_cl = plant.A + plant.B @ K.reshape(1, 3) @ T(U)
        assert np.all(np.linalg.eigvals(A_cl).real < -poly.decay_rate + 1e-6)
        assert auvcas.hinf_norm(A_cl, dist.Di, C, dist.Do) <= alpha * (1 + RTOL)
        assert np.linalg.norm(K) <= poly.max_gain * (1 + RTOL)
        # the common X: Eq. 21 at this frozen U holds with the same X (any rate of U)
        AX = A_cl @ X
        L = np.block([
            [AX + AX.T + 2 * poly.decay_rate * X, dist.Di, (C @ X).T],
            [dist.Di.T, -alpha * np.eye(3), dist.Do.T],
            [C @ X, dist.Do, -alpha * np.eye(1)],
        ])  # fmt: skip
        assert np.max(np.linalg.eigvalsh(L)) <= 1e-9
    cons = P["conservatism"]
    assert cons["ratio"] == pytest.approx(alpha / cons["grid_bound"], rel=1e-12)
    assert cons["ratio"] >= 1.0  # one gain law for every U and rate cannot beat per-U designs


@pytest.mark.slow
def test_polytopic_fast_sinusoidal_speed_trajectory_decays(model):
    """x' = A_cl(U(t)) x with U(t) = 1.75 + 1.25 sin(5 t): V = x^T X^-1 x decays at 2 r."""
    from scipy.integrate import solve_ivp

    poly = polytopic_design("perturbed", model, (0.5, 3.0))
    P = np.linalg.inv(poly.X)
    r = poly.decay_rate

    def f(t, x):
        U = 1.75 + 1.25 * np.sin(5.0 * t)
        plant = model.linearize(surge=U)
        return (plant.A + plant.B @ poly.gain(U).reshape(1, 3) @ T(U)) @ x

    x0 = np.array([0.1, 0.1, 0.1])
    sol = solve_ivp(f, (0.0, 40.0), x0, rtol=1e-10, atol=1e-13, dense_output=True)
    ts = np.linspace(0.0, 40.0, 801)
    xs = sol.sol(ts)
    V = np.einsum("it,ij,jt->t", xs, P, xs)
    assert np.all(V <= V[0] * np.exp(-2 * r * ts) * (1 + 1e-6) + 1e-18)
    assert np.all(np.isfinite(xs)) and np.max(np.abs(xs[:, -1])) < 1e-3 * np.max(np.abs(x0))


@pytest.mark.slow
def test_polytopic_table_on_a_fast_nonlinear_speed_profile_stays_bounded(poly_schedule):
    from auvcas.control.scheduled_hinf import ScheduledHinf

    ts = np.arange(0.0, 120.0 + 1e-9, 0.25)
    prof = auvcas.SpeedProfile(tuple((float(t), 1.75 + 1.2 * np.sin(2.0 * t)) for t in ts))
    sc = auvcas.scenario("perturbed", speed=prof, duration=120.0)
    res = auvcas.simulate(sc, ScheduledHinf(poly_schedule), backend="rk4")
    assert np.all(np.isfinite(res.x))
    assert np.max(np.abs(res.x[:, 2])) < 0.5  # pitch stays within +-29 deg
    assert abs(res.z[-1] - 2.0) < 0.1  # and the 2-m step is tracked


@pytest.mark.slow
def test_polytopic_infeasible_reports_largest_feasible_subinterval(model):
    with pytest.raises(ScheduleError, match="largest feasible sub-interval") as info:
        design_schedule("uncertain", GRID, method="polytopic")
    lo, hi = info.value.feasible_interval
    poly = polytopic_design("uncertain", model, (lo, hi))  # it is feasible
    assert poly.alpha > 0
    i = int(np.searchsorted(GRID, lo))
    if i > 0:  # one grid step wider on the left is not
        with pytest.raises(auvcas.SynthesisError):
            polytopic_design("uncertain", model, (float(GRID[i - 1]), hi))


def test_bad_input():
    with pytest.raises(ValueError, match="strictly increasing"):
        design_schedule("nominal", [2.0, 1.0])
    with pytest.raises(ValueError, match="> 0"):
        design_schedule("nominal", [0.0, 1.0])
    with pytest.raises(ValueError, match="method"):
        design_schedule("nominal", [1.0, 2.0], method="box")
    with pytest.raises(ValueError):
        GainSchedule(grid=[1.0, 2.0], K=np.zeros((3, 3)), alpha=[1, 1], bound=1.0)
    assert interpolate_gain([1.0], [[1, 2, 3]], 5.0).tolist() == [1.0, 2.0, 3.0]
