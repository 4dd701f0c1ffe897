"""auvcas.design: the scenario policy (defaults, disturbance choice, guidance coordinates).

Truth sources: closed loops rebuilt here from K alone with the guidance transform written out
by hand (Theorem 1 linearised), the independent auvcas.hinf_norm, the documented defaults, and
the criterion the default effort weight was chosen by (auvcas.design.policy module docstring).
"""

from __future__ import annotations

import numpy as np
import pytest

from auvcas import SynthesisError, hinf_norm
from auvcas.design import LMIOptions
from auvcas.design import policy as design
from auvcas.design.lmi import Theorem
from auvcas.model.disturbance import DisturbanceModel, UncertaintyModel

DIST = DisturbanceModel()


@pytest.fixture(scope="module")
def plant2(model):
    return model.linearize(surge=2.0)


def T_by_hand(U: float) -> np.ndarray:
    return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0 / U, 0.0, 1.0]])


def test_guidance_transform_is_the_linearised_guidance_error():
    # theta_D contains atan(w/U) ~ w/U: e3 = theta - w/U.  Closed form, exact.
    np.testing.assert_array_equal(design.guidance_transform(3, 2.0), T_by_hand(2.0))
    x = np.array([0.2, -0.1, 0.05])
    assert (design.guidance_transform(3, 0.5) @ x)[2] == pytest.approx(0.05 - 0.2 / 0.5)
    with pytest.raises(ValueError, match="surge"):
        design.guidance_transform(3, 0.0)
    with pytest.raises(ValueError, match="n = 4"):
        design.guidance_transform(4, 1.0)


@pytest.fixture(scope="module")
def defaults(plant2):
    return {name: design.design(name, plant2) for name in design.SCENARIOS}


@pytest.mark.parametrize("scenario", design.SCENARIOS)
def test_defaults_certify_the_running_loop(plant2, defaults, scenario):
    res = defaults[scenario]
    K, T = res.K, T_by_hand(2.0)
    rho = design.DEFAULT_EFFORT_WEIGHT
    assert res.effort_weight == rho and res.max_gain == 20.0 and res.decay_rate == 0.1
    data = design.scenario_data(scenario, plant2)
    A_cl = plant2.A + plant2.B @ K @ T
    Cz = np.vstack([plant2.C, rho * K @ T])
    Dzw = np.vstack([data["Do"], np.zeros((1, data["Do"].shape[1]))])
    assert hinf_norm(A_cl, data["Di"], Cz, Dzw) <= res.alpha * (1 + 1e-6)  # certificate tol
    assert np.max(np.linalg.eigvals(A_cl).real) < -0.1  # decay rate of the certified loop
    assert np.all(np.linalg.eigvals(plant2.A + plant2.B @ K).real < 0)  # u = K x too
    assert (
        res.theorem
        is {
            "nominal": Theorem.NOMINAL,
            "perturbed": Theorem.PERTURBED,
            "uncertain": Theorem.UNCERTAIN,
        }[scenario]
    )
    assert res.extras["scenario"] == scenario and res.extras["guidance_surge"] == 2.0


@pytest.mark.parametrize("scenario", design.SCENARIOS)
def test_default_effort_weight_leaves_the_gain_bound_inactive(defaults, scenario):
    # Criterion of the default design (auvcas.design.policy): ||K|| <= 0.8 max_gain and the
    # gain-bound LMI blocks have a margin of at least 100 eps (a riding bound sits at ~eps).
    res = defaults[scenario]
    assert np.linalg.norm(res.K, 2) <= 0.8 * res.max_gain
    gb = [v for k, v in res.certificate.lmi_margins.items() if k.startswith("gain bound")]
    assert len(gb) == 2 and min(gb) >= 100 * res.eps
    assert res.alpha == pytest.approx((1 + design.DEFAULT_ALPHA_SLACK) * res.alpha_min)


def test_paper_form_rides_the_bound(plant2):
    # Why the defaults changed: min-alpha with z = C x puts ||K|| on the bound (>= 95 %).
    res = design.design(
        "perturbed",
        plant2,
        LMIOptions.for_scenario("perturbed", effort_weight=0.0, alpha_slack=None),
    )
    assert np.linalg.norm(res.K, 2) >= 0.95 * 20.0
    assert res.certificate.feedthrough_norm / res.alpha >= 0.99  # paper-reading


def test_coordinates_x_rejects_an_unstable_running_loop(plant2):
    # The printed LMI's min-alpha gain at the bound: A + B K fine, A + B K T unstable.
    with pytest.raises(SynthesisError) as info:
        design.design(
            "perturbed",
            plant2,
            LMIOptions.for_scenario("perturbed", effort_weight=0.0, alpha_slack=None),
            coordinates="x",
        )
    assert info.value.status == "unstable-running-loop"
    plain = design.design(
        "perturbed",
        plant2,
        LMIOptions.for_scenario("perturbed", effort_weight=0.0, alpha_slack=None),
        guidance=False,
    )
    K = plain.K  # same LMI, but a gain for u = K x: not rejected, and its A + B K T is unstable
    assert np.max(np.linalg.eigvals(plant2.A + plant2.B @ K @ T_by_hand(2.0)).real) > 0
    assert plain.certificate.loop == "A + B K" and "A + B K T" not in plain.certificate.loops


def test_scenario_data_follows_spec_section_4(plant2):
    nom = design.scenario_data("nominal", plant2)
    np.testing.assert_array_equal(nom["Di"], plant2.B)
    np.testing.assert_array_equal(nom["Do"], np.zeros((1, 1)))
    unc = design.scenario_data("uncertain", plant2)
    np.testing.assert_array_equal(unc["Di"], DIST.Di)
    np.testing.assert_array_equal(unc["N"], UncertaintyModel().N)
    other = DisturbanceModel(W_u=0.02)
    assert design.scenario_data("perturbed", plant2, disturbance=other)["Do"][0, 1] == 0.02


def test_bad_input(plant2):
    with pytest.raises(ValueError, match="scenario"):
        design.design("stormy", plant2)
    with pytest.raises(ValueError, match="coordinates"):
        design.design("nominal", plant2, coordinates="z")
    with pytest.raises(ValueError, match="plant.surge"):
        design.design("nominal", type("P", (), {"A": plant2.A, "B": plant2.B, "C": plant2.C}))


def test_inaccurate_minimisation_still_centres_to_a_certified_gain():
    """Nominal at U = 2.25 m/s: Clarabel ends the alpha minimisation 'optimal_inaccurate'
    (seen through `auvcas bench`); the centring feasibility solve placed from its estimate
    must end 'optimal' and the gain pass the independent certificate."""
    import auvcas
    from auvcas.design.policy import design as make

    plant = auvcas.DivingPlaneModel(auvcas.paper_vehicle()).linearize(surge=2.25)
    res = make("nominal", plant)
    assert res.status == "optimal" and res.certificate.passed
    sys_ = res.certificate.system
    norm = auvcas.hinf_norm(sys_.A_cl, sys_.B_w, sys_.C_z, sys_.D_zw)
    assert norm <= res.alpha * (1 + 1e-6)  # the bound holds by an independent method
