"""Atomic file output and JSON conversion used by the reports and the CLI."""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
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

#: Age [s] after which a temporary sibling folder of a killed run is removed.
_STALE_SET_S = 600.0


def _digest(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def check_output_folder(out: str | os.PathLike) -> Path:
    """Check that ``out`` can receive an output set (before any long work starts).

    ``out`` must be absent, an empty folder, or a folder holding an earlier auvcas set
    (with a :data:`MANIFEST`), and its parent must be writable.  Nothing else is ever
    overwritten.

    Raises
    ------
    OSError
        One line naming the folder and what is wrong.
    """
    out = Path(out).absolute()
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"output folder {str(out)!r} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not (out / MANIFEST).is_file():
        raise FileExistsError(
            f"output folder {str(out)!r} holds files that auvcas did not write (no {MANIFEST}); "
            "choose an empty or new folder"
        )
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.mkdtemp(prefix=f".{out.name}.probe-", dir=out.parent)
        os.rmdir(probe)
    except OSError as exc:
        raise OSError(
            f"cannot write next to output folder {str(out)!r}: {exc.strerror or exc}"
        ) from None
    return out


def _clean_stale_sets(out: Path) -> None:
    import shutil
    import time

    now = time.time()
    for p in out.parent.glob(f".{out.name}.*-*"):
        try:
            if p.is_dir() and now - p.lstat().st_mtime > _STALE_SET_S:
                shutil.rmtree(p, ignore_errors=True)
        except OSError:
            pass  # another run removed it first


class _Terminated(BaseException):
    """SIGTERM turned into an exception, so that the output set is cleaned up."""


def _raise_terminated(signum: int, frame: Any) -> None:
    raise _Terminated(f"terminated by signal {signum}")


class atomic_folder:
    """Write a set of files into a temporary sibling folder, then swap it in whole.

    ``with atomic_folder(out) as tmp: ...`` -- write every file into ``tmp``; on leaving
    the block a :data:`MANIFEST` (files, sizes, sha256) is written last and ``tmp``
    replaces ``out`` (an earlier set there is removed only after the new one is in place).
    On any exception, SIGINT or SIGTERM the temporary folder is removed and ``out`` is
    left as it was; a SIGKILL leaves a hidden ``.out.tmp-*`` sibling, removed by the next
    run after 10 minutes.  Readers treat a folder without a matching manifest as
    incomplete.

    Parameters
    ----------
    out : path-like
        The output folder (see :func:`check_output_folder`).
    """

    def __init__(self, out: str | os.PathLike) -> None:
        self.out = check_output_folder(out)
        self.tmp: Path | None = None
        self._old_handler: Any = None

    def __enter__(self) -> Path:
        import signal
        import threading

        _clean_stale_sets(self.out)
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.tmp-", dir=self.out.parent))
        os.chmod(self.tmp, 0o777 & ~_umask())
        if threading.current_thread() is threading.main_thread():
            self._old_handler = signal.signal(signal.SIGTERM, _raise_terminated)
        return self.tmp

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> bool:
        import shutil
        import signal
        import threading

        assert self.tmp is not None
        try:
            if exc_type is None:
                files = sorted(p for p in self.tmp.rglob("*") if p.is_file())
                manifest = {
                    "files": {
                        str(p.relative_to(self.tmp)): {
                            "size": p.stat().st_size,
                            "sha256": _digest(p),
                        }
                        for p in files
                    }
                }
                atomic_write_text(self.tmp / MANIFEST, dumps(manifest) + "\n")
                old = None
                if self.out.exists():
                    old = Path(
                        tempfile.mkdtemp(prefix=f".{self.out.name}.old-", dir=self.out.parent)
                    )
                    os.rmdir(old)
                    os.rename(self.out, old)
                os.rename(self.tmp, self.out)
                if old is not None:
                    shutil.rmtree(old, ignore_errors=True)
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
