"""docs/results/closed-loop.md: Table I as stated over the paper's 8 s (scripts/table_one.py's
functions), why no run finishes (scripts/hexagon_capability.py, closed_loop.reach), the study
read (from table_one_study's files), the QP controller, and what the loop costs."""

from __future__ import annotations

import json
import time
import timeit
from dataclasses import replace

import numpy as np
import pandas as pd
from hexagon_capability import hexagon_numbers
from table_one import HEADER, markdown_row, summaries
from table_one_study import candidates

from sns_vs_qp import Solver, shape_bounds
from sns_vs_qp.closed_loop.reach import RANGE_MARGIN, first_unreachable_vertex
from sns_vs_qp.closed_loop.scenarios import CALIBRATED, DEG, PRESETS, SCENARIOS, SETTINGS
from sns_vs_qp.closed_loop.simulation import RobotAtSample, run_scenario
from sns_vs_qp.closed_loop.table_one import (
    QP_CONTROLLER,
    TABLE_I_SCENARIOS,
    controllers,
    paper_controller,
    table_one_plan,
    write_table_one,
)
from sns_vs_qp.robots import LWR4, POSITION
from sns_vs_qp.robots.lwr4 import Q0
from sns_vs_qp.robots.state import frame_rows

from .common import ROOT, Context, table, us

NAME, TITLE = "closed-loop", "Closed loop: Table I as obtained, and what the loop costs"
#: The methods of the loop's speed, on S4.
LOOP_METHODS = (("sns", {}), ("sns-fast", {}), ("sns-optimal", {}), ("tp-clip", {}), ("tp-scaled", {}), QP_CONTROLLER)


def _label(method: str, options: dict) -> str:
    return f"{method} ({options['backend']})" if "backend" in options else method


def as_stated(ctx: Context, max_time: float) -> str:
    runs = [(name, method, options) for name in TABLE_I_SCENARIOS for _, method, options in controllers(name)]
    rows = summaries(runs, replace(PRESETS["paper"], max_time=max_time), ctx.jobs)
    finished = sum(r["finished"] for r in rows)
    return "\n".join([
        f"## As stated: the {max_time:g}-s rows\n",
        f"Every controller of Table I (`closed_loop.table_one.controllers`: the paper's method of each scenario, "
        f"`sns-fast` standing for `sns`; the QP cascade on DAQP; `sns-fast[optimal]`, `sns-optimal`'s answers) at "
        f"the preset `paper` over {max_time:g} s, with `scripts/table_one.py`'s functions. The main job's report "
        "shows these rows over their first second (`AS_STATED_HORIZON`).\n",
        HEADER, *(markdown_row(r) for r in rows),
        f"\n{finished} of the {len(rows)} runs finish. At the calibrated preset the rows of every controller are in "
        "[table_one_study.md](table_one_study.md), \"The preset, every controller\".",
    ])


def why(quick: bool, max_time: float) -> str:
    h = hexagon_numbers(0, *((2, 2) if quick else (12, 8)))
    spread = {key: f"{np.nanmin(h[key]):.2f} / {np.nanmedian(h[key]):.2f} / {np.nanmax(h[key]):.2f}"
              for key in ("a_side", "a_any")}
    close = ", ".join(f"{t:.2f} s at epsilon = {eps * 100:g} cm" for eps, t, _ in h["close"])
    method, options = paper_controller("S2")
    run = run_scenario("S2", method, settings=replace(SETTINGS, max_time=max_time), **options).trajectory
    first = run[run["target"] == run["target"].iloc[0]]
    peak = first["ee_speed"].idxmax()
    missed = first_unreachable_vertex(SETTINGS)
    return "\n".join([
        "## Why no run finishes\n",
        f"- `python scripts/hexagon_capability.py`{' (at --quick: 2 restarts, 2 points a side)' if quick else ''}: at "
        f"{h['configurations']} IK configurations on the six sides of the hexagon, the largest acceleration along "
        f"the side is {spread['a_side']} m/s^2 (min / median / max) and the largest `|J qdd|` in any direction "
        f"{spread['a_any']} m/s^2. A point mass driven by eqs. (15)-(16) finishes within Table I's S2 T_tot from "
        f"|xdd| <= {h['a_for_paper']:.2f} m/s^2 on; an ideal follower's T_tot is {close}.",
        f"- S2 with `{method}` (`sns`'s answers) as stated, over {max_time:g} s: median scale of the first task "
        f"{run['scale_1'].median():.2g}, {(run['scale_1'] < 0.01).mean():.1%} of the samples below 0.01; on the "
        f"first leg the end effector's speed peaks at {first.loc[peak, 'ee_speed']:.2f} m/s where eq. (15) asks for "
        f"{first.loc[peak, 'V_h']:.2f} m/s, and e_d reaches {run['e_d'].max():.2f} rad.",
        f"- With every joint {RANGE_MARGIN / DEG:g} deg inside its range, bounded least squares from 10 starts "
        + (f"finds no configuration at vertex {missed} of the paper's placement (`closed_loop.reach`)."
           if missed is not None else "reaches every vertex of the paper's placement."),
    ])


def _study_files(ctx: Context):
    folder = ctx.out if (ctx.out / "table_one_study.jsonl").exists() else ROOT / "docs" / "results"
    screen = pd.read_csv(folder / "table_one_study.csv")
    runs = pd.DataFrame([json.loads(line) for line in (folder / "table_one_study.jsonl").read_text().splitlines()])
    return folder, screen, runs


def _at(frame: pd.DataFrame, settings) -> pd.DataFrame:
    dy, dz = settings.hexagon_shift
    return frame[np.isclose(frame["dy"], dy) & np.isclose(frame["dz"], dz)
                 & np.isclose(frame["epsilon"], settings.epsilon)
                 & np.isclose(frame["a_max_factor"], settings.a_max_factor)]


def study_read(ctx: Context) -> str:
    folder, screen, runs = _study_files(ctx)
    placements = screen[["dy", "dz"]].drop_duplicates()
    moved = placements[(placements["dy"] != 0) | (placements["dz"] != 0)].iloc[0]
    shift = (moved["dy"], moved["dz"])  # the reachable placement the study found
    shifted = screen[np.isclose(screen["dy"], shift[0]) & np.isclose(screen["dz"], shift[1])]
    lines = [f"## The study, read ([table_one_study.md](table_one_study.md), read from "
             f"`{folder.relative_to(ROOT)}/table_one_study.csv` and `.jsonl`)\n"]
    for eps, rows in shifted.groupby("epsilon"):
        done = rows.groupby("a_max_factor")["finished"].all()
        from_on = next((f for f in done.index if done[done.index >= f].all()), None)
        late = rows[rows["a_max_factor"] >= 8.0]["T_tot"]
        smallest = " (the smallest screened)" if from_on == done.index.min() else ""
        lines.append(f"- epsilon {eps * 100:g} cm: every scenario finishes "
                     + (f"from {from_on:.3g} x A_max on{smallest}" if from_on is not None
                        else "at no strength screened")
                     + (f"; from 8 x on, T_tot {late.min():.1f}-{late.max():.1f} s" if late.notna().any() else "")
                     + ".")
    ranked = candidates(screen, shift)
    good = ranked[ranked["qualifies"]]
    keyed = shifted.set_index(["epsilon", "a_max_factor", "scenario"]).sort_index()
    pairs = {"S4's e_d below S3's": ("S4", "S3", "mean_direction_error"),
             "S4's |x2| below S3's": ("S4", "S3", "mean_abs_x2"),
             "S2-damp's elbow speed below S2's": ("S2-damp", "S2", "mean_elbow_speed"),
             "S2-damp's e_d below S1's": ("S2-damp", "S1", "mean_direction_error"),
             "S2's e_d below S1's": ("S2", "S1", "mean_direction_error")}
    counts = {words: sum(keyed.loc[(r["epsilon"], r["a_max_factor"], a), key]
                         < keyed.loc[(r["epsilon"], r["a_max_factor"], b), key] for _, r in good.iterrows())
              for words, (a, b, key) in pairs.items()}
    e_d = pd.concat([keyed.loc[(r["epsilon"], r["a_max_factor"])]["mean_direction_error"] for _, r in good.iterrows()])
    paper_e_d = [SCENARIOS[n].paper[1] for n in TABLE_I_SCENARIOS]
    lines.append(f"- The mean e_d is {e_d.min():.2g}-{e_d.max():.2g} rad at the {len(good)} qualifying settings, "
                 f"against Table I's {min(paper_e_d):g}-{max(paper_e_d):g}.")
    lines.append(f"- The paper's orderings over the {len(good)} qualifying settings: "
                 + "; ".join(f"{words} at {c}" for words, c in counts.items()) + ".")
    preset = _at(runs, CALIBRATED)
    paper_rows = preset[[m == SCENARIOS[s].method for s, m in zip(preset["scenario"], preset["method"])]]
    if len(paper_rows):
        by = paper_rows.set_index("scenario")
        dev = ", ".join(f"{n} {by.loc[n, 'T_tot'] / SCENARIOS[n].paper[0] - 1:+.1%}" for n in TABLE_I_SCENARIOS
                        if n in by.index and by.loc[n, "finished"])
        ratio = [by.loc[n, "mean_direction_error"] / SCENARIOS[n].paper[1] for n in TABLE_I_SCENARIOS if n in by.index]
        sns = by[by["method"] == "sns"]
        damping = 1 - by.loc["S2-damp", "mean_elbow_speed"] / by.loc["S2", "mean_elbow_speed"]
        paper_damping = 1 - SCENARIOS["S2-damp"].paper[2] / SCENARIOS["S2"].paper[2]
        lines.append(f"- At the preset `paper-calibrated`, the paper's method of each scenario (`sns` for SNS): "
                     f"T_tot against Table I "
                     f"{dev}; mean e_d {min(ratio):.1f} x to {max(ratio):.1f} x Table I's; damping lowers the elbow "
                     f"speed by {damping:.0%} (Table I: {paper_damping:.0%}). The SNS runs' largest excess of the "
                     f"limits {sns['max_bound_violation'].max():.1e}, {int(sns['clipped_steps'].sum())} samples "
                     "clipped.")
    return "\n".join(lines)


def qp_controller(ctx: Context) -> str:
    presets = {name: replace(PRESETS[name], max_time=0.3) for name in PRESETS} if ctx.quick else None
    plan = [(name, settings) for _, name, role, _, _, settings in table_one_plan(presets) if role == "qp"]
    rows = []
    for backend in ("daqp", "proxqp"):
        start = time.process_time()
        runs = [run_scenario(name, QP_CONTROLLER[0], settings=settings, backend=backend).summary
                for name, settings in plan]
        spent = time.process_time() - start
        failed = [r["failed_steps"] for r in runs]
        median = [r["solve_time_median_us"] for r in runs]
        rows.append([backend, f"{sum(f > 0 for f in failed)} ({min(failed)}-{max(failed)} samples)",
                     f"{us(min(median))}-{us(max(median))}", f"{spent:.0f}"])
    return "\n".join([
        "## The QP controller\n",
        f"`qp-cascade` on the {len(plan)} QP runs of Table I (`closed_loop.table_one.table_one_plan`, both presets"
        + (", at --quick over 0.3 s" if ctx.quick else "") + "), one process:\n",
        table(["backend", "runs with unsolved samples (per run)", "median own time per sample [us]",
               "processor time [s]"], rows),
    ])


def loop_speed(ctx: Context, max_time: float) -> str:
    runs = [("S4", method, options) for method, options in LOOP_METHODS]
    rows = []
    for s, (method, options) in zip(summaries(runs, replace(PRESETS["paper"], max_time=max_time)), LOOP_METHODS):
        per_sample = s["wall_time_s"] / s["samples"] * 1e6
        rows.append([_label(method, options), us(s["solve_time_median_us"]), us(s["solve_time_p99_us"]),
                     us(per_sample), us(per_sample - s["solve_time_median_us"]), f"{s['real_time_factor']:.2g}"])
    return "\n".join([
        f"## Speed of the loop: S4 for {max_time:g} s\n",
        f"`python -m sns_vs_qp simulate S4 --method M --max-time {max_time:g}` per method, one after the other in "
        "one process; `solve` is the method's own time per sample; the real-time factor is simulated time over the "
        "wall time of the whole loop (model, box, levels, solve, record), the first sample excluded; the last but "
        "one column is the loop per sample less the method's median own time.\n",
        table(["method", "solve median [us]", "solve p99 [us]", "loop per sample [us]", "less own solve [us]",
               "real-time factor"], rows),
    ])


def sample_parts(ctx: Context, max_time: float) -> str:
    s = run_scenario("S2", "sns-fast", settings=replace(CALIBRATED, max_time=max_time)).summary
    robot = LWR4()
    at = RobotAtSample(robot)
    q, qdot = Q0.copy(), np.full(robot.n, 0.1)
    at.update(q, qdot)
    J, drift = frame_rows(at, q, qdot, "ee", POSITION)
    lower, upper = shape_bounds(q, qdot, robot.limits, SETTINGS.T)
    solver = Solver("sns-fast", robot.n, (3,))
    calls = {"`RobotAtSample.update`": lambda: at.update(q, qdot),
             "`shape_bounds` (eq. 7)": lambda: shape_bounds(q, qdot, robot.limits, SETTINGS.T),
             "`Solver.solve` of `sns-fast` (checks, copy and the method)":
                 lambda: solver.solve([J], [np.ones(3)], lower, upper, [drift])}
    number = ctx.count(2000, 200)
    rows = [[words, us(min(timeit.repeat(call, number=number, repeat=5)) / number * 1e6)]
            for words, call in calls.items()]
    return "\n".join([
        "## Where a sample's time goes\n",
        f"`sns-fast` on S2 at `paper-calibrated` ({s['steps']:,} samples, own median {us(s['solve_time_median_us'])} "
        f"us): the whole sample costs {us(s['wall_time_s'] / s['samples'] * 1e6)} us of wall time. The "
        f"parts of a sample in isolation (`timeit`, the best of 5 x {number:,} calls, at the LWR's start "
        "configuration):\n",
        table(["call", "per call [us]"], rows),
    ])


def table_one_cost(ctx: Context) -> str:
    presets = {name: replace(PRESETS[name], max_time=0.3) for name in PRESETS} if ctx.quick else None
    start, wall = time.process_time(), time.perf_counter()
    write_table_one(ctx.scratch / "table-one", presets, jobs=1)
    return "\n".join([
        "## Table I's cost\n",
        f"`write_table_one(folder, jobs=1)` in one process{' (at --quick over 0.3 s)' if ctx.quick else ''}: "
        f"{time.process_time() - start:.0f} s of processor time, {time.perf_counter() - wall:.0f} s of wall time, "
        f"for the {len(table_one_plan(presets))} runs (`sns-optimal`'s answers from `sns-fast`'s kernel).",
    ])


def make(ctx: Context) -> None:
    sections = [as_stated(ctx, ctx.count(8, 0.5)), why(ctx.quick, ctx.count(8, 0.5)), study_read(ctx),
                qp_controller(ctx), loop_speed(ctx, ctx.count(5, 0.3)), sample_parts(ctx, ctx.count(8, 0.5)),
                table_one_cost(ctx)]
    ctx.write(NAME, TITLE, [
        "Each section names the functions its numbers come from; the runs share the machine's 2 cores with its "
        "other work. The guide's account: [closed_loop.md](../closed_loop.md).",
        *sections,
    ])
