"""Robots of any Pinocchio model (docs/robots.md): derivatives against finite differences,
shaped boxes that keep the limits, the reduced models, the limit rules, the stacks, the robot set."""

import numpy as np
import pytest

from sns_vs_qp import ProblemError
from sns_vs_qp.bounds import shape_bounds
from sns_vs_qp.cli import main
from sns_vs_qp.problem_sets import load_set, make_set, save_set
from sns_vs_qp.problem_sets.lwr import lwr_state
from sns_vs_qp.problem_sets.robot import RobotSetParameters
from sns_vs_qp.robots import LWR4, Robot, load_robot, serial_chain
from sns_vs_qp.robots.chain import CHAIN_LENGTH, CHAIN_MASS, GRAVITY
from sns_vs_qp.robots.models import ACCELERATION_TIME, DEFAULT_VELOCITY
from sns_vs_qp.robots.stacks import DEFAULT_STACKS, STACKS, stack_levels
from sns_vs_qp.robots.state import state_box
from sns_vs_qp.tolerances import FINITE_DIFFERENCE_ATOL, VALUE_LIMIT, box_slack

ROBOTS = {name: load_robot(name) for name in ("panda", "kinova", "chain-28", "chain-100")}
PARAMS = RobotSetParameters()
H = 1e-6


def states(robot, count, seed):
    """Seeded states of the robot set's kind (inside the limits), each kept 1e-4 inside the range
    (room for the finite differences)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q, qdot, _ = lwr_state(PARAMS, robot.limits, rng, robot.unbounded)
        yield np.clip(q, robot.limits.q_min + 1e-4, robot.limits.q_max - 1e-4), qdot


def angular_velocity(R_plus, R_minus, h):
    """omega from ``R(q +- h e_i)``: ``dR/dq R^T`` is ``[omega]x`` (base-frame axes)."""
    S = (R_plus - R_minus) / (2 * h) @ ((R_plus + R_minus) / 2).T
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


@pytest.mark.parametrize("name", ROBOTS)
def test_jacobians_match_finite_differences_of_positions_and_orientations(name):
    robot = ROBOTS[name]
    for q, _ in states(robot, 3, seed=1):
        for frame in robot.frames:
            J = robot.jacobian(q, frame)
            assert J.shape == (6, robot.n)
            for i in range(robot.n):
                e = np.zeros(robot.n)
                e[i] = H
                linear = (robot.position(q + e, frame) - robot.position(q - e, frame)) / (2 * H)
                angular = angular_velocity(robot.rotation(q + e, frame), robot.rotation(q - e, frame), H)
                np.testing.assert_allclose(J[:3, i], linear, rtol=0, atol=FINITE_DIFFERENCE_ATOL, err_msg=frame)
                np.testing.assert_allclose(J[3:, i], angular, rtol=0, atol=FINITE_DIFFERENCE_ATOL, err_msg=frame)
        Jc = robot.com_jacobian(q)
        fd = np.column_stack([(robot.com(q + H * e) - robot.com(q - H * e)) / (2 * H) for e in np.eye(robot.n)])
        np.testing.assert_allclose(Jc, fd, rtol=0, atol=FINITE_DIFFERENCE_ATOL)


@pytest.mark.parametrize("name", ROBOTS)
def test_drifts_are_jdot_qdot_by_finite_differences_of_the_jacobian_along_qdot(name):
    robot = ROBOTS[name]
    for q, qdot in states(robot, 5, seed=2):
        h = H / max(1.0, np.abs(qdot).max())
        for frame in robot.frames:
            fd = (robot.jacobian(q + h * qdot, frame) - robot.jacobian(q - h * qdot, frame)) @ qdot / (2 * h)
            np.testing.assert_allclose(robot.drift(q, qdot, frame), fd, rtol=0, atol=FINITE_DIFFERENCE_ATOL)
        fd = (robot.com_jacobian(q + h * qdot) - robot.com_jacobian(q - h * qdot)) @ qdot / (2 * h)
        np.testing.assert_allclose(robot.com_drift(q, qdot), fd, rtol=0, atol=FINITE_DIFFERENCE_ATOL)


@pytest.mark.parametrize("name", ROBOTS)
def test_dynamics_are_consistent(name):
    robot = ROBOTS[name]
    rng = np.random.default_rng(3)
    for q, qdot in states(robot, 3, seed=3):
        M = robot.mass_matrix(q)
        assert np.allclose(M, M.T, rtol=0, atol=1e-12) and np.linalg.eigvalsh(M).min() > 0
        qdd = rng.standard_normal(robot.n)
        tau = robot.torque(q, qdot, qdd)
        np.testing.assert_allclose(M @ qdd + robot.nonlinear_effects(q, qdot), tau, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(robot.nonlinear_effects(q, np.zeros(robot.n)), robot.gravity(q), atol=1e-12)


@pytest.mark.parametrize("name", ["panda", "chain-28", "chain-100"])
def test_every_command_of_the_shaped_box_keeps_range_and_velocity_limits_for_one_step(name):
    robot, T = ROBOTS[name], 1e-3
    lim, rng = robot.limits, np.random.default_rng(4)
    checked = 0
    for q, qdot in states(robot, 60, seed=4):
        lower, upper = shape_bounds(q, qdot, lim, T, apply_empty_rule=False)
        if np.any(lower > upper):
            continue  # not viable (a near-limit state too fast to stop): the rule's one-point box
        assert np.array_equal((lower, upper), state_box(robot, q, qdot, "kinematic", T))
        checked += 1
        corners = np.where(rng.random((20, robot.n)) < 0.5, lower, upper)
        for qdd in [*corners, *rng.uniform(lower, upper, (20, robot.n))]:
            q1, v1 = q + qdot * T + 0.5 * qdd * T**2, qdot + qdd * T
            assert np.all(q1 <= lim.q_max + box_slack(lim.q_max)) and np.all(q1 >= lim.q_min - box_slack(lim.q_min))
            assert np.all(np.abs(v1) <= lim.v_max + box_slack(lim.v_max))
            assert np.all(qdd <= lim.a_max) and np.all(qdd >= lim.a_min)
    assert checked >= 40


def test_the_humanoids_reduced_models_have_their_joints_without_grippers():
    talos, g1 = load_robot("talos"), load_robot("g1")
    assert (talos.n, g1.n) == (30, 29)  # Talos: 32 joints less the two grippers; G1: 29
    assert not [name for name in talos.model.names if "gripper" in name]
    assert talos.model.nq == talos.model.nv == 30 and talos.kind == g1.kind == "humanoid"
    panda = ROBOTS["panda"]
    assert panda.n == 7 and not [name for name in panda.model.names if "finger" in name]
    # a fixed base: the pelvis is the world's origin whatever q
    assert np.allclose(talos.position(talos.q_reference, "base_link"), 0) and talos.model.joints[1].nv == 1


def test_limits_are_read_from_the_model():
    panda = ROBOTS["panda"]
    np.testing.assert_allclose(panda.limits.q_max[[0, 3, 5]], [2.8973, -0.0698, 3.7525])
    np.testing.assert_allclose(panda.limits.v_max, [2.175] * 4 + [2.61] * 3)
    np.testing.assert_allclose(panda.limits.a_max, panda.limits.v_max / ACCELERATION_TIME)
    assert np.array_equal(panda.torque_limits, [87.0] * 4 + [12.0] * 3)
    kinova = ROBOTS["kinova"]  # joints 1, 4 and 6 are continuous
    assert np.array_equal(np.flatnonzero(kinova.unbounded), [0, 3, 5])
    assert np.array_equal(kinova.limits.q_max[kinova.unbounded], [VALUE_LIMIT] * 3)
    assert kinova.q_reference[0] == 0.0 and not kinova.unbounded[1]
    # beyond pi a continuous joint's angle is the same configuration
    q = kinova.q_reference.copy()
    q2 = q.copy()
    q2[0] += 2 * np.pi
    np.testing.assert_allclose(kinova.position(q2), kinova.position(q), atol=1e-12)


def test_rules_for_missing_limits_and_multi_dof_joints(tmp_path):
    inertial = ('<inertial><mass value="1"/><origin xyz="0 0 0.1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" '
                'ixy="0" ixz="0" iyz="0"/></inertial>')
    urdf = tmp_path / "t.urdf"
    urdf.write_text(
        '<robot name="t"><link name="base"/>'
        + "".join(f'<link name="l{i}">{inertial}</link>' for i in (1, 2, 3))
        + '<joint name="j1" type="continuous"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/></joint>'
        '<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2"/>'
        '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="0" velocity="0"/></joint>'
        '<joint name="j3" type="floating"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.2"/></joint>'
        "</robot>"
    )
    robot = load_robot(str(urdf))
    assert isinstance(robot, Robot) and robot.n == 2  # the floating joint is locked
    assert robot.unbounded.tolist() == [True, False]
    assert robot.limits.q_max.tolist() == [VALUE_LIMIT, 1.0]
    assert robot.limits.v_max.tolist() == [DEFAULT_VELOCITY] * 2
    assert np.isinf(robot.torque_limits).all()
    assert set(robot.frames) == {"ee", "elbow"}
    with pytest.raises(ProblemError, match="'torque-guaranteed' needs a torque limit at every joint; joint 0"):
        state_box(robot, np.zeros(2), np.zeros(2), "torque-guaranteed")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot")
    with pytest.raises(ProblemError, match="bad.urdf: Pinocchio cannot read it as URDF"):
        load_robot(str(bad))
    with pytest.raises(ProblemError, match="none.urdf: no such URDF file"):
        load_robot(str(tmp_path / "none.urdf"))


def test_unknown_robots_are_named():
    with pytest.raises(ProblemError, match=r"unknown robot 'atlas'; one of lwr4, panda, .*chain-N"):
        load_robot("atlas")
    with pytest.raises(ProblemError, match="'chain-0': a chain is chain-N with N an integer >= 1"):
        load_robot("chain-0")
    with pytest.raises(ProblemError, match="n: a chain has an integer number of joints >= 1, got 2.5"):
        serial_chain(2.5)
    with pytest.raises(ProblemError, match="unknown frame 'hand'; the Franka Emika Panda has ee, elbow"):
        ROBOTS["panda"].position(np.zeros(7), "hand")


def test_the_chain_has_its_documented_geometry_and_limits():
    for n in (1, 2, 28, 100):
        chain = ROBOTS.get(f"chain-{n}") or serial_chain(n)
        assert chain.n == n and chain.name == f"chain-{n}"
        np.testing.assert_allclose(chain.position(np.zeros(n)), [0, 0, CHAIN_LENGTH], atol=1e-12)
        np.testing.assert_allclose(chain.position(np.zeros(n), "elbow")[2], CHAIN_LENGTH * np.ceil(n / 2) / n)
        assert chain.torque_limits[0] == pytest.approx(GRAVITY * CHAIN_MASS * CHAIN_LENGTH)
        assert sum(inertia.mass for inertia in chain.model.inertias) == pytest.approx(CHAIN_MASS)
    chain = ROBOTS["chain-28"]
    np.testing.assert_allclose(np.degrees(chain.limits.q_max[:3]), [170, 120, 120])
    # stretched horizontally, joint 2 (a bend) needs half its torque limit against gravity
    q = np.zeros(28)
    q[1] = np.pi / 2
    assert abs(chain.gravity(q)[1]) == pytest.approx(0.5 * chain.torque_limits[1], rel=1e-9)
    assert serial_chain(5).model.nv == load_robot("chain-5").n == 5


def test_lwr4_is_a_robot_built_from_its_model():
    lwr = LWR4()
    assert isinstance(lwr, Robot) and lwr.n == 7 and lwr.kind == "arm"
    assert isinstance(load_robot("lwr4"), LWR4)


def test_stacks_have_one_to_six_levels_and_fit_their_robots():
    assert {len(levels) for levels in STACKS.values()} == {1, 2, 3, 4, 6}
    talos = load_robot("talos")
    for name in STACKS:
        robot = talos if name.startswith("humanoid-") else ROBOTS["panda"]
        stack_levels(name, robot)
    with pytest.raises(ProblemError, match="stack 'arm-ee' needs the frames ee, which the PAL Talos does not name"):
        stack_levels("arm-ee", talos)
    with pytest.raises(ProblemError, match="unknown stack 'nope'"):
        stack_levels("nope")
    problem = make_set("robot", 1, 0, robot="talos", stack="humanoid-feet-com-lhand-rhand-torso-posture")[0]
    assert [t.J.shape[0] for t in problem.tasks] == [12, 3, 6, 6, 3, 30]
    assert problem.tasks[-1].is_configuration_space and problem.meta["robot"] == "talos"


def test_the_robot_set_is_seeded(tmp_path):
    files = []
    for k, seed in enumerate((5, 5, 6)):
        files.append(tmp_path / f"{k}.jsonl")
        save_set(make_set("robot", 6, seed, robot="chain-28", stack="arm-pose-elbow-posture"), files[-1])
    assert files[0].read_bytes() == files[1].read_bytes() != files[2].read_bytes()
    problem_set = load_set(files[0])
    assert problem_set.generator["robot"] == "chain-28" and problem_set.generator["stack"] == "arm-pose-elbow-posture"
    humanoid = make_set("humanoid", 2, 0)
    assert humanoid.name == "humanoid" and humanoid.generator["stack"] == DEFAULT_STACKS["humanoid"]
    assert humanoid[0].meta["robot"] == "talos" and humanoid[0].name == "humanoid-0-0"
    with pytest.raises(ProblemError, match="set 'humanoid' fixes robot"):
        make_set("humanoid", 2, 0, robot="g1")


def test_problems_make_robot_writes_the_set(tmp_path, capsys):
    out = tmp_path / "talos.jsonl"
    assert main(["problems", "make", "robot", "--robot", "talos", "--stack", "humanoid-hands", "--count", "3",
                 "--out", str(out)]) == 0
    problem_set = load_set(out)
    assert len(problem_set) == 3 and problem_set.generator["robot"] == "talos"
    assert [t.name for t in problem_set[0].tasks] == ["hands"]
    assert main(["problems", "make", "robot", "--robot", "atlas", "--out", str(tmp_path / "x.jsonl")]) == 2
    assert "unknown robot 'atlas'" in capsys.readouterr().err
