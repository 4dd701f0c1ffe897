"""The synthesis as named steps: every path through them ends in a gain checked from K alone.

``lmi._synthesize`` runs transform, scale, solve with fallbacks, centre, unscale, certify and
classify-failure steps.  Each path is exercised here: the three scenarios with the policy's
defaults (first solve, centring), the paper's feasibility mode (no centring, x-coordinates),
and a low-speed Theorem-4 design that only solves after the balanced retry.

Truth sources: closed loops rebuilt here from K with the guidance transform written out by
hand, eigenvalues by numpy, the independent Hamiltonian H-infinity norm
(:func:`auvcas.hinf_norm`, tested against closed forms in test_hinf_norm.py), fresh random
uncertainties for Theorem 4, ``K = W X^-1`` by a separate linear solve, the paper's printed
alpha values (paper_values.json) for the feasibility mode, and the centring relation
``alpha = (1 + slack) alpha_min``.
"""

from __future__ import annotations

import numpy as np
import pytest

from auvcas import hinf_norm
from auvcas.core.errors import SynthesisError
from auvcas.design import LMIOptions, lmi, policy
from auvcas.model.disturbance import DisturbanceModel, UncertaintyModel

DIST, UNC = DisturbanceModel(), UncertaintyModel()


def T_by_hand(U: float) -> np.ndarray:
    return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0 / U, 0.0, 1.0]])


def check_from_K_alone(plant, case: str, res, *, running_T, certified_T) -> None:
    """Rebuild the certified loop from K and check what the certificate claims."""
    K, rho = np.asarray(res.K), res.effort_weight
    # unscale step: K = W X^-1, X symmetric positive definite (1e-9: a 3x3 solve)
    np.testing.assert_allclose(K, np.linalg.solve(res.X, res.W.T).T, rtol=1e-9, atol=1e-12)
    assert np.allclose(res.X, res.X.T, atol=0) and np.min(np.linalg.eigvalsh(res.X)) > 0
    KT = K @ certified_T
    A_cl = plant.A + plant.B @ KT
    Bw = plant.B if case == "nominal" else DIST.Di
    Do = np.zeros((1, 1)) if case == "nominal" else DIST.Do
    Cz = np.vstack([plant.C, rho * KT]) if rho else plant.C
    Dzw = np.vstack([Do, np.zeros((1, Do.shape[1]))]) if rho else Do
    # certificate tolerance 1e-6: the LMI margin eps = 1e-7 and the norm's bisection
    assert hinf_norm(A_cl, Bw, Cz, Dzw) <= res.alpha * (1 + 1e-6)
    rate = res.decay_rate or 0.0
    assert np.max(np.linalg.eigvals(A_cl).real) < -rate
    assert np.max(np.linalg.eigvals(plant.A + plant.B @ K @ running_T).real) < 0
    if res.max_gain is not None:
        assert np.linalg.norm(K, 2) <= res.max_gain
    if case == "uncertain":  # Theorem 4 on fresh Delta, ||Delta||_2 <= 1 (seed not the cert's)
        rng = np.random.default_rng(2026)
        for _ in range(8):
            Delta = rng.standard_normal((UNC.M.shape[1], UNC.N.shape[0]))
            Delta /= max(1.0, np.linalg.norm(Delta, 2))
            A_d = A_cl + UNC.M @ Delta @ UNC.N
            assert hinf_norm(A_d, Bw, Cz, Dzw) <= res.alpha * (1 + 1e-6)


@pytest.mark.parametrize("case", policy.SCENARIOS)
def test_policy_defaults_path_first_solve_and_centring(model, case):
    plant = model.linearize(surge=2.0)
    res = policy.design(case, plant)
    T = T_by_hand(2.0)
    check_from_K_alone(plant, case, res, running_T=T, certified_T=T)
    # centre step: alpha is set to (1 + slack) alpha_min exactly, and only raised by it
    assert res.alpha == (1.0 + 1.0 * 0.05) * res.alpha_min
    assert res.options == LMIOptions.for_scenario(case)
    # the same options straight to the theorem give the same gain, bit for bit
    data = policy.scenario_data(case, plant)
    if case == "nominal":
        direct = lmi.synthesize_nominal(plant, res.options, T=T)
    elif case == "perturbed":
        direct = lmi.synthesize_perturbed(plant, data["Di"], data["Do"], res.options, T=T)
    else:
        args = (data["Di"], data["Do"], data["M"], data["N"])
        direct = lmi.synthesize_uncertain(plant, *args, res.options, T=T)
    assert np.array_equal(direct.K, res.K) and direct.alpha == res.alpha


@pytest.mark.parametrize("case", ["perturbed", "uncertain"])
def test_feasibility_mode_path_at_the_printed_alpha(model, paper_values, case):
    # The paper's way: the printed LMI (x coordinates, z = C x, no bound) at its printed alpha.
    alpha = paper_values["lmi_results"][case]["alpha"]
    plant = model.linearize(surge=2.0)
    opts = LMIOptions(objective="feasibility", alpha=alpha)
    if case == "uncertain":
        # Theorem 4 at the printed alpha = 167.8: its gain's running loop (w, q, theta, z) with
        # the guidance closed is unstable (a slowly growing oscillation, docs/paper-reading.md),
        # so the policy refuses it; the theorem path itself is checked from K alone below
        with pytest.raises(SynthesisError) as info:
            policy.design(case, plant, opts, coordinates="x")
        assert info.value.status == "unstable-running-loop"
        data = policy.scenario_data(case, plant)
        args = (data["Di"], data["Do"], data["M"], data["N"])
        res = lmi.synthesize_uncertain(plant, *args, opts, T=T_by_hand(2.0), transform_plant=False)
    else:
        res = policy.design(case, plant, opts, coordinates="x")
    assert res.alpha == alpha and res.alpha_min is None and res.objective == "feasibility"
    check_from_K_alone(plant, case, res, running_T=T_by_hand(2.0), certified_T=np.eye(3))


def test_balanced_retry_path_at_low_speed(model, monkeypatch):
    # At U = 0.25 m/s the Theorem-4 solve fails as given and succeeds once the state is
    # balanced (the scale step's fallback); the gain is still checked from K alone.
    plant = model.linearize(surge=0.25)
    seen = []
    real_scale = lmi._scale

    def spy(pb, balance):
        seen.append(balance)
        return real_scale(pb, balance)

    monkeypatch.setattr(lmi, "_scale", spy)
    # the theorem step itself (policy.design would go on to refuse this gain: its running
    # loop (w, q, theta, z) with the guidance closed is unstable at 0.25 m/s)
    data = policy.scenario_data("uncertain", plant)
    args = (data["Di"], data["Do"], data["M"], data["N"])
    opts = LMIOptions.for_scenario("uncertain", max_gain=1000.0)
    res = lmi.synthesize_uncertain(plant, *args, opts, T=T_by_hand(0.25))
    assert seen == [False, True]  # the retry was the path taken
    T = T_by_hand(0.25)
    check_from_K_alone(plant, "uncertain", res, running_T=T, certified_T=T)
