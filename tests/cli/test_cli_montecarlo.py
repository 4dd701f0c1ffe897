"""CLI ``montecarlo``: one-line exit-2 errors, the parsers (Hypothesis), --json, outputs."""

from __future__ import annotations

import argparse
import json
import math

import pytest
from _cli import run_cli
from hypothesis import given, settings
from hypothesis import strategies as st

from auvcas.cli.montecarlo import _runs, _spread
from auvcas.core.paper import paper_gain

GAIN = "--gain=" + ",".join(repr(float(k)) for k in paper_gain("uncertain"))


_run = run_cli


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--runs", "0"], "--runs"),
        (["--runs", "-3"], "--runs"),
        (["--runs", "5", "--spread", "0"], "--spread"),
        (["--runs", "5", "--spread", "0.95"], "--spread"),
        (["--runs", "5", "--spread", "nan"], "--spread"),
        (["--runs", "5", "--resume"], "--resume needs --out"),
        (["--runs", "5", "--out", "/proc/auvcas-no"], "not writable"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, needle, capsys):
    rc, out, err = _run(["montecarlo", "--scenario", "uncertain", *args], capsys)
    assert rc == 2
    assert needle in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.slow
def test_unreachable_scheduler_is_exit_2_after_the_timeout(capsys):
    rc, _, err = _run(["montecarlo", "--scenario", "uncertain", "--runs", "2", GAIN,
                       "--scheduler", "tcp://127.0.0.1:9"], capsys)  # fmt: skip
    assert rc == 2
    assert "cannot be reached within 5 s" in err and len(err.strip().splitlines()) == 1


@settings(max_examples=40, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True))
def test_spread_parser_accepts_exactly_the_interval(x):
    ok = 0 < x <= 0.9
    if ok:
        assert _spread(repr(x)) == x
    else:
        with pytest.raises(argparse.ArgumentTypeError, match="spread"):
            _spread(repr(x))


@settings(max_examples=40, deadline=None)
@given(st.one_of(st.integers(-(10**6), 10**6), st.text(max_size=6)))
def test_runs_parser_accepts_positive_whole_numbers(v):
    text = str(v)
    try:
        n = int(text)
    except ValueError:
        n = None
    if n is not None and n > 0:
        assert _runs(text) == n
    else:
        with pytest.raises(argparse.ArgumentTypeError, match="whole number"):
            _runs(text)


@pytest.mark.slow
def test_json_prints_the_summary_and_files_are_written(tmp_path, capsys):
    out = tmp_path / "camp"
    rc, stdout, err = _run(["montecarlo", "--scenario", "uncertain", "--runs", "7", GAIN,
                            "--duration", "30", "--workers", "2", "--out", str(out),
                            "--json"], capsys)  # fmt: skip
    assert rc == 0, err
    summary = json.loads(stdout)  # stdout is not a TTY: no progress bar in it
    assert summary == json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 7 and summary["engine"] == "threads" and summary["workers"] == 2
    assert sum(summary["status_counts"].values()) == 7
    rows = (out / "runs.csv").read_text().splitlines()
    assert len(rows) == 8 and rows[0].startswith("index,seed,k_mass")
    for name in ("histograms.png", "envelope.png", "worst/settling.json"):
        assert (out / name).stat().st_size > 0
    st_ = summary["metrics"]["settling_time_s"]
    assert st_["n"] == 0 or st_["p5"] <= st_["p50"] <= st_["p95"] <= st_["max"]
    assert math.isfinite(summary["runs_per_s"])


@pytest.mark.slow
def test_sigint_keeps_chunks_and_resume_completes(tmp_path):
    """A real SIGINT to ``auvcas montecarlo``: exit 130, finished chunks kept; --resume
    then writes the runs.csv of an uninterrupted campaign, byte for byte."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    repo = Path(__file__).resolve().parents[2]
    env = dict(os.environ, PYTHONPATH=str(repo))  # this checkout's auvcas
    base = [sys.executable, "-m", "auvcas", "montecarlo", "--scenario", "uncertain",
            "--runs", "300", GAIN, "--workers", "1", "--seed", "4"]  # fmt: skip
    part = tmp_path / "part"
    proc = subprocess.Popen([*base, "--out", str(part)], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + 60
    while not list((part / "chunks").glob("chunk_*.npz")) and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "--resume" in err and "Traceback" not in err
    kept = len(list((part / "chunks").glob("chunk_*.npz")))
    assert 1 <= kept < 6 and not (part / "summary.json").exists()
    done = subprocess.run([*base, "--out", str(part), "--resume"], env=env,
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 0, done.stderr
    full = subprocess.run([*base, "--out", str(tmp_path / "full")], env=env,
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert full.returncode == 0, full.stderr
    assert (part / "runs.csv").read_bytes() == (tmp_path / "full" / "runs.csv").read_bytes()
    assert json.loads((part / "summary.json").read_text())["resumed_chunks"] == kept


def test_design_point_reaches_the_campaign(capsys, monkeypatch):
    """--design-point auto gives a remus100 campaign the trim design (the base scenario and
    so every sampled run regulate about the preset's trim), the paper preset the origin."""
    import auvcas.campaign.montecarlo as mc

    seen = {}
    real = mc.plan_campaign

    def spy(spec):
        seen[spec.vehicle.name if spec.vehicle else "paper"] = spec.design_point
        return real(spec)

    monkeypatch.setattr(mc, "plan_campaign", spy)
    for v in ("remus100", "paper"):
        rc, _, _ = _run(["montecarlo", "--scenario", "nominal", "--runs", "2", "--duration", "5",
                         "--vehicle", v, "--workers", "1"], capsys)  # fmt: skip
        assert rc == 0
    assert seen == {"remus100": "trim", "paper": None}
    from auvcas.campaign.montecarlo import CampaignSpec, base_scenario
    from auvcas.model.presets import remus100

    sc = base_scenario(CampaignSpec("nominal", 2, 0, vehicle=remus100(), duration=5.0,
                                    design_point="trim"))  # fmt: skip
    assert sc.trim is not None and sc.design_point == "trim"
