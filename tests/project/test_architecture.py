"""The package's architecture, checked: the import-linter contracts of pyproject.toml
(layers, forbidden imports) and no import cycle between any two modules of ``auvcas``."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_import_linter_contracts_hold():
    # Through the interpreter running the tests, so an unactivated venv still finds it
    # (the test extra installs import-linter; without it this is a failure, not a skip).
    code = "import sys; from importlinter.cli import lint_imports_command as c; sys.exit(c())"
    run = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=False
    )
    assert run.returncode == 0, run.stdout[-3000:]
    assert "broken" not in run.stdout.split("Contracts:")[-1].replace("0 broken", "")


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of the directed graph as a list of nodes, or None (iterative DFS)."""
    WHITE, GREY, BLACK = 0, 1, 2
    color = dict.fromkeys(graph, WHITE)
    for root in graph:
        if color[root] != WHITE:
            continue
        stack = [(root, iter(sorted(graph[root])))]
        path = [root]
        color[root] = GREY
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                color[node] = BLACK
                stack.pop()
                path.pop()
            elif color.get(nxt) == GREY:
                return path[path.index(nxt) :] + [nxt]
            elif color.get(nxt) == WHITE:
                color[nxt] = GREY
                stack.append((nxt, iter(sorted(graph[nxt]))))
                path.append(nxt)
    return None


def test_cycle_finder_finds_a_planted_cycle():
    """The checker itself: a graph with a cycle is caught, an acyclic one passes."""
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_no_import_cycle_in_the_package():
    grimp = pytest.importorskip("grimp")  # installed with import-linter
    g = grimp.build_graph("auvcas", include_external_packages=False)
    mods = {m for m in g.modules if m != "auvcas"}  # the root re-exports everything
    graph = {m: {d for d in g.find_modules_directly_imported_by(m) if d in mods} for m in mods}
    assert _cycle(graph) is None, f"import cycle: {' -> '.join(_cycle(graph))}"


@pytest.mark.slow
def test_import_and_cli_from_a_folder_holding_a_clone(tmp_path):
    """A folder named ``auvcas`` in the working directory (a clone) must not shadow the
    installed package: ``import auvcas`` gives the real package, package data loads."""
    (tmp_path / "auvcas" / "auvcas").mkdir(parents=True)  # a clone's layout, no __init__
    code = (
        "import auvcas, auvcas.core.paper; assert auvcas.__file__ is not None, 'namespace package';"
        "auvcas.core.paper.load_paper_values(); print('ok')"
    )
    run = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=False
    )
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-2000:]
    cli = subprocess.run(
        [sys.executable, "-m", "auvcas", "bench", "--help"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert cli.returncode == 0 and "usage" in cli.stdout, cli.stderr[-2000:]
