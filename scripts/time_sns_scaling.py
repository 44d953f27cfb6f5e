"""Time ``sns-fast`` against ``daqp-hier`` over the number of joints, interleaved in one process.

The random stacks of docs/speed.md ("The compiled SNS"): for each n, 2 to 4 task levels of
sizes 1 to max(1, n // 6), a box of half-width 0.5 to 5, half of the problems feasible at a
known scale (``xdd_k = J_k qdd* / s``, ``qdd*`` in the box, s in [0.2, 1]), half conflicting
(desired accelerations four times what the box allows). Problem i of size n draws from
``numpy.random.default_rng([seed, n, i])``.

Each problem is solved ``--repeat`` times by each method in turn (A B A B ...) and the median
of its ``solve_time`` is kept; the table gives the median of those over the problems, and
the ratio ``sns-fast / daqp-hier`` (the target: at most 1). ``--check`` also solves each
problem with ``sns`` and prints the largest difference of scales.

    python scripts/time_sns_scaling.py                        # n = 7, 14, 28, 56, 100
    python scripts/time_sns_scaling.py --n 56 100 --count 20 --check
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sns_vs_qp import solve, warm_up
from sns_vs_qp.problem import Problem, Task

METHODS = ("sns-fast", "daqp-hier")


def scaling_problem(n: int, index: int, seed: int = 0) -> Problem:
    """Problem ``index`` of the random stacks with n joints (module docstring)."""
    rng = np.random.default_rng([seed, n, index])
    levels = int(rng.integers(2, 5))
    sizes = [int(rng.integers(1, max(1, n // 6) + 1)) for _ in range(levels)]
    width = rng.uniform(0.5, 5.0)
    lower, upper = -width * rng.uniform(0.5, 1.5, n), width * rng.uniform(0.5, 1.5, n)
    Js = [rng.standard_normal((m, n)) for m in sizes]
    if index % 2 == 0:
        scale = rng.uniform(0.2, 1.0)
        qdd_star = rng.uniform(lower, upper)
        xdds = [J @ qdd_star / scale for J in Js]
    else:
        xdds = [4.0 * width * (J @ rng.standard_normal(n)) for J in Js]
    tasks = tuple(Task(J=J, xdd=x, name=f"task{k + 1}") for k, (J, x) in enumerate(zip(Js, xdds)))
    return Problem(tasks=tasks, lower=lower, upper=upper, name=f"scaling-{seed}-{n}-{index}")


def interleaved(problems, repeat: int) -> dict[str, np.ndarray]:
    """Per method, the median over ``repeat`` calls of each problem's ``solve_time`` [s]."""
    times = {m: np.empty((len(problems), repeat)) for m in METHODS}
    for i, problem in enumerate(problems):
        for r in range(repeat):
            for method in METHODS:
                times[method][i, r] = solve(problem, method).solve_time
    return {m: np.median(t, axis=1) for m, t in times.items()}


def scaling_row(n: int, count: int, seed: int, repeat: int, check: bool = False) -> dict:
    """At n joints, over ``count`` problems: ``n``, the medians [us] of ``sns-fast`` and
    ``daqp-hier`` (:func:`interleaved`, after three problems of warm-up), their ``ratio``,
    the median ``passes`` of ``sns-fast`` and, with ``check``, ``gap``: the largest difference
    of scales from ``sns`` (else NaN)."""
    problems = [scaling_problem(n, i, seed) for i in range(count)]
    for problem in problems[:3]:
        for method in METHODS:
            solve(problem, method)
    medians = interleaved(problems, repeat)
    fast, daqp = np.median(medians["sns-fast"]) * 1e6, np.median(medians["daqp-hier"]) * 1e6
    passes = float(np.median([solve(p, "sns-fast").iterations for p in problems]))
    gap = max(np.max(np.abs(solve(p, "sns").scales - solve(p, "sns-fast").scales)) for p in problems) if check \
        else np.nan
    return {"n": n, "sns-fast": fast, "daqp-hier": daqp, "ratio": fast / daqp, "passes": passes, "gap": gap}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[7, 14, 28, 56, 100])
    parser.add_argument("--count", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--check", action="store_true", help="compare the scales with those of sns")
    args = parser.parse_args()

    start = time.perf_counter()
    warm_up("sns-fast")
    print(f"sns-fast loaded in {time.perf_counter() - start:.1f} s")
    header = f"{'n':>4}{'sns-fast us':>14}{'daqp-hier us':>14}{'ratio':>8}{'passes':>8}"
    print(header + "  max |ds| vs sns" * args.check)
    for n in args.n:
        row = scaling_row(n, args.count, args.seed, args.repeat, args.check)
        line = f"{n:>4}{row['sns-fast']:14.1f}{row['daqp-hier']:14.1f}{row['ratio']:8.2f}{row['passes']:8.0f}"
        if args.check:
            line += f"  {row['gap']:.1e}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
