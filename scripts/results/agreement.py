"""docs/results/agreement.md: every method against the certified reference on seeded random
problems, and the backends' options (scripts/agreement_table.py's functions)."""

from __future__ import annotations

import numpy as np
from agreement_table import accuracy_table, agreement_markdown, agreement_rows

from sns_vs_qp.methods import solve
from sns_vs_qp.problem_sets.random import random_set

from .common import Context

NAME, TITLE = "agreement", "Agreement with the certified reference"
#: The seed of the problems, and how many of them proxqp solves twice.
SEED, TWICE = 2027, 300


def proxqp_twice(count: int, seed: int) -> tuple[int, int]:
    """The first ``count`` problems solved twice in this process by ``qp-cascade`` on proxqp:
    how many scale vectors differ, and how many statuses."""
    problems = list(random_set(count=count, seed=seed))
    first, second = ([solve(p, "qp-cascade", backend="proxqp") for p in problems] for _ in range(2))
    scales = sum(not np.array_equal(a.scales, b.scales) for a, b in zip(first, second))
    return scales, sum(a.status != b.status for a, b in zip(first, second))


def notes(rows: list[dict], twice: tuple[int, int], count: int) -> str:
    cascade = [r for r in rows if r["method"] == "qp-cascade"]
    failing = ", ".join(f"{r['backend']} {r['failed']:.1%}" for r in cascade if r["failed"] > 0) or "none"
    whole = ", ".join(r["backend"] for r in cascade if r["agree_strict"] == 1.0) or "none"
    drop = ", ".join(f"{r['backend']} {r['agree'] - r['agree_strict']:.1%}" for r in cascade
                     if r["agree_strict"] < r["agree"])
    above = [f"{r['backend']} {r['above']:.1%}" for r in cascade if r["above"] > 0]
    differ = (f"give {twice[0]} scale vectors that differ and {twice[1]} statuses that differ"
              if any(twice) else "give the same scales and statuses")
    return "\n".join([
        "## Notes on these numbers\n",
        "- `qp-cascade` is above the reference on " + (", ".join(above) if above else "no problem and no backend")
        + f". *suboptimal* and *failed* are the backends' misses; failed: {failing}. Agreeing on every problem "
        f"(1e-6): {whole}.",
        (f"- *agree (1e-6)* below *agree (scales 1e-4)* ({drop}) is a task error that moves by more than 1e-6 "
         "where a level below is ill-conditioned." if drop else
         "- *agree (1e-6)* equals *agree (scales 1e-4)* on every backend of `qp-cascade`."),
        "- For `qp-lexls`, `daqp-hier` and `tp-clip`, *suboptimal* and *above* are not meaningful: their scales "
        "are fitted to commands that do not keep the task direction.",
        f"- proxqp run to run: the same {count} problems twice in one process {differ}.",
    ])


def make(ctx: Context) -> None:
    count = ctx.count(1000, 40)
    rows = agreement_rows(count, SEED, print)
    twice_count = min(count, TWICE)
    twice = proxqp_twice(twice_count, SEED)
    ctx.write(NAME, TITLE, [
        "Each method once per problem, the methods with a `backend` once per installed QP backend, each answer "
        "compared with `reference_solution` (the exact, certified cascade). The times are the methods' own, one "
        "call per problem, and move with the machine's load; the rates do not. What the columns mean: the "
        "docstring of `scripts/agreement_table.py`; how to read them: [qp.md](../qp.md), \"Comparing with the "
        "reference\".",
        "## QP backends\n\nPrinted from `sns_vs_qp.methods.qp.backends.BACKENDS`, the one place that knows the "
        "backends.\n\n" + accuracy_table(),
        "## Agreement with the exact reference\n\n" + agreement_markdown(rows, count, SEED),
        notes(rows, twice, twice_count),
    ])
