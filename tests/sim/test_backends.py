"""The backend registry and the one place a run is prepared.

Truth sources: the backend names of :class:`auvcas.core.names.BackendName` (what the CLI
offers), the argparse parsers themselves, the LMI entry points (``design``,
``resolve_gain``) replaced by ones that fail, to show that no SDP is solved behind a
default argument, and a time grid written out by hand.
"""

from __future__ import annotations

import inspect
import re

import numpy as np
import pytest

from auvcas.cli import build_parser
from auvcas.control.foftsmc import FOFTSMC
from auvcas.core.names import DEFAULT_BACKEND, BackendName
from auvcas.core.paper import paper_gain
from auvcas.sim import closed_loop, scenarios
from auvcas.sim.backends import BACKENDS, Backend, backend
from auvcas.sim.closed_loop import MAX_STEPS, build_closed_loop, prepare_run
from auvcas.sim.sampled import simulate_realistic
from auvcas.sim.scenarios import scenario
from auvcas.sim.simulation import simulate


def test_registry_is_the_list_of_names():
    """One registry: its keys are the BackendName values, in order, and each entry is a
    Backend object whose name is its key."""
    assert list(BACKENDS) == [str(n) for n in BackendName]
    for name, be in BACKENDS.items():
        assert isinstance(be, Backend) and be.name == name and backend(name) is be


def test_cli_choices_are_the_registry():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for command in ("simulate", "reproduce"):
        opt = next(a for a in sub.choices[command]._actions if a.dest == "backend")
        assert list(opt.choices) == list(BACKENDS), command
        assert opt.default == DEFAULT_BACKEND, command


def test_continuous_and_sampled_loops_share_one_default():
    for fn in (simulate, simulate_realistic):
        assert inspect.signature(fn).parameters["backend"].default == DEFAULT_BACKEND


@pytest.mark.parametrize("bad", ["euler", "C", "", None, 3])
def test_unknown_backend_names_the_valid_ones(bad):
    with pytest.raises(ValueError, match="valid backends: c, rk4, cvodes"):
        backend(bad)


@pytest.fixture
def no_lmi(monkeypatch):
    """Any gain resolution or LMI solve fails the test."""

    def fail(*args, **kwargs):
        raise AssertionError("an LMI gain was asked for")

    monkeypatch.setattr(scenarios, "design", fail)
    monkeypatch.setattr(scenarios, "resolve_gain", fail)
    monkeypatch.setattr(closed_loop, "resolve_gain", fail)


def test_closed_loop_needs_a_controller_and_solves_nothing(no_lmi):
    sc = scenario("perturbed", duration=1.0)  # no gain: resolve_gain would solve an SDP
    with pytest.raises(ValueError, match="needs a controller"):
        build_closed_loop(sc, None)
    cl = build_closed_loop(sc, FOFTSMC())
    assert cl.controller.name == "foftsmc"


def test_prepare_run_checks_before_it_builds(no_lmi):
    """Bad times fail before the default controller is resolved (no LMI solve)."""
    sc = scenario("perturbed", duration=1.0)
    for kw, msg in (({"dt": -0.01}, "dt must be > 0"), ({"dt": 2.0}, "dt must be <= duration"),
                    ({"dt": 1e-9}, re.escape(f"limit of {MAX_STEPS:.0e} steps")),
                    ({"dt": 0.03, "control_rate": 10.0}, "not a whole multiple")):  # fmt: skip
        with pytest.raises(ValueError, match=msg):
            prepare_run(sc, None, **kw)


def test_prepare_run_grid_and_speeds():
    """The grid of a 1-s run at dt = 0.25 s and its 2N + 1 stage speeds (written out)."""
    sc = scenario("nominal", gain=paper_gain("nominal"), duration=1.0)
    run = prepare_run(sc, None, dt=0.25)
    np.testing.assert_array_equal(run.grid.t, [0.0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_array_equal(run.speeds, np.full(9, 2.0))  # the paper's constant 2 m/s
    np.testing.assert_array_equal(run.loop.controller.K, paper_gain("nominal"))
    assert run.control_steps is None and run.dt == 0.25 and run.duration == 1.0
