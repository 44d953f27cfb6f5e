"""The one answer format every method returns."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Statuses a :class:`Solution` may carry.
#:
#: - ``optimal``: every level executed at scale 1;
#: - ``scaled``: some level executed at a scale below 1, or not executed (scale 0);
#: - ``clipped``: the command was computed without the box and then clipped to it (``tp-clip``);
#: - ``infeasible``: no level could be executed;
#: - ``failed``: a solver failed (see ``extras``);
#: - ``timeout``: a solver ran out of its time limit.
STATUSES = ("optimal", "scaled", "clipped", "infeasible", "failed", "timeout")


@dataclass
class Solution:
    """The command of one method on one problem.

    Attributes
    ----------
    qdd : (n,) joint acceleration command; inside ``[lower, upper]`` for methods that promise it.
    scales : (l,) task scaling factor s_k per level; 0 means the level is not executed.
    status : one of :data:`~sns_vs_qp.solution.STATUSES`.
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
    status: str
    method: str
    solve_time: float
    iterations: int | None = None
    level_qdd: np.ndarray | None = None
    extras: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"Solution.status: {self.status!r} is not one of {STATUSES}")
        self.qdd = np.asarray(self.qdd, dtype=float)
        self.scales = np.asarray(self.scales, dtype=float)


def status_from_scales(scales) -> str:
    """The status of the scales ``(s_1, ..., s_l)``: ``optimal`` when every scale is 1,
    ``infeasible`` when none is positive, else ``scaled`` (NaN is neither 1 nor positive).
    Compared as Python floats: a few scales cost less so than through numpy's reductions."""
    values = np.asarray(scales, dtype=float).tolist()
    if values.count(1.0) == len(values):
        return "optimal"
    if not any(map((0.0).__lt__, values)):
        return "infeasible"
    return "scaled"
