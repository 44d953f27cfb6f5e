"""Problem sets: seeded generators, and one file per set (JSON Lines with its generator)."""

from __future__ import annotations

from dataclasses import fields

from ..errors import ProblemError
from .hard import HardSetParameters, hard_set
from .io import ProblemSet, load_set, save_set
from .lwr import LWRSetParameters, lwr_set
from .paper_4r import paper_4r_set
from .random import RandomSetParameters, random_set

#: The seeded generators by set name, with their parameter classes.
GENERATORS = {
    "random": (random_set, RandomSetParameters),
    "lwr": (lwr_set, LWRSetParameters),
    "hard": (hard_set, HardSetParameters),
}
#: Every set :func:`make_set` can build.
SET_NAMES = (*GENERATORS, "paper-4r")


def make_set(name: str, count: int | None = None, seed: int | None = None, **params) -> ProblemSet:
    """The set ``name`` (one of :data:`SET_NAMES`) with ``count`` problems from ``seed``.

    ``params`` set the other fields of the generator's parameters
    (:class:`RandomSetParameters`, :class:`LWRSetParameters`); what is not given keeps its
    default. ``paper-4r`` is one fixed problem and takes no count, seed or parameters.
    """
    if name == "paper-4r":
        given = {k: v for k, v in {"count": count, "seed": seed, **params}.items() if v is not None}
        if given:
            raise ProblemError(f"set 'paper-4r' is fixed: it takes no count, seed or parameters, got {given}")
        return paper_4r_set()
    if name not in GENERATORS:
        raise ProblemError(f"set: unknown set {name!r}; one of {', '.join(SET_NAMES)}")
    generator, parameters = GENERATORS[name]
    defaults = {f.name: f.default for f in fields(parameters)}
    given = {**params, **{k: v for k, v in {"count": count, "seed": seed}.items() if v is not None}}
    for key, value in given.items():
        if key not in defaults:
            raise ProblemError(f"set {name!r}: unknown parameter {key!r}; parameters: {', '.join(sorted(defaults))}")
        if not _same_kind(value, defaults[key]):
            raise ProblemError(
                f"set {name!r}: parameter {key!r} = {value!r} should be a {type(defaults[key]).__name__} "
                f"like its default {defaults[key]!r}"
            )
    return generator(**given)


def _same_kind(value, default) -> bool:
    """Whether ``value`` can stand for a parameter whose default is ``default``."""
    if isinstance(default, bool) or isinstance(value, bool):
        return isinstance(value, bool) and isinstance(default, bool)
    if isinstance(default, int):
        return isinstance(value, int)
    if isinstance(default, float):
        return isinstance(value, int | float)
    if isinstance(default, tuple):
        return isinstance(value, list | tuple) and all(_same_kind(v, d) for v in value for d in default[:1])
    return isinstance(value, type(default))


__all__ = [
    "GENERATORS",
    "HardSetParameters",
    "LWRSetParameters",
    "ProblemSet",
    "RandomSetParameters",
    "SET_NAMES",
    "load_set",
    "lwr_set",
    "hard_set",
    "make_set",
    "paper_4r_set",
    "random_set",
    "save_set",
]
