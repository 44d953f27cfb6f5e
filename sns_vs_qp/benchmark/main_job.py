"""The main job, ``python -m sns_vs_qp run``: the default benchmark and Table I, into one
run folder (the report is built from that folder by the report layer)."""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from ..errors import RunFolderError
from ..methods import method_info
from ..problem_sets import SET_NAMES, ProblemSet, make_set, save_set
from ..tolerances import REPEAT_BUDGET
from ..values import describe
from .environment import cpu_name, versions
from .runner import COLUMNS, run_benchmark, run_identity
from .settings import ExecutionSettings, check_names
from .specs import REFERENCE, MethodSpec, default_specs, default_subset
from .store import SETTINGS_FILE, RunFolder

#: Sizes of the default run and of ``--quick``: problems per generated set.
FULL_COUNT = 400
QUICK_COUNT = 60
#: Seed of the default sets.
SEED = 0
#: Sets of the default run.
DEFAULT_SETS = ("paper-4r", "random", "lwr", "hard", "lwr-torque")
#: The sweep's subfolder of a run folder (``sweep --quick``, docs/sweep.md).
SWEEP_FOLDER = "sweep"


@dataclass
class RunSettings(ExecutionSettings):
    """What the main job runs; the CLI fills it from its options (the shared ones:
    settings.ExecutionSettings)."""

    sets: tuple[str, ...] = DEFAULT_SETS
    count: int | None = None
    closed_loop: bool | None = None
    sweep: bool = True

    def __post_init__(self) -> None:
        """Check every setting before any work is done (ExecutionSettings), then the sets, the
        count, and the closed-loop and sweep switches."""
        super().__post_init__()
        if self.closed_loop is not None and type(self.closed_loop) is not bool:
            raise RunFolderError(f"closed_loop: expected True, False or None, got {describe(self.closed_loop)}")
        if type(self.sweep) is not bool:
            raise RunFolderError(f"sweep: expected True or False, got {describe(self.sweep)}")
        self.sets = check_names(self.sets, "sets", SET_NAMES, RunFolderError)
        if self.count is not None and (type(self.count) is not int or self.count < 1):
            raise RunFolderError(f"count: expected an integer >= 1 (None: the default), got {describe(self.count)}")

    @property
    def with_closed_loop(self) -> bool:
        """Table I and Figs. 1-4 (closed-loop runs): in the full run, not in ``--quick``."""
        return (not self.quick) if self.closed_loop is None else self.closed_loop

    @property
    def problems_per_set(self) -> int:
        return self.count if self.count is not None else QUICK_COUNT if self.quick else FULL_COUNT


def promises(method: str) -> dict:
    """What ``method`` promises (its registry entry), as run.json records it for the report."""
    info = method_info(method)
    return {"method": method, "aim": info.aim, "keeps_box": info.keeps_box, "accuracy": info.accuracy}


def run_meta(specs: list[MethodSpec], repeats: int, parallel: str) -> dict:
    """What run.json says of every benchmark run (``run`` and ``sweep``): the date, the CPU,
    the versions, the timed calls, where the chunks ran, the methods and their promises, the
    reference."""
    return {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "cpu": cpu_name(),
        "versions": versions(),
        "cores": os.cpu_count(),
        "repeats": repeats,
        "parallel": parallel,
        "methods": [s.label for s in specs],
        "promises": {s.label: promises(s.method) for s in specs},
        "repeat_budget_s": REPEAT_BUDGET,
        "reference": {"method": REFERENCE.method, "options": REFERENCE.options},
    }


def settings_text(sets: list[ProblemSet], specs: list[MethodSpec], repeats: int, subset: dict[str, int]) -> str:
    """What the report says of a run's settings: the sets with their sizes, the methods, the
    timed calls, and the labels of ``subset`` that solved fewer than every problem of a set."""
    text = (f"sets {', '.join(f'{s.name} ({len(s)})' for s in sets)}; {len(specs)} methods; "
            f"{repeats} timed calls per problem and method")
    by_count: dict[int, list[str]] = {}
    for label, count in subset.items():
        if any(len(s) > count for s in sets):
            by_count.setdefault(count, []).append(label)
    return text + "".join(f"; {', '.join(labels)} on the first {count} problems of each set"
                          for count, labels in by_count.items())


def default_folder(prefix: str = "") -> Path:
    """``reports/<prefix><run-id>``, the run id being the UTC date and time."""
    return Path("reports") / (prefix + datetime.now(UTC).strftime("%Y%m%d-%H%M%S"))


def save_sets(sets: list[ProblemSet], folder: Path) -> None:
    """Write each set to ``folder/sets/<name>.jsonl`` unless it is there already (a resumed
    run: the folder's settings say it is the same set); never over a file."""
    (folder / "sets").mkdir(exist_ok=True)
    for problem_set in sets:
        path = folder / "sets" / f"{problem_set.name}.jsonl"
        if not path.exists():
            temporary = path.with_suffix(".tmp")
            save_set(problem_set, temporary)
            os.replace(temporary, path)


def main_run(settings: RunSettings) -> Path:
    """Make the sets, run every method on them and Table I, write results, the closed-loop
    files and run.json into the run folder (docs/benchmark.md). A resumed run keeps what the
    folder holds and does only what is missing. Returns the folder."""
    start = time.perf_counter()
    folder = settings.out or default_folder()
    phases: dict[str, float] = {}
    sets = [make_set(name) if name == "paper-4r" else make_set(name, settings.problems_per_set, SEED)
            for name in settings.sets]
    specs = default_specs(settings.methods)
    subset = default_subset(specs, settings.methods)
    identity = {**run_identity(sets, specs, settings.timed_repeats, subset),
                "closed_loop": settings.with_closed_loop, "sweep": settings.sweep}
    run = RunFolder.open(folder, identity, settings.resume, list(COLUMNS))
    try:
        save_sets(sets, folder)
        phases["sets_s"] = round(time.perf_counter() - start, 1)
        meta = _run_in(run, settings, sets, specs, subset, phases, start)
    finally:
        run.close()
    (folder / "run.json").write_text(json.dumps(meta, indent=1))
    return folder


def _run_in(run: RunFolder, settings: RunSettings, sets: list[ProblemSet], specs: list, subset: dict[str, int],
            phases: dict, start: float) -> dict:
    """The closed loop and the benchmark (``subset``: runner.runs_on) in the claimed run folder;
    returns run.json's metadata."""
    folder = run.folder
    closed_loop = None
    if settings.with_closed_loop:  # first: it also compiles sns-fast once for the benchmark's processes
        from ..closed_loop.table_one import read_table_one_meta, write_table_one

        closed_loop = read_table_one_meta(folder) if settings.resume else None
        if closed_loop is None:
            closed_loop = write_table_one(folder, jobs=max(2, settings.jobs))
        phases["closed_loop_s"] = round(time.perf_counter() - start - sum(phases.values()), 1)
    executor, parallel = settings.executor()
    run_benchmark(sets, specs, run, repeats=settings.timed_repeats, executor=executor,
                  resume=settings.resume, progress=settings.progress, subset=subset)
    phases["benchmark_s"] = round(time.perf_counter() - start - sum(phases.values()), 1)
    meta = run_meta(specs, settings.timed_repeats, parallel)
    meta["sets"] = {s.name: {"count": len(s), "generator": s.generator} for s in sets}
    meta["subset"] = subset
    meta["settings_text"] = settings_text(sets, specs, settings.timed_repeats, subset)
    if settings.sweep:
        from .sweep import run_sweep

        sweep = folder / SWEEP_FOLDER
        run_sweep(ExecutionSettings(out=sweep, quick=True, methods=settings.methods, repeats=settings.repeats,
                                jobs=settings.jobs, dask=settings.dask, progress=settings.progress,
                                resume=settings.resume and (sweep / SETTINGS_FILE).exists()))
        meta["sweep_folder"] = SWEEP_FOLDER
        phases["sweep_s"] = round(time.perf_counter() - start - sum(phases.values()), 1)
    if closed_loop is not None:
        meta["closed_loop"] = closed_loop
    meta["duration_s"] = round(time.perf_counter() - start, 1)
    meta["phases"] = phases
    return meta
