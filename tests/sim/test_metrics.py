"""Tracking metrics (paper-reading) on signals with closed-form answers."""

from __future__ import annotations

import numpy as np
import pytest

from auvcas.sim.metrics import mission_metrics, mission_metrics_arrays, step_metrics_arrays
from auvcas.sim.scenarios import DepthCommand

ONE = DepthCommand(times=(0.0,), depths=(2.0,), z0=0.0)  # a single 0 -> 2 m step
DT = 1e-3


def _first_order(tau=10.0, T=100.0, z0=0.0, z1=2.0):
    t = np.arange(0.0, T + DT / 2, DT)
    return t, z1 + (z0 - z1) * np.exp(-t / tau)


def test_first_order_step():
    tau, T = 10.0, 100.0
    t, z = _first_order(tau, T)
    (m,) = step_metrics_arrays(t, z, ONE)
    # closed form: |e| = 2 exp(-t/tau) <= 0.02 * 2  <=>  t >= tau ln 50; sampled: within one dt
    assert m.settling_time_s == pytest.approx(tau * np.log(50.0), abs=DT)
    assert m.overshoot_pct == 0.0  # monotone approach: no overshoot
    # SSE at the end: 2 exp(-T/tau) / 2 * 100 %, exact at the last sample
    assert m.sse_pct == pytest.approx(100.0 * np.exp(-T / tau), rel=1e-12)


def test_mission_integrals_first_order():
    tau, T = 10.0, 100.0
    t, z = _first_order(tau, T)
    delta = 0.1 * np.sin(t)
    mm = mission_metrics_arrays(t, z, np.full_like(t, 2.0), delta, ONE, backend="x")
    # IAE = int 2 exp(-t/tau) dt = 2 tau (1 - exp(-T/tau)); trapezoid error O(dt^2) ~ 1e-7
    assert mm.iae == pytest.approx(2 * tau * (1 - np.exp(-T / tau)), rel=1e-6)
    # energy = int 0.01 sin^2 = 0.01 (T/2 - sin(2T)/4)
    assert mm.energy == pytest.approx(0.01 * (T / 2 - np.sin(2 * T) / 4), rel=1e-6)
    # total variation of 0.1 sin(t) over [0, T] = 0.1 * int |cos t| dt, sampled finely
    tv_exact = 0.1 * (2 * np.floor(T / np.pi - 0.5) + 1 + (1 - abs(np.sin(T))))
    assert mm.total_variation == pytest.approx(tv_exact, rel=1e-6)
    assert mm.worst_settling_time_s == mm.steps[0].settling_time_s
    d = mm.to_dict()
    assert set(d) >= {"steps", "iae", "energy", "total_variation", "backend"}
    assert set(d["steps"][0]) == {"settling_time_s", "overshoot_pct", "sse_pct"}


def test_signal_reentering_band_late():
    t = np.arange(0.0, 60.0 + DT / 2, DT)
    z = np.where(t < 10.0, 0.2 * t, 2.0)  # reaches 2 m at 10 s ...
    z = np.where((t >= 30.0) & (t < 31.0), 2.1, z)  # ... leaves the 0.04 m band at 30-31 s
    (m,) = step_metrics_arrays(t, z, ONE)
    # settles at 31 s (last exit ends there), not 10 s: band is 2 % of 2 m = 0.04 m
    assert m.settling_time_s == pytest.approx(31.0, abs=DT)
    assert m.overshoot_pct == pytest.approx(5.0, rel=1e-9)  # 0.1 m past target / 2 m


def test_underdamped_overshoot_closed_form():
    zeta, wn = 0.3, 0.5
    t = np.arange(0.0, 120.0, DT)
    wd = wn * np.sqrt(1 - zeta**2)
    phi = np.arccos(zeta)
    y = 1 - np.exp(-zeta * wn * t) * np.sin(wd * t + phi) / np.sqrt(1 - zeta**2)
    z = 8.0 + (6.0 - 8.0) * y  # a downward step 8 -> 6 m
    sch = DepthCommand(times=(0.0,), depths=(6.0,), z0=8.0)
    (m,) = step_metrics_arrays(t, z, sch)
    # second-order step: peak overshoot exp(-zeta pi / sqrt(1 - zeta^2)); sampled at dt
    expected = 100.0 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2))
    assert m.overshoot_pct == pytest.approx(expected, rel=1e-5)


def test_unsettled_is_none_and_worst_none():
    t = np.linspace(0.0, 10.0, 101)
    z = 0.1 * t  # 1 m at 10 s: still 50 % short of 2 m
    mm = mission_metrics_arrays(t, z, np.full_like(t, 2.0), np.zeros_like(t), ONE)
    assert mm.steps[0].settling_time_s is None
    assert mm.worst_settling_time_s is None
    assert mm.steps[0].sse_pct == pytest.approx(50.0)  # |1 - 2| / 2


def test_three_steps_split_at_breakpoints():
    sch = DepthCommand()
    t = np.arange(0.0, 600.0 + 0.005, 0.01)
    z = sch.at(t).astype(float)  # perfect tracking: a step is settled at once
    steps = step_metrics_arrays(t, z, sch)
    # z jumps with the command at each breakpoint, so every step is inside its band at once
    assert [s.settling_time_s for s in steps] == [0.0, 0.0, 0.0]
    assert [s.sse_pct for s in steps] == [0.0, 0.0, 0.0]
    assert [(s.from_depth, s.to_depth) for s in steps] == [(0, 2), (2, 8), (8, 6)]


def test_metrics_of_a_result():
    from auvcas.core.paper import paper_gain
    from auvcas.sim.scenarios import scenario
    from auvcas.sim.simulation import simulate

    r = simulate(scenario("perturbed", gain=paper_gain("perturbed")), backend="rk4", duration=50)
    mm = mission_metrics(r)
    assert mm.backend == "rk4" and len(mm.steps) == 1
    # IAE independently from the arrays with numpy's trapezoid
    assert mm.iae == pytest.approx(np.trapezoid(np.abs(r.z - r.z_ref), r.t), rel=1e-12)


def test_bad_arrays():
    with pytest.raises(ValueError):
        step_metrics_arrays([0.0, 1.0], [0.0], ONE)


def test_sse_and_overshoot_share_the_step_size_base():
    """8 m -> 6 m step ending 0.1 m short: SSE = 0.1 / 2 = 5 % (not 0.1 / 6 of the target)."""
    from auvcas.sim.scenarios import DepthCommand

    t = np.linspace(0.0, 10.0, 1001)
    z = 8.0 - 1.9 * (1 - np.exp(-t))  # -> 6.1 m, monotone: no overshoot
    sched = DepthCommand(times=(0.0,), depths=(6.0,), z0=8.0)
    (m,) = step_metrics_arrays(t, z, sched)
    assert m.sse_pct == pytest.approx(abs(z[-1] - 6.0) / 2.0 * 100.0, rel=1e-12)
    assert m.overshoot_pct == 0.0


# ---------------------------------------------------------------- the settled rule


def test_entering_the_band_in_the_last_dwell_is_not_settled():
    # A 0 -> 2 m ramp reaching the target at 199.92 s of a 200 s step: the old rule called
    # that "settled at 199.92 s".  The dwell is max(0.2 * 200, 10) = 40 s by its definition.
    t = np.arange(0.0, 200.0 + DT / 2, DT)
    z = np.minimum(2.0, 2.0 * t / 199.92)
    (m,) = step_metrics_arrays(t, z, ONE)
    assert m.dwell_s == 40.0
    assert m.settling_time_s is None
    # the same ramp reaching the target at 150 s: in band from 0.98 * 150 = 147 s on,
    # i.e. over the whole 40 s dwell -> settled at 147 s (within one sample)
    z2 = np.minimum(2.0, 2.0 * t / 150.0)
    (m2,) = step_metrics_arrays(t, z2, ONE)
    assert m2.settling_time_s == pytest.approx(147.0, abs=2 * DT)


def test_bang_bang_fin_in_the_dwell_is_a_limit_cycle():
    # In band the whole time, but the fin switches between +-limit every 0.12 s (8.33 Hz
    # ZOH-like chatter).  Over the 40 s dwell it is saturated the whole time (fraction 1 >
    # 0.1) and travels 2 * limit per switch (counted by hand below).
    limit = 0.4
    t = np.arange(0.0, 200.0 + DT / 2, DT)
    z = np.full_like(t, 2.0)
    delta = limit * np.where(np.floor(t / 0.12) % 2 == 0, 1.0, -1.0)
    mm = mission_metrics_arrays(t, z, z, delta, ONE, stern_limit=limit)
    (s,) = mm.steps
    # every interval of the dwell [160, 200] starts at |delta| = limit: 40 s (to one sample)
    assert s.dwell_saturated_s == pytest.approx(40.0, abs=2 * DT)
    n_switch = np.count_nonzero(np.diff(delta[t >= 160.0 - DT / 2]))
    assert s.dwell_total_variation == pytest.approx(2 * limit * n_switch, rel=1e-12)
    assert "at its limit 100 %" in s.limit_cycle
    # a calm fin with the same trace: no limit cycle
    calm = mission_metrics_arrays(t, z, z, np.full_like(t, 0.05), ONE, stern_limit=limit)
    assert calm.steps[0].limit_cycle == ""


def test_fin_travel_threshold_without_saturation():
    # A small fast dither (amplitude 0.1 limit, 5 Hz): never saturated, travels
    # 4 * 0.1 limit * 5 = 2 limits per second (sine: TV per period = 4 * amplitude).
    limit = 0.4
    t = np.arange(0.0, 200.0 + DT / 2, DT)
    z = np.full_like(t, 2.0)
    for amp, cycling in ((0.09, False), (0.11, True)):  # 1.8 and 2.2 limits/s vs 2.0
        delta = amp * limit * np.sin(2 * np.pi * 5.0 * t)
        (s,) = mission_metrics_arrays(t, z, z, delta, ONE, stern_limit=limit).steps
        assert s.dwell_saturated_s == 0.0
        assert s.dwell_total_variation / (limit * s.dwell_s) == pytest.approx(
            4 * amp * 5.0,
            rel=1e-3,  # sampled sine: 200 samples per period
        )
        assert bool(s.limit_cycle) is cycling
