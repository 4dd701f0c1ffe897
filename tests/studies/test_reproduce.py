"""`auvcas reproduce` as a user runs it: files, table rows, report findings, and numbers
re-derived independently (paper columns from paper_values.json; one run re-simulated on
another backend and its metrics recomputed)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import auvcas
from auvcas.sim.metrics import mission_metrics
from auvcas.studies.reproduce import PLAIN, SCENARIOS

#: Whole-study tests (notebooks, scripts, full reproductions): the slow suite.
pytestmark = pytest.mark.slow

EXPECTED_FILES = {
    "table2.csv",
    "table2.md",
    "report.md",
    "results.json",
    *(f"{s}_{kind}.png" for s in SCENARIOS for kind in ("hinf", "comparison")),
    "lmi_as_printed.png",
    "settling_sensitivity.png",
    "schedule_ramp.png",
    "manifest.json",
}


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "auvcas", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
    )


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory) -> tuple[Path, dict, subprocess.CompletedProcess]:
    out = tmp_path_factory.mktemp("repro") / "out"
    proc = run_cli("reproduce", "--out", str(out), "--json")
    assert proc.returncode == 0, proc.stderr
    return out, json.loads(proc.stdout), proc


def test_writes_every_file(reproduced):
    out, data, _ = reproduced
    names = {p.name for p in out.iterdir()}
    assert EXPECTED_FILES <= names
    assert not [n for n in names if n.endswith(".tmp")]  # atomic writes leave no temp files
    for png in (n for n in EXPECTED_FILES if n.endswith(".png")):
        head = (out / png).read_bytes()[:8]
        assert head == b"\x89PNG\r\n\x1a\n", png
    assert set(data["files"]) == EXPECTED_FILES


def test_progress_is_reported_per_run(reproduced):
    _, _, proc = reproduced
    lines = [ln for ln in proc.stderr.splitlines() if "/14]" in ln]
    assert len(lines) == 14, proc.stderr


def test_table_rows_and_paper_columns(reproduced, paper_values):
    out, _, _ = reproduced
    with open(out / "table2.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    # 3 scenarios x {paper, ours, LMI as printed, FOFTSMC} + the nominal sign-flipped paper
    # gain + the feasibility solve at the printed alpha of case 2; case 3's (Theorem 4 at
    # alpha = 167.8) is refused by the design (running loop +0.0069 +- 2.0j 1/s): not flown.
    assert len(rows) == 14
    feasible = {(r["scenario"], r["gain_source"]) for r in rows}
    assert ("perturbed", "feasibility at printed alpha") in feasible
    assert ("uncertain", "feasibility at printed alpha") not in feasible
    feas = next(r for r in rows if r["gain_source"] == "feasibility at printed alpha"
                and r["scenario"] == "perturbed")  # fmt: skip
    # measured once and recorded in docs/paper-reading.md (63.0 s)
    assert float(feas["settling_time_s"]) == pytest.approx(63.0, abs=0.5)
    keys = {(r["scenario"], r["controller"], r["gain_source"]) for r in rows}
    for s in SCENARIOS:
        assert {
            (s, "hinf", "paper"),
            (s, "hinf", "ours"),
            (s, "hinf", PLAIN),
            (s, "foftsmc", "-"),
        } <= keys
    # Truth: the paper's Table 2 as transcribed in paper_values.json.
    paper = {(r["scenario"], r["controller"]): r for r in paper_values["table2"]}
    for r in rows:
        p = paper[(r["scenario"], r["controller"])]
        assert float(r["paper_settling_time_s"]) == p["settling_time_s"]
        assert float(r["paper_overshoot_pct"]) == p["overshoot_pct"]
        assert float(r["paper_sse_pct"]) == p["sse_pct"]
    # paper-reading 6: the nominal gain as printed is unstable with u = K x: no metrics.
    bad = next(r for r in rows if r["scenario"] == "nominal" and r["gain_source"] == "paper")
    assert bad["status"] in {"unbounded", "diverged"} and bad["settling_time_s"] == ""
    # Status "settled" exactly when every step has a settling time (paper-reading 8).
    for r in rows:
        if r["status"] in {"settled", "not settled"}:
            assert (r["status"] == "settled") == (r["settling_time_s"] != "")
    md = (out / "table2.md").read_text(encoding="utf-8")
    body = [ln for ln in md.splitlines() if ln.startswith("| ")]
    assert len(body) == 14 + 1  # header + one line per row (the separator starts with "|-")


def test_report_names_case1_findings(reproduced):
    out, _, _ = reproduced
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "uncertain / feasibility at printed alpha: refused, not flown" in report
    assert "unstable-running-loop" in report
    assert "-0.5454" in report and "violates alpha > 0" in report
    assert "not positive definite" in report and "-0.0234" in report
    assert "A + B K is unstable" in report and "4.881" in report
    assert "-beta I" in report and "-alpha I" in report
    for fig in (n for n in EXPECTED_FILES if n.endswith(".png")):
        assert f"]({fig})" in report


def test_results_json_matches_an_independent_rerun(reproduced):
    out, _, _ = reproduced
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert {"options", "versions", "designs", "paper_audit", "table2", "runs"} <= set(results)
    assert results["options"]["backend"] == "c"
    run = next(
        r for r in results["runs"] if r["scenario"] == "perturbed" and r["gain_source"] == "ours"
    )
    # Independent method: the rk4 backend (CasADi VM) agrees with c to 1e-9, so metrics
    # recomputed from it agree to well below the printed precision (1e-6 relative).
    sc = auvcas.scenario("perturbed")
    res = auvcas.simulate(sc, controller=auvcas.HinfController(run["gain"]), backend="rk4")
    m = mission_metrics(res).to_dict()
    for ours, theirs in zip(run["metrics"]["steps"], m["steps"], strict=True):
        assert ours["settling_time_s"] == pytest.approx(theirs["settling_time_s"], rel=1e-6)
        assert ours["sse_pct"] == pytest.approx(theirs["sse_pct"], rel=1e-6, abs=1e-9)
    np.testing.assert_allclose(run["gain"], results["designs"]["perturbed"]["K"][0], rtol=0)
    # Every synthesised gain carries a passing certificate whose norm is below alpha.
    for d in results["designs"].values():
        assert d["certificate"]["passed"] is True
        assert d["certificate"]["closed_loop_hinf"] <= d["alpha"] * (1 + 1e-6)


def test_unwritable_output_folder_is_a_clean_error(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    proc = run_cli("reproduce", "--out", str(blocker))
    assert proc.returncode == 1
    assert proc.stderr.startswith("error: ") and "a-file" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert blocker.read_text() == "not a folder"  # nothing lost


def test_bad_argument_exits_2(tmp_path):
    proc = run_cli("reproduce", "--out", str(tmp_path), "--dt", "-1")
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "--dt" in proc.stderr


def test_output_set_is_swapped_in_whole(tmp_path, monkeypatch):
    """A run that dies while writing leaves the earlier set as it was."""
    from auvcas.core import _io
    from auvcas.studies.reproduce_report import write_outputs

    out = tmp_path / "out"
    with _io.atomic_folder(out) as tmp:
        (tmp / "report.md").write_text("old report")
    assert _io.verify_manifest(out)
    before = sorted(p.name for p in out.iterdir())

    class Boom(Exception):
        pass

    def fail(*a, **k):
        raise Boom

    monkeypatch.setattr("auvcas.studies.reproduce_report.table_rows", lambda rep: [])
    monkeypatch.setattr("auvcas.studies.reproduce_report.write_figures", fail)
    with pytest.raises(Boom):
        write_outputs(object(), out)  # dies before any file of the new set is complete
    assert sorted(p.name for p in out.iterdir()) == before
    assert (out / "report.md").read_text() == "old report" and _io.verify_manifest(out)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.tmp-")]  # cleaned


def test_output_folder_with_foreign_files_is_refused(tmp_path):
    (tmp_path / "mine.txt").write_text("user data")
    run = run_cli("reproduce", "--out", str(tmp_path))
    assert run.returncode == 1 and "did not write" in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1
    assert (tmp_path / "mine.txt").read_text() == "user data"  # loses nothing


def test_sigterm_mid_set_leaves_no_partial_set(tmp_path):
    """SIGTERM inside the block: the temporary folder is removed, nothing is swapped in."""
    code = (
        "import os, signal, sys; from auvcas.core import _io\n"
        "with _io.atomic_folder(sys.argv[1]) as tmp:\n"
        "    (tmp / 'a.txt').write_text('x')\n"
        "    os.kill(os.getpid(), signal.SIGTERM)\n"
    )
    run = subprocess.run([sys.executable, "-c", code, str(tmp_path / "set")],
                         capture_output=True, text=True, check=False)  # fmt: skip
    assert run.returncode != 0
    assert not (tmp_path / "set").exists()
    assert list(tmp_path.iterdir()) == []  # no .set.tmp-* left behind


def test_sensitivity_table_recomputes(reproduced):
    """One cell of the settling-sensitivity table against a run made here."""
    import dataclasses as dc

    import auvcas
    from auvcas.control.guidance import Guidance

    out, _, _ = reproduced
    res = json.loads((Path(out) / "results.json").read_text())
    rows = res["settling_sensitivity"]
    cell = next(r for r in rows if (r["controller"], r["theta_I"], r["K_z"]) == ("hinf", 0.2, 0.4))
    sc = dc.replace(auvcas.scenario("perturbed"), guidance=Guidance(theta_I=0.2, K_z=0.4))
    m = auvcas.mission_metrics(auvcas.simulate(sc, backend="rk4"))
    # reproduce ran the c backend (c vs rk4 <= 1e-9 m): the same 0.01-s sample, or the next
    assert cell["settling_s"] == pytest.approx(m.worst_settling_time_s, abs=0.011)


def test_depth_loop_eigenvalues_against_finite_differences():
    """The 4-state loop (with depth and guidance) by CasADi vs central differences."""
    import auvcas
    from auvcas.sim.closed_loop import build_closed_loop, scenario_controller
    from auvcas.studies.reproduce_report import depth_loop_eigenvalues

    K = np.array([5.171, 2.139, 3.777])
    sc = auvcas.scenario("nominal", gain=K)
    cl = build_closed_loop(sc, scenario_controller(sc))
    x0, h = np.array([0.0, 0.0, 0.0, 2.0]), 1e-6

    def f(x):
        return np.asarray(cl.rhs(0.0, x, 2.0, 2.0, cl.pc, cl.pp)[0]).ravel()

    J = np.column_stack([(f(x0 + h * e) - f(x0 - h * e)) / (2 * h) for e in np.eye(4)])
    want = np.sort_complex(np.linalg.eigvals(J))
    got = np.sort_complex(depth_loop_eigenvalues(K))
    # O(h^2) truncation and eps/h rounding (~1e-10) on O(1) entries: 1e-6 leaves margin
    np.testing.assert_allclose(got, want, atol=1e-6)
    assert np.all(got.real < 0)  # the running loop with depth is stable at rest


def test_report_and_results_carry_loop_margins(reproduced):
    out, _, _ = reproduced
    report = (out / "report.md").read_text(encoding="utf-8")
    assert report.count("at the plant input (stern-plane angle delta)") >= 3
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    for name in SCENARIOS:
        m = results["designs"][name]["margins"]
        # the balanced disk margin bounds the classical phase margin from below
        # (Seiler et al. 2020: a disk margin alpha guarantees +-2 atan(alpha/2) of phase)
        assert m["phase_margin_deg"] >= m["disk_phase_margin_deg"] - 1e-9
        assert m["loop"] == "A + B K T"
