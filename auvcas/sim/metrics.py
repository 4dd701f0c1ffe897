"""Tracking metrics of a depth mission: pure functions of a result or of arrays.

Per depth step: settling time (until ``|z - z_ref|`` stays within 2 % of the step size,
and only if it does so over the step's final dwell, :func:`dwell_seconds`),
overshoot (largest excursion past the target, % of step size) and steady-state error
(``|z - z_ref| / z_ref`` at the end of the step, %).  Per mission: IAE ``∫|z - z_ref| dt``,
control energy ``∫delta^2 dt``, total variation ``Σ|Δdelta|`` and the worst step values
that Table 2 of the paper reports.  Integrals use the trapezoidal rule on the samples.

The settled rule (docs/paper-reading.md, section 7, gives the reasons for the numbers).
A step has settled when ``|z - z_ref|`` stays inside its 2 % band over the whole dwell, the last
``max(20 % of the step, 10 s)`` of it (the whole step when shorter), and the fin is not
limit-cycling there: over the dwell, the time at the stern limit is at most
:data:`LIMIT_CYCLE_SATURATED_FRACTION` of the dwell and the total variation of the stern
angle at most :data:`LIMIT_CYCLE_TV_RATE` stern limits per second.  A run is ``settled``
when every step has settled, ``limit cycle`` when a step's fin breaks a fin threshold,
and ``not settled`` otherwise (:func:`run_status`, with the reason).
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
    "DWELL_FRACTION",
    "DWELL_MIN_S",
    "LIMIT_CYCLE_SATURATED_FRACTION",
    "LIMIT_CYCLE_TV_RATE",
    "SETTLING_BAND",
    "dwell_seconds",
    "MissionMetrics",
    "StepMetrics",
    "mission_metrics",
    "mission_metrics_arrays",
    "step_metrics",
    "step_metrics_arrays",
]

#: Settling band as a fraction of the step size (docs/paper-reading.md: 2 %).
SETTLING_BAND = 0.02
#: The dwell a settled step stays in its band: this fraction of the step ...
DWELL_FRACTION = 0.2
#: ... and at least this long [s] (the whole step when it is shorter).
DWELL_MIN_S = 10.0
#: Limit cycle: the fin at its limit for more than this fraction of the dwell.
LIMIT_CYCLE_SATURATED_FRACTION = 0.1
#: Limit cycle: a total variation of the stern angle over the dwell above this many stern
#: limits per second of dwell [1/s].
LIMIT_CYCLE_TV_RATE = 2.0


def dwell_seconds(start: float, end: float) -> float:
    """The dwell [s] of a step ``[start, end)``: ``min(L, max(0.2 L, 10 s))``, ``L = end - start``.

    Examples
    --------
    >>> dwell_seconds(0.0, 200.0), dwell_seconds(0.0, 20.0), dwell_seconds(0.0, 5.0)
    (40.0, 10.0, 5.0)
    """
    length = float(end) - float(start)
    return min(length, max(DWELL_FRACTION * length, DWELL_MIN_S))


def dwell_window(ts: np.ndarray, start: float, end: float) -> int:
    """Index (into the step's samples ``ts``) of the first sample of the dwell."""
    return int(np.searchsorted(ts, float(end) - dwell_seconds(start, end), side="left"))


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
    dwell_s : float
        The dwell [s] (:func:`dwell_seconds`): ``settling_time_s`` is None unless the error
        stays in the band over it.
    dwell_saturated_s : float or None
        Time with ``|delta| >= stern limit`` over the dwell [s] (left-rectangle sum of the
        sample intervals); None when the stern angle was not given.
    dwell_total_variation : float or None
        ``sum |delta[k+1] - delta[k]|`` over consecutive dwell samples [rad]; None when the
        stern angle was not given.
    stern_limit : float or None
        The stern limit [rad] the fin thresholds are relative to.
    """

    start: float
    end: float
    from_depth: float
    to_depth: float
    settling_time_s: float | None
    overshoot_pct: float
    sse_pct: float
    dwell_s: float = 0.0
    dwell_saturated_s: float | None = None
    dwell_total_variation: float | None = None
    stern_limit: float | None = None

    @property
    def limit_cycle(self) -> str:
        """Why the fin is limit-cycling over the dwell (module docstring), or ``""``."""
        if self.dwell_saturated_s is None or self.stern_limit is None or self.dwell_s <= 0:
            return ""
        frac = self.dwell_saturated_s / self.dwell_s
        if frac > LIMIT_CYCLE_SATURATED_FRACTION:
            return (
                f"the fin is at its limit {100 * frac:.0f} % of the last {self.dwell_s:g} s of "
                f"the step at {self.start:g} s (threshold "
                f"{100 * LIMIT_CYCLE_SATURATED_FRACTION:g} %)"
            )
        rate = self.dwell_total_variation / (self.stern_limit * self.dwell_s)
        if rate > LIMIT_CYCLE_TV_RATE:
            return (
                f"the fin travels {rate:.3g} stern limits per second over the last "
                f"{self.dwell_s:g} s of the step at {self.start:g} s (total variation "
                f"{self.dwell_total_variation:.4g} rad; threshold {LIMIT_CYCLE_TV_RATE:g}/s)"
            )
        return ""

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


def _one_step(
    t: np.ndarray,
    z: np.ndarray,
    step: DepthStep,
    last: bool,
    delta: np.ndarray | None = None,
    stern_limit: float | None = None,
) -> StepMetrics:
    sel = (t >= step.start) & ((t <= step.end) if last else (t < step.end))
    ts, zs = t[sel], z[sel]
    if ts.size == 0:
        raise ValueError(f"no samples in step [{step.start:g}, {step.end:g}) s")
    size = step.size
    err = zs - step.to_depth
    d = dwell_window(ts, step.start, step.end)
    sat = tv = None
    if delta is not None and stern_limit is not None:
        idx = np.flatnonzero(sel)[d:]
        h_idx = idx[idx < t.size - 1]
        sat = float(np.sum((t[h_idx + 1] - t[h_idx])[np.abs(delta[h_idx]) >= stern_limit]))
        tv = float(np.sum(np.abs(np.diff(delta[idx]))))
    if size > 0:
        outside = np.flatnonzero(np.abs(err) > SETTLING_BAND * size)
        if outside.size == 0:
            settling: float | None = 0.0
        elif outside[-1] >= d:  # outside the band during the dwell: not settled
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
        dwell_s=dwell_seconds(step.start, step.end),
        dwell_saturated_s=sat,
        dwell_total_variation=tv,
        stern_limit=None if stern_limit is None else float(stern_limit),
    )


def step_metrics_arrays(
    t: Any, z: Any, command: DepthCommand, delta: Any = None, stern_limit: float | None = None
) -> list[StepMetrics]:
    """Step metrics of a depth trace ``z(t)`` [m] under ``command`` (docs/paper-reading.md).

    Parameters
    ----------
    t : array, shape (n,)
        Increasing sample times [s]; the mission ends at ``t[-1]``.
    z : array, shape (n,)
        Depth [m].
    command : DepthCommand
        The depth command (steps from ``command.z0``).
    delta : array, shape (n,), optional
        Stern angle [rad], for the fin's limit-cycle measures over each dwell.
    stern_limit : float, optional
        Stern limit [rad] (needed with ``delta``).

    Raises
    ------
    ValueError
        If the arrays differ in length, are empty, or a step has no sample.
    """
    t = np.asarray(t, dtype=float).ravel()
    z = np.asarray(z, dtype=float).ravel()
    if t.size == 0 or t.size != z.size:
        raise ValueError(f"t and z must be non-empty and equally long, got {t.size} and {z.size}")
    dl = None if delta is None else np.asarray(delta, dtype=float).ravel()
    if dl is not None and dl.size != t.size:
        raise ValueError(f"delta must have {t.size} samples, got {dl.size}")
    steps = command.steps(float(t[-1]))
    return [_one_step(t, z, s, i == len(steps) - 1, dl, stern_limit) for i, s in enumerate(steps)]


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
    stern_limit: float | None = None,
) -> MissionMetrics:
    """Mission metrics from arrays (see :class:`MissionMetrics`; trapezoidal integrals).

    With ``stern_limit`` [rad] the steps carry the fin's limit-cycle measures.
    """
    t = np.asarray(t, dtype=float).ravel()
    z = np.asarray(z, dtype=float).ravel()
    z_ref = np.asarray(z_ref, dtype=float).ravel()
    delta = np.asarray(delta, dtype=float).ravel()
    if not (t.size == z.size == z_ref.size == delta.size):
        raise ValueError("t, z, z_ref and delta must have the same length")
    steps = tuple(step_metrics_arrays(t, z, command, delta, stern_limit))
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
        result.t,
        result.z,
        result.z_ref,
        result.delta,
        result.scenario.depth_steps,
        result.backend,
        stern_limit=result.scenario.controller_vehicle.stern_limit,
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

    ``unbounded`` (left the envelope, no metrics); ``limit cycle`` (a step's fin breaks a
    limit-cycle threshold over its dwell); ``not settled`` (a step's error leaves its 2 %
    band during the dwell); ``settled`` (module docstring).  A run that diverged never
    returns a result: its :class:`auvcas.SimulationError` is the ``diverged`` status.
    """
    why = envelope_violation(result)
    if why:
        return RunStatus.UNBOUNDED, why, None
    m = mission_metrics(result)
    cycling = [s.limit_cycle for s in m.steps if s.limit_cycle]
    if cycling:
        return RunStatus.LIMIT_CYCLE, cycling[0], m
    if m.worst_settling_time_s is None:
        bad = next(s for s in m.steps if s.settling_time_s is None)
        return (
            RunStatus.NOT_SETTLED,
            f"the depth error leaves its 2 % band in the last {bad.dwell_s:g} s of the step "
            f"at {bad.start:g} s",
            m,
        )
    return RunStatus.SETTLED, "", m
