"""Lazy re-exports for package ``__init__`` modules (PEP 562).

A package lists its public names with the module each comes from; a name is imported on
first access (``auvcas.simulate``), so ``import auvcas.cli`` does not load CasADi, cvxpy,
SciPy or Matplotlib before a sub-command needs them.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str,
    exports: dict[str, str],
    fallback: Callable[[str], Any] | None = None,
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` of a package whose names load on first access.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : dict
        Public name -> ``"module:attribute"`` (an object of a module) or ``"module"``
        (a module itself).
    fallback : callable, optional
        ``__getattr__`` for the other names (e.g. deprecated aliases,
        :func:`auvcas.core._deprecate.deprecated_getattr`); without it they raise
        ``AttributeError``.

    Examples
    --------
    >>> ga, _ = lazy_exports("pkg", {"sqrt": "math:sqrt"})
    >>> ga("sqrt")(4.0)
    2.0
    """

    def __getattr__(name: str) -> Any:
        target = exports.get(name)
        if target is None and fallback is not None:
            return fallback(name)
        if target is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module, _, attr = target.partition(":")
        value = importlib.import_module(module)
        if attr:
            value = getattr(value, attr)
        mod = sys.modules.get(package)
        if mod is not None:
            setattr(mod, name, value)  # later accesses skip __getattr__
        return value

    def __dir__() -> list[str]:
        mod = sys.modules.get(package)
        return sorted(set(exports) | set(vars(mod) if mod is not None else ()))

    return __getattr__, __dir__
