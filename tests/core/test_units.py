"""Units on the command line and in files.

Truths: the definitions (1 kn = 1852/3600 m/s exactly, 1 deg = pi/180 rad, 1 km/h = 1/3.6
m/s, 1 min = 60 s); Hypothesis checks that any finite float written in Python's own
``repr`` parses back to itself bare and scales by the unit's definition with a unit.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from auvcas.core.units import ANGLE_UNITS, SPEED_UNITS, TIME_UNITS, parse_quantity

finite = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e12, max_value=1e12)
UNITS = {"speed": SPEED_UNITS, "angle": ANGLE_UNITS, "time": TIME_UNITS}


@given(x=finite, dim=st.sampled_from(list(UNITS)))
def test_bare_number_is_si(x, dim):
    assert parse_quantity(repr(x), dim) == x
    assert parse_quantity(x, dim) == x


@given(
    x=finite,
    data=st.data(),
    dim=st.sampled_from(list(UNITS)),
    space=st.sampled_from(["", " ", "  "]),
)
def test_unit_scales_by_its_definition(x, data, dim, space):
    unit = data.draw(st.sampled_from(list(UNITS[dim])))
    # the parser multiplies once: exactly the product, no other rounding
    assert parse_quantity(f"{x!r}{space}{unit}", dim) == x * UNITS[dim][unit]


def test_definitions():
    assert parse_quantity("3kn", "speed") == pytest.approx(3 * 1852 / 3600, rel=1e-15)
    assert parse_quantity("13.6 deg", "angle") == pytest.approx(math.radians(13.6), rel=1e-15)
    assert parse_quantity("-5deg", "angle") == pytest.approx(-math.radians(5), rel=1e-15)
    assert parse_quantity("3.6 km/h", "speed") == pytest.approx(1.0, rel=1e-15)
    assert parse_quantity("2 min", "time") == 120.0


@given(
    text=st.text(max_size=12),
)
def test_garbage_is_one_line_value_error_or_a_finite_number(text):
    try:
        v = parse_quantity(text, "speed")
    except ValueError as exc:
        assert "\n" not in str(exc)
    else:
        assert math.isfinite(v)


@pytest.mark.parametrize(
    ("text", "dim", "fragment"),
    [
        ("3 deg", "speed", "unknown speed unit 'deg'"),
        ("1 kn", "angle", "unknown angle unit 'kn'"),
        ("1e400", "speed", "finite"),
        ("nan", "angle", "expected an angle"),
        ("", "time", "expected a time"),
    ],
)
def test_wrong_dimension_or_bad_number(text, dim, fragment):
    with pytest.raises(ValueError, match=fragment):
        parse_quantity(text, dim)


def test_vehicle_file_units_and_the_degree_guard():
    # truth: the definitions above, and the preset's own SI values
    from auvcas.model.presets import remus100
    from auvcas.model.vehicle_file import loads_vehicle

    v = loads_vehicle(
        '[vehicle]\nbase = "remus100"\nstern_limit = "13.6 deg"\nnominal_speed = "3 kn"\n'
        'speed_range = ["1 kn", 2.5]\n'
    )
    assert v.stern_limit == pytest.approx(remus100().stern_limit, rel=1e-15)
    assert v.nominal_speed == pytest.approx(3 * 1852 / 3600, rel=1e-15)
    assert v.speed_range[0] == pytest.approx(1852 / 3600, rel=1e-15)
    with pytest.raises(ValueError, match=r"stern_limit = 13.6 rad is >= pi/2.*degrees"):
        loads_vehicle('[vehicle]\nbase = "remus100"\nstern_limit = 13.6\n')
    with pytest.raises(ValueError, match=r"vehicle.stern_limit: unknown angle unit 'kn'"):
        loads_vehicle('[vehicle]\nbase = "remus100"\nstern_limit = "13 kn"\n')
    with pytest.raises(ValueError, match=r"vehicle.mass must be a number"):
        loads_vehicle('[vehicle]\nbase = "remus100"\nmass = "30 kg"\n')  # SI-only fields


def test_profiles_with_units():
    from auvcas.control.open_loop import parse_stern_profile
    from auvcas.model.speed import parse_speed_profile

    knots = parse_stern_profile("0:5deg,100:-5deg")
    assert knots == (
        (0.0, pytest.approx(math.radians(5))),
        (100.0, pytest.approx(-math.radians(5))),
    )
    p = parse_speed_profile("0:2kn,1min:3kn")
    assert p.times.tolist() == [0.0, 60.0]
    assert p.speeds == pytest.approx([2 * 1852 / 3600, 3 * 1852 / 3600], rel=1e-15)
    assert parse_speed_profile("3kn").knots == ((0.0, pytest.approx(3 * 1852 / 3600)),)
