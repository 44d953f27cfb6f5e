"""docs/closed_loop.md's Table I, ours beside the paper's, as Markdown: S1-S4 (and S2-damp) in closed
loop with the paper's method of each scenario and the other controllers docs/closed_loop.md lists.

    python scripts/table_one.py [--preset paper|paper-calibrated] [--max-time 8] [--a-max-factor 1]
        [--runs S2:sns,S4:sns-fast]

Runs one after the other in this process (``sns`` takes ~10 s per run, ``sns-fast`` ~3 s,
``qp-cascade`` ~10 s). ``--a-max-factor`` replaces the preset's (the LWR's acceleration
limits, A_max = 300 deg/s^2, times the factor; docs/closed_loop.md).
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

from sns_vs_qp.closed_loop.scenarios import PRESETS, SCENARIOS, TABLE_I_COLUMNS
from sns_vs_qp.closed_loop.simulation import run_scenario
from sns_vs_qp.closed_loop.table_one import QP_CONTROLLER, run_label

#: The rows of docs/closed_loop.md: (scenario, method).
RUNS = (("S1", "tp-scaled"), ("S1", "qp-cascade"), ("S2", "sns"), ("S2", "sns-fast"), ("S2", "qp-cascade"),
        ("S2", "sns-optimal"), ("S2-damp", "sns"), ("S2-damp", "sns-fast"), ("S2-damp", "qp-cascade"),
        ("S2-damp", "sns-optimal"), ("S3", "tp-scaled"), ("S3", "qp-cascade"), ("S4", "sns"), ("S4", "sns-fast"),
        ("S4", "qp-cascade"), ("S4", "sns-optimal"))


def _cell(ours: float, paper: float) -> str:
    text = "-" if math.isnan(ours) else (f"{ours:.3f}" if abs(ours) >= 1e-2 else f"{ours:.1e}")
    return f"{text} / {paper:g}"


def _summary(name: str, method: str, options: dict, settings) -> dict:
    start = time.perf_counter()
    summary = run_scenario(name, method, settings=settings, **options).summary
    return {**summary, "method": run_label(method, options), "run_s": time.perf_counter() - start}


def summaries(runs, settings, jobs: int = 1) -> list[dict]:
    """The summary of each run ``(scenario, method, options)`` at ``settings``
    (closed_loop.simulation.summarise), its ``method`` the run's label
    (closed_loop.table_one.run_label) and ``run_s`` its wall time [s]; on ``jobs`` processes."""
    if jobs == 1:
        return [_summary(name, method, options, settings) for name, method, options in runs]
    from joblib import Parallel, delayed

    return Parallel(n_jobs=jobs)(delayed(_summary)(name, method, options, settings) for name, method, options in runs)


HEADER = ("| scenario | method | T_tot [s] ours / paper | mean e_d [rad] ours / paper | "
          "mean \\|xdot_el\\| [m/s] ours / paper | mean \\|x2\\| [m] ours / paper | max violation | "
          "clipped / stopped / failed samples |\n|---|---|---|---|---|---|---|---|")


def markdown_row(s: dict) -> str:
    """One row of the table (:data:`HEADER`) from a run's summary."""
    paper = SCENARIOS[s["scenario"]].paper
    cells = [_cell(s[key], paper[k]) for k, key in enumerate(TABLE_I_COLUMNS)]
    return (f"| {s['scenario']} | {s['method']} | " + " | ".join(cells) + f" | {s['max_bound_violation']:.1e} | "
            f"{s['clipped_steps']} / {s['stopped_steps']} / {s['failed_steps']} |")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", choices=list(PRESETS), default="paper")
    parser.add_argument("--max-time", type=float)
    parser.add_argument("--a-max-factor", type=float)
    parser.add_argument("--runs", default="", help="scenario:method,... (default: the rows of docs/closed_loop.md)")
    args = parser.parse_args(argv)
    runs = [tuple(item.split(":")) for item in args.runs.split(",")] if args.runs else RUNS
    given = {"max_time": args.max_time, "a_max_factor": args.a_max_factor}
    settings = replace(PRESETS[args.preset], **{key: value for key, value in given.items() if value is not None})
    print(HEADER)
    for name, method in runs:
        options = QP_CONTROLLER[1] if method == QP_CONTROLLER[0] else {}
        s = summaries([(name, method, options)], settings)[0]
        print(f"{markdown_row(s)}  <!-- {s['run_s']:.0f} s -->", flush=True)


if __name__ == "__main__":
    main()
