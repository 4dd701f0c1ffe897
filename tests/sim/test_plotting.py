"""Plotting helpers: the min/max envelope keeps every extreme (truth: the raw samples)."""

from __future__ import annotations

import types

import numpy as np
import pytest

from auvcas.sim.plotting import envelope, plot_comparison


def test_envelope_keeps_extremes_of_every_bucket():
    t = np.arange(60_001) * 0.01
    y = np.sin(t)
    y[20_000] = 5.0  # a one-sample spike, like the stern angle at a depth step
    tt, yy = envelope(t, y, max_points=4000)
    assert tt.size <= 4000 + 1  # at most two points per bucket (+ an uneven tail)
    assert np.all(np.diff(tt) >= 0)
    assert yy.max() == y.max() and yy.min() == y.min()
    # Every drawn point is a real sample (no interpolation).
    idx = np.rint(tt / 0.01).astype(int)
    np.testing.assert_array_equal(yy, y[idx])
    # Bucket-wise: the extremes of each stretch of ceil(n / 2000) samples are drawn.
    size = -(-t.size // 2000)
    for k in (0, 666, t.size // size - 1):
        seg = y[k * size : (k + 1) * size]
        assert seg.max() in yy and seg.min() in yy


def test_short_lines_are_untouched():
    t = np.linspace(0, 1, 50)
    tt, yy = envelope(t, t**2)
    assert tt is not None and np.array_equal(tt, t) and np.array_equal(yy, t**2)


def test_plot_comparison_labels_and_reference():
    t = np.linspace(0, 10, 101)
    x = np.zeros((101, 4))
    x[:, 3] = 2 * (1 - np.exp(-t))
    res = types.SimpleNamespace(t=t, x=x, delta=np.zeros(101), z_ref=np.full(101, 2.0))
    fig = plot_comparison({"a": res, "b": res}, title="t", stern_limit=0.4)
    depth_ax, stern_ax = fig.axes[0], fig.axes[1]
    assert depth_ax.get_ylabel() == "depth z [m]" and stern_ax.get_ylabel() == "delta [deg]"
    labels = [ln.get_label() for ln in depth_ax.get_lines()]
    assert labels == ["reference z_D", "a", "b"]
    assert depth_ax.get_lines()[0].get_linestyle() == "--"
    # Stern limit lines at +/- 0.4 rad in degrees.
    levels = sorted(ln.get_ydata()[0] for ln in stern_ax.get_lines() if ln.get_linestyle() == ":")
    assert levels == pytest.approx([-np.degrees(0.4), np.degrees(0.4)])


def test_plot_comparison_rejects_empty():
    with pytest.raises(ValueError, match="at least one mission"):
        plot_comparison({})
