"""The notebooks: committed without outputs, executed headless (nbclient, no allow_errors) in a
temporary folder, and the numbers they print checked against the agreement thresholds."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

#: Whole-study tests (notebooks, scripts, full reproductions): the slow suite.
pytestmark = pytest.mark.slow

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
NAMES = [
    "01_linearise_and_design.ipynb",
    "02_generated_c_simulation.ipynb",
    "03_identify_your_vehicle.ipynb",
]


def _read(name: str):
    return nbformat.read(NOTEBOOKS / name, as_version=4)


def _execute(name: str, cwd: Path):
    nb = _read(name)
    client = nbclient.NotebookClient(
        nb, kernel_name="python3", timeout=300, resources={"metadata": {"path": str(cwd)}}
    )
    client.execute()  # raises CellExecutionError on the first failing cell (no allow_errors)
    return nb


def _text(nb) -> str:
    parts = []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out.output_type == "stream":
                parts.append(out.text)
            elif "data" in out and "text/plain" in out.data:
                parts.append(out.data["text/plain"])
    return "\n".join(parts)


def _images(nb) -> int:
    return sum(
        "image/png" in out.get("data", {}) for cell in nb.cells for out in cell.get("outputs", [])
    )


def _errors(nb) -> list[str]:
    return [
        f"{out.ename}: {out.evalue}"
        for cell in nb.cells
        for out in cell.get("outputs", [])
        if out.output_type == "error"
    ]


@pytest.mark.parametrize("name", NAMES)
def test_committed_without_outputs(name):
    nb = _read(name)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, "a notebook without code cells"
    for cell in code:
        assert cell.outputs == [], f"{name}: stored outputs in cell {cell.get('id')}"
        assert cell.execution_count is None, f"{name}: stored execution count"


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    """Each notebook executed once, in its own temporary working folder."""
    runs = {}
    for name in NAMES:
        cwd = tmp_path_factory.mktemp(name.split("_")[0])
        runs[name] = (_execute(name, cwd), cwd)
    return runs


@pytest.mark.parametrize("name", NAMES)
def test_executes_without_errors_and_plots(executed, name):
    nb, _ = executed[name]
    assert _errors(nb) == []
    assert "Traceback" not in _text(nb)
    assert _images(nb) >= 2  # each notebook draws at least two figures


def test_01_shows_paper_plant_failures_and_certificates(executed):
    text = _text(executed[NAMES[0]][0])
    # Theorem 2 at the paper's plant equals the open-loop norm 5.708 (paper_values.json)
    m = re.search(r"Theorem 2 alpha = ([\d.]+)\s+independent \|\|G\|\|_inf = ([\d.]+)", text)
    assert m and abs(float(m.group(1)) - 5.708) < 1e-3 and abs(float(m.group(2)) - 5.708) < 1e-3
    # what breaks as U -> 0 is shown: failed designs with the solver status and message
    assert re.search(r"U = 0\.05 m/s: (infeasible|solver_error|[a-z_]+): Theorem 3", text)
    # every certified design: alpha >= Hamiltonian norm (certificate table prints the test)
    cert_rows = re.findall(
        r"^\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+\S+\s+(True|False)$", text, re.M
    )
    assert len(cert_rows) >= 6 and set(cert_rows) == {"True"}


def test_02_backends_agree_and_c_mission_matches(executed):
    nb, cwd = executed[NAMES[1]]
    text = _text(nb)
    m = re.search(r"c-rk4\s+(\S+)\s+(\S+)", text)
    assert m and float(m.group(1)) <= 1e-9  # paper-reading: c vs rk4 <= 1e-9
    m = re.search(r"rk4-cvodes\s+\S+\s+(\S+)", text)
    assert m and float(m.group(1)) <= 1e-4  # paper-reading: rk4 vs cvodes <= 1e-4 m in depth
    m = re.search(r"max \|difference\|: (\S+)", text)
    assert m and float(m.group(1)) <= 1e-12  # %.17g print: exact up to round-off
    # the codegen output landed in the temporary working folder, not in the repository
    for f in ("mission.c", "auvcas_cl.c", "Makefile", "mission"):
        assert (cwd / "codegen-out" / f).exists()
    assert not (NOTEBOOKS / "codegen-out").exists()


def test_03_identification_recovers_the_truth(executed):
    text = _text(executed[NAMES[2]][0])
    assert "IPOPT Solve_Succeeded" in text
    # each coefficient within 3 standard errors of the known truth (Prestero x factors)
    zs = re.findall(r"^(Z_uw|M_uw|M_uq|M_uuds)\s+\S+\s+\S+\s+\S+\s+\S+\s+(\S+)$", text, re.M)
    assert len(zs) == 4 and all(abs(float(z)) < 3 for _, z in zs)
    # held-out prediction error within 1.5 x the sensor sigma on every channel
    ratios = re.findall(r"\(ratio ([\d.]+)\)", text)
    assert len(ratios) == 4 and all(float(r) <= 1.5 for r in ratios)
