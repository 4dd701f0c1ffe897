"""Where the chunks of a campaign run: a thread pool or a Dask cluster; stopping; storage.

:func:`run_threads` runs chunks on a :class:`~concurrent.futures.ThreadPoolExecutor` (the C
call releases the GIL), :func:`run_dask` on a ``dask.distributed`` client (:func:`connect`
opens one to ``tcp://HOST:PORT`` or to a new ``LocalCluster``).  Both take the chunks as a
generator, so chunks are packed while earlier ones run, and a ``stop`` event
(:func:`stop_on_signals`: SIGINT/SIGTERM) after which no chunk starts.  :class:`ChunkStore`
keeps finished chunks in ``DIR/chunks``, one atomically written file each, under a manifest
of the campaign that ``resume`` checks, and re-checks every chunk it loads.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import errno
import os
import re
import secrets
import stat
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from auvcas.campaign.chunks import ChunkOutput, chunk_fingerprint, run_chunk
from auvcas.core._io import UnsafeOutputError
from auvcas.core.names import RunStatus

__all__ = ["CHUNK_ENTRIES", "CONNECT_TIMEOUT_S", "KEEP", "ChunkStore", "connect", "run_dask",
           "run_threads", "stop_on_signals"]  # fmt: skip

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


#: Entries a campaign's ``chunks`` folder may hold: the chunk files, the campaign's
#: identity, and the temporary files of an atomic write cut short by a kill.
CHUNK_ENTRIES = re.compile(
    r"chunk_\d{5}\.npz|campaign\.json|\.(chunk_\d{5}\.npz|campaign\.json)\.[0-9a-f]{16}\.tmp"
)

#: Folders of an output set carried over by :func:`auvcas.core._io.atomic_folder`.
KEEP = {"chunks": CHUNK_ENTRIES}

#: Largest ``chunks/campaign.json`` read back [bytes].
_MAX_IDENT_BYTES = 1 << 20

_DIR_FLAGS = os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0)


def _open_dir(name: str | Path, where: Path, dir_fd: int | None = None) -> int:
    """Open folder ``name`` (relative to ``dir_fd``) without following a link; it must be
    a folder of this user."""
    try:
        fd = os.open(name, _DIR_FLAGS, dir_fd=dir_fd)
    except OSError as exc:
        if exc.errno in (errno.ELOOP, errno.ENOTDIR):
            raise UnsafeOutputError(
                f"{where} is a symbolic link or not a folder; auvcas never follows links in "
                "an output folder"
            ) from None
        raise OSError(f"cannot open {where}: {exc.strerror or exc}") from None
    st = os.fstat(fd)
    if st.st_uid != os.geteuid():
        os.close(fd)
        raise UnsafeOutputError(f"{where} is owned by another user (uid {st.st_uid}); refusing it")
    return fd


class ChunkStore:
    """Finished chunks of a campaign in ``DIR/chunks`` (each file written atomically).

    Every operation goes through descriptors of ``DIR`` and ``DIR/chunks`` opened with
    ``O_NOFOLLOW``, so a link planted as ``chunks`` (or swapped in later) is refused and
    nothing outside the folder is read, written or deleted.  Each stored chunk carries
    the fingerprint of its campaign and runs and a hash of its numbers;
    :meth:`load` returns only the chunks that pass every check, and the reasons for the
    others (which the campaign reruns).

    Parameters
    ----------
    folder : path
        The campaign's output folder (created if missing).
    ident : str
        The campaign's identity (the spec's JSON): what ``resume`` compares.
    resume : bool
        Keep the chunks of the same campaign; otherwise they are removed.
    """

    def __init__(self, folder: Path, ident: str, resume: bool) -> None:
        self.folder = Path(folder)
        self.dir = self.folder / "chunks"
        self.ident = ident
        self.folder.mkdir(parents=True, exist_ok=True)
        self._out_fd = _open_dir(self.folder, self.folder)
        try:
            with contextlib.suppress(FileExistsError):
                os.mkdir("chunks", dir_fd=self._out_fd)
            self._fd = _open_dir("chunks", self.dir, self._out_fd)
        except BaseException:
            os.close(self._out_fd)
            raise
        stored = self._read("campaign.json", _MAX_IDENT_BYTES)
        if resume and stored is not None and stored != ident.encode():
            self.close()
            raise ValueError(
                f"--resume: {folder} holds a different campaign; use another --out or drop --resume"
            )
        if not resume or stored is None:
            for name in os.listdir(self._fd):
                if name.startswith("chunk_") and name.endswith(".npz"):
                    os.unlink(name, dir_fd=self._fd)
            self._write("campaign.json", ident.encode())

    def close(self) -> None:
        """Close the folder descriptors."""
        for fd in (getattr(self, "_fd", None), getattr(self, "_out_fd", None)):
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._fd = self._out_fd = None

    def __enter__(self) -> ChunkStore:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    @staticmethod
    def _name(c: int) -> str:
        return f"chunk_{c:05d}.npz"

    def _read(self, name: str, max_bytes: int) -> bytes | None:
        """Bytes of regular file ``name`` (no link followed), None if absent."""
        try:
            fd = os.open(name, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK, dir_fd=self._fd)
        except FileNotFoundError:
            return None
        except OSError as exc:
            raise ValueError(f"{self.dir / name}: {exc.strerror or exc}") from None
        try:
            st = os.fstat(fd)
            if not stat.S_ISREG(st.st_mode):
                raise ValueError(f"{self.dir / name} is not a regular file")
            if st.st_size > max_bytes:
                raise ValueError(f"{self.dir / name} has {st.st_size} bytes, over {max_bytes}")
            with os.fdopen(fd, "rb", closefd=False) as fh:
                data = fh.read(max_bytes + 1)
            if len(data) > max_bytes:
                raise ValueError(f"{self.dir / name} is over {max_bytes} bytes")
            return data
        finally:
            os.close(fd)

    def _write(self, name: str, data: bytes) -> None:
        """Write ``name`` atomically inside the folder (a fresh ``O_EXCL`` temporary file,
        then a rename that replaces, never follows, what is there)."""
        tmp = f".{name}.{secrets.token_hex(8)}.tmp"
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o666,
                     dir_fd=self._fd)  # fmt: skip
        try:
            with os.fdopen(fd, "wb", closefd=False) as fh:
                fh.write(data)
            os.replace(tmp, name, src_dir_fd=self._fd, dst_dir_fd=self._fd)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp, dir_fd=self._fd)
            raise
        finally:
            os.close(fd)

    def load(
        self, spans: list[tuple[int, int]], n_env: int, n_metrics: int
    ) -> tuple[dict[int, ChunkOutput], dict[int, str]]:
        """The stored chunks that belong here, and why each other stored chunk does not.

        Parameters
        ----------
        spans : list of (start, stop)
            The runs of every chunk of the campaign.
        n_env, n_metrics : int
            Columns of a chunk's depth envelope and metrics.

        Returns
        -------
        (good, bad)
            ``good[c]``: chunk ``c``; ``bad[c]``: a one-line reason (another campaign's
            or another chunk's runs, truncated, numbers changed...).
        """
        good: dict[int, ChunkOutput] = {}
        bad: dict[int, str] = {}
        valid = {str(s) for s in RunStatus}
        for c, (start, stop) in enumerate(spans):
            rows = stop - start
            limit = 2 * rows * (n_env + n_metrics + 16) * 8 + (1 << 16)
            try:
                data = self._read(self._name(c), limit)
                if data is None:
                    continue
                ch = ChunkOutput.from_bytes(data)
            except ValueError as exc:
                bad[c] = str(exc)
                continue
            if ch.fingerprint != chunk_fingerprint(self.ident, start, stop):
                bad[c] = "it belongs to another campaign or to other runs (fingerprint)"
            elif (ch.index, ch.start) != (c, start):
                bad[c] = f"it holds chunk {ch.index} (runs from {ch.start})"
            elif (ch.metrics.shape != (rows, n_metrics) or ch.status.shape != (rows,)
                  or ch.z.shape != (rows, n_env)):  # fmt: skip
                bad[c] = f"truncated: {ch.status.shape[0]} of {rows} runs"
            elif not set(ch.status.tolist()) <= valid:
                bad[c] = "unknown run status"
            else:
                good[c] = ch
        return good, bad

    def save(self, ch: ChunkOutput) -> None:
        """Store ``ch`` with its fingerprint."""
        fp = chunk_fingerprint(self.ident, ch.start, ch.start + len(ch.status))
        self._write(self._name(ch.index), dataclasses.replace(ch, fingerprint=fp).to_bytes())


# ----------------------------------------------------------------------------- engines


def connect(address: str, workers: int) -> tuple[Any, Any]:
    """A ``dask.distributed.Client`` of ``address`` (``tcp://HOST:PORT``) or of a new
    ``LocalCluster`` (``local-dask``, ``workers`` processes of one thread).

    Returns ``(client, cluster or None)``.

    The connection and the handshake together are bounded by :data:`CONNECT_TIMEOUT_S`:
    the scheduler's handshake is first read and checked on a plain socket
    (:func:`_probe_scheduler`), so a peer that sends junk or stays silent is refused in
    time, without the Dask client allocating what the junk announces.

    Raises
    ------
    ValueError
        The scheduler cannot be reached within :data:`CONNECT_TIMEOUT_S`, or the peer is
        not a Dask scheduler (one line).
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
    deadline = time.monotonic() + CONNECT_TIMEOUT_S
    try:
        _probe_scheduler(address, deadline)
        client = _before(deadline, lambda left: Client(address, timeout=left))
    except (OSError, TimeoutError, ValueError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise ValueError(
            f"--scheduler {address!r} cannot be reached within {CONNECT_TIMEOUT_S:g} s "
            f"({reason[:160]})"
        ) from None
    except _NotDask as exc:
        raise ValueError(f"--scheduler {address!r} is not a Dask scheduler ({exc})") from None
    return client, None


#: Largest handshake accepted from a scheduler before it is trusted [bytes] (a real one
#: sends ~100 bytes).
MAX_HANDSHAKE_BYTES = 1 << 16


class _NotDask(Exception):
    """The peer answered, but not as a Dask scheduler does."""


def _probe_scheduler(address: str, deadline: float) -> None:
    """Read a scheduler's handshake on a plain socket before ``dask.distributed`` sees it.

    A Dask scheduler sends its handshake as soon as a connection is accepted: an 8-byte
    length, then that many bytes of msgpack frames holding a dict with ``compression``.
    A peer that stays silent is given up at ``deadline``; one that announces more than
    :data:`MAX_HANDSHAKE_BYTES` or sends anything else is refused without allocating
    what it announced.

    Raises
    ------
    TimeoutError, OSError
        No connection, or no complete handshake before ``deadline``.
    _NotDask
        The peer sent something that is not a Dask handshake.
    """
    import socket
    import struct
    from urllib.parse import urlsplit

    parts = urlsplit(address)
    if parts.scheme not in ("tcp", "") or parts.hostname is None or parts.port is None:
        raise ValueError(f"expected tcp://HOST:PORT or local-dask, got {address[:80]!r}")

    def left() -> float:
        t = deadline - time.monotonic()
        if t <= 0:
            raise TimeoutError("no handshake from the peer in time")
        return t

    with socket.create_connection((parts.hostname, parts.port), timeout=left()) as sock:

        def recv_exact(n: int) -> bytes:
            buf = bytearray()
            while len(buf) < n:
                sock.settimeout(left())
                try:
                    block = sock.recv(min(n - len(buf), 65536))
                except TimeoutError:
                    raise TimeoutError("no handshake from the peer in time") from None
                if not block:
                    raise _NotDask("it closed the connection during the handshake")
                buf += block
            return bytes(buf)

        (n,) = struct.unpack("<Q", recv_exact(8))
        if n > MAX_HANDSHAKE_BYTES:
            raise _NotDask(f"it announced a {n}-byte handshake; at most {MAX_HANDSHAKE_BYTES}")
        payload = recv_exact(n)
    try:
        from distributed.protocol.core import loads
        from distributed.protocol.utils import unpack_frames

        frames, buffers = unpack_frames(payload, partial=True)
        msg = None if buffers else loads(frames)
    except Exception:  # noqa: BLE001 - whatever junk the decoder chokes on is refused
        msg = None
    if not isinstance(msg, dict) or "compression" not in msg:
        raise _NotDask("its handshake does not decode as Dask's")


def _before(deadline: float, make: Callable[[float], Any]) -> Any:
    """``make(seconds_left)`` on a daemon thread, given up at ``deadline`` (a Dask client
    whose peer stops answering mid-handshake waits without a timeout of its own)."""
    box: dict[str, Any] = {}

    def target() -> None:
        try:
            box["value"] = make(max(0.1, deadline - time.monotonic()))
        except BaseException as exc:  # noqa: BLE001 - re-raised in the caller's thread
            box["error"] = exc

    th = threading.Thread(target=target, name="auvcas-dask-connect", daemon=True)
    th.start()
    th.join(max(0.0, deadline - time.monotonic()) + 0.5)
    if th.is_alive():
        raise TimeoutError("the handshake did not complete")
    if "error" in box:
        raise box["error"]
    return box["value"]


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
