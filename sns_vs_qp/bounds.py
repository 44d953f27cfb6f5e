"""The acceleration box of Sect. IV-A: joint range, velocity and acceleration limits
shaped into bounds on the command ``qdd`` held for one sampling time T (eqs. 4-7), with
a velocity bound that keeps every state the box leads to viable in discrete time."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .errors import ProblemError


def _vector(value, where: str, n: int | None = None) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.ndim != 1 or (n is not None and arr.shape != (n,)):
        want = "a 1-d array" if n is None else f"shape ({n},)"
        raise ProblemError(f"{where}: expected {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        i = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise ProblemError(f"{where}[{i}]: value {arr[i]} is not finite")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class JointLimits:
    """The robot capabilities of eq. (4): ``q_min <= q <= q_max``, ``|qdot| <= v_max``,
    ``a_min <= qdd <= a_max`` (rad, rad/s, rad/s^2)."""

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
        if np.any(self.v_max <= 0):
            i = int(np.flatnonzero(self.v_max <= 0)[0])
            raise ProblemError(f"JointLimits.v_max[{i}] = {self.v_max[i]} must be positive")
        if np.any(self.a_min >= 0) or np.any(self.a_max <= 0):
            raise ProblemError(
                f"JointLimits: a_min must be negative and a_max positive, got {self.a_min}, {self.a_max}"
            )

    @cached_property
    def braking(self) -> np.ndarray:
        """``(-a_min, a_max)``, (2n,): the decelerations of a joint braking towards ``q_max``,
        then ``q_min`` (:func:`shape_bounds`)."""
        return np.concatenate([-self.a_min, self.a_max])

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.q_min)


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
    room = np.asarray(room, dtype=float)
    ratio = np.maximum(room, 0.0) / (A * T * T)
    n = np.floor((np.sqrt(1.0 + 8.0 * ratio) - 1.0) / 2.0)
    return np.where(room >= 0.0, room / ((n + 1.0) * T) + 0.5 * n * A * T, 2.0 * room / T)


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
      (:func:`braking_velocity`: from the next sample on the joint brakes at the limits'
      ``a_min`` / ``a_max``, the command held for T and integrated as
      ``q += qdot T + qdd T^2/2``, ``qdot += qdd T``, and comes to rest inside the range);
    - the range bound of eq. (6), ``2 (q_min - q - qdot T)/T^2 <= qdd <= 2 (q_max - q - qdot T)/T^2``
      (implied by the velocity bound; kept as the paper writes it).

    **Viability.** Call a state viable when ``|qdot| <= v_max``, ``q`` is in the range and
    braking as above from it stops inside the range (``q + D(qdot) <= q_max`` when moving
    up, :func:`braking_velocity`'s ``D``). From a viable state the braking command
    ``-min(-a_min, qdot/T)`` (moving up; ``0`` at rest; mirrored when moving down) lies in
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
    n = limits.n
    q = _vector(q, "q", n)
    qdot = _vector(qdot, "qdot", n)
    if not (np.isfinite(T) and T > 0):
        raise ProblemError(f"T: sampling time must be positive and finite, got {T}")
    acc_lo = limits.a_min if a_min is None else _vector(a_min, "a_min", n)
    acc_hi = limits.a_max if a_max is None else _vector(a_max, "a_max", n)
    if np.any(acc_lo > acc_hi):
        i = int(np.flatnonzero(acc_lo > acc_hi)[0])
        raise ProblemError(f"a_min[{i}] = {acc_lo[i]} > a_max[{i}] = {acc_hi[i]}")

    # Velocity limit that still allows the joint to stop inside its range (discrete time).
    room = np.concatenate([limits.q_max - q - 0.5 * qdot * T, q - limits.q_min + 0.5 * qdot * T])
    v_up, v_down = np.split(np.minimum(np.tile(limits.v_max, 2), braking_velocity(room, limits.braking, T)), 2)
    upper = np.minimum.reduce([acc_hi, (v_up - qdot) / T, 2.0 * (limits.q_max - q - qdot * T) / T**2])
    lower = np.maximum.reduce([acc_lo, (-v_down - qdot) / T, 2.0 * (limits.q_min - q - qdot * T) / T**2])
    if not apply_empty_rule:
        return lower, upper

    empty = lower > upper
    if empty.any():
        braking = np.where(qdot >= 0, np.clip(upper, acc_lo, acc_hi), np.clip(lower, acc_lo, acc_hi))
        lower = np.where(empty, braking, lower)
        upper = np.where(empty, braking, upper)
    return lower, upper
