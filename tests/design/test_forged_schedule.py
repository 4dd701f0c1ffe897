"""Forged schedule files are refused: the certificate is re-run, the vehicle is its hash.

Truth sources, independent of the file: the vehicle's own linearisation (eigenvalues by
numpy) and :func:`auvcas.model.vehicle.coefficient_hash` of the vehicle that will fly.
Each attack is a class: a sign flip (unstable loop), a name swap (another vehicle's
coefficients), ``certified: false``, an alpha below the achieved norm.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from auvcas.cli import main
from auvcas.design.schedule import (
    UntrustedScheduleError,
    closed_loop,
    design_schedule,
    load_schedule,
    verify_schedule,
)
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.presets import remus100
from auvcas.model.vehicle import coefficient_hash, paper_vehicle


@pytest.fixture(scope="module")
def genuine():
    return design_schedule("perturbed", [1.5, 2.0, 2.5])


def test_genuine_schedule_passes_and_carries_the_vehicle_hash(genuine, tmp_path):
    assert genuine.vehicle_hash == coefficient_hash(paper_vehicle())
    path = genuine.save(tmp_path / "schedule.json")
    assert load_schedule(path, paper_vehicle()).K.tolist() == genuine.K.tolist()


def test_hash_follows_the_coefficients_not_the_name():
    v = paper_vehicle()
    assert coefficient_hash(dataclasses.replace(v, name="renamed")) == coefficient_hash(v)
    assert coefficient_hash(dataclasses.replace(v, Z_uw=v.Z_uw * (1 + 1e-12))) != (
        coefficient_hash(v)
    )
    assert coefficient_hash(remus100()) != coefficient_hash(v)


def test_sign_flipped_gains_marked_certified_are_refused(genuine):
    forged = dataclasses.replace(genuine, K=-genuine.K)
    # truth: the flipped gain's inner loop on the paper plant, by numpy's eigenvalues
    plant = DivingPlaneModel(paper_vehicle()).linearize(surge=1.5)
    assert np.max(np.linalg.eigvals(closed_loop(plant.A, plant.B, -genuine.K[0], 1.5)).real) > 0
    with pytest.raises(UntrustedScheduleError, match="U = 1.5 m/s: inner loop A \\+ B K T is not"):
        verify_schedule(forged, paper_vehicle())


def test_another_vehicles_schedule_relabelled_is_refused(genuine):
    # a remus100 schedule renamed "paper" (its coefficient hash stays remus100's)
    forged = dataclasses.replace(
        genuine, vehicle="paper", vehicle_hash=coefficient_hash(remus100())
    )
    with pytest.raises(UntrustedScheduleError, match="certified for another vehicle"):
        verify_schedule(forged, paper_vehicle())
    # and a paper schedule flown on remus100, whatever its name says
    with pytest.raises(UntrustedScheduleError, match="'remus100'"):
        verify_schedule(dataclasses.replace(genuine, vehicle="remus100"), remus100())


def test_uncertified_and_understated_files_are_refused(genuine):
    with pytest.raises(UntrustedScheduleError, match="certified: false"):
        verify_schedule(dataclasses.replace(genuine, certified=False), paper_vehicle())
    # alpha stated below the achieved norm (truth: the file's own point certificate norm)
    low = genuine.alpha.copy()
    low[1] = 0.5 * genuine.certificates[1].hinf
    with pytest.raises(UntrustedScheduleError, match="U = 2 m/s: H-inf norm"):
        verify_schedule(dataclasses.replace(genuine, alpha=low), paper_vehicle())
    # a bound below the between-point norms
    tight = dataclasses.replace(genuine, alpha=genuine.alpha * 0 + genuine.alpha.min(),
                                bound=float(genuine.alpha.min()))  # fmt: skip
    with pytest.raises(UntrustedScheduleError):
        verify_schedule(tight, paper_vehicle())


def _flipped_file(genuine, tmp_path):
    data = json.loads(json.dumps(genuine.to_dict(), default=lambda a: np.asarray(a).tolist()))
    data["K"] = (-np.asarray(data["K"])).tolist()
    assert data["certified"] is True
    path = tmp_path / "forged.json"
    path.write_text(json.dumps(data))
    return path


def test_cli_refuses_the_forged_file(genuine, tmp_path, capsys):
    path = _flipped_file(genuine, tmp_path)
    runs = [
        ["simulate", "--duration", "10", "--schedule", str(path), "--speed-profile", "0:2"],
        ["codegen", "--controller-only", "--rate", "10", "--schedule", str(path),
         "--out", str(tmp_path / "ctrl")],
    ]  # fmt: skip
    for argv in runs:
        try:
            rc = main(argv)
        except SystemExit as exc:
            rc = exc.code
        err = capsys.readouterr().err.strip()
        assert rc == 2 and "error: " in err and len(err.splitlines()) == 1
        assert "inner loop A + B K T is not Hurwitz" in err
    assert not (tmp_path / "ctrl").exists()
