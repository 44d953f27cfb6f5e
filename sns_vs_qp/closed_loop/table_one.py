"""Table I of Sect. VII: the closed-loop runs of S1-S4 under the paper's method of each
scenario (and the QP cascade), as numbers in the run folder.

:func:`write_table_one` runs them and writes, under ``<run folder>/closed_loop/``,

- ``table_one.parquet``: one row per run, the columns of :data:`TABLE_COLUMNS`;
- ``trajectories.parquet``: every sample of every run (the columns of
  :class:`~sns_vs_qp.closed_loop.simulation.SimulationResult.trajectory`, with the run's
  ``scenario`` and ``method``);
- ``targets.parquet``: the points of each run's path in the order visited.

The report draws Table I and Figs. 1-4 from these files alone (``report/closed_loop.py``).
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from ..methods import method_names, warm_up
from .scenarios import SCENARIOS, SETTINGS, TABLE_I_COLUMNS, Settings
from .simulation import SimulationResult, run_scenario

#: The scenarios of Table I, in its order.
TABLE_I_SCENARIOS = ("S1", "S2", "S2-damp", "S3", "S4")
#: The QP controller of the table: the cascade on DAQP (the fastest backend on these problems).
QP_CONTROLLER = ("qp-cascade", {"backend": "daqp"})
#: The folder of the run folder that holds the closed-loop files.
FOLDER = "closed_loop"

#: The columns of ``table_one.parquet``, and what each holds.
TABLE_COLUMNS = {
    "scenario": "S1 ... S4 (Table I)",
    "method": "the controller (registered method)",
    "role": "'paper' for the paper's method of the scenario, 'qp' for the QP controller",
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
    """The paper's method for scenario ``name``; ``sns-fast`` (the same answers, compiled)
    stands for ``sns`` when it is registered."""
    method = SCENARIOS[name].method
    if method == "sns" and "sns-fast" in method_names():
        method = "sns-fast"
    return method, {}


def controllers(name: str) -> list[tuple[str, dict]]:
    """The controllers Table I runs on scenario ``name``: the paper's, then
    :data:`QP_CONTROLLER` when ``qp-cascade`` is registered."""
    chosen = [paper_controller(name)]
    if QP_CONTROLLER[0] in method_names():
        chosen.append(QP_CONTROLLER)
    return chosen




def table_one_runs(settings: Settings = SETTINGS, jobs: int = 2) -> list[SimulationResult]:
    """Every scenario of Table I under each of its :func:`controllers`, on ``jobs`` processes
    (joblib; 1: in this process).

    On processes, the first task compiles ``sns-fast`` and the runs it drives come last: on
    a machine without numba's cache one process compiles it (about 20 s, once) while the
    others run the controllers that do not need it, and every later process (the main
    job's benchmark runs after this) loads it from the cache."""
    runs = [(name, method, options) for name in TABLE_I_SCENARIOS for method, options in controllers(name)]
    if jobs == 1:
        return [run_scenario(name, method, settings=settings, **options) for name, method, options in runs]
    from joblib import Parallel, delayed

    order = sorted(range(len(runs)), key=lambda i: runs[i][1] == "sns-fast")
    tasks = [delayed(run_scenario)(runs[i][0], runs[i][1], settings=settings, **runs[i][2]) for i in order]
    if any(method == "sns-fast" for _, method, _ in runs):
        tasks.insert(0, delayed(warm_up)("sns-fast"))
    done = Parallel(n_jobs=jobs)(tasks)[len(tasks) - len(runs):]
    results = [None] * len(runs)
    for i, result in zip(order, done):
        results[i] = result
    return results


def table_one(results: list[SimulationResult]) -> pd.DataFrame:
    """Table I side by side: one row per run, the columns of :data:`TABLE_COLUMNS`."""
    rows = []
    for result in results:
        summary, paper = result.summary, result.scenario.paper
        role = "paper" if (result.method, result.options) == paper_controller(result.scenario.name) else "qp"
        row = {"scenario": result.scenario.name, "method": result.method, "role": role}
        row.update({key: summary[key] for key in TABLE_I_COLUMNS})
        row.update({f"{key}_paper": paper[k] if paper else np.nan for k, key in enumerate(TABLE_I_COLUMNS)})
        row.update({key: summary[key] for key in list(TABLE_COLUMNS)[3 + 2 * len(TABLE_I_COLUMNS):]})
        rows.append(row)
    return pd.DataFrame(rows, columns=list(TABLE_COLUMNS))


def trajectories(results: list[SimulationResult]) -> pd.DataFrame:
    """Every run's trajectory, stacked, with its ``scenario`` and ``method`` first."""
    frames = [result.trajectory.assign(scenario=result.scenario.name, method=result.method) for result in results]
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


def write_table_one(folder: str | Path, settings: Settings = SETTINGS, jobs: int = 2) -> dict:
    """Run Table I (:func:`table_one_runs`) and write its files under ``folder/closed_loop``
    (module docstring), each atomically, the metadata last. Returns the metadata for
    ``run.json``: the settings of the runs and the QP controller."""
    results = table_one_runs(settings, jobs)
    out = Path(folder) / FOLDER
    out.mkdir(parents=True, exist_ok=True)
    for name, frame in zip(FILES, (table_one(results), trajectories(results), targets(results))):
        frame.to_parquet(out / f".{name}.tmp", index=False)
        os.replace(out / f".{name}.tmp", out / name)
    meta = {"settings": asdict(settings), "qp_controller": {"method": QP_CONTROLLER[0], **QP_CONTROLLER[1]},
            "qp_registered": QP_CONTROLLER[0] in method_names()}
    (out / f".{META_FILE}.tmp").write_text(json.dumps(meta, indent=1))
    os.replace(out / f".{META_FILE}.tmp", out / META_FILE)
    return meta


def read_table_one_meta(folder: str | Path) -> dict | None:
    """The metadata of the Table I files a run wrote in ``folder`` (a resumed run keeps them),
    or None when they are not all there."""
    out = Path(folder) / FOLDER
    if not all((out / name).exists() for name in (*FILES, META_FILE)):
        return None
    try:
        return json.loads((out / META_FILE).read_text())
    except ValueError:
        return None
