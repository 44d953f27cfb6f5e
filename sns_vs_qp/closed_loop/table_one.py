"""Table I of Sect. VII: the closed-loop runs of S1-S4 under the paper's method of each
scenario, the QP cascade and ``sns-optimal`` (its answers computed by ``sns-fast`` with
``optimal=True``), at the paper's settings as stated and at the preset ``paper-calibrated``
(docs/closed_loop.md), as numbers in the run folder.

:func:`write_table_one` runs them and writes, under ``<run folder>/closed_loop/``,

- ``table_one.parquet``: one row per run, the columns of :data:`TABLE_COLUMNS`;
- ``trajectories.parquet``: every sample of every run of the preset the figures are drawn
  from (:data:`FIGURE_PRESET`; the columns of the ``trajectory`` of
  :class:`~sns_vs_qp.closed_loop.simulation.SimulationResult`, with the run's
  ``scenario`` and ``method``);
- ``targets.parquet``: the points of each scenario's path at that preset, in the order visited.

The report draws Table I and Figs. 1-4 from these files alone (``report/closed_loop.py``).
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pandas as pd

from ..methods import method_names, warm_up
from .scenarios import PRESETS, SCENARIOS, TABLE_I_COLUMNS, Settings, describe_differences
from .simulation import SimulationResult, run_scenario

#: The scenarios of Table I, in its order.
TABLE_I_SCENARIOS = ("S1", "S2", "S2-damp", "S3", "S4")
#: The QP controller of the table: the cascade on DAQP, the fastest backend per problem, which
#: solves every sample of the 10 runs (docs/closed_loop.md, "QP controller"); ProxQP left 25 to
#: 298 samples of a calibrated run unsolved, at 3 to 5 times DAQP's time per sample.
QP_CONTROLLER = ("qp-cascade", {"backend": "daqp"})
#: The other SNS controller of the table, on the scenarios the paper drives with SNS (S2,
#: S2-damp, S4; S1 and S3 give their controller only +-A_max): the optimal-scale SNS
#: (docs/methods.md), ``sns-optimal``'s answers computed by ``sns-fast``'s kernel with its
#: vertex step compiled (``optimal=True``: the same answers per sample, checked against
#: ``sns-optimal`` by tests/library/test_sns_fast_optimal.py), at about an eighth of the numpy
#: ``sns-optimal``'s processor time in closed loop (docs/speed.md, *The vertex step compiled*).
#: Its runs go by :func:`run_label`, ``sns-fast[optimal]``.
OPTIMAL_CONTROLLER = ("sns-fast", {"optimal": True})
#: The presets of the table, in the order printed: as stated, then the calibrated one.
TABLE_PRESETS = ("paper", "paper-calibrated")
#: The preset Figs. 1-4 are drawn from.
FIGURE_PRESET = "paper-calibrated"
#: Horizon of the as-stated runs [s]: at the paper's settings no run of any controller reaches
#: its last point within the paper's 8 s (docs/closed_loop.md), and the default run must
#: stay short; the as-stated means are over the first second (the first leg and its overshoot).
AS_STATED_HORIZON = 1.0
#: The folder of the run folder that holds the closed-loop files.
FOLDER = "closed_loop"

#: The columns of ``table_one.parquet``, and what each holds.
TABLE_COLUMNS = {
    "scenario": "S1 ... S4 (Table I)",
    "preset": "the settings' preset: paper (as stated) or paper-calibrated",
    "settings": "the settings that differ from the paper's (scenarios.describe_differences)",
    "method": "the controller: the registered method, sns-fast[optimal] for sns-fast with optimal=True (run_label)",
    "role": "'paper' for the paper's method of the scenario, 'qp' for the QP controller, 'optimal' for sns-optimal's "
            "answers (sns-fast[optimal])",
    **{key: f"{key} of the run (closed_loop.simulation.summarise)" for key in TABLE_I_COLUMNS},
    **{f"{key}_paper": f"Table I's {key}" for key in TABLE_I_COLUMNS},
    "finished": "the run reached its last point before max_time",
    "max_bound_violation": "largest excess of the joint limits the method's commands ask for",
    "clipped_steps": "samples where the hardware changed the command",
    "failed_steps": "samples where the method gave no answer",
    "solve_time_median_us": "median of the method's own solve time [us]",
    "real_time_factor": "simulated time over the wall time of the loop",
}


def paper_controller(name: str) -> tuple[str, dict]:
    """The paper's method for scenario ``name``; ``sns-fast`` (the same answers per sample,
    compiled) stands for ``sns`` when it is registered."""
    method = SCENARIOS[name].method
    if method == "sns" and "sns-fast" in method_names():
        method = "sns-fast"
    return method, {}


def run_label(method: str, options: dict) -> str:
    """The name a run goes by in the files of Table I (its ``method`` column, and the
    trajectories'): the registered method, ``sns-fast[optimal]`` for ``sns-fast`` with
    ``optimal=True`` (``sns-optimal``'s answers), which the paper's ``sns-fast`` runs of the
    same scenarios must not be taken for."""
    return f"{method}[optimal]" if options.get("optimal") else method


def controllers(name: str) -> list[tuple[str, str, dict]]:
    """The controllers Table I runs on scenario ``name``, as ``(role, method, options)``: the
    paper's, then :data:`QP_CONTROLLER` when registered and :data:`OPTIMAL_CONTROLLER` when
    registered and the paper's method is SNS."""
    chosen = [("paper", *paper_controller(name))]
    if QP_CONTROLLER[0] in method_names():
        chosen.append(("qp", *QP_CONTROLLER))
    if OPTIMAL_CONTROLLER[0] in method_names() and SCENARIOS[name].method == "sns":
        chosen.append(("optimal", *OPTIMAL_CONTROLLER))
    return chosen


def table_one_plan(presets: dict[str, Settings] | None = None) -> list[tuple[str, str, str, str, dict, Settings]]:
    """The runs of the table, ``(preset, scenario, role, method, options, settings)``, in the
    order printed: for each scenario, each preset of :data:`TABLE_PRESETS` (``presets``
    replaces their settings), each of its :func:`controllers`; the as-stated runs stop at
    :data:`AS_STATED_HORIZON`."""
    presets = {name: PRESETS[name] for name in TABLE_PRESETS} if presets is None else presets
    plan = []
    for name in TABLE_I_SCENARIOS:
        for preset, settings in presets.items():
            if preset == "paper":
                settings = replace(settings, max_time=min(settings.max_time, AS_STATED_HORIZON))
            plan += [(preset, name, role, method, options, settings) for role, method, options in controllers(name)]
    return plan


def table_one_runs(presets: dict[str, Settings] | None = None, jobs: int = 2) -> list[SimulationResult]:
    """Every run of :func:`table_one_plan`, on ``jobs`` processes (joblib; 1: in this process).

    On processes, the slowest runs start first (those of the controllers other than ``sns-fast``,
    the longest horizon first) so that the processes end together, and the first task compiles ``sns-fast``:
    on a machine without numba's cache one process compiles it (once) while the
    others run the controllers that do not need it, and every later process (the main
    job's benchmark runs after this) loads it from the cache."""
    plan = table_one_plan(presets)
    if jobs == 1:
        return [run_scenario(name, method, settings=settings, **options)
                for _, name, _, method, options, settings in plan]
    from joblib import Parallel, delayed

    order = sorted(range(len(plan)), key=lambda i: (plan[i][3] == "sns-fast", -plan[i][5].max_time))
    tasks = [delayed(run_scenario)(plan[i][1], plan[i][3], settings=plan[i][5], **plan[i][4]) for i in order]
    if any(run[3] == "sns-fast" for run in plan):
        tasks.insert(0, delayed(warm_up)("sns-fast"))
    done = Parallel(n_jobs=jobs)(tasks)[len(tasks) - len(plan):]
    results = [None] * len(plan)
    for i, result in zip(order, done):
        results[i] = result
    return results


def table_one(results: list[SimulationResult], presets: dict[str, Settings] | None = None) -> pd.DataFrame:
    """Table I: one row per run of :func:`table_one_plan` (``results`` in its order), the
    columns of :data:`TABLE_COLUMNS`."""
    rows = []
    for (preset, name, role, _, _, settings), result in zip(table_one_plan(presets), results):
        summary, paper = result.summary, result.scenario.paper
        row = {"scenario": name, "preset": preset, "settings": describe_differences(settings),
               "method": run_label(result.method, result.options), "role": role}
        row.update({key: summary[key] for key in TABLE_I_COLUMNS})
        row.update({f"{key}_paper": paper[k] if paper else np.nan for k, key in enumerate(TABLE_I_COLUMNS)})
        row.update({key: summary[key] for key in list(TABLE_COLUMNS)[5 + 2 * len(TABLE_I_COLUMNS):]})
        rows.append(row)
    return pd.DataFrame(rows, columns=list(TABLE_COLUMNS))


def _drawn(results: list[SimulationResult], presets: dict[str, Settings] | None) -> list[SimulationResult]:
    """The runs of :data:`FIGURE_PRESET`."""
    return [result for (preset, *_), result in zip(table_one_plan(presets), results) if preset == FIGURE_PRESET]


def trajectories(results: list[SimulationResult]) -> pd.DataFrame:
    """Every run's trajectory, stacked, with its ``scenario`` and ``method`` (:func:`run_label`) first."""
    frames = [result.trajectory.assign(scenario=result.scenario.name, method=run_label(result.method, result.options))
              for result in results]
    frame = pd.concat(frames, ignore_index=True)
    return frame[["scenario", "method", *[c for c in frame.columns if c not in ("scenario", "method")]]]


def targets(results: list[SimulationResult]) -> pd.DataFrame:
    """The points ``x_r`` of each scenario's path, in the order visited [m]."""
    seen, rows = set(), []
    for result in results:
        if result.scenario.name in seen:
            continue
        seen.add(result.scenario.name)
        rows += [{"scenario": result.scenario.name, "index": i, "x": p[0], "y": p[1], "z": p[2]}
                 for i, p in enumerate(result.targets)]
    return pd.DataFrame(rows, columns=["scenario", "index", "x", "y", "z"])


#: The files of ``folder/closed_loop``, and the one (written last) that says they are whole.
FILES = ("table_one.parquet", "trajectories.parquet", "targets.parquet")
META_FILE = "meta.json"


def write_table_one(folder: str | Path, presets: dict[str, Settings] | None = None, jobs: int = 2) -> dict:
    """Run Table I (:func:`table_one_runs`; ``presets`` replaces the settings of
    :data:`TABLE_PRESETS`) and write its files under ``folder/closed_loop`` (module
    docstring), each atomically, the metadata last. Returns the metadata for ``run.json``:
    the settings of each preset, the QP and the optimal SNS controllers, the as-stated horizon
    of the others."""
    presets = {name: PRESETS[name] for name in TABLE_PRESETS} if presets is None else presets
    results = table_one_runs(presets, jobs)
    drawn = _drawn(results, presets)
    out = Path(folder) / FOLDER
    out.mkdir(parents=True, exist_ok=True)
    for name, frame in zip(FILES, (table_one(results, presets), trajectories(drawn), targets(drawn))):
        frame.to_parquet(out / f".{name}.tmp", index=False)
        os.replace(out / f".{name}.tmp", out / name)
    meta = {"presets": {name: asdict(settings) for name, settings in presets.items()},
            "figure_preset": FIGURE_PRESET, "as_stated_horizon": AS_STATED_HORIZON,
            "qp_controller": {"method": QP_CONTROLLER[0], **QP_CONTROLLER[1]},
            "optimal_controller": {"method": OPTIMAL_CONTROLLER[0], **OPTIMAL_CONTROLLER[1]},
            "qp_registered": QP_CONTROLLER[0] in method_names()}
    (out / f".{META_FILE}.tmp").write_text(json.dumps(meta, indent=1))
    os.replace(out / f".{META_FILE}.tmp", out / META_FILE)
    return meta


def read_table_one_meta(folder: str | Path) -> dict | None:
    """The metadata of the Table I files a run wrote in ``folder`` (a resumed run keeps them),
    or None when they are not all there or are of the layout before the presets (no
    ``presets`` in the metadata: the run makes them again)."""
    out = Path(folder) / FOLDER
    if not all((out / name).exists() for name in (*FILES, META_FILE)):
        return None
    try:
        meta = json.loads((out / META_FILE).read_text())
    except ValueError:
        return None
    return meta if isinstance(meta, dict) and "presets" in meta else None
