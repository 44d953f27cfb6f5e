"""The numbers of the package's inputs: real numbers, finite, at most VALUE_LIMIT in size.

Every array a problem, a set of joint limits or a robot state is built from goes through
:func:`float_array` (a new float64 array of the right number of dimensions, its entries
real numbers: not booleans, strings, complex numbers or None, and not ragged), then through
a check of its values: cheaply, :data:`FAST_NORM` bounds the Euclidean norm of all the
entries at once (one ``math.hypot`` of Python floats: NaN, an infinity or a large entry
fails it), and only when that fails :func:`check_values` looks at each entry and names
the first one that is not finite or exceeds VALUE_LIMIT. ``docs/library.md`` states the
rules for users.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import fields
from typing import Any

import numpy as np

from .errors import ProblemError
from .tolerances import VALUE_LIMIT

#: The cheap test of the values of a problem: ``math.hypot(*entries) <= FAST_NORM`` implies
#: that every entry is finite and at most VALUE_LIMIT in size (half of it, so that the test
#: holds whatever the rounding of hypot); when it fails, :func:`check_values` decides.
FAST_NORM = VALUE_LIMIT / 2

_FLOAT = np.dtype(np.float64)

#: VALUE_LIMIT as messages write it.
LIMIT_TEXT = f"{VALUE_LIMIT:g}".replace("e+", "e")

#: What an array of each numpy kind holds, for the message that rejects it.
_KINDS = {"b": "booleans", "c": "complex numbers", "U": "strings", "S": "bytes", "M": "dates",
          "m": "time spans", "V": "records"}


def short(value: Any) -> str:
    """``value``'s repr for an error message, on one line and shortened to 60 characters."""
    text = " ".join(repr(value).split())
    return text if len(text) <= 60 else text[:57] + "..."


def describe(value: Any) -> str:
    """``value`` for an error message: its repr (:func:`short`) and its type."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1} digits"
    return f"{short(value)} ({type(value).__name__})"


def _index(index: tuple[int, ...]) -> str:
    return f"[{', '.join(map(str, index))}]" if index else ""


def real(value: Any, where: str, error: type[Exception] = ProblemError) -> float:
    """``value`` as a float when it is a real number (an int, a float, a numpy integer or
    float, a Fraction; not a bool), else ``error`` naming ``where``. Its size is not checked
    here, except that an integer too large for a float is rejected as exceeding VALUE_LIMIT."""
    if type(value) is float:
        return value
    if isinstance(value, bool | np.bool_):
        raise error(f"{where}: {describe(value)} is not a number")
    if isinstance(value, numbers.Real):
        try:
            return float(value)
        except OverflowError:
            raise error(f"{where}: {describe(value)} exceeds the limit |value| <= {LIMIT_TEXT}") from None
    if isinstance(value, numbers.Complex):
        raise error(f"{where}: {short(value)} is complex, expected a real number")
    if isinstance(value, str):
        raise error(f"{where}: {short(value)} is a string, expected a number")
    raise error(f"{where}: {describe(value)} is not a number")


def bounded(value: Any, where: str, error: type[Exception] = ProblemError) -> float:
    """:func:`real` of ``value``, also finite and at most VALUE_LIMIT in size."""
    x = real(value, where, error)
    if not -VALUE_LIMIT <= x <= VALUE_LIMIT:
        raise error(f"{where}: {_problem_with(x)}")
    return x


def _problem_with(x: float) -> str:
    if math.isfinite(x):
        return f"value {x!r} exceeds the limit |value| <= {LIMIT_TEXT}"
    return f"value {x!r} is not finite"


def float_array(value: Any, ndim: int, where: str) -> np.ndarray:
    """``value`` as a new C-ordered float64 array of ``ndim`` dimensions whose entries were
    real numbers (:func:`real`); ProblemError naming ``where`` (and the index of a bad
    entry) when it is not one. The values themselves (finite, at most VALUE_LIMIT) are
    checked by the caller: with :data:`FAST_NORM`, then :func:`check_values`."""
    if type(value) is np.ndarray and value.dtype is _FLOAT and value.ndim == ndim:
        return value.copy()
    if isinstance(value, list | tuple):
        return _from_lists(value, ndim, where)
    if isinstance(value, np.ndarray):
        arr = value
    else:
        try:
            arr = np.asarray(value)
        except Exception as exc:  # whatever an object's __array__ raises
            raise ProblemError(f"{where}: not an array of numbers: {describe(value)} ({exc})") from None
    if arr.dtype.kind == "O":
        return _from_lists(arr.tolist(), ndim, where)
    if arr.ndim != ndim:
        got = describe(value) if arr.ndim == 0 else f"shape {arr.shape}"
        raise ProblemError(f"{where}: expected a {ndim}-d array, got {got}")
    if arr.dtype.kind not in "iuf":
        raise ProblemError(f"{where}: an array of {_KINDS.get(arr.dtype.kind, arr.dtype.name)} ({arr.dtype}), "
                           "expected real numbers")
    return np.array(arr, dtype=float, order="C")


def _from_lists(value: list | tuple, ndim: int, where: str) -> np.ndarray:
    flat: list[float] = []
    shape = _walk(value, ndim, where, (), flat)
    return np.array(flat, dtype=float).reshape(shape)


def _walk(node: Any, depth: int, where: str, index: tuple[int, ...], flat: list[float]) -> tuple[int, ...]:
    """Append the entries of the nested lists ``node`` (``depth`` levels deep) to ``flat``;
    their shape."""
    if depth == 0:
        if type(node) is float:
            flat.append(node)
        elif isinstance(node, list | tuple | np.ndarray):
            raise ProblemError(f"{where}: expected a {len(index)}-d array, but {where}{_index(index)} is "
                               f"{describe(node)}")
        else:
            flat.append(real(node, f"{where}{_index(index)}"))
        return ()
    if isinstance(node, np.ndarray):
        node = node.tolist()
    if not isinstance(node, list | tuple):
        got = f"got {describe(node)}" if not index else f"but {where}{_index(index)} is {describe(node)}"
        raise ProblemError(f"{where}: expected a {depth + len(index)}-d array, {got}")
    first: tuple[int, ...] | None = None
    for i, child in enumerate(node):
        shape = _walk(child, depth - 1, where, (*index, i), flat)
        if first is None:
            first = shape
        elif shape != first:
            raise ProblemError(f"{where}: ragged: {where}{_index((*index, i))} has shape {shape}, "
                               f"{where}{_index((*index, 0))} has shape {first}")
    return (len(node), *(first if first is not None else (0,) * (depth - 1)))


def check_values(fields: dict[str, np.ndarray]) -> None:
    """ProblemError naming the first entry of the arrays ``fields`` (by label) that is not
    finite or exceeds VALUE_LIMIT in size; nothing when there is none."""
    for label, arr in fields.items():
        bad = ~(np.abs(arr) <= VALUE_LIMIT)  # NaN fails the comparison
        if bad.any():
            idx = tuple(int(i) for i in np.argwhere(bad)[0])
            raise ProblemError(f"{label}{list(idx)}: {_problem_with(float(arr[idx]))}")


def same_kind(value: Any, default: Any) -> bool:
    """Whether ``value`` can stand for a setting whose default is ``default``: an int for an
    int, a real number (finite, at most VALUE_LIMIT in size) for a float, True or False for a
    bool, a list or tuple of the kind of the default's first item for a tuple, else an
    instance of the default's type."""
    if isinstance(default, bool) or isinstance(value, bool):
        return isinstance(value, bool) and isinstance(default, bool)
    if isinstance(default, int):
        return isinstance(value, int)
    if isinstance(default, float):
        return isinstance(value, int | float) and -VALUE_LIMIT <= value <= VALUE_LIMIT
    if isinstance(default, tuple):
        return isinstance(value, list | tuple) and all(same_kind(v, d) for v in value for d in default[:1])
    return isinstance(value, type(default))


def check_kinds(settings: Any, where: str) -> None:
    """ProblemError naming ``where`` and the first field of the dataclass ``settings`` whose
    value is not of its default's kind (:func:`same_kind`)."""
    for f in fields(settings):
        value = getattr(settings, f.name)
        if not same_kind(value, f.default):
            kind = type(f.default).__name__
            kinds = {"float": f"float (finite, at most {LIMIT_TEXT} in size)", "tuple": "list of numbers"}
            kind = kinds.get(kind, kind)
            raise ProblemError(f"{where}: parameter {f.name!r} = {short(value)} should be a {kind} "
                               f"like its default {f.default!r}")
