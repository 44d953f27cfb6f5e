"""The checks every generator's parameters share.

A generator's parameters are a frozen dataclass whose defaults are the set's defaults;
:func:`check_parameters` holds each field to its default's kind
(:func:`~sns_vs_qp.values.check_kinds`), so that a parameter from the command line or a
file is named when it is wrong, before any problem is made; :func:`with_overrides` names
an unknown one. The ranges (a share in [0, 1], a positive width) are each generator's own,
after this check.
"""

from __future__ import annotations

from dataclasses import fields, replace
from typing import TYPE_CHECKING, Any, TypeVar

from ..errors import ProblemError
from ..values import check_kinds, short

#: The largest number of joints a generated set may have: a problem of 1000 joints already
#: costs a method about a second, and the sets are benchmarks of many problems.
MAX_JOINTS = 1000

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

# A generator's parameters (a dataclass).
P = TypeVar("P", bound="DataclassInstance")


def check_parameters(params: Any, set_name: str, fractions: tuple[str, ...] = ()) -> None:
    """ProblemError naming the first field of the generator's parameters ``params`` whose value
    is not of its default's kind (:func:`~sns_vs_qp.values.check_kinds`), a negative seed or
    count, more than :data:`MAX_JOINTS` joints, box widths that are not ``0 < box_width_min <=
    box_width_max``, a conflict factor that is not positive, or one of the fields named in
    ``fractions`` outside [0, 1]; the checks of a field the parameters do not have are skipped."""
    check_kinds(params, f"{set_name} set")
    for name in ("seed", "count"):
        if getattr(params, name, 0) < 0:
            raise ProblemError(f"{set_name} set: {name} must be >= 0, got {getattr(params, name)}")
    if getattr(params, "n_max", 0) > MAX_JOINTS:
        raise ProblemError(f"{set_name} set: n_max must be at most {MAX_JOINTS}, got {params.n_max}")
    if hasattr(params, "box_width_min") and not 0.0 < params.box_width_min <= params.box_width_max:
        raise ProblemError(f"{set_name} set: need 0 < box_width_min <= box_width_max, got {params.box_width_min}, "
                           f"{params.box_width_max}")
    if not getattr(params, "conflict_factor", 1.0) > 0.0:
        raise ProblemError(f"{set_name} set: conflict_factor must be positive, got {params.conflict_factor}")
    for name in fractions:
        value = getattr(params, name)
        if not 0.0 <= value <= 1.0:
            raise ProblemError(f"{set_name} set: {name} must be in [0, 1], got {value}")


def with_overrides(cls: type[P], params: P | None, overrides: dict, set_name: str) -> P:
    """``params`` (by default ``cls()``) with the fields ``overrides`` replaced, checked by
    ``cls``; ProblemError naming an unknown field."""
    if params is not None and not isinstance(params, cls):
        raise ProblemError(f"{set_name} set: params: expected a {cls.__name__}, got {short(params)}")
    names = [f.name for f in fields(cls)]
    for key in overrides:
        if key not in names:
            raise ProblemError(f"set {set_name!r}: unknown parameter {key!r}; parameters: {', '.join(sorted(names))}")
    return replace(params or cls(), **overrides)
