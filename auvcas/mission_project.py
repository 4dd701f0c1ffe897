"""A standalone C project of one mission: generated sources, a ``main`` and a Makefile.

:func:`write_mission_project` writes the closed-loop C of :mod:`auvcas.c_backend`, the
model family's dynamics, and a ``mission.c`` whose numbers (initial state, controller and
plant parameter vectors, depth schedule, speed-profile knots) are the run's; ``make``
builds ``mission``, which prints the final state.  It equals ``auvcas.simulate(...,
backend="rk4")`` of the same scenario.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from auvcas import codegen
from auvcas._io import atomic_write_bytes
from auvcas._validate import positive_float
from auvcas.c_backend import closed_loop_sources
from auvcas.control_base import Controller
from auvcas.errors import CodegenError
from auvcas.model import model_family
from auvcas.scenarios import Scenario
from auvcas.scenarios import scenario as make_scenario
from auvcas.simulate import DIVERGED_LIMIT, ClosedLoop, build_closed_loop

__all__ = ["MissionProject", "write_mission_project"]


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
 * "w q theta z" (m/s, rad/s, rad, m) on its last line. */
#include <stdio.h>
#include <stdlib.h>

#include "auvcas_loop.h"

#define N_STEPS {n}LL
#define N_SEG {len(sc.schedule.times)}
#define N_KNOTS {len(sc.profile.knots)}
#define SNAP 1e-06
static const double DT = {dt!r};
{_c_array("X0", cl.X0)}
{_c_array("PC", cl.pc)}
{_c_array("PP", cl.pp)}
{_c_array("U_TIMES", sc.profile.times)}
{_c_array("U_SPEEDS", sc.profile.speeds)}
{_c_array("TIMES", np.array(sc.schedule.times))}
{_c_array("DEPTHS", np.array(sc.schedule.depths))}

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
  int rc;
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
  if (rc) {{
    fprintf(stderr, "mission failed (%d, sample %lld)\\n", rc, bad);
    return 1;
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
  return 0;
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
    dt: float = 0.01,
) -> MissionProject:
    """Write a standalone C project of a mission (default: the nominal scenario).

    Files: ``dynamics.c/.h`` (the model family, ``dynamics(x, delta, U, v)`` with the
    vehicle coefficients ``v`` an input), ``auvcas_cl.c/.h`` (closed-loop RK4 step and
    output), ``auvcas_loop.c/.h`` and ``auvcas_config.h`` (the mission loop),
    ``mission.c`` (``main`` with the run's numbers: vehicle coefficients and gains in
    ``PC``/``PP``, the speed profile ``U(t)`` as knots) and a ``Makefile``.
    ``make -C out`` builds ``out/mission``, which prints ``w q theta z`` of the final state as its last line (``%.17g``); it equals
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
    n = round(sc.duration / dt)
    if n < 1 or abs(n - sc.duration / dt) > 1e-9 * n:
        raise ValueError(f"duration {sc.duration:g} s must be a whole number of steps dt={dt!r}")
    cl = build_closed_loop(sc, controller)
    folder = Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        files = closed_loop_sources(cl.step, cl.output, DIVERGED_LIMIT)
        files.update(codegen.generate([model_family().dynamics], "dynamics"))
        files["mission.c"] = _mission_main(cl, dt, n)
        files["Makefile"] = _MAKEFILE
        for name, text in files.items():
            atomic_write_bytes(folder / name, text.encode())
    except OSError as exc:
        raise CodegenError(f"cannot write C project to {folder}: {exc}") from None
    return MissionProject(folder=folder, files=tuple(sorted(files)), n_steps=n)
