"""`auvcas ftc`, `simulate --controller hinf-ftc` and `montecarlo --faults`: bad input.

Truth sources: the CLI conventions (one-line ``error:``, exit 2) and the FTC design file
round trip (the dict written equals the dict read back).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from auvcas.faults.detector import DetectorSettings
from auvcas.faults.ftc import FTCDesign


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "auvcas", *args], capture_output=True, text=True, timeout=300
    )


def _design() -> FTCDesign:
    return FTCDesign(
        vehicle="paper", surge=2.0, case="nominal", nominal_gain=np.array([1.0, 2.0, 3.0]),
        reliable_gain=np.array([4.0, 5.0, 6.0]), lambda_min=0.3, reliable_alpha=1.5,
        detector=DetectorSettings(sigma0=0.01, threshold=9.0, window=50, isolation=20,
                                  false_alarm_rate=0.5),
    )  # fmt: skip


def test_ftc_design_file_round_trip():
    d = _design().to_dict()
    back = FTCDesign.from_dict(json.loads(json.dumps(d))).to_dict()
    assert back == d


@pytest.mark.slow
def test_hinf_ftc_needs_its_file_and_the_file_its_vehicle(tmp_path):
    out = run_cli("simulate", "--controller", "hinf-ftc")
    assert out.returncode == 2 and "--ftc FILE" in out.stderr
    f = tmp_path / "ftc.json"
    f.write_text(json.dumps(_design().to_dict()))
    out = run_cli("simulate", "--controller", "hinf-ftc", "--ftc", str(f), "--vehicle", "remus100")
    assert out.returncode == 2 and "designed for vehicle paper" in out.stderr
    f.write_text("{}")
    out = run_cli("simulate", "--controller", "hinf-ftc", "--ftc", str(f))
    assert out.returncode == 2 and "not an auvcas FTC design file" in out.stderr


@pytest.mark.slow
def test_montecarlo_faults_needs_ftc():
    out = run_cli("montecarlo", "--scenario", "nominal", "--runs", "2", "--faults", "random")
    assert out.returncode == 2 and "--ftc FILE" in out.stderr
