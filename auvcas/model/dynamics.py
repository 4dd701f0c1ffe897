"""CasADi model of the diving plane (paper Eqs. 2-5) and its linearisation (Eq. 12).

:class:`DivingPlaneModel` builds, once, an immutable bundle of named ``casadi.Function``
objects: the full dynamics ``x' = F(x, U) + G(U) delta`` with the surge speed ``U`` a
symbolic parameter, the drift, and the Jacobians of the (w, q, theta) dynamics.
:meth:`DivingPlaneModel.linearize` evaluates them numerically into a :class:`LinearPlant`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np

from auvcas.core._validate import finite_vector, positive_float
from auvcas.core.names import DEFAULT_SURGE
from auvcas.model.vehicle import VEHICLE_LAYOUT, Vehicle, vehicle_coefficients

__all__ = [
    "STATE_LABELS",
    "DivingPlaneModel",
    "features",
    "LinearPlant",
    "LinearizationMethod",
    "ModelFamily",
    "model_family",
]

LinearizationMethod = Literal["jacobian", "paper"]

#: State labels with units, in state order (w, q, theta, z).
STATE_LABELS: tuple[str, ...] = ("w [m/s]", "q [rad/s]", "theta [rad]", "z [m]")


@dataclass(frozen=True)
class LinearPlant:
    """Linear design plant ``x' = A x + B u``, ``y = C x`` of the (w, q, theta) dynamics (Eq. 12).

    Attributes
    ----------
    A : numpy.ndarray, shape (3, 3)
        State matrix [1/s and mixed units].
    B : numpy.ndarray, shape (3, 1)
        Input matrix (stern-plane angle [rad] to accelerations).
    C : numpy.ndarray, shape (1, 3)
        Output matrix, pitch ``(0 0 1)``.
    surge : float
        Surge speed U [m/s] of the linearisation.
    point : tuple of float
        Operating point ``(w0 [m/s], q0 [rad/s], theta0 [rad])``.
    method : {"jacobian", "paper"}
        How A and B were obtained (docs/paper-reading.md).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    surge: float
    point: tuple[float, float, float]
    method: str

    def __post_init__(self) -> None:
        for name, shape in (("A", (3, 3)), ("B", (3, 1)), ("C", (1, 3))):
            arr = np.array(getattr(self, name), dtype=float)
            if arr.shape != shape:
                raise ValueError(f"LinearPlant.{name} must have shape {shape}, got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"LinearPlant.{name} must be finite")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def B_pinv(self) -> np.ndarray:
        """Moore-Penrose pseudo-inverse of B, shape (1, 3) (paper Remark 5)."""
        return np.linalg.pinv(self.B)

    def to_statespace(self):
        """Return the plant as a ``control.StateSpace`` (requires python-control).

        Returns
        -------
        control.StateSpace
            ``(A, B, C, 0)`` with input ``delta`` [rad] and output ``theta`` [rad].
        """
        try:
            import control
        except ImportError as exc:  # pragma: no cover - control is a dependency
            raise ImportError("to_statespace() needs python-control: pip install control") from exc
        return control.ss(
            self.A,
            self.B,
            self.C,
            np.zeros((1, 1)),
            inputs=["delta"],
            outputs=["theta"],
            states=["w", "q", "theta"],
        )


class ModelFamily:
    """The diving-plane equations with every vehicle coefficient symbolic (built once).

    Functions take the runtime coefficient vector ``v`` of
    :data:`auvcas.model.vehicle.VEHICLE_LAYOUT`
    (:func:`auvcas.model.vehicle.vehicle_coefficients`), so
    one graph -- and one compiled library -- serves every vehicle and speed.

    Attributes
    ----------
    dynamics : casadi.Function
        ``dynamics(x[4], delta, U, v) -> xdot[4]`` (the equations of
        :class:`~auvcas.model.vehicle.Vehicle`; the paper's Eqs. 2-5 as a special case).
    drift : casadi.Function
        ``drift(x3[3], U, v) -> F[3]``: the (w, q, theta) dynamics at ``delta = 0``.
    input_matrix : casadi.Function
        ``input_matrix(U, v) -> G[3]``: ``x3' = F(x3, U) + G(U) delta``.
    jacobians : casadi.Function
        ``jacobians(x3[3], delta, U, v) -> (A[3x3], B[3x1])``, exact symbolic Jacobians.
    quasi_linear : casadi.Function
        ``quasi_linear(U, v) -> (A[3x3], B[3x1])``, the paper's Eq. 12 form (hydrostatics
        kept as the coefficients of cos/sin theta).
    features : casadi.Function
        ``features(x[4], U) -> phi[8]``, :func:`features`: the right-hand sides are
        ``(w', q') = A_x phi + U^2 delta b`` (:data:`~auvcas.model.vehicle.VEHICLE_LAYOUT`).
    """

    def __init__(self) -> None:
        x = ca.SX.sym("x", 4)
        delta = ca.SX.sym("delta")
        U = ca.SX.sym("U")
        vs = ca.SX.sym("v", VEHICLE_LAYOUT.size)
        c = VEHICLE_LAYOUT.unpack(vs)
        phi = features(x, U)
        self.features = ca.Function("features", [x, U], [phi], ["x", "U"], ["phi"])
        # (w', q') = Minv (R_x phi + U^2 delta (Z_uuds, M_uuds)) = A_x phi + U^2 delta b,
        # with A_x and b packed once per vehicle (vehicle_coefficients)
        u2d = U**2 * delta
        w_dot = ca.dot(c.A_x[0, :].T, phi) + c.b[0] * u2d  # Eq. 2 generalised
        q_dot = ca.dot(c.A_x[1, :].T, phi) + c.b[1] * u2d  # Eq. 4 generalised
        theta_dot = x[1]  # Eq. 5
        z_dot = -U * phi[1] + x[0] * phi[0]  # Eq. 3: -U sin(theta) + w cos(theta)
        xdot = ca.vertcat(w_dot, q_dot, theta_dot, z_dot)
        self.dynamics = ca.Function(
            "dynamics", [x, delta, U, vs], [xdot], ["x", "delta", "U", "v"], ["xdot"]
        )
        Minv = c.Minv
        x3 = ca.SX.sym("x3", 3)
        f3 = self.dynamics(ca.vertcat(x3, 0), delta, U, vs)[:3]
        self.drift = ca.Function(
            "drift", [x3, U, vs], [ca.substitute(f3, delta, 0)], ["x3", "U", "v"], ["F"]
        )
        G = ca.substitute(ca.jacobian(f3, delta), delta, 0)
        self.input_matrix = ca.Function("input_matrix", [U, vs], [G], ["U", "v"], ["G"])
        self.jacobians = ca.Function(
            "jacobians",
            [x3, delta, U, vs],
            [ca.jacobian(f3, x3), ca.jacobian(f3, delta)],
            ["x3", "delta", "U", "v"],
            ["A", "B"],
        )
        # Eq. 12: quasi-linear form, hydrostatics kept as coefficients (paper-reading.md)
        rows = ca.vertcat(
            ca.horzcat(c.Z_uw * U, c.Z_uq_m * U, c.hs_w),
            ca.horzcat(c.M_uw * U, c.M_uq_m * U, c.hs_q_sin),
        )
        A2 = ca.mtimes(Minv, rows)
        A_paper = ca.vertcat(A2, ca.horzcat(0, 1, 0))
        B_paper = ca.vertcat(ca.mtimes(Minv, ca.vertcat(c.Z_uuds, c.M_uuds)) * U**2, 0)
        self.quasi_linear = ca.Function(
            "quasi_linear", [U, vs], [A_paper, B_paper], ["U", "v"], ["A", "B"]
        )


def features(x: Any, U: Any) -> Any:
    """The state features of the heave and pitch right-hand sides (symbolic), shape (8,).

    ``phi = (cos theta, sin theta, U w, U q, w|w|, q|q|, q^2, w q)``
    (:data:`auvcas.model.vehicle.FEATURES`): every term of :class:`~auvcas.model.vehicle.Vehicle`'s
    equations except the stern plane's ``U^2 delta`` is a coefficient times one of them.
    The plant and the controller's cancellation term (:mod:`auvcas.control.base`) are
    both linear in ``phi``, so one evaluation serves both in the closed loop.
    """
    w, q, theta = x[0], x[1], x[2]
    return ca.vertcat(
        ca.cos(theta), ca.sin(theta), U * w, U * q,
        w * ca.fabs(w), q * ca.fabs(q), q * q, w * q,
    )  # fmt: skip


@functools.cache
def model_family() -> ModelFamily:
    """The one :class:`ModelFamily` of the process (built on first use, ~5 ms)."""
    return ModelFamily()


class DivingPlaneModel:
    """Nonlinear diving-plane model of one vehicle as CasADi Functions, U symbolic.

    State ``x = (w, q, theta, z)`` (heave velocity [m/s], pitch rate [rad/s], pitch [rad],
    depth [m, positive down]); input ``delta`` (stern-plane angle [rad]); parameter ``U``
    (surge speed [m/s]).  The Functions are those of :func:`model_family` with this
    vehicle's coefficients (:func:`auvcas.model.vehicle.vehicle_coefficients`) bound in.

    Parameters
    ----------
    vehicle : Vehicle
        Physical parameters.

    Attributes
    ----------
    coefficients : numpy.ndarray
        The vehicle's runtime coefficient vector (``VEHICLE_LAYOUT``).
    dynamics : casadi.Function
        ``dynamics(x[4], delta, U) -> xdot[4]`` (no saturation: the model knows
        nothing of actuators' limits; controllers apply them).
    drift : casadi.Function
        ``drift(x3[3], U) -> F[3]``: the (w, q, theta) dynamics at ``delta = 0``.
    input_matrix : casadi.Function
        ``input_matrix(U) -> G[3]``: the (w, q, theta) dynamics are affine in delta,
        ``x3' = F(x3, U) + G(U) delta``.
    jacobians : casadi.Function
        ``jacobians(x3[3], delta, U) -> (A[3x3], B[3x1])``, exact symbolic Jacobians.
    quasi_linear : casadi.Function
        ``quasi_linear(U) -> (A[3x3], B[3x1])``, the paper's Eq. 12 matrices.

    Examples
    --------
    >>> import auvcas
    >>> model = auvcas.DivingPlaneModel(auvcas.paper_vehicle())
    >>> plant = model.linearize(surge=2.0, method="paper")
    >>> round(float(plant.A[0, 0]), 4)
    -0.8761
    """

    def __init__(self, vehicle: Vehicle) -> None:
        if not isinstance(vehicle, Vehicle):
            raise ValueError(f"vehicle must be an auvcas.Vehicle, got {type(vehicle).__name__}")
        self.vehicle = vehicle
        fam = model_family()
        v = vehicle_coefficients(vehicle)
        v.setflags(write=False)
        self.coefficients = v
        x = ca.SX.sym("x", 4)
        x3 = ca.SX.sym("x3", 3)
        delta = ca.SX.sym("delta")
        U = ca.SX.sym("U")
        self.dynamics = ca.Function(
            "dynamics", [x, delta, U], [fam.dynamics(x, delta, U, v)], ["x", "delta", "U"],
            ["xdot"],
        )  # fmt: skip
        self.drift = ca.Function("drift", [x3, U], [fam.drift(x3, U, v)], ["x3", "U"], ["F"])
        self.input_matrix = ca.Function("input_matrix", [U], [fam.input_matrix(U, v)], ["U"], ["G"])
        self.jacobians = ca.Function(
            "jacobians", [x3, delta, U], list(fam.jacobians(x3, delta, U, v)),
            ["x3", "delta", "U"], ["A", "B"],
        )  # fmt: skip
        self.quasi_linear = ca.Function(
            "quasi_linear", [U], list(fam.quasi_linear(U, v)), ["U"], ["A", "B"]
        )

    def linearize(
        self,
        surge: float = DEFAULT_SURGE,
        point: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0),
        method: LinearizationMethod = "jacobian",
    ) -> LinearPlant:
        """Linearise the (w, q, theta) dynamics at a surge speed and operating point.

        Parameters
        ----------
        surge : float
            Surge speed U [m/s], finite and > 0.
        point : sequence of 3 floats
            Operating point ``(w0 [m/s], q0 [rad/s], theta0 [rad])`` (input delta0 = 0; the
            dynamics are affine in delta so B does not depend on it).
        method : {"jacobian", "paper"}
            ``"jacobian"``: exact CasADi Jacobians at the point.  ``"paper"``: the
            quasi-linear matrices of Eq. 12 (independent of the point).  At theta0 = 0 the
            two differ only in A13 (docs/paper-reading.md).

        Returns
        -------
        LinearPlant
            A, B, C = (0 0 1) and the inputs that produced them.

        Raises
        ------
        ValueError
            If ``surge`` is not finite and > 0, ``point`` is not three finite numbers, or
            ``method`` is unknown.
        """
        U = positive_float("surge", surge)
        p = finite_vector("point", point, 3)
        if method == "jacobian":
            A, B = self.jacobians(p, 0.0, U)
        elif method == "paper":
            A, B = self.quasi_linear(U)
        else:
            raise ValueError(f"method must be 'jacobian' or 'paper', got {method!r}")
        return LinearPlant(
            A=np.array(A, dtype=float),
            B=np.array(B, dtype=float).reshape(3, 1),
            C=np.array([[0.0, 0.0, 1.0]]),
            surge=U,
            point=(float(p[0]), float(p[1]), float(p[2])),
            method=method,
        )
