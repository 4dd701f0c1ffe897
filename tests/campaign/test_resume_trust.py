"""A resumed campaign believes no stored chunk without re-checking it; its folder is never
followed through a link; a second campaign into the same folder is refused.

Truth source: the same campaign run once, uninterrupted, without an output folder (its
``runs.csv`` text).  Each tampered chunk must be named once, rerun, and the final
``runs.csv`` must equal the uninterrupted one byte for byte.
"""

from __future__ import annotations

import dataclasses
import shutil
import subprocess
import sys

import numpy as np
import pytest

from auvcas.campaign import montecarlo as mc
from auvcas.campaign.chunks import ChunkOutput, chunk_fingerprint
from auvcas.campaign.report import runs_csv, write_campaign
from auvcas.core._io import dumps, verify_manifest
from auvcas.core.paper import paper_gain

K3 = tuple(float(k) for k in paper_gain("uncertain"))
SPEC = mc.CampaignSpec(scenario="uncertain", runs=4 * mc.CHUNK_SIZE + 7, seed=21, gain=K3,
                       duration=4.0)  # fmt: skip


@pytest.fixture(scope="module")
def plan():
    return mc.plan_campaign(SPEC)


@pytest.fixture(scope="module")
def truth(plan) -> str:
    return runs_csv(mc.run_campaign(plan, workers=2))


@pytest.fixture(scope="module")
def stored(plan, tmp_path_factory):
    """A folder holding every chunk of the campaign, and one of the same campaign with
    another seed."""
    root = tmp_path_factory.mktemp("stored")
    mc.run_campaign(plan, workers=2, out=root / "full")
    mc.run_campaign(dataclasses.replace(SPEC, seed=22), workers=2, out=root / "other")
    return root


def _chunk(folder, c):
    return folder / "chunks" / f"chunk_{c:05d}.npz"


def _other_seed(part, stored):
    shutil.copyfile(_chunk(stored / "other", 3), _chunk(part, 3))


def _chunk_4_as_3(part, stored):
    shutil.copyfile(_chunk(part, 4), _chunk(part, 3))


def _fewer_rows(part, stored):
    """Fewer rows, yet a valid fingerprint and content hash: only the shape check catches it."""
    ch = ChunkOutput.from_bytes(_chunk(part, 3).read_bytes())
    cut = ChunkOutput(ch.index, ch.start, ch.metrics[:10], ch.status[:10], ch.z[:10],
                      chunk_fingerprint(dumps(SPEC.to_dict()), 150, 200))  # fmt: skip
    _chunk(part, 3).write_bytes(cut.to_bytes())


def _truncated_zip(part, stored):
    data = _chunk(part, 3).read_bytes()
    _chunk(part, 3).write_bytes(data[: len(data) // 2])


def _changed_number(part, stored):
    """One depth sample changed in place, the stored content hash left as it was."""
    with np.load(_chunk(part, 3)) as f:
        arrays = {k: f[k] for k in f.files}
    arrays["z"] = arrays["z"].copy()
    arrays["z"][0, 0] += 1.0
    with open(_chunk(part, 3), "wb") as fh:
        np.savez(fh, **arrays)


def _huge_header(part, stored):
    """A valid zip whose ``z.npy`` header announces 8 TB of depth samples (numpy would
    allocate them before finding the data missing)."""
    import io
    import zipfile

    src = zipfile.ZipFile(io.BytesIO(_chunk(part, 3).read_bytes()))
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (10**12, 1)}
    )
    with zipfile.ZipFile(_chunk(part, 3), "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            if name == "z.npy":
                data = header.getvalue() + b"\0" * 64  # the magic is in the header
            dst.writestr(name, data)


def _empty_file(part, stored):
    _chunk(part, 3).write_bytes(b"")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("tamper", "needle"),
    [
        (_other_seed, "another campaign or to other runs"),
        (_chunk_4_as_3, "another campaign or to other runs"),
        (_fewer_rows, "truncated: 10 of 50 runs"),
        (_truncated_zip, "corrupt chunk"),
        (_changed_number, "do not match its content hash"),
        (_empty_file, "corrupt chunk"),
        (_huge_header, "announces (1000000000000, 1), more than it holds"),
    ],
    ids=["other-seed", "chunk-4-as-3", "fewer-rows", "truncated-zip", "changed-number",
         "empty", "huge-header"],
)  # fmt: skip
def test_a_tampered_chunk_is_named_rerun_and_the_result_is_exact(
    plan, truth, stored, tmp_path, tamper, needle
):
    part = tmp_path / "part"
    shutil.copytree(stored / "full", part)
    tamper(part, stored)
    lines: list[str] = []
    res = mc.run_campaign(plan, workers=2, out=part, resume=True, notify=lines.append)
    assert res.rerun_chunks == (3,)
    assert res.resumed_chunks == plan.n_chunks - 1
    assert len(lines) == 1 and lines[0].startswith("chunk 3 (runs 150-199) is rerun: ")
    assert needle in lines[0]
    assert runs_csv(res) == truth
    write_campaign(res, part, figures=False)
    assert (part / "runs.csv").read_text() == truth
    assert verify_manifest(part)
    ChunkOutput.from_bytes(_chunk(part, 3).read_bytes())  # the rerun chunk was stored again


def test_untampered_chunks_are_all_resumed(plan, truth, stored, tmp_path):
    part = tmp_path / "part"
    shutil.copytree(stored / "full", part)
    res = mc.run_campaign(plan, workers=1, out=part, resume=True, notify=pytest.fail)
    assert res.resumed_chunks == plan.n_chunks and res.rerun_chunks == ()
    assert runs_csv(res) == truth


# ----------------------------------------------------------------------------- links


@pytest.mark.parametrize("name", ["chunks", "worst"])
def test_a_link_planted_in_the_output_folder_is_refused(plan, tmp_path, name):
    """Another user's trick: ``--out`` pre-created with ``worst`` or ``chunks`` linking to a
    folder of the victim; nothing there may be deleted or written."""
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "precious.json").write_text("{}")
    (victim / "chunk_00000.npz").write_text("not a chunk, and not to be deleted")
    out = tmp_path / "out"
    out.mkdir()
    (out / name).symlink_to(victim, target_is_directory=True)
    with pytest.raises(OSError, match="symbolic link"):
        mc.run_campaign(plan, workers=1, out=out, max_chunks=1)
    res = mc.run_campaign(plan, workers=1, max_chunks=None)  # no folder: fine
    with pytest.raises(OSError, match="symbolic link"):
        write_campaign(res, out, figures=False)
    assert sorted(p.name for p in victim.iterdir()) == ["chunk_00000.npz", "precious.json"]
    assert (victim / "precious.json").read_text() == "{}"
    assert sorted(p.name for p in out.iterdir()) == [name]


def test_a_link_swapped_in_after_the_check_is_not_followed(plan, tmp_path, monkeypatch):
    """The chunk store works through descriptors opened with O_NOFOLLOW: replacing
    ``chunks`` by a link after the folder check still writes nothing through it."""
    from auvcas.campaign import engines

    victim = tmp_path / "victim"
    victim.mkdir()
    out = tmp_path / "out"
    real_open = engines._open_dir

    def swap_then_open(name, where, dir_fd=None):
        if name == "chunks":
            shutil.rmtree(out / "chunks")
            (out / "chunks").symlink_to(victim, target_is_directory=True)
        return real_open(name, where, dir_fd)

    monkeypatch.setattr(engines, "_open_dir", swap_then_open)
    with pytest.raises(OSError, match="symbolic link"):
        mc.run_campaign(plan, workers=1, out=out, max_chunks=1)
    assert list(victim.iterdir()) == []


# ----------------------------------------------------------------------------- concurrency


_HOLD = (
    "import sys, time; from auvcas.core import _io\n"
    "with _io.output_lock(sys.argv[1]):\n"
    "    print('locked', flush=True); time.sleep(60)\n"
)


def test_a_second_campaign_into_a_locked_folder_is_refused(plan, tmp_path):
    out = tmp_path / "out"
    holder = subprocess.Popen([sys.executable, "-c", _HOLD, str(out)], stdout=subprocess.PIPE,
                              text=True)  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(BlockingIOError, match="in use by another auvcas run"):
            mc.run_campaign(plan, workers=1, out=out)
        assert list(out.iterdir()) == []
    finally:
        holder.kill()
        holder.wait()


def test_user_files_in_a_finished_campaign_folder_are_refused_by_name(plan, tmp_path):
    out = tmp_path / "out"
    res = mc.run_campaign(plan, workers=2, out=out)
    write_campaign(res, out, figures=False)
    (out / "worst" / "notes.json").write_text("mine")
    with pytest.raises(FileExistsError, match="worst/notes.json"):
        write_campaign(res, out, figures=False)
    with pytest.raises(FileExistsError, match="worst/notes.json"):
        mc.run_campaign(plan, workers=1, out=out, resume=True)
    assert (out / "worst" / "notes.json").read_text() == "mine"
