"""Trim (steady straight flight) of a diving-plane vehicle at a surge speed.

A vehicle whose weight and buoyancy differ (``W != B``) or whose centres of gravity and
buoyancy are not on one vertical (``x_G != x_B``) has no equilibrium at
``w = q = theta = 0``: holding depth needs a pitch angle, a heave velocity and a stern
angle.  :func:`trim` finds them with a CasADi Newton rootfinder on the heave and pitch
rows of the model and returns a :class:`Trim` carrying its residual, and the linear plant
about it (:meth:`Trim.plant`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from auvcas.core._validate import finite_float, positive_float
from auvcas.core.errors import AuvcasError
from auvcas.model.dynamics import DivingPlaneModel, LinearPlant, model_family
from auvcas.model.vehicle import VEHICLE_LAYOUT, Vehicle, vehicle_coefficients

__all__ = ["RESIDUAL_TOL", "Trim", "TrimError", "trim"]

#: Largest accepted trim residual: max |w'| [m/s^2], |q'| [rad/s^2], |z'| [m/s] (path).
RESIDUAL_TOL = 1e-10


class TrimError(AuvcasError):
    """No trim exists (or none was found) within the stern limit at the given speed."""


@dataclass(frozen=True)
class Trim:
    """A steady straight-flight point of the (w, q, theta) dynamics.

    Attributes
    ----------
    vehicle : Vehicle
    surge : float
        Surge speed U [m/s].
    w : float
        Heave velocity [m/s].
    q : float
        Pitch rate [rad/s], always 0.
    theta : float
        Pitch angle [rad].
    delta : float
        Stern-plane angle [rad], within the stern limit.
    gamma : float
        Flight-path angle [rad] (climb positive): ``z' = -U sin(theta) + w cos(theta)``
        equals ``-sqrt(U^2 + w^2) sin(gamma)``; 0 is level flight.
    residual : float
        ``max(|w'|, |q'|, |path error|)`` at the trim [m/s^2, rad/s^2, m/s], <= 1e-10.
    """

    vehicle: Vehicle
    surge: float
    w: float
    q: float
    theta: float
    delta: float
    gamma: float
    residual: float

    @property
    def point(self) -> tuple[float, float, float]:
        """Operating point ``(w, q, theta)`` of :meth:`DivingPlaneModel.linearize`."""
        return (self.w, self.q, self.theta)

    @property
    def x0(self) -> tuple[float, float, float, float]:
        """The trim as an initial state ``(w, q, theta, z = 0)``."""
        return (self.w, self.q, self.theta, 0.0)

    def plant(self) -> LinearPlant:
        """Jacobian linearisation about the trim.

        The model is affine in delta, so ``A`` and ``B`` at ``delta = self.delta`` equal
        those :meth:`DivingPlaneModel.linearize` returns at ``delta = 0``.
        """
        return DivingPlaneModel(self.vehicle).linearize(surge=self.surge, point=self.point)


@functools.cache
def _solvers() -> dict[str, ca.Function]:
    """Newton rootfinders of the two trim problems (built once).

    ``path``: unknowns ``(theta, delta)``, parameters ``(U, gamma, v)``, with
    ``w = U tan(theta - gamma)`` (angle of attack ``theta - gamma``).
    ``pitch``: unknowns ``(w, delta)``, parameters ``(U, theta, v)``.
    Residual: the (w, q) accelerations at ``q = 0``.
    """
    fam = model_family()
    y = ca.SX.sym("y", 2)
    U = ca.SX.sym("U")
    a = ca.SX.sym("a")  # gamma (path) or theta (pitch)
    v = ca.SX.sym("v", VEHICLE_LAYOUT.size)
    p = ca.vertcat(U, a, v)
    opts = {"abstol": 1e-14, "max_iter": 50, "error_on_fail": False}
    out = {}
    theta = y[0]
    w = U * ca.tan(theta - a)
    r = fam.dynamics(ca.vertcat(w, 0, theta, 0), y[1], U, v)[:2]
    out["path"] = ca.rootfinder("trim_path", "newton", ca.Function("r", [y, p], [r]), opts)
    w = y[0]
    r = fam.dynamics(ca.vertcat(w, 0, a, 0), y[1], U, v)[:2]
    out["pitch"] = ca.rootfinder("trim_pitch", "newton", ca.Function("r", [y, p], [r]), opts)
    return out


def trim(
    vehicle: Vehicle,
    surge: float,
    *,
    gamma: float = 0.0,
    theta: float | None = None,
) -> Trim:
    """Trim of ``vehicle`` at surge speed ``surge``: ``w' = q' = 0`` with ``q = 0``.

    Two problems (Prestero 2001 ch. 4; Fossen 2021 section 8 gives the equations):

    * ``theta=None`` (default): straight flight along flight-path angle ``gamma``
      (0 = level, ``z' = -U sin(theta) + w cos(theta) = 0``).  Unknowns ``theta`` and
      ``delta``, with ``w = U tan(theta - gamma)``.
    * ``theta`` given: flight at that pitch.  Unknowns ``w`` and ``delta``; the depth
      rate follows (the vehicle climbs or dives).

    Both solve the heave and pitch rows of the model (:class:`~auvcas.model.vehicle.Vehicle`'s
    equations) with CasADi's Newton ``rootfinder`` from the origin, then check the
    residual in floating point (<= :data:`RESIDUAL_TOL`).

    Parameters
    ----------
    vehicle : Vehicle
    surge : float
        Surge speed U [m/s], > 0.
    gamma : float
        Flight-path angle [rad] (climb positive), ``|gamma| < pi/2``; ignored when
        ``theta`` is given.
    theta : float, optional
        Pitch target [rad], ``|theta| < pi/2``.

    Returns
    -------
    Trim

    Raises
    ------
    ValueError
        Bad arguments (both ``gamma != 0`` and ``theta``, non-finite values).
    TrimError
        The rootfinder did not converge, the residual is above the tolerance, or the trim
        needs a stern angle beyond the stern limit (the message names the speed).

    Examples
    --------
    >>> from auvcas.model.presets import remus100
    >>> tr = trim(remus100(), 1.5)
    >>> tr.residual <= 1e-10, abs(tr.delta) < remus100().stern_limit
    (True, True)
    """
    if not isinstance(vehicle, Vehicle):
        raise ValueError(f"vehicle must be an auvcas.Vehicle, got {type(vehicle).__name__}")
    U = positive_float("surge", surge)
    gamma = finite_float("gamma", gamma)
    if theta is not None:
        theta = finite_float("theta", theta)
        if gamma != 0.0:
            raise ValueError("give either a flight-path angle gamma or a pitch theta, not both")
        if not abs(theta) < math.pi / 2:
            raise ValueError(f"theta must be within (-pi/2, pi/2), got {theta!r}")
    elif not abs(gamma) < math.pi / 2:
        raise ValueError(f"gamma must be within (-pi/2, pi/2), got {gamma!r}")
    v = vehicle_coefficients(vehicle)
    mode = "path" if theta is None else "pitch"
    a = gamma if theta is None else theta
    where = f"{vehicle.name} at U = {U:g} m/s"
    y = np.asarray(_solvers()[mode](np.zeros(2), np.concatenate([[U, a], v])), dtype=float)
    y = y.ravel()
    if not np.all(np.isfinite(y)):
        raise TrimError(f"no trim found for {where} (Newton iteration diverged)")
    if mode == "path":
        th, delta = float(y[0]), float(y[1])
        w = U * math.tan(th - gamma)
    else:
        th, w, delta = theta, float(y[0]), float(y[1])
    xdot = np.asarray(model_family().dynamics([w, 0.0, th, 0.0], delta, U, v), dtype=float)
    xdot = xdot.ravel()
    path = 0.0
    if mode == "path":  # z' against the flight path's depth rate
        path = xdot[3] + math.hypot(U, w) * math.sin(gamma)
    residual = float(max(abs(xdot[0]), abs(xdot[1]), abs(path)))
    if not residual <= RESIDUAL_TOL:
        raise TrimError(f"no trim found for {where}: residual {residual:.3g} > {RESIDUAL_TOL:g}")
    if not abs(th) < math.pi / 2:
        raise TrimError(f"no trim found for {where}: pitch {th:.4g} rad is not in (-pi/2, pi/2)")
    if abs(delta) > vehicle.stern_limit:
        raise TrimError(
            f"no trim within the stern limit for {where}: needs delta = {delta:.4g} rad "
            f"({math.degrees(delta):.3g} deg), limit {math.degrees(vehicle.stern_limit):.3g} deg"
        )
    return Trim(
        vehicle=vehicle,
        surge=U,
        w=float(w),
        q=0.0,
        theta=float(th),
        delta=delta,
        gamma=gamma
        if mode == "path"
        else math.atan2(-xdot[3], U * math.cos(th) + w * math.sin(th)),
        residual=residual,
    )
