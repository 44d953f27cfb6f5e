"""``sns-fast``: the multi-task SNS of :mod:`.reference` (Algorithms 1-4), compiled with numba.

The same algorithm, the same choices and the same tolerances as ``sns``; the kernel that
computes them differently, and faster, is :mod:`.kernel` (docs/speed.md). The tests hold its
answers to those of ``sns`` (``tests/library/test_sns_fast.py``; the bounds: docs/methods.md,
*sns and sns-fast*). With ``optimal=True`` the kernel adds the vertex step of ``sns-optimal``
(:mod:`.optimal`) and gives its answers, ``extras["releases"]`` included.

Registering the method imports nothing of numba: the kernel is compiled, or loaded from
numba's cache, the first time it is needed; a controller pays that before its loop with
``sns_vs_qp.warm_up("sns-fast", problem)`` (docs/library.md, *Use in a 1 kHz loop*). A call
copies the problem into a work space kept per shape of problem and per thread
(``extras["build_time"]``), then runs the kernel (``solve_time``), which writes the command
after each level (``level_qdd``).
"""

from __future__ import annotations

import operator
import threading
import time
from collections.abc import Callable

from ...errors import MethodError
from ...problem import Problem
from ...solution import Solution, status_from_scales
from ...tolerances import SNS_ACCURACY
from ..registry import register
from .reference import default_max_passes

#: The kernel's entry point once compiled or loaded (:func:`load_kernel`), and the work spaces
#: of each thread by shape of problem.
_KERNEL: Callable[..., int] | None = None
_LOCAL = threading.local()


def load_kernel() -> Callable[..., int]:
    """The entry point of ``sns-fast``'s kernel, compiled or loaded from numba's cache (the
    method's ``prepare``, run by ``solve`` before the first call and by ``warm_up``). With an
    empty cache the kernel is compiled and the cache written; later calls cost nothing.
    ``warm_up("sns-fast", problem)`` also solves the problem once, which allocates the work
    space of its shape, what the first solve of each new shape would do."""
    global _KERNEL
    if _KERNEL is None:
        from . import kernel  # numba is imported here, not with sns_vs_qp

        _KERNEL = kernel.entry_point()
    return _KERNEL


def _workspace(problem: Problem):
    """The work space of ``problem``'s shape in this thread, made on first use."""
    key = (problem.n, problem.sizes, tuple(map(_CONFIGURATION_SPACE, problem.tasks)))
    try:
        return _LOCAL.spaces[key]
    except AttributeError:
        _LOCAL.spaces = {}
    except KeyError:
        pass
    from .kernel import Workspace

    space = _LOCAL.spaces[key] = Workspace(*key)
    return space


_CONFIGURATION_SPACE = operator.attrgetter("is_configuration_space")


class FastLoop:
    """``sns-fast`` as a :class:`~sns_vs_qp.methods.solver.Solver` keeps it: a work space of its
    own for one shape of problem (``n`` joints, levels of ``sizes`` rows, ``flags`` the
    configuration-space ones) and the options of :func:`solve_sns_fast`, fixed. The caller
    copies a sample's numbers into ``lower``, ``upper`` and ``levels`` (views of the work space;
    a configuration-space level's ``J`` is None: it holds I), then calls the loop."""

    def __init__(self, n: int, sizes: tuple[int, ...], flags: tuple[bool, ...], optimal: bool = False,
                 max_passes: int | None = None) -> None:
        from .kernel import Workspace

        self.space = Workspace(n, sizes, flags)
        self.space.set_options(optimal, default_max_passes(n, optimal) if max_passes is None else max_passes)
        self.optimal = optimal
        self.lower, self.upper = self.space.lower, self.space.upper
        self.levels = [(None if flag else J, xdd, drift) for (J, xdd, drift), flag in zip(self.space.views, flags)]

    def __call__(self, start: int, where: Callable[[], None]) -> Solution:
        """The answer to the numbers copied in since ``start`` (``perf_counter_ns``); ``where()``
        raises the ProblemError that names a value the kernel refuses (not finite, over
        VALUE_LIMIT, ``lower > upper``)."""
        return _run(self.space, self.optimal, start, where)


def _run(space, optimal: bool, start: int, where: Callable[[], None] | None = None) -> Solution:
    """The kernel on the numbers loaded into ``space`` since ``start`` (``perf_counter_ns``);
    ``where()`` raises when the kernel refuses the numbers (a Problem's never are)."""
    run_kernel = _KERNEL or load_kernel()
    kernel_start = time.perf_counter_ns()
    iterations = run_kernel(space.real, space.index, space.mats)
    end = time.perf_counter_ns()
    if iterations < 0:  # never for a Problem's numbers (the same checks)
        if where is not None:
            where()
        raise MethodError("sns-fast: the kernel refused numbers that the checks of Problem accept")
    level_qdd, scales = space.level_qdd.copy(), space.scales.copy()
    extras = {"build_time": (kernel_start - start) * 1e-9}
    if optimal:
        extras["releases"] = space.releases
    return Solution(level_qdd[-1], scales, status_from_scales(scales), "sns-fast", (end - kernel_start) * 1e-9,
                    iterations, level_qdd, extras)


@register("sns-fast", aim="direction", keeps_box=True, accuracy=SNS_ACCURACY, prepare=load_kernel,
          loop=FastLoop)
def solve_sns_fast(problem: Problem, optimal: bool = False, max_passes: int | None = None) -> Solution:
    """Multi-task SNS (Algorithm 3 with Algorithms 1, 2 and 4), compiled; the answers of ``sns``.

    Parameters
    ----------
    problem : the problem.
    optimal : add the vertex step of ``sns-optimal`` (the optimality check of its module): the
        answers of ``sns-optimal``, with ``extras["releases"]``.
    max_passes : cap on the passes of one task level; default
        :func:`~.reference.default_max_passes` (``2 (n + 1)`` with ``optimal``, as ``sns-optimal``).
    """
    start = time.perf_counter_ns()
    space = _workspace(problem)
    space.load(problem)
    space.set_options(optimal, default_max_passes(problem.n, optimal) if max_passes is None else max_passes)
    return _run(space, optimal, start)
