"""Parity residual and fault isolation.

Truth sources: the closed-form response of a first-order lag to a held step and of a
rate-limited ramp (written out here); the simulator's own fin angle (RK4-integrated servo,
an independent integration of the same law) and the injected fault's lambda; synthetic fin
angles with a known kind for the isolation rules.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcas.faults.detector import DetectorSettings, FaultDetector, isolate, statistic_series
from auvcas.faults.residual import ParityResidual, ResidualSample, _servo_period, residual_series
from auvcas.model.actuator import Actuator, Fault
from auvcas.sim.sampled import Realism, simulate_realistic
from auvcas.sim.scenarios import scenario


def test_servo_model_lag_closed_form():
    # delta(t) = u (1 - exp(-t / tau)) from 0 with u held: end value and period mean.
    tau, h, u = 0.1, 0.1, 0.02  # gap / tau = 0.2 rad/s < rate limit: pure lag
    end, mean = _servo_period(0.0, u, h, tau, 0.5, 10)
    assert end == pytest.approx(u * (1 - math.exp(-h / tau)), rel=1e-12)
    assert mean == pytest.approx(u * (1 - tau / h * (1 - math.exp(-h / tau))), rel=1e-12)


def test_servo_model_rate_limited_ramp():
    # A far command moves the fin at the rate limit for the whole period: r h, mean r h / 2.
    end, mean = _servo_period(0.0, 0.4, 0.1, 0.1, 0.5, 10)
    assert end == pytest.approx(0.05, rel=1e-12)
    assert mean == pytest.approx(0.025, rel=1e-12)


@pytest.fixture(scope="module")
def short_runs():
    sc = scenario("nominal", duration=220.0)
    out = {}
    for name, fault in (("healthy", None), ("loe", Fault(kind="loe", time=202.0, value=0.4))):
        res = simulate_realistic(
            sc, None, Realism(control_rate=10.0, actuator=Actuator(fault=fault)), backend="c"
        )
        gen = ParityResidual(sc.vehicle, 10.0, (0.01, 3.9e-4, 3.5e-3, 2e-3))
        out[name] = (res, residual_series(res, gen))
    return out


@pytest.mark.slow
def test_noise_free_healthy_residual_is_small_against_the_fin(short_runs):
    # Without noise or model error the residual is the trapezoid/servo-model error only:
    # below 5 % of the largest fin angle the simulator's servo shows (measured ~1-2 %).
    res, rs = short_runs["healthy"]
    r = np.array([s.r for s in rs])
    assert np.max(np.abs(r)) < 0.05 * np.max(np.abs(res.delta))


@pytest.mark.slow
def test_noise_free_loe_residual_gives_lambda(short_runs):
    # After the fault the motion shows lambda * delta: the isolation fit on the 2 s after
    # the step at 200 s recovers the injected 0.4 (tolerance 0.05: servo-model error).
    _, rs = short_runs["loe"]
    post = [s for s in rs if 203.0 <= s.t <= 215.0]
    kind, lam = isolate(
        np.array([s.delta_obs for s in post]), np.array([s.delta_model for s in post]), 0.436
    )
    assert kind == "loe"
    assert lam == pytest.approx(0.4, abs=0.05)


@pytest.mark.parametrize(
    ("obs", "model", "kind", "value"),
    [
        (np.full(20, 0.4), np.linspace(-0.1, 0.1, 20), "hardover", 1.0),
        (np.full(20, -0.42), np.linspace(-0.1, 0.1, 20), "hardover", -1.0),
        (np.full(20, 0.07), np.linspace(-0.1, 0.1, 20), "stuck", 0.07),
        (0.6 * np.linspace(-0.1, 0.1, 20), np.linspace(-0.1, 0.1, 20), "loe", 0.6),
    ],
)
def test_isolation_rules_on_synthetic_fins(obs, model, kind, value):
    got_kind, got_value = isolate(obs, model, 0.4363)
    assert got_kind == kind
    assert got_value == pytest.approx(value, abs=1e-9)


def test_statistic_series_is_the_windowed_mean_square():
    # Truth: the window mean written out with a loop.
    rng = np.random.default_rng(3)
    r = rng.standard_normal(40)
    J = statistic_series(r, 0.5, 7)
    for k in range(6, 40):
        assert J[k] == pytest.approx(np.mean((r[k - 6 : k + 1] / 0.5) ** 2), rel=1e-12)
    det = FaultDetector(DetectorSettings(sigma0=0.5, threshold=1e9, window=7, arm_time=0.0), 0.4)
    for k, v in enumerate(r):
        det.feed(ResidualSample(t=k * 0.1, r=float(v), delta_obs=0.0, delta_model=0.0))
    np.testing.assert_allclose(det.J, J, rtol=1e-12)
