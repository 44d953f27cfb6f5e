"""Closed-loop runs of Sect. VII-VIII: the loop's mechanics, and the paper's claims on them."""

import json
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from sns_vs_qp import MethodError, ProblemError, shape_bounds
from sns_vs_qp.cli import build_parser, main, simulate_settings
from sns_vs_qp.closed_loop.reach import RANGE_MARGIN, first_unreachable_vertex, reach_configuration
from sns_vs_qp.closed_loop.scenarios import (
    CALIBRATED,
    SCENARIOS,
    SETTINGS,
    describe_differences,
    differences,
    preset,
    scenario,
    waypoints,
)
from sns_vs_qp.closed_loop.simulation import (
    RobotAtSample,
    gradient_acceleration,
    limit_violation,
    path_direction_error,
    run_scenario,
    sample_problems,
    stronger_robot,
)
from sns_vs_qp.closed_loop.table_one import QP_CONTROLLER, TABLE_I_SCENARIOS
from sns_vs_qp.methods import method_names, solve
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
            assert np.array_equal(at.frames[frame].velocity, at.jacobian(q, frame)[:3] @ qdot)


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


def test_gradient_acceleration_is_eq13_for_the_distance_to_q0():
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
    got = gradient_acceleration(q, qdot, q0, SETTINGS.alpha_beta, SETTINGS.alpha_plus_beta)
    np.testing.assert_allclose(got, expected, atol=FINITE_DIFFERENCE_ATOL)


def test_path_direction_error_is_eq17():
    direction = np.array([[1.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0], [1.0, 0, 0]])
    velocity = np.array([[0, 3.0, 0], [5.0, 0, 0], [-1.0, 0, 0], [0, 0, 0]])
    errors = path_direction_error(direction, velocity)
    np.testing.assert_allclose(errors[:3], [np.pi / 2, 0.0, np.pi])
    assert np.isnan(errors[3])  # at rest: no direction
    # parallel vectors whose normalised dot product rounds below 1: arccos would give 1.5e-8 or more
    rng = np.random.default_rng(RNG_SEED)
    d = rng.normal(size=(1000, 3))
    assert np.max(path_direction_error(d, d * rng.uniform(1e-9, 1e3, (1000, 1)))) <= 1e-15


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


@pytest.mark.parametrize("name", ["S4", "E1"])
def test_sample_problems_are_the_problems_the_loop_solved(name):
    result = run_scenario(name, "sns-fast", settings=replace(SETTINGS, max_time=5e-3))
    problems = sample_problems(result)
    trajectory = result.trajectory
    assert len(problems) == len(trajectory) == 5 and not trajectory["clipped"].any()
    np.testing.assert_array_equal([solve(p, "sns-fast").qdd for p in problems],
                                  trajectory[[f"qdd{i + 1}" for i in range(7)]].to_numpy())
    assert [p.sizes for p in problems] == [(3, 1) if name == "S4" else (3, 7)] * 5


@pytest.mark.slow
@pytest.mark.parametrize("method", method_names())
def test_every_registered_method_drives_every_scenario(method):
    for name in SCENARIOS:
        result = run_scenario(name, method, settings=SHORT)
        assert result.summary["steps"] == 20 and result.method == method
        assert np.all(np.isfinite(result.trajectory[["qdd1", "qdd7", "ee_x"]].to_numpy()))


def test_bad_arguments_are_errors_that_name_them():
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


@pytest.mark.slow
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
    assert "  samples: 19\n" in out and "pinv_per_sample:" in out
    assert "paper (Table I): T_tot 5.018" in out
    assert len(pd.read_parquet(path)) == 20
    assert main(["simulate", "S4", "--method", "sns", "--option", "backend=daqp", "--max-time", "0.02"]) == 2
    assert "has no option 'backend'" in capsys.readouterr().err


def test_cli_simulate_takes_a_preset_options_over_it_and_prints_json(capsys):
    args = ["simulate", "S4", "--method", "tp-scaled", "--max-time", "0.02", "--json"]
    assert main(args + ["--preset", "paper-calibrated", "--epsilon", "0.02", "--hexagon-shift", "0", "0.01"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert list(summary) == ["scenario", "method", "steps", "finished", "T_tot", *list(summary)[5:]]
    assert summary["T_tot"] is None and summary["steps"] == 20 and summary["finished"] is False
    assert summary["samples"] == 19  # the wall time is of the samples after the first
    assert summary["real_time_factor"] == pytest.approx(19 * SETTINGS.T / summary["wall_time_s"], rel=1e-12)
    assert summary["yardstick_us"] > 0
    assert summary["pinv_per_sample"] == pytest.approx(summary["wall_time_s"] / 19 / (summary["yardstick_us"] * 1e-6),
                                                       rel=1e-12)
    settings = simulate_settings(build_parser().parse_args(
        args + ["--preset", "paper-calibrated", "--epsilon", "0.02", "--hexagon-shift", "0", "0.01"]))
    assert settings == replace(CALIBRATED, max_time=0.02, epsilon=0.02, hexagon_shift=(0.0, 0.01))
    assert simulate_settings(build_parser().parse_args(args)) == replace(SETTINGS, max_time=0.02)
    assert main(["simulate", "S4", "--method", "tp-scaled", "--max-time", "0.02", "--a-max-factor", "2"]) == 0
    assert "settings: a_max_factor 2, max_time 0.02 (the rest the paper's)" in capsys.readouterr().out


def test_presets_differ_from_the_paper_only_where_said():
    assert preset("paper") == SETTINGS and preset("paper-calibrated") == CALIBRATED
    assert set(differences(CALIBRATED)) == {"hexagon_shift", "epsilon", "a_max_factor"}
    assert describe_differences(SETTINGS) == "as stated"
    with pytest.raises(ProblemError, match="unknown preset 'calibrated'"):
        preset("calibrated")
    with pytest.raises(ProblemError, match="Settings.a_max_factor"):
        replace(SETTINGS, a_max_factor=0.0)


def test_a_stronger_arm_has_its_acceleration_limits_times_the_factor():
    stronger = stronger_robot(ROBOT, 4.0)
    np.testing.assert_array_equal(stronger.limits.a_max, 4.0 * ROBOT.limits.a_max)
    np.testing.assert_array_equal(stronger.limits.v_max, ROBOT.limits.v_max)
    assert ROBOT.limits.a_max[0] == pytest.approx(np.radians(300.0)) and stronger_robot(ROBOT, 1.0) is ROBOT
    fast = run_scenario("S1", "tp-scaled", settings=replace(SETTINGS, a_max_factor=4.0, max_time=0.05))
    assert fast.trajectory[[f"qdd{i}" for i in range(1, 8)]].abs().to_numpy().max() > ROBOT.limits.a_max[0]


@pytest.mark.slow
def test_the_paper_placement_has_a_vertex_out_of_reach_and_the_calibrated_none():
    """The lower-left vertex (the fifth visited) has no configuration with every joint 5 deg
    inside its range at the paper's placement (docs/closed_loop.md); the preset's shift
    brings every vertex in reach (each found configuration checked here)."""
    assert first_unreachable_vertex(SETTINGS) == 4
    assert first_unreachable_vertex(CALIBRATED) is None
    rng = np.random.default_rng(0)
    for point in waypoints("hexagon", CALIBRATED)[:6]:
        q = reach_configuration(ROBOT, point, rng)
        assert np.linalg.norm(ROBOT.position(q) - point) < 1e-6
        assert np.all(q >= ROBOT.limits.q_min + RANGE_MARGIN - 1e-12)
        assert np.all(q <= ROBOT.limits.q_max - RANGE_MARGIN + 1e-12)


# --------------------------------------------------------------------------- the paper's claims
NOT_REPRODUCED = (
    "Table I is not reproduced with the LWR model and the paper's settings as stated (docs/closed_loop.md): "
    "with k_P = 10 and A_max = 300 deg/s^2 the arm cannot brake into a vertex (every controller loses the "
    "primary task, no run finishes in 8 s); one hexagon vertex is out of reach. The claims are tested at "
    "the preset paper-calibrated below"
)
#: The paper's method of each scenario: sns is the paper's SNS (sns-fast gives the same answer
#: per sample, but the closed loop amplifies round-off into other trajectories).
PAPER_METHODS = {name: SCENARIOS[name].method for name in TABLE_I_SCENARIOS}


@pytest.fixture(scope="module")
def paper_runs():
    """The paper's runs at its settings as stated, once per module: sns for S2 and S4, its
    compiled twin for S2-damp, tp-scaled (standard task scaling) for S1 and S3."""
    methods_used = {**PAPER_METHODS, "S2-damp": "sns-fast" if "sns-fast" in method_names() else "sns"}
    return {name: run_scenario(name, method).summary for name, method in methods_used.items()}


@pytest.fixture(scope="module")
def calibrated_runs():
    """The paper's runs at the preset paper-calibrated, each scenario driven by its paper's method."""
    return {name: run_scenario(name, method, settings=CALIBRATED).summary for name, method in PAPER_METHODS.items()}


@pytest.mark.slow
@pytest.mark.parametrize("name", ["S2", "S4"])
def test_as_stated_sns_holds_every_joint_limit(paper_runs, name):
    """With sns itself (not sns-fast: the closed loop amplifies their 1e-12 differences into
    other trajectories), over the full 8 s runs, no command leaves the joint limits."""
    assert paper_runs[name]["max_bound_violation"] <= LIMIT_VIOLATION_TOL
    assert paper_runs[name]["clipped_steps"] == 0 and paper_runs[name]["stopped_steps"] == 0


@pytest.mark.slow
def test_as_stated_no_run_reaches_its_last_point(paper_runs):
    """The shortfall as stated (docs/closed_loop.md): no scenario finishes in 8 s, and the
    primary task is lost (mean e_d 0.99-1.54 rad; Table I: 0.007-0.14 rad)."""
    for name, summary in paper_runs.items():
        assert not summary["finished"] and summary["steps"] == round(SETTINGS.max_time / SETTINGS.T), name
        assert summary["mean_direction_error"] > 0.9, name


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=NOT_REPRODUCED)
def test_as_stated_sns_direction_error_is_below_standard_scaling(paper_runs):
    sns = max(paper_runs["S2"]["mean_direction_error"], paper_runs["S4"]["mean_direction_error"])
    standard = min(paper_runs["S1"]["mean_direction_error"], paper_runs["S3"]["mean_direction_error"])
    assert sns < standard


@pytest.mark.slow
@pytest.mark.parametrize("name", ["S1", "S2-damp", "S3", "S4"])
def test_calibrated_runs_reach_their_last_point_near_table_one(calibrated_runs, name):
    """Sect. VII at the calibrated preset: the hexagon is cycled twice in Table I's time, within 20 %."""
    paper = SCENARIOS[name].paper[0]
    assert calibrated_runs[name]["finished"]
    assert abs(calibrated_runs[name]["T_tot"] - paper) <= T_TOT_RTOL * paper


@pytest.mark.slow
def test_calibrated_sns_follows_the_primary_task_better_than_standard_scaling(calibrated_runs):
    """SNS follows the primary task better than standard scaling, alone (S2 and S2-damp
    against S1) and with a second task (S4 against S3)."""
    e_d = {name: summary["mean_direction_error"] for name, summary in calibrated_runs.items()}
    assert e_d["S2"] < e_d["S1"] and e_d["S2-damp"] < e_d["S1"]
    assert e_d["S4"] < e_d["S3"]


@pytest.mark.slow
def test_calibrated_sns_executes_the_second_task(calibrated_runs):
    """With SNS the second task is executed: S4's elbow y below S3's."""
    assert calibrated_runs["S4"]["mean_abs_x2"] < calibrated_runs["S3"]["mean_abs_x2"]


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="Table I's S4 keeps |x2| at 2.6e-5 m; at the calibrated preset ours is "
                                       "some 3 cm (docs/closed_loop.md): reported, not a claim we reproduce")
def test_calibrated_s4_keeps_the_elbow_in_the_plane(calibrated_runs):
    assert calibrated_runs["S4"]["mean_abs_x2"] < ELBOW_PLANE_TOL


@pytest.mark.slow
def test_calibrated_damping_lowers_the_elbow_speed(calibrated_runs):
    """Damping the self-motion (eq. 14) lowers the elbow speed: S2-damp's below S2's."""
    assert calibrated_runs["S2-damp"]["mean_elbow_speed"] < calibrated_runs["S2"]["mean_elbow_speed"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["S2", "S2-damp", "S4"])
def test_calibrated_sns_holds_every_joint_limit(calibrated_runs, name):
    assert calibrated_runs[name]["max_bound_violation"] <= LIMIT_VIOLATION_TOL
    assert calibrated_runs[name]["clipped_steps"] == 0 and calibrated_runs[name]["stopped_steps"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("name, method, options", [("S2-damp", "sns-fast", {}), ("S4", "sns-fast", {}),
                                                   ("S4", "sns-optimal", {}), ("S2", "sns-fast", {"optimal": True}),
                                                   ("S4", "sns-fast", {"optimal": True})],
                         ids=["S2-damp-sns-fast", "S4-sns-fast", "S4-sns-optimal", "S2-sns-fast[optimal]",
                              "S4-sns-fast[optimal]"])
def test_calibrated_sns_family_holds_every_joint_limit(name, method, options):
    """sns-fast, sns-optimal and sns-fast with optimal=True (Table I's optimal SNS), the other
    SNS controllers, at the calibrated preset."""
    if method not in method_names():
        pytest.skip(f"{method} is not registered")
    summary = run_scenario(name, method, settings=CALIBRATED, **options).summary
    assert summary["finished"]
    assert summary["max_bound_violation"] <= LIMIT_VIOLATION_TOL
    assert summary["clipped_steps"] == 0 and summary["stopped_steps"] == 0


@pytest.mark.slow
@pytest.mark.skipif(QP_CONTROLLER[0] not in method_names(), reason=f"{QP_CONTROLLER[0]} is not registered yet")
def test_qp_cascade_drives_the_table_scenarios():
    method, options = QP_CONTROLLER
    for name in TABLE_I_SCENARIOS:
        summary = run_scenario(name, method, settings=replace(SETTINGS, max_time=0.3), **options).summary
        assert summary["steps"] == 300 and np.isfinite(summary["mean_elbow_speed"])


#: Stored numbers of short runs (0.3 s): the sum of e_d and the last q. A change of a method's
#: answers or of the loop moves them: then regenerate them, with the reason in the commit.
LOOP_NUMBERS = [
    ('S1', 'tp-scaled', None, 0.16579509746940904,
     [0.07229155545086939, 0.8095807609856138, 0.7460149048496172, 1.019449434083772,
      -4.793162945691401e-05, -0.039608150475594905, 0.0]),
    ('S2-damp', 'sns-fast', None, 0.21742142825805733,
     [0.0750860890796244, 0.8076975951018261, 0.7430247514191084, 1.0194494340837723,
      -0.0002796062525824639, -0.23405127068631695, 0.0]),
    ('S4', 'sns-fast', None, 0.3403522014563046,
     [-2.8901894655192902e-05, 0.8556065681512808, 0.6799276999540871, 1.0194494340837723,
      0.0001511607276494365, -0.23405126976107393, 0.0]),
    ('E1', 'sns-fast', None, 0.011047075169391978,
     [-7.350081771918197e-21, 1.1746079734099135, 5.507279705848418e-18, 1.5817793845848167,
      -7.338475322436438e-25, -0.001846116748998034, 0.0]),
    ('S4', 'sns-fast', 'torque-guaranteed', 600.3060094731344,
     [0.19532590524306756, 1.0153424026081366, 0.5513468927111228, 1.0194494340837723,
      -0.006982178647471255, -0.23405127068631695, 0.0]),
]
#: How far round-off may move them, from the loop's sensitivity (docs/tests.md, *Stored
#: numbers*): every command multiplied by ``1 + eps u`` (u uniform in [-1, 1], each sample)
#: moves the last q of these runs by at most 7e-13 rad for eps up to 1e-11, a hundred times
#: the relative round-off that another processor's compiled kernel or BLAS puts on a command,
#: and S4's by 3.5e-11 rad at every eps from 1e-15 (a decision at its round-off); the sum of
#: e_d (eq. 17, an angle that round-off moves by ulps) by at most 4.9e-10 rad. Each bound is
#: some 30 times that; eps = 1e-9 moves four of the five runs past them.
LOOP_Q_ATOL = 1e-9
LOOP_E_D_SUM_ATOL = 1e-8


@pytest.mark.parametrize("name, method, torque_box, e_d_sum, q_last", LOOP_NUMBERS,
                         ids=[f"{r[0]}-{r[1]}-{r[2]}" for r in LOOP_NUMBERS])
def test_the_loop_gives_the_stored_numbers(name, method, torque_box, e_d_sum, q_last):
    trajectory = run_scenario(name, method, settings=replace(SETTINGS, max_time=0.3), torque_box=torque_box).trajectory
    last = trajectory.iloc[-1]
    np.testing.assert_allclose([last[f"q{i}"] for i in range(1, 8)], q_last, rtol=0, atol=LOOP_Q_ATOL)
    assert trajectory["e_d"].sum() == pytest.approx(e_d_sum, rel=0, abs=LOOP_E_D_SUM_ATOL)
