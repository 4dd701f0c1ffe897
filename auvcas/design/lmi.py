"""The paper's LMIs (Theorems 2-4) as cvxpy problems with certificates.

:func:`analyze_nominal` is the bounded-real analysis of Theorem 2 (Eq. 18); the syntheses
:func:`synthesize_nominal`, :func:`synthesize_perturbed` (Theorem 3, Eq. 21) and
:func:`synthesize_uncertain` (Theorem 4, Eq. 24, last block ``-beta I``) return a
state-feedback gain ``K = W X^-1``.  Their options (gain bound, decay rate, margin, solver,
objective, effort weight, centring) are one validated value,
:class:`~auvcas.design.options.LMIOptions`.  This module holds the theorems only: which
disturbance a scenario uses, the default gain bound and effort weight, and the guidance
coordinates are policy, in :mod:`auvcas.design.policy`.

A synthesis runs named steps: transform (:func:`_transform_problem`: PBH check,
e-coordinates, performance output), scale (:func:`_scale`), solve with fallbacks
(:func:`_solve_with_fallbacks`), centre (:func:`_centre`), unscale (:func:`_unscale`),
re-check and certify (:func:`_blocks_at`, :func:`_certify`) and, on a failure, classify it
(:func:`_classify_failure`).

The LMI blocks are written once, in :mod:`auvcas.design.blocks`; the cvxpy problem and the
numpy re-check of the certificate both call them.  Each problem is built once per shape and
option set with cvxpy ``Parameter`` s for the plant data (DPP), so re-solving at another
surge speed only re-fills the parameters; the built problems live in a per-thread cache
keyed on (shape, options) values, so concurrent designs from several threads never share a
problem (:func:`clear_caches` empties every thread's cache); solves do not warm-start, so a
result depends only on the data, not on what the cached problem solved before.  Strict
inequalities carry an explicit margin ``eps``, blocks are symmetrised, only solver status
``optimal`` is accepted, and every returned result carries a
:class:`~auvcas.design.certificate.Certificate` recomputed in numpy (LMI margins,
eigenvalues of both loops, ``||K||_2``, the H-infinity norm of the certified system by an
independent Hamiltonian method, PBH stabilisability; for Theorem 4 also on sampled
uncertainties).  A result is never returned when its certificate fails.

Failures are typed: :class:`~auvcas.core.errors.SynthesisError` carries ``status`` (e.g.
``"infeasible"``, ``"solver_error"``, ``"uncontrollable"``, ``"unstabilisable"`` (PBH test
before any solve), ``"certificate_failed"``, ``"unstable-running-loop"``) and ``theorem``
(a :class:`Theorem`).  A numerical failure (``"solver_error"`` or an ``*_inaccurate``
status) keeps the solver's status and names the option that most likely caused it with the
range that solves (``max_gain s``, ``effort_weight / s`` or ``alpha_slack`` outside the
ranges in which every paper scenario solved), or says that none is badly scaled.

Coordinates (``T``).  A gain may act on ``e = T x`` instead of x (the guidance error of
:mod:`auvcas.design.policy`); the loop it closes is then ``A + B K T``.  With ``T`` given the LMIs
are solved for the plant in e-coordinates (``T A T^-1, T B, C T^-1, T D_i, T M, N T^-1``),
so the certified system *is* that loop; with ``transform_plant=False`` they are solved for
(A, B) as given (the paper's LMI) and ``A + B K T`` must still be Hurwitz.  The certificate
reports both loops, ``A + B K`` and ``A + B K T``, and requires both to be Hurwitz.

Effort channel (``effort_weight`` rho).  The performance output ``z = [C x; rho u]``
(``C_z = [C; 0]``, ``D_zu = [0; rho I]``, ``D_zw = [D_o; 0]``) enters Eq. 21/24 through
``C_z X + D_zu W`` in place of ``C X``, the standard state-feedback H-infinity form, which
keeps it an LMI.  ``effort_weight = 0`` (the default here) is the paper's Eq. 21 / 24.

Gain bound (``max_gain``).  Minimising alpha without a bound on the gain drives ``||K||``
to very large values with the paper's output (the infimum sits at ``alpha -> ||D_o||``), so
the syntheses accept ``LMIOptions.max_gain``: with a scalar ``lam > 0``, ``X >= lam I`` and
``[[max_gain^2 lam I, W], [W^T, X]] >= 0`` give ``||K||_2 <= max_gain``.

Centring (``alpha_slack``).  The minimum of alpha is degenerate: near it, alpha improves
only in the 3rd-4th digit while ``||K||`` grows without bound, so the minimiser rides the
gain bound whatever its value.  With
``alpha_slack`` the synthesis first minimises alpha (``alpha_min``) and then returns the
point an interior-point feasibility solve finds at ``alpha = (1 + slack) alpha_min`` (the
paper's YALMIP way, at a level we chose), which sits inside the gain bound.

Scaling and failures.  ``B`` is proportional to U^2 (Eq. 12), so at low speeds its entries
are small and the solver may stop with ``solver_error``.  The input is scaled by
the power of two nearest ``||B||_2`` (exact in floating point; ``B / s``, ``W s``, gain bound
``max_gain s``, effort weight ``rho / s``); when a solve fails, it is repeated once with the
state balanced as well (``e~ = S e``, S from LAPACK balancing of ``[A, B]``; a congruence
``X~ = S X S^T``, ``W~ = W S^T`` with the eps margins mapped too, so the feasible set and
the margins in the original coordinates are unchanged).  If the minimisation still fails,
its alpha -> infinity limit (``_build_diagnosis``, a normalised problem that always has an
optimum) decides: no strictly feasible point means status ``"infeasible"`` with the best
margin and ``||B||`` in the message; otherwise the solver's status is kept with the note
that the rest is feasible.  The certificate is always evaluated in the original units.

The measurements behind these choices (warm starts, the degenerate minimum, low-speed
solves) are in docs/design-notes.md.
"""

from __future__ import annotations

import enum
import threading
import time
import warnings
import weakref
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from auvcas.core.errors import SynthesisError
from auvcas.design import blocks as lmi_blocks
from auvcas.design.certificate import (
    Certificate,
    ClosedLoopSystem,
    build_certificate,
    closed_loop_system,
    sample_deltas,
    uncontrollable_modes,
)
from auvcas.design.options import DEFAULT_EPS, LMIOptions, Objective, Solver

if TYPE_CHECKING:  # cvxpy is imported on first use: it costs ~1.4 s at import time
    import cvxpy as cp

__all__ = [
    "DEFAULT_EPS",
    "AnalysisResult",
    "Objective",
    "Solver",
    "SynthesisResult",
    "Theorem",
    "analyze_nominal",
    "clear_caches",
    "synthesize_nominal",
    "synthesize_perturbed",
    "synthesize_uncertain",
]


class Theorem(enum.StrEnum):
    """Which LMI of the paper a result solves (the value is the human-readable name)."""

    #: Bounded-real analysis, Eq. 18 (no gain).
    ANALYSIS = "Theorem 2, Eq. 18"
    #: Eq. 21 with ``D_i = B``, ``D_o = 0`` (the nominal gain; docs/paper-reading.md).
    NOMINAL = "Theorem 3, Eq. 21 with D_i = B, D_o = 0"
    #: Eq. 21 with the disturbance matrices.
    PERTURBED = "Theorem 3, Eq. 21"
    #: Eq. 24, last block ``-beta I``.
    UNCERTAIN = "Theorem 4, Eq. 24"

    @property
    def equation(self) -> str:
        """``"Eq. 18"``, ``"Eq. 21"`` or ``"Eq. 24"``."""
        return self.value.split(", ")[1][:6]


#: Solver settings: Clarabel's defaults (feasibility/gap tolerances ~1e-8; tightening
#: ``tol_feas`` to 1e-9 turned 6 of 40 random Theorem-3 problems 'optimal_inaccurate'); SCS, a
#: first-order method, is asked for tighter residuals than its 1e-4 default.  SCS is a
#: fallback of limited accuracy: it often ends ``optimal_inaccurate`` (rejected) or with
#: residuals above the margin; a larger ``eps`` (e.g. 1e-6) helps it.
SOLVER_OPTIONS: dict[str, dict[str, float]] = {
    "CLARABEL": {},
    "SCS": {"eps_abs": 1e-6, "eps_rel": 1e-6, "max_iters": 100_000},
}

#: ``||B||_2`` below which a failure message explains the low stern authority (B ~ U^2).
LOW_AUTHORITY = 0.1


# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class AnalysisResult:
    """Theorem-2 analysis (Eq. 18): the smallest alpha with a P > 0 satisfying the LMI.

    Attributes
    ----------
    P : numpy.ndarray, shape (n, n)
        Lyapunov matrix.
    alpha : float
        Bound on ``||C (sI - A)^-1 B||_inf`` (Eq. 13); at the optimum it equals the norm.
    status : str
        Solver status (always ``"optimal"`` for a returned result).
    solve_time : float
        Wall-clock seconds of ``problem.solve`` (includes cvxpy's compilation on the first
        solve of a shape).
    certificate : Certificate
        Evidence recomputed in numpy; its system is the open loop ``(A, B, C, 0)``.
    theorem : Theorem
        ``Theorem.ANALYSIS`` (``"Theorem 2, Eq. 18"``).
    solver : str
        Solver used.
    """

    P: np.ndarray
    alpha: float
    status: str
    solve_time: float
    certificate: Certificate
    theorem: Theorem = Theorem.ANALYSIS
    solver: str = "CLARABEL"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``P, alpha, beta (None), certificate, system, status, ...``."""
        return {
            "P": self.P,
            "alpha": self.alpha,
            "beta": None,
            "certificate": self.certificate.to_dict(),
            "system": self.certificate.system.to_dict(),
            "status": self.status,
            "theorem": str(self.theorem),
            "solver": self.solver,
            "solve_time": self.solve_time,
        }


@dataclass(frozen=True)
class SynthesisResult:
    """A certified state-feedback gain from Theorem 3 (Eq. 21) or Theorem 4 (Eq. 24).

    Attributes
    ----------
    K : numpy.ndarray, shape (m, n) (``(1, 3)`` for the diving plane)
        Gain of ``u = K e`` with ``e = T x`` (``u = K x`` when ``T`` is None)
        [rad per state unit].  ``A + B K`` and ``A + B K T`` are Hurwitz.
    X : numpy.ndarray, shape (n, n)
        ``X = P^-1 > 0`` in the coordinates the LMI was solved in.
    W : numpy.ndarray, shape (m, n)
        ``W = K X``.
    alpha : float
        Certified bound on ``||C_z (sI - A_cl)^-1 B_w + D_zw||_inf`` of
        ``certificate.system`` (Eq. 20 / 22 with the performance output).
    beta : float or None
        Theorem 4's Young-inequality scalar (None for Theorem 3).
    theorem : Theorem
        Which LMI was solved.
    status : str
        Solver status (always ``"optimal"`` for a returned result).
    solve_time : float
        Wall-clock seconds of ``problem.solve``.
    max_gain : float or None
        Bound imposed on ``||K||_2`` (None: unconstrained).
    decay_rate : float or None
        Imposed closed-loop decay rate r [1/s] (poles left of -r), None when not imposed.
    certificate : Certificate
        Evidence recomputed in numpy (always passed for a returned result).
    solver : str
        Solver used.
    objective : str
        ``"min_alpha"`` or ``"feasibility"`` (alpha fixed by the caller, no objective).
    eps : float
        Margin of the strict inequalities.
    effort_weight : float
        rho of the performance output ``z = [C x; rho u]`` (0: the paper's ``z = C x``).
    T : numpy.ndarray or None
        Coordinates of the gain (``e = T x``), None for ``u = K x``.
    transform_plant : bool
        Whether the LMI was solved in e-coordinates (True) or on (A, B) as given.
    alpha_min : float or None
        With ``alpha_slack``: the minimum of alpha found first (``alpha`` is then
        ``(1 + alpha_slack) alpha_min``).
    alpha_slack : float or None
        The centring slack used (None: alpha is the minimum itself).
    options : LMIOptions or None
        All options of the solve (``dataclasses.replace(res.options, ...)`` for a variant).
    extras : dict
        Additional JSON fields set by the caller (e.g. :mod:`auvcas.design.policy`).
    """

    K: np.ndarray
    X: np.ndarray
    W: np.ndarray
    alpha: float
    beta: float | None
    theorem: Theorem
    status: str
    solve_time: float
    max_gain: float | None
    decay_rate: float | None
    certificate: Certificate
    solver: str = "CLARABEL"
    objective: str = "min_alpha"
    eps: float = DEFAULT_EPS
    effort_weight: float = 0.0
    T: np.ndarray | None = None
    transform_plant: bool = True
    alpha_min: float | None = None
    alpha_slack: float | None = None
    options: LMIOptions | None = None
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def system(self) -> ClosedLoopSystem:
        """The certified system (``certificate.system``)."""
        return self.certificate.system

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the ``design`` command.

        ``K, alpha, beta, certificate`` (docs/paper-reading.md), ``system`` (``A_cl, B_w, C_z,
        D_zw`` and the ``loop`` they describe), the split of alpha into ``hinf_dynamic``
        and ``feedthrough_norm``, both loops (``loops.A_plus_BK``, ``loops.A_plus_BKT``),
        the options, and ``extras``.
        """
        cert = self.certificate
        return {
            "K": self.K,
            "alpha": self.alpha,
            "beta": self.beta,
            "certificate": cert.to_dict(),
            "system": cert.system.to_dict(),
            "hinf_dynamic": cert.hinf_dynamic,
            "feedthrough_norm": cert.feedthrough_norm,
            "loops": cert.to_dict()["loops"],
            "X": self.X,
            "W": self.W,
            "theorem": str(self.theorem),
            "status": self.status,
            "solver": self.solver,
            "objective": self.objective,
            "solve_time": self.solve_time,
            "max_gain": self.max_gain,
            "decay_rate": self.decay_rate,
            "effort_weight": self.effort_weight,
            "eps": self.eps,
            "T": self.T,
            "transform_plant": self.transform_plant,
            "alpha_min": self.alpha_min,
            "alpha_slack": self.alpha_slack,
            **self.extras,
        }


# ------------------------------------------------------------------ input checking


def _matrix(name: str, value: Any, shape: tuple[int | None, int | None]) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real matrix, got {value!r}") from None
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D matrix, got shape {arr.shape}")
    for axis, want in enumerate(shape):
        if want is not None and arr.shape[axis] != want:
            raise ValueError(f"{name} has shape {arr.shape}, expected {shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def _plant(plant: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C)`` of any object with ``.A, .B, .C`` (e.g. a LinearPlant), validated."""
    for attr in ("A", "B", "C"):
        if not hasattr(plant, attr):
            raise ValueError(f"plant must have attributes A, B, C; missing {attr}")
    A = _matrix("plant.A", plant.A, (None, None))
    n = A.shape[0]
    if A.shape != (n, n) or n == 0:
        raise ValueError(f"plant.A must be square and non-empty, got shape {A.shape}")
    B = _matrix("plant.B", plant.B, (n, None))
    C = _matrix("plant.C", plant.C, (None, n))
    return A, B, C


def _check_T(T: Any, n: int) -> np.ndarray | None:
    if T is None:
        return None
    T = _matrix("T", T, (n, n))
    if np.linalg.cond(T) > 1e12:
        raise ValueError(f"T must be invertible, got condition number {np.linalg.cond(T):.3g}")
    return T


# ------------------------------------------------------------------ problem cache


@dataclass
class _Built:
    """A compiled-once cvxpy problem with its parameters and variables."""

    problem: cp.Problem
    params: dict[str, cp.Parameter]
    vars: dict[str, cp.Variable]
    solves: int = 0


class _Cache(dict):
    """A thread's problems, keyed on (kind, shapes, options) values; weak-referenceable.

    Hashed and compared by identity (two threads' caches are never "equal").
    """

    __hash__ = object.__hash__

    def __eq__(self, other: object) -> bool:
        return self is other


_LOCAL = threading.local()
_REGISTRY: weakref.WeakSet[_Cache] = weakref.WeakSet()  # a cache dies with its thread
_REGISTRY_LOCK = threading.Lock()


def _cache() -> _Cache:
    """This thread's problem cache (a cvxpy problem holds its solution: never share it)."""
    cache = getattr(_LOCAL, "cache", None)
    if cache is None:
        cache = _LOCAL.cache = _Cache()
        with _REGISTRY_LOCK:
            _REGISTRY.add(cache)
    return cache


def clear_caches() -> None:
    """Forget every built cvxpy problem, in every thread (the next solve rebuilds them)."""
    with _REGISTRY_LOCK:
        caches = list(_REGISTRY)
    for cache in caches:
        cache.clear()


def _get(key: tuple, builder, *args) -> _Built:
    cache = _cache()
    built = cache.get(key)
    if built is None:
        built = builder(*args)
        if not built.problem.is_dpp():  # pragma: no cover - a construction bug
            raise AssertionError(f"LMI problem {key} is not DPP")
        cache[key] = built
    return built


def _sym(L: cp.Expression) -> cp.Expression:
    return 0.5 * (L + L.T)


# ------------------------------------------------------------------ problem builders


def _build_analysis(n: int, m: int, p: int) -> _Built:
    import cvxpy as cp

    A = cp.Parameter((n, n), name="A")
    B = cp.Parameter((n, m), name="B")
    C = cp.Parameter((p, n), name="C")
    eps = cp.Parameter(nonneg=True, name="eps")
    P = cp.Variable((n, n), symmetric=True, name="P")
    alpha = cp.Variable(name="alpha")
    L = lmi_blocks.eq18(A, B, C, P, alpha, bmat=cp.bmat)
    size = n + m + p
    cons = [P >> eps * np.eye(n), _sym(L) << -eps * np.eye(size), alpha >= eps]
    prob = cp.Problem(cp.Minimize(alpha), cons)
    return _Built(prob, {"A": A, "B": B, "C": C, "eps": eps}, {"P": P, "alpha": alpha})


def _build_synthesis(
    n: int, m: int, p: int, nw: int, nq: int, gain_bound: bool, objective: str, effort: bool
) -> _Built:
    """Theorem 3 (``nq = 0``) or Theorem 4 (``nq > 0``), optional gain bound / effort rows."""
    import cvxpy as cp

    pz = p + m if effort else p
    A = cp.Parameter((n, n), name="A")
    B = cp.Parameter((n, m), name="B")
    Cz = cp.Parameter((pz, n), name="Cz")
    Di = cp.Parameter((n, nw), name="Di")
    Dzw = cp.Parameter((pz, nw), name="Dzw")
    eps = cp.Parameter(nonneg=True, name="eps")
    rate = cp.Parameter(nonneg=True, name="rate")
    params = {"A": A, "B": B, "Cz": Cz, "Di": Di, "Dzw": Dzw, "eps": eps, "rate": rate}
    Dzu = None
    if effort:
        Dzu = cp.Parameter((pz, m), name="Dzu")
        params["Dzu"] = Dzu
    X = cp.Variable((n, n), symmetric=True, name="X")
    W = cp.Variable((m, n), name="W")
    variables: dict[str, Any] = {"X": X, "W": W}
    if objective == "min_alpha":
        alpha = cp.Variable(name="alpha")
        variables["alpha"] = alpha
    else:
        alpha = cp.Parameter(pos=True, name="alpha")
        params["alpha"] = alpha
    # Margins as matrices: eps I in the original coordinates, mapped by the state scaling
    # (``eps S S^T`` etc.; Scaling in the module docstring), so scaling changes nothing.
    epsX = cp.Parameter((n, n), PSD=True, name="epsX")
    params["epsX"] = epsX
    cons = [X >> epsX]
    if objective == "min_alpha":
        cons.append(alpha >= eps)
    if nq == 0:
        L = lmi_blocks.eq21(A, B, Cz, Dzu, Di, Dzw, X, W, alpha, rate=rate, bmat=cp.bmat)
    else:
        MMt = cp.Parameter((n, n), name="MMt")
        N = cp.Parameter((nq, n), name="N")
        params.update(MMt=MMt, N=N)
        beta = cp.Variable(name="beta")
        variables["beta"] = beta
        cons.append(beta >= eps)
        L = lmi_blocks.eq24(
            A, B, Cz, Dzu, Di, Dzw, MMt, N, X, W, alpha, beta, rate=rate, bmat=cp.bmat
        )
    epsL = cp.Parameter(L.shape, PSD=True, name="epsL")
    params["epsL"] = epsL
    cons.append(_sym(L) << -epsL)
    if gain_bound:
        kappa_sq = cp.Parameter(pos=True, name="kappa_sq")
        SSt = cp.Parameter((n, n), PSD=True, name="SSt")  # state scaling S S^T (Scaling)
        epsG = cp.Parameter((m + n, m + n), PSD=True, name="epsG")
        params.update(kappa_sq=kappa_sq, SSt=SSt, epsG=epsG)
        lam = cp.Variable(name="lam")
        variables["lam"] = lam
        G = lmi_blocks.gain_bound(W, X, lam, kappa_sq, bmat=cp.bmat)
        # Margins here too (stronger than needed), so solver residuals cannot break the bound.
        cons += [
            lam >= eps,
            X - lam * SSt >> epsX,
            _sym(G) >> epsG,
        ]
    obj = cp.Minimize(alpha) if objective == "min_alpha" else cp.Minimize(0)
    return _Built(cp.Problem(obj, cons), params, variables)


def _build_diagnosis(n: int, m: int, nq: int, gain_bound: bool) -> _Built:
    """The alpha -> infinity limit of Eq. 21 / 24: can any K meet the rest at all?

    ``maximise t`` subject to ``trace X = 1``, ``X >= t I``, ``-sigma >= t I`` (Eq. 21) or
    ``-[[sigma + beta M M^T, (N X)^T], [N X, -beta I]] >= t I`` (Eq. 24), and the gain-bound
    blocks ``>= t I``.  The constraints are homogeneous, so the normalisation loses nothing
    and the problem always has an optimum ``t*``: the alpha-LMI is feasible for some alpha
    iff ``t* > 0``.
    """
    import cvxpy as cp

    A = cp.Parameter((n, n), name="A")
    B = cp.Parameter((n, m), name="B")
    rate = cp.Parameter(nonneg=True, name="rate")
    params: dict[str, Any] = {"A": A, "B": B, "rate": rate}
    X = cp.Variable((n, n), symmetric=True, name="X")
    W = cp.Variable((m, n), name="W")
    t = cp.Variable(name="t")
    S = A @ X + B @ W
    sigma = S + S.T + 2 * rate * X
    cons = [cp.trace(X) == 1, X - t * np.eye(n) >> 0]
    if nq:
        MMt = cp.Parameter((n, n), name="MMt")
        N = cp.Parameter((nq, n), name="N")
        params.update(MMt=MMt, N=N)
        beta = cp.Variable(name="beta")
        L = cp.bmat([[sigma + beta * MMt, (N @ X).T], [N @ X, -beta * np.eye(nq)]])
        cons += [beta >= 0, -_sym(L) - t * np.eye(n + nq) >> 0]
    else:
        cons.append(-_sym(sigma) - t * np.eye(n) >> 0)
    if gain_bound:
        kappa_sq = cp.Parameter(pos=True, name="kappa_sq")
        SSt = cp.Parameter((n, n), PSD=True, name="SSt")
        params.update(kappa_sq=kappa_sq, SSt=SSt)
        lam = cp.Variable(name="lam")
        G = lmi_blocks.gain_bound(W, X, lam, kappa_sq, bmat=cp.bmat)
        cons += [lam >= 0, X - lam * SSt - t * np.eye(n) >> 0, _sym(G) - t * np.eye(m + n) >> 0]
    return _Built(cp.Problem(cp.Maximize(t), cons), params, {"t": t})


def _solve(built: _Built, solver: str, theorem: Theorem, hint: str = "") -> tuple[str, float]:
    import cvxpy as cp

    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():  # an inaccurate status is reported by the raise below
            warnings.simplefilter("ignore", UserWarning)
            built.problem.solve(solver=solver, warm_start=False, **SOLVER_OPTIONS[solver])
    except cp.SolverError:
        # cvxpy's own text ("Try another solver, or solve with verbose=True") is about its
        # Python API; the synthesis adds what to change (_classify_failure).
        raise SynthesisError(
            f"{theorem}: solver {solver} stopped without a solution (status 'solver_error'){hint}",
            status="solver_error",
            theorem=theorem,
        ) from None
    elapsed = time.perf_counter() - t0
    built.solves += 1
    status = str(built.problem.status)
    if status != cp.OPTIMAL:
        raise SynthesisError(
            f"{theorem}: LMI not solved, solver {solver} status '{status}' "
            f"(only 'optimal' is accepted){hint}",
            status=status,
            theorem=theorem,
        )
    return status, elapsed


def _inaccurate_alpha(exc: SynthesisError, o: Any, shape: tuple) -> float | None:
    """alpha of a minimisation that ended 'optimal_inaccurate', when centring follows.

    Only used to place the centring feasibility solve (which must itself end 'optimal');
    None when there is no centring, another status, or no finite positive value.
    """
    if exc.status != "optimal_inaccurate" or o.alpha_slack is None:
        return None
    n, m, p, nw, nq, bound, effort = shape
    key = ("synth", n, m, p, nw, nq, bound, "min_alpha", effort)
    built = _get(key, _build_synthesis, n, m, p, nw, nq, bound, "min_alpha", effort)
    val = built.vars["alpha"].value
    if val is None or not np.isfinite(float(val)) or float(val) <= 0:
        return None
    return float(val)


def _value(var: cp.Expression, theorem: Theorem) -> np.ndarray:
    val = var.value
    if val is None:  # pragma: no cover - cvxpy sets values when status is optimal
        raise SynthesisError(
            f"{theorem}: solver returned no values", status="solver_error", theorem=theorem
        )
    return np.array(val, dtype=float)


# ------------------------------------------------------------------ Theorem 2


def analyze_nominal(plant: Any, options: LMIOptions | None = None) -> AnalysisResult:
    """Theorem 2 (Eq. 18): minimise alpha s.t. the bounded-real LMI holds for some P > 0.

    ``[[A^T P + P A, P B, C^T], [B^T P, -alpha I, 0], [C, 0, -alpha I]] < 0``, ``P > 0``.
    By the bounded-real lemma the optimal alpha equals ``||C (sI - A)^-1 B||_inf``
    (Eq. 13; 5.708 for the paper's plant).  Analysis only: there is no gain.

    Parameters
    ----------
    plant : LinearPlant or object with ``A (n, n)``, ``B (n, m)``, ``C (p, n)``
        Plant of Eq. 12.
    options : LMIOptions, optional
        Only ``eps`` (margin: ``P >= eps I``, ``LMI <= -eps I``) and ``solver`` apply to the
        analysis; default ``LMIOptions()``.

    Returns
    -------
    AnalysisResult
        P, alpha and a passing certificate (system: the open loop ``(A, B, C, 0)``).

    Raises
    ------
    SynthesisError
        A not Hurwitz (status ``"infeasible"``, decided before solving: Lyapunov), a status
        other than ``optimal``, or a failed certificate; ``.status`` and ``.theorem`` say
        which.
    ValueError
        Bad shapes, non-finite matrices or options.
    """
    A, B, C = _plant(plant)
    o = _resolve(options)
    theorem = Theorem.ANALYSIS
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    worst = float(np.max(np.linalg.eigvals(A).real))
    if worst >= 0:  # Lyapunov: A^T P + P A < 0 with P > 0 needs A Hurwitz
        raise SynthesisError(
            f"{theorem}: LMI infeasible (status 'infeasible'): A is not Hurwitz (max real part "
            f"{worst:.6g}), so no P > 0 gives A^T P + P A < 0 (Lyapunov)",
            status="infeasible",
            theorem=theorem,
        )
    built = _get(("thm2", n, m, p), _build_analysis, n, m, p)
    built.params["A"].value = A
    built.params["B"].value = B
    built.params["C"].value = C
    built.params["eps"].value = o.eps
    status, elapsed = _solve(built, o.solver, theorem)
    P = _value(built.vars["P"], theorem)
    P = 0.5 * (P + P.T)
    alpha = float(_value(built.vars["alpha"], theorem))
    cert = build_certificate(
        system=ClosedLoopSystem(A, B, C, np.zeros((p, m)), loop="A"),
        lmi_blocks={"P > 0": (P, 1.0), "Eq. 18 < 0": (lmi_blocks.eq18(A, B, C, P, alpha), -1.0)},
        alpha=alpha,
    )
    if not cert.passed:
        raise SynthesisError(
            f"{theorem}: certificate failed (solver status '{status}'): "
            + "; ".join(cert.failures),
            status="certificate_failed",
            theorem=theorem,
        )
    return AnalysisResult(
        P=P, alpha=alpha, status=status, solve_time=elapsed, certificate=cert, solver=o.solver
    )


# ------------------------------------------------------------------ Theorems 3 and 4


def _check_controllable(A: np.ndarray, B: np.ndarray, rate: float, theorem: Theorem) -> None:
    """Refuse a plant with an unreachable mode (PBH) before solving anything."""
    bad = uncontrollable_modes(A, B, min_real=-np.inf)
    if bad.size == 0:
        return
    modes = ", ".join(f"{lam.real:.4g}{lam.imag:+.4g}j" for lam in bad)
    why = "B = 0: no input authority" if not np.any(B) else "PBH test"
    if np.any(bad.real >= -rate):
        at = f" at decay rate {rate:g} 1/s" if rate else ""
        raise SynthesisError(
            f"{theorem}: plant not stabilisable{at} ({why}): mode(s) {modes} cannot be moved "
            "by state feedback "
            "(status 'unstabilisable')",
            status="unstabilisable",
            theorem=theorem,
        )
    raise SynthesisError(
        f"{theorem}: plant not controllable ({why}): mode(s) {modes} unreachable from B; a "
        "gain would be arbitrary in those directions (status 'uncontrollable')",
        status="uncontrollable",
        theorem=theorem,
    )


def _power_of_two(x: float) -> float:
    """``2^round(log2 x)``: a scaling that is exact in floating point (1 for x = 0)."""
    return 1.0 if x <= 0 else float(2.0 ** round(np.log2(x)))


def _blockdiag(*blocks: np.ndarray) -> np.ndarray:
    from scipy.linalg import block_diag

    return block_diag(*blocks)


def _state_scaling(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal ``S`` (powers of 2) balancing ``[[A, B], [0, 0]]``, and ``S^-1``.

    LAPACK's ``gebal`` balancing (:func:`scipy.linalg.matrix_balance`, no permutation) of the
    plant with its input column(s); ``e~ = S e`` is a congruence of the LMI (``X~ = S X S^T``,
    ``W~ = W S^T``), so the feasible set is the same.
    """
    from scipy.linalg import matrix_balance

    n, m = B.shape
    H = np.zeros((n + m, n + m))
    H[:n, :n], H[:n, n:] = A, B
    _, d = matrix_balance(H, permute=False, separate=True)
    scale = d[0][:n]  # H_bal = D^-1 H D with D = diag(scale)
    return np.diag(1.0 / scale), np.diag(scale)


def _low_authority_hint(B: np.ndarray, o: LMIOptions) -> str:
    """Explanation appended to a failed solve when the input authority is small.

    ``B`` is the input matrix of the coordinates the LMI is solved in (``T B`` with ``T``).
    """
    b = float(np.linalg.norm(B, 2))
    if b >= LOW_AUTHORITY:
        return ""
    parts = [f"; ||B||_2 = {b:.3g} (B grows with U^2, Eq. 12)"]
    if o.max_gain is not None:
        parts.append(
            f": the feedback term B K has norm <= ||B|| max_gain = {b * o.max_gain:.3g} 1/s"
        )
        if o.decay_rate:
            parts.append(f", for a requested decay rate of {o.decay_rate:g} 1/s")
    return "".join(parts)


def _diagnose(exc: SynthesisError, pb: _Problem, o: LMIOptions, d: _Scaled) -> None:
    """Raise a named SynthesisError for a failed minimisation (``_build_diagnosis``).

    ``status="infeasible"`` when the alpha -> infinity limit has no strictly feasible point
    (the decay rate, gain bound or robustness cannot be met by any gain this LMI admits);
    otherwise the solver's own status, with the note that the limit is feasible.
    """
    theorem, r, hint = pb.theorem, pb.rate, pb.hint
    n, m, _, _, nq = pb.shape
    bound = o.max_gain is not None
    diag = _get(("diag", n, m, nq, bound), _build_diagnosis, n, m, nq, bound)
    dp = diag.params
    dp["A"].value, dp["B"].value, dp["rate"].value = d.A, d.B / d.s, r
    if nq:
        dp["MMt"].value, dp["N"].value = d.MMt, d.N
    if bound:
        dp["kappa_sq"].value, dp["SSt"].value = (o.max_gain * d.s) ** 2, d.S @ d.S.T
    try:
        _solve(diag, o.solver, theorem)
    except SynthesisError:
        raise exc from None
    t_star = float(diag.vars["t"].value)
    what = (
        (f"decay rate {r:g} 1/s" if r else "stability")
        + (f" with ||K||_2 <= {o.max_gain:g}" if bound else "")
        + (" and robustness to M Delta N" if nq else "")
    )
    if t_star <= o.eps:
        raise SynthesisError(
            f"{theorem}: LMI infeasible (status 'infeasible', solver said '{exc.status}'): "
            f"{what} cannot be certified for any alpha; the alpha -> inf limit has best "
            f"margin {t_star:.3g} <= eps = {o.eps:g}{hint}",
            status="infeasible",
            theorem=theorem,
        ) from None
    raise SynthesisError(
        f"{exc} [{what} alone is feasible (alpha -> inf limit margin {t_star:.3g}); the "
        "minimisation of alpha failed numerically]",
        status=exc.status,
        theorem=theorem,
    ) from None


@dataclass(frozen=True)
class _Problem:
    """Step 1 (transform): the LMI data in the coordinates the LMI is solved in.

    ``A, B, C, Di, Do, M, N`` are the plant as given (x-coordinates, original units); ``Ad,
    Bd, Did, Md, Nd`` and ``Cz`` the same in e-coordinates when ``T`` is given with
    ``transform_plant`` (else the originals), with the performance output
    ``z = [C x; rho u]`` (``Cz, Dzu, Dzw``) of the effort channel.
    """

    theorem: Theorem
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    Di: np.ndarray
    Do: np.ndarray
    M: np.ndarray | None
    N: np.ndarray | None
    Ad: np.ndarray
    Bd: np.ndarray
    Did: np.ndarray
    Md: np.ndarray | None
    Nd: np.ndarray | None
    Cz: np.ndarray
    Dzu: np.ndarray | None
    Dzw: np.ndarray
    rate: float
    hint: str

    @property
    def shape(self) -> tuple[int, int, int, int, int]:
        """``(n, m, p, nw, nq)``: states, inputs, outputs, disturbances, uncertainty rows."""
        nq = 0 if self.N is None else self.N.shape[0]
        return self.A.shape[0], self.B.shape[1], self.C.shape[0], self.Di.shape[1], nq


def _transform_problem(
    theorem: Theorem,
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    Di: np.ndarray,
    Do: np.ndarray,
    M: np.ndarray | None,
    N: np.ndarray | None,
    o: LMIOptions,
    T: np.ndarray | None,
    transform_plant: bool,
) -> _Problem:
    """Step 1: refuse an unreachable mode, then the plant in e-coordinates and ``z``.

    With ``T`` and ``transform_plant`` the plant becomes ``T A T^-1, T B, C T^-1, T D_i,
    T M, N T^-1`` (module docstring, "Coordinates"); the effort channel appends ``rho u`` to
    the performance output (``C_z = [C; 0]``, ``D_zu = [0; rho I]``, ``D_zw = [D_o; 0]``).
    """
    r = 0.0 if o.decay_rate is None else o.decay_rate
    _check_controllable(A, B, r, theorem)
    Ad, Bd, Cd, Did, Md, Nd = A, B, C, Di, M, N
    if T is not None and transform_plant:
        Ti = np.linalg.inv(T)
        Ad, Bd, Cd, Did = T @ A @ Ti, T @ B, C @ Ti, T @ Di
        if M is not None:
            Md, Nd = T @ M, N @ Ti
    n, m, p, nw = A.shape[0], B.shape[1], C.shape[0], Di.shape[1]
    effort = o.effort_weight > 0
    Cz = np.vstack([Cd, np.zeros((m, n))]) if effort else Cd
    Dzu = np.vstack([np.zeros((p, m)), o.effort_weight * np.eye(m)]) if effort else None
    Dzw = np.vstack([Do, np.zeros((m, nw))]) if effort else Do
    return _Problem(
        theorem, A, B, C, Di, Do, M, N, Ad, Bd, Did, Md, Nd, Cz, Dzu, Dzw, r,
        hint=_low_authority_hint(Bd, o),
    )  # fmt: skip


@dataclass(frozen=True)
class _Scaled:
    """Step 2 (scale): problem data for the input ``u = s u~`` and state ``e~ = S e``."""

    S: np.ndarray
    Si: np.ndarray
    A: np.ndarray
    B: np.ndarray
    Di: np.ndarray
    Cz: np.ndarray
    s: float
    MMt: np.ndarray | None
    N: np.ndarray | None


def _scale(pb: _Problem, balance: bool) -> _Scaled:
    """Step 2: ``s`` the power of two nearest ``||S B||_2``; ``S`` balancing or identity.

    Both scalings are exact or congruences (module docstring, "Scaling and failures"), so
    the feasible set in the original coordinates is unchanged.
    """
    n = pb.A.shape[0]
    S, Si = _state_scaling(pb.Ad, pb.Bd) if balance else (np.eye(n), np.eye(n))
    B = S @ pb.Bd
    s = _power_of_two(float(np.linalg.norm(B, 2)))
    MMt = N = None
    if pb.Md is not None:
        MMt, N = (S @ pb.Md) @ (S @ pb.Md).T, pb.Nd @ Si
    return _Scaled(S, Si, S @ pb.Ad @ Si, B, S @ pb.Did, pb.Cz @ Si, s, MMt, N)


def _synthesis_key(pb: _Problem, o: LMIOptions, objective: str) -> tuple:
    n, m, p, nw, nq = pb.shape
    return ("synth", n, m, p, nw, nq, o.max_gain is not None, objective, o.effort_weight > 0)


def _solve_scaled(
    pb: _Problem, o: LMIOptions, d: _Scaled, objective: str, alpha_fixed: float | None
) -> tuple[_Built, str, float]:
    """Fill the cached problem of this shape with the scaled data and solve it once."""
    n, m = pb.shape[:2]
    key = _synthesis_key(pb, o, objective)
    built = _get(key, _build_synthesis, *key[1:])
    pr, sc, SSt = built.params, d.s, d.S @ d.S.T
    pr["A"].value, pr["B"].value, pr["Cz"].value = d.A, d.B / sc, d.Cz
    pr["Di"].value, pr["Dzw"].value = d.Di, pb.Dzw
    pr["eps"].value = o.eps
    pr["epsX"].value = o.eps * SSt
    pr["epsL"].value = o.eps * _blockdiag(SSt, np.eye(pr["epsL"].shape[0] - n))
    pr["rate"].value = pb.rate
    if pb.Dzu is not None:
        pr["Dzu"].value = pb.Dzu / sc
    if d.MMt is not None:
        pr["MMt"].value, pr["N"].value = d.MMt, d.N
    if o.max_gain is not None:
        pr["kappa_sq"].value = (o.max_gain * sc) ** 2
        pr["SSt"].value = SSt
        pr["epsG"].value = o.eps * _blockdiag(np.eye(m), SSt)
    if alpha_fixed is not None:
        pr["alpha"].value = alpha_fixed
    status, elapsed = _solve(built, o.solver, pb.theorem, pb.hint)
    return built, status, elapsed


@dataclass
class _Solved:
    """Steps 3-4: the solved problem, its scaling and what the solves said."""

    built: _Built
    scaled: _Scaled
    status: str
    elapsed: float
    #: alpha of a minimisation that ended 'optimal_inaccurate' (centring follows), else None.
    estimate: float | None = None
    alpha_min: float | None = None


def _solve_with_fallbacks(pb: _Problem, o: LMIOptions) -> _Solved:
    """Step 3: solve as given; on a failure once more with the state balanced; then name it.

    First only the exact power-of-two input scaling; then with the state balanced as well;
    if that fails too, a minimisation followed by centring may go on from an inaccurate
    alpha (:func:`_inaccurate_alpha`), and any other failure is named by
    :func:`_classify_failure`.
    """
    d = _scale(pb, balance=False)
    try:
        built, status, elapsed = _solve_scaled(pb, o, d, o.objective, o.alpha)
        return _Solved(built, d, status, elapsed)
    except SynthesisError as first:
        d = _scale(pb, balance=True)
        try:
            built, status, elapsed = _solve_scaled(pb, o, d, o.objective, o.alpha)
            return _Solved(built, d, status, elapsed)
        except SynthesisError as second:
            if o.objective != "min_alpha":
                _classify_failure(first, pb, o, d, diagnose=False)
            n, m, p, nw, nq = pb.shape
            shape = (n, m, p, nw, nq, o.max_gain is not None, o.effort_weight > 0)
            estimate = _inaccurate_alpha(second, o, shape)
            if estimate is None:
                _classify_failure(first, pb, o, d, diagnose=True)
            key = _synthesis_key(pb, o, "min_alpha")
            built = _get(key, _build_synthesis, *key[1:])
            return _Solved(built, d, second.status, 0.0, estimate=estimate)


def _centre(pb: _Problem, o: LMIOptions, sol: _Solved) -> _Solved:
    """Step 4: with ``alpha_slack``, a feasibility solve at ``(1 + slack) alpha_min``.

    Module docstring, "Centring".  After an inaccurate minimisation its alpha is only an
    estimate: the feasibility solve (which must end 'optimal') is tried at 1, 2 and 4 slacks
    above it, and the independent certificate checks the result either way.
    """
    if o.alpha_slack is None:
        return sol
    estimate = sol.estimate
    if estimate is None:
        alpha_min = float(_value(sol.built.vars["alpha"], pb.theorem))
    else:
        alpha_min = estimate
    for k in (1.0, 2.0, 4.0) if estimate is not None else (1.0,):
        try:
            built, status, elapsed2 = _solve_scaled(
                pb, o, sol.scaled, "feasibility", (1.0 + k * o.alpha_slack) * alpha_min
            )
            break
        except SynthesisError as exc:
            if k == 4.0 or estimate is None:
                _classify_failure(exc, pb, o, sol.scaled, diagnose=False)
    return _Solved(
        built, sol.scaled, status, sol.elapsed + elapsed2, estimate=estimate, alpha_min=alpha_min
    )


@dataclass(frozen=True)
class _Point:
    """Step 5 (unscale): the solver's point in the design coordinates and original units."""

    X: np.ndarray
    W: np.ndarray
    K: np.ndarray
    alpha: float
    beta: float | None
    lam: float | None


def _unscale(pb: _Problem, o: LMIOptions, sol: _Solved) -> _Point:
    """Step 5: ``X = S^-1 X~ S^-T``, ``W = W~ S^-T / s``, ``K = W X^-1`` and alpha, beta."""
    theorem, built = pb.theorem, sol.built
    n, m, _, _, nq = pb.shape
    Si, s = sol.scaled.Si, sol.scaled.s
    Xs = _value(built.vars["X"], theorem)
    X = Si @ (0.5 * (Xs + Xs.T)) @ Si.T  # back to the design coordinates
    X = 0.5 * (X + X.T)
    W = _value(built.vars["W"], theorem).reshape(m, n) @ Si.T / s
    if o.alpha is not None:
        alpha_v = o.alpha
    elif sol.alpha_min is not None:
        alpha_v = float(built.params["alpha"].value)
    else:
        alpha_v = float(_value(built.vars["alpha"], theorem))
    beta_v = float(_value(built.vars["beta"], theorem)) if nq else None
    try:
        K = np.linalg.solve(X, W.T).T  # K = W X^-1 (X symmetric)
    except np.linalg.LinAlgError:
        raise SynthesisError(
            f"{theorem}: returned X is singular", status="certificate_failed", theorem=theorem
        ) from None
    lam = None
    if o.max_gain is not None:
        lam = float(_value(built.vars["lam"], theorem))  # unchanged by the input scaling
    return _Point(X, W, K, alpha_v, beta_v, lam)


def _blocks_at(pb: _Problem, o: LMIOptions, pt: _Point) -> dict[str, tuple[np.ndarray, float]]:
    """Step 6a: the LMI blocks (:mod:`auvcas.design.blocks`) re-evaluated in numpy.

    At the returned variables, in the design coordinates and the original input units; each
    entry is ``(matrix, sign)`` with ``sign * matrix`` required positive definite.
    """
    n, _, _, _, nq = pb.shape
    X, W = pt.X, pt.W
    if nq:
        L = lmi_blocks.eq24(
            pb.Ad, pb.Bd, pb.Cz, pb.Dzu, pb.Did, pb.Dzw, pb.Md @ pb.Md.T, pb.Nd, X, W,
            pt.alpha, pt.beta, rate=pb.rate,
        )  # fmt: skip
    else:
        L = lmi_blocks.eq21(
            pb.Ad, pb.Bd, pb.Cz, pb.Dzu, pb.Did, pb.Dzw, X, W, pt.alpha, rate=pb.rate
        )
    blocks: dict[str, tuple[np.ndarray, float]] = {
        "X > 0": (X, 1.0),
        f"{pb.theorem.equation} < 0": (L, -1.0),
    }
    if nq:
        blocks["beta > 0"] = (np.array([[pt.beta]]), 1.0)
    if o.max_gain is not None:
        blocks["gain bound: X - lam I >= 0"] = (X - pt.lam * np.eye(n), 1.0)
        blocks["gain bound: [[max_gain^2 lam I, W], [W^T, X]] >= 0"] = (
            lmi_blocks.gain_bound(W, X, pt.lam, o.max_gain**2),
            1.0,
        )
    return blocks


def _certify(
    pb: _Problem,
    o: LMIOptions,
    pt: _Point,
    status: str,
    T: np.ndarray | None,
    transform_plant: bool,
) -> Certificate:
    """Step 6b: certify the blocks and the loops in numpy; raise when the certificate fails.

    The certified system is the loop the LMI was solved for, in x-coordinates.  A failed
    certificate is ``"unstable-running-loop"`` when the loop the gain closes is not Hurwitz,
    else ``"certificate_failed"``.
    """
    theorem, r = pb.theorem, pb.rate
    nq = pb.shape[4]
    A, B, C, Di, Do, M, N, K = pb.A, pb.B, pb.C, pb.Di, pb.Do, pb.M, pb.N, pt.K
    T_cert = T if (T is not None and transform_plant) else None
    rho = o.effort_weight
    system = closed_loop_system(A, B, C, K, Di, Do, T=T_cert, effort_weight=rho)
    loops = [closed_loop_system(A, B, C, K, Di, Do, effort_weight=rho)]
    if T is not None:
        loops.append(closed_loop_system(A, B, C, K, Di, Do, T=T, effort_weight=rho))
    cert = build_certificate(
        system=system,
        lmi_blocks=_blocks_at(pb, o, pt),
        alpha=pt.alpha,
        loops=loops,
        gain_norm=float(np.linalg.norm(K, 2)),
        max_gain=o.max_gain,
        deltas=(
            None
            if not nq
            else (M, N, [np.zeros((M.shape[1], nq))] + sample_deltas(M.shape[1], nq, o.n_delta))
        ),
        plant=(A, B),
        decay_rate=r,
    )
    if not cert.passed:
        running = "A + B K T" if T is not None else "A + B K"
        unstable_run = running in cert.loops and not cert.loops[running].hurwitz
        code = "unstable-running-loop" if unstable_run else "certificate_failed"
        raise SynthesisError(
            f"{theorem}: certificate failed (solver status '{status}', status '{code}'): "
            + "; ".join(cert.failures),
            status=code,
            theorem=theorem,
        )
    return cert


#: Statuses of a numerical failure (not a verdict on feasibility).
_NUMERICAL = ("solver_error", "optimal_inaccurate", "infeasible_inaccurate", "unbounded_inaccurate")

#: Largest ``max_gain s`` (gain bound in the scaled input units) with which every paper
#: scenario solved with Clarabel at U = 2 m/s (1e4 solved, 1e5 failed for "uncertain"):
#: the gain-bound block then holds ``(max_gain s)^2 <= 1e8`` next to ``X ~ 1``.
_WELL_SCALED_GAIN = 1e4
#: Largest ``effort_weight / s`` that solved in every scenario (10 solved, 100 failed).
_WELL_SCALED_EFFORT = 10.0
#: Smallest centring slack that solved in every scenario (1e-6 solved, 1e-9 failed).
_WELL_SCALED_SLACK = 1e-6


def _numerical_advice(pb: _Problem, o: LMIOptions, d: _Scaled) -> str:
    """What to change after a numerical failure: the option that most likely caused it.

    Compares the options as they enter the scaled problem (input scaled by ``s``) with the
    ranges in which all three paper scenarios solved (the ``_WELL_SCALED_*`` constants); the
    worst offender (ratio to its range) is named with the range that solves.
    """
    s = d.s
    suspects: list[tuple[float, str]] = []
    if o.max_gain is not None and o.max_gain * s > _WELL_SCALED_GAIN:
        limit = _WELL_SCALED_GAIN / s
        suspects.append(
            (
                o.max_gain * s / _WELL_SCALED_GAIN,
                f"max_gain = {o.max_gain:g} puts (max_gain s)^2 = {(o.max_gain * s) ** 2:.3g} "
                f"into the gain-bound block next to X ~ 1 (input scale s = {s:g}); the paper's "
                f"designs solve for max_gain s <= {_WELL_SCALED_GAIN:g}, here max_gain <= "
                f"{limit:.3g}",
            )
        )
    if o.effort_weight / s > _WELL_SCALED_EFFORT:
        limit = _WELL_SCALED_EFFORT * s
        suspects.append(
            (
                o.effort_weight / s / _WELL_SCALED_EFFORT,
                f"effort_weight = {o.effort_weight:g} puts rho / s = "
                f"{o.effort_weight / s:.3g} into the performance row (input scale s = {s:g}); "
                f"the paper's designs solve for rho / s <= {_WELL_SCALED_EFFORT:g}, here "
                f"effort_weight <= {limit:.3g}",
            )
        )
    if o.alpha_slack is not None and o.alpha_slack < _WELL_SCALED_SLACK:
        suspects.append(
            (
                _WELL_SCALED_SLACK / o.alpha_slack,
                f"alpha_slack = {o.alpha_slack:g} centres at the degenerate minimum of alpha; "
                f"the paper's designs solve for alpha_slack >= {_WELL_SCALED_SLACK:g}",
            )
        )
    if suspects:
        return "; likely cause: " + max(suspects)[1]
    return (
        f"; no option is badly scaled (max_gain s = "
        f"{'-' if o.max_gain is None else f'{o.max_gain * s:.3g}'}, effort_weight / s = "
        f"{o.effort_weight / s:.3g}, eps = {o.eps:g}): try the other solver "
        f"({'SCS with eps = 1e-6' if o.solver == 'CLARABEL' else 'CLARABEL'}) or a nearby "
        "surge speed"
    )


def _classify_failure(
    exc: SynthesisError, pb: _Problem, o: LMIOptions, d: _Scaled, *, diagnose: bool
) -> None:
    """Step 7: raise the named error of a failed solve (always raises).

    For a minimisation (``diagnose``) the alpha -> infinity limit decides first
    (:func:`_diagnose`: ``"infeasible"`` when no gain meets the rest).  A numerical failure
    (:data:`_NUMERICAL`) keeps the solver's status and names the option that most likely
    caused it, or the range that solves (:func:`_numerical_advice`).
    """
    if diagnose:
        try:
            _diagnose(exc, pb, o, d)
        except SynthesisError as named:
            exc = named
    if exc.status not in _NUMERICAL:
        raise exc from None
    raise SynthesisError(
        f"{exc}{_numerical_advice(pb, o, d)}", status=exc.status, theorem=pb.theorem
    ) from None


def _synthesize(
    theorem: Theorem,
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    Di: np.ndarray,
    Do: np.ndarray,
    M: np.ndarray | None,
    N: np.ndarray | None,
    o: LMIOptions,
    *,
    T: np.ndarray | None,
    transform_plant: bool,
) -> SynthesisResult:
    """Theorem 3 (``M = N = None``) or 4: the named steps, then the result."""
    pb = _transform_problem(theorem, A, B, C, Di, Do, M, N, o, T, transform_plant)
    sol = _centre(pb, o, _solve_with_fallbacks(pb, o))
    pt = _unscale(pb, o, sol)
    cert = _certify(pb, o, pt, sol.status, T, transform_plant)
    return SynthesisResult(
        K=pt.K,
        X=pt.X,
        W=pt.W,
        alpha=pt.alpha,
        beta=pt.beta,
        theorem=theorem,
        status=sol.status,
        solve_time=sol.elapsed,
        max_gain=o.max_gain,
        decay_rate=o.decay_rate,
        certificate=cert,
        solver=o.solver,
        objective=o.objective,
        eps=o.eps,
        effort_weight=o.effort_weight,
        T=T,
        transform_plant=transform_plant,
        alpha_min=sol.alpha_min,
        alpha_slack=o.alpha_slack,
        options=o,
    )


def _resolve(options: LMIOptions | None) -> LMIOptions:
    """``options`` or the defaults ``LMIOptions()`` (the LMI as printed)."""
    if options is None:
        return LMIOptions()
    if not isinstance(options, LMIOptions):
        raise TypeError(f"options must be an LMIOptions, got {type(options).__name__}")
    return options


def synthesize_nominal(
    plant: Any,
    options: LMIOptions | None = None,
    *,
    T: Any = None,
    transform_plant: bool = True,
) -> SynthesisResult:
    """Nominal-scenario gain: the Theorem-3 LMI (Eq. 21) with ``D_i := B``, ``D_o := 0``.

    Theorem 2 is analysis only (docs/paper-reading.md); the nominal gain bounds the closed-loop
    ``||C_z (sI - A_cl)^-1 B||_inf < alpha`` (input disturbance to the performance output)
    of the certified loop (``certificate.system``: ``A + B K T`` with ``T``, else
    ``A + B K``).

    Parameters
    ----------
    plant : LinearPlant or object with ``A, B, C``
        Design plant of Eq. 12.
    options : LMIOptions, optional
        Gain bound, decay rate, margin, solver, objective, effort weight, centring
        (:class:`~auvcas.design.options.LMIOptions`); default ``LMIOptions()``, Eq. 21 as
        printed.
    T : array_like, shape (n, n), optional
        The gain acts on ``e = T x``: ``u = K T x`` closes ``A + B K T`` (module
        docstring, "Coordinates").  None: ``u = K x``.
    transform_plant : bool
        With ``T``: solve the LMI for the plant in e-coordinates (default; the certified
        system is ``A + B K T``), or for (A, B) as given (certified system ``A + B K``;
        ``A + B K T`` must still be Hurwitz).

    Returns
    -------
    SynthesisResult
        ``K`` (shape (m, n)), X, W, alpha and a passing certificate.

    Raises
    ------
    SynthesisError
        Solver status not ``optimal`` (infeasible, inaccurate, solver_error), an
        uncontrollable / unstabilisable plant, or a failed certificate; ``.status`` and
        ``.theorem`` say which (the message names both, and for a numerical failure the
        option that most likely caused it).
    ValueError
        Bad shapes or non-finite matrices.
    """
    A, B, C = _plant(plant)
    o = _resolve(options)
    Do = np.zeros((C.shape[0], B.shape[1]))
    T = _check_T(T, A.shape[0])
    return _synthesize(
        Theorem.NOMINAL, A, B, C, B, Do, None, None, o, T=T, transform_plant=bool(transform_plant)
    )


def synthesize_perturbed(
    plant: Any,
    Di: Any,
    Do: Any,
    options: LMIOptions | None = None,
    *,
    T: Any = None,
    transform_plant: bool = True,
) -> SynthesisResult:
    """Theorem 3 (Eq. 21): X > 0, W, alpha with ``K = W X^-1``.

    ``[[(A X + B W)^T + A X + B W, D_i, (C X)^T], [D_i^T, -alpha I, D_o^T],
    [C X, D_o, -alpha I]] < 0`` guarantees ``||C (sI - A - B K)^-1 D_i + D_o||_inf < alpha``
    (Eq. 20) and ``A + B K`` Hurwitz; with ``effort_weight`` rho, ``C X`` becomes
    ``[C X; rho W]`` and ``D_o`` becomes ``[D_o; 0]`` (output ``z = [C x; rho u]``).
    With ``T`` the bound is about ``A + B K T`` (``certificate.system``).

    Parameters
    ----------
    plant : LinearPlant or object with ``A (n, n), B (n, m), C (p, n)``
        Design plant.
    Di : array_like, shape (n, nw)
        Input disturbance matrix (e.g. ``DisturbanceModel().Di``).
    Do : array_like, shape (p, nw)
        Output disturbance matrix (e.g. ``DisturbanceModel().Do``; rank-deficient is fine).
    options : LMIOptions, optional
        As in :func:`synthesize_nominal`.
    T, transform_plant
        Coordinates of the gain, as in :func:`synthesize_nominal`.

    Returns
    -------
    SynthesisResult

    Raises
    ------
    SynthesisError
        Status not ``optimal``, uncontrollable plant or failed certificate (``.status``,
        ``.theorem``).
    ValueError
        Bad shapes or non-finite matrices.
    """
    A, B, C = _plant(plant)
    n, p = A.shape[0], C.shape[0]
    Di = _matrix("Di", Di, (n, None))
    Do = _matrix("Do", Do, (p, Di.shape[1]))
    o = _resolve(options)
    T = _check_T(T, n)
    return _synthesize(
        Theorem.PERTURBED,
        A,
        B,
        C,
        Di,
        Do,
        None,
        None,
        o,
        T=T,
        transform_plant=bool(transform_plant),
    )


def synthesize_uncertain(
    plant: Any,
    Di: Any,
    Do: Any,
    M: Any,
    N: Any,
    options: LMIOptions | None = None,
    *,
    T: Any = None,
    transform_plant: bool = True,
) -> SynthesisResult:
    """Theorem 4 (Eq. 24): robust gain for ``A + M Delta N``, ``||Delta||_2 <= 1``.

    ``sigma = A X + B W + (A X + B W)^T + beta M M^T`` and the LMI
    ``[[sigma, D_i, (C X)^T, (N X)^T], [D_i^T, -alpha I, D_o^T, 0], [C X, D_o, -alpha I, 0],
    [N X, 0, 0, -beta I]] < 0``.  The last block is ``-beta I`` as Young's inequality and
    the Schur complement give (Appendix C); the paper's Algorithm 3 / Eq. C.5 print
    ``-alpha I`` there (docs/paper-reading.md).  The certificate also checks the bound on the
    ``2^q`` sign vertices of a diagonal Delta and ``options.n_delta`` random
    ``||Delta|| <= 1`` (for ``A_cl + M Delta N`` of the certified loop, in x-coordinates).

    Parameters
    ----------
    plant : LinearPlant or object with ``A, B, C``
        Design plant.
    Di, Do : array_like
        Disturbance matrices as in :func:`synthesize_perturbed`.
    M : array_like, shape (n, k)
        Uncertainty input matrix (``UncertaintyModel().M`` = I).
    N : array_like, shape (q, n)
        Uncertainty output matrix (``UncertaintyModel().N``, paper Case 3).
    options : LMIOptions, optional
        As in :func:`synthesize_nominal` (``n_delta`` is used here).
    T, transform_plant
        Coordinates of the gain, as in :func:`synthesize_nominal`.

    Returns
    -------
    SynthesisResult
        With ``beta`` and ``certificate.sampled_delta_worst_hinf``.

    Raises
    ------
    SynthesisError
        Status not ``optimal``, uncontrollable plant or failed certificate (``.status``,
        ``.theorem``).
    ValueError
        Bad shapes or non-finite matrices.
    """
    A, B, C = _plant(plant)
    n, p = A.shape[0], C.shape[0]
    Di = _matrix("Di", Di, (n, None))
    Do = _matrix("Do", Do, (p, Di.shape[1]))
    M = _matrix("M", M, (n, None))
    N = _matrix("N", N, (None, n))
    if N.shape[0] == 0 or M.shape[1] == 0:
        raise ValueError(f"M and N must be non-empty, got shapes {M.shape} and {N.shape}")
    o = _resolve(options)
    T = _check_T(T, n)
    return _synthesize(
        Theorem.UNCERTAIN, A, B, C, Di, Do, M, N, o, T=T, transform_plant=bool(transform_plant)
    )
