"""One chunk of a Monte Carlo campaign: its packed inputs, its results, and the call.

:func:`run_chunk` runs a chunk of missions through the batched C entry point
(:mod:`auvcas.codegen.batch_lib`) and finishes their metrics (:mod:`auvcas.campaign.metrics`); it is
what the thread pool's threads and the Dask workers execute (a module-level function, so
Dask ships it by reference).  :class:`ChunkOutput` round-trips through ``.npz`` bytes for
the chunk store.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvcas.campaign.metrics import finish
from auvcas.codegen.batch_lib import BatchOutput, Segments, compiled_batch

__all__ = ["ChunkInput", "ChunkOutput", "SharedInput", "run_chunk"]


@dataclass(frozen=True)
class SharedInput:
    """What every chunk of a campaign shares (shipped once to each Dask worker)."""

    files: dict[str, str]
    t: np.ndarray
    dt: np.ndarray
    z_ref: np.ndarray
    U: np.ndarray
    segments: Segments
    depth_steps: Any
    decim: int


@dataclass(frozen=True)
class ChunkInput:
    index: int
    start: int
    X0: np.ndarray
    pc: np.ndarray
    pp: np.ndarray
    limit: np.ndarray


@dataclass(frozen=True)
class ChunkOutput:
    """Results of one chunk of runs.

    Attributes
    ----------
    index, start : int
        Chunk number and its first run.
    metrics : numpy.ndarray, shape (R, len(RUN_METRICS))
    status : numpy.ndarray of str, shape (R,)
    z : numpy.ndarray, shape (R, n_env)
        Depth every ``envelope_step_s`` [m].
    """

    index: int
    start: int
    metrics: np.ndarray
    status: np.ndarray
    z: np.ndarray

    def to_bytes(self) -> bytes:
        """``.npz`` bytes of the chunk."""
        buf = io.BytesIO()
        np.savez(buf, index=self.index, start=self.start, metrics=self.metrics,
                 status=self.status.astype("U16"), z=self.z)  # fmt: skip
        return buf.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes) -> ChunkOutput:
        """Inverse of :meth:`to_bytes`."""
        with np.load(io.BytesIO(data), allow_pickle=False) as f:
            return cls(int(f["index"]), int(f["start"]), f["metrics"], f["status"].astype(str),
                       f["z"])  # fmt: skip


def run_chunk(common: SharedInput, chunk: ChunkInput) -> ChunkOutput:
    """Run one chunk on the batched C library built from ``common.files`` (thread pool
    threads and Dask workers alike)."""
    lib = compiled_batch(common.files)
    out: BatchOutput = lib.run(
        chunk.X0, chunk.pc, chunk.pp, chunk.limit, common.t, common.dt, common.z_ref,
        common.U, common.segments, decim=common.decim,
    )  # fmt: skip
    metrics, status = finish(out, common.t, common.depth_steps, chunk.limit)
    return ChunkOutput(chunk.index, chunk.start, metrics, status, out.z)
