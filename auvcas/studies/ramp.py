"""The scheduled controller against the fixed gain on a mission whose surge speed ramps.

:func:`compare_on_ramp` flies the same mission (default: the perturbed scenario with
``U(t)`` = 0.8 m/s until 200 s, a ramp to 2.5 m/s at 300 s; :data:`RAMP_PROFILE`) with the
gain-scheduled controller (:class:`auvcas.control.scheduled_hinf.ScheduledHinf`, schedule designed
by
:func:`auvcas.design.schedule.design_schedule`) and with the fixed gain designed at 2 m/s
(:class:`auvcas.HinfController`), and returns per-step settling, overshoot and time at the
stern limit, plus the frozen-U closed-loop eigenvalues and H-infinity norms of both gains
over the speeds of the ramp: where the fixed gain degrades is measured, not assumed.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvcas.control.hinf import HinfController
from auvcas.control.scheduled_hinf import ScheduledHinf
from auvcas.core._deprecate import renamed_keyword
from auvcas.core.names import DEFAULT_DT, DEFAULT_SURGE, ScenarioName
from auvcas.design.certificate import hinf_norm
from auvcas.design.policy import SCENARIO_DEFAULTS
from auvcas.design.schedule import GainSchedule, closed_loop, design_schedule, performance_channel
from auvcas.model.disturbance import DisturbanceModel
from auvcas.model.speed import SpeedProfile
from auvcas.sim.metrics import MissionMetrics, mission_metrics
from auvcas.sim.scenarios import model_of, resolve_gain, scenario
from auvcas.sim.simulation import SimulationResult, simulate

__all__ = ["RAMP_PROFILE", "FrozenSpeedLoop", "RampComparison", "RampRun", "compare_on_ramp"]

#: The ramp of the study: 0.8 m/s to 200 s, linear to 2.5 m/s at 300 s, then constant.
RAMP_PROFILE = SpeedProfile(((0.0, 0.8), (200.0, 0.8), (300.0, 2.5)))


@dataclass(frozen=True)
class RampRun:
    """One controller on the ramp mission.

    Attributes
    ----------
    label : str
    result : SimulationResult
    metrics : MissionMetrics
        Per-step settling [s], overshoot [%], SSE [%] (:func:`auvcas.mission_metrics`).
    saturated_s : tuple of float
        Time at the stern limit within each depth step [s].
    """

    label: str
    result: SimulationResult
    metrics: MissionMetrics
    saturated_s: tuple[float, ...]

    def to_dict(self) -> dict[str, Any]:
        """Per-step rows and the mission totals."""
        steps = [
            {
                "from_depth": s.from_depth,
                "to_depth": s.to_depth,
                "start": s.start,
                "settling_time_s": s.settling_time_s,
                "overshoot_pct": s.overshoot_pct,
                "sse_pct": s.sse_pct,
                "saturated_s": sat,
            }
            for s, sat in zip(self.metrics.steps, self.saturated_s, strict=True)
        ]
        return {"label": self.label, "steps": steps, "iae": self.metrics.iae,
                "energy": self.metrics.energy, "final_state": self.result.x[-1]}  # fmt: skip


@dataclass(frozen=True)
class FrozenSpeedLoop:
    """Frozen-U closed loops ``A(U) + B(U) K T(U)`` of both gains over the ramp's speeds.

    Attributes
    ----------
    surges : numpy.ndarray
        U [m/s].
    fixed_eigenvalues, scheduled_eigenvalues : numpy.ndarray, shape (n, 3), complex
        Closed-loop eigenvalues [1/s].
    fixed_hinf, scheduled_hinf : numpy.ndarray
        H-infinity norms of the certified output: the scenario's disturbance to pitch and
        ``effort_weight`` times the stern angle (``z = [theta; rho delta]``), the output
        the LMIs bound.
    effort_weight : float
        rho of that output.
    """

    surges: np.ndarray
    fixed_eigenvalues: np.ndarray
    scheduled_eigenvalues: np.ndarray
    fixed_hinf: np.ndarray
    scheduled_hinf: np.ndarray
    effort_weight: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (eigenvalues as ``[re, im]``)."""

        def pairs(E):
            return [[[float(e.real), float(e.imag)] for e in row] for row in E]

        return {
            "surges": self.surges,
            "fixed_eigenvalues": pairs(self.fixed_eigenvalues),
            "scheduled_eigenvalues": pairs(self.scheduled_eigenvalues),
            "fixed_max_real": self.fixed_eigenvalues.real.max(axis=1),
            "scheduled_max_real": self.scheduled_eigenvalues.real.max(axis=1),
            "fixed_hinf": self.fixed_hinf,
            "scheduled_hinf": self.scheduled_hinf,
        }


@dataclass(frozen=True)
class RampComparison:
    """:func:`compare_on_ramp`'s answer.

    Attributes
    ----------
    scheduled, fixed : RampRun
    frozen : FrozenSpeedLoop
    fixed_gain : numpy.ndarray, shape (3,)
        The fixed gain (designed at ``fixed_surge``).
    fixed_surge : float
        [m/s]
    schedule : GainSchedule
    profile : SpeedProfile
    backend : str
    """

    scheduled: RampRun
    fixed: RampRun
    frozen: FrozenSpeedLoop
    fixed_gain: np.ndarray
    fixed_surge: float
    schedule: GainSchedule
    profile: SpeedProfile
    backend: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "profile": self.profile.to_dict(),
            "backend": self.backend,
            "fixed_gain": self.fixed_gain,
            "fixed_surge": self.fixed_surge,
            "schedule": {
                "grid": self.schedule.grid,
                "K": self.schedule.K,
                "bound": self.schedule.bound,
                "method": self.schedule.method,
            },  # fmt: skip
            "scheduled": self.scheduled.to_dict(),
            "fixed": self.fixed.to_dict(),
            "frozen": self.frozen.to_dict(),
        }

    def table(self) -> str:
        """Per-step table of both runs and the frozen-U summary."""
        lines = [f"{'controller':<12}{'step':<12}{'settling [s]':>13}{'overshoot [%]':>15}"
                 f"{'saturated [s]':>15}"]  # fmt: skip
        for run in (self.scheduled, self.fixed):
            for s, sat in zip(run.metrics.steps, run.saturated_s, strict=True):
                st = "not settled" if s.settling_time_s is None else f"{s.settling_time_s:.2f}"
                lines.append(f"{run.label:<12}{f'{s.from_depth:g}->{s.to_depth:g} m':<12}"
                             f"{st:>13}{s.overshoot_pct:>15.3f}{sat:>15.2f}")  # fmt: skip
        f = self.frozen
        fr, sr = f.fixed_eigenvalues.real.max(axis=1), f.scheduled_eigenvalues.real.max(axis=1)
        i, j = int(np.argmax(fr)), int(np.argmax(f.fixed_hinf))
        lines.append(
            f"frozen U in [{f.surges[0]:g}, {f.surges[-1]:g}] m/s: fixed gain max Re(eig) "
            f"{fr.max():.4g} 1/s at U = {f.surges[i]:g} m/s (scheduled {sr.max():.4g}); "
            f"fixed H-inf norm (certified output: pitch and {f.effort_weight:g} x stern "
            f"effort) up to {f.fixed_hinf.max():.4g} at U = {f.surges[j]:g} m/s "
            f"(scheduled up to {f.scheduled_hinf.max():.4g})"
        )
        return "\n".join(lines)


def _saturated_time(res: SimulationResult, limit: float) -> tuple[float, ...]:
    at = np.abs(res.delta) >= limit * (1 - 1e-9)
    dt = np.diff(res.t)
    out = []
    for step in res.scenario.depth_steps.steps(float(res.t[-1])):
        sel = (res.t[:-1] >= step.start) & (res.t[:-1] < step.end)
        out.append(float(np.sum(dt[sel & at[:-1]])))
    return tuple(out)


@renamed_keyword("scenario_name", "case")
@renamed_keyword("profile", "speed")
def compare_on_ramp(
    case: ScenarioName | str = "perturbed",
    *,
    speed: SpeedProfile = RAMP_PROFILE,
    schedule: GainSchedule | None = None,
    surges: Any = None,
    fixed_surge: float = DEFAULT_SURGE,
    backend: str = "c",
    dt: float = DEFAULT_DT,
    duration: float | None = None,
    frozen_points: int = 35,
) -> RampComparison:
    """Scheduled controller vs the fixed gain designed at ``fixed_surge`` on a speed ramp.

    Parameters
    ----------
    case : {"nominal", "perturbed", "uncertain"}
        Scenario of the mission and of both designs (default perturbed).
    speed : SpeedProfile
        Surge speed profile ``U(t)`` (default :data:`RAMP_PROFILE`, 0.8 -> 2.5 m/s).
    schedule : GainSchedule, optional
        Default: :func:`design_schedule` on ``surges`` (default 26 points on [0.5, 3]).
    fixed_surge : float
        Design speed of the fixed gain [m/s] (the paper's 2).
    backend : {"c", "rk4", "cvodes"}
    dt, duration : float
        Step and mission length [s] (default: the scenario's 600 s).
    frozen_points : int
        Speeds of the frozen-U eigenvalue sweep over the profile's range.

    Returns
    -------
    RampComparison
    """
    if schedule is None:
        grid = np.linspace(0.5, 3.0, 26) if surges is None else surges
        schedule = design_schedule(case, grid)
    sc_fixed = scenario(case, surge=fixed_surge)
    K = np.asarray(resolve_gain(sc_fixed), float)
    sc = dataclasses.replace(sc_fixed, speed=speed)
    if duration is not None:
        sc = dataclasses.replace(sc, duration=duration)
    limit = sc.controller_vehicle.stern_limit
    runs = []
    for label, ctrl in (("scheduled", ScheduledHinf(schedule)), ("fixed", HinfController(K))):
        res = simulate(sc, ctrl, backend=backend, dt=dt)
        runs.append(RampRun(label, res, mission_metrics(res), _saturated_time(res, limit)))
    model = model_of(sc.controller_vehicle)
    rho = float(SCENARIO_DEFAULTS[case]["effort_weight"])
    lo, hi = speed.range
    us = np.linspace(lo, hi, frozen_points)
    eig_f, eig_s, h_f, h_s = [], [], [], []
    for u in us:
        plant = model.linearize(surge=float(u))
        for Kx, E, H in ((K, eig_f, h_f), (schedule.gain(float(u)), eig_s, h_s)):
            # the certified output: pitch and rho * stern effort (rho of the design)
            ch = performance_channel(case, plant, sc.disturbance or _default_disturbance(),
                                     K=Kx, surge=float(u), rho=rho)  # fmt: skip
            A_cl = closed_loop(plant.A, plant.B, Kx, float(u))
            E.append(np.sort_complex(np.linalg.eigvals(A_cl)))
            H.append(hinf_norm(A_cl, ch.B_w, ch.C_z, ch.D_zw))
    frozen = FrozenSpeedLoop(
        surges=us, fixed_eigenvalues=np.array(eig_f), scheduled_eigenvalues=np.array(eig_s),
        fixed_hinf=np.array(h_f), scheduled_hinf=np.array(h_s), effort_weight=rho,
    )  # fmt: skip
    return RampComparison(
        scheduled=runs[0], fixed=runs[1], frozen=frozen, fixed_gain=K, fixed_surge=fixed_surge,
        schedule=schedule, profile=speed, backend=runs[0].result.backend,
    )  # fmt: skip


def _default_disturbance():

    return DisturbanceModel()
