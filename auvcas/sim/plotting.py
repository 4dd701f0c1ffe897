"""Figures of closed-loop missions: the four panels of the paper's Figs. 6-11.

Every function takes an optional ``axes`` and returns the :class:`matplotlib.figure.Figure`;
nothing here calls ``plt.show()``.  Only the reporting layers import this module.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from auvcas.core._io import atomic_write
from auvcas.design.schedule import interpolate_gain

__all__ = [
    "MAX_PLOT_POINTS",
    "COLOURS",
    "PANELS",
    "colour_of",
    "plot_side_by_side",
    "envelope",
    "plot_comparison",
    "plot_schedule",
    "save_figure",
]

#: The panels of a mission figure: the four of the paper's Figs. 6-8, then the pitch with
#: its guidance command theta_D (dashed) and the surge speed U(t).
PANELS: tuple[tuple[str, str], ...] = (
    ("Depth tracking", "depth z [m]"),
    ("Stern-plane angle", "delta [deg]"),
    ("Heave velocity", "w [m/s]"),
    ("Pitch rate", "q [rad/s]"),
    ("Pitch and its command theta_D (dashed)", "theta [deg]"),
    ("Surge speed", "U [m/s]"),
)

#: One colour per kind of run, the same in every figure: ours is always blue.
COLOURS: dict[str, str] = {
    "ours": "C0",
    "paper": "C1",
    "foftsmc": "C2",
    "pid": "C3",
    "sign flipped": "C4",
    "feasibility": "C5",
    "as printed": "C6",
}


def colour_of(label: str, index: int) -> str:
    """The colour of a run by its label (:data:`COLOURS`), else the ``index``-th default."""
    low = label.lower()
    for key in ("sign flipped", "feasibility", "as printed", "ours", "paper", "foftsmc", "pid"):
        if key in low:
            return COLOURS[key]
    return f"C{7 + index % 3}"


#: Lines with more samples than this are drawn from a min/max envelope (see :func:`envelope`).
MAX_PLOT_POINTS = 4000


def envelope(t: np.ndarray, y: np.ndarray, max_points: int = MAX_PLOT_POINTS):
    """Down-sample a densely sampled line for drawing, keeping its extremes.

    The samples are split into ``max_points // 2`` consecutive buckets; each contributes
    its minimum and its maximum, in time order.  Peaks (e.g. the stern-plane spikes at
    each depth step) therefore survive, while a 600-s mission at dt = 0.01 s draws 15x
    faster.  Lines with at most ``max_points`` samples are returned unchanged.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Times [s] and values of the drawn points.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    n = t.size
    if n <= max_points:
        return t, y
    size = -(-n // (max_points // 2))  # samples per bucket (ceil), so at most max_points drawn
    full = n // size * size
    blocks = y[:full].reshape(-1, size)
    start = np.arange(0, full, size)
    lo, hi = start + blocks.argmin(axis=1), start + blocks.argmax(axis=1)
    idx = np.sort(np.concatenate([lo, hi, np.arange(full, n)]))
    return t[idx], y[idx]


def _signals(result: Any) -> tuple[np.ndarray, ...]:
    x = np.asarray(result.x)
    U = getattr(result, "U", None)
    U = np.full(x.shape[0], np.nan) if U is None else np.asarray(U)
    return (
        x[:, 3], np.degrees(np.asarray(result.delta)), x[:, 0], x[:, 1], np.degrees(x[:, 2]), U
    )  # fmt: skip


def _axes(axes: Sequence[Any] | None, title: str):
    import matplotlib.pyplot as plt

    if axes is None:
        fig, grid = plt.subplots(3, 2, figsize=(11, 9.5), sharex=True, layout="constrained")
        axes = list(grid.ravel())
        fig.suptitle(title)
    else:
        axes = list(axes)
        fig = axes[0].figure
    if len(axes) != len(PANELS):
        raise ValueError(
            f"axes must hold {len(PANELS)} axes (depth, stern angle, w, q, theta, U), "
            f"got {len(axes)}"
        )
    return fig, axes


def _finish(axes: Sequence[Any], stern_limit_deg: float | None) -> None:
    for ax, (title, ylabel) in zip(axes, PANELS, strict=True):
        ax.set_title(title)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    for ax in axes[-2:]:
        ax.set_xlabel("time t [s]")
    axes[0].invert_yaxis()  # depth positive down: deeper is lower on the page
    if stern_limit_deg is not None:
        for sgn in (-1, 1):
            axes[1].axhline(sgn * stern_limit_deg, color="0.5", lw=0.8, ls=":")
    axes[0].legend(loc="best", fontsize="small")
    axes[1].legend(loc="best", fontsize="small")


def plot_comparison(
    results: Mapping[str, Any],
    *,
    axes: Sequence[Any] | None = None,
    title: str | None = None,
    stern_limit: float | None = None,
) -> Any:
    """Overlay several missions on the panels of :data:`PANELS` (paper Figs. 9-11, plus the
    pitch with theta_D and the surge speed).

    Parameters
    ----------
    results : mapping of label -> SimulationResult
        Missions to overlay; the first one's ``z_ref`` is drawn dashed as the reference.
    axes, title, stern_limit
        Where to draw (6 axes; a new 3x2 figure when omitted), figure title, stern-plane
        limit [rad] drawn dotted on the stern-angle panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not results:
        raise ValueError("results must hold at least one mission")
    fig, axes = _axes(axes, title or "Comparison")
    first = next(iter(results.values()))
    axes[0].plot(*envelope(first.t, first.z_ref), "k--", lw=1.2, label="reference z_D")
    for i, (label, res) in enumerate(results.items()):
        colour = colour_of(label, i)
        for ax, sig in zip(axes, _signals(res), strict=True):
            ax.plot(*envelope(res.t, sig), lw=1.1, label=label, color=colour)
        theta_d = getattr(res, "theta_d", None)
        if theta_d is not None:
            axes[4].plot(*envelope(res.t, np.degrees(theta_d)), lw=0.9, ls="--", color=colour)
    _finish(axes, None if stern_limit is None else float(np.degrees(stern_limit)))
    return fig


def save_figure(fig: Any, path: str | Path, *, dpi: int = 110, close: bool = False) -> Path:
    """Save a matplotlib figure as PNG atomically (:func:`auvcas.core._io.atomic_write`).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : path-like
        Destination file; its folder must exist.
    dpi : int
        Resolution [dots per inch].
    close : bool
        Close the figure afterwards (batch reports; notebooks keep theirs open).

    Returns
    -------
    pathlib.Path
        The written file.
    """
    out = atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=dpi))
    if close:
        import matplotlib.pyplot as plt

        plt.close(fig)
    return out


# --------------------------------------------------------------------------- plots


def _failed_marks(ax: Any, sweep: Any) -> None:
    bad = sweep.surges[~sweep.ok]
    for i, U in enumerate(bad):
        ax.axvline(U, color="r", ls=":", lw=1.0, label="design failed" if i == 0 else None)


def plot_plant_vs_surge(sweep: Any) -> Any:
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


def plot_design_vs_surge(sweep: Any) -> Any:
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
    """Bode plot of several certified systems, from each input ``omega_i`` to ``theta``.

    Magnitude [dB] and phase [deg] per input channel; the phase is unwrapped along the
    frequency axis (no jumps of 360 deg) and starts in (-180, 180] at the lowest frequency.

    Parameters
    ----------
    systems : mapping of label -> control.StateSpace
        Systems with the same number of inputs; the first output is plotted.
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
    n_in = max(next(iter(systems.values())).ninputs, 1)
    fig, axes = plt.subplots(2, n_in, figsize=(4 * n_in + 2, 6.5), sharex=True,
                             layout="constrained", squeeze=False)  # fmt: skip
    for k, (label, sys_) in enumerate(systems.items()):
        resp = control.frequency_response(sys_, w)
        H = np.asarray(resp.complex).reshape(sys_.noutputs, sys_.ninputs, w.size)
        for j in range(n_in):
            h = H[0, j]
            phase = np.unwrap(np.angle(h))
            phase -= 2 * np.pi * np.round(phase[0] / (2 * np.pi))  # start in (-pi, pi]
            axes[0][j].semilogx(w, 20 * np.log10(np.abs(h)), color=f"C{k}", label=label)
            axes[1][j].semilogx(w, np.degrees(phase), color=f"C{k}")
    for j in range(n_in):
        axes[0][j].set_title(f"omega{j + 1} -> theta")
        axes[0][j].set_ylabel("magnitude [dB]")
        axes[1][j].set_ylabel("phase [deg]")
        axes[1][j].set_xlabel("frequency [rad/s]")
        for ax in (axes[0][j], axes[1][j]):
            ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize="small")
    fig.suptitle("Certified closed loops, omega -> theta")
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


def plot_schedule(schedule: Any) -> Any:
    """Gains, alpha and closed-loop poles of a gain schedule against the surge speed U.

    Parameters
    ----------
    schedule : auvcas.design.schedule.GainSchedule

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True, layout="constrained")
    g = schedule.grid
    fine = np.linspace(g[0], g[-1], max(200, 10 * g.size))
    Kf = interpolate_gain(g, schedule.K, fine).reshape(fine.size, 3)
    for j, name in enumerate(("k_w [rad s/m]", "k_q [rad s/rad]", "k_theta [rad/rad]")):
        (line,) = axes[0].plot(fine, Kf[:, j], lw=1.0, label=name)
        axes[0].plot(g, schedule.K[:, j], "o", ms=3, color=line.get_color())
    axes[0].set_ylabel("gain K(U)")
    axes[1].plot(g, schedule.alpha, "o-", ms=3, lw=1.0, label="alpha at the grid points")
    axes[1].axhline(schedule.bound, color="k", ls="--", lw=0.8, label="stated bound")
    dc = schedule.dense_check
    if dc is not None and dc.surges.size == dc.norms.size and dc.surges.size > 2:
        axes[1].plot(dc.surges, dc.norms, lw=0.8, label="H-inf norm, interpolated gain")
    axes[1].set_ylabel("H-inf bound alpha [-]")
    for c in schedule.certificates:
        axes[2].plot([c.surge] * c.eigenvalues.size, c.eigenvalues.real, "k.", ms=3)
    if dc is not None and dc.surges.size == dc.max_real.size and dc.surges.size > 2:
        axes[2].plot(dc.surges, dc.max_real, lw=0.8, label="max Re, interpolated gain")
        axes[2].axhline(-dc.margin, color="r", ls=":", lw=0.8, label="stated margin")
    axes[2].set_ylabel("Re(closed-loop poles) [1/s]")
    axes[2].set_xlabel("surge speed U [m/s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", loc="best")
    fig.suptitle(f"{schedule.method} gain schedule, scenario {schedule.scenario}")
    return fig


def plot_side_by_side(
    results: Mapping[str, Any], *, title: str | None = None, stern_limit: float | None = None
) -> Any:
    """One column per mission (depth with its reference, stern angle), so that runs whose
    limit cycles would hide each other in one panel are each visible.

    Parameters
    ----------
    results : mapping of label -> SimulationResult
    title : str, optional
    stern_limit : float, optional
        Stern-plane limit [rad], drawn dotted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    if not results:
        raise ValueError("results must hold at least one mission")
    n = len(results)
    fig, axes = plt.subplots(2, n, figsize=(4.2 * n, 6), sharex=True, layout="constrained",
                             squeeze=False)  # fmt: skip
    for j, (label, res) in enumerate(results.items()):
        top, bottom = axes[0][j], axes[1][j]
        top.plot(*envelope(res.t, res.z_ref), "k--", lw=1.0, label="reference z_D")
        top.plot(*envelope(res.t, res.x[:, 3]), lw=1.0, color=colour_of("as printed", j))
        top.set_title(label)
        top.set_ylabel("depth z [m]")
        top.invert_yaxis()
        bottom.plot(
            *envelope(res.t, np.degrees(res.delta)), lw=0.8, color=colour_of("as printed", j)
        )
        bottom.set_ylabel("delta [deg]")
        bottom.set_xlabel("time t [s]")
        if stern_limit is not None:
            for sgn in (-1, 1):
                bottom.axhline(sgn * np.degrees(stern_limit), color="0.5", lw=0.8, ls=":")
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    return fig
