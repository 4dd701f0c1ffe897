"""The plant period of the sampled-data loop as generated C, driven through ctypes.

Between two control samples the sampled-data loop (:mod:`auvcas.sim.sampled`) holds the
command ``u`` and integrates the plant by ``m`` RK4 steps of the CasADi Function
``plant_step`` (:mod:`auvcas.sim.sampled_plant`).  Here CasADi generates C for that Function
and the hand-written loop ``auvcas/c/auvcas_period.c`` (package data) runs the ``m`` steps
of one period in C, writing into a numpy buffer handed in through :mod:`ctypes`; the
controller stays in Python (or is the compiled C controller of :mod:`auvcas.export.embedded`)
between periods.  Every number -- vehicle coefficients, signals, servo, the surge speed at
the stage times, the command -- is a runtime input, so one library per plant variant
(with or without the stern servo) serves every run.  Compilation and the cache are
:mod:`auvcas.codegen.compiler`'s.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from importlib import resources

import casadi as ca
import numpy as np

from auvcas.codegen import compiler as codegen
from auvcas.codegen.library import DOUBLE_P, LONG_P, CompiledLibrary
from auvcas.codegen.mission_lib import config_header
from auvcas.core._memo import Memo

__all__ = ["PERIOD_FILES", "PLANT_NAME", "CompiledPeriod", "compiled_period", "period_sources"]

#: Base name of the generated plant C file (``auvcas_plant.c`` / ``auvcas_plant.h``).
PLANT_NAME = "auvcas_plant"

#: Hand-written C files (package data ``auvcas/c``) compiled with the plant step.
PERIOD_FILES = ("auvcas_period.c", "auvcas_period.h", "auvcas_work.h")


def period_sources(plant_step: ca.Function, diverged_limit: float) -> dict[str, str]:
    """C files of the plant period: generated ``auvcas_plant.c/.h``, the loop, its config.

    ``plant_step`` must be named ``plant_step`` with inputs ``(Xp, t, dt, u, U[3], pp,
    trig)`` and output ``Xp_next`` (:func:`auvcas.sim.sampled_plant.plant_step_function`).
    """
    if plant_step.name() != "plant_step" or plant_step.n_in() != 7 or plant_step.n_out() != 1:
        raise ValueError(
            f"expected the Function plant_step with 7 inputs and 1 output, got {plant_step}"
        )
    files = codegen.generate([plant_step], PLANT_NAME)
    pkg = resources.files("auvcas.codegen") / "c"
    files.update({name: (pkg / name).read_text() for name in PERIOD_FILES})
    files["auvcas_config.h"] = config_header(diverged_limit)
    return files


@dataclass(frozen=True, kw_only=True)
class CompiledPeriod(CompiledLibrary):
    """A loaded plant-period library.

    Attributes
    ----------
    path : pathlib.Path
        The shared library in the cache (absolute).
    n_x, n_pp, n_trig : int
        Plant state, plant-parameter and per-step trig lengths it takes.
    """

    ENTRY = "auvcas_period"
    ARGTYPES = (
        DOUBLE_P, DOUBLE_P, ctypes.c_double, DOUBLE_P, DOUBLE_P, DOUBLE_P, ctypes.c_longlong,
        DOUBLE_P, LONG_P,
    )  # fmt: skip
    SIZES = {"n_x": "auvcas_period_nx", "n_pp": "auvcas_period_npp",
             "n_trig": "auvcas_period_ntrig"}  # fmt: skip
    OK = (0, 3)
    WHAT = "compiled plant period"

    n_x: int
    n_pp: int
    n_trig: int

    def run(
        self,
        X: np.ndarray,
        t: np.ndarray,
        dt: np.ndarray,
        u: float,
        U: np.ndarray,
        pp: np.ndarray,
        trig: np.ndarray,
    ) -> int:
        """Advance the state ``X[0]`` by ``m = dt.size`` RK4 steps with ``u`` [rad] held.

        Parameters
        ----------
        X : numpy.ndarray, shape (m+1, n_x)
            C-contiguous float64, written in place: row 0 is read, rows 1..m receive the
            states at ``t[k] + dt[k]``.
        t, dt : numpy.ndarray, shape (m,)
            Step starts and lengths [s].
        u : float
            Held stern command [rad].
        U : numpy.ndarray, shape (m, 3)
            Surge speeds [m/s] at each step's start, middle and end.
        pp : numpy.ndarray, shape (n_pp,)
            Plant parameter vector.
        trig : numpy.ndarray, shape (m, n_trig)
            Signal trig of each step (:func:`auvcas.sim.simulation.step_trig`, transposed).

        Returns
        -------
        int
            -1, or the first row of ``X`` (1..m) at which the run diverged (later rows are
            not written).

        Raises
        ------
        auvcas.CodegenError
            ``plant_step`` failed or the loop ran out of memory.
        """
        m = int(np.size(dt))
        if not (
            isinstance(X, np.ndarray) and X.dtype == np.float64 and X.flags.c_contiguous
            and X.flags.writeable and X.shape == (m + 1, self.n_x)
        ):  # fmt: skip
            raise ValueError(
                f"X must be a writable C-contiguous float64 array of shape {(m + 1, self.n_x)}"
            )
        t, dt = self._input("t", t, (m,)), self._input("dt", dt, (m,))
        U, pp = self._input("U", U, (m, 3)), self._input("pp", pp, (self.n_pp,))
        trig = self._input("trig", trig, (m, self.n_trig))
        bad = ctypes.c_longlong(-1)
        p = self._ptr
        rc = self._call(
            p(t), p(dt), ctypes.c_double(u), p(U), p(pp), p(trig), ctypes.c_longlong(m), p(X),
            ctypes.byref(bad),
        )  # fmt: skip
        return int(bad.value) if rc == 3 else -1


_PERIODS: Memo[CompiledPeriod] = Memo("compiled plant-period libraries", maxsize=8)


def compiled_period(key: tuple, plant_step: ca.Function, diverged_limit: float) -> CompiledPeriod:
    """The loaded library of a plant period (generated, compiled or taken from the cache).

    Memoised in the process per (``key``, cache folder); ``key`` names the graph by value
    (the plant variant, see :mod:`auvcas.sim.sampled_plant`).

    Raises
    ------
    auvcas.CodegenError
        If generation, compilation or loading fails.
    """

    def make() -> CompiledPeriod:
        return codegen.build_and_load(
            period_sources(plant_step, diverged_limit), CompiledPeriod.load
        )

    return _PERIODS.get((key, str(codegen.cache_dir())), make)
