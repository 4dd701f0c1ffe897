"""LMIOptions: one validated value for the LMI options, and what a failed solve says.

Truth sources: the ranges as documented (written out here again, so a change of the table
is a change of the contract), the design policy's documented defaults (``max_gain = 20``,
``decay_rate = 0.1`` 1/s, ``rho = 1``, 5 % slack), float arithmetic (``(max_gain s)^2``
stays finite), and, for the advice of a numerical failure, a solve at the bound the message
names, certified by the independent Hamiltonian norm.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import auvcas
from auvcas import SynthesisError, hinf_norm
from auvcas.design import SCENARIO_DEFAULTS, LMIOptionError, LMIOptions, policy

#: The documented ranges (auvcas.design.options module docstring and field docs).
RANGES = {
    "max_gain": (1e-12, 1e12),
    "decay_rate": (0.0, 1e3),
    "eps": (1e-12, 1e-2),
    "alpha": (1e-12, 1e12),
    "effort_weight": (0.0, 1e4),
    "alpha_slack": (1e-9, 10.0),
}

ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(
    [0.0, -0.0, 1e200, -1e200, 5e-324, 1e-300, 1e12, 1e12 * (1 + 2**-52), 1e-12]
)


def build(name: str, value: object) -> LMIOptions:
    if name == "alpha":  # alpha belongs to the feasibility objective
        return LMIOptions(objective="feasibility", alpha=value)
    return LMIOptions(**{name: value})


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(RANGES))
@settings(max_examples=150, deadline=None)
@given(value=ANY_FLOAT)
def test_any_float_builds_valid_options_or_names_the_field(name, value):
    lo, hi = RANGES[name]
    ok = math.isfinite(value) and lo <= value <= hi
    try:
        opts = build(name, value)
    except LMIOptionError as exc:
        assert not ok, f"{name} = {value!r} is inside the documented range"
        assert isinstance(exc, ValueError) and exc.field == name
        msg = str(exc)
        assert msg.startswith(name) and repr(value) in msg and "\n" not in msg
        assert f"[{lo:g}, {hi:g}]" in msg  # the allowed range is stated
        return
    assert ok, f"{name} = {value!r} outside the documented range was accepted"
    assert getattr(opts, name) == value and isinstance(getattr(opts, name), float)


@settings(max_examples=100, deadline=None)
@given(value=st.integers(-(10**6), 10**6) | ANY_FLOAT | st.booleans())
def test_n_delta_is_an_integer_in_range(value):
    ok = isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= 100_000
    try:
        opts = LMIOptions(n_delta=value)
    except LMIOptionError as exc:
        assert not ok and exc.field == "n_delta" and "[0, 100000]" in str(exc)
        return
    assert ok and opts.n_delta == value


def test_the_overflowing_gain_bound_is_refused_before_any_solve():
    # The first release: (max_gain * s)^2 = (1e200)^2 raised OverflowError in the set-up.
    with pytest.raises(OverflowError):
        _ = (1e200 * 1.0) ** 2
    with pytest.raises(ValueError, match=r"max_gain .*\[1e-12, 1e\+12\].*1e\+200"):
        LMIOptions(max_gain=1e200)
    # Inside the range the largest set-up product stays finite for any input scale s up to
    # 2^400 (||B|| ~ 1e120), far beyond any plant.
    assert math.isfinite((RANGES["max_gain"][1] * 2.0**400) ** 2)


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"solver": "MOSEK"}, "solver"),
        ({"objective": "maximise"}, "objective"),
        ({"objective": "feasibility"}, "alpha"),  # alpha required
        ({"alpha": 1.0}, "alpha"),  # alpha only with feasibility
        ({"objective": "feasibility", "alpha": 1.0, "alpha_slack": 0.1}, "alpha_slack"),
        ({"max_gain": "big"}, "max_gain"),
        ({"effort_weight": True}, "effort_weight"),  # a bool is not a number here
        ({"decay_rate": [0.1]}, "decay_rate"),
    ],
)
def test_inconsistent_or_mistyped_options_name_the_field(changes, field):
    with pytest.raises(LMIOptionError) as exc:
        LMIOptions(**changes)
    assert exc.value.field == field and field in str(exc.value)


def test_defaults_are_the_printed_lmi_and_the_policy_defaults():
    o = LMIOptions()
    assert (o.max_gain, o.decay_rate, o.effort_weight, o.alpha_slack) == (None, None, 0.0, None)
    assert (o.eps, o.solver, o.objective, o.alpha, o.n_delta) == (
        1e-7,
        "CLARABEL",
        "min_alpha",
        None,
        24,
    )
    for case in policy.SCENARIOS:
        s = LMIOptions.for_scenario(case)
        # documented in auvcas.design.policy: 20, 0.1 1/s, rho = 1, 5 % slack
        assert (s.max_gain, s.decay_rate, s.effort_weight, s.alpha_slack) == (20.0, 0.1, 1.0, 0.05)
        assert SCENARIO_DEFAULTS[case] == {
            "max_gain": 20.0,
            "decay_rate": 0.1,
            "effort_weight": 1.0,
            "alpha_slack": 0.05,
        }
    paper = LMIOptions.for_scenario("perturbed", objective="feasibility", alpha=1.7463)
    assert paper.alpha_slack is None and paper.max_gain == 20.0  # centring dropped only
    with pytest.raises(ValueError, match="unknown LMI option"):
        LMIOptions.for_scenario("perturbed", gain=3.0)
    with pytest.raises(ValueError, match="scenario"):
        LMIOptions.for_scenario("stormy")
    assert auvcas.LMIOptions is LMIOptions


def test_variants_are_replaced_and_validated_again():
    o = LMIOptions.for_scenario("uncertain")
    v = dataclasses.replace(o, max_gain=40.0, solver="scs")
    assert v.max_gain == 40.0 and v.solver == "SCS" and o.max_gain == 20.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.max_gain = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="decay_rate"):
        dataclasses.replace(o, decay_rate=-0.1)
    assert LMIOptions.for_scenario("nominal") == LMIOptions.for_scenario("nominal")
    assert o.to_dict()["max_gain"] == 20.0


def test_design_rejects_options_of_another_type(model):
    plant = model.linearize(surge=2.0)
    with pytest.raises(TypeError, match="LMIOptions"):
        policy.design("nominal", plant, {"max_gain": 20.0})


@pytest.mark.slow
def test_numerical_failure_names_the_option_and_a_range_that_solves(model):
    # --max-gain 1e12 used to end in "Try another solver, or solve with verbose=True".
    plant = model.linearize(surge=2.0)
    with pytest.raises(SynthesisError) as exc:
        policy.design("nominal", plant, LMIOptions.for_scenario("nominal", max_gain=1e12))
    msg = str(exc.value)
    assert exc.value.status == "solver_error"  # the solver's status is kept
    assert "verbose=True" not in msg and "likely cause: max_gain = 1e+12" in msg
    limit = float(msg.rsplit("max_gain <= ", 1)[1].split()[0].rstrip(";,"))
    # The range the message names solves, in every scenario: a certified design at the
    # limit (closed loop rebuilt from K, independent Hamiltonian norm below alpha).
    for case in policy.SCENARIOS:
        res = policy.design(case, plant, LMIOptions.for_scenario(case, max_gain=limit))
        T = policy.guidance_transform(3, 2.0)
        A_cl = plant.A + plant.B @ res.K @ T
        assert np.max(np.linalg.eigvals(A_cl).real) < 0
        s = res.system
        assert hinf_norm(s.A_cl, s.B_w, s.C_z, s.D_zw) <= res.alpha * (1 + 1e-6)
        assert np.linalg.norm(res.K, 2) <= limit
