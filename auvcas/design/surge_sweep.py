"""Surge-speed sweeps: linearise and design at many speeds, failed designs as data.

:func:`surge_sweep` linearises the plant (Eq. 12) at a list of surge speeds and designs the
scenario's H-infinity gain at each (Theorems 3-4), returning failed designs as data (a row
with ``status`` and ``error``) instead of raising, so that what breaks as ``U -> 0`` (``B``
scales with ``U^2``: the stern plane loses authority) is shown rather than hidden.
:meth:`SpeedDesign.closed_loop` gives the loop the controller closes as a
``control.StateSpace`` for Bode plots, and :func:`frequency_peak` evaluates its largest
singular value on a frequency grid through python-control, a check of the certified alpha
that is independent of both the LMI solver and the Hamiltonian norm of the certificate.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvcas.core._deprecate import renamed_keyword
from auvcas.core._validate import positive_float
from auvcas.core.errors import SynthesisError
from auvcas.core.names import ScenarioName
from auvcas.design import policy
from auvcas.design.options import LMIOptions
from auvcas.model.disturbance import DisturbanceModel
from auvcas.model.dynamics import DivingPlaneModel, LinearizationMethod, LinearPlant
from auvcas.model.vehicle import Vehicle, paper_vehicle

__all__ = ["FrequencyPeak", "SpeedDesign", "SurgeSweep", "frequency_peak", "surge_sweep"]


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
        :class:`~auvcas.core.errors.SynthesisError` (e.g. ``"infeasible"``, ``"solver_error"``)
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
    max_gain : float or None
        Bound on ``||K||_2`` used by every design (the scenario default unless overridden).
    decay_rate : float or None
        Imposed closed-loop decay rate [1/s] (the scenario default unless overridden).
    method : str
        Linearisation method.
    options : LMIOptions or None
        All LMI options of the designs.
    """

    scenario: str
    rows: tuple[SpeedDesign, ...]
    max_gain: float | None
    decay_rate: float | None
    method: str = "jacobian"
    options: LMIOptions | None = None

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


def _design_data(case: ScenarioName | str, plant: LinearPlant) -> tuple[np.ndarray, np.ndarray]:

    if case == "nominal":
        return np.array(plant.B), np.zeros((1, 1))
    dist = DisturbanceModel()
    return np.array(dist.Di), np.array(dist.Do)


_UNSET: Any = object()  # marks a deprecated keyword that was not passed


@renamed_keyword("scenario", "case")
def surge_sweep(
    surges: Sequence[float],
    case: ScenarioName | str = "perturbed",
    *,
    vehicle: Vehicle | None = None,
    options: LMIOptions | None = None,
    method: LinearizationMethod = "jacobian",
    max_gain: Any = _UNSET,
    decay_rate: Any = _UNSET,
) -> SurgeSweep:
    """Linearise (Eq. 12) and design the scenario's gain (Theorems 3-4) at each surge speed.

    Each design is :func:`auvcas.design.policy.design` (guidance-error coordinates, the
    scenario's defaults ``LMIOptions.for_scenario(case)`` unless ``options`` is given)
    on the Jacobian at the origin.  A design that raises
    :class:`~auvcas.core.errors.SynthesisError` becomes a row with ``status`` (the error's
    ``.status`` field) and ``error`` (its message).

    Parameters
    ----------
    surges : sequence of float
        Surge speeds U [m/s], each finite and > 0; at least one.
    case : {"nominal", "perturbed", "uncertain"}
        Which LMI (docs/paper-reading.md) designs the gain.
    vehicle : Vehicle, optional
        Default :func:`auvcas.paper_vehicle`.
    options : LMIOptions, optional
        The LMI options of every design, e.g.
        ``LMIOptions.for_scenario("perturbed", max_gain=1000.0)``.
    method : {"jacobian", "paper"}
        Linearisation method.
    max_gain, decay_rate : float or None
        Deprecated (a ``DeprecationWarning``): replace the scenario defaults' fields; pass
        ``options`` instead.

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
    >>> from auvcas.design.surge_sweep import surge_sweep
    >>> sweep = surge_sweep([0.05, 2.0], "nominal")
    >>> [r.status for r in sweep.rows]
    ['infeasible', 'optimal']
    """

    if isinstance(surges, str | bytes) or len(surges) == 0:
        raise ValueError(f"surges must be a non-empty sequence of speeds, got {surges!r}")
    speeds = [positive_float("surge", U) for U in surges]
    if case not in policy.SCENARIOS:
        raise ValueError(f"scenario must be one of {list(policy.SCENARIOS)}, got {case!r}")
    opts = LMIOptions.for_scenario(case) if options is None else options
    legacy = {
        k: v for k, v in (("max_gain", max_gain), ("decay_rate", decay_rate)) if v is not _UNSET
    }
    if legacy:
        warnings.warn(
            f"surge_sweep({', '.join(f'{k}=...' for k in legacy)}) is deprecated; pass "
            "options=LMIOptions.for_scenario(case, ...) instead",
            DeprecationWarning,
            stacklevel=3,  # the caller, past the renamed_keyword wrapper
        )
        # None kept its old meaning here: the scenario default.
        opts = dataclasses.replace(opts, **{k: v for k, v in legacy.items() if v is not None})
    model = DivingPlaneModel(paper_vehicle() if vehicle is None else vehicle)
    rows = []
    for U in speeds:
        plant = model.linearize(surge=U, method=method)
        Di, Do = _design_data(case, plant)
        try:
            res = policy.design(case, plant, opts)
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
        scenario=case,
        rows=tuple(rows),
        max_gain=opts.max_gain,
        decay_rate=opts.decay_rate,
        method=method,
        options=opts,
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
