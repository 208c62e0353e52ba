"""Renamed keyword arguments: the old name keeps working for one release, with a
`DeprecationWarning` naming the new one (CHANGELOG.md lists every rename)."""

import functools
import inspect
import warnings
from collections.abc import Callable
from typing import TypeVar

F = TypeVar("F", bound=Callable)


def renamed(**old_to_new: str) -> Callable[[F], F]:
    """Accept each old keyword argument as its new name, with a `DeprecationWarning`.

    `@renamed(guess="x0")` on `def periodic_orbit(..., x0=None)` lets
    `periodic_orbit(..., guess=state)` run as `x0=state`. Passing both names is a
    `TypeError`. The wrapped function's signature (what `inspect.signature` and the docs
    show) is the new one.
    """

    def decorate(function: F) -> F:
        parameters = inspect.signature(function).parameters
        for old, new in old_to_new.items():
            if new not in parameters:
                raise AssertionError(f"{function.__name__}: renamed {old} to unknown {new}")
            if old in parameters:
                raise AssertionError(f"{function.__name__}: {old} is still a parameter")

        @functools.wraps(function)
        def wrapper(*args, **kwargs):
            for old, new in old_to_new.items():
                if old not in kwargs:
                    continue
                if new in kwargs:
                    raise TypeError(
                        f"{function.__name__}: give {new} only ({old} is its old name, deprecated)"
                    )
                warnings.warn(
                    f"{function.__name__}: {old} is renamed {new}; {old} will be removed "
                    "in the next release",
                    DeprecationWarning,
                    stacklevel=2,
                )
                kwargs[new] = kwargs.pop(old)
            return function(*args, **kwargs)

        wrapper.__renamed__ = dict(old_to_new)  # read by tests/test_vocabulary.py
        return wrapper  # type: ignore[return-value]

    return decorate
