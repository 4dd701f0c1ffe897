"""A standalone C project of one mission: generated sources, a ``main`` and a Makefile.

:func:`write_mission_project` writes the closed-loop C of :mod:`auvcas.codegen.mission_lib`, the
model family's dynamics, the ``mission.c`` and Makefile templates (package data
``auvcas/export/c``) and a generated ``mission_data.h`` with the run's numbers (initial
state, controller and plant parameter vectors, depth command, speed-profile knots);
``make`` builds ``mission``, which prints the final state.  It equals ``auvcas.simulate(...,
backend="rk4")`` of the same scenario; :func:`build_standalone_mission` writes, builds
(``make``) and runs it and compares its final state with the Python RK4 backend.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from auvcas.codegen import compiler as codegen
from auvcas.codegen.mission_lib import closed_loop_sources
from auvcas.control.base import Controller
from auvcas.core._io import atomic_write_bytes
from auvcas.core._validate import positive_float
from auvcas.core.errors import CodegenError
from auvcas.core.names import DEFAULT_DT
from auvcas.model.dynamics import model_family
from auvcas.sim.closed_loop import _SNAP, DIVERGED_LIMIT, ClosedLoop, check_steps, prepare_run
from auvcas.sim.metrics import MAX_DEPTH_ERROR_M, MAX_PITCH_RAD
from auvcas.sim.scenarios import Scenario
from auvcas.sim.scenarios import scenario as make_scenario
from auvcas.sim.simulation import simulate

__all__ = [
    "MissionProject",
    "StandaloneMission",
    "build_standalone_mission",
    "write_mission_project",
]


@dataclass(frozen=True)
class MissionProject:
    """Files written by :func:`write_mission_project`.

    Attributes
    ----------
    folder : pathlib.Path
    files : tuple of str
        Names of the files written.
    n_steps : int
        Number of RK4 steps of the mission.
    """

    folder: Path
    files: tuple[str, ...]
    n_steps: int


def _c_array(name: str, values: np.ndarray) -> str:
    vals = ", ".join(repr(float(v)) for v in np.asarray(values, float).ravel())
    return f"static const double {name}[{max(np.size(values), 1)}] = {{{vals or '0.0'}}};"


#: Package data of the project (``auvcas/export/c``): the mission's ``main`` and its Makefile.
_TEMPLATES = {"mission.c": "mission.c", "Makefile": "mission.mk"}


def _templates() -> dict[str, str]:
    pkg = resources.files("auvcas.export") / "c"
    return {name: (pkg / src).read_text() for name, src in _TEMPLATES.items()}


def _mission_data(cl: ClosedLoop, dt: float, n: int) -> str:
    """``mission_data.h``: the run's numbers, read by the ``mission.c`` template."""
    sc = cl.scenario
    return f"""\
/* mission_data.h: the {sc.name} mission of auvcas (generated).
 * {n} RK4 steps of dt = {dt!r} s from x0 = {list(sc.x0)!r}. */
#ifndef AUVCAS_MISSION_DATA_H
#define AUVCAS_MISSION_DATA_H

#define MISSION_NAME {json.dumps(sc.name)}
#define N_STEPS {n}LL
#define N_SEG {len(sc.depth_steps.times)}
#define N_KNOTS {len(sc.profile.knots)}
#define SNAP {_SNAP!r}
#define MAX_PITCH_RAD {MAX_PITCH_RAD!r}
#define MAX_DEPTH_ERROR_M {MAX_DEPTH_ERROR_M!r}
static const double DT = {dt!r};
{_c_array("X0", cl.X0)}
{_c_array("PC", cl.pc)}
{_c_array("PP", cl.pp)}
{_c_array("U_TIMES", sc.profile.times)}
{_c_array("U_SPEEDS", sc.profile.speeds)}
{_c_array("TIMES", np.array(sc.depth_steps.times))}
{_c_array("DEPTHS", np.array(sc.depth_steps.depths))}

#endif
"""


def write_mission_project(
    out: str | Path,
    scenario: Scenario | None = None,
    controller: Controller | None = None,
    dt: float = DEFAULT_DT,
) -> MissionProject:
    """Write a standalone C project of a mission (default: the nominal scenario).

    Files: ``dynamics.c/.h`` (the model family, ``dynamics(x, delta, U, v)`` with the
    vehicle coefficients ``v`` an input), ``auvcas_cl.c/.h`` (closed-loop RK4 step and
    output), ``auvcas_loop.c/.h`` and ``auvcas_config.h`` (the mission loop),
    ``mission.c`` (the ``main`` template) with ``mission_data.h`` (the run's numbers:
    vehicle coefficients and gains in ``PC``/``PP``, the speed profile ``U(t)`` as knots)
    and a ``Makefile``.
    ``make -C out`` builds ``out/mission``, which prints ``w q theta z`` of the final
    state as its last line (``%.17g``); it equals
    ``auvcas.simulate(scenario, backend="rk4", dt=dt)``.

    Raises
    ------
    ValueError
        Bad ``dt`` or a duration that is not a whole number of steps.
    auvcas.CodegenError
        If the folder cannot be written.
    """
    sc = make_scenario("nominal") if scenario is None else scenario
    dt = positive_float("dt", dt)
    check_steps(dt, sc.duration)
    n = round(sc.duration / dt)
    if n < 1 or abs(n - sc.duration / dt) > 1e-9 * n:
        raise ValueError(f"duration {sc.duration:g} s must be a whole number of steps dt={dt!r}")
    cl = prepare_run(sc, controller, dt=dt).loop
    folder = Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        files = closed_loop_sources(cl.step, cl.output, DIVERGED_LIMIT, cl.signals)
        files.update(codegen.generate([model_family().dynamics], "dynamics"))
        files.update(_templates())
        files["mission_data.h"] = _mission_data(cl, dt, n)
        for name, text in files.items():
            atomic_write_bytes(folder / name, text.encode())
    except OSError as exc:
        raise CodegenError(f"cannot write C project to {folder}: {exc}") from None
    return MissionProject(folder=folder, files=tuple(sorted(files)), n_steps=n)


# --------------------------------------------------------------------------- standalone C


@dataclass(frozen=True)
class StandaloneMission:
    """The ``auvcas codegen`` project, built with ``make`` and run.

    Attributes
    ----------
    folder : pathlib.Path
        Project folder.
    files : tuple of str
        Files :func:`write_mission_project` wrote.
    stdout : str
        What ``mission`` printed.
    final_state_c : numpy.ndarray, shape (4,)
        Its last line, ``w q theta z`` (m/s, rad/s, rad, m).
    final_state_python : numpy.ndarray, shape (4,)
        Final state of ``auvcas.simulate(scenario, backend="rk4", dt=dt)``.
    max_abs_diff : float
        ``max |final_state_c - final_state_python|``.
    """

    folder: Path
    files: tuple[str, ...]
    stdout: str
    final_state_c: np.ndarray
    final_state_python: np.ndarray
    max_abs_diff: float

    def summary(self) -> str:
        """Files written, the program's output and the comparison with Python RK4."""
        return "\n".join(
            [
                f"{len(self.files)} files in {self.folder}: {', '.join(self.files)}",
                "mission printed:",
                *("  " + line for line in self.stdout.strip().splitlines()),
                f"final state, C program:  {np.array2string(self.final_state_c, precision=12)}",
                f"final state, Python rk4: "
                f"{np.array2string(self.final_state_python, precision=12)}",
                f"max |difference|: {self.max_abs_diff:.3e}",
            ]
        )


def build_standalone_mission(
    out: str | Path,
    scenario: Any = None,
    *,
    dt: float = DEFAULT_DT,
    write: bool = True,
    controller: Controller | None = None,
) -> StandaloneMission:
    """Write the C mission project (``auvcas codegen``), ``make`` it, run it, compare.

    Parameters
    ----------
    out : path-like
        Project folder (created).
    scenario : Scenario, optional
        Default: the nominal scenario (what ``auvcas codegen`` writes).  Also the mission
        the Python RK4 reference runs.
    dt : float
        RK4 step [s] (must be the project's step when ``write=False``).
    controller : Controller, optional
        The mission's controller (default: H-inf with the scenario's gain).
    write : bool
        True: write the project first (:func:`write_mission_project`).
        False: build the project already in ``out`` (e.g. written by ``auvcas codegen
        --out``).

    Returns
    -------
    StandaloneMission

    Raises
    ------
    auvcas.CodegenError
        No ``make``, the build failed, or the program failed / printed no state.
    """
    sc = make_scenario("nominal") if scenario is None else scenario
    make = shutil.which("make")
    if make is None:
        raise CodegenError("'make' not found: cannot build the standalone mission")
    dt = positive_float("dt", dt)
    folder = Path(out)
    if write:
        files = write_mission_project(folder, sc, controller, dt=dt).files
    elif not (folder / "Makefile").is_file():
        raise CodegenError(f"no Makefile in {folder}: write the project first (auvcas codegen)")
    else:
        files = tuple(sorted(p.name for p in folder.iterdir() if p.is_file()))
    build = subprocess.run([make, "-C", str(folder)], capture_output=True, text=True)
    if build.returncode != 0:
        raise CodegenError(f"make failed ({build.returncode}): {build.stderr.strip()[-500:]}")
    run = subprocess.run([str(folder / "mission")], capture_output=True, text=True)
    lines = run.stdout.strip().splitlines()
    if run.returncode != 0 or not lines:
        raise CodegenError(f"mission failed ({run.returncode}): {run.stderr.strip()[-500:]}")
    try:
        final_c = np.array([float(v) for v in lines[-1].split()])
    except ValueError:
        raise CodegenError(f"mission printed no final state: {lines[-1]!r}") from None
    if final_c.shape != (4,):
        raise CodegenError(f"mission printed {final_c.size} numbers, expected 4")
    final_py = simulate(sc, controller, backend="rk4", dt=dt).x[-1].copy()
    return StandaloneMission(
        folder=folder,
        files=files,
        stdout=run.stdout,
        final_state_c=final_c,
        final_state_python=final_py,
        max_abs_diff=float(np.max(np.abs(final_c - final_py))),
    )
