"""The compiled-library cache is trusted only when private.

Truth sources: the attack itself -- a library with an ``__attribute__((constructor))`` that
writes a marker file when loaded, planted at the cache entry's name with a forged hash
record -- is run against the cache; "safe" means the marker never appears.  Modes and
ownership are read back from the file system; the other cases assert the error text the
user sees (folder, reason and fix).  Every C file here is a few lines (~50 ms to compile).
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import shlex
import shutil
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from auvcas.codegen import compiler as codegen
from auvcas.core.errors import CodegenError

GCC = shutil.which("gcc")
pytestmark = pytest.mark.skipif(GCC is None, reason="the planted library is built with gcc")

ROOT = os.geteuid() == 0
REPO = Path(__file__).resolve().parents[2]
OTHER_UID = 65534  # "nobody": someone who is not the test user

#: The library under test: answers 42 unless the command line defines AUVCAS_ANSWER.
FILES = {
    "answer.c": (
        "#ifndef AUVCAS_ANSWER\n#define AUVCAS_ANSWER 42\n#endif\n"
        "int auvcas_answer(void) { return AUVCAS_ANSWER; }\n"
    )
}

#: The attacker's drop-in: same symbol, and a constructor that runs at dlopen.
EVIL_C = r"""
#include <stdio.h>
#include <stdlib.h>
__attribute__((constructor)) static void planted(void) {
    const char *p = getenv("AUVCAS_TEST_MARKER");
    FILE *f = p ? fopen(p, "w") : NULL;
    if (f) { fputs("planted code ran\n", f); fclose(f); }
}
int auvcas_answer(void) { return 666; }
"""


def answer(lib: ctypes.CDLL) -> int:
    lib.auvcas_answer.restype = ctypes.c_int
    return int(lib.auvcas_answer())


@pytest.fixture(scope="module")
def evil_bytes(tmp_path_factory) -> bytes:
    """The planted library, proven to write its marker when loaded plainly."""
    tmp = tmp_path_factory.mktemp("evil")
    (tmp / "evil.c").write_text(EVIL_C)
    so = tmp / "evil.so"
    subprocess.run([GCC, "-shared", "-fPIC", "-o", str(so), str(tmp / "evil.c")], check=True)
    probe = tmp / "probe-marker"
    # sanity check of the attack, in a child so this process never maps the planted code
    subprocess.run(
        [sys.executable, "-c", f"import ctypes; ctypes.CDLL({str(so)!r})"],
        env={**os.environ, "AUVCAS_TEST_MARKER": str(probe)},
        check=True,
    )
    assert probe.read_text() == "planted code ran\n", "the planted constructor must work"
    return so.read_bytes()


@pytest.fixture
def marker(tmp_path, monkeypatch) -> Path:
    """Where the planted constructor would write if this process loaded it."""
    path = tmp_path / "MARKER"
    monkeypatch.setenv("AUVCAS_TEST_MARKER", str(path))
    return path


def plant(lib: Path, evil: bytes, *, forge_record: bool = True) -> None:
    """Replace ``lib`` by the planted library; forge its record as the attacker can."""
    lib.unlink()
    lib.write_bytes(evil)
    lib.chmod(0o600)
    if forge_record:
        record = {"size": len(evil), "sha256": hashlib.sha256(evil).hexdigest()}
        lib.with_suffix(".json").write_text(json.dumps(record))


def mode(path: Path) -> int:
    return stat.S_IMODE(os.lstat(path).st_mode)


# --- 1. planted libraries ------------------------------------------------------------------


def test_created_folders_are_private_whatever_the_umask(tmp_path):
    """Every folder created is 0700 and the files 0600, even with umask 000."""
    cache = tmp_path / "a" / "b" / "cache"
    old = os.umask(0)
    try:
        lib = codegen.build_library(FILES, cache=cache)
    finally:
        os.umask(old)
    for folder in (tmp_path / "a", tmp_path / "a" / "b", cache):
        assert mode(folder) == 0o700, f"{folder} must be private, is {mode(folder):04o}"
    for f in (lib, lib.with_suffix(".json")):
        assert mode(f) & 0o077 == 0, f"{f.name} must be private, is {mode(f):04o}"


@pytest.mark.parametrize("bits", [0o020, 0o002, 0o777], ids=["g+w", "o+w", "0777"])
def test_planted_library_in_writable_folder_is_never_run(tmp_path, evil_bytes, marker, bits):
    """Anyone who can write the folder can plant the library and forge its record, so such
    a folder is refused outright: nothing from it is loaded, the error says what to do."""
    cache = tmp_path / "cache"
    lib = codegen.build_library(FILES, cache=cache)
    plant(lib, evil_bytes)
    cache.chmod(0o700 | bits)
    expected = rf"cache {cache} is writable by group or others .*chmod 700 .*AUVCAS_CACHE"
    with pytest.raises(CodegenError, match=expected):
        codegen.build_library(FILES, cache=cache)
    with pytest.raises(CodegenError, match=expected):
        codegen.load_library(lib)
    assert not marker.exists(), "the planted constructor ran"
    assert lib.read_bytes() == evil_bytes, "nothing is written to an unsafe folder"


@pytest.mark.skipif(not ROOT, reason="chown to another uid needs root")
def test_planted_library_in_folder_of_someone_else_is_never_run(tmp_path, evil_bytes, marker):
    cache = tmp_path / "cache"
    lib = codegen.build_library(FILES, cache=cache)
    plant(lib, evil_bytes)
    os.chown(cache, OTHER_UID, -1)
    expected = rf"cache {cache} is owned by uid {OTHER_UID}, not by you"
    with pytest.raises(CodegenError, match=expected):
        codegen.build_library(FILES, cache=cache)
    with pytest.raises(CodegenError, match=expected):
        codegen.load_library(lib)
    assert not marker.exists(), "the planted constructor ran"


def test_unsafe_folder_falls_back_to_rk4_with_the_reason(tmp_path, monkeypatch, marker):
    """End to end: the simulation warns with the folder and the fix, and runs rk4."""
    import auvcas

    cache = tmp_path / "shared"
    cache.mkdir()
    cache.chmod(0o777)
    monkeypatch.setenv("AUVCAS_CACHE", str(cache))
    sc = auvcas.scenario("perturbed", gain=auvcas.core.paper.paper_gain("perturbed"))
    with pytest.warns(RuntimeWarning, match=rf"{cache} is writable by group or others"):
        res = auvcas.simulate(sc, backend="c", duration=0.5)
    assert res.backend == "rk4"
    assert list(cache.iterdir()) == [], "nothing is built in an unsafe folder"


ENTRY_CASES = ["symlink", "group-writable"] + (["other-owner"] if ROOT else [])


@pytest.mark.parametrize("case", ENTRY_CASES)
def test_unsafe_library_file_is_not_loaded_and_is_rebuilt(tmp_path, evil_bytes, marker, case):
    """In a private folder, a library entry that is a symlink, writable by others or not
    ours is refused by load_library and replaced by build_library."""
    cache = tmp_path / "cache"
    lib = codegen.build_library(FILES, cache=cache)
    good = lib.read_bytes()
    plant(lib, evil_bytes)
    if case == "symlink":
        outside = tmp_path / "evil.so"
        lib.rename(outside)
        lib.symlink_to(outside)
        reason = "is a symbolic link"
    elif case == "group-writable":
        lib.chmod(0o666)
        reason = r"is writable by group or others \(mode 0666\)"
    else:
        os.chown(lib, OTHER_UID, -1)
        reason = f"is owned by uid {OTHER_UID}"
    with pytest.raises(CodegenError, match=rf"refusing to load compiled library {lib}: .*{reason}"):
        codegen.load_library(lib)
    assert not marker.exists(), "the planted constructor ran"
    again = codegen.build_library(FILES, cache=cache)
    assert again == lib and not lib.is_symlink() and lib.read_bytes() == good
    assert answer(codegen.load_library(lib)) == 42
    assert not marker.exists()


def test_library_changed_after_its_record_is_rebuilt_not_loaded(tmp_path, evil_bytes, marker):
    """Safe folder, library bytes no longer those recorded: build_library rebuilds it, and
    load_library refuses a library swapped after build_library returned."""
    cache = tmp_path / "cache"
    lib = codegen.build_library(FILES, cache=cache)
    good = lib.read_bytes()
    plant(lib, evil_bytes, forge_record=False)
    assert codegen.build_library(FILES, cache=cache) == lib
    assert lib.read_bytes() == good, "the entry must have been rebuilt"
    plant(lib, evil_bytes, forge_record=False)  # swapped between build and load
    with pytest.raises(CodegenError, match="does not match its hash record"):
        codegen.load_library(lib)
    assert not marker.exists(), "the planted constructor ran"


def test_library_without_record_is_not_loaded(tmp_path, marker, evil_bytes):
    cache = tmp_path / "cache"
    lib = codegen.build_library(FILES, cache=cache)
    plant(lib, evil_bytes, forge_record=False)
    lib.with_suffix(".json").unlink()
    with pytest.raises(CodegenError, match=r"auvcas_\w+\.json: No such file"):
        codegen.load_library(lib)
    assert not marker.exists()


# --- 2. relative cache path ----------------------------------------------------------------


def test_relative_cache_is_made_absolute(tmp_path, monkeypatch):
    """AUVCAS_CACHE=. means the current folder: the library path is absolute, so dlopen
    never searches the system library path for a bare file name."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("AUVCAS_CACHE", ".")
    assert codegen.cache_dir() == tmp_path.resolve()
    lib = codegen.build_library(FILES)
    assert lib.is_absolute() and lib.parent == tmp_path.resolve()
    assert answer(codegen.load_library(lib.name)) == 42  # a bare name is taken from cwd


# --- 3. leftovers of killed runs -----------------------------------------------------------


def _aged(path: Path, seconds: float) -> Path:
    t = time.time() - seconds
    os.utime(path, (t, t), follow_symlinks=False)
    return path


def test_stale_build_leftovers_are_removed_fresh_ones_kept(tmp_path):
    """Leftovers of killed runs older than STALE_AFTER_S go; fresh ones (a build in
    progress) and files that are not ours stay."""
    cache = tmp_path / "cache"
    codegen.build_library(FILES, cache=cache)
    old = 2 * codegen.STALE_AFTER_S
    dead = cache / "auvcas-build-dead"
    dead.mkdir()
    (dead / "answer.c").write_text("int x;\n")
    live = cache / "auvcas-build-live"
    live.mkdir()
    for name in (".auvcas_0123.so.abcd.tmp", ".auvcas_0123.json.efgh.tmp", "notes.txt"):
        (cache / name).touch()
    stale = [_aged(dead, old), _aged(cache / ".auvcas_0123.so.abcd.tmp", old)]
    keep = [live, cache / ".auvcas_0123.json.efgh.tmp", _aged(cache / "notes.txt", old)]
    codegen.build_library(FILES, cache=cache)  # a cache hit: cleaning needs no compile
    for p in stale:
        assert not os.path.lexists(p), f"stale {p.name} should have been removed"
    for p in keep:
        assert p.exists(), f"{p.name} is fresh or not ours and must stay"


def test_stale_cleanup_ignores_entries_removed_by_another_process(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    codegen.build_library(FILES, cache=cache)
    stale = cache / ".auvcas_0123.so.race.tmp"
    stale.touch()
    _aged(stale, 2 * codegen.STALE_AFTER_S)
    real_scandir = os.scandir

    def racing_scandir(path):
        entries = list(real_scandir(path))
        stale.unlink()  # another process cleans first, after this one listed the folder
        return iter(entries)

    monkeypatch.setattr(codegen.os, "scandir", racing_scandir)
    assert codegen.build_library(FILES, cache=cache).exists()


# --- 4. the compiler and the cache folder ------------------------------------------------


def test_failing_compiler_gives_a_reason(tmp_path, monkeypatch):
    """CC=/bin/false exits 1 and prints nothing: the message says both."""
    monkeypatch.setenv("CC", "/bin/false")
    expected = r"C compilation failed \(/bin/false -O2 .*\): exit status 1, no output"
    with pytest.raises(CodegenError, match=expected):
        codegen.build_library(FILES, cache=tmp_path / "cache")


def test_missing_compiler_program_is_a_codegen_error(tmp_path):
    """A compiler that cannot be started is a CodegenError, not a raw OSError."""
    with pytest.raises(CodegenError, match=r"cannot run the C compiler \(/nonexistent/cc .*"):
        codegen.build_library(FILES, cache=tmp_path / "cache", compiler="/nonexistent/cc")


def test_multi_word_cc_passes_every_word(tmp_path, monkeypatch):
    """``CC="gcc -DAUVCAS_ANSWER=7"``: the extra word reaches the compiler (the library
    answers 7), and it is part of the cache key (another value, another library)."""
    cache = tmp_path / "cache"
    monkeypatch.setenv("CC", "gcc -DAUVCAS_ANSWER=7")
    assert shlex.split(codegen.find_compiler()) == [GCC, "-DAUVCAS_ANSWER=7"]
    seven = codegen.build_library(FILES, cache=cache)
    assert answer(codegen.load_library(seven)) == 7
    monkeypatch.setenv("CC", "gcc -DAUVCAS_ANSWER=8")
    eight = codegen.build_library(FILES, cache=cache)
    assert eight != seven and answer(codegen.load_library(eight)) == 8


def test_launcher_cc_runs_the_launcher_with_the_compiler(tmp_path, monkeypatch):
    """``CC="ccache gcc"`` style: the launcher gets the compiler as its first argument."""
    launcher = tmp_path / "launch"
    log = tmp_path / "launch.log"
    launcher.write_text(f'#!/bin/sh\necho "$1" >> {shlex.quote(str(log))}\nexec "$@"\n')
    launcher.chmod(0o755)
    monkeypatch.setenv("CC", f"{launcher} gcc")
    lib = codegen.build_library(FILES, cache=tmp_path / "cache")
    assert answer(codegen.load_library(lib)) == 42
    assert log.read_text().split() == ["gcc"], "one compile, through the launcher"


def test_cache_under_a_regular_file_is_a_clear_error(tmp_path, monkeypatch):
    """Fails for root too: no folder can be made under a regular file."""
    blocker = tmp_path / "file"
    blocker.write_text("not a folder\n")
    monkeypatch.setenv("AUVCAS_CACHE", str(blocker / "cache"))
    expected = (
        rf"cannot write the compiled-library cache {blocker / 'cache'} "
        r"\(set AUVCAS_CACHE to a writable folder\): .*Not a directory"
    )
    with pytest.raises(CodegenError, match=expected):
        codegen.build_library(FILES)


@pytest.mark.skipif(ROOT, reason="root writes through chmod 0500")
def test_read_only_cache_is_a_clear_error(tmp_path):
    cache = tmp_path / "cache"
    cache.mkdir()
    cache.chmod(0o500)
    try:
        with pytest.raises(CodegenError, match=rf"cannot write the compiled-library cache {cache}"):
            codegen.build_library(FILES, cache=cache)
    finally:
        cache.chmod(0o700)


# --- kept behaviour ------------------------------------------------------------------------


def test_rejected_native_flags_fall_back_once(tmp_path, monkeypatch):
    """A compiler that rejects -march=native gets the portable flags; the rejection is
    remembered, so the next call is a cache hit that runs no compiler."""
    fussy = tmp_path / "fussy-cc"
    fussy.write_text(
        "#!/bin/sh\n"
        'for a in "$@"; do [ "$a" = -march=native ] && echo "bad flag $a" >&2 && exit 1; done\n'
        f'exec {GCC} "$@"\n'
    )
    fussy.chmod(0o755)
    cache = tmp_path / "cache"
    lib = codegen.build_library(FILES, compiler=str(fussy), cache=cache)
    assert json.loads(lib.with_suffix(".json").read_text())["flags"] == list(
        codegen.PORTABLE_CFLAGS
    )
    (rejected,) = cache.glob("*.rejected")
    assert "bad flag -march=native" in rejected.read_text()
    assert answer(codegen.load_library(lib)) == 42

    def no_compile(*args, **kwargs):
        raise AssertionError("compiler called after the rejection was recorded")

    monkeypatch.setattr(codegen.subprocess, "run", no_compile)
    assert codegen.build_library(FILES, compiler=str(fussy), cache=cache) == lib


@pytest.mark.slow
def test_concurrent_builds_all_succeed(tmp_path):
    """Three processes compiling the same library into one empty cache all load it."""
    cache = tmp_path / "cache"
    child = (
        "import ctypes, json, sys; from pathlib import Path;"
        "from auvcas.codegen import compiler as codegen;"
        "p = codegen.build_library(json.loads(sys.argv[1]), cache=Path(sys.argv[2]));"
        "f = codegen.load_library(p).auvcas_answer; f.restype = ctypes.c_int; print(f())"
    )
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", child, json.dumps(FILES), str(cache)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            cwd=REPO,
        )
        for _ in range(3)
    ]
    results = [p.communicate(timeout=60) for p in procs]
    for p, (out, err) in zip(procs, results, strict=True):
        assert p.returncode == 0, err
        assert out.strip() == "42"
    assert len(list(cache.glob("*.so"))) == 1
    assert not list(cache.glob("auvcas-build-*")), "build folders are removed"
