"""Closed-loop simulation backends (paper-reading): agreement between independent integrators."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from auvcas.bench.scipy_loop import scipy_mission
from auvcas.core.errors import SimulationError
from auvcas.core.paper import paper_gain
from auvcas.model.speed import SpeedProfile
from auvcas.sim.closed_loop import build_closed_loop, scenario_controller, step_trig, time_grid
from auvcas.sim.scenarios import DepthCommand, scenario
from auvcas.sim.simulation import simulate

K2 = paper_gain(
    "perturbed"
)  # stabilising with u = K x (paper-reading), usable before auvcas.design.lmi
#: A short schedule with breakpoints inside a short horizon, so the tests cross them.
FAST = DepthCommand(times=(0.0, 3.0, 6.0), depths=(2.0, 8.0, 6.0))


def _sc(name, **kw):
    return scenario(name, gain=K2, depth_steps=FAST, duration=9.0, **kw)


@pytest.mark.parametrize("name", ["nominal", "perturbed", "uncertain"])
def test_rk4_matches_cvodes(name):
    sc = _sc(name)
    r = simulate(sc, backend="rk4", dt=0.01)
    ref = simulate(sc, backend="cvodes", dt=0.01)  # rtol 1e-10, reset at each breakpoint
    np.testing.assert_array_equal(r.t, ref.t)
    # paper-reading agreement bound: RK4 at dt = 0.01 vs the CVODES reference, 1e-4 m in depth
    assert np.max(np.abs(r.z - ref.z)) <= 1e-4
    assert np.max(np.abs(r.x - ref.x)) <= 1e-4  # all states, same bound (O(1) magnitudes)
    np.testing.assert_array_equal(r.z_ref, ref.z_ref)


def test_rk4_fourth_order():
    """Global error of RK4 falls ~16x when dt halves (truth: 4th order) away from kinks."""
    sc = scenario("perturbed", gain=(0.2, 0.5, 0.5), duration=4.0, x0=(0.0, 0.0, 0.0, 1.9))
    ref = simulate(sc, backend="cvodes", dt=0.1)
    errs = []
    for dt in (0.1, 0.05):
        r = simulate(sc, backend="rk4", dt=dt)
        assert np.max(np.abs(r.delta)) < sc.vehicle.stern_limit  # smooth: no saturation kink
        errs.append(np.max(np.abs(r.x[:: round(0.1 / dt)] - ref.x)))
    assert 12 < errs[0] / errs[1] < 20  # 2^4 = 16 with a margin for higher-order terms


@pytest.mark.slow
@pytest.mark.parametrize("name", ["perturbed", "uncertain"])
def test_rk4_matches_independent_numpy_scipy(name):
    """The CasADi assembly (model + D_i omega + M Delta N x + law) vs a numpy RHS in bench.py."""
    sc = scenario(name, gain=K2, duration=20.0)
    r = simulate(sc, backend="rk4")
    t, x = scipy_mission(sc, K2, dt=0.01, duration=20.0)
    np.testing.assert_allclose(t, r.t, rtol=0, atol=1e-12)
    # solve_ivp runs at rtol 1e-6 / atol 1e-9: its global error over 20 s is ~1e-5 here
    assert np.max(np.abs(x - r.x)) <= 1e-4


@pytest.mark.parametrize(
    ("dt", "duration"),
    [(0.01, 9.0), (0.01, 9.005), (0.7, 9.0)],  # uniform; short last step; off-grid switch
)
def test_c_matches_rk4(dt, duration):
    sc = _sc("uncertain")
    rc = simulate(sc, backend="c", dt=dt, duration=duration)
    r = simulate(sc, backend="rk4", dt=dt, duration=duration)
    assert rc.backend == "c"
    # paper-reading: same step, compiled vs CasADi VM: <= 1e-9 everywhere
    assert np.max(np.abs(rc.x - r.x)) <= 1e-9
    assert np.max(np.abs(rc.delta - r.delta)) <= 1e-9
    assert np.max(np.abs(rc.theta_d - r.theta_d)) <= 1e-9


@pytest.mark.parametrize("dt", [0.01, 0.7])
def test_step_is_classical_rk4_of_rhs(dt):
    """cl_step (stage sin/cos by angle addition from its trig input) vs the textbook RK4
    formula on cl_rhs, which evaluates sin(t), cos(t) itself at every stage time."""
    sc = _sc("uncertain", speed=SpeedProfile(((0.0, 1.2), (600.0, 2.6))))
    cl = build_closed_loop(sc, scenario_controller(sc))
    U = cl.scenario.profile.at  # a ramp: the stages see U at their own times
    rng = np.random.default_rng(3)
    for _ in range(10):
        X = cl.X0 + rng.normal(scale=0.3, size=cl.n_x)
        t, z = rng.uniform(0, 600), rng.uniform(0, 8)

        def f(tt, XX, t=t, z=z):
            return np.asarray(cl.rhs(tt, XX, z, U(tt), cl.pc, cl.pp)[0]).ravel()

        k1 = f(t, X)
        k2 = f(t + dt / 2, X + dt / 2 * k1)
        k3 = f(t + dt / 2, X + dt / 2 * k2)
        k4 = f(t + dt, X + dt * k3)
        ref = X + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        U3 = [U(t), U(t + dt / 2), U(t + dt)]
        got = np.asarray(cl.step(X, t, dt, z, U3, cl.pc, cl.pp, step_trig(t, dt))[0]).ravel()
        # same arithmetic up to the angle-addition round-off (~1e-16 in sin, cos)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13)


@pytest.mark.slow
def test_c_matches_rk4_over_a_full_mission():
    """600 s: the C loop rotates sin t, cos t by dt between exact anchors (every 64 steps);
    the rk4 backend takes numpy's sin, cos of every grid time.  Truth: rk4."""
    sc = scenario("uncertain", gain=K2)
    rc = simulate(sc, backend="c")
    r = simulate(sc, backend="rk4")
    assert np.max(np.abs(rc.x - r.x)) <= 1e-9  # paper-reading bound (measured 3e-15)


def test_one_library_serves_other_numbers():
    """Gain, surge and scenario data are inputs: changing them still agrees with rk4."""
    sc = scenario("uncertain", gain=paper_gain("uncertain"), surge=1.5, duration=5.0)
    rc = simulate(sc, backend="c")
    r = simulate(sc, backend="rk4")
    assert np.max(np.abs(rc.x - r.x)) <= 1e-9  # same bound as above
    other = scenario("uncertain", gain=(1.0, 0.4, 2.0), surge=2.4, duration=5.0)
    assert (
        build_closed_loop(sc, scenario_controller(sc)).step
        is build_closed_loop(other, scenario_controller(other)).step
    )


def test_outputs_are_law_at_samples():
    sc = _sc("perturbed")
    r = simulate(sc, backend="rk4")
    cl = build_closed_loop(sc, scenario_controller(sc))
    for k in (0, 1, 299, 300, 301, r.t.size - 1):
        d, th = cl.output(r.t[k], r.x[k], r.z_ref[k], r.U[k], cl.pc, cl.pp)
        assert float(d) == pytest.approx(r.delta[k], abs=1e-15)  # identical evaluation
        assert float(th) == pytest.approx(r.theta_d[k], abs=1e-15)
    assert r.z_ref[299] == 2.0 and r.z_ref[300] == 8.0  # switch exactly at t = 3 s


def test_breakpoints_on_grid_and_off_grid():
    sc = scenario("nominal", gain=K2)
    g = time_grid(sc, 0.01, 600.0)
    assert g.t.size == 60001 and g.t[20000] == 200.0 and g.t[-1] == 600.0
    assert g.z_step[19999] == 2.0 and g.z_step[20000] == 8.0 and g.z_step[40000] == 6.0
    # off grid (dt = 0.7 does not divide 3 s): the switch is delayed to the next sample
    g2 = time_grid(_sc("nominal"), 0.7, 9.0)
    assert g2.t[-1] == 9.0 and g2.dt[-1] == pytest.approx(9.0 - 12 * 0.7)
    assert g2.z_step[4] == 2.0 and g2.z_step[5] == 8.0  # t = 2.8 -> 2 m, t = 3.5 -> 8 m


def test_result_fields_and_csv(tmp_path):
    r = simulate(_sc("perturbed"), backend="rk4", duration=1.0)
    assert r.x.shape == (101, 4) and r.xc.shape == (101, 0) and r.delta.shape == (101,)
    assert r.labels[:5] == ("t [s]", "w [m/s]", "q [rad/s]", "theta [rad]", "z [m]")
    np.testing.assert_array_equal(r.z, r.x[:, 3])
    np.testing.assert_array_equal(r.gain, K2)
    assert r.controller == "hinf" and r.dt == 0.01
    path = r.to_csv(tmp_path / "traj.csv")
    header = path.read_text().splitlines()[0]
    assert header == "t,w,q,theta,z,delta,z_ref,theta_d,U"
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(data[:, 4], r.z)  # %.17g round-trips doubles exactly


def test_divergence_reports_time():
    # RK4 with dt = 5 s is outside its stability region for this loop: it blows up
    with pytest.raises(SimulationError, match=r"diverged .* at t = \d"):
        simulate(scenario("uncertain", gain=K2), backend="rk4", dt=5.0)


@pytest.mark.parametrize("dt", [5.0, 1.5])
def test_c_loop_divergence_check_matches_numpy_check(dt):
    """The C loop checks each step itself; the rk4 backend's numpy pass over the whole
    result is the independent truth for the first bad sample (same step, same numbers)."""
    sc = scenario("uncertain", gain=K2)
    with pytest.raises(SimulationError) as ref:
        simulate(sc, backend="rk4", dt=dt)
    with pytest.raises(SimulationError) as got:
        simulate(sc, backend="c", dt=dt)
    assert str(got.value) == str(ref.value)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"dt": 0.0},
        {"dt": -0.01},
        {"dt": 2.0, "duration": 1.0},
        {"duration": 0.0},
        {"backend": "euler"},
        {"dt": float("nan")},
    ],
)
def test_bad_input(kwargs):
    with pytest.raises(ValueError):
        simulate(_sc("nominal"), **kwargs)


def test_no_compiler_falls_back_to_rk4(monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.warns(RuntimeWarning, match="rk4"):
        r = simulate(_sc("nominal"), backend="c", duration=1.0)
    assert r.backend == "rk4"


def test_quick_check_settling_with_case2_gain():
    """theta_I = 0.1 gives settling of roughly 40-60 s per step (paper Table 2: 51 s)."""
    from auvcas.sim.metrics import mission_metrics

    m = mission_metrics(simulate(scenario("perturbed", gain=K2), backend="c"))
    for s in m.steps:
        assert 40.0 <= s.settling_time_s <= 60.0  # measured 50.6, 57.3, 49.4 s


def test_rk4_chunks_equal_one_mapaccum(monkeypatch):
    """The rk4 backend runs a mission as mapaccum chunks of RK4_CHUNK steps: the same step
    Function applied in the same order, so a split into 7-step chunks (with a remainder)
    equals one 53-step mapaccum bit for bit."""
    S = sys.modules["auvcas.sim.backends"]

    sc = scenario("uncertain", gain=paper_gain("uncertain"), duration=0.53)
    whole = simulate(sc, backend="rk4")
    monkeypatch.setattr(S, "RK4_CHUNK", 7)
    split = simulate(sc, backend="rk4")
    assert whole.t.size == 54
    np.testing.assert_array_equal(split.x, whole.x)
    np.testing.assert_array_equal(split.delta, whole.delta)
    np.testing.assert_array_equal(split.theta_d, whole.theta_d)
