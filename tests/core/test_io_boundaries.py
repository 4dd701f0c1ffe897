"""Trust boundaries of :mod:`auvcas.core._io`: bounded reads, output folders, locks, stale sets.

Attack classes, each a parametrised or Hypothesis test: unbounded inputs (devices, pipes,
oversized and deeply nested files), links and foreign entries in output folders, files a
user added to an earlier set, concurrent writers, and temporary folders of killed runs
(only auvcas's own, marked ones are removed).  Truth sources: the stdlib's own JSON parser
and a recursive depth count for the nesting scan; the file system itself (what is left
where) for everything else.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvcas.core import _io

ROOT = os.geteuid() == 0
OTHER_UID = 65534  # nobody


# ----------------------------------------------------------------------------- bounded reads


def _depth(v) -> int:
    """Nesting depth of a parsed JSON value, counted recursively (the truth source)."""
    if isinstance(v, list):
        return 1 + max((_depth(x) for x in v), default=0)
    if isinstance(v, dict):
        return 1 + max((_depth(x) for x in v.values()), default=0)
    return 0


_json = st.recursive(
    st.none() | st.booleans() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner,
                                                                  max_size=3),
    max_leaves=30,
)  # fmt: skip


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(_json)
def test_nesting_scan_equals_the_recursive_depth(value):
    """Strings holding brackets and escaped quotes do not count (``json.dumps`` escapes)."""
    text = json.dumps(value).encode()
    assert _io.nesting_depth(text) == _depth(value)


@pytest.mark.parametrize("opener", ["[", '{"a":'])
def test_deep_nesting_is_one_line_and_fast(tmp_path, opener):
    p = tmp_path / "deep.json"
    p.write_text(opener * 100_000 + "1" + ("]" if opener == "[" else "}") * 100_000)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="nests deeper than 32 levels") as exc:
        _io.load_json_file(p, "schedule", 1 << 20)
    assert time.perf_counter() - t0 < 2.0  # linear scan of 0.2-0.5 MB
    assert "\n" not in str(exc.value)


def _fifo(tmp_path: Path) -> Path:
    p = tmp_path / "fifo"
    os.mkfifo(p)
    return p


def _zero_link(tmp_path: Path) -> Path:
    p = tmp_path / "zero.toml"
    p.symlink_to("/dev/zero")
    return p


def _sparse(tmp_path: Path) -> Path:
    p = tmp_path / "huge.json"
    with open(p, "wb") as fh:
        fh.truncate(1 << 30)  # 1 GiB of holes: no disk used
    return p


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (_zero_link, "must be a regular file, not a character device"),
        (_fifo, "must be a regular file, not a pipe"),
        (lambda tmp: tmp, "must be a regular file, not a folder"),
        (_sparse, "over the limit of 65536 bytes"),
    ],
    ids=["dev-zero-link", "fifo", "folder", "1-GiB-file"],
)
def test_only_bounded_regular_files_are_read(tmp_path, make, needle):
    """Refused before reading (a fifo without a writer would block, /dev/zero never ends)."""
    p = make(tmp_path)
    t0 = time.perf_counter()
    with pytest.raises(ValueError) as exc:
        _io.read_input(p, "test", 65536)
    assert time.perf_counter() - t0 < 1.0
    assert needle in str(exc.value)


def test_a_file_growing_past_the_limit_is_cut(tmp_path):
    p = tmp_path / "f"
    p.write_bytes(b"x" * 100)
    assert _io.read_input(p, "test", 100) == b"x" * 100  # at the limit: accepted
    p.write_bytes(b"x" * 101)
    with pytest.raises(ValueError, match="over the limit"):
        _io.read_input(p, "test", 100)


# ----------------------------------------------------------------------------- output folders


def _earlier_set(out: Path) -> None:
    with _io.atomic_folder(out) as tmp:
        (tmp / "report.md").write_text("set 1")
        (tmp / "sub").mkdir()
        (tmp / "sub" / "a.txt").write_text("a")


def _plant_link(out: Path, victim: Path) -> None:
    (out / "worst").symlink_to(victim, target_is_directory=True)


def _plant_nested_link(out: Path, victim: Path) -> None:
    (out / "sub" / "x.json").symlink_to(victim / "keep.json")


def _plant_user_file(out: Path, victim: Path) -> None:
    (out / "mine.txt").write_text("user data")


@pytest.mark.parametrize(
    ("plant", "needle"),
    [
        (_plant_link, "symbolic links (worst ->"),
        (_plant_nested_link, "symbolic links (sub/x.json ->"),
        (_plant_user_file, "did not write (not in its manifest.json): mine.txt"),
    ],
    ids=["link-at-top", "nested-link", "user-file"],
)
def test_output_folder_with_links_or_user_files_is_refused(tmp_path, plant, needle):
    out, victim = tmp_path / "out", tmp_path / "victim"
    victim.mkdir()
    (victim / "keep.json").write_text("{}")
    _earlier_set(out)
    plant(out, victim)
    before = sorted(p.name for p in out.rglob("*"))
    with pytest.raises(OSError, match=re.escape(needle)):
        with _io.atomic_folder(out) as tmp:
            (tmp / "report.md").write_text("set 2")
    assert sorted(p.name for p in out.rglob("*")) == before  # nothing deleted or swapped
    assert (out / "report.md").read_text() == "set 1"
    assert [p.name for p in victim.iterdir()] == ["keep.json"]  # nothing written there


def test_output_folder_that_is_a_link_is_refused(tmp_path):
    target = tmp_path / "elsewhere"
    target.mkdir()
    (tmp_path / "out").symlink_to(target)
    with pytest.raises(OSError, match="is a symbolic link"):
        _io.atomic_folder(tmp_path / "out")
    with pytest.raises(OSError, match="is a symbolic link"):
        _io.prepare_dir(tmp_path / "out")
    with pytest.raises(OSError, match="is a symbolic link"):
        with _io.output_lock(tmp_path / "out"):
            pass
    assert list(target.iterdir()) == []


@pytest.mark.skipif(not ROOT, reason="chown to another uid needs root")
@pytest.mark.parametrize("where", ["folder", "entry"])
def test_folder_or_entry_of_another_user_is_refused(tmp_path, where):
    out = tmp_path / "out"
    _earlier_set(out)
    os.chown(out if where == "folder" else out / "report.md", OTHER_UID, -1)
    with pytest.raises(OSError, match="owned by another user"):
        _io.check_output_folder(out)
    assert (out / "report.md").read_text() == "set 1"


@pytest.mark.parametrize("mode", [0o777, 0o703])
def test_folder_writable_by_others_is_refused(tmp_path, mode):
    out = tmp_path / "out"
    out.mkdir()
    out.chmod(mode)
    with pytest.raises(OSError, match="writable by other users"):
        _io.prepare_dir(out)


def test_keep_folders_are_carried_over_and_checked(tmp_path):
    keep = {"chunks": re.compile(r"chunk_\d\.npz")}
    out = tmp_path / "out"
    (out / "chunks").mkdir(parents=True)
    (out / "chunks" / "chunk_0.npz").write_bytes(b"c0")  # an interrupted run: no manifest
    with _io.atomic_folder(out, keep) as tmp:
        (tmp / "summary.json").write_text("{}")
    assert (out / "chunks" / "chunk_0.npz").read_bytes() == b"c0"
    assert _io.verify_manifest(out)
    (out / "chunks" / "notes.txt").write_text("mine")
    with pytest.raises(OSError, match="chunks/notes.txt"):
        _io.check_output_folder(out, keep)


# ----------------------------------------------------------------------------- concurrency

_HOLD = (
    "import sys, time; from auvcas.core import _io\n"
    "with _io.output_lock(sys.argv[1]):\n"
    "    print('locked', flush=True); time.sleep(60)\n"
)


def test_a_second_writer_is_refused_while_the_first_holds_the_lock(tmp_path):
    out = tmp_path / "out"
    holder = subprocess.Popen([sys.executable, "-c", _HOLD, str(out)], stdout=subprocess.PIPE,
                              text=True)  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(BlockingIOError, match="in use by another auvcas run"):
            with _io.atomic_folder(out) as tmp:
                (tmp / "a.txt").write_text("second")
        assert not (out / "a.txt").exists()
    finally:
        holder.kill()
        holder.wait()
    with _io.atomic_folder(out) as tmp:  # released with its holder
        (tmp / "a.txt").write_text("second")
    assert (out / "a.txt").read_text() == "second"


def test_the_lock_is_reentrant_within_a_process(tmp_path):
    with _io.output_lock(tmp_path / "out"), _io.atomic_folder(tmp_path / "out") as tmp:
        (tmp / "a").write_text("x")
    assert (tmp_path / "out" / "a").read_text() == "x"


# ----------------------------------------------------------------------------- stale sets

_KILLED = (
    "import os, signal, sys; from auvcas.core import _io\n"
    "with _io.atomic_folder(sys.argv[1]) as tmp:\n"
    "    (tmp / 'a.txt').write_text('x')\n"
    "    os.kill(os.getpid(), signal.SIGKILL)\n"
)


def test_a_killed_runs_folder_is_removed_a_users_lookalike_is_kept(tmp_path):
    out = tmp_path / "myout"
    run = subprocess.run([sys.executable, "-c", _KILLED, str(out)], check=False)
    assert run.returncode == -signal.SIGKILL
    left = [p for p in tmp_path.iterdir() if p.name.startswith(".myout.tmp-")]
    assert len(left) == 1 and (left[0] / _io.TMP_MARKER).is_file()
    backup = tmp_path / ".myout.backup-2025"  # a user's folder with the same shape
    backup.mkdir()
    (backup / "precious.txt").write_text("keep me")
    alive = tmp_path / ".myout.tmp-alive"  # a running auvcas (this process)
    alive.mkdir()
    _io._write_marker(alive)
    old = time.time() - 7 * 86400
    for p in (backup, alive, left[0]):
        os.utime(p, (old, old))  # age alone never decides
    with _io.atomic_folder(out) as tmp:
        (tmp / "a.txt").write_text("y")
    names = {p.name for p in tmp_path.iterdir()}
    assert left[0].name not in names  # the dead pid's folder
    assert (backup / "precious.txt").read_text() == "keep me"
    assert alive.is_dir()
    assert names == {"myout", ".myout.backup-2025", ".myout.tmp-alive"}


def test_a_marker_whose_pid_was_reused_is_stale(tmp_path):
    p = tmp_path / ".out.tmp-x"
    p.mkdir()
    info = {"pid": os.getpid(), "host": os.uname().nodename, "started": 0.0,
            "proc_start": "1"}  # fmt: skip
    (p / _io.TMP_MARKER).write_text(json.dumps(info))
    assert _io._marked_stale(p) == (_io._proc_start(os.getpid()) not in (None, "1"))
    (p / _io.TMP_MARKER).write_text("not json")
    assert not _io._marked_stale(p)
