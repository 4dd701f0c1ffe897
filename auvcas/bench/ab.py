"""A/B benchmark of the ``c`` backend against another checkout (``auvcas bench --against``).

Claims of the form "the c backend stays at or below the old time per 600-s mission" need
old and new measured in the same run, on the same machine load.  :func:`ab_c_backend`
alternates fresh child processes of this checkout and of another one (an older release,
e.g. ``git worktree add /tmp/old <rev>``), each timing ``simulate(sc, backend="c")`` on
the benchmark mission (600-s perturbed scenario, paper Case-2 gain, dt = 0.01 s) after a
warm-up run, and reports the median of the per-round medians and their ratio.  Each child
imports ``auvcas`` from its own folder and uses its own C cache folder, so neither reuses
the other's library.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

__all__ = ["ABResult", "ab_c_backend"]

# Works with every release since the first one (flat modules, bench.paper_gain / .scenario)
# and with the layered packages (core.paper.paper_gain, the top-level scenario/simulate).
_CHILD = r"""
import json, sys, time
sys.path.insert(0, sys.argv[1])
import auvcas
try:
    from auvcas.core.paper import paper_gain
    from auvcas import scenario, simulate
except ImportError:
    from auvcas.bench import paper_gain, scenario
    from auvcas.simulate import simulate
sc = scenario("perturbed", gain=paper_gain("perturbed"))
r = simulate(sc, backend="c")
times = []
for _ in range(int(sys.argv[2])):
    t0 = time.perf_counter()
    simulate(sc, backend="c")
    times.append(time.perf_counter() - t0)
times.sort()
print(json.dumps({"file": auvcas.__file__, "median_s": times[len(times) // 2],
                  "backend": r.backend, "z_end": float(r.z[-1])}))
"""


@dataclass(frozen=True)
class ABResult:
    """Outcome of :func:`ab_c_backend` (seconds per 600-s mission).

    Attributes
    ----------
    this, other : str
        The two package folders (``auvcas/__init__.py`` of each child).
    this_s, other_s : list of float
        Per-round medians [s].
    ratio : float
        ``median(this_s) / median(other_s)`` (< 1: this checkout is faster).
    z_end_this, z_end_other : float
        Final depth of the mission in each [m] (same mission: equal to round-off unless a
        model or law changed).
    runs : int
        Timed missions per child.
    """

    this: str
    other: str
    this_s: list[float]
    other_s: list[float]
    ratio: float
    z_end_this: float
    z_end_other: float
    runs: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict, with the two medians."""
        return {
            **asdict(self),
            "this_median_s": statistics.median(self.this_s),
            "other_median_s": statistics.median(self.other_s),
        }


def _child(folder: Path, runs: int, cache: Path) -> dict[str, Any]:
    env = dict(os.environ, AUVCAS_CACHE=str(cache), OPENBLAS_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, str(folder), str(runs)],
        capture_output=True, text=True, env=env, cwd=tempfile.gettempdir(), check=False,
    )  # fmt: skip
    lines = out.stdout.strip().splitlines()
    if out.returncode != 0 or not lines:
        last = (out.stderr.strip().splitlines() or ["no output"])[-1]
        raise ValueError(f"benchmark child for {folder} failed: {last}")
    info = json.loads(lines[-1])
    if info["backend"] != "c":
        raise ValueError(f"{folder}: the c backend was not used (no C compiler?)")
    return info


def ab_c_backend(
    other: str | os.PathLike,
    rounds: int = 5,
    runs: int = 40,
    progress: Callable[[str], None] | None = None,
) -> ABResult:
    """Time the ``c`` backend of this checkout and of ``other``, alternating (A/B).

    Parameters
    ----------
    other : path
        Folder that holds the other checkout's ``auvcas`` package (its repository root).
    rounds : int
        Alternations; each runs one child process of each checkout (>= 1).
    runs : int
        Timed missions per child (>= 1).

    Raises
    ------
    ValueError
        ``other`` holds no ``auvcas`` package, bad counts, or a child failed.
    """
    other = Path(other).expanduser().resolve()
    if not (other / "auvcas" / "__init__.py").is_file():
        raise ValueError(f"--against {other}: no auvcas/__init__.py there (a repository root?)")
    if int(rounds) < 1 or int(runs) < 1:
        raise ValueError(f"rounds and runs must be >= 1, got {rounds!r}, {runs!r}")
    this = Path(__file__).resolve().parents[1]
    say = progress or (lambda _m: None)
    res: dict[str, list[dict[str, Any]]] = {"this": [], "other": []}
    with tempfile.TemporaryDirectory(prefix="auvcas-ab-") as tmp:
        caches = {k: Path(tmp) / k for k in res}
        for c in caches.values():
            c.mkdir(mode=0o700)
        for i in range(int(rounds)):
            for name, folder in (("other", other), ("this", this)):
                info = _child(folder, int(runs), caches[name])
                res[name].append(info)
                say(f"round {i + 1}/{rounds}: {name} {info['median_s'] * 1e3:.2f} ms")
    this_s = [r["median_s"] for r in res["this"]]
    other_s = [r["median_s"] for r in res["other"]]
    return ABResult(
        this=res["this"][0]["file"], other=res["other"][0]["file"], this_s=this_s,
        other_s=other_s, ratio=statistics.median(this_s) / statistics.median(other_s),
        z_end_this=res["this"][0]["z_end"], z_end_other=res["other"][0]["z_end"], runs=int(runs),
    )  # fmt: skip
