"""Table I against the settings the paper leaves open or the model cannot follow, and the
preset ``paper-calibrated`` (docs/closed_loop.md, "The study").

    nice python scripts/table_one_study.py [--jobs 2] [--shift DY DZ] [--out docs]

1. *Placement*: the paper's hexagon centre, and the smallest shift ``(DY, DZ)`` of it on a
   1 cm grid (by length, then DY, then DZ) for which every vertex is reachable with every
   joint at least 5 deg inside its range (``closed_loop.reach``); ``--shift`` skips the scan.
2. *Screening*: S1, S2, S2-damp, S3, S4 with the paper's method of each (``sns-fast``
   standing for ``sns``: the same answer per sample) for the vertex tolerances 5 mm, 1 cm,
   3 cm and the arm strengths A_max times 1, 2, 4, 8, 16, 32, 180/pi, 64 (:data:`GRID`; what
   is cut and why is there).
3. *The preset*: among the screened settings at the reachable placement where every scenario
   but S2 finishes, the one with the least mean squared ``log(T_tot / T_tot of Table I)``
   over the rows that finish; its SNS rows are run again with ``sns`` (the paper's method),
   and the next candidate is taken while they do not finish as the rule asks. ``qp-cascade``
   and ``sns-optimal`` run every scenario there.
4. Writes ``table_one_study.csv`` (every run), ``table_one_study.md`` (the tables) and
   ``table_one_study.png`` (T_tot and mean e_d against the strength, Table I as lines) in
   ``--out``. Every run is kept in ``table_one_study.jsonl`` there as it ends; a second call
   runs only what is missing.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
from joblib import Parallel, delayed

from sns_vs_qp.closed_loop.reach import first_unreachable_vertex
from sns_vs_qp.closed_loop.scenarios import SCENARIOS, SETTINGS, TABLE_I_COLUMNS
from sns_vs_qp.closed_loop.simulation import run_scenario
from sns_vs_qp.closed_loop.table_one import QP_CONTROLLER, TABLE_I_SCENARIOS
from sns_vs_qp.methods import warm_up

EPSILONS = (0.005, 0.01, 0.03)
FACTORS = (1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 180.0 / math.pi, 64.0)
#: The grid screened, (placement, epsilon, factors). Cut, as dominated: at the paper's
#: placement a vertex is out of reach, so a tolerance under its distance (2.3 cm) finishes
#: nothing and only 3 cm is run, at four strengths; at the reachable placement the tolerances
#: 5 mm and 1 cm are not run below 8 x (at 1 cm the T_tot fit worsens steadily as the arm
#: weakens, 0.0044 at 32 x, 0.0135 at 16 x, 0.034 at 8 x; at 3 cm, 2 x no longer qualifies).
GRID = (("paper", 0.03, (1.0, 4.0, 16.0, 180.0 / math.pi)),
        ("shifted", 0.03, FACTORS),
        ("shifted", 0.01, FACTORS[3:]),
        ("shifted", 0.005, FACTORS[3:]))
#: Shifts scanned for the placement [cm].
SHIFT_RANGE = range(-8, 9)
#: The SNS controller of the screening, and the paper's.
FAST, PAPER_SNS = "sns-fast", "sns"


def screening_method(name: str) -> str:
    method = SCENARIOS[name].method
    return FAST if method == PAPER_SNS else method


def smallest_shift(jobs: int) -> tuple[float, float]:
    """The smallest reachable shift of the hexagon on the 1 cm grid [m]."""
    shifts = sorted(((dy, dz) for dy in SHIFT_RANGE for dz in SHIFT_RANGE), key=lambda s: (s[0] ** 2 + s[1] ** 2, s))
    for first in range(0, len(shifts), jobs):
        batch = shifts[first:first + jobs]
        missed = Parallel(n_jobs=jobs)(
            delayed(first_unreachable_vertex)(replace(SETTINGS, hexagon_shift=(dy / 100, dz / 100)))
            for dy, dz in batch)
        for (dy, dz), out in zip(batch, missed):
            print(f"  shift ({dy}, {dz}) cm: first unreachable vertex {out}", flush=True)
            if out is None:
                return dy / 100, dz / 100
    raise SystemExit("no reachable shift in the grid")


def _key(shift, epsilon, factor, name, method) -> str:
    return json.dumps([round(shift[0], 6), round(shift[1], 6), epsilon, round(factor, 9), name, method])


def _run(shift, epsilon, factor, name, method) -> dict:
    settings = replace(SETTINGS, hexagon_shift=tuple(shift), epsilon=epsilon, a_max_factor=factor)
    options = QP_CONTROLLER[1] if method == QP_CONTROLLER[0] else {}
    if method == FAST:
        warm_up(FAST)
    start = time.perf_counter()
    summary = run_scenario(name, method, settings=settings, **options).summary
    row = {"dy": shift[0], "dz": shift[1], "epsilon": epsilon, "a_max_factor": factor, **summary,
           "run_s": time.perf_counter() - start}
    return {key: (value.item() if isinstance(value, np.generic) else value) for key, value in row.items()}


def run_all(runs: list[tuple], jobs: int, store: Path) -> pd.DataFrame:
    """Every run of ``runs``, those in ``store`` read from it, the others run on ``jobs``
    processes and appended to it as each ends."""
    done = {}
    if store.exists():
        for line in store.read_text().splitlines():
            row = json.loads(line)
            done[_key((row["dy"], row["dz"]), row["epsilon"], row["a_max_factor"], row["scenario"],
                      row["method"])] = row
    missing = [run for run in runs if _key(*run) not in done]
    print(f"{len(runs)} runs, {len(missing)} to run", flush=True)
    # the slowest first (the python controllers, the long ones): the processes end together
    missing.sort(key=lambda run: (run[4] == FAST, -run[2]))
    with store.open("a") as out:
        for row in Parallel(n_jobs=jobs, return_as="generator")(delayed(_run)(*run) for run in missing):
            out.write(json.dumps(row) + "\n")
            out.flush()
            done[_key((row["dy"], row["dz"]), row["epsilon"], row["a_max_factor"], row["scenario"],
                      row["method"])] = row
            print(f"  {row['scenario']} {row['method']} shift ({row['dy']}, {row['dz']}) eps {row['epsilon']} "
                  f"x{row['a_max_factor']:.3g}: T_tot {row['T_tot']:.3f}, e_d {row['mean_direction_error']:.3f} "
                  f"({row['run_s']:.0f} s)", flush=True)
    return pd.DataFrame([done[_key(*run)] for run in runs])


def log_fit(rows: pd.DataFrame) -> float:
    """Mean squared ``log(T_tot / Table I's)`` over the rows that finish."""
    done = rows[rows["finished"]]
    paper = np.array([SCENARIOS[name].paper[0] for name in done["scenario"]])
    return float(np.mean(np.log(done["T_tot"].to_numpy() / paper) ** 2))


def qualifies(rows: pd.DataFrame) -> bool:
    """Every scenario of Table I but S2 finishes."""
    finished = dict(zip(rows["scenario"], rows["finished"]))
    return all(finished.get(name, False) for name in TABLE_I_SCENARIOS if name != "S2")


def candidates(screen: pd.DataFrame, shift) -> pd.DataFrame:
    """The screened settings at ``shift``: qualifying, fit, ordered by the preset's rule."""
    at = screen[(screen["dy"] == shift[0]) & (screen["dz"] == shift[1])]
    out = [{"epsilon": eps, "a_max_factor": f, "qualifies": qualifies(rows), "fit": log_fit(rows),
            "finished": int(rows["finished"].sum())}
           for (eps, f), rows in at.groupby(["epsilon", "a_max_factor"])]
    return pd.DataFrame(out).sort_values(["qualifies", "fit"], ascending=[False, True], ignore_index=True)


def _cell(value: float, digits: str = ".3f") -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else format(value, digits)


def markdown(screen: pd.DataFrame, ranked: pd.DataFrame, final: pd.DataFrame, shift, command: str) -> str:
    lines = [f"# Table I study: results\n\nMade by `{command}` (docs/closed_loop.md, \"The study\"). "
             f"Reachable placement: shift ({shift[0] * 100:g}, {shift[1] * 100:g}) cm. T_tot `-`: the run did not "
             f"reach its last point in {SETTINGS.max_time:g} s. SNS rows of the screening driven by `{FAST}`.\n",
             "## Screening: T_tot [s] / mean e_d [rad] of the paper's method of each scenario\n"]
    for (dy, dz, eps), rows in screen.groupby(["dy", "dz", "epsilon"], sort=False):
        lines.append(f"### shift ({dy * 100:g}, {dz * 100:g}) cm, epsilon {eps * 100:g} cm\n")
        lines.append("| A_max x | " + " | ".join(TABLE_I_SCENARIOS) + " |")
        lines.append("|---" * (len(TABLE_I_SCENARIOS) + 1) + "|")
        for f, at in rows.groupby("a_max_factor"):
            by = {r["scenario"]: r for _, r in at.iterrows()}
            cells = [f"{_cell(by[n]['T_tot'])} / {_cell(by[n]['mean_direction_error'])}" for n in TABLE_I_SCENARIOS]
            lines.append(f"| {f:.3g} | " + " | ".join(cells) + " |")
        lines.append("")
    lines.append("Table I: " + ", ".join(f"{n} {SCENARIOS[n].paper[0]:g} / {SCENARIOS[n].paper[1]:g}"
                                         for n in TABLE_I_SCENARIOS) + "\n")
    lines.append("## The preset's rule at the reachable placement (every scenario but S2 finishes; "
                 "mean squared log(T_tot / Table I's) over the rows that finish)\n")
    lines.append("| epsilon [m] | A_max x | qualifies | rows finished | fit |\n|---|---|---|---|---|")
    for _, r in ranked.iterrows():
        lines.append(f"| {r['epsilon']:g} | {r['a_max_factor']:.3g} | {r['qualifies']} | {r['finished']} | "
                     f"{r['fit']:.4f} |")
    lines.append("\n## The preset, every controller\n")
    lines.append("| scenario | method | T_tot [s] / paper | mean e_d [rad] / paper | mean \\|xdot_el\\| [m/s] / "
                 "paper | mean \\|x2\\| [m] / paper | max violation | clipped / failed |")
    lines.append("|---|---|---|---|---|---|---|---|")
    for _, r in final.iterrows():
        paper = SCENARIOS[r["scenario"]].paper
        cells = [f"{_cell(r[key], '.4g')} / {paper[k]:g}" for k, key in enumerate(TABLE_I_COLUMNS)]
        lines.append(f"| {r['scenario']} | {r['method']} | " + " | ".join(cells)
                     + f" | {r['max_bound_violation']:.1e} | {r['clipped_steps']} / {r['failed_steps']} |")
    return "\n".join(lines) + "\n"


def figure(screen: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = list(screen.groupby(["dy", "dz", "epsilon"], sort=False))
    fig, axes = plt.subplots(len(groups), 2, figsize=(10, 2.8 * len(groups)), squeeze=False)
    colours = dict(zip(TABLE_I_SCENARIOS, ("C0", "C1", "C2", "C3", "C4")))
    for (key, rows), (ax_t, ax_e) in zip(groups, axes):
        dy, dz, eps = key
        for name in TABLE_I_SCENARIOS:
            at = rows[rows["scenario"] == name].sort_values("a_max_factor")
            ax_t.plot(at["a_max_factor"], at["T_tot"], "o-", color=colours[name], label=name, ms=3)
            ax_e.plot(at["a_max_factor"], at["mean_direction_error"], "o-", color=colours[name], ms=3)
            ax_t.axhline(SCENARIOS[name].paper[0], color=colours[name], ls=":", lw=0.8)
            ax_e.axhline(SCENARIOS[name].paper[1], color=colours[name], ls=":", lw=0.8)
        for ax in (ax_t, ax_e):
            ax.set_xscale("log", base=2)
            ax.set_title(f"shift ({dy * 100:g}, {dz * 100:g}) cm, epsilon {eps * 100:g} cm", fontsize=8)
        ax_e.set_yscale("log")
        ax_t.set_ylabel("T_tot [s] (missing: not finished)")
        ax_e.set_ylabel("mean e_d [rad]")
        ax_t.set_ylim(0, SETTINGS.max_time)
    axes[0, 0].legend(fontsize=7, ncol=5)
    axes[-1, 0].set_xlabel("A_max factor (dotted: Table I)")
    axes[-1, 1].set_xlabel("A_max factor (dotted: Table I)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def study(out: Path, jobs: int = 2, shift: tuple[float, float] | None = None, grid=GRID,
          command: str = "python scripts/table_one_study.py") -> dict:
    """The study (module docstring) on ``grid`` (:data:`GRID`'s layout), its files written in
    ``out`` (the page says it was made by ``command``); ``shift`` [m] skips the scan.
    Returns the preset found: ``shift``, ``epsilon``, ``a_max_factor`` and its ``fit`` with
    ``sns``."""
    print("placement:", flush=True)
    shift = tuple(shift) if shift else smallest_shift(jobs)
    placements = {"paper": (0.0, 0.0), "shifted": shift}
    store = out / "table_one_study.jsonl"
    runs = [(placements[p], eps, f, name, screening_method(name))
            for p, eps, factors in grid for f in factors for name in TABLE_I_SCENARIOS]
    screen = run_all(runs, jobs, store)
    ranked = candidates(screen, shift)
    print(ranked.to_string(), flush=True)
    for _, best in ranked[ranked["qualifies"]].iterrows():
        eps, f = best["epsilon"], best["a_max_factor"]
        final_runs = [(shift, eps, f, name, SCENARIOS[name].method) for name in TABLE_I_SCENARIOS]
        final_runs += [(shift, eps, f, name, method) for method in (QP_CONTROLLER[0], "sns-optimal")
                       for name in TABLE_I_SCENARIOS]
        final = run_all(final_runs[:len(TABLE_I_SCENARIOS)], jobs, store)
        if qualifies(final):
            final = run_all(final_runs, jobs, store)
            break
        print(f"epsilon {eps}, x{f:.3g}: with {PAPER_SNS} not every scenario but S2 finishes; next", flush=True)
    else:
        raise SystemExit("no setting qualifies")
    screen.to_csv(out / "table_one_study.csv", index=False)
    (out / "table_one_study.md").write_text(markdown(screen, ranked, final, shift, command))
    figure(screen, out / "table_one_study.png")
    return {"shift": shift, "epsilon": eps, "a_max_factor": f, "fit": log_fit(final.iloc[:len(TABLE_I_SCENARIOS)])}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--shift", type=float, nargs=2, metavar=("DY", "DZ"), help="skip the scan [m]")
    parser.add_argument("--out", default="docs")
    args = parser.parse_args(argv)
    command = "python scripts/table_one_study.py " + " ".join(sys.argv[1:] if argv is None else argv)
    start = time.perf_counter()
    preset = study(Path(args.out), args.jobs, args.shift, command=command)
    print(f"preset: shift {preset['shift']}, epsilon {preset['epsilon']}, a_max_factor {preset['a_max_factor']}; "
          f"fit with {PAPER_SNS}: {preset['fit']:.4f} ({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
