"""Benchmark of the simulation backends against a plain SciPy implementation (SPEC §7).

:func:`run_benchmark` times a 600-s mission (dt = 0.01 s) of the perturbed scenario with
the paper's Case-2 gain on each backend and on :func:`scipy_mission`, a hand-written
numpy right-hand side of the same closed loop integrated by ``scipy.integrate.solve_ivp``
(RK45, rtol 1e-6, one call per depth-command segment).  It also times the one-off C
compile (into an empty cache folder) and a fresh Python process that loads the library
from a warm cache.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from auvcas.errors import SimulationError
from auvcas.paper import paper_gain
from auvcas.scenarios import Scenario, scenario

__all__ = ["BenchResult", "run_benchmark", "scipy_mission"]


def _scipy_rhs(sc: Scenario, K: np.ndarray):
    """Numpy closed-loop RHS of the H-inf loop (Eqs. 2-5, 9-10, 15; SPEC §4), no CasADi."""
    v = sc.vehicle
    U = sc.surge
    mh, ip = v.heave_mass, v.pitch_inertia
    A = sc.plant.A
    Bp = sc.plant.B_pinv.ravel()
    th_I, K_z = sc.guidance.theta_I, sc.guidance.K_z
    lim = v.stern_limit
    Di = sc.disturbance.Di if sc.disturbance is not None else np.zeros((3, 3))
    M = sc.uncertainty.M if sc.uncertainty is not None else np.zeros((3, 3))
    N = sc.uncertainty.N if sc.uncertainty is not None else np.zeros((3, 3))

    def drift(w: float, q: float, th: float) -> np.ndarray:
        return np.array(
            [
                ((v.weight - v.buoyancy) * np.cos(th) + v.Z_w * U * w + (v.mass + v.Z_q) * U * q)
                / mh,
                (v.z_B * v.buoyancy * np.sin(th) + v.M_w * U * w + v.M_q * U * q) / ip,
                q,
            ]
        )

    G = np.array([v.Z_ds * U**2 / mh, v.M_ds * U**2 / ip, 0.0])

    def law(x: np.ndarray, z_ref: float) -> tuple[float, float]:
        w, q, th, z = x
        theta_d = th_I * np.tanh(K_z * (z - z_ref)) + np.arctan(w / U)
        f = drift(w, q, th) - A @ x[:3]
        u = K @ np.array([w, q, th - theta_d]) - Bp @ f
        return float(np.clip(u, -lim, lim)), float(theta_d)

    def rhs(t: float, x: np.ndarray, z_ref: float) -> np.ndarray:
        delta, _ = law(x, z_ref)
        w, q, th, _z = x
        x3dot = drift(w, q, th) + G * delta
        s, c = np.sin(t), np.cos(t)
        x3dot = x3dot + Di @ (s * np.ones(3)) + M @ (np.array([s, c, 2 * s * c]) * (N @ x[:3]))
        return np.append(x3dot, -U * np.sin(th) + w * np.cos(th))

    return rhs, law


def scipy_mission(
    sc: Scenario, K: Any, dt: float = 0.01, duration: float = 600.0
) -> tuple[np.ndarray, np.ndarray]:
    """The H-inf closed loop with ``solve_ivp`` (RK45, rtol 1e-6, atol 1e-9) per segment.

    Returns
    -------
    t : numpy.ndarray, shape (N+1,)
        Sample times [s].
    x : numpy.ndarray, shape (N+1, 4)
        States ``(w, q, theta, z)``.
    """
    K = np.asarray(K, dtype=float).reshape(3)
    rhs, _ = _scipy_rhs(sc, K)
    n = round(duration / dt)
    t = np.arange(n + 1) * dt
    edges = [0.0, *[b for b in sc.schedule.times if 0.0 < b < duration], duration]
    x = np.empty((t.size, 4))
    x[0] = sc.x0
    cur = np.asarray(sc.x0, dtype=float)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        z_ref = float(sc.schedule.at(a + 1e-6 * dt))
        idx = np.flatnonzero((t > a + 1e-6 * dt) & (t <= b + 1e-6 * dt))
        sol = solve_ivp(
            rhs, (a, b), cur, method="RK45", t_eval=t[idx], args=(z_ref,), rtol=1e-6, atol=1e-9
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed on [{a:g}, {b:g}]: {sol.message}")
        x[idx] = sol.y.T
        cur = sol.y[:, -1]
    return t, x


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
from auvcas.codegen import compiled_mission
from auvcas.paper import paper_gain
from auvcas.scenarios import scenario
from auvcas.simulate import build_closed_loop, simulate
sc = scenario("perturbed", gain=paper_gain("perturbed"))
t1 = time.perf_counter()
compiled_mission(build_closed_loop(sc))
t2 = time.perf_counter()
simulate(sc, backend="c")
print(t2 - t1)
"""


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run_benchmark(repeats: int = 5, c_repeats: int = 21, dt: float = 0.01) -> BenchResult:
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
    from auvcas import codegen
    from auvcas.simulate import build_closed_loop, simulate

    if int(repeats) < 1 or int(c_repeats) < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats!r}, {c_repeats!r}")
    K = paper_gain("perturbed")
    sc = scenario("perturbed", gain=K)
    with tempfile.TemporaryDirectory(prefix="auvcas-bench-") as tmp:
        cl = build_closed_loop(sc)
        t0 = time.perf_counter()
        codegen.build_library(codegen.closed_loop_sources(cl.step, cl.output), cache=Path(tmp))
        compile_s = time.perf_counter() - t0
    codegen.compiled_mission(cl)  # warm the user cache for the runs and the child process
    res_c = simulate(sc, backend="c", dt=dt)
    seconds = {"c": _median_time(lambda: simulate(sc, backend="c", dt=dt), c_repeats)}
    seconds["rk4"] = _median_time(lambda: simulate(sc, backend="rk4", dt=dt), repeats)
    seconds["cvodes"] = _median_time(lambda: simulate(sc, backend="cvodes", dt=dt), repeats)
    holder: dict[str, np.ndarray] = {}

    def _scipy() -> None:
        holder["x"] = scipy_mission(sc, K, dt=dt)[1]

    seconds["scipy"] = _median_time(_scipy, repeats)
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
    ratios = {f"scipy_over_{k}": seconds["scipy"] / seconds[k] for k in ("c", "rk4", "cvodes")}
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
