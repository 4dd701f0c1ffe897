"""Uncertainty of a fit: the weighted sensitivity matrix, its singular values, the covariance.

At the optimum the residuals ``e = W (y - x(theta, x0) - b)`` are linearised in the
unknowns.  The sensitivity of each segment's trajectory to its initial state and to the
coefficients is propagated exactly through the RK4 interval map (forward sensitivities,
CasADi Jacobians of the same graph the fit used).  The segment initial states are nuisance
parameters: they are profiled out by projecting each segment's rows orthogonally to its
initial-state columns, which leaves the weighted sensitivity matrix ``S`` of the
coefficients and biases (relative units).  The Gauss-Newton Hessian is ``S^T S``; its
inverse is the covariance (the weights are the inverse sensor variances, so no residual
rescaling), and the singular values and right singular vectors of ``S`` show which
combinations of coefficients the logs determine.  A direction with singular value ``s``
has standard error ``1 / s`` (relative units).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from auvcas.identify.fit import Problem
from auvcas.identify.log import OUTPUTS
from auvcas.identify.parameters import coefficient_graph
from auvcas.model.vehicle import VEHICLE_LAYOUT

__all__ = ["Direction", "Sensitivity", "sensitivity", "direction_report"]

#: Singular values below this fraction of the largest are treated as zero (rank deficiency).
RANK_TOL = 1e-10
#: Component of a parameter in a zero-information direction above which it takes part in it.
NULL_WEIGHT = 1e-6


@dataclass(frozen=True)
class Direction:
    """A combination of the unknowns and how well the logs fix it.

    Attributes
    ----------
    singular_value : float
        Singular value of the weighted sensitivity matrix (relative units).
    standard_error : float
        ``1 / singular_value``: standard error along the direction (relative units; inf if 0).
    vector : dict of str to float
        Unit right singular vector, by parameter name.
    """

    singular_value: float
    standard_error: float
    vector: dict[str, float]

    def to_dict(self) -> dict:
        """JSON-ready (an infinite standard error becomes null)."""
        return {
            "singular_value": self.singular_value,
            "standard_error_relative": self.standard_error,
            "vector": self.vector,
        }


@dataclass(frozen=True)
class Sensitivity:
    """The profiled weighted sensitivity matrix of a fit and what follows from it.

    Attributes
    ----------
    names : tuple of str
        Column names: the free coefficients, then ``bias_<channel>``.
    scales : numpy.ndarray
        SI value of one relative unit per column.
    S : numpy.ndarray, shape (m, n)
        Weighted sensitivity of the residuals to the relative unknowns, initial states
        profiled out.
    singular_values : numpy.ndarray
        Descending.
    V : numpy.ndarray, shape (n, n)
        Right singular vectors (columns).
    covariance_relative : numpy.ndarray
        ``(S^T S)^-1`` in relative units.  A direction below :data:`RANK_TOL` makes the
        variance of each unknown in it infinite (and its covariances NaN): reported as such,
        never hidden by a pseudo-inverse.
    """

    names: tuple[str, ...]
    scales: np.ndarray
    S: np.ndarray
    singular_values: np.ndarray
    V: np.ndarray
    covariance_relative: np.ndarray

    @property
    def covariance(self) -> np.ndarray:
        """Covariance in SI (``D C D``, ``D = diag(scales)``)."""
        D = np.diag(self.scales)
        with np.errstate(invalid="ignore"):
            return D @ self.covariance_relative @ D

    @property
    def standard_errors(self) -> np.ndarray:
        """SI standard error of each unknown."""
        return np.sqrt(np.diag(self.covariance_relative)) * self.scales

    @property
    def correlation(self) -> np.ndarray:
        """Correlation matrix (NaN where a variance is infinite)."""
        c = self.covariance_relative
        d = np.sqrt(np.diag(c))
        with np.errstate(invalid="ignore", divide="ignore"):
            return c / np.outer(d, d)

    def directions(self) -> tuple[Direction, ...]:
        """Every singular direction, weakest last."""
        out = []
        for j, s in enumerate(self.singular_values):
            se = 1.0 / s if s > RANK_TOL * self.singular_values[0] else float("inf")
            vec = self.V[:, j]
            vec = vec * np.sign(vec[np.argmax(np.abs(vec))])  # largest entry positive
            out.append(Direction(float(s), se, dict(zip(self.names, map(float, vec), strict=True))))
        return tuple(out)


def _jacobian_function(p: Problem) -> ca.Function:
    """``J(x, delta, U0, U1, h, r) -> (dx+/dx [4x4], dx+/dr [4 x n_r])`` of the interval map."""
    x = ca.SX.sym("x", 4)
    d = ca.SX.sym("delta")
    U0 = ca.SX.sym("U0")
    U1 = ca.SX.sym("U1")
    h = ca.SX.sym("h")
    r = ca.SX.sym("r", len(p.free))
    v = coefficient_graph(p.base, p.free, r)
    assert v.shape[0] == VEHICLE_LAYOUT.size
    xn = p.step(x, d, U0, U1, h, v)
    return ca.Function(
        "step_sensitivity", [x, d, U0, U1, h, r], [ca.jacobian(xn, x), ca.jacobian(xn, r)]
    )


def sensitivity(p: Problem, r: np.ndarray, X: np.ndarray) -> Sensitivity:
    """The profiled weighted sensitivity matrix of problem ``p`` at coefficients ``r``, nodes ``X``.

    Parameters
    ----------
    p : Problem
    r : numpy.ndarray
        Relative free coefficients at the optimum.
    X : numpy.ndarray, shape (4, N)
        Nodes at the optimum (the segment trajectories).
    """
    nr, nb = len(p.free), len(p.options.biases)
    names = (*p.free, *(f"bias_{c}" for c in p.options.biases))
    scales = np.concatenate([p.scales, p.bias_scales])
    if nr + nb == 0:
        empty = np.zeros((0, 0))
        return Sensitivity(names, scales, np.zeros((0, 0)), np.zeros(0), empty, empty)
    lay = p.layout
    k = lay.k_from
    J = _jacobian_function(p).map(max(k.size, 1))
    Ax, Ar = J(
        X[:, k], p.delta[k][None, :], p.U[k][None, :], p.U[k + 1][None, :], p.h[k][None, :], r
    )
    Ax = np.array(Ax).reshape(4, k.size, 4).transpose(1, 0, 2)  # blocks side by side: (K, 4, 4)
    Ar = np.array(Ar).reshape(4, k.size, nr).transpose(1, 0, 2) if nr else None
    pos = {int(kk): i for i, kk in enumerate(k)}
    bias_cols = [OUTPUTS.index(c) for c in p.options.biases]
    blocks = []
    for a, b in zip(lay.seg_start, lay.seg_end, strict=True):
        Sx = np.eye(4)
        Sr = np.zeros((4, nr))
        rows_theta, rows_x0 = [], []
        for node in range(a, b):
            if node > a:
                i = pos[node - 1]
                Sr = Ax[i] @ Sr + (Ar[i] if nr else 0.0)
                Sx = Ax[i] @ Sx
            for j in range(4):
                wgt = p.Wt[j, node]
                if wgt == 0.0:
                    continue
                row = np.zeros(nr + nb)
                row[:nr] = wgt * Sr[j]
                for ib, jb in enumerate(bias_cols):
                    if jb == j:
                        row[nr + ib] = wgt * p.bias_scales[ib]
                rows_theta.append(row)
                rows_x0.append(wgt * Sx[j])
        A = np.array(rows_theta).reshape(-1, nr + nb)
        B = np.array(rows_x0).reshape(-1, 4)
        coef, *_ = np.linalg.lstsq(B, A, rcond=None)
        blocks.append(A - B @ coef)
    S = np.vstack(blocks)
    _, sv, Vt = np.linalg.svd(S, full_matrices=False)
    V = Vt.T
    ok = sv > RANK_TOL * sv[0]
    C = (V[:, ok] / sv[ok] ** 2) @ V[:, ok].T
    # a direction without information makes the variance of every unknown that takes part
    # in it (a component above NULL_WEIGHT) infinite; the rest keep their finite variance
    touched = np.any((~ok)[None, :] & (np.abs(V) > NULL_WEIGHT), axis=1)
    C[touched, :] = np.nan
    C[:, touched] = np.nan
    C[touched, touched] = np.inf
    return Sensitivity(names, scales, S, sv, V, C)


def direction_report(sens: Sensitivity, threshold: float) -> tuple[Direction, ...]:
    """The directions whose standard error exceeds ``threshold`` (relative units), weakest first."""
    return tuple(d for d in reversed(sens.directions()) if d.standard_error > threshold)
