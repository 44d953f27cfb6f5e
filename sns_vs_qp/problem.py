"""The one problem format: a stack of tasks plus an acceleration box (DESIGN.md).

A :class:`Problem` is one control instant: tasks ``J_k qdd + drift_k = xdd_k`` of
eq. (1), highest priority first, and the box ``lower <= qdd <= upper`` of eq. (7).
Construction validates everything, so that every method can trust what it gets.
:meth:`Task._adopt` and :meth:`Problem._adopt` are the internal fast path of the closed
loop (:func:`~sns_vs_qp.robots.frame_task`, :func:`~sns_vs_qp.simulation.run_scenario`,
~1000 problems a simulated second): the same objects from arrays the caller has just made,
taken over instead of copied, with the same checks made cheaply and the public constructor
run for its error whenever one fails.
Files: one problem is a JSON object ``{"format": "sns-vs-qp/problem", "version": 1, ...}``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ProblemError

FORMAT = "sns-vs-qp/problem"
VERSION = 1


def all_finite(*arrays: np.ndarray) -> bool:
    """True when every entry of the float arrays is finite, cheaply for small arrays (one
    ``sum`` of Python floats an array: it is finite exactly when each entry is, bar an
    overflow of the sum, entries near 1e308, which then count as not finite here: callers
    fall back to the full check). No numpy warning either way."""
    total = 0.0
    for arr in arrays:
        total += sum(arr.ravel(order="K").tolist())
    return math.isfinite(total)


def _floats(arr: Any, ndim: int) -> bool:
    """True for a float64 ndarray (not a subclass) of ``ndim`` dimensions."""
    return type(arr) is np.ndarray and arr.dtype == np.float64 and arr.ndim == ndim


def _array(value: Any, where: str, ndim: int) -> np.ndarray:
    """Return ``value`` as a read-only float array of ``ndim`` dimensions (a copy), or raise."""
    if _floats(value, ndim):  # the common case, cheaply
        arr = np.array(value)
        if all_finite(arr):
            arr.setflags(write=False)
            return arr
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ProblemError(f"{where}: not an array of numbers: {value!r} ({exc})") from None
    if arr.ndim != ndim:
        raise ProblemError(f"{where}: expected {ndim}-d array, got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ProblemError(f"{where}{list(idx)}: value {arr[idx]} is not finite")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Task:
    """One level of the stack: ``J qdd + drift = xdd`` (eq. 1).

    Parameters
    ----------
    J : (m, n) task Jacobian. A configuration-space task (eq. 11) has ``J = I`` (n, n).
    xdd : (m,) desired task acceleration.
    drift : (m,) the term ``Jdot qdot`` of eq. (1); zeros when absent.
    name : label used in tables.
    """

    J: np.ndarray
    xdd: np.ndarray
    drift: np.ndarray | None = None
    name: str = ""

    def __post_init__(self) -> None:
        where = f"task {self.name!r}" if self.name else "task"
        J = _array(self.J, f"{where}.J", 2)
        xdd = _array(self.xdd, f"{where}.xdd", 1)
        drift = np.zeros(len(xdd)) if self.drift is None else self.drift
        drift = _array(drift, f"{where}.drift", 1)
        m = J.shape[0]
        if m == 0 or J.shape[1] == 0:
            raise ProblemError(f"{where}.J: empty matrix of shape {J.shape}")
        if xdd.shape != (m,):
            raise ProblemError(f"{where}.xdd: shape {xdd.shape} does not match J's {m} rows")
        if drift.shape != (m,):
            raise ProblemError(f"{where}.drift: shape {drift.shape} does not match J's {m} rows")
        object.__setattr__(self, "J", J)
        object.__setattr__(self, "xdd", xdd)
        object.__setattr__(self, "drift", drift)

    @classmethod
    def _adopt(cls, J: np.ndarray, xdd: np.ndarray, drift: np.ndarray, name: str = "") -> Task:
        """Internal (the closed loop's fast path): ``Task(J=J, xdd=xdd, drift=drift,
        name=name)`` for arrays the caller has just made and no one else holds, which
        become the task's own (made read-only, not copied). Every check of the constructor
        is made, cheaply, on float64 arrays; for anything else, or when a check fails, the
        constructor runs on the same arguments (its copies, or its error)."""
        if _floats(J, 2) and _floats(xdd, 1) and _floats(drift, 1):
            m = J.shape[0]
            if m and J.shape[1] and xdd.shape == (m,) and drift.shape == (m,) and all_finite(J, xdd, drift):
                J.setflags(write=False)
                xdd.setflags(write=False)
                drift.setflags(write=False)
                task = object.__new__(cls)
                vars(task).update(J=J, xdd=xdd, drift=drift, name=name)  # frozen: not through __setattr__
                return task
        return cls(J=J, xdd=xdd, drift=drift, name=name)

    @property
    def m(self) -> int:
        """Task dimension m_k."""
        return self.J.shape[0]

    @property
    def is_configuration_space(self) -> bool:
        """True for a configuration-space task, ``J = I`` (eq. 11)."""
        m, n = self.J.shape
        return m == n and np.array_equal(self.J, np.eye(n))


@dataclass(frozen=True, eq=False)
class Problem:
    """One control instant: the task stack (highest priority first) and the box (eq. 7)."""

    tasks: tuple[Task, ...]
    lower: np.ndarray
    upper: np.ndarray
    name: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        tasks = tuple(self.tasks)
        if not tasks:
            raise ProblemError(f"problem {self.name!r}: tasks: the stack is empty")
        for k, task in enumerate(tasks):
            if not isinstance(task, Task):
                raise ProblemError(f"tasks[{k}]: expected a Task, got {type(task).__name__}")
        lower = _array(self.lower, "lower", 1)
        upper = _array(self.upper, "upper", 1)
        n = len(lower)
        if n == 0:
            raise ProblemError("lower: the box has no joints")
        if upper.shape != (n,):
            raise ProblemError(f"upper: shape {upper.shape} does not match lower's ({n},)")
        wrong = lower > upper
        if wrong.any():
            i = int(np.flatnonzero(wrong)[0])
            raise ProblemError(f"lower[{i}] = {lower[i]} > upper[{i}] = {upper[i]}")
        for k, task in enumerate(tasks):
            label = f"tasks[{k}]" + (f" ({task.name})" if task.name else "")
            if task.J.shape[1] != n:
                raise ProblemError(f"{label}.J: {task.J.shape[1]} columns, but the box has n = {n}")
            if task.m > n:
                raise ProblemError(f"{label}.J: m = {task.m} rows exceed n = {n} joints")
        object.__setattr__(self, "tasks", tasks)
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "meta", dict(self.meta))

    @classmethod
    def _adopt(cls, tasks: tuple[Task, ...], lower: np.ndarray, upper: np.ndarray, name: str = "") -> Problem:
        """Internal (the closed loop's fast path): ``Problem(tasks=tasks, lower=lower,
        upper=upper, name=name)`` for a tuple of tasks and box arrays the caller has just
        made (or read-only ones), which become the problem's own (made read-only, not
        copied). Every check of the constructor is made, cheaply, on float64 arrays; for
        anything else, or when a check fails, the constructor runs on the same arguments."""
        if type(tasks) is tuple and tasks and _floats(lower, 1) and _floats(upper, 1):
            n = lower.shape[0]
            if n and upper.shape == (n,) and all_finite(lower, upper) and not np.count_nonzero(lower > upper) \
                    and all(isinstance(task, Task) and task.J.shape[1] == n and task.J.shape[0] <= n
                            for task in tasks):
                lower.setflags(write=False)
                upper.setflags(write=False)
                problem = object.__new__(cls)
                vars(problem).update(tasks=tasks, lower=lower, upper=upper, name=name, meta={})
                return problem
        return cls(tasks=tasks, lower=lower, upper=upper, name=name)

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.lower)

    @property
    def levels(self) -> int:
        """Number of priority levels l."""
        return len(self.tasks)

    @property
    def sizes(self) -> tuple[int, ...]:
        """Task dimensions (m_1, ..., m_l)."""
        return tuple(t.m for t in self.tasks)

    # ------------------------------------------------------------------ serialisation
    def to_dict(self) -> dict:
        """The JSON-ready dictionary of the file format (floats kept exactly)."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "name": self.name,
            "lower": self.lower.tolist(),
            "upper": self.upper.tolist(),
            "tasks": [
                {"name": t.name, "J": t.J.tolist(), "xdd": t.xdd.tolist(), "drift": t.drift.tolist()}
                for t in self.tasks
            ],
            "meta": self.meta,
        }

    @classmethod
    def from_dict(cls, data: Any, where: str = "problem") -> Problem:
        """Build a problem from :meth:`to_dict`'s shape; errors name ``where`` and the field."""
        if not isinstance(data, dict):
            raise ProblemError(f"{where}: expected a JSON object, got {type(data).__name__}")
        if data.get("format") != FORMAT:
            raise ProblemError(f"{where}: field 'format' is {data.get('format')!r}, expected {FORMAT!r}")
        if data.get("version") != VERSION:
            raise ProblemError(f"{where}: field 'version' is {data.get('version')!r}, expected {VERSION}")
        for key in ("lower", "upper", "tasks"):
            if key not in data:
                raise ProblemError(f"{where}: missing field {key!r}")
        if not isinstance(data["tasks"], list):
            raise ProblemError(f"{where}: field 'tasks' must be a list, got {data['tasks']!r}")
        try:
            tasks = []
            for k, t in enumerate(data["tasks"]):
                if not isinstance(t, dict):
                    raise ProblemError(f"tasks[{k}]: expected an object, got {t!r}")
                for key in ("J", "xdd"):
                    if key not in t:
                        raise ProblemError(f"tasks[{k}]: missing field {key!r}")
                tasks.append(Task(J=t["J"], xdd=t["xdd"], drift=t.get("drift"), name=t.get("name", "")))
            return cls(
                tasks=tuple(tasks),
                lower=data["lower"],
                upper=data["upper"],
                name=data.get("name", ""),
                meta=data.get("meta", {}),
            )
        except ProblemError as exc:
            raise ProblemError(f"{where}: {exc}") from None


def load_problem(path: str | Path) -> Problem:
    """Read one problem from a JSON file (format ``sns-vs-qp/problem``, version 1)."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ProblemError(f"{path}: no such file") from None
    except OSError as exc:
        raise ProblemError(f"{path}: cannot read ({exc})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ProblemError(f"{path}: not JSON: {exc}") from None
    return Problem.from_dict(data, where=str(path))


def save_problem(problem: Problem, path: str | Path) -> None:
    """Write one problem as JSON; :func:`load_problem` gives back the same numbers bit for bit."""
    Path(path).write_text(json.dumps(problem.to_dict(), indent=1) + "\n")
