"""The log parser: round trips, unit conversion and one-line errors naming row and column.

Truth sources: the numbers written into the CSV (a round trip must give them back to the
last bit, ``%.17g`` being exact for doubles), the degree-radian factor pi/180, and the
position at which the test itself planted the defect.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvcas.identify.log import (
    MIN_ROWS,
    FlightLog,
    dumps_log,
    load_log,
    parse_log,
)
from auvcas.sim.sampled import DEFAULT_SIGMA

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
positive = st.floats(min_value=1e-3, max_value=10.0)


def _csv(header, rows):
    return ",".join(header) + "\n" + "\n".join(",".join(repr(v) for v in r) for r in rows) + "\n"


def _good(n=12, header=("t", "z", "theta", "delta", "U")):
    rows = []
    for i in range(n):
        rows.append([{"t": 0.1 * i, "U": 1.5}.get(h, 0.01 * i) for h in header])
    return header, rows


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(MIN_ROWS, 40),
    steps=st.lists(positive, min_size=40, max_size=40),
    vals=st.lists(finite, min_size=40, max_size=40),
    speeds=st.lists(positive, min_size=40, max_size=40),
    channels=st.sets(st.sampled_from(["z", "theta", "q", "w"]), min_size=1),
)
def test_round_trip(n, steps, vals, speeds, channels):
    t = np.cumsum(steps[:n])
    outs = {c: np.array(vals[:n]) * (k + 1) for k, c in enumerate(sorted(channels))}
    log = FlightLog(t=t, delta=np.array(vals[:n]) * 1e-6, U=np.array(speeds[:n]), outputs=outs,
                    sigma={c: 0.5 for c in outs})  # fmt: skip
    csv_text, side = dumps_log(log)
    back = parse_log(csv_text, sidecar=side)
    assert np.array_equal(back.t, log.t)
    assert np.array_equal(back.U, log.U) and np.array_equal(back.delta, log.delta)
    assert back.channels == log.channels
    for c in log.channels:
        assert np.array_equal(back.outputs[c], log.outputs[c])
        assert back.sigma[c] == 0.5


def test_defaults_are_the_cited_sigmas():
    header, rows = _good(header=("t", "w", "q", "theta", "z", "delta", "U"))
    log = parse_log(_csv(header, rows))
    # DEFAULT_SIGMA is (w, q, theta, z) with the sources of docs/sensor-noise.md
    assert [log.sigma[c] for c in ("w", "q", "theta", "z")] == list(DEFAULT_SIGMA)
    assert set(log.sigma_source.values()) == {"default"}


def test_units_convert_degrees():
    header, rows = _good(header=("t", "theta", "q", "delta", "U"))
    side = '[units]\ntheta = "deg"\nq = "deg/s"\ndelta = "deg"\n[sigma]\ntheta = 0.2\n'
    log = parse_log(_csv(header, rows), sidecar=side)
    raw = np.array([r[1] for r in rows])
    assert np.allclose(log.outputs["theta"], raw * math.pi / 180, rtol=1e-15, atol=0)
    assert log.sigma["theta"] == pytest.approx(0.2 * math.pi / 180, rel=1e-15)


@settings(max_examples=40, deadline=None)
@given(
    row=st.integers(1, 12),
    col=st.sampled_from(["t", "z", "theta", "delta", "U"]),
    bad=st.sampled_from(["nan", "inf", "-inf", "abc", ""]),
)
def test_bad_cell_names_row_and_column(row, col, bad):
    header, rows = _good()
    text_rows = [[repr(v) for v in r] for r in rows]
    text_rows[row - 1][header.index(col)] = bad
    text = ",".join(header) + "\n" + "\n".join(",".join(r) for r in text_rows) + "\n"
    with pytest.raises(ValueError) as exc:
        parse_log(text, name="A.csv")
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg.startswith(f"A.csv: row {row}, column {col}:")


@settings(max_examples=40, deadline=None)
@given(row=st.integers(2, 12), back=st.floats(0.0, 5.0))
def test_non_monotone_time_names_the_row(row, back):
    header, rows = _good()
    rows[row - 1][0] = rows[row - 2][0] - back  # not after its predecessor
    with pytest.raises(ValueError, match=rf"^A.csv: row {row}, column t: time must increase"):
        parse_log(_csv(header, rows), name="A.csv")


@pytest.mark.parametrize("missing", ["t", "delta", "U"])
def test_missing_required_column(missing):
    header, rows = _good()
    j = header.index(missing)
    header = tuple(h for h in header if h != missing)
    rows = [r[:j] + r[j + 1 :] for r in rows]
    with pytest.raises(ValueError, match=rf"row 0: missing column {missing} "):
        parse_log(_csv(header, rows), name="A.csv")


def test_no_measured_channel_and_unknown_column():
    header, rows = _good(header=("t", "delta", "U"))
    with pytest.raises(ValueError, match="no measured channel"):
        parse_log(_csv(header, rows))
    header, rows = _good(header=("t", "z", "tehta", "delta", "U"))
    with pytest.raises(
        ValueError, match=r"row 0, column 3: unknown column 'tehta' \(did you mean 'theta'"
    ):
        parse_log(_csv(header, rows))


@pytest.mark.parametrize(
    ("side", "match"),
    [
        ('[units]\nz = "deg"\n', r"units.z = 'deg' does not match column z"),
        ('[units]\ntheta = "m"\n', r"units.theta = 'm' does not match column theta"),
        ('[units]\nq = "rad/s"\n', r"units.q: the CSV has no column q"),
        ("[sigma]\nz = 0\n", r"sigma.z must be > 0"),
        ("[sigma]\ndelta = 0.1\n", r"sigma.delta: not a measured channel"),
        ("[extra]\n", r"unknown sidecar table"),
    ],
)
def test_bad_sidecar(side, match):
    header, rows = _good()
    with pytest.raises(ValueError, match=match):
        parse_log(_csv(header, rows), sidecar=side, name="A.csv")


@given(n=st.integers(0, MIN_ROWS - 1))
def test_too_short(n):
    header, rows = _good(n=max(n, 0))
    with pytest.raises(ValueError, match="too short"):
        parse_log(_csv(header, rows[:n]))


def test_load_reads_the_sidecar(tmp_path):
    header, rows = _good()
    (tmp_path / "A.csv").write_text(_csv(header, rows))
    (tmp_path / "A.toml").write_text("[sigma]\nz = 0.05\n")
    log = load_log(tmp_path / "A.csv")
    assert log.sigma["z"] == 0.05 and log.sigma_source["z"] == "sidecar"
    with pytest.raises(ValueError, match="log file not found"):
        load_log(tmp_path / "B.csv")
