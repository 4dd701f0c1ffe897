"""Disturbance and uncertainty data of the paper's scenarios 2 and 3 (docs/paper-reading.md).

``D_i``, ``D_o`` enter the LMIs of Theorems 3-4 and the perturbed plant
``x' = ... + D_i omega(t)``; ``M``, ``N`` define the norm-bounded uncertainty
``Delta A = M Delta(t) N`` of Theorem 4.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from auvcas.core._validate import finite_float
from auvcas.core.paper import load_paper_values

__all__ = ["DisturbanceModel", "UncertaintyModel"]


@dataclass(frozen=True, kw_only=True)
class DisturbanceModel:
    """Input/output disturbance matrices of Theorem 3 (paper Case 2; docs/paper-reading.md).

    ``D_i = [[g1, 0, 0], [g2, eps, 0], [0, 0, eps]]`` (already per unit effective mass /
    inertia), ``D_o = (0, W_u, 0)``.  None of the four numbers is printed in the paper;
    the defaults are ours.

    Parameters
    ----------
    g1 : float
        Heave disturbance coefficient [m/s^2 per unit omega].
    g2 : float
        Pitch disturbance coefficient [rad/s^2 per unit omega].
    eps : float
        Sensor-noise coefficient [-].
    W_u : float
        Output disturbance associated with the control input [rad per unit omega].
    amplitude, phase : float
        The simulated ``omega(t) = amplitude sin(t + phase) (1, 1, 1)`` [-, rad]; default
        1 and 0, the paper's ``sin(t) (1, 1, 1)`` (sampled by Monte Carlo campaigns).
    """

    g1: float = 0.01
    g2: float = 0.01
    eps: float = 0.001
    W_u: float = 0.01
    amplitude: float = 1.0
    phase: float = 0.0

    def __post_init__(self) -> None:
        for name in ("g1", "g2", "eps", "W_u", "amplitude", "phase"):
            object.__setattr__(
                self, name, finite_float(f"DisturbanceModel.{name}", getattr(self, name))
            )

    @property
    def Di(self) -> np.ndarray:
        """Input disturbance matrix D_i, shape (3, 3)."""
        return np.array([[self.g1, 0.0, 0.0], [self.g2, self.eps, 0.0], [0.0, 0.0, self.eps]])

    @property
    def Do(self) -> np.ndarray:
        """Output disturbance matrix D_o, shape (1, 3)."""
        return np.array([[0.0, self.W_u, 0.0]])


@dataclass(frozen=True, kw_only=True)
class UncertaintyModel:
    """Norm-bounded uncertainty ``Delta A = M Delta N`` of Theorem 4 (paper Case 3).

    Defaults: ``M = I`` and ``N`` as printed in the paper (10 % uncertainty level).
    The simulated realisation is ``Delta(t) = diag(sin(f_i t + phi_i))`` (``||Delta(t)|| <=
    1``) with ``frequencies = (f_1, f_2, f_3)`` [rad/s] and ``phases = (phi_1, phi_2,
    phi_3)`` [rad]; the defaults ``(1, 1, 2)`` and ``(0, pi/2, 0)`` give the paper's
    ``diag(sin t, cos t, sin 2t)`` (sampled by Monte Carlo campaigns).
    """

    M: np.ndarray | None = None
    N: np.ndarray | None = None
    frequencies: tuple[float, float, float] = (1.0, 1.0, 2.0)
    phases: tuple[float, float, float] = (0.0, math.pi / 2, 0.0)

    def __post_init__(self) -> None:
        for name in ("frequencies", "phases"):
            vals = tuple(
                finite_float(f"UncertaintyModel.{name}[{i}]", v)
                for i, v in enumerate(getattr(self, name))
            )
            if len(vals) != 3:
                raise ValueError(f"UncertaintyModel.{name} must have 3 entries, got {len(vals)}")
            object.__setattr__(self, name, vals)
        case = load_paper_values()["lmi_results"]["uncertain"]
        for name, default in (("M", case["M"]), ("N", case["N"])):
            value = getattr(self, name)
            arr = np.array(default if value is None else value, dtype=float)
            if arr.shape != (3, 3):
                raise ValueError(f"UncertaintyModel.{name} must be 3x3, got shape {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"UncertaintyModel.{name} must be finite")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
