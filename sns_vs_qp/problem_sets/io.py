"""One file per problem set: JSON Lines.

Line 1 is the header ``{"format": "sns-vs-qp/set", "version": 2, "name": ..., "generator":
{...}, "count": N}``, carrying the generator's parameters (``generator`` is free-form, like a
problem's ``meta``); each following line is one problem in the format of
:meth:`~.problem.Problem.to_dict` (a version 1 set, without rows, is read too). Floats are
written by ``json`` (shortest round-trip repr), so loading gives back the same numbers bit for
bit. Reading is as strict as for one problem (:func:`~sns_vs_qp.problem.load_problem`):
exactly the header's fields, numbers where numbers belong; every error names the file and the
line.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ProblemError
from ..jsonfile import as_path, atomic_write, check_fields, parse, read_text
from ..problem import Problem, problem_json
from ..values import describe, short

SET_FORMAT = "sns-vs-qp/set"
SET_VERSION = 2
#: The versions :func:`load_set` reads: a version 1 set holds problems without rows.
SET_VERSIONS = (1, 2)

#: The fields of a set file's header, and those it must have.
HEADER_FIELDS, HEADER_REQUIRED = ("format", "version", "name", "generator", "count"), ("format", "version", "name",
                                                                                       "count")


@dataclass
class ProblemSet:
    """A named list of problems and the parameters of the generator that made them."""

    name: str
    problems: list[Problem]
    generator: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.problems)

    def __iter__(self):
        return iter(self.problems)

    def __getitem__(self, i: int) -> Problem:
        return self.problems[i]


def save_set(problem_set: ProblemSet, path: str | Path) -> None:
    """Write ``problem_set`` as JSON Lines (header line, then one problem per line), atomically."""
    header = {
        "format": SET_FORMAT,
        "version": SET_VERSION,
        "name": problem_set.name,
        "generator": problem_set.generator,
        "count": len(problem_set),
    }
    for i, problem in enumerate(problem_set):
        if not isinstance(problem, Problem):
            raise ProblemError(f"set {problem_set.name!r}: problems[{i}]: expected a Problem, got {describe(problem)}")
    with atomic_write(path) as f:
        f.write(_header_json(header, path) + "\n")
        for problem in problem_set:
            f.write(problem_json(problem) + "\n")


def _header_json(header: dict, path: str | Path) -> str:
    try:
        return json.dumps(header)
    except (TypeError, ValueError) as exc:
        raise ProblemError(f"{path}: set {header['name']!r}: generator: cannot be written as JSON ({exc})") from None


def load_set(path: str | Path) -> ProblemSet:
    """Read a set written by :func:`save_set`; errors name the file and the line."""
    path = as_path(path)
    lines = read_text(path).split("\n")
    if lines and lines[-1] == "":
        lines.pop()  # the newline that ends the last line
    if not lines:
        raise ProblemError(f"{path}: empty file, expected a set header line (format {SET_FORMAT!r})")
    records = [parse(line, f"{path}:{number}", one_line=True) for number, line in enumerate(lines, start=1)]
    header = records[0]
    found = header.get("format") if isinstance(header, dict) else None
    if not (isinstance(found, str) and found == SET_FORMAT):
        raise ProblemError(f"{path}:1: header field 'format' is {short(found)}, expected {SET_FORMAT!r}")
    check_fields(header, HEADER_FIELDS, HEADER_REQUIRED, f"{path}:1: header", "a set header")
    if type(header["version"]) is not int or header["version"] not in SET_VERSIONS:
        raise ProblemError(f"{path}:1: header field 'version' is {describe(header['version'])}, "
                           f"expected the integer {' or '.join(map(str, SET_VERSIONS))}")
    if type(header["name"]) is not str:
        raise ProblemError(f"{path}:1: header field 'name' must be a string, got {describe(header['name'])}")
    count = header["count"]
    if type(count) is not int or count < 0:
        raise ProblemError(f"{path}:1: header field 'count' must be an integer >= 0, got {describe(count)}")
    generator = header.get("generator", {})
    if not isinstance(generator, dict):
        raise ProblemError(f"{path}:1: header field 'generator' must be an object, got {describe(generator)}")
    problems = [Problem.from_dict(r, where=f"{path}:{i}") for i, r in enumerate(records[1:], start=2)]
    if header["version"] == 1 and (rows := [i for i, p in enumerate(problems, start=2) if p.rows]):
        raise ProblemError(f"{path}:{rows[0]}: a problem with rows in a version 1 set (rows need version 2)")
    if len(problems) != count:
        raise ProblemError(f"{path}: header says count = {count}, file holds {len(problems)} problems")
    return ProblemSet(name=header["name"], problems=problems, generator=generator)
