"""Tracking metrics of a depth mission: pure functions of a result or of arrays.

Per depth step: settling time (until ``|z - z_ref|`` stays within 2 % of the step size),
overshoot (largest excursion past the target, % of step size) and steady-state error
(``|z - z_ref| / z_ref`` at the end of the step, %).  Per mission: IAE ``∫|z - z_ref| dt``,
control energy ``∫delta^2 dt``, total variation ``Σ|Δdelta|`` and the worst step values
that Table 2 of the paper reports.  Integrals use the trapezoidal rule on the samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from auvcas.core.names import RunStatus
from auvcas.sim.scenarios import DepthCommand, DepthStep

if TYPE_CHECKING:
    from auvcas.sim.simulation import SimulationResult

__all__ = [
    "SETTLING_BAND",
    "MissionMetrics",
    "StepMetrics",
    "mission_metrics",
    "mission_metrics_arrays",
    "step_metrics",
    "step_metrics_arrays",
]

#: Settling band as a fraction of the step size (docs/paper-reading.md: 2 %).
SETTLING_BAND = 0.02


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of one depth step (docs/paper-reading.md).

    Attributes
    ----------
    start, end : float
        Step interval [s].
    from_depth, to_depth : float
        Command before and during the step [m].
    settling_time_s : float or None
        Time from ``start`` after which ``|z - z_ref|`` stays within 2 % of the step size
        [s]; None if it is outside the band at the end of the step.
    overshoot_pct : float
        Largest excursion of z past ``to_depth`` (in the step's direction), % of the step
        size; 0 if none.
    sse_pct : float
        ``|z - z_ref|`` at the last sample of the step, % of the step size (the same base
        as the overshoot).
    """

    start: float
    end: float
    from_depth: float
    to_depth: float
    settling_time_s: float | None
    overshoot_pct: float
    sse_pct: float

    def to_dict(self) -> dict[str, Any]:
        """JSON keys of ``auvcas simulate --json``: settling_time_s, overshoot_pct, sse_pct."""
        return {
            "settling_time_s": self.settling_time_s,
            "overshoot_pct": self.overshoot_pct,
            "sse_pct": self.sse_pct,
        }


@dataclass(frozen=True)
class MissionMetrics:
    """Metrics of a whole mission.

    Attributes
    ----------
    steps : tuple of StepMetrics
    iae : float
        ``∫|z - z_ref| dt`` [m s].
    energy : float
        ``∫delta^2 dt`` [rad^2 s].
    total_variation : float
        ``Σ|delta_{k+1} - delta_k|`` [rad].
    worst_settling_time_s : float or None
        Largest settling time over the steps; None if any step did not settle.
    worst_overshoot_pct, worst_sse_pct : float
        Largest overshoot and steady-state error over the steps [%].
    backend : str or None
        Backend of the result the metrics came from.
    """

    steps: tuple[StepMetrics, ...]
    iae: float
    energy: float
    total_variation: float
    worst_settling_time_s: float | None
    worst_overshoot_pct: float
    worst_sse_pct: float
    backend: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON of ``auvcas simulate --json`` (docs/paper-reading.md) plus the worst-step values."""
        return {
            "steps": [s.to_dict() for s in self.steps],
            "iae": self.iae,
            "energy": self.energy,
            "total_variation": self.total_variation,
            "backend": self.backend,
            "worst": {
                "settling_time_s": self.worst_settling_time_s,
                "overshoot_pct": self.worst_overshoot_pct,
                "sse_pct": self.worst_sse_pct,
            },
        }


def _one_step(t: np.ndarray, z: np.ndarray, step: DepthStep, last: bool) -> StepMetrics:
    sel = (t >= step.start) & ((t <= step.end) if last else (t < step.end))
    ts, zs = t[sel], z[sel]
    if ts.size == 0:
        raise ValueError(f"no samples in step [{step.start:g}, {step.end:g}) s")
    size = step.size
    err = zs - step.to_depth
    if size > 0:
        outside = np.flatnonzero(np.abs(err) > SETTLING_BAND * size)
        if outside.size == 0:
            settling: float | None = 0.0
        elif outside[-1] == ts.size - 1:
            settling = None
        else:
            settling = float(ts[outside[-1] + 1] - step.start)
        direction = np.sign(step.to_depth - step.from_depth)
        overshoot = float(max(0.0, np.max(direction * err)) / size * 100.0)
    else:
        settling, overshoot = 0.0, 0.0
    # one base for overshoot and SSE: the step size (a zero-size step: per 1 m)
    sse = float(abs(err[-1]) / (size if size > 0 else 1.0) * 100.0)
    return StepMetrics(
        start=step.start,
        end=step.end,
        from_depth=step.from_depth,
        to_depth=step.to_depth,
        settling_time_s=settling,
        overshoot_pct=overshoot,
        sse_pct=sse,
    )


def step_metrics_arrays(t: Any, z: Any, command: DepthCommand) -> list[StepMetrics]:
    """Step metrics of a depth trace ``z(t)`` [m] under ``command`` (docs/paper-reading.md).

    Parameters
    ----------
    t : array, shape (n,)
        Increasing sample times [s]; the mission ends at ``t[-1]``.
    z : array, shape (n,)
        Depth [m].
    command : DepthCommand
        The depth command (steps from ``command.z0``).

    Raises
    ------
    ValueError
        If the arrays differ in length, are empty, or a step has no sample.
    """
    t = np.asarray(t, dtype=float).ravel()
    z = np.asarray(z, dtype=float).ravel()
    if t.size == 0 or t.size != z.size:
        raise ValueError(f"t and z must be non-empty and equally long, got {t.size} and {z.size}")
    steps = command.steps(float(t[-1]))
    return [_one_step(t, z, s, i == len(steps) - 1) for i, s in enumerate(steps)]


def step_metrics(result: SimulationResult) -> list[StepMetrics]:
    """Step metrics of a :class:`~auvcas.sim.simulation.SimulationResult`."""
    return step_metrics_arrays(result.t, result.z, result.scenario.depth_steps)


def mission_metrics_arrays(
    t: Any,
    z: Any,
    z_ref: Any,
    delta: Any,
    command: DepthCommand,
    backend: str | None = None,
) -> MissionMetrics:
    """Mission metrics from arrays (see :class:`MissionMetrics`; trapezoidal integrals)."""
    t = np.asarray(t, dtype=float).ravel()
    z = np.asarray(z, dtype=float).ravel()
    z_ref = np.asarray(z_ref, dtype=float).ravel()
    delta = np.asarray(delta, dtype=float).ravel()
    if not (t.size == z.size == z_ref.size == delta.size):
        raise ValueError("t, z, z_ref and delta must have the same length")
    steps = tuple(step_metrics_arrays(t, z, command))
    settle = [s.settling_time_s for s in steps]
    return MissionMetrics(
        steps=steps,
        iae=float(np.trapezoid(np.abs(z - z_ref), t)),
        energy=float(np.trapezoid(delta**2, t)),
        total_variation=float(np.sum(np.abs(np.diff(delta)))),
        worst_settling_time_s=None if any(v is None for v in settle) else max(settle),  # type: ignore[type-var]
        worst_overshoot_pct=max(s.overshoot_pct for s in steps),
        worst_sse_pct=max(s.sse_pct for s in steps),
        backend=backend,
    )


def mission_metrics(result: SimulationResult) -> MissionMetrics:
    """Mission metrics of a :class:`~auvcas.sim.simulation.SimulationResult`
    (docs/paper-reading.md)."""
    return mission_metrics_arrays(
        result.t, result.z, result.z_ref, result.delta, result.scenario.depth_steps, result.backend
    )


#: A run is reported as unbounded (and given no metrics) when it leaves this envelope:
#: pitch beyond +/-90 deg [rad] or depth error beyond 50 m.
MAX_PITCH_RAD = float(np.pi / 2)
MAX_DEPTH_ERROR_M = 50.0


def envelope_violation(result: SimulationResult) -> str:
    """Why a run left the envelope (:data:`MAX_PITCH_RAD`, :data:`MAX_DEPTH_ERROR_M`), or ``""``."""
    theta = np.abs(result.x[:, 2])
    err = np.abs(result.x[:, 3] - result.z_ref)
    if theta.max() > MAX_PITCH_RAD:
        k = int(np.argmax(theta > MAX_PITCH_RAD))
        return f"pitch exceeds 90 deg in magnitude at t = {result.t[k]:.2f} s"
    if err.max() > MAX_DEPTH_ERROR_M:
        k = int(np.argmax(err > MAX_DEPTH_ERROR_M))
        return f"depth error exceeds {MAX_DEPTH_ERROR_M:g} m at t = {result.t[k]:.2f} s"
    return ""


def run_status(result: SimulationResult) -> tuple[RunStatus, str, MissionMetrics | None]:
    """How a finished run ended: status, reason, and its metrics when it stayed bounded.

    ``unbounded`` (left the envelope, no metrics), ``settled`` (every step settled into its
    2 % band) or ``not settled``.  A run that diverged never returns a result: its
    :class:`auvcas.SimulationError` is the ``diverged`` status.
    """
    why = envelope_violation(result)
    if why:
        return RunStatus.UNBOUNDED, why, None
    m = mission_metrics(result)
    if m.worst_settling_time_s is None:
        return RunStatus.NOT_SETTLED, "a depth step did not settle into its 2 % band", m
    return RunStatus.SETTLED, "", m
