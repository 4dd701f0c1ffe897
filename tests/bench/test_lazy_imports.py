"""auvcas.bench imports its submodules on first use.

Truth source: ``sys.modules`` of a fresh interpreter (what Python actually loaded)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest


def _loaded_after(code: str) -> set[str]:
    out = subprocess.run(
        [sys.executable, "-c", f"import sys\n{code}\nprint(' '.join(sorted(sys.modules)))"],
        capture_output=True, text=True, check=True, env={**os.environ, "MPLBACKEND": "Agg"},
    )  # fmt: skip
    return set(out.stdout.split())


def test_importing_bench_does_not_import_scipy_integrate():
    mods = _loaded_after("import auvcas.bench")
    assert "scipy.integrate" not in mods
    assert "auvcas.bench.scipy_loop" not in mods


def test_names_resolve_on_first_use():
    import auvcas.bench as bench
    from auvcas.bench.scipy_loop import scipy_mission

    assert bench.scipy_mission is scipy_mission
    assert set(bench.__all__) <= set(dir(bench))
    with pytest.raises(AttributeError, match="no_such_name"):
        bench.no_such_name  # noqa: B018
