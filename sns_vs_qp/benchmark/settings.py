"""What every benchmark command shares in its settings: where the results go, which methods,
how many timed calls, and where the chunks run (here, local processes, a Dask cluster);
checked before any work is done (``run``: main_job.RunSettings, ``sweep``: sweep.SweepSettings)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ..errors import MethodError, RunFolderError
from ..jsonfile import as_path
from ..values import describe
from .executors import Executor, sequential, with_dask, with_joblib
from .specs import method_spec

#: Local processes by default: one per core.
DEFAULT_JOBS = os.cpu_count() or 1
#: Timed calls per problem and method unless ``repeats`` says otherwise (docs/benchmark.md).
TIMED_REPEATS = 3


def check_names(value, name: str, known, error: type[Exception]) -> tuple[str, ...]:
    """``value`` as a tuple of names, each one of ``known`` (any string when None) and each
    once; ``error`` naming ``name``."""
    if isinstance(value, str) or not isinstance(value, list | tuple) or not value:
        raise error(f"{name}: expected a non-empty list of names, got {describe(value)}")
    for item in value:
        if known is None and not isinstance(item, str):
            raise error(f"{name}: expected a list of names, got {describe(item)} in it")
        if known is not None and item not in known:
            raise error(f"{name}: unknown name {describe(item)}; one of {', '.join(known)}")
    if len(set(value)) != len(value):
        raise error(f"{name}: a name given twice in {list(value)}")
    return tuple(value)


@dataclass
class ExecutionSettings:
    """The settings every benchmark command shares."""

    out: Path | None = None
    quick: bool = False
    methods: tuple[str, ...] | None = None
    repeats: int | None = None
    jobs: int = DEFAULT_JOBS
    dask: str | None = None
    resume: bool = False
    progress: bool = True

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
        if self.methods is not None:
            self.methods = check_names(self.methods, "methods", None, MethodError)
            for label in self.methods:
                method_spec(label)
        if self.repeats is not None and (type(self.repeats) is not int or self.repeats < 1):
            raise RunFolderError(f"repeats: expected an integer >= 1 (None: the default), got {describe(self.repeats)}")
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
    def timed_repeats(self) -> int:
        return self.repeats if self.repeats is not None else TIMED_REPEATS

    def executor(self) -> tuple[Executor, str]:
        """Where the chunks run, and how the report names it ('' when sequential)."""
        if self.dask:
            return with_dask(self.dask), f"Dask cluster at {self.dask}"
        if self.jobs > 1:
            return with_joblib(self.jobs), f"{self.jobs} joblib processes"
        return sequential, ""
