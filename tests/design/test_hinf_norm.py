"""The independent H-infinity norm (auvcas.hinf_norm) against closed forms and frequency sweeps."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from auvcas import hinf_norm


def sweep_norm(A, B, C, D=None, n=4000):
    """Dense log-spaced sweep, refined by a bounded scalar search around the best sample.

    An independent estimate (from below) of sup_w sigma_max(G(jw)).
    """
    A, B, C = (np.atleast_2d(np.asarray(M, float)) for M in (A, B, C))
    D = np.zeros((C.shape[0], B.shape[1])) if D is None else np.atleast_2d(np.asarray(D, float))
    eye = np.eye(A.shape[0])

    def sig(w):
        return np.linalg.norm(C @ np.linalg.solve(1j * w * eye - A, B) + D, 2)

    w = np.concatenate([[0.0], np.logspace(-4, 4, n)])
    s = np.array([sig(x) for x in w])
    k = int(np.argmax(s))
    lo, hi = w[max(k - 1, 0)], w[min(k + 1, len(w) - 1)]
    best = s[k]
    if hi > lo:
        res = minimize_scalar(
            lambda x: -sig(x),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-12 * max(1.0, hi)},
        )
        best = max(best, -res.fun)
    return float(max(best, np.linalg.norm(D, 2), sig(1e8)))


@pytest.mark.parametrize("a", [0.01, 0.5, 2.0, 300.0])
def test_first_order_closed_form(a):
    # 1/(s + a): peak 1/a at w = 0 (closed form); the algorithm's rtol is 1e-10.
    assert hinf_norm([[-a]], [[1.0]], [[1.0]]) == pytest.approx(1.0 / a, rel=1e-9)


@pytest.mark.parametrize("zeta", [0.005, 0.05, 0.3, 0.6])
def test_lightly_damped_second_order_closed_form(zeta):
    # w_n^2 / (s^2 + 2 zeta w_n s + w_n^2), w_n = 3: resonance peak 1/(2 zeta sqrt(1 - zeta^2))
    # for zeta < 1/sqrt(2) (closed form); rtol 1e-10 in the algorithm -> 1e-8 is generous.
    wn = 3.0
    A = [[0.0, 1.0], [-(wn**2), -2 * zeta * wn]]
    B = [[0.0], [wn**2]]
    C = [[1.0, 0.0]]
    expected = 1.0 / (2 * zeta * math.sqrt(1 - zeta**2))
    assert hinf_norm(A, B, C) == pytest.approx(expected, rel=1e-8)


def test_paper_plant_norm(paper_values):
    # paper-reading: ||C (sI - A)^-1 B||_inf = 5.708 for the printed A, B, C (3 decimals).
    lin = paper_values["linear_model_u2"]
    assert hinf_norm(lin["A"], lin["B"], lin["C"]) == pytest.approx(5.708, abs=5e-4)


def _random_stable(rng, n, m, p):
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(0.05, 1.0)) * np.eye(n)
    return A, rng.standard_normal((n, m)), rng.standard_normal((p, n))


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(12))
def test_random_mimo_against_sweep(seed):
    # Truth: a dense sweep refined by a scalar search (independent, a lower bound).  The
    # Hamiltonian result must not be below it and may exceed it only by the 1e-10 rtol plus
    # what the refined sweep can miss (1e-6 relative is ample for these smooth peaks).
    rng = np.random.default_rng(seed)
    n, m, p = int(rng.integers(1, 6)), int(rng.integers(1, 4)), int(rng.integers(1, 4))
    A, B, C = _random_stable(rng, n, m, p)
    D = rng.standard_normal((p, m)) * (seed % 2)
    ours = hinf_norm(A, B, C, D)
    ref = sweep_norm(A, B, C, D)
    assert ours >= ref * (1 - 1e-9)
    assert ours == pytest.approx(ref, rel=1e-6)


@pytest.mark.slow
def test_rank_deficient_feedthrough_like_Do():
    # D = (0, W_u, 0) with three disturbance inputs: the case python-control's system_norm
    # rejects.  Truth: refined sweep (same tolerance reasoning as above).
    rng = np.random.default_rng(42)
    A, _, C = _random_stable(rng, 3, 3, 1)
    Di = np.diag([0.01, 0.001, 0.001]) + np.array([[0, 0, 0], [0.01, 0, 0], [0, 0, 0]])
    Do = np.array([[0.0, 0.01, 0.0]])
    ours = hinf_norm(A, Di, C, Do)
    assert ours >= np.linalg.norm(Do, 2)
    assert ours == pytest.approx(sweep_norm(A, Di, C, Do), rel=1e-6)


def test_norm_at_infinity_is_feedthrough():
    # High-pass s/(s+1) = 1 - 1/(s+1): |G(jw)| rises to its sup 1 = |D| as w -> inf
    # (closed form); the supremum is not attained at any finite frequency.
    assert hinf_norm([[-1.0]], [[1.0]], [[-1.0]], [[1.0]]) == pytest.approx(1.0, rel=1e-9)


def test_unstable_or_marginal_is_inf():
    assert hinf_norm([[1.0]], [[1.0]], [[1.0]]) == math.inf
    assert hinf_norm([[0.0, 1.0], [-1.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]]) == math.inf


def test_zero_input_gives_feedthrough_norm():
    # B = 0: G(s) = D for all s; ||D||_2 of diag(3, 4) is 4 (closed form).
    assert hinf_norm([[-1.0]], [[0.0, 0.0]], [[1.0], [1.0]], np.diag([3.0, 4.0])) == 4.0


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (([[1.0, 2.0]], [[1.0]], [[1.0]]), "A"),
        (([[-1.0]], [[1.0], [2.0]], [[1.0]]), "B"),
        (([[-1.0]], [[1.0]], [[1.0, 2.0]]), "C"),
        (([[-1.0]], [[1.0]], [[1.0]], [[1.0, 1.0]]), "D"),
        (([[np.nan]], [[1.0]], [[1.0]]), "A"),
        (([[-1.0]], [[np.inf]], [[1.0]]), "B"),
    ],
)
def test_bad_input_raises_value_error_naming_it(args, fragment):
    with pytest.raises(ValueError, match=fragment):
        hinf_norm(*args)
