"""Methods of another package, found through the entry-point group ``sns_vs_qp.methods``: a
small installed package (a folder with its module and its ``dist-info`` on the path) whose
methods ``methods``, ``solve``, ``run`` and ``simulate`` see, in every process; and a run
where one of them crashes the process on some problems and another hangs on others, which
finishes with ``failed`` and ``timeout`` rows for exactly those calls and every other row."""

import os
import subprocess
import sys
import textwrap

import pandas as pd
import pytest

from sns_vs_qp.methods import registry
from sns_vs_qp.problem import save_problem
from sns_vs_qp.problem_sets import make_set

PLUGIN = '''
"""A plug-in of sns_vs_qp: three methods, SNS under another name, one that crashes the
process on the problems whose name ends in -1, one that hangs on those ending in -2
(a Python loop) and -3 (a sleep)."""
import ctypes
import time

from sns_vs_qp.methods import register, solve


@register("plugin-sns", aim="direction", keeps_box=True, accuracy=1e-9)
def plugin_sns(problem):
    solution = solve(problem, "sns")
    solution.method = "plugin-sns"
    return solution


@register("plugin-crash", aim="direction", keeps_box=True, accuracy=1e-9)
def plugin_crash(problem):
    if problem.name.endswith("-1"):
        ctypes.string_at(0)
    return plugin_sns(problem)


@register("plugin-hang", aim="direction", keeps_box=True, accuracy=1e-9)
def plugin_hang(problem):
    if problem.name.endswith("-2"):
        while True:
            pass
    if problem.name.endswith("-3"):
        time.sleep(1e9)
    return plugin_sns(problem)
'''

#: The runner's time limit of one call in the crash-and-hang run [s].
CALL_LIMIT = 3.0


@pytest.fixture(scope="module")
def plugin(tmp_path_factory):
    """The folder of the installed plug-in package ``myplugin``."""
    folder = tmp_path_factory.mktemp("site")
    (folder / "myplugin.py").write_text(PLUGIN)
    info = folder / "myplugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: myplugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[sns_vs_qp.methods]\nmyplugin = myplugin\n")
    return folder


def _cli(plugin, *args, code=None, timeout=600):
    """``python -m sns_vs_qp ARGS`` (or ``python -c CODE ARGS``) with the plug-in on the path."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(plugin), *(p for p in sys.path if p)])}
    command = [sys.executable, "-m", "sns_vs_qp", *args] if code is None else [sys.executable, "-c", code, *args]
    done = subprocess.run(command, capture_output=True, text=True, env=env, timeout=timeout)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_the_registry_loads_an_installed_plugin(plugin, monkeypatch):
    monkeypatch.syspath_prepend(str(plugin))
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    monkeypatch.setattr(registry, "_PLUGINS_LOADED", False)
    assert registry.method_names()[-3:] == ["plugin-sns", "plugin-crash", "plugin-hang"]
    assert registry.method_info("plugin-hang").aim == "direction"


@pytest.mark.slow
def test_a_plugin_method_is_listed_solved_and_simulated(plugin, tmp_path):
    listed = _cli(plugin, "methods").split()
    assert {"sns", "plugin-sns", "plugin-crash", "plugin-hang"} <= set(listed)
    save_problem(make_set("paper-4r")[0], tmp_path / "paper.json")
    table = _cli(plugin, "solve", str(tmp_path / "paper.json"), "--method", "plugin-sns", "--method", "sns")
    rows = {line.split()[0]: line.split()[1] for line in table.splitlines()[3:]}
    assert rows == {"plugin-sns": "optimal", "sns": "optimal"}
    summary = _cli(plugin, "simulate", "S4", "--method", "plugin-sns", "--max-time", "0.05")
    assert "controller plugin-sns" in summary and "steps: 50" in summary


#: The run of the CLI with the runner's time limit of one call lowered to CALL_LIMIT.
RUN = f"""
import sys
from sns_vs_qp.benchmark import runner
from sns_vs_qp.cli import main
runner.CALL_TIME_LIMIT = {CALL_LIMIT}
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.slow
def test_a_run_gives_a_crash_and_a_hang_their_rows_and_every_other_row(plugin, tmp_path):
    """Two joblib processes (the default), each solving its chunks in a worker of its own."""
    _cli(plugin, "run", "--sets", "paper-4r", "--sets", "random", "--count", "4", "--repeats", "1",
         "--no-closed-loop", "--no-sweep", "--no-progress", "--out", str(tmp_path), *textwrap.dedent("""
         --methods plugin-sns --methods plugin-crash --methods plugin-hang""").split(), code=RUN)
    frame = pd.read_parquet(tmp_path / "results.parquet")
    calls = frame.drop_duplicates(["set", "problem_id", "method"]).set_index(["set", "problem_id", "method"])
    assert len(calls) == 3 * 5  # three methods on paper-4r and four random problems
    lost = {("random", 1, "plugin-crash"): "failed", ("random", 2, "plugin-hang"): "timeout",
            ("random", 3, "plugin-hang"): "timeout"}
    for call, status in lost.items():
        assert calls.loc[call, "status"] == status
        assert calls.loc[call, "repeats"] == 0
    assert "died (SIGSEGV)" in calls.loc[("random", 1, "plugin-crash"), "error"]
    assert f"killed after {CALL_LIMIT:g} s" in calls.loc[("random", 2, "plugin-hang"), "error"]
    kept = calls.drop(list(lost))
    assert set(kept["status"]) <= {"optimal", "scaled", "infeasible"} and (kept["error"] == "").all()
    # every other call is SNS's answer, as plugin-sns gives it on the same problem
    sns = kept.xs("plugin-sns", level="method")
    for method in ("plugin-crash", "plugin-hang"):
        mine = kept.xs(method, level="method")
        assert (mine["qdd"].map(tuple) == sns.loc[mine.index, "qdd"].map(tuple)).all()
    assert (tmp_path / "report.html").exists()
