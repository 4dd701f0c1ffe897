"""Sensor sets and their parser (``--sensors``).

Truth sources: the cited default sigmas (``SIGMA_SOURCES``, docs/sensor-noise.md) and the
text that Hypothesis generates (a round trip must give back what was written).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvcas.estimation.sensors import (
    CHANNELS,
    DEFAULT_SENSORS,
    DEFAULT_SIGMA,
    SensorChannel,
    SensorSet,
    parse_sensors,
)


def test_default_set_is_depth_pitch_rate_without_heave() -> None:
    assert DEFAULT_SENSORS.names == ("depth", "pitch", "pitch_rate")
    # the cited sigmas of (w, q, theta, z): depth 2 mm, pitch 0.2 deg, rate from the MTi-300
    assert [c.sigma for c in DEFAULT_SENSORS.channels] == [
        DEFAULT_SIGMA[3], DEFAULT_SIGMA[2], DEFAULT_SIGMA[1]
    ]  # fmt: skip
    assert DEFAULT_SENSORS.channels[1].sigma == pytest.approx(math.radians(0.2), rel=1e-15)
    np.testing.assert_array_equal(DEFAULT_SENSORS.C, [[0, 0, 0, 1], [0, 0, 1, 0], [0, 1, 0, 0]])


_names = st.lists(st.sampled_from(list(CHANNELS)), min_size=1, max_size=4, unique=True)
_pos = st.floats(min_value=1e-6, max_value=1e3, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(names=_names, sigmas=st.lists(st.one_of(st.none(), _pos), min_size=4, max_size=4),
       rates=st.lists(st.one_of(st.none(), _pos), min_size=4, max_size=4))  # fmt: skip
def test_parser_round_trips(names, sigmas, rates) -> None:
    items = []
    for name, s, r in zip(names, sigmas, rates, strict=False):
        items.append(name + ("" if s is None else f"={s!r}") + ("" if r is None else f"@{r!r}"))
    got = parse_sensors(",".join(items))
    assert got.names == tuple(names)
    for c, s, r in zip(got.channels, sigmas, rates, strict=False):
        assert c.sigma == (DEFAULT_SIGMA[CHANNELS[c.name]] if s is None else s)
        assert c.rate == r
    assert got.R.diagonal().tolist() == [c.sigma**2 for c in got.channels]


@settings(max_examples=60, deadline=None)
@given(word=st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=12))
def test_unknown_sensor_is_named(word) -> None:
    if word in CHANNELS:
        return
    with pytest.raises(ValueError, match=f"unknown sensor '{word}'"):
        parse_sensors(f"depth,{word}")


@settings(max_examples=40, deadline=None)
@given(sigma=st.one_of(st.floats(max_value=0.0), st.just(math.inf), st.just(math.nan)))
def test_sigma_not_positive_is_refused(sigma) -> None:
    with pytest.raises(ValueError, match="sigma must be finite and > 0"):
        parse_sensors(f"depth={sigma!r}")


@pytest.mark.parametrize("text", ["", "depth,,pitch", "depth,depth", "depth=x", "pitch@fast"])
def test_bad_lists_are_one_line_errors(text) -> None:
    with pytest.raises(ValueError) as exc:
        parse_sensors(text)
    assert "\n" not in str(exc.value)


def test_rate_must_divide_the_control_rate() -> None:
    s = SensorSet((SensorChannel("depth", 0.01, 5.0), SensorChannel("pitch", 0.01)))
    assert s.every(10.0).tolist() == [2, 1]  # 10 Hz / 5 Hz = every 2nd sample
    with pytest.raises(ValueError, match="cannot run at the control rate 10 Hz"):
        SensorSet((SensorChannel("depth", 0.01, 3.0),)).every(10.0)
