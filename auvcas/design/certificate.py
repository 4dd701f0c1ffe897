"""Checks of LMI results outside the solver: independent H-infinity norm and certificates.

Nothing here trusts cvxpy.  :func:`hinf_norm` computes ``||C (sI - A)^-1 B + D||_inf`` by
the Hamiltonian level-set iteration of Boyd, Balakrishnan (1990) and Bruinsma, Steinbuch
(1990), independently of the LMIs it is used to check (it also handles the rank-deficient
feedthrough ``D_o = (0, W_u, 0)`` that python-control's ``system_norm`` rejects).
:func:`lmi_margin` evaluates the smallest eigenvalue of a symmetric block in numpy, and
:class:`Certificate` collects the evidence that accompanies every gain returned by
:mod:`auvcas.design.lmi`: LMI margins, closed-loop eigenvalues, ``||K||_2`` and the closed-loop
norm, plus, for Theorem 4, the norm on sampled uncertainties ``Delta``.  A certificate
names the system it certifies (:class:`ClosedLoopSystem`: ``A_cl, B_w, C_z, D_zw`` in the
plant's own coordinates x) and reports every gain on both loops, ``A + B K`` and, for a gain
applied to ``e = T x``, ``A + B K T`` (:class:`LoopCheck`); each must be Hurwitz.  It also
runs a PBH stabilisability test (:func:`uncontrollable_modes`) and refuses a gain that does
nothing (``B K = 0``) unless the open loop already meets the bound.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "Certificate",
    "ClosedLoopSystem",
    "LoopCheck",
    "closed_loop_system",
    "hinf_norm",
    "lmi_margin",
    "sample_deltas",
    "sampled_delta_hinf",
    "uncontrollable_modes",
]

#: Relative tolerance of the certificate test ``closed_loop_hinf <= alpha (1 + HINF_RTOL)``:
#: the norm itself is computed to ~1e-10 relative, the rest covers rounding in A + B K.
HINF_RTOL = 1e-6
#: Relative tolerance of ``||K||_2 <= max_gain (1 + GAIN_RTOL)`` (solver feasibility ~1e-8).
GAIN_RTOL = 1e-6
#: An LMI block "holds" when its margin (min eigenvalue of the matrix that must be >= 0)
#: is >= -LMI_ATOL * max(1, scale of the block); the margins imposed in the problems are
#: eps = 1e-7 or larger, so a returned point normally has a strictly positive margin.
LMI_ATOL = 1e-9


def _as_matrix(name: str, value: Any, rows: int | None = None, cols: int | None = None):
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real matrix, got {value!r}") from None
    if arr.ndim == 1:
        arr = arr.reshape(1, -1) if rows == 1 else arr.reshape(-1, 1)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D matrix, got shape {arr.shape}")
    if rows is not None and arr.shape[0] != rows:
        raise ValueError(f"{name} must have {rows} rows, got shape {arr.shape}")
    if cols is not None and arr.shape[1] != cols:
        raise ValueError(f"{name} must have {cols} columns, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def _sigma_max(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, w: Any) -> float:
    """Largest singular value of ``G(jw) = C (jw I - A)^-1 B + D``, maximised over ``w``."""
    w = np.atleast_1d(np.asarray(w, dtype=float))
    n = A.shape[0]
    M = 1j * w[:, None, None] * np.eye(n) - A  # batched over the frequencies
    G = C @ np.linalg.solve(M, np.broadcast_to(B, (w.size, *B.shape))) + D
    return float(np.max(np.linalg.svd(G, compute_uv=False)))


def hinf_norm(
    A: Any, B: Any, C: Any, D: Any = None, *, rtol: float = 1e-10, max_iter: int = 100
) -> float:
    """H-infinity norm of ``G(s) = C (sI - A)^-1 B + D`` by Hamiltonian level sets.

    The iteration of Boyd-Balakrishnan / Bruinsma-Steinbuch: for a level ``g`` above the
    current lower bound, the imaginary-axis eigenvalues ``j w`` of the Hamiltonian

    ``H(g) = [[A + B R^-1 D^T C, B R^-1 B^T], [-C^T (I + D R^-1 D^T) C, -(A + B R^-1 D^T C)^T]]``,
    ``R = g^2 I - D^T D`` (positive definite for ``g > sigma_max(D)``, whatever the rank of D),

    are the frequencies where a singular value of ``G(jw)`` equals ``g``; the largest
    singular value at the midpoints between them becomes the next lower bound.  The
    iteration stops when the level ``(1 + 2 rtol)`` times the lower bound has no crossing.
    Every lower bound is an actual evaluation of ``G``, so spurious near-axis eigenvalues can
    only cost an extra evaluation, never an overestimate.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    B : array_like, shape (n, m)
        Input matrix (several columns allowed).
    C : array_like, shape (p, n)
        Output matrix.
    D : array_like, shape (p, m), optional
        Feedthrough; zeros when omitted.  Zero or rank-deficient D is fine.
    rtol : float
        Relative accuracy of the result (default 1e-10).
    max_iter : int
        Iteration cap (the iteration converges quadratically; a handful is typical).

    Returns
    -------
    float
        ``sup_w sigma_max(G(jw))`` (same units as G), or ``math.inf`` when A is not
        Hurwitz (an eigenvalue with real part >= 0: the norm of the stable system is
        undefined / infinite).

    Raises
    ------
    ValueError
        If a matrix is not finite or the shapes do not agree (the message names it).

    Examples
    --------
    >>> round(hinf_norm([[-2.0]], [[1.0]], [[1.0]]), 6)  # 1/(s+2): 1/2 at w = 0 (bisection tol)
    0.5
    """
    A = _as_matrix("A", A)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    B = _as_matrix("B", B, rows=n)
    C = _as_matrix("C", C, cols=n)
    m, p = B.shape[1], C.shape[0]
    D = np.zeros((p, m)) if D is None else _as_matrix("D", D, rows=p, cols=m)
    if not (isinstance(rtol, float | int) and 0 < rtol < 1):
        raise ValueError(f"rtol must be in (0, 1), got {rtol!r}")

    d_norm = float(np.linalg.norm(D, 2)) if D.size else 0.0
    if n == 0:
        return d_norm
    poles = np.linalg.eigvals(A)
    if np.any(poles.real >= 0.0):
        return math.inf
    if not np.any(B) or not np.any(C):
        return d_norm

    # Initial lower bound: D (w = inf), w = 0 and the frequencies of the poles.
    cands = [0.0] + [float(abs(lam)) for lam in poles] + [float(abs(lam.imag)) for lam in poles]
    lower = max(d_norm, _sigma_max(A, B, C, D, cands))
    if lower == 0.0:
        return 0.0
    for _ in range(max_iter):
        g = (1.0 + 2.0 * rtol) * lower
        R = g * g * np.eye(m) - D.T @ D
        Rinv_DtC = np.linalg.solve(R, D.T @ C)
        Rinv_Bt = np.linalg.solve(R, B.T)
        Ah = A + B @ Rinv_DtC
        H = np.block(
            [
                [Ah, B @ Rinv_Bt],
                [-C.T @ (np.eye(p) + D @ np.linalg.solve(R, D.T)) @ C, -Ah.T],
            ]
        )
        eig = np.linalg.eigvals(H)
        scale = max(1.0, float(np.linalg.norm(H, 1)))
        on_axis = np.abs(eig.real) <= 1e-8 * scale * (1.0 + np.abs(eig))
        w = np.sort(np.abs(eig[on_axis].imag))
        if w.size == 0:
            break
        test = np.concatenate([w, 0.5 * (w[1:] + w[:-1])]) if w.size > 1 else w
        new = _sigma_max(A, B, C, D, test)
        if new <= g:  # crossings are spurious or within the tolerance band
            break
        lower = new
    return (1.0 + rtol) * lower


def lmi_margin(L: np.ndarray) -> float:
    """Smallest eigenvalue of the symmetric part of ``L`` (>= 0 means ``L >= 0`` holds)."""
    L = np.asarray(L, dtype=float)
    return float(np.linalg.eigvalsh(0.5 * (L + L.T))[0])


def sample_deltas(rows: int, cols: int, n_random: int = 24, seed: int = 0) -> list[np.ndarray]:
    """Uncertainties ``Delta`` (``rows x cols``, ``||Delta||_2 <= 1``) for a Theorem-4 check.

    Returns the ``2**min(rows, cols)`` sign vertices of a diagonal Delta
    (``diag(+-1, ..., +-1)``), then ``n_random`` dense random matrices from a seeded
    generator (even ones scaled onto ``||Delta||_2 = 1``, the boundary where the worst case
    lives, odd ones strictly inside).  Deterministic for a given seed.
    """
    rng = np.random.default_rng(seed)
    k = min(rows, cols)
    out = []
    for code in range(2**k):
        V = np.zeros((rows, cols))
        V[np.arange(k), np.arange(k)] = [1.0 if (code >> i) & 1 else -1.0 for i in range(k)]
        out.append(V)
    for j in range(n_random):
        G = rng.standard_normal((rows, cols))
        G /= np.linalg.norm(G, 2)
        out.append(G if j % 2 == 0 else G * rng.uniform(0.2, 1.0))
    return out


def sampled_delta_hinf(
    Acl: np.ndarray,
    M: np.ndarray,
    N: np.ndarray,
    Di: np.ndarray,
    C: np.ndarray,
    Do: np.ndarray,
    deltas: list[np.ndarray],
) -> float:
    """Worst ``||C (sI - Acl - M Delta N)^-1 Di + Do||_inf`` over the given ``deltas``.

    ``math.inf`` as soon as one perturbed closed loop is not Hurwitz.
    """
    worst = 0.0
    for Delta in deltas:
        worst = max(worst, hinf_norm(Acl + M @ Delta @ N, Di, C, Do))
        if math.isinf(worst):
            break
    return worst


def uncontrollable_modes(
    A: np.ndarray, B: np.ndarray, *, min_real: float = 0.0, rtol: float = 1e-9
) -> np.ndarray:
    """Eigenvalues ``lambda`` of A with ``Re lambda >= min_real`` not reachable from B (PBH).

    A mode is unreachable when ``[A - lambda I, B]`` loses rank, judged by its smallest
    singular value ``<= rtol * max(1, ||[A, B]||_2)``.  ``(A, B)`` is stabilisable iff the
    result for ``min_real = 0`` is empty; a decay rate ``r`` needs it empty for
    ``min_real = -r``.  With ``B = 0`` every mode is returned.

    Examples
    --------
    >>> uncontrollable_modes(np.diag([1.0, -1.0]), np.array([[0.0], [1.0]])).real.tolist()
    [1.0]
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(np.hstack([A, B]), 2)))
    out = []
    for lam in np.linalg.eigvals(A):
        if lam.real < min_real:
            continue
        M = np.hstack([A - lam * np.eye(n), B.astype(complex)])
        if np.linalg.svd(M, compute_uv=False)[-1] <= rtol * scale:
            out.append(lam)
    return np.array(out, dtype=complex)


@dataclass(frozen=True)
class ClosedLoopSystem:
    """The system a certificate is about: ``x' = A_cl x + B_w w``, ``z = C_z x + D_zw w``.

    In the plant's coordinates ``x = (w, q, theta)``.  For a state-feedback gain applied as
    ``u = K T x`` with effort weight ``rho``: ``A_cl = A + B K T``, ``B_w = D_i``,
    ``C_z = [C; rho K T]``, ``D_zw = [D_o; 0]`` (without the effort rows when ``rho = 0``).

    Attributes
    ----------
    A_cl : numpy.ndarray, shape (n, n)
        Closed-loop state matrix [1/s].
    B_w : numpy.ndarray, shape (n, n_w)
        Disturbance input matrix.
    C_z : numpy.ndarray, shape (p_z, n)
        Performance output matrix.
    D_zw : numpy.ndarray, shape (p_z, n_w)
        Disturbance feedthrough.
    loop : str
        Its name, ``"A + B K"``, ``"A + B K T"`` or ``"A"`` (open loop, Theorem 2).
    """

    A_cl: np.ndarray
    B_w: np.ndarray
    C_z: np.ndarray
    D_zw: np.ndarray
    loop: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict ``{A_cl, B_w, C_z, D_zw, loop}``."""
        return {
            "A_cl": self.A_cl,
            "B_w": self.B_w,
            "C_z": self.C_z,
            "D_zw": self.D_zw,
            "loop": self.loop,
        }


def closed_loop_system(
    A: Any,
    B: Any,
    C: Any,
    K: Any,
    Di: Any,
    Do: Any,
    *,
    T: Any = None,
    effort_weight: float = 0.0,
) -> ClosedLoopSystem:
    """The closed loop of ``u = K T x`` (``T = I`` when None) as a :class:`ClosedLoopSystem`.

    Parameters
    ----------
    A, B, C : array_like
        Plant (Eq. 12), shapes (n, n), (n, m), (p, n).
    K : array_like, shape (m, n)
        Gain [rad per state unit].
    Di, Do : array_like
        Disturbance matrices (Eq. 19), shapes (n, n_w), (p, n_w).
    T : array_like, shape (n, n), optional
        Coordinates the gain acts in (``e = T x``); None: ``u = K x``.
    effort_weight : float
        rho >= 0 of the performance output ``z = [C x; rho u]`` (0: ``z = C x``, Eq. 20).
    """
    A, B, C = (np.asarray(M, dtype=float) for M in (A, B, C))
    K = np.atleast_2d(np.asarray(K, dtype=float))
    Di, Do = np.asarray(Di, dtype=float), np.asarray(Do, dtype=float)
    KT = K if T is None else K @ np.asarray(T, dtype=float)
    Cz, Dzw = C, Do
    if effort_weight:
        Cz = np.vstack([C, effort_weight * KT])
        Dzw = np.vstack([Do, np.zeros((K.shape[0], Di.shape[1]))])
    return ClosedLoopSystem(
        A_cl=A + B @ KT, B_w=Di, C_z=Cz, D_zw=Dzw, loop="A + B K" if T is None else "A + B K T"
    )


@dataclass(frozen=True)
class LoopCheck:
    """Eigenvalues and H-infinity norm of one closed loop of a gain.

    Attributes
    ----------
    name : str
        ``"A + B K"`` (sign convention ``u = K x``) or ``"A + B K T"`` (the gain
        applied to ``e = T x``, the loop the guidance controller closes).
    eigenvalues : numpy.ndarray of complex
        Eigenvalues of that matrix [1/s].
    hinf : float
        ``||C_z (sI - A_cl)^-1 B_w + D_zw||_inf`` of that loop (``inf`` when not Hurwitz).
    """

    name: str
    eigenvalues: np.ndarray
    hinf: float

    @property
    def max_real_part(self) -> float:
        """Largest real part of the eigenvalues [1/s]."""
        return float(np.max(self.eigenvalues.real))

    @property
    def hurwitz(self) -> bool:
        """All eigenvalues in the open left half-plane."""
        return self.max_real_part < 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (eigenvalues as ``[re, im]`` pairs)."""
        return {
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "max_real_part": self.max_real_part,
            "hurwitz": self.hurwitz,
            "hinf": self.hinf,
        }


def _loop_check(sys_: ClosedLoopSystem) -> LoopCheck:
    return LoopCheck(
        name=sys_.loop,
        eigenvalues=np.linalg.eigvals(sys_.A_cl).astype(complex),
        hinf=hinf_norm(sys_.A_cl, sys_.B_w, sys_.C_z, sys_.D_zw),
    )


#: JSON key of a loop name.
LOOP_KEYS = {
    "A + B K": "A_plus_BK",
    "A + B K T": "A_plus_BKT",
    "A": "A",
    "running loop (w, q, theta, z)": "running_loop",
}


@dataclass(frozen=True)
class Certificate:
    """Evidence for an LMI result, recomputed in numpy at the returned variables.

    Attributes
    ----------
    system : ClosedLoopSystem
        The system the LMI certifies (``||.||_inf <= alpha``), in x-coordinates; its
        ``loop`` names it (``"A + B K T"`` for a design in guidance-error coordinates,
        ``"A + B K"`` for the paper's LMI on (A, B), ``"A"`` for the Theorem-2 analysis).
    closed_loop_hinf : float
        Independent H-infinity norm (:func:`hinf_norm`) of ``system``:
        ``||C_z (sI - A_cl)^-1 B_w + D_zw||_inf`` (Eq. 20 with the performance output).
        ``inf`` when ``A_cl`` is not Hurwitz.  Must not exceed alpha.
    hinf_dynamic : float
        ``||C_z (sI - A_cl)^-1 B_w||_inf``: the part of the norm the feedback shapes (no
        feedthrough).
    feedthrough_norm : float
        ``||D_zw||_2``: a lower bound of ``closed_loop_hinf`` (its value at w -> inf) that no
        gain can change.
    stable : bool
        Every loop in ``loops`` (and ``system``) is Hurwitz.
    eigenvalues : numpy.ndarray of complex
        Eigenvalues of ``system.A_cl`` (the loop named ``system.loop``) [1/s].
    loops : dict of str to LoopCheck
        Every loop of the gain: ``"A + B K"`` always, ``"A + B K T"`` when the gain acts in
        coordinates ``e = T x``; all must be Hurwitz.  Empty for the analysis.
    lmi_margin : float
        Smallest of ``lmi_margins`` (>= 0: every block holds; the problems impose eps > 0).
    lmi_margins : dict of str to float
        Per block: the minimum eigenvalue of the matrix that must be positive
        (semi)definite, e.g. ``"X > 0"`` -> ``min eig X``, ``"Eq. 21 < 0"`` ->
        ``-max eig`` of the Eq. 21 matrix.
    alpha : float
        The bound the result claims.
    gain_norm : float or None
        ``||K||_2`` (None for the analysis, which has no gain).
    max_gain : float or None
        The requested bound on ``||K||_2`` (None when unconstrained).
    sampled_delta_worst_hinf : float or None
        Theorem 4 only: worst norm of ``system`` with ``A_cl + M Delta N`` over the sampled
        ``Delta`` (:func:`sample_deltas`), which must not exceed alpha.
    sampled_delta_count : int or None
        How many ``Delta`` were sampled.
    stabilisable : bool or None
        PBH test of the design plant (None for the analysis).
    failures : tuple of str
        Human-readable reasons the certificate failed (empty when it passed).
    """

    system: ClosedLoopSystem
    closed_loop_hinf: float
    hinf_dynamic: float
    feedthrough_norm: float
    stable: bool
    eigenvalues: np.ndarray
    loops: dict[str, LoopCheck]
    lmi_margin: float
    lmi_margins: dict[str, float]
    alpha: float
    gain_norm: float | None = None
    max_gain: float | None = None
    sampled_delta_worst_hinf: float | None = None
    sampled_delta_count: int | None = None
    stabilisable: bool | None = None
    failures: tuple[str, ...] = field(default=())

    @property
    def passed(self) -> bool:
        """True when every check holds (``failures`` is empty)."""
        return not self.failures

    @property
    def loop(self) -> str:
        """Name of the certified loop (``system.loop``)."""
        return self.system.loop

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (docs/paper-reading.md keys first; eigenvalues as ``[re, im]`` pairs).

        ``closed_loop_hinf`` and ``eigenvalues`` are those of ``loop`` (= ``system.loop``);
        ``loops`` holds both ``A_plus_BK`` and (when applicable) ``A_plus_BKT``.
        """
        return {
            "closed_loop_hinf": self.closed_loop_hinf,
            "stable": self.stable,
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "lmi_margin": self.lmi_margin,
            "loop": self.loop,
            "hinf_dynamic": self.hinf_dynamic,
            "feedthrough_norm": self.feedthrough_norm,
            "loops": {LOOP_KEYS.get(k, k): v.to_dict() for k, v in self.loops.items()},
            "lmi_margins": dict(self.lmi_margins),
            "alpha": self.alpha,
            "gain_norm": self.gain_norm,
            "max_gain": self.max_gain,
            "sampled_delta_worst_hinf": self.sampled_delta_worst_hinf,
            "sampled_delta_count": self.sampled_delta_count,
            "stabilisable": self.stabilisable,
            "passed": self.passed,
            "failures": list(self.failures),
        }


#: A gain "does nothing" when ``||B K T||_2 <= ZERO_GAIN_RTOL * max(1, ||A||_2)``.
ZERO_GAIN_RTOL = 1e-9


def build_certificate(
    *,
    system: ClosedLoopSystem,
    lmi_blocks: dict[str, tuple[np.ndarray, float]],
    alpha: float,
    loops: Sequence[ClosedLoopSystem] = (),
    gain_norm: float | None = None,
    max_gain: float | None = None,
    deltas: tuple[np.ndarray, np.ndarray, list[np.ndarray]] | None = None,
    plant: tuple[np.ndarray, np.ndarray] | None = None,
    decay_rate: float = 0.0,
) -> Certificate:
    """Compute the evidence for ``system`` and decide whether it passes.

    Parameters
    ----------
    system : ClosedLoopSystem
        The system whose norm alpha bounds.
    lmi_blocks : dict of str to (matrix, sign)
        Each matrix must satisfy ``sign * matrix >= 0`` (sign +1 for ``> 0`` blocks, -1
        for ``< 0`` blocks); its margin is ``min eig(sign * matrix)``.
    alpha : float
        Claimed bound.
    loops : sequence of ClosedLoopSystem
        Every loop of the gain (``A + B K``, ``A + B K T``); each must be Hurwitz.
    gain_norm, max_gain : float, optional
        ``||K||_2`` and its requested bound.
    deltas : (M, N, list of Delta), optional
        Theorem 4: the bound must hold for ``A_cl + M Delta N`` on each sampled Delta.
    plant : (A, B), optional
        Design plant for the PBH test (stabilisable at ``decay_rate``) and the zero-gain
        rule: a gain with ``B K T = 0`` is refused unless the open loop meets the bound.
    decay_rate : float
        r >= 0 [1/s] for the PBH test (modes with ``Re >= -r`` must be reachable).
    """
    margins: dict[str, float] = {}
    failures: list[str] = []
    for name, (L, sign) in lmi_blocks.items():
        L = sign * np.asarray(L, dtype=float)
        margin = lmi_margin(L)
        margins[name] = margin
        scale = max(1.0, float(np.max(np.abs(L))))
        if margin < -LMI_ATOL * scale:
            failures.append(f"LMI block {name} violated: min eigenvalue {margin:.3e}")
    eigenvalues = np.linalg.eigvals(system.A_cl).astype(complex)
    cl = hinf_norm(system.A_cl, system.B_w, system.C_z, system.D_zw)
    dyn = hinf_norm(system.A_cl, system.B_w, system.C_z)
    d_norm = float(np.linalg.norm(system.D_zw, 2)) if system.D_zw.size else 0.0
    stable = bool(np.all(eigenvalues.real < 0.0))
    if not stable:
        failures.append(
            f"{system.loop} not Hurwitz: max real part {float(np.max(eigenvalues.real)):.6g}"
        )
    checks: dict[str, LoopCheck] = {}
    for lp in loops:
        chk = _loop_check(lp)
        checks[lp.loop] = chk
        if not chk.hurwitz and lp.loop != system.loop:
            stable = False
            failures.append(f"{lp.loop} not Hurwitz: max real part {chk.max_real_part:.6g}")
    bound = alpha * (1.0 + HINF_RTOL)
    if not cl <= bound:
        failures.append(f"H-inf norm {cl:.9g} of {system.loop} exceeds alpha = {alpha:.9g}")
    if gain_norm is not None and max_gain is not None and gain_norm > max_gain * (1 + GAIN_RTOL):
        failures.append(f"||K||_2 = {gain_norm:.6g} exceeds max_gain = {max_gain:.6g}")
    worst, count = None, None
    if deltas is not None:
        M, N, ds = deltas
        worst = sampled_delta_hinf(system.A_cl, M, N, system.B_w, system.C_z, system.D_zw, ds)
        count = len(ds)
        if not worst <= bound:
            failures.append(f"sampled-Delta H-inf norm {worst:.9g} exceeds alpha = {alpha:.9g}")
    stabilisable = None
    if plant is not None:
        A, B = plant
        bad = uncontrollable_modes(A, B, min_real=-decay_rate)
        stabilisable = bad.size == 0
        if not stabilisable:
            at = f" at decay rate {decay_rate:g} 1/s" if decay_rate else ""
            failures.append(
                f"(A, B) not stabilisable{at} (PBH): modes {np.round(bad, 6).tolist()} "
                "unreachable from B"
            )
        scale = max(1.0, float(np.linalg.norm(A, 2)))
        if float(np.linalg.norm(system.A_cl - A, 2)) <= ZERO_GAIN_RTOL * scale:
            ol = hinf_norm(A, system.B_w, system.C_z, system.D_zw)
            if not ol <= bound:
                failures.append(
                    f"the gain does nothing (B K = 0) and the open loop misses the bound "
                    f"(H-inf {ol:.6g} > alpha = {alpha:.6g})"
                )
    return Certificate(
        system=system,
        closed_loop_hinf=float(cl),
        hinf_dynamic=float(dyn),
        feedthrough_norm=d_norm,
        stable=stable,
        eigenvalues=eigenvalues,
        loops=checks,
        lmi_margin=min(margins.values()) if margins else math.nan,
        lmi_margins=margins,
        alpha=float(alpha),
        gain_norm=None if gain_norm is None else float(gain_norm),
        max_gain=None if max_gain is None else float(max_gain),
        sampled_delta_worst_hinf=None if worst is None else float(worst),
        sampled_delta_count=count,
        stabilisable=stabilisable,
        failures=tuple(failures),
    )
