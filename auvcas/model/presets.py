"""Vehicle presets (the paper's normalised vehicle, REMUS 100) and how to pick one by name.

:data:`PRESETS` maps a short name to a factory of :class:`~auvcas.model.vehicle.Vehicle`;
:func:`auvcas.model.vehicle_file.get_vehicle` accepts such a name or the path of a TOML vehicle file
(:mod:`auvcas.model.vehicle_file`), and :func:`preset_summary` gives the key numbers of a vehicle
(mass, speeds, stern limit, net buoyancy, open-loop eigenvalues) for listings.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from auvcas.model.vehicle import Vehicle, paper_vehicle

__all__ = ["GRAVITY", "PRESETS", "preset_summary", "remus100"]

#: Gravitational acceleration used to turn Prestero's weight into a mass [m/s^2].
GRAVITY = 9.81

_PRESTERO = (
    "Prestero (2001), 'Verification of a six-degree of freedom simulation model for the "
    "REMUS autonomous underwater vehicle', MIT/WHOI MS thesis, ch. 4 tables; origin at the "
    "centre of buoyancy"
)


def remus100() -> Vehicle:
    """The REMUS 100 AUV in the diving plane, from Prestero (2001).

    All values are from the tables of ch. 4 of T. Prestero, *Verification of a six-degree
    of freedom simulation model for the REMUS autonomous underwater vehicle*, MS thesis,
    MIT/WHOI Joint Program, 2001 (also the basis of the REMUS 100 models of Fossen's MSS
    toolbox and of Hall & Anstee's trim study).  The body origin is the centre of
    buoyancy, so ``x_B = z_B = 0``.

    ===========  ======================  ===================================================
    field        value                   unit, source
    ===========  ======================  ===================================================
    weight       299                     N, Prestero ch. 4 (W)
    buoyancy     306                     N, Prestero ch. 4 (B; 7 N positively buoyant)
    mass         299 / 9.81 = 30.48      kg, W / g with g = 9.81 m/s^2
    inertia_y    3.45                    kg m^2, Prestero ch. 4 (I_yy)
    x_G, z_G     0, 0.0196               m, centre of gravity below the centre of buoyancy
    x_B, z_B     0, 0                    m, origin at the centre of buoyancy
    Z_wdot       -35.5                   kg, added mass (Prestero ch. 4, Z_wdot)
    Z_qdot       -1.93                   kg m, added mass
    M_wdot       -1.93                   kg m, added mass
    M_qdot       -4.88                   kg m^2/rad, added inertia
    Z_uw         -28.6                   kg/m, body lift + fin lift (combined Z_uw)
    Z_uq         -5.22                   kg/rad, added mass cross term + fin lift (Z_uq)
    M_uw         24.0                    kg, body + fin lift and Munk moment (M_uw)
    M_uq         -2.0                    kg m/rad, added mass cross term + fin lift (M_uq)
    Z_ww         -131                    kg/m, cross-flow drag (Z_w|w|)
    Z_qq         -0.632                  kg m/rad^2, cross-flow drag (Z_q|q|)
    M_ww         3.18                    kg, cross-flow drag (M_w|w|)
    M_qq         -188                    kg m^2/rad^2, cross-flow drag (M_q|q|)
    Z_uuds       -9.64                   kg/(m rad), stern-plane lift (Z_uu delta_s)
    M_uuds       -6.15                   kg/rad, stern-plane moment (M_uu delta_s)
    stern_limit  13.6 deg = 0.2374 rad   rad, Prestero's fin stall limit
    speed_range  (0.5, 2.5)              m/s, REMUS 100 operating speeds
    nominal      1.5                     m/s, REMUS cruise speed (Prestero's trials)
    ===========  ======================  ===================================================

    The fin coefficients are with Prestero's sign convention: a positive stern angle
    pitches the nose down (``M_uuds < 0``), so the vehicle dives.  Being 7 N buoyant, the
    vehicle has no equilibrium at ``w = q = theta = 0``; see :func:`auvcas.model.trim.trim`.

    Returns
    -------
    Vehicle
        The preset, ``name = "remus100"``.
    """
    W = 299.0
    return Vehicle(
        mass=W / GRAVITY,
        inertia_y=3.45,
        weight=W,
        buoyancy=306.0,
        x_G=0.0,
        z_G=0.0196,
        x_B=0.0,
        z_B=0.0,
        Z_wdot=-35.5,
        Z_qdot=-1.93,
        M_wdot=-1.93,
        M_qdot=-4.88,
        Z_uw=-28.6,
        Z_uq=-5.22,
        M_uw=24.0,
        M_uq=-2.0,
        Z_ww=-131.0,
        Z_qq=-0.632,
        M_ww=3.18,
        M_qq=-188.0,
        Z_uuds=-9.64,
        M_uuds=-6.15,
        stern_limit=math.radians(13.6),
        speed_range=(0.5, 2.5),
        nominal_speed=1.5,
        name="remus100",
        source=_PRESTERO,
    )


#: Vehicle presets by name.
PRESETS: dict[str, Callable[[], Vehicle]] = {"paper": paper_vehicle, "remus100": remus100}


def preset_summary(v: Vehicle) -> dict[str, Any]:
    """Key numbers of a vehicle, JSON-ready.

    Keys: ``name, source, mass [kg], inertia_y [kg m^2], net_weight [N] (W - B),
    speed_range [m/s], nominal_speed [m/s], stern_limit_rad, stern_limit_deg``,
    ``eigenvalues_origin`` (open-loop eigenvalues of the (w, q, theta) Jacobian at the
    origin and nominal speed [1/s], as ``[re, im]`` pairs) and ``trim`` (level-flight trim
    at nominal speed, :func:`auvcas.model.trim.trim`, with the eigenvalues about it; ``None`` if
    no trim exists within the stern limit).
    """
    from auvcas.core.errors import AuvcasError
    from auvcas.model.dynamics import DivingPlaneModel
    from auvcas.model.trim import trim

    model = DivingPlaneModel(v)
    U = v.nominal_speed
    eig0 = np.linalg.eigvals(model.linearize(surge=U).A)
    try:
        tr = trim(v, U)
    except AuvcasError:
        trim_info = None
    else:
        eig_t = np.linalg.eigvals(tr.plant().A)
        trim_info = {
            "w": tr.w,
            "theta": tr.theta,
            "delta": tr.delta,
            "residual": tr.residual,
            "eigenvalues": _pairs(eig_t),
        }
    return {
        "name": v.name,
        "source": v.source,
        "mass": v.mass,
        "inertia_y": v.inertia_y,
        "net_weight": v.weight - v.buoyancy,
        "speed_range": list(v.speed_range),
        "nominal_speed": U,
        "stern_limit_rad": v.stern_limit,
        "stern_limit_deg": math.degrees(v.stern_limit),
        "eigenvalues_origin": _pairs(eig0),
        "trim": trim_info,
    }


def _pairs(eig: np.ndarray) -> list[list[float]]:
    """Eigenvalues sorted by real part as ``[re, im]`` pairs."""
    eig = sorted(np.asarray(eig, dtype=complex), key=lambda z: (z.real, z.imag))
    return [[float(z.real), float(z.imag)] for z in eig]
