"""The one registry of methods, ``solve``, and the plug-ins of other packages.

A method is a function ``f(problem, **options) -> Solution`` that runs in the caller's
process, measures its own ``solve_time`` (its work, problem conversion excluded) and is
registered under one name with :func:`register`, which also records what the method
promises (:class:`MethodInfo`): the benchmark's honesty check and the report read it.

Methods of other packages are found through the entry-point group
:data:`ENTRY_POINT_GROUP`: each entry point names a module whose import registers its
methods. They are loaded the first time the registry is consulted, in every process alike
(the benchmark's worker processes included). :func:`solve` checks each option against the
method's signature (:func:`option_check`). docs/methods.md, *A method of your own (plug-in)*.
"""

from __future__ import annotations

import functools
import inspect
import numbers
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from typing import Any

from ..errors import MethodError
from ..problem import Problem
from ..solution import Solution
from ..values import bounded, describe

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
    prepare : what the method's first call would load (compile a kernel, import a backend or
        LAPACK's module), run once per process before it by :func:`solve` and :func:`warm_up`,
        outside the method's ``solve_time``; None when a first call loads nothing.
    takes_rows : the method meets a problem's rows ``G qdd <= h`` itself; a method that takes
        only a box solves the problem's inner box (:func:`solve`).
    in_default_run : the main job runs it by default; False for a cross-check that gives the
        answers of a method the run has (``pink-weighted``), which ``run --methods`` still runs.
    loop : ``loop(n, sizes, flags, **options)``, the state a :class:`~sns_vs_qp.methods.solver.Solver`
        keeps for the method from sample to sample (``sns-fast``'s work space): the Solver copies
        each sample's arrays into its ``lower``, ``upper`` and ``levels`` (``(J_k, xdd_k, drift_k)``
        per level, ``J_k`` None for a configuration-space level) and calls ``state(start, where)``,
        ``where()`` raising the error that names a refused value; None for a method whose Solver
        builds a Problem each sample.
    """

    name: str
    func: MethodFunction
    aim: str
    keeps_box: bool
    accuracy: float
    prepare: Callable[[], object] | None = None
    takes_rows: bool = False
    in_default_run: bool = True
    loop: Callable[..., Any] | None = None

    @functools.cached_property
    def options(self) -> dict:
        """The keyword options the method takes after the problem, with their defaults (in order)."""
        return {p.name: p.default for p in list(inspect.signature(self.func).parameters.values())[1:]}

    @functools.cached_property
    def option_checks(self) -> dict[str, Callable[[Any], None]]:
        """Per option, the check :func:`solve` applies to its value (:func:`option_check`)."""
        try:  # the annotations as types (they are strings under ``from __future__ import annotations``)
            signature = inspect.signature(self.func, eval_str=True)
        except Exception:  # an annotation that names what the module does not define at run time
            signature = inspect.signature(self.func)
        return {p.name: option_check(self.name, p.name, p.annotation, p.default)
                for p in list(signature.parameters.values())[1:]}


def _no_check(value: Any) -> None:
    return None


def option_check(method: str, option: str, annotation: Any, default: Any) -> Callable[[Any], None]:
    """The check of the value of ``option`` of ``method``: from its ``annotation`` when it is
    one of ``bool``, ``int``, ``float``, ``str``, a class, or one of them ``| None``; else from
    the type of its ``default`` (no check for a default of None and no annotation).

    - ``bool``: only True or False (not 0, 1 or "no");
    - ``int``: an integer (not a bool), at most VALUE_LIMIT in size;
    - ``float``: a real number (not a bool or a string), finite, at most VALUE_LIMIT in size
      (:func:`~sns_vs_qp.values.bounded`);
    - ``str``: a string; a class: an instance of it.
    """
    where = f"method {method!r}: option {option!r}"
    kind = annotation if annotation is not inspect.Parameter.empty and not isinstance(annotation, str) else None
    optional = False
    if isinstance(kind, types.UnionType) or typing.get_origin(kind) is typing.Union:
        members = [a for a in typing.get_args(kind) if a is not type(None)]
        optional = len(members) < len(typing.get_args(kind))
        kind = members[0] if len(members) == 1 else None
    if not isinstance(kind, type):
        if default is None or default is inspect.Parameter.empty:
            return _no_check
        kind = type(default)

    if kind is bool:
        def check(value: Any) -> None:
            if type(value) is not bool:
                raise MethodError(f"{where}: expected True or False, got {describe(value)}")
    elif kind is int:
        def check(value: Any) -> None:
            if not isinstance(value, numbers.Integral) or isinstance(value, bool):
                raise MethodError(f"{where}: expected an integer, got {describe(value)}")
            bounded(int(value), where, MethodError)
    elif kind is float:
        def check(value: Any) -> None:
            bounded(value, where, MethodError)
    else:
        def check(value: Any) -> None:
            if not isinstance(value, kind):
                want = "a string" if kind is str else f"an instance of {kind.__name__}"
                raise MethodError(f"{where}: expected {want}, got {describe(value)}")

    if not optional:
        return check

    def check_optional(value: Any) -> None:
        if value is not None:
            check(value)

    return check_optional


_REGISTRY: dict[str, MethodInfo] = {}
_PLUGINS_LOADED = False
#: The methods whose ``prepare`` has run in this process (:func:`prepare_once`).
_PREPARED: set[str] = set()


def register(
    name: str, *, aim: str, keeps_box: bool, accuracy: float, prepare: Callable[[], object] | None = None,
    takes_rows: bool = False, in_default_run: bool = True, loop: Callable[..., Any] | None = None,
) -> Callable[[MethodFunction], MethodFunction]:
    """Decorator: register ``func`` as the method ``name``, with what it promises and how it
    warms up (:class:`~sns_vs_qp.methods.registry.MethodInfo`).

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
    for flag, value in (("takes_rows", takes_rows), ("in_default_run", in_default_run)):
        if not isinstance(value, bool):
            raise MethodError(f"register({name!r}): {flag} must be True or False, got {value!r}")
    if loop is not None and not callable(loop):
        raise MethodError(f"register({name!r}): loop must be callable or None, got {loop!r}")

    def decorate(func: MethodFunction) -> MethodFunction:
        if name in _REGISTRY:
            raise MethodError(f"method {name!r} is registered twice")
        _REGISTRY[name] = MethodInfo(name, func, aim, keeps_box, float(accuracy), prepare, takes_rows,
                                     in_default_run, loop)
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
    """The :class:`~sns_vs_qp.methods.registry.MethodInfo` of method ``name``; MethodError
    listing the methods when unknown."""
    if not isinstance(name, str):
        raise MethodError(f"method: expected a method name (a string), got {describe(name)}")
    info = _REGISTRY.get(name)
    if info is None:
        load_plugins()
        info = _REGISTRY.get(name)
    if info is None:
        raise MethodError(f"unknown method {name!r}; registered methods: {', '.join(_REGISTRY)}")
    return info


def method_options(name: str) -> dict:
    """The keyword options method ``name`` accepts, with their defaults (in order)."""
    return dict(method_info(name).options)


def solve(problem: Problem, method: str = "sns", **options) -> Solution:
    """Solve ``problem`` with the registered ``method`` in this process.

    Each option is checked first against its annotation in the method's signature, or else
    its default's type (:func:`~sns_vs_qp.methods.registry.option_check`), so that a method
    receives options of the types it declares; ranges (a time limit above 0, a pass count of
    at least 1) are the method's own to check.

    Parameters
    ----------
    problem : Problem
        The problem to solve.
    method : str
        A registered name (:func:`~sns_vs_qp.methods.registry.method_names`).
    **options
        The method's keyword options (:func:`~sns_vs_qp.methods.registry.method_options`).

    Returns
    -------
    Solution
        The method's answer; MethodError names an unknown method or option, or an option
        of the wrong type, with its value. A method that takes only a box
        (``MethodInfo.takes_rows`` False) solves a problem with rows on its inner box
        (:meth:`~sns_vs_qp.problem.Problem.inner_problem`), said by ``extras["box"] = "inner"``,
        and raises MethodError when the problem has none. The method's ``prepare`` runs
        before its first call in the process.
    """
    info = method_info(method)
    if not isinstance(problem, Problem):
        raise MethodError(f"solve: expected a Problem, got {describe(problem)}")
    check_options(info, options)
    return run_method(info, problem, options)


def check_options(info: MethodInfo, options: dict) -> None:
    """MethodError naming the first of ``options`` that method ``info`` does not take, or
    whose value fails its check (:func:`option_check`)."""
    if options:
        checks = info.option_checks
        for key, value in options.items():
            check = checks.get(key)
            if check is None:
                raise MethodError(
                    f"method {info.name!r} has no option {key!r}; its options: {', '.join(checks) or 'none'}"
                )
            check(value)


def run_method(info: MethodInfo, problem: Problem, options: dict) -> Solution:
    """The answer of method ``info`` to ``problem`` with ``options`` (checked by the caller):
    a method that takes only a box solves the inner box of a problem with rows (:func:`solve`);
    the method's ``prepare`` runs before its first call in the process."""
    takes_problem = problem.G is None or info.takes_rows
    if not takes_problem and problem.inner_lower is None:
        raise MethodError(f"method {info.name!r} takes only a box: problem {problem.name!r} has rows G qdd <= h "
                          "and no inner box (inner_lower, inner_upper) for it")
    prepare_once(info)
    if takes_problem:
        return info.func(problem, **options)
    solution = info.func(problem.inner_problem(), **options)
    solution.extras["box"] = "inner"
    return solution


def prepare_once(info: MethodInfo) -> None:
    """Run the ``prepare`` of the method ``info`` once per process, before its first call, so
    that the method's ``solve_time`` is its own work from the first call on.

    Parameters
    ----------
    info : MethodInfo
        The method (:func:`~sns_vs_qp.methods.registry.method_info`).
    """
    if info.name in _PREPARED:
        return
    if info.prepare is not None:
        info.prepare()
    _PREPARED.add(info.name)


def warm_up(method: str, problem: Problem | None = None, **options) -> None:
    """Pay what the first call of ``method`` costs before a control loop starts: its
    ``prepare`` (``sns-fast`` compiles its kernel or loads it from numba's cache; a QP method
    imports its backends; the SNS family and the baselines import LAPACK's module), which
    :func:`solve` would run before the first call, then, with a ``problem``, one solve of it
    (the work space of its shape, the code brought into the caches). Later calls cost nothing
    more.
    """
    info = method_info(method)
    prepare_once(info)
    if problem is not None:
        solve(problem, method, **options)
