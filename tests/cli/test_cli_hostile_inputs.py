"""The CLI against hostile peers, hostile files and extreme numbers: one line, the right
exit status, in bounded time, never a traceback.

Attack classes: a ``--scheduler`` port that sends junk or stays silent (a local socket
server in the test); input files that are links to ``/dev/zero``, deeply nested, or
missing fields; extreme counts and rates for every capped option (Hypothesis on the
parsers, whose truth is the stated interval); SIGTERM in the middle of ``reproduce``.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest
from _cli import run_cli
from hypothesis import given, settings
from hypothesis import strategies as st

from auvcas.campaign.engines import CONNECT_TIMEOUT_S
from auvcas.campaign.montecarlo import MAX_RUNS, MAX_WORKERS
from auvcas.cli._common import bounded, whole_number
from auvcas.core.names import CONTROL_RATE_RANGE_HZ
from auvcas.core.paper import paper_gain

GAIN = "--gain=" + ",".join(repr(float(k)) for k in paper_gain("uncertain"))


def _one_line(err: str) -> bool:
    return len(err.strip().splitlines()) == 1 and "Traceback" not in err


# ----------------------------------------------------------------------------- hostile peers


class _Peer:
    """A local TCP server that answers every connection with ``reply`` (None: silence),
    then holds it open (or hangs up)."""

    def __init__(self, reply: bytes | None, hang_up: bool = False) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.port = self.sock.getsockname()[1]
        self.conns: list[socket.socket] = []
        self.reply, self.hang_up = reply, hang_up
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.conns.append(conn)  # held open: a silent peer never hangs up
            if self.reply is not None:
                conn.sendall(self.reply)
            if self.hang_up:
                conn.close()

    def close(self) -> None:
        self.sock.close()
        for c in self.conns:
            c.close()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("reply", "needle"),
    [
        (b"\xff" * 64, "is not a Dask scheduler (it announced a 18446744073709551615-byte"),
        ((40).to_bytes(8, "little") + b"HTTP/1.1 400 Bad Request\r\n" + b"x" * 14,
         "is not a Dask scheduler (its handshake does not decode"),
        (b"\x00" * 3, "is not a Dask scheduler (it closed the connection"),
        (None, f"cannot be reached within {CONNECT_TIMEOUT_S:g} s (no handshake"),
    ],
    ids=["junk-length", "junk-frames", "short-then-close", "silent"],
)  # fmt: skip
def test_a_hostile_scheduler_is_one_line_exit_2_within_the_timeout(reply, needle, capsys):
    pytest.importorskip("dask.distributed")  # imported before the clock starts
    import auvcas.campaign.montecarlo  # noqa: F401

    peer = _Peer(reply, hang_up=reply == b"\x00" * 3)
    try:
        t0 = time.monotonic()
        rc, _, err = run_cli(["montecarlo", "--scenario", "uncertain", "--runs", "2", GAIN,
                              "--scheduler", f"tcp://127.0.0.1:{peer.port}"], capsys)  # fmt: skip
        elapsed = time.monotonic() - t0
    finally:
        peer.close()
    assert rc == 2 and _one_line(err), err
    assert needle in err
    # the timeout holds: 5 s for the connection and the handshake together (a silent peer
    # used to hang for 120 s), plus margin for a loaded 2-core machine
    assert elapsed < CONNECT_TIMEOUT_S + 3.0


# ----------------------------------------------------------------------------- hostile files


def _dev_zero(tmp_path, suffix):
    p = tmp_path / f"zero{suffix}"
    p.symlink_to("/dev/zero")
    return p


def _deep(tmp_path, suffix):
    p = tmp_path / f"deep{suffix}"
    p.write_text("[" * 100_000 + "]" * 100_000)
    return p


@pytest.mark.parametrize("make", [_dev_zero, _deep], ids=["dev-zero", "deep"])
@pytest.mark.parametrize(
    ("argv", "suffix"),
    [
        (["simulate", "--vehicle", "FILE"], ".toml"),
        (["simulate", "--controller", "hinf-scheduled", "--schedule", "FILE"], ".json"),
        (["simulate", "--replay", "FILE"], ".json"),
    ],
    ids=["vehicle", "schedule", "replay"],
)
def test_hostile_input_files_are_refused_quickly(tmp_path, capsys, make, argv, suffix):
    path = make(tmp_path, suffix)
    t0 = time.monotonic()
    rc, _, err = run_cli([str(path) if a == "FILE" else a for a in argv], capsys)
    assert time.monotonic() - t0 < 5.0
    assert rc == 2 and _one_line(err), err
    assert str(path) in err or path.name in err


def test_a_dotted_key_of_100_kb_is_refused_at_once(tmp_path, capsys):
    p = tmp_path / "v.toml"
    p.write_text("[vehicle]\n" + "a" + ".a" * 50_000 + " = 1\n")
    t0 = time.monotonic()
    rc, _, err = run_cli(["simulate", "--vehicle", str(p)], capsys)
    assert time.monotonic() - t0 < 5.0  # tomllib alone needs minutes (quadratic)
    assert rc == 2 and "dotted key of more than 32 parts" in err and _one_line(err)


@pytest.mark.parametrize(
    ("name", "needle"),
    [("x" * 100_000, "over the limit of 64"), ("evil\x1b[2J", "control character")],
    ids=["100k-name", "escape-codes"],
)
def test_vehicle_names_are_short_printable_text(tmp_path, capsys, name, needle):
    from auvcas.model.presets import PRESETS
    from auvcas.model.vehicle_file import dumps_vehicle

    p = tmp_path / "v.toml"
    text = dumps_vehicle(PRESETS["remus100"]()).replace('name = "remus100"',
                                                       f"name = {json.dumps(name)}")  # fmt: skip
    assert json.dumps(name) in text
    p.write_text(text)
    rc, out, err = run_cli(["simulate", "--vehicle", str(p)], capsys)
    assert rc == 2 and needle in err and _one_line(err)
    assert "\x1b" not in out + err


@pytest.fixture(scope="module")
def replay_record():
    """A real replay record of a two-run, 4-s campaign (run once per module)."""
    from auvcas.campaign import montecarlo as mc
    from auvcas.campaign.report import replay_record as record

    k = tuple(float(v) for v in paper_gain("uncertain"))
    res = mc.run_campaign(mc.CampaignSpec(scenario="uncertain", runs=2, seed=1, gain=k,
                                          duration=4.0), workers=1)  # fmt: skip
    return json.loads(json.dumps(record(res, 0, "settling"), default=float))


def _replay_file(tmp_path, rec, drop=None, null=None):
    """``rec`` with one metric dropped or nulled, as a file."""
    rec = json.loads(json.dumps(rec))
    if drop:
        del rec["metrics"][drop]
    if null:
        rec["metrics"][null] = None
    p = tmp_path / "r.json"
    p.write_text(json.dumps(rec))
    return p


def test_a_replay_with_a_missing_metric_is_one_line(tmp_path, capsys, replay_record):
    p = _replay_file(tmp_path, replay_record, drop="iae")
    rc, _, err = run_cli(["simulate", "--replay", str(p)], capsys)
    assert rc == 2 and "metrics lack iae" in err and _one_line(err)


@pytest.mark.slow
def test_a_replay_with_a_null_metric_runs(tmp_path, capsys, replay_record):
    """null is how a non-finite metric is written: read as NaN, compared as NaN."""
    p = _replay_file(tmp_path, replay_record, null="iae")
    rc, out, err = run_cli(["simulate", "--replay", str(p), "--json"], capsys)
    assert rc in (0, 3) and "Traceback" not in err
    assert json.loads(out)["batch_metrics"]["iae"] is None


# ----------------------------------------------------------------------------- extreme numbers


@pytest.mark.parametrize(
    "argv",
    [
        ["montecarlo", "--scenario", "uncertain", "--runs", "1" + "0" * 20],
        ["montecarlo", "--scenario", "uncertain", "--runs", str(MAX_RUNS + 1)],
        ["montecarlo", "--scenario", "uncertain", "--runs", "1e20"],
        ["montecarlo", "--scenario", "uncertain", "--runs", "2", "--workers", "100000"],
        ["simulate", "--control-rate", "1e-300"],
        ["simulate", "--control-rate", "1e300"],
        ["codegen", "--controller-only", "--rate", "1e-300", "--out", "OUT"],
        ["schedule", "--scenario", "uncertain", "--points", "1000000000"],
        ["design", "--sweep", "effort-weight=0:1:1000000000"],
        ["bench", "--repeats", "10000000"],
        ["bench", "--c-repeats", "10000000"],
    ],
    ids=["runs-1e20-digits", "runs-cap+1", "runs-1e20", "workers", "control-rate-tiny",
         "control-rate-huge", "rate-tiny", "points-1e9", "sweep-1e9", "repeats", "c-repeats"],
)  # fmt: skip
def test_extreme_numbers_are_refused_before_any_work(argv, tmp_path, capsys):
    argv = [str(tmp_path / "o") if a == "OUT" else a for a in argv]
    t0 = time.monotonic()
    rc, _, err = run_cli(argv, capsys)
    assert time.monotonic() - t0 < 5.0  # nothing allocated, solved or run first
    assert rc == 2 and _one_line(err), err
    assert not (tmp_path / "o").exists()


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=-(10**30), max_value=10**30))
def test_whole_number_parsers_accept_exactly_their_interval(n):
    for lo, hi in ((1, MAX_RUNS), (1, MAX_WORKERS), (2, 64)):
        parse = whole_number(lo, hi)
        if lo <= n <= hi:
            assert parse(str(n)) == n
        else:
            with pytest.raises(argparse.ArgumentTypeError):
                parse(str(n))


@settings(max_examples=80, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True))
def test_rate_parser_accepts_exactly_the_stated_range(x):
    lo, hi = CONTROL_RATE_RANGE_HZ
    parse = bounded(lo, hi, "Hz")
    if lo <= x <= hi:
        assert parse(repr(x)) == x
    else:
        with pytest.raises(argparse.ArgumentTypeError):
            parse(repr(x))


# ----------------------------------------------------------------------------- signals


@pytest.mark.slow
def test_sigterm_during_reproduce_is_one_line_and_exit_143(tmp_path):
    out = tmp_path / "out"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([sys.executable, "-m", "auvcas", "reproduce", "--out", str(out)],
                            stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                            env=env)  # fmt: skip
    first = proc.stderr.readline()  # the first progress line: the study is running
    assert first.startswith("["), first
    proc.send_signal(signal.SIGTERM)
    _, rest = proc.communicate(timeout=60)
    assert proc.returncode == 143
    assert "Traceback" not in rest
    assert rest.strip().splitlines()[-1] == (
        "auvcas reproduce: terminated by signal 15; no partial output kept"
    )
    assert not out.exists()  # created for its lock, removed again: nothing was written
    assert [p.name for p in tmp_path.iterdir()] == []
