"""The clock calibration of auvcas bench (auvcas.bench.cycles).

Truth source: the kernel's own idea of the clock, ``cpu MHz`` of /proc/cpuinfo (nominal or
current frequency).  The calibrated clock may differ from it by turbo (up, commonly to
1.5x) or a busy sibling hyperthread (down), never by more than 2x on a one-cycle add chain;
an off-by-one in the chain length (7 or 9 adds counted as 8) stays inside that, but a
compiler that folded the chain (x += 8 at once) would give ~8x and fail."""

from __future__ import annotations

from pathlib import Path

import pytest

from auvcas.bench.cycles import cpu_model, cycles_per_second
from auvcas.codegen import compiler as codegen

_INFO = Path("/proc/cpuinfo")
_MHZ = (
    [float(ln.split(":")[1]) for ln in _INFO.read_text().splitlines() if ln.startswith("cpu MHz")]
    if _INFO.exists()
    else []
)


@pytest.mark.skipif(not _MHZ or codegen.find_compiler() is None, reason="needs /proc/cpuinfo, cc")
def test_calibrated_clock_is_near_the_kernels():
    hz = cycles_per_second(iterations=2_000_000, repeats=5)
    assert 0.5 * min(_MHZ) * 1e6 <= hz <= 2.0 * max(_MHZ) * 1e6


@pytest.mark.skipif(not _INFO.exists(), reason="needs /proc/cpuinfo")
def test_cpu_model_is_the_kernels_model_name():
    names = [ln.split(":", 1)[1].strip() for ln in _INFO.read_text().splitlines()
             if ln.startswith("model name")]  # fmt: skip
    assert cpu_model() == (names[0] if names else cpu_model())
