"""Sampled-data control with ZOH and sensor noise: convergence, timing, statistics."""

from __future__ import annotations

import math

import numpy as np
import pytest

import auvcas
from auvcas.control.foftsmc import FOFTSMC
from auvcas.control.open_loop import OpenLoop
from auvcas.model.actuator import Actuator
from auvcas.sim.closed_loop import control_steps
from auvcas.sim.sampled import (
    REALISM_PRESETS,
    Realism,
    SampledResult,
    Sensors,
    realism_preset,
    simulate_realistic,
)
from auvcas.sim.simulation import simulate


@pytest.fixture(scope="module")
def sc():
    return auvcas.scenario("nominal", duration=40.0)


def _zoh_errors(sc, controller, dt, rates):
    ref = simulate(sc, controller, backend="rk4", dt=dt)
    errs = []
    for rate in rates:
        res = simulate_realistic(sc, controller, Realism(control_rate=rate), dt=dt)
        errs.append(float(np.abs(res.x - ref.x).max()))
    return np.array(errs)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("make", "dt", "rates"),
    [
        (lambda: None, 0.0025, (12.5, 25.0, 50.0, 100.0)),
        (FOFTSMC, 0.005, (25.0, 50.0, 100.0, 200.0)),
    ],
    ids=["hinf", "foftsmc"],
)
def test_zoh_converges_to_the_continuous_loop_first_order(sc, make, dt, rates):
    # truth: the continuous loop on the same RK4 grid; a ZOH of period h perturbs the
    # input by O(h), so the state error must halve when h halves (order 1)
    errs = _zoh_errors(sc, make(), dt, rates)
    order = np.log2(errs[:-1] / errs[1:])
    # measured: hinf 1.06, 1.08, 1.04; foftsmc 1.54, 1.25, 1.09 (pre-asymptotic, then 1).
    # The finest pair in [0.85, 1.25] and all in [0.8, 1.6] rule out orders 0 and 2
    assert np.all((order > 0.8) & (order < 1.6)), (errs, order)
    assert 0.85 < order[-1] < 1.25, (errs, order)
    assert errs[-1] < 2e-3  # at the finest rate the sampled loop is within 2 mm


def test_hold_between_samples(sc):
    # open loop ramp command: the law is read only at t_k = k h and held (ZOH)
    knots = tuple((0.5 * i, 0.01 * i) for i in range(20))
    res = simulate_realistic(sc, OpenLoop(knots), Realism(control_rate=4.0), duration=5.0)
    assert isinstance(res, SampledResult)
    np.testing.assert_array_equal(res.t_sample, np.arange(21) * 0.25)
    k = np.minimum(np.floor(res.t / 0.25 + 1e-9), 20).astype(int)
    held = np.minimum(np.floor(res.t_sample[k] / 0.5 + 1e-9), 19) * 0.01
    np.testing.assert_allclose(res.delta, held, rtol=0, atol=1e-15)


def test_control_period_must_be_a_multiple_of_dt():
    assert control_steps(20.0, 0.005) == 10
    with pytest.raises(ValueError, match="not a whole multiple of dt = 0.03"):
        control_steps(10.0, 0.03)


def test_noise_statistics():
    # truth: the table is bias + sigma N(0,1); n = 20000 samples per channel.  Mean within
    # 4 sigma / sqrt(n) (two-sided p ~ 6e-5), variance within 4 sqrt(2/n) relative
    sigma = np.array([0.01, 5e-4, 1.75e-3, 0.01])
    bias = np.array([0.002, 0.0, -1e-3, 0.05])
    n = 20000
    tab = Sensors(sigma=tuple(sigma), bias=tuple(bias), seed=7).table(n)
    assert np.all(np.abs(tab.mean(axis=0) - bias) < 4 * sigma / math.sqrt(n))
    assert np.all(np.abs(tab.var(axis=0, ddof=1) / sigma**2 - 1) < 4 * math.sqrt(2 / n))
    # seeded: the same seed gives the same table, another seed another
    np.testing.assert_array_equal(
        tab, Sensors(sigma=tuple(sigma), bias=tuple(bias), seed=7).table(n)
    )
    assert not np.array_equal(tab, Sensors(sigma=tuple(sigma), bias=tuple(bias), seed=8).table(n))


def test_controller_reads_the_noisy_measurement(sc):
    s = Sensors(seed=3)
    res = simulate_realistic(sc, realism=Realism(control_rate=10.0, sensors=s), duration=10.0)
    k = np.round(res.t_sample / res.dt).astype(int)
    # y_k = x(t_k) + bias + sigma n_k exactly (the same table)
    np.testing.assert_array_equal(res.y_sample, res.x[k] + s.table(res.t_sample.size))


def test_named_scenarios_and_errors():
    assert set(REALISM_PRESETS) == {
        "sampled",
        "noisy",
        "fault-loe",
        "fault-stuck",
        "fault-hardover",
    }
    assert realism_preset("fault-stuck").actuator.fault.kind == "stuck"
    with pytest.raises(ValueError, match="unknown realism preset 'x'"):
        realism_preset("x")
    with pytest.raises(ValueError, match="needs a control rate"):
        Realism(sensors=Sensors())
    with pytest.raises(ValueError, match="sensor sigma must be >= 0"):
        Sensors(sigma=(-1, 0, 0, 0))


def test_sampled_with_actuator_lag(sc):
    # constant command through the sampled loop and the servo: the closed-form lag again
    u0, tau = 0.04, 0.1
    res = simulate_realistic(
        sc, OpenLoop(((0.0, u0),)), Realism(control_rate=10.0, actuator=Actuator(tau=tau)),
        duration=2.0,
    )  # fmt: skip
    # RK4 truncation of the lag (see test_actuator): 1e-6 u0
    np.testing.assert_allclose(res.delta, u0 * (1 - np.exp(-res.t / tau)), atol=1e-6 * u0)


def test_default_sigmas_follow_their_sources():
    # truth: the datasheet figures of docs/sensor-noise.md converted by hand here: MTi-300
    # gyro 0.01 deg/s/sqrt(Hz) over 5 Hz, MTi-300 pitch 0.2 deg RMS, Bar30 0.2 mbar in
    # seawater (1025 kg/m^3, g = 9.81); the DVL value is a simulator's 0.01 m/s.  Same
    # arithmetic in another order: 1e-15 relative
    from auvcas.sim.sampled import DEFAULT_SIGMA, SIGMA_SOURCES

    want = [0.01, 0.01 * math.sqrt(5.0) * math.pi / 180, 0.2 * math.pi / 180, 20.0 / (1025 * 9.81)]
    np.testing.assert_allclose(DEFAULT_SIGMA, want, rtol=1e-15)
    lines = Sensors().describe()
    assert [ln.split(":")[0] for ln in lines] == [s.channel for s in SIGMA_SOURCES]
    assert "MTi-300" in lines[1] and "MTi-300" in lines[2] and "Bar30" in lines[3]
    assert "no DVL manufacturer figure found" in lines[0]  # said plainly, not invented
    other = Sensors(sigma=(0.02, *DEFAULT_SIGMA[1:])).describe()
    assert "set by the caller" in other[0] and "MTi-300" in other[1]
