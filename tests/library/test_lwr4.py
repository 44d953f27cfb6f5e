"""The KUKA LWR IV model: kinematics against the reference values and a DH chain,
derivatives against finite differences, dynamics, and the errors."""

import numpy as np
import pinocchio as pin
import pytest

from sns_vs_qp import ProblemError
from sns_vs_qp.robots import LWR4
from sns_vs_qp.robots.lwr4 import Q0
from sns_vs_qp.tolerances import EXACT_RTOL, FINITE_DIFFERENCE_ATOL

ROBOT = LWR4()
DEG = np.pi / 180

# Standard DH parameters of docs/lwr.md (a_i = 0, theta_i = q_i).
DH_ALPHA = np.array([90, -90, -90, 90, 90, -90, 0]) * DEG
DH_D = np.array([0.3105, 0, 0.4, 0, 0.39, 0, 0.078])


def dh_origins(q):
    """Origins of the DH frames 0..7 in the base frame: T_i = Rz(q_i) Tz(d_i) Rx(alpha_i)."""
    T = np.eye(4)
    origins = [T[:3, 3].copy()]
    for theta, d, alpha in zip(q, DH_D, DH_ALPHA):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        T = T @ np.array([[ct, -st * ca, st * sa, 0], [st, ct * ca, -ct * sa, 0], [0, sa, ca, d], [0, 0, 0, 1]])
        origins.append(T[:3, 3].copy())
    return origins


def states(count, seed, margin=0.9):
    """Seeded states well inside the limits (room for finite differences)."""
    rng = np.random.default_rng(seed)
    lim = ROBOT.limits
    for _ in range(count):
        yield margin * rng.uniform(lim.q_min, lim.q_max), lim.v_max * rng.uniform(-1, 1, 7)


def rotation(q, frame):
    data = ROBOT.model.createData()
    pin.framesForwardKinematics(ROBOT.model, data, q)
    return data.oMf[ROBOT.model.getFrameId(frame)].rotation


def test_positions_at_q0_match_the_reference_values():
    # docs/lwr.md prints them with 4 decimals
    reference = {"elbow": (-0.2828, 0.0, 0.5933), "wrist": (-0.3400, 0.1950, 0.9262), "ee": (-0.3514, 0.2340, 0.9928)}
    for frame, value in reference.items():
        assert np.array_equal(np.round(ROBOT.position(Q0, frame), 4), value), frame


@pytest.mark.parametrize("q", [q for q, _ in states(20, seed=1, margin=1.0)] + [Q0, np.zeros(7)])
def test_positions_match_the_dh_chain(q):
    origins = dh_origins(q)
    # DH frame 3 sits on joint 4's axis (the elbow), frame 5 on joint 6's (the wrist), frame 7 is the flange
    for frame, k in (("elbow", 3), ("wrist", 5), ("ee", 7)):
        np.testing.assert_allclose(ROBOT.position(q, frame), origins[k], rtol=0, atol=EXACT_RTOL)


@pytest.mark.parametrize("frame", ["ee", "elbow"])
def test_jacobian_matches_finite_differences(frame):
    h = 1e-6
    for q, _ in states(10, seed=2):
        J = ROBOT.jacobian(q, frame)
        assert J.shape == (6, 7)
        for i in range(7):
            e = np.zeros(7)
            e[i] = h
            linear = (ROBOT.position(q + e, frame) - ROBOT.position(q - e, frame)) / (2 * h)
            angular = pin.log3(rotation(q + e, frame) @ rotation(q - e, frame).T) / (2 * h)
            np.testing.assert_allclose(J[:3, i], linear, rtol=0, atol=FINITE_DIFFERENCE_ATOL)
            np.testing.assert_allclose(J[3:, i], angular, rtol=0, atol=FINITE_DIFFERENCE_ATOL)


@pytest.mark.parametrize("frame", ["ee", "elbow"])
def test_drift_is_jdot_qdot_by_finite_differences(frame):
    h = 1e-6
    for q, qdot in states(10, seed=3):
        drift = ROBOT.drift(q, qdot, frame)
        jdot_qdot = (ROBOT.jacobian(q + h * qdot, frame) - ROBOT.jacobian(q - h * qdot, frame)) @ qdot / (2 * h)
        np.testing.assert_allclose(drift, jdot_qdot, rtol=0, atol=FINITE_DIFFERENCE_ATOL)


def test_drift_is_the_classical_acceleration_not_the_spatial_one():
    # with qdd = 0, q(t) = q + t qdot to second order: d^2 p / dt^2 = Jdot qdot (linear rows)
    h = 1e-4
    for q, qdot in states(10, seed=4):
        p = [ROBOT.position(q + s * h * qdot, "ee") for s in (-1, 0, 1)]
        second = (p[0] - 2 * p[1] + p[2]) / h**2
        np.testing.assert_allclose(ROBOT.drift(q, qdot, "ee")[:3], second, rtol=0, atol=FINITE_DIFFERENCE_ATOL)


def test_mass_matrix_is_symmetric_positive_definite_and_consistent_with_inverse_dynamics():
    rng = np.random.default_rng(5)
    for q, qdot in states(50, seed=5, margin=1.0):
        M = ROBOT.mass_matrix(q)
        assert np.array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0
        qdd = rng.standard_normal(7)
        tau = ROBOT.torque(q, qdot, qdd)
        np.testing.assert_allclose(M @ qdd + ROBOT.nonlinear_effects(q, qdot), tau, rtol=0,
                                   atol=EXACT_RTOL * (1 + np.abs(tau).max()))


def test_gravity_torque_and_mass_at_q0():
    # docs/lwr.md: about (0, -23.42, -4.54, -1.78, 0.04, 0, 0) N m, 12.42 kg
    assert np.array_equal(np.round(ROBOT.gravity(Q0), 2), [0, -23.42, -4.54, -1.78, 0.04, 0, 0])
    assert np.array_equal(ROBOT.nonlinear_effects(Q0, np.zeros(7)), ROBOT.gravity(Q0))
    assert round(sum(inertia.mass for inertia in ROBOT.model.inertias), 2) == 12.42


def test_limits_are_the_papers():
    lim = ROBOT.limits
    np.testing.assert_allclose(lim.q_max / DEG, [170, 120, 170, 120, 170, 120, 170])
    np.testing.assert_allclose(lim.v_max / DEG, [100, 110, 100, 130, 130, 180, 180])
    np.testing.assert_allclose(lim.a_max / DEG, 300)
    assert np.array_equal(lim.q_min, -lim.q_max) and np.array_equal(lim.a_min, -lim.a_max)
    assert np.array_equal(ROBOT.torque_limits, [176, 176, 100, 100, 100, 38, 38])


def test_wrong_length_q_is_a_clear_error():
    with pytest.raises(ProblemError, match=r"q: expected shape \(7,\).*got \(6,\)"):
        ROBOT.position(np.zeros(6))
    with pytest.raises(ProblemError, match=r"qdot: expected shape \(7,\)"):
        ROBOT.drift(Q0, np.zeros(8))


def test_q_outside_the_limits_is_a_clear_error():
    q = Q0.copy()
    q[3] = 121 * DEG
    with pytest.raises(ProblemError, match=r"q\[3\] = 2\.11.* outside the joint range"):
        ROBOT.jacobian(q)
    with pytest.raises(ProblemError, match=r"q\[0\]: value nan is not finite"):
        ROBOT.mass_matrix(np.full(7, np.nan))


def test_unknown_frame_is_a_clear_error():
    with pytest.raises(ProblemError, match=r"unknown frame 'hand'.*ee, elbow"):
        ROBOT.position(Q0, "hand")
