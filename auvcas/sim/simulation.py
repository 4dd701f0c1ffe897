"""Closed-loop simulation of a scenario with a controller: :func:`simulate`.

:func:`simulate` prepares a run (:func:`~auvcas.sim.closed_loop.prepare_run`: the closed
loop of the scenario's disturbance, uncertainty and controller, the time grid and the
speed samples), integrates it on one of three agreeing backends
(:mod:`auvcas.sim.backends`: ``"c"`` generated C, ``"rk4"`` the CasADi RK4 step,
``"cvodes"`` the reference) and returns one :class:`SimulationResult`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from auvcas.control.base import Controller
from auvcas.core._io import atomic_write_text
from auvcas.core.names import DEFAULT_DT
from auvcas.model.actuator import Actuator
from auvcas.model.dynamics import STATE_LABELS
from auvcas.model.speed import SpeedProfile
from auvcas.sim.backends import DEFAULT_BACKEND, Backend
from auvcas.sim.backends import backend as backend_named
from auvcas.sim.closed_loop import prepare_run
from auvcas.sim.scenarios import Scenario

__all__ = ["SimulationResult", "simulate"]


@dataclass(frozen=True)
class SimulationResult:
    """One closed-loop run.

    Attributes
    ----------
    t : numpy.ndarray, shape (N+1,)
        Sample times [s] (read-only: shared by the runs on one grid, see :func:`time_grid`).
    x : numpy.ndarray, shape (N+1, 4)
        Plant state ``(w [m/s], q [rad/s], theta [rad], z [m])``.
    delta : numpy.ndarray, shape (N+1,)
        Saturated stern-plane angle [rad], the law's output at ``(t_k, x_k)``.
    z_ref : numpy.ndarray, shape (N+1,)
        Depth command [m] (read-only for the fixed-step backends, like ``t``).
    theta_d : numpy.ndarray, shape (N+1,)
        Desired pitch theta_D of the guidance [rad] (Eq. 15).
    U : numpy.ndarray, shape (N+1,)
        Surge speed U(t) [m/s] at each sample.
    xc : numpy.ndarray, shape (N+1, n)
        Controller states (n = 0 for the H-inf controller).
    backend : str
        Backend actually used ("c", "rk4" or "cvodes").
    scenario : Scenario
    controller : str
        Controller name.
    gain : numpy.ndarray or None
        The H-inf gain K (None for other controllers).
    dt : float
        Step (fixed-step backends) or output sampling interval (cvodes) [s].
    labels : tuple of str
        Labels with units of ``t, w, q, theta, z, delta, z_ref, theta_d, U``.
    delta_cmd : numpy.ndarray or None
        The law's stern command [rad] when an actuator is in the loop (then ``delta`` is
        the fin angle); None for the ideal stern plane.
    """

    t: np.ndarray
    x: np.ndarray
    delta: np.ndarray
    z_ref: np.ndarray
    theta_d: np.ndarray
    U: np.ndarray
    xc: np.ndarray
    backend: str
    scenario: Scenario
    controller: str
    gain: np.ndarray | None
    dt: float
    labels: tuple[str, ...] = field(
        default=(
            "t [s]", *STATE_LABELS, "delta [rad]", "z_ref [m]", "theta_d [rad]", "U [m/s]"
        )
    )  # fmt: skip
    delta_cmd: np.ndarray | None = None

    @property
    def w(self) -> np.ndarray:
        """Heave velocity w [m/s]."""
        return self.x[:, 0]

    @property
    def q(self) -> np.ndarray:
        """Pitch rate q [rad/s]."""
        return self.x[:, 1]

    @property
    def theta(self) -> np.ndarray:
        """Pitch angle theta [rad]."""
        return self.x[:, 2]

    @property
    def z(self) -> np.ndarray:
        """Depth z [m, positive down]."""
        return self.x[:, 3]

    def to_csv(self, path: str | Path) -> Path:
        """Write ``t,w,q,theta,z,delta,z_ref,theta_d,U`` (SI units, header line) atomically."""
        data = np.column_stack([self.t, self.x, self.delta, self.z_ref, self.theta_d, self.U])
        lines = ["t,w,q,theta,z,delta,z_ref,theta_d,U"]
        lines += [",".join(f"{v:.17g}" for v in row) for row in data]
        return atomic_write_text(path, "\n".join(lines) + "\n")


def simulate(
    scenario: Scenario,
    controller: Controller | None = None,
    backend: str | Backend = DEFAULT_BACKEND,
    dt: float = DEFAULT_DT,
    duration: float | None = None,
    speed: SpeedProfile | None = None,
    actuator: Actuator | None = None,
) -> SimulationResult:
    """Simulate the closed loop of a scenario.

    Parameters
    ----------
    scenario : Scenario
        The run (:func:`auvcas.scenario`).
    controller : Controller, optional
        Default: :func:`~auvcas.sim.closed_loop.scenario_controller`, H-inf with the
        scenario's gain (the LMI layer's when the scenario has none).
    backend : {"c", "rk4", "cvodes"}
        ``"c"``: generated C (falls back to ``"rk4"`` with a warning when no compiler is
        found or the library cannot be built); ``"rk4"``: CasADi RK4 step, ``mapaccum``;
        ``"cvodes"``: CVODES, rtol 1e-10, one integration per depth-command segment and
        speed-profile piece, sampled every ``dt``.
    dt : float
        Step (output interval for cvodes) [s], ``0 < dt <= duration``.
    duration : float, optional
        Mission length [s], > 0; default ``scenario.duration``.
    speed : SpeedProfile, optional
        Surge speed ``U(t)``; default ``scenario.profile`` (constant ``scenario.surge``
        unless the scenario has a profile).  The gain stays the scenario's.
    actuator : Actuator, optional
        Stern-plane servo and fault (:mod:`auvcas.model.actuator`); then ``delta`` of the result
        is the fin angle state and ``delta_cmd`` the law's command.  Default: the ideal
        (instantaneous) stern plane, exactly as without this argument.  For the sampled
        loop, sensors and scenarios see :func:`auvcas.sim.sampled.simulate_realistic`.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        Bad ``dt``, ``duration`` (or more than
        :data:`~auvcas.sim.closed_loop.MAX_STEPS` steps), backend or scenario.
    auvcas.SimulationError
        The run diverged (the message gives the time) or the integrator failed.

    Examples
    --------
    >>> import auvcas
    >>> sc = auvcas.scenario("perturbed", gain=auvcas.core.paper.paper_gain("perturbed"))
    >>> res = auvcas.simulate(sc, backend="rk4", duration=1.0)
    >>> res.x.shape
    (101, 4)
    """
    be = backend_named(backend)
    run = prepare_run(scenario, controller, dt=dt, duration=duration, speed=speed,
                      actuator=actuator)  # fmt: skip
    cl, grid = run.loop, run.grid
    traj = be.mission(run)
    X, delta = traj.X, traj.delta
    gain = getattr(cl.controller, "K", None)
    delta_cmd = None
    if actuator is not None:  # the fin angle is the last state; the law's output is the command
        delta_cmd, delta, X = delta, X[:, -1].copy(), X[:, :-1]
    # without controller states X is x: no copy (a 600-s copy is ~2 MB of fresh pages)
    x, xc = (X, X[:, 4:]) if X.shape[1] == 4 else (X[:, :4].copy(), X[:, 4:].copy())
    return SimulationResult(
        t=grid.t,
        x=x,
        delta=delta,
        z_ref=traj.z_ref,
        theta_d=traj.theta_d,
        U=traj.U,
        xc=xc,
        backend=traj.backend,
        scenario=run.scenario,
        controller=cl.controller.name,
        gain=None if gain is None else np.asarray(gain, dtype=float),
        dt=run.dt,
        delta_cmd=delta_cmd,
    )
