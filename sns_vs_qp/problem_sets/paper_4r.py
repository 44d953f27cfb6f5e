"""The ``paper-4r`` set: the planar 4R example of Sect. III and its three known answers."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..problem import load_problem
from .io import ProblemSet

#: The problem file of Sect. III, shipped inside the package.
PAPER_4R_FILE = Path(__file__).resolve().parent / "data" / "paper_4r.json"

#: The paper's answers (Sect. III): command and scales of each method.
PAPER_4R_ANSWERS = {
    "tp-clip": (np.array([2.0, -1.125, -0.125, -3.375]), np.array([1.0, 1.0])),
    "tp-scaled": (np.array([2.0, -1.5, 0.5, -3.0]), np.array([1.0, 0.5])),
    "sns": (np.array([2.0, -1.0, 0.0, -3.5]), np.array([1.0, 1.0])),
}


def paper_4r_set() -> ProblemSet:
    """The one-problem set holding :data:`~sns_vs_qp.problem_sets.paper_4r.PAPER_4R_FILE`."""
    return ProblemSet(name="paper-4r", problems=[load_problem(PAPER_4R_FILE)], generator={"generator": "paper-4r"})
