"""Where the chunks of a campaign run: a thread pool or a Dask cluster; stopping; storage.

:func:`run_threads` runs chunks on a :class:`~concurrent.futures.ThreadPoolExecutor` (the C
call releases the GIL), :func:`run_dask` on a ``dask.distributed`` client (:func:`connect`
opens one to ``tcp://HOST:PORT`` or to a new ``LocalCluster``).  Both take the chunks as a
generator, so chunks are packed while earlier ones run, and a ``stop`` event
(:func:`stop_on_signals`: SIGINT/SIGTERM) after which no chunk starts.  :class:`ChunkStore`
keeps finished chunks in ``DIR/chunks``, one atomically written file each, under a manifest
of the campaign that ``resume`` checks.
"""

from __future__ import annotations

import concurrent.futures as cf
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from auvcas.campaign.chunks import ChunkOutput, run_chunk
from auvcas.core._io import atomic_write_bytes, atomic_write_text

__all__ = ["CONNECT_TIMEOUT_S", "ChunkStore", "connect", "run_dask", "run_threads",
           "stop_on_signals"]  # fmt: skip

#: Seconds to wait for a Dask scheduler before giving up.
CONNECT_TIMEOUT_S = 5.0


# ----------------------------------------------------------------------------- stopping


@contextmanager
def stop_on_signals() -> Iterator[threading.Event]:
    """Within the block, SIGINT/SIGTERM set the yielded event (a campaign then stops after
    its running chunks, keeping them); a second signal raises KeyboardInterrupt."""
    import signal

    stop = threading.Event()

    def handler(signum: int, frame: Any) -> None:
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for s, h in old.items():
            signal.signal(s, h)


# ----------------------------------------------------------------------------- storage


class ChunkStore:
    """Finished chunks of a campaign in ``DIR/chunks`` (each file written atomically)."""

    def __init__(self, folder: Path, ident: str, resume: bool) -> None:
        self.dir = folder / "chunks"
        self.dir.mkdir(parents=True, exist_ok=True)
        manifest = self.dir / "campaign.json"
        if resume and manifest.exists() and manifest.read_text() != ident:
            raise ValueError(
                f"--resume: {folder} holds a different campaign; use another --out or drop --resume"
            )
        if not resume or not manifest.exists():
            for p in self.dir.glob("chunk_*.npz"):
                p.unlink()
            atomic_write_text(manifest, ident)

    def _path(self, c: int) -> Path:
        return self.dir / f"chunk_{c:05d}.npz"

    def load(self, n_chunks: int) -> dict[int, ChunkOutput]:
        out = {}
        for c in range(n_chunks):
            p = self._path(c)
            if p.exists():
                try:
                    out[c] = ChunkOutput.from_bytes(p.read_bytes())
                except (OSError, ValueError, KeyError):
                    continue  # unreadable: run it again
        return out

    def save(self, ch: ChunkOutput) -> None:
        atomic_write_bytes(self._path(ch.index), ch.to_bytes())


# ----------------------------------------------------------------------------- engines


def connect(address: str, workers: int) -> tuple[Any, Any]:
    """A ``dask.distributed.Client`` of ``address`` (``tcp://HOST:PORT``) or of a new
    ``LocalCluster`` (``local-dask``, ``workers`` processes of one thread).

    Returns ``(client, cluster or None)``.

    Raises
    ------
    ValueError
        The scheduler cannot be reached within :data:`CONNECT_TIMEOUT_S` (one line).
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ValueError(
            f"--scheduler {address} needs Dask: pip install 'auvcas[dask]' (or leave out "
            "--scheduler for the in-process thread pool)"
        ) from None

    if address == "local-dask":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)  # fmt: skip
        return Client(cluster), cluster
    try:
        return Client(address, timeout=CONNECT_TIMEOUT_S), None
    except (OSError, TimeoutError, ValueError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise ValueError(
            f"--scheduler {address!r} cannot be reached within {CONNECT_TIMEOUT_S:g} s "
            f"({reason[:160]})"
        ) from None


def run_threads(common, chunks, workers, on_done, stop) -> None:
    # chunks is a generator: each is packed (Python, ~0.3 ms per run) while the threads
    # already run earlier chunks in C with the GIL released
    with cf.ThreadPoolExecutor(max_workers=workers, thread_name_prefix="auvcas-mc") as ex:
        pending: set = set()

        def drain(timeout: float | None) -> None:
            nonlocal pending
            done, pending = cf.wait(pending, timeout=timeout, return_when=cf.FIRST_COMPLETED)
            for f in done:
                on_done(f.result())

        for ch in chunks:
            if stop is not None and stop.is_set():
                break
            pending.add(ex.submit(run_chunk, common, ch))
            drain(0)
        while pending and not (stop is not None and stop.is_set()):
            drain(0.2)
        for f in pending:
            f.cancel()
        for f in cf.as_completed([f for f in pending if not f.cancelled()]):
            on_done(f.result())  # chunks already running finish and are kept


def run_dask(common, chunks, client, on_done, stop) -> None:
    from dask.distributed import as_completed

    shared = client.scatter(common, broadcast=True)
    ac = as_completed()
    futures = []
    for ch in chunks:
        if stop is not None and stop.is_set():
            break
        f = client.submit(run_chunk, shared, ch, pure=False)
        futures.append(f)
        ac.add(f)
    for f in ac:
        on_done(f.result())
        if stop is not None and stop.is_set():
            for g in futures:
                if not g.done():
                    g.cancel()
            return
