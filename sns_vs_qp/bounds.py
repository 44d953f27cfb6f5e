"""The acceleration box of Sect. IV-A: joint range, velocity and acceleration limits
shaped into bounds on the command ``qdd`` held for one sampling time T (eqs. 4-7), with
a velocity bound that keeps every state the box leads to viable in discrete time."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .errors import ProblemError
from .tolerances import VALUE_LIMIT
from .values import FAST_NORM, LIMIT_TEXT, bounded, check_values, describe, float_array

#: The sampling times :func:`shape_bounds` takes [s], and the smallest ``v_max``, ``-a_min``
#: and ``a_max`` of :class:`JointLimits`: 1 / VALUE_LIMIT, so that the quotients and products
#: of eqs. (5)-(7) stay finite (``v_max / (A T)`` at most 1e36).
SMALLEST = 1.0 / VALUE_LIMIT


def _vector(value, where: str, n: int | None = None) -> np.ndarray:
    """``value`` as a read-only float (n,) array of real numbers, finite and at most
    VALUE_LIMIT in size (:mod:`sns_vs_qp.values`); ProblemError naming ``where`` and the entry."""
    arr = float_array(value, 1, where)
    if n is not None and arr.shape != (n,):
        raise ProblemError(f"{where}: expected shape ({n},), got shape {arr.shape}")
    check_values({where: arr})
    arr.setflags(write=False)
    return arr


def _floats(n: int, *named) -> list[list[float]]:
    """The entries of each ``(value, where)`` of ``named``, checked as :func:`_vector` checks
    them (its errors, in order), as lists of floats; when all are float (n,) arrays, the closed
    loop's case, one ``hypot`` of all of them against FAST_NORM (each one's is at most that of
    all), and the full checks only when that fails."""
    entries = []
    for value, _ in named:
        if type(value) is not np.ndarray or value.dtype != np.float64 or value.ndim != 1 or len(value) != n:
            break
        entries.append(value.tolist())
    else:
        if math.hypot(*itertools.chain.from_iterable(entries)) <= FAST_NORM:
            return entries
    return [_vector(value, where, n).tolist() for value, where in named]


@dataclass(frozen=True, eq=False)
class JointLimits:
    """The robot capabilities of eq. (4): ``q_min <= q <= q_max``, ``|qdot| <= v_max``,
    ``a_min <= qdd <= a_max`` (rad, rad/s, rad/s^2).

    Five (n,) arrays of real numbers, each at most VALUE_LIMIT in size, with ``q_min <
    q_max``, ``a_min < 0 < a_max`` and ``v_max``, ``-a_min``, ``a_max`` at least
    :data:`~sns_vs_qp.bounds.SMALLEST`; the object keeps read-only float copies. ProblemError names the field,
    the joint and the value.
    """

    q_min: np.ndarray
    q_max: np.ndarray
    v_max: np.ndarray
    a_min: np.ndarray
    a_max: np.ndarray

    def __post_init__(self) -> None:
        n = len(_vector(self.q_min, "JointLimits.q_min"))
        for name in ("q_min", "q_max", "v_max", "a_min", "a_max"):
            object.__setattr__(self, name, _vector(getattr(self, name), f"JointLimits.{name}", n))
        for lo, hi in (("q_min", "q_max"), ("a_min", "a_max")):
            bad = np.flatnonzero(getattr(self, lo) >= getattr(self, hi))
            if bad.size:
                i = int(bad[0])
                raise ProblemError(
                    f"JointLimits.{lo}[{i}] = {getattr(self, lo)[i]} is not below "
                    f"{hi}[{i}] = {getattr(self, hi)[i]}"
                )
        for name, sign in (("v_max", 1.0), ("a_min", -1.0), ("a_max", 1.0)):
            values = sign * getattr(self, name)
            if np.any(values < SMALLEST):
                i = int(np.flatnonzero(values < SMALLEST)[0])
                want = "positive" if sign > 0 else "negative"
                raise ProblemError(f"JointLimits.{name}[{i}] = {getattr(self, name)[i]} must be {want}, "
                                   f"at least {SMALLEST:g} in size")

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.q_min)

    @cached_property
    def _accelerations(self) -> tuple[list[float], list[float]]:
        """``a_min`` and ``a_max`` as lists of floats (:func:`shape_bounds`'s default acceleration limits)."""
        return self.a_min.tolist(), self.a_max.tolist()

    @cached_property
    def _steps(self) -> dict[float, list[tuple[float, ...]]]:
        """:meth:`_joint_constants` by sampling time."""
        return {}

    def _joint_constants(self, T: float) -> list[tuple[float, ...]]:
        """Per joint, the numbers :func:`shape_bounds` takes from the limits at the sampling
        time ``T``, as floats: ``q_max``, ``q_min``, ``v_max`` and, of the braking towards
        ``q_max`` and towards ``q_min``, ``A``, ``A T^2`` (computed as
        :func:`~sns_vs_qp.bounds.braking_velocity` computes it, ``A * T * T``) and the room
        :func:`~sns_vs_qp.bounds._far_room` beyond which the braking velocity exceeds ``v_max``."""
        constants = self._steps.get(T)
        if constants is None:
            constants = self._steps[T] = [
                (q_max, q_min, v_max, -a_min, -a_min * T * T, a_max, a_max * T * T,
                 _far_room(v_max, -a_min, T), _far_room(v_max, a_max, T))
                for q_min, q_max, v_max, a_min, a_max in zip(
                    *(getattr(self, name).tolist() for name in ("q_min", "q_max", "v_max", "a_min", "a_max"))
                )
            ]
        return constants


def _far_room(v_max: float, A: float, T: float) -> float:
    """A room from which on :func:`_braking_velocity` exceeds ``v_max`` for sure (``inf`` when
    none is found), so that :func:`shape_bounds` need not compute it there: its bound is then
    ``min(v_max, braking velocity) = v_max``, the same number.

    The braking velocity is increasing in the room and equals ``v_max`` at ``h(v_max) =
    v_max T / 2 + D(v_max)`` (:func:`braking_velocity`); at ``h(v_max) + A T^2`` it exceeds
    ``v_max`` by ``A T / (n + 1)``, ``n = floor(v_max / (A T))``. That room is kept when the
    computed velocity there exceeds ``v_max`` by a thousand ulps, a hundred times the few ulps
    by which the computed formula can differ from the exact one.
    """
    n = math.floor(v_max / (A * T))
    room = v_max * T / 2.0 + (n + 0.5) * v_max * T - A * T * T * n * (n + 1.0) / 2.0 + A * T * T
    beyond = _braking_velocity(room, A, T, A * T * T) - v_max
    return room if beyond > 1024.0 * math.ulp(v_max) else math.inf


def braking_velocity(room: np.ndarray, A: np.ndarray, T: float) -> np.ndarray:
    """The largest velocity ``v1`` towards a range limit from which the joint, braking at
    ``A`` in discrete time, still stops inside the range, given the ``room`` it has.

    The command is held for T and integrated as ``q += qdot T + qdd T^2/2``,
    ``qdot += qdd T``. Braking from ``v1 > 0``: ``qdd = -A`` while that leaves a velocity
    ``>= 0``, then ``qdd = -v/T`` for the sample that ends at rest. With
    ``v1 = n A T + r``, ``0 <= r < A T``, it covers (the ``n`` full samples, then ``r T/2``)

        ``D(v1) = n v1 T - A T^2 n^2 / 2 + r T / 2 = (n + 1/2) v1 T - A T^2 n (n + 1) / 2``,

    the chord of the continuous ``v1^2 / (2 A)`` between the nodes ``v1 = n A T`` (so at
    most ``A T^2 / 8`` longer); ``D(v1) = 0`` for ``v1 <= 0``. The command ``u`` of the
    current sample, from velocity ``v``, gives ``v1 = v + u T`` and moves the joint by
    ``(v + v1) T / 2``; the joint stops in the range when ``v1 T / 2 + D(v1) <= room``,
    with ``room = q_max - q - v T / 2`` (towards ``q_max``). The left side, ``h(v1)``, is
    continuous, piecewise linear and increasing, ``h(n A T) = A T^2 n (n + 1) / 2``, so the
    bound is, with ``n = floor((sqrt(1 + 8 room / (A T^2)) - 1) / 2)`` (h is continuous: an
    ``n`` off by one through round-off, at a node, gives the same bound to round-off),

        ``v1 <= room / ((n + 1) T) + n A T / 2``    (room >= 0),
        ``v1 <= 2 room / T``                          (room < 0: then ``v1 < 0``, eq. 6).

    ``room``, ``A`` (positive) are arrays of one shape; returns that shape.
    """
    room, A = np.broadcast_arrays(np.asarray(room, dtype=float), np.asarray(A, dtype=float))
    values = [_braking_velocity(r, a, T, a * T * T) for r, a in zip(room.ravel().tolist(), A.ravel().tolist())]
    return np.array(values, dtype=float).reshape(room.shape)


def _braking_velocity(room: float, A: float, T: float, ATT: float) -> float:
    """:func:`braking_velocity` of one joint, in floats, with ``ATT = A * T * T`` (:func:`shape_bounds`
    calls it per joint: for n = 7 far cheaper than numpy on small arrays). A NaN ``room`` gives
    NaN, an infinite one NaN (``n`` infinite) or ``-inf``."""
    if not room >= 0.0:  # room < 0 (or NaN)
        return 2.0 * room / T
    x = (math.sqrt(1.0 + 8.0 * (room / ATT)) - 1.0) / 2.0
    n = math.floor(x) if x < math.inf else x
    return room / ((n + 1.0) * T) + 0.5 * n * A * T


def shape_bounds(
    q: np.ndarray,
    qdot: np.ndarray,
    limits: JointLimits,
    T: float,
    a_min: np.ndarray | None = None,
    a_max: np.ndarray | None = None,
    apply_empty_rule: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """The box ``Qdd_min <= qdd <= Qdd_max`` of eq. (7) at the state ``(q, qdot)``.

    It intersects, per joint,

    - the acceleration limits ``a_min <= qdd <= a_max`` (eq. 4; ``a_min``/``a_max`` given
      here override the limits' own, e.g. the torque-shaped box of Sect. IV-A);
    - the velocity bound of eq. (5), ``(-V_down - qdot)/T <= qdd <= (V_up - qdot)/T``, with
      the velocity limit tightened so that the joint can still stop inside its range, in
      discrete time: ``V_up = min(v_max, braking_velocity(q_max - q - qdot T/2, -a_min, T))``,
      ``V_down = min(v_max, braking_velocity(q - q_min + qdot T/2, a_max, T))``
      (:func:`~sns_vs_qp.bounds.braking_velocity`: from the next sample on the joint brakes at
      the limits' ``a_min`` / ``a_max``, the command held for T and integrated as
      ``q += qdot T + qdd T^2/2``, ``qdot += qdd T``, and comes to rest inside the range);
    - the range bound of eq. (6), ``2 (q_min - q - qdot T)/T^2 <= qdd <= 2 (q_max - q - qdot T)/T^2``
      (implied by the velocity bound; kept as the paper writes it).

    **Viability.** Call a state viable when ``|qdot| <= v_max``, ``q`` is in the range and
    braking as above from it stops inside the range (``q + D(qdot) <= q_max`` when moving
    up, :func:`~sns_vs_qp.bounds.braking_velocity`'s ``D``). From a viable state the braking
    command ``-min(-a_min, qdot/T)`` (moving up; ``0`` at rest; mirrored when moving down) lies in
    the box, and every command of the box leads to a viable state: with the limits' own
    acceleration limits the box is never empty along a run that follows it, and every
    command in it keeps range, velocity and acceleration limits (up to round-off).

    **Rule for an empty intersection.** When the state is not viable (the formulas give
    ``lower > upper`` at a joint, e.g. a joint at its range limit at speed, or a torque box
    narrower than the braking assumed), that joint gets the one-point box of the hardest
    braking the given acceleration limits allow: ``lower = upper = clip(upper, a_min, a_max)``
    when ``qdot >= 0`` (moving towards ``q_max``), ``clip(lower, a_min, a_max)`` otherwise.
    The result never has ``lower > upper``, and always lies inside ``[a_min, a_max]``.
    ``apply_empty_rule=False`` returns the intersection as it is (``lower > upper`` where
    it is empty), to tell a viable state's box from the rule's one-point box.

    Returns
    -------
    lower, upper : (n,) arrays.
    """
    if not isinstance(limits, JointLimits):
        raise ProblemError(f"limits: expected a JointLimits, got {describe(limits)}")
    n = limits.n
    q_values, qdot_values = _floats(n, (q, "q"), (qdot, "qdot"))
    if not (type(T) is float and SMALLEST <= T <= VALUE_LIMIT):  # NaN fails
        T = bounded(T, "T")
        if not SMALLEST <= T <= VALUE_LIMIT:
            raise ProblemError(f"T: sampling time must be positive, in [{SMALLEST:g}, {LIMIT_TEXT}] s, got {T!r}")
    if type(apply_empty_rule) is not bool:
        raise ProblemError(f"apply_empty_rule: expected True or False, got {describe(apply_empty_rule)}")
    acc_lo = limits._accelerations[0] if a_min is None else _floats(n, (a_min, "a_min"))[0]
    acc_hi = limits._accelerations[1] if a_max is None else _floats(n, (a_max, "a_max"))[0]
    if a_min is not None or a_max is not None:
        for i, (lo, hi) in enumerate(zip(acc_lo, acc_hi)):
            if lo > hi:
                raise ProblemError(f"a_min[{i}] = {lo} > a_max[{i}] = {hi}")

    # Joint by joint in floats, cheaper than numpy's calls on (n,) arrays:
    # each bound the formula above, its operations in the order written there, and each
    # min / max as numpy's (``np.minimum(a, b)`` is ``a if a < b else b``: on a tie, the
    # second, so that even the sign of a zero bound is numpy's).
    # ``q_max - q`` and ``qdot T``, each used twice, are computed once.
    T2, inf = T**2, math.inf
    lower_values: list[float] = []
    upper_values: list[float] = []
    empty = False
    for qi, vi, lo_i, hi_i, (q_hi, q_lo, v_max, A_up, ATT_up, A_down, ATT_down, far_up, far_down) in zip(
        q_values, qdot_values, acc_lo, acc_hi, limits._joint_constants(T)
    ):
        # Velocity limit that still allows the joint to stop inside its range (discrete time).
        half, step, gap = 0.5 * vi * T, vi * T, q_hi - qi
        room = gap - half
        if far_up <= room < inf:  # beyond _far_room: v_max, the braking velocity not computed
            v_up = v_max
        else:
            v_up = _braking_velocity(room, A_up, T, ATT_up)
            v_up = v_max if v_max < v_up else v_up
        room = qi - q_lo + half
        if far_down <= room < inf:
            v_down = v_max
        else:
            v_down = _braking_velocity(room, A_down, T, ATT_down)
            v_down = v_max if v_max < v_down else v_down
        bound, velocity, reach = hi_i, (v_up - vi) / T, 2.0 * (gap - step) / T2
        bound = bound if bound < velocity else velocity
        up_i = bound if bound < reach else reach
        bound, velocity, reach = lo_i, (-v_down - vi) / T, 2.0 * (q_lo - qi - step) / T2
        bound = bound if bound > velocity else velocity
        lo_i = bound if bound > reach else reach
        upper_values.append(up_i)
        lower_values.append(lo_i)
        empty = empty or lo_i > up_i
    lower, upper = np.array(lower_values), np.array(upper_values)
    if not (apply_empty_rule and empty):
        return lower, upper
    wrong = lower > upper
    a_lo, a_hi = np.array(acc_lo), np.array(acc_hi)
    braking = np.where(np.array(qdot_values) >= 0, np.clip(upper, a_lo, a_hi), np.clip(lower, a_lo, a_hi))
    return np.where(wrong, braking, lower), np.where(wrong, braking, upper)
