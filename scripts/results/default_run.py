"""docs/results/default-run.md: the time of ``python -m sns_vs_qp run``, phase by phase (its
``run.json``), and where its processor time goes (its results and Table I's files)."""

from __future__ import annotations

import json
import os
import re
import time

import numpy as np
import pandas as pd

from sns_vs_qp.benchmark.main_job import SEED
from sns_vs_qp.methods.qp.cascade import reference_solution
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.report.summary import per_problem

from .common import Context, run_package, table

NAME, TITLE = "default-run", "The default run's time"
#: The phases of run.json, in the order run, and their words.
PHASES = {"sets_s": "sets", "closed_loop_s": "Table I (closed loop)", "benchmark_s": "benchmark",
          "sweep_s": "quick sweep"}


def phase_table(meta: dict, took: float, yardstick: float) -> str:
    phases = meta["phases"]
    rows = [[words, f"{phases[key]:.1f}"] for key, words in PHASES.items() if key in phases]
    rows.append(["report and start-up", f"{took - sum(phases.values()):.1f}"])
    rows.append(["whole run (`took`)", f"{took:.1f}"])
    return "\n".join([
        table(["phase [s]", f"this run, yardstick {yardstick:.0f} us"], rows),
        f"\nThe run's yardstick is the median of its results' `yardstick_time` (each worker's); the machine has "
        f"{os.cpu_count()} cores.",
    ])


def benchmark_time(results: pd.DataFrame) -> str:
    problems = per_problem(results)
    spent = (problems["call_time"] * problems["repeats"]).groupby(problems["method"]).sum().sort_values(ascending=False)
    parts = ", ".join(f"`{method}` {seconds:.1f} s" for method, seconds in spent.items())
    return (f"- Benchmark: {spent.sum():.0f} s of timed whole calls (median call times the timed calls, summed over "
            f"the problems): {parts}.")


def reference_time(sets: list[str], count: int) -> str:
    costs = []
    for name in sets:
        problems = make_set(name, count, SEED)
        start = time.perf_counter()
        for problem in problems:
            reference_solution(problem)
        costs.append(f"{(time.perf_counter() - start) / count * 1e3:.1f} ms on {name}")
    return (f"- The certified reference, once per problem and set: {', '.join(costs)} a problem (the first {count} "
            "problems of each set, in this process).")


def closed_loop_time(folder) -> str:
    path = folder / "closed_loop" / "table_one.parquet"
    if not path.exists():
        return "- Table I: not run (`--quick` leaves out the closed loop)."
    runs = pd.read_parquet(path)
    meta = json.loads((folder / "closed_loop" / "meta.json").read_text())
    horizon = {name: min(s["max_time"], meta["as_stated_horizon"]) if name == "paper" else s["max_time"]
               for name, s in meta["presets"].items()}
    simulated = np.where(runs["finished"], runs["T_tot"], runs["preset"].map(horizon))
    runs = runs.assign(loop_s=simulated / runs["real_time_factor"])
    spent = runs.groupby("method")["loop_s"].sum().sort_values(ascending=False)
    return (f"- Table I, {len(runs)} runs: {spent.sum():.0f} s of loops (simulated time over the real-time factor): "
            + ", ".join(f"`{method}` {seconds:.1f} s" for method, seconds in spent.items()) + ".")


def make(ctx: Context) -> None:
    folder = ctx.scratch / "default-run"
    words = ["run", "--no-progress", "--out", str(folder)]
    done = run_package(["run", "--quick", *words[1:]] if ctx.quick else words)
    took = float(re.search(r"took ([0-9.]+) s", done["stdout"]).group(1))
    meta = json.loads((folder / "run.json").read_text())
    results = pd.read_parquet(folder / "results.parquet")
    yardstick = float(np.median(results["yardstick_time"])) * 1e6
    command = "python -m sns_vs_qp run" + (" --quick" if ctx.quick else "")
    ctx.write(NAME, TITLE, [
        f"`{command}` in a process of its own, numba's cache filled; the phases are `run.json`'s `phases`, "
        "the whole run what the command printed (`took`).",
        f"The run: {meta['settings_text']}" + ("; Table I with both presets" if "closed_loop" in meta else "")
        + ("; the quick sweep" if "sweep_folder" in meta else "") + ".",
        phase_table(meta, took, yardstick),
        "## Where the processor time goes\n\n" + "\n".join([
            closed_loop_time(folder), benchmark_time(results),
            reference_time([s for s in meta["sets"] if s != "paper-4r"], ctx.count(30, 5))]),
    ])
