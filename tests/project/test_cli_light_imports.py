"""Commands that answer at once load no numerical stack.

``auvcas --help``, ``--version``, every sub-command's ``--help`` and a bad-argument exit must
not import casadi, cvxpy, scipy, matplotlib or python-control: the CLI imports a
sub-command's dependencies only when it runs.  Truth: ``sys.modules`` of a fresh interpreter
after the call (counting modules, not timing).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from auvcas.cli import COMMANDS

HEAVY = ("casadi", "cvxpy", "scipy", "matplotlib", "control")

_PROBE = f"""
HEAVY = {HEAVY!r}
import contextlib, io, json, sys
from auvcas.cli import main
argv = json.loads(sys.argv[1])
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    try:
        rc = main(argv)
    except SystemExit as exc:
        rc = exc.code
heavy = sorted(m for m in sys.modules if m.split(".")[0] in HEAVY)
print(json.dumps({{"rc": rc, "heavy": sorted({{m.split(".")[0] for m in heavy}}),
                  "modules": len(sys.modules)}}))
"""


def _probe(*argvs: list[str]) -> list[dict]:
    out = []
    for argv in argvs:
        proc = subprocess.run(
            [sys.executable, "-c", _PROBE, json.dumps(argv)],
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        out.append(json.loads(proc.stdout))
    return out


@pytest.mark.slow
def test_top_level_help_and_version_are_light():
    for res in _probe(["--help"], ["--version"], []):
        assert res["heavy"] == [], res


@pytest.mark.slow
@pytest.mark.parametrize("command", COMMANDS)
def test_subcommand_help_and_bad_argument_are_light(command):
    help_, bad = _probe([command, "--help"], [command, "--no-such-option"])
    assert help_["rc"] == 0 and help_["heavy"] == [], help_
    assert bad["rc"] == 2 and bad["heavy"] == [], bad


@pytest.mark.slow
def test_bad_values_are_light():
    for argv in (["linearize", "--surge", "-1"], ["simulate", "--surge", "3 furlong"],
                 ["trim", "--surge-range", "2:1"], ["design", "--scenario", "nope"]):  # fmt: skip
        (res,) = _probe(argv)
        assert res["rc"] == 2 and res["heavy"] == [], (argv, res)


def test_every_public_name_still_resolves():
    # the lazy package (PEP 562) must still give every name of auvcas.__all__
    import auvcas

    missing = [n for n in auvcas.__all__ if getattr(auvcas, n, None) is None]
    assert missing == []
    assert set(auvcas.__all__) <= set(dir(auvcas))


@pytest.mark.parametrize(
    "package",
    ["model", "codegen", "control", "design", "sim", "export", "campaign", "studies", "bench"],
)
def test_every_subpackage_name_still_resolves(package):
    import importlib

    mod = importlib.import_module(f"auvcas.{package}")
    missing = [n for n in mod.__all__ if getattr(mod, n, None) is None]
    assert missing == []
