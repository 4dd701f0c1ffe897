"""Renamed public names stay importable from ``auvcas`` for one release, with a warning.

Truth source: the renamed object itself (identity), reached through its new home; the
warning text names the replacement so a user can fix the import.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import auvcas
from auvcas.sim.scenarios import DepthCommand, scenario

OLD_TO_NEW = sorted(auvcas._DEPRECATED.items())


@pytest.mark.parametrize(("old", "target"), OLD_TO_NEW, ids=[o for o, _ in OLD_TO_NEW])
def test_deprecated_alias_warns_and_is_the_new_object(old: str, target: tuple[str, str]) -> None:
    module, new = target
    with pytest.warns(DeprecationWarning, match=new):
        obj = getattr(auvcas, old)
    assert obj is getattr(importlib.import_module(module), new)
    assert old not in auvcas.__all__  # star imports do not warn


def test_unknown_attribute_still_raises() -> None:
    with pytest.raises(AttributeError, match="no_such_name"):
        auvcas.no_such_name  # noqa: B018


def test_scenario_schedule_is_a_warning_alias_of_depth_steps() -> None:
    cmd = DepthCommand(times=(0.0, 5.0), depths=(1.0, 3.0))
    with pytest.warns(DeprecationWarning, match="depth_steps"):
        sc = scenario("nominal", gain=(1.0, 1.0, 1.0), schedule=cmd)
    assert sc.depth_steps == cmd
    with pytest.warns(DeprecationWarning, match="depth_steps"):
        assert sc.schedule is sc.depth_steps


def test_renamed_keyword_is_accepted_with_a_warning() -> None:
    from auvcas.core.paper import paper_gain

    # truth: the same call with the new keyword (the paper's Table 2 gain either way)
    with pytest.warns(DeprecationWarning, match="case="):
        old = paper_gain(scenario="perturbed")
    np.testing.assert_array_equal(old, paper_gain(case="perturbed"))


def test_renamed_keyword_twice_is_a_type_error() -> None:
    from auvcas.core.paper import paper_gain

    with pytest.raises(TypeError, match="both 'scenario' and 'case'"):
        paper_gain(scenario="perturbed", case="nominal")


SUBMODULE_ALIASES = [
    ("auvcas.campaign", "sample_campaign"),
    ("auvcas.campaign.draws", "SAMPLED_FIELDS"),
    ("auvcas.sim", "DepthSchedule"),
    ("auvcas.sim.sampled", "REALISM_SCENARIOS"),
    ("auvcas.sim.scenarios", "DepthSchedule"),
    ("auvcas.codegen", "batch_library"),
    ("auvcas.codegen.batch_lib", "batch_library"),
]


@pytest.mark.parametrize(("module", "old"), SUBMODULE_ALIASES)
def test_old_names_also_warn_where_they_were_defined(module: str, old: str) -> None:
    home, new = auvcas._DEPRECATED[old]
    with pytest.warns(DeprecationWarning, match=new):
        obj = getattr(importlib.import_module(module), old)
    assert obj is getattr(importlib.import_module(home), new)
