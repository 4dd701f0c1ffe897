"""Output files of a Monte Carlo campaign, and the replay of one of its runs.

:func:`write_campaign` writes a folder as one set, swapped in whole with ``summary.json``
and ``manifest.json`` in it (a folder with them is complete):

* ``runs.csv``: one row per run: index, per-run seed, every drawn value
  (:data:`auvcas.campaign.draws.DRAW_NAMES`), status and metrics
  (:data:`auvcas.campaign.metrics.RUN_METRICS`);
* ``histograms.png``: the distribution of the main metrics over the runs;
* ``envelope.png``: depth min/max band and p5-p95 band over the runs, nominal run on top;
* ``worst/<case>.json``: replay files of the worst runs by settling time
  (``settling.json``, an unsettled run first), by max depth error
  (``max_depth_error.json``) and of the first diverged run (``diverged.json``);
* ``summary.json``: :meth:`auvcas.campaign.montecarlo.CampaignResult.summary`.

:func:`replay` re-runs a replay file with full trajectories on the ``c`` backend
(``auvcas simulate --replay``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from auvcas.campaign.draws import DRAW_NAMES, drawn_scenario
from auvcas.campaign.engines import KEEP
from auvcas.campaign.metrics import RUN_METRICS, result_metrics
from auvcas.campaign.montecarlo import CampaignResult, CampaignSpec, base_scenario
from auvcas.core._io import atomic_folder, dumps, load_json_file
from auvcas.core.errors import SimulationError
from auvcas.core.names import RunStatus
from auvcas.model.vehicle import Vehicle
from auvcas.sim.closed_loop import DivergenceError
from auvcas.sim.controllers import make_controller
from auvcas.sim.metrics import run_status
from auvcas.sim.plotting import save_figure
from auvcas.sim.simulation import SimulationResult, simulate

__all__ = ["HISTOGRAM_METRICS", "Replay", "load_replay", "replay", "write_campaign"]

#: Metrics drawn in ``histograms.png``.
HISTOGRAM_METRICS: tuple[str, ...] = (
    "settling_time_s", "overshoot_pct", "sse_pct", "max_depth_error_m", "saturated_time_s",
    "iae", "energy", "total_variation",
)  # fmt: skip

_UNITS = {
    "settling_time_s": "settling time [s]", "overshoot_pct": "overshoot [%]",
    "sse_pct": "steady-state error [%]", "max_depth_error_m": "max |z - z_ref| [m]",
    "saturated_time_s": "saturated time [s]", "iae": "IAE [m s]",
    "energy": "energy [rad^2 s]", "total_variation": "total variation [rad]",
}  # fmt: skip


def _fmt(v: Any) -> str:
    if isinstance(v, float | np.floating):
        return repr(float(v))
    return str(v)


def runs_csv(res: CampaignResult) -> str:
    """The text of ``runs.csv`` (floats as shortest round-trip ``repr``)."""
    cols = ["index", "seed", *DRAW_NAMES, "status", *RUN_METRICS]
    lines = [",".join(cols)]
    draws = res.plan.draws
    for i in range(res.plan.spec.runs):
        row = [str(i), str(int(draws.seeds[i]))]
        row += [_fmt(v) for v in draws.values[i]]
        row.append(str(res.status[i]))
        row += [_fmt(v) for v in res.metrics[i]]
        lines.append(",".join(row))
    return "\n".join(lines) + "\n"


def worst_cases(res: CampaignResult) -> dict[str, int]:
    """Index of the worst run per case: ``settling`` (unsettled first, then the longest),
    ``max_depth_error`` and ``diverged`` (the first); a case without a run is absent."""
    out: dict[str, int] = {}
    alive = res.status != str(RunStatus.DIVERGED)
    if alive.any():
        idx = np.flatnonzero(alive)
        st = res.column("settling_time_s")[idx]
        out["settling"] = int(idx[np.argmax(np.where(np.isnan(st), np.inf, st))])
        out["max_depth_error"] = int(idx[np.argmax(res.column("max_depth_error_m")[idx])])
    if (~alive).any():
        out["diverged"] = int(np.flatnonzero(~alive)[0])
    return out


def replay_record(res: CampaignResult, i: int, worst: str) -> dict[str, Any]:
    """The replay file of run ``i``, the worst by metric ``worst``: the campaign, the run's
    draws and its batch metrics."""
    plan = res.plan
    spec = dataclasses.replace(plan.spec, gain=None if plan.base.gain is None
                               else tuple(float(k) for k in plan.base.gain))  # fmt: skip
    return {
        "case": worst,
        "campaign": spec.to_dict(),
        "index": i,
        "seed": int(plan.draws.seeds[i]),
        "sample": plan.draws.row(i),
        "status": str(res.status[i]),
        "metrics": dict(zip(RUN_METRICS, (float(v) for v in res.metrics[i]), strict=True)),
    }


def _histograms(res: CampaignResult, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(14, 6), layout="constrained")
    for ax, name in zip(axes.ravel(), HISTOGRAM_METRICS, strict=True):
        col = res.column(name)
        col = col[np.isfinite(col)]
        if col.size:
            ax.hist(col, bins=min(40, max(5, col.size // 10)), color="tab:blue", alpha=0.8)
            ax.axvline(res.nominal.metrics[0, RUN_METRICS.index(name)], color="k", ls="--",
                       lw=1, label="nominal")  # fmt: skip
        ax.set_xlabel(_UNITS[name])
        ax.grid(True, alpha=0.3)
    axes[0, 0].set_ylabel("runs")
    axes[1, 0].set_ylabel("runs")
    spec = res.plan.spec
    fig.suptitle(f"{spec.runs} runs, {spec.scenario}, {spec.controller}, spread "
                 f"{spec.spread:g}, seed {spec.seed}")  # fmt: skip
    save_figure(fig, path, close=True)


def _envelope(res: CampaignResult, path: Path) -> None:
    import matplotlib.pyplot as plt

    t = res.plan.t_env
    z = res.z_env[res.status != str(RunStatus.DIVERGED)]
    fig, ax = plt.subplots(figsize=(10, 4.5), layout="constrained")
    if z.shape[0]:
        ax.fill_between(t, z.min(axis=0), z.max(axis=0), color="tab:blue", alpha=0.2,
                        lw=0, label="min-max")  # fmt: skip
        p5, p95 = np.percentile(z, [5, 95], axis=0)
        ax.fill_between(t, p5, p95, color="tab:blue", alpha=0.45, lw=0, label="p5-p95")
    ax.plot(t, res.nominal.z[0], "k", lw=1.2, label="nominal")
    zr = res.plan.base.depth_steps.at(t + 1e-6 * res.plan.dt)
    ax.plot(t, zr, "k--", lw=0.8, label="command z_D")
    ax.invert_yaxis()
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("depth z [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    ax.set_title(f"depth envelope over {z.shape[0]} runs that did not diverge")
    save_figure(fig, path, close=True)


def write_campaign(res: CampaignResult, out: str | Path, *, figures: bool = True) -> Path:
    """Write a campaign's files into ``out`` as one set (see the module docstring).

    The set is written into a temporary sibling folder and swapped in whole
    (:class:`auvcas.core._io.atomic_folder`, under the folder's lock): a kill at any point
    leaves the earlier set, never a new ``runs.csv`` beside an old ``summary.json``.  The
    stored chunks (``chunks/``) are carried over; files a user added to ``out`` make it
    refuse, naming them.  Returns ``out``.
    """
    with atomic_folder(out, KEEP) as tmp:
        (tmp / "worst").mkdir()
        (tmp / "runs.csv").write_text(runs_csv(res), encoding="utf-8")
        for case, i in worst_cases(res).items():
            (tmp / "worst" / f"{case}.json").write_text(dumps(replay_record(res, i, case)),
                                                      encoding="utf-8")  # fmt: skip
        if figures:
            _histograms(res, tmp / "histograms.png")
            _envelope(res, tmp / "envelope.png")
        (tmp / "summary.json").write_text(dumps(res.summary()), encoding="utf-8")
    return Path(out)


# ----------------------------------------------------------------------------- replay


@dataclass(frozen=True)
class Replay:
    """One campaign run re-simulated with full trajectories.

    Attributes
    ----------
    case : str
    index : int
    result : SimulationResult or None
        None if the run diverged (``diverged_at_s`` then says when).
    metrics : dict
        :data:`RUN_METRICS` of the re-run.
    batch_metrics : dict
        The metrics the campaign stored.
    max_abs_diff : float
        Largest ``|metrics - batch_metrics|`` over the finite entries (NaN on both sides
        count as equal).
    status : str
    """

    case: str
    index: int
    result: SimulationResult | None
    metrics: dict[str, float]
    batch_metrics: dict[str, float]
    max_abs_diff: float
    status: str


#: Largest replay file read [bytes] (one is ~3 kB).
MAX_REPLAY_BYTES = 1 << 20


def _metric(where: str, value: Any) -> float:
    if value is None:
        return float("nan")  # a non-finite metric is written as null
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{where} must be a number or null, got {type(value).__name__}")
    return float(value)


def load_replay(path: str | Path) -> tuple[dict[str, Any], CampaignSpec]:
    """Read a replay file; returns the record and its campaign.

    The file must be a regular file of at most :data:`MAX_REPLAY_BYTES` and carry every
    field: the campaign, the run's index and draws, and each of :data:`RUN_METRICS`
    (a number, or null for a non-finite one).

    Raises
    ------
    ValueError
        Missing, unreadable or oversized file, or not a replay file (one line).
    """
    p = Path(path)
    rec = load_json_file(p, "replay", MAX_REPLAY_BYTES)
    try:
        if not isinstance(rec, dict):
            raise TypeError("expected a JSON object")
        camp = dict(rec["campaign"])
        veh = camp.pop("vehicle")
        if veh is not None:
            veh = dict(veh)
            veh["speed_range"] = tuple(veh["speed_range"])
            camp["vehicle"] = Vehicle(**veh)
        if camp.get("gain") is not None:
            camp["gain"] = tuple(camp["gain"])
        spec = CampaignSpec(**camp)
        rec["sample"] = {k: float(rec["sample"][k]) for k in DRAW_NAMES}
        index = rec["index"]
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < spec.runs:
            raise ValueError(f"index must be a run of the campaign, got {index!r}")
        metrics = rec["metrics"]
        if not isinstance(metrics, dict):
            raise TypeError("metrics must be an object")
        missing = [k for k in RUN_METRICS if k not in metrics]
        if missing:
            raise KeyError(f"metrics lack {', '.join(missing)}")
        rec["metrics"] = {k: _metric(f"metrics.{k}", metrics[k]) for k in RUN_METRICS}
    except (KeyError, TypeError, ValueError, OverflowError) as exc:
        msg = " ".join(str(exc).split())[:200]
        why = f"{type(exc).__name__}: {msg}"
        raise ValueError(f"{p} is not an auvcas replay file ({why})") from None
    return rec, spec


def _diff(a: float, b: float) -> float:
    """``|a - b|``; 0 if both are NaN, inf if only one is."""
    if np.isnan(a) and np.isnan(b):
        return 0.0
    return abs(a - b) if np.isfinite(a) and np.isfinite(b) else float("inf")


def replay(path: str | Path) -> Replay:
    """Re-run a replay file (``worst/<case>.json``) on the ``c`` backend.

    The metrics equal the campaign's to ~1e-12 (same compiled step; the sums differ only in
    their order).
    """
    rec, spec = load_replay(path)
    base = base_scenario(spec)
    sc = drawn_scenario(base, rec["sample"])
    controller = make_controller(spec.controller, sc, gain=spec.gain)
    limit = sc.controller_vehicle.stern_limit
    nan = float("nan")
    try:
        res: SimulationResult | None = simulate(sc, controller, backend="c", dt=spec.dt)
        metrics = result_metrics(res, limit)

        status = str(run_status(res)[0])
    except DivergenceError as exc:
        res, status = None, str(RunStatus.DIVERGED)
        metrics = {k: nan for k in RUN_METRICS} | {"diverged_at_s": exc.time}
    except SimulationError:
        raise
    batch = dict(rec["metrics"])
    diffs = [_diff(metrics[k], batch[k]) for k in RUN_METRICS]
    return Replay(
        case=str(rec.get("case", "")),
        index=int(rec["index"]),
        result=res,
        metrics=metrics,
        batch_metrics=batch,
        max_abs_diff=float(max(diffs, default=0.0)),
        status=status,
    )
