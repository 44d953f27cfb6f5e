"""The one registry of methods, and ``solve``.

A method is a function ``f(problem, **options) -> Solution``. It measures its own
``solve_time`` (the work of the method only, problem conversion excluded) and is
registered under one name with :func:`register`.
"""

from __future__ import annotations

import functools
import inspect
import time
from collections.abc import Callable

from ..errors import MethodError
from ..problem import Problem
from ..solution import Solution

MethodFunction = Callable[..., Solution]
_REGISTRY: dict[str, MethodFunction] = {}


def register(name: str) -> Callable[[MethodFunction], MethodFunction]:
    """Decorator: register ``func`` as the method ``name``."""

    def decorate(func: MethodFunction) -> MethodFunction:
        if name in _REGISTRY:
            raise MethodError(f"method {name!r} is registered twice")
        _REGISTRY[name] = func
        return func

    return decorate


def methods() -> list[str]:
    """Names of the registered methods, in registration order."""
    return list(_REGISTRY)


def method_options(name: str) -> dict:
    """The keyword options method ``name`` accepts, with their defaults (in order)."""
    return dict(_options(_get(name)))


@functools.cache
def _options(func: MethodFunction) -> tuple[tuple[str, object], ...]:
    """The keyword parameters of ``func`` after the problem and their defaults (read once per function)."""
    return tuple((p.name, p.default) for p in list(inspect.signature(func).parameters.values())[1:])


def _get(name: str) -> MethodFunction:
    try:
        return _REGISTRY[name]
    except KeyError:
        raise MethodError(f"unknown method {name!r}; registered methods: {', '.join(_REGISTRY)}") from None


def solve(problem: Problem, method: str = "sns", **options) -> Solution:
    """Solve ``problem`` with the registered ``method``; ``options`` go to the method."""
    func = _get(method)
    if not isinstance(problem, Problem):
        raise MethodError(f"solve: expected a Problem, got {type(problem).__name__}")
    allowed = method_options(method)
    for key in options:
        if key not in allowed:
            raise MethodError(
                f"method {method!r} has no option {key!r}; its options: {', '.join(allowed) or 'none'}"
            )
    return func(problem, **options)


class Stopwatch:
    """Times a block with ``time.perf_counter_ns``: ``with Stopwatch() as sw: ...; sw.seconds``."""

    def __enter__(self) -> Stopwatch:
        self._start = time.perf_counter_ns()
        return self

    def __exit__(self, *exc) -> None:
        self.seconds = (time.perf_counter_ns() - self._start) * 1e-9
