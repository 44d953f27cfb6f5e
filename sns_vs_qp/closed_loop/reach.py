"""Which points the LWR IV's flange can reach inside its joint ranges, by inverse kinematics.

The hexagon of Sect. VII is placed by :class:`~sns_vs_qp.closed_loop.scenarios.Settings`
(``hexagon_centre`` and ``hexagon_shift``); a placement is *reachable* when every vertex has
an inverse-kinematics solution with every joint at least ``margin`` inside its range
(docs/closed_loop.md, the study). The search is bounded least squares on the flange position
from random starts inside the shrunk range: a point found is reachable for certain; one not
found after every start is taken as out of reach (at the paper's placement the lower-left
vertex is missed by 5 cm).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from ..robots import LWR4
from .scenarios import DEG, Settings, waypoints

#: Convergence of the IK: the flange within this distance of the point [m].
IK_ATOL = 1e-6
#: The margin inside the joint ranges of a reachable placement (5 deg).
RANGE_MARGIN = 5.0 * DEG


def reach_configuration(robot: LWR4, point, rng, margin: float = RANGE_MARGIN, restarts: int = 10):
    """A configuration whose flange is within :data:`IK_ATOL` of ``point`` with every joint
    at least ``margin`` inside its range, or None: bounded least squares on the flange
    position (scipy's trust-region reflective, the Jacobian of eq. 1) from up to
    ``restarts`` random starts inside the shrunk range."""
    q_min, q_max = robot.limits.q_min + margin, robot.limits.q_max - margin
    point = np.asarray(point, dtype=float)
    for _ in range(restarts):
        fit = least_squares(lambda q: robot.position(q) - point, rng.uniform(q_min, q_max),
                            jac=lambda q: robot.jacobian(q)[:3], bounds=(q_min, q_max), xtol=1e-12, ftol=1e-12,
                            gtol=1e-12)
        if np.linalg.norm(fit.fun) < IK_ATOL:
            return fit.x
    return None


def first_unreachable_vertex(settings: Settings, robot: LWR4 | None = None, seed: int = 0,
                             margin: float = RANGE_MARGIN, restarts: int = 10) -> int | None:
    """The index (0-5, in the order visited) of the first of the hexagon's vertices that
    :func:`reach_configuration` finds no configuration for (vertex ``k`` searched from the
    seed ``(seed, k)``), or None when the placement is reachable."""
    robot = robot or LWR4()
    for k, point in enumerate(waypoints("hexagon", settings)[:6]):
        if reach_configuration(robot, point, np.random.default_rng([seed, k]), margin, restarts) is None:
            return k
    return None
