"""The LMI layer (Theorems 2-4): optimal values, certificates, options, failures, DPP reuse.

Truth sources: the independent Hamiltonian norm (tested against closed forms and sweeps in
test_hinf_norm.py), eigenvalues recomputed here in numpy, the bounded-real lemma (Theorem 2's
optimum equals the norm), and the printed value 5.708 (SPEC section 5).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from auvcas import SynthesisError, hinf_norm, lmi
from auvcas.disturbance import DisturbanceModel, UncertaintyModel

REPO = Path(__file__).resolve().parents[1]
DIST = DisturbanceModel()
UNC = UncertaintyModel()


@pytest.fixture(scope="module")
def printed_plant(paper_values):
    lin = paper_values["linear_model_u2"]
    return SimpleNamespace(A=np.array(lin["A"]), B=np.array(lin["B"]), C=np.array(lin["C"]))


@pytest.fixture(scope="module")
def plant2(model):
    return model.linearize(surge=2.0)


def hurwitz(M) -> bool:
    return bool(np.all(np.linalg.eigvals(M).real < 0))


# ----------------------------------------------------------------------------- Theorem 2


def test_theorem2_alpha_equals_independent_norm_on_paper_plant(printed_plant):
    res = lmi.analyze_nominal(printed_plant)
    truth = hinf_norm(printed_plant.A, printed_plant.B, printed_plant.C)
    # Bounded-real lemma: optimum = norm.  The margin eps = 1e-7 on the LMI and Clarabel's
    # ~1e-8 tolerances lift alpha by ~3e-7 relative (measured); 1e-5 leaves room, and
    # alpha must never be below the norm (certificate).
    assert res.alpha == pytest.approx(truth, rel=1e-5)
    assert res.alpha >= truth * (1 - 1e-9)
    assert res.alpha == pytest.approx(5.708, abs=5e-4)  # SPEC section 5, 3 decimals
    assert res.status == "optimal" and res.certificate.passed
    assert np.all(np.linalg.eigvalsh(res.P) > 0)
    assert res.theorem == "Theorem 2, Eq. 18"


def _random_stable(rng, n, m, p):
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(0.2, 1.0)) * np.eye(n)
    return SimpleNamespace(A=A, B=rng.standard_normal((n, m)), C=rng.standard_normal((p, n)))


@pytest.mark.parametrize("seed", range(10))
def test_theorem2_on_random_stable_systems(seed):
    rng = np.random.default_rng(seed)
    n, m, p = int(rng.integers(2, 5)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    sys_ = _random_stable(rng, n, m, p)
    res = lmi.analyze_nominal(sys_)
    truth = hinf_norm(sys_.A, sys_.B, sys_.C)
    # Same reasoning as above; random systems are less well scaled, hence 1e-4.
    assert res.alpha == pytest.approx(truth, rel=1e-4)
    assert res.certificate.closed_loop_hinf <= res.alpha * (1 + 1e-6)


def test_theorem2_unstable_plant_raises_naming_status():
    bad = SimpleNamespace(A=np.diag([1.0, -1.0]), B=np.ones((2, 1)), C=np.ones((1, 2)))
    with pytest.raises(SynthesisError, match=r"Theorem 2.*status '\w+'"):
        lmi.analyze_nominal(bad)


# ----------------------------------------------------------------------------- Theorems 3-4


@pytest.mark.parametrize("seed", range(12))
def test_theorem3_on_random_stabilisable_systems(seed):
    # Random (A, B) with one unstable mode (generic B: controllable), random D_i, D_o.
    rng = np.random.default_rng(100 + seed)
    n, m, p, nw = 3, int(rng.integers(1, 3)), 1, int(rng.integers(1, 4))
    sys_ = _random_stable(rng, n, m, p)
    sys_.A = sys_.A + np.diag([rng.uniform(0.5, 1.5) + abs(sys_.A[0, 0]), 0.0, 0.0])
    Di = 0.1 * rng.standard_normal((n, nw))
    Do = np.zeros((p, nw))
    Do[0, 0] = 0.05
    max_gain = 40.0
    res = lmi.synthesize_perturbed(sys_, Di, Do, max_gain=max_gain)
    assert not hurwitz(sys_.A)
    K = res.K
    assert K.shape == (m, n)
    np.testing.assert_allclose(K @ res.X, res.W, rtol=1e-9, atol=1e-12)  # K = W X^-1
    Acl = sys_.A + sys_.B @ K
    assert hurwitz(Acl)
    # Independent norm <= alpha (relative tolerance 1e-6 of the certificate, documented).
    assert hinf_norm(Acl, Di, sys_.C, Do) <= res.alpha * (1 + 1e-6)
    # max_gain honoured (tolerance 1e-6 relative: solver feasibility).
    assert np.linalg.norm(K, 2) <= max_gain * (1 + 1e-6)


@pytest.mark.parametrize("max_gain", [5.0, 12.0, 30.0])
def test_max_gain_is_honoured_on_paper_plant(plant2, max_gain):
    res = lmi.synthesize_perturbed(plant2, DIST.Di, DIST.Do, max_gain=max_gain)
    assert np.linalg.norm(res.K, 2) <= max_gain * (1 + 1e-6)
    assert res.certificate.gain_norm == pytest.approx(np.linalg.norm(res.K, 2), rel=1e-12)


def test_decay_rate_places_poles_left_of_minus_r(plant2):
    r = 0.8
    res = lmi.synthesize_nominal(plant2, max_gain=25.0, decay_rate=r)
    assert np.max(np.linalg.eigvals(plant2.A + plant2.B @ res.K).real) < -r
    assert res.decay_rate == r


def test_feasibility_objective_keeps_given_alpha(plant2):
    res = lmi.synthesize_perturbed(
        plant2, DIST.Di, DIST.Do, max_gain=20.0, objective="feasibility", alpha=1.7463
    )
    assert res.alpha == 1.7463 and res.objective == "feasibility"
    Acl = plant2.A + plant2.B @ res.K
    assert hinf_norm(Acl, DIST.Di, plant2.C, DIST.Do) <= 1.7463


def test_theorem4_bound_holds_on_fresh_deltas(plant2):
    res = lmi.synthesize_uncertain(plant2, DIST.Di, DIST.Do, UNC.M, UNC.N, max_gain=20.0)
    cert = res.certificate
    assert res.beta is not None and res.beta > 0
    assert res.theorem == "Theorem 4, Eq. 24"
    assert cert.sampled_delta_count == 1 + 8 + 24  # Delta = 0, 2^3 vertices, 24 random
    assert cert.sampled_delta_worst_hinf <= res.alpha * (1 + 1e-6)
    # Independent Deltas (another seed than the certificate's): the robust bound must hold
    # for every constant ||Delta||_2 <= 1 (Young + Schur, Appendix C).
    rng = np.random.default_rng(2024)
    Acl = plant2.A + plant2.B @ res.K
    for _ in range(10):
        G = rng.standard_normal((3, 3))
        Delta = G / np.linalg.norm(G, 2)
        Ad = Acl + UNC.M @ Delta @ UNC.N
        assert hurwitz(Ad)
        assert hinf_norm(Ad, DIST.Di, plant2.C, DIST.Do) <= res.alpha * (1 + 1e-6)


def test_unstabilisable_plant_raises_with_status():
    # Unstable mode 1 is not reachable from B: no state feedback stabilises it.
    bad = SimpleNamespace(
        A=np.diag([1.0, -1.0, -2.0]), B=np.array([[0.0], [1.0], [1.0]]), C=np.array([[0, 0, 1.0]])
    )
    # Clarabel reports 'infeasible' or 'infeasible_inaccurate' depending on earlier solves in
    # the process (seen after resolve_gain; also on the base commit): both are infeasibility
    with pytest.raises(SynthesisError, match=r"Theorem 3.*status 'infeasible(_inaccurate)?'"):
        lmi.synthesize_nominal(bad, max_gain=20.0)
    with pytest.raises(SynthesisError, match=r"Theorem 3, Eq. 21") as info:
        lmi.synthesize_perturbed(bad, DIST.Di, DIST.Do, max_gain=20.0)
    status = re.search(r"status '(\w+)'", str(info.value)).group(1)
    assert status.startswith("infeasible")  # measured: 'infeasible_inaccurate'


def test_tiny_max_gain_never_returns_a_gain(plant2):
    with pytest.raises(SynthesisError, match=r"status '\w+'"):
        lmi.design("nominal", plant2, max_gain=1e-9)


def test_scs_fallback(plant2):
    # SCS (first-order) with a larger margin; the same certificate decides.
    res = lmi.design("perturbed", plant2, solver="SCS", eps=1e-6)
    assert res.solver == "SCS" and res.certificate.passed
    ref = lmi.design("perturbed", plant2)
    # Both minimise alpha under the same constraints; SCS's 1e-6 residuals and the larger
    # margin leave the gain within ~1e-2 relative (measured 5e-3 of max |K|).
    np.testing.assert_allclose(res.K, ref.K, rtol=2e-2)


# ----------------------------------------------------------------------------- scenarios


@pytest.mark.parametrize("scenario", ["nominal", "perturbed", "uncertain"])
def test_design_defaults_give_realistic_tracking_gains(plant2, scenario):
    res = lmi.design(scenario, plant2)
    K = res.K
    cert = res.certificate
    assert cert.passed and res.status == "optimal"
    # Realistic size: the paper's gains have ||K||_2 of 17-28; the default bound is 20.
    assert 10.0 <= np.linalg.norm(K, 2) <= 20.0 * (1 + 1e-6)
    # The loop the controller closes with e = (w, q, theta - atan(w/U)) linearised:
    T = lmi.guidance_transform(3, plant2.surge)
    Acl = plant2.A + plant2.B @ K @ T
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(Acl)), np.sort_complex(cert.eigenvalues), atol=1e-9
    )
    assert hurwitz(Acl)
    assert hurwitz(plant2.A + plant2.B @ K)  # SPEC sign convention u = K x
    # Independent norm of that loop, in original coordinates: T-transformed disturbance.
    Di, Do = (plant2.B, np.zeros((1, 1))) if scenario == "nominal" else (DIST.Di, DIST.Do)
    assert hinf_norm(Acl, Di, plant2.C, Do) <= res.alpha * (1 + 1e-6)
    assert res.max_gain == lmi.SCENARIO_DEFAULTS[scenario]["max_gain"]


def test_plain_design_gains_do_not_survive_the_guidance_coupling(plant2):
    # Why design() uses guidance coordinates (module docstring): the paper's LMI on (A, B)
    # gives a certified A + B K, but A + B K T is unstable.
    res = lmi.design("perturbed", plant2, guidance=False)
    assert hurwitz(plant2.A + plant2.B @ res.K)
    T = lmi.guidance_transform(3, plant2.surge)
    assert not hurwitz(plant2.A + plant2.B @ res.K @ T)


def test_design_is_deterministic_and_reuses_the_problem(model, plant2):
    lmi.design("uncertain", plant2)
    n_cached = len(lmi._CACHE)
    problems = {k: v.problem for k, v in lmi._CACHE.items()}
    first = lmi.design("uncertain", plant2).K
    lmi.design("uncertain", model.linearize(surge=1.3))
    again = lmi.design("uncertain", plant2).K
    np.testing.assert_array_equal(first, again)
    assert len(lmi._CACHE) == n_cached  # no new problem for another surge speed
    assert all(lmi._CACHE[k].problem is p for k, p in problems.items())
    assert all(b.problem.is_dpp() for b in lmi._CACHE.values())


def test_result_to_dict_has_design_keys(plant2):
    d = lmi.design("uncertain", plant2).to_dict()
    assert {"K", "alpha", "beta", "certificate"} <= set(d)
    assert {"closed_loop_hinf", "stable", "eigenvalues", "lmi_margin"} <= set(d["certificate"])
    assert d["certificate"]["passed"] is True


def test_bad_inputs_raise_value_error_naming_them(plant2):
    with pytest.raises(ValueError, match="scenario"):
        lmi.design("stormy", plant2)
    with pytest.raises(ValueError, match="Di"):
        lmi.synthesize_perturbed(plant2, np.ones((2, 3)), DIST.Do)
    with pytest.raises(ValueError, match="Do"):
        lmi.synthesize_perturbed(plant2, DIST.Di, np.ones((1, 2)))
    with pytest.raises(ValueError, match="Di"):
        lmi.synthesize_perturbed(plant2, np.full((3, 3), np.nan), DIST.Do)
    with pytest.raises(ValueError, match="max_gain"):
        lmi.synthesize_nominal(plant2, max_gain=-1.0)
    with pytest.raises(ValueError, match="decay_rate"):
        lmi.synthesize_nominal(plant2, decay_rate=-0.1)
    with pytest.raises(ValueError, match="solver"):
        lmi.synthesize_nominal(plant2, solver="MOSEK")
    with pytest.raises(ValueError, match="alpha"):
        lmi.synthesize_nominal(plant2, objective="feasibility")
    with pytest.raises(ValueError, match="plant.A"):
        lmi.analyze_nominal(SimpleNamespace(A=np.ones((2, 3)), B=np.ones((2, 1)), C=np.ones(3)))


def test_timing_script_runs(tmp_path):
    out = subprocess.run(
        [
            sys.executable,
            str(REPO / "scripts" / "lmi_timing.py"),
            "--surges",
            "2,1.5",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert re.search(r"uncertain\s+\d", out.stdout)
    assert (tmp_path / "lmi_timing.json").exists()
