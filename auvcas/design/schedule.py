"""Surge-speed gain scheduling of the H-infinity depth gain, certified on and between grid points.

:func:`design_schedule` designs the scenario's gain at each surge speed of a grid
(``method="grid"``: the scenario's Theorem-3/4 LMI, whose cvxpy problem is built once with
Parameters (DPP) in :mod:`auvcas.design.lmi` and only re-filled per speed) or over the whole
interval at once (``method="polytopic"``: one LMI per vertex of a polytope containing the
speed dependence, with a common Lyapunov matrix).  The gain ``K(U)`` of ``u = K e`` is
interpolated piecewise-linearly in U, per entry, and clamped at the ends of the grid
(:data:`INTERPOLATION`).  Every grid point carries a :class:`PointCertificate` that states
the system it certifies: ``A_cl = A(U) + B(U) K T(U)`` (the loop the controller closes,
with ``e = T(U) x``, ``T = [[1,0,0],[0,1,0],[-1/U,0,1]]``), ``B_w``, ``C_z``, ``D_zw``,
alpha, the closed-loop eigenvalues and the independent H-infinity norm.  Between grid points
a :class:`DenseCheck` freezes U on a grid :data:`DEFAULT_DENSITY` times denser and checks
that the interpolated gain's loop is Hurwitz with :data:`DEFAULT_STABILITY_MARGIN`, that the
running loop ``(w, q, theta, z)`` with the guidance closed is Hurwitz, and that its
H-infinity norm stays at or below a bound: for the grid method the *local* one, alpha
interpolated between the two neighbouring grid points; for the polytopic method its
certified alpha (the schedule's ``bound``); failing intervals are
refined (midpoints added) up to a limit, and a schedule that still fails is not returned:
:class:`ScheduleError` names the interval.  The LMI layer is reached through one adapter,
:func:`_lmi_design`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from auvcas.core import _io
from auvcas.core._deprecate import renamed_keyword
from auvcas.core._validate import positive_float
from auvcas.core.errors import SynthesisError
from auvcas.core.names import MAX_SCHEDULE_POINTS, ScenarioName
from auvcas.design.certificate import HINF_RTOL, hinf_norm, lmi_margin
from auvcas.design.options import SCENARIO_DEFAULTS, LMIOptions
from auvcas.design.policy import SCENARIOS, design, guidance_transform
from auvcas.design.running_loop import RunningLoopGuidance, running_loop_matrix
from auvcas.model.disturbance import DisturbanceModel, UncertaintyModel
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.vehicle import Vehicle, coefficient_hash, paper_vehicle

__all__ = [
    "DEFAULT_DENSITY",
    "DEFAULT_MAX_POINTS",
    "DEFAULT_REFINEMENTS",
    "DEFAULT_STABILITY_MARGIN",
    "INTERPOLATION",
    "DenseCheck",
    "GainSchedule",
    "PerformanceChannel",
    "PointCertificate",
    "PolytopicDesign",
    "ScheduleError",
    "UntrustedScheduleError",
    "closed_loop",
    "dense_check",
    "design_schedule",
    "interpolate_gain",
    "load_schedule",
    "performance_channel",
    "polytopic_design",
    "verify_schedule",
]

Method = Literal["grid", "polytopic"]

#: How the gain is evaluated between grid points (stated in every schedule file).
INTERPOLATION = "piecewise-linear in U per gain entry, clamped at the ends of the grid"
#: The dense check freezes U on a grid this many times denser than the design grid.
DEFAULT_DENSITY = 10
#: Stated stability margin of the dense check: max Re(eig A_cl) <= -margin [1/s].  Half the
#: scenarios' default decay rate (0.1 1/s, imposed at the grid points by the LMI), so an
#: interpolated gain may lose some decay between points, but not its stability.
DEFAULT_STABILITY_MARGIN = 0.05
#: Refinement rounds of the grid (midpoints of the failed intervals) before giving up.
DEFAULT_REFINEMENTS = 4
#: Largest grid a schedule may have (the capacity of the runtime table, ``hinf_sched_64``).
DEFAULT_MAX_POINTS = MAX_SCHEDULE_POINTS
#: Format tag of ``schedule.json``.
SCHEDULE_FORMAT = "auvcas-gain-schedule/1"


class ScheduleError(SynthesisError):
    """A schedule could not be certified (a grid point, an interval, or the polytopic LMI).

    Attributes
    ----------
    interval : tuple of float or None
        The surge interval [m/s] that failed (None when the failure is not an interval's).
    schedule : GainSchedule or None
        The uncertified schedule, for inspection (never to be flown).
    feasible_interval : tuple of float or None
        Polytopic method: the largest feasible sub-interval found on the grid.
    """

    def __init__(
        self,
        message: str,
        *,
        interval: tuple[float, float] | None = None,
        schedule: GainSchedule | None = None,
        feasible_interval: tuple[float, float] | None = None,
    ) -> None:
        super().__init__(message)
        self.interval = interval
        self.schedule = schedule
        self.feasible_interval = feasible_interval


# --------------------------------------------------------------------------- the system


@dataclass(frozen=True)
class PerformanceChannel:
    """The disturbance-to-output channel a certificate is about, in x = (w, q, theta).

    Attributes
    ----------
    B_w : numpy.ndarray, shape (3, nw)
        Disturbance input (``B(U)`` for "nominal", ``D_i`` otherwise).
    C_z : numpy.ndarray, shape (p, 3)
        Performance output (pitch, ``C = (0 0 1)``).
    D_zw : numpy.ndarray, shape (p, nw)
        Feedthrough (0 for "nominal", ``D_o`` otherwise).
    """

    B_w: np.ndarray
    C_z: np.ndarray
    D_zw: np.ndarray


def _guidance_T(U: float) -> np.ndarray:
    return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0 / U, 0.0, 1.0]])


def closed_loop(A: np.ndarray, B: np.ndarray, K: Any, surge: float) -> np.ndarray:
    """``A_cl = A + B K T(U)``: the loop ``u = K e``, ``e = T(U) x`` closes (Theorem 1).

    Parameters
    ----------
    A : numpy.ndarray, shape (3, 3)
    B : numpy.ndarray, shape (3, 1)
    K : array_like, 3 entries
        Gain of ``u = K e``.
    surge : float
        U [m/s].
    """
    K = np.asarray(K, dtype=float).reshape(1, 3)
    return A + B @ K @ _guidance_T(surge)


@renamed_keyword("scenario", "case")
@renamed_keyword("U", "surge")
def performance_channel(
    case: ScenarioName | str,
    plant: Any,
    disturbance: DisturbanceModel,
    K: Any = None,
    surge: float | None = None,
    rho: float = 0.0,
) -> PerformanceChannel:
    """The scenario's performance channel (nominal: D_i := B, D_o := 0).

    With an effort weight ``rho > 0`` and the gain ``K`` at design speed ``surge``
    [m/s], the output gains the effort row: ``C_z = [C; rho K T(U)]`` with ``U = surge``,
    ``D_zw = [D_o; 0]`` (the default design's ``z = [C x; rho u]``, see
    :mod:`auvcas.design.policy`).
    """
    C = np.asarray(plant.C, dtype=float)
    if case == "nominal":
        B_w = np.asarray(plant.B, dtype=float)
        D = np.zeros((C.shape[0], B_w.shape[1]))
    else:
        B_w, D = disturbance.Di, disturbance.Do
    if rho > 0 and K is not None:
        row = rho * np.asarray(K, float).reshape(1, 3) @ guidance_transform(3, float(surge))
        C = np.vstack([C, row])
        D = np.vstack([D, np.zeros((1, D.shape[1]))])
    return PerformanceChannel(B_w=B_w, C_z=C, D_zw=D)


def _lmi_design(
    case: ScenarioName | str,
    plant: Any,
    disturbance: DisturbanceModel,
    uncertainty: UncertaintyModel,
    options: LMIOptions,
    guidance_law: RunningLoopGuidance | None = None,
) -> tuple[np.ndarray, float, dict[str, Any], PerformanceChannel]:
    """The one adapter to the LMI layer: ``(K (3,), alpha, solver certificate, channel)``.

    Calls :func:`auvcas.design.policy.design` (its cached DPP problem is re-filled at each speed)
    and takes the channel from the system its certificate states.
    """
    kwargs: dict[str, Any] = {}
    if case != "nominal":
        kwargs["disturbance"] = disturbance
    if case == "uncertain":
        kwargs["uncertainty"] = uncertainty
    res = design(case, plant, options, guidance_law=guidance_law, **kwargs)
    system = res.certificate.system  # the certified loop (always set)
    channel = PerformanceChannel(
        B_w=np.asarray(system.B_w, float),
        C_z=np.asarray(system.C_z, float),
        D_zw=np.asarray(system.D_zw, float),
    )
    K = np.asarray(res.K, dtype=float).reshape(3)
    return K, float(res.alpha), res.certificate.to_dict(), channel


# --------------------------------------------------------------------------- certificates


def _pairs(eig: np.ndarray) -> list[list[float]]:
    return [[float(e.real), float(e.imag)] for e in eig]


@dataclass(frozen=True)
class PointCertificate:
    """Certificate of the gain at one grid point, with the system it certifies.

    Attributes
    ----------
    surge : float
        U [m/s].
    K : numpy.ndarray, shape (3,)
        Gain of ``u = K e`` at U.
    alpha : float
        Certified bound on ``||C_z (sI - A_cl)^-1 B_w + D_zw||_inf``.
    A_cl : numpy.ndarray, shape (3, 3)
        ``A(U) + B(U) K T(U)``, the loop the controller closes (guidance coordinates).
    B_w, C_z, D_zw : numpy.ndarray
        The performance channel (:class:`PerformanceChannel`).
    eigenvalues : numpy.ndarray of complex
        Eigenvalues of ``A_cl`` [1/s].
    hinf : float
        Its H-infinity norm, recomputed here by :func:`auvcas.hinf_norm`.
    passed : bool
        ``hinf <= alpha (1 + HINF_RTOL)``, ``A_cl`` Hurwitz and the running loop Hurwitz.
    running_eigenvalues : numpy.ndarray of complex or None
        Eigenvalues [1/s] of the loop that runs at U, ``(w, q, theta, z)`` with the
        guidance's depth term closed (:func:`auvcas.design.running_loop.running_loop_matrix`);
        must be Hurwitz.  None only in a file written before the running loop was checked.
    lmi : dict or None
        The solver-side certificate of the LMI layer (margins etc.); None for polytopic
        points (their LMI evidence is the :class:`PolytopicDesign`).
    """

    surge: float
    K: np.ndarray
    alpha: float
    A_cl: np.ndarray
    B_w: np.ndarray
    C_z: np.ndarray
    D_zw: np.ndarray
    eigenvalues: np.ndarray
    hinf: float
    passed: bool
    lmi: dict[str, Any] | None = None
    running_eigenvalues: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (``A_cl, B_w, C_z, D_zw, alpha, eigenvalues`` as ``[re, im]``)."""
        run = self.running_eigenvalues
        return {
            "surge": self.surge,
            "K": self.K,
            "alpha": self.alpha,
            "A_cl": self.A_cl,
            "B_w": self.B_w,
            "C_z": self.C_z,
            "D_zw": self.D_zw,
            "eigenvalues": _pairs(self.eigenvalues),
            "max_real_eigenvalue": float(np.max(self.eigenvalues.real)),
            "hinf": self.hinf,
            "passed": self.passed,
            "running_loop": None
            if run is None
            else {
                "eigenvalues": _pairs(run),
                "max_real_eigenvalue": float(np.max(run.real)),
                "hurwitz": bool(np.all(run.real < 0)),
            },
            "lmi": self.lmi,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PointCertificate:
        """Inverse of :meth:`to_dict`."""
        eig = np.array([complex(a, b) for a, b in d["eigenvalues"]])
        run = d.get("running_loop")
        run_eig = None if run is None else np.array([complex(a, b) for a, b in run["eigenvalues"]])
        hinf = d["hinf"]
        return cls(
            surge=float(d["surge"]),
            K=np.asarray(d["K"], float),
            alpha=float(d["alpha"]),
            A_cl=np.asarray(d["A_cl"], float),
            B_w=np.asarray(d["B_w"], float),
            C_z=np.asarray(d["C_z"], float),
            D_zw=np.asarray(d["D_zw"], float),
            eigenvalues=eig,
            hinf=math.inf if hinf is None else float(hinf),
            passed=bool(d["passed"]),
            lmi=d.get("lmi"),
            running_eigenvalues=run_eig,
        )


def _certify(
    U: float, K: np.ndarray, alpha: float, plant: Any, ch: PerformanceChannel,
    lmi: dict[str, Any] | None, guidance_law: RunningLoopGuidance | None = None,
) -> PointCertificate:  # fmt: skip
    """Certificate at U: inner loop Hurwitz within alpha, running loop Hurwitz."""
    A_cl = closed_loop(plant.A, plant.B, K, U)
    eig = np.linalg.eigvals(A_cl)
    norm = hinf_norm(A_cl, ch.B_w, ch.C_z, ch.D_zw)
    run = np.linalg.eigvals(running_loop_matrix(plant, K, guidance_law)).astype(complex)
    ok = bool(np.all(eig.real < 0) and np.all(run.real < 0) and norm <= alpha * (1 + HINF_RTOL))
    return PointCertificate(
        surge=U, K=K, alpha=alpha, A_cl=A_cl, B_w=ch.B_w, C_z=ch.C_z, D_zw=ch.D_zw,
        eigenvalues=eig, hinf=norm, passed=ok, lmi=lmi, running_eigenvalues=run,
    )  # fmt: skip


def interpolate_gain(grid: Any, K: Any, surge: Any) -> np.ndarray:
    """``K(U)`` by :data:`INTERPOLATION` (exact at the grid points).

    Parameters
    ----------
    grid : array_like, shape (n,)
        Strictly increasing surge speeds [m/s].
    K : array_like, shape (n, 3)
        Gain rows.
    surge : float or array_like
        U [m/s].

    Returns
    -------
    numpy.ndarray
        Shape (3,) for a scalar U, else ``(len(U), 3)``.

    Examples
    --------
    >>> interpolate_gain([1.0, 2.0], [[0, 0, 0], [2, 4, 6]], 1.5).tolist()
    [1.0, 2.0, 3.0]
    >>> interpolate_gain([1.0, 2.0], [[0, 0, 0], [2, 4, 6]], 9.0).tolist()  # clamped
    [2.0, 4.0, 6.0]
    """
    g = np.asarray(grid, dtype=float)
    Km = np.asarray(K, dtype=float).reshape(g.size, 3)
    u = np.asarray(surge, dtype=float)
    out = np.stack([np.interp(u, g, Km[:, j]) for j in range(3)], axis=-1)
    return out


@dataclass(frozen=True)
class DenseCheck:
    """The frozen-U check of the interpolated gain between the grid points.

    Attributes
    ----------
    surges : numpy.ndarray
        The dense grid [m/s] (``density`` points per design interval, ends included).
    norms : numpy.ndarray
        H-infinity norm of the interpolated gain's loop at each (``inf`` if unstable).
    max_real : numpy.ndarray
        Largest real part of its eigenvalues [1/s].
    bound : float
        The schedule's stated H-infinity bound.
    margin : float
        Stated stability margin [1/s]: ``max_real <= -margin`` is required.
    density : int
        Points per design interval.
    failed_intervals : tuple of (float, float)
        Design intervals [m/s] containing a failing point (empty when passed).
    running_max_real : numpy.ndarray or None
        Largest real part [1/s] of the running loop's eigenvalues (``(w, q, theta, z)`` with
        the guidance closed, :func:`auvcas.design.running_loop.running_loop_matrix`) at each
        point; it must be < 0 (Hurwitz; its slow depth mode, about ``-theta_I K_z U``, is
        set by the guidance, not by the gain, so the inner loop's margin does not apply).
    local_bounds : numpy.ndarray or None
        The bound each point was held to when the check is local (grid method: alpha
        interpolated between the neighbouring grid points); None: the global ``bound``
        (polytopic method: its certified alpha).
    """

    surges: np.ndarray
    norms: np.ndarray
    max_real: np.ndarray
    bound: float
    margin: float
    density: int
    failed_intervals: tuple[tuple[float, float], ...] = ()
    running_max_real: np.ndarray | None = None
    local_bounds: np.ndarray | None = None

    @property
    def passed(self) -> bool:
        """No failed interval."""
        return not self.failed_intervals

    @property
    def worst_surge(self) -> float:
        """U [m/s] of the largest norm."""
        return float(self.surges[int(np.argmax(self.norms))])

    @property
    def worst_norm(self) -> float:
        """Largest H-infinity norm on the dense grid."""
        return float(np.max(self.norms))

    @property
    def worst_eigenvalue_surge(self) -> float:
        """U [m/s] of the largest real part of an eigenvalue."""
        return float(self.surges[int(np.argmax(self.max_real))])

    @property
    def worst_max_real_eigenvalue(self) -> float:
        """Largest real part of an eigenvalue on the dense grid [1/s]."""
        return float(np.max(self.max_real))

    @property
    def worst_running_max_real_eigenvalue(self) -> float | None:
        """Largest real part of a running-loop eigenvalue on the dense grid [1/s]."""
        r = self.running_max_real
        return None if r is None else float(np.max(r))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (points, worst surge, worst norm, worst max real eigenvalue)."""
        return {
            "points": int(self.surges.size),
            "density": self.density,
            "bound": self.bound,
            "stability_margin": self.margin,
            "worst_surge": self.worst_surge,
            "worst_norm": self.worst_norm,
            "worst_eigenvalue_surge": self.worst_eigenvalue_surge,
            "worst_max_real_eigenvalue": self.worst_max_real_eigenvalue,
            "worst_running_max_real_eigenvalue": self.worst_running_max_real_eigenvalue,
            "bound_rule": "global: the schedule's bound"
            if self.local_bounds is None
            else "local: alpha interpolated between the two neighbouring grid points",
            "worst_ratio_to_local_bound": None
            if self.local_bounds is None
            else float(np.max(self.norms / self.local_bounds)),
            "passed": self.passed,
            "failed_intervals": [list(iv) for iv in self.failed_intervals],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> DenseCheck:
        """A summary-only DenseCheck (the arrays hold the worst points) from :meth:`to_dict`."""
        s = np.array([d["worst_surge"], d["worst_eigenvalue_surge"]], float)
        norm = math.inf if d["worst_norm"] is None else float(d["worst_norm"])
        run = d.get("worst_running_max_real_eigenvalue")
        return cls(
            surges=s,
            norms=np.array([norm, -math.inf]),
            max_real=np.array([-math.inf, float(d["worst_max_real_eigenvalue"])]),
            bound=float(d["bound"]),
            margin=float(d["stability_margin"]),
            density=int(d["density"]),
            failed_intervals=tuple(tuple(iv) for iv in d["failed_intervals"]),
            running_max_real=None if run is None else np.array([float(run)] * 2),
        )


def dense_check(
    grid: Any,
    K: Any,
    bound: float,
    channel_at: Any,
    plant_at: Any,
    *,
    density: int = DEFAULT_DENSITY,
    margin: float = DEFAULT_STABILITY_MARGIN,
    guidance_law: RunningLoopGuidance | None = None,
    local_alpha: Any = None,
) -> DenseCheck:
    """Check the interpolated gain at frozen U between the grid points.

    Parameters
    ----------
    grid, K : array_like
        The schedule (:func:`interpolate_gain`).
    bound : float
        Stated bound: the norm must be ``<= bound (1 + HINF_RTOL)`` (unless ``local_alpha``).
    channel_at : callable
        ``channel_at(plant, K, U) -> PerformanceChannel`` (the effort row depends on K).
    plant_at : callable
        ``plant_at(U) -> LinearPlant`` (A, B, C at U).
    density : int
        Points per design interval (>= 10 for the stated check).
    margin : float
        Required stability margin [1/s] of the inner loop ``A + B K T``.
    guidance_law : RunningLoopGuidance, optional
        Guidance of the running loop, which must be Hurwitz at every point (default the
        simulation's).
    local_alpha : array_like, shape (n,), optional
        The grid points' certified alphas: each in-between point is then held to the
        *local* bound, alpha interpolated piecewise-linearly between its two neighbouring
        grid points (the way K is), instead of the one global ``bound`` (which can be many
        times the local alpha where alpha varies along the range).

    Returns
    -------
    DenseCheck
    """
    g = np.asarray(grid, dtype=float)
    if g.size == 1:
        us = g.copy()
    else:
        us = np.unique(
            np.concatenate(
                [np.linspace(a, b, density + 1) for a, b in zip(g[:-1], g[1:], strict=True)]
            )
        )
    Ks = interpolate_gain(g, K, us).reshape(us.size, 3)
    norms = np.empty(us.size)
    max_re = np.empty(us.size)
    run_re = np.empty(us.size)
    for i, (u, k) in enumerate(zip(us, Ks, strict=True)):
        plant = plant_at(float(u))
        A_cl = closed_loop(plant.A, plant.B, k, float(u))
        max_re[i] = float(np.max(np.linalg.eigvals(A_cl).real))
        run_re[i] = float(
            np.max(np.linalg.eigvals(running_loop_matrix(plant, k, guidance_law)).real)
        )
        ch = channel_at(plant, k, float(u))
        norms[i] = hinf_norm(A_cl, ch.B_w, ch.C_z, ch.D_zw) if max_re[i] < 0 else math.inf
    limits = np.full(us.size, float(bound))
    if local_alpha is not None:
        limits = np.interp(us, g, np.asarray(local_alpha, dtype=float).reshape(g.size))
    bad = (norms > limits * (1 + HINF_RTOL)) | (max_re > -margin) | (run_re >= 0)
    failed: list[tuple[float, float]] = []
    for u in us[bad]:
        j = int(np.clip(np.searchsorted(g, u, side="left") - 1, 0, max(g.size - 2, 0)))
        iv = (float(g[j]), float(g[min(j + 1, g.size - 1)]))
        if iv not in failed:
            failed.append(iv)
    return DenseCheck(
        surges=us, norms=norms, max_real=max_re, bound=float(bound), margin=float(margin),
        density=int(density), failed_intervals=tuple(failed), running_max_real=run_re,
        local_bounds=None if local_alpha is None else limits,
    )  # fmt: skip


# --------------------------------------------------------------------------- polytopic


@dataclass(frozen=True)
class PolytopicDesign:
    """One LMI per vertex of a triangle containing ``(U, U^2)`` over an interval, common X.

    ``A(U) = A0 + U A1`` and ``B(U) = U^2 B2`` (Eq. 12 at the origin: A is affine in U, B
    in U^2); the guidance's ``1/U`` sits in ``T(U)``.  With ``W = K T X`` (the gain in
    x-coordinates times X), the loop ``A + B K T`` is affine in ``(U, U^2)`` times
    ``(X, W)``; the parabola ``{(U, U^2) : a <= U <= b}`` lies in the triangle with
    vertices ``(a, a^2)``, ``(b, b^2)`` (its chord) and ``((a+b)/2, a b)`` (the meet of its
    tangents at a and b), so every U has unique barycentric coordinates ``lambda(U)``,
    affine in ``(U, U^2)``.  ``W(U) = sum_j lambda_j W_j`` and
    ``K(U) = W(U) X^-1 T(U)^-1``.  Because B and W both depend on lambda, the Eq.-21
    block ``L(lambda) = sum_i sum_j lambda_i lambda_j L_ij`` is quadratic in lambda; the
    LMIs ``L_ii < 0`` and ``L_ij + L_ji < 0`` (i < j) make it negative for every lambda in
    the simplex (Tuan et al., 2001).  X is common, so ``V = x^T X^-1 x`` certifies
    stability and the H-infinity bound for every U in the interval and any rate of
    change of U(t).

    Attributes
    ----------
    interval : tuple of float
        ``(a, b)`` [m/s].
    vertices : numpy.ndarray, shape (3, 2)
        ``(U, U^2)`` of the triangle's vertices.
    X : numpy.ndarray, shape (3, 3)
        Common ``X = P^-1 > 0`` (x-coordinates).
    W : numpy.ndarray, shape (3, 1, 3)
        Vertex gains ``W_j``.
    alpha : float
        Bound on the H-infinity norm for every U in the interval.
    beta : float or None
        Theorem 4's scalar (uncertain scenario).
    lmi_margin : float
        Smallest margin of the vertex LMIs recomputed in numpy (>= 0 when they hold).
    solve_time : float
        Seconds of the solve(s).
    max_gain, decay_rate : float or None
        Bound on ``||K(U)||_2`` for every U in the interval and the decay rate [1/s].  The
        LMI bounds the x-coordinate gain, ``||W_j X^-1||_2 <= max_gain / ||T(a)^-1||_2``
        (the same construction as :mod:`auvcas.design.lmi`); since ``||T(U)^-1||_2`` is largest
        at ``U = a``, ``||K(U)||_2 <= ||K(U) T(U)||_2 ||T(U)^-1||_2 <= max_gain``.
    """

    interval: tuple[float, float]
    vertices: np.ndarray
    X: np.ndarray
    W: np.ndarray
    alpha: float
    beta: float | None
    lmi_margin: float
    solve_time: float
    max_gain: float | None
    decay_rate: float | None

    def barycentric(self, surge: float) -> np.ndarray:
        """``lambda(U)``: ``sum lambda_j (1, U_j, S_j) = (1, U, U^2)``."""
        M = np.vstack([np.ones(3), self.vertices.T])
        return np.linalg.solve(M, np.array([1.0, surge, surge * surge]))

    def gain_x(self, surge: float) -> np.ndarray:
        """``K(U) T(U) = W(U) X^-1``, shape (1, 3)."""
        lam = self.barycentric(surge)
        W = np.tensordot(lam, self.W, axes=1)
        return np.linalg.solve(self.X, W.T).T

    def gain(self, surge: float) -> np.ndarray:
        """``K(U) = W(U) X^-1 T(U)^-1`` of ``u = K e``, shape (3,)."""
        return (self.gain_x(surge) @ np.linalg.inv(_guidance_T(surge))).reshape(3)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "interval": list(self.interval),
            "vertices_U_U2": self.vertices,
            "X": self.X,
            "W": self.W.reshape(3, 3),
            "alpha": self.alpha,
            "beta": self.beta,
            "lmi_margin": self.lmi_margin,
            "solve_time": self.solve_time,
            "max_gain": self.max_gain,
            "decay_rate": self.decay_rate,
            "gain": "K(U) = (sum_j lambda_j(U) W_j) X^-1 T(U)^-1, lambda(U) barycentric "
            "in (U, U^2)",
            "guarantee": "stability and ||.||_inf <= alpha for every U in the interval, any dU/dt",
        }


_POLY_CACHE: dict[tuple, Any] = {}


def _affine_plant(model: DivingPlaneModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A0, A1, B2`` with ``A(U) = A0 + U A1``, ``B(U) = U^2 B2``, checked at a third U."""
    p1, p2, p3 = (model.linearize(surge=u) for u in (1.0, 2.0, 3.5))
    A1 = p2.A - p1.A
    A0 = p1.A - A1
    B2 = p1.B
    ok = np.allclose(A0 + 3.5 * A1, p3.A, rtol=1e-12, atol=1e-12) and np.allclose(
        3.5**2 * B2, p3.B, rtol=1e-12, atol=1e-14
    )
    if not ok:
        raise ValueError("polytopic method needs A affine in U and B proportional to U^2")
    return A0, A1, B2


def _triangle(a: float, b: float) -> np.ndarray:
    return np.array([[a, a * a], [b, b * b], [0.5 * (a + b), a * b]])


def _build_polytopic(nw: int, p: int, nq: int, gain_bound: bool) -> Any:
    import cvxpy as cp

    n, m = 3, 1
    Av = [cp.Parameter((n, n), name=f"A{i}") for i in range(3)]
    Bv = [cp.Parameter((n, m), name=f"B{i}") for i in range(3)]
    Bw = [cp.Parameter((n, nw), name=f"Bw{i}") for i in range(3)]
    C = cp.Parameter((p, n), name="C")
    D = cp.Parameter((p, nw), name="D")
    rate = cp.Parameter(nonneg=True, name="rate")
    eps = cp.Parameter(nonneg=True, name="eps")
    X = cp.Variable((n, n), symmetric=True, name="X")
    W = [cp.Variable((m, n), name=f"W{j}") for j in range(3)]
    alpha = cp.Variable(name="alpha")
    params: dict[str, Any] = {"A": Av, "B": Bv, "Bw": Bw, "C": C, "D": D, "rate": rate, "eps": eps}
    cons = [X >> eps * np.eye(n), alpha >= eps]
    beta = None
    if nq:
        MMt = cp.Parameter((n, n), name="MMt")
        N = cp.Parameter((nq, n), name="N")
        params.update(MMt=MMt, N=N)
        beta = cp.Variable(name="beta")
        cons.append(beta >= eps)

    def L(i: int, j: int, half: bool) -> Any:
        # L_ij of Eq. 21 (Eq. 24 with nq > 0): the sum_j lambda_j = 1 parts split evenly
        # between L_ij and L_ji so that L_ij + L_ji carries them once per pair.
        AXBW = Av[i] @ X + Bv[i] @ W[j]
        k = 0.5 if half else 1.0
        s11 = AXBW + AXBW.T + 2 * k * rate * X
        CX = C @ X
        rows = [
            [s11, k * Bw[i], k * CX.T],
            [k * Bw[i].T, -k * alpha * np.eye(nw), k * D.T],
            [k * CX, k * D, -k * alpha * np.eye(p)],
        ]
        if nq:
            s11 = s11 + k * beta * MMt
            NX = k * (N @ X)
            rows = [
                [s11, k * Bw[i], k * CX.T, NX.T],
                [k * Bw[i].T, -k * alpha * np.eye(nw), k * D.T, np.zeros((nw, nq))],
                [k * CX, k * D, -k * alpha * np.eye(p), np.zeros((p, nq))],
                [NX, np.zeros((nq, nw)), np.zeros((nq, p)), -k * beta * np.eye(nq)],
            ]
        return cp.bmat(rows)

    blocks = []
    for i in range(3):
        blocks.append(L(i, i, False))
        for j in range(i + 1, 3):
            blocks.append(L(i, j, True) + L(j, i, True))
    for Lb in blocks:
        size = Lb.shape[0]
        cons.append(0.5 * (Lb + Lb.T) << -eps * np.eye(size))
    lam = None
    if gain_bound:
        kappa_sq = cp.Parameter(pos=True, name="kappa_sq")
        params["kappa_sq"] = kappa_sq
        lam = cp.Variable(name="lam")
        cons += [lam >= eps, X - lam * np.eye(n) >> eps * np.eye(n)]
        for Wj in W:
            G = cp.bmat([[kappa_sq * lam * np.eye(m), Wj], [Wj.T, X]])
            cons.append(0.5 * (G + G.T) >> eps * np.eye(m + n))
    prob = cp.Problem(cp.Minimize(alpha), cons)
    if not prob.is_dpp():  # pragma: no cover - a construction bug
        raise AssertionError("polytopic LMI is not DPP")
    return prob, params, {"X": X, "W": W, "alpha": alpha, "beta": beta, "lam": lam}


def _vertex_blocks(
    Avs, Bvs, Bws, C, D, X, W, alpha, rate, beta=None, MMt=None, N=None
) -> list[np.ndarray]:
    """The vertex matrices ``L_ii`` and ``L_ij + L_ji`` in numpy (the re-check)."""
    nw, p = Bws[0].shape[1], C.shape[0]
    nq = 0 if N is None else N.shape[0]

    def L(i, j, k):
        AXBW = Avs[i] @ X + Bvs[i] @ W[j]
        s11 = AXBW + AXBW.T + 2 * k * rate * X
        CX = C @ X
        if not nq:
            return np.block([
                [s11, k * Bws[i], k * CX.T],
                [k * Bws[i].T, -k * alpha * np.eye(nw), k * D.T],
                [k * CX, k * D, -k * alpha * np.eye(p)],
            ])  # fmt: skip
        NX = k * (N @ X)
        return np.block([
            [s11 + k * beta * MMt, k * Bws[i], k * CX.T, NX.T],
            [k * Bws[i].T, -k * alpha * np.eye(nw), k * D.T, np.zeros((nw, nq))],
            [k * CX, k * D, -k * alpha * np.eye(p), np.zeros((p, nq))],
            [NX, np.zeros((nq, nw)), np.zeros((nq, p)), -k * beta * np.eye(nq)],
        ])  # fmt: skip

    out = []
    for i in range(3):
        out.append(L(i, i, 1.0))
        for j in range(i + 1, 3):
            out.append(L(i, j, 0.5) + L(j, i, 0.5))
    return out


@renamed_keyword("scenario", "case")
def polytopic_design(
    case: ScenarioName | str,
    model: DivingPlaneModel,
    interval: tuple[float, float],
    *,
    disturbance: DisturbanceModel | None = None,
    uncertainty: UncertaintyModel | None = None,
    options: LMIOptions | None = None,
) -> PolytopicDesign:
    """Solve the polytopic LMI (:class:`PolytopicDesign`) over ``interval`` = (a, b) [m/s].

    Of ``options`` (default ``LMIOptions.for_scenario(case)``) the vertex LMIs use
    ``max_gain``, ``decay_rate`` and ``eps``; they are the paper's Eq. 21 / 24 form
    (``z = C x``), solved with Clarabel.

    Raises
    ------
    SynthesisError
        Solver status not ``optimal`` or a vertex LMI fails its numpy re-check.
    ValueError
        Bad interval or a plant that is not affine in (U, U^2).
    """
    import cvxpy as cp

    a, b = (positive_float("surge", v) for v in interval)
    if not a < b:
        raise ValueError(f"interval must have a < b, got ({a:g}, {b:g})")
    o = LMIOptions.for_scenario(case) if options is None else options
    mg, dr, eps = o.max_gain, o.decay_rate, o.eps
    dist = disturbance or DisturbanceModel()
    A0, A1, B2 = _affine_plant(model)
    V = _triangle(a, b)
    Avs = [A0 + u * A1 for u, _ in V]
    Bvs = [s * B2 for _, s in V]
    C = np.array([[0.0, 0.0, 1.0]])
    if case == "nominal":
        Bws, D = list(Bvs), np.zeros((1, 1))
    else:
        Bws, D = [dist.Di] * 3, dist.Do
    nq = 0
    MMt = N = None
    if case == "uncertain":
        unc = uncertainty or UncertaintyModel()
        MMt, N = unc.M @ unc.M.T, unc.N
        nq = N.shape[0]
    nw = Bws[0].shape[1]
    key = (nw, 1, nq, mg is not None)
    if key not in _POLY_CACHE:
        _POLY_CACHE[key] = _build_polytopic(*key)
    prob, pr, var = _POLY_CACHE[key]
    for i in range(3):
        pr["A"][i].value, pr["B"][i].value, pr["Bw"][i].value = Avs[i], Bvs[i], Bws[i]
    pr["C"].value, pr["D"].value = C, D
    pr["rate"].value, pr["eps"].value = float(dr or 0.0), eps
    if nq:
        pr["MMt"].value, pr["N"].value = MMt, N
    if mg is not None:
        mg_x = mg / float(np.linalg.norm(np.linalg.inv(_guidance_T(a)), 2))
        pr["kappa_sq"].value = mg_x * mg_x
    t0 = time.perf_counter()
    try:
        prob.solve(solver="CLARABEL", warm_start=False)  # history-independent (see report)
    except cp.SolverError as exc:
        raise SynthesisError(
            f"polytopic LMI on [{a:g}, {b:g}] m/s: status 'solver_error' ({exc})"
        ) from None
    elapsed = time.perf_counter() - t0
    if prob.status != cp.OPTIMAL:
        raise SynthesisError(
            f"polytopic LMI on [{a:g}, {b:g}] m/s: status '{prob.status}' (only 'optimal' accepted)"
        )
    X = np.array(var["X"].value, float)
    X = 0.5 * (X + X.T)
    W = np.array([np.array(w.value, float).reshape(1, 3) for w in var["W"]])
    alpha = float(var["alpha"].value)
    beta = None if var["beta"] is None else float(var["beta"].value)
    blocks = _vertex_blocks(Avs, Bvs, Bws, C, D, X, W, alpha, float(dr or 0.0), beta, MMt, N)
    margin = min([lmi_margin(X)] + [lmi_margin(-Lb) for Lb in blocks])
    if margin < -1e-9 * max(1.0, max(float(np.max(np.abs(Lb))) for Lb in blocks)):
        raise SynthesisError(
            f"polytopic LMI on [{a:g}, {b:g}] m/s: numpy re-check failed (margin {margin:.3e})"
        )
    return PolytopicDesign(
        interval=(a, b), vertices=V, X=X, W=W, alpha=alpha, beta=beta, lmi_margin=margin,
        solve_time=elapsed, max_gain=mg, decay_rate=dr,
    )  # fmt: skip


def _largest_feasible(solve, grid: np.ndarray) -> tuple[float, float] | None:
    """Largest ``[grid[i], grid[j]]`` on which ``solve(a, b)`` succeeds (two pointers).

    A sub-interval's triangle lies inside the interval's, so feasibility is inherited by
    sub-intervals and the scan needs O(n) solves.
    """
    best: tuple[float, float] | None = None
    j = 1
    for i in range(grid.size - 1):
        j = max(j, i + 1)
        while j < grid.size:
            try:
                solve(float(grid[i]), float(grid[j]))
            except SynthesisError:
                break
            if best is None or grid[j] - grid[i] > best[1] - best[0]:
                best = (float(grid[i]), float(grid[j]))
            j += 1
    return best


# --------------------------------------------------------------------------- the schedule


@dataclass(frozen=True)
class GainSchedule:
    """A certified surge-speed gain schedule ``K(U)`` (:data:`INTERPOLATION`).

    Attributes
    ----------
    grid : numpy.ndarray, shape (n,)
        Surge speeds [m/s], strictly increasing.
    K : numpy.ndarray, shape (n, 3)
        Gain of ``u = K e`` at each grid point.
    alpha : numpy.ndarray, shape (n,)
        Certified bound at each grid point.
    bound : float
        The schedule's stated H-infinity bound between the points (``max alpha`` for the
        grid method; the polytopic alpha for the polytopic method).
    method : str
        ``"grid"`` or ``"polytopic"``.
    scenario : str
        Paper scenario whose LMI designed it.
    vehicle : str
        Vehicle name (for people; the vehicle is identified by ``vehicle_hash``).
    vehicle_hash : str
        :func:`auvcas.model.vehicle.coefficient_hash` of the vehicle it was designed for.
    certificates : tuple of PointCertificate
        One per grid point.
    dense_check : DenseCheck or None
        The check between the points.
    certified : bool
        Every point certificate and the dense check passed.
    options : dict
        LMI and check options used.
    polytopic : dict or None
        The :class:`PolytopicDesign` (and its comparison with the grid method).
    design_time_s : float
        Wall-clock seconds of :func:`design_schedule`.
    interpolation : str
        :data:`INTERPOLATION`.
    """

    grid: np.ndarray
    K: np.ndarray
    alpha: np.ndarray
    bound: float
    method: str = "grid"
    scenario: str = "perturbed"
    vehicle: str = "paper"
    vehicle_hash: str = ""
    certificates: tuple[PointCertificate, ...] = ()
    dense_check: DenseCheck | None = None
    certified: bool = False
    options: dict[str, Any] = field(default_factory=dict)
    polytopic: dict[str, Any] | None = None
    design_time_s: float = 0.0
    interpolation: str = INTERPOLATION

    def __post_init__(self) -> None:
        g = np.asarray(self.grid, dtype=float).reshape(-1)
        if g.size < 1 or not np.all(np.isfinite(g)) or np.any(g <= 0):
            raise ValueError("schedule grid must be finite surge speeds > 0 m/s")
        if np.any(np.diff(g) <= 0):
            raise ValueError("schedule grid must be strictly increasing")
        K = np.asarray(self.K, dtype=float)
        if K.shape != (g.size, 3) or not np.all(np.isfinite(K)):
            raise ValueError(f"schedule K must be finite, shape ({g.size}, 3), got {K.shape}")
        alpha = np.asarray(self.alpha, dtype=float).reshape(-1)
        if alpha.size != g.size:
            raise ValueError(f"schedule alpha must have {g.size} entries, got {alpha.size}")
        for a in (g, K, alpha):
            a.setflags(write=False)
        object.__setattr__(self, "grid", g)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "alpha", alpha)

    @property
    def range(self) -> tuple[float, float]:
        """``(U_min, U_max)`` of the grid [m/s]."""
        return float(self.grid[0]), float(self.grid[-1])

    def gain(self, surge: Any) -> np.ndarray:
        """``K(U)`` (:func:`interpolate_gain`)."""
        return interpolate_gain(self.grid, self.K, surge)

    def to_dict(self) -> dict[str, Any]:
        """The ``schedule.json`` object."""
        return {
            "format": SCHEDULE_FORMAT,
            "method": self.method,
            "scenario": self.scenario,
            "vehicle": self.vehicle,
            "vehicle_hash": self.vehicle_hash,
            "certified": self.certified,
            "grid": self.grid,
            "K": self.K,
            "alpha": self.alpha,
            "interpolation": self.interpolation,
            "bound": self.bound,
            "dense_check": None if self.dense_check is None else self.dense_check.to_dict(),
            "certificates": [c.to_dict() for c in self.certificates],
            "polytopic": self.polytopic,
            "options": self.options,
            "design_time_s": self.design_time_s,
            "versions": _versions(),
        }

    @classmethod
    def from_dict(cls, d: Any) -> GainSchedule:
        """Rebuild a schedule from :meth:`to_dict` output.

        Raises
        ------
        ValueError
            ``d`` is not a schedule (one line naming what is missing or wrong).
        """
        if not isinstance(d, dict) or d.get("format") != SCHEDULE_FORMAT:
            raise ValueError(f"not a gain schedule (expected 'format': '{SCHEDULE_FORMAT}')")
        missing = [k for k in ("grid", "K", "alpha", "bound", "method") if k not in d]
        if missing:
            raise ValueError(f"not a gain schedule: missing {', '.join(missing)}")
        try:
            certs = tuple(PointCertificate.from_dict(c) for c in d.get("certificates") or ())
            dc = d.get("dense_check")
            return cls(
                grid=np.asarray(d["grid"], float),
                K=np.asarray(d["K"], float),
                alpha=np.asarray(d["alpha"], float),
                bound=float(d["bound"]),
                method=str(d["method"]),
                scenario=str(d.get("scenario", "")),
                vehicle=str(d.get("vehicle", "")),
                vehicle_hash=str(d.get("vehicle_hash", "")),
                certificates=certs,
                dense_check=None if dc is None else DenseCheck.from_dict(dc),
                certified=bool(d.get("certified", False)),
                options=dict(d.get("options") or {}),
                polytopic=d.get("polytopic"),
                design_time_s=float(d.get("design_time_s", 0.0)),
                interpolation=str(d.get("interpolation", INTERPOLATION)),
            )
        except (TypeError, KeyError, ValueError) as exc:
            raise ValueError(f"not a valid gain schedule: {' '.join(str(exc).split())}") from None

    def save(self, path: Any) -> Any:
        """Write ``schedule.json`` atomically; returns the path."""
        return _io.atomic_write_text(path, _io.dumps(self.to_dict()) + "\n")


class UntrustedScheduleError(ValueError):
    """A schedule file failed a re-check against the vehicle it would fly (names the check)."""


def verify_schedule(
    sched: GainSchedule,
    vehicle: Vehicle,
    *,
    disturbance: DisturbanceModel | None = None,
    guidance_law: Any = None,
) -> GainSchedule:
    """Re-run a schedule's certificate against ``vehicle``; return it, or refuse it.

    Nothing the file says about itself is believed: ``certified`` must be true (a file
    that says false is refused), the vehicle is identified by
    :func:`~auvcas.model.vehicle.coefficient_hash` (not its name), and then every check
    :func:`design_schedule` made is made again on ``vehicle``'s own linearisation: at each
    grid point the inner loop ``A + B K T`` and the running loop ``(w, q, theta, z)`` are
    Hurwitz and the H-infinity norm of the scenario's channel is within the stored alpha
    (and alpha within the stored bound); between the points the dense check of
    :func:`dense_check` holds against the stored bound, with the file's density and margin
    (but never fewer than :data:`DEFAULT_DENSITY` points per interval or a margin below
    :data:`DEFAULT_STABILITY_MARGIN`).  The channel uses ``disturbance`` (default the
    scenario's :class:`~auvcas.model.disturbance.DisturbanceModel`) and the effort weight the
    file states.

    Raises
    ------
    UntrustedScheduleError
        One line naming the failing check.
    """
    who = f"schedule for vehicle {sched.vehicle!r}" if sched.vehicle else "unnamed schedule"
    if not sched.certified:
        raise UntrustedScheduleError(f"{who} is marked 'certified: false': refused")
    want = coefficient_hash(vehicle)
    if sched.vehicle_hash != want:
        have = sched.vehicle_hash or "none"
        raise UntrustedScheduleError(
            f"{who} was certified for another vehicle: its coefficient hash {have[:23]} is not "
            f"{vehicle.name!r}'s {want[:23]} (vehicles are identified by their coefficients, "
            "not their names; design a schedule for this vehicle)"
        )
    if sched.scenario not in SCENARIOS:
        raise UntrustedScheduleError(f"{who}: unknown scenario {sched.scenario!r}")
    opts = sched.options
    rho = float(opts.get("effort_weight", SCENARIO_DEFAULTS[sched.scenario]["effort_weight"]))
    if not (math.isfinite(rho) and rho >= 0):
        raise UntrustedScheduleError(f"{who}: effort weight {rho!r} is not a number >= 0")
    g_opts = opts.get("guidance") or {}
    gl = RunningLoopGuidance.of(guidance_law) if guidance_law is not None else (
        RunningLoopGuidance(**{k: float(g_opts[k]) for k in ("theta_I", "K_z") if k in g_opts})
    )  # fmt: skip
    density = max(int(opts.get("density", DEFAULT_DENSITY)), DEFAULT_DENSITY)
    margin = max(float(opts.get("stability_margin", DEFAULT_STABILITY_MARGIN)),
                 DEFAULT_STABILITY_MARGIN)  # fmt: skip
    bound = float(sched.bound)
    if not (math.isfinite(bound) and bound > 0):
        raise UntrustedScheduleError(f"{who}: stored bound {bound!r} is not a number > 0")
    model = DivingPlaneModel(vehicle)
    dist = disturbance or DisturbanceModel()
    plants: dict[float, Any] = {}

    def plant_at(U: float) -> Any:
        return plants.setdefault(U, model.linearize(surge=U))

    def channel_at(plant: Any, k: Any = None, U: float | None = None) -> PerformanceChannel:
        return performance_channel(sched.scenario, plant, dist, K=k, surge=U, rho=rho)

    for U, K, alpha in zip(sched.grid, sched.K, sched.alpha, strict=True):
        U, alpha = float(U), float(alpha)
        at = f"{who} at U = {U:g} m/s"
        if not (alpha > 0 and alpha <= bound * (1 + HINF_RTOL)):
            raise UntrustedScheduleError(
                f"{at}: stored alpha {alpha:.6g} exceeds the bound {bound:.6g}"
            )
        plant = plant_at(U)
        pc = _certify(U, np.asarray(K, float), alpha, plant, channel_at(plant, K, U), None, gl)
        inner = float(np.max(pc.eigenvalues.real))
        run = float(np.max(pc.running_eigenvalues.real))
        if inner >= 0:
            raise UntrustedScheduleError(
                f"{at}: inner loop A + B K T is not Hurwitz (max Re {inner:.4g} 1/s)"
            )
        if run >= 0:
            raise UntrustedScheduleError(
                f"{at}: running loop (w, q, theta, z) is not Hurwitz (max Re {run:.4g} 1/s)"
            )
        if not pc.passed:
            raise UntrustedScheduleError(
                f"{at}: H-inf norm {pc.hinf:.6g} exceeds the stored alpha {alpha:.6g}"
            )
    local = sched.alpha if sched.method == "grid" else None  # as design_schedule checked it
    dc = dense_check(sched.grid, sched.K, bound, channel_at, plant_at, density=density,
                     margin=margin, guidance_law=gl, local_alpha=local)  # fmt: skip
    if not dc.passed:
        a, b = dc.failed_intervals[0]
        raise UntrustedScheduleError(
            f"{who}: the check between grid points fails on [{a:g}, {b:g}] m/s (worst norm "
            f"{dc.worst_norm:.6g} vs bound {bound:.6g}; worst max Re(eig) of A + B K T "
            f"{dc.worst_max_real_eigenvalue:.4g} 1/s vs -{margin:g}; of the running loop "
            f"{dc.worst_running_max_real_eigenvalue:.4g} 1/s vs < 0)"
        )
    return sched


#: Largest schedule file read [bytes] (a 64-point schedule is ~100 kB).
MAX_SCHEDULE_BYTES = 4 << 20


def load_schedule(path: Any, vehicle: Vehicle | None = None) -> GainSchedule:
    """Read a ``schedule.json`` written by :meth:`GainSchedule.save`.

    Only a regular file of at most :data:`MAX_SCHEDULE_BYTES`, nested at most
    :data:`auvcas.core._io.MAX_NESTING` levels, is read.  With ``vehicle`` (the vehicle it
    will fly) the schedule is then re-checked by :func:`verify_schedule` before it is
    returned.

    Raises
    ------
    ValueError
        The file is missing, oversized, not a regular file, not JSON, or not a schedule
        (one line).
    UntrustedScheduleError
        With ``vehicle``: a check failed (the message names it).
    """
    data = _io.load_json_file(path, "schedule", MAX_SCHEDULE_BYTES)
    try:
        sched = GainSchedule.from_dict(data)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    if vehicle is None:
        return sched
    try:
        return verify_schedule(sched, vehicle)
    except UntrustedScheduleError as exc:
        raise UntrustedScheduleError(f"{path}: {exc}") from None


def _versions() -> dict[str, str]:
    from importlib import metadata

    out = {}
    for pkg in ("auvcas", "numpy", "cvxpy", "clarabel", "casadi", "scipy"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:  # pragma: no cover
            out[pkg] = "unknown"
    return out


def _surges(surges: Any) -> np.ndarray:
    try:
        g = np.asarray([float(u) for u in surges], dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"surges must be a sequence of speeds [m/s], got {surges!r}") from None
    if g.size < 1:
        raise ValueError("surges must contain at least one speed")
    if not np.all(np.isfinite(g)) or np.any(g <= 0):
        raise ValueError(f"surge speeds must be finite and > 0 m/s, got {g.tolist()}")
    if np.any(np.diff(g) <= 0):
        raise ValueError("surge speeds must be strictly increasing")
    return g


@renamed_keyword("scenario", "case")
def design_schedule(
    case: ScenarioName | str,
    surges: Sequence[float],
    *,
    vehicle: Vehicle | None = None,
    method: Method = "grid",
    density: int = DEFAULT_DENSITY,
    stability_margin: float = DEFAULT_STABILITY_MARGIN,
    max_refinements: int = DEFAULT_REFINEMENTS,
    max_points: int = DEFAULT_MAX_POINTS,
    disturbance: DisturbanceModel | None = None,
    uncertainty: UncertaintyModel | None = None,
    options: LMIOptions | None = None,
    guidance_law: Any = None,
) -> GainSchedule:
    """Design and certify a surge-speed gain schedule (module docstring).

    Parameters
    ----------
    case : {"nominal", "perturbed", "uncertain"}
        The LMI of the design (Theorem 3 or 4, docs/paper-reading.md section 5).
    surges : sequence of float
        Design grid [m/s], strictly increasing, > 0 (one point gives a fixed gain).
    vehicle : Vehicle, optional
        Default :func:`auvcas.paper_vehicle`.
    method : {"grid", "polytopic"}
        ``"grid"``: one LMI per grid point (cached DPP problem of :mod:`auvcas.design.lmi`).
        ``"polytopic"``: one LMI over the interval (:func:`polytopic_design`); the grid
        holds ``K(U)`` at the given speeds, and the grid design is solved too to report
        how conservative the polytopic bound is.
    density : int
        Dense-check points per design interval (>= 10).
    stability_margin : float
        Required ``max Re(eig) <= -margin`` [1/s] on the dense grid.
    max_refinements : int
        Rounds of refining failed intervals (grid method) before giving up.
    max_points : int
        Largest grid a refinement may reach.
    disturbance, uncertainty : optional
        Scenario data (defaults of the scenario).
    options : LMIOptions, optional
        The LMI options of every grid point (default
        ``LMIOptions.for_scenario(case)``); the polytopic method uses ``max_gain``,
        ``decay_rate`` and ``eps`` of them, and designs its grid comparison with
        ``effort_weight = 0`` (the vertex LMIs' form).
    guidance_law : object with ``theta_I`` [rad], ``K_z`` [1/m], optional
        The guidance the schedule flies with (default the simulation's): the running loop
        ``(w, q, theta, z)`` must be Hurwitz at every grid and dense-check point.

    Returns
    -------
    GainSchedule
        Certified (``certified`` is True).

    Raises
    ------
    ScheduleError
        A grid point is infeasible, the dense check still fails after the refinements (the
        message names the interval), or the polytopic LMI is infeasible (the message names
        the largest feasible sub-interval).
    ValueError
        Bad input.
    """
    t0 = time.perf_counter()
    if case not in SCENARIOS:
        raise ValueError(f"scenario must be one of {list(SCENARIOS)}, got {case!r}")
    if method not in ("grid", "polytopic"):
        raise ValueError(f"method must be 'grid' or 'polytopic', got {method!r}")
    grid = _surges(surges)
    if not isinstance(density, int) or density < 10:
        raise ValueError(f"density must be an integer >= 10, got {density!r}")
    if grid.size > max_points:
        raise ValueError(f"at most {max_points} grid points, got {grid.size}")
    margin = float(stability_margin)
    v = paper_vehicle() if vehicle is None else vehicle
    model = DivingPlaneModel(v)
    dist = disturbance or DisturbanceModel()
    unc = uncertainty or UncertaintyModel()
    gl = RunningLoopGuidance.of(guidance_law)
    plants: dict[float, Any] = {}

    def plant_at(U: float) -> Any:
        if U not in plants:
            plants[U] = model.linearize(surge=U)
        return plants[U]

    lmi_options = LMIOptions.for_scenario(case) if options is None else options
    if method == "polytopic":
        # the vertex LMIs are the paper's Eq. 21 form: compare with grid designs of that form
        lmi_options = dataclasses.replace(lmi_options, effort_weight=0.0)
    rho = lmi_options.effort_weight

    def channel_at(plant: Any, k: Any = None, U: float | None = None) -> PerformanceChannel:
        return performance_channel(case, plant, dist, K=k, surge=U, rho=rho)

    used = {
        "density": density,
        "stability_margin": margin,
        "max_refinements": max_refinements,
        "guidance": {"theta_I": gl.theta_I, "K_z": gl.K_z},
        **lmi_options.to_dict(),
    }
    points: dict[float, PointCertificate] = {}

    def design_point(U: float) -> PointCertificate:
        if U not in points:
            plant = plant_at(U)
            try:
                K, alpha, cert, ch = _lmi_design(case, plant, dist, unc, lmi_options, gl)
            except SynthesisError as exc:
                raise ScheduleError(
                    f"{case} design at U = {U:g} m/s failed: {exc}", interval=(U, U)
                ) from None
            pc = _certify(U, K, alpha, plant, ch, cert, gl)
            if not pc.passed:
                run_re = float(np.max(pc.running_eigenvalues.real))
                raise ScheduleError(
                    f"certificate at U = {U:g} m/s failed: norm {pc.hinf:.6g}, alpha {alpha:.6g}, "
                    f"running loop max Re(eig) {run_re:.4g} 1/s",
                    interval=(U, U),
                )
            points[U] = pc
        return points[U]

    def assemble(g, certs, bound, dc, poly, meth) -> GainSchedule:
        return GainSchedule(
            grid=g, K=np.array([c.K for c in certs]), alpha=np.array([c.alpha for c in certs]),
            bound=bound, method=meth, scenario=case, vehicle=v.name,
            vehicle_hash=coefficient_hash(v), certificates=tuple(certs),
            dense_check=dc, certified=dc.passed and all(c.passed for c in certs),
            options=used, polytopic=poly, design_time_s=time.perf_counter() - t0,
        )  # fmt: skip

    if method == "polytopic":
        return _polytopic_schedule(
            case, model, grid, dist, unc, lmi_options, plant_at, channel_at, design_point,
            assemble, density, margin, gl,
        )  # fmt: skip

    g = grid
    for _round in range(max_refinements + 1):
        certs = [design_point(float(u)) for u in g]
        bound = float(max(c.alpha for c in certs))
        K = np.array([c.K for c in certs])
        dc = dense_check(g, K, bound, channel_at, plant_at, density=density, margin=margin,
                         guidance_law=gl, local_alpha=[c.alpha for c in certs])  # fmt: skip
        if dc.passed:
            return assemble(g, certs, bound, dc, None, "grid")
        mids = [0.5 * (a + b) for a, b in dc.failed_intervals]
        if _round == max_refinements or g.size + len(mids) > max_points:
            break
        g = np.unique(np.concatenate([g, mids]))
    sched = assemble(g, certs, bound, dc, None, "grid")
    a, b = dc.failed_intervals[0]
    raise ScheduleError(
        f"schedule not certified between grid points: interval [{a:g}, {b:g}] m/s fails the "
        f"dense check (worst norm {dc.worst_norm:.6g} at U = {dc.worst_surge:g} m/s vs bound "
        f"{bound:.6g}; worst max Re(eig) {dc.worst_max_real_eigenvalue:.4g} 1/s at U = "
        f"{dc.worst_eigenvalue_surge:g} m/s vs -{margin:g}; running loop worst max Re(eig) "
        f"{dc.worst_running_max_real_eigenvalue:.4g} 1/s vs < 0) after refining to {g.size} points",
        interval=(a, b),
        schedule=sched,
    )


def _polytopic_schedule(
    case, model, grid, dist, unc, lmi_options, plant_at, channel_at, design_point, assemble,
    density, margin, gl=None,
) -> GainSchedule:  # fmt: skip
    if grid.size < 2:
        raise ValueError("the polytopic method needs at least 2 surge speeds (an interval)")

    def solve(a: float, b: float) -> PolytopicDesign:
        return polytopic_design(
            case, model, (a, b), disturbance=dist, uncertainty=unc, options=lmi_options
        )

    lo, hi = float(grid[0]), float(grid[-1])
    try:
        poly = solve(lo, hi)
    except SynthesisError as exc:
        best = _largest_feasible(solve, grid)
        where = "none" if best is None else f"[{best[0]:g}, {best[1]:g}] m/s"
        raise ScheduleError(
            f"polytopic LMI infeasible over [{lo:g}, {hi:g}] m/s ({exc}); largest feasible "
            f"sub-interval on the grid: {where}",
            interval=(lo, hi),
            feasible_interval=best,
        ) from None
    certs = []
    for u in grid:
        plant = plant_at(float(u))
        certs.append(
            _certify(float(u), poly.gain(float(u)), poly.alpha, plant,
                     channel_at(plant), None, gl)
        )  # fmt: skip
    dc = dense_check(grid, [c.K for c in certs], poly.alpha, channel_at, plant_at,
                     density=density, margin=margin, guidance_law=gl)  # fmt: skip
    # The grid method on the same grid, for the conservatism of the polytopic bound.
    try:
        grid_alpha = np.array([design_point(float(u)).alpha for u in grid])
        conservatism = {
            "grid_bound": float(grid_alpha.max()),
            "polytopic_bound": poly.alpha,
            "ratio": poly.alpha / float(grid_alpha.max()),
            "grid_alpha": grid_alpha,
        }
    except ScheduleError as exc:
        conservatism = {"grid_bound": None, "polytopic_bound": poly.alpha, "error": str(exc)}
    info = {**poly.to_dict(), "conservatism": conservatism,
            "max_gain_norm_e": float(max(np.linalg.norm(c.K) for c in certs))}  # fmt: skip
    sched = assemble(grid, certs, poly.alpha, dc, info, "polytopic")
    if not sched.certified:
        iv = dc.failed_intervals[0] if dc.failed_intervals else (lo, hi)
        raise ScheduleError(
            f"polytopic schedule table not certified on [{iv[0]:g}, {iv[1]:g}] m/s "
            f"(worst norm {dc.worst_norm:.6g} vs bound {poly.alpha:.6g}; running loop worst "
            f"max Re(eig) {dc.worst_running_max_real_eigenvalue:.4g} 1/s; grid points "
            f"passed: {all(c.passed for c in certs)})",
            interval=iv,
            schedule=sched,
        )
    return sched
