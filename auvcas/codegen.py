"""Generated C of the closed loop: sources, a content-hash cache of libraries, a C mission.

CasADi generates C for the closed-loop RK4 step ``cl_step`` and the sample output
``cl_output`` (:mod:`auvcas.simulate`); a small hand-written C loop (``auvcas_mission``)
runs the step over the horizon with numpy buffers handed in through :mod:`ctypes`, so a
600-s mission makes no ``casadi.DM`` round trips (SPEC §7).  Libraries are compiled with
:data:`CFLAGS` (``-O2 -march=native ...``, falling back to ``-O2``) once per sha256 of
(sources, compiler, flags, and the CPU kind for native flags) into
``$AUVCAS_CACHE`` (default ``~/.cache/auvcas``): built under a temporary name and
``os.replace``-d into place, with a sidecar recording the library's size and sha256 so a
truncated or corrupt file is detected and rebuilt.  :func:`write_mission_project` writes a
standalone C project (``make`` builds ``mission``, the nominal mission).
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import json
import os
import platform
import shlex
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from auvcas._io import atomic_write_bytes, atomic_write_text
from auvcas.errors import CodegenError
from auvcas.simulate import DIVERGED_LIMIT, divergence_error

if TYPE_CHECKING:
    from auvcas.control_base import Controller
    from auvcas.scenarios import Scenario
    from auvcas.simulate import ClosedLoop, TimeGrid

__all__ = [
    "CFLAGS",
    "PORTABLE_CFLAGS",
    "CompiledMission",
    "MissionProject",
    "build_library",
    "cache_dir",
    "closed_loop_sources",
    "compiled_mission",
    "find_compiler",
    "machine_id",
    "write_mission_project",
]

#: Default flags of the shared library build (SPEC §7: -O2 or better).  ``-march=native``
#: lets the compiler use the machine's AVX/FMA instructions and
#: ``-fno-semantic-interposition`` lets it call the generated helpers directly (measured on
#: the 2-core AMD EPYC dev machine, 600-s perturbed mission: C loop 23.8 -> 21.0 ms; FMA
#: contraction changes results by round-off only, ~1e-15).  Because the library then only
#: runs on this kind of CPU, the cache key of these flags includes :func:`machine_id`; a
#: compiler that rejects them gets :data:`PORTABLE_CFLAGS` instead (see :func:`build_library`).
CFLAGS: tuple[str, ...] = (
    "-O2",
    "-march=native",
    "-fno-semantic-interposition",
    "-fPIC",
    "-shared",
)

#: Fallback flags, accepted by any gcc/clang/cc that builds shared libraries.
PORTABLE_CFLAGS: tuple[str, ...] = ("-O2", "-fPIC", "-shared")

#: Base name of the generated closed-loop C file (``auvcas_cl.c`` / ``auvcas_cl.h``).
CL_NAME = "auvcas_cl"

_LOOP_H = """\
/* auvcas_loop.h: fixed-step closed-loop mission around the generated cl_step (auvcas). */
#ifndef AUVCAS_LOOP_H
#define AUVCAS_LOOP_H

/* Run n RK4 steps of cl_step from X0.  t, dt, z_step: n entries (step start [s], step
 * length [s], held depth command [m]); t_end, z_end: time and command of the last sample.
 * X receives (n+1) x nx states row-major, delta and theta_d n+1 samples.
 * Returns 0 on success, 1 if a generated function failed, 2 if out of memory, 3 if the run
 * diverged: then *bad is the first sample k with a state entry not below AUVCAS_DIVERGED in
 * magnitude (or NaN) or a non-finite delta[k], and the samples after it are not written. */
int auvcas_mission(const double *X0, const double *t, const double *dt, const double *z_step,
                   double t_end, double z_end, long long n, const double *pc,
                   const double *pp, double *X, double *delta, double *theta_d,
                   long long *bad);

/* Number of closed-loop states nx (plant + controller). */
long long auvcas_nx(void);

#endif
"""

_LOOP_C = """\
/* auvcas_loop.c: fixed-step closed-loop mission around the generated cl_step (auvcas). */
#include <math.h>
#include <stdlib.h>

#include "auvcas_cl.h"
#include "auvcas_loop.h"

/* cl_step's sin t, cos t: computed afresh every AUVCAS_TRIG_ANCHOR steps (and whenever dt
 * changes), in between rotated by dt from the previous step (angle addition: 4 multiplies
 * instead of a sincos, -1.2 ms per 600-s mission).  Rounding drift over 64 rotations is
 * ~1e-14; the rotated value belongs to t[k-1] + dt[k-1], which differs from the stored t[k]
 * by its own rounding (<= ~1e-13 s at 600 s), so sin t is off by at most ~1e-13. */
#define AUVCAS_TRIG_ANCHOR 64

/* Magnitude from which a state counts as diverged (auvcas.simulate). */
#define AUVCAS_DIVERGED {diverged!r}

long long auvcas_nx(void) {{ return (long long)cl_step_sparsity_in(0)[0]; }}

static casadi_int imax(casadi_int a, casadi_int b) {{ return a > b ? a : b; }}

/* 1 if some entry of x[0..nx) is NaN or has magnitude >= AUVCAS_DIVERGED. */
static int diverged(const double *x, long long nx) {{
  long long i;
  for (i = 0; i < nx; ++i)
    if (!(fabs(x[i]) < AUVCAS_DIVERGED)) return 1;
  return 0;
}}

int auvcas_mission(const double *X0, const double *t, const double *dt, const double *z_step,
                   double t_end, double z_end, long long n, const double *pc,
                   const double *pp, double *X, double *delta, double *theta_d,
                   long long *bad) {{
  casadi_int sz_arg, sz_res, sz_iw, sz_w, a2, r2, i2, w2;
  const casadi_real **arg;
  casadi_real **res;
  casadi_int *iw;
  casadi_real *w;
  long long k, i, nx = auvcas_nx();
  /* cl_step's trig input: sin t, cos t (see AUVCAS_TRIG_ANCHOR), sin(dt/2), cos(dt/2); the
   * dt parts are recomputed only when the step length changes (all steps but possibly the
   * last have the same) */
  double trig[4], dt_trig = NAN, dt_rot = NAN, sin_rot = 0, cos_rot = 1, s0;
  int rc = 0;
  *bad = -1;
  cl_step_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  cl_output_work(&a2, &r2, &i2, &w2);
  sz_arg = imax(imax(sz_arg, a2), 7);
  sz_res = imax(imax(sz_res, r2), 3);
  sz_iw = imax(imax(sz_iw, i2), 1);
  sz_w = imax(imax(sz_w, w2), 1);
  arg = malloc(sizeof(*arg) * (size_t)sz_arg);
  res = malloc(sizeof(*res) * (size_t)sz_res);
  iw = malloc(sizeof(*iw) * (size_t)sz_iw);
  w = malloc(sizeof(*w) * (size_t)sz_w);
  if (!arg || !res || !iw || !w) {{
    rc = 2;
    goto done;
  }}
  for (i = 0; i < nx; ++i) X[i] = X0[i];
  if (diverged(X, nx)) {{
    *bad = 0;
    rc = 3;
    goto done;
  }}
  for (k = 0; k < n; ++k) {{
    if (k % AUVCAS_TRIG_ANCHOR == 0 || !(dt[k - 1] == dt_rot)) {{
      trig[0] = sin(t[k]);
      trig[1] = cos(t[k]);
    }} else {{
      /* sin, cos of t[k] = t[k-1] + dt[k-1] by angle addition from the previous step */
      s0 = trig[0];
      trig[0] = s0 * cos_rot + trig[1] * sin_rot;
      trig[1] = trig[1] * cos_rot - s0 * sin_rot;
    }}
    if (!(dt[k] == dt_trig)) {{
      dt_trig = dt[k];
      trig[2] = sin(dt_trig / 2);
      trig[3] = cos(dt_trig / 2);
    }}
    if (!(dt[k] == dt_rot)) {{
      dt_rot = dt[k];
      sin_rot = sin(dt_rot);
      cos_rot = cos(dt_rot);
    }}
    arg[0] = X + k * nx;
    arg[1] = t + k;
    arg[2] = dt + k;
    arg[3] = z_step + k;
    arg[4] = pc;
    arg[5] = pp;
    arg[6] = trig;
    res[0] = X + (k + 1) * nx;
    res[1] = delta + k;
    res[2] = theta_d + k;
    if (cl_step(arg, res, iw, w, 0)) {{
      rc = 1;
      goto done;
    }}
    /* checked here, in the loop, so that no second pass over the result is needed */
    if (!isfinite(delta[k]) || diverged(X + (k + 1) * nx, nx)) {{
      *bad = isfinite(delta[k]) ? k + 1 : k;
      rc = 3;
      goto done;
    }}
  }}
  arg[0] = &t_end;
  arg[1] = X + n * nx;
  arg[2] = &z_end;
  arg[3] = pc;
  arg[4] = pp;
  res[0] = delta + n;
  res[1] = theta_d + n;
  if (cl_output(arg, res, iw, w, 0)) {{
    rc = 1;
  }} else if (!isfinite(delta[n])) {{
    *bad = n;
    rc = 3;
  }}
done:
  free(arg);
  free(res);
  free(iw);
  free(w);
  return rc;
}}
"""


def find_compiler() -> str | None:
    """Path of the C compiler: ``$CC`` if set (None if it names nothing), else gcc or cc.

    Memoised per (``$CC``, ``$PATH``): the PATH search costs ~0.2 ms, 1 % of a C mission.
    """
    return _find_compiler(os.environ.get("CC"), os.environ.get("PATH"))


@functools.lru_cache(maxsize=8)
def _find_compiler(cc: str | None, path: str | None) -> str | None:
    if cc is not None:
        parts = shlex.split(cc)
        return shutil.which(parts[0], path=path) if parts else None
    return shutil.which("gcc", path=path) or shutil.which("cc", path=path)


def cache_dir() -> Path:
    """Cache folder of compiled libraries: ``$AUVCAS_CACHE`` or ``~/.cache/auvcas``."""
    env = os.environ.get("AUVCAS_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "auvcas"


#: Prepended to CasADi's C files: its fixed C API passes ``iw``, ``w`` and ``mem`` to every
#: function, and some functions use none of them; every other warning stays enabled.
_PRAGMA = """\
/* auvcas: CasADi's fixed C API passes iw, w, mem to every function; some leave them unused. */
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif
"""


def _generate(functions: list[ca.Function], name: str) -> dict[str, str]:
    """CasADi C source and header of ``functions`` as ``{file name: text}``."""
    with tempfile.TemporaryDirectory(prefix="auvcas-gen-") as tmp:
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": True})
        for f in functions:
            cg.add(f)
        cg.generate(tmp + os.sep)
        out = {p.name: p.read_text() for p in sorted(Path(tmp).iterdir())}
    out[f"{name}.c"] = _PRAGMA + out[f"{name}.c"]
    return out


def closed_loop_sources(step: ca.Function, output: ca.Function) -> dict[str, str]:
    """C files of the closed loop: generated ``auvcas_cl.c/.h`` plus ``auvcas_loop.c/.h``.

    ``step`` must be named ``cl_step`` and ``output`` ``cl_output`` (see
    :func:`auvcas.simulate.build_closed_loop`).
    """
    if step.name() != "cl_step" or output.name() != "cl_output":
        raise ValueError(
            f"expected Functions cl_step, cl_output, got {step.name()}, {output.name()}"
        )
    files = _generate([step, output], CL_NAME)
    files["auvcas_loop.c"] = _LOOP_C.format(diverged=DIVERGED_LIMIT)
    files["auvcas_loop.h"] = _LOOP_H
    return files


@functools.cache
def machine_id() -> str:
    """Text that identifies the CPU kind: machine type plus, on Linux, the first CPU's
    vendor, family, model and feature flags from ``/proc/cpuinfo``.

    Part of the cache key of flags that tune for the building machine (``-march=native``):
    two machines share such a library only if this text is equal.
    """
    parts = [platform.machine(), platform.processor()]
    keep = {"vendor_id", "cpu family", "model", "model name", "flags", "features", "cpu part"}
    try:
        first = Path("/proc/cpuinfo").read_text().split("\n\n")[0]
    except OSError:
        first = ""
    parts += [ln for ln in first.splitlines() if ln.split(":")[0].strip().lower() in keep]
    return "\n".join(parts)


def _native(flags: tuple[str, ...]) -> bool:
    return any(f.endswith("=native") for f in flags)


def _digest(files: dict[str, str], compiler: str, flags: tuple[str, ...]) -> str:
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode() + b"\0" + files[name].encode() + b"\0")
    h.update(compiler.encode() + b"\0" + " ".join(flags).encode())
    if _native(flags):
        h.update(b"\0" + machine_id().encode())
    return h.hexdigest()


def _sha256_file(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _cache_valid(lib: Path, meta: Path) -> bool:
    try:
        info = json.loads(meta.read_text())
        return lib.stat().st_size == int(info["size"]) and _sha256_file(lib) == str(info["sha256"])
    except (OSError, ValueError, KeyError, TypeError):
        return False


def build_library(
    files: dict[str, str],
    *,
    compiler: str | None = None,
    flags: tuple[str, ...] | None = None,
    cache: Path | None = None,
) -> Path:
    """Compile C ``files`` into a shared library, once per content hash.

    Parameters
    ----------
    files : dict
        ``{file name: source}``; every ``*.c`` is compiled, headers are found in the same
        folder.
    compiler : str, optional
        Compiler path (default :func:`find_compiler`).
    flags : tuple of str, optional
        Compiler flags, part of the cache key (with :func:`machine_id` when a flag ends in
        ``=native``).  Default :data:`CFLAGS`; if the compiler rejects those but accepts
        :data:`PORTABLE_CFLAGS`, the portable library is returned and the rejection is
        remembered in the cache (``auvcas_<key>.rejected``) so later calls go straight to it.
    cache : pathlib.Path, optional
        Cache folder (default :func:`cache_dir`).

    Returns
    -------
    pathlib.Path
        ``<cache>/auvcas_<sha256[:20]>.so``; reused when its sidecar ``.json`` matches its
        size and sha256, else (missing, truncated, corrupt) rebuilt.

    Raises
    ------
    auvcas.CodegenError
        No compiler, or the compiler failed (the message carries its first error lines).
    """
    cc = compiler or find_compiler()
    if cc is None:
        raise CodegenError("no C compiler found (set CC, or install gcc/cc)")
    folder = cache or cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CodegenError(f"cannot create cache folder {folder}: {exc}") from None
    if flags is not None:
        return _build(files, cc, tuple(flags), folder)
    rejected = folder / f"auvcas_{_digest(files, cc, CFLAGS)[:20]}.rejected"
    if not rejected.exists():
        try:
            return _build(files, cc, CFLAGS, folder)
        except CodegenError as exc:
            reason = str(exc)
        lib = _build(files, cc, PORTABLE_CFLAGS, folder)  # raises if the sources are at fault
        atomic_write_text(rejected, reason + "\n")
        return lib
    return _build(files, cc, PORTABLE_CFLAGS, folder)


def _build(files: dict[str, str], cc: str, flags: tuple[str, ...], folder: Path) -> Path:
    """:func:`build_library` with fixed flags: cache lookup, else compile and publish."""
    key = _digest(files, cc, flags)
    lib = folder / f"auvcas_{key[:20]}.so"
    meta = folder / f"auvcas_{key[:20]}.json"
    if lib.exists() and _cache_valid(lib, meta):
        return lib
    with tempfile.TemporaryDirectory(prefix="auvcas-build-", dir=folder) as tmp:
        src = Path(tmp)
        for name, text in files.items():
            (src / name).write_text(text)
        out = src / "lib.so"
        cmd = [cc, *flags, "-o", str(out), *sorted(str(src / n) for n in files if n.endswith(".c"))]
        cmd.append("-lm")
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0 or not out.exists():
            first = "; ".join(proc.stderr.strip().splitlines()[:3])
            raise CodegenError(f"C compilation failed ({' '.join(cmd[:2])} ...): {first}")
        fd, tmp_lib = tempfile.mkstemp(prefix=f".{lib.name}.", suffix=".tmp", dir=folder)
        os.close(fd)
        shutil.copyfile(out, tmp_lib)
        os.replace(tmp_lib, lib)  # atomic: readers see the old file or the whole new one
    data = lib.read_bytes()
    info = {"size": len(data), "sha256": hashlib.sha256(data).hexdigest(), "flags": list(flags)}
    atomic_write_text(meta, json.dumps(info))
    return lib


def _dptr(a: np.ndarray) -> ctypes._Pointer:
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


@dataclass(frozen=True)
class CompiledMission:
    """A loaded closed-loop library.

    Attributes
    ----------
    path : pathlib.Path
        The shared library in the cache.
    n_x : int
        Closed-loop state length it was generated for.
    """

    path: Path
    n_x: int
    _lib: ctypes.CDLL

    def external_step(self) -> ca.Function:
        """The compiled ``cl_step`` loaded with ``casadi.external`` (for checks)."""
        return ca.external("cl_step", str(self.path))

    def run(self, cl: ClosedLoop, grid: TimeGrid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Run the mission of ``cl`` on ``grid``; returns ``X (N+1, n_x)``, delta, theta_d.

        Raises
        ------
        auvcas.SimulationError
            The run diverged (checked in the C loop after every step; the message gives the
            time of the first bad sample, as :func:`auvcas.simulate.simulate` does).
        auvcas.CodegenError
            A generated function failed or the loop ran out of memory.
        """
        n = grid.dt.size
        if cl.n_x != self.n_x:
            raise ValueError(f"closed loop has {cl.n_x} states, library expects {self.n_x}")
        X = np.empty((n + 1, self.n_x))
        delta = np.empty(n + 1)
        theta_d = np.empty(n + 1)
        bad = ctypes.c_longlong(-1)
        c = np.ascontiguousarray
        t, dt, zs = c(grid.t[:-1], float), c(grid.dt, float), c(grid.z_step, float)
        pc, pp, X0 = c(cl.pc, float), c(cl.pp, float), c(cl.X0, float)
        rc = self._lib.auvcas_mission(
            _dptr(X0), _dptr(t), _dptr(dt), _dptr(zs),
            ctypes.c_double(grid.t[-1]), ctypes.c_double(grid.z_ref[-1]), ctypes.c_longlong(n),
            _dptr(pc), _dptr(pp), _dptr(X), _dptr(delta), _dptr(theta_d), ctypes.byref(bad),
        )  # fmt: skip
        if rc == 3:
            raise divergence_error(float(grid.t[bad.value]))
        if rc != 0:
            raise CodegenError(f"compiled mission failed with status {rc}")
        return X, delta, theta_d


_LOADED: dict[int, tuple[ca.Function, CompiledMission]] = {}


def _load(path: Path) -> CompiledMission:
    lib = ctypes.CDLL(str(path))
    lib.auvcas_mission.restype = ctypes.c_int
    lib.auvcas_mission.argtypes = (
        [ctypes.POINTER(ctypes.c_double)] * 4
        + [
            ctypes.c_double,
            ctypes.c_double,
            ctypes.c_longlong,
        ]
        + [ctypes.POINTER(ctypes.c_double)] * 5
        + [ctypes.POINTER(ctypes.c_longlong)]
    )
    lib.auvcas_nx.restype = ctypes.c_longlong
    return CompiledMission(path=path, n_x=int(lib.auvcas_nx()), _lib=lib)


def compiled_mission(cl: ClosedLoop, *, cache: Path | None = None) -> CompiledMission:
    """The compiled library of ``cl``'s step (generated, compiled or taken from the cache).

    One library serves every run with the same controller type and vehicle: the numbers
    of a run are inputs.  Within a process the loaded library is memoised per step
    Function.

    Raises
    ------
    auvcas.CodegenError
        If generation, compilation or loading fails.
    """
    hit = _LOADED.get(id(cl.step))
    if hit is not None and hit[0] is cl.step and cache is None:
        return hit[1]
    files = closed_loop_sources(cl.step, cl.output)
    path = build_library(files, cache=cache)
    try:
        mission = _load(path)
    except OSError:
        path.unlink(missing_ok=True)  # unloadable despite a matching hash: rebuild once
        path = build_library(files, cache=cache)
        try:
            mission = _load(path)
        except OSError as exc:
            raise CodegenError(f"cannot load compiled library {path}: {exc}") from None
    if cache is None:
        _LOADED[id(cl.step)] = (cl.step, mission)
    return mission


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
#define SNAP 1e-06
static const double DT = {dt!r};
{_c_array("X0", cl.X0)}
{_c_array("PC", cl.pc)}
{_c_array("PP", cl.pp)}
{_c_array("TIMES", np.array(sc.schedule.times))}
{_c_array("DEPTHS", np.array(sc.schedule.depths))}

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
  double *X = malloc(sizeof(double) * (size_t)((N_STEPS + 1) * nx));
  double *delta = malloc(sizeof(double) * (size_t)(N_STEPS + 1));
  double *theta_d = malloc(sizeof(double) * (size_t)(N_STEPS + 1));
  double t_end = (double)N_STEPS * DT;
  long long bad;
  int rc;
  if (!t || !dt || !zs || !X || !delta || !theta_d) return 2;
  for (k = 0; k < N_STEPS; ++k) {{
    t[k] = (double)k * DT;
    dt[k] = DT;
    zs[k] = depth_at(t[k] + SNAP * DT);
  }}
  rc = auvcas_mission(X0, t, dt, zs, t_end, depth_at(t_end + SNAP * DT), N_STEPS, PC, PP, X,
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

mission: mission.c auvcas_loop.c auvcas_cl.c auvcas_loop.h auvcas_cl.h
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

    Files: ``dynamics.c/.h`` (the model, Eqs. 2-5), ``auvcas_cl.c/.h`` (closed-loop RK4
    step and output), ``auvcas_loop.c/.h`` (the mission loop), ``mission.c`` (``main``
    with the run's numbers) and a ``Makefile``.  ``make -C out`` builds ``out/mission``,
    which prints ``w q theta z`` of the final state as its last line (``%.17g``); it equals
    ``auvcas.simulate(scenario, backend="rk4", dt=dt)``.

    Raises
    ------
    ValueError
        Bad ``dt`` or a duration that is not a whole number of steps.
    auvcas.CodegenError
        If the folder cannot be written.
    """
    from auvcas._validate import positive_float
    from auvcas.scenarios import scenario as make_scenario
    from auvcas.simulate import build_closed_loop

    sc = make_scenario("nominal") if scenario is None else scenario
    dt = positive_float("dt", dt)
    n = round(sc.duration / dt)
    if n < 1 or abs(n - sc.duration / dt) > 1e-9 * n:
        raise ValueError(f"duration {sc.duration:g} s must be a whole number of steps dt={dt!r}")
    cl = build_closed_loop(sc, controller)
    folder = Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        files = closed_loop_sources(cl.step, cl.output)
        files.update(_generate([cl.ctx.model.dynamics], "dynamics"))
        files["mission.c"] = _mission_main(cl, dt, n)
        files["Makefile"] = _MAKEFILE
        for name, text in files.items():
            atomic_write_bytes(folder / name, text.encode())
    except OSError as exc:
        raise CodegenError(f"cannot write C project to {folder}: {exc}") from None
    return MissionProject(folder=folder, files=tuple(sorted(files)), n_steps=n)
