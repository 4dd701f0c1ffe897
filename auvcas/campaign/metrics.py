"""Per-run metrics of a Monte Carlo campaign, from the batch's online sums or from a result.

The batch (:mod:`auvcas.codegen.batch_lib`) returns raw per-step quantities (last sample outside the
2 % band, largest excursion past the target, final error) and integrals; :func:`finish`
turns them into the worst-step settling time, overshoot and steady-state error with the
formulas of :mod:`auvcas.sim.metrics`, and a run status with the envelope of
:func:`auvcas.sim.metrics.run_status`.  :func:`result_metrics` computes the same values from a
full :class:`~auvcas.sim.simulation.SimulationResult` with
:func:`auvcas.sim.metrics.mission_metrics`
and numpy: the truth source of the batch (and what a replay prints).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from auvcas.codegen.batch_lib import BatchOutput, Segments
from auvcas.core.names import RunStatus
from auvcas.sim.metrics import (
    LIMIT_CYCLE_SATURATED_FRACTION,
    LIMIT_CYCLE_TV_RATE,
    MAX_DEPTH_ERROR_M,
    MAX_PITCH_RAD,
    SETTLING_BAND,
    dwell_seconds,
    dwell_window,
    mission_metrics,
    step_metrics_arrays,
)
from auvcas.sim.scenarios import DepthCommand

if TYPE_CHECKING:
    from auvcas.sim.simulation import SimulationResult

__all__ = ["RUN_METRICS", "finish", "result_metrics", "segments"]

#: Metrics of one run, in the column order of ``runs.csv``: worst-step settling time [s]
#: (NaN if a step did not settle), overshoot [%] and SSE [%]; max |z - z_ref| [m]; time
#: with the stern plane at its limit [s]; IAE [m s]; energy [rad^2 s]; total variation
#: [rad]; max |theta| [rad]; the worst step's fraction of its dwell at the stern limit
#: [-] and its fin travel over the dwell in stern limits per second [1/s]
#: (:mod:`auvcas.sim.metrics`, the limit-cycle thresholds); time of the first divergence
#: [s] (NaN if none).
RUN_METRICS: tuple[str, ...] = (
    "settling_time_s", "overshoot_pct", "sse_pct", "max_depth_error_m", "saturated_time_s",
    "iae", "energy", "total_variation", "max_abs_theta_rad", "dwell_saturated_fraction",
    "dwell_tv_rate", "diverged_at_s",
)  # fmt: skip


def segments(t: np.ndarray, command: DepthCommand) -> Segments:
    """The depth steps on sample times ``t`` [s], selected as :mod:`auvcas.sim.metrics` does.

    Raises
    ------
    ValueError
        If a step has no sample.
    """
    steps = command.steps(float(t[-1]))
    first, last, target, band, direction, dwell = [], [], [], [], [], []
    for i, s in enumerate(steps):
        sel = (t >= s.start) & ((t <= s.end) if i == len(steps) - 1 else (t < s.end))
        idx = np.flatnonzero(sel)
        if idx.size == 0:
            raise ValueError(f"no samples in step [{s.start:g}, {s.end:g}) s")
        first.append(idx[0])
        last.append(idx[-1])
        dwell.append(idx[0] + dwell_window(t[idx], s.start, s.end))
        target.append(s.to_depth)
        band.append(SETTLING_BAND * s.size)
        direction.append(float(np.sign(s.to_depth - s.from_depth)) if s.size > 0 else 0.0)
    return Segments(
        first=np.array(first, dtype=np.int64),
        last=np.array(last, dtype=np.int64),
        target=np.array(target, dtype=float),
        band=np.array(band, dtype=float),
        direction=np.array(direction, dtype=float),
        dwell=np.array(dwell, dtype=np.int64),
    )


def finish(
    out: BatchOutput, t: np.ndarray, command: DepthCommand, stern_limit: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Metrics (columns :data:`RUN_METRICS`) and statuses of a batch's runs.

    Returns
    -------
    metrics : numpy.ndarray, shape (R, len(RUN_METRICS))
    status : numpy.ndarray of str, shape (R,)
        :class:`auvcas.core.names.RunStatus` values (the rule of :mod:`auvcas.sim.metrics`).

    ``stern_limit`` (R,) [rad]: each run's limit, the unit of the fin-travel threshold.
    """
    steps = command.steps(float(t[-1]))
    seg = segments(t, command)
    R = out.bad.size
    settle = np.zeros((R, len(steps)))
    over = np.zeros((R, len(steps)))
    sse = np.zeros((R, len(steps)))
    sat_frac = np.zeros((R, len(steps)))
    tv_rate = np.zeros((R, len(steps)))
    limit = np.broadcast_to(np.asarray(stern_limit, dtype=float), (R,))
    for j, s in enumerate(steps):
        dw = dwell_seconds(s.start, s.end)
        sat_frac[:, j] = out.seg_dwell_sat[:, j] / dw
        tv_rate[:, j] = out.seg_dwell_tv[:, j] / (limit * dw)
        size = s.size
        if size > 0:
            last_out = out.seg_out[:, j]
            # metrics._one_step: t after the last sample outside the band, minus the start
            nxt = np.minimum(last_out + 1, t.size - 1)
            settle[:, j] = np.where(last_out < 0, 0.0, t[nxt] - s.start)
            # outside the band during the dwell: not settled
            settle[last_out >= seg.dwell[j], j] = np.nan
            over[:, j] = np.maximum(0.0, out.seg_max[:, j]) / size * 100.0
        err = np.abs(out.seg_final[:, j])
        sse[:, j] = err / (size if size > 0 else 1.0) * 100.0  # metrics: % of the step size
    m = out.metrics
    diverged = out.bad >= 0
    t_bad = np.where(diverged, t[np.clip(out.bad, 0, t.size - 1)], np.nan)
    res = np.column_stack(
        [
            settle.max(axis=1), over.max(axis=1), sse.max(axis=1), m[:, 3], m[:, 4],
            m[:, 0], m[:, 1], m[:, 2], m[:, 5], sat_frac.max(axis=1), tv_rate.max(axis=1),
            t_bad,
        ]
    )  # fmt: skip
    res[diverged, :-1] = np.nan
    status = np.full(R, str(RunStatus.SETTLED), dtype=object)
    status[np.isnan(res[:, 0])] = str(RunStatus.NOT_SETTLED)
    i_sat, i_tv = RUN_METRICS.index("dwell_saturated_fraction"), RUN_METRICS.index("dwell_tv_rate")
    cycling = (res[:, i_sat] > LIMIT_CYCLE_SATURATED_FRACTION) | (
        res[:, i_tv] > LIMIT_CYCLE_TV_RATE
    )
    status[cycling] = str(RunStatus.LIMIT_CYCLE)
    unbounded = (m[:, 5] > MAX_PITCH_RAD) | (m[:, 3] > MAX_DEPTH_ERROR_M)
    status[unbounded] = str(RunStatus.UNBOUNDED)
    status[diverged] = str(RunStatus.DIVERGED)
    return res, status.astype(str)


def result_metrics(res: SimulationResult, stern_limit: float) -> dict[str, float]:
    """The :data:`RUN_METRICS` of a full result (numpy; :func:`auvcas.sim.metrics.mission_metrics`).

    Saturated time is the left-rectangle sum of the step lengths whose starting sample has
    ``|delta| >= stern_limit`` [s]; settling time is NaN if a step did not settle.
    """
    mm = mission_metrics(res)
    err = np.abs(res.z - res.z_ref)
    h = np.diff(res.t)
    sat = float(np.sum(h[np.abs(res.delta[:-1]) >= stern_limit]))
    st = mm.worst_settling_time_s
    steps = step_metrics_arrays(res.t, res.z, res.scenario.depth_steps, res.delta, stern_limit)
    sat_frac = max(s.dwell_saturated_s / s.dwell_s for s in steps)
    tv_rate = max(s.dwell_total_variation / (stern_limit * s.dwell_s) for s in steps)
    return {
        "settling_time_s": float("nan") if st is None else float(st),
        "overshoot_pct": mm.worst_overshoot_pct,
        "sse_pct": mm.worst_sse_pct,
        "max_depth_error_m": float(err.max()),
        "saturated_time_s": sat,
        "iae": mm.iae,
        "energy": mm.energy,
        "total_variation": mm.total_variation,
        "max_abs_theta_rad": float(np.abs(res.theta).max()),
        "dwell_saturated_fraction": float(sat_frac),
        "dwell_tv_rate": float(tv_rate),
        "diverged_at_s": float("nan"),
    }
