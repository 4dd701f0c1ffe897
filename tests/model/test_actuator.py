"""The stern-plane servo and its faults against closed forms and hand checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import auvcas
from auvcas.control.open_loop import OpenLoop
from auvcas.model.actuator import ACTUATOR_LAYOUT, Actuator, Fault, parse_fault
from auvcas.model.dynamics import model_family
from auvcas.sim.closed_loop import (
    PLANT_LAYOUT,
    build_closed_loop,
    plant_parameters,
    scenario_controller,
)
from auvcas.sim.simulation import simulate

TAU = 0.1


@pytest.fixture(scope="module")
def sc():
    return auvcas.scenario("nominal", gain=(-1.0, 5.0, 5.0), duration=4.0)


def _open(sc, u0, actuator, backend="rk4", dt=0.01, duration=4.0):
    return simulate(sc, OpenLoop(((0.0, u0),)), backend=backend, dt=dt, duration=duration,
                    actuator=actuator)  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["rk4", "c", "cvodes"])
def test_lag_step_response_closed_form(sc, backend):
    # u0 / tau = 0.4 rad/s < r_max = 0.5: the rate limit never acts, the fin is the pure lag
    u0 = 0.04
    res = _open(sc, u0, Actuator(tau=TAU), backend=backend)
    exact = u0 * (1 - np.exp(-res.t / TAU))
    # rk4/c: RK4 truncation of e^{-t/tau}, (dt/tau)^5/120 ~ 8e-8 relative per step,
    # accumulating over a few tau before the lag damps it (measured 3.3e-7 u0): 1e-6 u0;
    # cvodes: rtol 1e-10, abstol 1e-12 on a 0.04 rad state (measured 1.1e-9 u0): 1e-8 u0
    tol = 1e-6 * u0 if backend != "cvodes" else 1e-8 * u0
    np.testing.assert_allclose(res.delta, exact, rtol=0, atol=tol)
    np.testing.assert_array_equal(res.delta_cmd, np.full(res.t.size, u0))


def test_rate_limit_ramp_hand_computed(sc):
    # u0 = 0.3, tau = 0.1, r = 0.5: (u0 - delta)/tau > r until delta = u0 - r tau = 0.25,
    # reached at t1 = 0.25 / 0.5 = 0.5 s; then delta = u0 - r tau exp(-(t - t1)/tau)
    u0, r = 0.3, 0.5
    res = _open(sc, u0, Actuator(tau=TAU, rate_limit=r), backend="cvodes", duration=2.0)
    t1 = (u0 - r * TAU) / r
    ramp = res.t <= t1 - 1e-9
    # CVODES rtol 1e-10 through one kink of the rate: 1e-8 rad
    np.testing.assert_allclose(res.delta[ramp], r * res.t[ramp], rtol=0, atol=1e-8)
    tail = res.t >= t1 + 1e-9
    expo = u0 - r * TAU * np.exp(-(res.t[tail] - t1) / TAU)
    np.testing.assert_allclose(res.delta[tail], expo, rtol=0, atol=1e-8)
    # rk4: the ramp is linear, integrated exactly up to the step holding the kink
    rk = _open(sc, u0, Actuator(tau=TAU, rate_limit=r), duration=2.0)
    np.testing.assert_allclose(rk.delta[rk.t < t1 - 0.01], r * rk.t[rk.t < t1 - 0.01], atol=1e-14)


def test_position_limit(sc):
    # command 1 rad beyond a 0.2 rad limit: the fin settles on the limit (lag, 1e-12 after 40 tau)
    res = _open(sc, 1.0, Actuator(tau=TAU, rate_limit=math.inf, limit=0.2), backend="cvodes")
    assert abs(res.delta[-1] - 0.2) < 1e-12
    assert res.delta.max() <= 0.2 + 1e-12


def test_ideal_loop_unchanged(sc):
    # no actuator: the ideal graph (its key has no "actuator"), and the realism front end
    # with nothing configured is that loop bit for bit
    from auvcas.sim.sampled import simulate_realistic

    a = simulate(sc, backend="rk4")
    b = simulate_realistic(sc, backend="rk4")
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.delta, b.delta)
    cl = build_closed_loop(sc, scenario_controller(sc))
    assert (
        cl.actuator is None
        and cl.key[:2] == ("hinf_law", 0)
        and "actuator" not in cl.key
        and a.delta_cmd is None
    )


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["c", "cvodes"])
def test_backends_agree_with_a_fault(backend):
    sc = auvcas.scenario("nominal", duration=40.0)
    act = Actuator(fault=Fault(kind="loe", time=10.0, value=0.5))
    ref = simulate(sc, backend="rk4", actuator=act)
    res = simulate(sc, backend=backend, actuator=act)
    # c: the same RK4 step compiled (round-off, 1e-9 as in the ideal loop); cvodes: the
    # rate-limit and saturation kinks cost RK4 its order at dt = 0.01: 1e-3 m measured 1.3e-4
    tol = 1e-9 if backend == "c" else 1e-3
    np.testing.assert_allclose(res.x, ref.x, rtol=0, atol=tol)


def _rhs_at(sc, fault, fin, u):
    """Plant part of the actuated rhs at a fixed state, the fault active (t after t_f)."""
    act = Actuator(tau=TAU, fault=fault)
    cl = build_closed_loop(sc, OpenLoop(((0.0, u),)), act)
    x = np.array([0.1, -0.02, 0.05, 3.0])
    X = np.append(x, fin)
    Xdot = np.asarray(cl.rhs(5.0, X, 2.0, 2.0, cl.pc, cl.pp)[0]).ravel()
    return cl, x, Xdot


def _plant(sc, x, delta):
    v = PLANT_LAYOUT.unpack(plant_parameters(sc)).vehicle.vector
    return np.asarray(model_family().dynamics(x, delta, 2.0, v)).ravel()


def test_fault_effects_hand_checked(sc):
    fin, u = 0.1, 0.3
    # loe: the plant sees value * fin; the fin still follows the (rate-limited) command
    _, x, d = _rhs_at(sc, Fault(kind="loe", time=1.0, value=0.3), fin, u)
    np.testing.assert_allclose(d[:4], _plant(sc, x, 0.3 * fin), rtol=1e-15, atol=1e-15)
    assert d[4] == pytest.approx(0.5)  # (0.3 - 0.1)/0.1 = 2 > r_max: the rate limit
    # stuck: the fin does not move, the plant sees it
    _, x, d = _rhs_at(sc, Fault(kind="stuck", time=1.0), fin, u)
    assert d[4] == 0.0
    np.testing.assert_allclose(d[:4], _plant(sc, x, fin), rtol=1e-15, atol=1e-15)
    # hard-over to -limit: driven down at the rate limit whatever the command
    _, x, d = _rhs_at(sc, Fault(kind="hardover", time=1.0, value=-1.0), fin, u)
    assert d[4] == pytest.approx(-0.5)
    # bias: the plant sees fin + value
    _, x, d = _rhs_at(sc, Fault(kind="bias", time=1.0, value=0.05), fin, u)
    np.testing.assert_allclose(d[:4], _plant(sc, x, fin + 0.05), rtol=1e-15, atol=1e-15)
    # before t_f nothing happens (t = 0.5 < 1)
    act = Actuator(tau=TAU, fault=Fault(kind="stuck", time=1.0))
    cl = build_closed_loop(sc, OpenLoop(((0.0, u),)), act)
    d0 = np.asarray(cl.rhs(0.5, np.append(x, fin), 2.0, 2.0, cl.pc, cl.pp)[0]).ravel()
    assert d0[4] == pytest.approx(0.5)


@pytest.mark.parametrize("backend", ["rk4", "cvodes"])
def test_stuck_fin_holds_its_angle(sc, backend):
    # u0/tau < r: delta(t_f) = u0 (1 - exp(-t_f/tau)) and it stays there
    u0, t_f = 0.04, 0.2
    res = _open(sc, u0, Actuator(tau=TAU, fault=Fault(kind="stuck", time=t_f)), backend=backend)
    held = u0 * (1 - math.exp(-t_f / TAU))
    after = res.t >= t_f - 1e-9
    # rk4 truncation (see the lag test) / cvodes rtol 1e-10
    np.testing.assert_allclose(res.delta[after], held, rtol=0, atol=1e-8)


def test_hardover_ramps_to_the_limit(sc):
    # from 0 at t_f = 1 s to +limit 0.4363 at 0.5 rad/s: the ramp r (t - t_f) until near it
    act = Actuator(tau=TAU, fault=Fault(kind="hardover", time=1.0))
    res = _open(sc, 0.0, act, backend="cvodes", duration=3.0)
    t = res.t
    seg = (t >= 1.0) & (t <= 1.5)
    np.testing.assert_allclose(res.delta[seg], 0.5 * (t[seg] - 1.0), rtol=0, atol=1e-8)
    assert np.all(np.abs(res.delta[t < 1.0 - 1e-9]) < 1e-20)  # CVODES round-off of 0


def test_parameters_layout():
    p = Actuator(fault=Fault(kind="bias", time=3.0, value=-0.02)).parameters(0.4)
    a = ACTUATOR_LAYOUT.unpack(p)
    assert (a.tau, a.rate_limit, a.limit, a.t_fault, a.value) == (0.1, 0.5, 0.4, 3.0, -0.02)
    assert a.fault.tolist() == [0.0, 0.0, 0.0, 1.0]


@settings(max_examples=40, deadline=None)
@given(
    kind=st.sampled_from(["loe", "stuck", "hardover", "bias"]),
    t=st.floats(0, 1e4, allow_nan=False),
    v=st.one_of(st.none(), st.floats(-1, 1, allow_nan=False)),
)
def test_parse_fault_roundtrip(kind, t, v):
    text = f"{kind}:{t!r}" + ("" if v is None else f":{v!r}")
    ok = v is None or kind == "bias" or (kind == "loe" and v >= 0)
    ok = ok or (kind == "hardover" and v != 0) or (kind == "stuck" and v == 0)
    if not ok:
        with pytest.raises(ValueError, match=kind):
            parse_fault(text)
        return
    f = parse_fault(text)
    assert f.kind == kind and f.time == t
    if v is not None:
        assert f.value == v


@pytest.mark.parametrize(
    ("text", "msg"),
    [("foo:1", "unknown fault kind 'foo'"), ("loe", "KIND:T"), ("loe:x", "numbers"),
     ("loe:-1", "fault time must be >= 0"), ("loe:1:2", "in \\[0, 1\\]"),
     ("stuck:1:0.2", "takes no value"), ("loe:1:2:3", "KIND:T")],
)  # fmt: skip
def test_parse_fault_errors(text, msg):
    with pytest.raises(ValueError, match=msg):
        parse_fault(text)
