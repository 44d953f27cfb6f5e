"""Time ``sns`` against ``sns-fast``: interleaved (A B A B ...) in one process.

Each problem is solved ``--repeat`` times by each method in turn, and the median of its
``solve_time`` is kept (docs/design.md, metrics); the table gives the median and the 99th
percentile of those over the set, and the ratios ``sns / sns-fast``. ``sns-fast`` is
compiled (or loaded from numba's cache) and warmed up before the first measurement.

    python scripts/time_sns.py                          # 1,000 random problems
    python scripts/time_sns.py --set lwr --count 300    # KUKA LWR IV, levels [3, 1] (7 dof)
"""

from __future__ import annotations

import argparse

import numpy as np

from sns_vs_qp import solve
from sns_vs_qp.methods.sns.fast import load_kernel
from sns_vs_qp.problem_sets.random import random_set

METHODS = ("sns", "sns-fast")


def problems(name: str, count: int, seed: int):
    """The problems of the set ``name``: ``random``, or ``lwr`` with levels [3, 1]."""
    if name == "lwr":
        from sns_vs_qp.problem_sets.lwr import lwr_set

        return list(lwr_set(count=count, seed=seed, share_damping=0.0))
    return list(random_set(count=count, seed=seed))


def interleaved(problem_list, repeat: int) -> dict[str, np.ndarray]:
    """Per method, the median over ``repeat`` calls of each problem's ``solve_time`` [s]."""
    times = {m: np.empty((len(problem_list), repeat)) for m in METHODS}
    build = np.empty(len(problem_list))
    for i, problem in enumerate(problem_list):
        for r in range(repeat):
            for method in METHODS:
                sol = solve(problem, method)
                times[method][i, r] = sol.solve_time
                if method == "sns-fast":
                    build[i] = sol.extras["build_time"]
    medians = {m: np.median(t, axis=1) for m, t in times.items()}
    medians["sns-fast build"] = build
    return medians


def timed_set(set_name: str, count: int, seed: int, repeat: int) -> tuple[list, dict[str, np.ndarray]]:
    """The problems of :func:`problems` and their :func:`interleaved` medians, ``sns-fast``
    loaded and both methods warmed up on the first 20 problems beforehand."""
    load_kernel()
    problem_list = problems(set_name, count, seed)
    for problem in problem_list[:20]:  # warm caches of both methods
        for method in METHODS:
            solve(problem, method)
    return problem_list, interleaved(problem_list, repeat)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", choices=("random", "lwr"), default="random")
    parser.add_argument("--count", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()

    problem_list, medians = timed_set(args.set, args.count, args.seed, args.repeat)
    sizes = sorted({p.sizes for p in problem_list}, key=len)
    print(f"set {args.set}: {len(problem_list)} problems, n {min(p.n for p in problem_list)}-"
          f"{max(p.n for p in problem_list)}, {len(sizes)} level layouts, {args.repeat} repeats, interleaved")
    print(f"{'method':<16}{'median us':>12}{'p99 us':>12}")
    for name, t in medians.items():
        print(f"{name:<16}{np.median(t) * 1e6:12.1f}{np.percentile(t, 99) * 1e6:12.1f}")
    slow, fast = medians["sns"], medians["sns-fast"]
    print(f"ratio sns / sns-fast: medians {np.median(slow) / np.median(fast):.1f}, "
          f"p99 {np.percentile(slow, 99) / np.percentile(fast, 99):.1f}, "
          f"median of per-problem ratios {np.median(slow / fast):.1f}")


if __name__ == "__main__":
    main()
