"""Monte Carlo robustness campaigns: thousands of sampled missions on batched generated C.

A campaign (:class:`CampaignSpec`) is a base scenario, a controller and a seeded sampling
law (:mod:`auvcas.campaign.draws`).  :func:`plan_campaign` draws every run and packs its numbers
(initial state, controller and plant vectors); the runs are cut into fixed chunks, and
each chunk is one call of the batched C entry point (:mod:`auvcas.campaign.chunks`,
:mod:`auvcas.codegen.batch_lib`), which keeps metrics online instead of 60 001-sample trajectories.
Chunks run on an engine (:mod:`auvcas.campaign.engines`):

* ``threads`` (default, no services): a :class:`~concurrent.futures.ThreadPoolExecutor` of
  ``workers`` threads in this process (ctypes releases the GIL during the C call);
* ``dask``: an existing ``dask.distributed`` cluster (``tcp://HOST:PORT``) or a
  ``LocalCluster`` started for the campaign (``local-dask``).  Each worker receives the C
  sources and the packed arrays (no shared filesystem is assumed) and compiles the library
  into its own cache once.  Trade-offs: the first chunk on each worker pays the compile
  (~1-3 s) and every chunk a task round trip (~ms) plus the transfer of its arrays;
  results are bit-identical to the thread pool only when the workers build the library
  with the same compiler, flags and CPU kind (:data:`auvcas.codegen.compiler.CFLAGS` uses
  ``-march=native``: workers on a different CPU may differ in the last bits); workers need
  auvcas and a C compiler installed.

A run's results depend only on its own inputs, so a campaign gives the same numbers, bit for
bit, whatever the engine and the number of workers.  Diverged runs are data (status
``diverged`` and the time), not exceptions.  With an output folder, every finished chunk is
stored atomically (``DIR/chunks``), so an interrupted campaign (SIGINT/SIGTERM:
:class:`CampaignInterrupted`) keeps its work and ``resume=True`` completes it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvcas.campaign.chunks import ChunkInput, ChunkOutput, SharedInput, run_chunk
from auvcas.campaign.draws import CampaignDraws, DrawLaw, draw_campaign
from auvcas.campaign.draws import drawn_scenario as _drawn_scenario
from auvcas.campaign.engines import (
    KEEP,
    ChunkStore,
    connect,
    run_dask,
    run_threads,
    stop_on_signals,
)
from auvcas.campaign.metrics import RUN_METRICS, segments
from auvcas.codegen import mission_lib as c_backend
from auvcas.core._io import check_output_folder, dumps, output_lock
from auvcas.core.errors import AuvcasError
from auvcas.core.names import (
    CAMPAIGN_CONTROLLERS,
    DEFAULT_DT,
    MAX_RUNS,
    MAX_WORKERS,
    ControllerName,
    RunStatus,
)
from auvcas.model.presets import PRESETS
from auvcas.model.vehicle import Vehicle
from auvcas.sim.closed_loop import (
    DIVERGED_LIMIT,
    build_closed_loop,
    check_structure,
    plant_parameters,
    plant_structure,
    prepare_run,
)
from auvcas.sim.controllers import make_controller
from auvcas.sim.scenarios import Scenario, resolve_gain, scenario

__all__ = [
    "CHUNK_SIZE",
    "CONTROLLERS",
    "MAX_RUNS",
    "MAX_WORKERS",
    "CampaignInterrupted",
    "CampaignPlan",
    "CampaignResult",
    "CampaignSpec",
    "ChunkOutput",
    "base_scenario",
    "campaign_digest",
    "connect",
    "plan_campaign",
    "run_campaign",
    "run_chunk",
    "stop_on_signals",
]

#: Runs per chunk (one C call, one stored file): fixed, so that stored chunks of an
#: interrupted campaign fit any number of workers.
CHUNK_SIZE = 50


#: Controllers a campaign can run.
CONTROLLERS: tuple[str, ...] = CAMPAIGN_CONTROLLERS


@dataclass(frozen=True)
class CampaignSpec:
    """What a campaign runs.

    Attributes
    ----------
    scenario : str
        Base scenario (``nominal``, ``perturbed``, ``uncertain``).
    runs : int
        Number of missions, > 0.
    seed : int
        Campaign seed, >= 0 (:func:`auvcas.campaign.draws.run_seeds`).
    controller : str
        ``hinf`` (fixed gain: ``gain`` or :func:`auvcas.sim.scenarios.resolve_gain`) or
        ``foftsmc``.
    vehicle : Vehicle
        Preset the coefficients are sampled around (and the controller's model).
    spread : float
        Relative half-width of the coefficient factors, in (0, 0.9].
    dt : float
        RK4 step [s].
    duration : float or None
        Mission length [s] (None: the scenario's, 600).
    gain : tuple of 3 floats or None
        H-inf gain (None: the scenario's LMI gain).
    envelope_step_s : float
        Sampling interval of the stored depth of every run (the envelope) [s].
    design_point : {None, "trim"}
        Where the H-inf law regulates (:attr:`auvcas.sim.scenarios.Scenario.design_point`):
        None, the origin (the paper's law), or the preset's level-flight trim.
    """

    scenario: str
    runs: int
    seed: int
    controller: str = "hinf"
    vehicle: Vehicle | None = None
    spread: float = 0.2
    dt: float = DEFAULT_DT
    duration: float | None = None
    gain: tuple[float, float, float] | None = None
    envelope_step_s: float = 1.0
    design_point: str | None = None

    def __post_init__(self) -> None:
        if (isinstance(self.runs, bool) or not isinstance(self.runs, int)
                or not 0 < self.runs <= MAX_RUNS):  # fmt: skip
            raise ValueError(f"runs must be a whole number in [1, {MAX_RUNS}], got {self.runs!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be a whole number >= 0, got {self.seed!r}")
        if self.controller not in CONTROLLERS:
            raise ValueError(
                f"controller must be one of {', '.join(CONTROLLERS)}, got {self.controller!r}"
            )
        DrawLaw(self.spread)  # validates
        if self.gain is not None:
            if self.controller != ControllerName.HINF:
                raise ValueError("a gain applies to controller 'hinf' only")
            object.__setattr__(self, "gain", tuple(float(v) for v in self.gain))

    def to_dict(self) -> dict[str, Any]:
        """JSON form (the vehicle as all its fields), the identity checked by ``--resume``."""
        d = dataclasses.asdict(self)
        d["vehicle"] = None if self.vehicle is None else dataclasses.asdict(self.vehicle)
        return d


class CampaignInterrupted(AuvcasError):
    """A campaign stopped by SIGINT/SIGTERM; finished chunks are kept in its folder.

    Attributes
    ----------
    done, total : int
        Finished and total chunks.
    """

    def __init__(self, done: int, total: int, folder: Path | None) -> None:
        where = f"; rerun with --resume --out {folder}" if folder else " (no --out: not kept)"
        super().__init__(f"interrupted: {done} of {total} chunks finished{where}")
        self.done, self.total = done, total


@dataclass(frozen=True)
class CampaignPlan:
    """A campaign ready to run: the base scenario, its draws and the packed chunks.

    Attributes
    ----------
    spec : CampaignSpec
    base : Scenario
        Undrawn base scenario (with the gain fixed); its run is the nominal one.
    controller_name : str
    draws : CampaignDraws
    duration, dt : float
    n_chunks : int
    t_env : numpy.ndarray
        Times of the stored depth samples [s].
    draw_s : float
        Wall time of the draws [s] (part of a campaign's ``wall_s``).
    """

    spec: CampaignSpec
    base: Scenario
    controller: Any
    draws: CampaignDraws
    duration: float
    dt: float
    n_chunks: int
    t_env: np.ndarray
    draw_s: float
    _common: SharedInput = field(repr=False)
    _ctx: Any = field(repr=False)
    _structure: tuple[bool, ...] = field(repr=False)

    def scenario_of(self, i: int) -> Scenario:
        """The drawn scenario of run ``i`` (what a replay simulates)."""
        return _drawn_scenario(self.base, self.draws.row(i))

    def span(self, c: int) -> tuple[int, int]:
        """Runs ``start .. stop - 1`` of chunk ``c``."""
        start = c * CHUNK_SIZE
        return start, min(start + CHUNK_SIZE, self.spec.runs)

    def chunk(self, c: int) -> ChunkInput:
        """Packed inputs of chunk ``c`` (runs ``c * CHUNK_SIZE ...``)."""
        start = c * CHUNK_SIZE
        stop = min(start + CHUNK_SIZE, self.spec.runs)
        X0, pp = [], []
        for i in range(start, stop):
            sc = self.scenario_of(i)
            x0 = np.asarray(sc.x0, dtype=float)
            xc0 = np.asarray(self.controller.initial_state(x0, self._ctx), dtype=float)
            X0.append(np.concatenate([x0, xc0.reshape(-1)]))
            pp.append(plant_parameters(sc))
        pc = np.asarray(self.controller.parameters(self._ctx), dtype=float).reshape(-1)
        check_structure(self._structure, np.array(pp))  # the library drops the base's zeros
        R = stop - start
        limit = np.full(R, self.base.controller_vehicle.stern_limit)
        return ChunkInput(c, start, np.array(X0), np.tile(pc, (R, 1)), np.array(pp), limit)

    def nominal_chunk(self) -> ChunkInput:
        """The base scenario as a one-run chunk (index -1)."""
        cl = build_closed_loop(self.base, self.controller)
        return ChunkInput(-1, -1, cl.X0[None], cl.pc[None], cl.pp[None],
                      np.array([self.base.controller_vehicle.stern_limit]))  # fmt: skip


def base_scenario(spec: CampaignSpec) -> Scenario:
    """The campaign's base scenario (no draws), with the H-inf gain resolved once."""

    vehicle = spec.vehicle if spec.vehicle is not None else PRESETS["paper"]()
    overrides: dict[str, Any] = {
        "vehicle": vehicle, "surge": vehicle.nominal_speed, "design_point": spec.design_point,
    }  # fmt: skip
    if spec.duration is not None:
        overrides["duration"] = spec.duration
    sc = scenario(spec.scenario, **overrides)
    if spec.controller == ControllerName.HINF:
        gain = spec.gain if spec.gain is not None else resolve_gain(sc)
        sc = dataclasses.replace(sc, gain=np.asarray(gain, dtype=float))
    return sc


def plan_campaign(spec: CampaignSpec) -> CampaignPlan:
    """Draw the runs and prepare the chunks of ``spec`` (no mission runs yet).

    Raises
    ------
    ValueError
        Bad dt/duration.
    auvcas.SynthesisError
        No gain given and the LMI layer fails.
    """
    base = base_scenario(spec)
    hinf = spec.controller == ControllerName.HINF
    controller = make_controller(spec.controller, base, gain=base.gain if hinf else None)
    run = prepare_run(base, controller, dt=spec.dt, duration=float(base.duration))
    cl, grid, Us, dt, duration = run.loop, run.grid, np.asarray(run.speeds), run.dt, run.duration
    files = c_backend.closed_loop_sources(cl.step, cl.output, DIVERGED_LIMIT, cl.signals)
    decim = max(1, round(spec.envelope_step_s / dt))
    common = SharedInput(
        files=files, t=np.asarray(grid.t), dt=np.asarray(grid.dt),
        z_ref=np.asarray(grid.z_ref), U=Us, segments=segments(np.asarray(grid.t), base.depth_steps),
        depth_steps=base.depth_steps, decim=decim,
    )  # fmt: skip
    t0 = time.perf_counter()
    draws = draw_campaign(spec.runs, spec.seed, DrawLaw(spec.spread))
    draw_s = time.perf_counter() - t0
    return CampaignPlan(
        spec=spec, base=base, controller=controller, draws=draws, duration=duration, dt=dt,
        n_chunks=-(-spec.runs // CHUNK_SIZE), t_env=np.asarray(grid.t)[::decim].copy(),
        draw_s=draw_s, _common=common, _ctx=cl.ctx, _structure=plant_structure(cl.pp),
    )  # fmt: skip


@dataclass(frozen=True)
class CampaignResult:
    """A finished campaign.

    Attributes
    ----------
    plan : CampaignPlan
    metrics : numpy.ndarray, shape (runs, len(RUN_METRICS))
        Per-run metrics, columns :data:`auvcas.campaign.metrics.RUN_METRICS`.
    status : numpy.ndarray of str, shape (runs,)
    z_env : numpy.ndarray, shape (runs, len(plan.t_env))
        Depth of every run every ``envelope_step_s`` [m].
    nominal : ChunkOutput
        The unsampled run.
    wall_s : float
        Wall time of the draws, the packing, the runs (a first compile included) and the
        statistics [s]; the gain design, the code generation and the output files are not
        included.
    engine : str
        ``threads`` or ``dask``.
    workers : int
    resumed_chunks : int
        Chunks loaded from a previous, interrupted run (each re-checked).
    rerun_chunks : tuple of int
        Stored chunks that failed their checks (another campaign's or another chunk's,
        truncated, changed) and were run again.
    """

    plan: CampaignPlan
    metrics: np.ndarray
    status: np.ndarray
    z_env: np.ndarray
    nominal: ChunkOutput
    wall_s: float
    engine: str
    workers: int
    resumed_chunks: int = 0
    rerun_chunks: tuple[int, ...] = ()

    @property
    def runs_per_s(self) -> float:
        """Missions per second of wall time."""
        return self.plan.spec.runs / self.wall_s if self.wall_s > 0 else float("inf")

    def column(self, name: str) -> np.ndarray:
        """One metric of every run (:data:`RUN_METRICS`)."""
        return self.metrics[:, RUN_METRICS.index(name)]

    def summary(self) -> dict[str, Any]:
        """``summary.json``: p5/p50/p95/max per metric over the runs where it is defined
        (settling: settled runs; all: runs that did not diverge), counts, timing, engine."""
        stats: dict[str, Any] = {}
        for j, name in enumerate(RUN_METRICS):
            col = self.metrics[:, j]
            col = col[np.isfinite(col)]
            if col.size == 0:
                stats[name] = {"n": 0, "p5": None, "p50": None, "p95": None, "max": None}
                continue
            p5, p50, p95 = np.percentile(col, [5, 50, 95])
            stats[name] = {"n": int(col.size), "p5": p5, "p50": p50, "p95": p95,
                           "max": float(col.max())}  # fmt: skip
        counts = {str(s): int(np.sum(self.status == str(s))) for s in RunStatus}
        spec = self.plan.spec
        return {
            "scenario": spec.scenario,
            "controller": spec.controller,
            "vehicle": self.plan.base.vehicle.name,
            "gain": None if self.plan.base.gain is None else list(self.plan.base.gain),
            "runs": spec.runs,
            "seed": spec.seed,
            "spread": spec.spread,
            "dt": self.plan.dt,
            "duration": self.plan.duration,
            "metrics": stats,
            "status_counts": counts,
            "unsettled": counts[str(RunStatus.NOT_SETTLED)],
            "limit_cycle": counts[str(RunStatus.LIMIT_CYCLE)],
            "unbounded": counts[str(RunStatus.UNBOUNDED)],
            "diverged": counts[str(RunStatus.DIVERGED)],
            "nominal": dict(zip(RUN_METRICS, self.nominal.metrics[0].tolist(), strict=True)),
            "wall_s": self.wall_s,
            "runs_per_s": self.runs_per_s,
            "engine": self.engine,
            "workers": self.workers,
            "resumed_chunks": self.resumed_chunks,
        }


def run_campaign(
    spec: CampaignSpec | CampaignPlan,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    client: Any = None,
    out: Path | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    stop: threading.Event | None = None,
    max_chunks: int | None = None,
    notify: Callable[[str], None] | None = None,
) -> CampaignResult:
    """Run a campaign on the thread pool (default) or on Dask.

    Parameters
    ----------
    spec : CampaignSpec or CampaignPlan
    workers : int
        Threads (or LocalCluster worker processes), >= 1.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of an existing Dask scheduler, or ``local-dask``.
    client : dask.distributed.Client, optional
        An open client to use instead of ``scheduler``.
    out : path, optional
        Folder for the finished chunks (``out/chunks``), so that an interrupted campaign
        can be resumed.
    resume : bool
        Load the chunks already in ``out`` and run only the missing ones.
    progress : callable, optional
        ``progress(runs_done, runs_total)`` after each chunk.
    stop : threading.Event, optional
        When set, no new chunk is started; :class:`CampaignInterrupted` is raised once the
        running ones are kept.
    max_chunks : int, optional
        Run at most this many new chunks, then stop as if interrupted (tests).
    notify : callable, optional
        ``notify(line)`` once per stored chunk that fails its checks on ``resume`` and is
        run again (default: one line on stderr).

    Raises
    ------
    CampaignInterrupted
        Stopped before every chunk finished.
    ValueError
        Bad workers, an unreachable scheduler, or ``resume`` on a different campaign.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise ValueError(f"workers must be a whole number in [1, {MAX_WORKERS}], got {workers!r}")
    plan = spec if isinstance(spec, CampaignPlan) else plan_campaign(spec)
    t0 = time.perf_counter() - plan.draw_s
    spec = plan.spec
    with contextlib.ExitStack() as stack:
        store = None
        results: dict[int, ChunkOutput] = {}
        rerun: dict[int, str] = {}
        if out is not None:
            check_output_folder(out, KEEP)
            stack.enter_context(output_lock(out))
            store = stack.enter_context(ChunkStore(Path(out), dumps(spec.to_dict()), resume))
            if resume:
                spans = [plan.span(c) for c in range(plan.n_chunks)]
                results, rerun = store.load(spans, plan.t_env.size, len(RUN_METRICS))
                for c, why in rerun.items():
                    first, last = spans[c][0], spans[c][1] - 1
                    (notify or _warn)(f"chunk {c} (runs {first}-{last}) is rerun: {why}")
        resumed = len(results)
        engine, workers, nominal = _run_chunks(
            plan, store, results, workers, scheduler, client, progress, stop, max_chunks
        )
    if len(results) < plan.n_chunks:
        raise CampaignInterrupted(len(results), plan.n_chunks, None if out is None else Path(out))
    ordered = [results[c] for c in range(plan.n_chunks)]
    return CampaignResult(
        plan=plan,
        metrics=np.concatenate([r.metrics for r in ordered]),
        status=np.concatenate([r.status for r in ordered]),
        z_env=np.concatenate([r.z for r in ordered]),
        nominal=nominal,
        wall_s=time.perf_counter() - t0,
        engine=engine,
        workers=workers,
        resumed_chunks=resumed,
        rerun_chunks=tuple(sorted(rerun)),
    )


def _warn(msg: str) -> None:
    import sys

    print(f"auvcas montecarlo: {msg}", file=sys.stderr, flush=True)


def _run_chunks(plan, store, results, workers, scheduler, client, progress, stop, max_chunks):
    """Run the chunks missing from ``results`` (filled in place, and stored); returns
    ``(engine, workers, nominal chunk)``."""
    spec = plan.spec
    todo = [c for c in range(plan.n_chunks) if c not in results]
    if max_chunks is not None:
        todo = todo[:max_chunks]
    lock = threading.Lock()

    def on_done(ch: ChunkOutput) -> None:
        with lock:
            results[ch.index] = ch
            if store is not None:
                store.save(ch)
            if progress is not None:
                progress(sum(len(r.status) for r in results.values()), spec.runs)

    if progress is not None and results:
        progress(sum(len(r.status) for r in results.values()), spec.runs)
    chunks = (plan.chunk(c) for c in todo)
    engine, cluster, own = "threads", None, False
    if client is None and scheduler is not None:
        client, cluster = connect(scheduler, workers)
        own = True
    try:
        if client is not None:
            engine = "dask"
            workers = len(client.scheduler_info().get("workers", {})) or workers
            run_dask(plan._common, chunks, client, on_done, stop)
        else:
            run_threads(plan._common, chunks, workers, on_done, stop)
        nominal = run_chunk(plan._common, plan.nominal_chunk())
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
    return engine, workers, nominal


def campaign_digest(res: CampaignResult) -> str:
    """sha256 of a campaign's per-run numbers (metrics, statuses, depth envelope)."""
    h = hashlib.sha256()
    for a in (res.metrics, res.z_env):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(json.dumps(res.status.tolist()).encode())
    return h.hexdigest()
