"""A method's ``solve_time`` is its own work from the first call on: what its first call would
load (a backend, LAPACK's module, the compiled kernel) is its ``prepare``, which ``solve`` runs
once per process before that call (docs/methods.md, *A method of your own (plug-in)*); the
``solve`` command prints those times."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import PAPER_4R_FILE

from sns_vs_qp import method_names, warm_up

ROOT = Path(__file__).resolve().parents[2]
#: A first call may take this many times the second: its code and data are not yet in the
#: processor's caches, its branches not yet predicted, its library symbols not yet bound; that
#: makes a first call a few times slower, never the hundreds of times an import costs.
FACTOR = 5.0
#: Seconds a first call may take on top: the scheduler may preempt the process during the call
#: on a machine shared with other jobs, for some milliseconds; an import of a package (scipy,
#: qpsolvers, pink, numba's kernel from its cache) takes tens of milliseconds at least.
ALLOWANCE = 0.02

#: In a fresh interpreter, for the methods named on its command line (default all): ``solve``
#: of the paper's 4R file (each method's first call in the process), then one more call of
#: each; the two times per method as JSON.
SCRIPT = f"""
import contextlib, io, json, sys
from sns_vs_qp import load_problem, method_names, solve
from sns_vs_qp.cli import main

names = sys.argv[1:] or method_names()
printed = io.StringIO()
with contextlib.redirect_stdout(printed):
    assert main(["solve", {str(PAPER_4R_FILE)!r}, *(word for name in names for word in ("--method", name))]) == 0
first = {{cells[0]: float(cells[-1]) * 1e-6 for cells in map(str.split, printed.getvalue().splitlines())
         if cells and cells[0] in names}}
problem = load_problem({str(PAPER_4R_FILE)!r})
print(json.dumps({{name: [first.get(name), solve(problem, name).solve_time] for name in names}}))
"""


def _slow_first_calls(*methods: str) -> dict[str, list]:
    """The first and second ``solve_time`` of each of ``methods`` (default every registered
    one) in one fresh process, of those whose first exceeds ``FACTOR`` times the second plus
    ``ALLOWANCE``."""
    warm_up("sns-fast")  # numba's cache filled (compiled once when empty), which the process loads
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, "-c", SCRIPT, *methods], capture_output=True, text=True, env=env,
                          timeout=300, check=True)
    times = json.loads(done.stdout.splitlines()[-1])
    assert set(times) == set(methods or method_names())
    return {name: [first, second] for name, (first, second) in times.items()
            if first is None or first > FACTOR * second + ALLOWANCE}


def test_the_first_call_of_every_method_costs_what_the_second_does():
    """The ``solve`` command's time of each registered method, its first call in a fresh
    process, is at most ``FACTOR`` times the second call's plus ``ALLOWANCE``; the methods
    run one after the other in the process."""
    assert _slow_first_calls() == {}


@pytest.mark.slow
@pytest.mark.parametrize("method", method_names())
def test_the_first_call_of_a_method_alone_costs_what_the_second_does(method):
    """The same, each method alone in its process: what a method before it would have loaded
    does not hide what it loads."""
    assert _slow_first_calls(method) == {}
