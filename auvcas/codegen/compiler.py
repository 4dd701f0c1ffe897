"""The C toolchain: generate C from CasADi Functions, compile, cache and load libraries.

This module knows no auvcas types: it turns CasADi Functions into C files
(:func:`generate`), compiles a set of C files into a shared library (:func:`build_library`)
and loads it (:func:`load_library`).  Libraries are compiled with :data:`CFLAGS`
(``-O2 -march=native ...``, falling back to :data:`PORTABLE_CFLAGS`) once per sha256 of
(sources, full compiler command, flags, and the CPU kind for native flags) into
``$AUVCAS_CACHE`` (default ``~/.cache/auvcas``, always made absolute): built in a private
temporary folder, published under a temporary name and ``os.replace``-d into place, with a
hash record ``auvcas_<key>.json`` (size and sha256 of the library).  Build folders and
temporary files left by killed runs are removed by the next run once they are
:data:`STALE_AFTER_S` old.

Security of the cache
---------------------
Loading a library runs its code in the process (a constructor runs at ``dlopen``), so the
cache is trusted only as far as nobody else can write into it:

* Every folder this module creates gets mode 0700 (``mkdir`` then ``chmod``, whatever the
  umask); files are created 0600.
* Before the cache is used, the cache folder must be a real folder (not a symlink), owned
  by the effective user and not writable by group or others.  The library and its hash
  record must be regular files (not symlinks), owned by the effective user and not
  writable by group or others (``lstat``, then ``fstat`` of the opened file).
* **An unsafe cache folder is an error, not a fallback**: :class:`auvcas.CodegenError`
  names the folder and the fix (``chmod 700`` it if it is yours, else point
  ``AUVCAS_CACHE`` to a folder of your own).  The simulation turns that error into its
  usual rk4 fallback with a ``RuntimeWarning``, so a run never stops; but the user's choice
  of folder is not silently replaced by another one (which would hide what may be an
  attack in progress, and would itself need the same checks), and nothing is written to,
  deleted from or loaded from a folder others control.
* Why the hash record can be trusted: an attacker can put a file into the cache only if he
  can write the cache folder, i.e. if it is his or writable by group/others -- both
  refused above.  In a folder that passes, only the owner (and root) can create, rename or
  replace entries, and the record and the library are themselves checked to be the
  owner's and not writable by others, so nobody else can have written either.  The
  record therefore ties the library to the bytes that were compiled, and a library that
  changed later (crash, partial copy, a mistaken edit) is rebuilt rather than loaded.  A
  keyed MAC would add nothing here: its key would sit in the same folder with the same
  protection as the record.
* Time of check to time of use: :func:`load_library` opens the folder and then the
  library once (``O_NOFOLLOW``), checks the opened file, hashes the bytes read from that
  descriptor and ``dlopen``-s the same absolute path immediately after; afterwards it
  checks that the path still names the file it hashed (same device and inode).  The window
  left is the microseconds between hashing and ``dlopen``'s own ``open``, and using it
  needs write access to the folder or the file -- the owner's, which the checks ensure.
  (Loading ``/proc/self/fd/<n>`` instead would close it, but glibc recognises an
  already-loaded library by the name passed to ``dlopen``, and descriptor numbers are
  reused: a later load would silently get an earlier, different library back.)
* Not checked: folders *above* the cache folder.  Keep the cache under a folder only you
  can write (the default ``~/.cache`` is).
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
import stat
import subprocess
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import BinaryIO, TypeVar

import casadi as ca

from auvcas.core.errors import CodegenError, UnsafeCacheError

T = TypeVar("T")

__all__ = [
    "CFLAGS",
    "LIBMVEC_FLAGS",
    "LIBMVEC_MARKER",
    "PORTABLE_CFLAGS",
    "STALE_AFTER_S",
    "build_and_load",
    "build_library",
    "cache_dir",
    "find_compiler",
    "libmvec_available",
    "generate",
    "load_library",
    "machine_id",
]

#: Default flags of the shared library build (-O2 or better).  ``-march=native``
#: lets the compiler use the machine's AVX/FMA instructions and
#: ``-fno-semantic-interposition`` lets it call the generated helpers directly (measured on
#: the 2-core AMD EPYC dev machine, 600-s perturbed mission: C loop 23.8 -> 21.0 ms; FMA
#: contraction changes results by round-off only, ~1e-15).  Because the library then only
#: runs on this kind of CPU, the cache key of these flags includes :func:`machine_id`; a
#: compiler that rejects them gets :data:`PORTABLE_CFLAGS` instead (see :func:`build_library`).
#: ``-fno-math-errno -fno-trapping-math`` tell gcc that libm need not set ``errno`` and
#: that no floating-point trap is enabled, which lets it schedule and inline more freely;
#: results are unchanged (IEEE arithmetic, NaN and infinity kept; unlike ``-ffast-math``).
#: A/B on the 600-s perturbed mission: 10.25 -> 10.0 ms median (3 rounds of 40 runs).
CFLAGS: tuple[str, ...] = (
    "-O2",
    "-fno-math-errno",
    "-fno-trapping-math",
    "-march=native",
    "-fno-semantic-interposition",
    "-fPIC",
    "-shared",
)

#: Fallback flags, accepted by any gcc/clang/cc that builds shared libraries.
PORTABLE_CFLAGS: tuple[str, ...] = ("-O2", "-fPIC", "-shared")

#: Age [s] (by mtime) after which a build folder ``auvcas-build-*`` or a temporary file
#: ``.*.tmp`` in the cache is taken for the leftover of a killed run and removed.  A live
#: build touches its folder when it writes the sources and the library (~50 ms apart for
#: the closed loop), so 10 min leaves a wide margin.
STALE_AFTER_S = 600.0

#: Longest compile [s] before the compiler is given up on (the closed loop takes < 1 s).
_COMPILE_TIMEOUT_S = 300.0

_O_DIR = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_CLOEXEC", 0)
_O_FILE = os.O_RDONLY | getattr(os, "O_CLOEXEC", 0)
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)


class _CompileFailed(CodegenError):
    """The compiler ran and failed (the only failure that makes flags fall back)."""


def find_compiler() -> str | None:
    """The C compiler command: ``$CC`` if set, else gcc or cc; None if there is none.

    ``$CC`` may hold several words (``ccache gcc``, ``gcc -m64``); the result is the whole
    command as one shell-quoted string (``shlex.split`` gives its words), its first word
    resolved on ``PATH``.  None if ``$CC`` is empty, unparsable or names no program.
    Memoised per (``$CC``, ``$PATH``): the PATH search costs ~0.2 ms, 1 % of a C mission.
    """
    return _find_compiler(os.environ.get("CC"), os.environ.get("PATH"))


@functools.lru_cache(maxsize=8)
def _find_compiler(cc: str | None, path: str | None) -> str | None:
    if cc is None:
        found = shutil.which("gcc", path=path) or shutil.which("cc", path=path)
        return None if found is None else shlex.join([found])
    try:
        words = shlex.split(cc)
    except ValueError:
        return None
    first = shutil.which(words[0], path=path) if words else None
    return None if first is None else shlex.join([first, *words[1:]])


def _command(compiler: str | Sequence[str] | None) -> tuple[str, ...]:
    """The compiler's argv words: a string is a command line (split like ``$CC``)."""
    if compiler is None:
        compiler = find_compiler()
        if compiler is None:
            raise CodegenError("no C compiler found (set CC, or install gcc/cc)")
    if isinstance(compiler, str):
        try:
            words = tuple(shlex.split(compiler))
        except ValueError as exc:
            raise CodegenError(f"compiler command {compiler!r} cannot be parsed: {exc}") from None
    else:
        words = tuple(str(w) for w in compiler)
    if not words:
        raise CodegenError("the compiler command is empty (set CC, or install gcc/cc)")
    return words


def cache_dir() -> Path:
    """Cache folder of compiled libraries, absolute: ``$AUVCAS_CACHE`` or ``~/.cache/auvcas``.

    A relative ``$AUVCAS_CACHE`` is taken relative to the current folder (and symlinks are
    resolved), so a library path always contains a slash and ``dlopen`` never searches the
    system library path for it.
    """
    env = os.environ.get("AUVCAS_CACHE")
    folder = Path(env).expanduser() if env else Path.home() / ".cache" / "auvcas"
    return folder.resolve()


#: Prepended to CasADi's C files: its fixed C API passes ``iw``, ``w`` and ``mem`` to every
#: function, and some functions use none of them; every other warning stays enabled.
_PRAGMA = """\
/* auvcas: CasADi's fixed C API passes iw, w, mem to every function; some leave them unused. */
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif
"""


def generate(functions: list[ca.Function], name: str) -> dict[str, str]:
    """CasADi C source and header of ``functions`` as ``{file name: text}``.

    ``name.c`` starts with a pragma that silences the unused-parameter warnings of
    CasADi's fixed C API (every other warning stays enabled).
    """
    with tempfile.TemporaryDirectory(prefix="auvcas-gen-") as tmp:
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": True})
        for f in functions:
            cg.add(f)
        cg.generate(tmp + os.sep)
        out = {p.name: p.read_text() for p in sorted(Path(tmp).iterdir())}
    out[f"{name}.c"] = _PRAGMA + out[f"{name}.c"]
    return out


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


def _digest(files: dict[str, str], cmd: tuple[str, ...], flags: tuple[str, ...]) -> str:
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode() + b"\0" + files[name].encode() + b"\0")
    h.update("\0".join(cmd).encode() + b"\0\0" + " ".join(flags).encode())
    if _native(flags):
        h.update(b"\0" + machine_id().encode())
    return h.hexdigest()


# --- ownership and mode checks -------------------------------------------------------------


def _unsafe(st: os.stat_result, folder: bool) -> str | None:
    """Why an entry with (l)stat ``st`` must not be trusted, or None if it may."""
    if stat.S_ISLNK(st.st_mode):
        return "is a symbolic link"
    if not (stat.S_ISDIR if folder else stat.S_ISREG)(st.st_mode):
        return "is not a folder" if folder else "is not a regular file"
    if st.st_uid != os.geteuid():
        return f"is owned by uid {st.st_uid}, not by you (uid {os.geteuid()})"
    if st.st_mode & 0o022:
        return f"is writable by group or others (mode {stat.S_IMODE(st.st_mode):04o})"
    return None


def _unsafe_folder_error(folder: Path, reason: str) -> CodegenError:
    return UnsafeCacheError(
        f"compiled-library cache {folder} {reason}: refusing to build or load code there "
        f"(fix: chmod 700 {folder} if it is yours, else set AUVCAS_CACHE to a folder of your own)"
    )


def _check_parents(folder: Path) -> None:
    """Refuse a cache whose existing parent folders another user could change, as ssh
    refuses such a ``~/.ssh``: each must belong to root or to you, and be writable by group
    or others only if sticky (like ``/tmp``, where no one can rename another's entries)."""
    me = os.geteuid()
    for p in folder.parents:
        try:
            st = os.lstat(p)
        except FileNotFoundError:
            continue  # created by us, 0700
        except OSError:
            return  # the folder check reports what cannot be reached
        reason = None
        if st.st_uid not in (0, me):
            reason = f"is owned by uid {st.st_uid}, neither root nor you (uid {me})"
        elif st.st_mode & 0o022 and not st.st_mode & stat.S_ISVTX:
            reason = f"is writable by group or others (mode {stat.S_IMODE(st.st_mode):04o})"
        if reason is not None:
            raise UnsafeCacheError(
                f"compiled-library cache {folder}: its parent folder {p} {reason}: refusing "
                f"to build or load code there (fix: chmod go-w {p} if it is yours, else set "
                "AUVCAS_CACHE to a folder of your own)"
            )


def _open_folder(folder: Path) -> int:
    """A descriptor of the cache ``folder`` after checking it and its parents are private
    (else CodegenError)."""
    _check_parents(folder)
    try:
        reason = _unsafe(os.lstat(folder), folder=True)
        if reason is None:
            fd = os.open(folder, _O_DIR | _NOFOLLOW)
            reason = _unsafe(os.fstat(fd), folder=True)  # the folder we hold, not a swap
            if reason is None:
                return fd
            os.close(fd)
    except OSError as exc:
        raise CodegenError(f"cannot open the compiled-library cache {folder}: {exc}") from None
    raise _unsafe_folder_error(folder, reason)


def _read_private(dir_fd: int, name: str) -> tuple[int, bytes]:
    """Open ``name`` in ``dir_fd`` once and read it: ``(descriptor, bytes)``.

    Raises CodegenError (with the reason) unless it is a regular file, not a symlink,
    owned by the effective user and not writable by group or others.
    """
    try:
        before = os.stat(name, dir_fd=dir_fd, follow_symlinks=False)
    except OSError as exc:
        raise CodegenError(f"{name}: {exc.strerror}") from None
    reason = _unsafe(before, folder=False)
    if reason is not None:
        raise CodegenError(f"{name} {reason}")
    try:
        fd = os.open(name, _O_FILE | _NOFOLLOW, dir_fd=dir_fd)
    except OSError as exc:
        raise CodegenError(f"{name}: {exc.strerror}") from None
    try:
        st = os.fstat(fd)  # the file we hold: what is hashed and loaded
        reason = _unsafe(st, folder=False)
        if reason is None and (st.st_dev, st.st_ino) != (before.st_dev, before.st_ino):
            reason = "was replaced while it was being checked"
        if reason is not None:
            raise CodegenError(f"{name} {reason}")
        chunks = []
        while chunk := os.read(fd, 1 << 20):
            chunks.append(chunk)
    except OSError as exc:
        os.close(fd)
        raise CodegenError(f"{name}: {exc.strerror}") from None
    except BaseException:
        os.close(fd)
        raise
    return fd, b"".join(chunks)


def _record(dir_fd: int, lib_name: str) -> tuple[int, str]:
    """``(size, sha256)`` from the hash record of ``lib_name`` (CodegenError if unusable)."""
    name = Path(lib_name).with_suffix(".json").name
    fd, text = _read_private(dir_fd, name)
    os.close(fd)
    try:
        info = json.loads(text)
        return int(info["size"]), str(info["sha256"])
    except (ValueError, KeyError, TypeError) as exc:
        raise CodegenError(f"hash record {name} is malformed: {exc}") from None


def _verified(dir_fd: int, lib_name: str) -> int:
    """Open the library, check it against its record; returns the open descriptor."""
    size, sha = _record(dir_fd, lib_name)
    fd, data = _read_private(dir_fd, lib_name)
    if len(data) != size or hashlib.sha256(data).hexdigest() != sha:
        os.close(fd)
        raise CodegenError(f"{lib_name} does not match its hash record (changed since built)")
    return fd


# --- writing the cache ---------------------------------------------------------------------


def _write_error(folder: Path, exc: OSError) -> CodegenError:
    return CodegenError(
        f"cannot write the compiled-library cache {folder} "
        f"(set AUVCAS_CACHE to a writable folder): {exc}"
    )


def _make_private_dirs(folder: Path) -> None:
    """Create ``folder`` and its missing parents, each with mode 0700 whatever the umask."""
    missing = []
    p = folder
    while not os.path.lexists(p) and p != p.parent:
        missing.append(p)
        p = p.parent
    for d in reversed(missing):
        try:
            os.mkdir(d, 0o700)
        except FileExistsError:
            continue  # made concurrently by another process; the folder check judges it
        os.chmod(d, 0o700)  # mkdir's mode is filtered by the umask; make it exact


def _publish(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temp file 0600, then a link or a replace);
    an existing ``path`` with the same bytes is kept.

    Concurrent builds of one key produce identical bytes; replacing the file another
    process has just verified and is loading would change its inode under it (which
    :func:`load_library` refuses).  The new file is hard-linked into place only if the
    name is free; a different existing file (truncated, corrupt) is replaced.
    """
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        try:
            os.link(tmp, path)  # atomic, and fails if the name exists
        except FileExistsError:
            try:
                same = path.read_bytes() == data
            except OSError:
                same = False
            if not same:
                os.replace(tmp, path)
    finally:
        Path(tmp).unlink(missing_ok=True)


def _clean_stale(folder: Path) -> None:
    """Remove build folders and ``.tmp`` files older than :data:`STALE_AFTER_S`.

    Race-safe: fresh entries (a build in progress) are kept, and an entry another process
    removes first, or one this process may not remove, is skipped.
    """
    now = time.time()
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return
    for entry in entries:
        build = entry.name.startswith("auvcas-build-")
        if not (build or (entry.name.startswith(".") and entry.name.endswith(".tmp"))):
            continue
        try:
            st = entry.stat(follow_symlinks=False)
            if now - st.st_mtime < STALE_AFTER_S:
                continue
            if build and stat.S_ISDIR(st.st_mode):
                shutil.rmtree(entry.path, ignore_errors=True)
            else:
                os.unlink(entry.path)
        except OSError:
            continue


def build_library(
    files: dict[str, str],
    *,
    compiler: str | Sequence[str] | None = None,
    flags: tuple[str, ...] | None = None,
    cache: Path | None = None,
) -> Path:
    """Compile C ``files`` into a shared library, once per content hash.

    Parameters
    ----------
    files : dict
        ``{file name: source}`` (plain names, no folders); every ``*.c`` is compiled,
        headers are found in the same folder.
    compiler : str or sequence of str, optional
        Compiler command: a command line split like ``$CC`` (``"ccache gcc"``), or its
        words.  Default :func:`find_compiler`.  All words are part of the cache key.
    flags : tuple of str, optional
        Compiler flags, part of the cache key (with :func:`machine_id` when a flag ends in
        ``=native``).  Default :data:`CFLAGS`; if the compiler rejects those but accepts
        :data:`PORTABLE_CFLAGS`, the portable library is returned and the rejection is
        remembered in the cache (``auvcas_<key>.rejected``) so later calls go straight to it.
    cache : pathlib.Path, optional
        Cache folder (default :func:`cache_dir`); made absolute, created with mode 0700,
        and refused unless it is yours and not writable by group or others.

    Returns
    -------
    pathlib.Path
        Absolute ``<cache>/auvcas_<sha256[:20]>.so``; reused when it is yours, private and
        matches its hash record ``.json``, else (missing, truncated, corrupt, replaced)
        rebuilt.

    Raises
    ------
    auvcas.CodegenError
        No compiler; the compiler failed (the message carries its exit status and first
        error lines, or "no output"); the cache cannot be written; or the cache folder is
        unsafe (the message names the folder and the fix).
    """
    for name in files:
        if name in ("", ".", "..") or os.path.basename(name) != name:
            raise ValueError(f"file names must be plain names without folders, got {name!r}")
    cmd = _command(compiler)
    folder = Path(cache if cache is not None else cache_dir()).expanduser().resolve()
    _check_parents(folder)  # before creating anything inside another user's folder
    try:
        _make_private_dirs(folder)
    except OSError as exc:
        raise _write_error(folder, exc) from None
    os.close(_open_folder(folder))  # refuse an unsafe folder before using anything in it
    _clean_stale(folder)
    if flags is not None:
        return _build(files, cmd, tuple(flags), folder)
    rejected = folder / f"auvcas_{_digest(files, cmd, CFLAGS)[:20]}.rejected"
    if not rejected.exists():
        try:
            return _build(files, cmd, CFLAGS, folder)
        except _CompileFailed as exc:
            reason = str(exc)
        lib = _build(files, cmd, PORTABLE_CFLAGS, folder)  # raises if the sources are at fault
        try:
            _publish(rejected, (reason + "\n").encode())
        except OSError as exc:
            raise _write_error(folder, exc) from None
        return lib
    return _build(files, cmd, PORTABLE_CFLAGS, folder)


#: Line of a generated source that asks the build for glibc's libmvec (written by
#: :func:`auvcas.codegen.vector_step.vector_step_source` for its vector atan).
LIBMVEC_MARKER = "#define AUVCAS_WANT_LIBMVEC 1"

#: Flags added to a build whose sources ask for libmvec, when :func:`libmvec_available`.
LIBMVEC_FLAGS: tuple[str, ...] = ("-DAUVCAS_HAVE_LIBMVEC=1", "-lmvec")

_LIBMVEC_PROBE = """#include <immintrin.h>
#include <stdio.h>
#ifndef __AVX2__
#error no AVX2
#endif
__m256d _ZGVdN4v_atan(__m256d x);
int main(void) {
  double y[4];
  _mm256_storeu_pd(y, _ZGVdN4v_atan(_mm256_set1_pd(1.0)));
  printf("%.17g\\n", y[0]);
  return 0;
}
"""


@functools.lru_cache(maxsize=8)
def libmvec_available(cmd: tuple[str, ...], flags: tuple[str, ...]) -> bool:
    """Whether compiler ``cmd`` with ``flags`` builds, links and runs a call of glibc's
    4-lane AVX2 atan ``_ZGVdN4v_atan`` (libmvec, glibc >= 2.35) giving atan(1) = pi/4.

    Compile-and-link probe in a private temporary folder, once per process and
    (command, flags); the shared-library flags are left out (an executable must resolve
    every symbol at link time).  False on any failure.
    """
    exe_flags = [f for f in flags if f not in ("-shared", "-fPIC")]
    with tempfile.TemporaryDirectory(prefix="auvcas-probe-") as tmp:
        (Path(tmp) / "probe.c").write_text(_LIBMVEC_PROBE)
        argv = [*cmd, *exe_flags, "-o", "probe", "probe.c", "-lmvec", "-lm"]
        try:
            proc = subprocess.run(
                argv, cwd=tmp, capture_output=True, text=True, check=False, timeout=60
            )
            if proc.returncode != 0:
                return False
            run = subprocess.run(
                [str(Path(tmp) / "probe")], capture_output=True, text=True, check=False,
                timeout=10,
            )  # fmt: skip
        except (OSError, subprocess.TimeoutExpired):
            return False
    try:
        value = float(run.stdout)
    except ValueError:
        return False
    return run.returncode == 0 and abs(value - 0.7853981633974483) <= 4e-16


def _with_libmvec(
    files: dict[str, str], cmd: tuple[str, ...], flags: tuple[str, ...]
) -> tuple[str, ...]:
    """``flags`` plus :data:`LIBMVEC_FLAGS` when a ``.c`` file asks for libmvec and the
    probe finds it (part of the cache key, like every flag)."""
    wants = any(n.endswith(".c") and LIBMVEC_MARKER in t for n, t in files.items())
    if wants and libmvec_available(cmd, flags):
        return (*flags, *LIBMVEC_FLAGS)
    return flags


def _cache_hit(folder: Path, lib: Path) -> bool:
    try:
        dir_fd = _open_folder(folder)
        try:
            os.close(_verified(dir_fd, lib.name))
        finally:
            os.close(dir_fd)
    except CodegenError:
        return False
    return True


#: Compiler output kept for an error message [bytes]; the rest is never read.
_MAX_COMPILER_OUTPUT = 8192


def _head(fh: BinaryIO) -> str:
    """The first :data:`_MAX_COMPILER_OUTPUT` bytes of a compiler output file, as text."""
    fh.seek(0)
    return fh.read(_MAX_COMPILER_OUTPUT).decode("utf-8", errors="replace")


def _failure(rc: int, stdout: str, stderr: str) -> str:
    """Why a compile failed: exit status (or signal) and the first error lines, each cut to
    200 characters (a compiler printing megabytes of errors costs nothing)."""
    status = f"killed by signal {-rc}" if rc < 0 else f"exit status {rc}"
    if rc == 0:
        status += " but no library was written"
    lines = (stderr.strip() or stdout.strip()).splitlines()
    lines = [ln if len(ln) <= 200 else ln[:197] + "..." for ln in lines[:3]]
    return f"{status}: {'; '.join(lines)}" if lines else f"{status}, no output"


def _build(
    files: dict[str, str], cmd: tuple[str, ...], flags: tuple[str, ...], folder: Path
) -> Path:
    """:func:`build_library` with fixed flags: cache lookup, else compile and publish."""
    flags = _with_libmvec(files, cmd, flags)
    key = _digest(files, cmd, flags)
    lib = folder / f"auvcas_{key[:20]}.so"
    if _cache_hit(folder, lib):
        return lib
    try:
        tmp = Path(tempfile.mkdtemp(prefix="auvcas-build-", dir=folder))  # mode 0700
    except OSError as exc:
        raise _write_error(folder, exc) from None
    try:
        try:
            for name, text in files.items():
                (tmp / name).write_text(text)
        except OSError as exc:
            raise _write_error(folder, exc) from None
        sources = sorted(f"./{n}" for n in files if n.endswith(".c"))
        # relative names in the build folder: no temporary path ends up in the library, so
        # concurrent builds of one key publish identical bytes
        argv = [*cmd, *flags, "-o", "lib.so", *sources, "-lm"]
        what = f"{shlex.join(cmd)} {' '.join(flags)}"
        # the compiler's output goes to unnamed files, of which only the head is read
        with tempfile.TemporaryFile() as fo, tempfile.TemporaryFile() as fe:
            try:
                proc = subprocess.run(
                    argv, cwd=tmp, stdout=fo, stderr=fe, check=False,
                    timeout=_COMPILE_TIMEOUT_S,
                )  # fmt: skip
            except subprocess.TimeoutExpired:
                raise _CompileFailed(
                    f"C compilation timed out after {_COMPILE_TIMEOUT_S:g} s ({what})"
                ) from None
            except OSError as exc:
                raise _CompileFailed(f"cannot run the C compiler ({what}): {exc}") from None
            out = tmp / "lib.so"
            if proc.returncode != 0 or not out.is_file():
                why = _failure(proc.returncode, _head(fo), _head(fe))
                raise _CompileFailed(f"C compilation failed ({what}): {why}")
        try:
            data = out.read_bytes()
            info = {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}
            record = json.dumps({**info, "flags": list(flags)}).encode()
            # the record first: a library is never visible without the record that checks it
            _publish(lib.with_suffix(".json"), record)
            _publish(lib, data)
        except OSError as exc:
            raise _write_error(folder, exc) from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return lib


def load_library(path: str | os.PathLike) -> ctypes.CDLL:
    """Load a shared library built by :func:`build_library`, after verifying it.

    The path is made absolute; its folder must be private (see the module docstring), the
    library and its hash record ``.json`` next to it must be yours, not symlinks and not
    writable by group or others, and the library's bytes must match the record.  The file
    is opened once, hashed, and its path loaded right after (see the module docstring for
    the window that leaves).

    Raises
    ------
    auvcas.CodegenError
        If any check fails (nothing is loaded then) or the file cannot be loaded.
    """
    lib = Path(os.path.abspath(path))
    lib = lib.parent.resolve() / lib.name  # the folder's real path; the file itself: no links
    dir_fd = _open_folder(lib.parent)
    try:
        fd = _verified(dir_fd, lib.name)
    except CodegenError as exc:
        raise CodegenError(f"refusing to load compiled library {lib}: {exc}") from None
    finally:
        os.close(dir_fd)
    try:
        held = os.fstat(fd)
        try:
            handle = ctypes.CDLL(str(lib))
            now = os.lstat(lib)
        except OSError as exc:
            raise CodegenError(f"cannot load compiled library {lib}: {exc}") from None
    finally:
        os.close(fd)
    if (now.st_dev, now.st_ino) != (held.st_dev, held.st_ino):
        raise CodegenError(f"compiled library {lib} was replaced while it was being loaded")
    return handle


def build_and_load(files: dict[str, str], load: Callable[[Path], T]) -> T:
    """:func:`build_library` then ``load(path)``; a library that fails to load is rebuilt once.

    ``load`` is the caller's loader (:func:`load_library` plus its ctypes signatures).  A
    library that is unloadable or changed since it was built (``CodegenError``) is deleted
    and built again; an :class:`~auvcas.core.errors.UnsafeCacheError` is raised as it is, since
    nothing may be deleted from a folder others can write.
    """
    path = build_library(files)
    try:
        return load(path)
    except UnsafeCacheError:
        raise
    except CodegenError:
        path.unlink(missing_ok=True)
        return load(build_library(files))
