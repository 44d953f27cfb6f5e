"""How often, and by how much, the paper's torque-shaped box (Sect. IV-A) breaks the torque limits.

On the states ``(q, qdot)`` of the seeded ``lwr`` set, for each box, the worst torque over the
box's corners, ``max_i max_qdd |M qdd + n|_i / T_max,i`` (exact, through ``|M|`` row sums:
:func:`sns_vs_qp.robots.torque_box.worst_case_torque`). A box breaks the limits when that
ratio exceeds ``1 + TORQUE_RTOL``. For the paper's box, also the share of commands drawn
uniformly in the box that ask for too much torque. Boxes:

- ``paper``: the paper's ``[-M^{-1}(T_max + n), M^{-1}(T_max - n)]``, sorted;
- ``paper ∩ (5)-(6)``: the same intersected with the velocity and range bounds (the problem's box);
- ``guaranteed``: :func:`~sns_vs_qp.robots.torque_box.guaranteed_torque_box` (must never break);
- ``kinematic``: the paper's own Sect. VII setting, ``|qdd| <= 300 deg/s^2`` with eqs. (5)-(6).

And in use: the share of the commands ``sns`` picks in the set's problems (box ``torque-paper``)
that ask for more than ``T_max``.

Usage: ``python scripts/torque_box_rate.py [--count N] [--seed S]``.
"""

from __future__ import annotations

import argparse

import numpy as np

from sns_vs_qp import solve
from sns_vs_qp.problem_sets.lwr import lwr_set
from sns_vs_qp.robots import LWR4
from sns_vs_qp.robots.state import state_box
from sns_vs_qp.robots.torque_box import guaranteed_torque_box, paper_torque_box, worst_case_torque
from sns_vs_qp.tolerances import TORQUE_RTOL

#: The boxes compared, in the order printed (module docstring).
BOXES = ("paper", "paper ∩ (5)-(6)", "guaranteed", "kinematic")


def torque_box_numbers(count: int = 10000, seed: int = 0, samples: int = 100) -> dict:
    """The measures of the module docstring on ``count`` states of the ``lwr`` set (seed
    ``seed``), ``samples`` uniform commands per state in the paper's box. Keys: ``states``;
    ``ratios`` (per box of :data:`BOXES`, the worst ``|tau_i| / T_max,i`` of each state);
    ``broken`` (per box, the states above ``1 + TORQUE_RTOL``); ``swapped`` (states with some
    ``A_min,j > A_max,j`` before sorting); ``uniform_broken`` (share of the uniform commands
    that break the limits); ``sns_broken`` (states whose ``sns`` command breaks them);
    ``worst_joint`` (per joint, the states where it has the worst overload in the paper's
    box); ``width_ratio`` (per joint, the median width of the guaranteed box over the paper's)."""
    robot = LWR4()
    T_max = robot.torque_limits
    problems = lwr_set(count=count, seed=seed, box="torque-paper")
    ratios: dict[str, list] = {name: [] for name in BOXES}
    swapped, shrink, worst_joint, inside_broken, sns_broken = 0, [], np.zeros(robot.n, dtype=int), 0, 0
    rng = np.random.default_rng(seed)
    for problem in problems:
        q, qdot = np.array(problem.meta["q"]), np.array(problem.meta["qdot"])
        M, n = robot.mass_matrix(q), robot.nonlinear_effects(q, qdot)
        boxes = dict(zip(BOXES, (paper_torque_box(M, n, T_max), (problem.lower, problem.upper),
                                 guaranteed_torque_box(M, n, T_max), state_box(robot, q, qdot, "kinematic"))))
        for name, (lo, hi) in boxes.items():
            ratios[name].append(np.max(worst_case_torque(M, n, lo, hi) / T_max))
        worst_joint[np.argmax(worst_case_torque(M, n, *boxes["paper"]) / T_max)] += 1
        swapped += bool(np.any(np.linalg.solve(M, T_max) < 0))  # some A_min,j > A_max,j before sorting
        (p_lo, p_hi), (g_lo, g_hi) = boxes["paper"], boxes["guaranteed"]
        shrink.append((g_hi - g_lo) / (p_hi - p_lo))
        qdd = rng.uniform(p_lo, p_hi, (samples, robot.n))
        inside_broken += int(np.sum(np.any(np.abs(qdd @ M + n) > T_max * (1.0 + TORQUE_RTOL), axis=1)))
        sns_broken += bool(np.any(np.abs(M @ solve(problem, "sns").qdd + n) > T_max * (1.0 + TORQUE_RTOL)))
    arrays = {name: np.array(values) for name, values in ratios.items()}
    return {"states": len(problems), "ratios": arrays,
            "broken": {name: int(np.sum(v > 1.0 + TORQUE_RTOL)) for name, v in arrays.items()},
            "swapped": swapped, "uniform_broken": inside_broken / (samples * len(problems)),
            "sns_broken": sns_broken, "worst_joint": worst_joint, "width_ratio": np.median(np.array(shrink), axis=0)}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=10000, help="number of states (default 10000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the lwr set (default 0)")
    parser.add_argument("--samples", type=int, default=100, help="uniform commands per state in the paper box")
    args = parser.parse_args(argv)

    numbers = torque_box_numbers(args.count, args.seed, args.samples)
    count = numbers["states"]
    print(f"{count} states of the lwr set, seed {args.seed} (python scripts/torque_box_rate.py "
          f"--count {args.count} --seed {args.seed})")
    print(f"{'box':<18} {'breaks':>14} {'median':>8} {'p95':>8} {'max':>8}   (worst |tau_i| / T_max,i over the box)")
    for name, values in numbers["ratios"].items():
        broken = numbers["broken"][name]
        print(f"{name:<18} {broken:>6} ({100 * broken / len(values):5.1f} %) {np.median(values):8.3f} "
              f"{np.percentile(values, 95):8.3f} {np.max(values):8.3f}")
    swapped, sns_broken = numbers["swapped"], numbers["sns_broken"]
    print(f"paper box with some A_min,j > A_max,j before sorting: {swapped} ({100 * swapped / count:.1f} %)")
    print(f"commands drawn uniformly in the paper box that break the torque limits: "
          f"{100 * numbers['uniform_broken']:.1f} %")
    print(f"sns commands in the set's problems (box torque-paper) that break the torque limits: "
          f"{sns_broken} ({100 * sns_broken / count:.1f} %)")
    counts = ", ".join(f"{j + 1}: {c}" for j, c in enumerate(numbers["worst_joint"]))
    print(f"joint with the worst overload in the paper box: {counts}")
    print("guaranteed box width / paper box width, median per joint:",
          " ".join(f"{v:.3f}" for v in numbers["width_ratio"]))


if __name__ == "__main__":
    main()
