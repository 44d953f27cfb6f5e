"""Write the problem files of ``problems/`` (docs: *The problem files*), the files a user opens,
edits and runs: the example of Sect. III, and a few problems of each set the package makes.

``python scripts/make_problem_files.py`` rewrites them from the package's generators; the tests
hold every file to what the package makes from the parameters in its first line.
"""

from pathlib import Path

from sns_vs_qp import save_problem
from sns_vs_qp.problem_sets import make_set, paper_4r_problem, save_set

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"

#: The set files: the file's name, the set, its count and seed, and the generator's other parameters.
SET_FILES = (
    ("random", "random", 5, 1, {}),
    ("lwr", "lwr", 5, 1, {}),
    ("lwr-torque", "lwr-torque", 3, 1, {}),
    ("hard", "hard", 5, 1, {}),
    ("sweep-n28", "sweep", 3, 1, {"n": 28}),
    ("robot-panda", "robot", 3, 1, {"robot": "panda"}),
    ("humanoid", "humanoid", 2, 1, {}),
)


def main() -> None:
    PROBLEMS.mkdir(exist_ok=True)
    save_problem(paper_4r_problem(), PROBLEMS / "paper-4r.json")
    for file_name, set_name, count, seed, params in SET_FILES:
        save_set(make_set(set_name, count, seed, **params), PROBLEMS / f"{file_name}.jsonl")
    print(f"wrote {1 + len(SET_FILES)} files to {PROBLEMS}")


if __name__ == "__main__":
    main()
