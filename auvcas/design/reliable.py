"""Reliable H-infinity gains: one Lyapunov matrix for every stern-plane effectiveness.

A loss of effectiveness of the stern plane scales the applied angle, ``delta_s = lambda u``
with ``lambda in [lambda_min, 1]`` (:class:`~auvcas.model.actuator.FaultKind`), so the plant
input matrix becomes ``B lambda``.  The scenario's LMI (Theorem 3, Eq. 21, or Theorem 4,
Eq. 24) is affine in ``B`` for fixed ``(X, W)``, hence affine in lambda: if it holds at the
two vertices ``lambda_min`` and 1 with one ``X`` and one ``W`` (polytopic, quadratic
stability), it holds at every lambda in between, and ``K = W X^-1`` keeps the certified
loop Hurwitz with the H-infinity bound alpha for every constant lambda, and even for a
lambda that varies in time (the common ``V = x^T X^-1 x`` decreases along every vertex
field).  Theorem 4's ``beta`` may differ per vertex: the LMI is affine in (lambda, beta)
jointly, so the convex combination of the vertex betas serves in between.

The disturbance channel is not scaled: in the nominal scenario ``D_i = B`` is the plant
input disturbance of the undamaged plant (a fin fault changes what the fin does, not what
the sea does).  The performance output ``z = [C x; rho u]`` weights the commanded angle.

The result is certified the auvcas way, without trusting the solver
(:mod:`auvcas.design.certificate`): the LMI blocks are re-evaluated in numpy at each vertex
with a full :class:`~auvcas.design.certificate.Certificate` there, and a dense grid over
lambda re-checks the eigenvalues of the running loop ``A + lambda B K T`` and its
H-infinity norm by the independent Hamiltonian method (:func:`hinf_norm`).  The cost of
reliability is reported against the nominal gain of :func:`auvcas.design.policy.design`:
alpha (certified where it is certified), the achieved norm and ``||K||_2`` at ``lambda = 1``
and at ``lambda_min``.  A ``lambda_min`` with no common solution raises a
:class:`~auvcas.core.errors.SynthesisError` that names the smallest feasible ``lambda_min``
found by bisection.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvcas.core._validate import positive_float
from auvcas.core.errors import SynthesisError
from auvcas.design import blocks as lmi_blocks
from auvcas.design.certificate import (
    HINF_RTOL,
    Certificate,
    build_certificate,
    closed_loop_system,
    hinf_norm,
    sample_deltas,
)
from auvcas.design.lmi import SOLVER_OPTIONS, SynthesisResult
from auvcas.design.options import SCENARIO_DEFAULTS, LMIOptions
from auvcas.design.policy import design, guidance_transform, scenario_data

__all__ = [
    "DEFAULT_EFFECTIVENESS_MIN",
    "DENSE_POINTS",
    "LambdaSweep",
    "ReliabilityCost",
    "ReliableResult",
    "design_reliable",
    "lambda_sweep",
    "reliability_cost",
]

#: Default smallest stern-plane effectiveness the reliable gain is designed for (70 % loss).
DEFAULT_EFFECTIVENESS_MIN = 0.3

#: Points of the dense lambda grid of the certificate (uniform on [lambda_min, 1]).
DENSE_POINTS = 101

#: Bisection steps for the smallest feasible lambda_min (interval width 2^-10 of [lambda_min, 1]).
BISECTION_STEPS = 10

_THEOREM = {"nominal": "Theorem 3, Eq. 21", "perturbed": "Theorem 3, Eq. 21"}


@dataclass(frozen=True)
class LambdaSweep:
    """Running-loop eigenvalues and H-infinity norm of a gain on a grid of effectiveness.

    Attributes
    ----------
    lambdas : numpy.ndarray
        Effectiveness values (1 = healthy fin).
    max_real : numpy.ndarray
        Largest real part of the eigenvalues of ``A + lambda B K T`` [1/s] at each lambda.
    hinf : numpy.ndarray
        ``||C_z (sI - A_cl(lambda))^-1 B_w + D_zw||_inf`` at each lambda (independent
        Hamiltonian method; ``inf`` where the loop is not Hurwitz).
    bound : float
        The alpha it is compared with (``nan`` when none is claimed).
    """

    lambdas: np.ndarray
    max_real: np.ndarray
    hinf: np.ndarray
    bound: float = math.nan

    @property
    def stable(self) -> bool:
        """Every loop on the grid is Hurwitz."""
        return bool(np.all(self.max_real < 0.0))

    @property
    def passed(self) -> bool:
        """Stable everywhere and (when a bound is claimed) the norm within it."""
        if not self.stable:
            return False
        return math.isnan(self.bound) or bool(np.all(self.hinf <= self.bound * (1 + HINF_RTOL)))

    @property
    def worst_hinf(self) -> float:
        """Largest norm on the grid."""
        return float(np.max(self.hinf))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the grid ends, worst values, pass flag)."""
        return {
            "lambda_range": [float(self.lambdas[0]), float(self.lambdas[-1])],
            "points": int(self.lambdas.size),
            "worst_max_real_part": float(np.max(self.max_real)),
            "worst_hinf": self.worst_hinf,
            "bound": None if math.isnan(self.bound) else self.bound,
            "passed": self.passed,
        }


def lambda_sweep(
    plant: Any,
    K: Any,
    Di: Any,
    Do: Any,
    lambdas: Any,
    *,
    T: Any = None,
    effort_weight: float = 0.0,
    bound: float = math.nan,
) -> LambdaSweep:
    """Evaluate the loop ``A + lambda B K T`` of a gain at each lambda (numpy only).

    Parameters
    ----------
    plant : LinearPlant or object with ``A, B, C``
        Design plant (Eq. 12).
    K : array_like, shape (1, n)
        Gain of ``u = K e``, ``e = T x`` [rad per state unit].
    Di, Do : array_like
        Disturbance matrices of the scenario (unscaled by lambda).
    lambdas : array_like
        Effectiveness values.
    T : array_like, optional
        Guidance coordinates (:func:`~auvcas.design.policy.guidance_transform`).
    effort_weight : float
        rho of ``z = [C x; rho u]``.
    bound : float
        Claimed alpha (``nan``: none).

    Returns
    -------
    LambdaSweep
    """
    A, B, C = (np.asarray(M, dtype=float) for M in (plant.A, plant.B, plant.C))
    lam = np.asarray(lambdas, dtype=float).ravel()
    mr, hn = np.empty(lam.size), np.empty(lam.size)
    for i, li in enumerate(lam):
        s = closed_loop_system(A, li * B, C, K, Di, Do, T=T, effort_weight=effort_weight)
        mr[i] = float(np.max(np.linalg.eigvals(s.A_cl).real))
        hn[i] = hinf_norm(s.A_cl, s.B_w, s.C_z, s.D_zw)
    return LambdaSweep(lambdas=lam, max_real=mr, hinf=hn, bound=float(bound))


@dataclass(frozen=True)
class ReliableResult:
    """A certified gain for every stern-plane effectiveness in ``[lambda_min, 1]``.

    Attributes
    ----------
    K : numpy.ndarray, shape (1, 3)
        Gain of ``u = K e`` [rad per state unit].
    X : numpy.ndarray, shape (3, 3)
        The common ``X = P^-1 > 0`` (design coordinates).
    W : numpy.ndarray
        ``W = K X``.
    alpha : float
        H-infinity bound certified at every lambda in ``[lambda_min, 1]``.
    alpha_min : float
        The minimum of alpha found first (``alpha = (1 + alpha_slack) alpha_min`` with
        centring, else equal).
    lambda_min : float
        Smallest effectiveness designed for.
    case : str
        Scenario.
    theorem : str
        The LMI solved at the vertices.
    surge : float or None
        Design speed U [m/s] (guidance coordinates), None for ``u = K x``.
    T : numpy.ndarray or None
        Guidance coordinates.
    betas : tuple of float
        Theorem 4's beta per vertex (empty for Theorem 3).
    vertices : dict of float to Certificate
        Full numpy certificate at ``lambda_min`` and at 1.
    dense : LambdaSweep
        Dense check over lambda (:data:`DENSE_POINTS` points).
    options : dict
        The LMI options used (max_gain, decay_rate, effort_weight, alpha_slack, eps, solver).
    solve_time : float
        Wall-clock seconds of the solves.
    """

    K: np.ndarray
    X: np.ndarray
    W: np.ndarray
    alpha: float
    alpha_min: float
    lambda_min: float
    case: str
    theorem: str
    surge: float | None
    T: np.ndarray | None
    betas: tuple[float, ...]
    vertices: dict[float, Certificate]
    dense: LambdaSweep
    options: dict[str, Any]
    solve_time: float
    lmi_options: LMIOptions | None = field(repr=False, default=None)
    Di: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))
    Do: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))

    @property
    def passed(self) -> bool:
        """Both vertex certificates and the dense check pass."""
        return all(c.passed for c in self.vertices.values()) and self.dense.passed

    @property
    def gain_norm(self) -> float:
        """``||K||_2``."""
        return float(np.linalg.norm(self.K, 2))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of ``auvcas design --reliable``."""
        return {
            "K": self.K,
            "alpha": self.alpha,
            "alpha_min": self.alpha_min,
            "gain_norm": self.gain_norm,
            "lambda_min": self.lambda_min,
            "scenario": self.case,
            "theorem": self.theorem,
            "surge": self.surge,
            "betas": list(self.betas),
            "X": self.X,
            "W": self.W,
            "vertices": {f"{k:g}": c.to_dict() for k, c in self.vertices.items()},
            "dense": self.dense.to_dict(),
            "options": dict(self.options),
            "solve_time": self.solve_time,
            "passed": self.passed,
        }


def _check_lambda_min(value: Any) -> float:
    v = positive_float("effectiveness_min", value)
    if v > 1.0:
        raise ValueError(f"effectiveness_min must be in (0, 1], got {value!r}")
    return v


def _options(case: str, options: LMIOptions | None) -> dict[str, Any]:
    """The options as plain values (defaults: ``LMIOptions.for_scenario(case)``)."""
    o = LMIOptions.for_scenario(case) if options is None else options
    if not isinstance(o, LMIOptions):
        raise ValueError(f"options must be an LMIOptions, got {type(o).__name__}")
    if o.objective != "min_alpha":
        raise ValueError(
            "design_reliable minimises alpha; objective='feasibility' is not supported"
        )
    return {
        "max_gain": o.max_gain,
        "decay_rate": 0.0 if o.decay_rate is None else float(o.decay_rate),
        "effort_weight": float(o.effort_weight),
        "alpha_slack": o.alpha_slack,
        "eps": float(o.eps),
        "solver": str(o.solver),
        "n_delta": int(o.n_delta),
        "lmi_options": o,
    }


@dataclass(frozen=True)
class _Data:
    """The LMI data in design coordinates (input scaled by ``s``, a power of two)."""

    A: np.ndarray
    B: np.ndarray
    Cz: np.ndarray
    Dzu: np.ndarray | None
    Di: np.ndarray
    Dzw: np.ndarray
    MMt: np.ndarray | None
    N: np.ndarray | None
    s: float


def _data(plant: Any, data: dict[str, np.ndarray], T: np.ndarray | None, rho: float) -> _Data:
    A, B, C = (np.asarray(M, dtype=float) for M in (plant.A, plant.B, plant.C))
    Di, Do = data["Di"], data["Do"]
    M, N = data.get("M"), data.get("N")
    if T is not None:
        Ti = np.linalg.inv(T)
        A, B, C, Di = T @ A @ Ti, T @ B, C @ Ti, T @ Di
        if M is not None:
            M, N = T @ M, N @ Ti
    n, m, p, nw = A.shape[0], B.shape[1], C.shape[0], Di.shape[1]
    if rho > 0:
        Cz = np.vstack([C, np.zeros((m, n))])
        Dzu = np.vstack([np.zeros((p, m)), rho * np.eye(m)])
        Dzw = np.vstack([Do, np.zeros((m, nw))])
    else:
        Cz, Dzu, Dzw = C, None, Do
    nb = float(np.linalg.norm(B, 2))
    s = 1.0 if nb <= 0 else float(2.0 ** round(np.log2(nb)))
    MMt = None if M is None else M @ M.T
    return _Data(A, B, Cz, Dzu, Di, Dzw, MMt, N, s)


def _vertex_block(d: _Data, lam: float, X, W, alpha, beta, rate, bmat, s: float = 1.0):
    """Eq. 21 / 24 at effectiveness ``lam``; ``W`` in units of ``u / s``."""
    B = lam * d.B / s
    Dzu = None if d.Dzu is None else d.Dzu / s
    if d.N is None:
        return lmi_blocks.eq21(d.A, B, d.Cz, Dzu, d.Di, d.Dzw, X, W, alpha, rate=rate, bmat=bmat)
    return lmi_blocks.eq24(
        d.A, B, d.Cz, Dzu, d.Di, d.Dzw, d.MMt, d.N, X, W, alpha, beta, rate=rate, bmat=bmat
    )


def _solve(d: _Data, lams: tuple[float, ...], o: dict[str, Any], alpha_fixed: float | None):
    """One common (X, W) for the vertex LMIs; returns (status, X, W_scaled, alpha, betas, lam_g)."""
    import cvxpy as cp

    n, m = d.B.shape
    eps, rate = o["eps"], o["decay_rate"]
    X = cp.Variable((n, n), symmetric=True)
    W = cp.Variable((m, n))
    alpha = cp.Variable() if alpha_fixed is None else alpha_fixed
    cons = [X >> eps * np.eye(n)]
    if alpha_fixed is None:
        cons.append(alpha >= eps)
    betas = []
    for lam in lams:
        beta = None
        if d.N is not None:
            beta = cp.Variable()
            betas.append(beta)
            cons.append(beta >= eps)
        L = _vertex_block(d, lam, X, W, alpha, beta, rate, cp.bmat, s=d.s)
        cons.append(0.5 * (L + L.T) << -eps * np.eye(L.shape[0]))
    lam_g = None
    if o["max_gain"] is not None:
        lam_g = cp.Variable()
        G = lmi_blocks.gain_bound(W, X, lam_g, (o["max_gain"] * d.s) ** 2, bmat=cp.bmat)
        cons += [lam_g >= eps, X - lam_g * np.eye(n) >> eps * np.eye(n)]
        cons.append(0.5 * (G + G.T) >> eps * np.eye(m + n))
    obj = cp.Minimize(alpha) if alpha_fixed is None else cp.Minimize(0)
    prob = cp.Problem(obj, cons)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=o["solver"], **SOLVER_OPTIONS[o["solver"]])
    except cp.SolverError as exc:
        return f"solver_error ({exc})", None
    if prob.status != cp.OPTIMAL:
        return str(prob.status), None
    a = float(alpha.value) if alpha_fixed is None else float(alpha_fixed)
    Xv = np.array(X.value, dtype=float)
    return "optimal", (
        0.5 * (Xv + Xv.T),
        np.array(W.value, dtype=float).reshape(m, n),
        a,
        tuple(float(b.value) for b in betas),
        None if lam_g is None else float(lam_g.value),
    )


def _smallest_feasible(d: _Data, lam_min: float, o: dict[str, Any]) -> float | None:
    """Bisection on lambda_min in ``(lam_min, 1]`` for the smallest with a common solution."""
    status, _ = _solve(d, (1.0,), o, None)
    if status != "optimal":
        return None
    lo, hi = lam_min, 1.0  # lo infeasible, hi feasible
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        status, _ = _solve(d, (mid, 1.0), o, None)
        lo, hi = (lo, mid) if status == "optimal" else (mid, hi)
    return hi


def design_reliable(
    case: str,
    plant: Any,
    *,
    effectiveness_min: float = DEFAULT_EFFECTIVENESS_MIN,
    guidance: bool = True,
    disturbance: Any = None,
    uncertainty: Any = None,
    dense_points: int = DENSE_POINTS,
    options: LMIOptions | None = None,
) -> ReliableResult:
    """Reliable gain of a paper scenario: the scenario's LMI at ``lambda_min`` and 1, one X.

    Parameters
    ----------
    case : {"nominal", "perturbed", "uncertain"}
        Paper scenario (its theorem and data as in :func:`auvcas.design.policy.design`).
    plant : LinearPlant
        Design plant (``plant.surge`` is needed with ``guidance=True``).
    effectiveness_min : float
        lambda_min in (0, 1] (default 0.3: the fin keeps 30 % of its effect).
    guidance : bool
        Design in the guidance-error coordinates ``e = T x`` (default, as ``design``).
    disturbance, uncertainty : optional
        Scenario data (defaults as ``design``).
    dense_points : int
        Points of the dense lambda check (>= 2).
    options : LMIOptions, optional
        ``max_gain``, ``decay_rate``, ``effort_weight``, ``alpha_slack``, ``eps``,
        ``solver``, ``n_delta`` (default ``LMIOptions.for_scenario(case)``); the objective
        must be ``"min_alpha"``.

    Returns
    -------
    ReliableResult
        Passing vertex certificates and dense check.

    Raises
    ------
    SynthesisError
        No common solution (status ``"infeasible"`` or the solver's; the message names the
        smallest feasible lambda_min found by bisection, or says that even lambda = 1 is
        infeasible), or a failed certificate (status ``"certificate_failed"``).
    ValueError
        Bad scenario, lambda_min or options.
    """
    if case not in SCENARIO_DEFAULTS:
        raise ValueError(f"scenario must be one of {list(SCENARIO_DEFAULTS)}, got {case!r}")
    lam_min = _check_lambda_min(effectiveness_min)
    if not isinstance(dense_points, int) or dense_points < 2:
        raise ValueError(f"dense_points must be an integer >= 2, got {dense_points!r}")
    o = _options(case, options)
    theorem = _THEOREM.get(case, "Theorem 4, Eq. 24")
    data = scenario_data(case, plant, disturbance=disturbance, uncertainty=uncertainty)
    surge = float(plant.surge) if guidance else None
    T = guidance_transform(np.asarray(plant.A).shape[0], surge) if guidance else None
    d = _data(plant, data, T, o["effort_weight"])
    lams = (lam_min, 1.0) if lam_min < 1.0 else (1.0,)
    where = f"U = {surge:g} m/s, " if surge is not None else ""

    t0 = time.perf_counter()
    status, sol = _solve(d, lams, o, None)
    if sol is None:
        best = _smallest_feasible(d, lam_min, o)
        tail = (
            f"the smallest feasible lambda_min is {best:.4g} (bisection to "
            f"{(1.0 - lam_min) * 2.0**-BISECTION_STEPS:.1g}; a point counts as feasible when the "
            "solver ends 'optimal')"
            if best is not None
            else "even lambda = 1 (the healthy fin) has no solution with these options"
        )
        code = "infeasible" if status.startswith("infeasible") else status.split(" ")[0]
        raise SynthesisError(
            f"reliable {theorem}: no common solution for effectiveness in [{lam_min:g}, 1] "
            f"({where}scenario {case}, solver status '{status}'); {tail}",
            status=code,
            theorem=theorem,
        )
    alpha_min = sol[2]
    if o["alpha_slack"] is not None:
        status, sol2 = _solve(d, lams, o, (1.0 + o["alpha_slack"]) * alpha_min)
        if sol2 is not None:
            sol = sol2
    elapsed = time.perf_counter() - t0
    Xd, Ws, alpha, betas, lam_g = sol
    W = Ws / d.s
    K = np.linalg.solve(Xd, W.T).T

    # numpy re-check of each vertex, in the original input units (Eq. 21 / 24 at lambda).
    Di, Do = data["Di"], data["Do"]
    A, B, C = (np.asarray(M, dtype=float) for M in (plant.A, plant.B, plant.C))
    vertices: dict[float, Certificate] = {}
    for i, lam in enumerate(lams):
        beta = betas[i] if betas else None
        blocks = {
            "X > 0": (Xd, 1.0),
            f"{theorem.split(', ')[1]} < 0 at lambda = {lam:g}": (
                _vertex_block(d, lam, Xd, W, alpha, beta, o["decay_rate"], np.block),
                -1.0,
            ),
        }
        if lam_g is not None:
            blocks["gain bound: X - lam I >= 0"] = (Xd - lam_g * np.eye(Xd.shape[0]), 1.0)
            blocks["gain bound block >= 0"] = (
                lmi_blocks.gain_bound(W, Xd, lam_g, o["max_gain"] ** 2),
                1.0,
            )
        sysl = closed_loop_system(A, lam * B, C, K, Di, Do, T=T, effort_weight=o["effort_weight"])
        loops = [closed_loop_system(A, lam * B, C, K, Di, Do, effort_weight=o["effort_weight"])]
        if T is not None:
            loops.append(sysl)
        M, N = data.get("M"), data.get("N")
        vertices[lam] = build_certificate(
            system=sysl,
            lmi_blocks=blocks,
            alpha=alpha,
            loops=loops,
            gain_norm=float(np.linalg.norm(K, 2)),
            max_gain=o["max_gain"],
            deltas=None
            if N is None
            else (
                M,
                N,
                [np.zeros((M.shape[1], N.shape[0]))]
                + sample_deltas(M.shape[1], N.shape[0], o["n_delta"]),
            ),
            plant=(A, lam * B),
            decay_rate=o["decay_rate"],
        )
    dense = lambda_sweep(
        plant,
        K,
        Di,
        Do,
        np.linspace(lam_min, 1.0, dense_points),
        T=T,
        effort_weight=o["effort_weight"],
        bound=alpha,
    )
    res = ReliableResult(
        K=K,
        X=Xd,
        W=W,
        alpha=alpha,
        alpha_min=alpha_min,
        lambda_min=lam_min,
        case=case,
        theorem=f"reliable {theorem} at lambda in {{{', '.join(f'{x:g}' for x in lams)}}}",
        surge=surge,
        T=T,
        betas=betas,
        vertices=vertices,
        dense=dense,
        options={k: v for k, v in o.items() if k != "lmi_options"},
        solve_time=elapsed,
        lmi_options=o["lmi_options"],
        Di=Di,
        Do=Do,
    )
    if not res.passed:
        fails = [f for c in vertices.values() for f in c.failures]
        if not dense.passed:
            fails.append(
                f"dense check over lambda: worst max real part {np.max(dense.max_real):.3g}, "
                f"worst H-inf {dense.worst_hinf:.6g} vs alpha {alpha:.6g}"
            )
        raise SynthesisError(
            f"reliable {theorem}: certificate failed (status 'certificate_failed'): "
            + "; ".join(fails),
            status="certificate_failed",
            theorem=theorem,
        )
    return res


@dataclass(frozen=True)
class ReliabilityCost:
    """Nominal against reliable gain at ``lambda = 1`` and ``lambda_min``.

    Attributes
    ----------
    lambda_min : float
        Smallest effectiveness of the reliable design.
    nominal_alpha, reliable_alpha : float
        Certified bounds: the nominal one holds at lambda = 1 only, the reliable one on
        the whole interval.
    nominal_gain_norm, reliable_gain_norm : float
        ``||K||_2`` [rad per state unit].
    nominal_hinf, reliable_hinf : dict of float to float
        Achieved norm of the running loop at lambda = 1 and lambda_min (independent
        method; ``inf`` when the loop is not Hurwitz there).
    nominal_max_real, reliable_max_real : dict of float to float
        Largest real part of the running-loop eigenvalues [1/s] at those lambdas.
    """

    lambda_min: float
    nominal_alpha: float
    reliable_alpha: float
    nominal_gain_norm: float
    reliable_gain_norm: float
    nominal_hinf: dict[float, float]
    reliable_hinf: dict[float, float]
    nominal_max_real: dict[float, float]
    reliable_max_real: dict[float, float]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (lambda keys as strings)."""

        def keyed(d: dict[float, float]) -> dict[str, float]:
            return {f"{k:g}": v for k, v in d.items()}

        return {
            "lambda_min": self.lambda_min,
            "nominal": {
                "alpha": self.nominal_alpha,
                "gain_norm": self.nominal_gain_norm,
                "hinf": keyed(self.nominal_hinf),
                "max_real_part": keyed(self.nominal_max_real),
            },
            "reliable": {
                "alpha": self.reliable_alpha,
                "gain_norm": self.reliable_gain_norm,
                "hinf": keyed(self.reliable_hinf),
                "max_real_part": keyed(self.reliable_max_real),
            },
        }

    def table(self) -> str:
        """Plain-text table of the comparison."""
        lams = (1.0, self.lambda_min)
        rows = [
            "gain      alpha      ||K||_2   " + "   ".join(f"H-inf @ lambda={x:g}" for x in lams),
        ]
        for name, a, g, h in (
            ("nominal", self.nominal_alpha, self.nominal_gain_norm, self.nominal_hinf),
            ("reliable", self.reliable_alpha, self.reliable_gain_norm, self.reliable_hinf),
        ):
            rows.append(
                f"{name:<9} {a:<10.6g} {g:<9.4g} " + "   ".join(f"{h[x]:<18.6g}" for x in lams)
            )
        return "\n".join(rows)


def reliability_cost(
    res: ReliableResult, plant: Any, nominal: SynthesisResult | None = None
) -> ReliabilityCost:
    """Compare ``res`` with the nominal gain of the same scenario and options.

    Parameters
    ----------
    res : ReliableResult
        The reliable design.
    plant : LinearPlant
        Its design plant.
    nominal : SynthesisResult, optional
        The nominal gain; default :func:`~auvcas.design.policy.design` with ``res``'s options.
    """
    if nominal is None:
        nominal = design(res.case, plant, res.lmi_options, guidance=res.T is not None)
    lams = [1.0, res.lambda_min]
    rho = res.options["effort_weight"]
    nom = lambda_sweep(plant, nominal.K, res.Di, res.Do, lams, T=res.T, effort_weight=rho)
    rel = lambda_sweep(plant, res.K, res.Di, res.Do, lams, T=res.T, effort_weight=rho)
    return ReliabilityCost(
        lambda_min=res.lambda_min,
        nominal_alpha=float(nominal.alpha),
        reliable_alpha=res.alpha,
        nominal_gain_norm=float(np.linalg.norm(nominal.K, 2)),
        reliable_gain_norm=res.gain_norm,
        nominal_hinf=dict(zip(lams, nom.hinf.tolist(), strict=True)),
        reliable_hinf=dict(zip(lams, rel.hinf.tolist(), strict=True)),
        nominal_max_real=dict(zip(lams, nom.max_real.tolist(), strict=True)),
        reliable_max_real=dict(zip(lams, rel.max_real.tolist(), strict=True)),
    )
