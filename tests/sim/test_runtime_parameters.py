"""The parameterised core: vehicle coefficients and U(t) are runtime inputs of one graph
and one compiled library per controller law, addressed by named layouts.

Truth sources: the paper's Eqs. 2-5 written out by hand (the special-case identity), an
independent numpy/scipy closed loop with U(t) in every term (``auvcas.bench.scipy_loop``), the
CVODES reference, and the files left in a fresh cache."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import auvcas
from auvcas import clear_caches
from auvcas.bench.scipy_loop import scipy_mission
from auvcas.codegen.compiler import find_compiler
from auvcas.core.layout import Layout
from auvcas.core.paper import paper_gain
from auvcas.model.speed import SpeedProfile, parse_speed_profile
from auvcas.sim.scenarios import DepthCommand, scenario

K2 = paper_gain("perturbed")
FAST = DepthCommand(times=(0.0, 3.0, 6.0), depths=(2.0, 8.0, 6.0))
RAMP = SpeedProfile(((0.0, 1.5), (4.0, 2.5), (7.0, 2.0)))


def _paper_eqs(v, x, delta, U):
    """Paper Eqs. 2-5, written out by hand with the paper's coefficient names.

    Returns the derivative and, per entry, the sum of the magnitudes of its terms (for the
    round-off bound of the comparison)."""
    w, q, th, _ = x
    Z_w, Z_q, M_w, M_q, Z_ds, M_ds = v.Z_uw, v.Z_uq, v.M_uw, v.M_uq, v.Z_uuds, v.M_uuds
    tw = [(v.weight - v.buoyancy) * math.cos(th), Z_w * U * w, (v.mass + Z_q) * U * q,
          Z_ds * U**2 * delta]  # fmt: skip
    tq = [v.z_B * v.buoyancy * math.sin(th), M_w * U * w, M_q * U * q, M_ds * U**2 * delta]
    tz = [-U * math.sin(th), w * math.cos(th)]
    xdot = np.array([sum(tw) / (v.mass - v.Z_wdot), sum(tq) / (v.inertia_y - v.M_qdot), q,
                     sum(tz)])  # fmt: skip
    mag = np.array([sum(map(abs, tw)), sum(map(abs, tq)), abs(q), sum(map(abs, tz))])
    return xdot, mag


def test_paper_model_is_an_exact_special_case(model, vehicle):
    """The family with the paper preset is Eqs. 2-5, to round-off.

    The model multiplies ``c (U w)`` (features shared with the controller) where the
    hand-written equations multiply ``(c U) w``; the zero coefficients add exact zeros.  So
    the two differ by the rounding of a few products and sums: bounded by
    ``8 eps sum|terms|`` per entry (a 4-term sum with one extra rounding per product; the
    measured largest difference is 3.6e-15 on 2000 points)."""
    rng = np.random.default_rng(5)
    eps = np.finfo(float).eps
    for _ in range(200):
        x = rng.normal(scale=[0.5, 0.5, 1.0, 5.0])
        d, U = rng.uniform(-0.5, 0.5), rng.uniform(0.05, 4.0)
        got = np.asarray(model.dynamics(x, d, U)).ravel()
        ref, mag = _paper_eqs(vehicle, x, d, U)
        assert np.all(np.abs(got - ref) <= 8 * eps * mag), (got - ref, mag)


def test_layout_pack_unpack_round_trip_and_errors():
    lay = Layout("t", [("a", 1), ("M", (2, 3)), ("sub", Layout("s", [("b", 2)]))])
    vec = lay.pack(a=1.0, M=[[1, 2, 3], [4, 5, 6]], sub={"b": [7, 8]})
    assert lay.size == 9 and vec.tolist() == [1, 1, 2, 3, 4, 5, 6, 7, 8]
    u = lay.unpack(vec)
    assert u.a == 1.0 and u.M.shape == (2, 3) and u.M[1, 0] == 4 and u.sub.b.tolist() == [7, 8]
    import casadi as ca

    s = lay.unpack(ca.SX.sym("p", 9))
    assert s.M.shape == (2, 3) and str(s.M[1, 0]) == "p_4"  # row-major, as packed
    for bad, msg in (
        ({"a": 1.0, "M": np.zeros(6)}, "missing field 'sub'"),
        ({"a": 1.0, "M": np.zeros(5), "sub": [0, 0]}, "t.M must have 6 entries"),
        ({"a": math.nan, "M": np.zeros(6), "sub": [0, 0]}, "t.a must be finite"),
        ({"a": 1.0, "M": np.zeros(6), "sub": [0, 0], "zz": 1}, "unknown field"),
    ):
        with pytest.raises(ValueError, match=msg):
            lay.pack(**bad)


@pytest.mark.slow
@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_one_library_per_law_serves_every_vehicle_speed_and_gain(tmp_path, monkeypatch):
    monkeypatch.setenv("AUVCAS_CACHE", str(tmp_path))
    clear_caches()
    paper = auvcas.paper_vehicle()
    other = dataclasses.replace(paper, mass=2.0, inertia_y=1.5, Z_ww=-0.5, z_G=0.01, M_qq=-2.0)
    runs = 0
    for v in (paper, other):
        for U in (1.0, 1.7, 2.4):
            for K in (K2, (1.0, 0.4, 2.0)):
                sc = scenario("perturbed", vehicle=v, surge=U, gain=K, duration=2.0)
                assert auvcas.simulate(sc, backend="c").backend == "c"
                runs += 1
    libs = sorted(p.name for p in tmp_path.glob("*.so"))
    assert runs == 12 and len(libs) == 1, libs  # one library for the hinf law
    auvcas.simulate(scenario("perturbed", vehicle=other), auvcas.FOFTSMC(), duration=1.0)
    assert len(list(tmp_path.glob("*.so"))) == 2  # and one for FOFTSMC
    clear_caches()


@pytest.mark.parametrize("name", ["perturbed", "uncertain"])
def test_backends_agree_on_a_speed_ramp(name):
    sc = scenario(name, gain=K2, depth_steps=FAST, duration=9.0, speed=RAMP)
    r = auvcas.simulate(sc, backend="rk4")
    ref = auvcas.simulate(sc, backend="cvodes")
    assert np.max(np.abs(r.z - ref.z)) <= 1e-4  # rk4 (dt 0.01) vs CVODES rtol 1e-10
    np.testing.assert_allclose(r.U, RAMP.at(r.t), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(r.U, ref.U)
    if find_compiler() is not None:
        rc = auvcas.simulate(sc, backend="c")
        assert rc.backend == "c"
        assert np.max(np.abs(rc.x - r.x)) <= 1e-9  # same step compiled vs VM


@pytest.mark.slow
def test_u_of_t_reaches_plant_guidance_and_cancellation():
    """Against an independent numpy loop that uses U(t) in z', atan(w/U), A(U), B(U), F.

    RK4 at dt = 0.01 s vs DOP853 at rtol 1e-11: both ~1e-9 accurate here, so 1e-6 m is a
    bound no constant-U shortcut would meet (holding U at 1.5 m/s moves z by ~0.1 m).
    """
    v = dataclasses.replace(auvcas.paper_vehicle(), Z_ww=-0.3, M_qq=-0.2, z_G=0.01)
    sc = scenario("perturbed", vehicle=v, gain=K2, depth_steps=FAST, duration=9.0, speed=RAMP,
                  design_point="origin")  # fmt: skip
    r = auvcas.simulate(sc, backend="rk4")
    t, x = scipy_mission(sc, K2, dt=0.01, duration=9.0, method="DOP853", rtol=1e-11, atol=1e-12)
    assert np.max(np.abs(x - r.x)) <= 1e-6
    frozen = scenario("perturbed", vehicle=v, gain=K2, depth_steps=FAST, duration=9.0, surge=1.5,
                      design_point="origin")  # fmt: skip
    assert np.max(np.abs(auvcas.simulate(frozen, backend="rk4").z - r.z)) > 1e-3


def test_controller_model_may_differ_from_the_plant():
    """design_vehicle is what the law cancels with; the plant is `vehicle` (Monte Carlo).

    A gain small enough never to saturate keeps both integrators smooth, so the bound and
    its reason are those of the test above.
    """
    paper = auvcas.paper_vehicle()
    true = dataclasses.replace(paper, M_uuds=paper.M_uuds * 1.2, Z_uw=paper.Z_uw * 0.8)
    K = np.array([1.0, 0.4, 2.0])
    sc = scenario("perturbed", vehicle=true, design_vehicle=paper, gain=K, duration=5.0,
                  speed=RAMP)  # fmt: skip
    r = auvcas.simulate(sc, backend="rk4")
    assert np.max(np.abs(r.delta)) < paper.stern_limit
    t, x = scipy_mission(sc, K, dt=0.01, duration=5.0, method="DOP853", rtol=1e-11, atol=1e-12)
    assert np.max(np.abs(x - r.x)) <= 1e-6
    same = auvcas.simulate(dataclasses.replace(sc, design_vehicle=None), backend="rk4")
    assert np.max(np.abs(same.x - r.x)) > 1e-5  # the design vehicle does change the loop


def test_csv_has_the_speed_column(tmp_path):
    r = auvcas.simulate(scenario("nominal", gain=K2, speed=RAMP), backend="rk4", duration=5.0)
    path = r.to_csv(tmp_path / "t.csv")
    assert path.read_text().splitlines()[0].split(",")[-1] == "U"
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(data[:, -1], RAMP.at(r.t))  # %.17g round-trips


def test_simulate_speed_argument_overrides_the_scenario():
    sc = scenario("nominal", gain=K2, duration=2.0)
    r = auvcas.simulate(sc, backend="rk4", speed=SpeedProfile.constant(1.2))
    assert np.all(r.U == 1.2) and r.scenario.profile == SpeedProfile.constant(1.2)


@pytest.mark.parametrize(
    ("knots", "msg"),
    [
        (((0.0, 1.5), (0.0, 2.0)), "knot 1: times must be strictly increasing"),
        (((0.0, 1.5), (5.0, 0.0)), r"knot 1 \(t = 5 s\): U must be finite and > 0"),
        (((0.0, -1.0),), "knot 0"),
        (((0.0, math.inf),), "knot 0"),
        ((), "at least one knot"),
    ],
)
def test_bad_profiles_name_the_knot(knots, msg):
    with pytest.raises(ValueError, match=msg):
        SpeedProfile(knots)


_floats = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(_floats, _floats), max_size=5))
def test_profile_validator_accepts_only_valid_profiles(knots):
    try:
        p = SpeedProfile(tuple(knots))
    except ValueError as exc:
        assert "\n" not in str(exc)  # one line
        return
    t, U = p.times, p.speeds
    assert np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)
    assert np.all(np.isfinite(U)) and np.all(U > 0)
    assert np.all(np.isfinite(p.at(np.linspace(t[0] - 1, t[-1] + 1, 7))))


@settings(max_examples=80, deadline=None)
@given(st.one_of(st.text(max_size=30), st.text(alphabet="0123456789.:,-+eEinfa ", max_size=30)))
def test_profile_parser_never_raises_anything_else(text):
    try:
        p = parse_speed_profile(text)
    except ValueError as exc:
        assert "\n" not in str(exc)
        return
    assert all(U > 0 and math.isfinite(U) for U in p.speeds)


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "auvcas", *args], capture_output=True, text=True, check=False
    )


@pytest.mark.slow
def test_cli_speed_profile_runs_and_reports_it():
    args = ["--scenario", "nominal", "--gain", "2.204,-1.005,4.287", "--duration", "5"]
    run = _cli("simulate", *args, "--speed-profile", "0:1.5,3:2.5", "--backend", "rk4", "--json")
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["speed_profile"]["knots"] == [[0.0, 1.5], [3.0, 2.5]]


@pytest.mark.parametrize(
    ("text", "fragment"),
    [("0:1.5,0:2", "knot 1"), ("0:-1", "knot 0"), ("0:1.5,abc", "knot 1"), ("", "t:U")],
)
def test_cli_bad_speed_profile_is_one_line_exit_2(text, fragment):
    run = _cli("simulate", "--scenario", "nominal", "--speed-profile", text)
    assert run.returncode == 2
    assert len(run.stderr.strip().splitlines()) == 1 and fragment in run.stderr
    assert "Traceback" not in run.stderr


@pytest.mark.parametrize("vehicle_name", ["paper", "remus100"])
def test_design_plant_is_affine_in_u_and_cancellation_matches_pinv(vehicle_name):
    """A(U) = A0 + U A1, B(U)+ = Bp2 / U^2 (exact for the family) vs linearize + numpy pinv,
    and the law's packed cancellation term vs B+ (F(x) - A x) computed from them."""
    from auvcas.control.base import ControlContext, design_plant_coefficients
    from auvcas.control.guidance import Guidance
    from auvcas.model.vehicle_file import get_vehicle

    model = auvcas.DivingPlaneModel(get_vehicle(vehicle_name))
    point = (0.02, -0.01, 0.05)
    A0, A1, Bp2 = design_plant_coefficients(model, point)
    rng = np.random.default_rng(2)
    ctx = ControlContext(model=model, surge=1.5, guidance=Guidance(), stern_limit=0.4,
                         point=point)  # fmt: skip
    c = auvcas.HinfController((0.0, 0.0, 0.0))  # K = 0: delta is the cancellation alone
    law, p = c.law(), c.parameters(ctx)
    for U in rng.uniform(0.3, 3.0, size=5):
        plant = model.linearize(surge=U, point=point)
        # round-off of the affine split only: 1e-12 relative to entries of order 1..100
        np.testing.assert_allclose(A0 + U * A1, plant.A[:2], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(Bp2 / U**2, np.linalg.pinv(plant.B).ravel()[:2], rtol=1e-12)
        x = rng.normal(scale=[0.05, 0.05, 0.1, 1.0])
        F = np.asarray(model.drift(x[:3], U)).ravel()
        want = -(np.linalg.pinv(plant.B) @ (F - plant.A @ x[:3])).item()
        got = float(law(0.0, x, np.zeros((0, 1)), 0.0, U, p)[0])
        if abs(want) < 0.4:  # inside the stern limit: no saturation
            assert got == pytest.approx(want, rel=1e-10, abs=1e-13)


def test_structural_zeros_drop_from_the_graph_and_change_nothing():
    """The closed-loop graph is specialised to the non-zero pattern of (d, M, N).

    Truth source: the general graph (built for the uncertain scenario) evaluated on the
    perturbed scenario's numbers, whose M and N are zero -- exactly what the specialised
    graph computes, since every dropped term is a product with an exact 0 (bit-identical in
    the CasADi VM).  A vector with a non-zero where the graph has a structural zero is
    refused, never silently ignored.
    """
    from auvcas.control.hinf import HinfController
    from auvcas.sim.closed_loop import (
        build_closed_loop,
        check_structure,
        plant_structure,
        step_trig,
    )

    names = ("nominal", "perturbed", "uncertain")
    loops = {n: build_closed_loop(scenario(n, gain=K2), HinfController(K2)) for n in names}
    s = {n: plant_structure(cl.pp) for n, cl in loops.items()}
    assert not any(s["nominal"]) and any(s["perturbed"][:3]) and not any(s["perturbed"][3:])
    assert any(s["uncertain"][3:])
    cost = {n: cl.step.n_instructions() for n, cl in loops.items()}
    assert cost["nominal"] < cost["perturbed"] < cost["uncertain"]
    general, special = loops["uncertain"], loops["perturbed"]
    rng = np.random.default_rng(3)
    for _ in range(20):
        X = special.X0 + rng.normal(0, 0.2, special.X0.size)
        t, dt = rng.uniform(0, 100), 0.01
        args = (X, t, dt, 5.0, [2.0, 2.1, 2.2], special.pc, special.pp,
                step_trig(np.array([t]), np.array([dt]), special.pp)[:, 0])  # fmt: skip
        for a, b in zip(general.step(*args), special.step(*args), strict=True):
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    check_structure(s["uncertain"], special.pp)  # a subset of the pattern is fine
    with pytest.raises(ValueError, match="built without"):
        check_structure(s["perturbed"], general.pp)
