"""Fractional-order operators by Oustaloup's recursive approximation (for FOFTSMC).

Oustaloup's filter replaces ``s^alpha`` inside a frequency band ``[w_b, w_h]`` rad/s by a
rational transfer function of order ``2N + 1``, a product of first-order sections
``K prod_k (s + w'_k) / (s + w_k)``.  Being a finite-order linear filter, its states can
join the closed-loop ODE, so every simulation backend -- CVODES, RK4 and generated C --
integrates the fractional operator like any other state.  :class:`OustaloupFilter` gives
the numeric zeros, poles and a real, stable state-space realisation (a cascade of the
sections), and :func:`oustaloup_zpk` / :func:`cascade_step` work on CasADi symbols too, so
that the order and band can be run parameters of a compiled controller.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvcas.core._validate import finite_float

__all__ = [
    "OustaloupFilter",
    "OustaloupZPK",
    "cascade_output",
    "cascade_step",
    "oustaloup_zpk",
]


@dataclass(frozen=True)
class OustaloupZPK:
    """Zeros, poles (as positive corner frequencies) and gain of an Oustaloup filter.

    ``G(s) = gain * prod_k (s + zeros[k]) / (s + poles[k])``, ``k = 0 .. 2N``.

    Attributes
    ----------
    zeros : list
        Zero corner frequencies ``w'_k`` [rad/s] (floats or CasADi expressions).
    poles : list
        Pole corner frequencies ``w_k`` [rad/s]; the filter poles are ``-w_k``.
    gain : float or CasADi expression
        ``K = w_h^alpha``.
    """

    zeros: list
    poles: list
    gain: Any


def oustaloup_zpk(alpha: Any, w_b: Any, w_h: Any, N: int) -> OustaloupZPK:
    """Oustaloup's recursive corner frequencies for ``s^alpha`` on ``[w_b, w_h]``.

    ``w'_k = w_b (w_h/w_b)^((k + N + (1 - alpha)/2) / (2N + 1))``,
    ``w_k = w_b (w_h/w_b)^((k + N + (1 + alpha)/2) / (2N + 1))``, ``k = -N .. N``,
    ``K = w_h^alpha`` (Oustaloup et al., IEEE TCS-I 47(1), 2000; Xue & Chen's textbook form).

    Parameters
    ----------
    alpha : float or CasADi expression
        Order; negative for a fractional integral.
    w_b, w_h : float or CasADi expression
        Lower and upper corner of the fitting band [rad/s].
    N : int
        Number of section pairs either side of the band centre (``2N + 1`` sections).

    Returns
    -------
    OustaloupZPK
        Corner frequencies and gain, in the type of the inputs (float or CasADi).
    """
    ratio = w_h / w_b
    n_sec = 2 * N + 1
    zeros = [w_b * ratio ** ((k + N + 0.5 * (1 - alpha)) / n_sec) for k in range(-N, N + 1)]
    poles = [w_b * ratio ** ((k + N + 0.5 * (1 + alpha)) / n_sec) for k in range(-N, N + 1)]
    return OustaloupZPK(zeros=zeros, poles=poles, gain=w_h**alpha)


def cascade_step(x: Sequence[Any], u: Any, zpk: OustaloupZPK) -> tuple[list, Any]:
    """State derivative and output of the cascade realisation for input ``u``.

    Section ``i`` is ``x_i' = -w_i x_i + u_i``, ``u_{i+1} = (w'_i - w_i) x_i + u_i`` (transfer
    function ``(s + w'_i)/(s + w_i)``), ``u_0 = u``; the output is ``K u_{2N+1}``.

    Parameters
    ----------
    x : sequence
        Filter state, length ``2N + 1`` (floats or CasADi scalars).
    u : float or CasADi scalar
        Filter input.
    zpk : OustaloupZPK
        From :func:`oustaloup_zpk`.

    Returns
    -------
    xdot : list
        State derivative, length ``2N + 1``.
    y : float or CasADi scalar
        Filter output ``D^alpha u`` (approximately).
    """
    xdot = []
    ui = u
    for xi, zi, pi in zip(x, zpk.zeros, zpk.poles, strict=True):
        xdot.append(-pi * xi + ui)
        ui = (zi - pi) * xi + ui
    return xdot, zpk.gain * ui


def cascade_output(x: Sequence[Any], u: Any, zpk: OustaloupZPK) -> Any:
    """Output map ``y = C x + D u`` of the cascade (linear in ``(x, u)``).

    Because the map is linear, ``cascade_output(xdot, u_dot, zpk)`` is ``dy/dt``: the time
    derivative of the filter output, i.e. ``D^(alpha + 1) u`` when the filter approximates
    ``D^alpha``.
    """
    ui = u
    for xi, zi, pi in zip(x, zpk.zeros, zpk.poles, strict=True):
        ui = (zi - pi) * xi + ui
    return zpk.gain * ui


@dataclass(frozen=True, kw_only=True)
class OustaloupFilter:
    """Oustaloup's finite-order approximation of ``s^alpha`` on a frequency band.

    Parameters
    ----------
    alpha : float
        Fractional order, finite, nonzero magnitude at most 2 (negative: fractional
        integral, e.g. ``a - 1 = -0.2`` in FOFTSMC).
    band : tuple of float
        ``(w_b, w_h)`` [rad/s], ``0 < w_b < w_h``.  Default ``(1e-3, 1e2)``: the fastest
        pole is then ~77 rad/s for N = 5, so fixed-step RK4 at dt = 0.01 s is stable
        (``|lambda| dt ~ 0.77 < 2.78``); an upper corner of 1e3 rad/s would put it at
        ~730 rad/s and make RK4 diverge (docs/paper-reading.md).
    N : int
        Sections either side of the centre, ``>= 1`` (filter order ``2N + 1``).

    Examples
    --------
    >>> f = OustaloupFilter(alpha=0.5)
    >>> round(float(-f.poles.min()), 1)  # fastest pole [rad/s]
    77.0
    """

    alpha: float
    band: tuple[float, float] = (1e-3, 1e2)
    N: int = 5

    def __post_init__(self) -> None:
        alpha = finite_float("OustaloupFilter.alpha", self.alpha)
        if abs(alpha) > 2.0:
            raise ValueError(f"OustaloupFilter.alpha must satisfy |alpha| <= 2, got {self.alpha!r}")
        object.__setattr__(self, "alpha", alpha)
        validate_band("OustaloupFilter.band", self.band)
        object.__setattr__(self, "band", (float(self.band[0]), float(self.band[1])))
        validate_order("OustaloupFilter.N", self.N)

    @property
    def zpk(self) -> OustaloupZPK:
        """Numeric corner frequencies and gain (see :func:`oustaloup_zpk`)."""
        return oustaloup_zpk(self.alpha, self.band[0], self.band[1], self.N)

    @property
    def order(self) -> int:
        """Filter order ``2N + 1``."""
        return 2 * self.N + 1

    @property
    def zeros(self) -> np.ndarray:
        """Filter zeros [rad/s] (negative reals)."""
        return -np.asarray(self.zpk.zeros, dtype=float)

    @property
    def poles(self) -> np.ndarray:
        """Filter poles [rad/s] (negative reals); the fastest is ``poles.min()``."""
        return -np.asarray(self.zpk.poles, dtype=float)

    @property
    def gain(self) -> float:
        """High-frequency gain ``K = w_h^alpha``."""
        return float(self.zpk.gain)

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Real, stable cascade realisation ``(A, B, C, D)`` of the filter.

        ``A`` is lower triangular with the poles on its diagonal (so it is Hurwitz by
        construction); ``B`` is all ones; ``C = K (w'_j - w_j)``; ``D = K``.  Same realisation
        as :func:`cascade_step`.

        Returns
        -------
        A : numpy.ndarray, shape (2N+1, 2N+1)
        B : numpy.ndarray, shape (2N+1, 1)
        C : numpy.ndarray, shape (1, 2N+1)
        D : numpy.ndarray, shape (1, 1)
        """
        z = np.asarray(self.zpk.zeros, dtype=float)
        p = np.asarray(self.zpk.poles, dtype=float)
        n = p.size
        A = np.diag(-p)
        lower = np.tril(np.ones((n, n)), -1) * (z - p)[np.newaxis, :]
        A = A + lower
        B = np.ones((n, 1))
        C = (self.gain * (z - p)).reshape(1, n)
        D = np.array([[self.gain]])
        return A, B, C, D

    def frequency_response(self, w: np.ndarray) -> np.ndarray:
        """Complex frequency response ``G(j w)`` at angular frequencies ``w`` [rad/s]."""
        s = 1j * np.asarray(w, dtype=float)
        out = np.full(s.shape, self.gain, dtype=complex)
        for zi, pi in zip(self.zpk.zeros, self.zpk.poles, strict=True):
            out *= (s + zi) / (s + pi)
        return out

    def response(self, t: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Filter output for input samples ``u`` at times ``t`` [s], zero initial state.

        Uses :func:`scipy.signal.lsim` (linear interpolation of ``u`` between samples); a
        numeric helper for tests and plots, not used in the closed loop.

        Parameters
        ----------
        t : numpy.ndarray
            Increasing, equally spaced sample times [s], starting at 0.
        u : numpy.ndarray
            Input samples, same length as ``t``.

        Returns
        -------
        numpy.ndarray
            ``D^alpha u`` (approximately) at ``t``.
        """
        t = np.asarray(t, dtype=float)
        u = np.asarray(u, dtype=float)
        if t.ndim != 1 or u.shape != t.shape:
            raise ValueError(f"t and u must be 1-D of equal length, got {t.shape} and {u.shape}")
        from scipy import signal  # imported here: scipy.signal costs ~1 s at import

        _, y, _ = signal.lsim(self.state_space(), u, t)
        return np.asarray(y, dtype=float)


def validate_band(name: str, band: object) -> tuple[float, float]:
    """Check a frequency band ``(w_b, w_h)`` with ``0 < w_b < w_h``; raise ``ValueError``."""
    if isinstance(band, str) or not isinstance(band, Sequence | np.ndarray) or len(band) != 2:
        raise ValueError(f"{name} must be a pair (w_b, w_h) [rad/s], got {band!r}")
    w_b = finite_float(name, band[0])
    w_h = finite_float(name, band[1])
    if not 0.0 < w_b < w_h:
        raise ValueError(f"{name} must satisfy 0 < w_b < w_h, got {band!r}")
    return w_b, w_h


def validate_order(name: str, N: object) -> int:
    """Check a section count ``N >= 1`` (an ``int``); raise ``ValueError``."""
    if isinstance(N, bool) or not isinstance(N, int | np.integer) or N < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {N!r}")
    return int(N)
