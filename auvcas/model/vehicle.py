"""Physical parameters of a diving-plane AUV (standard longitudinal equations) and presets.

The :class:`Vehicle` dataclass holds the SI coefficients of the longitudinal (heave,
pitch) equations of Prestero (2001) and Fossen (2021, section 8) restricted to
``(w, q, theta, z)`` at a prescribed surge speed ``u = U(t)``, validated on construction;
variants are made with :func:`dataclasses.replace`.  :func:`paper_vehicle` returns the
paper's normalised preset (its Eqs. 2-5 are the special case with no added-mass cross
terms, no cross-flow drag and the body origin at the centre of gravity).
:func:`vehicle_coefficients` turns a vehicle into the runtime coefficient vector of the
model graph (:data:`VEHICLE_LAYOUT`), so one compiled library serves every vehicle.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, fields

import numpy as np

from auvcas.core.layout import Layout
from auvcas.core.names import DEFAULT_SURGE

__all__ = [
    "FEATURES",
    "VEHICLE_LAYOUT",
    "Vehicle",
    "coefficient_hash",
    "paper_vehicle",
    "vehicle_coefficients",
]

#: Longest ``name`` and ``source`` [characters]: they are printed in every output.
MAX_TEXT = {"name": 64, "source": 2000}


def _check_text(field: str, value: object) -> None:
    """``Vehicle.name``/``source`` must be short printable text (no terminal escape codes
    or other control characters reach the outputs)."""
    if not isinstance(value, str):
        raise ValueError(f"Vehicle.{field} must be a string")
    if len(value) > MAX_TEXT[field]:
        raise ValueError(
            f"Vehicle.{field} has {len(value)} characters, over the limit of {MAX_TEXT[field]}"
        )
    if not value.isprintable():
        bad = next(c for c in value if not c.isprintable())
        raise ValueError(
            f"Vehicle.{field} holds the control character {bad!r}: only printable text"
        )


#: Fields that are numbers (everything but ``name`` and ``source``).
_TEXT_FIELDS = ("name", "source")

#: Largest magnitude of any coefficient [SI] and smallest mass, inertia, weight and
#: buoyancy: beyond these no vehicle is physical, and the model's matrices would overflow.
_MAX_MAGNITUDE = 1e15
_MIN_MASS = 1e-9


@dataclass(frozen=True, kw_only=True)
class Vehicle:
    """Longitudinal (diving-plane) vehicle parameters, SI units.

    With ``u`` the prescribed surge speed [m/s] and ``x = (w, q, theta, z)``::

        (m - Z_wdot) w' - (m x_G + Z_qdot) q' = (W - B) cos(theta) + Z_uw u w + (Z_uq + m) u q
                                                + Z_uuds u^2 delta + Z_ww w|w| + Z_qq q|q|
                                                + m z_G q^2
        -(m x_G + M_wdot) w' + (I_y - M_qdot) q' = -(z_G W - z_B B) sin(theta)
                                                - (x_G W - x_B B) cos(theta) + M_uw u w
                                                + (M_uq - m x_G) u q + M_uuds u^2 delta
                                                + M_ww w|w| + M_qq q|q| - m z_G w q
        theta' = q,   z' = -u sin(theta) + w cos(theta)

    (Prestero 2001, ch. 3-4; Fossen 2021, section 8.)  The paper's Eqs. 2-5 are the case
    ``Z_qdot = M_wdot = x_G = x_B = z_G = 0`` and no quadratic drag, with the paper's
    ``Z_w, Z_q, M_w, M_q, Z_ds, M_ds`` read as ``Z_uw, Z_uq, M_uw, M_uq, Z_uuds, M_uuds``
    and its ``z_B`` as the centre of buoyancy below the centre of gravity.

    Parameters
    ----------
    mass : float
        Vehicle mass ``m`` [kg], > 0.
    inertia_y : float
        Pitch moment of inertia ``I_y`` about the body origin [kg m^2], > 0.
    weight, buoyancy : float
        Weight ``W`` and buoyancy ``B`` [N], > 0.
    x_G, z_G : float
        Centre of gravity in body axes [m] (x forward, z down), relative to the body origin.
    x_B, z_B : float
        Centre of buoyancy in body axes [m].
    Z_wdot, Z_qdot : float
        Heave added mass [kg] and added-mass coupling [kg m].
    M_wdot, M_qdot : float
        Pitch added-mass coupling [kg m] and added inertia [kg m^2/rad].
    Z_uw, Z_uq : float
        Heave body lift and added-mass cross terms [kg/m], [kg/rad].
    M_uw, M_uq : float
        Pitch body lift (Munk) moment [kg] and cross term [kg m/rad].
    Z_ww, Z_qq : float
        Heave cross-flow drag [kg/m], [kg m/rad^2] (default 0).
    M_ww, M_qq : float
        Pitch cross-flow drag [kg], [kg m^2/rad^2] (default 0).
    Z_uuds, M_uuds : float
        Stern-plane (fin) lift [kg/(m rad)] and moment [kg/rad] per ``u^2 delta``.
    stern_limit : float
        Stern-plane saturation ``|delta| <= stern_limit`` [rad], ``0 < stern_limit < pi/2``
        (a larger value is taken for degrees given as radians and rejected).
    speed_range : tuple of float
        Surge speeds the coefficients are valid for ``(min, max)`` [m/s].
    nominal_speed : float
        Design speed [m/s], inside ``speed_range``.
    name : str
        Short name (``"paper"``, ``"remus100"``, ...).
    source : str
        Where the numbers come from (free text, not used in computations).

    The effective mass matrix ``[[m - Z_wdot, -(m x_G + Z_qdot)], [-(m x_G + M_wdot),
    I_y - M_qdot]]`` must be positive definite.
    """

    mass: float
    inertia_y: float
    weight: float
    buoyancy: float
    Z_wdot: float
    M_qdot: float
    Z_uw: float
    Z_uq: float
    M_uw: float
    M_uq: float
    Z_uuds: float
    M_uuds: float
    stern_limit: float
    x_G: float = 0.0
    z_G: float = 0.0
    x_B: float = 0.0
    z_B: float = 0.0
    Z_qdot: float = 0.0
    M_wdot: float = 0.0
    Z_ww: float = 0.0
    Z_qq: float = 0.0
    M_ww: float = 0.0
    M_qq: float = 0.0
    speed_range: tuple[float, float] = (0.5, 3.0)
    nominal_speed: float = DEFAULT_SURGE
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name in _TEXT_FIELDS:
                _check_text(f.name, getattr(self, f.name))
                continue
            if f.name == "speed_range":
                continue
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
                raise ValueError(f"Vehicle.{f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"Vehicle.{f.name} must be finite, got {value!r}")
            if abs(value) > _MAX_MAGNITUDE:
                raise ValueError(
                    f"Vehicle.{f.name} = {value!r} is beyond +/-{_MAX_MAGNITUDE:g} (SI): not a "
                    "physical coefficient"
                )
            object.__setattr__(self, f.name, float(value))
        for name in ("mass", "inertia_y", "weight", "buoyancy", "stern_limit", "nominal_speed"):
            if getattr(self, name) <= 0:
                raise ValueError(f"Vehicle.{name} must be > 0, got {getattr(self, name)!r}")
        if not self.stern_limit < math.pi / 2:
            raise ValueError(
                f"Vehicle.stern_limit = {self.stern_limit!r} rad is >= pi/2 (90 deg): is it in "
                f"degrees? {self.stern_limit:g} deg = {math.radians(self.stern_limit):.6g} rad "
                f'(in a vehicle file write stern_limit = "{self.stern_limit:g} deg")'
            )
        for name in ("mass", "inertia_y", "weight", "buoyancy"):
            if getattr(self, name) < _MIN_MASS:
                raise ValueError(
                    f"Vehicle.{name} = {getattr(self, name)!r} is below {_MIN_MASS:g} (SI): "
                    "not a physical vehicle"
                )
        rng = self.speed_range
        if (
            isinstance(rng, str)
            or len(tuple(rng)) != 2
            or not all(isinstance(v, int | float) and math.isfinite(v) for v in rng)
            or not 0 < rng[0] < rng[1]
        ):
            raise ValueError(
                f"Vehicle.speed_range must be two finite speeds 0 < min < max, got {rng!r}"
            )
        object.__setattr__(self, "speed_range", (float(rng[0]), float(rng[1])))
        if not rng[0] <= self.nominal_speed <= rng[1]:
            raise ValueError(
                f"Vehicle.nominal_speed {self.nominal_speed!r} is outside speed_range {rng!r}"
            )
        if self.heave_mass <= 0:
            raise ValueError(f"Vehicle.mass - Vehicle.Z_wdot must be > 0, got {self.heave_mass!r}")
        if self.pitch_inertia <= 0:
            raise ValueError(
                f"Vehicle.inertia_y - Vehicle.M_qdot must be > 0, got {self.pitch_inertia!r}"
            )
        M = self.mass_matrix
        with np.errstate(over="ignore", invalid="ignore"):
            det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
        if not (np.all(np.isfinite(M)) and math.isfinite(det) and det > 0):
            raise ValueError(
                "the effective mass matrix [[m - Z_wdot, -(m x_G + Z_qdot)], "
                "[-(m x_G + M_wdot), I_y - M_qdot]] must be finite with a positive determinant"
            )
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            Minv_ok = np.all(np.isfinite(_inverse_mass(M)))
        if not Minv_ok:
            raise ValueError(
                "the effective mass matrix is too close to singular to invert in floating "
                f"point (mass = {self.mass!r}, inertia_y = {self.inertia_y!r})"
            )

    @property
    def heave_mass(self) -> float:
        """Effective heave mass ``m - Z_wdot`` [kg]."""
        return self.mass - self.Z_wdot

    @property
    def pitch_inertia(self) -> float:
        """Effective pitch inertia ``I_y - M_qdot`` [kg m^2]."""
        return self.inertia_y - self.M_qdot

    @property
    def mass_matrix(self) -> np.ndarray:
        """Effective 2x2 mass matrix of the (w, q) equations [kg, kg m; kg m, kg m^2]."""
        mx = self.mass * self.x_G
        return np.array(
            [[self.heave_mass, -(mx + self.Z_qdot)], [-(mx + self.M_wdot), self.pitch_inertia]]
        )


#: The state features of the heave and pitch right-hand sides, in order: the rows are
#: ``r = R_x phi(x, U) + U^2 delta (Z_uuds, M_uuds)`` with ``phi = (cos theta, sin theta,
#: U w, U q, w|w|, q|q|, q^2, w q)`` (:func:`auvcas.model.dynamics.features`).
FEATURES: tuple[str, ...] = ("cos_theta", "sin_theta", "Uw", "Uq", "w|w|", "q|q|", "q^2", "wq")

#: Runtime coefficients of the model graph (:func:`vehicle_coefficients`): the inverse
#: mass matrix, each right-hand-side coefficient of :class:`Vehicle`'s equations, and the
#: derived ``A_x = Minv R_x`` (2 x 8, per :data:`FEATURES`) and ``b = Minv (Z_uuds,
#: M_uuds)`` with which the model evaluates ``(w', q') = A_x phi + U^2 delta b`` -- computed
#: once per run here instead of at every step of the compiled loop.
VEHICLE_LAYOUT = Layout(
    "vehicle",
    [
        ("Minv", (2, 2)),  # inverse effective mass matrix
        ("hs_w", 1),  # W - B [N]
        ("hs_q_sin", 1),  # -(z_G W - z_B B) [N m]
        ("hs_q_cos", 1),  # -(x_G W - x_B B) [N m]
        ("Z_uw", 1),
        ("Z_uq_m", 1),  # Z_uq + m
        ("Z_uuds", 1),
        ("Z_ww", 1),
        ("Z_qq", 1),
        ("Z_q2", 1),  # m z_G
        ("M_uw", 1),
        ("M_uq_m", 1),  # M_uq - m x_G
        ("M_uuds", 1),
        ("M_ww", 1),
        ("M_qq", 1),
        ("M_wq", 1),  # -m z_G
        ("A_x", (2, len(FEATURES))),  # Minv R_x [1/s^2 per feature unit]
        ("b", 2),  # Minv (Z_uuds, M_uuds)
    ],
)


def _inverse_mass(M: np.ndarray) -> np.ndarray:
    """Inverse of the 2x2 effective mass matrix; exactly ``1 / m_ii`` when it is diagonal."""
    if M[0, 1] == 0.0 and M[1, 0] == 0.0:
        return np.diag([1.0 / M[0, 0], 1.0 / M[1, 1]])
    det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    return np.array([[M[1, 1], -M[0, 1]], [-M[1, 0], M[0, 0]]]) / det


def coefficient_hash(v: Vehicle) -> str:
    """``"sha256:<hex>"`` of the vehicle's dynamics: its runtime coefficients and stern limit.

    Identifies the vehicle a gain file was certified for by what it *is*, not by its name:
    two vehicles with the same coefficients (float64 bytes of :func:`vehicle_coefficients`
    and ``stern_limit``) share a hash, a renamed copy keeps it, and any changed
    coefficient changes it.
    """
    data = np.ascontiguousarray(vehicle_coefficients(v), dtype="<f8").tobytes()
    data += np.array([v.stern_limit], dtype="<f8").tobytes()
    return "sha256:" + hashlib.sha256(data).hexdigest()


def vehicle_coefficients(v: Vehicle) -> np.ndarray:
    """The runtime coefficient vector of ``v`` (:data:`VEHICLE_LAYOUT`).

    The inverse mass matrix is exact for a diagonal matrix (``1 / m_ii``); otherwise it is
    ``numpy.linalg.inv``.
    """
    c = {
        "hs_w": v.weight - v.buoyancy,
        "hs_q_sin": -(v.z_G * v.weight - v.z_B * v.buoyancy),
        "hs_q_cos": -(v.x_G * v.weight - v.x_B * v.buoyancy),
        "Z_uw": v.Z_uw,
        "Z_uq_m": v.Z_uq + v.mass,
        "Z_uuds": v.Z_uuds,
        "Z_ww": v.Z_ww,
        "Z_qq": v.Z_qq,
        "Z_q2": v.mass * v.z_G,
        "M_uw": v.M_uw,
        "M_uq_m": v.M_uq - v.mass * v.x_G,
        "M_uuds": v.M_uuds,
        "M_ww": v.M_ww,
        "M_qq": v.M_qq,
        "M_wq": -v.mass * v.z_G,
    }
    Minv = _inverse_mass(v.mass_matrix)
    R_x = np.array(
        [
            [c["hs_w"], 0.0, c["Z_uw"], c["Z_uq_m"], c["Z_ww"], c["Z_qq"], c["Z_q2"], 0.0],
            [c["hs_q_cos"], c["hs_q_sin"], c["M_uw"], c["M_uq_m"], c["M_ww"], c["M_qq"], 0.0,
             c["M_wq"]],
        ]
    )  # fmt: skip
    b = Minv @ np.array([c["Z_uuds"], c["M_uuds"]])
    return VEHICLE_LAYOUT.pack(Minv=Minv, **c, A_x=Minv @ R_x, b=b)


_PAPER_U = 2.0  # surge speed [m/s] at which the paper prints A and B (Section 5)


def paper_vehicle() -> Vehicle:
    """The paper's vehicle, normalised (see ``docs/paper-reading.md``).

    The paper prints no physical parameters, only ``A`` and ``B`` of Eq. 12 at
    U = 2 m/s (its ref. [42], the flat-fish AUV MARIUS).  Every entry of Eq. 12 is a
    coefficient divided by the effective mass ``m - Z_wdot`` (heave row) or the effective
    inertia ``I_y - M_qdot`` (pitch row), so only these ratios are identifiable.  We
    therefore normalise ``m = I_y = 1``, ``Z_wdot = M_qdot = 0`` (effective mass and inertia
    equal to 1) and back-solve every other coefficient from the printed matrices:

    ==========  =======================  =====================
    entry       printed value            coefficient
    ==========  =======================  =====================
    A11         -0.8761 = Z_uw U         Z_uw = -0.8761 / 2
    A12          1.4166 = (m + Z_uq) U   Z_uq = 1.4166/2 - 1
    A13         -0.0003 = W - B          W = 0.9997, B = 1
    A21          1.2451 = M_uw U         M_uw = 1.2451 / 2
    A22         -3.7165 = M_uq U         M_uq = -3.7165 / 2
    A23         -0.2633 = z_B B          z_B = -0.2633
    B1          -0.4027 = Z_uuds U^2     Z_uuds = -0.4027 / 4
    B2          -0.9331 = M_uuds U^2     M_uuds = -0.9331 / 4
    ==========  =======================  =====================

    The body origin is the centre of gravity (``x_G = z_G = 0``), there is no added-mass
    coupling and no cross-flow drag, which makes the general equations of :class:`Vehicle`
    exactly the paper's Eqs. 2-5.  Absolute mass does not matter: multiplying a whole row
    by a constant leaves the motion unchanged.  The disturbance matrix is already expressed
    per unit effective mass, so it needs no rescaling either.  Stern-plane limit: +/-25 deg.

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
        Z_uw=-0.8761 / U,
        Z_uq=1.4166 / U - 1.0,
        M_uw=1.2451 / U,
        M_uq=-3.7165 / U,
        Z_uuds=-0.4027 / U**2,
        M_uuds=-0.9331 / U**2,
        weight=1.0 - 0.0003,
        buoyancy=1.0,
        z_B=-0.2633,
        stern_limit=math.radians(25.0),
        speed_range=(0.05, 4.0),
        nominal_speed=U,
        name="paper",
        source="normalised back-solve of the paper's Eq. 12 at U = 2 m/s (docs/paper-reading.md)",
    )
