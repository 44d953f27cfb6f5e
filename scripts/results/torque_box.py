"""docs/results/torque-box.md: how often the paper's torque box breaks the torque limits
(scripts/torque_box_rate.py's function)."""

from __future__ import annotations

import numpy as np
from torque_box_rate import torque_box_numbers

from .common import Context, table

NAME, TITLE = "torque-box", "The paper's torque box against the torque limits"
#: The rows of the table: the box of torque_box_rate.BOXES and its words.
ROWS = {"paper": "the paper's box (sorted)",
        "paper ∩ (5)-(6)": "the paper's box with eqs. (5)-(6), as in the problems",
        "guaranteed": "guaranteed box (`torque-guaranteed`)",
        "kinematic": "the paper's Sect. VII box, 300 deg/s^2 with eqs. (5)-(6)"}
SEED = 0


def make(ctx: Context) -> None:
    count = ctx.count(10000, 500)
    t = torque_box_numbers(count, SEED)
    states = t["states"]
    rows = []
    for key, words in ROWS.items():
        ratios, broken = t["ratios"][key], t["broken"][key]
        rows.append([words, f"{broken:,} ({broken / states:.1%})",
                     f"{np.median(ratios):.2f}, {np.percentile(ratios, 95):.2f}, {np.max(ratios):.2f}"])
    joints = np.argsort(-t["worst_joint"], kind="stable")[:3]
    worst = ", then ".join(f"{j + 1} ({t['worst_joint'][j] / states:.0%})" for j in joints)
    width = t["width_ratio"]
    narrow = np.argsort(width, kind="stable")[:2] + 1
    ctx.write(NAME, TITLE, [
        "The box and why it matters: [robots.md](../robots.md), \"The torque-shaped boxes\". The measures: the "
        "docstring of `scripts/torque_box_rate.py`.",
        f"On the {states:,} states of the `lwr` set (seed {SEED}), the worst torque over each box's corners, "
        "`max_i |M qdd + n|_i / T_max,i`:\n\n"
        + table(["box", "states where some corner needs more than T_max", "worst torque / T_max: median, 95 %, max"],
                rows),
        "\n".join([
            f"- {t['uniform_broken']:.0%} of the commands drawn uniformly in the paper's box ask for more than T_max "
            f"at some joint; {t['sns_broken'] / states:.1%} of the commands that `sns` picks in the set's problems "
            f"with `box=torque-paper` do. The joint with the worst overload in the paper's box: {worst} of the "
            "states.",
            f"- In {t['swapped'] / states:.1%} of the states some component has A_min > A_max before sorting.",
            "- The guaranteed box (the largest box of the shape T_max,j / M_jj inscribed in the torque polytope, "
            f"centred at -M^{{-1}} n) is {width.min():.0%} to {width.max():.0%} as wide as the paper's box per joint "
            f"(median; joints {narrow[0]} and {narrow[1]} the narrowest).",
            "- The kinematic limit of the paper's simulations (300 deg/s^2) is far inside the torque limits: the LWR "
            f"never needs more than {np.max(t['ratios']['kinematic']):.0%} of its torque for it.",
        ]),
    ])
