"""One chunk of a Monte Carlo campaign: its packed inputs, its results, and the call.

:func:`run_chunk` runs a chunk of missions through the batched C entry point
(:mod:`auvcas.codegen.batch_lib`) and finishes their metrics (:mod:`auvcas.campaign.metrics`); it is
what the thread pool's threads and the Dask workers execute (a module-level function, so
Dask ships it by reference).  :class:`ChunkOutput` round-trips through ``.npz`` bytes for
the chunk store, carrying the fingerprint of its campaign and runs
(:func:`chunk_fingerprint`) and a hash of its numbers, so that a resumed campaign can
tell its own chunks from copies, swaps and truncations.
"""

from __future__ import annotations

import hashlib
import io
import zipfile
import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvcas.campaign.metrics import finish
from auvcas.codegen.batch_lib import BatchOutput, Segments, compiled_batch

__all__ = ["ChunkInput", "ChunkOutput", "SharedInput", "chunk_fingerprint", "run_chunk"]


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


def chunk_fingerprint(campaign: str, start: int, stop: int) -> str:
    """sha256 naming a chunk of one campaign: its identity (the spec's JSON, seed included)
    and its runs ``start .. stop - 1``."""
    return hashlib.sha256(f"{campaign}\n{start}:{stop}".encode()).hexdigest()


def _content_hash(metrics: np.ndarray, status: np.ndarray, z: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in (metrics, z):
        a = np.ascontiguousarray(a, dtype=np.float64)
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    h.update("\n".join(str(s) for s in np.asarray(status).tolist()).encode())
    return h.hexdigest()


def _check_sizes(data: bytes) -> None:
    """Refuse an ``.npz`` whose array headers announce more bytes than the file holds
    (numpy would allocate the announced array before finding the data missing)."""
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        for info in zf.infolist():
            if info.file_size > len(data) or info.compress_type != zipfile.ZIP_STORED:
                raise ValueError(f"member {info.filename} is not a stored array of this file")
            with zf.open(info) as fh:
                fmt = np.lib.format
                version = fmt.read_magic(fh)
                read = {(1, 0): fmt.read_array_header_1_0, (2, 0): fmt.read_array_header_2_0}
                if version not in read:
                    raise ValueError(f"member {info.filename}: npy version {version}")
                shape, _, dtype = read[version](fh)
            if dtype.hasobject:
                raise ValueError(f"member {info.filename} holds Python objects")
            if int(np.prod(shape, dtype=object)) * dtype.itemsize > info.file_size:
                raise ValueError(f"member {info.filename} announces {shape}, more than it holds")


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
    fingerprint : str
        :func:`chunk_fingerprint` of the campaign and runs it belongs to ("" until stored).
    """

    index: int
    start: int
    metrics: np.ndarray
    status: np.ndarray
    z: np.ndarray
    fingerprint: str = ""

    def content_hash(self) -> str:
        """sha256 of the chunk's numbers (shapes, metrics, depth, statuses)."""
        return _content_hash(self.metrics, self.status, self.z)

    def to_bytes(self) -> bytes:
        """``.npz`` bytes of the chunk, with its fingerprint and content hash."""
        buf = io.BytesIO()
        np.savez(buf, index=self.index, start=self.start, metrics=self.metrics,
                 status=self.status.astype("U16"), z=self.z,
                 fingerprint=np.str_(self.fingerprint),
                 content=np.str_(self.content_hash()))  # fmt: skip
        return buf.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes) -> ChunkOutput:
        """Inverse of :meth:`to_bytes`.

        Raises
        ------
        ValueError
            Truncated or corrupt bytes (not an ``.npz``, a missing or malformed array), or
            numbers that do not match the stored content hash; one line.
        """
        try:
            _check_sizes(data)
            with np.load(io.BytesIO(data), allow_pickle=False) as f:
                ch = cls(int(f["index"]), int(f["start"]),
                         np.asarray(f["metrics"], dtype=np.float64), f["status"].astype(str),
                         np.asarray(f["z"], dtype=np.float64),
                         str(f["fingerprint"][()]))  # fmt: skip
                stored = str(f["content"][()])
        except (zipfile.BadZipFile, EOFError, KeyError, OSError, ValueError, TypeError,
                zlib.error, MemoryError) as exc:  # fmt: skip
            raise ValueError(f"corrupt chunk ({type(exc).__name__}: {exc})"[:200]) from None
        if ch.content_hash() != stored:
            raise ValueError("its numbers do not match its content hash")
        return ch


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
