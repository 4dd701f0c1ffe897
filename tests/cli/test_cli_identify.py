"""``auvcas log`` and ``auvcas identify`` end to end on a synthetic REMUS 100 log.

Truth sources: the trajectory the log was made from (the added noise must have the cited
sigma), the known coefficients of tests/_identify_logs.py, and the vehicle-file loader (the
written file must load back to the identified values).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from _cli import run_cli
from _identify_logs import FACTORS, trajectory, truth

from auvcas.identify import load_log
from auvcas.model.vehicle_file import load_vehicle
from auvcas.sim.sampled import DEFAULT_SIGMA


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    cols = trajectory(truth(), duration=40.0)
    d = tmp_path_factory.mktemp("run")
    names = ["t", "w", "q", "theta", "z", "delta", "z_ref", "theta_d", "U"]
    data = np.column_stack([cols.get(n, np.zeros_like(cols["t"])) for n in names])
    np.savetxt(d / "trajectory.csv", data, delimiter=",", header=",".join(names), comments="",
               fmt="%.17g")  # fmt: skip
    return d, cols


@pytest.mark.slow
def test_log_adds_the_cited_noise(run_dir, tmp_path, capsys):
    d, cols = run_dir
    rc, out, err = run_cli(["log", "--from-trajectory", str(d), "--out", str(tmp_path / "A.csv"),
                            "--seed", "4"], capsys)  # fmt: skip
    assert rc == 0, err
    assert "401 samples at 10 Hz" in out
    lg = load_log(tmp_path / "A.csv")
    assert lg.sigma_source == dict.fromkeys(lg.channels, "sidecar")
    for j, c in enumerate(("w", "q", "theta", "z")):
        noise = lg.outputs[c] - cols[c][::10]
        # sample std of 401 normal draws: sigma (1 +- 4 / sqrt(2 * 401)) at 4 standard errors
        assert abs(noise.std() / DEFAULT_SIGMA[j] - 1) < 4 / np.sqrt(2 * 401), c
        assert lg.sigma[c] == DEFAULT_SIGMA[j]
    rc, *_ = run_cli(["log", "--from-trajectory", str(d), "--out", str(tmp_path / "B.csv"),
                      "--seed", "4"], capsys)  # fmt: skip
    assert (tmp_path / "A.csv").read_text() == (tmp_path / "B.csv").read_text()  # seeded


def test_log_bad_noise_is_one_line(run_dir, tmp_path, capsys):
    d, _ = run_dir
    rc, _, err = run_cli(["log", "--from-trajectory", str(d), "--out", str(tmp_path / "A.csv"),
                          "--noise", "x=1"], capsys)  # fmt: skip
    assert rc == 2 and err.count("\n") == 1 and "'x=1'" in err


@pytest.mark.slow
def test_identify_writes_a_vehicle_that_design_accepts(run_dir, tmp_path, capsys):
    d, _ = run_dir
    for name, seed in (("A", 1), ("C", 2)):
        run_cli(["log", "--from-trajectory", str(d), "--out", str(tmp_path / f"{name}.csv"),
                 "--seed", str(seed)], capsys)  # fmt: skip
    out = tmp_path / "id" / "my_vehicle.toml"
    rc, text, err = run_cli(
        ["identify", "--log", str(tmp_path / "A.csv"), "--vehicle", "remus100",
         "--free", ",".join(FACTORS), "--validate", str(tmp_path / "C.csv"), "--out", str(out)],
        capsys,
    )  # fmt: skip
    assert rc == 0, err
    assert "IPOPT Solve_Succeeded" in text
    info = json.loads((out.parent / "identification.json").read_text())
    assert info["solver"]["status"] == "Solve_Succeeded" and info["solver"]["iterations"] > 0
    v = load_vehicle(out)
    t = truth()
    for n in FACTORS:
        assert getattr(v, n) == info["estimates"][n]  # the file carries the estimates exactly
        assert abs(getattr(v, n) - getattr(t, n)) < 3 * info["standard_errors"][n], n
    assert 'base = "remus100"' in out.read_text() and "standard error" in out.read_text()
    assert (out.parent / "validation.png").stat().st_size > 0
    assert set(info["validation"]["rms_identified"]) == {"w", "q", "theta", "z"}
    rc, text, err = run_cli(["design", "--vehicle", str(out), "--scenario", "nominal"], capsys)
    assert rc == 0, err


@pytest.mark.slow
def test_failed_fit_exits_1_and_writes_nothing(run_dir, tmp_path, capsys):
    d, _ = run_dir
    run_cli(["log", "--from-trajectory", str(d), "--out", str(tmp_path / "A.csv")], capsys)
    out = tmp_path / "v.toml"
    rc, _, err = run_cli(["identify", "--log", str(tmp_path / "A.csv"), "--free", "Z_uw,M_uw",
                          "--max-iter", "1", "--out", str(out)], capsys)  # fmt: skip
    assert rc == 1 and "Maximum_Iterations_Exceeded" in err
    assert not out.exists() and not (tmp_path / "identification.json").exists()


def test_identify_bad_inputs_are_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,z,delta\n" + "".join(f"{i},0,0\n" for i in range(20)))
    rc, _, err = run_cli(["identify", "--log", str(bad), "--free", "Z_uw"], capsys)
    assert rc == 2 and err.count("\n") == 1 and "missing column U" in err
    rc, _, err = run_cli(["identify", "--log", str(bad), "--free", "Z_wu"], capsys)
    assert rc == 2 and "did you mean" in err
