"""A method kept from sample to sample of a control loop: :class:`Solver` (docs/library.md).

The shape of proxsuite's ``dense.QP``: the dimensions are fixed once (``n`` joints, the rows of
each level, which levels are configuration-space tasks, eq. 11), then each sample hands the
arrays to :meth:`Solver.solve`, which checks their shapes and values cheaply and lets the method
keep what it can: ``sns-fast`` its work space (``MethodInfo.loop``), a method with a
``warm_start`` option the last answer. The answers are those of
:func:`~sns_vs_qp.methods.registry.solve` on the same data.
"""

from __future__ import annotations

import dataclasses
import numbers
import time
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from ..errors import ProblemError
from ..problem import Problem, Task, check_box_order
from ..solution import NO_COMMAND, Solution
from ..values import check_values, describe, float_array
from .registry import MethodInfo, check_options, method_info, prepare_once, run_method

_FLOAT = np.dtype(np.float64)
_NDARRAY = np.ndarray
_SEQUENCES = (list, tuple)


def _array(value: Any, shape: tuple[int, ...], where: str) -> np.ndarray:
    """``value`` as a float array of ``shape``, the caller's own when it is one; ProblemError
    naming ``where`` when it is not an array of real numbers of that shape (its values are
    checked after, all at once)."""
    if type(value) is not np.ndarray or value.dtype is not _FLOAT:
        value = float_array(value, len(shape), where)
    if value.shape != shape:
        raise ProblemError(f"{where}: shape {value.shape}, expected {shape}")
    return value


def _warm_failure(solution: Solution) -> bool:
    """Whether an answer without a command may owe it to its warm start: a level without an
    answer (``extras["levels"][k]["status"]`` failed or timeout) was warm-started
    (``["warm_start"]``, True where a method does not say), or no level says which failed."""
    levels = solution.extras.get("levels")
    unanswered = [level for level in levels if level.get("status") in NO_COMMAND] if isinstance(levels, list) else []
    return not unanswered or any(level.get("warm_start", True) for level in unanswered)


def _not_per_level(name: str, value: Any, count: int) -> None:
    """The ProblemError of an argument ``name`` that is not a list or tuple of ``count`` entries."""
    raise ProblemError(f"{name}: expected a list or tuple of {count} entries, one per level, got {describe(value)}")


class LoopState(Protocol):
    """What a method keeps from sample to sample (``MethodInfo.loop``): arrays the Solver copies
    a sample's numbers into, and the call that solves them."""

    lower: np.ndarray
    upper: np.ndarray
    levels: list

    def __call__(self, start: int, where: Callable[[], None]) -> Solution: ...


class Solver:
    """One method for the samples of a loop whose shapes never change.

    ``Solver(method, n, sizes, **options)`` checks the method, its options and the shapes once;
    each :meth:`solve` then checks the arrays and, for ``sns-fast`` without rows or an inner box,
    copies them into its own work space; otherwise the method gets a Problem of them each sample.
    One Solver serves one thread. The answers are
    those of :func:`~sns_vs_qp.methods.registry.solve` on a Problem of the same arrays
    (``sns-fast``'s bit for bit); a method with a ``warm_start`` option is started from the
    last answer with a command, unless ``warm_start`` is among the options; a warm-started call without a command
    is made again cold (``extras["cold_retry"]``) unless its levels without an answer were started cold.

    Parameters
    ----------
    method : a registered name (:func:`~sns_vs_qp.methods.registry.method_names`).
    n : the number of joints.
    sizes : the rows ``m_k`` of each level, highest priority first.
    configuration_space : the levels (indices from 0) that are configuration-space tasks,
        ``J = I`` (eq. 11, ``m_k = n``); their ``J`` is given as None (or ``I``).
    **options : the method's keyword options (:func:`~sns_vs_qp.methods.registry.method_options`).
    """

    info: MethodInfo
    n: int
    sizes: tuple[int, ...]
    flags: tuple[bool, ...]
    options: dict[str, Any]
    _identity: np.ndarray
    _box: tuple[int]
    _no_drift: tuple[None, ...]
    _shapes: list[tuple[int, int, int, bool, bool, np.ndarray]]
    _loop: LoopState | None
    _warm: bool
    _last: Solution | None

    def __init__(self, method: str, n: int, sizes: Sequence[int], *, configuration_space: Sequence[int] = (),
                 **options) -> None:
        self.info = method_info(method)
        check_options(self.info, options)
        if not isinstance(n, numbers.Integral) or isinstance(n, bool) or n < 1:
            raise ProblemError(f"Solver: n must be a positive integer, got {describe(n)}")
        n = self.n = int(n)
        try:
            given = tuple(sizes)
        except TypeError:
            raise ProblemError(f"Solver: sizes must be a sequence of level sizes, got {describe(sizes)}") from None
        if not given:
            raise ProblemError("Solver: sizes: the stack is empty")
        for k, m in enumerate(given):
            if not isinstance(m, numbers.Integral) or isinstance(m, bool) or not 1 <= m <= n:
                raise ProblemError(f"Solver: sizes[{k}] = {m!r}: a level has 1 to n = {n} rows")
        self.sizes = tuple(map(int, given))
        flags = [False] * len(self.sizes)
        try:
            named = list(configuration_space)
        except TypeError:
            raise ProblemError(f"Solver: configuration_space must be a sequence of level indices, got "
                               f"{describe(configuration_space)}") from None
        for k in named:
            if (not isinstance(k, numbers.Integral) or isinstance(k, bool | np.bool_) or not 0 <= k < len(flags)
                    or self.sizes[k] != n or flags[k]):
                raise ProblemError(f"Solver: configuration_space: {k!r} is not a level of n = {n} rows named "
                                   f"once (sizes {list(self.sizes)})")
            flags[int(k)] = True
        self.flags = tuple(flags)
        self.options = dict(options)
        self._identity = np.eye(n)
        self._identity.setflags(write=False)
        self._box, self._no_drift = (n,), (None,) * len(self.sizes)
        # per level: its index, its rows m and J's entries m n, whether it is a configuration-space
        # task, whether its J, if not, could be the identity (m = n), and its zero drift
        self._shapes = [(k, m, m * n, flag, not flag and m == n, np.zeros(m))
                        for k, (m, flag) in enumerate(zip(self.sizes, self.flags))]
        prepare_once(self.info)
        self._loop = None if self.info.loop is None else self.info.loop(n, self.sizes, self.flags, **options)
        self._warm = "warm_start" in self.info.options and "warm_start" not in options
        self._last = None

    @classmethod
    def for_stack(cls, method: str, tasks: Sequence[Task], **options) -> Solver:
        """A Solver of ``method`` for the shape of the stack ``tasks`` (a Problem's ``tasks``):
        its joints, its level sizes and its configuration-space levels."""
        configuration_space = [k for k, task in enumerate(tasks) if task.is_configuration_space]
        return cls(method, tasks[0].J.shape[1], tuple(task.m for task in tasks),
                   configuration_space=configuration_space, **options)

    def solve(self, J: Sequence[Any], xdd: Sequence[Any], lower: Any, upper: Any, drift: Sequence[Any] | None = None,
              *, G: Any = None, h: Any = None, inner_lower: Any = None, inner_upper: Any = None,
              out: np.ndarray | None = None) -> Solution:
        """The method's answer to one sample.

        Parameters
        ----------
        J, xdd : a list or tuple, one entry per level: ``J[k]`` (m_k, n), None for a configuration-space level;
            ``xdd[k]`` (m_k,).
        lower, upper : (n,) the box (eq. 7).
        drift : one (m_k,) entry per level (None: zeros), or None for no drift at all.
        G, h, inner_lower, inner_upper : the rows ``G qdd <= h`` and the inner box of
            :class:`~sns_vs_qp.problem.Problem`.
        out : (n,) float array the command is written into; the answer's ``qdd`` is then ``out``.

        Returns
        -------
        Solution
            The answer; ProblemError naming the argument when a shape or a value is wrong (the
            solver is unchanged by a bad call).
        """
        if out is not None and (type(out) is not np.ndarray or out.dtype is not _FLOAT or out.shape != (self.n,)):
            raise ProblemError(f"out: expected a float64 array of shape ({self.n},), got {describe(out)}")
        loop = self._loop if G is None and h is None and inner_lower is None and inner_upper is None else None
        start = time.perf_counter_ns()
        levels = self._levels(J, xdd, drift, None if loop is None else loop.levels)
        n = self.n
        # the shape (n,) checked as ndim 1 and length n (no shape tuple is made)
        if type(lower) is not _NDARRAY or lower.dtype is not _FLOAT or lower.ndim != 1 or len(lower) != n:
            lower = _array(lower, self._box, "lower")
        if type(upper) is not _NDARRAY or upper.dtype is not _FLOAT or upper.ndim != 1 or len(upper) != n:
            upper = _array(upper, self._box, "upper")
        if loop is not None:  # the numbers copied into the loop's own state, which it solves
            loop.lower[...] = lower
            loop.upper[...] = upper
            solution = loop(start, self._refused)
        else:
            try:
                problem = Problem(tuple(Task(*level) for level in levels), lower, upper, G=G, h=h,
                                  inner_lower=inner_lower, inner_upper=inner_upper)
            except ProblemError:
                self._where(levels, lower, upper)  # the argument, rather than the task, named
                raise
            solution = self._solve_problem(problem)
            if solution.has_command:
                self._last = solution
        if out is not None:  # the answer kept for the next warm start keeps its own command
            out[...] = solution.qdd
            solution = dataclasses.replace(solution, qdd=out)
        return solution

    def _solve_problem(self, problem: Problem) -> Solution:
        """The method on ``problem``, warm-started from the last answer when it can be; a
        warm-started call without a command is made again cold (a start far from the answer
        can make an iterative backend fail where a cold start does not), its time added and
        ``extras["cold_retry"]`` True, unless each level without an answer was started cold
        already (``_warm_failure``)."""
        if not self._warm or self._last is None:
            return run_method(self.info, problem, self.options)
        solution = run_method(self.info, problem, {**self.options, "warm_start": self._last})
        if solution.has_command or not _warm_failure(solution):
            return solution
        retry = run_method(self.info, problem, self.options)
        retry.solve_time += solution.solve_time
        retry.extras["cold_retry"] = True
        return retry

    def _levels(self, J: Sequence[Any], xdd: Sequence[Any], drift: Sequence[Any] | None,
                into: list | None = None) -> list:
        """``(J_k, xdd_k, drift_k)`` per level, shapes checked (the caller's arrays when they are
        float64 arrays of the right shapes: ``(m_k, n)`` as ndim 2, length ``m_k`` and ``m_k n``
        entries, ``(m_k,)`` as ndim 1 and length ``m_k``); copied into ``into`` (a loop's
        ``levels``) when it is given, and the list returned empty."""
        count = len(self._shapes)
        if not isinstance(J, _SEQUENCES) or len(J) != count:
            _not_per_level("J", J, count)
        if not isinstance(xdd, _SEQUENCES) or len(xdd) != count:
            _not_per_level("xdd", xdd, count)
        if drift is None:
            drift = self._no_drift
        elif not isinstance(drift, _SEQUENCES) or len(drift) != count:
            _not_per_level("drift", drift, count)
        levels = []
        for J_k, xdd_k, drift_k, (k, m, size, flag, square, zeros) in zip(J, xdd, drift, self._shapes):
            if flag:
                if J_k is not None and not np.array_equal(_array(J_k, (m, self.n), f"J[{k}]"), self._identity):
                    raise ProblemError(f"J[{k}]: level {k} is a configuration-space task (configuration_space): "
                                       "give None or the identity")
                J_k = self._identity
            elif (type(J_k) is not _NDARRAY or J_k.dtype is not _FLOAT or J_k.ndim != 2 or len(J_k) != m
                  or J_k.size != size):
                J_k = _array(J_k, (m, self.n), f"J[{k}]")
            if square and np.array_equal(J_k, self._identity):
                raise ProblemError(f"J[{k}] is the identity, a configuration-space task (eq. 11): "
                                   f"name level {k} in configuration_space")
            if type(xdd_k) is not _NDARRAY or xdd_k.dtype is not _FLOAT or xdd_k.ndim != 1 or len(xdd_k) != m:
                xdd_k = _array(xdd_k, (m,), f"xdd[{k}]")
            if drift_k is None:
                drift_k = zeros
            elif type(drift_k) is not _NDARRAY or drift_k.dtype is not _FLOAT or drift_k.ndim != 1 or len(drift_k) != m:
                drift_k = _array(drift_k, (m,), f"drift[{k}]")
            if into is None:
                levels.append((J_k, xdd_k, drift_k))
            else:
                J_into, xdd_into, drift_into = into[k]
                if J_into is not None:
                    J_into[...] = J_k
                xdd_into[...] = xdd_k
                drift_into[...] = drift_k
        return levels

    def _refused(self) -> None:
        """The ProblemError that names the value the loop's state refused (``_where`` on
        the numbers copied into it)."""
        assert self._loop is not None  # called by the loop only
        self._where(self._loop.levels, self._loop.lower, self._loop.upper)

    def _where(self, levels: list, lower: np.ndarray, upper: np.ndarray) -> None:
        """The ProblemError that names the first value out of range, or a box with ``lower > upper``;
        nothing when there is neither (a configuration-space level's ``J`` may be None)."""
        check_values({"lower": lower, "upper": upper})
        for k, (J_k, xdd_k, drift_k) in enumerate(levels):
            check_values({f"J[{k}]": J_k, f"xdd[{k}]": xdd_k, f"drift[{k}]": drift_k} if J_k is not None
                         else {f"xdd[{k}]": xdd_k, f"drift[{k}]": drift_k})
        check_box_order(lower, upper)
