"""The reproduction study on another vehicle: ``auvcas reproduce --vehicle remus100``.

The paper's printed gains belong to its normalised vehicle, so on a real vehicle the study
designs its own: the three scenarios (nominal, perturbed, uncertain) at the vehicle's
nominal speed, with our H-inf design (:func:`auvcas.design.policy.design`), the FOFTSMC
comparison, a classical successive-loop PID autopilot (:mod:`auvcas.control.pid`, Fossen 2021)
and an LQR/LQI depth controller (:mod:`auvcas.control.lqr`) as the baselines practitioners
know.  The disturbance and uncertainty are scaled to the
vehicle (:func:`scaled_uncertainty`), and the report says how.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvcas.control.foftsmc import FOFTSMC
from auvcas.control.hinf import HinfController
from auvcas.control.lqr import LQRDepth
from auvcas.control.pid import PIDAutopilot
from auvcas.core import _io
from auvcas.core._deprecate import renamed_keyword
from auvcas.core.errors import AuvcasError, SimulationError
from auvcas.core.names import DEFAULT_DT, RunStatus, ScenarioName
from auvcas.design.margins import lqi_margins
from auvcas.design.policy import design
from auvcas.model.disturbance import DisturbanceModel, UncertaintyModel
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.vehicle import Vehicle, paper_vehicle
from auvcas.sim.metrics import MissionMetrics, run_status
from auvcas.sim.scenarios import scenario
from auvcas.sim.simulation import SimulationResult, simulate

__all__ = ["StudyRun", "VehicleStudy", "run_vehicle_study", "scaled_uncertainty", "write_study"]


def _wq_norms(v: Vehicle, surge: float) -> tuple[float, float]:
    plant = DivingPlaneModel(v).linearize(surge=surge)
    return float(np.linalg.norm(plant.B)), float(np.linalg.norm(plant.A[:2]))


@renamed_keyword("U", "surge")
def scaled_uncertainty(v: Vehicle, surge: float) -> tuple[DisturbanceModel, UncertaintyModel, dict]:
    """The paper's disturbance and uncertainty, scaled to vehicle ``v`` at design speed
    ``surge`` [m/s] (``U`` below).

    ``D_i`` (accelerations per unit omega) is scaled by the ratio of stern-plane authority
    ``||B(U)|| / ||B_paper(2 m/s)||``, so the disturbance is the same fraction of what the
    fin can oppose; ``N`` (of ``Delta A = M Delta N``) by the ratio of the (w, q) rows of
    A, ``||A(U)|| / ||A_paper(2 m/s)||`` (Frobenius), so the uncertainty is the same
    relative size.  ``W_u`` (an output weight in rad) is kept.

    Returns
    -------
    disturbance, uncertainty, factors
        ``factors = {"D_i": ..., "N": ...}``.
    """
    b, a = _wq_norms(v, surge)
    b0, a0 = _wq_norms(paper_vehicle(), 2.0)
    kd, kn = b / b0, a / a0
    base = DisturbanceModel()
    dist = DisturbanceModel(g1=base.g1 * kd, g2=base.g2 * kd, eps=base.eps * kd, W_u=base.W_u)
    unc = UncertaintyModel(N=UncertaintyModel().N * kn)
    return dist, unc, {"D_i": kd, "N": kn}


@dataclass(frozen=True)
class StudyRun:
    """One mission of the study."""

    scenario: str
    controller: str
    status: str
    message: str
    metrics: MissionMetrics | None
    peak_delta_deg: float | None
    saturated_s: float | None
    result: SimulationResult | None = field(repr=False, compare=False)


@dataclass
class VehicleStudy:
    """Everything the study computed (no files; see :func:`write_study`)."""

    vehicle: Vehicle
    surge: float
    factors: dict[str, float]
    gains: dict[str, list[float]]
    alphas: dict[str, float]
    pid: dict[str, Any]
    runs: list[StudyRun]
    seconds: float
    backend: str
    lqr: dict[str, Any] = field(default_factory=dict)


def _lqr_line(info: dict[str, Any]) -> str:
    """K, the running loop and its margins at the plant input, in one line."""
    if "error" in info or not info:
        return info.get("error", "not designed")
    m = info["margins"]
    return (
        f"K = {[round(k, 4) for k in info['K']]}, running loop "
        f"{'Hurwitz' if info['stable_linear_loop'] else 'NOT Hurwitz'}; at the "
        f"{m['loop_break']}: phase margin {m['phase_margin_deg']:.3g} deg, disk margin "
        f"{m['disk_margin']:.3g}, peak |S| {m['peak_S']:.3g}, peak |T| {m['peak_T']:.3g}"
    )


def _saturated_s(res: SimulationResult, limit: float) -> float:
    return float(np.sum(np.abs(res.delta[:-1]) >= limit * (1 - 1e-9)) * res.dt)


def run_vehicle_study(
    vehicle: Vehicle,
    *,
    surge: float | None = None,
    backend: str = "c",
    dt: float = DEFAULT_DT,
    progress: Callable[[str], None] | None = None,
) -> VehicleStudy:
    """Design and fly H-inf, FOFTSMC, PID and LQR/LQI on ``vehicle`` in the three scenarios.

    Parameters
    ----------
    vehicle : Vehicle
    surge : float, optional
        Speed of the designs and the runs [m/s]; default ``vehicle.nominal_speed``.
    backend, dt
        Simulation backend and step [s].
    progress : callable, optional
        Called with one line per finished stage.
    """
    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    U = vehicle.nominal_speed if surge is None else float(surge)
    dist, unc, factors = scaled_uncertainty(vehicle, U)
    gains, alphas, runs = {}, {}, []
    try:
        pid = PIDAutopilot.tuned(vehicle, U)
        pid_info = {
            "Kp": pid.Kp, "Ki": pid.Ki, "Kd": pid.Kd, "Kpz": pid.Kpz, "Kiz": pid.Kiz,
            "stable_linear_loop": None if pid.design is None else pid.design.stable,
        }  # fmt: skip
    except (AuvcasError, ValueError) as exc:
        pid, pid_info = None, {"error": " ".join(str(exc).split())}
    try:
        lqr = LQRDepth.tuned(vehicle, U)
        assert lqr.design is not None
        lqr_info = {
            "K": lqr.design.K.ravel().tolist(),
            "stable_linear_loop": lqr.design.stable,
            "margins": lqi_margins(lqr.design.A_a, lqr.design.B_a, lqr.design.K).to_dict(),
        }
    except (AuvcasError, ValueError) as exc:
        lqr, lqr_info = None, {"error": " ".join(str(exc).split())}
    for name in ScenarioName:
        kw: dict[str, Any] = {"vehicle": vehicle, "surge": U}
        if vehicle.weight != vehicle.buoyancy or vehicle.x_G != vehicle.x_B:
            kw["design_point"] = "trim"  # the origin is no equilibrium: regulate about trim
        if name != ScenarioName.NOMINAL:
            kw["disturbance"] = dist
        if name == ScenarioName.UNCERTAIN:
            kw["uncertainty"] = unc
        sc = scenario(str(name), **kw)
        controllers: list[tuple[str, Any]] = []
        try:
            res = design(
                str(name), sc.plant,
                **{k: v for k, v in (("disturbance", kw.get("disturbance")),
                                     ("uncertainty", kw.get("uncertainty"))) if v is not None},
            )  # fmt: skip
            K = np.asarray(res.K, float).ravel()
            gains[str(name)], alphas[str(name)] = K.tolist(), float(res.alpha)
            sc = dataclasses.replace(sc, gain=K)
            controllers.append(("hinf", HinfController(K)))
            say(f"designed {name} gain K = {np.round(K, 4).tolist()} (alpha = {res.alpha:.4g})")
        except AuvcasError as exc:
            runs.append(StudyRun(str(name), "hinf", "no design", " ".join(str(exc).split()),
                                 None, None, None, None))  # fmt: skip
        controllers.append(("foftsmc", FOFTSMC()))
        if pid is not None:
            controllers.append(("pid", pid))
        if lqr is not None:
            controllers.append(("lqr", lqr))
        for cname, ctrl in controllers:
            try:
                r = simulate(sc, ctrl, backend=backend, dt=dt)
            except SimulationError as exc:
                runs.append(StudyRun(str(name), cname, str(RunStatus.DIVERGED), str(exc), None,
                                     None, None, None))  # fmt: skip
                continue
            status, why, m = run_status(r)
            peak = float(np.degrees(np.max(np.abs(r.delta))))
            runs.append(StudyRun(str(name), cname, str(status), why, m, peak,
                                 _saturated_s(r, vehicle.stern_limit), r))  # fmt: skip
            say(f"{name:9s} {cname:8s} {status}")
    return VehicleStudy(vehicle=vehicle, surge=U, factors=factors, gains=gains, alphas=alphas,
                        pid=pid_info, lqr=lqr_info, runs=runs,
                        seconds=time.perf_counter() - t0,
                        backend=backend)  # fmt: skip


def _fmt(v: Any, digits: int = 3) -> str:
    return "-" if v is None else f"{v:.{digits}g}"


def table_rows(study: VehicleStudy) -> list[dict[str, Any]]:
    """One row per run: worst step settling [s], overshoot and SSE [% of step size]."""
    rows = []
    for r in study.runs:
        m = r.metrics
        rows.append({
            "scenario": r.scenario, "controller": r.controller, "status": r.status,
            "settling_s": None if m is None else m.worst_settling_time_s,
            "overshoot_pct": None if m is None else max(s.overshoot_pct for s in m.steps),
            "sse_pct": None if m is None else max(s.sse_pct for s in m.steps),
            "peak_delta_deg": r.peak_delta_deg, "saturated_s": r.saturated_s,
            "energy": None if m is None else m.energy, "note": r.message,
        })  # fmt: skip
    return rows


def _markdown(rows: list[dict[str, Any]]) -> str:
    head = ("| scenario | controller | status | settling [s] (worst step) | overshoot [% of step] "
            "| SSE [% of step] | peak abs(delta) [deg] | saturated [s] |")  # fmt: skip
    lines = [head, "|" + "---|" * 8]
    for r in rows:
        lines.append(
            f"| {r['scenario']} | {r['controller']} | {r['status']} | {_fmt(r['settling_s'])} "
            f"| {_fmt(r['overshoot_pct'])} | {_fmt(r['sse_pct'])} | {_fmt(r['peak_delta_deg'])} "
            f"| {_fmt(r['saturated_s'])} |"
        )
    return "\n".join(lines) + "\n"


def write_study(study: VehicleStudy, out: str | Path, *, dpi: int = 110) -> list[Path]:
    """Write ``table.csv``, ``table.md``, ``report.md``, ``results.json`` and one
    ``<scenario>_comparison.png`` per scenario into ``out``, as one atomic set."""
    from auvcas.sim.plotting import plot_comparison, save_figure

    rows = table_rows(study)
    v = study.vehicle
    names: list[str] = []
    with _io.atomic_folder(out) as tmp:
        for name in ScenarioName:
            results = {f"{r.controller}": r.result for r in study.runs
                       if r.scenario == name and r.result is not None}  # fmt: skip
            if results:
                fig = plot_comparison(results, title=f"{v.name}, {name}, U = {study.surge:g} m/s",
                                      stern_limit=v.stern_limit)  # fmt: skip
                save_figure(fig, tmp / f"{name}_comparison.png", dpi=dpi, close=True)
                names.append(f"{name}_comparison.png")
        import csv
        import io

        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else ["scenario"])
        w.writeheader()
        w.writerows(rows)
        files = {
            "table.csv": buf.getvalue(),
            "table.md": _markdown(rows),
            "report.md": _report(study, rows, names),
            "results.json": _io.dumps({
                "vehicle": dataclasses.asdict(v), "surge": study.surge, "factors": study.factors,
                "gains": study.gains, "alphas": study.alphas, "pid": study.pid, "lqr": study.lqr,
                "rows": rows,
                "backend": study.backend, "seconds": study.seconds,
            }) + "\n",
        }  # fmt: skip
        for fname, text in files.items():
            (tmp / fname).write_text(text, encoding="utf-8")
            names.append(fname)
    final = Path(out).absolute()
    return [final / n for n in [*names, _io.MANIFEST]]


def _report(study: VehicleStudy, rows: list[dict[str, Any]], figures: list[str]) -> str:
    v, f = study.vehicle, study.factors
    gains = (
        "\n".join(
            f"- {name}: K = {np.round(k, 4).tolist()}, alpha = {study.alphas[name]:.4g}"
            for name, k in study.gains.items()
        )
        or "- no H-inf design succeeded"
    )
    lost = [r for r in rows if r["status"] not in ("settled", "not settled", "limit cycle")]
    lost_text = "\n".join(f"- {r['scenario']} / {r['controller']}: **{r['status']}** {r['note']}"
                          for r in lost) or "- none"  # fmt: skip
    figs = "\n".join(f"![{n}]({n})" for n in figures)
    return f"""# auvcas study on {v.name}

Vehicle: {v.name} ({v.source}). Surge speed U = {study.surge:g} m/s (nominal), stern limit
±{np.degrees(v.stern_limit):.3g} deg, W - B = {v.weight - v.buoyancy:.4g} N. Backend
{study.backend}; the paper's depth mission (2 m, 8 m, 6 m at 0, 200, 400 s). The paper's
printed gains belong to its normalised vehicle and are not used here; how auvcas reads the
paper is in docs/paper-reading.md.

## Disturbance and uncertainty, scaled to the vehicle
D_i (g1, g2, eps) is the paper preset times {f["D_i"]:.4g} = ||B(U)|| / ||B_paper(2 m/s)||
(the same fraction of stern-plane authority); N of Delta A = M Delta N is the paper's times
{f["N"]:.4g} = ||A_wq(U)|| / ||A_wq,paper(2 m/s)|| (the same relative size). W_u is kept.

## Designs
H-inf (guidance coordinates, effort channel, defaults of auvcas.design.policy):
{gains}

PID (successive loop closure, auvcas.control.pid): {study.pid}

LQR/LQI (control.lqr on the trim linearisation with depth and its integral,
auvcas.control.lqr): {_lqr_line(study.lqr)}

## Results (worst of the three depth steps; overshoot and SSE in % of the step size)
{_markdown(rows)}
Runs that lost the loop or had no design:
{lost_text}

The certificates cover the linearised loop without saturation; the saturated time is
reported beside them.

{figs}

Study time: {study.seconds:.1f} s.
"""
