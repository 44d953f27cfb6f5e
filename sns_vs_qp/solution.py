"""The one answer format every method returns."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from .errors import MethodError

_FLOAT = np.dtype(np.float64)


def _floats(values) -> np.ndarray:
    """``values`` as an array of float64: itself when it is one already."""
    if type(values) is not np.ndarray or values.dtype is not _FLOAT:
        return np.asarray(values, dtype=float)
    return values


class Status(enum.StrEnum):
    """The statuses a :class:`Solution` may carry; each equals its value as a string.

    - ``optimal``: every level executed at scale 1;
    - ``scaled``: some level executed at a scale below 1, or not executed (scale 0);
    - ``clipped``: the command was computed without the box and then clipped to it (``tp-clip``);
    - ``infeasible``: no level could be executed;
    - ``failed``: a solver failed (see ``extras``);
    - ``timeout``: a solver ran out of its time limit.
    """

    OPTIMAL = "optimal"
    SCALED = "scaled"
    CLIPPED = "clipped"
    INFEASIBLE = "infeasible"
    FAILED = "failed"
    TIMEOUT = "timeout"


_OPTIMAL, _SCALED, _INFEASIBLE = Status.OPTIMAL, Status.SCALED, Status.INFEASIBLE  # an enum's attribute costs a look-up

#: The statuses of an answer without a command (:attr:`Solution.has_command` false), for a
#: status column of a frame (``frame["status"].isin(NO_COMMAND)``) or a level's status.
NO_COMMAND = (Status.FAILED, Status.TIMEOUT)


@dataclass
class Solution:
    """The command of one method on one problem.

    Attributes
    ----------
    qdd : (n,) joint acceleration command; inside ``[lower, upper]`` for methods that promise it.
    scales : (l,) task scaling factor s_k per level; 0 means the level is not executed.
    status : a :class:`~sns_vs_qp.solution.Status` (a string of one is taken as it).
    method : registered name of the method (with backend, e.g. ``qp-cascade[proxqp]``).
    solve_time : seconds of the method's own work, problem conversion excluded.
    iterations : inner iterations (SNS: saturation steps over all levels).
    level_qdd : (l, n) the command after each level, ``level_qdd[k]`` the answer to the
        stack cut after level k (the last row is ``qdd``), for a method whose levels below
        never change the ones above; None when the method does not give it.
    extras : anything method-specific (per-level statuses, build time, ...).
    """

    qdd: np.ndarray
    scales: np.ndarray
    status: Status
    method: str
    solve_time: float
    iterations: int | None = None
    level_qdd: np.ndarray | None = None
    extras: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.status, Status):
            try:
                self.status = Status(self.status)
            except ValueError:
                raise MethodError(f"Solution.status: {self.status!r} is not one of "
                                  f"{', '.join(Status)}") from None
        self.qdd = _floats(self.qdd)
        self.scales = _floats(self.scales)

    @property
    def has_command(self) -> bool:
        """Whether the method gave an answer: false for a status of :data:`~sns_vs_qp.solution.NO_COMMAND`."""
        return self.status not in NO_COMMAND


def status_from_scales(scales) -> Status:
    """The status of the scales ``(s_1, ..., s_l)``: ``optimal`` when every scale is 1,
    ``infeasible`` when none is positive, else ``scaled`` (NaN is neither 1 nor positive).
    Compared as Python floats, the first positive scale ending the search."""
    return status_from_floats(_floats(scales).tolist())


def status_from_floats(values: list[float]) -> Status:
    """:func:`status_from_scales` of the scales as a list of Python floats."""
    if values.count(1.0) == len(values):
        return _OPTIMAL
    for value in values:
        if value > 0.0:
            return _SCALED
    return _INFEASIBLE
