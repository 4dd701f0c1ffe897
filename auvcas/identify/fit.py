"""Multiple-shooting fit of vehicle coefficients to flight logs (CasADi + IPOPT, exact derivatives).

Every ``samples_per_node``-th sample of a log segment is a shooting node ``x = (w, q,
theta, z)``: the unknowns are the free coefficients (relative units,
:mod:`auvcas.identify.parameters`), the optional constant sensor biases and all nodes.  From
each node the model (:class:`auvcas.model.dynamics.ModelFamily`, the coefficients a runtime
input) is integrated over the following samples by ``substeps`` classical RK4 steps per
sample interval, with the logged stern angle held and the logged speed interpolated; the
state at every sample enters the cost, and the end point must equal the next node
(equality constraints).  The cost is
``1/2 sum ((y - x - b) / sigma)^2`` over every measured channel and sample: weights are the
inverse sensor variances.  IPOPT solves it with the exact Hessian of the CasADi graph.

Each log is cut into segments of ``segment`` seconds, each with its own (estimated) initial
state: continuity is enforced inside a segment and dropped between segments.  With one
segment per log this is the plain output-error estimator; shorter segments bound how far
an open-loop-unstable model (REMUS 100 in pitch at cruise speed) is replayed from one
initial state, which keeps the problem well conditioned and makes the information grow
linearly with the log length.

Uncertainty (:mod:`auvcas.identify.uncertainty`) comes from the Gauss-Newton Hessian at the
optimum, with the segment initial states profiled out.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from auvcas.core.errors import AuvcasError
from auvcas.identify.log import OUTPUTS, FlightLog
from auvcas.identify.parameters import coefficient_graph, field_scale, parse_free
from auvcas.model.dynamics import DivingPlaneModel, model_family
from auvcas.model.vehicle import VEHICLE_LAYOUT, Vehicle

__all__ = [
    "ACCEPTED_STATUSES",
    "FitOptions",
    "IdentificationError",
    "Problem",
    "build_problem",
    "check_duration",
    "slowest_time_constant",
    "solve",
]

#: IPOPT return statuses accepted as a converged fit.
ACCEPTED_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


class IdentificationError(AuvcasError):
    """The fit failed (IPOPT did not converge, or the estimate is not a valid vehicle).

    Attributes
    ----------
    status : str
        IPOPT's return status (``"Maximum_Iterations_Exceeded"``, ...) or ``"invalid_vehicle"``.
    iterations : int
        IPOPT iterations done.
    """

    def __init__(self, message: str, *, status: str, iterations: int = 0) -> None:
        super().__init__(message)
        self.status = status
        self.iterations = iterations


@dataclass(frozen=True, kw_only=True)
class FitOptions:
    """Settings of the fit.

    Attributes
    ----------
    segment : float or None
        Segment length [s]: each log is cut into segments with their own initial state
        (module docstring).  None: one segment per log (output error).  Default 10 s,
        about four of REMUS 100's unstable pitch time constants (2.4 s at 1.5 m/s).
    substeps : int
        RK4 steps per sample interval (default 2: at 10 Hz a step of 0.05 s, |lambda h| ~ 0.1
        for REMUS's fastest mode, truncation ~ (lambda h)^5 / 120 ~ 1e-7 per step).
    samples_per_node : int
        Log samples per shooting interval of the NLP (default 10: a node every second at
        10 Hz; the states at the samples in between are integrated, not unknowns).
    biases : tuple of str
        Measured channels whose constant sensor bias is estimated too (shared by all logs).
    start : dict of str to float, optional
        Start value [SI] of some free coefficients (default: the base vehicle's).
    max_iter : int
        IPOPT iteration limit.
    tol : float
        IPOPT convergence tolerance.
    threshold : float
        A direction of the coefficients is flagged unidentifiable when its standard error,
        in units of the start values (biases: of the channel's sigma), exceeds this
        (default 0.5: the data cannot tell the coefficients from half or 1.5 times their
        start at one standard error).
    print_level : int
        IPOPT print level (0 silent).
    """

    segment: float | None = 10.0
    substeps: int = 2
    samples_per_node: int = 10
    biases: tuple[str, ...] = ()
    start: dict[str, float] | None = None
    max_iter: int = 200
    tol: float = 1e-8
    threshold: float = 0.5
    print_level: int = 0

    def __post_init__(self) -> None:
        if self.segment is not None and not (math.isfinite(self.segment) and self.segment > 0):
            raise ValueError(f"segment must be > 0 s or None, got {self.segment!r}")
        if not (isinstance(self.samples_per_node, int) and self.samples_per_node >= 1):
            raise ValueError(
                f"samples_per_node must be a whole number >= 1, got {self.samples_per_node!r}"
            )
        if not (isinstance(self.substeps, int) and self.substeps >= 1):
            raise ValueError(f"substeps must be a whole number >= 1, got {self.substeps!r}")
        bad = [c for c in self.biases if c not in OUTPUTS]
        if bad:
            raise ValueError(f"unknown bias channel {bad[0]!r}; channels: {', '.join(OUTPUTS)}")
        object.__setattr__(self, "biases", tuple(c for c in OUTPUTS if c in self.biases))
        if not (isinstance(self.max_iter, int) and self.max_iter >= 1):
            raise ValueError(f"max_iter must be a whole number >= 1, got {self.max_iter!r}")
        if not self.tol > 0 or not self.threshold > 0:
            raise ValueError("tol and threshold must be > 0")


def slowest_time_constant(vehicle: Vehicle, surge: float) -> float:
    """Largest ``1 / |Re lambda|`` [s] of the (w, q, theta) Jacobian at the origin and ``surge``.

    Eigenvalues with ``|Re lambda| < 1e-9 1/s`` (pure integrators) are left out.
    """
    A = DivingPlaneModel(vehicle).linearize(surge=surge).A
    re = np.abs(np.linalg.eigvals(A).real)
    re = re[re > 1e-9]
    return float(1.0 / re.min()) if re.size else 0.0


def check_duration(log: FlightLog, vehicle: Vehicle) -> float:
    """Check that ``log`` lasts at least the model's slowest time constant; return that [s].

    Raises
    ------
    ValueError
        ``"<log>: row N, column t: log spans ... s, shorter than ..."``.
    """
    U = float(np.mean(log.U))
    tau = slowest_time_constant(vehicle, U)
    if log.duration < tau:
        raise ValueError(
            f"{log.name}: row {log.n}, column t: log spans {log.duration:.3g} s, shorter than "
            f"the slowest time constant {tau:.3g} s of vehicle {vehicle.name} at "
            f"{U:.3g} m/s: the coefficients cannot show in it"
        )
    return tau


@dataclass(frozen=True)
class _Layout:
    """Where every log and segment sits in the stacked node array."""

    offsets: tuple[int, ...]  # first node of each log
    sizes: tuple[int, ...]  # nodes of each log
    seg_start: np.ndarray  # first node of each segment (global)
    seg_end: np.ndarray  # one past the last node of each segment
    seg_log: np.ndarray  # log of each segment
    k_from: np.ndarray  # constrained intervals: node k -> k + 1 (global)


def _segments(logs: tuple[FlightLog, ...], segment: float | None) -> _Layout:
    offsets, sizes, starts, ends, which = [], [], [], [], []
    at = 0
    for i, log in enumerate(logs):
        offsets.append(at)
        sizes.append(log.n)
        if segment is None:
            cuts = [0, log.n]
        else:
            rel = log.t - log.t[0]
            cuts = [0]
            for k in range(1, log.n):
                if rel[k] - rel[cuts[-1]] >= segment - 1e-9 and log.n - k >= 2:
                    cuts.append(k)
            cuts.append(log.n)
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            starts.append(at + a)
            ends.append(at + b)
            which.append(i)
        at += log.n
    k_from = np.concatenate(
        [np.arange(a, b - 1) for a, b in zip(starts, ends, strict=True)]
    ).astype(int)
    return _Layout(
        tuple(offsets), tuple(sizes), np.array(starts), np.array(ends), np.array(which), k_from
    )


@functools.cache
def _step_function(substeps: int) -> ca.Function:
    """``step(x, delta, U0, U1, h, v) -> x+``: ``substeps`` RK4 steps of ``h / substeps``.

    The stern angle is held over the interval (the logged command, zero-order hold); the
    surge speed is interpolated linearly from ``U0`` to ``U1`` (a measured, slowly varying
    quantity: holding it would bias the ``U^2 delta`` and ``U w`` terms when it ramps).
    """
    fam = model_family()
    x = ca.SX.sym("x", 4)
    d = ca.SX.sym("delta")
    U0 = ca.SX.sym("U0")
    U1 = ca.SX.sym("U1")
    h = ca.SX.sym("h")
    v = ca.SX.sym("v", VEHICLE_LAYOUT.size)
    xk = x
    for i in range(substeps):
        s0, s1 = i / substeps, (i + 0.5) / substeps
        s2 = (i + 1) / substeps
        Ua, Um, Ub = (U0 + (U1 - U0) * s for s in (s0, s1, s2))
        hs = h / substeps
        k1 = fam.dynamics(xk, d, Ua, v)
        k2 = fam.dynamics(xk + hs / 2 * k1, d, Um, v)
        k3 = fam.dynamics(xk + hs / 2 * k2, d, Um, v)
        k4 = fam.dynamics(xk + hs * k3, d, Ub, v)
        xk = xk + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function(
        "rk4_step", [x, d, U0, U1, h, v], [xk], ["x", "delta", "U0", "U1", "h", "v"], ["x_next"]
    )


@dataclass
class Problem:
    """The stacked data and symbols of one fit (built by :func:`build_problem`).

    Attributes
    ----------
    base : Vehicle
    free : tuple of str
    logs : tuple of FlightLog
    options : FitOptions
    layout : _Layout
    scales : numpy.ndarray
        Scale [SI] of each free coefficient (the unknown is ``value / scale``).
    bias_scales : numpy.ndarray
        Scale of each bias (the channel's smallest sigma among the logs).
    Y, Wt : numpy.ndarray, shape (4, N)
        Measurements (0 where missing) and weights ``1 / sigma`` (0 where missing).
    delta, U, h : numpy.ndarray, shape (N,)
        Inputs per node and the interval to the next node [s] (0 after a log's last node).
    step : casadi.Function
        The RK4 interval map.
    """

    base: Vehicle
    free: tuple[str, ...]
    logs: tuple[FlightLog, ...]
    options: FitOptions
    layout: _Layout
    scales: np.ndarray
    bias_scales: np.ndarray
    Y: np.ndarray
    Wt: np.ndarray
    delta: np.ndarray
    U: np.ndarray
    h: np.ndarray
    step: ca.Function
    r0: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def n_nodes(self) -> int:
        """Total number of shooting nodes."""
        return int(self.Y.shape[1])


def build_problem(
    logs: list[FlightLog] | tuple[FlightLog, ...],
    base: Vehicle,
    free: tuple[str, ...] | list[str] | str,
    options: FitOptions | None = None,
) -> Problem:
    """Stack ``logs`` into the data of one fit of ``free`` coefficients of ``base``.

    Raises
    ------
    ValueError
        No log, an unknown free field or start value, a log shorter than the model's
        slowest time constant (:func:`check_duration`), or a bias on a channel no log has.
    """
    options = options or FitOptions()
    logs = tuple(logs)
    if not logs:
        raise ValueError("identification needs at least one log")
    free = parse_free(free)
    for log in logs:
        check_duration(log, base)
    start = dict(options.start or {})
    unknown = sorted(set(start) - set(free))
    if unknown:
        raise ValueError(f"start value for {unknown[0]!r}, which is not a free coefficient")
    scales = np.array([field_scale(base, n) for n in free])
    r0 = np.array([start.get(n, getattr(base, n)) for n in free], dtype=float) / scales
    if not np.all(np.isfinite(r0)):
        raise ValueError("start values must be finite")
    lay = _segments(logs, options.segment)
    N = sum(lay.sizes)
    Y = np.zeros((4, N))
    Wt = np.zeros((4, N))
    delta = np.zeros(N)
    U = np.zeros(N)
    h = np.zeros(N)
    for log, a in zip(logs, lay.offsets, strict=True):
        sl = slice(a, a + log.n)
        delta[sl], U[sl] = log.delta, log.U
        h[a : a + log.n - 1] = np.diff(log.t)
        for c, y in log.outputs.items():
            j = OUTPUTS.index(c)
            Y[j, sl] = y
            Wt[j, sl] = 1.0 / log.sigma[c]
    sig = []
    for c in options.biases:
        vals = [log.sigma[c] for log in logs if c in log.outputs]
        if not vals:
            raise ValueError(f"bias of channel {c!r}: no log measures {c}")
        sig.append(min(vals))
    return Problem(
        base=base,
        free=free,
        logs=logs,
        options=options,
        layout=lay,
        scales=scales,
        bias_scales=np.array(sig),
        Y=Y,
        Wt=Wt,
        delta=delta,
        U=U,
        h=h,
        step=_step_function(options.substeps),
        r0=r0,
    )


def _initial_nodes(p: Problem) -> np.ndarray:
    """Start of the nodes: measured channels as logged, the others reconstructed from them."""
    X = p.Y.copy()
    for log, a in zip(p.logs, p.layout.offsets, strict=True):
        sl = slice(a, a + log.n)
        have = log.outputs
        t = log.t
        if "theta" not in have:
            q = have.get("q", np.zeros(log.n))
            X[2, sl] = np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(t))])
        if "q" not in have:
            X[1, sl] = np.gradient(X[2, sl], t)
        if "w" not in have:
            if "z" in have:
                # z' = -U sin(theta) + w cos(theta) (Eq. 3) solved for w
                zdot = np.gradient(have["z"], t)
                th = X[2, sl]
                X[0, sl] = (zdot + log.U * np.sin(th)) / np.cos(th)
            else:
                X[0, sl] = 0.0
        if "z" not in have:
            th, w = X[2, sl], X[0, sl]
            zdot = -log.U * np.sin(th) + w * np.cos(th)
            X[3, sl] = np.concatenate([[0.0], np.cumsum(0.5 * (zdot[1:] + zdot[:-1]) * np.diff(t))])
    return X


@dataclass(frozen=True)
class RawSolution:
    """What IPOPT returned, in the fit's units.

    Attributes
    ----------
    r : numpy.ndarray
        Free coefficients / scales.
    bias : numpy.ndarray
        Biases / bias scales.
    X : numpy.ndarray, shape (4, N)
        Nodes.
    cost : float
        ``1/2 sum(weighted residual^2)``.
    status : str
    iterations : int
    solve_time : float
        Wall time of the IPOPT call [s].
    build_time : float
        Wall time of building the NLP [s].
    max_defect : float
        Largest continuity violation at the solution (SI).
    """

    r: np.ndarray
    bias: np.ndarray
    X: np.ndarray
    cost: float
    status: str
    iterations: int
    solve_time: float
    build_time: float
    max_defect: float


@functools.cache
def _chunk_function(samples: int, substeps: int) -> ca.Function:
    """``G(x0, delta[M], U0[M], U1[M], h[M], v) -> X[4 x M]``: ``M = samples`` intervals in a row.

    Column ``i`` is the state after interval ``i``; an interval with ``h = 0`` (padding)
    leaves the state exactly unchanged.
    """
    step = _step_function(substeps)
    x0 = ca.SX.sym("x0", 4)
    d, u0, u1, h = (ca.SX.sym(n, samples) for n in ("delta", "U0", "U1", "h"))
    v = ca.SX.sym("v", VEHICLE_LAYOUT.size)
    cols, x = [], x0
    for i in range(samples):
        x = step(x, d[i], u0[i], u1[i], h[i], v)
        cols.append(x)
    return ca.Function(
        f"chunk_{samples}", [x0, d, u0, u1, h, v], [ca.horzcat(*cols)],
        ["x0", "delta", "U0", "U1", "h", "v"], ["X"],
    )  # fmt: skip


@dataclass(frozen=True)
class _Chunks:
    """Shooting intervals of ``M`` samples: first sample and number of real intervals."""

    first: np.ndarray  # first sample (global) of each chunk
    count: np.ndarray  # real intervals (<= M; the rest is padding)
    seg_first: np.ndarray  # chunks that start a segment
    pairs: np.ndarray  # (c, c + 1) joined by continuity


def _chunks(p: Problem, M: int) -> _Chunks:
    first, count, seg_first, pairs = [], [], [], []
    for a, b in zip(p.layout.seg_start, p.layout.seg_end, strict=True):
        seg_first.append(len(first))
        i = int(a)
        while i < b - 1:
            n = min(M, int(b) - 1 - i)
            if i > a:
                pairs.append(len(first) - 1)
            first.append(i)
            count.append(n)
            i += n
    return _Chunks(np.array(first), np.array(count), np.array(seg_first), np.array(pairs, int))


def solve(p: Problem) -> RawSolution:
    """Solve the multiple-shooting problem ``p`` with IPOPT (exact Hessian).

    The nodes of the NLP are every ``options.samples_per_node``-th sample of a segment;
    the states at the samples in between are the integrated chunk (exactly the same
    trajectory as a node at every sample, with fewer unknowns).

    Raises
    ------
    IdentificationError
        IPOPT ended with a status not in :data:`ACCEPTED_STATUSES`, or with non-finite values.
    """
    t0 = time.perf_counter()
    M = p.options.samples_per_node
    ch = _chunks(p, M)
    C = ch.first.size
    nr, nb, N = len(p.free), len(p.options.biases), p.n_nodes
    D, U0, U1, H = (np.zeros((M, C)) for _ in range(4))
    Yc, Wc = np.zeros((4, M * C)), np.zeros((4, M * C))
    for c, (s, n) in enumerate(zip(ch.first, ch.count, strict=True)):
        D[:, c] = p.delta[s + n - 1]
        U0[:, c] = U1[:, c] = p.U[s + n]
        D[:n, c] = p.delta[s : s + n]
        U0[:n, c] = p.U[s : s + n]
        U1[:n, c] = p.U[s + 1 : s + n + 1]
        H[:n, c] = p.h[s : s + n]
        Yc[:, c * M : c * M + n] = p.Y[:, s + 1 : s + n + 1]
        Wc[:, c * M : c * M + n] = p.Wt[:, s + 1 : s + n + 1]
    r = ca.MX.sym("r", nr)
    b = ca.MX.sym("b", nb)
    Z = ca.MX.sym("Z", 4, C)
    v = coefficient_graph(p.base, p.free, r)
    Xc = _chunk_function(M, p.options.substeps).map(C)(Z, D, U0, U1, H, v)  # 4 x (M C)
    bias = ca.MX.zeros(4, 1)
    for i, c in enumerate(p.options.biases):
        bias[OUTPUTS.index(c)] = p.bias_scales[i] * b[i]
    res_in = (ca.DM(Yc) - Xc - ca.repmat(bias, 1, M * C)) * ca.DM(Wc)
    sf = ch.first[ch.seg_first]
    Z0 = Z[:, ch.seg_first.tolist()]
    res_0 = (ca.DM(p.Y[:, sf]) - Z0 - ca.repmat(bias, 1, sf.size)) * ca.DM(p.Wt[:, sf])
    f = 0.5 * (ca.sumsqr(res_in) + ca.sumsqr(res_0))
    if ch.pairs.size:
        ends = Xc[:, (ch.pairs * M + M - 1).tolist()]
        g = ca.vec(ends - Z[:, (ch.pairs + 1).tolist()])
    else:
        g = ca.MX(0, 1)
    z = ca.vertcat(r, b, ca.vec(Z))
    opts = {
        "ipopt.print_level": p.options.print_level,
        "print_time": False,
        "ipopt.max_iter": p.options.max_iter,
        "ipopt.tol": p.options.tol,
        "ipopt.sb": "yes",
    }
    solver = ca.nlpsol("identify", "ipopt", {"x": z, "f": f, "g": g}, opts)
    X_init = _initial_nodes(p)
    z0 = np.concatenate([p.r0, np.zeros(nb), X_init[:, ch.first].ravel(order="F")])
    t1 = time.perf_counter()
    sol = solver(x0=z0, lbg=0.0, ubg=0.0)
    t2 = time.perf_counter()
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    iters = int(stats.get("iter_count", 0))
    zs = np.array(sol["x"], dtype=float).ravel()
    gs = np.array(sol["g"], dtype=float).ravel()
    if status not in ACCEPTED_STATUSES or not np.all(np.isfinite(zs)):
        raise IdentificationError(
            f"identification failed: IPOPT status {status} after {iters} iterations "
            f"(free {', '.join(p.free)}; start {p.base.name}); no vehicle written",
            status=status,
            iterations=iters,
        )
    rs, Zs = zs[:nr], zs[nr + nb :].reshape((4, C), order="F")
    vs = np.array(ca.Function("v", [r], [v])(rs)).ravel()
    Xs = np.array(_chunk_function(M, p.options.substeps).map(C)(Zs, D, U0, U1, H, vs))
    X = np.zeros((4, N))
    for c, (s, n) in enumerate(zip(ch.first, ch.count, strict=True)):
        X[:, s] = Zs[:, c]
        X[:, s + 1 : s + n + 1] = Xs[:, c * M : c * M + n]
    return RawSolution(
        r=rs,
        bias=zs[nr : nr + nb],
        X=X,
        cost=float(sol["f"]),
        status=status,
        iterations=iters,
        solve_time=t2 - t1,
        build_time=t1 - t0,
        max_defect=float(np.max(np.abs(gs))) if gs.size else 0.0,
    )
