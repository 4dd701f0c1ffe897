"""The paper's study end to end (``auvcas reproduce``): Table 2, figures and a report.

Runs the three scenarios x {H-infinity, FOFTSMC}; the H-infinity runs both with the
paper's printed gains and with gains synthesised here (Theorems 3-4, certified).
:mod:`auvcas.studies.reproduce_report` writes ``table2.csv``, ``table2.md``, ``report.md``,
``results.json`` and PNG figures into one folder, every file atomically, and says with
numbers where our results and the paper's disagree (docs/paper-reading.md).
"""

from __future__ import annotations

import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from auvcas.control.foftsmc import FOFTSMC
from auvcas.control.guidance import Guidance
from auvcas.control.hinf import HinfController
from auvcas.core.errors import SimulationError, SynthesisError
from auvcas.core.names import DEFAULT_DT, SCENARIO_NAMES
from auvcas.core.paper import load_paper_values, paper_gain
from auvcas.design.options import LMIOptions
from auvcas.design.policy import design
from auvcas.sim.metrics import run_status
from auvcas.sim.scenarios import scenario
from auvcas.sim.simulation import simulate
from auvcas.studies.paper_audit import audit_paper_results
from auvcas.studies.ramp import compare_on_ramp
from auvcas.studies.sensitivity import settling_sensitivity

__all__ = [
    "SCENARIOS",
    "ReproduceOptions",
    "Reproduction",
    "RunRecord",
    "run_reproduction",
]

SCENARIOS: tuple[str, ...] = SCENARIO_NAMES

#: Gain source of the runs whose gain solves the paper's LMIs exactly as printed, i.e. for
#: u = K x, although the controller applies K to e = (w, q, theta - theta_D) (see
#: auvcas.design.policy).
PLAIN = "ours, LMI as printed"

#: Gain source of the runs whose gain is a feasibility solve of the printed LMI at the
#: printed alpha (how YALMIP was used for the paper; docs/paper-reading.md section 5).
PAPER_WAY = "feasibility at printed alpha"

#: Statuses of runs that stayed inside the envelope (and therefore have metrics).
BOUNDED: tuple[str, ...] = ("settled", "not settled", "limit cycle")


@dataclass(frozen=True, kw_only=True)
class ReproduceOptions:
    """Options of a reproduction run.

    Parameters
    ----------
    backend : {"c", "rk4", "cvodes"}
        Simulation backend (default the generated-C one).
    dt : float
        Integration / sampling step [s].
    theta_I : float
        Guidance maximum approach angle [rad] (docs/paper-reading.md default 0.1).
    dpi : int
        Resolution of the PNG figures.
    """

    backend: str = "c"
    dt: float = DEFAULT_DT
    theta_I: float = 0.1
    dpi: int = 110


@dataclass
class RunRecord:
    """One closed-loop mission of the study."""

    scenario: str
    controller: str  # "hinf" or "foftsmc"
    gain_source: str  # "paper", "paper, sign flipped", "ours" or "-" (FOFTSMC)
    gain: list[float] | None
    status: str  # "settled", "not settled", "unbounded" or "diverged"
    message: str = ""
    metrics: Any = None  # MissionMetrics when the run stayed bounded
    result: Any = None  # SimulationResult (None when diverged)
    seconds: float = 0.0

    @property
    def bounded(self) -> bool:
        """True when the run stayed inside the envelope (it then has metrics)."""
        return self.status in BOUNDED

    @property
    def label(self) -> str:
        """Legend label, e.g. ``"H-inf (ours)"``."""
        if self.controller == "foftsmc":
            return "FOFTSMC"
        return f"H-inf ({self.gain_source})"


@dataclass
class Reproduction:
    """Everything a reproduction computed (see :func:`run_reproduction`)."""

    options: ReproduceOptions
    plant: Any
    designs: dict[str, Any]
    plain_designs: dict[str, Any]
    audit: Any
    runs: list[RunRecord]
    paper_table: list[dict[str, Any]]
    versions: dict[str, str]
    stern_limit: float
    seconds: float = 0.0
    files: list[str] = field(default_factory=list)
    sensitivity: list[Any] = field(default_factory=list)
    started: float = 0.0  # time.perf_counter() at the start of the study
    ramp: Any = None  # schedule_study.RampComparison
    refused: dict[str, str] = field(default_factory=dict)  # case -> why its gain was refused

    @property
    def backends_used(self) -> list[str]:
        """Backends the missions actually ran on (``c`` falls back to ``rk4`` without a
        compiler)."""
        return sorted({r.result.backend for r in self.runs if r.result is not None})


def _versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {"python": platform.python_version(), "platform": platform.platform()}
    for pkg in ("auvcas", "casadi", "cvxpy", "clarabel", "numpy", "scipy", "matplotlib", "control"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def run_reproduction(
    options: ReproduceOptions | None = None,
    progress: Callable[[str], None] | None = None,
) -> Reproduction:
    """Run the study (no files written; see :func:`write_outputs`).

    Parameters
    ----------
    options : ReproduceOptions, optional
        Backend, step and guidance options.
    progress : callable, optional
        Called with one line of text per finished stage (the CLI prints them).

    Returns
    -------
    Reproduction
    """

    opts = options or ReproduceOptions()
    say = progress or (lambda _msg: None)
    t_start = time.perf_counter()
    paper = load_paper_values()

    audit = audit_paper_results()
    say("checked the paper's printed LMI results")

    scenarios = {
        name: replace(scenario(name), guidance=Guidance(theta_I=opts.theta_I)) for name in SCENARIOS
    }
    plant = scenarios["nominal"].plant
    designs, plain_designs = {}, {}
    for name in SCENARIOS:
        t0 = time.perf_counter()
        designs[name] = design(name, scenarios[name].plant)
        # The LMIs as printed: z = C x (effort_weight 0), the minimiser itself, u = K x.
        plain_designs[name] = design(
            name,
            scenarios[name].plant,
            LMIOptions.for_scenario(name, effort_weight=0.0, alpha_slack=None),
            guidance=False,
        )
        say(
            f"designed {name:9s} gain K = {np.round(designs[name].K.ravel(), 4).tolist()} "
            f"(alpha = {designs[name].alpha:.4g}, {time.perf_counter() - t0:.2f} s)"
        )

    # The paper's way: the printed LMI (x coordinates, Eq. 21 / 24 form) as a feasibility
    # problem at the printed alpha (cases 2 and 3; case 1's printed alpha is negative).
    # A gain whose running loop is not Hurwitz is refused by the design (not flown): it is
    # reported as refused, with the design's reason (Theorem 4 at alpha = 167.8).
    paper_way, refused = {}, {}
    for name in SCENARIOS:
        alpha_printed = paper["lmi_results"][name].get("alpha")
        if alpha_printed is not None and alpha_printed > 0:
            try:
                paper_way[name] = design(
                    name, scenarios[name].plant,
                    LMIOptions(objective="feasibility", alpha=alpha_printed), coordinates="x",
                )  # fmt: skip
            except SynthesisError as exc:
                refused[name] = f"{exc.status}: {exc}"
                say(f"refused {name:9s} {PAPER_WAY}: {exc.status}")

    plan: list[tuple[str, str, str, Any]] = []
    for name in SCENARIOS:
        k_paper = paper_gain(name)
        plan.append((name, "hinf", "paper", k_paper))
        if name == "nominal":
            plan.append((name, "hinf", "paper, sign flipped", -k_paper))
        plan.append((name, "hinf", "ours", np.asarray(designs[name].K).ravel()))
        if name in paper_way:
            plan.append((name, "hinf", PAPER_WAY, np.asarray(paper_way[name].K).ravel()))
        plan.append((name, "hinf", PLAIN, np.asarray(plain_designs[name].K).ravel()))
        plan.append((name, "foftsmc", "-", None))

    runs: list[RunRecord] = []
    for i, (name, ctrl_name, source, gain) in enumerate(plan, start=1):
        sc = scenarios[name]
        controller = HinfController(gain) if ctrl_name == "hinf" else FOFTSMC()
        t0 = time.perf_counter()
        res, metrics = None, None
        try:
            res = simulate(sc, controller=controller, backend=opts.backend, dt=opts.dt)
        except SimulationError as exc:
            status, message = "diverged", str(exc)
        else:
            status, message, metrics = run_status(res)
        rec = RunRecord(
            scenario=name,
            controller=ctrl_name,
            gain_source=source,
            gain=None if gain is None else [float(g) for g in gain],
            status=status,
            message=message,
            metrics=metrics,
            result=res,
            seconds=time.perf_counter() - t0,
        )
        runs.append(rec)
        say(
            f"[{i}/{len(plan)}] {name:9s} {rec.label:28s} {rec.status:11s} {rec.seconds:6.2f} s"
            + (f"  ({rec.message})" if rec.message else "")
        )

    sensitivity = settling_sensitivity(scenarios["perturbed"], backend=opts.backend)
    say("measured the settling time against theta_I and K_z")
    ramp = compare_on_ramp("perturbed", backend=opts.backend)
    say("flew the gain schedule and the fixed gain on a speed ramp")
    return Reproduction(
        refused=refused,
        ramp=ramp,
        started=t_start,
        sensitivity=sensitivity,
        options=opts,
        plant=plant,
        designs=designs,
        plain_designs=plain_designs,
        audit=audit,
        runs=runs,
        paper_table=paper["table2"],
        versions=_versions(),
        stern_limit=scenarios["nominal"].vehicle.stern_limit,
        seconds=time.perf_counter() - t_start,
    )
