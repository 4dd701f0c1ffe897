"""Small CLI roughness: did-you-mean for a misspelt option, case-insensitive presets, no
literal '%%' in help, ``simulate --out FILE`` refused before the run, one-line warnings."""

from __future__ import annotations

import pytest
from _cli import run_cli

from auvcas.cli import _one_line_warning


def test_misspelt_option_gets_a_suggestion(capsys):
    rc, _, err = run_cli(["linearize", "--vehical", "remus100"], capsys)
    assert rc == 2 and "did you mean --vehicle?" in err and len(err.strip().splitlines()) == 1


def test_preset_names_are_case_insensitive(capsys):
    rc, out, err = run_cli(["trim", "--vehicle", "REMUS100", "--surge", "2", "--json"], capsys)
    assert rc == 0, err
    assert '"vehicle": "remus100"' in out


def test_no_literal_percent_percent_in_help(capsys):
    from auvcas.cli import COMMANDS

    for cmd in COMMANDS:
        rc, out, _ = run_cli([cmd, "--help"], capsys)
        assert rc == 0 and "%%" not in out, cmd
        assert "issue 1" not in out, cmd  # users do not have the tracker


def test_simulate_out_existing_file_refused_before_running(tmp_path, capsys):
    f = tmp_path / "taken"
    f.write_text("keep")
    rc, out, err = run_cli(["simulate", "--out", str(f)], capsys)
    assert rc == 2 and "existing file" in err and out == ""
    assert f.read_text() == "keep"


def test_warnings_are_one_line(capsys):
    _one_line_warning(RuntimeWarning("C backend unavailable (no compiler);\n falling back"),
                      RuntimeWarning, "x.py", 1)  # fmt: skip
    err = capsys.readouterr().err
    assert err == "warning: C backend unavailable (no compiler); falling back\n"


@pytest.mark.slow
def test_open_loop_reports_extremes_not_step_metrics(tmp_path, capsys):
    # truth: the run's own trajectory.csv, read back with numpy
    import json

    import numpy as np

    rc, out, err = run_cli(
        ["simulate", "--controller", "open-loop", "--stern-profile", "0:0,5:2deg",
         "--vehicle", "remus100", "--duration", "20", "--backend", "rk4", "--json",
         "--out", str(tmp_path)],
        capsys,
    )  # fmt: skip
    assert rc == 0, err
    ex = json.loads(out)["open_loop_extremes"]
    data = np.genfromtxt(tmp_path / "trajectory.csv", delimiter=",", names=True)
    # the csv keeps full float precision (repr): agreement to round-off
    assert abs(ex["depth_max_m"] - data["z"].max()) < 1e-12
    assert abs(ex["pitch_min_deg"] - np.degrees(data["theta"].min())) < 1e-9
    rc, text, _ = run_cli(
        ["simulate", "--controller", "open-loop", "--stern-profile", "0:0,5:2deg",
         "--vehicle", "remus100", "--duration", "20", "--backend", "rk4"],
        capsys,
    )  # fmt: skip
    assert "open loop: depth" in text and "overshoot" not in text
