"""docs/results/qp-sets.md: the QP hierarchies on the random, lwr and hard sets (the measures of
tests/library/test_qp_hierarchies_on_the_sets.py, through the benchmark runner's rows), OSQP's
time limit on the hard set, and ``daqp-hier`` against the least-squares cascades."""

from __future__ import annotations

import time
from collections import Counter

import numpy as np
import pandas as pd
from joblib import Parallel, delayed

from sns_vs_qp import solve
from sns_vs_qp.benchmark.runner import measure, problem_rows, to_frame
from sns_vs_qp.benchmark.specs import MethodSpec, default_specs
from sns_vs_qp.methods.qp.cascade import reference_solution
from sns_vs_qp.methods.qp.daqp_hier import equal_row_norms
from sns_vs_qp.methods.registry import method_info
from sns_vs_qp.metrics import task_error
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.report.summary import per_problem
from sns_vs_qp.solution import NO_COMMAND, Status

from .common import Context, share, table

NAME, TITLE = "qp-sets", "QP hierarchies on the three sets"
SETS = ("random", "lwr", "hard")
DAQP = MethodSpec("daqp-hier", "daqp-hier")
#: OSQP's time limits tried on the hard set [s] (the first: the cascade's default).
OSQP_LIMITS = (0.1, 0.3, 1.0)
#: How close the task errors of ``qp-lexls`` and ``daqp-hier`` are taken as the same.
SAME_ERROR = 1e-5  # written 1e-05 on the page


def _chunk(name: str, items: list, cascades: int) -> tuple[pd.DataFrame, int]:
    """The runner's rows of ``daqp-hier`` on every problem of ``items`` and of qp-cascade on
    each backend on those of index under ``cascades``; and how many references are certified."""
    specs = default_specs(["qp-cascade"])
    promises = {spec.label: method_info(spec.method) for spec in [*specs, DAQP]}
    rows, certified = [], 0
    for i, problem in items:
        reference = reference_solution(problem)
        certified += reference.status != Status.FAILED
        measured = {spec.label: measure(spec, problem, 1) for spec in ([*specs, DAQP] if i < cascades else [DAQP])}
        rows += problem_rows(name, i, problem, reference, measured, promises)
    return to_frame(rows), certified


def set_answers(name: str, count: int, cascades: int, jobs: int) -> tuple[pd.DataFrame, int]:
    """Per problem and method (report.summary.per_problem) on the first ``count`` problems of
    the set ``name`` (default seed), and the references certified among them."""
    items = list(enumerate(make_set(name, count)))
    chunks = Parallel(n_jobs=jobs)(delayed(_chunk)(name, items[k:k + 50], cascades) for k in range(0, count, 50))
    return per_problem(pd.concat([frame for frame, _ in chunks], ignore_index=True)), sum(c for _, c in chunks)


def cascade_section(answers: dict, certified: dict, count: int, cascades: int) -> str:
    rows = []
    for label in [s.label for s in default_specs(["qp-cascade"])]:
        per = {name: a[a["method"] == label] for name, a in answers.items()}
        every = pd.concat(per.values())
        above = every[every["lex_gap"] > 0]
        where = ", ".join(f"{n}: {c}" for n, c in Counter(above["set"]).items())
        rows.append([label[len("qp-cascade["):-1], *(int(per[n]["status"].isin(NO_COMMAND).sum()) for n in SETS),
                     share(every["priority_kept"].mean()), f"{len(above)}" + (f" ({where})" if where else "")])
    return "\n".join([
        f"## Failures, priority and the reference (first {cascades} problems of each set, default seeds)\n",
        "Failed or timed out / priority kept / above the certified reference (lexicographic gap > 0 at the first "
        "level differing beyond `AGREE_TOL`), `qp-cascade` per backend:\n",
        table(["backend", *(f"{n} failed" for n in SETS), "priority kept", "above reference"], rows),
        "\nThe reference certifies " + ", ".join(f"{certified[n]} of the {count} {n}" for n in SETS) + " problems.",
    ])


def osqp_section(count: int, first: int) -> str:
    problems = list(make_set("hard", count))
    rows, causes = [], Counter()
    for limit in OSQP_LIMITS:
        statuses, calls = [], []
        for problem in problems:
            start = time.perf_counter()
            sol = solve(problem, "qp-cascade", backend="osqp", time_limit=limit)
            calls.append(time.perf_counter() - start)
            statuses.append(sol.status)
            if limit == OSQP_LIMITS[0] and not sol.has_command:
                level = next(lv for lv in sol.extras["levels"] if lv["status"] in NO_COMMAND)
                causes[level["raw_status"]] += 1
        solved = ~np.isin(statuses, list(NO_COMMAND))
        rows.append([f"{limit:g} s" + (" (the default)" if limit == OSQP_LIMITS[0] else ""), f"{solved.mean():.3f}",
                     f"{solved[:first].mean():.3f}", f"{np.mean(calls) * 1e3:.0f} ms",
                     f"{np.median(calls) * 1e3:.0f} ms"])
    failed = sum(causes.values())
    why = ", ".join(f"{c} `{cause}`" for cause, c in causes.most_common())
    return "\n".join([
        "## OSQP on the hard set: time limit\n",
        f"`qp-cascade[osqp]` with its `time_limit` on the first {count} problems of `make_set(\"hard\", {count})`, "
        "counted as `tests/library/test_qp_hierarchies_on_the_sets.py` counts (failed or timeout); whole-call time "
        "per problem, one process (the means move with the load):\n",
        table(["time limit", f"solved ({count})", f"solved (first {first})", "mean call", "median call"], rows),
        f"\nOf the {failed} problems failed at {OSQP_LIMITS[0]:g} s, the first level without a command says: "
        f"{why or 'none'} (OSQP's own words).",
    ])


def daqp_section(answers: dict, count: int) -> str:
    lines = ["## `daqp-hier` and DAQP's soft weight\n"]
    dishonest = []
    for name in SETS:
        a = answers[name]
        dishonest += [(name, r) for _, r in a[(a["method"] == DAQP.label) & ~a["honest"]].iterrows()]
    problems = {name: make_set(name, count) for name in {n for n, _ in dishonest}}
    for name, r in dishonest:
        problem = problems[name][int(r["problem_id"])]
        J, _ = equal_row_norms(problem.tasks[0].J, problem.tasks[0].xdd)
        sigma = np.linalg.svd(J, compute_uv=False).min()
        lines.append(f"- {r['problem']}: the `{r['honesty_clause']}` clause fails (the smallest singular value of "
                     f"the first task in unit size {sigma:.1e}, its square {sigma**2:.0e}).")
    if not dishonest:
        lines.append(f"- `daqp-hier` is honest on every one of the {count} problems of each set.")
    same = lexls_against_daqp(min(count, 300))
    lines.append(f"- On the first {same['count']} `random` problems, `qp-lexls` gives the same task errors per "
                 f"level as `daqp-hier` to {SAME_ERROR:.0e} on " + ", ".join(
                     f"{same[b]} ({b})" for b in ("clarabel", "quadprog")) + " problems.")
    return "\n".join(lines)


def lexls_against_daqp(count: int) -> dict:
    """On the first ``count`` random problems: how many give ``qp-lexls`` on clarabel and on
    quadprog the task errors of ``daqp-hier`` to :data:`SAME_ERROR` at every level."""
    out = {"count": count}
    problems = make_set("random", count)
    daqp = [[task_error(t, solve(p, "daqp-hier").qdd) for t in p.tasks] for p in problems]
    for backend in ("clarabel", "quadprog"):
        out[backend] = sum(
            np.allclose([task_error(t, solve(p, "qp-lexls", backend=backend).qdd) for t in p.tasks], e,
                        rtol=0.0, atol=SAME_ERROR) for p, e in zip(problems, daqp))
    return out


def make(ctx: Context) -> None:
    count, cascades = ctx.count(1000, 40), ctx.count(200, 20)
    answers, certified = {}, {}
    for name in SETS:
        answers[name], certified[name] = set_answers(name, count, cascades, ctx.jobs)
        print(f"{name}: done", flush=True)
    ctx.write(NAME, TITLE, [
        "The measures of `tests/library/test_qp_hierarchies_on_the_sets.py` (which asserts the rates on 1,000 "
        "problems per set), as the benchmark runner takes them (`runner.problem_rows`). The times are of the "
        "machine's load of the day.",
        cascade_section(answers, certified, count, cascades),
        osqp_section(count, cascades),
        daqp_section(answers, count),
    ])
