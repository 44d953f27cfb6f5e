"""What every page of docs/results/ shares: the run's context, the page's header (script,
command, date, version and commit, the ``pinv`` yardstick at its start and end), Markdown
tables, and the package's commands run in a subprocess of this checkout."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from sns_vs_qp import __version__
from sns_vs_qp.benchmark.environment import time_pinv

#: The checkout: the package imported and run from it.
ROOT = Path(__file__).resolve().parents[2]


def shell(*words: str) -> str:
    """The standard output of a command run in :data:`ROOT`, stripped ('' when it fails)."""
    try:
        return subprocess.run(words, cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def code_version() -> str:
    """``sns_vs_qp <version>`` and, in a git checkout, the short commit (with a mark when the
    package's files differ from it)."""
    commit = shell("git", "rev-parse", "--short", "HEAD")
    if not commit:
        return f"sns_vs_qp {__version__}"
    dirty = shell("git", "status", "--porcelain", "--", "sns_vs_qp")
    return f"sns_vs_qp {__version__} at commit {commit}" + (" with uncommitted changes to the package" if dirty else "")


def yardstick_us() -> float:
    """The ``pinv`` yardstick [us] (benchmark.environment.time_pinv), measured anew."""
    return time_pinv() * 1e6


def table(header: list[str], rows: list[list]) -> str:
    """A Markdown table; each cell as ``str`` gives it."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows])


def us(value: float) -> str:
    """A time in microseconds, to three significant digits, thousands separated."""
    return f"{value:,.0f}" if value >= 100 else f"{value:.3g}"


def share(value: float) -> str:
    return f"{value:.1%}"


@dataclass
class Context:
    """One call of ``scripts/make_results.py``: ``quick`` (smaller counts), ``out`` (the folder
    of the pages), ``pictures`` (of docs/report.png), ``scratch`` (run folders), ``jobs``
    (processes), ``command`` (the call, as the header shows it)."""

    quick: bool
    out: Path
    pictures: Path
    scratch: Path
    jobs: int
    command: str
    started: float = field(default_factory=time.perf_counter)
    yardstick_start: float = 0.0

    def count(self, full: int, quick: int) -> int:
        """``full`` problems (or runs, seconds) for the page, ``quick`` with ``--quick``."""
        return quick if self.quick else full

    def begin(self) -> None:
        """The page starts: its clock and its first yardstick."""
        self.started = time.perf_counter()
        self.yardstick_start = yardstick_us()

    def header(self, title: str, note: str = "") -> str:
        """The page's title and its italic header; ``note`` adds what the page's numbers are."""
        took = time.perf_counter() - self.started
        day = shell("date", "+%F") or "an unknown day"
        line = (f"*Written by `scripts/make_results.py` (`{self.command}`) on {day}, "
                f"{code_version()}, in {took:.0f} s{' at --quick counts' if self.quick else ''}. The yardstick, the "
                f"median time of `numpy.linalg.pinv` of a 3 x 7 random matrix in the same process "
                f"(benchmark.environment.pinv_yardstick): {self.yardstick_start:.0f} us at the start, "
                f"{yardstick_us():.0f} us at the end.{' ' + note if note else ''}*")
        return f"# {title}\n\n{line}"

    def write(self, name: str, title: str, sections: list[str], note: str = "") -> Path:
        """Write the page ``name``.md: the header, then the sections (Markdown, in order)."""
        path = self.out / f"{name}.md"
        path.write_text("\n\n".join([self.header(title, note), *sections]).rstrip() + "\n")
        return path


def run_package(words: list[str], log=print) -> dict:
    """``python -m sns_vs_qp WORDS`` in a process of its own, from this checkout: its
    ``seconds`` (wall) and ``stdout``."""
    path = [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(path)}
    log("running: python -m sns_vs_qp " + " ".join(words))
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "sns_vs_qp", *words], cwd=ROOT, env=env, capture_output=True,
                          text=True)
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"python -m sns_vs_qp {' '.join(words)}: exit {done.returncode}\n{done.stderr[-2000:]}")
    return {"seconds": seconds, "stdout": done.stdout}
