"""Deprecation helpers: renamed keyword arguments keep working, with a warning, for one release."""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["deprecated_getattr", "renamed_keyword"]

F = TypeVar("F", bound=Callable[..., Any])


def renamed_keyword(old: str, new: str) -> Callable[[F], F]:
    """Accept keyword ``old`` as ``new`` and emit a :class:`DeprecationWarning`.

    Passing both raises :class:`TypeError`, as Python does for a repeated argument.
    """

    def wrap(func: F) -> F:
        @functools.wraps(func)
        def inner(*args: Any, **kwargs: Any) -> Any:
            if old in kwargs:
                if new in kwargs:
                    raise TypeError(f"{func.__name__}() got both {old!r} and {new!r}")
                warnings.warn(
                    f"{func.__name__}({old}=...) is deprecated; use {new}=...",
                    DeprecationWarning,
                    stacklevel=2,
                )
                kwargs[new] = kwargs.pop(old)
            return func(*args, **kwargs)

        return inner  # type: ignore[return-value]

    return wrap


def deprecated_getattr(module: str, renamed: dict[str, tuple[str, str]]) -> Callable[[str], Any]:
    """A module-level ``__getattr__`` serving renamed names, each with a DeprecationWarning.

    ``renamed`` maps an old name to ``(home module, new name)``; the new object is imported
    from its home when the old name is first asked for.  Other names raise AttributeError.
    """

    def __getattr__(name: str) -> Any:
        if name not in renamed:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        import importlib

        home, new = renamed[name]
        warnings.warn(
            f"{module}.{name} is deprecated; use {home}.{new}",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(importlib.import_module(home), new)

    return __getattr__
