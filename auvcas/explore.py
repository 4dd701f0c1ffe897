"""Exploration helpers behind the notebooks and ``scripts/``: surge sweeps, backend comparison.

The notebooks in ``notebooks/`` and the scripts in ``scripts/`` hold no logic of their own;
everything they compute is here.  :func:`surge_sweep` linearises the plant (Eq. 12) at a
list of surge speeds and designs the scenario's H-infinity gain at each (Theorems 3-4 via
:func:`auvcas.design.design`), returning failed designs as data (a row with ``status`` and
``error``) instead of raising, so that what breaks as ``U -> 0`` (``B`` scales with ``U^2``:
the stern plane loses authority and the default gain bound cannot meet the decay rate) is
shown rather than hidden.  :meth:`SpeedDesign.closed_loop` gives the loop the controller
closes as a ``control.StateSpace`` for Bode plots, and :func:`frequency_peak` evaluates its
largest singular value on a frequency grid through python-control, a check of the certified
alpha that is independent of both the LMI solver and the Hamiltonian norm of the
certificate.  :func:`compare_backends` runs one mission on every simulation backend and
reports the largest differences and wall-clock times; :func:`build_standalone_mission`
writes, builds (``make``) and runs the C project of ``auvcas codegen`` and compares its
final state with the Python RK4 backend.  Plot functions return figures and never call
``plt.show()``.
"""

from __future__ import annotations

import shutil
import statistics
import subprocess
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvcas._validate import finite_float, positive_float
from auvcas.errors import CodegenError, SynthesisError
from auvcas.model import DivingPlaneModel, LinearizationMethod, LinearPlant
from auvcas.plotting import save_figure
from auvcas.vehicle import Vehicle, paper_vehicle

__all__ = [
    "BackendComparison",
    "BackendRun",
    "FrequencyPeak",
    "SpeedDesign",
    "StandaloneMission",
    "SurgeSweep",
    "build_standalone_mission",
    "compare_backends",
    "frequency_peak",
    "plot_bode",
    "plot_depth_stern_pitch",
    "plot_design_vs_surge",
    "plot_plant_vs_surge",
    "save_figure",
    "surge_sweep",
]


# --------------------------------------------------------------------------- surge sweep


@dataclass(frozen=True)
class SpeedDesign:
    """Linearisation and H-infinity design at one surge speed (one row of a sweep).

    Attributes
    ----------
    surge : float
        Surge speed U [m/s].
    plant : LinearPlant
        Design plant (A, B, C) at ``surge`` (Eq. 12).
    open_loop_eigenvalues : numpy.ndarray, shape (3,)
        Eigenvalues of A [1/s].
    Di, Do : numpy.ndarray
        Disturbance matrices of the design (``D_i = B``, ``D_o = 0`` for "nominal").
    status : str
        ``"optimal"`` for a certified gain; otherwise the solver status named by the
        :class:`~auvcas.errors.SynthesisError` (e.g. ``"infeasible"``, ``"solver_error"``)
        or ``"certificate_failed"``.
    error : str or None
        The SynthesisError message (None when the design succeeded).
    result : SynthesisResult or None
        The certified design (None when it failed).
    """

    surge: float
    plant: LinearPlant
    open_loop_eigenvalues: np.ndarray
    Di: np.ndarray
    Do: np.ndarray
    status: str
    error: str | None
    result: Any = None

    @property
    def ok(self) -> bool:
        """True when a certified gain was found."""
        return self.result is not None

    @property
    def K(self) -> np.ndarray | None:
        """Gain of ``u = K e``, shape (3,) [rad per state unit] (None if the design failed)."""
        return None if self.result is None else np.asarray(self.result.K, float).reshape(3)

    @property
    def alpha(self) -> float | None:
        """Certified bound on the closed-loop H-infinity norm (Eq. 20/22)."""
        return None if self.result is None else float(self.result.alpha)

    @property
    def beta(self) -> float | None:
        """Theorem 4's scalar beta (None for Theorem 3 or a failed design)."""
        return None if self.result is None else self.result.beta

    @property
    def certified_hinf(self) -> float | None:
        """The certificate's closed-loop H-infinity norm (Hamiltonian method)."""
        return None if self.result is None else float(self.result.certificate.closed_loop_hinf)

    @property
    def gain_norm(self) -> float | None:
        """``||K||_2``."""
        return None if self.result is None else float(np.linalg.norm(self.K))

    def transform(self) -> np.ndarray:
        """``T`` with ``e = T x`` of the design's coordinates (identity without guidance)."""
        T = None if self.result is None else self.result.T
        return np.eye(3) if T is None else np.asarray(T, dtype=float)

    def closed_loop_matrix(self) -> np.ndarray:
        """State matrix of the loop in x = (w, q, theta): ``A + B K T`` [1/s].

        Raises
        ------
        ValueError
            If the design failed (there is no gain).
        """
        if self.result is None:
            raise ValueError(f"no gain at U = {self.surge:g} m/s (status {self.status!r})")
        return self.plant.A + self.plant.B @ self.K.reshape(1, 3) @ self.transform()

    def closed_loop(self) -> Any:
        """The certified system ``omega -> z`` as a ``control.StateSpace`` (x coordinates).

        ``certificate.system``: ``(A_cl, B_w, C_z, D_zw)`` with ``A_cl = A + B K T``,
        ``C_z = [C; rho K T]`` (outputs theta and rho delta; theta alone when rho = 0); its
        H-infinity norm is the one alpha bounds.

        Raises
        ------
        ValueError
            If the design failed (there is no gain).
        """
        import control

        if self.result is None:
            raise ValueError(f"no gain at U = {self.surge:g} m/s (status {self.status!r})")
        sys_ = self.result.certificate.system
        nw = sys_.B_w.shape[1]
        outputs = ["theta"] + (["rho delta"] if sys_.C_z.shape[0] > 1 else [])
        return control.ss(
            sys_.A_cl,
            sys_.B_w,
            sys_.C_z,
            sys_.D_zw,
            inputs=[f"omega{i + 1}" for i in range(nw)],
            outputs=outputs,
            states=["w", "q", "theta"],
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (``K``, ``alpha``, ... are None for a failed design)."""
        return {
            "surge": self.surge,
            "A": self.plant.A,
            "B": self.plant.B.ravel(),
            "open_loop_eigenvalues": self.open_loop_eigenvalues,
            "status": self.status,
            "error": self.error,
            "K": self.K,
            "alpha": self.alpha,
            "beta": self.beta,
            "certified_hinf": self.certified_hinf,
            "gain_norm": self.gain_norm,
            "effort_weight": None if self.result is None else self.result.effort_weight,
            "guidance_surge": None
            if self.result is None
            else self.result.extras.get("guidance_surge"),
            "closed_loop_eigenvalues": (
                None if self.result is None else np.linalg.eigvals(self.closed_loop_matrix())
            ),
        }


@dataclass(frozen=True)
class SurgeSweep:
    """Designs of one scenario across surge speeds (:func:`surge_sweep`).

    Attributes
    ----------
    scenario : str
        ``"nominal"``, ``"perturbed"`` or ``"uncertain"``.
    rows : tuple of SpeedDesign
        One per surge speed, in the order given.
    max_gain : float
        Bound on ``||K||_2`` used by every design (the scenario default unless overridden).
    decay_rate : float
        Imposed closed-loop decay rate [1/s] (the scenario default unless overridden).
    method : str
        Linearisation method.
    """

    scenario: str
    rows: tuple[SpeedDesign, ...]
    max_gain: float
    decay_rate: float
    method: str = "jacobian"

    @property
    def surges(self) -> np.ndarray:
        """Surge speeds U [m/s], shape (n,)."""
        return np.array([r.surge for r in self.rows])

    @property
    def A(self) -> np.ndarray:
        """State matrices, shape (n, 3, 3)."""
        return np.array([r.plant.A for r in self.rows])

    @property
    def B(self) -> np.ndarray:
        """Input columns, shape (n, 3)."""
        return np.array([r.plant.B.ravel() for r in self.rows])

    @property
    def open_loop_eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A, shape (n, 3), sorted by real part."""
        return np.array([np.sort_complex(r.open_loop_eigenvalues) for r in self.rows])

    @property
    def ok(self) -> np.ndarray:
        """Boolean mask of the speeds with a certified gain, shape (n,)."""
        return np.array([r.ok for r in self.rows])

    @property
    def K(self) -> np.ndarray:
        """Gains, shape (n, 3); NaN rows where the design failed."""
        return np.array([r.K if r.ok else np.full(3, np.nan) for r in self.rows])

    @property
    def alpha(self) -> np.ndarray:
        """Certified alpha, shape (n,); NaN where the design failed."""
        return np.array([r.alpha if r.ok else np.nan for r in self.rows])

    @property
    def certified_hinf(self) -> np.ndarray:
        """Closed-loop H-infinity norms of the certificates, shape (n,); NaN where failed."""
        return np.array([r.certified_hinf if r.ok else np.nan for r in self.rows])

    def table(self) -> str:
        """Fixed-width text table: U, status, K, ||K||, alpha, certified norm, slowest pole."""
        head = (
            f"{'U [m/s]':>8} {'status':>14} {'K1':>8} {'K2':>8} {'K3':>8} {'||K||':>8} "
            f"{'alpha':>9} {'||G||inf':>9} {'max Re(eig A)':>14} {'max Re(eig Acl)':>16}"
        )
        lines = [head]
        for r in self.rows:
            ol = float(np.max(r.open_loop_eigenvalues.real))
            if r.ok:
                K = r.K
                cl = float(np.max(np.linalg.eigvals(r.closed_loop_matrix()).real))
                lines.append(
                    f"{r.surge:8.3g} {r.status:>14} {K[0]:8.3f} {K[1]:8.3f} {K[2]:8.3f} "
                    f"{r.gain_norm:8.3f} {r.alpha:9.5f} {r.certified_hinf:9.5f} {ol:14.4f} "
                    f"{cl:16.4f}"
                )
            else:
                lines.append(
                    f"{r.surge:8.3g} {r.status:>14} {'-':>8} {'-':>8} {'-':>8} {'-':>8} "
                    f"{'-':>9} {'-':>9} {ol:14.4f} {'-':>16}"
                )
        return "\n".join(lines)

    def closed_loops(self) -> dict[str, Any]:
        """``"U = ... m/s"`` -> closed loop ``control.StateSpace`` of every certified design."""
        return {f"U = {r.surge:g} m/s": r.closed_loop() for r in self.rows if r.ok}

    def certificate_table(self) -> str:
        """Per certified design: alpha >= Hamiltonian norm >= python-control frequency peak.

        Three numbers from three methods: the LMI's alpha (cvxpy/Clarabel), the
        certificate's Hamiltonian norm (:func:`auvcas.hinf_norm`) and the peak of
        ``sigma_max`` on a frequency grid (:func:`frequency_peak`, python-control).
        """
        lines = [
            f"{'U [m/s]':>8} {'alpha (LMI)':>12} {'||G|| (Ham.)':>13} {'grid peak':>11} "
            f"{'at w [rad/s]':>13} {'alpha >= ||G||':>15}"
        ]
        for r in self.rows:
            if not r.ok:
                lines.append(f"{r.surge:8.3g} {'no gain: ' + r.status:>55}")
                continue
            fp = frequency_peak(r.closed_loop())
            lines.append(
                f"{r.surge:8.3g} {r.alpha:12.6f} {r.certified_hinf:13.6f} {fp.peak:11.6f} "
                f"{fp.omega_peak:13.4g} {str(r.alpha >= r.certified_hinf):>15}"
            )
        return "\n".join(lines)

    def failure_report(self) -> str:
        """One line per failed design: U, status and the SynthesisError message."""
        bad = [f"U = {r.surge:g} m/s: {r.status}: {r.error}" for r in self.rows if not r.ok]
        return "\n".join(bad) if bad else "every design succeeded"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: options and one dict per row."""
        return {
            "scenario": self.scenario,
            "max_gain": self.max_gain,
            "decay_rate": self.decay_rate,
            "method": self.method,
            "rows": [r.to_dict() for r in self.rows],
        }


def _design_data(scenario: str, plant: LinearPlant) -> tuple[np.ndarray, np.ndarray]:
    from auvcas.disturbance import DisturbanceModel

    if scenario == "nominal":
        return np.array(plant.B), np.zeros((1, 1))
    dist = DisturbanceModel()
    return np.array(dist.Di), np.array(dist.Do)


def surge_sweep(
    surges: Sequence[float],
    scenario: str = "perturbed",
    *,
    vehicle: Vehicle | None = None,
    max_gain: float | None = None,
    decay_rate: float | None = None,
    method: LinearizationMethod = "jacobian",
) -> SurgeSweep:
    """Linearise (Eq. 12) and design the scenario's gain (Theorems 3-4) at each surge speed.

    Each design is :func:`auvcas.design.design` (guidance-error coordinates, scenario defaults
    ``max_gain = 20``, ``decay_rate = 0.1`` 1/s unless overridden) on the Jacobian at the
    origin.  A design that raises :class:`~auvcas.errors.SynthesisError` becomes a row
    with ``status`` (the error's ``.status`` field) and ``error`` (its message).

    Parameters
    ----------
    surges : sequence of float
        Surge speeds U [m/s], each finite and > 0; at least one.
    scenario : {"nominal", "perturbed", "uncertain"}
        Which LMI (SPEC section 4) designs the gain.
    vehicle : Vehicle, optional
        Default :func:`auvcas.paper_vehicle`.
    max_gain, decay_rate : float, optional
        Override the scenario defaults of :func:`auvcas.design.design`.
    method : {"jacobian", "paper"}
        Linearisation method.

    Returns
    -------
    SurgeSweep

    Raises
    ------
    ValueError
        Empty ``surges``, a speed that is not finite and > 0, an unknown scenario or bad
        options.

    Examples
    --------
    >>> from auvcas.explore import surge_sweep
    >>> sweep = surge_sweep([0.05, 2.0], "nominal")
    >>> [r.status for r in sweep.rows]
    ['infeasible', 'optimal']
    """
    from auvcas import design as policy

    if isinstance(surges, str | bytes) or len(surges) == 0:
        raise ValueError(f"surges must be a non-empty sequence of speeds, got {surges!r}")
    speeds = [positive_float("surge", U) for U in surges]
    if scenario not in policy.SCENARIOS:
        raise ValueError(f"scenario must be one of {list(policy.SCENARIOS)}, got {scenario!r}")
    defaults = policy.SCENARIO_DEFAULTS[scenario]
    mg = defaults["max_gain"] if max_gain is None else positive_float("max_gain", max_gain)
    dr = defaults["decay_rate"] if decay_rate is None else finite_float("decay_rate", decay_rate)
    model = DivingPlaneModel(paper_vehicle() if vehicle is None else vehicle)
    rows = []
    for U in speeds:
        plant = model.linearize(surge=U, method=method)
        Di, Do = _design_data(scenario, plant)
        try:
            res = policy.design(scenario, plant, max_gain=mg, decay_rate=dr)
            status, error = res.status, None
        except SynthesisError as exc:
            res, status, error = None, exc.status, str(exc)
        rows.append(
            SpeedDesign(
                surge=U,
                plant=plant,
                open_loop_eigenvalues=np.linalg.eigvals(plant.A),
                Di=Di,
                Do=Do,
                status=status,
                error=error,
                result=res,
            )
        )
    return SurgeSweep(
        scenario=scenario,
        rows=tuple(rows),
        max_gain=mg,
        decay_rate=dr,
        method=method,
    )


# --------------------------------------------------------------------------- frequency


@dataclass(frozen=True)
class FrequencyPeak:
    """Largest singular value of a system's frequency response on a grid.

    Attributes
    ----------
    peak : float
        ``max_w sigma_max(G(j w))`` on the grid: a lower bound of the H-infinity norm.
    omega_peak : float
        Frequency of the peak [rad/s].
    omega : numpy.ndarray
        The grid [rad/s].
    sigma_max : numpy.ndarray
        ``sigma_max(G(j w))`` at each grid frequency.
    """

    peak: float
    omega_peak: float
    omega: np.ndarray
    sigma_max: np.ndarray


def frequency_peak(sys: Any, omega: Any = None) -> FrequencyPeak:
    """Peak of ``sigma_max(G(j w))`` through python-control's ``frequency_response``.

    Independent of :func:`auvcas.hinf_norm` (no Hamiltonian): on a fine grid it approaches
    the H-infinity norm from below.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        A stable LTI system (any number of inputs and outputs).
    omega : array_like, optional
        Frequencies [rad/s], > 0; default 4000 log-spaced points on ``[1e-4, 1e3]`` plus 0
        handled as ``1e-8``.

    Returns
    -------
    FrequencyPeak

    Examples
    --------
    >>> import control
    >>> round(frequency_peak(control.tf([1.0], [1.0, 2.0])).peak, 6)   # 1/(s+2): 1/2 at w=0
    0.5
    """
    import control

    w = np.concatenate([[1e-8], np.logspace(-4, 3, 4000)]) if omega is None else omega
    w = np.asarray(w, dtype=float).ravel()
    if w.size == 0 or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ValueError("omega must be a non-empty array of finite frequencies > 0")
    resp = control.frequency_response(sys, w, squeeze=False)
    G = np.asarray(resp.complex)  # (outputs, inputs, frequencies)
    sig = np.linalg.svd(np.moveaxis(G, -1, 0), compute_uv=False)[:, 0]
    k = int(np.argmax(sig))
    return FrequencyPeak(peak=float(sig[k]), omega_peak=float(w[k]), omega=w, sigma_max=sig)


# --------------------------------------------------------------------------- backends


@dataclass(frozen=True)
class BackendRun:
    """Timings and result of one backend in :func:`compare_backends`.

    Attributes
    ----------
    backend : str
        Backend asked for.
    used : str
        Backend actually used (``"c"`` falls back to ``"rk4"`` without a compiler).
    first_call_s : float
        Wall-clock seconds of the first call (includes building graphs and, for ``"c"``,
        compiling or loading the library).
    times_s : tuple of float
        Wall-clock seconds of the repeated calls.
    result : SimulationResult
        The last run.
    """

    backend: str
    used: str
    first_call_s: float
    times_s: tuple[float, ...]
    result: Any

    @property
    def median_s(self) -> float:
        """Median of :attr:`times_s` [s] (the first call if there were no repeats)."""
        return statistics.median(self.times_s) if self.times_s else self.first_call_s


@dataclass(frozen=True)
class BackendComparison:
    """One mission on several backends: largest differences and timings.

    Attributes
    ----------
    scenario : str
        Scenario name.
    surge : float
        U [m/s].
    duration, dt : float
        Mission length and step / sampling interval [s].
    runs : dict of str -> BackendRun
        Per backend.
    max_abs_diff : dict of str -> float
        ``"a-b"`` -> ``max |x_a - x_b|`` over every sample and the four plant states.
    max_depth_diff : dict of str -> float
        ``"a-b"`` -> ``max |z_a - z_b|`` [m].
    max_delta_diff : dict of str -> float
        ``"a-b"`` -> ``max |delta_a - delta_b|`` [rad].
    """

    scenario: str
    surge: float
    duration: float
    dt: float
    runs: dict[str, BackendRun]
    max_abs_diff: dict[str, float] = field(default_factory=dict)
    max_depth_diff: dict[str, float] = field(default_factory=dict)
    max_delta_diff: dict[str, float] = field(default_factory=dict)

    @property
    def results(self) -> dict[str, Any]:
        """``backend -> SimulationResult`` (for :func:`plot_depth_stern_pitch`)."""
        return {name: run.result for name, run in self.runs.items()}

    def table(self) -> str:
        """Fixed-width text: timings per backend, then the pairwise differences."""
        lines = [f"{'backend':>8} {'used':>6} {'first call [s]':>15} {'median [s]':>11}"]
        for name, run in self.runs.items():
            lines.append(f"{name:>8} {run.used:>6} {run.first_call_s:15.4f} {run.median_s:11.4f}")
        lines.append(f"{'pair':>11} {'max|dx|':>10} {'max|dz| [m]':>12} {'max|ddelta|':>12}")
        for pair in self.max_abs_diff:
            lines.append(
                f"{pair:>11} {self.max_abs_diff[pair]:10.3e} {self.max_depth_diff[pair]:12.3e} "
                f"{self.max_delta_diff[pair]:12.3e}"
            )
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (no trajectories; final states per backend)."""
        return {
            "scenario": self.scenario,
            "surge": self.surge,
            "duration": self.duration,
            "dt": self.dt,
            "runs": {
                name: {
                    "used": run.used,
                    "first_call_s": run.first_call_s,
                    "times_s": list(run.times_s),
                    "median_s": run.median_s,
                    "final_state": run.result.x[-1],
                    "gain": run.result.gain,
                }
                for name, run in self.runs.items()
            },
            "max_abs_diff": self.max_abs_diff,
            "max_depth_diff": self.max_depth_diff,
            "max_delta_diff": self.max_delta_diff,
        }


def compare_backends(
    scenario: Any,
    *,
    backends: Sequence[str] = ("c", "rk4", "cvodes"),
    dt: float = 0.01,
    duration: float | None = None,
    repeats: int = 3,
) -> BackendComparison:
    """Run one mission on each backend, time it, and report the largest differences.

    Parameters
    ----------
    scenario : Scenario
        The mission (:func:`auvcas.scenario`); its gain is resolved once, before timing.
    backends : sequence of str
        Backends of :func:`auvcas.simulate` (default all three), at least one, no repeats.
    dt : float
        Step / sampling interval [s].
    duration : float, optional
        Mission length [s]; default ``scenario.duration``.
    repeats : int
        Timed calls after the first one (>= 0); the median is reported.

    Returns
    -------
    BackendComparison
        Differences for every pair of backends (keys ``"a-b"`` in the order given).

    Raises
    ------
    ValueError
        Bad backend list, ``repeats``, ``dt`` or ``duration``.
    auvcas.SimulationError
        A run diverged.
    """
    from auvcas.scenarios import Scenario
    from auvcas.simulate import BACKENDS, simulate

    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario must be an auvcas.Scenario, got {type(scenario).__name__}")
    names = list(backends)
    if not names or len(set(names)) != len(names) or any(b not in BACKENDS for b in names):
        raise ValueError(f"backends must be distinct names from {list(BACKENDS)}, got {backends!r}")
    if not isinstance(repeats, int) or repeats < 0:
        raise ValueError(f"repeats must be an integer >= 0, got {repeats!r}")
    dur = scenario.duration if duration is None else positive_float("duration", duration)
    _ = scenario.K  # resolve (and cache) the LMI gain outside the timed calls
    runs: dict[str, BackendRun] = {}
    for name in names:
        t0 = time.perf_counter()
        res = simulate(scenario, backend=name, dt=dt, duration=dur)
        first = time.perf_counter() - t0
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            res = simulate(scenario, backend=name, dt=dt, duration=dur)
            times.append(time.perf_counter() - t0)
        runs[name] = BackendRun(name, res.backend, first, tuple(times), res)
    dx, dz, dd = {}, {}, {}
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            ra, rb = runs[a].result, runs[b].result
            key = f"{a}-{b}"
            dx[key] = float(np.max(np.abs(ra.x - rb.x)))
            dz[key] = float(np.max(np.abs(ra.z - rb.z)))
            dd[key] = float(np.max(np.abs(ra.delta - rb.delta)))
    return BackendComparison(
        scenario=scenario.name,
        surge=scenario.surge,
        duration=dur,
        dt=float(dt),
        runs=runs,
        max_abs_diff=dx,
        max_depth_diff=dz,
        max_delta_diff=dd,
    )


# --------------------------------------------------------------------------- standalone C


@dataclass(frozen=True)
class StandaloneMission:
    """The ``auvcas codegen`` project, built with ``make`` and run.

    Attributes
    ----------
    folder : pathlib.Path
        Project folder.
    files : tuple of str
        Files :func:`auvcas.codegen.write_mission_project` wrote.
    stdout : str
        What ``mission`` printed.
    final_state_c : numpy.ndarray, shape (4,)
        Its last line, ``w q theta z`` (m/s, rad/s, rad, m).
    final_state_python : numpy.ndarray, shape (4,)
        Final state of ``auvcas.simulate(scenario, backend="rk4", dt=dt)``.
    max_abs_diff : float
        ``max |final_state_c - final_state_python|``.
    """

    folder: Path
    files: tuple[str, ...]
    stdout: str
    final_state_c: np.ndarray
    final_state_python: np.ndarray
    max_abs_diff: float

    def summary(self) -> str:
        """Files written, the program's output and the comparison with Python RK4."""
        return "\n".join(
            [
                f"{len(self.files)} files in {self.folder}: {', '.join(self.files)}",
                "mission printed:",
                *("  " + line for line in self.stdout.strip().splitlines()),
                f"final state, C program:  {np.array2string(self.final_state_c, precision=12)}",
                f"final state, Python rk4: "
                f"{np.array2string(self.final_state_python, precision=12)}",
                f"max |difference|: {self.max_abs_diff:.3e}",
            ]
        )


def build_standalone_mission(
    out: str | Path, scenario: Any = None, *, dt: float = 0.01, write: bool = True
) -> StandaloneMission:
    """Write the C mission project (``auvcas codegen``), ``make`` it, run it, compare.

    Parameters
    ----------
    out : path-like
        Project folder (created).
    scenario : Scenario, optional
        Default: the nominal scenario (what ``auvcas codegen`` writes).  Also the mission
        the Python RK4 reference runs.
    dt : float
        RK4 step [s] (must be the project's step when ``write=False``).
    write : bool
        True: write the project first (:func:`auvcas.codegen.write_mission_project`).
        False: build the project already in ``out`` (e.g. written by ``auvcas codegen
        --out``).

    Returns
    -------
    StandaloneMission

    Raises
    ------
    auvcas.CodegenError
        No ``make``, the build failed, or the program failed / printed no state.
    """
    from auvcas.codegen import write_mission_project
    from auvcas.scenarios import scenario as make_scenario
    from auvcas.simulate import simulate

    sc = make_scenario("nominal") if scenario is None else scenario
    make = shutil.which("make")
    if make is None:
        raise CodegenError("'make' not found: cannot build the standalone mission")
    dt = positive_float("dt", dt)
    folder = Path(out)
    if write:
        files = write_mission_project(folder, sc, dt=dt).files
    elif not (folder / "Makefile").is_file():
        raise CodegenError(f"no Makefile in {folder}: write the project first (auvcas codegen)")
    else:
        files = tuple(sorted(p.name for p in folder.iterdir() if p.is_file()))
    build = subprocess.run([make, "-C", str(folder)], capture_output=True, text=True)
    if build.returncode != 0:
        raise CodegenError(f"make failed ({build.returncode}): {build.stderr.strip()[-500:]}")
    run = subprocess.run([str(folder / "mission")], capture_output=True, text=True)
    lines = run.stdout.strip().splitlines()
    if run.returncode != 0 or not lines:
        raise CodegenError(f"mission failed ({run.returncode}): {run.stderr.strip()[-500:]}")
    try:
        final_c = np.array([float(v) for v in lines[-1].split()])
    except ValueError:
        raise CodegenError(f"mission printed no final state: {lines[-1]!r}") from None
    if final_c.shape != (4,):
        raise CodegenError(f"mission printed {final_c.size} numbers, expected 4")
    final_py = simulate(sc, backend="rk4", dt=dt).x[-1].copy()
    return StandaloneMission(
        folder=folder,
        files=files,
        stdout=run.stdout,
        final_state_c=final_c,
        final_state_python=final_py,
        max_abs_diff=float(np.max(np.abs(final_c - final_py))),
    )


# --------------------------------------------------------------------------- plots


def _failed_marks(ax: Any, sweep: SurgeSweep) -> None:
    bad = sweep.surges[~sweep.ok]
    for i, U in enumerate(bad):
        ax.axvline(U, color="r", ls=":", lw=1.0, label="design failed" if i == 0 else None)


def plot_plant_vs_surge(sweep: SurgeSweep) -> Any:
    """How the design plant changes with U: entries of A and B, ``B / U^2``, eigenvalues of A.

    Four panels: the six U-dependent entries of A (``A11, A12, A21, A22`` grow like U;
    ``A13, A23`` are gravity/buoyancy terms), the entries of B (like ``U^2``), ``B / U^2``
    (flat: the stern plane's authority is quadratic in U) and the real and imaginary parts
    of the open-loop eigenvalues.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    U = sweep.surges
    order = np.argsort(U)
    U = U[order]
    A, B, ev = sweep.A[order], sweep.B[order], sweep.open_loop_eigenvalues[order]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), layout="constrained")
    ax = axes[0, 0]
    for i, j in ((0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2)):
        ax.plot(U, A[:, i, j], "o-", label=f"A{i + 1}{j + 1}")
    ax.set_title("Entries of A")
    ax.set_ylabel("A_ij [1/s, mixed units]")
    ax = axes[0, 1]
    for i in range(2):
        ax.plot(U, B[:, i], "o-", label=f"B{i + 1}")
    ax.set_title("Entries of B (proportional to U^2)")
    ax.set_ylabel("B_i [m/s^2 per rad, 1/s^2]")
    ax = axes[1, 0]
    for i in range(2):
        ax.plot(U, B[:, i] / U**2, "o-", label=f"B{i + 1} / U^2")
    ax.set_title("B / U^2 (constant: control authority ~ U^2)")
    ax.set_ylabel("B_i / U^2 [per (m/s)^2]")
    ax = axes[1, 1]
    for k in range(ev.shape[1]):
        ax.plot(U, ev[:, k].real, "o-", label=f"Re(lambda{k + 1})")
    for k in range(ev.shape[1]):
        ax.plot(U, ev[:, k].imag, "x--", label=f"Im(lambda{k + 1})")
    ax.set_title("Open-loop eigenvalues of A")
    ax.set_ylabel("eigenvalue [1/s]")
    for a in axes.ravel():
        a.set_xlabel("surge speed U [m/s]")
        a.grid(True, alpha=0.3)
        a.legend(fontsize="small")
    fig.suptitle(f"Design plant vs surge speed ({sweep.method} linearisation)")
    return fig


def plot_design_vs_surge(sweep: SurgeSweep) -> Any:
    """Designed gains, ``||K||_2`` and certified alpha vs the independent norm, against U.

    Speeds where the design failed are marked with red dotted lines.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    order = np.argsort(sweep.surges)
    U = sweep.surges[order]
    K = sweep.K[order]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
    ax = axes[0]
    for i, name in enumerate(("K1 (w)", "K2 (q)", "K3 (theta - theta_D)")):
        ax.plot(U, K[:, i], "o-", label=name)
    ax.plot(U, np.linalg.norm(K, axis=1), "k^--", label="||K||_2")
    ax.axhline(sweep.max_gain, color="0.5", ls=":", label="max_gain")
    ax.set_title("H-infinity gains u = K e")
    ax.set_ylabel("gain [rad per state unit]")
    ax = axes[1]
    ax.semilogy(U, sweep.alpha[order], "o-", label="certified alpha (LMI)")
    ax.semilogy(U, sweep.certified_hinf[order], "x--", label="||G||_inf (Hamiltonian)")
    ax.set_title("Certified bound vs independent closed-loop norm")
    ax.set_ylabel("H-infinity norm [rad per unit omega]")
    for a in axes:
        _failed_marks(a, sweep)
        a.set_xlabel("surge speed U [m/s]")
        a.grid(True, alpha=0.3)
        a.legend(fontsize="small")
    fig.suptitle(f"{sweep.scenario} design across surge speeds")
    return fig


def plot_bode(systems: Mapping[str, Any], omega: Any = None) -> Any:
    """Bode plot (python-control ``bode_plot``) of several closed loops, one line each.

    Parameters
    ----------
    systems : mapping of label -> control.StateSpace
        Systems with the same numbers of inputs and outputs.
    omega : array_like, optional
        Frequencies [rad/s]; default 500 log-spaced points on ``[1e-3, 1e2]``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import control
    import matplotlib.pyplot as plt

    if not systems:
        raise ValueError("systems must hold at least one system")
    w = np.logspace(-3, 2, 500) if omega is None else np.asarray(omega, dtype=float)
    sys0 = next(iter(systems.values()))
    fig = plt.figure(figsize=(4 * max(sys0.ninputs, 1) + 2, 6), layout="constrained")
    responses = [control.frequency_response(s, w) for s in systems.values()]
    for resp, label in zip(responses, systems, strict=True):
        resp.sysname = label
    control.bode_plot(responses, dB=True, Hz=False, deg=True, title="Closed loop omega -> theta")
    return fig


def plot_depth_stern_pitch(results: Mapping[str, Any], *, stern_limit: float | None = None) -> Any:
    """Depth (with command), stern-plane angle and pitch (with theta_D) of missions.

    Parameters
    ----------
    results : mapping of label -> SimulationResult
        Missions to overlay (the first one's ``z_ref`` is drawn dashed).
    stern_limit : float, optional
        Stern limit [rad], drawn dotted on the stern-angle panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    if not results:
        raise ValueError("results must hold at least one mission")
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True, layout="constrained")
    first = next(iter(results.values()))
    axes[0].plot(first.t, first.z_ref, "k--", lw=1.0, label="command z_D")
    for label, r in results.items():
        axes[0].plot(r.t, r.z, lw=1.1, label=label)
        axes[1].plot(r.t, np.degrees(r.delta), lw=1.1, label=label)
        (line,) = axes[2].plot(r.t, np.degrees(r.theta), lw=1.1, label=f"{label} theta")
        axes[2].plot(r.t, np.degrees(r.theta_d), ls=":", color=line.get_color(), lw=1.0,
                     label=f"{label} theta_D")  # fmt: skip
    if stern_limit is not None:
        for sgn in (-1, 1):
            axes[1].axhline(sgn * np.degrees(stern_limit), color="0.5", ls=":", lw=0.8)
    axes[0].invert_yaxis()
    for ax, ylabel in zip(axes, ("depth z [m]", "stern angle delta [deg]", "pitch [deg]"),
                          strict=True):  # fmt: skip
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", loc="best")
    axes[-1].set_xlabel("time t [s]")
    return fig
