"""The C toolchain: generate C from CasADi Functions, compile, cache and load libraries.

This module knows no auvcas types: it turns CasADi Functions into C files
(:func:`generate`), compiles a set of C files into a shared library (:func:`build_library`)
and loads it (:func:`load_library`).  Libraries are compiled with
:data:`CFLAGS` (``-O2 -march=native ...``, falling back to ``-O2``) once per sha256 of
(sources, compiler, flags, and the CPU kind for native flags) into
``$AUVCAS_CACHE`` (default ``~/.cache/auvcas``): built under a temporary name and
``os.replace``-d into place, with a sidecar recording the library's size and sha256 so a
truncated or corrupt file is detected and rebuilt.  :func:`write_mission_project` writes a
standalone C project (``make`` builds ``mission``, the nominal mission).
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
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from auvcas._io import atomic_write_text
from auvcas.errors import CodegenError

__all__ = [
    "CFLAGS",
    "PORTABLE_CFLAGS",
    "build_library",
    "cache_dir",
    "find_compiler",
    "generate",
    "load_library",
    "machine_id",
]

#: Default flags of the shared library build (SPEC §7: -O2 or better).  ``-march=native``
#: lets the compiler use the machine's AVX/FMA instructions and
#: ``-fno-semantic-interposition`` lets it call the generated helpers directly (measured on
#: the 2-core AMD EPYC dev machine, 600-s perturbed mission: C loop 23.8 -> 21.0 ms; FMA
#: contraction changes results by round-off only, ~1e-15).  Because the library then only
#: runs on this kind of CPU, the cache key of these flags includes :func:`machine_id`; a
#: compiler that rejects them gets :data:`PORTABLE_CFLAGS` instead (see :func:`build_library`).
CFLAGS: tuple[str, ...] = (
    "-O2",
    "-march=native",
    "-fno-semantic-interposition",
    "-fPIC",
    "-shared",
)

#: Fallback flags, accepted by any gcc/clang/cc that builds shared libraries.
PORTABLE_CFLAGS: tuple[str, ...] = ("-O2", "-fPIC", "-shared")


def find_compiler() -> str | None:
    """Path of the C compiler: ``$CC`` if set (None if it names nothing), else gcc or cc.

    Memoised per (``$CC``, ``$PATH``): the PATH search costs ~0.2 ms, 1 % of a C mission.
    """
    return _find_compiler(os.environ.get("CC"), os.environ.get("PATH"))


@functools.lru_cache(maxsize=8)
def _find_compiler(cc: str | None, path: str | None) -> str | None:
    if cc is not None:
        parts = shlex.split(cc)
        return shutil.which(parts[0], path=path) if parts else None
    return shutil.which("gcc", path=path) or shutil.which("cc", path=path)


def cache_dir() -> Path:
    """Cache folder of compiled libraries: ``$AUVCAS_CACHE`` or ``~/.cache/auvcas``."""
    env = os.environ.get("AUVCAS_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "auvcas"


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


def _digest(files: dict[str, str], compiler: str, flags: tuple[str, ...]) -> str:
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode() + b"\0" + files[name].encode() + b"\0")
    h.update(compiler.encode() + b"\0" + " ".join(flags).encode())
    if _native(flags):
        h.update(b"\0" + machine_id().encode())
    return h.hexdigest()


def _sha256_file(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _cache_valid(lib: Path, meta: Path) -> bool:
    try:
        info = json.loads(meta.read_text())
        return lib.stat().st_size == int(info["size"]) and _sha256_file(lib) == str(info["sha256"])
    except (OSError, ValueError, KeyError, TypeError):
        return False


def build_library(
    files: dict[str, str],
    *,
    compiler: str | None = None,
    flags: tuple[str, ...] | None = None,
    cache: Path | None = None,
) -> Path:
    """Compile C ``files`` into a shared library, once per content hash.

    Parameters
    ----------
    files : dict
        ``{file name: source}``; every ``*.c`` is compiled, headers are found in the same
        folder.
    compiler : str, optional
        Compiler path (default :func:`find_compiler`).
    flags : tuple of str, optional
        Compiler flags, part of the cache key (with :func:`machine_id` when a flag ends in
        ``=native``).  Default :data:`CFLAGS`; if the compiler rejects those but accepts
        :data:`PORTABLE_CFLAGS`, the portable library is returned and the rejection is
        remembered in the cache (``auvcas_<key>.rejected``) so later calls go straight to it.
    cache : pathlib.Path, optional
        Cache folder (default :func:`cache_dir`).

    Returns
    -------
    pathlib.Path
        ``<cache>/auvcas_<sha256[:20]>.so``; reused when its sidecar ``.json`` matches its
        size and sha256, else (missing, truncated, corrupt) rebuilt.

    Raises
    ------
    auvcas.CodegenError
        No compiler, or the compiler failed (the message carries its first error lines).
    """
    cc = compiler or find_compiler()
    if cc is None:
        raise CodegenError("no C compiler found (set CC, or install gcc/cc)")
    folder = cache or cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CodegenError(f"cannot create cache folder {folder}: {exc}") from None
    if flags is not None:
        return _build(files, cc, tuple(flags), folder)
    rejected = folder / f"auvcas_{_digest(files, cc, CFLAGS)[:20]}.rejected"
    if not rejected.exists():
        try:
            return _build(files, cc, CFLAGS, folder)
        except CodegenError as exc:
            reason = str(exc)
        lib = _build(files, cc, PORTABLE_CFLAGS, folder)  # raises if the sources are at fault
        atomic_write_text(rejected, reason + "\n")
        return lib
    return _build(files, cc, PORTABLE_CFLAGS, folder)


def _build(files: dict[str, str], cc: str, flags: tuple[str, ...], folder: Path) -> Path:
    """:func:`build_library` with fixed flags: cache lookup, else compile and publish."""
    key = _digest(files, cc, flags)
    lib = folder / f"auvcas_{key[:20]}.so"
    meta = folder / f"auvcas_{key[:20]}.json"
    if lib.exists() and _cache_valid(lib, meta):
        return lib
    with tempfile.TemporaryDirectory(prefix="auvcas-build-", dir=folder) as tmp:
        src = Path(tmp)
        for name, text in files.items():
            (src / name).write_text(text)
        out = src / "lib.so"
        cmd = [cc, *flags, "-o", str(out), *sorted(str(src / n) for n in files if n.endswith(".c"))]
        cmd.append("-lm")
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0 or not out.exists():
            first = "; ".join(proc.stderr.strip().splitlines()[:3])
            raise CodegenError(f"C compilation failed ({' '.join(cmd[:2])} ...): {first}")
        fd, tmp_lib = tempfile.mkstemp(prefix=f".{lib.name}.", suffix=".tmp", dir=folder)
        os.close(fd)
        shutil.copyfile(out, tmp_lib)
        os.replace(tmp_lib, lib)  # atomic: readers see the old file or the whole new one
    data = lib.read_bytes()
    info = {"size": len(data), "sha256": hashlib.sha256(data).hexdigest(), "flags": list(flags)}
    atomic_write_text(meta, json.dumps(info))
    return lib


def load_library(path: Path) -> ctypes.CDLL:
    """Load a shared library built by :func:`build_library`, by absolute path.

    Raises
    ------
    auvcas.CodegenError
        If the file cannot be loaded.
    """
    path = Path(path).resolve()
    try:
        return ctypes.CDLL(str(path))
    except OSError as exc:
        raise CodegenError(f"cannot load compiled library {path}: {exc}") from None
