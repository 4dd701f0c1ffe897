"""Mission files and the stern-profile parser: defaults, overrides, errors, properties.

Truth: the paper's mission (paper-reading: 2, 8, 6 m at 0, 200, 400 s; x0 = (0.1, 0.1,
0.1, 0); 600 s) for the defaults; hand-built expected objects for the overrides.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import auvcas
from auvcas.control.open_loop import MAX_KNOTS, OpenLoop, parse_stern_profile
from auvcas.model.speed import SpeedProfile
from auvcas.sim.mission_file import (
    MISSION_FIELDS,
    Mission,
    apply_mission,
    load_mission,
    loads_mission,
)
from auvcas.sim.scenarios import DepthCommand


def _err(text: str) -> str:
    with pytest.raises(ValueError) as exc:
        loads_mission(text, filename="m.toml")
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("m.toml:")
    return msg


def test_default_is_the_paper_mission():
    m = loads_mission("[mission]\n")
    assert m == Mission()
    sc = auvcas.scenario("nominal")
    assert m.depth_steps == sc.depth_steps  # DepthCommand() defaults: the paper's
    assert m.x0 == sc.x0 and m.duration == sc.duration == 600.0 and m.dt == 0.01


def test_overrides_and_apply(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text(
        "[mission]\ntimes = [0, 100]\ndepths = [5.0, 10.0]\nspeed = [[0, 1.5], [150, 2.0]]\n"
        "duration = 300\nx0 = [0, 0, 0, 1.0]\nz0 = 1.0\n"
    )
    m = load_mission(f)
    sc = apply_mission(auvcas.scenario("nominal", surge=1.5, gain=(0.0, 0.0, 0.0)), m)
    assert sc.depth_steps == DepthCommand(times=(0.0, 100.0), depths=(5.0, 10.0), z0=1.0)
    assert sc.profile == SpeedProfile(((0.0, 1.5), (150.0, 2.0)))
    assert sc.x0 == (0.0, 0.0, 0.0, 1.0) and sc.duration == 300.0
    assert m.dt == 0.01  # not overridden
    # a mission without speed keeps the scenario's constant surge
    sc2 = apply_mission(auvcas.scenario("nominal", surge=1.5), loads_mission("[mission]\n"))
    assert sc2.speed is None and sc2.profile.at(10.0) == 1.5


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        ("durtion = 3", "unknown field mission.'durtion' (did you mean 'duration'?)"),
        ("depths = [1.0, 2.0]", "mission.depths has 2 entries; give mission.times too"),
        ('dt = "0.1"', "mission.dt must be a number, got a string"),
        ("duration = inf", "mission.duration must be finite"),
        ("duration = -1", "duration must be finite and > 0"),
        ("dt = 700", "dt (700 s) must not exceed duration (600 s)"),
        ("x0 = [1, 2]", "mission.x0 must have 4 entries"),
        ("times = [0, 0, 1]\ndepths = [1, 2, 3]", "strictly increasing"),
        ("speed = [[0, -1.0]]", "U must be finite and > 0"),
        ("speed = [1.0]", "mission.speed[0] must be an array"),
        ("times = []\ndepths = []", "mission.times must not be empty"),
    ],
)
def test_bad_missions(body, expected):
    assert expected in _err("[mission]\n" + body + "\n")


def test_syntax_and_structure_errors(tmp_path):
    assert "TOML syntax error" in _err("[mission]\ndt = \n") and "line 2" in _err(
        "[mission]\ndt = \n"
    )
    assert "unknown top-level key" in _err("[missions]\n")
    assert "missing the [mission] table" in _err("")
    with pytest.raises(ValueError, match="mission file not found"):
        load_mission(tmp_path / "none.toml")


def _one_line_or_valid(fn, kind):
    try:
        out = fn()
    except ValueError as exc:
        assert str(exc) and "\n" not in str(exc)
        return None
    assert isinstance(out, kind)
    return out


floats = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True)


@settings(max_examples=50, deadline=None)
@given(
    st.dictionaries(
        st.sampled_from([*MISSION_FIELDS, "bogus"]),
        st.one_of(
            floats,
            st.lists(floats, max_size=5),
            st.lists(st.lists(floats, max_size=3), max_size=3),
            st.text(max_size=4),
            st.booleans(),
            st.integers(min_value=-(10**30), max_value=10**30),
        ),
        max_size=4,
    )
)
def test_property_mission_mapping(table):
    from auvcas.sim.mission_file import mission_from_mapping

    m = _one_line_or_valid(lambda: mission_from_mapping({"mission": table}), Mission)
    if m is not None:  # a valid mission is usable
        assert all(math.isfinite(v) for v in (m.duration, m.dt, *m.x0, *m.times, *m.depths))


@settings(max_examples=50, deadline=None)
@given(st.text(max_size=200))
def test_property_mission_text(text):
    _one_line_or_valid(lambda: loads_mission(text), Mission)
    _one_line_or_valid(lambda: loads_mission("[mission]\n" + text), Mission)


# --- stern profile (t:delta,...) -------------------------------------------------------


def test_parse_stern_profile():
    assert parse_stern_profile("0:0,1:0.0873") == ((0.0, 0.0), (1.0, 0.0873))
    assert parse_stern_profile(" 0 : 0 , 2:-0.1") == ((0.0, 0.0), (2.0, -0.1))


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "stern profile must be"),
        ("0:0,1", "stern knot 1: expected 't:delta'"),
        ("0:a", "stern knot 0: expected numbers"),
        ("0:nan", "stern knot 0 must be finite"),
        ("1:0,0:1", "times must be strictly increasing"),
        (",".join(f"{i}:0" for i in range(MAX_KNOTS + 1)), f"1 to {MAX_KNOTS} knots"),
    ],
)
def test_bad_stern_profiles(text, expected):
    with pytest.raises(ValueError) as exc:
        parse_stern_profile(text)
    assert expected in str(exc.value) and "\n" not in str(exc.value)


def test_open_loop_law_selects_knots():
    # the law against the definition delta(t) = delta_i for t_i <= t < t_(i+1)
    from auvcas.control.base import ControlContext
    from auvcas.control.guidance import Guidance
    from auvcas.model.presets import remus100

    v = remus100()
    knots = ((1.0, 0.1), (2.0, -0.05), (4.0, 0.3))  # 0.3 > stern limit: saturated
    ol = OpenLoop(knots)
    ctx = ControlContext(
        model=auvcas.DivingPlaneModel(v), surge=1.5, guidance=Guidance(), stern_limit=v.stern_limit
    )
    law, p = ol.law(), ol.parameters(ctx)
    assert law.name() == f"open_loop_law_{MAX_KNOTS}"
    for t, want in [(0.0, 0.1), (1.0, 0.1), (1.999, 0.1), (2.0, -0.05), (3.9, -0.05),
                    (4.0, v.stern_limit), (1e6, v.stern_limit)]:  # fmt: skip
        delta = float(law(t, [0, 0, 0, 0], [], 0.0, 1.5, p)[0])
        assert delta == want, (t, delta, want)
    assert ol.breakpoints() == (2.0, 4.0)


@settings(max_examples=50, deadline=None)
@given(st.text(max_size=80))
def test_property_stern_profile_any_text(text):
    _one_line_or_valid(lambda: OpenLoop(parse_stern_profile(text)), OpenLoop)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(floats, floats), max_size=MAX_KNOTS + 2))
def test_property_stern_profile_any_floats(knots):
    text = ",".join(f"{t!r}:{d!r}" for t, d in knots)
    ol = _one_line_or_valid(lambda: OpenLoop(parse_stern_profile(text)), OpenLoop)
    if ol is not None:
        assert ol.knots == tuple(knots)  # repr round-trips every finite float
