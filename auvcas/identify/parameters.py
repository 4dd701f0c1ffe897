"""Identifiable vehicle fields, and the model coefficient vector as a CasADi graph of them.

The model graph (:class:`auvcas.model.dynamics.ModelFamily`) takes the runtime vector of
:data:`auvcas.model.vehicle.VEHICLE_LAYOUT`, which :func:`auvcas.model.vehicle.vehicle_coefficients`
computes in numpy from a :class:`~auvcas.model.vehicle.Vehicle`.  :func:`coefficient_graph`
is the same map written with CasADi operations, so the fit differentiates the trajectory
exactly with respect to the vehicle's own fields (``Z_uw``, ``M_uq``, ...), not the derived
entries.  The fit works in relative units ``r = value / scale`` (:func:`field_scale`), so all
unknowns are of order one.
"""

from __future__ import annotations

import dataclasses
import difflib

import casadi as ca
import numpy as np

from auvcas.model.vehicle import VEHICLE_LAYOUT, Vehicle

__all__ = ["IDENTIFIABLE_FIELDS", "coefficient_graph", "field_scale", "parse_free"]

#: Vehicle fields the fit may free (every physical number but the limits and speeds).
IDENTIFIABLE_FIELDS: tuple[str, ...] = tuple(
    f.name
    for f in dataclasses.fields(Vehicle)
    if f.name not in ("name", "source", "stern_limit", "speed_range", "nominal_speed")
)


def parse_free(text: str | list[str] | tuple[str, ...]) -> tuple[str, ...]:
    """The free fields of ``"Z_uw,M_uw,..."`` (or a sequence), checked and de-duplicated.

    Raises
    ------
    ValueError
        One line naming an unknown or repeated field (with the nearest valid name).
    """
    items = text.split(",") if isinstance(text, str) else list(text)
    names = [str(s).strip() for s in items if str(s).strip()]
    for name in names:
        if name not in IDENTIFIABLE_FIELDS:
            near = difflib.get_close_matches(name, IDENTIFIABLE_FIELDS, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise ValueError(
                f"unknown free coefficient {name!r}{hint}; identifiable fields: "
                f"{', '.join(IDENTIFIABLE_FIELDS)}"
            )
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"free coefficient(s) given twice: {', '.join(dup)}")
    return tuple(names)


def field_scale(vehicle: Vehicle, name: str) -> float:
    """Scale of field ``name`` in the fit: ``|value|`` of the start, or 1 SI unit if it is 0."""
    value = abs(float(getattr(vehicle, name)))
    return value if value > 0 else 1.0


def coefficient_graph(vehicle: Vehicle, free: tuple[str, ...], r: ca.SX | ca.MX):
    """``VEHICLE_LAYOUT`` vector of ``vehicle`` with fields ``free[i] = scale_i r[i]`` (symbolic).

    Parameters
    ----------
    vehicle : Vehicle
        Supplies every field that is not free.
    free : tuple of str
        Names in :data:`IDENTIFIABLE_FIELDS`.
    r : casadi.SX or casadi.MX, shape (len(free),)
        Relative values ``field / field_scale(vehicle, field)``.

    Returns
    -------
    casadi expression, shape (VEHICLE_LAYOUT.size,)
        Equal to :func:`auvcas.model.vehicle.vehicle_coefficients` of the vehicle with those
        fields (the inverse of the 2x2 mass matrix is the adjugate over the determinant).
    """
    f = {n: float(getattr(vehicle, n)) for n in IDENTIFIABLE_FIELDS}
    for i, name in enumerate(free):
        f[name] = field_scale(vehicle, name) * r[i]
    m = f["mass"]
    c = {
        "hs_w": f["weight"] - f["buoyancy"],
        "hs_q_sin": -(f["z_G"] * f["weight"] - f["z_B"] * f["buoyancy"]),
        "hs_q_cos": -(f["x_G"] * f["weight"] - f["x_B"] * f["buoyancy"]),
        "Z_uw": f["Z_uw"],
        "Z_uq_m": f["Z_uq"] + m,
        "Z_uuds": f["Z_uuds"],
        "Z_ww": f["Z_ww"],
        "Z_qq": f["Z_qq"],
        "Z_q2": m * f["z_G"],
        "M_uw": f["M_uw"],
        "M_uq_m": f["M_uq"] - m * f["x_G"],
        "M_uuds": f["M_uuds"],
        "M_ww": f["M_ww"],
        "M_qq": f["M_qq"],
        "M_wq": -m * f["z_G"],
    }
    m11 = m - f["Z_wdot"]
    m12 = -(m * f["x_G"] + f["Z_qdot"])
    m21 = -(m * f["x_G"] + f["M_wdot"])
    m22 = f["inertia_y"] - f["M_qdot"]
    det = m11 * m22 - m12 * m21
    Minv = ca.vertcat(ca.horzcat(m22, -m12), ca.horzcat(-m21, m11)) / det
    R_x = ca.vertcat(
        ca.horzcat(c["hs_w"], 0, c["Z_uw"], c["Z_uq_m"], c["Z_ww"], c["Z_qq"], c["Z_q2"], 0),
        ca.horzcat(c["hs_q_cos"], c["hs_q_sin"], c["M_uw"], c["M_uq_m"], c["M_ww"], c["M_qq"],
                   0, c["M_wq"]),
    )  # fmt: skip
    b = ca.mtimes(Minv, ca.vertcat(c["Z_uuds"], c["M_uuds"]))
    parts = {"Minv": Minv, **c, "A_x": ca.mtimes(Minv, R_x), "b": b}
    out = []
    for name in VEHICLE_LAYOUT.names:
        val = parts[name]
        if isinstance(val, float | int | np.floating):
            val = ca.DM(val)
        out.append(ca.vec(val.T))  # the layout stores matrices row-major
    return ca.vertcat(*out)
