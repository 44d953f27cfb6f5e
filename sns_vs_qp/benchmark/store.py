"""The run folder as a small database: nothing in it is ever overwritten.

:class:`RunFolder` claims a folder for one run (its lock, its settings file), writes the
rows chunk by chunk, each file whole or absent, moves unreadable chunks aside, and gathers
the chunks into ``results.parquet``; a resume re-solves exactly the problems no readable
chunk holds (docs/benchmark.md, *The run folder* and *Nothing is overwritten; resume*).
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pandas as pd
import pyarrow

from ..errors import ProblemError

#: The file that says what the run is.
SETTINGS_FILE = "run-settings.json"
#: A chunk's file name: the set and the first and last problem it holds.
CHUNK_NAME = re.compile(r"^(?P<set>.+)-(?P<first>\d{6})-(?P<last>\d{6})\.parquet$")


class FolderError(ProblemError):
    """A run folder that cannot be used as asked (a run in it, none in it, other settings, in use)."""


def chunk_name(set_name: str, first: int, last: int) -> str:
    """The file name of the chunk of problems ``first`` to ``last`` of ``set_name``."""
    return f"{set_name}-{first:06d}-{last:06d}.parquet"


def contiguous_chunks(ids: list[int], size: int) -> Iterator[list[int]]:
    """``ids`` (increasing) cut into chunks of at most ``size`` consecutive ids: each chunk is
    a range, so that its name says exactly what it holds."""
    chunk: list[int] = []
    for i in ids:
        if chunk and (len(chunk) == size or i != chunk[-1] + 1):
            yield chunk
            chunk = []
        chunk.append(i)
    if chunk:
        yield chunk


def differences(stored: dict, asked: dict, prefix: str = "") -> list[str]:
    """The keys whose values differ between two identities, as ``key: stored -> asked``."""
    out = []
    for key in sorted(set(stored) | set(asked)):
        a, b = stored.get(key, "(none)"), asked.get(key, "(none)")
        if isinstance(a, dict) and isinstance(b, dict):
            out += differences(a, b, f"{prefix}{key}.")
        elif a != b:
            out.append(f"{prefix}{key}: {json.dumps(a)} -> {json.dumps(b)}")
    return out


class RunFolder:
    """One run folder. Use :meth:`open`; it holds the folder's lock until :meth:`close` (or
    the process ends).

    A run folder holds

    - ``run-settings.json``: what the run is (:func:`~sns_vs_qp.benchmark.runner.run_identity`),
      written before any result;
    - ``parts/<set>-<first>-<last>.parquet``: the rows of the problems ``first`` to ``last`` of a
      set, one file a chunk, each written to a temporary name and linked into place (a chunk is
      whole or absent, and an existing chunk is never replaced);
    - ``parts/damaged/``: chunks that could not be read back, moved aside (never deleted);
    - ``results.parquet``: every chunk gathered (:meth:`finalize`);
    - ``.lock``: held (``flock``) while a run is alive, so that a second run stays off the folder.

    A resume (:meth:`open` with ``resume=True``) refuses a folder without a run, and a run
    whose settings differ in what changes which rows exist or their values, naming the
    difference.
    """

    def __init__(self, folder: Path, lock) -> None:
        self.folder = folder
        self.parts = folder / "parts"
        self.damaged = self.parts / "damaged"
        self._lock = lock

    @classmethod
    def open(cls, folder: str | Path, identity: dict, resume: bool,
             columns: list[str], warn: Callable[[str], None] | None = None) -> RunFolder:
        """Claim ``folder`` for the run ``identity`` (JSON-ready), fresh or resumed.

        Raises FolderError when ``folder`` is a file, is in use by a live run, holds a run and
        ``resume`` is False, holds none and ``resume`` is True, or holds a run of other
        settings. ``columns`` are the columns every chunk must have; ``warn`` gets the one-line
        messages about chunks moved aside (default: standard error).
        """
        folder = Path(folder)
        if folder.exists() and not folder.is_dir():
            raise FolderError(f"{folder}: is a file, not a run folder")
        folder.mkdir(parents=True, exist_ok=True)
        lock = open(folder / ".lock", "a+")  # noqa: SIM115  (held for the run's life)
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.seek(0)
            owner = lock.read().strip() or "another process"
            lock.close()
            raise FolderError(f"{folder}: in use by a run that is still alive ({owner}); wait for it, or use "
                              "another --out") from None
        lock.seek(0)
        lock.truncate()
        lock.write(f"pid {os.getpid()}\n")
        lock.flush()
        run = cls(folder, lock)
        run.columns = columns
        run.warn = warn or (lambda message: print(message, file=sys.stderr))
        try:
            run._claim(identity, resume)
        except BaseException:
            run.close()
            raise
        return run

    def _claim(self, identity: dict, resume: bool) -> None:
        settings = self.folder / SETTINGS_FILE
        if resume:
            if not settings.exists():
                raise FolderError(f"{self.folder}: no run to resume here (no {SETTINGS_FILE}); leave out --resume "
                                  "to start one")
            try:
                stored = json.loads(settings.read_text())
            except (OSError, ValueError) as exc:
                raise FolderError(f"{settings}: unreadable ({exc}); this folder's run cannot be resumed") from None
            changed = differences(stored, identity)
            if changed:
                raise FolderError(f"{self.folder}: --resume with other settings than the run's: {'; '.join(changed)}")
        else:
            if settings.exists() or (self.parts.exists() and any(self.parts.glob("*.parquet"))):
                raise FolderError(f"{self.folder}: holds a run already; --resume to go on with it, or another --out")
            temporary = settings.with_suffix(".tmp")
            temporary.write_text(json.dumps(identity, indent=1, sort_keys=True) + "\n")
            os.replace(temporary, settings)
        self.parts.mkdir(exist_ok=True)

    def close(self) -> None:
        """Release the folder's lock."""
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    # ------------------------------------------------------------------ chunks
    def _chunk_files(self) -> list[Path]:
        return sorted(p for p in self.parts.glob("*.parquet") if p.is_file())

    def _move_aside(self, path: Path, why: str) -> None:
        self.damaged.mkdir(exist_ok=True)
        target = self.damaged / f"{path.name}.{time.strftime('%Y%m%d-%H%M%S')}"
        os.replace(path, target)
        self.warn(f"{path}: {why}; moved to {target} and solved again")

    def _readable(self, path: Path) -> pd.DataFrame | None:
        """The chunk's rows, or None when it is not a whole chunk of this run (moved aside)."""
        match = CHUNK_NAME.match(path.name)
        if match is None:
            self._move_aside(path, "not a chunk of this run (its name is not <set>-<first>-<last>.parquet)")
            return None
        try:
            frame = pd.read_parquet(path)
        except (OSError, ValueError, pyarrow.ArrowException) as exc:
            self._move_aside(path, f"unreadable ({type(exc).__name__})")
            return None
        first, last = int(match["first"]), int(match["last"])
        if list(frame.columns) != self.columns:
            self._move_aside(path, "not the columns of this run's results")
            return None
        if set(frame["set"]) != {match["set"]} or set(frame["problem_id"]) != set(range(first, last + 1)):
            self._move_aside(path, f"does not hold problems {first}-{last} of set {match['set']!r} as its name says")
            return None
        return frame

    def read(self) -> pd.DataFrame:
        """Every readable chunk's rows (the others moved aside)."""
        frames = [frame for path in self._chunk_files() if (frame := self._readable(path)) is not None]
        if not frames:
            return pd.DataFrame(columns=self.columns)
        return pd.concat(frames, ignore_index=True)

    def done(self) -> set[tuple[str, int]]:
        """(set, problem_id) pairs stored in readable chunks."""
        frame = self.read()
        return set(zip(frame["set"], frame["problem_id"]))

    def write(self, set_name: str, ids: list[int], frame: pd.DataFrame) -> Path:
        """Store the rows of problems ``ids`` (a range) of ``set_name``, atomically, never over
        an existing chunk (FolderError if one has the name)."""
        path = self.parts / chunk_name(set_name, ids[0], ids[-1])
        temporary = self.parts / f".{path.name}.{os.getpid()}.tmp"
        frame.to_parquet(temporary, index=False)
        with open(temporary, "rb") as handle:
            os.fsync(handle.fileno())
        try:
            os.link(temporary, path)  # fails when the name exists: a chunk is never replaced
        except FileExistsError:
            raise FolderError(f"{path}: a chunk of these problems is stored already") from None
        finally:
            temporary.unlink()
        return path

    def finalize(self, sort: list[str]) -> Path:
        """Write ``results.parquet``: every readable chunk, sorted by ``sort``."""
        frame = self.read().sort_values(sort, kind="stable").reset_index(drop=True)
        path = self.folder / "results.parquet"
        temporary = path.with_suffix(".tmp")
        frame.to_parquet(temporary, index=False)
        os.replace(temporary, path)
        return path
