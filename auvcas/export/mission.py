"""A standalone C project of one mission: generated sources, a ``main`` and a Makefile.

:func:`write_mission_project` writes the closed-loop C of :mod:`auvcas.codegen.mission_lib`, the
model family's dynamics, and a ``mission.c`` whose numbers (initial state, controller and
plant parameter vectors, depth command, speed-profile knots) are the run's; ``make``
builds ``mission``, which prints the final state.  It equals ``auvcas.simulate(...,
backend="rk4")`` of the same scenario; :func:`build_standalone_mission` writes, builds
(``make``) and runs it and compares its final state with the Python RK4 backend.
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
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
from auvcas.sim.metrics import MAX_DEPTH_ERROR_M, MAX_PITCH_RAD
from auvcas.sim.scenarios import Scenario
from auvcas.sim.scenarios import scenario as make_scenario
from auvcas.sim.simulation import (
    DIVERGED_LIMIT,
    ClosedLoop,
    build_closed_loop,
    check_steps,
    simulate,
)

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


def _mission_main(cl: ClosedLoop, dt: float, n: int) -> str:
    sc = cl.scenario
    return f"""\
/* mission.c: the {sc.name} mission of auvcas as a standalone program (generated).
 * {n} RK4 steps of dt = {dt!r} s from x0 = {list(sc.x0)!r}; prints the final state
 * "w q theta z" (m/s, rad/s, rad, m) on its last line.  Exit status 0; 3 when the run
 * diverged or left the envelope |theta| <= {MAX_PITCH_RAD!r} rad, |z - z_ref| <=
 * {MAX_DEPTH_ERROR_M!r} m (auvcas's "unbounded", said on stderr); 1 or 2 on a failure. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "auvcas_loop.h"

#define N_STEPS {n}LL
#define N_SEG {len(sc.depth_steps.times)}
#define N_KNOTS {len(sc.profile.knots)}
#define SNAP 1e-06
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

/* surge speed U(t): piecewise-linear through the knots, constant outside (auvcas.SpeedProfile) */
static double speed_at(double t) {{
  int i;
  if (t <= U_TIMES[0]) return U_SPEEDS[0];
  for (i = 1; i < N_KNOTS; ++i)
    if (t < U_TIMES[i])
      return U_SPEEDS[i - 1] + (U_SPEEDS[i] - U_SPEEDS[i - 1]) * (t - U_TIMES[i - 1]) /
                                   (U_TIMES[i] - U_TIMES[i - 1]);
  return U_SPEEDS[N_KNOTS - 1];
}}

static double depth_at(double t) {{
  int i, idx = 0;
  for (i = 0; i < N_SEG; ++i)
    if (TIMES[i] <= t) idx = i;
  return DEPTHS[idx];
}}

int main(void) {{
  long long k, nx = auvcas_nx();
  double *t = malloc(sizeof(double) * (size_t)N_STEPS);
  double *dt = malloc(sizeof(double) * (size_t)N_STEPS);
  double *zs = malloc(sizeof(double) * (size_t)N_STEPS);
  double *U = malloc(sizeof(double) * (size_t)(2 * N_STEPS + 1));
  double *X = malloc(sizeof(double) * (size_t)((N_STEPS + 1) * nx));
  double *delta = malloc(sizeof(double) * (size_t)(N_STEPS + 1));
  double *theta_d = malloc(sizeof(double) * (size_t)(N_STEPS + 1));
  double t_end = (double)N_STEPS * DT;
  long long bad;
  int rc, status = 0;
  if (!t || !dt || !zs || !U || !X || !delta || !theta_d) return 2;
  for (k = 0; k < N_STEPS; ++k) {{
    t[k] = (double)k * DT;
    dt[k] = DT;
    zs[k] = depth_at(t[k] + SNAP * DT);
    U[2 * k] = speed_at(t[k]);
    U[2 * k + 1] = speed_at(t[k] + DT / 2);
  }}
  U[2 * N_STEPS] = speed_at(t_end);
  rc = auvcas_mission(X0, t, dt, zs, U, t_end, depth_at(t_end + SNAP * DT), N_STEPS, PC, PP, X,
                      delta, theta_d, &bad);
  if (rc == 3) {{
    fprintf(stderr, "auvcas mission: diverged at t = %.6g s (sample %lld)\\n",
            (double)bad * DT, bad);
    return 3;
  }}
  if (rc) {{
    fprintf(stderr, "mission failed (%d, sample %lld)\\n", rc, bad);
    return 1;
  }}
  for (k = 0; k <= N_STEPS; ++k) {{
    double tk = k < N_STEPS ? t[k] : t_end;
    double zr = k < N_STEPS ? zs[k] : depth_at(t_end + SNAP * DT);
    if (fabs(X[k * nx + 2]) > MAX_PITCH_RAD) {{
      fprintf(stderr, "auvcas mission: unbounded: pitch exceeds 90 deg in magnitude at "
              "t = %.2f s\\n", tk);
      status = 3;
      break;
    }}
    if (fabs(X[k * nx + 3] - zr) > MAX_DEPTH_ERROR_M) {{
      fprintf(stderr, "auvcas mission: unbounded: depth error exceeds %g m at t = %.2f s\\n",
              MAX_DEPTH_ERROR_M, tk);
      status = 3;
      break;
    }}
  }}
  printf("auvcas {sc.name} mission: %lld steps, t_end = %.17g s, final delta = %.17g rad\\n",
         N_STEPS, t_end, delta[N_STEPS]);
  printf("w q theta z\\n");
  printf("%.17g %.17g %.17g %.17g\\n", X[N_STEPS * nx], X[N_STEPS * nx + 1],
         X[N_STEPS * nx + 2], X[N_STEPS * nx + 3]);
  free(t);
  free(dt);
  free(zs);
  free(U);
  free(X);
  free(delta);
  free(theta_d);
  return status;
}}
"""


_MAKEFILE = """\
# Build the auvcas standalone mission: `make` -> ./mission (prints the final state last).
CFLAGS ?= -O2 -Wall -Wextra
LDLIBS = -lm

all: mission dynamics.o

mission: mission.c auvcas_loop.c auvcas_cl.c auvcas_loop.h auvcas_cl.h auvcas_config.h
\t$(CC) $(CFLAGS) -o $@ mission.c auvcas_loop.c auvcas_cl.c $(LDLIBS)

dynamics.o: dynamics.c dynamics.h
\t$(CC) $(CFLAGS) -c -o $@ dynamics.c

clean:
\trm -f mission dynamics.o

.PHONY: all clean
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
    ``mission.c`` (``main`` with the run's numbers: vehicle coefficients and gains in
    ``PC``/``PP``, the speed profile ``U(t)`` as knots) and a ``Makefile``.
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
    cl = build_closed_loop(sc, controller)
    folder = Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        files = closed_loop_sources(cl.step, cl.output, DIVERGED_LIMIT, cl.signals)
        files.update(codegen.generate([model_family().dynamics], "dynamics"))
        files["mission.c"] = _mission_main(cl, dt, n)
        files["Makefile"] = _MAKEFILE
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
