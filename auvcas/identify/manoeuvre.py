"""Manoeuvre design: a stern-angle sequence that makes chosen coefficients identifiable.

Candidate open-loop stern profiles (a step, doublets and 3-2-1-1 sequences of several
periods, at fractions of the stern margin left by the trim angle) are flown on the *start*
vehicle from its level-flight trim (:func:`auvcas.model.trim.trim`) by the fit's own RK4 map,
sampled at the sensor rate with the cited sensor sigmas.  For each, the Fisher
information of the chosen coefficients is ``S^T S`` of the profiled weighted sensitivity
matrix (:mod:`auvcas.identify.uncertainty`).  The candidate with the largest smallest
singular value (E-optimal: its worst-determined direction is best determined) among those
whose pitch stays within ``max_pitch`` of the trim is returned as knots ``t:delta`` that
``auvcas simulate --controller open-loop --stern-profile`` flies (with a mission file that
starts at the trim state, :meth:`Manoeuvre.mission_toml`).  A vehicle that is open-loop
unstable (REMUS 100 in pitch) diverges from trim within a few time constants, so the
manoeuvres are short (default 10 s) and several of them make a data set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from auvcas.identify.fit import FitOptions, build_problem
from auvcas.identify.log import OUTPUTS, FlightLog, default_sigma
from auvcas.identify.parameters import coefficient_graph, parse_free
from auvcas.identify.uncertainty import sensitivity
from auvcas.model.vehicle import Vehicle

__all__ = ["Manoeuvre", "candidate_profiles", "fly_profile", "suggest_manoeuvre"]

#: Base periods of the candidate doublets and 3-2-1-1 sequences [s].
PERIODS: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0, 6.0)
#: Stern amplitudes of the candidates, as fractions of the stern limit.
AMPLITUDES: tuple[float, ...] = (0.25, 0.5, 1.0)


@dataclass(frozen=True)
class Manoeuvre:
    """A suggested stern profile and the information it carries.

    Attributes
    ----------
    kind : str
        ``"step"``, ``"doublet"`` or ``"3-2-1-1"`` with its period and amplitude.
    knots : tuple of (t [s], delta [rad])
    min_singular_value : float
        Smallest singular value of the weighted sensitivity (relative units).
    standard_errors : dict of str to float
        Predicted relative standard error per free coefficient (one log, cited noise).
    max_pitch : float
        Largest |theta| of the flown profile [rad].
    candidates : int
        How many profiles were compared.
    flyable : int
        How many of them kept the pitch within the limit.
    x0 : tuple of 4 floats
        Initial (trim) state ``(w, q, theta, z)`` the profile is flown from.
    duration : float
        Length of the manoeuvre [s].
    surge : float
        Surge speed [m/s].
    """

    kind: str
    knots: tuple[tuple[float, float], ...]
    min_singular_value: float
    standard_errors: dict[str, float]
    max_pitch: float
    candidates: int
    flyable: int
    x0: tuple[float, float, float, float]
    duration: float
    surge: float

    def profile(self) -> str:
        """The ``--stern-profile`` text ``t:delta,...`` (s, rad)."""
        return ",".join(f"{t:g}:{d:.6g}" for t, d in self.knots)

    def mission_toml(self) -> str:
        """A mission file (``simulate --mission``) starting at the trim state, constant speed."""
        x0 = ", ".join(repr(float(v)) for v in self.x0)
        return (
            f"# manoeuvre '{self.kind}', flown from the level trim at {self.surge:g} m/s\n"
            f"# auvcas simulate --controller open-loop --stern-profile {self.profile()} "
            "--mission THIS.toml --out DIR\n"
            "[mission]\n"
            f"duration = {float(self.duration)!r}\n"
            f"speed = [[0.0, {float(self.surge)!r}]]\n"
            f"x0 = [{x0}]\n"
        )


def candidate_profiles(
    stern_limit: float, duration: float, trim_delta: float = 0.0, lead: float = 1.0
) -> list[tuple[str, tuple[tuple[float, float], ...]]]:
    """Steps, doublets and 3-2-1-1 sequences about ``trim_delta`` within ``stern_limit`` [rad]."""
    out = []
    margin = stern_limit - abs(trim_delta)
    for frac in AMPLITUDES:
        a = frac * margin
        d0 = trim_delta
        out.append((f"step {a:.3g} rad", ((0.0, d0), (lead, d0 + a))))
        for P in PERIODS:
            seqs = {
                "doublet": [(1, P), (-1, P)],
                "3-2-1-1": [(1, 3 * P), (-1, 2 * P), (1, P), (-1, P)],
            }
            for name, seq in seqs.items():
                knots, t = [(0.0, d0)], lead
                for sign, dt in seq:
                    knots.append((t, d0 + sign * a))
                    t += dt
                if t >= duration:
                    continue
                knots.append((t, d0))
                out.append((f"{name} period {P:g} s, {a:.3g} rad", tuple(knots)))
    return out


def fly_profile(
    vehicle: Vehicle,
    knots: tuple[tuple[float, float], ...],
    surge: float,
    duration: float,
    rate: float = 10.0,
    substeps: int = 2,
    x0: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
) -> FlightLog:
    """Noise-free log of ``knots`` flown open loop from ``x0`` at ``surge`` (the fit's RK4 map)."""
    from auvcas.identify.fit import _step_function

    n = int(round(duration * rate)) + 1
    t = np.arange(n) / rate
    times = np.array([k[0] for k in knots])
    idx = np.searchsorted(times, t, side="right") - 1
    delta = np.where(idx >= 0, np.array([k[1] for k in knots])[np.maximum(idx, 0)], knots[0][1])
    v = np.array(ca.DM(coefficient_graph(vehicle, (), ca.DM.zeros(0)))).ravel()
    step = _step_function(substeps).mapaccum(n - 1)
    X = np.array(step(np.array(x0), delta[:-1][None, :], surge, surge, 1.0 / rate, v))
    X = np.column_stack([np.array(x0), X])
    return FlightLog(
        t=t,
        delta=delta,
        U=np.full(n, surge),
        outputs={c: X[j] for j, c in enumerate(OUTPUTS)},
        sigma={c: default_sigma(c) for c in OUTPUTS},
        name="suggested manoeuvre",
    )


def suggest_manoeuvre(
    vehicle: Vehicle,
    free: tuple[str, ...] | str,
    *,
    surge: float | None = None,
    duration: float = 10.0,
    max_pitch: float = math.radians(30.0),
    options: FitOptions | None = None,
) -> Manoeuvre:
    """The candidate stern profile that best determines ``free`` (module docstring).

    Raises
    ------
    ValueError
        No free coefficient, or no candidate keeps |theta| within ``max_pitch``.
    """
    from auvcas.core.errors import AuvcasError
    from auvcas.model.trim import trim

    free = parse_free(free)
    if not free:
        raise ValueError("--suggest-manoeuvre needs at least one free coefficient")
    U = vehicle.nominal_speed if surge is None else float(surge)
    options = options or FitOptions()
    try:
        tr = trim(vehicle, U)
        x0, d0 = (tr.w, 0.0, tr.theta, 0.0), tr.delta
    except AuvcasError:
        x0, d0 = (0.0, 0.0, 0.0, 0.0), 0.0
    best, flyable = None, 0
    cands = candidate_profiles(vehicle.stern_limit, duration, d0)
    for kind, knots in cands:
        log = fly_profile(vehicle, knots, U, duration, substeps=options.substeps, x0=x0)
        X = np.vstack([log.outputs[c] for c in OUTPUTS])
        peak = float(np.max(np.abs(X[2] - x0[2])))
        if not (np.all(np.isfinite(X)) and peak <= max_pitch):
            continue
        flyable += 1
        p = build_problem([log], vehicle, free, options)
        sens = sensitivity(p, p.r0, X)
        smin = float(sens.singular_values[-1])
        if best is None or smin > best[0]:
            se = np.sqrt(np.diag(sens.covariance_relative))[: len(free)]
            best = (smin, kind, knots, dict(zip(free, map(float, se), strict=True)), peak)
    if best is None:
        raise ValueError(
            f"no candidate stern profile keeps |theta - theta_trim| within {max_pitch:.3g} "
            f"rad over {duration:g} s at {U:g} m/s: shorten --duration"
        )
    smin, kind, knots, se, peak = best
    return Manoeuvre(kind, knots, smin, se, peak, len(cands), flyable, x0, float(duration), U)
