"""State-space export: python-control objects and .npz / .mat files of plants and designs.

Truth: numpy's eigenvalues of the exported A against python-control's own poles; the
matrices read back by ``numpy.load`` / ``scipy.io.loadmat`` against the in-process objects
(a file round trip must be exact to the last bit); ``A_cl = A + B K T`` written out by hand.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io
from _cli import run_cli

import auvcas
from auvcas.design import policy
from auvcas.export.statespace import to_statespace, write_statespace
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.presets import remus100


@pytest.fixture(scope="module")
def plant():
    return DivingPlaneModel(remus100()).linearize(surge=1.5, point=(-0.068, 0.0, -0.045))


@pytest.fixture(scope="module")
def result(plant):
    return policy.design("nominal", plant)


def _sorted(z):
    z = np.asarray(z, dtype=complex)
    return z[np.lexsort((z.imag, z.real))]


def test_plant_statespace_poles_are_numpy_eigenvalues(plant):
    sys = auvcas.to_statespace(plant)
    np.testing.assert_array_equal(sys.A, plant.A)
    # two eigenvalue computations of the same 3x3 matrix: round-off only
    np.testing.assert_allclose(_sorted(sys.poles()), _sorted(np.linalg.eigvals(plant.A)),
                               atol=1e-12)  # fmt: skip
    assert sys.input_labels == ["delta [rad]"] and sys.output_labels == ["theta [rad]"]


def test_design_statespace_is_the_certified_loop(plant, result):
    sys = to_statespace(result)
    Kx = result.K @ result.T
    A_cl = plant.A + plant.B @ Kx  # by hand: the running loop A + B K T
    np.testing.assert_allclose(sys.A, A_cl, atol=1e-12)
    np.testing.assert_allclose(_sorted(sys.poles()), _sorted(np.linalg.eigvals(A_cl)),
                               atol=1e-10)  # fmt: skip
    assert np.all(sys.poles().real < 0)


@pytest.mark.parametrize("suffix", [".npz", ".mat"])
def test_file_round_trip(tmp_path, plant, result, suffix):
    path = write_statespace(tmp_path / f"ss{suffix}", plant, result, vehicle="remus100")
    if suffix == ".npz":
        with np.load(path) as f:
            d = {k: f[k] for k in f.files}
        assert str(d["vehicle"]) == "remus100"
    else:
        d = scipy.io.loadmat(path)
        assert str(d["vehicle"][0]) == "remus100"
    for key, ref in (("A", plant.A), ("B", plant.B), ("C", plant.C), ("K", result.K),
                     ("T", result.T), ("A_cl", result.system.A_cl), ("C_z", result.system.C_z),
                     ("D_zw", result.system.D_zw), ("B_w", result.system.B_w)):  # fmt: skip
        np.testing.assert_array_equal(d[key], ref, err_msg=key)
    np.testing.assert_array_equal(d["K_x"], result.K @ result.T)
    assert float(np.squeeze(d["surge"])) == 1.5
    np.testing.assert_array_equal(np.ravel(d["point"]), plant.point)


def test_cli_exports_and_refuses_other_suffixes(tmp_path, capsys):
    f = tmp_path / "lin.mat"
    rc, out, err = run_cli(["linearize", "--vehicle", "remus100", "--at", "trim", "--surge",
                            "1.5", "--export", str(f)], capsys)  # fmt: skip
    assert rc == 0, err
    assert f"wrote {f}" in out
    from auvcas.model.trim import trim

    ref = trim(remus100(), 1.5).plant()
    np.testing.assert_array_equal(scipy.io.loadmat(f)["A"], ref.A)
    g = tmp_path / "d.npz"
    rc, out, err = run_cli(["design", "--scenario", "nominal", "--export", str(g)], capsys)
    assert rc == 0, err
    with np.load(g) as d:
        np.testing.assert_allclose(d["A_cl"], d["A"] + d["B"] @ d["K_x"], atol=1e-12)
    rc, out, err = run_cli(["linearize", "--export", str(tmp_path / "x.csv")], capsys)
    assert rc == 2 and ".npz or .mat" in err
    rc, out, err = run_cli(["linearize", "--surge", "1,2", "--export", str(f)], capsys)
    assert rc == 2 and "one" in err
