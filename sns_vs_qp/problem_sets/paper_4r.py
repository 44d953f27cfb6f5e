"""The ``paper-4r`` set: the planar 4R example of Sect. III and its three known answers."""

from __future__ import annotations

import numpy as np

from ..problem import Problem, Task
from .io import ProblemSet

#: The paper's answers (Sect. III): command and scales of each method.
PAPER_4R_ANSWERS = {
    "tp-clip": (np.array([2.0, -1.125, -0.125, -3.375]), np.array([1.0, 1.0])),
    "tp-scaled": (np.array([2.0, -1.5, 0.5, -3.0]), np.array([1.0, 0.5])),
    "sns": (np.array([2.0, -1.0, 0.0, -3.5]), np.array([1.0, 1.0])),
}


def paper_4r_problem() -> Problem:
    """The example of Sect. III: a planar 4R arm of unit links at rest at ``q = (pi/2, -pi/2,
    pi/2, -pi/2)``, the end effector's acceleration ``xdd_1 = (-3, -1.5)`` first, the y
    acceleration ``xdd_2 = 1`` of the second link's tip second, ``|qdd_i| <= A_i`` with
    ``A = (2, 2, 4, 4)``; ``J_1`` and ``J_2`` as the paper gives them."""
    bound = np.array([2.0, 2.0, 4.0, 4.0])
    return Problem(
        tasks=(Task(J=[[-2.0, -1.0, -1.0, 0.0], [2.0, 2.0, 1.0, 1.0]], xdd=[-3.0, -1.5], name="end-effector"),
               Task(J=[[1.0, 1.0, 0.0, 0.0]], xdd=[1.0], name="link-2 tip y")),
        lower=-bound, upper=bound, name="paper-4r",
        meta={"source": "Flacco, De Luca, Khatib, Sect. III: planar 4R arm at q = (pi/2, -pi/2, pi/2, -pi/2), "
                        "at rest, |qdd_i| <= A_i with A = (2, 2, 4, 4)"},
    )


def paper_4r_set() -> ProblemSet:
    """The one-problem set of :func:`paper_4r_problem`."""
    return ProblemSet(name="paper-4r", problems=[paper_4r_problem()], generator={"generator": "paper-4r"})
