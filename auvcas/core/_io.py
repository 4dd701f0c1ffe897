"""Trusted file boundaries: bounded input reads, output folders, atomic writes, JSON.

Inputs are read only from regular files, up to a stated size (:func:`read_input`), and
JSON is refused beyond :data:`MAX_NESTING` levels.  Output folders are never followed
through a link, must belong to this user, are locked against a second writer
(:func:`output_lock`) and receive their files as one set swapped in whole
(:class:`atomic_folder`); files a user added are never deleted.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import math
import os
import re
import stat
import tempfile
import threading
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np


def _file_mode() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


_FILE_MODE = _file_mode()


def to_jsonable(obj: Any) -> Any:
    """Convert numpy arrays/scalars and dataclass-like objects to JSON-ready values.

    Non-finite floats become ``None`` (JSON ``null``), so the output is strict JSON.
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.bool_ | bool):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, complex | np.complexfloating):
        return [to_jsonable(obj.real), to_jsonable(obj.imag)]
    return obj


def dumps(obj: Any) -> str:
    """Strict JSON text of ``obj`` (see :func:`to_jsonable`)."""
    return json.dumps(to_jsonable(obj), indent=2, allow_nan=False)


def atomic_write(path: str | os.PathLike, writer: Callable[[Path], None]) -> Path:
    """Write a file atomically: ``writer(tmp)`` fills a temp file that is then renamed.

    Parameters
    ----------
    path : path-like
        Final file name.  Its folder must exist.
    writer : callable
        Called with the temporary path; must create the file there.

    Returns
    -------
    pathlib.Path
        The final path.  A reader never sees a half-written file; on failure the temp
        file is removed and any previous file at ``path`` is left untouched.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        writer(tmp_path)
        os.chmod(tmp_path, _FILE_MODE)  # mkstemp makes 0600; give the usual umask-based mode
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    return atomic_write(path, lambda p: p.write_bytes(data))


#: Name of the file written last into an output set: the list of its files with their
#: sizes and sha256.  A folder without it (or whose files do not match it) is incomplete.
MANIFEST = "manifest.json"

#: Marker file inside a temporary folder of an output set: the pid, host and start time
#: of the run that owns it.  Only marked folders whose run is gone are ever removed.
TMP_MARKER = ".auvcas-tmp.json"

#: Age [s] after which a marked temporary folder written on another host is removed (its
#: pid cannot be checked from here).
_STALE_FOREIGN_S = 86400.0

#: Largest manifest read back [bytes].
MAX_MANIFEST_BYTES = 16 * 2**20

#: Deepest nesting of arrays and objects accepted in a JSON input file.
MAX_NESTING = 32


def _digest(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


class Terminated(BaseException):
    """SIGTERM turned into an exception, so that an output set is cleaned up.

    Attributes
    ----------
    signum : int
        The signal number (15).  The CLI exits ``128 + signum`` after one line.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(f"terminated by signal {signum}")
        self.signum = signum


def raise_terminated(signum: int, frame: Any) -> None:
    """Signal handler raising :class:`Terminated` in the main thread."""
    raise Terminated(signum)


# ----------------------------------------------------------------------------- bounded reads


def _file_kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a pipe"),
        (stat.S_ISSOCK, "a socket"), (stat.S_ISLNK, "a symbolic link"),
    ):  # fmt: skip
        if test(mode):
            return name
    return "not a regular file"


def read_input(
    path: str | os.PathLike, what: str, max_bytes: int, *, follow_links: bool = True
) -> bytes:
    """The bytes of input file ``path``: a regular file of at most ``max_bytes`` bytes.

    Devices, pipes, sockets and folders are refused without reading them (a link to
    ``/dev/zero`` is refused at once), and a file is never read past ``max_bytes + 1``.

    Parameters
    ----------
    path : path-like
    what : str
        What the file is (``"vehicle"``, ``"schedule"``...), for the messages.
    max_bytes : int
        Size limit [bytes].
    follow_links : bool
        False: a symbolic link is refused (``O_NOFOLLOW``).

    Raises
    ------
    ValueError
        One line naming the file: missing, unreadable, not a regular file, or too large.
    """
    p = Path(path)
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    if not follow_links:
        flags |= os.O_NOFOLLOW
    try:
        fd = os.open(p, flags)
    except FileNotFoundError:
        raise ValueError(f"{p}: {what} file not found") from None
    except OSError as exc:
        if not follow_links and os.path.islink(p):
            raise ValueError(f"{p}: {what} file is a symbolic link; refusing it") from None
        raise ValueError(f"{p}: cannot read {what} file ({exc.strerror or exc})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(
                f"{p}: a {what} file must be a regular file, not {_file_kind(st.st_mode)}"
            )
        if st.st_size > max_bytes:
            raise ValueError(
                f"{p}: {what} file has {st.st_size} bytes, over the limit of {max_bytes} bytes"
            )
        parts, n = [], 0
        while True:
            try:
                block = os.read(fd, min(1 << 20, max_bytes + 1 - n))
            except OSError as exc:
                raise ValueError(f"{p}: cannot read {what} file ({exc.strerror or exc})") from None
            if not block:
                break
            parts.append(block)
            n += len(block)
            if n > max_bytes:
                raise ValueError(f"{p}: {what} file is over the limit of {max_bytes} bytes")
        return b"".join(parts)
    finally:
        os.close(fd)


def read_input_text(path: str | os.PathLike, what: str, max_bytes: int) -> str:
    """:func:`read_input` decoded as UTF-8 (a one-line ``ValueError`` if it is not)."""
    data = read_input(path, what, max_bytes)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{Path(path)}: not a UTF-8 text file") from None


_JSON_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.S)


def nesting_depth(data: bytes) -> int:
    """Deepest nesting of ``[``/``{`` in JSON text ``data``, strings skipped (linear time)."""
    stripped = _JSON_STRING.sub(b"", data)
    a = np.frombuffer(stripped, dtype=np.uint8)
    if a.size == 0:
        return 0
    step = ((a == ord("[")) | (a == ord("{"))).astype(np.int64)
    step -= ((a == ord("]")) | (a == ord("}"))).astype(np.int64)
    return int(max(0, np.cumsum(step).max()))


def loads_json_bytes(data: bytes, where: str, what: str, max_depth: int = MAX_NESTING) -> Any:
    """JSON value of ``data``; one-line ``ValueError`` (naming ``where``) if it is not
    UTF-8 JSON or nests deeper than ``max_depth``."""
    if nesting_depth(data) > max_depth:
        raise ValueError(f"{where}: {what} file nests deeper than {max_depth} levels")
    try:
        return json.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise ValueError(f"{where}: not a UTF-8 text file") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{where} is not a {what} file (not JSON: {exc.msg})") from None
    except RecursionError:  # pragma: no cover - caught by the depth check
        raise ValueError(f"{where}: {what} file nests too deeply") from None


def load_json_file(
    path: str | os.PathLike, what: str, max_bytes: int, max_depth: int = MAX_NESTING
) -> Any:
    """The JSON value of input file ``path`` (:func:`read_input`, then
    :func:`loads_json_bytes`)."""
    return loads_json_bytes(read_input(path, what, max_bytes), str(Path(path)), what, max_depth)


# ----------------------------------------------------------------------------- output folders


class UnsafeOutputError(PermissionError):
    """An output folder that auvcas refuses to write into (one-line message)."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else "unsafe output folder"


def _check_dir_stat(path: Path, st: os.stat_result) -> None:
    """Refuse a folder that is a link, not a folder, owned by another user or writable
    by other users (as ssh refuses such a ``~/.ssh``)."""
    if stat.S_ISLNK(st.st_mode):
        raise UnsafeOutputError(f"output folder {str(path)!r} is a symbolic link; refusing it")
    if not stat.S_ISDIR(st.st_mode):
        raise NotADirectoryError(f"output folder {str(path)!r} exists and is not a folder")
    if st.st_uid != os.geteuid():
        raise UnsafeOutputError(
            f"output folder {str(path)!r} is owned by another user (uid {st.st_uid}); refusing it"
        )
    group_other = st.st_mode & stat.S_IWGRP and st.st_gid != os.getegid()
    if st.st_mode & stat.S_IWOTH or group_other:
        raise UnsafeOutputError(
            f"output folder {str(path)!r} is writable by other users (mode "
            f"{stat.S_IMODE(st.st_mode):o}); refusing it"
        )


def _manifest_names(out: Path) -> set[str] | None:
    try:
        info = loads_json_bytes(
            read_input(out / MANIFEST, "manifest", MAX_MANIFEST_BYTES, follow_links=False),
            str(out / MANIFEST), "manifest",
        )  # fmt: skip
        return {str(k) for k in info["files"]}
    except (ValueError, KeyError, TypeError):
        return None


def _listing(names: list[str], n: int = 5) -> str:
    shown = ", ".join(names[:n])
    return shown + (f" and {len(names) - n} more" if len(names) > n else "")


def _scan_folder(out: Path, keep: Mapping[str, re.Pattern[str]]) -> None:
    """Refuse a non-empty ``out`` holding links, entries of another user, or files that
    auvcas did not write (not in its manifest, nor a ``keep`` folder's own names)."""
    listed = _manifest_names(out) if (out / MANIFEST).is_file() else None
    euid = os.geteuid()
    links: list[str] = []
    foreign: list[str] = []
    unknown: list[str] = []

    def walk(folder: Path, rel: str, pattern: re.Pattern[str] | None) -> None:
        with os.scandir(folder) as it:
            entries = sorted(it, key=lambda e: e.name)
        for e in entries:
            name = f"{rel}{e.name}"
            st = e.stat(follow_symlinks=False)
            if stat.S_ISLNK(st.st_mode):
                links.append(f"{name} -> {os.readlink(e.path)}")
                continue
            if st.st_uid != euid:
                foreign.append(name)
                continue
            if not rel and e.name in keep and stat.S_ISDIR(st.st_mode):
                walk(Path(e.path), f"{name}/", keep[e.name])
            elif pattern is not None:
                if not (stat.S_ISREG(st.st_mode) and pattern.fullmatch(e.name)):
                    unknown.append(name)
            elif stat.S_ISDIR(st.st_mode):
                walk(Path(e.path), f"{name}/", None)
            elif name in (MANIFEST, TMP_MARKER):
                continue
            elif listed is None or name not in listed:
                unknown.append(name)

    walk(out, "", None)
    where = f"output folder {str(out)!r}"
    if links:
        raise UnsafeOutputError(
            f"{where} holds symbolic links ({_listing(links)}); auvcas never follows links "
            "in an output folder: remove them or choose another folder"
        )
    if foreign:
        raise UnsafeOutputError(
            f"{where} holds entries owned by another user ({_listing(foreign)}); refusing it"
        )
    if unknown:
        why = f"no {MANIFEST}" if listed is None else f"not in its {MANIFEST}"
        raise FileExistsError(
            f"{where} holds files that auvcas did not write ({why}): {_listing(unknown)}; "
            "move them or choose an empty or new folder"
        )


def check_output_folder(
    out: str | os.PathLike, keep: Mapping[str, re.Pattern[str]] | None = None
) -> Path:
    """Check that ``out`` can receive an output set (before any long work starts).

    ``out`` must be absent, an empty folder, or a folder holding an earlier auvcas set
    (only the files of its :data:`MANIFEST`, plus the ``keep`` folders whose entries match
    their patterns, e.g. a campaign's ``chunks``).  It must be a real folder (not a link)
    owned by this user and not writable by others, it must hold no links and no entry of
    another user, and its parent must be writable.  Nothing else is ever overwritten.

    Raises
    ------
    OSError
        One line naming the folder and what is wrong (the files a user added, the links).
    """
    out = Path(out).absolute()
    try:
        st: os.stat_result | None = os.lstat(out)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OSError(f"cannot inspect output folder {str(out)!r}: {exc.strerror}") from None
    if st is not None:
        _check_dir_stat(out, st)
        _scan_folder(out, keep or {})
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.mkdtemp(prefix=f".{out.name}.probe-", dir=out.parent)
        os.rmdir(probe)
    except OSError as exc:
        raise OSError(
            f"cannot write next to output folder {str(out)!r}: {exc.strerror or exc}"
        ) from None
    return out


def prepare_dir(out: str | os.PathLike) -> Path:
    """Create folder ``out`` if missing and check it can take output files safely.

    For commands that add named files to a folder (each written atomically: a fresh
    temporary file renamed over the name, which replaces a planted link instead of
    following it).  The folder itself must not be a link, must belong to this user and
    must not be writable by others.

    Raises
    ------
    OSError
        One line naming the folder.
    """
    out = Path(out).absolute()
    try:
        out.mkdir(parents=True, exist_ok=True)
        st = os.lstat(out)
    except FileExistsError:
        st = os.lstat(out)
    except OSError as exc:
        raise OSError(f"cannot create output folder {str(out)!r}: {exc.strerror or exc}") from None
    _check_dir_stat(out, st)
    return out


_HELD: dict[tuple[int, int], list[int]] = {}
_HELD_GUARD = threading.Lock()


@contextmanager
def output_lock(out: str | os.PathLike) -> Iterator[Path]:
    """Hold an exclusive lock (``flock``) on output folder ``out`` for the block.

    The folder is created if missing (and removed again if it is still empty at the
    end), opened without following a link (``O_NOFOLLOW``) and checked like
    :func:`check_output_folder` checks it.  A second writer -- another process, or the
    same one through another path -- is refused at once.  Re-entrant within one process.

    Raises
    ------
    BlockingIOError
        Another run holds the folder (one line).
    OSError
        The folder is a link, is owned or writable by another user, or cannot be made.
    """
    out = Path(out).absolute()
    created = False
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        os.mkdir(out)
        created = True
    except FileExistsError:
        pass
    except OSError as exc:
        raise OSError(f"cannot create output folder {str(out)!r}: {exc.strerror or exc}") from None
    flags = os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(out, flags)
    except OSError as exc:
        st = os.lstat(out) if os.path.lexists(out) else None
        if st is not None:
            _check_dir_stat(out, st)
        raise OSError(f"cannot open output folder {str(out)!r}: {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)
        _check_dir_stat(out, st)
    except BaseException:
        os.close(fd)
        raise
    key = (st.st_dev, st.st_ino)
    with _HELD_GUARD:
        held = _HELD.get(key)
        if held is not None:
            held[1] += 1
            os.close(fd)
        else:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                raise BlockingIOError(
                    f"output folder {str(out)!r} is in use by another auvcas run (it holds "
                    "the folder's lock); wait for it to finish or choose another folder"
                ) from None
            _HELD[key] = [fd, 1]
    try:
        yield out
    finally:
        with _HELD_GUARD:
            held = _HELD[key]
            held[1] -= 1
            if held[1] == 0:
                del _HELD[key]
                os.close(held[0])
        if created:
            with contextlib.suppress(OSError):
                os.rmdir(out)  # only if still empty: nothing was written


def _proc_start(pid: int) -> str | None:
    """Start time of process ``pid`` in clock ticks since boot (Linux), else None."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
        return text.rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def _write_marker(folder: Path) -> None:
    import socket
    import time

    info = {"pid": os.getpid(), "host": socket.gethostname(), "started": time.time(),
            "proc_start": _proc_start(os.getpid())}  # fmt: skip
    (folder / TMP_MARKER).write_text(json.dumps(info), encoding="utf-8")


def _marked_stale(folder: Path) -> bool:
    """True if ``folder`` is a temporary set folder of auvcas (a valid :data:`TMP_MARKER`,
    owned by this user) whose run is gone (pid dead or reused; other host: a day old)."""
    import socket
    import time

    try:
        st = os.lstat(folder)
        if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.geteuid():
            return False
        info = loads_json_bytes(
            read_input(folder / TMP_MARKER, "marker", 4096, follow_links=False),
            str(folder), "marker",
        )  # fmt: skip
        pid, host, started = info["pid"], info["host"], float(info["started"])
        if not isinstance(pid, int) or isinstance(pid, bool) or pid <= 0:
            return False
    except (OSError, ValueError, KeyError, TypeError):
        return False
    if host != socket.gethostname():
        return time.time() - started > _STALE_FOREIGN_S
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False  # alive, another user's
    recorded = info.get("proc_start")
    return recorded is not None and _proc_start(pid) != recorded  # pid reused


def _clean_stale_sets(out: Path) -> None:
    """Remove the temporary folders of killed runs next to ``out``: only those auvcas
    marked as its own (:func:`_marked_stale`), never e.g. a user's ``.out.backup-2025``."""
    import shutil

    for p in out.parent.glob(f".{out.name}.*-*"):
        if _marked_stale(p):
            shutil.rmtree(p, ignore_errors=True)


class atomic_folder:
    """Write a set of files into a temporary sibling folder, then swap it in whole.

    ``with atomic_folder(out) as tmp: ...`` -- write every file into ``tmp``; on leaving
    the block a :data:`MANIFEST` (files, sizes, sha256) is written last and ``tmp``
    replaces ``out`` (an earlier set there is removed only after the new one is in place).
    The folder's lock (:func:`output_lock`) is held throughout, so a second writer is
    refused.  On any exception, SIGINT or SIGTERM (:class:`Terminated`) the temporary
    folder is removed and ``out`` is left as it was; a SIGKILL leaves a hidden
    ``.out.tmp-*`` sibling holding a :data:`TMP_MARKER`, removed by the next run once
    the killed process is gone.  Readers treat a folder without a matching manifest as
    incomplete.

    Parameters
    ----------
    out : path-like
        The output folder (see :func:`check_output_folder`).
    keep : mapping of str to compiled pattern, optional
        Sub-folders of an earlier ``out`` carried over into the new set (moved, not
        copied), e.g. a campaign's ``chunks``; their entries must match the pattern.  They
        are not listed in the manifest.
    """

    def __init__(
        self, out: str | os.PathLike, keep: Mapping[str, re.Pattern[str]] | None = None
    ) -> None:
        self.keep = dict(keep or {})
        self.out = check_output_folder(out, self.keep)
        self.tmp: Path | None = None
        self._old_handler: Any = None
        self._lock: Any = None

    def __enter__(self) -> Path:
        import signal

        self._lock = output_lock(self.out)
        self._lock.__enter__()
        try:
            check_output_folder(self.out, self.keep)  # again, now that it is ours
            _clean_stale_sets(self.out)
            self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.tmp-", dir=self.out.parent))
            _write_marker(self.tmp)
            os.chmod(self.tmp, 0o777 & ~_umask())
        except BaseException:
            if self.tmp is not None:
                import shutil

                shutil.rmtree(self.tmp, ignore_errors=True)
            self._lock.__exit__(None, None, None)
            raise
        if threading.current_thread() is threading.main_thread():
            self._old_handler = signal.signal(signal.SIGTERM, raise_terminated)
        return self.tmp

    def _swap(self) -> None:
        import shutil

        assert self.tmp is not None
        moved: list[str] = []
        try:
            for name in self.keep:
                src = self.out / name
                if os.path.isdir(src) and not os.path.islink(src):
                    os.rename(src, self.tmp / name)
                    moved.append(name)
            files = sorted(
                p for p in self.tmp.rglob("*")
                if p.is_file() and p.name != TMP_MARKER
                and p.relative_to(self.tmp).parts[0] not in self.keep
            )  # fmt: skip
            manifest = {
                "files": {
                    str(p.relative_to(self.tmp)): {"size": p.stat().st_size, "sha256": _digest(p)}
                    for p in files
                }
            }
            atomic_write_text(self.tmp / MANIFEST, dumps(manifest) + "\n")
            old = None
            if self.out.exists():
                old = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.old-", dir=self.out.parent))
                _write_marker(old)
                os.rename(self.out, old / "set")
            try:
                os.rename(self.tmp, self.out)
            except BaseException:
                if old is not None and not self.out.exists():
                    os.rename(old / "set", self.out)
                raise
        except BaseException:
            for name in moved:  # the carried-over folders go back where they were
                with contextlib.suppress(OSError):
                    os.rename(self.tmp / name, self.out / name)
            raise
        with contextlib.suppress(OSError):
            (self.out / TMP_MARKER).unlink()
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> bool:
        import shutil
        import signal

        assert self.tmp is not None
        try:
            if exc_type is None:
                self._swap()
        except BaseException:
            shutil.rmtree(self.tmp, ignore_errors=True)
            raise
        finally:
            if (
                self._old_handler is not None
                and threading.current_thread() is threading.main_thread()
            ):
                signal.signal(signal.SIGTERM, self._old_handler)
            if exc_type is not None:
                shutil.rmtree(self.tmp, ignore_errors=True)
            self._lock.__exit__(None, None, None)
        return False


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def verify_manifest(out: str | os.PathLike) -> bool:
    """True if ``out`` holds a complete set: every file of its manifest, unchanged."""
    out = Path(out)
    try:
        info = json.loads((out / MANIFEST).read_text(encoding="utf-8"))
        return all(
            (out / name).stat().st_size == meta["size"] and _digest(out / name) == meta["sha256"]
            for name, meta in info["files"].items()
        )
    except (OSError, ValueError, KeyError, TypeError):
        return False


def write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as strict JSON (:func:`dumps`) to ``path``, atomically."""
    return atomic_write_text(path, dumps(obj) + "\n")
