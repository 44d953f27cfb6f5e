"""``python -m sns_vs_qp bench``: the speed benchmark, timings interleaved in one process.

Two tables, each timed with the calls in turn, ``A B C ... A B C ...`` on each problem for
``rounds`` rounds, so that they share the machine's state (caches, clock, load) as evenly
as one process allows; speed is measured here, never asserted in a test.

- :func:`call_ratios`, the library's speed as a controller sees it, on LWR problems with
  levels [3, 1]: the wall time of whole calls (``time.perf_counter_ns`` around each) as
  ratios to numpy's ``pinv`` of the first task's Jacobian timed alongside, a yardstick
  that makes the figures hold from one machine to another, with the targets of
  :data:`CALL_TARGETS`.
- :func:`speed_table`, each method's own ``solve_time`` (problem conversion and matrix
  building excluded, see ``extras["build_time"]``): medians, p99 and the ratios to
  ``sns-fast``, on the LWR [3, 1] and random sets.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pandas as pd

from ..methods import method_names, solve
from ..methods.qp.backends import installed_backends
from ..problem import Problem, Task
from ..problem_sets import ProblemSet, make_set
from .specs import MethodSpec

#: The method every ratio of :func:`speed_table` is taken against.
BASELINE = "sns-fast"

#: The sets of the speed benchmark: LWR problems with levels [3, 1] (end effector, elbow y;
#: what a controller of the paper's Sect. VII solves each sample) and the random set.
BENCH_SETS = {"lwr [3, 1]": ("lwr", {"share_damping": 0.0}), "random": ("random", {})}

#: The largest median of each whole call of :func:`call_ratios`, as a multiple of the
#: ``pinv`` yardstick's median: building the Problem, sns-fast, daqp-hier, qp-cascade on
#: quadprog (docs/speed.md).
CALL_TARGETS = {
    "Problem(...)": 0.5,
    "solve sns-fast": 0.5,
    "solve daqp-hier": 2.0,
    "solve qp-cascade[quadprog]": 4.0,
}

#: The yardstick of :func:`call_ratios`.
YARDSTICK = "np.linalg.pinv(J_1)"


def _arrays(problem: Problem) -> tuple:
    """The problem as the arrays a controller has each sample (fresh copies)."""
    return ([(t.J.copy(), t.xdd.copy(), t.drift.copy()) for t in problem.tasks], problem.lower.copy(),
            problem.upper.copy())


def _build(arrays: tuple) -> Problem:
    tasks, lower, upper = arrays
    return Problem(tasks=tuple(Task(J=J, xdd=xdd, drift=drift) for J, xdd, drift in tasks), lower=lower, upper=upper)


#: The calls of :func:`call_ratios`: ``f(problem, arrays)``, the yardstick first.
CALLS: dict[str, Callable[[Problem, tuple], object]] = {
    YARDSTICK: lambda problem, arrays: np.linalg.pinv(arrays[0][0][0]),
    "Problem(...)": lambda problem, arrays: _build(arrays),
    "solve sns-fast": lambda problem, arrays: solve(problem, "sns-fast"),
    "solve daqp-hier": lambda problem, arrays: solve(problem, "daqp-hier"),
    "solve qp-cascade[quadprog]": lambda problem, arrays: solve(problem, "qp-cascade", backend="quadprog"),
}


def call_times(problems: ProblemSet, rounds: int) -> dict[str, list[float]]:
    """Wall times [s] of each call of :data:`CALLS`, interleaved on each problem (the
    Problem of the solves built beforehand)."""
    items = [(problem, _arrays(problem)) for problem in problems]
    for call in CALLS.values():  # warm up (imports, sns-fast's compiled code) outside the timing
        call(*items[0])
    times: dict[str, list[float]] = {label: [] for label in CALLS}
    for problem, arrays in items:
        for _ in range(rounds):
            for label, call in CALLS.items():
                start = time.perf_counter_ns()
                call(problem, arrays)
                times[label].append((time.perf_counter_ns() - start) * 1e-9)
    return times


def call_ratios(count: int = 200, rounds: int = 3, seed: int = 0) -> pd.DataFrame:
    """Median wall time [us] of each call of :data:`CALLS` on ``count`` LWR [3, 1]
    problems, its ratio to the yardstick's, the target and whether it is met."""
    name, params = BENCH_SETS["lwr [3, 1]"]
    times = call_times(make_set(name, count, seed, **params), rounds)
    base = float(np.median(times[YARDSTICK]))
    rows = []
    for label, t in times.items():
        ratio = float(np.median(t)) / base
        target = CALL_TARGETS.get(label, np.nan)
        rows.append({"call": label, "median_us": float(np.median(t)) * 1e6, "ratio": ratio, "target": target,
                     "met": "-" if label == YARDSTICK else ("yes" if ratio <= target else "no")})
    return pd.DataFrame(rows)


def bench_specs() -> list[MethodSpec]:
    """sns-fast, sns, sns-optimal, daqp-hier, then qp-cascade on each installed backend."""
    specs = [MethodSpec(m, m) for m in ("sns-fast", "sns", "sns-optimal", "daqp-hier") if m in method_names()]
    return specs + [MethodSpec(f"qp-cascade[{b}]", "qp-cascade", {"backend": b}) for b in installed_backends()]


def interleaved_times(problems: ProblemSet, specs: list[MethodSpec], rounds: int) -> dict[str, list[float]]:
    """Solve times [s] per method label, the methods called in turn on each problem."""
    times: dict[str, list[float]] = {s.label: [] for s in specs}
    for spec in specs:  # warm up (numba compilation, imports) outside the timing
        spec(problems[0])
    for problem in problems:
        for _ in range(rounds):
            for spec in specs:
                times[spec.label].append(spec(problem).solve_time)
    return times


def speed_table(times: dict[str, list[float]], baseline: str = BASELINE) -> pd.DataFrame:
    """Median and p99 [us] per method, and their ratios to ``baseline``'s."""
    table = pd.DataFrame(
        [{"method": m, "median_us": np.median(t) * 1e6, "p99_us": np.percentile(t, 99) * 1e6} for m, t in times.items()]
    )
    if baseline in times:
        base = table.set_index("method").loc[baseline]
        table[f"median / {baseline}"] = table["median_us"] / base["median_us"]
        table[f"p99 / {baseline}"] = table["p99_us"] / base["p99_us"]
    return table


def run_bench(count: int = 200, rounds: int = 3, seed: int = 0) -> dict[str, pd.DataFrame]:
    """The whole-call ratios (:func:`call_ratios`), then the speed table of each set of
    :data:`BENCH_SETS`, by title."""
    tables = {f"whole calls, lwr [3, 1], as multiples of {YARDSTICK}": call_ratios(count, rounds, seed)}
    specs = bench_specs()
    for label, (name, params) in BENCH_SETS.items():
        problems = make_set(name, count, seed, **params)
        tables[f"own solve times, {label}"] = speed_table(interleaved_times(problems, specs, rounds))
    return tables
