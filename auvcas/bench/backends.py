"""Benchmarks of the simulation backends against a plain SciPy implementation.

:func:`run_benchmark` times a 600-s mission (dt = 0.01 s) of the perturbed scenario with
the paper's Case-2 gain on each backend and on :func:`auvcas.bench.scipy_loop.scipy_mission`
(a hand-written numpy right-hand side of the same closed loop integrated by
``scipy.integrate.solve_ivp``, RK45, rtol 1e-6).  It also times the one-off C compile
(into an empty cache folder) and a fresh Python process that loads the library from a
warm cache.  :func:`compare_backends` runs one mission on every backend and reports the
largest differences and wall-clock times.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvcas.codegen import compiler as codegen
from auvcas.codegen import mission_lib as c_backend
from auvcas.core._timing import median_seconds
from auvcas.core._validate import positive_float
from auvcas.core.errors import SimulationError
from auvcas.core.names import BACKEND_NAMES, DEFAULT_DT
from auvcas.core.paper import paper_gain
from auvcas.sim.backends import BACKENDS
from auvcas.sim.closed_loop import DIVERGED_LIMIT, build_closed_loop, scenario_controller
from auvcas.sim.scenarios import Scenario, resolve_gain, scenario
from auvcas.sim.simulation import simulate

__all__ = ["BackendComparison", "BackendRun", "BenchResult", "compare_backends", "run_benchmark"]


@dataclass(frozen=True)
class BenchResult:
    """Benchmark figures (seconds are wall-clock medians per 600-s mission).

    Attributes
    ----------
    seconds : dict
        Median seconds per mission for ``c``, ``rk4``, ``cvodes`` and ``scipy``.
    ratios : dict
        ``scipy / backend`` speed-up of each backend (``scipy_over_c`` ...).
    compile_s : float
        One-off generation + compilation of the C library (empty cache) [s].
    cache_hit_s : float
        Time to get the loaded C library in a fresh process with a warm cache [s].
    cache_hit_process_s : float
        Wall time of that whole fresh process (Python start, imports, one mission) [s].
    max_depth_diff_scipy_m : float
        Largest ``|z_c - z_scipy|`` over the mission [m] (same closed loop, sanity check).
    repeats : dict
        Number of timed runs per backend.
    """

    seconds: dict[str, float]
    ratios: dict[str, float]
    compile_s: float
    cache_hit_s: float
    cache_hit_process_s: float
    max_depth_diff_scipy_m: float
    repeats: dict[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the figures."""
        return {
            "seconds_per_mission": self.seconds,
            "ratios": self.ratios,
            "compile_s": self.compile_s,
            "cache_hit_s": self.cache_hit_s,
            "cache_hit_process_s": self.cache_hit_process_s,
            "max_depth_diff_scipy_m": self.max_depth_diff_scipy_m,
            "repeats": self.repeats,
        }


_CHILD = """\
import time
t0 = time.perf_counter()
from auvcas.codegen.mission_lib import compiled_mission
from auvcas.core.paper import paper_gain
from auvcas.sim.scenarios import scenario
from auvcas.sim.closed_loop import DIVERGED_LIMIT, build_closed_loop, scenario_controller
from auvcas.sim.simulation import simulate
sc = scenario("perturbed", gain=paper_gain("perturbed"))
t1 = time.perf_counter()
cl = build_closed_loop(sc, scenario_controller(sc))
compiled_mission(cl.key, cl.step, cl.output, DIVERGED_LIMIT, cl.signals)
t2 = time.perf_counter()
simulate(sc, backend="c")
print(t2 - t1)
"""


def run_benchmark(
    repeats: int = 5,
    c_repeats: int = 21,
    dt: float = DEFAULT_DT,
    progress: Callable[[str], None] | None = None,
) -> BenchResult:
    """Time every backend and the SciPy reference on the 600-s perturbed mission.

    Parameters
    ----------
    repeats : int
        Timed runs of ``rk4``, ``cvodes`` and ``scipy`` (median reported), >= 1.
    c_repeats : int
        Timed runs of the ``c`` backend, >= 1.
    dt : float
        Step [s].
    """
    if int(repeats) < 1 or int(c_repeats) < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats!r}, {c_repeats!r}")
    K = paper_gain("perturbed")
    sc = scenario("perturbed", gain=K)
    with tempfile.TemporaryDirectory(prefix="auvcas-bench-") as tmp:
        cl = build_closed_loop(sc, scenario_controller(sc))
        t0 = time.perf_counter()
        files = c_backend.closed_loop_sources(cl.step, cl.output, DIVERGED_LIMIT, cl.signals)
        codegen.build_library(files, cache=Path(tmp))
        compile_s = time.perf_counter() - t0
    c_backend.compiled_mission(
        cl.key, cl.step, cl.output, DIVERGED_LIMIT, cl.signals
    )  # warm the user cache for the runs and the child process
    res_c = simulate(sc, backend="c", dt=dt)
    say = progress or (lambda _m: None)
    say(f"compiled the C library in {compile_s:.2f} s; timing c ({c_repeats} runs)")
    seconds = {"c": median_seconds(lambda: simulate(sc, backend="c", dt=dt), c_repeats)}
    say(f"c: {seconds['c'] * 1e3:.2f} ms; timing rk4 ({repeats} runs)")
    seconds["rk4"] = median_seconds(lambda: simulate(sc, backend="rk4", dt=dt), repeats)
    say(f"rk4: {seconds['rk4'] * 1e3:.1f} ms; timing cvodes ({repeats} runs)")
    seconds["cvodes"] = median_seconds(lambda: simulate(sc, backend="cvodes", dt=dt), repeats)
    say(f"cvodes: {seconds['cvodes'] * 1e3:.1f} ms; timing scipy solve_ivp ({repeats} runs)")
    holder: dict[str, np.ndarray] = {}
    from auvcas.bench.scipy_loop import scipy_mission  # scipy.integrate only when timed

    def _scipy() -> None:
        holder["x"] = scipy_mission(sc, K, dt=dt)[1]

    seconds["scipy"] = median_seconds(_scipy, repeats)
    say(f"scipy: {seconds['scipy']:.2f} s; timing a fresh process with a warm cache")
    env = dict(os.environ, AUVCAS_CACHE=str(codegen.cache_dir()))
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", _CHILD], capture_output=True, text=True, env=env, check=False
    )
    if out.returncode != 0:
        last = (out.stderr.strip().splitlines() or ["no output"])[-1]
        raise SimulationError(f"cache-hit child process failed: {last}")
    process_s = time.perf_counter() - t0
    cache_hit_s = float(out.stdout.strip().splitlines()[-1])
    ratios = {f"scipy_over_{k}": seconds["scipy"] / seconds[k] for k in BACKEND_NAMES}
    return BenchResult(
        seconds=seconds,
        ratios=ratios,
        compile_s=compile_s,
        cache_hit_s=cache_hit_s,
        cache_hit_process_s=process_s,
        max_depth_diff_scipy_m=float(np.max(np.abs(res_c.z - holder["x"][:, 3]))),
        repeats={
            "c": int(c_repeats),
            "rk4": int(repeats),
            "cvodes": int(repeats),
            "scipy": int(repeats),
        },
    )


# --------------------------------------------------------------------------- backends


@dataclass(frozen=True)
class BackendRun:
    """Timings and result of one backend in :func:`compare_backends`.

    Attributes
    ----------
    backend : str
        Backend asked for.
    used : str
        Backend actually used (``"c"`` falls back to ``"rk4"`` without a compiler).
    first_call_s : float
        Wall-clock seconds of the first call (includes building graphs and, for ``"c"``,
        compiling or loading the library).
    times_s : tuple of float
        Wall-clock seconds of the repeated calls.
    result : SimulationResult
        The last run.
    """

    backend: str
    used: str
    first_call_s: float
    times_s: tuple[float, ...]
    result: Any

    @property
    def median_s(self) -> float:
        """Median of :attr:`times_s` [s] (the first call if there were no repeats)."""
        return statistics.median(self.times_s) if self.times_s else self.first_call_s


@dataclass(frozen=True)
class BackendComparison:
    """One mission on several backends: largest differences and timings.

    Attributes
    ----------
    scenario : str
        Scenario name.
    surge : float
        U [m/s].
    duration, dt : float
        Mission length and step / sampling interval [s].
    runs : dict of str -> BackendRun
        Per backend.
    max_abs_diff : dict of str -> float
        ``"a-b"`` -> ``max |x_a - x_b|`` over every sample and the four plant states.
    max_depth_diff : dict of str -> float
        ``"a-b"`` -> ``max |z_a - z_b|`` [m].
    max_delta_diff : dict of str -> float
        ``"a-b"`` -> ``max |delta_a - delta_b|`` [rad].
    """

    scenario: str
    surge: float
    duration: float
    dt: float
    runs: dict[str, BackendRun]
    max_abs_diff: dict[str, float] = field(default_factory=dict)
    max_depth_diff: dict[str, float] = field(default_factory=dict)
    max_delta_diff: dict[str, float] = field(default_factory=dict)

    @property
    def results(self) -> dict[str, Any]:
        """``backend -> SimulationResult`` (for :func:`plot_depth_stern_pitch`)."""
        return {name: run.result for name, run in self.runs.items()}

    def table(self) -> str:
        """Fixed-width text: timings per backend, then the pairwise differences."""
        lines = [f"{'backend':>8} {'used':>6} {'first call [s]':>15} {'median [s]':>11}"]
        for name, run in self.runs.items():
            lines.append(f"{name:>8} {run.used:>6} {run.first_call_s:15.4f} {run.median_s:11.4f}")
        lines.append(f"{'pair':>11} {'max|dx|':>10} {'max|dz| [m]':>12} {'max|ddelta|':>12}")
        for pair in self.max_abs_diff:
            lines.append(
                f"{pair:>11} {self.max_abs_diff[pair]:10.3e} {self.max_depth_diff[pair]:12.3e} "
                f"{self.max_delta_diff[pair]:12.3e}"
            )
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (no trajectories; final states per backend)."""
        return {
            "scenario": self.scenario,
            "surge": self.surge,
            "duration": self.duration,
            "dt": self.dt,
            "runs": {
                name: {
                    "used": run.used,
                    "first_call_s": run.first_call_s,
                    "times_s": list(run.times_s),
                    "median_s": run.median_s,
                    "final_state": run.result.x[-1],
                    "gain": run.result.gain,
                }
                for name, run in self.runs.items()
            },
            "max_abs_diff": self.max_abs_diff,
            "max_depth_diff": self.max_depth_diff,
            "max_delta_diff": self.max_delta_diff,
        }


def compare_backends(
    scenario: Any,
    *,
    backends: Sequence[str] = BACKEND_NAMES,
    dt: float = DEFAULT_DT,
    duration: float | None = None,
    repeats: int = 3,
) -> BackendComparison:
    """Run one mission on each backend, time it, and report the largest differences.

    Parameters
    ----------
    scenario : Scenario
        The mission (:func:`auvcas.scenario`); its gain is resolved once, before timing.
    backends : sequence of str
        Backends of :func:`auvcas.sim.simulation.simulate` (default all three), at least one,
        no repeats.
    dt : float
        Step / sampling interval [s].
    duration : float, optional
        Mission length [s]; default ``scenario.duration``.
    repeats : int
        Timed calls after the first one (>= 0); the median is reported.

    Returns
    -------
    BackendComparison
        Differences for every pair of backends (keys ``"a-b"`` in the order given).

    Raises
    ------
    ValueError
        Bad backend list, ``repeats``, ``dt`` or ``duration``.
    auvcas.SimulationError
        A run diverged.
    """
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario must be an auvcas.Scenario, got {type(scenario).__name__}")
    names = list(backends)
    if not names or len(set(names)) != len(names) or any(b not in BACKENDS for b in names):
        raise ValueError(f"backends must be distinct names from {list(BACKENDS)}, got {backends!r}")
    if not isinstance(repeats, int) or repeats < 0:
        raise ValueError(f"repeats must be an integer >= 0, got {repeats!r}")
    dur = scenario.duration if duration is None else positive_float("duration", duration)
    resolve_gain(scenario)  # design (and cache) the LMI gain outside the timed calls
    runs: dict[str, BackendRun] = {}
    for name in names:
        t0 = time.perf_counter()
        res = simulate(scenario, backend=name, dt=dt, duration=dur)
        first = time.perf_counter() - t0
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            res = simulate(scenario, backend=name, dt=dt, duration=dur)
            times.append(time.perf_counter() - t0)
        runs[name] = BackendRun(name, res.backend, first, tuple(times), res)
    dx, dz, dd = {}, {}, {}
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            ra, rb = runs[a].result, runs[b].result
            key = f"{a}-{b}"
            dx[key] = float(np.max(np.abs(ra.x - rb.x)))
            dz[key] = float(np.max(np.abs(ra.z - rb.z)))
            dd[key] = float(np.max(np.abs(ra.delta - rb.delta)))
    return BackendComparison(
        scenario=scenario.name,
        surge=scenario.surge,
        duration=dur,
        dt=float(dt),
        runs=runs,
        max_abs_diff=dx,
        max_depth_diff=dz,
        max_delta_diff=dd,
    )
