"""The acceleration box of eqs. (5)-(7) and the rule for an empty intersection."""

import numpy as np
import pytest

from sns_vs_qp import JointLimits, ProblemError, shape_bounds
from sns_vs_qp.bounds import braking_velocity
from sns_vs_qp.robots import LWR4
from sns_vs_qp.tolerances import LIMIT_VIOLATION_TOL

DEG = np.pi / 180
T = 1e-3
LIMITS = JointLimits(
    q_min=-np.array([170, 120, 170, 120, 170, 120, 170]) * DEG,
    q_max=np.array([170, 120, 170, 120, 170, 120, 170]) * DEG,
    v_max=np.array([100, 110, 100, 130, 130, 180, 180]) * DEG,
    a_min=-300 * DEG * np.ones(7),
    a_max=300 * DEG * np.ones(7),
)


def test_far_from_limits_the_box_is_the_acceleration_limit():
    lo, hi = shape_bounds(np.zeros(7), np.zeros(7), LIMITS, T)
    assert np.array_equal(lo, LIMITS.a_min) and np.array_equal(hi, LIMITS.a_max)


def test_near_the_velocity_limit_the_upper_bound_is_eq5():
    qdot = LIMITS.v_max - 1e-4  # 1e-4 rad/s of velocity left: eq. (5) gives 0.1 rad/s^2
    lo, hi = shape_bounds(np.zeros(7), qdot, LIMITS, T)
    np.testing.assert_allclose(hi, (LIMITS.v_max - qdot) / T, rtol=1e-9)
    assert np.array_equal(lo, LIMITS.a_min)


def test_range_bound_eq6_is_implied_by_the_viable_velocity():
    q = LIMITS.q_max - 1e-7  # 0.1 urad from the range limit, at rest
    lo, hi = shape_bounds(q, np.zeros(7), LIMITS, T)
    # eq. (6) alone would allow 2 d / T^2 = 0.2 rad/s^2: the joint would arrive at the limit
    # at 2e-4 rad/s, unable to stop; stopping within the next sample allows d / T^2
    assert np.all(hi < 2 * (LIMITS.q_max - q) / T**2)
    np.testing.assert_allclose(hi, (LIMITS.q_max - q) / T**2, rtol=1e-9)


def braking_distance(v1, A):
    """Brute force: how far a joint moving at v1 > 0 goes in the rest of the current sample
    (v1 T / 2, the command held for T) and then braking at A, one sample at a time."""
    distance, v = v1 * T / 2, v1
    while v > 0:
        u = -min(A, v / T)
        distance += v * T + 0.5 * u * T**2
        v += u * T
    return distance


@pytest.mark.slow
def test_braking_velocity_is_the_discrete_stopping_limit():
    rng = np.random.default_rng(0)
    for _ in range(2000):
        A, room = rng.uniform(0.5, 20.0), rng.choice([rng.uniform(0, 1e-5), rng.uniform(0, 0.5)])
        v1 = braking_velocity(np.array([room]), np.array([A]), T)[0]
        assert v1 >= 0
        assert braking_distance(v1, A) == pytest.approx(room, rel=1e-12, abs=1e-18)  # exactly at rest on the limit
        assert braking_distance(v1 * (1 + 1e-9) + 1e-15, A) > room  # any faster overshoots
    # room < 0: the joint must move away within the sample, eq. (6)
    np.testing.assert_allclose(braking_velocity(np.array([-1e-6]), np.array([5.0]), T), -2e-3)
    # the chord of the continuous v^2 / (2 A): at the nodes v1 = n A T the continuous value
    A, n = 5.0, 40
    v = n * A * T
    assert braking_velocity(np.array([v * T / 2 + v**2 / (2 * A)]), np.array([A]), T)[0] == pytest.approx(v)


def test_near_a_range_limit_the_velocity_bound_is_the_braking_velocity():
    # 0.01 rad from the limit the joint can move up at about sqrt(2 A d) ~ 0.32 rad/s
    q = LIMITS.q_max - 0.01
    qdot = np.full(7, 0.5)
    lo, hi = shape_bounds(q, qdot, LIMITS, T)
    v_stop = braking_velocity(LIMITS.q_max - q - qdot * T / 2, -LIMITS.a_min, T)
    assert np.all(v_stop < LIMITS.v_max)
    np.testing.assert_allclose(v_stop, np.sqrt(2 * -LIMITS.a_min * 0.01), rtol=0.05)
    expected = np.maximum(np.minimum(LIMITS.a_max, (v_stop - qdot) / T), LIMITS.a_min)
    np.testing.assert_allclose(hi, expected, rtol=1e-9)


def braking_command(qdot, limits):
    """From a viable state: brake towards rest at the limits' acceleration, ending at rest."""
    return np.where(qdot > 0, -np.minimum(-limits.a_min, qdot / T), np.minimum(limits.a_max, -qdot / T))


@pytest.mark.slow
@pytest.mark.parametrize("limits", [LIMITS, LWR4().limits], ids=["test-limits", "lwr"])
def test_following_the_box_is_viable(limits):
    """The invariant of shape_bounds: from any state a command of the box led to, the box is not
    empty (it holds the braking command), and every command in it keeps the range, velocity and
    acceleration limits. Seeded trajectories from rest and from random viable states, each driven
    by extreme commands (bang-bang towards the limits, corners, the bounds) or uniform ones."""
    rng = np.random.default_rng(3)
    worst_empty = worst_violation = 0.0
    for trajectory in range(60):
        q, qdot = rng.uniform(limits.q_min, limits.q_max), np.zeros(7)
        if trajectory % 3 == 1:  # a random state, kept when the box of its predecessor allowed it
            qdot = limits.v_max * rng.uniform(-1, 1, 7)
            if np.any(np.greater(*shape_bounds(q, qdot, limits, T, apply_empty_rule=False))):
                qdot[:] = 0.0
        for h in range(200):
            lo, hi = shape_bounds(q, qdot, limits, T, apply_empty_rule=False)
            worst_empty = max(worst_empty, float(np.max(lo - hi)))
            u_brake = braking_command(qdot, limits)
            assert np.all(u_brake >= lo - LIMIT_VIOLATION_TOL) and np.all(u_brake <= hi + LIMIT_VIOLATION_TOL)
            lo, hi = shape_bounds(q, qdot, limits, T)
            mode = (trajectory + h // 50) % 4
            u = (hi if trajectory % 2 else lo) if mode == 0 else \
                np.where(rng.random(7) < 0.5, lo, hi) if mode == 1 else \
                rng.uniform(lo, hi) if mode == 2 else np.where(qdot >= 0, hi, lo)
            q_next, qdot_next = q + qdot * T + 0.5 * u * T**2, qdot + u * T
            worst_violation = max(worst_violation, float(np.max(np.concatenate([
                q_next - limits.q_max, limits.q_min - q_next, np.abs(qdot_next) - limits.v_max,
                u - limits.a_max, limits.a_min - u]))))
            q, qdot = q_next, qdot_next
    assert worst_empty <= LIMIT_VIOLATION_TOL
    assert worst_violation <= LIMIT_VIOLATION_TOL


def test_empty_intersection_rule_brakes_hardest():
    # at the upper range limit, moving up at full speed: no command keeps the range
    q = LIMITS.q_max.copy()
    qdot = LIMITS.v_max.copy()
    lo, hi = shape_bounds(q, qdot, LIMITS, T)
    assert np.array_equal(lo, hi) and np.array_equal(hi, LIMITS.a_min)
    lo, hi = shape_bounds(LIMITS.q_min, -LIMITS.v_max, LIMITS, T)
    assert np.array_equal(lo, hi) and np.array_equal(lo, LIMITS.a_max)


@pytest.mark.slow
def test_the_box_is_never_empty_and_within_the_acceleration_limits_on_20000_states():
    rng = np.random.default_rng(0)
    for _ in range(20000):
        u = rng.random(7)
        q = LIMITS.q_min + (LIMITS.q_max - LIMITS.q_min) * np.where(rng.random(7) < 0.3, np.round(u), u)
        qdot = LIMITS.v_max * rng.uniform(-1, 1, 7)
        lo, hi = shape_bounds(q, qdot, LIMITS, T)
        assert np.all(lo <= hi)
        assert np.all(lo >= LIMITS.a_min) and np.all(hi <= LIMITS.a_max)


@pytest.mark.slow
def test_inside_the_box_the_next_state_keeps_the_limits_when_viable():
    """A command inside a non-degenerate box keeps q and qdot within their limits one step later."""
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(5000):
        q = rng.uniform(LIMITS.q_min, LIMITS.q_max)
        qdot = LIMITS.v_max * rng.uniform(-1, 1, 7)
        lo, hi = shape_bounds(q, qdot, LIMITS, T)
        if np.any(lo == hi):
            continue
        qdd = rng.uniform(lo, hi)
        qdot1 = qdot + qdd * T
        q1 = q + qdot * T + 0.5 * qdd * T**2
        assert np.all(np.abs(qdot1) <= LIMITS.v_max * (1 + 1e-12))
        assert np.all(q1 <= LIMITS.q_max + 1e-12) and np.all(q1 >= LIMITS.q_min - 1e-12)
        checked += 1
    assert checked > 3500  # the rest are states that cannot stop before the range limit


def test_acceleration_limits_given_to_shape_bounds_replace_the_joint_limits():
    lo, hi = shape_bounds(np.zeros(7), np.zeros(7), LIMITS, T, a_min=-np.ones(7), a_max=2 * np.ones(7))
    assert np.array_equal(lo, -np.ones(7)) and np.array_equal(hi, 2 * np.ones(7))


def test_bad_states_and_limits_are_problem_errors_naming_the_field():
    with pytest.raises(ProblemError, match=r"q: expected shape \(7,\)"):
        shape_bounds(np.zeros(6), np.zeros(7), LIMITS, T)
    with pytest.raises(ProblemError, match=r"qdot\[2\]: value nan"):
        shape_bounds(np.zeros(7), [0, 0, np.nan, 0, 0, 0, 0], LIMITS, T)
    with pytest.raises(ProblemError, match="T: sampling time must be positive"):
        shape_bounds(np.zeros(7), np.zeros(7), LIMITS, 0.0)
    with pytest.raises(ProblemError, match=r"JointLimits.q_min\[0\] = 1.0 is not below q_max\[0\] = 0.0"):
        JointLimits([1.0], [0.0], [1.0], [-1.0], [1.0])
    with pytest.raises(ProblemError, match=r"v_max\[0\] = -1.0 must be positive"):
        JointLimits([0.0], [1.0], [-1.0], [-1.0], [1.0])
    with pytest.raises(ProblemError, match=r"JointLimits.v_max: expected shape \(1,\)"):
        JointLimits([0.0], [1.0], [1.0, 2.0], [-1.0], [1.0])


def _array_formula(q, qdot, limits, T, acc_lo, acc_hi):
    """The formulas of shape_bounds' docstring, in numpy on whole arrays."""
    room = np.concatenate([limits.q_max - q - 0.5 * qdot * T, q - limits.q_min + 0.5 * qdot * T])
    A = np.concatenate([-limits.a_min, limits.a_max])
    n = np.floor((np.sqrt(1.0 + 8.0 * np.maximum(room, 0.0) / (A * T * T)) - 1.0) / 2.0)
    v = np.where(room >= 0.0, room / ((n + 1.0) * T) + 0.5 * n * A * T, 2.0 * room / T)
    v_up, v_down = np.split(np.minimum(np.tile(limits.v_max, 2), v), 2)
    upper = np.minimum.reduce([acc_hi, (v_up - qdot) / T, 2.0 * (limits.q_max - q - qdot * T) / T**2])
    lower = np.maximum.reduce([acc_lo, (-v_down - qdot) / T, 2.0 * (limits.q_min - q - qdot * T) / T**2])
    return lower, upper


@pytest.mark.slow
def test_shape_bounds_is_the_array_formula_bit_for_bit():
    """shape_bounds works joint by joint in floats; it gives, to the bit (the sign of a zero
    bound included), the formulas of its docstring in numpy on whole arrays."""
    rng = np.random.default_rng(5)
    for k in range(3000):
        u = rng.random(7)
        q = LIMITS.q_min + (LIMITS.q_max - LIMITS.q_min) * np.where(rng.random(7) < 0.3, np.round(u), u)
        qdot = LIMITS.v_max * rng.uniform(-1.1, 1.1, 7) * rng.choice([1.0, 0.0, 1e-6], 7)
        step = rng.choice([1e-3, 2e-3, 1e-4])
        acc = rng.uniform(0.1, 8.0, 7)
        acc_lo, acc_hi = (LIMITS.a_min, LIMITS.a_max) if k % 2 else (-acc, acc)
        ours = shape_bounds(q, qdot, LIMITS, step, a_min=acc_lo, a_max=acc_hi, apply_empty_rule=False)
        for a, b in zip(ours, _array_formula(q, qdot, LIMITS, step, acc_lo, acc_hi)):
            assert a.tobytes() == b.tobytes()


@pytest.mark.parametrize("step", [1e-3, 1e-4, 1e-5])
def test_around_the_braking_threshold_shape_bounds_is_the_array_formula_bit_for_bit(step):
    """Where the room to a range limit exceeds what braking from v_max needs, shape_bounds
    takes v_max without computing the braking velocity: the same bits as the array formula,
    on rooms below, at and above that threshold, at speeds where the velocity bound is the
    box's upper bound."""
    rng = np.random.default_rng(8)
    A = -LIMITS.a_min
    n = np.floor(LIMITS.v_max / (A * step))
    threshold = LIMITS.v_max * step / 2 + (n + 0.5) * LIMITS.v_max * step - A * step**2 * n * (n + 1) / 2
    checked = 0
    for factor in (0.99, 0.9995, 1 - 1e-6, 1 - 1e-12, 1.0, 1 + 1e-12, 1 + 1e-9, 1 + 1e-6, 1 + 1e-3):
        for _ in range(40):
            qdot = LIMITS.v_max - rng.uniform(0.0, 2.0, 7) * A * step  # the velocity bound is the box's
            room = threshold * factor + rng.uniform(0.0, 1.0, 7) * A * step**2
            q = LIMITS.q_max - room - 0.5 * qdot * step  # room towards q_max as shape_bounds computes it
            ours = shape_bounds(q, qdot, LIMITS, step, apply_empty_rule=False)
            for a, b in zip(ours, _array_formula(q, qdot, LIMITS, step, LIMITS.a_min, LIMITS.a_max)):
                assert a.tobytes() == b.tobytes()
            checked += 1
    assert checked == 360
