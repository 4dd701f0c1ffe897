"""The README's promises: its Python snippet runs, and `.ci/run` runs its test command."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
README = (REPO / "README.md").read_text(encoding="utf-8")


def test_python_snippet_runs():
    (code,) = re.findall(r"```python\n(.*?)```", README, re.S)
    ns: dict = {}
    exec(compile(code, "README.md", "exec"), ns)  # noqa: S102 - our own documentation
    # the snippet designs at 1.5 m/s and flies that gain at that speed, then on a ramp
    assert ns["sim"].scenario.surge == 1.5 and (ns["sim"].U == 1.5).all()
    assert abs(ns["ramp"].U[-1] - 2.5) < 1e-12


def test_ci_runs_the_readme_test_command():
    blocks = re.findall(r"```bash\n(.*?)```", README, re.S)
    test_cmd = next(b.strip() for b in blocks if "pytest" in b)
    ci = (REPO / ".ci" / "run").read_text(encoding="utf-8")
    assert test_cmd in ci.splitlines()
