"""Identification round trips on REMUS 100 with known coefficients (tests/_identify_logs.py).

Truth sources: the coefficients the logs were generated with (Prestero's preset times known
factors), the logs' own noise sigmas (the noise floor), the numpy coefficient vector of
:func:`auvcas.model.vehicle.vehicle_coefficients`, central finite differences, and the
1/sqrt(N) law of a Fisher information that adds up over independent segments.
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest
from _identify_logs import FACTORS, log, trajectory, truth
from hypothesis import given, settings
from hypothesis import strategies as st

from auvcas.identify import FitOptions, IdentificationError, identify, predict
from auvcas.identify.fit import build_problem
from auvcas.identify.parameters import IDENTIFIABLE_FIELDS, coefficient_graph, field_scale
from auvcas.identify.uncertainty import _jacobian_function
from auvcas.model.presets import remus100
from auvcas.model.vehicle import vehicle_coefficients

FREE = tuple(FACTORS)


@pytest.fixture(scope="module")
def columns():
    return trajectory(truth(), duration=40.0)


@pytest.fixture(scope="module")
def fit(columns):
    return identify([log(columns, seed=1)], remus100(), FREE)


@settings(max_examples=25, deadline=None)
@given(
    names=st.lists(st.sampled_from(IDENTIFIABLE_FIELDS), min_size=1, max_size=5, unique=True),
    factors=st.lists(st.floats(0.5, 1.5), min_size=5, max_size=5),
)
def test_coefficient_graph_is_vehicle_coefficients(names, factors):
    v = remus100()
    vals = {
        n: getattr(v, n) * f if getattr(v, n) else f - 1.0
        for n, f in zip(names, factors[: len(names)], strict=True)
    }
    try:
        v2 = dataclasses.replace(v, **vals)
    except ValueError:
        return  # not a vehicle (e.g. mass matrix not positive definite)
    r = np.array([vals[n] / field_scale(v, n) for n in names])
    sym = ca.SX.sym("r", len(names))
    got = np.array(ca.Function("g", [sym], [coefficient_graph(v, tuple(names), sym)])(r)).ravel()
    want = vehicle_coefficients(v2)
    # adjugate/determinant vs numpy's inverse: a few ulps of the largest entry
    assert np.allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())


@pytest.mark.slow
def test_step_sensitivity_matches_finite_differences(columns):
    p = build_problem([log(columns, seed=1)], remus100(), FREE)
    J = _jacobian_function(p)
    x = np.array([0.05, 0.02, 0.1, 1.0])
    r = p.r0 * 1.1
    args = (0.05, 1.5, 1.6, 0.1)
    Ax, Ar = (np.array(a) for a in J(x, *args, r))

    def step(xx, rr):
        v = coefficient_graph(p.base, p.free, ca.DM(rr))
        return np.array(p.step(xx, *args, v)).ravel()

    eps = 1e-6
    fd_x = np.column_stack([(step(x + eps * e, r) - step(x - eps * e, r)) / (2 * eps)
                            for e in np.eye(4)])  # fmt: skip
    fd_r = np.column_stack([(step(x, r + eps * e) - step(x, r - eps * e)) / (2 * eps)
                            for e in np.eye(len(r))])  # fmt: skip
    # central differences: truncation ~ eps^2 |f'''| and rounding ~ 1e-16 / eps ~ 1e-10
    assert np.allclose(Ax, fd_x, atol=1e-8)
    assert np.allclose(Ar, fd_r, atol=1e-8)


@pytest.mark.slow
def test_round_trip_within_three_standard_errors(fit):
    t = truth()
    assert fit.status == "Solve_Succeeded"
    for n in FREE:
        assert fit.identifiable[n], n
        z = (fit.estimates[n] - getattr(t, n)) / fit.standard_errors[n]
        assert abs(z) < 3.0, (n, fit.estimates[n], getattr(t, n), fit.standard_errors[n])
    # the weights are the true noise: chi^2 / dof ~ 1 within its spread sqrt(2 / dof) ~ 0.03
    assert abs(fit.reduced_chi2 - 1.0) < 0.15


def test_residuals_at_the_noise_floor(fit, columns):
    lg = log(columns, seed=1)
    for c in lg.channels:
        # RMS of N ~ 1600 Gaussian residuals: sigma (1 +- 0.05), minus what the fit absorbs
        assert 0.85 < fit.rms_residual[c] / lg.sigma[c] < 1.15, c


@pytest.mark.slow
def test_held_out_log_within_1p5_noise_floor(fit):
    held = log(trajectory(truth(), duration=30.0, period=15.0, depths=(3.0, 1.0)), seed=7)
    pred = predict(fit.vehicle(), held)
    base = predict(remus100(), held)
    for c in held.channels:
        assert pred.rms[c] <= 1.5 * held.sigma[c], (c, pred.rms[c], held.sigma[c])
        assert base.rms[c] > pred.rms[c], c  # the start vehicle predicts worse


@pytest.mark.slow
def test_converges_from_starts_50_percent_away(columns):
    t = truth()
    lg = log(columns, seed=1)
    for sign in (+1, -1):
        start = {n: getattr(t, n) * (1 + 0.5 * sign * (-1) ** i) for i, n in enumerate(FREE)}
        fit = identify([lg], remus100(), FREE, FitOptions(start=start))
        assert fit.status == "Solve_Succeeded"
        for n in FREE:
            assert abs(fit.estimates[n] - getattr(t, n)) < 3.0 * fit.standard_errors[n], n


@pytest.mark.slow
def test_failed_fit_is_an_error_with_the_status(columns):
    with pytest.raises(IdentificationError) as exc:
        identify([log(columns, seed=1)], remus100(), FREE, FitOptions(max_iter=1))
    assert exc.value.status == "Maximum_Iterations_Exceeded"
    assert "Maximum_Iterations_Exceeded" in str(exc.value)


@pytest.mark.slow
def test_depth_bias_is_flagged_unidentifiable(columns):
    # z does not enter the dynamics (Eq. 3), so a constant depth bias and the initial depth
    # of each segment are the same unknown: an exactly singular direction along bias_z
    fit = identify([log(columns, seed=1)], remus100(), ("M_uuds",), FitOptions(biases=("z",)))
    assert len(fit.unidentifiable) == 1
    d = fit.unidentifiable[0]
    assert abs(d.vector["bias_z"]) > 0.999 and math.isinf(d.standard_error)
    assert fit.identifiable["M_uuds"]


@pytest.mark.slow
def test_standard_errors_shrink_as_one_over_sqrt_n():
    # the same manoeuvre (steps every 10 s) flown twice as long: if each 10-s segment added
    # the same information the standard errors would shrink by 1/sqrt(2) = 0.707.  They do
    # not quite: the first segment (the step from rest, the largest transient) is not
    # repeated, and the PID has not settled when the next step comes, so later segments
    # carry a little less (measured ratios 0.71-0.79 for 40 -> 80 s and 0.74-0.77 for
    # 80 -> 160 s, docs/identification.md); tolerance 15 %
    short = identify([log(trajectory(truth(), duration=40.0), seed=3)], remus100(), FREE)
    long = identify([log(trajectory(truth(), duration=80.0), seed=3)], remus100(), FREE)
    for n in FREE:
        ratio = long.standard_errors[n] / short.standard_errors[n]
        assert abs(ratio - 1 / math.sqrt(2)) < 0.15 * (1 / math.sqrt(2)), (n, ratio)


def test_log_shorter_than_the_slowest_time_constant_is_refused():
    # REMUS 100 at 1.5 m/s: slowest mode 0.42 +- 0.21j 1/s (preset_summary), 1/0.42 = 2.4 s;
    # a 2-s log cannot show it
    cols = {k: np.zeros(21) for k in ("w", "q", "theta", "z", "delta")}
    cols.update(t=np.linspace(0.0, 2.0, 21), U=np.full(21, 1.5))
    short = log(cols, seed=0)
    with pytest.raises(ValueError, match=r"row 21, column t: log spans 2 s, shorter than the "
                       r"slowest time constant 2.39 s of vehicle remus100"):  # fmt: skip
        build_problem([short], remus100(), FREE)
