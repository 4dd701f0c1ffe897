"""Model-based parity residual of the stern plane: observed minus modelled fin angle.

Between two control samples the controller's model of the vehicle
(:class:`~auvcas.model.dynamics.DivingPlaneModel`) says ``x3' = F(x3, U) + G(U) delta``
(``x3 = (w, q, theta)``; the dynamics are affine in the fin angle).  Integrating over one
control period ``h`` with the trapezoidal rule for the drift,

``x3_k - x3_(k-1) = h (F(x3_(k-1)) + F(x3_k)) / 2 + h G delta_bar``,

so the fin angle the motion implies over the period is the weighted least-squares solution

``delta_obs = argmin sum_i ((d_i - G_i delta) / s_i)^2``,
``d = (y_k - y_(k-1)) / h - (F(y_(k-1)) + F(y_k)) / 2``

over the rows ``w`` and ``q`` (``theta' = q`` has no fin term), weighted by the noise of
the difference quotient ``s_i = sqrt(2) sigma_i / h`` of the measurement noise sigma
(:data:`~auvcas.sim.sampled.DEFAULT_SIGMA`).  The model's fin angle ``delta_model`` is the
period mean of the nominal servo (:mod:`auvcas.model.actuator`: first-order lag, rate limit,
position limit) driven by the commands the controller sent.  The residual is

``r_k = delta_obs - delta_model`` [rad],

zero up to noise and model error on a healthy vehicle; a loss of effectiveness lambda makes
it ``(lambda - 1) delta``, a stuck fin ``delta_stuck - delta_model``, a hard-over
``+-limit - delta_model``.  This is a parity relation (it uses measurements and commands
only, no state estimate); a filter's innovation can take its place behind the same
:class:`ResidualGenerator` interface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import casadi as ca
import numpy as np

from auvcas.core._memo import Memo
from auvcas.model.actuator import DEFAULT_RATE_LIMIT, DEFAULT_TAU
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.vehicle import Vehicle

__all__ = [
    "ParityResidual",
    "ResidualGenerator",
    "ResidualSample",
    "SERVO_SUBSTEPS",
    "residual_series",
]

#: Sub-steps of the servo model per control period (each an exact lag or rate-limited ramp).
SERVO_SUBSTEPS = 10


@dataclass(frozen=True)
class ResidualSample:
    """One residual value and the fin angles behind it.

    Attributes
    ----------
    t : float
        Sample time [s] (the end of the period the residual is about).
    r : float
        Residual ``delta_obs - delta_model`` [rad].
    delta_obs : float
        Fin angle the motion implies over the period [rad].
    delta_model : float
        Period-mean fin angle of the nominal servo model [rad].
    """

    t: float
    r: float
    delta_obs: float
    delta_model: float


class ResidualGenerator(Protocol):
    """What the detector needs: one residual per control sample.

    ``update(t, y, U)`` reads the measurement at sample ``t`` (after the period in which
    the last command was held) and returns the residual of that period (None at the first
    sample); ``command(u)`` tells it the command sent at ``t``.
    """

    def update(self, t: float, y: np.ndarray, U: float) -> ResidualSample | None: ...

    def command(self, u: float) -> None: ...


def _servo_period(delta: float, u: float, h: float, tau: float, rate: float, n: int):
    """End value and period mean of the saturated-lag servo over ``h`` with ``u`` held."""
    hs = h / n
    total = 0.0
    for _ in range(n):
        start = delta
        gap = u - delta
        if abs(gap) / tau > rate:  # rate-limited ramp for (part of) the sub-step
            t_ramp = min(hs, (abs(gap) - rate * tau) / rate)
            delta += math.copysign(rate * t_ramp, gap)
            rest = hs - t_ramp
            gap = u - delta
            ramp_area = (start + delta) / 2 * t_ramp
            e = math.exp(-rest / tau)
            lag_area = u * rest - gap * tau * (1.0 - e)
            delta = u - gap * e
            total += ramp_area + lag_area
        else:
            e = math.exp(-hs / tau)
            total += u * hs - gap * tau * (1.0 - e)
            delta = u - gap * e
    return delta, total / h


_FUNCTIONS: Memo[ca.Function] = Memo("parity functions", maxsize=16)


def _parity_function(vehicle: Vehicle) -> ca.Function:
    """``parity(x3, U) -> (F, G)``: the model's drift and input column, one call per sample."""

    def build() -> ca.Function:
        model = DivingPlaneModel(vehicle)
        x3, U = ca.SX.sym("x3", 3), ca.SX.sym("U")
        return ca.Function(
            "parity", [x3, U], [model.drift(x3, U), model.input_matrix(U)], ["x3", "U"],
            ["F", "G"],
        )  # fmt: skip

    return _FUNCTIONS.get(vehicle, build)


class ParityResidual:
    """The parity residual of the module docstring, fed sample by sample.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model of the vehicle (its drift F and input column G).
    control_rate : float
        f_s [Hz]; the period is ``h = 1 / f_s``.
    sigma : sequence of 4 floats
        Measurement noise of ``(w, q, theta, z)`` used as weights (only w and q are used).
    tau, rate_limit, limit : float
        Nominal servo: time constant [s], rate limit [rad/s], position limit [rad]
        (default the vehicle's stern limit).
    """

    def __init__(
        self,
        vehicle: Vehicle,
        control_rate: float,
        sigma: tuple[float, ...],
        *,
        tau: float = DEFAULT_TAU,
        rate_limit: float = DEFAULT_RATE_LIMIT,
        limit: float | None = None,
    ) -> None:
        self._fg = _parity_function(vehicle)
        self.h = 1.0 / float(control_rate)
        s = np.asarray(sigma, dtype=float)[:2]
        self._weights = 1.0 / np.maximum(math.sqrt(2.0) * s / self.h, 1e-12) ** 2
        self.tau, self.rate_limit = float(tau), float(rate_limit)
        self.limit = float(vehicle.stern_limit if limit is None else limit)
        self._y: np.ndarray | None = None
        self._F: np.ndarray | None = None
        self._delta = 0.0
        self._u = 0.0

    def command(self, u: float) -> None:
        """The command sent at the last sample [rad] (held until the next)."""
        self._u = min(max(float(u), -self.limit), self.limit)

    def update(self, t: float, y: np.ndarray, U: float) -> ResidualSample | None:
        """Residual of the period ending at sample ``t`` [s] with measurement ``y``."""
        y = np.asarray(y, dtype=float)
        F_dm, G_dm = self._fg(y[:3], U)
        F = np.asarray(F_dm, dtype=float).ravel()
        out = None
        if self._y is not None:
            self._delta, d_model = _servo_period(
                self._delta, self._u, self.h, self.tau, self.rate_limit, SERVO_SUBSTEPS
            )
            G = np.asarray(G_dm, dtype=float).ravel()[:2]
            d = (y[:2] - self._y[:2]) / self.h - 0.5 * (F[:2] + self._F[:2])
            wG = self._weights * G
            d_obs = float(wG @ d / (wG @ G))
            out = ResidualSample(
                t=float(t), r=d_obs - d_model, delta_obs=d_obs, delta_model=d_model
            )
        self._y, self._F = y, F
        return out


def residual_series(result, generator: ResidualGenerator) -> list[ResidualSample]:
    """Residuals of a recorded sampled-data run, as the controller would have seen them.

    Parameters
    ----------
    result : SampledResult
        A run of :func:`auvcas.sim.sampled.simulate_realistic` (``t_sample, y_sample,
        u_sample``, surge speed ``U`` on the ``dt`` grid).
    generator : ResidualGenerator
        A fresh generator (e.g. :class:`ParityResidual`).
    """
    k = np.round(np.asarray(result.t_sample) / result.dt).astype(int)
    out = []
    for i, (t, y, u) in enumerate(
        zip(result.t_sample, result.y_sample, result.u_sample, strict=True)
    ):
        s = generator.update(float(t), y, float(result.U[k[i]]))
        generator.command(float(u))
        if s is not None:
            out.append(s)
    return out
