"""The paper's LMI results (Theorems 2-4) as cvxpy problems with certificates (SPEC sections 4-5).

``analyze_nominal`` is the bounded-real analysis of Theorem 2 (Eq. 18); the syntheses
``synthesize_nominal``, ``synthesize_perturbed`` (Theorem 3, Eq. 21) and
``synthesize_uncertain`` (Theorem 4, Eq. 24, last block ``-beta I``) return a state-feedback
gain ``K = W X^-1`` for ``u = K x`` (``A + B K`` Hurwitz).  Each problem is built once per
shape and option set with cvxpy ``Parameter`` s for the plant data (DPP), so re-solving at
another surge speed only re-fills the parameters.  Strict inequalities carry an explicit
margin ``eps``, blocks are symmetrised, only solver status ``optimal`` is accepted, and every
returned result carries a :class:`~auvcas.certificate.Certificate` recomputed in numpy
(LMI margins, closed-loop eigenvalues, ``||K||_2``, the closed-loop H-infinity norm by an
independent Hamiltonian method; for Theorem 4 also on sampled uncertainties).  A result is
never returned when its certificate fails: :class:`~auvcas.errors.SynthesisError` is raised.

Scenario defaults (:func:`design`, :data:`SCENARIO_DEFAULTS`).  Minimising alpha without a
bound on the gain drives ``||K||`` to ~1e6 (the infimum sits at ``alpha -> ||D_o||``), so the
syntheses accept ``max_gain``, an LMI constraint that guarantees ``||K||_2 <= max_gain``:
with a scalar ``lam > 0``, ``X >= lam I`` and ``[[max_gain^2 lam I, W], [W^T, X]] >= 0`` give
``K K^T = W X^-2 W^T <= W X^-1 W^T / lam <= max_gain^2 I``.  The scenario defaults use
``max_gain = 20`` for all three scenarios (the paper's printed gains have ``||K||_2`` of 11.2
(case 1, whose loop is unstable), 28.2 (case 2) and 17.0 (case 3)), with ``decay_rate = 0.1``
1/s (closed-loop poles left of -0.1; inactive at U = 2, where the poles already lie left of
-1.5, but a guard at other speeds).  The minimisation of alpha then puts ``||K||_2`` just below
the bound (~19-19.8), a realistic size, and the pitch loop is fast compared with the guidance.

Guidance-error coordinates (``guidance_surge``, on in :func:`design`).  The controller
(Eqs. 9-10) feeds back ``e = (w, q, theta - theta_D)`` and ``theta_D`` contains
``atan(w / U)`` (Theorem 1), so the linear loop it actually closes is ``A + B K T`` with
``T = [[1, 0, 0], [0, 1, 0], [-1/U, 0, 1]]``, not ``A + B K``.  Gains designed on (A, B) alone
put most weight on pitch (the LMI's output) and little on q, and ``A + B K T`` is then
unstable for every realistic size (measured at U = 2: max real part +0.3 to +1.1 for
``||K||_2`` of 12 to 30; the nonlinear mission does not settle).  With ``guidance_surge = U``
the same LMIs are solved for the plant written in the coordinates ``e = T x``
(``T A T^-1, T B, C T^-1, T D_i, T M, N T^-1``), so the certificate is about the loop the
controller really closes; the plain ``A + B K`` (SPEC sign convention) is checked to be
Hurwitz as well.  At U = 2 the defaults give ``K ~ (9.1, 2.9, 16.6)``, ``||K||_2 ~ 19``,
and, in the nonlinear missions of all three scenarios (``auvcas.simulate``, rk4), 2 %
settling in 48-60 s per depth step with overshoot <= 0.25 %.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from auvcas._validate import finite_float, positive_float
from auvcas.certificate import (
    Certificate,
    build_certificate,
    hinf_norm,
    sample_deltas,
    sampled_delta_hinf,
)
from auvcas.errors import SynthesisError

if TYPE_CHECKING:  # cvxpy is imported on first use: it costs ~1.4 s at import time
    import cvxpy as cp

__all__ = [
    "SCENARIOS",
    "SCENARIO_DEFAULTS",
    "AnalysisResult",
    "Objective",
    "Solver",
    "SynthesisResult",
    "analyze_nominal",
    "design",
    "guidance_transform",
    "synthesize_nominal",
    "synthesize_perturbed",
    "synthesize_uncertain",
]

Solver = Literal["CLARABEL", "SCS"]
Objective = Literal["min_alpha", "feasibility"]

#: Scenario names accepted by :func:`design`.
SCENARIOS: tuple[str, ...] = ("nominal", "perturbed", "uncertain")

#: Defaults :func:`design` applies per scenario (see the module docstring for the reasons).
SCENARIO_DEFAULTS: dict[str, dict[str, float]] = {
    "nominal": {"max_gain": 20.0, "decay_rate": 0.1},
    "perturbed": {"max_gain": 20.0, "decay_rate": 0.1},
    "uncertain": {"max_gain": 20.0, "decay_rate": 0.1},
}

#: Solver settings: Clarabel's defaults (feasibility/gap tolerances ~1e-8); SCS, a
#: first-order method, is asked for tighter residuals than its 1e-4 default.  SCS is a
#: fallback of limited accuracy: it often ends ``optimal_inaccurate`` (rejected) or with
#: residuals above the margin; a larger ``eps`` (e.g. 1e-6) helps it.
SOLVER_OPTIONS: dict[str, dict[str, float]] = {
    "CLARABEL": {},
    "SCS": {"eps_abs": 1e-6, "eps_rel": 1e-6, "max_iters": 100_000},
}

#: Default margin for strict inequalities: ``X >= eps I``, ``LMI <= -eps I``, ``alpha >= eps``.
DEFAULT_EPS = 1e-7

THEOREM_2 = "Theorem 2, Eq. 18"
THEOREM_3 = "Theorem 3, Eq. 21"
THEOREM_3_NOMINAL = "Theorem 3, Eq. 21 with D_i = B, D_o = 0"
THEOREM_4 = "Theorem 4, Eq. 24"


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
        Evidence recomputed in numpy; ``closed_loop_hinf`` is the open-loop norm here.
    theorem : str
        ``"Theorem 2, Eq. 18"``.
    solver : str
        Solver used.
    """

    P: np.ndarray
    alpha: float
    status: str
    solve_time: float
    certificate: Certificate
    theorem: str = THEOREM_2
    solver: str = "CLARABEL"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``P, alpha, beta (None), certificate, status, theorem, ...``."""
        return {
            "P": self.P,
            "alpha": self.alpha,
            "beta": None,
            "certificate": self.certificate.to_dict(),
            "status": self.status,
            "theorem": self.theorem,
            "solver": self.solver,
            "solve_time": self.solve_time,
        }


@dataclass(frozen=True)
class SynthesisResult:
    """A certified state-feedback gain from Theorem 3 (Eq. 21) or Theorem 4 (Eq. 24).

    Attributes
    ----------
    K : numpy.ndarray, shape (m, n) (``(1, 3)`` for the diving plane)
        Gain of ``u = K x`` [rad per state unit]; ``A + B K`` is Hurwitz.
    X : numpy.ndarray, shape (n, n)
        ``X = P^-1 > 0``.
    W : numpy.ndarray, shape (m, n)
        ``W = K X``.
    alpha : float
        Certified bound on the closed-loop ``||G_yw||_inf`` (Eq. 20 / 22).
    beta : float or None
        Theorem 4's Young-inequality scalar (None for Theorem 3).
    theorem : str
        E.g. ``"Theorem 3, Eq. 21"``.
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
        ``"min_alpha"`` or ``"feasibility"`` (alpha fixed by the caller).
    eps : float
        Margin of the strict inequalities.
    """

    K: np.ndarray
    X: np.ndarray
    W: np.ndarray
    alpha: float
    beta: float | None
    theorem: str
    status: str
    solve_time: float
    max_gain: float | None
    decay_rate: float | None
    certificate: Certificate
    solver: str = "CLARABEL"
    objective: str = "min_alpha"
    eps: float = DEFAULT_EPS
    extras: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the ``design`` command: ``K, alpha, beta, certificate`` + extras."""
        return {
            "K": self.K,
            "alpha": self.alpha,
            "beta": self.beta,
            "certificate": self.certificate.to_dict(),
            "X": self.X,
            "W": self.W,
            "theorem": self.theorem,
            "status": self.status,
            "solver": self.solver,
            "objective": self.objective,
            "solve_time": self.solve_time,
            "max_gain": self.max_gain,
            "decay_rate": self.decay_rate,
            "eps": self.eps,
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


def _options(
    max_gain: float | None,
    decay_rate: float | None,
    eps: float,
    solver: str,
    objective: str,
    alpha: float | None,
) -> tuple[float | None, float | None, float, str, str, float | None]:
    mg = None if max_gain is None else positive_float("max_gain", max_gain)
    dr = None if decay_rate is None else finite_float("decay_rate", decay_rate)
    if dr is not None and dr < 0:
        raise ValueError(f"decay_rate must be >= 0, got {decay_rate!r}")
    e = positive_float("eps", eps)
    s = str(solver).upper()
    if s not in ("CLARABEL", "SCS"):
        raise ValueError(f"solver must be 'CLARABEL' or 'SCS', got {solver!r}")
    if objective not in ("min_alpha", "feasibility"):
        raise ValueError(f"objective must be 'min_alpha' or 'feasibility', got {objective!r}")
    a = None
    if objective == "feasibility":
        if alpha is None:
            raise ValueError("alpha must be given when objective='feasibility'")
        a = positive_float("alpha", alpha)
    elif alpha is not None:
        raise ValueError("alpha is only used with objective='feasibility'")
    return mg, dr, e, s, objective, a


# ------------------------------------------------------------------ problem builders


@dataclass
class _Built:
    """A compiled-once cvxpy problem with its parameters and variables."""

    problem: cp.Problem
    params: dict[str, cp.Parameter]
    vars: dict[str, cp.Variable]
    solves: int = 0


_CACHE: dict[tuple, _Built] = {}


def _sym(L: cp.Expression) -> cp.Expression:
    return 0.5 * (L + L.T)


def _build_analysis(n: int, m: int, p: int) -> _Built:
    import cvxpy as cp

    A = cp.Parameter((n, n), name="A")
    B = cp.Parameter((n, m), name="B")
    C = cp.Parameter((p, n), name="C")
    eps = cp.Parameter(nonneg=True, name="eps")
    P = cp.Variable((n, n), symmetric=True, name="P")
    alpha = cp.Variable(name="alpha")
    L = cp.bmat(
        [
            [A.T @ P + P @ A, P @ B, C.T],
            [B.T @ P, -alpha * np.eye(m), np.zeros((m, p))],
            [C, np.zeros((p, m)), -alpha * np.eye(p)],
        ]
    )
    size = n + m + p
    cons = [P >> eps * np.eye(n), _sym(L) << -eps * np.eye(size), alpha >= eps]
    prob = cp.Problem(cp.Minimize(alpha), cons)
    return _Built(prob, {"A": A, "B": B, "C": C, "eps": eps}, {"P": P, "alpha": alpha, "L": L})


def _build_synthesis(
    n: int, m: int, p: int, nw: int, nq: int, gain_bound: bool, objective: str
) -> _Built:
    """Theorem 3 (``nq = 0``) or Theorem 4 (``nq > 0``) with optional gain bound."""
    import cvxpy as cp

    A = cp.Parameter((n, n), name="A")
    B = cp.Parameter((n, m), name="B")
    C = cp.Parameter((p, n), name="C")
    Di = cp.Parameter((n, nw), name="Di")
    Do = cp.Parameter((p, nw), name="Do")
    eps = cp.Parameter(nonneg=True, name="eps")
    rate = cp.Parameter(nonneg=True, name="rate")
    params = {"A": A, "B": B, "C": C, "Di": Di, "Do": Do, "eps": eps, "rate": rate}
    X = cp.Variable((n, n), symmetric=True, name="X")
    W = cp.Variable((m, n), name="W")
    variables: dict[str, Any] = {"X": X, "W": W}
    if objective == "min_alpha":
        alpha = cp.Variable(name="alpha")
        variables["alpha"] = alpha
    else:
        alpha = cp.Parameter(pos=True, name="alpha")
        params["alpha"] = alpha
    AXBW = A @ X + B @ W
    s11 = AXBW + AXBW.T + 2 * rate * X
    cons = [X >> eps * np.eye(n)]
    if objective == "min_alpha":
        cons.append(alpha >= eps)
    if nq == 0:
        L = cp.bmat(
            [
                [s11, Di, (C @ X).T],
                [Di.T, -alpha * np.eye(nw), Do.T],
                [C @ X, Do, -alpha * np.eye(p)],
            ]
        )
    else:
        MMt = cp.Parameter((n, n), name="MMt")
        N = cp.Parameter((nq, n), name="N")
        params.update(MMt=MMt, N=N)
        beta = cp.Variable(name="beta")
        variables["beta"] = beta
        cons.append(beta >= eps)
        NX = N @ X
        L = cp.bmat(
            [
                [s11 + beta * MMt, Di, (C @ X).T, NX.T],
                [Di.T, -alpha * np.eye(nw), Do.T, np.zeros((nw, nq))],
                [C @ X, Do, -alpha * np.eye(p), np.zeros((p, nq))],
                [NX, np.zeros((nq, nw)), np.zeros((nq, p)), -beta * np.eye(nq)],
            ]
        )
    size = L.shape[0]
    cons.append(_sym(L) << -eps * np.eye(size))
    variables["L"] = L
    if gain_bound:
        kappa_sq = cp.Parameter(pos=True, name="kappa_sq")
        params["kappa_sq"] = kappa_sq
        lam = cp.Variable(name="lam")
        variables["lam"] = lam
        G = cp.bmat([[kappa_sq * lam * np.eye(m), W], [W.T, X]])
        variables["G"] = G
        # Margins here too (stronger than needed), so solver residuals cannot break the bound.
        cons += [
            lam >= eps,
            X - lam * np.eye(n) >> eps * np.eye(n),
            _sym(G) >> eps * np.eye(m + n),
        ]
    obj = cp.Minimize(alpha) if objective == "min_alpha" else cp.Minimize(0)
    return _Built(cp.Problem(obj, cons), params, variables)


def _get(key: tuple, builder, *args) -> _Built:
    built = _CACHE.get(key)
    if built is None:
        built = builder(*args)
        if not built.problem.is_dpp():  # pragma: no cover - a construction bug
            raise AssertionError(f"LMI problem {key} is not DPP")
        _CACHE[key] = built
    return built


def _solve(built: _Built, solver: str, theorem: str) -> tuple[str, float]:
    import cvxpy as cp

    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():  # an inaccurate status is reported by the raise below
            warnings.simplefilter("ignore", UserWarning)
            built.problem.solve(solver=solver, **SOLVER_OPTIONS[solver])
    except cp.SolverError as exc:
        raise SynthesisError(
            f"{theorem}: solver {solver} failed (status 'solver_error'): {exc}"
        ) from None
    elapsed = time.perf_counter() - t0
    built.solves += 1
    status = str(built.problem.status)
    if status != cp.OPTIMAL:
        raise SynthesisError(
            f"{theorem}: LMI not solved, solver {solver} status '{status}' "
            "(only 'optimal' is accepted)"
        )
    return status, elapsed


def _value(var: cp.Expression) -> np.ndarray:
    val = var.value
    if val is None:  # pragma: no cover - cvxpy sets values when status is optimal
        raise SynthesisError("solver returned no values")
    return np.array(val, dtype=float)


# ------------------------------------------------------------------ Theorem 2


def analyze_nominal(
    plant: Any, *, eps: float = DEFAULT_EPS, solver: Solver = "CLARABEL"
) -> AnalysisResult:
    """Theorem 2 (Eq. 18): minimise alpha s.t. the bounded-real LMI holds for some P > 0.

    ``[[A^T P + P A, P B, C^T], [B^T P, -alpha I, 0], [C, 0, -alpha I]] < 0``, ``P > 0``.
    By the bounded-real lemma the optimal alpha equals ``||C (sI - A)^-1 B||_inf``
    (Eq. 13; 5.708 for the paper's plant).  Analysis only: there is no gain.

    Parameters
    ----------
    plant : LinearPlant or object with ``A (n, n)``, ``B (n, m)``, ``C (p, n)``
        Plant of Eq. 12.
    eps : float
        Margin of the strict inequalities (``P >= eps I``, ``LMI <= -eps I``).
    solver : {"CLARABEL", "SCS"}
        cvxpy solver.

    Returns
    -------
    AnalysisResult
        P, alpha and a passing certificate.

    Raises
    ------
    SynthesisError
        Status other than ``optimal`` (e.g. infeasible when A is not Hurwitz), or the
        certificate failed.  The message names the theorem and the status.
    ValueError
        Bad shapes, non-finite matrices or options.
    """
    A, B, C = _plant(plant)
    _, _, e, s, _, _ = _options(None, None, eps, solver, "min_alpha", None)
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    built = _get(("thm2", n, m, p), _build_analysis, n, m, p)
    built.params["A"].value = A
    built.params["B"].value = B
    built.params["C"].value = C
    built.params["eps"].value = e
    status, elapsed = _solve(built, s, THEOREM_2)
    P = _value(built.vars["P"])
    P = 0.5 * (P + P.T)
    alpha = float(_value(built.vars["alpha"]))
    L = np.block(
        [
            [A.T @ P + P @ A, P @ B, C.T],
            [B.T @ P, -alpha * np.eye(m), np.zeros((m, p))],
            [C, np.zeros((p, m)), -alpha * np.eye(p)],
        ]
    )
    cert = build_certificate(
        eigenvalues=np.linalg.eigvals(A),
        closed_loop_hinf=hinf_norm(A, B, C),
        lmi_blocks={"P > 0": (P, 1.0), "Eq. 18 < 0": (L, -1.0)},
        alpha=alpha,
    )
    if not cert.passed:
        raise SynthesisError(
            f"{THEOREM_2}: certificate failed (solver status '{status}'): "
            + "; ".join(cert.failures)
        )
    return AnalysisResult(
        P=P, alpha=alpha, status=status, solve_time=elapsed, certificate=cert, solver=s
    )


# ------------------------------------------------------------------ Theorems 3 and 4


def _synthesize(
    theorem: str,
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    Di: np.ndarray,
    Do: np.ndarray,
    MMt: np.ndarray | None,
    M: np.ndarray | None,
    N: np.ndarray | None,
    *,
    max_gain: float | None,
    decay_rate: float | None,
    eps: float,
    solver: str,
    objective: str,
    alpha: float | None,
    n_delta: int,
    guidance_surge: float | None = None,
) -> SynthesisResult:
    mg, dr, e, s, obj, a_fixed = _options(max_gain, decay_rate, eps, solver, objective, alpha)
    A_plain, B_plain = A, B
    T = None
    if guidance_surge is not None:
        T = guidance_transform(A.shape[0], guidance_surge)
        Ti = np.linalg.inv(T)
        A, B, C, Di = T @ A @ Ti, T @ B, C @ Ti, T @ Di
        if M is not None:
            M, N = T @ M, N @ Ti
            MMt = M @ M.T
    n, m, p, nw = A.shape[0], B.shape[1], C.shape[0], Di.shape[1]
    nq = 0 if N is None else N.shape[0]
    key = ("synth", n, m, p, nw, nq, mg is not None, obj)
    built = _get(key, _build_synthesis, n, m, p, nw, nq, mg is not None, obj)
    pr = built.params
    pr["A"].value, pr["B"].value, pr["C"].value = A, B, C
    pr["Di"].value, pr["Do"].value = Di, Do
    pr["eps"].value = e
    pr["rate"].value = 0.0 if dr is None else dr
    if nq:
        pr["MMt"].value, pr["N"].value = MMt, N
    if mg is not None:
        pr["kappa_sq"].value = mg * mg
    if a_fixed is not None:
        pr["alpha"].value = a_fixed
    status, elapsed = _solve(built, s, theorem)

    X = _value(built.vars["X"])
    X = 0.5 * (X + X.T)
    W = _value(built.vars["W"]).reshape(m, n)
    alpha_v = a_fixed if a_fixed is not None else float(_value(built.vars["alpha"]))
    beta_v = float(_value(built.vars["beta"])) if nq else None
    try:
        K = np.linalg.solve(X, W.T).T  # K = W X^-1 (X symmetric)
    except np.linalg.LinAlgError:
        raise SynthesisError(f"{theorem}: returned X is singular") from None

    # Numpy re-evaluation of every LMI block at the returned variables.
    r = 0.0 if dr is None else dr
    AXBW = A @ X + B @ W
    s11 = AXBW + AXBW.T + 2 * r * X
    if nq:
        s11 = s11 + beta_v * MMt
        NX = N @ X
        L = np.block(
            [
                [s11, Di, (C @ X).T, NX.T],
                [Di.T, -alpha_v * np.eye(nw), Do.T, np.zeros((nw, nq))],
                [C @ X, Do, -alpha_v * np.eye(p), np.zeros((p, nq))],
                [NX, np.zeros((nq, nw)), np.zeros((nq, p)), -beta_v * np.eye(nq)],
            ]
        )
    else:
        L = np.block(
            [
                [s11, Di, (C @ X).T],
                [Di.T, -alpha_v * np.eye(nw), Do.T],
                [C @ X, Do, -alpha_v * np.eye(p)],
            ]
        )
    eq = theorem.split(", ")[1].split(" ")[0:2]
    blocks: dict[str, tuple[np.ndarray, float]] = {
        "X > 0": (X, 1.0),
        f"{' '.join(eq)} < 0": (L, -1.0),
    }
    if nq:
        blocks["beta > 0"] = (np.array([[beta_v]]), 1.0)
    if mg is not None:
        lam = float(_value(built.vars["lam"]))
        blocks["gain bound: X - lam I >= 0"] = (X - lam * np.eye(n), 1.0)
        blocks["gain bound: [[max_gain^2 lam I, W], [W^T, X]] >= 0"] = (
            np.block([[mg * mg * lam * np.eye(m), W], [W.T, X]]),
            1.0,
        )
    Acl = A + B @ K
    cl_norm = hinf_norm(Acl, Di, C, Do)
    worst, count = None, None
    if nq:
        deltas = [np.zeros((M.shape[1], nq))] + sample_deltas(M.shape[1], nq, n_random=n_delta)
        worst = sampled_delta_hinf(Acl, M, N, Di, C, Do, deltas)
        count = len(deltas)
    cert = build_certificate(
        eigenvalues=np.linalg.eigvals(Acl),
        closed_loop_hinf=cl_norm,
        lmi_blocks=blocks,
        alpha=alpha_v,
        gain_norm=float(np.linalg.norm(K, 2)),
        max_gain=mg,
        sampled_delta_worst_hinf=worst,
        sampled_delta_count=count,
        eigenvalues_without_guidance=(
            None if T is None else np.linalg.eigvals(A_plain + B_plain @ K)
        ),
    )
    if not cert.passed:
        raise SynthesisError(
            f"{theorem}: certificate failed (solver status '{status}'): " + "; ".join(cert.failures)
        )
    return SynthesisResult(
        K=K,
        X=X,
        W=W,
        alpha=alpha_v,
        beta=beta_v,
        theorem=theorem,
        status=status,
        solve_time=elapsed,
        max_gain=mg,
        decay_rate=dr,
        certificate=cert,
        solver=s,
        objective=obj,
        eps=e,
        extras={
            "coordinates": (
                "x = (w, q, theta)"
                if T is None
                else f"e = (w, q, theta - w/U), U = {guidance_surge:g} m/s (guidance_surge)"
            ),
            "guidance_surge": guidance_surge,
        },
    )


def guidance_transform(n: int, surge: float) -> np.ndarray:
    """``T`` with ``e = T x = (w, q, theta - w/U)``: the linearised guidance error (Theorem 1).

    ``theta_D = theta_I tanh(K_z z_E) + atan(w/U)``; its w-dependent part linearises to
    ``w / U``, so the feedback ``u = K e`` closes ``A + B K T`` (module docstring).

    Parameters
    ----------
    n : int
        State dimension (must be 3: w, q, theta).
    surge : float
        Surge speed U [m/s], > 0.

    Returns
    -------
    numpy.ndarray, shape (3, 3)
    """
    if n != 3:
        raise ValueError(f"guidance_surge needs the 3-state (w, q, theta) plant, got n = {n}")
    U = positive_float("guidance_surge", surge)
    return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0 / U, 0.0, 1.0]])


def synthesize_nominal(
    plant: Any,
    *,
    max_gain: float | None = None,
    decay_rate: float | None = None,
    eps: float = DEFAULT_EPS,
    solver: Solver = "CLARABEL",
    objective: Objective = "min_alpha",
    alpha: float | None = None,
    guidance_surge: float | None = None,
) -> SynthesisResult:
    """Nominal-scenario gain: the Theorem-3 LMI (Eq. 21) with ``D_i := B``, ``D_o := 0``.

    Theorem 2 is analysis only (SPEC section 4); the nominal gain bounds the closed-loop
    ``||C (sI - A - B K)^-1 B||_inf < alpha`` (input-disturbance to pitch).

    Parameters
    ----------
    plant : LinearPlant or object with ``A, B, C``
        Design plant of Eq. 12.
    max_gain : float, optional
        Guaranteed bound on ``||K||_2`` (LMI constraint; module docstring).  None: no bound
        (then alpha's minimisation drives ``||K||`` to very large values).
    decay_rate : float, optional
        r >= 0 [1/s]: adds ``2 r X`` to the (1, 1) block, so the closed-loop poles lie left
        of ``-r``.
    eps : float
        Margin of the strict inequalities.
    solver : {"CLARABEL", "SCS"}
        cvxpy solver (Clarabel default; SCS is a first-order fallback, less accurate).
    objective : {"min_alpha", "feasibility"}
        Minimise alpha, or (as the paper did) find any feasible point at the given ``alpha``.
    alpha : float, optional
        Required with ``objective="feasibility"``.
    guidance_surge : float, optional
        U [m/s]: design in the guidance-error coordinates ``e = (w, q, theta - w/U)``
        (module docstring); K is then the gain of ``u = K e``, X and W belong to those
        coordinates, and the certificate is about ``A + B K T`` (plus ``A + B K`` Hurwitz).
        None (default): the paper's LMI on (A, B) as given.

    Returns
    -------
    SynthesisResult
        ``K`` (shape (m, n)), X, W, alpha and a passing certificate.

    Raises
    ------
    SynthesisError
        Solver status not ``optimal`` (infeasible, inaccurate, unbounded) or a failed
        certificate; the message names the theorem and the status.
    ValueError
        Bad shapes, non-finite matrices or options.
    """
    A, B, C = _plant(plant)
    Do = np.zeros((C.shape[0], B.shape[1]))
    return _synthesize(
        THEOREM_3_NOMINAL,
        A,
        B,
        C,
        B,
        Do,
        None,
        None,
        None,
        max_gain=max_gain,
        decay_rate=decay_rate,
        eps=eps,
        solver=solver,
        objective=objective,
        alpha=alpha,
        n_delta=0,
        guidance_surge=guidance_surge,
    )


def synthesize_perturbed(
    plant: Any,
    Di: Any,
    Do: Any,
    *,
    max_gain: float | None = None,
    decay_rate: float | None = None,
    eps: float = DEFAULT_EPS,
    solver: Solver = "CLARABEL",
    objective: Objective = "min_alpha",
    alpha: float | None = None,
    guidance_surge: float | None = None,
) -> SynthesisResult:
    """Theorem 3 (Eq. 21): X > 0, W, alpha with ``K = W X^-1``.

    ``[[(A X + B W)^T + A X + B W, D_i, (C X)^T], [D_i^T, -alpha I, D_o^T],
    [C X, D_o, -alpha I]] < 0`` guarantees ``||C (sI - A - B K)^-1 D_i + D_o||_inf < alpha``
    (Eq. 20) and ``A + B K`` Hurwitz.

    Parameters
    ----------
    plant : LinearPlant or object with ``A (n, n), B (n, m), C (p, n)``
        Design plant.
    Di : array_like, shape (n, nw)
        Input disturbance matrix (e.g. ``DisturbanceModel().Di``).
    Do : array_like, shape (p, nw)
        Output disturbance matrix (e.g. ``DisturbanceModel().Do``; rank-deficient is fine).
    max_gain, decay_rate, eps, solver, objective, alpha, guidance_surge
        As in :func:`synthesize_nominal`.

    Returns
    -------
    SynthesisResult

    Raises
    ------
    SynthesisError
        Status not ``optimal`` or failed certificate (message names theorem and status).
    ValueError
        Bad shapes, non-finite matrices or options.
    """
    A, B, C = _plant(plant)
    n, p = A.shape[0], C.shape[0]
    Di = _matrix("Di", Di, (n, None))
    Do = _matrix("Do", Do, (p, Di.shape[1]))
    return _synthesize(
        THEOREM_3,
        A,
        B,
        C,
        Di,
        Do,
        None,
        None,
        None,
        max_gain=max_gain,
        decay_rate=decay_rate,
        eps=eps,
        solver=solver,
        objective=objective,
        alpha=alpha,
        n_delta=0,
        guidance_surge=guidance_surge,
    )


def synthesize_uncertain(
    plant: Any,
    Di: Any,
    Do: Any,
    M: Any,
    N: Any,
    *,
    max_gain: float | None = None,
    decay_rate: float | None = None,
    eps: float = DEFAULT_EPS,
    solver: Solver = "CLARABEL",
    objective: Objective = "min_alpha",
    alpha: float | None = None,
    n_delta: int = 24,
    guidance_surge: float | None = None,
) -> SynthesisResult:
    """Theorem 4 (Eq. 24): robust gain for ``A + M Delta N``, ``||Delta||_2 <= 1``.

    ``sigma = A X + B W + (A X + B W)^T + beta M M^T`` and the LMI
    ``[[sigma, D_i, (C X)^T, (N X)^T], [D_i^T, -alpha I, D_o^T, 0], [C X, D_o, -alpha I, 0],
    [N X, 0, 0, -beta I]] < 0``.  The last block is ``-beta I`` as Young's inequality and
    the Schur complement give (Appendix C); the paper's Algorithm 3 / Eq. C.5 print
    ``-alpha I`` there (SPEC section 6).  The certificate also checks the bound on the
    ``2^q`` sign vertices of a diagonal Delta and ``n_delta`` random ``||Delta|| <= 1``.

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
    max_gain, decay_rate, eps, solver, objective, alpha, guidance_surge
        As in :func:`synthesize_nominal`.
    n_delta : int
        Number of random Delta in the certificate (besides the vertices and Delta = 0).

    Returns
    -------
    SynthesisResult
        With ``beta`` and ``certificate.sampled_delta_worst_hinf``.

    Raises
    ------
    SynthesisError
        Status not ``optimal`` or failed certificate (message names theorem and status).
    ValueError
        Bad shapes, non-finite matrices or options.
    """
    A, B, C = _plant(plant)
    n, p = A.shape[0], C.shape[0]
    Di = _matrix("Di", Di, (n, None))
    Do = _matrix("Do", Do, (p, Di.shape[1]))
    M = _matrix("M", M, (n, None))
    N = _matrix("N", N, (None, n))
    if N.shape[0] == 0 or M.shape[1] == 0:
        raise ValueError(f"M and N must be non-empty, got shapes {M.shape} and {N.shape}")
    if not isinstance(n_delta, int) or n_delta < 0:
        raise ValueError(f"n_delta must be an integer >= 0, got {n_delta!r}")
    return _synthesize(
        THEOREM_4,
        A,
        B,
        C,
        Di,
        Do,
        M @ M.T,
        M,
        N,
        max_gain=max_gain,
        decay_rate=decay_rate,
        eps=eps,
        solver=solver,
        objective=objective,
        alpha=alpha,
        n_delta=n_delta,
        guidance_surge=guidance_surge,
    )


# ------------------------------------------------------------------ scenario front


def design(
    scenario: str,
    plant: Any,
    *,
    disturbance: Any = None,
    uncertainty: Any = None,
    max_gain: float | None = None,
    decay_rate: float | None = None,
    guidance: bool = True,
    **options: Any,
) -> SynthesisResult:
    """Gain of a paper scenario with the documented defaults (SPEC section 4).

    ``"nominal"`` -> :func:`synthesize_nominal`; ``"perturbed"`` ->
    :func:`synthesize_perturbed` with ``DisturbanceModel()`` (or ``disturbance``) ``.Di``,
    ``.Do``; ``"uncertain"`` -> :func:`synthesize_uncertain` with those and
    ``UncertaintyModel()`` (or ``uncertainty``) ``.M``, ``.N``.  ``max_gain`` and
    ``decay_rate`` default to :data:`SCENARIO_DEFAULTS` (``max_gain = 20``,
    ``decay_rate = 0.1`` 1/s: gains of the paper's size, see the module docstring), and the
    design is made in the guidance-error coordinates at the plant's surge speed
    (``guidance=True``, ``guidance_surge = plant.surge``), so that ``u = K e`` with
    ``e = (w, q, theta - theta_D)`` is certified for the loop the controller closes.
    The cvxpy problems are built once per shape and reused, and the result is
    deterministic.

    Parameters
    ----------
    scenario : {"nominal", "perturbed", "uncertain"}
        Paper scenario.
    plant : LinearPlant
        Design plant (e.g. ``model.linearize(surge=2.0)``).
    disturbance : DisturbanceModel, optional
        Disturbance data (default ``DisturbanceModel()``).
    uncertainty : UncertaintyModel, optional
        Uncertainty data (default ``UncertaintyModel()``).
    max_gain, decay_rate : float, optional
        Override the scenario defaults.
    guidance : bool
        Design in guidance-error coordinates at ``plant.surge`` (default True; False gives
        the paper's LMI on (A, B) as given, whose gains do not track with the guidance).
    **options
        Passed on: ``eps``, ``solver``, ``objective``, ``alpha`` (and ``n_delta``).

    Returns
    -------
    SynthesisResult

    Raises
    ------
    ValueError
        Unknown scenario or bad options.
    SynthesisError
        Infeasible / not optimal / failed certificate.
    """
    from auvcas.disturbance import DisturbanceModel, UncertaintyModel

    if scenario not in SCENARIOS:
        raise ValueError(f"scenario must be one of {list(SCENARIOS)}, got {scenario!r}")
    defaults = SCENARIO_DEFAULTS[scenario]
    mg = defaults["max_gain"] if max_gain is None else max_gain
    dr = defaults["decay_rate"] if decay_rate is None else decay_rate
    if guidance:
        surge = getattr(plant, "surge", None)
        if surge is None:
            raise ValueError("design(guidance=True) needs plant.surge (a LinearPlant)")
        options.setdefault("guidance_surge", surge)
    if scenario == "nominal":
        return synthesize_nominal(plant, max_gain=mg, decay_rate=dr, **options)
    dist = DisturbanceModel() if disturbance is None else disturbance
    if scenario == "perturbed":
        return synthesize_perturbed(plant, dist.Di, dist.Do, max_gain=mg, decay_rate=dr, **options)
    unc = UncertaintyModel() if uncertainty is None else uncertainty
    return synthesize_uncertain(
        plant, dist.Di, dist.Do, unc.M, unc.N, max_gain=mg, decay_rate=dr, **options
    )


def clear_cache() -> None:
    """Forget the built cvxpy problems (the next solve of each shape rebuilds them)."""
    _CACHE.clear()
