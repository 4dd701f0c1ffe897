"""``auvcas.core.names`` is the one home of names and defaults: every other copy is it.

Truth source: the paper's case list (Section 5: nominal, perturbed, uncertain), the
registries that actually run (the realism preset dict, the backend tuple), and argparse's
own parsers for the CLI.
"""

from __future__ import annotations

import pytest

from auvcas.cli import build_parser
from auvcas.core import names
from auvcas.design import policy
from auvcas.sim import backends, sampled, scenarios
from auvcas.studies import reproduce


def test_scenario_names_are_the_papers_cases_and_shared() -> None:
    assert names.SCENARIO_NAMES == ("nominal", "perturbed", "uncertain")
    for copy in (scenarios.SCENARIO_NAMES, policy.SCENARIOS, reproduce.SCENARIOS):
        assert copy is names.SCENARIO_NAMES


def test_backend_and_preset_lists_are_the_registries() -> None:
    assert tuple(backends.BACKENDS) == names.BACKEND_NAMES
    assert tuple(sampled.REALISM_PRESETS) == names.REALISM_PRESET_NAMES


@pytest.mark.parametrize("command", ["simulate", "design", "schedule", "montecarlo"])
def test_every_scenario_option_has_the_same_choices_and_help(command: str) -> None:
    sub = build_parser()._subparsers._group_actions[0].choices[command]  # type: ignore[union-attr]
    (action,) = [a for a in sub._actions if "--scenario" in a.option_strings]
    assert tuple(action.choices) == names.SCENARIO_NAMES
    assert action.help.startswith("paper case: nominal, perturbed (D_i omega(t))")
