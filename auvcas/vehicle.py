"""Physical parameters of a diving-plane AUV (paper Eqs. 2-5) and the paper's vehicle preset.

The :class:`Vehicle` dataclass holds SI-valued coefficients and validates them on
construction; variants are made with :func:`dataclasses.replace`.  :func:`paper_vehicle`
returns the normalised preset whose Eq. 12 matrices at U = 2 m/s are the paper's printed
A and B.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

__all__ = ["Vehicle", "paper_vehicle"]


@dataclass(frozen=True, kw_only=True)
class Vehicle:
    """Diving-plane vehicle parameters (paper Eqs. 2-5, SPEC section 1).

    Heave:  ``(m - Z_wdot) w' = (W - B) cos(theta) + Z_w U w + (m + Z_q) U q + Z_ds U^2 delta``.
    Pitch:  ``(I_y - M_qdot) q' = z_B B sin(theta) + M_w U w + M_q U q + M_ds U^2 delta``.

    Parameters
    ----------
    mass : float
        Vehicle mass ``m`` [kg].
    inertia_y : float
        Pitch moment of inertia ``I_y`` [kg m^2].
    Z_wdot : float
        Heave added-mass derivative [kg]; ``mass - Z_wdot`` must be > 0.
    M_qdot : float
        Pitch added-inertia derivative [kg m^2]; ``inertia_y - M_qdot`` must be > 0.
    Z_w : float
        Heave force per unit (U w) [kg/m].
    Z_q : float
        Heave force per unit (U q), beyond the ``m U q`` Coriolis term [kg/rad].
    M_w : float
        Pitch moment per unit (U w) [kg].
    M_q : float
        Pitch moment per unit (U q) [kg m/rad].
    Z_ds : float
        Heave force per unit (U^2 delta) [kg/(m rad)].
    M_ds : float
        Pitch moment per unit (U^2 delta) [kg/rad].
    weight : float
        Weight ``W`` [N] (> 0).
    buoyancy : float
        Buoyancy ``B`` [N] (> 0).
    z_B : float
        Vertical position of the centre of buoyancy relative to the centre of gravity
        [m, positive down]; negative (CB above CG) gives a restoring pitch moment.
    stern_limit : float
        Stern-plane saturation ``|delta| <= stern_limit`` [rad] (> 0).
    source : str
        Where the numbers come from (free text, not used in computations).
    """

    mass: float
    inertia_y: float
    Z_wdot: float
    M_qdot: float
    Z_w: float
    Z_q: float
    M_w: float
    M_q: float
    Z_ds: float
    M_ds: float
    weight: float
    buoyancy: float
    z_B: float
    stern_limit: float
    source: str = ""

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "source":
                continue
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
                raise ValueError(f"Vehicle.{f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"Vehicle.{f.name} must be finite, got {value!r}")
        for name in ("mass", "inertia_y", "weight", "buoyancy", "stern_limit"):
            if getattr(self, name) <= 0:
                raise ValueError(f"Vehicle.{name} must be > 0, got {getattr(self, name)!r}")
        if self.mass - self.Z_wdot <= 0:
            raise ValueError(
                f"Vehicle.mass - Vehicle.Z_wdot must be > 0, got {self.mass - self.Z_wdot!r}"
            )
        if self.inertia_y - self.M_qdot <= 0:
            raise ValueError(
                "Vehicle.inertia_y - Vehicle.M_qdot must be > 0, "
                f"got {self.inertia_y - self.M_qdot!r}"
            )

    @property
    def heave_mass(self) -> float:
        """Effective heave mass ``m - Z_wdot`` [kg]."""
        return self.mass - self.Z_wdot

    @property
    def pitch_inertia(self) -> float:
        """Effective pitch inertia ``I_y - M_qdot`` [kg m^2]."""
        return self.inertia_y - self.M_qdot


_PAPER_U = 2.0  # surge speed [m/s] at which the paper prints A and B (Section 5)


def paper_vehicle() -> Vehicle:
    """The paper's vehicle, normalised (SPEC section 1).

    The paper prints no physical parameters, only ``A`` and ``B`` of Eq. 12 at
    U = 2 m/s (its ref. [42], the flat-fish AUV MARIUS).  Every entry of Eq. 12 is a
    coefficient divided by the effective mass ``m - Z_wdot`` (heave row) or the effective
    inertia ``I_y - M_qdot`` (pitch row), so only these ratios are identifiable.  We
    therefore normalise ``m = I_y = 1``, ``Z_wdot = M_qdot = 0`` (effective mass and inertia
    equal to 1) and back-solve every other coefficient from the printed matrices:

    ==========  =====================  ==================
    entry       printed value          coefficient
    ==========  =====================  ==================
    A11         -0.8761 = Z_w U        Z_w = -0.8761 / 2
    A12          1.4166 = (m + Z_q) U  Z_q = 1.4166/2 - 1
    A13         -0.0003 = W - B        W = 0.9997, B = 1
    A21          1.2451 = M_w U        M_w = 1.2451 / 2
    A22         -3.7165 = M_q U        M_q = -3.7165 / 2
    A23         -0.2633 = z_B B        z_B = -0.2633
    B1          -0.4027 = Z_ds U^2     Z_ds = -0.4027 / 4
    B2          -0.9331 = M_ds U^2     M_ds = -0.9331 / 4
    ==========  =====================  ==================

    Absolute mass does not matter: multiplying a whole row of Eqs. 2 or 4 by a constant
    leaves the motion unchanged.  The disturbance matrix of SPEC section 4 is already
    expressed per unit effective mass, so it needs no rescaling either.
    Stern-plane limit: +/-25 deg.

    Returns
    -------
    Vehicle
        The normalised preset.
    """
    U = _PAPER_U
    return Vehicle(
        mass=1.0,
        inertia_y=1.0,
        Z_wdot=0.0,
        M_qdot=0.0,
        Z_w=-0.8761 / U,
        Z_q=1.4166 / U - 1.0,
        M_w=1.2451 / U,
        M_q=-3.7165 / U,
        Z_ds=-0.4027 / U**2,
        M_ds=-0.9331 / U**2,
        weight=1.0 - 0.0003,
        buoyancy=1.0,
        z_B=-0.2633,
        stern_limit=math.radians(25.0),
        source="normalised back-solve of the paper's Eq. 12 at U = 2 m/s (SPEC section 1)",
    )
