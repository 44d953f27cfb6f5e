"""The QP tables of the docs, as Markdown: the backends' accuracy options, and per method and
backend the agreement with the exact reference on seeded random problems.

    python scripts/agreement_table.py [--count 1000] [--seed 2027] [--output FILE]

Every registered method runs once per problem, the methods that take a ``backend`` once
per installed QP backend; each answer is compared with
:func:`sns_vs_qp.methods.qp.cascade.reference_solution` (the exact, certified cascade).
Columns:

- *agree*: every scale within 1e-4 of the reference's (the test's criterion);
- *agree (1e-6)*: every scale and task error within AGREE_TOL (the results' ``agree`` column);
- *suboptimal* / *above*: the lexicographic scale gap (the first level that differs beyond
  AGREE_TOL decides) below / above 0, on the levels that compare
  (:func:`~sns_vs_qp.methods.qp.cascade.comparable_levels`); *above* is 0 for a correct
  reference;
- *failed*: status ``failed`` or ``timeout`` on a level the reference solved (DAQP through
  qpsolvers reports an infeasible level as failed; a level the reference proves infeasible
  is no failure);
- *median time*: the median over the problems of ``Solution.solve_time`` (the method's or
  the backends' own time, one call per problem).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from sns_vs_qp.methods import method_names, method_options, solve
from sns_vs_qp.methods.qp.backends import BACKENDS, installed_backends
from sns_vs_qp.methods.qp.cascade import REFERENCE_BACKEND, comparable_levels, reference_solution
from sns_vs_qp.metrics import agrees, lexicographic_gap, task_errors
from sns_vs_qp.problem_sets.random import random_set
from sns_vs_qp.solution import NO_COMMAND
from sns_vs_qp.tolerances import AGREE_TOL, QP_TIME_LIMIT

SCALE_TOL = 1e-4


def accuracy_table() -> str:
    """The backend table of methods.qp.backends.BACKENDS as Markdown."""
    lines = [
        "| backend | accuracy options (own names) | other options | matrices | time limit | warm start |",
        "|---|---|---|---|---|---|",
    ]
    for b in BACKENDS.values():
        accuracy = ", ".join(f"`{k}={v:g}`" if not isinstance(v, bool) else f"`{k}={v}`" for k, v in b.accuracy.items())
        fixed = ", ".join(f"`{k}={v}`" for k, v in b.fixed.items()) or "-"
        limit = f"`{b.time_limit_option}={QP_TIME_LIMIT:g}`" if b.time_limit_option else "none"
        lines.append(
            f"| {b.name} | {accuracy or 'none (exact active set, no tolerance)'} | {fixed} "
            f"| {'CSC' if b.sparse else 'dense'} | {limit} | {'yes' if b.warm_start else 'no'} |"
        )
    return "\n".join(lines)


def method_runs() -> list[tuple[str, str, dict]]:
    """``(method, backend label, options)`` for every registered method and backend."""
    runs = []
    for name in method_names():
        if "backend" in method_options(name):
            runs += [(name, b, {"backend": b}) for b in installed_backends()]
        else:
            runs.append((name, "-", {}))
    return runs


def failed_where_solved(solution, reference) -> bool:
    """``failed`` or ``timeout`` on a level the reference solved (the whole problem for a
    method without levels in its extras)."""
    if solution.has_command:
        return False
    levels = solution.extras.get("levels")
    return levels is None or any(
        level["status"] in NO_COMMAND and ref["status"] == "optimal"
        for level, ref in zip(levels, reference.extras["levels"])
    )


def agreement_numbers(problems, references, solutions) -> dict:
    """The shares of the columns (module docstring) over ``problems`` and the median time [us]:
    keys ``agree``, ``agree_strict``, ``suboptimal``, ``above``, ``failed`` (shares in [0, 1])
    and ``median_us``."""
    agree = agree_strict = suboptimal = above = failed = 0
    for p, ref, sol in zip(problems, references, solutions):
        agree += bool(np.max(np.abs(sol.scales - ref.scales)) <= SCALE_TOL)
        errors, ref_errors = task_errors(p, sol.qdd), task_errors(p, ref.qdd)
        agree_strict += all(agrees(s, r) for s, r in zip(sol.scales, ref.scales)) and all(
            agrees(e, r, r) for e, r in zip(errors, ref_errors)
        )
        k = comparable_levels(p, ref)
        gap, _ = lexicographic_gap(sol.scales[:k], ref.scales[:k])
        suboptimal += gap < 0.0
        above += gap > 0.0
        failed += failed_where_solved(sol, ref)
    n = len(problems)
    return {"agree": agree / n, "agree_strict": agree_strict / n, "suboptimal": suboptimal / n, "above": above / n,
            "failed": failed / n, "median_us": float(np.median([s.solve_time for s in solutions]) * 1e6)}


def agreement_rows(count: int, seed: int, log) -> list[dict]:
    """One row per method and backend (the reference's first): ``method``, ``backend`` and
    :func:`agreement_numbers` on ``random_set(count, seed)``; ``log`` gets a line per method."""
    problems = list(random_set(count=count, seed=seed))
    start = time.perf_counter()
    references = [reference_solution(p) for p in problems]
    log(f"reference: {time.perf_counter() - start:.1f} s")
    rows = [{"method": "qp-cascade (exact, reference)", "backend": REFERENCE_BACKEND,
             **agreement_numbers(problems, references, references)}]
    for name, backend, options in method_runs():
        start = time.perf_counter()
        solutions = [solve(p, name, **options) for p in problems]
        log(f"{name} {backend}: {time.perf_counter() - start:.1f} s")
        rows.append({"method": name, "backend": backend, **agreement_numbers(problems, references, solutions)})
    return rows


def agreement_markdown(rows: list[dict], count: int, seed: int) -> str:
    """The rows of :func:`agreement_rows` as a Markdown table, under a line saying what they are."""
    lines = [
        f"{count} problems of `random_set(count={count}, seed={seed})`; reference: "
        f"`qp-cascade[{REFERENCE_BACKEND},exact]`; agree (1e-6): scales and task errors within "
        f"AGREE_TOL = {AGREE_TOL:g} (relative to 1 + the reference's error for task errors).",
        "",
        "| method | backend | agree (scales 1e-4) | agree (1e-6) | suboptimal | above reference | failed | "
        "median time [us] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    lines += [f"| {r['method']} | {r['backend']} | {r['agree']:.1%} | {r['agree_strict']:.1%} | {r['suboptimal']:.1%} "
              f"| {r['above']:.1%} | {r['failed']:.1%} | {r['median_us']:.0f} |" for r in rows]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=2027)
    parser.add_argument("--output", type=Path, help="write the Markdown here instead of stdout")
    args = parser.parse_args(argv)

    def log(message: str) -> None:
        print(message, file=sys.stderr, flush=True)

    text = "\n\n".join(
        ["### QP backends", accuracy_table(), "### Agreement with the exact reference",
         agreement_markdown(agreement_rows(args.count, args.seed, log), args.count, args.seed)]
    ) + "\n"
    if args.output:
        args.output.write_text(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
