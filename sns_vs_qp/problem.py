"""The one problem format: a stack of tasks plus an acceleration box (``docs/library.md``).

A :class:`Problem` is one control instant: tasks ``J_k qdd + drift_k = xdd_k`` of
eq. (1), highest priority first, and the box ``lower <= qdd <= upper`` of eq. (7).
Construction validates everything, so that every method can trust what it gets, and is
cheap enough for a controller that builds one problem every sample: each array is copied
once (the object owns read-only copies) and checked with a handful of numpy calls.
Files: one problem is a JSON object ``{"format": "sns-vs-qp/problem", "version": 1, ...}``.
"""

from __future__ import annotations

import json
import math
import operator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ProblemError

FORMAT = "sns-vs-qp/problem"
VERSION = 1

#: The dtype of every array of a problem.
_FLOAT = np.dtype(np.float64)


def _where(field: str, task: str | None) -> str:
    """The name of a field in an error: ``lower``, ``task.J``, ``task 'ee'.J``."""
    return field if task is None else f"task {task!r}.{field}" if task else f"task.{field}"


def _owned(value: Any, ndim: int, field: str, task: str | None = None) -> np.ndarray:
    """``value`` as a new float array of ``ndim`` dimensions; ProblemError naming the field (of
    the task named ``task``) when it is not one. Finiteness is checked by the caller: the
    entries are finite when their sum is (one ``sum`` of Python floats, cheap on small
    arrays), and only a sum that is not goes to :func:`_check_finite`."""
    if type(value) is np.ndarray and value.dtype is _FLOAT and value.ndim == ndim:
        return value.copy()
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ProblemError(f"{_where(field, task)}: not an array of numbers: {value!r} ({exc})") from None
    if arr.ndim != ndim:
        raise ProblemError(f"{_where(field, task)}: expected {ndim}-d array, got shape {arr.shape}")
    return arr


def _check_finite(fields: dict[str, np.ndarray], task: str | None = None) -> None:
    """ProblemError naming the first entry of the arrays ``fields`` that is not finite (none
    when a sum of them overflowed near 1e308)."""
    for name, arr in fields.items():
        bad = ~np.isfinite(arr)
        if bad.any():
            idx = tuple(int(i) for i in np.argwhere(bad)[0])
            raise ProblemError(f"{_where(name, task)}{list(idx)}: value {arr[idx]} is not finite")


#: ``I_n`` as a list of floats, by n.
_IDENTITY: dict[int, list[float]] = {}


def _identity(n: int) -> list[float]:
    """The entries of ``I_n`` as a list of floats (to compare with a task's ``J``)."""
    identity = _IDENTITY.get(n)
    if identity is None:
        identity = _IDENTITY[n] = np.eye(n).ravel().tolist()
    return identity


@dataclass(frozen=True, eq=False, init=False)
class Task:
    """One level of the stack: ``J qdd + drift = xdd`` (eq. 1).

    Parameters
    ----------
    J : (m, n) task Jacobian. A configuration-space task (eq. 11) has ``J = I`` (n, n).
    xdd : (m,) desired task acceleration.
    drift : (m,) the term ``Jdot qdot`` of eq. (1); zeros when absent.
    name : label used in tables.

    The task keeps read-only float copies of the arrays it is given, and
    ``is_configuration_space``: True for a configuration-space task, ``J = I`` (eq. 11).
    """

    J: np.ndarray
    xdd: np.ndarray
    drift: np.ndarray | None
    name: str

    def __init__(self, J: Any, xdd: Any, drift: Any = None, name: str = "") -> None:
        J = _owned(J, 2, "J", name)
        xdd = _owned(xdd, 1, "xdd", name)
        m, n = J.shape
        drift = np.zeros(m) if drift is None else _owned(drift, 1, "drift", name)
        J_values = J.ravel().tolist()
        if not math.isfinite(sum(J_values) + sum(xdd.tolist()) + sum(drift.tolist())):
            _check_finite({"J": J, "xdd": xdd, "drift": drift}, name)
        if m == 0 or n == 0:
            raise ProblemError(f"{_where('J', name)}: empty matrix of shape {J.shape}")
        if xdd.shape[0] != m:
            raise ProblemError(f"{_where('xdd', name)}: shape {xdd.shape} does not match J's {m} rows")
        if drift.shape[0] != m:
            raise ProblemError(f"{_where('drift', name)}: shape {drift.shape} does not match J's {m} rows")
        J.setflags(write=False)
        xdd.setflags(write=False)
        drift.setflags(write=False)
        configuration_space = m == n and J_values == _identity(n)
        # frozen: not through __setattr__
        vars(self).update(J=J, xdd=xdd, drift=drift, name=name, is_configuration_space=configuration_space)

    @property
    def m(self) -> int:
        """Task dimension m_k."""
        return self.J.shape[0]


@dataclass(frozen=True, eq=False, init=False)
class Problem:
    """One control instant: the task stack (highest priority first) and the box (eq. 7).

    Parameters
    ----------
    tasks : the :class:`Task` s, highest priority first; each ``m_k <= n``.
    lower, upper : (n,) the box, ``lower <= upper``; the problem keeps read-only copies.
    name : label used in tables.
    meta : anything that says where the problem comes from (a copy is kept).

    ``sizes`` holds the task dimensions ``(m_1, ..., m_l)``.
    """

    tasks: tuple[Task, ...]
    lower: np.ndarray
    upper: np.ndarray
    name: str
    meta: dict = field(default_factory=dict)

    def __init__(self, tasks: Any, lower: Any, upper: Any, name: str = "", meta: dict | None = None) -> None:
        tasks = tuple(tasks)
        if not tasks:
            raise ProblemError(f"problem {name!r}: tasks: the stack is empty")
        lower = _owned(lower, 1, "lower")
        upper = _owned(upper, 1, "upper")
        n = lower.shape[0]
        if n == 0:
            raise ProblemError("lower: the box has no joints")
        if upper.shape[0] != n:
            raise ProblemError(f"upper: shape {upper.shape} does not match lower's ({n},)")
        lower_values, upper_values = lower.tolist(), upper.tolist()
        if not math.isfinite(sum(lower_values) + sum(upper_values)):
            _check_finite({"lower": lower, "upper": upper})
        if any(map(operator.gt, lower_values, upper_values)):
            i = int(np.flatnonzero(lower > upper)[0])
            raise ProblemError(f"lower[{i}] = {lower[i]} > upper[{i}] = {upper[i]}")
        lower.setflags(write=False)
        upper.setflags(write=False)
        sizes = []
        for k, task in enumerate(tasks):
            if not isinstance(task, Task):
                raise ProblemError(f"tasks[{k}]: expected a Task, got {type(task).__name__}")
            m, columns = task.J.shape
            if columns != n or m > n:
                label = f"tasks[{k}]" + (f" ({task.name})" if task.name else "")
                if columns != n:
                    raise ProblemError(f"{label}.J: {columns} columns, but the box has n = {n}")
                raise ProblemError(f"{label}.J: m = {m} rows exceed n = {n} joints")
            sizes.append(m)
        meta = dict(meta) if meta else {}
        vars(self).update(tasks=tasks, lower=lower, upper=upper, name=name, meta=meta, sizes=tuple(sizes))

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.lower)

    @property
    def levels(self) -> int:
        """Number of priority levels l."""
        return len(self.tasks)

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
