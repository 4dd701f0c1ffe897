"""Scenarios and the depth schedule (paper-reading); truth: the paper's printed depth profile."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from auvcas.core.errors import SynthesisError
from auvcas.core.paper import paper_gain
from auvcas.model.disturbance import DisturbanceModel, UncertaintyModel
from auvcas.sim.scenarios import SCENARIO_NAMES, DepthCommand, Scenario, resolve_gain, scenario


def test_schedule_matches_paper_profile(paper_values):
    prof = paper_values["depth_profile"]
    sch = DepthCommand()
    for (a, b), d in zip(prof["segments_s"], prof["depth_m"], strict=True):
        # exact: piecewise-constant command, sampled inside and at the left edge of each segment
        assert sch.at(a) == d
        assert sch.at(0.5 * (a + b)) == d
        assert sch.at(np.nextafter(b, -np.inf)) == d or b == 600
    assert sch.at(600.0) == 6.0
    assert sch.at(-1.0) == 2.0  # before the first switching time the first depth holds


def test_schedule_vectorised_and_steps():
    sch = DepthCommand()
    t = np.array([[0.0, 199.9], [200.0, 450.0]])
    np.testing.assert_array_equal(sch.at(t), [[2.0, 2.0], [8.0, 6.0]])  # exact lookup
    steps = sch.steps(600.0)
    assert [(s.start, s.end, s.from_depth, s.to_depth) for s in steps] == [
        (0.0, 200.0, 0.0, 2.0),
        (200.0, 400.0, 2.0, 8.0),
        (400.0, 600.0, 8.0, 6.0),
    ]
    assert [s.size for s in steps] == [2.0, 6.0, 2.0]
    short = sch.steps(250.0)  # a shorter mission truncates the last step, drops later ones
    assert [(s.start, s.end) for s in short] == [(0.0, 200.0), (200.0, 250.0)]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"times": (0.0, 0.0), "depths": (1.0, 2.0)},
        {"times": (0.0, 1.0), "depths": (1.0,)},
        {"times": (), "depths": ()},
        {"times": (0.0,), "depths": (float("nan"),)},
    ],
)
def test_schedule_rejects_bad_input(kwargs):
    with pytest.raises(ValueError):
        DepthCommand(**kwargs)


def test_presets_follow_spec_section_4(paper_values):
    nom, per, unc = (scenario(n) for n in SCENARIO_NAMES)
    assert nom.disturbance is None and nom.uncertainty is None
    assert per.disturbance == DisturbanceModel() and per.uncertainty is None
    assert unc.disturbance == DisturbanceModel()
    np.testing.assert_array_equal(unc.uncertainty.N, paper_values["lmi_results"]["uncertain"]["N"])
    np.testing.assert_array_equal(unc.uncertainty.M, np.eye(3))
    for sc in (nom, per, unc):
        assert sc.surge == paper_values["operating_point"]["surge_speed_m_s"]
        assert sc.x0[:3] == tuple(paper_values["operating_point"]["x0_w_q_theta"])
        assert sc.x0[3] == 0.0 and sc.duration == 600.0
        assert sc.guidance.K_z == paper_values["operating_point"]["backstepping_gain"]


def test_default_design_plant_is_jacobian_at_origin(model):
    sc = scenario("perturbed", surge=1.5)
    ref = model.linearize(surge=1.5, point=(0, 0, 0), method="jacobian")
    np.testing.assert_array_equal(sc.plant.A, ref.A)  # same CasADi evaluation: exact
    np.testing.assert_array_equal(sc.plant.B, ref.B)


def test_overrides_and_replace():
    K = paper_gain("perturbed")
    sc = scenario("perturbed", gain=K, surge=1.5)
    np.testing.assert_array_equal(sc.gain, K)
    sc2 = dataclasses.replace(sc, surge=2.5, uncertainty=UncertaintyModel())
    assert sc2.surge == 2.5 and sc2.uncertainty is not None and sc2.name == "perturbed"
    np.testing.assert_array_equal(resolve_gain(sc2), K)  # a given gain is used as is


@pytest.mark.parametrize(
    "kwargs",
    [
        {"gain": (1.0, 2.0)},
        {"gain": (1.0, float("inf"), 2.0)},
        {"surge": 0.0},
        {"duration": -1.0},
        {"x0": (0.0, 0.0, 0.0)},
        {"bogus": 1},
    ],
)
def test_bad_overrides_raise(kwargs):
    with pytest.raises(ValueError):
        scenario("nominal", **kwargs)


def test_unknown_scenario_lists_names():
    with pytest.raises(ValueError, match="nominal, perturbed, uncertain"):
        scenario("stormy")
    with pytest.raises(ValueError):
        Scenario(name="stormy")


def test_gain_from_lmi_layer_or_clear_error():
    sc = scenario("perturbed")
    try:
        import auvcas.design.lmi  # noqa: F401
    except ImportError:
        with pytest.raises(SynthesisError, match="gain"):
            resolve_gain(sc)
        return
    K = resolve_gain(sc)
    # truth: paper-reading convention u = K x, so A + B K must be Hurwitz for a synthesised gain
    eig = np.linalg.eigvals(sc.plant.A + sc.plant.B @ K.reshape(1, 3))
    assert np.all(eig.real < 0)
    assert resolve_gain(sc) is K  # cached, not re-solved
    assert resolve_gain(auvcas.scenario("perturbed")) is K  # keyed on values, not identity
    assert not hasattr(auvcas.scenario("perturbed"), "K")  # no SDP behind an attribute


def test_library_design_point_default_is_the_cli_default():
    # one rule, "auto": the origin for the paper's own coefficients, the trim otherwise
    import argparse
    import dataclasses

    from auvcas.cli._vehicle_arg import design_point_from_args
    from auvcas.model.presets import remus100
    from auvcas.model.vehicle import paper_vehicle
    from auvcas.sim.scenarios import scenario

    renamed = dataclasses.replace(paper_vehicle(), name="my-paper")
    for v, want in ((paper_vehicle(), None), (renamed, None), (remus100(), "trim")):
        cli = design_point_from_args(argparse.Namespace(design_point="auto"), v)
        assert scenario("perturbed", vehicle=v).design_point == cli == want
    assert scenario("perturbed", vehicle=remus100(), design_point="origin").design_point is None
