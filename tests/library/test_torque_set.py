"""The lwr-torque set and ``box="torque-exact"`` (docs/robots.md, *The lwr-torque set*): the exact
torque rows, an inner box inside the box and the rows, the SNS family's commands inside the rows,
the share where the rows cut the box, the redraws, files bit for bit, and the robot set's box."""

import numpy as np
import pytest

from sns_vs_qp import solve
from sns_vs_qp.cli import main
from sns_vs_qp.errors import ProblemError
from sns_vs_qp.problem_sets import load_set, make_set, save_set
from sns_vs_qp.problem_sets.lwr import MAX_DRAWS, LWRTorqueSetParameters
from sns_vs_qp.robots import LWR4, load_robot

COUNT = 400
#: The share of problems whose kinematic box the torque rows cut (measured 1.000 on seeds 0-2,
#: lwr_torque_set's docstring), and the share of states drawn again (measured 0.0066).
CUT_SHARE, REDRAW_SHARE = 0.95, 0.02


@pytest.fixture(scope="module")
def torque_set():
    return make_set("lwr-torque", COUNT, 0)


def _violation(problem, qdd):
    """The largest violation of ``G qdd <= h``, relative to ``1 + |h|``."""
    return float(np.max((problem.G @ qdd - problem.h) / (1.0 + np.abs(problem.h))))


def test_every_problem_has_the_exact_torque_rows_and_an_inner_box_inside_them(torque_set):
    robot = LWR4()
    rng = np.random.default_rng(0)
    for p in torque_set:
        assert p.rows == 14 and p.inner_lower is not None and p.meta["box"] == "torque-exact"
        M, n = robot.mass_matrix(p.meta["q"]), robot.nonlinear_effects(p.meta["q"], p.meta["qdot"])
        assert np.array_equal(p.G, np.vstack([M, -M]))
        assert np.array_equal(p.h, np.concatenate([robot.torque_limits - n, robot.torque_limits + n]))
        assert np.all(p.lower <= p.inner_lower) and np.all(p.inner_lower <= p.inner_upper)
        assert np.all(p.inner_upper <= p.upper)
        points = p.inner_lower + rng.random((50, p.n)) * (p.inner_upper - p.inner_lower)
        corners = np.where(rng.random((50, p.n)) < 0.5, p.inner_lower, p.inner_upper)
        assert max(_violation(p, x) for x in (*points, *corners)) <= 1e-9


def test_the_box_is_the_kinematic_box_at_thirty_times_the_acceleration_limit(torque_set):
    assert LWRTorqueSetParameters().a_max_factor == 30.0
    a_max = 30.0 * LWR4().limits.a_max
    for p in torque_set:
        assert np.all(p.upper <= a_max) and np.all(p.lower >= -a_max)
    assert max(float(p.upper.max()) for p in torque_set) == a_max.max()


def test_the_rows_cut_the_box_on_most_problems_and_few_states_are_redrawn(torque_set):
    cut = [bool(np.any(np.maximum(p.G * p.lower, p.G * p.upper).sum(axis=1) > p.h)) for p in torque_set]
    assert np.mean(cut) >= CUT_SHARE
    redraws = sum(p.meta["redraws"] for p in torque_set)
    assert 0 < redraws <= REDRAW_SHARE * (COUNT + redraws)
    assert max(p.meta["redraws"] for p in torque_set) < MAX_DRAWS


def test_a_state_not_drawn_again_is_the_lwr_sets_with_its_tasks(torque_set):
    lwr = make_set("lwr", COUNT, 0)
    kept = [(p, q) for p, q in zip(torque_set, lwr) if p.meta["redraws"] == 0]
    assert len(kept) >= COUNT - 10
    for p, q in kept:
        assert p.meta["q"] == q.meta["q"] and p.meta["qdot"] == q.meta["qdot"] and p.name == "lwr-torque" + q.name[3:]
        assert all(np.array_equal(s.J, t.J) and np.array_equal(s.xdd, t.xdd) for s, t in zip(p.tasks, q.tasks))


@pytest.mark.parametrize("method", ["sns", "sns-fast"])
def test_every_sns_command_meets_the_rows_through_the_inner_box(torque_set, method):
    for p in torque_set:
        sol = solve(p, method)
        assert sol.extras["box"] == "inner"
        assert _violation(p, sol.qdd) <= 1e-9, p.name


def test_the_set_file_round_trips_bit_for_bit_and_the_set_is_deterministic(tmp_path, torque_set):
    path = tmp_path / "lwr-torque.jsonl"
    small = make_set("lwr-torque", 40, 0)
    save_set(small, path)
    back = load_set(path)
    assert back.name == "lwr-torque" and back.generator == small.generator
    assert back.generator["generator"] == "lwr-torque" and back.generator["a_max_factor"] == 30.0
    for a, b in zip(back, small):
        assert a.to_dict() == b.to_dict()
        assert all(getattr(a, f).tobytes() == getattr(b, f).tobytes()
                   for f in ("lower", "upper", "G", "h", "inner_lower", "inner_upper"))
    params = dict(back.generator)
    kind, count, seed = params.pop("generator"), params.pop("count"), params.pop("seed")
    assert [p.to_dict() for p in make_set(kind, count, seed, **params)] == [p.to_dict() for p in small]
    assert [p.to_dict() for p in small] == [p.to_dict() for p in torque_set[:40]]
    assert [p.to_dict() for p in make_set("lwr-torque", 5, 1)] != [p.to_dict() for p in small[:5]]


def test_the_acceleration_factor_is_checked():
    with pytest.raises(ProblemError, match="lwr-torque set: a_max_factor must be positive"):
        make_set("lwr-torque", 2, 0, a_max_factor=0.0)
    with pytest.raises(ProblemError, match="unknown parameter 'a_max_factor'"):
        make_set("lwr", 2, 0, a_max_factor=2.0)


def test_problems_make_robot_with_the_exact_torque_box_on_panda(tmp_path):
    out = tmp_path / "panda.jsonl"
    assert main(["problems", "make", "robot", "--robot", "panda", "--count", "20", "--seed", "3", "--out", str(out),
                 "--param", "box=torque-exact"]) == 0
    problem_set = load_set(out)
    panda = load_robot("panda")
    assert problem_set.generator["box"] == "torque-exact"
    for p in problem_set:
        M = panda.mass_matrix(p.meta["q"])
        assert p.rows == 2 * panda.n and np.array_equal(p.G[:panda.n], M) and "redraws" in p.meta
        assert _violation(p, solve(p, "sns").qdd) <= 1e-9


URDF = """<robot name="no_effort">
  <link name="base"/><link name="a"><inertial><mass value="1"/><origin xyz="0 0 0.1"/>
  <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><origin xyz="0 0 0.1"/>
  <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 1 0"/>
  <limit lower="-2" upper="2" velocity="2" effort="0"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.3"/>
  <axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="2" effort="0"/></joint>
</robot>
"""


def test_a_robot_without_effort_limits_is_refused_naming_it(tmp_path, capsys):
    urdf = tmp_path / "no_effort.urdf"
    urdf.write_text(URDF)
    assert not np.isfinite(load_robot(str(urdf)).torque_limits).any()
    with pytest.raises(ProblemError, match="'torque-exact' needs a torque limit at every joint; joint 0 of the"):
        make_set("robot", 0, 0, robot=str(urdf), box="torque-exact")
    assert main(["problems", "make", "robot", "--robot", str(urdf), "--count", "2",
                 "--out", str(tmp_path / "x.jsonl"), "--param", "box=torque-exact"]) == 2
    assert "no_effort" in capsys.readouterr().err
