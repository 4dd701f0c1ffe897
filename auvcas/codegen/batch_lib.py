"""The batched C entry point ``auvcas_batch`` (``auvcas/c/auvcas_batch.c``) through ctypes.

One call runs many fixed-step missions of one closed-loop library (each run with its own
initial state and parameter vectors), four at a time through ``cl_step4``
(:mod:`auvcas.codegen.vector_step`), and returns online metrics instead of trajectories;
ctypes releases the GIL for the call, so threads run calls in parallel.  The library is
the closed loop's (:func:`auvcas.codegen.mission_lib.closed_loop_sources` includes the batch files):
:func:`compiled_batch` builds it from its C sources with
:func:`auvcas.codegen.compiler.build_library`
into the local cache, which is what a Dask worker does with the sources it is sent.
"""

from __future__ import annotations

import ctypes
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from auvcas.codegen import compiler as codegen
from auvcas.codegen.library import DOUBLE_P, LONG_P, CompiledLibrary
from auvcas.codegen.mission_lib import LIBRARY_SIZES
from auvcas.core._deprecate import deprecated_getattr
from auvcas.core._memo import Memo
from auvcas.core.errors import CodegenError

__all__ = ["BATCH_METRICS", "BatchOutput", "CompiledBatch", "Segments", "compiled_batch"]

#: Columns of :attr:`BatchOutput.metrics` (``auvcas_batch.h``): IAE [m s], energy
#: [rad^2 s], total variation [rad], max |z - z_ref| [m], saturated time [s], max |theta|
#: [rad].
BATCH_METRICS: tuple[str, ...] = (
    "iae", "energy", "total_variation", "max_depth_error_m", "saturated_time_s",
    "max_abs_theta_rad",
)  # fmt: skip

_D, _L, _LL = DOUBLE_P, LONG_P, ctypes.c_longlong


@dataclass(frozen=True)
class Segments:
    """Sample ranges of the depth steps on a grid (as :mod:`auvcas.sim.metrics` selects them).

    Attributes
    ----------
    first, last : numpy.ndarray of int64
        First and last sample (inclusive) of each step.
    target : numpy.ndarray
        Commanded depth of the step [m].
    band : numpy.ndarray
        Settling band ``SETTLING_BAND * size`` [m].
    direction : numpy.ndarray
        ``sign(to_depth - from_depth)`` (0 for a step of size 0).
    dwell : numpy.ndarray of int64
        First sample of each step's dwell (``first <= dwell <= last``), over which the fin's
        total variation and saturated time are summed.
    """

    first: np.ndarray
    last: np.ndarray
    target: np.ndarray
    band: np.ndarray
    direction: np.ndarray
    dwell: np.ndarray

    @property
    def n(self) -> int:
        """Number of depth steps."""
        return int(self.first.size)


@dataclass(frozen=True)
class BatchOutput:
    """What ``auvcas_batch`` returns for ``R`` runs of ``S`` depth steps.

    Attributes
    ----------
    metrics : numpy.ndarray, shape (R, 6)
        Columns :data:`BATCH_METRICS`; NaN for a diverged run.
    seg_out : numpy.ndarray of int64, shape (R, S)
        Last sample of each step outside its settling band, -1 if none.
    seg_max : numpy.ndarray, shape (R, S)
        Largest ``direction (z - target)`` over the step [m].
    seg_final : numpy.ndarray, shape (R, S)
        ``z - target`` at the step's last sample [m].
    seg_dwell_tv : numpy.ndarray, shape (R, S)
        Total variation of delta over the step's dwell [rad].
    seg_dwell_sat : numpy.ndarray, shape (R, S)
        Time at the stern limit over the step's dwell [s].
    bad : numpy.ndarray of int64, shape (R,)
        -1, or the first sample at which the run diverged.
    z : numpy.ndarray or None, shape (R, n // decim + 1)
        Depth at every ``decim``-th sample [m] (NaN after a divergence), if asked for.
    """

    metrics: np.ndarray
    seg_out: np.ndarray
    seg_max: np.ndarray
    seg_final: np.ndarray
    seg_dwell_tv: np.ndarray
    seg_dwell_sat: np.ndarray
    bad: np.ndarray
    z: np.ndarray | None


@dataclass(frozen=True, kw_only=True)
class CompiledBatch(CompiledLibrary):
    """A loaded closed-loop library's batch entry point.

    Attributes
    ----------
    path : pathlib.Path
    n_x, n_pc, n_pp : int
        Closed-loop state, controller- and plant-parameter lengths.
    """

    ENTRY = "auvcas_batch"
    ARGTYPES = (
        _LL, _D, _D, _D, _D, _LL, _D, _D, _D, _D, _LL, _L, _L, _D, _D, _D, _L, _LL,
        _D, _D, _L, _D, _L,
    )  # fmt: skip
    SIZES = LIBRARY_SIZES
    WHAT = "batched missions"

    n_x: int
    n_pc: int
    n_pp: int

    @classmethod
    def _check(cls, lib: ctypes.CDLL, path: Path) -> None:
        lib.auvcas_batch_nmetrics.restype = ctypes.c_longlong
        if lib.auvcas_batch_nmetrics() != len(BATCH_METRICS):
            raise CodegenError(f"{path}: batch library has an unexpected metric count")

    def run(
        self,
        X0: np.ndarray,
        pc: np.ndarray,
        pp: np.ndarray,
        limit: np.ndarray,
        t: np.ndarray,
        dt: np.ndarray,
        z_ref: np.ndarray,
        U: np.ndarray,
        segments: Segments,
        decim: int = 0,
    ) -> BatchOutput:
        """Run ``R = X0.shape[0]`` missions of ``n = dt.size`` steps (GIL released).

        Parameters
        ----------
        X0, pc, pp : numpy.ndarray, shapes (R, n_x), (R, n_pc), (R, n_pp)
            Initial states and parameter vectors, one row per run.
        limit : numpy.ndarray, shape (R,)
            Stern limit of each run [rad] (for the saturated time).
        t, dt, z_ref, U : numpy.ndarray
            Sample times (n+1) [s], step lengths (n) [s], depth command (n+1) [m] and
            surge speeds at the RK4 stage times (2n+1) [m/s].
        segments : Segments
            The depth steps on this grid.
        decim : int
            Keep the depth of every ``decim``-th sample (0: none).

        Raises
        ------
        auvcas.CodegenError
            A generated function failed or memory ran out.
        """
        R = np.atleast_2d(X0).shape[0]
        n = int(np.size(dt))
        X0, pc, pp = (
            self._input(name, np.atleast_2d(a), (R, size))
            for name, a, size in (("X0", X0, self.n_x), ("pc", pc, self.n_pc),
                                  ("pp", pp, self.n_pp))
        )  # fmt: skip
        limit, t, dt, z_ref, U = (
            self._input(name, a, shape)
            for name, a, shape in (
                ("limit", limit, (R,)), ("t", t, (n + 1,)), ("dt", dt, (n,)),
                ("z_ref", z_ref, (n + 1,)), ("U", U, (2 * n + 1,)),
            )
        )  # fmt: skip
        S = segments.n
        first, last, dwell = (
            self._input(name, a, (S,), np.int64)
            for name, a in (
                ("first", segments.first),
                ("last", segments.last),
                ("dwell", segments.dwell),
            )
        )
        target, band, direction = (
            self._input(name, a, (S,))
            for name, a in (("target", segments.target), ("band", segments.band),
                            ("direction", segments.direction))
        )  # fmt: skip
        decim = int(decim)
        z = np.empty((R, n // decim + 1)) if decim > 0 else None
        metrics = np.empty((R, len(BATCH_METRICS)))
        seg_out = np.empty((R, max(S, 1)), dtype=np.int64)
        seg_vals = np.empty((R, max(S, 1), 6))
        bad = np.empty(R, dtype=np.int64)
        p = self._ptr
        self._call(
            R, p(X0), p(pc), p(pp), p(limit), n, p(t), p(dt), p(z_ref), p(U), S,
            p(first), p(last), p(target), p(band), p(direction), p(dwell), decim,
            None if z is None else p(z), p(metrics), p(seg_out), p(seg_vals), p(bad),
        )  # fmt: skip
        return BatchOutput(
            metrics=metrics,
            seg_out=seg_out[:, :S],
            seg_max=seg_vals[:, :S, 0],
            seg_final=seg_vals[:, :S, 1],
            seg_dwell_tv=seg_vals[:, :S, 2] + seg_vals[:, :S, 3],
            seg_dwell_sat=seg_vals[:, :S, 4] + seg_vals[:, :S, 5],
            bad=bad,
            z=z,
        )


_BATCHES: Memo[CompiledBatch] = Memo("compiled batch libraries", maxsize=16)


def compiled_batch(files: dict[str, str]) -> CompiledBatch:
    """The batch entry point of the library of C ``files`` (compiled into the local cache).

    Memoised per (sha256 of the sources, cache folder), so a worker compiles once.

    Raises
    ------
    auvcas.CodegenError
        If compilation or loading fails.
    """
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode() + b"\0" + files[name].encode() + b"\0")
    key = (h.hexdigest(), str(codegen.cache_dir()))
    return _BATCHES.get(key, lambda: codegen.build_and_load(files, CompiledBatch.load))


#: Renamed for one word per concept; the old names warn for one release.
__getattr__ = deprecated_getattr(
    __name__,
    {
        "batch_library": ("auvcas.codegen.batch_lib", "compiled_batch"),
    },
)
