"""``python -m sns_vs_qp bench``: the speed benchmark, timings interleaved in one process.

The calls are timed in turn, ``A B C ... A B C ...`` on each problem for ``rounds`` rounds (but
the back-to-back order of :func:`loop_table`), so that they share the machine's state (caches,
clock, load) as evenly as one process allows; speed is measured, never asserted (docs/speed.md).

- :func:`call_ratios`: whole calls on LWR [3, 1] problems (``time.perf_counter_ns`` around
  each) as ratios to numpy's ``pinv`` of the first task's Jacobian timed alongside, a
  yardstick that holds from one machine to another, with the targets of :data:`CALL_TARGETS`;
  :func:`warm_table`: Solvers warm-started against cold ones along a closed-loop run;
- :func:`speed_table`: each method's own ``solve_time`` (conversion and matrix building
  excluded, see ``extras["build_time"]``), medians, p99, ratios to ``sns-fast``;
- :func:`loop_table`: ``sns-fast`` against ``daqp-hier`` in the calls' orders of
  :data:`LOOP_ORDERS`, with the targets of :data:`LOOP_TARGETS`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np
import pandas as pd

from ..closed_loop.scenarios import SETTINGS
from ..closed_loop.simulation import run_scenario, sample_problems
from ..methods import method_names, solve
from ..methods.qp.backends import installed_backends
from ..methods.solver import Solver
from ..problem import Problem, Task
from ..problem_sets import ProblemSet, make_set
from .specs import MethodSpec
from .sweep import random_point

#: The method every ratio of :func:`speed_table` is taken against.
BASELINE = "sns-fast"

#: The sets of the speed benchmark: LWR problems with levels [3, 1] (end effector, elbow y;
#: what a controller of the paper's Sect. VII solves each sample) and the random set.
BENCH_SETS = {"lwr [3, 1]": ("lwr", {"share_damping": 0.0}), "random": ("random", {})}

#: The largest median of each whole call of :func:`call_ratios`, as a multiple of the
#: ``pinv`` yardstick's median: building the Problem, sns-fast, daqp-hier, qp-cascade on
#: quadprog, and the call of a :class:`~sns_vs_qp.methods.solver.Solver` of sns-fast (docs/speed.md).
CALL_TARGETS = {
    "Problem(...)": 0.5,
    "solve sns-fast": 0.5,
    "Solver sns-fast": 0.4,
    "solve daqp-hier": 2.0,
    "solve qp-cascade[quadprog]": 4.0,
}

#: The yardstick of :func:`call_ratios`.
YARDSTICK = "np.linalg.pinv(J_1)"


def _arrays(problem: Problem) -> tuple:
    """The problem as the arrays a controller has each sample (fresh copies), in the order of
    :meth:`Solver.solve <sns_vs_qp.methods.solver.Solver.solve>`: ``J``, ``xdd`` (lists), ``lower``,
    ``upper``, ``drift`` (a list)."""
    tasks = problem.tasks
    return ([t.J.copy() for t in tasks], [t.xdd.copy() for t in tasks], problem.lower.copy(), problem.upper.copy(),
            [t.drift.copy() for t in tasks])


def _build(arrays: tuple) -> Problem:
    J, xdd, lower, upper, drift = arrays
    return Problem(tasks=tuple(map(Task, J, xdd, drift)), lower=lower, upper=upper)


def _solver_call(solver: Solver) -> Callable[[Problem, tuple], object]:
    return lambda problem, arrays: solver.solve(*arrays)


#: The calls of :func:`call_ratios`: ``f(problem, arrays)``, the yardstick first.
CALLS: dict[str, Callable[[Problem, tuple], object]] = {
    YARDSTICK: lambda problem, arrays: np.linalg.pinv(arrays[0][0]),
    "Problem(...)": lambda problem, arrays: _build(arrays),
    "solve sns-fast": lambda problem, arrays: solve(problem, "sns-fast"),
    "solve daqp-hier": lambda problem, arrays: solve(problem, "daqp-hier"),
    "solve qp-cascade[quadprog]": lambda problem, arrays: solve(problem, "qp-cascade", backend="quadprog"),
}
#: The Solver calls of :func:`call_times`, ``solver.solve(J, xdd, lower, upper, drift)``, the
#: Solver of each spec made once for the problems' shape.
SOLVER_CALLS = (MethodSpec("Solver sns-fast", "sns-fast"),)


def call_times(problems: ProblemSet, rounds: int) -> dict[str, list[float]]:
    """Wall times [s] of each call of :data:`CALLS` and :data:`SOLVER_CALLS`, interleaved on
    each problem (the Problem of the solves and the Solvers made beforehand)."""
    items = [(problem, _arrays(problem)) for problem in problems]
    calls = CALLS | {spec.label: _solver_call(Solver.for_stack(spec.method, problems[0].tasks, **spec.options))
                     for spec in SOLVER_CALLS}
    for call in calls.values():  # warm up (imports, sns-fast's compiled code) outside the timing
        call(*items[0])
    times: dict[str, list[float]] = {label: [] for label in calls}
    for problem, arrays in items:
        for _ in range(rounds):
            for label, call in calls.items():
                start = time.perf_counter_ns()
                call(problem, arrays)
                times[label].append((time.perf_counter_ns() - start) * 1e-9)
    return times


def call_ratios(count: int = 200, rounds: int = 3, seed: int = 0) -> pd.DataFrame:
    """Median wall time [us] of each call of :data:`CALLS` and :data:`SOLVER_CALLS` on
    ``count`` LWR [3, 1] problems, its ratio to the yardstick's, the target and whether it is met."""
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


#: The methods of :func:`warm_table`.
WARM_SPECS = (MethodSpec("daqp-hier", "daqp-hier"),
              MethodSpec("qp-cascade[proxqp]", "qp-cascade", {"backend": "proxqp"}))
#: The closed-loop run whose samples :func:`warm_table` solves: ``(scenario, controller)``.
WARM_RUN = ("S4", "sns-fast")


def run_problems(count: int) -> list[Problem]:
    """The problems of the first ``count`` samples of :data:`WARM_RUN`, consecutive states of
    one trajectory (:func:`~sns_vs_qp.closed_loop.simulation.sample_problems`)."""
    name, method = WARM_RUN
    return sample_problems(run_scenario(name, method, settings=replace(SETTINGS, max_time=count * SETTINGS.T)))


def warm_times(problems: Sequence[Problem], rounds: int) -> dict[str, dict[str, list]]:
    """Whole-call wall times and own solve times [s] of :data:`WARM_SPECS` through Solvers,
    one warm-started (``<label> warm``) and one with ``warm_start=None`` (``<label> cold``).

    One method after the other, ``rounds`` passes over the problems in order (new Solvers each
    pass, each called once untimed on the first problem); on each problem its two Solvers in turn, the first
    of them warm on even problems and cold on odd ones (neither always after the other). Also
    whether a warm call was made again cold (``extras["cold_retry"]``).

    Returns
    -------
    dict
        ``{"call": ..., "own": ..., "retry": ...}``, each a list per Solver label.
    """
    items = [_arrays(problem) for problem in problems]
    times: dict[str, dict[str, list]] = {"call": {}, "own": {}, "retry": {}}
    for spec in WARM_SPECS:
        label, method, options = spec.label, spec.method, spec.options
        if not _runs(method, options):
            continue
        starts = {f"{label} warm": options, f"{label} cold": {**options, "warm_start": None}}
        for key in times:
            times[key].update({name: [] for name in starts})
        for _ in range(rounds):
            solvers = [(name, Solver.for_stack(method, problems[0].tasks, **start)) for name, start in starts.items()]
            for _, solver in solvers:  # its first call (imports, the first answer to start from), untimed
                solver.solve(*items[0])
            for i, arrays in enumerate(items):
                for name, solver in solvers[:: 1 if i % 2 == 0 else -1]:
                    begin = time.perf_counter_ns()
                    solution = solver.solve(*arrays)
                    times["call"][name].append((time.perf_counter_ns() - begin) * 1e-9)
                    times["own"][name].append(solution.solve_time)
                    times["retry"][name].append(bool(solution.extras.get("cold_retry", False)))
    return times


def _runs(method: str, options: dict) -> bool:
    """Whether ``method`` is registered and its ``backend`` option, if any, installed."""
    return method in method_names() and ("backend" not in options or options["backend"] in installed_backends())


def warm_table(count: int = 200, rounds: int = 3) -> pd.DataFrame:
    """Median whole call and own solve time [us] of each method of :data:`WARM_SPECS`, warm
    and cold (:func:`warm_times`) on the problems of :func:`run_problems`, the ratios warm / cold,
    the warm calls made again cold, and whether the warm whole call is below the cold one."""
    times = warm_times(run_problems(count), rounds)
    rows = []
    for label in (spec.label for spec in WARM_SPECS):
        warm, cold = f"{label} warm", f"{label} cold"
        if warm not in times["call"]:
            continue
        row: dict = {"method": label}
        for key, name in (("call", "call"), ("own", "solve_time")):
            row[f"cold {name}"], row[f"warm {name}"] = (float(np.median(times[key][s])) * 1e6 for s in (cold, warm))
            row[f"warm / cold {name}"] = row[f"warm {name}"] / row[f"cold {name}"]
        rows.append({**row, "cold retries": sum(times["retry"][warm]),
                     "met": "yes" if row["warm call"] < row["cold call"] else "no"})
    return pd.DataFrame(rows)


def bench_specs() -> list[MethodSpec]:
    """sns-fast, sns, sns-optimal, daqp-hier, then qp-cascade on each installed backend."""
    specs = [MethodSpec(m, m) for m in ("sns-fast", "sns", "sns-optimal", "daqp-hier") if m in method_names()]
    return specs + [MethodSpec(f"qp-cascade[{b}]", "qp-cascade", {"backend": b}) for b in installed_backends()]


def interleaved_order(problems: Sequence[Problem], specs: list[MethodSpec], rounds: int) -> list[tuple]:
    """The calls ``(spec, problem)`` with the methods in turn on each problem, ``rounds`` times."""
    return [(spec, problem) for problem in problems for _ in range(rounds) for spec in specs]


def back_to_back_order(problems: Sequence[Problem], specs: list[MethodSpec], rounds: int) -> list[tuple]:
    """The calls ``(spec, problem)`` with one method on every problem in a row, then the next
    method, ``rounds`` times."""
    return [(spec, problem) for _ in range(rounds) for spec in specs for problem in problems]


def memory_pass(nbytes: int) -> Callable[[], object]:
    """A pass that reads and writes ``nbytes`` of memory of its own (a controller's other
    work between two calls; the array is allocated once, here)."""
    scratch = np.zeros(nbytes // 8)
    return lambda: np.add(scratch, 1.0, out=scratch)


def solve_times(calls: list[tuple], between: Callable[[], object] | None = None) -> dict[str, list[float]]:
    """Own solve times [s] per method label of ``calls``, made in their order, each spec first
    called once untimed (numba compilation, imports).

    Parameters
    ----------
    calls : ``(spec, problem)`` pairs, as :func:`interleaved_order` or :func:`back_to_back_order` make them.
    between : called before each call, untimed (:func:`memory_pass`); None: nothing.

    Returns
    -------
    dict
        The times of each spec's label, in the order of its calls.
    """
    specs = list({spec.label: spec for spec, _ in calls}.values())
    for spec in specs:
        spec(calls[0][1])
    times: dict[str, list[float]] = {spec.label: [] for spec in specs}
    for spec, problem in calls:
        if between is not None:
            between()
        times[spec.label].append(spec(problem).solve_time)
    return times


def interleaved_times(problems: ProblemSet, specs: list[MethodSpec], rounds: int,
                      between: Callable[[], object] | None = None) -> dict[str, list[float]]:
    """Solve times [s] per method label, the methods called in turn on each problem
    (:func:`interleaved_order`, :func:`solve_times`)."""
    return solve_times(interleaved_order(problems, specs, rounds), between)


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


#: The methods of :func:`loop_table`: the compiled SNS against the hierarchical DAQP.
LOOP_SPECS = (MethodSpec("sns-fast", "sns-fast"), MethodSpec("daqp-hier", "daqp-hier"))
#: The sweep's n of :func:`loop_sets` (its random stacks, ``benchmark.sweep.random_point``).
LOOP_N = (7, 14, 28)
#: The memory a controller's other work touches between two calls [bytes] (:func:`memory_pass`).
TOUCHED_BYTES = 4 * 1024 * 1024
#: The orders of the calls of :func:`loop_table`: ``(order, bytes touched between two calls)``.
LOOP_ORDERS = {
    "back-to-back": (back_to_back_order, 0),
    "interleaved": (interleaved_order, 0),
    "interleaved, 4 MB between": (interleaved_order, TOUCHED_BYTES),
}
#: The largest ratio ``sns-fast / daqp-hier`` of the medians of their own solve times, the
#: two ``interleaved``, per set of :func:`loop_sets` (docs/speed.md).
LOOP_TARGETS = {"lwr [3, 1]": 0.33, "n = 7": 0.5, "n = 14": 0.8}


def loop_sets(count: int, seed: int) -> dict[str, ProblemSet]:
    """The problems of :func:`loop_table`: ``count`` LWR [3, 1] problems and the sweep's
    random stacks at each n of :data:`LOOP_N`."""
    name, params = BENCH_SETS["lwr [3, 1]"]
    sets = {"lwr [3, 1]": make_set(name, count, seed, **params)}
    return sets | {f"n = {n}": random_point(n, count).problem_set(seed) for n in LOOP_N}


def tail_us(times: list[float]) -> dict[str, float]:
    """Median, p99.9 and max of ``times`` [s], in us."""
    return {"median": float(np.median(times)) * 1e6, "p99.9": float(np.percentile(times, 99.9)) * 1e6,
            "max": float(np.max(times)) * 1e6}


def loop_row(label: str, order: str, times: dict[str, list[float]]) -> dict:
    """One row of :func:`loop_table`: the tails of each method, the ratio of their medians,
    the target of :data:`LOOP_TARGETS` (interleaved only) and whether it is met."""
    fast, daqp = (spec.label for spec in LOOP_SPECS)
    row: dict = {"set": label, "order": order}
    for method in (fast, daqp):
        row.update({f"{method} {key}": value for key, value in tail_us(times[method]).items()})
    ratio = row[f"{fast} median"] / row[f"{daqp} median"]
    target = LOOP_TARGETS.get(label, np.nan) if order == "interleaved" else np.nan
    met = "-" if np.isnan(target) else ("yes" if ratio <= target else "no")
    return {**row, f"{fast} / {daqp}": ratio, "target": target, "met": met}


def loop_table(count: int = 200, rounds: int = 3, seed: int = 0) -> pd.DataFrame:
    """Own solve times [us] of ``sns-fast`` and ``daqp-hier`` on each set of
    :func:`loop_sets`, in each order of :data:`LOOP_ORDERS`.

    Parameters
    ----------
    count : problems per set.
    rounds : calls of each method on each problem, per order.
    seed : seed of the sets.

    Returns
    -------
    pandas.DataFrame
        One row per set and order (:func:`loop_row`).
    """
    rows = []
    for label, problems in loop_sets(count, seed).items():
        for order, (calls, touched) in LOOP_ORDERS.items():
            between = memory_pass(touched) if touched else None
            times = solve_times(calls(problems, list(LOOP_SPECS), rounds), between)
            rows.append(loop_row(label, order, times))
    return pd.DataFrame(rows)


def run_bench(count: int = 200, rounds: int = 3, seed: int = 0) -> dict[str, pd.DataFrame]:
    """The whole-call ratios (:func:`call_ratios`), the speed table of each set of
    :data:`BENCH_SETS`, :func:`loop_table`, then :func:`warm_table`, by title."""
    tables = {f"whole calls, lwr [3, 1], as multiples of {YARDSTICK}": call_ratios(count, rounds, seed)}
    specs = bench_specs()
    for label, (name, params) in BENCH_SETS.items():
        problems = make_set(name, count, seed, **params)
        tables[f"own solve times, {label}"] = speed_table(interleaved_times(problems, specs, rounds))
    tables["own solve times [us] in a loop, sns-fast against daqp-hier"] = loop_table(count, rounds, seed)
    tables[f"warm against cold starts through a Solver [us], the first samples of {' under '.join(WARM_RUN)}"] = (
        warm_table(count, rounds))
    return tables
