"""Problem sets: seeded generators, and one file per set (JSON Lines with its generator)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..errors import ProblemError
from ..robots.catalogue import HUMANOID
from ..values import describe
from .hard import HardSetParameters, hard_set
from .io import ProblemSet, load_set, save_set
from .lwr import LWRSetParameters, LWRTorqueSetParameters, lwr_set, lwr_torque_set
from .paper_4r import paper_4r_problem, paper_4r_set
from .random import RandomSetParameters, random_set
from .robot import RobotSetParameters, robot_set
from .sweep import SweepSetParameters, sweep_set

#: The seeded generators by set name, with their parameter classes.
GENERATORS: dict[str, tuple[Callable[..., ProblemSet], type]] = {
    "random": (random_set, RandomSetParameters),
    "lwr": (lwr_set, LWRSetParameters),
    "lwr-torque": (lwr_torque_set, LWRTorqueSetParameters),
    "hard": (hard_set, HardSetParameters),
    "robot": (robot_set, RobotSetParameters),
    "sweep": (sweep_set, SweepSetParameters),
}
#: Named sets of the robot generator: the parameters they fix (the humanoid with its kind's
#: default stack, docs/robots.md); count, seed and the other parameters as for ``robot``.
ROBOT_SETS: dict[str, dict[str, Any]] = {"humanoid": {"robot": HUMANOID}}
#: Every set :func:`make_set` can build.
SET_NAMES = (*GENERATORS, *ROBOT_SETS, "paper-4r")


def make_set(name: str, count: int | None = None, seed: int | None = None, **params) -> ProblemSet:
    """The set ``name`` (one of :data:`SET_NAMES`) with ``count`` problems from ``seed``.

    ``params`` set the other fields of the generator's parameters
    (:class:`RandomSetParameters`, :class:`LWRSetParameters`, :class:`LWRTorqueSetParameters`,
    :class:`HardSetParameters`, :class:`RobotSetParameters`, :class:`SweepSetParameters`); what
    is not given keeps its default. A set of :data:`ROBOT_SETS` is the robot generator with its parameters fixed.
    ProblemError names an unknown parameter or one whose value is wrong. ``paper-4r`` is one
    fixed problem and takes no count, seed or parameters.
    """
    if not isinstance(name, str):
        raise ProblemError(f"set: expected a set name (a string), got {describe(name)}")
    if name == "paper-4r":
        given = {k: v for k, v in {"count": count, "seed": seed, **params}.items() if v is not None}
        if given:
            raise ProblemError(f"set 'paper-4r' is fixed: it takes no count, seed or parameters, got {given}")
        return paper_4r_set()
    given = {k: v for k, v in {"count": count, "seed": seed}.items() if v is not None}
    if name in ROBOT_SETS:
        fixed = sorted(set(params) & set(ROBOT_SETS[name]))
        if fixed:
            raise ProblemError(f"set {name!r} fixes {', '.join(fixed)}; use the set 'robot' to choose")
        return robot_set(set_name=name, **ROBOT_SETS[name], **params, **given)
    if name not in GENERATORS:
        raise ProblemError(f"set: unknown set {name!r}; one of {', '.join(SET_NAMES)}")
    generator, _ = GENERATORS[name]
    return generator(**params, **given)  # parameters.with_overrides checks each name and value


__all__ = [
    "GENERATORS",
    "HardSetParameters",
    "LWRSetParameters",
    "LWRTorqueSetParameters",
    "ProblemSet",
    "RandomSetParameters",
    "ROBOT_SETS",
    "RobotSetParameters",
    "SET_NAMES",
    "load_set",
    "lwr_set",
    "lwr_torque_set",
    "hard_set",
    "make_set",
    "paper_4r_problem",
    "paper_4r_set",
    "random_set",
    "robot_set",
    "save_set",
    "SweepSetParameters",
    "sweep_set",
]
