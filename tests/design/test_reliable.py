"""Reliable H-infinity gains for a stern-plane loss of effectiveness (B -> lambda B).

Truth sources: the closed loop ``A + lambda B K T`` written out here from K alone, its
eigenvalues (numpy) and H-infinity norm by the independent Hamiltonian method (tested
against closed forms in test_hinf_norm.py) and, as a second method, the largest singular
value on a frequency grid (a lower bound of the norm, so it can only make a test fail);
convexity (the LMI is affine in lambda) is not assumed by the tests: they check 50 lambda
values directly.
"""

from __future__ import annotations

import numpy as np
import pytest

from auvcas import SynthesisError, hinf_norm
from auvcas.design.policy import guidance_transform, scenario_data
from auvcas.design.reliable import design_reliable, reliability_cost
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.presets import paper_vehicle, remus100


@pytest.fixture(scope="module")
def paper_plant():
    return DivingPlaneModel(paper_vehicle()).linearize(surge=2.0)


@pytest.fixture(scope="module")
def reliable(paper_plant):
    return design_reliable("perturbed", paper_plant, effectiveness_min=0.3)


def _loop(plant, K, lam, rho):
    """``A + lam B K T`` and the performance channel of ``z = [C x; rho u]``, by hand."""
    A, B, C = (np.asarray(M, dtype=float) for M in (plant.A, plant.B, plant.C))
    data = scenario_data("perturbed", plant)
    T = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0 / plant.surge, 0.0, 1.0]])
    KT = K @ T
    Acl = A + lam * B @ KT
    Cz = np.vstack([C, rho * KT])
    Dzw = np.vstack([data["Do"], np.zeros((1, data["Di"].shape[1]))])
    return Acl, data["Di"], Cz, Dzw


def _grid_sigma(Acl, Bw, Cz, Dzw, w):
    n = Acl.shape[0]
    return max(
        float(np.linalg.svd(Cz @ np.linalg.solve(1j * wk * np.eye(n) - Acl, Bw) + Dzw)[1][0])
        for wk in w
    )


@pytest.mark.slow
def test_certificate_holds_at_50_lambdas_by_independent_norm(reliable, paper_plant):
    # Tolerance: the certificate's own rtol (1e-6) for the Hamiltonian norm, which is
    # computed to ~1e-10; the grid value is a lower bound of the norm, so <= alpha exactly.
    rho = reliable.options["effort_weight"]
    w = np.logspace(-3, 2, 200)
    for lam in np.linspace(0.3, 1.0, 50):
        Acl, Bw, Cz, Dzw = _loop(paper_plant, reliable.K, lam, rho)
        assert np.max(np.linalg.eigvals(Acl).real) < 0, lam
        assert hinf_norm(Acl, Bw, Cz, Dzw) <= reliable.alpha * (1 + 1e-6), lam
        assert _grid_sigma(Acl, Bw, Cz, Dzw, w) <= reliable.alpha, lam


def test_vertices_certified_and_t_is_the_guidance_transform(reliable, paper_plant):
    assert set(reliable.vertices) == {0.3, 1.0}
    assert all(c.passed for c in reliable.vertices.values())
    np.testing.assert_array_equal(reliable.T, guidance_transform(3, 2.0))
    # ||K||_2 within the default gain bound 20 (policy default), by numpy.
    assert np.linalg.norm(reliable.K, 2) <= 20.0 * (1 + 1e-6)


def test_cost_of_reliability_matches_hand_computed_norms(reliable, paper_plant):
    cost = reliability_cost(reliable, paper_plant)
    rho = reliable.options["effort_weight"]
    for lam in (1.0, 0.3):
        Acl, Bw, Cz, Dzw = _loop(paper_plant, reliable.K, lam, rho)
        # Same method on the same matrices: agreement to rounding (1e-9 relative).
        assert cost.reliable_hinf[lam] == pytest.approx(hinf_norm(Acl, Bw, Cz, Dzw), rel=1e-9)
    # The reliable bound is certified on the whole interval, so it covers its own norm at
    # lambda_min; the nominal alpha is only a lambda = 1 statement.
    assert cost.reliable_hinf[0.3] <= cost.reliable_alpha
    assert cost.nominal_hinf[1.0] <= cost.nominal_alpha * (1 + 1e-6)


def test_lambda_min_one_is_the_single_vertex(paper_plant):
    res = design_reliable("nominal", paper_plant, effectiveness_min=1.0, dense_points=2)
    assert list(res.vertices) == [1.0]


@pytest.mark.slow
def test_infeasible_lambda_min_names_a_feasible_one():
    # REMUS 100 is open-loop unstable (eigenvalues with real part +0.42 at 1.5 m/s), so a
    # nearly dead fin cannot be certified; the bisection's answer must itself be feasible.
    plant = DivingPlaneModel(remus100()).linearize(surge=1.5)
    with pytest.raises(SynthesisError, match="smallest feasible lambda_min is") as info:
        design_reliable("perturbed", plant, effectiveness_min=0.02)
    best = float(str(info.value).split("lambda_min is ")[1].split(" ")[0])
    assert 0.02 < best < 1.0
    res = design_reliable("perturbed", plant, effectiveness_min=min(1.0, best * 1.02))
    assert res.passed


@pytest.mark.parametrize("bad", [0.0, -0.1, 1.5, float("nan")])
def test_bad_lambda_min_rejected(paper_plant, bad):
    with pytest.raises(ValueError, match="effectiveness_min"):
        design_reliable("nominal", paper_plant, effectiveness_min=bad)
