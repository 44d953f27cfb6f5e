"""The one problem format: a stack of tasks plus an acceleration box (``docs/library.md``).

A :class:`Problem` is one control instant: tasks ``J_k qdd + drift_k = xdd_k`` of
eq. (1), highest priority first, the box ``lower <= qdd <= upper`` of eq. (7) and, optionally,
rows ``G qdd <= h`` (the qpsolvers convention) with an inner box inside them.
Construction validates everything, so that every method can trust what it gets, and is
cheap enough for a controller that builds one problem every sample: each array is copied
once (the object owns read-only copies) and checked with a handful of calls
(:mod:`sns_vs_qp.values`: real numbers, finite, at most VALUE_LIMIT in size).
Files: one problem is a JSON object ``{"format": "sns-vs-qp/problem", "version": 2, ...}``
with exactly the fields of :meth:`Problem.to_dict` (``meta`` is free-form; version 1, without
rows, is read too); see ``docs/library.md`` for the rules.
"""

from __future__ import annotations

import json
import math
import operator
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ProblemError
from .jsonfile import atomic_write, check_fields, read_json
from .values import FAST_NORM, check_values, describe, float_array, short

FORMAT = "sns-vs-qp/problem"
VERSION = 2
#: The versions :meth:`Problem.from_dict` reads: 1 has no rows.
VERSIONS = (1, 2)

#: The fields of the rows ``G qdd <= h`` and of the inner box (version 2, each pair optional).
ROW_FIELDS = ("G", "h", "inner_lower", "inner_upper")
#: The fields of a problem in a file, and those it must have; the same of a task.
PROBLEM_FIELDS, PROBLEM_REQUIRED = ("format", "version", "name", "lower", "upper", "tasks", *ROW_FIELDS, "meta"), (
    "format", "version", "lower", "upper", "tasks")
TASK_FIELDS, TASK_REQUIRED = ("name", "J", "xdd", "drift"), ("J", "xdd")

#: The dtype of every array of a problem.
_FLOAT = np.dtype(np.float64)


def _where(field: str, task: str | None) -> str:
    """The name of a field in an error: ``lower``, ``task.J``, ``task 'ee'.J``."""
    return field if task is None else f"task {task!r}.{field}" if task else f"task.{field}"


def _owned(value: Any, ndim: int, field: str, task: str | None = None) -> np.ndarray:
    """``value`` as a new float array of ``ndim`` dimensions (:func:`~sns_vs_qp.values.float_array`,
    the field named as a field of the task named ``task``). Its values are checked by the
    caller: all the arrays of a task, or the box, at once against FAST_NORM, and only when
    that fails entry by entry (:func:`~sns_vs_qp.values.check_values`)."""
    if type(value) is np.ndarray and value.dtype is _FLOAT and value.ndim == ndim:
        return value.copy()
    return float_array(value, ndim, _where(field, task))


def check_box_order(lower: np.ndarray, upper: np.ndarray, lower_values: list[float] | None = None,
                    upper_values: list[float] | None = None) -> None:
    """ProblemError naming the first joint of the box with ``lower > upper`` (eq. 7); the
    entries as Python floats when the caller has them (compared as floats, not with numpy)."""
    lower_values = lower.tolist() if lower_values is None else lower_values
    upper_values = upper.tolist() if upper_values is None else upper_values
    if any(map(operator.gt, lower_values, upper_values)):
        i = int(np.flatnonzero(lower > upper)[0])
        raise ProblemError(f"lower[{i}] = {lower[i]} > upper[{i}] = {upper[i]}")


def _name(name: Any, where: str) -> None:
    if type(name) is not str:
        raise ProblemError(f"{where}: expected a string, got {describe(name)}")


def _tasks(tasks: Any) -> tuple:
    """``tasks`` as a tuple when it is a sequence (of anything: the caller checks the items)."""
    if isinstance(tasks, Task):
        raise ProblemError("tasks: expected a sequence of Task, got one Task: write tasks=(task,)")
    if tasks is None or isinstance(tasks, str | bytes | Mapping):
        raise ProblemError(f"tasks: expected a sequence of Task, got {describe(tasks)}")
    try:
        return tuple(tasks)
    except TypeError:
        raise ProblemError(f"tasks: expected a sequence of Task, got {describe(tasks)}") from None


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

    The task keeps read-only float copies of the arrays it is given, and
    ``is_configuration_space``: True for a configuration-space task, ``J = I`` (eq. 11).

    Parameters
    ----------
    J : (m, n) task Jacobian. A configuration-space task (eq. 11) has ``J = I`` (n, n).
    xdd : (m,) desired task acceleration.
    drift : (m,) the term ``Jdot qdot`` of eq. (1); zeros when absent.
    name : label used in tables.
    """

    J: np.ndarray
    xdd: np.ndarray
    drift: np.ndarray
    name: str
    is_configuration_space: bool = field(init=False, repr=False)

    def __init__(self, J: Any, xdd: Any, drift: Any = None, name: str = "") -> None:
        if type(name) is not str:
            _name(name, "task.name")
        J = _owned(J, 2, "J", name)
        xdd = _owned(xdd, 1, "xdd", name)
        m, n = J.shape
        drift = np.zeros(m) if drift is None else _owned(drift, 1, "drift", name)
        J_values = J.ravel().tolist()
        # one hypot of Python floats bounds every number (FAST_NORM); the scan that names one only when it fails
        if not math.hypot(*J_values, *xdd.tolist(), *drift.tolist()) <= FAST_NORM:
            check_values({_where(f, name): a for f, a in (("J", J), ("xdd", xdd), ("drift", drift))})
        if m == 0 or n == 0:
            raise ProblemError(f"{_where('J', name)}: empty matrix of shape {J.shape}")
        if xdd.shape[0] != m:
            raise ProblemError(f"{_where('xdd', name)}: shape {xdd.shape} does not match J's {m} rows")
        if drift.shape[0] != m:
            raise ProblemError(f"{_where('drift', name)}: shape {drift.shape} does not match J's {m} rows")
        J.setflags(write=False)
        xdd.setflags(write=False)
        drift.setflags(write=False)
        configuration_space = m == n and J_values == _identity(n)  # compared as Python floats
        # frozen: the fields set with one update of the instance dict
        vars(self).update(J=J, xdd=xdd, drift=drift, name=name, is_configuration_space=configuration_space)

    @property
    def m(self) -> int:
        """Task dimension m_k."""
        return self.J.shape[0]


@dataclass(frozen=True, eq=False, init=False)
class Problem:
    """One control instant: the task stack (highest priority first) and the box (eq. 7).

    ``sizes`` holds the task dimensions ``(m_1, ..., m_l)``.

    Parameters
    ----------
    tasks : the :class:`Task` s, highest priority first; each ``m_k <= n``.
    lower, upper : (n,) the box, ``lower <= upper``; the problem keeps read-only copies.
    name : label used in tables.
    meta : a dict of anything that says where the problem comes from (a shallow copy is
        kept; :func:`save_problem` needs it to be JSON-ready).
    G, h : (r, n) and (r,): the rows ``G qdd <= h`` (the torque limits ``M qdd + n`` within
        ``[tau_min, tau_max]`` of eq. (4), for instance), given together; None without rows.
    inner_lower, inner_upper : (n,) a box inside ``[lower, upper]`` and inside the rows, for the
        methods that take only a box (:func:`~sns_vs_qp.methods.registry.solve`); given with
        the rows, together; None without.
    """

    tasks: tuple[Task, ...]
    lower: np.ndarray
    upper: np.ndarray
    name: str
    meta: dict = field(default_factory=dict)
    G: np.ndarray | None = None
    h: np.ndarray | None = None
    inner_lower: np.ndarray | None = None
    inner_upper: np.ndarray | None = None
    sizes: tuple[int, ...] = field(init=False, repr=False)

    def __init__(self, tasks: Any, lower: Any, upper: Any, name: str = "", meta: dict | None = None, *,
                 G: Any = None, h: Any = None, inner_lower: Any = None, inner_upper: Any = None) -> None:
        if type(tasks) is not tuple:
            tasks = _tasks(tasks)
        if type(name) is not str:
            _name(name, "problem.name")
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
        if not math.hypot(*lower_values, *upper_values) <= FAST_NORM:
            check_values({"lower": lower, "upper": upper})
        check_box_order(lower, upper, lower_values, upper_values)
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
        if meta is None:
            meta = {}
        elif isinstance(meta, Mapping):
            meta = dict(meta)
        else:
            raise ProblemError(f"meta: expected a dict (or None), got {describe(meta)}")
        rows = (G, h, inner_lower, inner_upper)
        if G is not None or h is not None or inner_lower is not None or inner_upper is not None:
            rows = _rows(lower, upper, *rows)
        # frozen, one update of the instance dict (see Task's)
        vars(self).update(tasks=tasks, lower=lower, upper=upper, name=name, meta=meta, sizes=tuple(sizes),
                          G=rows[0], h=rows[1], inner_lower=rows[2], inner_upper=rows[3])

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.lower)

    @property
    def levels(self) -> int:
        """Number of priority levels l."""
        return len(self.tasks)

    @property
    def rows(self) -> int:
        """Number of rows of ``G qdd <= h`` (0 without rows)."""
        return 0 if self.G is None else len(self.G)

    def inner_problem(self) -> Problem:
        """The problem of the methods that take only a box: the same tasks on the inner box,
        without rows, made once (``solve`` and the runner ask for it at every call); ``self``
        when it has no rows. ProblemError when it has rows and no inner box."""
        if self.G is None:
            return self
        if self.inner_lower is None:
            raise ProblemError(f"problem {self.name!r} has rows G qdd <= h and no inner box "
                               "(inner_lower, inner_upper) for a method that takes only a box")
        if (inner := vars(self).get("_inner")) is None:
            inner = vars(self)["_inner"] = Problem(self.tasks, self.inner_lower, self.inner_upper, self.name,
                                                   self.meta)
        return inner

    # ------------------------------------------------------------------ serialisation
    def to_dict(self) -> dict:
        """The JSON-ready dictionary of the file format (floats kept exactly); the fields of the
        rows and of the inner box only where the problem has them."""
        data = {
            "format": FORMAT,
            "version": VERSION,
            "name": self.name,
            "lower": self.lower.tolist(),
            "upper": self.upper.tolist(),
            "tasks": [
                {"name": t.name, "J": t.J.tolist(), "xdd": t.xdd.tolist(), "drift": t.drift.tolist()}
                for t in self.tasks
            ],
        }
        for name in ROW_FIELDS:
            if (value := getattr(self, name)) is not None:
                data[name] = value.tolist()
        data["meta"] = self.meta
        return data

    @classmethod
    def from_dict(cls, data: Any, where: str = "problem") -> Problem:
        """Build a problem from :meth:`to_dict`'s shape, as strictly as a file is read: exactly
        its fields (``name``, ``drift`` and ``meta`` may be left out), numbers where it has
        numbers (not strings or booleans), ``meta`` an object. Errors name ``where`` and the field."""
        found = data.get("format", FORMAT) if isinstance(data, dict) else FORMAT
        if not (isinstance(found, str) and found == FORMAT):  # another file's, before its other fields
            raise ProblemError(f"{where}: field 'format' is {short(found)}, expected {FORMAT!r}")
        check_fields(data, PROBLEM_FIELDS, PROBLEM_REQUIRED, where, "a problem")
        if type(data["version"]) is not int or data["version"] not in VERSIONS:
            raise ProblemError(f"{where}: field 'version' is {describe(data['version'])}, "
                               f"expected the integer {' or '.join(map(str, VERSIONS))}")
        if data["version"] == 1 and (found := [name for name in ROW_FIELDS if name in data]):
            raise ProblemError(f"{where}: field {found[0]!r} needs version 2 (version 1 has no rows)")
        if not isinstance(data["tasks"], list):
            raise ProblemError(f"{where}: field 'tasks' must be a list, got {describe(data['tasks'])}")
        if not isinstance(data.get("meta", {}), dict):
            raise ProblemError(f"{where}: field 'meta' must be an object, got {describe(data['meta'])}")
        tasks = []
        for k, t in enumerate(data["tasks"]):
            label = f"{where}: tasks[{k}]"
            check_fields(t, TASK_FIELDS, TASK_REQUIRED, label, "a task")
            if "drift" in t and t["drift"] is None:
                raise ProblemError(f"{label}: field 'drift' is null; leave it out for a zero drift")
            try:
                tasks.append(Task(J=t["J"], xdd=t["xdd"], drift=t.get("drift"), name=t.get("name", "")))
            except ProblemError as exc:
                raise ProblemError(f"{label}: {exc}") from None
        try:
            return cls(tasks=tuple(tasks), lower=data["lower"], upper=data["upper"], name=data.get("name", ""),
                       meta=data.get("meta"), **{name: data[name] for name in ROW_FIELDS if name in data})
        except ProblemError as exc:
            raise ProblemError(f"{where}: {exc}") from None


def _rows(lower: np.ndarray, upper: np.ndarray, G: Any, h: Any, inner_lower: Any, inner_upper: Any) -> tuple:
    """The rows ``G qdd <= h`` and the inner box of a problem with the box ``[lower, upper]``,
    as read-only float copies, each pair given together; ProblemError naming the field for a
    wrong shape or value, an inner box outside the box or one that leaves a row
    (:func:`_inside_rows`)."""
    n = lower.shape[0]
    given = {"G": G, "h": h, "inner_lower": inner_lower, "inner_upper": inner_upper}
    for first, second in (("G", "h"), ("inner_lower", "inner_upper")):
        if (given[first] is None) != (given[second] is None):
            one, other = (first, second) if given[second] is None else (second, first)
            raise ProblemError(f"{one}: given without {other}: give both or neither")
    if G is None:
        raise ProblemError("inner_lower: an inner box is the box inside the rows G qdd <= h; give it with G and h")
    G, h = _owned(G, 2, "G"), _owned(h, 1, "h")
    if G.shape[0] == 0 or G.shape[1] != n:
        raise ProblemError(f"G: shape {G.shape}, expected (r, {n}) with r >= 1 rows for the n = {n} joints")
    if h.shape != (G.shape[0],):
        raise ProblemError(f"h: shape {h.shape} does not match G's {G.shape[0]} rows")
    arrays = {"G": G, "h": h}
    if inner_lower is not None:
        arrays["inner_lower"], arrays["inner_upper"] = _owned(inner_lower, 1, "inner_lower"), _owned(
            inner_upper, 1, "inner_upper")
    check_values(arrays)
    if inner_lower is not None:
        inner_lower, inner_upper = arrays["inner_lower"], arrays["inner_upper"]
        for name, inner in (("inner_lower", inner_lower), ("inner_upper", inner_upper)):
            if inner.shape != (n,):
                raise ProblemError(f"{name}: shape {inner.shape} does not match lower's ({n},)")
        for name, low, high in (("inner_lower", lower, inner_lower), ("inner_upper", inner_lower, inner_upper),
                                ("inner_upper", inner_upper, upper)):
            if (outside := np.flatnonzero(low > high)).size:
                i = int(outside[0])
                raise ProblemError(f"{name}[{i}]: the inner box must lie in the box, lower <= inner_lower <= "
                                   f"inner_upper <= upper, but {float(low[i])!r} > {float(high[i])!r} at joint {i}")
        _inside_rows(G, h, inner_lower, inner_upper)
    for array in arrays.values():
        array.setflags(write=False)
    return G, h, inner_lower, inner_upper


def _inside_rows(G: np.ndarray, h: np.ndarray, inner_lower: np.ndarray, inner_upper: np.ndarray) -> None:
    """ProblemError unless every command of the inner box meets the rows, decided exactly:

    .. math:: \\max_{l \\le q \\le u} G_i q = \\sum_j \\max(G_{ij} l_j, G_{ij} u_j) \\le h_i.

    The sums in floats decide a row when they are further from ``h_i`` than their rounding
    bound, ``(n + 2) eps sum_j |max(...)|`` and n subnormals, else in exact rationals."""
    worst, n, floats = np.maximum(G * inner_lower, G * inner_upper), G.shape[1], np.finfo(float)
    sums = worst.sum(axis=1)
    bound = (n + 2) * floats.eps * np.abs(worst).sum(axis=1) + n * floats.smallest_subnormal
    for i in np.flatnonzero(sums + bound > h):
        exact = sum(max(Fraction(g) * Fraction(low), Fraction(g) * Fraction(up))
                    for g, low, up in zip(G[i].tolist(), inner_lower.tolist(), inner_upper.tolist()))
        if exact > Fraction(float(h[i])):
            raise ProblemError(f"inner_lower, inner_upper: the inner box leaves row {i} of G qdd <= h: "
                               f"max G[{i}] qdd over it is {float(exact)!r} > h[{i}] = {float(h[i])!r}")


def load_problem(path: str | Path) -> Problem:
    """Read one problem from a JSON file (format ``sns-vs-qp/problem``, version 2 or 1); ProblemError
    naming the file and the field for anything :meth:`Problem.from_dict` or the file rejects."""
    return Problem.from_dict(read_json(path), where=str(path))


def problem_json(problem: Problem, **dumps) -> str:
    """``problem`` as JSON text (``json.dumps`` of :meth:`Problem.to_dict` with ``dumps``);
    ProblemError when it is not a Problem or its ``meta`` is not JSON-ready."""
    if not isinstance(problem, Problem):
        raise ProblemError(f"expected a Problem to write, got {describe(problem)}")
    try:
        return json.dumps(problem.to_dict(), **dumps)
    except (TypeError, ValueError) as exc:
        raise ProblemError(f"problem {problem.name!r}: meta: cannot be written as JSON ({exc})") from None


def save_problem(problem: Problem, path: str | Path) -> None:
    """Write one problem as JSON (atomically); :func:`load_problem` gives back the same numbers bit for bit."""
    text = problem_json(problem, indent=1) + "\n"
    with atomic_write(path) as f:
        f.write(text)
