"""The main job, ``python -m sns_vs_qp run``: the default benchmark and Table I, into one
run folder (the report is built from that folder by the report layer)."""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from ..errors import MethodError, RunFolderError
from ..jsonfile import as_path
from ..methods import method_info, method_names
from ..problem_sets import SET_NAMES, ProblemSet, make_set, save_set
from ..tolerances import REPEAT_BUDGET
from ..values import describe
from .environment import cpu_name, versions
from .executors import sequential, with_dask, with_joblib
from .runner import COLUMNS, REFERENCE, default_specs, run_benchmark, run_identity
from .store import RunFolder

#: Sizes of the default run and of ``--quick``: problems per generated set.
FULL_COUNT = 400
QUICK_COUNT = 60
#: Seed of the default sets.
SEED = 0
#: Sets of the default run.
DEFAULT_SETS = ("paper-4r", "random", "lwr", "hard")
#: Local processes of the default run: one per core.
DEFAULT_JOBS = os.cpu_count() or 1


@dataclass
class RunSettings:
    """What the main job runs; the CLI fills it from its options."""

    out: Path | None = None
    quick: bool = False
    sets: tuple[str, ...] = DEFAULT_SETS
    methods: tuple[str, ...] | None = None
    repeats: int | None = None
    jobs: int = DEFAULT_JOBS
    dask: str | None = None
    resume: bool = False
    count: int | None = None
    progress: bool = True
    closed_loop: bool | None = None

    def __post_init__(self) -> None:
        """Check every setting before any work is done: RunFolderError (MethodError for a
        method) naming the setting and its value. ``jobs`` follows joblib: ``-1`` is every
        core, ``-2`` all but one, and so on; 0 is an error. It is kept resolved (at least 1)."""
        if self.out is not None:
            self.out = as_path(self.out, RunFolderError)
            try:
                is_file = self.out.exists() and not self.out.is_dir()
            except OSError as exc:  # a name too long, a folder that cannot be searched
                raise RunFolderError(f"out: {self.out}: not a usable folder ({exc.strerror or exc})") from None
            if is_file:
                raise RunFolderError(f"out: {self.out} is a file, not a folder")
        for name in ("quick", "resume", "progress"):
            if type(getattr(self, name)) is not bool:
                raise RunFolderError(f"{name}: expected True or False, got {describe(getattr(self, name))}")
        if self.closed_loop is not None and type(self.closed_loop) is not bool:
            raise RunFolderError(f"closed_loop: expected True, False or None, got {describe(self.closed_loop)}")
        self.sets = _names(self.sets, "sets", SET_NAMES, RunFolderError)
        if self.methods is not None:
            self.methods = _names(self.methods, "methods", method_names(), MethodError)
        for name in ("repeats", "count"):
            value = getattr(self, name)
            if value is not None and (type(value) is not int or value < 1):
                raise RunFolderError(f"{name}: expected an integer >= 1 (None: the default), got {describe(value)}")
        if type(self.jobs) is not int or self.jobs == 0:
            raise RunFolderError(f"jobs: expected a positive integer, or -1 for every core (joblib), got "
                                 f"{describe(self.jobs)}")
        if self.jobs < 0:
            cores = os.cpu_count() or 1
            if cores + 1 + self.jobs < 1:
                raise RunFolderError(f"jobs: {self.jobs} leaves no process on {cores} cores (-1 is every core)")
            self.jobs = cores + 1 + self.jobs
        if self.dask is not None and (not isinstance(self.dask, str) or not self.dask):
            raise RunFolderError(f"dask: expected a scheduler address, got {describe(self.dask)}")

    @property
    def with_closed_loop(self) -> bool:
        """Table I and Figs. 1-4 (closed-loop runs): in the full run, not in ``--quick``."""
        return (not self.quick) if self.closed_loop is None else self.closed_loop

    @property
    def problems_per_set(self) -> int:
        return self.count if self.count is not None else QUICK_COUNT if self.quick else FULL_COUNT

    @property
    def timed_repeats(self) -> int:
        return self.repeats if self.repeats is not None else 3 if self.quick else 5


def _names(value, name: str, known, error: type[Exception]) -> tuple[str, ...]:
    """``value`` as a tuple of names, each one of ``known`` and each once; ``error`` naming ``name``."""
    if isinstance(value, str) or not isinstance(value, list | tuple) or not value:
        raise error(f"{name}: expected a non-empty list of names, got {describe(value)}")
    for item in value:
        if item not in known:
            raise error(f"{name}: unknown name {describe(item)}; one of {', '.join(known)}")
    if len(set(value)) != len(value):
        raise error(f"{name}: a name given twice in {list(value)}")
    return tuple(value)


def promises(method: str) -> dict:
    """What ``method`` promises (its registry entry), as run.json records it for the report."""
    info = method_info(method)
    return {"method": method, "aim": info.aim, "keeps_box": info.keeps_box, "accuracy": info.accuracy}


def default_folder() -> Path:
    """``reports/<run-id>``, the run id being the UTC date and time."""
    return Path("reports") / datetime.now(UTC).strftime("%Y%m%d-%H%M%S")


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
    phases = {}
    sets = [make_set(name) if name == "paper-4r" else make_set(name, settings.problems_per_set, SEED)
            for name in settings.sets]
    specs = default_specs(settings.methods)
    identity = {**run_identity(sets, specs, settings.timed_repeats), "closed_loop": settings.with_closed_loop}
    run = RunFolder.open(folder, identity, settings.resume, list(COLUMNS))
    try:
        save_sets(sets, folder)
        phases["sets_s"] = round(time.perf_counter() - start, 1)
        meta = _run_in(run, settings, sets, specs, phases, start)
    finally:
        run.close()
    (folder / "run.json").write_text(json.dumps(meta, indent=1))
    return folder


def _run_in(run: RunFolder, settings: RunSettings, sets: list[ProblemSet], specs: list, phases: dict,
            start: float) -> dict:
    """The closed loop and the benchmark in the claimed run folder; returns run.json's metadata."""
    folder = run.folder
    closed_loop = None
    if settings.with_closed_loop:  # first: it also compiles sns-fast once for the benchmark's processes
        from ..closed_loop.table_one import read_table_one_meta, write_table_one

        closed_loop = read_table_one_meta(folder) if settings.resume else None
        if closed_loop is None:
            closed_loop = write_table_one(folder, jobs=max(2, settings.jobs))
        phases["closed_loop_s"] = round(time.perf_counter() - start - sum(phases.values()), 1)
    if settings.dask:
        executor, parallel = with_dask(settings.dask), f"Dask cluster at {settings.dask}"
    elif settings.jobs > 1:
        executor, parallel = with_joblib(settings.jobs), f"{settings.jobs} joblib processes"
    else:
        executor, parallel = sequential, ""
    run_benchmark(sets, specs, run, repeats=settings.timed_repeats, executor=executor,
                  resume=settings.resume, progress=settings.progress)
    phases["benchmark_s"] = round(time.perf_counter() - start - sum(phases.values()), 1)
    meta = {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "cpu": cpu_name(),
        "versions": versions(),
        "cores": os.cpu_count(),
        "repeats": settings.timed_repeats,
        "parallel": parallel,
        "sets": {s.name: {"count": len(s), "generator": s.generator} for s in sets},
        "methods": [s.label for s in specs],
        "promises": {s.label: promises(s.method) for s in specs},
        "repeat_budget_s": REPEAT_BUDGET,
        "reference": {"method": REFERENCE.method, "options": REFERENCE.options},
        "settings_text": (
            f"sets {', '.join(f'{s.name} ({len(s)})' for s in sets)}; {len(specs)} methods; "
            f"{settings.timed_repeats} timed calls per problem and method"
        ),
    }
    if closed_loop is not None:
        meta["closed_loop"] = closed_loop
    meta["duration_s"] = round(time.perf_counter() - start, 1)
    meta["phases"] = phases
    return meta
