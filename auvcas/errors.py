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
    """An LMI problem did not end with status ``optimal`` or its certificate failed."""


class SimulationError(AuvcasError):
    """A closed-loop simulation diverged or could not be run."""


class CodegenError(AuvcasError):
    """Generated C code could not be written, compiled or loaded."""


class UnsafeCacheError(CodegenError):
    """The compiled-library cache (or a file in it) could be written by someone else.

    Nothing is built in, deleted from or loaded from such a folder.
    """
