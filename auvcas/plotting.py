"""Figures of closed-loop missions: the four panels of the paper's Figs. 6-11.

Every function takes an optional ``axes`` and returns the :class:`matplotlib.figure.Figure`;
nothing here calls ``plt.show()``.  Only the reporting layers import this module.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from auvcas._io import atomic_write

__all__ = [
    "MAX_PLOT_POINTS",
    "PANELS",
    "envelope",
    "plot_comparison",
    "plot_mission",
    "save_figure",
]

#: The four panels of the paper's Figs. 6-8: (title, y label, how to get the signal).
PANELS: tuple[tuple[str, str], ...] = (
    ("Depth tracking", "depth z [m]"),
    ("Stern-plane angle", "delta [deg]"),
    ("Heave velocity", "w [m/s]"),
    ("Pitch rate", "q [rad/s]"),
)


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
    return (x[:, 3], np.degrees(np.asarray(result.delta)), x[:, 0], x[:, 1])


def _axes(axes: Sequence[Any] | None, title: str):
    import matplotlib.pyplot as plt

    if axes is None:
        fig, grid = plt.subplots(2, 2, figsize=(11, 7), sharex=True, layout="constrained")
        axes = list(grid.ravel())
        fig.suptitle(title)
    else:
        axes = list(axes)
        fig = axes[0].figure
    if len(axes) != 4:
        raise ValueError(f"axes must hold 4 axes (depth, stern angle, w, q), got {len(axes)}")
    return fig, axes


def _finish(axes: Sequence[Any], stern_limit_deg: float | None) -> None:
    for ax, (title, ylabel) in zip(axes, PANELS, strict=True):
        ax.set_title(title)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    for ax in axes[2:]:
        ax.set_xlabel("time t [s]")
    axes[0].invert_yaxis()  # depth positive down: deeper is lower on the page
    if stern_limit_deg is not None:
        for sgn in (-1, 1):
            axes[1].axhline(sgn * stern_limit_deg, color="0.5", lw=0.8, ls=":")
    axes[0].legend(loc="best", fontsize="small")
    axes[1].legend(loc="best", fontsize="small")


def plot_mission(
    result: Any,
    *,
    axes: Sequence[Any] | None = None,
    title: str | None = None,
    label: str | None = None,
    stern_limit: float | None = None,
) -> Any:
    """Four panels of one mission (paper Figs. 6-8): depth vs reference, stern angle, w, q.

    Parameters
    ----------
    result : SimulationResult
        Anything with ``t``, ``x`` (N, 4: w, q, theta, z), ``delta`` [rad], ``z_ref`` [m].
    axes : sequence of 4 matplotlib axes, optional
        Where to draw; a new 2x2 figure when omitted.
    title : str, optional
        Figure title (only for a new figure).
    label : str, optional
        Legend label of the response (default ``"response"``).
    stern_limit : float, optional
        Stern-plane limit [rad]; drawn as dotted lines on the stern-angle panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    return plot_comparison(
        {label or "response": result}, axes=axes, title=title or "Mission", stern_limit=stern_limit
    )


def plot_comparison(
    results: Mapping[str, Any],
    *,
    axes: Sequence[Any] | None = None,
    title: str | None = None,
    stern_limit: float | None = None,
) -> Any:
    """Overlay several missions on the four panels (paper Figs. 9-11).

    Parameters
    ----------
    results : mapping of label -> SimulationResult
        Missions to overlay; the first one's ``z_ref`` is drawn dashed as the reference.
    axes, title, stern_limit
        As in :func:`plot_mission`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not results:
        raise ValueError("results must hold at least one mission")
    fig, axes = _axes(axes, title or "Comparison")
    first = next(iter(results.values()))
    axes[0].plot(*envelope(first.t, first.z_ref), "k--", lw=1.2, label="reference z_D")
    for label, res in results.items():
        for ax, sig in zip(axes, _signals(res), strict=True):
            ax.plot(*envelope(res.t, sig), lw=1.1, label=label)
    _finish(axes, None if stern_limit is None else float(np.degrees(stern_limit)))
    return fig


def save_figure(fig: Any, path: str | Path, *, dpi: int = 110, close: bool = False) -> Path:
    """Save a matplotlib figure as PNG atomically (:func:`auvcas._io.atomic_write`).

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
