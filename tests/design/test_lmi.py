"""The LMI layer (Theorems 2-4): optimal values, certificates, options, typed failures, caches.

Truth sources: the independent Hamiltonian norm (tested against closed forms and sweeps in
test_hinf_norm.py), eigenvalues and closed loops recomputed here in numpy from K alone, the
bounded-real lemma (Theorem 2's optimum equals the norm), the printed value 5.708 (paper-reading
section 5), the PBH rank test written out by hand, and sequential results (thread safety).
"""

from __future__ import annotations

import gc
import pickle
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from auvcas import SynthesisError, hinf_norm
from auvcas.design import LMIOptions, lmi
from auvcas.design.certificate import build_certificate, closed_loop_system, uncontrollable_modes
from auvcas.design.lmi import Theorem
from auvcas.model.disturbance import DisturbanceModel, UncertaintyModel

REPO = Path(__file__).resolve().parents[2]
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


def guidance_T(U: float) -> np.ndarray:
    """e = (w, q, theta - w/U), written out by hand (Theorem 1 linearised)."""
    return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0 / U, 0.0, 1.0]])


# ----------------------------------------------------------------------------- Theorem 2


def test_theorem2_alpha_equals_independent_norm_on_paper_plant(printed_plant):
    res = lmi.analyze_nominal(printed_plant)
    truth = hinf_norm(printed_plant.A, printed_plant.B, printed_plant.C)
    # Bounded-real lemma: optimum = norm.  The margin eps = 1e-7 on the LMI and Clarabel's
    # ~1e-8 tolerances lift alpha by ~3e-7 relative (measured); 1e-5 leaves room, and
    # alpha must never be below the norm (certificate).
    assert res.alpha == pytest.approx(truth, rel=1e-5)
    assert res.alpha >= truth * (1 - 1e-9)
    assert res.alpha == pytest.approx(5.708, abs=5e-4)  # paper-reading, 3 decimals
    assert res.status == "optimal" and res.certificate.passed
    assert np.all(np.linalg.eigvalsh(res.P) > 0)
    assert res.theorem is Theorem.ANALYSIS and res.theorem == "Theorem 2, Eq. 18"
    assert res.certificate.loop == "A"  # the analysis certifies the open loop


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


def test_theorem2_unstable_plant_raises_typed_error():
    bad = SimpleNamespace(A=np.diag([1.0, -1.0]), B=np.ones((2, 1)), C=np.ones((1, 2)))
    with pytest.raises(SynthesisError, match=r"Theorem 2.*status '\w+'") as info:
        lmi.analyze_nominal(bad)
    assert info.value.theorem is Theorem.ANALYSIS
    assert info.value.status.startswith("infeasible")  # A not Hurwitz: no P > 0 exists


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
    res = lmi.synthesize_perturbed(sys_, Di, Do, LMIOptions(max_gain=max_gain))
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
    res = lmi.synthesize_perturbed(plant2, DIST.Di, DIST.Do, LMIOptions(max_gain=max_gain))
    assert np.linalg.norm(res.K, 2) <= max_gain * (1 + 1e-6)
    assert res.certificate.gain_norm == pytest.approx(np.linalg.norm(res.K, 2), rel=1e-12)


def test_decay_rate_places_poles_left_of_minus_r(plant2):
    r = 0.8
    res = lmi.synthesize_nominal(plant2, LMIOptions(max_gain=25.0, decay_rate=r))
    assert np.max(np.linalg.eigvals(plant2.A + plant2.B @ res.K).real) < -r
    assert res.decay_rate == r


def test_feasibility_objective_keeps_given_alpha(plant2):
    res = lmi.synthesize_perturbed(
        plant2, DIST.Di, DIST.Do, LMIOptions(max_gain=20.0, objective="feasibility", alpha=1.7463)
    )
    assert res.alpha == 1.7463 and res.objective == "feasibility"
    Acl = plant2.A + plant2.B @ res.K
    assert hinf_norm(Acl, DIST.Di, plant2.C, DIST.Do) <= 1.7463


def test_theorem4_bound_holds_on_fresh_deltas(plant2):
    res = lmi.synthesize_uncertain(
        plant2, DIST.Di, DIST.Do, UNC.M, UNC.N, LMIOptions(max_gain=20.0)
    )
    cert = res.certificate
    assert res.beta is not None and res.beta > 0
    assert res.theorem is Theorem.UNCERTAIN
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


# ----------------------------------------------------------------------------- effort channel


@pytest.mark.parametrize("rho", [0.3, 2.0])
def test_effort_channel_bounds_the_stacked_output(plant2, rho):
    # z = [theta; rho u] with u = K x: the norm alpha bounds is that of the stacked output,
    # rebuilt here from K alone (the certificate's own system is not used).
    res = lmi.synthesize_perturbed(
        plant2, DIST.Di, DIST.Do, LMIOptions(max_gain=20.0, effort_weight=rho)
    )
    K = res.K
    Acl = plant2.A + plant2.B @ K
    Cz = np.vstack([plant2.C, rho * K])
    Dzw = np.vstack([DIST.Do, np.zeros((1, 3))])
    full = hinf_norm(Acl, DIST.Di, Cz, Dzw)
    assert full <= res.alpha * (1 + 1e-6)  # certificate tolerance
    assert full == pytest.approx(res.certificate.closed_loop_hinf, rel=1e-8)  # bisection rtol
    # Split: the dynamic part without feedthrough, and ||D_zw|| = W_u (closed form).
    dyn = hinf_norm(Acl, DIST.Di, Cz)
    assert res.certificate.hinf_dynamic == pytest.approx(dyn, rel=1e-8)
    assert res.certificate.feedthrough_norm == pytest.approx(DIST.W_u, rel=1e-12)
    # The effort rows cost something: the paper's output alone has a smaller norm.
    assert hinf_norm(Acl, DIST.Di, plant2.C, DIST.Do) <= full
    np.testing.assert_allclose(res.certificate.system.C_z, Cz, rtol=1e-12, atol=1e-15)


def test_paper_form_alpha_is_almost_all_feedthrough(plant2):
    # paper-reading: with D_o = (0, W_u, 0) and z = C x, alpha is >= 99 % feedthrough and
    # min-alpha just saturates max_gain.
    res = lmi.synthesize_perturbed(
        plant2, DIST.Di, DIST.Do, LMIOptions(max_gain=20.0, effort_weight=0.0)
    )
    cert = res.certificate
    assert cert.feedthrough_norm == pytest.approx(DIST.W_u, rel=1e-12)
    assert cert.feedthrough_norm / res.alpha >= 0.99
    assert cert.hinf_dynamic < 0.1 * cert.feedthrough_norm
    assert np.linalg.norm(res.K, 2) >= 0.95 * 20.0  # riding the bound
    assert cert.system.C_z.shape == (1, 3)  # no effort rows in the paper's form


def test_centring_returns_a_point_inside_the_gain_bound(plant2):
    # alpha_slack: alpha = (1 + slack) alpha_min, and the returned point is strictly inside
    # the gain bound (margins >> eps) although the minimiser itself rides it (margin ~eps).
    opts = LMIOptions(max_gain=20.0, effort_weight=0.0)
    kw = dict(T=guidance_T(2.0))
    ref = lmi.synthesize_uncertain(plant2, DIST.Di, DIST.Do, UNC.M, UNC.N, opts, **kw)
    res = lmi.synthesize_uncertain(
        plant2, DIST.Di, DIST.Do, UNC.M, UNC.N, replace(opts, alpha_slack=0.05), **kw
    )
    assert res.alpha_min == pytest.approx(ref.alpha, rel=1e-6)  # the same minimisation
    assert res.alpha == pytest.approx(1.05 * res.alpha_min, rel=1e-12)
    gb = lambda r: min(v for k, v in r.certificate.lmi_margins.items() if "gain" in k)  # noqa: E731
    assert gb(ref) < 1e3 * ref.eps
    assert gb(res) > 1e2 * res.eps
    A_cl = plant2.A + plant2.B @ res.K @ guidance_T(2.0)
    assert hinf_norm(A_cl, DIST.Di, plant2.C, DIST.Do) <= res.alpha * (1 + 1e-6)


# ----------------------------------------------------------------------------- coordinates T


def test_coordinates_T_certify_the_loop_A_plus_BKT(plant2):
    T = guidance_T(2.0)
    res = lmi.synthesize_perturbed(plant2, DIST.Di, DIST.Do, LMIOptions(max_gain=20.0), T=T)
    cert = res.certificate
    A_bkt = plant2.A + plant2.B @ res.K @ T
    A_bk = plant2.A + plant2.B @ res.K
    assert cert.loop == "A + B K T"
    np.testing.assert_allclose(cert.system.A_cl, A_bkt, rtol=1e-12, atol=1e-12)
    # Both loops reported, eigenvalues recomputed here (1e-9: rounding of eig)
    for name, M in (("A + B K T", A_bkt), ("A + B K", A_bk)):
        np.testing.assert_allclose(
            np.sort_complex(cert.loops[name].eigenvalues),
            np.sort_complex(np.linalg.eigvals(M)),
            atol=1e-9,
        )
    assert hinf_norm(A_bkt, DIST.Di, plant2.C, DIST.Do) <= res.alpha * (1 + 1e-6)
    d = res.to_dict()
    assert set(d["system"]) == {"A_cl", "B_w", "C_z", "D_zw", "loop"}
    assert set(d["loops"]) == {"A_plus_BK", "A_plus_BKT"}
    assert d["certificate"]["loop"] == "A + B K T"


def test_running_loop_is_checked_whatever_the_design_coordinates(plant2):
    # The printed LMI solved on (A, B) (transform_plant=False) at the gain bound gives a
    # certified A + B K, but A + B K T (the loop that runs with u = K e) is unstable.
    T = guidance_T(2.0)
    plain = lmi.synthesize_perturbed(plant2, DIST.Di, DIST.Do, LMIOptions(max_gain=20.0))
    assert hurwitz(plant2.A + plant2.B @ plain.K)
    assert not hurwitz(plant2.A + plant2.B @ plain.K @ T)  # independent reason for the raise
    with pytest.raises(SynthesisError, match="A \\+ B K T not Hurwitz") as info:
        lmi.synthesize_perturbed(
            plant2, DIST.Di, DIST.Do, LMIOptions(max_gain=20.0), T=T, transform_plant=False
        )
    assert info.value.status == "unstable-running-loop"
    assert info.value.theorem is Theorem.PERTURBED


def test_paper_feasibility_solve_gives_a_stable_running_loop(plant2):
    # A feasibility solve (no objective, as YALMIP) of the printed Theorem 3 at the
    # paper's alpha gives K ~ (2.204, -1.005, 4.287) and max Re eig(A + B K T) = -0.446
    # (Clarabel; 3 decimals, as measured when this was first checked).
    T = guidance_T(2.0)
    res = lmi.synthesize_perturbed(
        plant2,
        DIST.Di,
        DIST.Do,
        LMIOptions(objective="feasibility", alpha=1.7463),
        T=T,
        transform_plant=False,
    )
    np.testing.assert_allclose(res.K.ravel(), [2.204, -1.005, 4.287], atol=1.5e-3)
    eig_t = np.linalg.eigvals(plant2.A + plant2.B @ res.K @ T)
    assert np.max(eig_t.real) == pytest.approx(-0.446, abs=1.5e-3)
    assert res.certificate.loop == "A + B K"  # the printed LMI certifies u = K x
    assert res.certificate.loops["A + B K T"].hurwitz


# ----------------------------------------------------------------------------- failures


def test_unstabilisable_plant_raises_with_status():
    # Unstable mode 1 is not reachable from B: no state feedback stabilises it (PBH).
    bad = SimpleNamespace(
        A=np.diag([1.0, -1.0, -2.0]), B=np.array([[0.0], [1.0], [1.0]]), C=np.array([[0, 0, 1.0]])
    )
    with pytest.raises(SynthesisError, match=r"Theorem 3.*status 'unstabilisable'") as info:
        lmi.synthesize_nominal(bad, LMIOptions(max_gain=20.0))
    assert info.value.status == "unstabilisable" and info.value.theorem is Theorem.NOMINAL
    with pytest.raises(SynthesisError) as info:
        lmi.synthesize_perturbed(bad, DIST.Di, DIST.Do, LMIOptions(max_gain=20.0))
    assert info.value.status == "unstabilisable" and info.value.theorem is Theorem.PERTURBED


def test_no_stern_authority_is_not_a_certified_zero_gain(model, vehicle):
    # B = 0 used to give a "certified" K = 0.  Every mode is unreachable.
    plant = type(model)(replace(vehicle, Z_uuds=0.0, M_uuds=0.0)).linearize(surge=2.0)
    assert not np.any(plant.B)
    for call in (
        lambda: lmi.synthesize_nominal(plant, LMIOptions(max_gain=20.0)),
        lambda: lmi.synthesize_perturbed(plant, DIST.Di, DIST.Do, LMIOptions(max_gain=20.0)),
        lambda: lmi.synthesize_uncertain(plant, DIST.Di, DIST.Do, UNC.M, UNC.N),
    ):
        with pytest.raises(SynthesisError, match="B = 0") as info:
            call()
        assert info.value.status in ("uncontrollable", "unstabilisable")


def test_pbh_test_against_rank_by_hand():
    A = np.diag([1.0, -1.0, -3.0])
    B = np.array([[0.0], [1.0], [0.0]])
    # rank [A - lam I, B] by hand: lam = 1 and lam = -3 lose rank, lam = -1 does not.
    np.testing.assert_allclose(np.sort(uncontrollable_modes(A, B, min_real=-np.inf).real), [-3, 1])
    np.testing.assert_allclose(uncontrollable_modes(A, B).real, [1.0])  # stabilisability
    assert uncontrollable_modes(A, np.ones((3, 1))).size == 0


def test_certificate_refuses_a_gain_that_does_nothing():
    # K = 0 on a stable plant: accepted only when the open loop already meets the bound.
    A, B, C = np.diag([-1.0, -2.0]), np.array([[1.0], [1.0]]), np.array([[1.0, 0.0]])
    Di, Do = np.eye(2), np.zeros((1, 2))
    sys0 = closed_loop_system(A, B, C, np.zeros((1, 2)), Di, Do)
    ol = hinf_norm(A, Di, C, Do)  # = 1 (1/(s+1) at w = 0)
    assert ol == pytest.approx(1.0, rel=1e-9)
    low = build_certificate(system=sys0, lmi_blocks={}, alpha=0.5, loops=[sys0], plant=(A, B))
    assert any("does nothing" in f for f in low.failures)
    ok = build_certificate(system=sys0, lmi_blocks={}, alpha=1.1, loops=[sys0], plant=(A, B))
    assert ok.passed and ok.stabilisable


def test_tiny_max_gain_never_returns_a_gain(plant2):
    with pytest.raises(SynthesisError, match=r"status '\w+'") as info:
        lmi.synthesize_nominal(plant2, LMIOptions(max_gain=1e-9, decay_rate=0.1))
    assert info.value.status == "infeasible"


@pytest.mark.parametrize("surge", [0.05, 0.1])
def test_low_speed_failure_is_named_infeasible_not_solver_error(model, surge):
    # B ~ U^2 made Clarabel stop with 'solver_error'.  Now the alpha -> inf limit
    # decides: the decay rate 0.1 1/s with ||K|| <= 20 is out of reach at these speeds
    # (the open-loop poles are slower than -0.1 and ||B|| ||K|| <= 20 ||B|| ~ 0.01-0.05).
    plant = model.linearize(surge=surge)
    assert np.all(np.linalg.eigvals(plant.A).real > -0.1)
    with pytest.raises(SynthesisError, match="B grows with U\\^2") as info:
        lmi.synthesize_perturbed(
            plant, DIST.Di, DIST.Do, LMIOptions(max_gain=20.0, decay_rate=0.1), T=guidance_T(surge)
        )
    assert info.value.status == "infeasible"
    # Without the decay rate the same speed has a certified gain (input/state scaling).
    res = lmi.synthesize_perturbed(
        plant, DIST.Di, DIST.Do, LMIOptions(max_gain=20.0, effort_weight=1.0), T=guidance_T(surge)
    )
    A_cl = plant.A + plant.B @ res.K @ guidance_T(surge)
    Cz = np.vstack([plant.C, res.K @ guidance_T(surge)])
    Dzw = np.vstack([DIST.Do, np.zeros((1, 3))])
    assert hinf_norm(A_cl, DIST.Di, Cz, Dzw) <= res.alpha * (1 + 1e-6)


def test_synthesis_error_pickles_with_its_fields():
    err = SynthesisError("x", status="infeasible", theorem=Theorem.UNCERTAIN)
    back = pickle.loads(pickle.dumps(err))
    assert (str(back), back.status, back.theorem) == ("x", "infeasible", Theorem.UNCERTAIN)


@pytest.mark.slow
def test_scs_fallback(plant2):
    # SCS (first-order) with a larger margin; the same certificate decides.
    opts = LMIOptions(max_gain=20.0, decay_rate=0.1)
    kw = dict(T=guidance_T(2.0))
    res = lmi.synthesize_perturbed(
        plant2, DIST.Di, DIST.Do, replace(opts, solver="SCS", eps=1e-6), **kw
    )
    assert res.solver == "SCS" and res.certificate.passed
    ref = lmi.synthesize_perturbed(plant2, DIST.Di, DIST.Do, opts, **kw)
    # Both minimise alpha under the same constraints; SCS's 1e-6 residuals and the larger
    # margin leave the gain within ~1e-2 relative (measured 5e-3 of max |K|).
    np.testing.assert_allclose(res.K, ref.K, rtol=2e-2)


# ----------------------------------------------------------------------------- caches, threads


def test_problem_is_reused_across_speeds_and_deterministic(model, plant2):
    kw = dict(T=guidance_T(2.0))
    opts = LMIOptions(max_gain=20.0)
    first = lmi.synthesize_uncertain(plant2, DIST.Di, DIST.Do, UNC.M, UNC.N, opts, **kw).K
    cache = lmi._cache()
    n_cached = len(cache)
    problems = {k: v.problem for k, v in cache.items()}
    p13 = model.linearize(surge=1.3)
    lmi.synthesize_uncertain(
        p13, DIST.Di, DIST.Do, UNC.M, UNC.N, LMIOptions(max_gain=20.0), T=guidance_T(1.3)
    )
    again = lmi.synthesize_uncertain(plant2, DIST.Di, DIST.Do, UNC.M, UNC.N, opts, **kw).K
    np.testing.assert_array_equal(first, again)
    assert len(cache) == n_cached  # no new problem for another surge speed
    assert all(cache[k].problem is p for k, p in problems.items())
    assert all(b.problem.is_dpp() for b in cache.values())
    lmi.clear_caches()
    assert len(lmi._cache()) == 0


@pytest.mark.slow
def test_concurrent_designs_match_sequential(model):
    # A shared cvxpy problem overwritten by another thread gave spurious
    # "certificate failed (solver status 'optimal')".  Truth: the sequential results.
    plants = [model.linearize(surge=U) for U in (1.0, 1.5, 2.0, 2.5)]
    jobs = [(i % 4, i % 3) for i in range(96)]  # 96 calls: enough overlap on 2 threads

    def one(job):
        plant, theorem = plants[job[0]], job[1]
        opts = LMIOptions(max_gain=20.0, decay_rate=0.1)
        kw = dict(T=guidance_T(plant.surge))
        if theorem == 0:
            return lmi.synthesize_nominal(plant, opts, **kw).K
        if theorem == 1:
            return lmi.synthesize_perturbed(plant, DIST.Di, DIST.Do, opts, **kw).K
        return lmi.synthesize_uncertain(
            plant, DIST.Di, DIST.Do, UNC.M, UNC.N, replace(opts, n_delta=2), **kw
        ).K

    sequential = {job: one(job) for job in set(jobs)}
    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(one, jobs))  # re-raises any spurious SynthesisError
    for job, K in zip(jobs, parallel, strict=True):
        # Each thread builds its own problem and solves without warm start (lmi._solve), so
        # the same data gives the same iterates: 1e-9 only absorbs summation-order noise.
        np.testing.assert_allclose(K, sequential[job], rtol=1e-9, atol=1e-12)
    # The workers' caches die with their threads (no registry leak); only this thread's stays.
    gc.collect()
    assert list(lmi._REGISTRY) == [lmi._cache()]


# ----------------------------------------------------------------------------- structure, input


def test_lmi_knows_nothing_of_guidance_or_scenarios():
    # The theorems only; policy (scenarios, guidance, defaults) is auvcas.design.policy.
    # auvcas/__init__ imports every module, so read lmi's own imports from its source.
    src = (REPO / "auvcas" / "design" / "lmi.py").read_text()
    imported = set(re.findall(r"^(?:from|import) (auvcas[\w.]*)", src, flags=re.M))
    assert imported == {
        "auvcas.design",
        "auvcas.design.options",
        "auvcas.design.certificate",
        "auvcas.core.errors",
    }
    assert re.search(r"^from auvcas.design import blocks as lmi_blocks$", src, flags=re.M)
    assert not hasattr(lmi, "guidance_transform") and not hasattr(lmi, "design")


def test_bad_inputs_raise_value_error_naming_them(plant2):
    with pytest.raises(ValueError, match="Di"):
        lmi.synthesize_perturbed(plant2, np.ones((2, 3)), DIST.Do)
    with pytest.raises(ValueError, match="Do"):
        lmi.synthesize_perturbed(plant2, DIST.Di, np.ones((1, 2)))
    with pytest.raises(ValueError, match="Di"):
        lmi.synthesize_perturbed(plant2, np.full((3, 3), np.nan), DIST.Do)
    with pytest.raises(ValueError, match="max_gain"):
        lmi.synthesize_nominal(plant2, LMIOptions(max_gain=-1.0))
    with pytest.raises(ValueError, match="decay_rate"):
        lmi.synthesize_nominal(plant2, LMIOptions(decay_rate=-0.1))
    with pytest.raises(ValueError, match="solver"):
        lmi.synthesize_nominal(plant2, LMIOptions(solver="MOSEK"))
    with pytest.raises(ValueError, match="alpha"):
        lmi.synthesize_nominal(plant2, LMIOptions(objective="feasibility"))
    with pytest.raises(ValueError, match="effort_weight"):
        lmi.synthesize_nominal(plant2, LMIOptions(effort_weight=-1.0))
    with pytest.raises(ValueError, match="alpha_slack"):
        lmi.synthesize_nominal(
            plant2, LMIOptions(objective="feasibility", alpha=1.0, alpha_slack=0.1)
        )
    with pytest.raises(ValueError, match="T"):
        lmi.synthesize_nominal(plant2, T=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="plant.A"):
        lmi.analyze_nominal(SimpleNamespace(A=np.ones((2, 3)), B=np.ones((2, 1)), C=np.ones(3)))


@pytest.mark.slow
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
