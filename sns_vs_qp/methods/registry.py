"""The one registry of methods, ``solve``, and the plug-ins of other packages.

A method is a function ``f(problem, **options) -> Solution`` that runs in the caller's
process, measures its own ``solve_time`` (its work, problem conversion excluded) and is
registered under one name with :func:`register`, which also records what the method
promises (:class:`MethodInfo`): the benchmark's honesty check and the report read it.

Methods of other packages are found through the entry-point group
:data:`ENTRY_POINT_GROUP` (``sns_vs_qp.methods``): each entry point names a module (or an
object in one) whose import registers its methods with :func:`register`. They are loaded
the first time the registry is consulted, in every process alike (the benchmark's worker
processes included), so ``method_names()``, ``solve``, ``run --methods``, ``bench`` and
``simulate --method`` see them. ``docs/methods.md`` shows a plug-in from start to end.
"""

from __future__ import annotations

import functools
import inspect
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata

from ..errors import MethodError
from ..problem import Problem
from ..solution import Solution

MethodFunction = Callable[..., Solution]

#: The entry-point group of plug-in methods.
ENTRY_POINT_GROUP = "sns_vs_qp.methods"

#: What a method may aim at (:class:`MethodInfo`).
AIMS = ("direction", "least-squares", "none")


@dataclass(frozen=True)
class MethodInfo:
    """A registered method and what it promises.

    Attributes
    ----------
    name : the registered name.
    func : ``func(problem, **options) -> Solution``.
    aim : ``"direction"``: every level reported executed at scale ``s_k > 0`` achieves
        ``J_k qdd + drift_k = s_k xdd_k`` (the SNS family, ``tp-scaled``, ``qp-cascade``);
        ``"least-squares"``: each level's task error is the smallest the levels above and
        the box allow (``qp-lexls``, ``daqp-hier``); ``"none"``: no promise on the tasks
        (``tp-clip``, the nominal answer of eqs. 2-3 clipped by the hardware).
    keeps_box : the command lies in ``[lower, upper]``.
    accuracy : how closely the promises hold (the ``tol`` of ``docs/honesty.md``): 1e-9
        for the SNS family, the solver's accuracy for a QP method.
    prepare : what :func:`warm_up` does before the method's first call (compile, import a
        backend), or None when a first call costs what any call does.
    """

    name: str
    func: MethodFunction
    aim: str
    keeps_box: bool
    accuracy: float
    prepare: Callable[[], None] | None = None

    @functools.cached_property
    def options(self) -> dict:
        """The keyword options the method takes after the problem, with their defaults (in order)."""
        return {p.name: p.default for p in list(inspect.signature(self.func).parameters.values())[1:]}


_REGISTRY: dict[str, MethodInfo] = {}
_PLUGINS_LOADED = False


def register(
    name: str, *, aim: str, keeps_box: bool, accuracy: float, prepare: Callable[[], None] | None = None
) -> Callable[[MethodFunction], MethodFunction]:
    """Decorator: register ``func`` as the method ``name``, with what it promises and how it
    warms up (:class:`MethodInfo`).

    Example::

        @register("my-method", aim="direction", keeps_box=True, accuracy=1e-9)
        def my_method(problem: Problem, gain: float = 1.0) -> Solution:
            ...
    """
    if not isinstance(name, str) or not name:
        raise MethodError(f"register: the method name must be a non-empty string, got {name!r}")
    if aim not in AIMS:
        raise MethodError(f"register({name!r}): aim must be one of {', '.join(AIMS)}, got {aim!r}")
    if not isinstance(keeps_box, bool):
        raise MethodError(f"register({name!r}): keeps_box must be True or False, got {keeps_box!r}")
    if isinstance(accuracy, bool) or not isinstance(accuracy, int | float) or not 0.0 < accuracy < 1.0:
        raise MethodError(f"register({name!r}): accuracy must be a number in (0, 1), got {accuracy!r}")
    if prepare is not None and not callable(prepare):
        raise MethodError(f"register({name!r}): prepare must be callable or None, got {prepare!r}")

    def decorate(func: MethodFunction) -> MethodFunction:
        if name in _REGISTRY:
            raise MethodError(f"method {name!r} is registered twice")
        _REGISTRY[name] = MethodInfo(name, func, aim, keeps_box, float(accuracy), prepare)
        return func

    return decorate


def load_plugins() -> None:
    """Import every entry point of :data:`ENTRY_POINT_GROUP` once (their imports register
    their methods); an entry point that fails to load raises a MethodError naming it."""
    global _PLUGINS_LOADED
    if _PLUGINS_LOADED:
        return
    _PLUGINS_LOADED = True
    for entry in metadata.entry_points(group=ENTRY_POINT_GROUP):
        try:
            entry.load()
        except Exception as exc:
            raise MethodError(
                f"plug-in {entry.name!r} ({entry.value}, entry point group {ENTRY_POINT_GROUP!r}) failed to load: "
                f"{type(exc).__name__}: {exc}"
            ) from exc


def method_names() -> list[str]:
    """Names of the registered methods, built-in ones first, in registration order."""
    load_plugins()
    return list(_REGISTRY)


def method_info(name: str) -> MethodInfo:
    """The :class:`MethodInfo` of method ``name``; MethodError listing the methods when unknown."""
    info = _REGISTRY.get(name) if isinstance(name, str) else None
    if info is None:
        load_plugins()
        info = _REGISTRY.get(name) if isinstance(name, str) else None
    if info is None:
        raise MethodError(f"unknown method {name!r}; registered methods: {', '.join(_REGISTRY)}")
    return info


def method_options(name: str) -> dict:
    """The keyword options method ``name`` accepts, with their defaults (in order)."""
    return dict(method_info(name).options)


def solve(problem: Problem, method: str = "sns", **options) -> Solution:
    """Solve ``problem`` with the registered ``method`` in this process; ``options`` go to the method."""
    info = method_info(method)
    if not isinstance(problem, Problem):
        raise MethodError(f"solve: expected a Problem, got {type(problem).__name__}")
    allowed = info.options
    for key in options:
        if key not in allowed:
            raise MethodError(
                f"method {method!r} has no option {key!r}; its options: {', '.join(allowed) or 'none'}"
            )
    return info.func(problem, **options)


def warm_up(method: str, problem: Problem | None = None, **options) -> None:
    """Pay what the first call of ``method`` costs before a control loop starts: its
    ``prepare`` (``sns-fast`` compiles its kernel or loads it from numba's cache; a QP method
    imports its backends), then, with a ``problem``, one solve of it (the work space of its
    shape, the code brought into the caches). Later calls cost nothing more.
    """
    info = method_info(method)
    if info.prepare is not None:
        info.prepare()
    if problem is not None:
        solve(problem, method, **options)


class Stopwatch:
    """Times a block with ``time.perf_counter_ns``: ``with Stopwatch() as sw: ...; sw.seconds``."""

    def __enter__(self) -> Stopwatch:
        self._start = time.perf_counter_ns()
        return self

    def __exit__(self, *exc) -> None:
        self.seconds = (time.perf_counter_ns() - self._start) * 1e-9
