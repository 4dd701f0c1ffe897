"""CPU cycles from CPU time, calibrated in the same process (``auvcas bench --montecarlo``).

Absolute times do not transfer between machines; cycles do, roughly.  Without access to
performance counters (often missing in containers and VMs) or a portable cycle counter,
:func:`cycles_per_second` times a loop of known cycle count: a chain of dependent integer
additions, one cycle each on every superscalar CPU of the last two decades (the
empty ``asm`` keeps the compiler from folding the chain; eight additions per iteration hide
the loop's own counter and branch, which run beside the chain).  Its CPU time (process
time, so other processes' load only matters through the shared core) gives the clock the
process actually ran at, turbo and frequency scaling included; time the workload right
after it.
"""

from __future__ import annotations

import ctypes
import functools
import platform
import time
from pathlib import Path

from auvcas.codegen import compiler as codegen

__all__ = ["cpu_model", "cycles_per_second"]

_SPIN_C = """/* auvcas_spin.c: n x 8 dependent one-cycle integer additions (auvcas.bench.cycles). */
long long auvcas_spin(long long n);
long long auvcas_spin(long long n) {
  long long i, x = 0;
  for (i = 0; i < n; ++i) {
#define AUVCAS_ADD1 __asm__ volatile("" : "+r"(x)); x += 1;
    AUVCAS_ADD1 AUVCAS_ADD1 AUVCAS_ADD1 AUVCAS_ADD1
    AUVCAS_ADD1 AUVCAS_ADD1 AUVCAS_ADD1 AUVCAS_ADD1
  }
  return x;
}
"""


@functools.cache
def _spin() -> ctypes._CFuncPtr:
    lib = codegen.load_library(codegen.build_library({"auvcas_spin.c": _SPIN_C}))
    f = lib.auvcas_spin
    f.restype = ctypes.c_longlong
    f.argtypes = [ctypes.c_longlong]
    return f


def cycles_per_second(iterations: int = 4_000_000, repeats: int = 5) -> float:
    """The clock this process runs at [cycles/s]: ``8 * iterations`` one-cycle additions over
    their CPU time, the fastest of ``repeats`` (interruptions only add time).

    Raises
    ------
    auvcas.CodegenError
        No C compiler (the loop is compiled like the closed loop).
    """
    spin = _spin()
    best = float("inf")
    for _ in range(max(1, repeats)):
        c0 = time.process_time()
        if spin(iterations) != 8 * iterations:
            raise RuntimeError("the calibration loop returned a wrong count")
        best = min(best, time.process_time() - c0)
    return 8 * iterations / best if best > 0 else float("nan")


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else :func:`platform.processor`)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown CPU"
