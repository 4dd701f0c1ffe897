"""``identify()``: logs in, an :class:`Identification` out (estimates, uncertainty, evidence).

:func:`identify` builds the multiple-shooting problem (:mod:`auvcas.identify.fit`), solves it
with IPOPT, computes the profiled sensitivity (:mod:`auvcas.identify.uncertainty`) and returns
everything a user needs to judge the fit: estimates and standard errors in SI, covariance and
correlation, singular values with the flagged directions, fit statistics per channel, the
solver's status and iterations.  :meth:`Identification.vehicle` is the identified vehicle.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from auvcas.identify.fit import (
    FitOptions,
    IdentificationError,
    Problem,
    RawSolution,
    build_problem,
    solve,
)
from auvcas.identify.log import OUTPUTS, FlightLog
from auvcas.identify.uncertainty import Direction, Sensitivity, direction_report, sensitivity
from auvcas.model.vehicle import Vehicle

__all__ = ["Identification", "identify"]


@dataclass(frozen=True, kw_only=True)
class Identification:
    """The result of :func:`identify`.

    Attributes
    ----------
    base : Vehicle
        The start (every field not free keeps its value).
    free : tuple of str
        Identified fields.
    start, estimates, standard_errors : dict of str to float
        SI, per free field.
    biases, bias_standard_errors : dict of str to float
        Estimated sensor biases (SI, per channel).
    parameters : tuple of str
        Row/column names of ``covariance`` (free fields, then ``bias_<channel>``).
    covariance, correlation : numpy.ndarray
        SI covariance and correlation of the estimates (Gauss-Newton, initial states
        profiled out).
    singular_values : numpy.ndarray
        Of the weighted sensitivity matrix (relative units), descending.
    unidentifiable : tuple of Direction
        Directions whose standard error exceeds ``options.threshold``.
    identifiable : dict of str to bool
        Per free field: relative standard error within ``options.threshold``.
    status : str
        IPOPT's return status.
    iterations : int
    cost : float
        ``1/2 chi^2`` at the optimum.
    n_residuals, n_unknowns : int
        Measured values fitted and unknowns (coefficients, biases, nodes minus constraints).
    rms_residual : dict of str to float
        RMS of ``y - x - b`` per channel over all logs (SI).
    sigma : dict of str to float
        Sensor sigma per channel (the smallest among the logs; SI).
    logs : tuple of str
    segment : float or None
    solve_time, build_time : float
        Wall times [s].
    nodes : tuple of numpy.ndarray
        The fitted states ``(4, n)`` of each log (segments joined).
    options : FitOptions
    """

    base: Vehicle
    free: tuple[str, ...]
    start: dict[str, float]
    estimates: dict[str, float]
    standard_errors: dict[str, float]
    biases: dict[str, float]
    bias_standard_errors: dict[str, float]
    parameters: tuple[str, ...]
    covariance: np.ndarray
    correlation: np.ndarray
    singular_values: np.ndarray
    unidentifiable: tuple[Direction, ...]
    identifiable: dict[str, bool]
    status: str
    iterations: int
    cost: float
    n_residuals: int
    n_unknowns: int
    rms_residual: dict[str, float]
    sigma: dict[str, float]
    logs: tuple[str, ...]
    segment: float | None
    solve_time: float
    build_time: float
    nodes: tuple[np.ndarray, ...]
    options: FitOptions

    @property
    def reduced_chi2(self) -> float:
        """``2 cost / (n_residuals - n_unknowns)``: about 1 when the sigmas and the model fit."""
        dof = self.n_residuals - self.n_unknowns
        return 2.0 * self.cost / dof if dof > 0 else float("nan")

    def vehicle(self, name: str | None = None) -> Vehicle:
        """The base vehicle with the identified fields.

        Raises
        ------
        IdentificationError
            The estimates do not make a valid vehicle (e.g. a non-positive effective mass).
        """
        try:
            return dataclasses.replace(
                self.base,
                **self.estimates,
                name=name or f"{self.base.name}-identified",
                source=(
                    f"identified from {len(self.logs)} log(s) ({', '.join(self.logs)}) with "
                    f"auvcas identify, start {self.base.name}; free {', '.join(self.free)}"
                ),
            )
        except ValueError as exc:
            raise IdentificationError(
                f"the identified coefficients are not a valid vehicle: {exc}",
                status="invalid_vehicle",
                iterations=self.iterations,
            ) from None

    def to_dict(self) -> dict:
        """JSON-ready summary (``identification.json``)."""
        return {
            "base_vehicle": self.base.name,
            "free": list(self.free),
            "start": self.start,
            "estimates": self.estimates,
            "standard_errors": self.standard_errors,
            "relative_standard_errors": {
                n: self.standard_errors[n] / abs(self.estimates[n])
                if self.estimates[n] != 0
                else None
                for n in self.free
            },
            "identifiable": self.identifiable,
            "biases": self.biases,
            "bias_standard_errors": self.bias_standard_errors,
            "parameters": list(self.parameters),
            "covariance": self.covariance,
            "correlation": self.correlation,
            "singular_values": self.singular_values,
            "unidentifiable_directions": [d.to_dict() for d in self.unidentifiable],
            "threshold_relative": self.options.threshold,
            "fit": {
                "cost": self.cost,
                "chi2": 2.0 * self.cost,
                "reduced_chi2": self.reduced_chi2,
                "n_residuals": self.n_residuals,
                "n_unknowns": self.n_unknowns,
                "rms_residual": self.rms_residual,
                "sigma": self.sigma,
            },
            "solver": {
                "name": "ipopt",
                "status": self.status,
                "iterations": self.iterations,
                "solve_time_s": self.solve_time,
                "build_time_s": self.build_time,
                "hessian": "exact (CasADi)",
            },
            "logs": list(self.logs),
            "segment_s": self.segment,
            "substeps": self.options.substeps,
        }


def _assemble(p: Problem, sol: RawSolution, sens: Sensitivity) -> Identification:
    nr = len(p.free)
    est = sol.r * p.scales
    se = sens.standard_errors
    bias = sol.bias * p.bias_scales
    estimates = {n: float(e) for n, e in zip(p.free, est, strict=True)}
    rel_se = [se[i] / abs(est[i]) if est[i] != 0 else se[i] / p.scales[i] for i in range(nr)]
    bias_full = np.zeros(4)
    for c, b in zip(p.options.biases, bias, strict=True):
        bias_full[OUTPUTS.index(c)] = b
    err = (p.Y - sol.X - bias_full[:, None]) * (p.Wt > 0)
    rms, sigma = {}, {}
    for j, c in enumerate(OUTPUTS):
        mask = p.Wt[j] > 0
        if mask.any():
            rms[c] = float(np.sqrt(np.mean(err[j, mask] ** 2)))
            sigma[c] = float(1.0 / p.Wt[j, mask].max())
    n_res = int(np.count_nonzero(p.Wt))
    n_unknowns = nr + len(bias) + 4 * len(p.layout.seg_start)
    nodes = tuple(
        sol.X[:, a : a + n] for a, n in zip(p.layout.offsets, p.layout.sizes, strict=True)
    )
    return Identification(
        base=p.base,
        free=p.free,
        start={n: float(r0 * s) for n, r0, s in zip(p.free, p.r0, p.scales, strict=True)},
        estimates=estimates,
        standard_errors={n: float(se[i]) for i, n in enumerate(p.free)},
        biases={c: float(b) for c, b in zip(p.options.biases, bias, strict=True)},
        bias_standard_errors={c: float(se[nr + i]) for i, c in enumerate(p.options.biases)},
        parameters=sens.names,
        covariance=sens.covariance,
        correlation=sens.correlation,
        singular_values=sens.singular_values,
        unidentifiable=direction_report(sens, p.options.threshold),
        identifiable={
            n: bool(math.isfinite(rel_se[i]) and rel_se[i] <= p.options.threshold)
            for i, n in enumerate(p.free)
        },
        status=sol.status,
        iterations=sol.iterations,
        cost=sol.cost,
        n_residuals=n_res,
        n_unknowns=n_unknowns,
        rms_residual=rms,
        sigma=sigma,
        logs=tuple(log.name for log in p.logs),
        segment=p.options.segment,
        solve_time=sol.solve_time,
        build_time=sol.build_time,
        nodes=nodes,
        options=p.options,
    )


def identify(
    logs: list[FlightLog] | tuple[FlightLog, ...] | FlightLog,
    base: Vehicle,
    free: tuple[str, ...] | list[str] | str,
    options: FitOptions | None = None,
) -> Identification:
    """Identify the ``free`` coefficients of ``base`` from ``logs`` (multiple shooting + IPOPT).

    Parameters
    ----------
    logs : FlightLog or sequence of FlightLog
        Manoeuvres fitted together (same vehicle; each has its own initial states).
    base : Vehicle
        Start of the fit; every field not free keeps its value.
    free : str or sequence of str
        Fields to estimate, e.g. ``"Z_uw,M_uw"``
        (:data:`~auvcas.identify.parameters.IDENTIFIABLE_FIELDS`).
        Empty: only the initial states (and biases) are fitted.
    options : FitOptions, optional

    Returns
    -------
    Identification

    Raises
    ------
    ValueError
        Bad logs or free fields (one line).
    IdentificationError
        IPOPT did not converge (its status is in the message and in ``.status``).

    Examples
    --------
    >>> from auvcas.identify import identify, load_log  # doctest: +SKIP
    >>> fit = identify([load_log("A.csv")], remus100(), "Z_uw,M_uw")  # doctest: +SKIP
    >>> fit.status  # doctest: +SKIP
    'Solve_Succeeded'
    """
    if isinstance(logs, FlightLog):
        logs = [logs]
    p = build_problem(logs, base, free, options)
    sol = solve(p)
    sens = sensitivity(p, sol.r, sol.X)
    return _assemble(p, sol, sens)
