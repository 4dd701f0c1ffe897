"""Audit of the paper's printed LMI results (alpha, X, W, K of Cases 1-3; docs/paper-reading.md).

:func:`audit_paper_results` takes the numbers as printed (``paper_values.json``) and the
printed A, B, C and reports, with numbers: is alpha > 0, is X positive definite (its
eigenvalues), does ``K = W X^-1`` hold, are ``A + B K`` and ``A - B K`` Hurwitz, what is the
closed-loop H-infinity norm of the printed gain, and does the printed point satisfy its LMI.
The paper prints no g1, g2, eps, W_u, so Cases 2 and 3 use our default
:class:`~auvcas.model.disturbance.DisturbanceModel` (said in the findings).  Case 1 prints an "X"
although Eq. 18 is an LMI in P: both readings ``P = X`` and ``P = X^-1`` are checked, and so is
the Theorem-3 form with ``D_i = B, D_o = 0`` (how we synthesise the nominal gain).  Case 3
is checked with both the ``-beta I`` last block of Eq. 24 and the ``-alpha I`` of
Algorithm 3 / Eq. C.5, and the discrepancy is reported.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvcas.core.names import SCENARIO_NAMES
from auvcas.core.paper import load_paper_values, paper_plant_matrices
from auvcas.design import blocks as lmi_blocks
from auvcas.design.certificate import hinf_norm
from auvcas.model.disturbance import DisturbanceModel, UncertaintyModel

__all__ = ["CaseAudit", "LMICheck", "PaperAudit", "audit_paper_results", "format_values"]

#: ``K = W X^-1`` "holds to the printed digits" when the relative error is below this: X and
#: W are printed to 4 decimals, which perturbs W X^-1 by ~cond(X) * 1e-4 / ||X||.
K_REL_TOL = 1e-2


@dataclass(frozen=True)
class LMICheck:
    """One LMI evaluated at the printed point.

    Attributes
    ----------
    name : str
        Which LMI and which reading (e.g. ``"Eq. 18 with P = X"``).
    max_eigenvalue : float
        Largest eigenvalue of the (symmetrised) LMI matrix; the LMI ``< 0`` holds iff it is
        negative.
    satisfied : bool
        ``max_eigenvalue < 0``.
    note : str
        Assumptions (e.g. which D_i, D_o were used).
    """

    name: str
    max_eigenvalue: float
    satisfied: bool
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "name": self.name,
            "max_eigenvalue": self.max_eigenvalue,
            "satisfied": self.satisfied,
            "note": self.note,
        }


@dataclass(frozen=True)
class CaseAudit:
    """Checks of one printed case.

    Attributes
    ----------
    case : str
        ``"nominal"``, ``"perturbed"`` or ``"uncertain"`` (paper Cases 1-3).
    equation : str
        The paper equation the case claims to solve.
    alpha : float
        Printed alpha.
    alpha_positive : bool
        ``alpha > 0`` (required by Theorems 2-4).
    X_eigenvalues : numpy.ndarray
        Eigenvalues of the printed X (ascending).
    X_positive_definite : bool
        All of them > 0.
    K_printed : numpy.ndarray, shape (1, 3)
        Printed K.
    K_from_W_X : numpy.ndarray, shape (1, 3)
        ``W X^-1`` from the printed W and X.
    K_rel_error : float
        ``||K_printed - W X^-1|| / ||K_printed||``.
    K_consistent : bool
        ``K_rel_error <= K_REL_TOL``.
    eig_A_plus_BK, eig_A_minus_BK : numpy.ndarray
        Eigenvalues of ``A + B K`` (the sign convention ``u = K x``) and ``A - B K``.
    A_plus_BK_hurwitz, A_minus_BK_hurwitz : bool
        Whether they are all in the open left half-plane.
    closed_loop_hinf : float
        ``||C (sI - A - B K)^-1 D_i + D_o||_inf`` of the printed K (``inf`` if unstable),
        with the D_i, D_o of the case's LMI (``B, 0`` for Case 1; our defaults otherwise).
    lmi_checks : list of LMICheck
        The LMIs evaluated at the printed point.
    gain_norm : float
        ``||K_printed||_2``.
    """

    case: str
    equation: str
    alpha: float
    alpha_positive: bool
    X_eigenvalues: np.ndarray
    X_positive_definite: bool
    K_printed: np.ndarray
    K_from_W_X: np.ndarray
    K_rel_error: float
    K_consistent: bool
    eig_A_plus_BK: np.ndarray
    eig_A_minus_BK: np.ndarray
    A_plus_BK_hurwitz: bool
    A_minus_BK_hurwitz: bool
    closed_loop_hinf: float
    gain_norm: float
    lmi_checks: list[LMICheck] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (complex eigenvalues as ``[re, im]`` pairs)."""

        def pairs(ev: np.ndarray) -> list[list[float]]:
            return [[float(e.real), float(e.imag)] for e in np.asarray(ev, dtype=complex)]

        return {
            "case": self.case,
            "equation": self.equation,
            "alpha": self.alpha,
            "alpha_positive": self.alpha_positive,
            "X_eigenvalues": self.X_eigenvalues,
            "X_positive_definite": self.X_positive_definite,
            "K_printed": self.K_printed,
            "K_from_W_X": self.K_from_W_X,
            "K_rel_error": self.K_rel_error,
            "K_consistent": self.K_consistent,
            "eig_A_plus_BK": pairs(self.eig_A_plus_BK),
            "eig_A_minus_BK": pairs(self.eig_A_minus_BK),
            "A_plus_BK_hurwitz": self.A_plus_BK_hurwitz,
            "A_minus_BK_hurwitz": self.A_minus_BK_hurwitz,
            "closed_loop_hinf": self.closed_loop_hinf,
            "gain_norm": self.gain_norm,
            "lmi_checks": [c.to_dict() for c in self.lmi_checks],
        }


@dataclass(frozen=True)
class PaperAudit:
    """The audit of all three printed cases.

    Attributes
    ----------
    cases : dict of str to CaseAudit
        Keyed ``"nominal"``, ``"perturbed"``, ``"uncertain"``.
    findings : list of str
        Human-readable sentences with numbers, one per problem found (and one per
        assumption that matters).
    """

    cases: dict[str, CaseAudit]
    findings: list[str]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``cases`` and ``findings``."""
        return {
            "cases": {k: v.to_dict() for k, v in self.cases.items()},
            "findings": list(self.findings),
        }


def _max_eig(L: np.ndarray) -> float:
    return float(np.linalg.eigvalsh(0.5 * (L + L.T))[-1])


def format_values(values: Any, digits: int = 4) -> str:
    """``(a, b+cj, ...)``: real or complex numbers (eigenvalues, gains) for report sentences.

    An imaginary part below 1e-12 in magnitude is dropped; ``digits`` significant digits.
    """
    parts = []
    for v in np.asarray(values).ravel():
        v = complex(v)
        re_ = f"{v.real:.{digits}g}"
        parts.append(re_ if abs(v.imag) < 1e-12 else f"{re_}{v.imag:+.{digits}g}j")
    return "(" + ", ".join(parts) + ")"


def audit_paper_results(disturbance: DisturbanceModel | None = None) -> PaperAudit:
    """Check the paper's printed alpha, X, W, K of Cases 1-3 (docs/paper-reading.md).

    Parameters
    ----------
    disturbance : DisturbanceModel, optional
        D_i, D_o for the Eq. 21 / Eq. 24 checks of Cases 2-3 (default
        ``DisturbanceModel()``: the paper prints no g1, g2, eps, W_u).

    Returns
    -------
    PaperAudit
        One :class:`CaseAudit` per case and the ``findings`` sentences, e.g.
        ``"Case 1 (nominal): printed alpha = -0.5454 violates alpha > 0"``.
    """
    dist = DisturbanceModel() if disturbance is None else disturbance
    unc = UncertaintyModel()
    A, B, C = paper_plant_matrices()
    printed = load_paper_values()["lmi_results"]
    labels = {"nominal": "Case 1 (nominal)", "perturbed": "Case 2", "uncertain": "Case 3"}
    labels["perturbed"] += " (perturbed)"
    labels["uncertain"] += " (uncertain)"
    dist_note = (
        f"D_i, D_o from our DisturbanceModel(g1={dist.g1}, g2={dist.g2}, eps={dist.eps}, "
        f"W_u={dist.W_u}); the paper prints none of them"
    )
    cases: dict[str, CaseAudit] = {}
    findings: list[str] = []
    for case in SCENARIO_NAMES:
        c = printed[case]
        label = labels[case]
        alpha = float(c["alpha"])
        X = np.array(c["X"], float)
        W = np.array(c["W"], float).reshape(1, 3)
        K = np.array(c["K"], float).reshape(1, 3)
        x_eig = np.linalg.eigvalsh(0.5 * (X + X.T))
        K_wx = np.linalg.solve(X, W.T).T
        k_err = float(np.linalg.norm(K - K_wx) / np.linalg.norm(K))
        e_plus = np.linalg.eigvals(A + B @ K)
        e_minus = np.linalg.eigvals(A - B @ K)
        plus_ok = bool(np.all(e_plus.real < 0))
        minus_ok = bool(np.all(e_minus.real < 0))
        checks: list[LMICheck] = []
        if case == "nominal":
            Di, Do = B, np.zeros((1, 1))
            for reading, P in (("P = X", X), ("P = X^-1", np.linalg.inv(X))):
                lam = _max_eig(lmi_blocks.eq18(A, B, C, P, alpha))
                checks.append(
                    LMICheck(f"Eq. 18 with {reading}", lam, lam < 0, "printed alpha, A, B, C")
                )
            lam = _max_eig(lmi_blocks.eq21(A, B, C, None, Di, Do, X, W, alpha))
            checks.append(
                LMICheck(
                    "Eq. 21 with D_i = B, D_o = 0 (our nominal synthesis form)",
                    lam,
                    lam < 0,
                    "printed alpha, X, W",
                )
            )
        elif case == "perturbed":
            Di, Do = dist.Di, dist.Do
            lam = _max_eig(lmi_blocks.eq21(A, B, C, None, Di, Do, X, W, alpha))
            checks.append(LMICheck("Eq. 21", lam, lam < 0, dist_note))
        else:
            Di, Do = dist.Di, dist.Do
            beta = float(c["beta"])
            M, N = unc.M, unc.N
            for name, block in (
                ("Eq. 24 (last block -beta I)", beta),
                ("Algorithm 3 / Eq. C.5 (last block -alpha I)", alpha),
            ):
                L = lmi_blocks.eq24(
                    A, B, C, None, Di, Do, M @ M.T, N, X, W, alpha, beta, last=block
                )
                lam = _max_eig(L)
                checks.append(LMICheck(name, lam, lam < 0, dist_note + "; printed beta, M, N"))
        cl = hinf_norm(A + B @ K, Di, C, Do)
        audit = CaseAudit(
            case=case,
            equation=str(c["equation"]),
            alpha=alpha,
            alpha_positive=alpha > 0,
            X_eigenvalues=x_eig,
            X_positive_definite=bool(x_eig[0] > 0),
            K_printed=K,
            K_from_W_X=K_wx,
            K_rel_error=k_err,
            K_consistent=k_err <= K_REL_TOL,
            eig_A_plus_BK=e_plus,
            eig_A_minus_BK=e_minus,
            A_plus_BK_hurwitz=plus_ok,
            A_minus_BK_hurwitz=minus_ok,
            closed_loop_hinf=cl,
            gain_norm=float(np.linalg.norm(K, 2)),
            lmi_checks=checks,
        )
        cases[case] = audit
        findings.extend(_case_findings(label, audit))
    findings.append(
        "Eq. 24 vs Algorithm 3 / Eq. C.5: the last diagonal block is printed as -beta I in "
        "Eq. 24 but -alpha I in Algorithm 3 and Eq. C.5; Young's inequality plus the Schur "
        "complement (Appendix C) give -beta I, which auvcas uses."
    )
    findings.append(
        "Cases 2-3 LMI checks use our D_i, D_o defaults (g1 = g2 = 0.01, eps = 0.001, "
        "W_u = 0.01), because the paper prints no g1, g2, eps, W_u."
    )
    findings.extend(case1_findings(A, B, C, printed))
    return PaperAudit(cases=cases, findings=findings)


def case1_findings(A: np.ndarray, B: np.ndarray, C: np.ndarray, lmi: dict) -> list[str]:
    """Why case 1 is a failed solve printed as a result (numbers computed here).

    Eq. 18 has ``-alpha`` on its diagonal, so it needs alpha > 0 for every P; and its
    optimum equals the open-loop norm (bounded-real lemma), so no alpha below that norm is
    feasible either.  The printed (X, W) satisfy the u = +K x Lyapunov block with X
    indefinite; by the inertia theorem ``A + B K`` then has as many unstable poles as X has
    negative eigenvalues.  The u = -K x block is indefinite, so nothing supports flipping
    the sign of K.
    """
    c = lmi["nominal"]
    alpha = float(c["alpha"])
    X = np.array(c["X"], float)
    W = np.array(c["W"], float).reshape(1, 3)
    K = W @ np.linalg.inv(X)
    norm = hinf_norm(A, B, C)
    plus = A @ X + B @ W
    minus = A @ X - B @ W
    neg_X = int(np.sum(np.linalg.eigvalsh(0.5 * (X + X.T)) < 0))
    unstable = int(np.sum(np.linalg.eigvals(A + B @ K).real > 0))
    return [
        f"Case 1: Eq. 18 is infeasible for every P > 0, not only for the readings above: "
        f"-alpha = {-alpha:+.4g} sits on its diagonal, and even alpha = {abs(alpha):.4g} lies "
        f"below the open-loop norm {norm:.4g} that Theorem 2's optimum equals. Eq. 18 holds "
        "no W or K, yet the case prints them: a failed solve printed as a result.",
        f"Case 1: the printed (X, W) satisfy the u = +K x Lyapunov block (max eigenvalue "
        f"{_max_eig(plus + plus.T):.4g}) with X indefinite ({neg_X} negative eigenvalue); by "
        f"the inertia theorem A + B K has {neg_X} unstable pole, and it has {unstable}.",
        f"Case 1: the u = -K x block is indefinite (max eigenvalue "
        f"{_max_eig(minus + minus.T):+.4g}), so the 'paper, sign flipped' row is our guess, "
        "not something the paper supports.",
    ]


def _case_findings(label: str, a: CaseAudit) -> list[str]:
    out: list[str] = []
    if not a.alpha_positive:
        out.append(f"{label}: printed alpha = {a.alpha:.4f} violates alpha > 0.")
    if not a.X_positive_definite:
        out.append(
            f"{label}: printed X is not positive definite, "
            f"eigenvalues {format_values(a.X_eigenvalues)}."
        )
    if a.K_consistent:
        out.append(
            f"{label}: K = W X^-1 holds to the printed digits (relative error {a.K_rel_error:.2e})."
        )
    else:
        out.append(
            f"{label}: K = W X^-1 does not hold: W X^-1 = {format_values(a.K_from_W_X)} vs "
            f"printed K = {format_values(a.K_printed)} (relative error {a.K_rel_error:.3g})."
        )
    if a.A_plus_BK_hurwitz:
        out.append(
            f"{label}: A + B K is Hurwitz, eigenvalues {format_values(a.eig_A_plus_BK)}; "
            f"closed-loop H-inf norm {a.closed_loop_hinf:.4g} vs printed alpha {a.alpha:.4g}."
        )
    else:
        out.append(
            f"{label}: A + B K is unstable (u = K x), eigenvalues {format_values(a.eig_A_plus_BK)}"
            + ("; A - B K is Hurwitz" if a.A_minus_BK_hurwitz else "; A - B K is unstable too")
            + f", eigenvalues {format_values(a.eig_A_minus_BK)}."
        )
    for ch in a.lmi_checks:
        verdict = "holds" if ch.satisfied else "is violated"
        out.append(
            f"{label}: {ch.name} {verdict} at the printed point "
            f"(max eigenvalue {ch.max_eigenvalue:.4g})."
        )
    return out
