"""Checks of LMI results outside the solver: independent H-infinity norm and certificates.

Nothing here trusts cvxpy.  :func:`hinf_norm` computes ``||C (sI - A)^-1 B + D||_inf`` by
the Hamiltonian level-set iteration of Boyd, Balakrishnan (1990) and Bruinsma, Steinbuch
(1990), independently of the LMIs it is used to check (it also handles the rank-deficient
feedthrough ``D_o = (0, W_u, 0)`` that python-control's ``system_norm`` rejects).
:func:`lmi_margin` evaluates the smallest eigenvalue of a symmetric block in numpy, and
:class:`Certificate` collects the evidence that accompanies every gain returned by
:mod:`auvcas.lmi`: LMI margins, closed-loop eigenvalues, ``||K||_2`` and the closed-loop
norm, plus, for Theorem 4, the norm on sampled uncertainties ``Delta``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "Certificate",
    "hinf_norm",
    "lmi_margin",
    "sample_deltas",
    "sampled_delta_hinf",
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


@dataclass(frozen=True)
class Certificate:
    """Evidence for an LMI result, recomputed in numpy at the returned variables.

    Attributes
    ----------
    closed_loop_hinf : float
        Independent H-infinity norm (:func:`hinf_norm`) of the closed loop from the
        disturbance to the output, ``||C (sI - A - B K)^-1 D_i + D_o||_inf`` (Eq. 20); for
        the Theorem-2 analysis the open-loop ``||C (sI - A)^-1 B||_inf`` (Eq. 13).
        ``inf`` when the loop is unstable.
    stable : bool
        All ``eigenvalues`` have negative real part.
    eigenvalues : numpy.ndarray of complex
        Closed-loop eigenvalues of ``A + B K`` (open-loop of A for the analysis) [1/s].
    lmi_margin : float
        Smallest of ``lmi_margins`` (>= 0: every block holds; the problems impose eps > 0).
    lmi_margins : dict of str to float
        Per block: the minimum eigenvalue of the matrix that must be positive
        (semi)definite, e.g. ``"X > 0"`` -> ``min eig X``, ``"Eq. 21 < 0"`` ->
        ``-max eig`` of the Eq. 21 matrix.
    alpha : float
        The bound the result claims (``closed_loop_hinf`` must not exceed it).
    gain_norm : float or None
        ``||K||_2`` (None for the analysis, which has no gain).
    max_gain : float or None
        The requested bound on ``||K||_2`` (None when unconstrained).
    sampled_delta_worst_hinf : float or None
        Theorem 4 only: worst closed-loop norm over the sampled ``Delta``
        (:func:`sample_deltas`), which must not exceed alpha.
    sampled_delta_count : int or None
        How many ``Delta`` were sampled.
    eigenvalues_without_guidance : numpy.ndarray or None
        For a design in guidance-error coordinates (:mod:`auvcas.lmi`): eigenvalues of the
        plain ``A + B K`` (SPEC sign convention), which must also be Hurwitz.
    failures : tuple of str
        Human-readable reasons the certificate failed (empty when it passed).
    """

    closed_loop_hinf: float
    stable: bool
    eigenvalues: np.ndarray
    lmi_margin: float
    lmi_margins: dict[str, float]
    alpha: float
    gain_norm: float | None = None
    max_gain: float | None = None
    sampled_delta_worst_hinf: float | None = None
    sampled_delta_count: int | None = None
    eigenvalues_without_guidance: np.ndarray | None = None
    failures: tuple[str, ...] = field(default=())

    @property
    def passed(self) -> bool:
        """True when every check holds (``failures`` is empty)."""
        return not self.failures

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (SPEC section 10 keys first; eigenvalues as ``[re, im]`` pairs)."""
        return {
            "closed_loop_hinf": self.closed_loop_hinf,
            "stable": self.stable,
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "lmi_margin": self.lmi_margin,
            "lmi_margins": dict(self.lmi_margins),
            "alpha": self.alpha,
            "gain_norm": self.gain_norm,
            "max_gain": self.max_gain,
            "sampled_delta_worst_hinf": self.sampled_delta_worst_hinf,
            "sampled_delta_count": self.sampled_delta_count,
            "eigenvalues_without_guidance": (
                None
                if self.eigenvalues_without_guidance is None
                else [[float(e.real), float(e.imag)] for e in self.eigenvalues_without_guidance]
            ),
            "passed": self.passed,
            "failures": list(self.failures),
        }


def build_certificate(
    *,
    eigenvalues: np.ndarray,
    closed_loop_hinf: float,
    lmi_blocks: dict[str, tuple[np.ndarray, float]],
    alpha: float,
    gain_norm: float | None = None,
    max_gain: float | None = None,
    sampled_delta_worst_hinf: float | None = None,
    sampled_delta_count: int | None = None,
    eigenvalues_without_guidance: np.ndarray | None = None,
) -> Certificate:
    """Assemble a :class:`Certificate` and decide whether it passes.

    Parameters
    ----------
    eigenvalues : numpy.ndarray
        Closed-loop (or open-loop) eigenvalues.
    closed_loop_hinf : float
        Independent norm of the loop.
    lmi_blocks : dict of str to (matrix, sign)
        Each matrix must satisfy ``sign * matrix >= 0`` (sign +1 for ``> 0`` blocks, -1
        for ``< 0`` blocks); its margin is ``min eig(sign * matrix)``.
    alpha, gain_norm, max_gain, sampled_delta_worst_hinf, sampled_delta_count
        As in :class:`Certificate`.
    eigenvalues_without_guidance : numpy.ndarray, optional
        As in :class:`Certificate`; must be Hurwitz when given.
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
    eigenvalues = np.asarray(eigenvalues, dtype=complex)
    stable = bool(np.all(eigenvalues.real < 0.0))
    if not stable:
        failures.append(f"not Hurwitz: max real part {float(np.max(eigenvalues.real)):.6g}")
    if eigenvalues_without_guidance is not None:
        eigenvalues_without_guidance = np.asarray(eigenvalues_without_guidance, dtype=complex)
        worst_re = float(np.max(eigenvalues_without_guidance.real))
        if not worst_re < 0.0:
            failures.append(f"A + B K (without guidance coupling) not Hurwitz: {worst_re:.6g}")
    bound = alpha * (1.0 + HINF_RTOL)
    if not closed_loop_hinf <= bound:
        failures.append(f"H-inf norm {closed_loop_hinf:.9g} exceeds alpha = {alpha:.9g}")
    if gain_norm is not None and max_gain is not None and gain_norm > max_gain * (1 + GAIN_RTOL):
        failures.append(f"||K||_2 = {gain_norm:.6g} exceeds max_gain = {max_gain:.6g}")
    if sampled_delta_worst_hinf is not None and not sampled_delta_worst_hinf <= bound:
        failures.append(
            f"sampled-Delta H-inf norm {sampled_delta_worst_hinf:.9g} exceeds alpha = {alpha:.9g}"
        )
    return Certificate(
        closed_loop_hinf=float(closed_loop_hinf),
        stable=stable,
        eigenvalues=eigenvalues,
        lmi_margin=min(margins.values()) if margins else math.nan,
        lmi_margins=margins,
        alpha=float(alpha),
        gain_norm=None if gain_norm is None else float(gain_norm),
        max_gain=None if max_gain is None else float(max_gain),
        sampled_delta_worst_hinf=(
            None if sampled_delta_worst_hinf is None else float(sampled_delta_worst_hinf)
        ),
        sampled_delta_count=sampled_delta_count,
        eigenvalues_without_guidance=eigenvalues_without_guidance,
        failures=tuple(failures),
    )
