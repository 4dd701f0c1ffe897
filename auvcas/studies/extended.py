"""The extended study: the paper's controllers with a real servo, ZOH, noise and faults.

For each realism variant of :data:`auvcas.sim.sampled.REALISM_PRESETS` (plus the ideal loop
as the baseline) and each controller (H-inf, FOFTSMC, the PID and LQR/LQI baselines) it
runs the nominal 600-s mission and measures: run status (a lost loop is reported as such),
worst settling time (2 % band), the largest steady tracking error ``max |z - z_ref|`` over
the last :data:`TAIL` seconds of each depth step, the time the command spends on the stern limit,
and the fin travel ``sum |delta_(k+1) - delta_k|`` of the fin angle.  It writes
``extended.csv``, ``extended.md`` (the table and, per variant, which controller degrades
least) and ``extended_<variant>.png`` (depth of every controller) into the output folder.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from auvcas.core._io import atomic_write_text
from auvcas.core.errors import SimulationError
from auvcas.core.names import MISSION_DURATION, RunStatus
from auvcas.sim.controllers import make_controller
from auvcas.sim.metrics import run_status
from auvcas.sim.plotting import save_figure
from auvcas.sim.sampled import REALISM_PRESETS, Realism, simulate_realistic
from auvcas.sim.scenarios import scenario

__all__ = [
    "CONTROLLERS",
    "TAIL",
    "TRACKING_BOUND_M",
    "ExtendedRow",
    "run_extended",
    "write_extended",
]

#: Controllers of the study.
CONTROLLERS: tuple[str, ...] = ("hinf", "foftsmc", "pid", "lqr")
#: Length of the end of each depth step over which the steady tracking error is taken [s].
TAIL = 50.0
#: A run "kept tracking" when its steady tracking error (over the last TAIL s of every step)
#: is at most this [m]: a quarter of the mission's smallest depth step (2 m), i.e. well
#: outside the 2 % settling band but still on the commanded depth.  Only such runs are
#: ranked in "degrades least".
TRACKING_BOUND_M = 0.5
#: Variants: the ideal loop, then the named realism presets.
VARIANTS: dict[str, Realism] = {"ideal": Realism(), **REALISM_PRESETS}


@dataclass(frozen=True)
class ExtendedRow:
    """One run of the study (None where the loop was lost and the number has no meaning)."""

    variant: str
    controller: str
    status: str
    reason: str
    settling_s: float | None
    max_tracking_error_m: float | None
    saturated_s: float | None
    fin_travel_rad: float | None


def _row(variant: str, name: str, realism: Realism, duration: float) -> tuple[ExtendedRow, object]:
    sc = scenario("nominal", duration=duration)
    ctrl = make_controller(name, sc)
    try:
        # rk4 (the CasADi VM) rather than c: the same numbers on every machine.  The noisy
        # FOFTSMC run chatters and is round-off sensitive: on c (-march=native, FMA) its
        # settling time is 183.7 s instead of 171.4 s (measured once, on one x86-64 machine).
        res = simulate_realistic(sc, ctrl, realism, backend="rk4")
    except SimulationError as exc:
        return ExtendedRow(variant, name, str(RunStatus.DIVERGED), str(exc), None, None, None,
                           None), None  # fmt: skip
    status, why, m = run_status(res)
    cmd = res.delta if res.delta_cmd is None else res.delta_cmd
    limit = sc.vehicle.stern_limit
    sat = float(np.sum(res.dt * (np.abs(cmd[:-1]) >= limit * (1 - 1e-12))))
    travel = float(np.sum(np.abs(np.diff(res.delta))))
    err = None
    if m is not None:
        errs = []
        for step in m.steps:
            sel = (res.t >= step.end - TAIL) & (res.t < step.end)
            errs.append(float(np.max(np.abs(res.z[sel] - res.z_ref[sel]))))
        err = max(errs)
    settle = None if m is None else m.worst_settling_time_s
    return ExtendedRow(variant, name, str(status), why, settle, err, sat, travel), res


def run_extended(
    duration: float = MISSION_DURATION,
    variants: dict[str, Realism] | None = None,
    controllers: tuple[str, ...] = CONTROLLERS,
    progress: Callable[[str], None] | None = None,
) -> tuple[list[ExtendedRow], dict]:
    """Run the study; returns the rows and ``{(variant, controller): result or None}``."""
    variants = VARIANTS if variants is None else variants
    rows, results = [], {}
    for v, realism in variants.items():
        for c in controllers:
            row, res = _row(v, c, realism, duration)
            rows.append(row)
            results[(v, c)] = res
            if progress is not None:
                progress(f"extended {v} / {c}: {row.status}")
    return rows, results


def _fmt(x: float | None, spec: str, missing: str = "lost") -> str:
    return missing if x is None else format(x, spec)


def _settle(r: ExtendedRow | None) -> str:
    if r is None:
        return "n/a"
    return _fmt(r.settling_s, ".1f", "not settled" if _ok(r) else "lost")


def _ok(r: ExtendedRow) -> bool:
    """The loop was kept (the run stayed bounded), whether or not it settled."""
    return r.status in (RunStatus.SETTLED, RunStatus.NOT_SETTLED, RunStatus.LIMIT_CYCLE)


def _tracking(r: ExtendedRow) -> bool:
    """The run kept the loop and tracked within :data:`TRACKING_BOUND_M`."""
    return (
        _ok(r) and r.max_tracking_error_m is not None and r.max_tracking_error_m <= TRACKING_BOUND_M
    )


def _verdict(rows: list[ExtendedRow], variant: str) -> str:
    """Which controller degrades least in ``variant`` relative to its own ideal run."""
    base = {r.controller: r for r in rows if r.variant == "ideal"}
    here = [r for r in rows if r.variant == variant]
    kept = [r for r in here if _tracking(r)]
    lost = [r.controller for r in here if not _ok(r)]
    astray = [
        f"{r.controller} ({r.max_tracking_error_m:.3g} m)"
        for r in here
        if _ok(r) and not _tracking(r) and r.max_tracking_error_m is not None
    ]
    lost_txt = f" Lost the loop: {', '.join(lost)}." if lost else ""
    lost_txt += (
        f" Kept the loop but not the depth (tracking error > {TRACKING_BOUND_M:g} m): "
        f"{', '.join(astray)}."
        if astray
        else ""
    )
    if not kept:
        return (
            f"- **{variant}**: none degrades least: no controller kept tracking within "
            f"{TRACKING_BOUND_M:g} m.{lost_txt}"
        )

    def score(r: ExtendedRow) -> tuple:
        b = base.get(r.controller)
        ideal = b.max_tracking_error_m if b is not None and b.max_tracking_error_m else 0.0
        d_err = r.max_tracking_error_m - ideal
        return (r.status != RunStatus.SETTLED, d_err, r.fin_travel_rad)

    best = min(kept, key=score)
    b = base.get(best.controller)
    parts = [
        f"settling {_settle(best)} (ideal {_settle(b)}) [s]",
        f"max tracking error {best.max_tracking_error_m:.3g} m",
        f"saturated {best.saturated_s:.1f} s",
        f"fin travel {best.fin_travel_rad:.3g} rad",
    ]
    return (
        f"- **{variant}**: {best.controller} degrades least (status {best.status}; "
        + ", ".join(parts)
        + f").{lost_txt}"
    )


def write_extended(
    rows: list[ExtendedRow], results: dict, out: Path, variants: dict[str, Realism] | None = None
) -> list[Path]:
    """Write ``extended.csv``, ``extended.md`` and one figure per variant into ``out``."""
    variants = VARIANTS if variants is None else variants
    out = Path(out)
    files = []
    head = list(asdict(rows[0]))
    csv = [",".join(head)]
    for r in rows:
        vals = asdict(r).values()
        csv.append(",".join("" if v is None else str(v).replace(",", ";") for v in vals))
    files.append(atomic_write_text(out / "extended.csv", "\n".join(csv) + "\n"))
    md = [
        "# Extended study: servo, sampled-data control, noise and faults",
        "",
        "Nominal mission (2, 8, 6 m at 0, 200, 400 s), rk4 plant at dt = 0.01 s. Variants:",
        "",
    ]
    md += [f"- `{name}`: {real.describe()}" for name, real in variants.items()]
    noisy = {name: real.sensors for name, real in variants.items() if real.sensors is not None}
    for name, sensors in noisy.items():
        md += [
            "",
            f"Sensor noise of `{name}` (white, per sample; sources: docs/sensor-noise.md):",
            "",
        ]
        md += [f"- {line}" for line in sensors.describe()]
    md += [
        "",
        f"Tracking error: max |z - z_ref| over the last {TAIL:g} s of each step; saturated "
        "time: the command on the stern limit; fin travel: sum of |fin angle steps|. 'lost' "
        "marks a run that left the envelope or diverged (its numbers would mean nothing); "
        "'not settled': a step's error left its 2 % band during the step's final dwell; "
        "'limit cycle': the fin chattered or sat on its limit there "
        "(docs/paper-reading.md, section 7). "
        f"'Degrades least': among the runs that kept tracking (max tracking error <= "
        f"{TRACKING_BOUND_M:g} m), settled first, then the smallest growth of the tracking "
        "error over the controller's own ideal run, then the least fin travel; none when no "
        "run kept tracking.",
        "",
        "| variant | controller | status | settling [s] | max tracking error [m] | "
        "saturated [s] | fin travel [rad] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        md.append(
            f"| {r.variant} | {r.controller} | {r.status} | {_settle(r)} | "
            f"{_fmt(r.max_tracking_error_m, '.3g')} | {_fmt(r.saturated_s, '.1f')} | "
            f"{_fmt(r.fin_travel_rad, '.3g')} |"
        )
    md += ["", "## Which controller degrades least", ""]
    md += [_verdict(rows, v) for v in variants if v != "ideal"]
    lost = [r for r in rows if not _ok(r)]
    if lost:
        md += ["", "## Lost loops", ""]
        md += [f"- {r.variant} / {r.controller}: {r.status} ({r.reason})" for r in lost]
    files.append(atomic_write_text(out / "extended.md", "\n".join(md) + "\n"))
    files += _figures(results, out, variants)
    return files


def _figures(results: dict, out: Path, variants: dict[str, Realism]) -> list[Path]:
    import matplotlib.pyplot as plt

    paths = []
    for v in variants:
        fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
        ref = None
        for (vv, c), res in results.items():
            if vv != v or res is None:
                continue
            ax.plot(res.t, res.z, label=c, lw=1)
            bx.plot(res.t, res.delta, label=c, lw=0.7)
            ref = res
        if ref is not None:
            ax.plot(ref.t, ref.z_ref, "k--", lw=0.8, label="z_ref")
        ax.set_ylabel("z [m]")
        ax.invert_yaxis()
        ax.set_ylim(12.0, -2.0)  # the mission's depths; a lost loop leaves the frame
        ax.legend(fontsize=7)
        ax.set_title(f"{v}: {variants[v].describe()}", fontsize=8)
        bx.set_ylabel("fin angle [rad]")
        bx.set_xlabel("t [s]")
        paths.append(save_figure(fig, out / f"extended_{v}.png", close=True))
    return paths
