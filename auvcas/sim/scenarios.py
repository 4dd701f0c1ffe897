"""The paper's three simulation scenarios and the piecewise-constant depth command.

A :class:`Scenario` is a frozen description of one run: vehicle, surge speed, initial
state, depth command, guidance, the plant's disturbance ``D_i omega(t)`` and uncertainty
``M Delta(t) N x`` (paper Cases 2 and 3), and the state-feedback gain.  Presets come from
:func:`scenario`; variants are made with :func:`dataclasses.replace`.  When no gain is
given, :func:`resolve_gain` asks :func:`auvcas.design.policy.design` once per
(scenario name, surge, disturbance, uncertainty, design plant) and caches the answer.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvcas.control.guidance import Guidance
from auvcas.core._deprecate import deprecated_getattr
from auvcas.core._memo import Memo
from auvcas.core._validate import finite_float, finite_vector, positive_float
from auvcas.core.names import DEFAULT_SURGE, MISSION_DURATION, SCENARIO_NAMES
from auvcas.design.policy import design
from auvcas.model.disturbance import DisturbanceModel, UncertaintyModel
from auvcas.model.dynamics import DivingPlaneModel, LinearPlant
from auvcas.model.speed import SpeedProfile
from auvcas.model.trim import Trim, trim
from auvcas.model.vehicle import Vehicle, coefficient_hash, paper_vehicle

__all__ = [
    "SCENARIO_NAMES",
    "DepthCommand",
    "DepthStep",
    "Scenario",
    "design_plant",
    "model_of",
    "resolve_gain",
    "scenario",
]


@dataclass(frozen=True)
class DepthStep:
    """One step of the depth command.

    Attributes
    ----------
    start, end : float
        Time interval ``[start, end)`` of the step [s].
    from_depth, to_depth : float
        Commanded depth before and during the step [m, positive down].
    """

    start: float
    end: float
    from_depth: float
    to_depth: float

    @property
    def size(self) -> float:
        """Step size ``|to_depth - from_depth|`` [m]."""
        return abs(self.to_depth - self.from_depth)


@dataclass(frozen=True, kw_only=True)
class DepthCommand:
    """Piecewise-constant depth command ``z_D(t)`` (paper Section 5, docs/paper-reading.md).

    ``z_D(t) = depths[i]`` for ``times[i] <= t < times[i+1]`` (the last value holds to the
    end of the mission); before ``times[0]`` the command is ``depths[0]``.

    Parameters
    ----------
    times : tuple of float
        Switching times [s], strictly increasing, finite.  Default ``(0, 200, 400)``.
    depths : tuple of float
        Commanded depths [m, positive down], one per switching time.  Default ``(2, 8, 6)``.
    z0 : float
        Depth the first step starts from [m] (the initial depth of the vehicle), default 0.
    """

    times: tuple[float, ...] = (0.0, 200.0, 400.0)
    depths: tuple[float, ...] = (2.0, 8.0, 6.0)
    z0: float = 0.0

    def __post_init__(self) -> None:
        if isinstance(self.times, str) or isinstance(self.depths, str):
            raise ValueError("DepthCommand.times and depths must be sequences of numbers")
        n = len(self.times)
        if n == 0:
            raise ValueError("DepthCommand.times must not be empty")
        times = finite_vector("DepthCommand.times", list(self.times), n)
        depths = finite_vector("DepthCommand.depths", list(self.depths), n)
        if np.any(np.diff(times) <= 0):
            raise ValueError(f"DepthCommand.times must be strictly increasing, got {self.times}")
        object.__setattr__(self, "times", tuple(float(v) for v in times))
        object.__setattr__(self, "depths", tuple(float(v) for v in depths))
        object.__setattr__(self, "z0", finite_float("DepthCommand.z0", self.z0))

    def at(self, t: Any) -> Any:
        """Commanded depth z_D(t) [m] at time(s) ``t`` [s] (numpy-vectorised).

        Returns a float for scalar ``t`` and an array of ``t``'s shape otherwise.
        """
        ta = np.asarray(t, dtype=float)
        idx = np.searchsorted(np.asarray(self.times), ta, side="right") - 1
        out = np.asarray(self.depths)[np.clip(idx, 0, len(self.depths) - 1)]
        return float(out) if out.ndim == 0 else out

    def steps(self, end: float) -> list[DepthStep]:
        """The depth steps of a mission ending at ``end`` [s].

        The first step goes from :attr:`z0` to ``depths[0]``; steps that start at or after
        ``end`` are dropped and the last one ends at ``end``.
        """
        end = finite_float("end", end)
        out: list[DepthStep] = []
        prev = self.z0
        for i, (t0, d) in enumerate(zip(self.times, self.depths, strict=True)):
            if t0 >= end:
                break
            t1 = self.times[i + 1] if i + 1 < len(self.times) else end
            out.append(DepthStep(start=t0, end=min(t1, end), from_depth=prev, to_depth=d))
            prev = d
        return out


def design_plant(vehicle: Vehicle, surge: float) -> LinearPlant:
    """Default design plant: the Jacobian at the origin at surge speed ``surge`` [m/s]."""
    return model_of(vehicle).linearize(surge=surge, point=(0.0, 0.0, 0.0))


_MODELS: Memo[DivingPlaneModel] = Memo("vehicle models", maxsize=64)
_PLANTS: Memo[LinearPlant] = Memo("design plants", maxsize=256)
_GAINS: Memo[np.ndarray] = Memo("scenario gains", maxsize=256)
_TRIMS: Memo[Trim] = Memo("design trims", maxsize=64)


def model_of(vehicle: Vehicle) -> DivingPlaneModel:
    """The :class:`~auvcas.model.dynamics.DivingPlaneModel` of ``vehicle`` (memoised per value)."""
    return _MODELS.get(vehicle, lambda: DivingPlaneModel(vehicle))


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """One closed-loop run of the paper (docs/paper-reading.md).

    Parameters
    ----------
    name : str
        Scenario type, one of :data:`SCENARIO_NAMES`; selects the LMI theorem of the gain.
    vehicle : Vehicle
        Vehicle parameters (default: :func:`auvcas.paper_vehicle`).
    surge : float
        Design surge speed U [m/s], > 0 (paper: 2): the speed of the LMI design and, when
        no ``speed`` profile is given, the constant speed of the run.
    speed : SpeedProfile or None
        Surge speed ``U(t)`` of the run (None: constant ``surge``).
    x0 : tuple of 4 floats
        Initial state ``(w [m/s], q [rad/s], theta [rad], z [m])`` (paper: 0.1, 0.1, 0.1, 0).
    depth_steps : DepthCommand
        Depth command (steps at 0, 200 and 400 s to 2, 8 and 6 m).
    duration : float
        Mission length [s], > 0 (paper: 600).
    guidance : Guidance
        Theorem-1 guidance (theta_I = 0.1 rad, K_z = 0.4 by default).
    disturbance : DisturbanceModel or None
        Adds ``D_i omega(t)``, ``omega(t) = sin(t) (1, 1, 1)``, to the (w, q, theta) rows.
    uncertainty : UncertaintyModel or None
        Adds ``M Delta(t) N x``, ``Delta(t) = diag(sin t, cos t, sin 2t)``, to the same rows.
    gain : numpy.ndarray or None
        State-feedback gain K, shape (3,), convention ``u = K e``.  None: from the LMI layer
        (:func:`resolve_gain`).
    design_vehicle : Vehicle or None
        The controller's model of the vehicle (its design plant and cancellation terms).
        None: the simulated ``vehicle`` itself.
    design_point : {None, "trim"}
        None: design plant at the origin and the law about it (the paper).  ``"trim"``:
        about the level-flight trim at ``surge`` (:func:`auvcas.model.trim.trim`), for vehicles
        with ``W != B`` or ``x_G != x_B``, whose origin is no equilibrium.
    """

    name: str
    vehicle: Vehicle = field(default_factory=paper_vehicle)
    surge: float = DEFAULT_SURGE
    speed: SpeedProfile | None = None
    x0: tuple[float, float, float, float] = (0.1, 0.1, 0.1, 0.0)
    depth_steps: DepthCommand = field(default_factory=DepthCommand)
    duration: float = MISSION_DURATION
    guidance: Guidance = field(default_factory=Guidance)
    disturbance: DisturbanceModel | None = None
    uncertainty: UncertaintyModel | None = None
    gain: np.ndarray | None = None
    design_vehicle: Vehicle | None = None
    design_point: str | None = None

    def __post_init__(self) -> None:
        if self.name not in SCENARIO_NAMES:
            raise ValueError(
                f"scenario name must be one of {list(SCENARIO_NAMES)}, got {self.name!r}"
            )
        if not isinstance(self.vehicle, Vehicle):
            raise ValueError(
                f"vehicle must be an auvcas.Vehicle, got {type(self.vehicle).__name__}"
            )
        object.__setattr__(self, "surge", positive_float("surge", self.surge))
        x0 = finite_vector("x0", self.x0, 4)
        object.__setattr__(self, "x0", tuple(float(v) for v in x0))
        if not isinstance(self.depth_steps, DepthCommand):
            raise ValueError(f"depth_steps must be a DepthCommand, got {self.depth_steps!r}")
        object.__setattr__(self, "duration", positive_float("duration", self.duration))
        if not isinstance(self.guidance, Guidance):
            raise ValueError(f"guidance must be an auvcas Guidance, got {self.guidance!r}")
        if self.disturbance is not None and not isinstance(self.disturbance, DisturbanceModel):
            raise ValueError(
                f"disturbance must be a DisturbanceModel or None, got {self.disturbance!r}"
            )
        if self.uncertainty is not None and not isinstance(self.uncertainty, UncertaintyModel):
            raise ValueError(
                f"uncertainty must be an UncertaintyModel or None, got {self.uncertainty!r}"
            )
        if self.gain is not None:
            K = finite_vector("gain", self.gain, 3)
            K.setflags(write=False)
            object.__setattr__(self, "gain", K)
        if self.design_vehicle is not None and not isinstance(self.design_vehicle, Vehicle):
            raise ValueError(
                f"design_vehicle must be an auvcas.Vehicle or None, got {self.design_vehicle!r}"
            )
        if self.design_point not in (None, "trim"):
            raise ValueError(f"design_point must be None or 'trim', got {self.design_point!r}")
        if self.speed is not None and not isinstance(self.speed, SpeedProfile):
            if isinstance(self.speed, int | float) and not isinstance(self.speed, bool):
                object.__setattr__(self, "speed", SpeedProfile.constant(self.speed))
            else:
                raise ValueError(f"speed must be a SpeedProfile or None, got {self.speed!r}")

    @property
    def schedule(self) -> DepthCommand:
        """Deprecated alias of :attr:`depth_steps` ("schedule" names a gain table)."""
        warnings.warn(
            "Scenario.schedule is deprecated; use Scenario.depth_steps",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.depth_steps

    @property
    def profile(self) -> SpeedProfile:
        """The run's surge speed ``U(t)``: ``speed``, else constant ``surge``."""
        return self.speed if self.speed is not None else SpeedProfile.constant(self.surge)

    @property
    def controller_vehicle(self) -> Vehicle:
        """The controller's model of the vehicle (``design_vehicle`` or ``vehicle``)."""
        return self.design_vehicle if self.design_vehicle is not None else self.vehicle

    @property
    def trim(self) -> Trim | None:
        """The level-flight trim of the design (``design_point="trim"``), else None."""
        if self.design_point != "trim":
            return None
        v = self.controller_vehicle
        return _TRIMS.get((v, self.surge), lambda: trim(v, self.surge))

    @property
    def plant(self) -> LinearPlant:
        """Design plant: Jacobian of the controller's vehicle at ``surge``, at the origin or
        at the trim (``design_point``)."""
        v, tr = self.controller_vehicle, self.trim
        if tr is not None:
            return _PLANTS.get((v, self.surge, tr.point), tr.plant)
        return _PLANTS.get((v, self.surge), lambda: design_plant(v, self.surge))


def _gain_key(sc: Scenario) -> tuple:
    plant = sc.plant
    unc = None
    if sc.uncertainty is not None:
        unc = (sc.uncertainty.M.tobytes(), sc.uncertainty.N.tobytes())
    g = (sc.guidance.theta_I, sc.guidance.K_z)
    return (sc.name, sc.surge, sc.disturbance, unc, plant.A.tobytes(), plant.B.tobytes(), g)


def resolve_gain(sc: Scenario) -> np.ndarray:
    """The scenario's gain K, shape (3,): ``sc.gain`` if given, else designed.

    The design (:func:`auvcas.design.policy.design`: Theorem 3 for "nominal" and "perturbed",
    Theorem 4 for "uncertain", in guidance coordinates with the effort channel) is cached
    per (scenario name, surge, disturbance, uncertainty, design plant), so repeated runs do
    not re-solve.

    Raises
    ------
    auvcas.SynthesisError
        If the LMI layer fails or is not available.
    """
    if sc.gain is not None:
        return sc.gain
    return _GAINS.get(_gain_key(sc), lambda: _design_gain(sc))


def _design_gain(sc: Scenario) -> np.ndarray:
    kwargs: dict[str, Any] = {}
    if sc.disturbance is not None:
        kwargs["disturbance"] = sc.disturbance
    if sc.uncertainty is not None:
        kwargs["uncertainty"] = sc.uncertainty
    # the running loop is checked with the guidance the run flies
    K = np.asarray(
        design(sc.name, sc.plant, guidance_law=sc.guidance, **kwargs).K, dtype=float
    ).reshape(3)
    K.setflags(write=False)
    return K


#: Design-point choices of :func:`scenario` and of every command's ``--design-point``.
DESIGN_POINTS: tuple[str, ...] = ("auto", "origin", "trim")


def resolve_design_point(choice: str | None, vehicle: Vehicle) -> str | None:
    """``Scenario.design_point`` (None: the origin, or ``"trim"``) of a design-point choice.

    ``"auto"`` (the default everywhere): the origin for the paper's own vehicle (its
    coefficients, :func:`~auvcas.model.vehicle.coefficient_hash`, not its name: the paper's
    law regulates about the origin), the level-flight trim for any other vehicle (whose
    origin is in general no equilibrium).  ``"origin"`` or None: the origin; ``"trim"``: the
    trim.
    """
    if choice is None or choice == "origin":
        return None
    if choice == "trim":
        return "trim"
    if choice != "auto":
        raise ValueError(f"design_point must be one of {list(DESIGN_POINTS)}, got {choice!r}")
    return None if coefficient_hash(vehicle) == coefficient_hash(paper_vehicle()) else "trim"


def scenario(name: str, **overrides: Any) -> Scenario:
    """A preset of the paper's Cases 1-3 (docs/paper-reading.md), optionally with fields replaced.

    Parameters
    ----------
    name : {"nominal", "perturbed", "uncertain"}
        ``nominal``: model only.  ``perturbed``: + ``D_i omega(t)`` with the default
        :class:`~auvcas.model.disturbance.DisturbanceModel`.  ``uncertain``: + ``D_i omega(t)`` +
        ``M Delta(t) N x`` with the default :class:`~auvcas.model.disturbance.UncertaintyModel`.
    **overrides
        Any :class:`Scenario` field (e.g. ``surge=1.5``, ``gain=(...)``).  ``design_point``
        also takes ``"auto"`` (the default, as on the command line) and ``"origin"``
        (:func:`resolve_design_point`).

    Raises
    ------
    ValueError
        If ``name`` is unknown (the message lists the valid names) or an override is bad.

    Examples
    --------
    >>> import auvcas
    >>> sc = auvcas.scenario("perturbed", gain=auvcas.core.paper.paper_gain("perturbed"))
    >>> sc.surge, sc.depth_steps.depths
    (2.0, (2.0, 8.0, 6.0))
    """
    if name not in SCENARIO_NAMES:
        raise ValueError(f"unknown scenario {name!r}; valid names: {', '.join(SCENARIO_NAMES)}")
    base: dict[str, Any] = {"name": name}
    if name in ("perturbed", "uncertain"):
        base["disturbance"] = DisturbanceModel()
    if name == "uncertain":
        base["uncertainty"] = UncertaintyModel()
    if "schedule" in overrides:
        warnings.warn(
            "scenario(..., schedule=...) is deprecated; use depth_steps=...",
            DeprecationWarning,
            stacklevel=2,
        )
        overrides["depth_steps"] = overrides.pop("schedule")
    valid = {f.name for f in dataclasses.fields(Scenario)}
    bad = sorted(set(overrides) - valid)
    if bad:
        raise ValueError(f"unknown Scenario field(s) {bad}; valid: {sorted(valid)}")
    base.update(overrides)
    vehicle = base.get("design_vehicle") or base.get("vehicle") or paper_vehicle()
    base["design_point"] = resolve_design_point(base.get("design_point", "auto"), vehicle)
    return Scenario(**base)


#: Renamed for one word per concept; the old names warn for one release.
__getattr__ = deprecated_getattr(
    __name__,
    {
        "DepthSchedule": ("auvcas.sim.scenarios", "DepthCommand"),
    },
)
