"""State-space export: a plant or a certified design to python-control, NumPy and MATLAB.

:func:`to_statespace` returns a ``control.StateSpace`` of a linear plant (``A, B, C, 0``) or
of a design's certified system (``A_cl, B_w, C_z, D_zw``).  :func:`statespace_arrays` and
:func:`write_statespace` give the same matrices as named arrays, written atomically as a
``.npz`` (``numpy.load``) or a MATLAB ``.mat`` (``scipy.io.savemat``, readable by ``load`` in
MATLAB and Octave), so that a design can be carried into python-control or MATLAB.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from auvcas.core import _io
from auvcas.design.certificate import ClosedLoopSystem
from auvcas.design.lmi import SynthesisResult
from auvcas.model.dynamics import STATE_LABELS, LinearPlant

__all__ = ["EXPORT_SUFFIXES", "statespace_arrays", "to_statespace", "write_statespace"]

#: File suffixes :func:`write_statespace` writes.
EXPORT_SUFFIXES = (".npz", ".mat")


def to_statespace(obj: LinearPlant | SynthesisResult | ClosedLoopSystem) -> Any:
    """A ``control.StateSpace`` of a plant or of a design's certified system.

    Parameters
    ----------
    obj : LinearPlant, SynthesisResult or ClosedLoopSystem
        A plant gives ``x' = A x + B delta``, ``theta = C x`` (input ``delta [rad]``, states
        ``w [m/s], q [rad/s], theta [rad]``).  A design result gives its certified system
        ``x' = A_cl x + B_w w_d``, ``z = C_z x + D_zw w_d`` (``result.certificate.system``).

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> from auvcas.model.dynamics import DivingPlaneModel
    >>> from auvcas.model.vehicle import paper_vehicle
    >>> sys = to_statespace(DivingPlaneModel(paper_vehicle()).linearize(surge=2.0))
    >>> sys.nstates, sys.ninputs, sys.noutputs
    (3, 1, 1)
    """
    import control

    if isinstance(obj, SynthesisResult):
        obj = obj.certificate.system
    if isinstance(obj, LinearPlant):
        return control.ss(
            obj.A,
            obj.B,
            obj.C,
            np.zeros((1, 1)),
            states=list(STATE_LABELS[:3]),
            inputs=["delta [rad]"],
            outputs=["theta [rad]"],
            name="plant",
        )
    if isinstance(obj, ClosedLoopSystem):
        return control.ss(obj.A_cl, obj.B_w, obj.C_z, obj.D_zw, name=obj.loop.replace(" ", ""))
    raise ValueError(
        "to_statespace needs a LinearPlant, a SynthesisResult or a ClosedLoopSystem, "
        f"got {type(obj).__name__}"
    )


def statespace_arrays(
    plant: LinearPlant, result: SynthesisResult | None = None, *, vehicle: str = ""
) -> dict[str, np.ndarray]:
    """Named arrays of a plant and optionally a design.

    Keys: ``A, B, C, D`` (the plant, ``D = 0``), ``surge`` [m/s], ``point`` (w0 [m/s], q0
    [rad/s], theta0 [rad]), ``vehicle``; with ``result`` also ``K`` (gain of ``u = K e``),
    ``T`` (``e = T x``; identity for ``u = K x``), ``K_x = K T`` (the gain in the plant's
    coordinates), ``alpha``, and the certified system ``A_cl, B_w, C_z, D_zw`` with its
    ``loop`` name.
    """
    out: dict[str, np.ndarray] = {
        "A": np.asarray(plant.A, dtype=float),
        "B": np.asarray(plant.B, dtype=float),
        "C": np.asarray(plant.C, dtype=float),
        "D": np.zeros((1, 1)),
        "surge": np.array(float(plant.surge)),
        "point": np.asarray(plant.point, dtype=float),
        "vehicle": np.array(vehicle),
    }
    if result is not None:
        K = np.asarray(result.K, dtype=float)
        T = np.eye(K.shape[1]) if result.T is None else np.asarray(result.T, dtype=float)
        system = result.certificate.system
        out.update(
            K=K,
            T=T,
            K_x=K @ T,
            alpha=np.array(float(result.alpha)),
            A_cl=np.asarray(system.A_cl, dtype=float),
            B_w=np.asarray(system.B_w, dtype=float),
            C_z=np.asarray(system.C_z, dtype=float),
            D_zw=np.asarray(system.D_zw, dtype=float),
            loop=np.array(system.loop),
        )
    return out


def write_statespace(
    path: str | os.PathLike,
    plant: LinearPlant,
    result: SynthesisResult | None = None,
    *,
    vehicle: str = "",
) -> Path:
    """Write :func:`statespace_arrays` to ``path`` (``.npz`` or ``.mat``), atomically.

    Raises
    ------
    ValueError
        The suffix is neither ``.npz`` nor ``.mat``, or the folder does not exist.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in EXPORT_SUFFIXES:
        raise ValueError(f"export file must end in .npz or .mat, got {str(path)!r}")
    if not path.parent.is_dir():
        raise ValueError(f"export folder {str(path.parent)!r} does not exist")
    arrays = statespace_arrays(plant, result, vehicle=vehicle)

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            if suffix == ".npz":
                np.savez(f, **arrays)
            else:
                from scipy.io import savemat

                savemat(f, arrays, oned_as="column")

    return _io.atomic_write(path, write)
