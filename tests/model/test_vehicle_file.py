"""TOML vehicle files: template round trip, one test per error kind, property tests.

Truth: ``remus100()`` (the template must load back to it exactly); each bad file is
constructed to contain exactly one fault, and the message must name file and field.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvcas.model.presets import remus100
from auvcas.model.vehicle import Vehicle, vehicle_coefficients
from auvcas.model.vehicle_file import (
    FIELD_DOCS,
    load_vehicle,
    loads_vehicle,
    template,
    vehicle_from_mapping,
)

BASE = '[vehicle]\nbase = "remus100"\n'


def _err(text: str, *, filename: str = "v.toml") -> str:
    with pytest.raises(ValueError) as exc:
        loads_vehicle(text, filename=filename)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(filename + ":")
    return msg


def test_template_loads_back_to_remus_exactly():
    v = loads_vehicle(template())
    assert v == remus100()
    # every field is in the template, with a unit comment
    for name in FIELD_DOCS:
        assert f"\n{name} = " in template()
    assert {f.name for f in dataclasses.fields(Vehicle)} == set(FIELD_DOCS)


def test_file_roundtrip_and_base_override(tmp_path):
    f = tmp_path / "heavy.toml"
    f.write_text(BASE + 'name = "heavy"\nweight = 306.0\n')
    v = load_vehicle(f)
    assert v == dataclasses.replace(remus100(), name="heavy", weight=306.0)
    f.write_text(BASE + "mass = 31\n")  # TOML integer is accepted as a number
    assert load_vehicle(f).mass == 31.0


def test_unknown_field():
    msg = _err(BASE + "Z_wdott = -35.5\n")
    assert "unknown field vehicle.'Z_wdott'" in msg and "did you mean 'Z_wdot'" in msg


def test_missing_field_without_base():
    text = template().replace("\nz_G = ", "\n# z_G = ")
    assert "missing field vehicle.z_G" in _err(text)


def test_wrong_type():
    assert "vehicle.mass must be a number, got a string" in _err(BASE + 'mass = "30"\n')
    assert "vehicle.z_G must be a number, got a boolean" in _err(BASE + "z_G = true\n")
    assert "vehicle.name must be a string" in _err(BASE + "name = 3\n")
    assert "vehicle.speed_range must be an array" in _err(BASE + "speed_range = 1.0\n")
    assert "vehicle.base must be a preset name" in _err("[vehicle]\nbase = 1\n")


def test_non_finite_value():
    assert "vehicle.M_uw must be finite, got nan" in _err(BASE + "M_uw = nan\n")
    assert "vehicle.speed_range[1] must be finite" in _err(BASE + "speed_range = [0.5, inf]\n")


@pytest.mark.parametrize(
    "field", ["mass", "inertia_y", "weight", "buoyancy", "stern_limit", "nominal_speed"]
)
def test_non_physical_sign(field):
    msg = _err(BASE + f"{field} = -1.0\n")
    assert f"vehicle.{field} must be > 0" in msg
    assert f"vehicle.{field} must be > 0" in _err(BASE + f"{field} = 0\n")


def test_physically_inconsistent_combination():
    # added mass larger than the mass: m - Z_wdot <= 0 (Vehicle's own check)
    assert "Z_wdot must be > 0" in _err(BASE + "Z_wdot = 100.0\n")
    assert "0 < min < max" in _err(BASE + "speed_range = [2.0, 1.0]\n")


def test_toml_syntax_error_has_line():
    msg = _err(BASE + "mass = = 3\n")
    assert "TOML syntax error" in msg and "line 3" in msg


def test_unknown_preset_and_structure():
    assert "unknown preset 'remus600'" in _err('[vehicle]\nbase = "remus600"\n')
    assert "missing the [vehicle] table" in _err("")
    assert "unknown top-level key" in _err("[vehicles]\nmass = 1\n")
    assert "vehicle must be a table" in _err("vehicle = 1\n")


def test_overflowing_magnitudes_are_rejected():
    # each field finite, but z_G W would overflow in the pitch restoring moment: the
    # vehicle validator refuses magnitudes beyond 1e15 SI first, naming the field
    err = _err(BASE + "z_G = 1e308\nweight = 1e308\n")
    assert "v.toml" in err and "weight" in err and "not a physical" in err


def test_file_errors(tmp_path):
    with pytest.raises(ValueError, match="vehicle file not found"):
        load_vehicle(tmp_path / "nope.toml")
    f = tmp_path / "bin.toml"
    f.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ValueError, match="not a UTF-8"):
        load_vehicle(f)


def _check(outcome):
    """A valid vehicle with finite coefficients, or a one-line ValueError."""
    try:
        v = outcome()
    except ValueError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg
        return
    assert isinstance(v, Vehicle)
    assert np.all(np.isfinite(vehicle_coefficients(v)))


NUMERIC = [f for f in FIELD_DOCS if f not in ("name", "source", "speed_range")]
anything = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.text(max_size=5),
    st.booleans(),
    st.lists(st.floats(), max_size=3),
    st.none(),
)


@settings(max_examples=50, deadline=None)
@given(st.dictionaries(st.sampled_from([*FIELD_DOCS, "base", "bogus"]), anything, max_size=4))
def test_property_mapping_validator(table):
    _check(lambda: vehicle_from_mapping({"vehicle": {"base": "remus100", **table}}))


@settings(max_examples=50, deadline=None)
@given(
    st.sampled_from(NUMERIC),
    st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True),
)
def test_property_any_float_in_toml(field, value):
    text = BASE + f"{field} = {value!r}\n"  # repr: inf, nan, 1e-310 are TOML floats
    _check(lambda: loads_vehicle(text))
    if not math.isfinite(value):
        assert "must be finite" in _err(text)
    elif field in ("mass", "inertia_y", "weight", "buoyancy", "stern_limit") and value <= 0:
        assert f"vehicle.{field} must be > 0" in _err(text)


@settings(max_examples=50, deadline=None)
@given(st.text(max_size=200))
def test_property_any_text(text):
    _check(lambda: loads_vehicle(text))
    _check(lambda: loads_vehicle(BASE + text))
