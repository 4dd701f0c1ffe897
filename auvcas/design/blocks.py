"""The block matrices of the paper's LMIs (Eqs. 18, 21, 24), each written once.

Every function takes a ``bmat`` implementation: ``cvxpy.bmat`` when :mod:`auvcas.design.lmi`
builds the optimisation problem (variables and parameters as entries), ``numpy.block``
(the default) when the certificate re-evaluates the LMI at the returned point, and when
:mod:`auvcas.studies.paper_audit` evaluates it at the paper's printed point.  Identity and zero
blocks are numpy constants, which both implementations accept.  Independence of the
re-check does not come from retyping these blocks: it comes from the closed-loop
H-infinity norm and the eigenvalues computed in :mod:`auvcas.design.certificate`.

Shapes: ``A (n, n)``, ``B (n, m)``, ``C_z (p_z, n)``, ``D_zu (p_z, m)``, ``D_i (n, n_w)``,
``D_zw (p_z, n_w)``, ``X (n, n)``, ``W (m, n)``.  The paper's Eq. 21 is ``C_z = C``,
``D_zu = None`` (no effort channel), ``D_zw = D_o``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["Bmat", "eq18", "eq21", "eq24", "gain_bound"]

#: A block-matrix builder: ``numpy.block`` or ``cvxpy.bmat``.
Bmat = Callable[[list[list[Any]]], Any]


def _shape(M: Any) -> tuple[int, int]:
    s = M.shape
    return int(s[0]), int(s[1])


def eq18(A: Any, B: Any, C: Any, P: Any, alpha: Any, *, bmat: Bmat = np.block) -> Any:
    """Theorem 2, Eq. 18 (must be ``< 0``): the bounded-real LMI in ``P``.

    ``[[A^T P + P A, P B, C^T], [B^T P, -alpha I, 0], [C, 0, -alpha I]]``.
    """
    m, p = _shape(B)[1], _shape(C)[0]
    return bmat(
        [
            [A.T @ P + P @ A, P @ B, C.T],
            [B.T @ P, -alpha * np.eye(m), np.zeros((m, p))],
            [C, np.zeros((p, m)), -alpha * np.eye(p)],
        ]
    )


def _performance_rows(Cz: Any, Dzu: Any | None, X: Any, W: Any) -> Any:
    """``C_z X + D_zu W`` (``C X`` in the paper's form, ``D_zu = None``)."""
    return Cz @ X if Dzu is None else Cz @ X + Dzu @ W


def _sigma(A: Any, B: Any, X: Any, W: Any, rate: Any) -> Any:
    S = A @ X + B @ W
    out = S + S.T
    if not (isinstance(rate, float | int) and rate == 0):
        out = out + 2 * rate * X
    return out


def eq21(
    A: Any,
    B: Any,
    Cz: Any,
    Dzu: Any | None,
    Di: Any,
    Dzw: Any,
    X: Any,
    W: Any,
    alpha: Any,
    *,
    rate: Any = 0.0,
    bmat: Bmat = np.block,
) -> Any:
    """Theorem 3, Eq. 21 (must be ``< 0``), optionally with an effort channel and decay rate.

    ``[[sigma, D_i, (C_z X + D_zu W)^T], [D_i^T, -alpha I, D_zw^T],
    [C_z X + D_zu W, D_zw, -alpha I]]`` with ``sigma = A X + B W + (A X + B W)^T + 2 r X``.
    The paper's form is ``C_z = C``, ``D_zu = None``, ``D_zw = D_o``, ``r = 0``.
    """
    nw, pz = _shape(Di)[1], _shape(Cz)[0]
    Z = _performance_rows(Cz, Dzu, X, W)
    return bmat(
        [
            [_sigma(A, B, X, W, rate), Di, Z.T],
            [Di.T, -alpha * np.eye(nw), Dzw.T],
            [Z, Dzw, -alpha * np.eye(pz)],
        ]
    )


def eq24(
    A: Any,
    B: Any,
    Cz: Any,
    Dzu: Any | None,
    Di: Any,
    Dzw: Any,
    MMt: Any,
    N: Any,
    X: Any,
    W: Any,
    alpha: Any,
    beta: Any,
    *,
    last: Any = None,
    rate: Any = 0.0,
    bmat: Bmat = np.block,
) -> Any:
    """Theorem 4, Eq. 24 (must be ``< 0``).

    ``[[sigma + beta M M^T, D_i, Z^T, (N X)^T], [D_i^T, -alpha I, D_zw^T, 0],
    [Z, D_zw, -alpha I, 0], [N X, 0, 0, -last I]]`` with ``Z = C_z X + D_zu W``.
    ``last`` defaults to ``beta`` (Eq. 24; Young's inequality + Schur complement,
    Appendix C); pass ``alpha`` for the paper's Algorithm 3 / Eq. C.5 reading.
    """
    nw, pz, q = _shape(Di)[1], _shape(Cz)[0], _shape(N)[0]
    Z = _performance_rows(Cz, Dzu, X, W)
    NX = N @ X
    tail = beta if last is None else last
    return bmat(
        [
            [_sigma(A, B, X, W, rate) + beta * MMt, Di, Z.T, NX.T],
            [Di.T, -alpha * np.eye(nw), Dzw.T, np.zeros((nw, q))],
            [Z, Dzw, -alpha * np.eye(pz), np.zeros((pz, q))],
            [NX, np.zeros((q, nw)), np.zeros((q, pz)), -tail * np.eye(q)],
        ]
    )


def gain_bound(W: Any, X: Any, lam: Any, kappa_sq: Any, *, bmat: Bmat = np.block) -> Any:
    """Gain-bound LMI (must be ``>= 0``, together with ``X - lam I >= 0``).

    ``[[kappa^2 lam I, W], [W^T, X]] >= 0`` and ``X >= lam I`` give
    ``K K^T = W X^-2 W^T <= W X^-1 W^T / lam <= kappa^2 I``, i.e. ``||K||_2 <= kappa``.
    """
    m = _shape(W)[0]
    return bmat([[kappa_sq * lam * np.eye(m), W], [W.T, X]])
