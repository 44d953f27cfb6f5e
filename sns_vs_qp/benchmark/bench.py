"""``python -m sns_vs_qp bench``: the speed benchmark, timings interleaved in one process.

On each problem the methods are called in turn, ``A B C ... A B C ...`` for ``rounds``
rounds, so that they share the machine's state (caches, clock, load) as evenly as one
process allows. The time kept is each method's own ``solve_time`` (problem conversion
and matrix building excluded, see ``extras["build_time"]``). The table gives medians, p99
and the ratios to ``sns-fast``; speed is measured here, never asserted in a test.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..methods import methods
from ..methods.qp.backends import installed_backends
from ..problem_sets import ProblemSet, make_set
from .runner import MethodSpec

#: The method every ratio is taken against.
BASELINE = "sns-fast"

#: The sets of the speed benchmark: LWR problems with levels [3, 1] (end effector, elbow y;
#: the issue's anchor case) and the random set.
BENCH_SETS = {"lwr [3, 1]": ("lwr", {"share_damping": 0.0}), "random": ("random", {})}


def bench_specs() -> list[MethodSpec]:
    """sns-fast, sns, sns-optimal, daqp-hier, then qp-cascade on each installed backend."""
    specs = [MethodSpec(m, m) for m in ("sns-fast", "sns", "sns-optimal", "daqp-hier") if m in methods()]
    return specs + [MethodSpec(f"qp-cascade[{b}]", "qp-cascade", {"backend": b}) for b in installed_backends()]


def interleaved_times(problems: ProblemSet, specs: list[MethodSpec], rounds: int) -> dict[str, list[float]]:
    """Solve times [s] per method label, the methods called in turn on each problem."""
    times: dict[str, list[float]] = {s.label: [] for s in specs}
    for spec in specs:  # warm up (numba compilation, the QP watchdog's worker) outside the timing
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
    """The speed table of each set of :data:`BENCH_SETS`."""
    specs = bench_specs()
    tables = {}
    for label, (name, params) in BENCH_SETS.items():
        problems = make_set(name, count, seed, **params)
        tables[label] = speed_table(interleaved_times(problems, specs, rounds))
    return tables
