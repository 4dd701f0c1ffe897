"""Units and envelopes on the CLI: ``--surge 3kn``, the speed range, the stern-profile warning.

Truths: 1 kn = 1852/3600 m/s; the vehicles' own speed_range and stern_limit.
"""

from __future__ import annotations

import json

import pytest
from _cli import run_cli


def test_surge_in_knots(capsys):
    rc, out, err = run_cli(["linearize", "--vehicle", "remus100", "--surge", "3kn", "--json"],
                           capsys)  # fmt: skip
    assert rc == 0, err
    assert json.loads(out)["surge"] == pytest.approx(3 * 1852 / 3600, rel=1e-15)


@pytest.mark.parametrize(
    "argv",
    [
        ["linearize", "--surge", "50"],
        ["trim", "--vehicle", "remus100", "--surge", "3"],
        ["trim", "--vehicle", "remus100", "--surge-range", "0.1:1"],
        ["design", "--scenario", "nominal", "--surge", "5"],
        ["simulate", "--vehicle", "remus100", "--surge", "2.6"],
        ["simulate", "--vehicle", "remus100", "--speed-profile", "0:1.5,10:3"],
        ["codegen", "--out", "unused", "--vehicle", "remus100", "--speed-profile", "0:1,5:9"],
    ],
)
def test_speed_outside_range_is_an_error(argv, capsys):
    rc, out, err = run_cli(argv, capsys)
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and "outside the speed range" in err
    assert "--allow-extrapolation" in err


def test_allow_extrapolation(capsys):
    rc, out, err = run_cli(["linearize", "--surge", "50", "--allow-extrapolation", "--json"],
                           capsys)  # fmt: skip
    assert rc == 0, err
    assert json.loads(out)["surge"] == 50.0


@pytest.mark.slow
def test_stern_profile_beyond_limit_warns_first_knot(capsys):
    rc, out, err = run_cli(
        ["simulate", "--vehicle", "remus100", "--controller", "open-loop", "--stern-profile",
         "0:5deg,1:-15deg,2:20deg", "--duration", "3", "--json"],
        capsys,
    )  # fmt: skip
    assert rc == 0, err
    warn = [ln for ln in err.splitlines() if ln.startswith("warning: --stern-profile")]
    assert len(warn) == 1 and "knot 1" in warn[0] and "-15 deg" in warn[0]
    assert "13.6 deg" in warn[0]
