"""Problem sets: seeded, saved with their generator, loaded back bit for bit; the lwr set's contents."""

import json

import numpy as np
import pytest

from sns_vs_qp import ProblemError, solve
from sns_vs_qp.cli import main
from sns_vs_qp.problem_sets import load_set, make_set, save_set
from sns_vs_qp.robots import LWR4
from sns_vs_qp.robots.state import state_box
from sns_vs_qp.robots.torque_box import worst_case_torque
from sns_vs_qp.tolerances import TORQUE_RTOL

ROBOT = LWR4()


def same_bits(a, b):
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_same_sets(a, b):
    assert a.name == b.name and a.generator == b.generator and len(a) == len(b)
    for p, r in zip(a, b):
        assert p.name == r.name and p.meta == r.meta and p.sizes == r.sizes
        assert same_bits(p.lower, r.lower) and same_bits(p.upper, r.upper)
        for t, u in zip(p.tasks, r.tasks):
            assert t.name == u.name
            assert same_bits(t.J, u.J) and same_bits(t.xdd, u.xdd) and same_bits(t.drift, u.drift)


SETS = [("random", {"count": 60, "seed": 4}), ("lwr", {"count": 60, "seed": 4}),
        ("lwr", {"count": 20, "seed": 5, "box": "torque-paper"}), ("paper-4r", {})]


@pytest.mark.parametrize(("name", "params"), SETS)
def test_sets_round_trip_bit_for_bit(name, params, tmp_path):
    made = make_set(name, **params)
    save_set(made, tmp_path / "set.jsonl")
    assert_same_sets(load_set(tmp_path / "set.jsonl"), made)


@pytest.mark.parametrize(("name", "params"), SETS[:3])
def test_same_seed_same_set_and_the_header_rebuilds_it(name, params, tmp_path):
    made = make_set(name, **params)
    assert_same_sets(make_set(name, **params), made)
    save_set(made, tmp_path / "set.jsonl")
    header = json.loads((tmp_path / "set.jsonl").read_text().splitlines()[0])
    generator = dict(header["generator"])
    assert generator.pop("generator") == name
    assert_same_sets(make_set(name, **generator), made)
    other = make_set(name, **{**params, "seed": params["seed"] + 1})
    assert not np.array_equal(other[0].tasks[0].J, made[0].tasks[0].J)


def test_lwr_states_are_inside_the_limits_and_near_limit_states_are_included():
    problem_set = make_set("lwr", count=200, seed=6)
    lim = ROBOT.limits
    kinds = {p.meta["kind"] for p in problem_set}
    assert kinds == {"plain", "near-limit", "fast"}
    at_limit = 0
    for p in problem_set:
        q, qdot = np.array(p.meta["q"]), np.array(p.meta["qdot"])
        assert np.all(lim.q_min <= q) and np.all(q <= lim.q_max) and np.all(np.abs(qdot) <= lim.v_max)
        at_limit += np.any((q == lim.q_min) | (q == lim.q_max))
        assert p.sizes in ((3, 1), (3, 1, 7))
        assert [t.name for t in p.tasks][:2] == ["ee", "elbow-y"]
    assert at_limit > 0


def test_lwr_set_has_feasible_and_scaled_problems():
    statuses = {solve(p, "sns").status for p in make_set("lwr", count=60, seed=7)}
    assert {"optimal", "scaled"} <= statuses


def test_lwr_set_with_the_guaranteed_torque_box_respects_the_torque_limits():
    for p in make_set("lwr", count=50, seed=8, box="torque-guaranteed"):
        q, qdot = np.array(p.meta["q"]), np.array(p.meta["qdot"])
        lower, upper = state_box(ROBOT, q, qdot, "torque-guaranteed")
        assert np.array_equal(p.lower, lower) and np.array_equal(p.upper, upper)
        worst = worst_case_torque(ROBOT.mass_matrix(q), ROBOT.nonlinear_effects(q, qdot), p.lower, p.upper)
        assert np.all(worst <= ROBOT.torque_limits * (1 + TORQUE_RTOL))


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: make_set("lwr4"), "unknown set 'lwr4'"),
        (lambda: make_set("lwr", count=2, boxes="x"), "unknown parameter 'boxes'"),
        (lambda: make_set("lwr", count=2, speed="fast"), "parameter 'speed' = 'fast' should be a float"),
        (lambda: make_set("lwr", count=2, box="torque"), "box must be one of"),
        (lambda: make_set("lwr", count=-1), "count must be >= 0, got -1"),
        (lambda: make_set("paper-4r", count=3), "takes no count"),
    ],
)
def test_set_errors_name_the_parameter(call, message):
    with pytest.raises(ProblemError, match=message):
        call()


def test_cli_problems_make_writes_the_set_and_show_solves_it(tmp_path, capsys):
    out = tmp_path / "lwr.jsonl"
    assert main(["problems", "make", "lwr", "--count", "8", "--seed", "2", "--out", str(out),
                 "--param", "box=torque-guaranteed"]) == 0
    assert load_set(out).generator["box"] == "torque-guaranteed"
    assert main(["problems", "show", str(out)]) == 0
    text = capsys.readouterr().out
    assert "set 'lwr', 8 problems" in text and "with sns:" in text and "level 2:" in text
    assert main(["problems", "make", "random", "--count", "3", "--out", str(out), "--param", "count=4"]) == 2
    assert "give the count with --count" in capsys.readouterr().err
