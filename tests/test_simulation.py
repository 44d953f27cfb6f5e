"""Closed-loop runs of Sect. VII-VIII: the loop's mechanics, and the paper's claims on them."""

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from sns_vs_qp import MethodError, ProblemError, shape_bounds
from sns_vs_qp.cli import main
from sns_vs_qp.closed_loop.scenarios import SCENARIOS, SETTINGS, scenario, waypoints
from sns_vs_qp.closed_loop.simulation import (
    RobotAtSample,
    direction_error,
    gradient_task,
    limit_violation,
    run_scenario,
)
from sns_vs_qp.closed_loop.table_one import QP_CONTROLLER, TABLE_I_SCENARIOS
from sns_vs_qp.methods import method_names
from sns_vs_qp.robots import LWR4
from sns_vs_qp.tolerances import (
    ELBOW_PLANE_TOL,
    EXACT_RTOL,
    FINITE_DIFFERENCE_ATOL,
    LIMIT_VIOLATION_TOL,
    T_TOT_RTOL,
    TORQUE_RTOL,
)

ROBOT = LWR4()
RNG_SEED = 6
#: A few samples: enough to exercise the loop, cheap enough for every method and scenario.
SHORT = replace(SETTINGS, max_time=0.02)


def random_states(count, seed=RNG_SEED):
    rng = np.random.default_rng(seed)
    limits = ROBOT.limits
    for _ in range(count):
        yield rng.uniform(0.9 * limits.q_min, 0.9 * limits.q_max), rng.uniform(-0.5, 0.5) * limits.v_max


# --------------------------------------------------------------------------- the loop's parts
def test_robot_at_sample_is_the_robot_model_in_one_pass():
    at = RobotAtSample(ROBOT)
    for q, qdot in random_states(20):
        at.update(q, qdot)
        for frame in ("ee", "elbow"):
            for ours, theirs in ((at.position(q, frame), ROBOT.position(q, frame)),
                                 (at.jacobian(q, frame), ROBOT.jacobian(q, frame)),
                                 (at.drift(q, qdot, frame), ROBOT.drift(q, qdot, frame))):
                np.testing.assert_allclose(ours, theirs, rtol=0, atol=EXACT_RTOL * max(1.0, np.abs(theirs).max()))
            assert np.array_equal(at.velocity(frame), at.jacobian(q, frame)[:3] @ qdot)


def test_robot_at_sample_answers_only_for_its_own_state():
    at = RobotAtSample(ROBOT)
    q, qdot = next(random_states(1))
    at.update(q, qdot)
    with pytest.raises(ProblemError, match="another state"):
        at.jacobian(q.copy(), "ee")
    with pytest.raises(ProblemError, match="another velocity"):
        at.drift(q, qdot.copy(), "ee")
    with pytest.raises(ProblemError, match="'wrist' is not evaluated"):
        at.position(q, "wrist")


def test_hexagon_is_cycled_twice_from_the_top_vertex_clockwise():
    targets = waypoints("hexagon")
    reference = np.array([0.1, 0.35, 0.6235]) + np.array(
        [[0, 0, 0.2], [0, 0.1732, 0.1], [0, 0.1732, -0.1], [0, 0, -0.2], [0, -0.1732, -0.1], [0, -0.1732, 0.1]]
    )
    assert targets.shape == (12, 3)
    np.testing.assert_allclose(targets[:6], reference, atol=1e-4)  # the reference rounds 0.17320508
    np.testing.assert_allclose(targets[6:], targets[:6], rtol=0, atol=1e-15)
    assert waypoints("circle").shape == (20, 3) and waypoints("triangle").shape == (3, 3)
    np.testing.assert_allclose(np.linalg.norm(waypoints("circle") - [-0.5, 0, 0.5], axis=1), 0.3)
    with pytest.raises(ProblemError, match="unknown path 'square'"):
        waypoints("square")


def test_gradient_task_is_eq13_for_the_distance_to_q0():
    q, qdot = next(random_states(1))
    q0 = np.asarray(SETTINGS.q_preferred)
    alpha, beta = np.roots([1.0, -SETTINGS.alpha_plus_beta, SETTINGS.alpha_beta])  # alpha beta, alpha + beta

    def H(x):
        return -0.5 * (x - q0) @ (x - q0)

    h = 1e-4
    eye = np.eye(7)
    grad = np.array([(H(q + h * e) - H(q - h * e)) / (2 * h) for e in eye])
    hess = np.array([[(H(q + h * (a + b)) - H(q + h * (a - b)) - H(q - h * (a - b)) + H(q - h * (a + b))) / (4 * h * h)
                      for b in eye] for a in eye])
    expected = alpha * hess @ qdot + beta * (alpha * grad - qdot)
    task = gradient_task(q, qdot, q0, SETTINGS.alpha_beta, SETTINGS.alpha_plus_beta)
    assert task.is_configuration_space
    np.testing.assert_allclose(task.xdd, expected, atol=FINITE_DIFFERENCE_ATOL)


def test_direction_error_is_eq17():
    direction = np.array([[1.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0], [1.0, 0, 0]])
    velocity = np.array([[0, 3.0, 0], [5.0, 0, 0], [-1.0, 0, 0], [0, 0, 0]])
    errors = direction_error(direction, velocity)
    np.testing.assert_allclose(errors[:3], [np.pi / 2, 0.0, np.pi])
    assert np.isnan(errors[3])  # at rest: no direction


def test_limit_violation_is_zero_inside_the_box_and_the_excess_outside():
    limits, T = ROBOT.limits, SETTINGS.T
    rng = np.random.default_rng(RNG_SEED)
    for q, qdot in random_states(200):
        lower, upper = shape_bounds(q, qdot, limits, T)
        if np.any(lower == upper):
            continue  # a one-point braking box: the state is not viable
        qdd = rng.uniform(lower, upper)
        assert limit_violation(limits, q[None], qdot[None], qdd[None], T)[0] <= LIMIT_VIOLATION_TOL
        too_fast = qdd.copy()
        too_fast[0] = limits.a_max[0] + 1.0
        assert limit_violation(limits, q[None], qdot[None], too_fast[None], T)[0] >= 1.0


def test_a_run_integrates_the_command_held_for_T_and_records_every_sample():
    result = run_scenario("S4", "tp-scaled", settings=replace(SETTINGS, max_time=0.05))
    tr, T = result.trajectory, SETTINGS.T
    assert len(tr) == 50 and result.summary["steps"] == 50 and not result.summary["finished"]
    np.testing.assert_allclose(tr["t"], np.arange(50) * T)
    q, qdot, qdd = (tr[[f"{p}{i}" for i in range(1, 8)]].to_numpy() for p in ("q", "qdot", "qdd"))
    np.testing.assert_allclose(q[1:], q[:-1] + qdot[:-1] * T + 0.5 * qdd[:-1] * T**2, rtol=0, atol=1e-15)
    np.testing.assert_allclose(qdot[1:], qdot[:-1] + qdd[:-1] * T, rtol=0, atol=1e-15)
    np.testing.assert_allclose(q[0], np.radians([0, 45, 45, 45, 0, 0, 0]))
    for key in ("T_tot", "mean_direction_error", "mean_elbow_speed", "mean_abs_x2", "max_bound_violation",
                "solve_time_median_us", "solve_time_p99_us", "real_time_factor"):
        assert key in result.summary
    assert {"e_d", "scale_1", "scale_2", "ee_x", "elbow_y", "elbow_speed", "status", "violation"} <= set(tr.columns)


@pytest.mark.parametrize("method", method_names())
def test_every_registered_method_drives_every_scenario(method):
    for name in SCENARIOS:
        result = run_scenario(name, method, settings=SHORT)
        assert result.summary["steps"] == 20 and result.method == method
        assert np.all(np.isfinite(result.trajectory[["qdd1", "qdd7", "ee_x"]].to_numpy()))


def test_bad_arguments_are_clear_errors():
    with pytest.raises(ProblemError, match="unknown scenario 'S5'"):
        scenario("S5")
    with pytest.raises(MethodError, match="unknown method 'pinv'"):
        run_scenario("S1", "pinv")
    with pytest.raises(ProblemError, match="torque_box: 'torque'"):
        run_scenario("S1", torque_box="torque")
    with pytest.raises(ProblemError, match="Settings.epsilon"):
        replace(SETTINGS, epsilon=0.0)


def test_torque_limited_robot_keeps_its_torques():
    method = "sns-fast" if "sns-fast" in method_names() else "sns"
    result = run_scenario("S4", method, settings=replace(SETTINGS, max_time=0.2), torque_box="torque-guaranteed")
    tr = result.trajectory
    for _, row in tr.iloc[::10].iterrows():
        q, qdot, qdd = (row[[f"{p}{i}" for i in range(1, 8)]].to_numpy(float) for p in ("q", "qdot", "qdd"))
        assert np.all(np.abs(ROBOT.torque(q, qdot, qdd)) <= ROBOT.torque_limits * (1 + TORQUE_RTOL))


@pytest.mark.parametrize("name", ["E1", "E2"])
def test_experiments_follow_their_points_at_V(name):
    """Sect. VIII: after the approach, the primary task is executed at the speed V."""
    result = run_scenario(name, "sns-fast" if "sns-fast" in method_names() else "sns")
    tr = result.trajectory
    assert result.summary["finished"]
    assert tr["e_d"].median() < 1e-3
    np.testing.assert_allclose(tr["ee_speed"].median(), SETTINGS.V, rtol=1e-3)


def test_cli_simulate_prints_the_summary_and_the_paper_row(capsys, tmp_path):
    path = tmp_path / "s4.parquet"
    assert main(["simulate", "S4", "--method", "tp-scaled", "--max-time", "0.02", "--trajectory", str(path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("S4: ") and "mean_abs_x2:" in out and "real_time_factor:" in out
    assert "paper (Table I): T_tot 5.018" in out
    assert len(pd.read_parquet(path)) == 20
    assert main(["simulate", "S4", "--method", "sns", "--option", "backend=daqp", "--max-time", "0.02"]) == 2
    assert "has no option 'backend'" in capsys.readouterr().err


# --------------------------------------------------------------------------- the paper's claims
NOT_REPRODUCED = (
    "Table I is not reproduced with the LWR model and the paper's limits (docs/closed_loop.md): "
    "with k_P = 10 and A_max = 300 deg/s^2 the arm cannot brake in time (every controller, the "
    "largest-scale LP included, loses the primary task); one hexagon vertex is out of reach, so "
    "epsilon = 3 cm, with which an ideal follower of eq. (15) finishes in ~2.7 s "
    "(scripts/hexagon_capability.py)"
)


@pytest.fixture(scope="module")
def paper_runs():
    """The paper's runs, once per module: sns for S2 and S4 (the paper's claims), its compiled
    twin for S2-damp, tp-scaled (standard task scaling) for S1 and S3."""
    methods_used = {"S1": "tp-scaled", "S2": "sns", "S2-damp": "sns-fast" if "sns-fast" in method_names() else "sns",
                    "S3": "tp-scaled", "S4": "sns"}
    return {name: run_scenario(name, method).summary for name, method in methods_used.items()}


@pytest.mark.parametrize("name", ["S2", "S4"])
def test_sns_holds_every_joint_limit(paper_runs, name):
    """With sns itself (not sns-fast: the closed loop amplifies their 1e-12 differences into
    other trajectories), over the full 8 s runs, no command leaves the joint limits."""
    assert paper_runs[name]["max_bound_violation"] <= LIMIT_VIOLATION_TOL
    assert paper_runs[name]["clipped_steps"] == 0 and paper_runs[name]["stopped_steps"] == 0


@pytest.mark.xfail(strict=True, reason=NOT_REPRODUCED)
def test_sns_direction_error_is_below_standard_scaling(paper_runs):
    sns = max(paper_runs["S2"]["mean_direction_error"], paper_runs["S4"]["mean_direction_error"])
    standard = min(paper_runs["S1"]["mean_direction_error"], paper_runs["S3"]["mean_direction_error"])
    assert sns < standard


@pytest.mark.xfail(strict=True, reason=NOT_REPRODUCED)
def test_s4_keeps_the_elbow_in_the_plane(paper_runs):
    assert paper_runs["S4"]["mean_abs_x2"] < ELBOW_PLANE_TOL


@pytest.mark.xfail(strict=True, reason=NOT_REPRODUCED)
@pytest.mark.parametrize("name", TABLE_I_SCENARIOS)
def test_t_tot_is_within_20_percent_of_the_paper(paper_runs, name):
    paper = SCENARIOS[name].paper[0]
    assert abs(paper_runs[name]["T_tot"] - paper) <= T_TOT_RTOL * paper  # NaN (not finished) fails


@pytest.mark.skipif(QP_CONTROLLER[0] not in method_names(), reason=f"{QP_CONTROLLER[0]} is not registered yet")
def test_qp_cascade_drives_the_table_scenarios():
    method, options = QP_CONTROLLER
    for name in TABLE_I_SCENARIOS:
        summary = run_scenario(name, method, settings=replace(SETTINGS, max_time=0.3), **options).summary
        assert summary["steps"] == 300 and np.isfinite(summary["mean_elbow_speed"])


#: Stored numbers of short runs (0.3 s): the sum of e_d and the last q, as the loop gave them
#: before its per-sample cost was cut (shape_bounds in floats, Task/Problem._adopt, ...); the
#: faster loop must give them to 1e-12. A change of a method's answers may move them:
#: then regenerate them, with the reason in the commit.
LOOP_NUMBERS = [
    ('S1', 'tp-scaled', None, 0.1657950973281328,
     [0.0722915554508694, 0.8095807609856138, 0.7460149048496172, 1.019449434083772,
      -4.7931629456913614e-05, -0.039608150475594905, 0.0]),
    ('S2-damp', 'sns-fast', None, 0.21713732050140844,
     [0.0705751011926971, 0.8106870609404444, 0.739293617804053, 1.0194494338778475,
      -0.0007617232068341062, -0.23405127064948794, 0.0]),
    ('S4', 'sns-fast', None, 0.34035568244191566,
     [3.869251598808107e-18, 0.8555889258269967, 0.6799449941293827, 1.0194494340035356,
      0.0003175615844205257, -0.2340512706290112, 0.0]),
    ('E1', 'sns-fast', None, 0.011871720628862452,
     [5.790996773165657e-16, 1.1742644970613227, 2.3439065321090323e-16, 1.5701378142492957,
      7.424718355182115e-19, -0.06939695532579924, 0.0]),
    ('S4', 'sns-fast', 'torque-guaranteed', 597.6488605963921,
     [0.18579640752717855, 1.0156557194603535, 0.5513468927111228, 1.0194494340837723,
      -0.04098993258496755, -0.23405127068631695, 0.0]),
]


@pytest.mark.parametrize("name, method, torque_box, e_d_sum, q_last", LOOP_NUMBERS,
                         ids=[f"{r[0]}-{r[1]}-{r[2]}" for r in LOOP_NUMBERS])
def test_the_loop_gives_the_stored_numbers(name, method, torque_box, e_d_sum, q_last):
    trajectory = run_scenario(name, method, settings=replace(SETTINGS, max_time=0.3), torque_box=torque_box).trajectory
    last = trajectory.iloc[-1]
    np.testing.assert_allclose([last[f"q{i}"] for i in range(1, 8)], q_last, rtol=1e-12, atol=1e-12)
    assert trajectory["e_d"].sum() == pytest.approx(e_d_sum, rel=1e-12, abs=1e-12)
