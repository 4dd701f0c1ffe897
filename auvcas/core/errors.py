"""Exception types of auvcas.

Bad *input* (a value the caller chose) raises the built-in :class:`ValueError`.
A *domain* failure -- something that went wrong although the input was well formed,
such as an infeasible LMI or a diverging simulation -- raises a subclass of
:class:`AuvcasError`.  The command-line front maps the first to exit status 2 and
the second to exit status 1.
"""

from __future__ import annotations


class AuvcasError(RuntimeError):
    """Base class of auvcas domain failures (CLI exit status 1)."""


class SynthesisError(AuvcasError):
    """An LMI problem did not end with status ``optimal`` or its certificate failed.

    Parameters
    ----------
    message : str
        One line for the user (names the theorem and the status).
    status : str
        Machine-readable reason: a cvxpy/solver status (``"infeasible"``,
        ``"infeasible_inaccurate"``, ``"unbounded"``, ...), ``"solver_error"`` (the solver
        stopped without a status), ``"certificate_failed"`` (the numpy re-check rejected the
        solver's point), ``"unstabilisable"`` (an unstable / too slow mode is not reachable
        from B, PBH test) or ``"unstable-running-loop"`` (the loop the gain closes,
        ``A + B K T``, or the running loop (w, q, theta, z) with the guidance closed, is not
        Hurwitz).  Read this field; do not parse the message.
    theorem : str or None
        The theorem whose LMI failed (an :class:`auvcas.design.lmi.Theorem`, a ``str``), or None.
    """

    def __init__(self, message: str, *, status: str = "error", theorem: str | None = None):
        super().__init__(message)
        self.status = str(status)
        self.theorem = theorem

    def __reduce__(self):  # picklable across processes despite the keyword-only fields
        return (_synthesis_error, (str(self), self.status, self.theorem))


def _synthesis_error(message: str, status: str, theorem: str | None) -> SynthesisError:
    return SynthesisError(message, status=status, theorem=theorem)


class SimulationError(AuvcasError):
    """A closed-loop simulation diverged or could not be run."""


class CodegenError(AuvcasError):
    """Generated C code could not be written, compiled or loaded."""


class UnsafeCacheError(CodegenError):
    """The compiled-library cache (or a file in it) could be written by someone else.

    Nothing is built in, deleted from or loaded from such a folder.
    """
