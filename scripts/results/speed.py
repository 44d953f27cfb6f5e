"""docs/results/speed.md: ``bench``'s whole calls against the yardstick, what runs between two
calls, ``sns`` against ``sns-fast`` (scripts/time_sns.py), ``sns-fast`` against ``daqp-hier``
over n (scripts/time_sns_scaling.py), the vertex step compiled, a QP call's parts, the
humanoid set, and numba's compilation."""

from __future__ import annotations

import cProfile
import os
import pstats
import subprocess
import sys
import time
from collections.abc import Callable

import numpy as np
from time_sns import timed_set
from time_sns_scaling import scaling_row

from sns_vs_qp import solve
from sns_vs_qp.benchmark.bench import CALL_TARGETS, YARDSTICK, call_ratios, interleaved_times
from sns_vs_qp.benchmark.specs import MethodSpec
from sns_vs_qp.methods import method_options
from sns_vs_qp.problem import Problem
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.solution import NO_COMMAND

from .common import ROOT, Context, table, us

NAME, TITLE = "speed", "Speed: bench, the compiled SNS, the QP calls"
#: The LWR [3, 1] problems of ``bench`` (benchmark.bench.BENCH_SETS).
LWR = ("lwr", {"share_damping": 0.0})
FAST, DAQP = MethodSpec("sns-fast", "sns-fast"), MethodSpec("daqp-hier", "daqp-hier")
QUADPROG = MethodSpec("qp-cascade[quadprog]", "qp-cascade", {"backend": "quadprog"})
ROUNDS = 3
#: The backend of ``qp-cascade`` when none is given.
DEFAULT_BACKEND = method_options("qp-cascade")["backend"]


def _lwr(count: int):
    return make_set(LWR[0], count, 0, **LWR[1])


def _median_us(times) -> float:
    return float(np.median(times)) * 1e6


def whole_calls(count: int) -> str:
    ratios = call_ratios(count, ROUNDS)
    base = ratios.set_index("call").loc[YARDSTICK, "median_us"]
    own = interleaved_times(_lwr(count), [FAST, DAQP, QUADPROG], ROUNDS)
    rows = [[f"`{r['call']}`", f"{r['target']:g}" if r["call"] in CALL_TARGETS else "-",
             f"{r['ratio']:.2f}", us(r["median_us"]), r["met"]] for _, r in ratios.iterrows()]
    mine = ", ".join(f"`{label}` {_median_us(t) / base:.2f}" for label, t in own.items())
    return "\n".join([
        "## Whole calls against the yardstick (`python -m sns_vs_qp bench`)\n",
        f"{count} LWR [3, 1] problems (`make_set(\"lwr\", {count}, 0, share_damping=0.0)`), calls interleaved, "
        f"{ROUNDS} rounds (`benchmark.bench.call_ratios`):\n",
        table(["call", "target (x pinv)", "measured (x pinv)", "median [us]", "met"], rows),
        f"\nThe methods' own `solve_time` on the same problems (interleaved among themselves), as multiples of the "
        f"yardstick: {mine}.",
    ])


def _python_loop() -> None:
    total = 0
    for i in range(3000):
        total += i


_BIG = np.ones(2 * 1024 * 1024)  # 16 MB


def _fillers(problem: Problem) -> dict[str, Callable[[], object]]:
    return {"a pure-Python loop of 3,000 additions": _python_loop,
            "a sum over 16 MB (every data cache emptied)": _BIG.sum,
            "the numpy `sns`": lambda: solve(problem, "sns"),
            "`qp-cascade` on Clarabel": lambda: solve(problem, "qp-cascade", backend="clarabel")}


def between_calls(count: int) -> str:
    problems = _lwr(count)
    specs = [FAST, DAQP]
    for spec in specs:
        spec(problems[0])
    cases = {}
    alone = {s.label: [] for s in specs}
    for problem in problems:
        for spec in specs:
            alone[spec.label] += [spec(problem).solve_time for _ in range(ROUNDS)]
    cases[f"nothing (each method {ROUNDS} x on a problem, then the next problem)"] = alone
    cases["the other of the two (`benchmark.bench.interleaved_times`)"] = interleaved_times(problems, specs, ROUNDS)
    for label in _fillers(problems[0]):
        times = {s.label: [] for s in specs}
        for problem in problems:
            filler = _fillers(problem)[label]
            for _ in range(ROUNDS):
                for spec in specs:
                    filler()
                    times[spec.label].append(spec(problem).solve_time)
        cases[label] = times
    rows = [[case, us(_median_us(t["sns-fast"])), us(_median_us(t["daqp-hier"])),
             f"{np.median(t['sns-fast']) / np.median(t['daqp-hier']):.2f}"] for case, t in cases.items()]
    return "\n".join([
        "## LWR [3, 1]: `bench` against the sweep\n",
        "The ratio `sns-fast / daqp-hier` of their own solve times depends on what runs between two calls of a "
        "method (the sweep's ratio on these problems: [sweep.md](sweep.md), the row LWR [3, 1]). "
        f"{count} problems of `make_set(\"lwr\", {count}, 0, share_damping=0.0)`, own `solve_time`, medians, one "
        "process:\n",
        table(["between two calls of a method", "`sns-fast` [us]", "`daqp-hier` [us]", "ratio"], rows),
    ])


def sns_against_fast(random_count: int, lwr_count: int, repeat: int) -> str:
    rows = []
    for name, count, words in (("random", random_count, f"{random_count:,} random problems"),
                               ("lwr", lwr_count, f"{lwr_count:,} LWR [3, 1] (`--set lwr --count {lwr_count}`)")):
        _, medians = timed_set(name, count, 0, repeat)
        slow, fast = medians["sns"] * 1e6, medians["sns-fast"] * 1e6
        rows.append([words, f"{us(np.median(slow))} / {us(np.percentile(slow, 99))}",
                     f"{us(np.median(fast))} / {us(np.percentile(fast, 99))}",
                     f"{np.median(slow) / np.median(fast):.0f}"])
    return "\n".join([
        f"## `sns` against `sns-fast` (`scripts/time_sns.py`, {repeat} repeats, interleaved)\n",
        table(["set", "`sns` median / p99 [us]", "`sns-fast` median / p99 [us]", "ratio"], rows),
    ])


def over_n(ns: tuple[int, ...], count: int) -> str:
    rows = []
    for n in ns:
        r = scaling_row(n, count, 0, ROUNDS)
        rows.append([n, us(r["sns-fast"]), us(r["daqp-hier"]), f"{r['ratio']:.2f}", f"{r['passes']:.0f}"])
    return "\n".join([
        "## `sns-fast` against `daqp-hier` over n (`scripts/time_sns_scaling.py`)\n",
        f"{count} problems per n, own `solve_time`, A B A B, {ROUNDS} rounds, medians; the ratio is what compares "
        "(absolute times move with the load). [sweep.md](sweep.md) has the sweep's ratios.\n",
        table(["n", "`sns-fast` [us]", "`daqp-hier` [us]", "ratio", "`sns-fast` passes"], rows),
    ])


def vertex_step(counts: dict) -> str:
    specs = [MethodSpec("sns-optimal", "sns-optimal"), MethodSpec("sns-fast[optimal]", "sns-fast", {"optimal": True}),
             FAST]
    sets = {f"{counts['random']} `random`": make_set("random", counts["random"], 0),
            f"{counts['lwr']} `lwr`": make_set("lwr", counts["lwr"], 0),
            f"{counts['n28']} `sweep`, n = 28": make_set("sweep", counts["n28"], 0, n=28),
            f"{counts['n100']} `sweep`, n = 100": make_set("sweep", counts["n100"], 0, n=100)}
    rows = []
    for words, problems in sets.items():
        t = {label: _median_us(v) for label, v in interleaved_times(problems, specs, 2).items()}
        rows.append([words, us(t["sns-optimal"]), us(t["sns-fast[optimal]"]), us(t["sns-fast"]),
                     f"{t['sns-optimal'] / t['sns-fast[optimal]']:.0f}",
                     f"{t['sns-fast[optimal]'] / t['sns-fast']:.1f}"])
    return "\n".join([
        "## The vertex step compiled\n",
        "Own `solve_time`, medians, one process, the three methods in turn, 2 rounds:\n",
        table(["problems", "`sns-optimal` [us]", "`sns-fast`, `optimal=True` [us]", "`sns-fast` [us]",
               "numpy / compiled", "vertex step / plain"], rows),
    ])


def _calls_per_solve(problem: Problem, calls: int) -> tuple[float, float, float]:
    """Function calls per ``solve(problem, "qp-cascade", backend="daqp")`` (cProfile's counts):
    numpy's, the other Python functions', the other built-ins'."""
    profile = cProfile.Profile()
    profile.enable()
    for _ in range(calls):
        solve(problem, "qp-cascade", backend="daqp")
    profile.disable()
    numpy_calls = python = builtin = 0
    for (filename, _, function), (_, total, *_rest) in pstats.Stats(profile).stats.items():
        if "numpy" in filename or "numpy" in function:
            numpy_calls += total
        elif filename == "~":
            builtin += total
        else:
            python += total
    return numpy_calls / calls, python / calls, builtin / calls


def qp_call(count: int) -> str:
    problems = list(_lwr(count))
    rows = []
    for levels in (1, 2):
        stacks = [Problem(p.tasks[:levels], p.lower, p.upper, name=p.name) for p in problems]
        solve(stacks[0], "qp-cascade", backend="daqp")
        whole, own = [], []
        for p in stacks:
            start = time.perf_counter()
            sol = solve(p, "qp-cascade", backend="daqp")
            whole.append(time.perf_counter() - start)
            own.append(sol.solve_time)
        numpy_calls, python, builtin = _calls_per_solve(stacks[0], 20)
        rows.append([levels, us(_median_us(whole)), us(_median_us(own)), f"{numpy_calls:.0f}", f"{python:.0f}",
                     f"{builtin:.0f}"])
    return "\n".join([
        "## Where a QP call's time goes\n",
        f"`qp-cascade` on DAQP, {count} LWR problems with the levels [3] and [3, 1], medians of one call each; the "
        "calls per `solve()` counted by cProfile (numpy's: in numpy's files or numpy's built-ins):\n",
        table(["levels", "whole call [us]", "DAQP's own time [us]", "numpy calls", "other Python calls",
               "other built-in calls"], rows),
    ])


def humanoid(count: int) -> str:
    start = time.perf_counter()
    problems = list(make_set("humanoid", count, 0))
    made = time.perf_counter() - start
    specs = [FAST, DAQP, QUADPROG, MethodSpec(f"qp-cascade[{DEFAULT_BACKEND}]", "qp-cascade"), MethodSpec("sns", "sns")]
    times = {s.label: [] for s in specs}
    unanswered = {s.label: 0 for s in specs}
    for spec in specs:
        spec(problems[0])
    for problem in problems:
        for spec in specs:
            sol = spec(problem)
            times[spec.label].append(sol.solve_time)
            unanswered[spec.label] += sol.status in NO_COMMAND
    rows = [[f"`{label}`", us(_median_us(t)), f"{unanswered[label]} of {count}"] for label, t in times.items()]
    return "\n".join([
        "## The humanoid set\n",
        f"{count} problems of `humanoid` (Talos, 30 joints), one process: making them took {made:.1f} s. Own solve "
        f"time per problem (one call each, the methods in turn; `qp-cascade[{DEFAULT_BACKEND}]` is the cascade's "
        "default backend):\n",
        table(["method", "median [us]", "no command (failed, timeout, infeasible)"], rows),
    ])


#: A process that loads (or compiles) sns-fast's kernel and times it on LWR [3, 1] problems.
_COMPILE = """
import time, numpy as np
start = time.perf_counter()
from sns_vs_qp import solve
from sns_vs_qp.methods.sns.fast import load_kernel
from sns_vs_qp.problem_sets import make_set
imported = time.perf_counter()
load_kernel()
loaded = time.perf_counter()
problems = make_set("lwr", 200, 0, share_damping=0.0)
solve(problems[0], "sns-fast")
times = [solve(p, "sns-fast").solve_time for p in problems for _ in range(3)]
print(imported - start, loaded - imported, np.median(times) * 1e6)
"""


def compilation(scratch, quick: bool) -> str:
    cases = {"numba's cache of the checkout": {}}
    if not quick:
        cases["an empty cache (the kernel compiled)"] = {"NUMBA_CACHE_DIR": str(scratch / "numba-empty")}
        cases["an empty cache, `NUMBA_OPT=0`"] = {"NUMBA_CACHE_DIR": str(scratch / "numba-opt0"), "NUMBA_OPT": "0"}
    rows = []
    for words, extra in cases.items():
        env = {**os.environ, "PYTHONPATH": str(ROOT), **extra}
        out = subprocess.run([sys.executable, "-c", _COMPILE], cwd=ROOT, env=env, capture_output=True, text=True,
                             check=True).stdout.split()
        imported, loaded, median = map(float, out[-3:])
        rows.append([words, f"{imported:.1f}", f"{loaded:.1f}", us(median)])
    return "\n".join([
        "## numba's compilation\n",
        "A new process: importing the package, then `load_kernel()` (`sns-fast`'s kernel compiled, or loaded from "
        "numba's cache), then the kernel's own time on 200 LWR [3, 1] problems (3 calls each)"
        + (" (the empty caches are not measured at --quick)" if quick else "") + ":\n",
        table(["cache", "import [s]", "load_kernel() [s]", "`sns-fast` median [us]"], rows),
    ])


def make(ctx: Context) -> None:
    q = ctx.quick
    sections = [whole_calls(ctx.count(200, 20)), between_calls(ctx.count(200, 20)),
                sns_against_fast(ctx.count(1000, 40), ctx.count(300, 30), ctx.count(5, 2)),
                over_n((7, 14, 28) if q else (7, 14, 28, 56, 100), ctx.count(20, 4)),
                vertex_step({"random": ctx.count(500, 20), "lwr": ctx.count(300, 20), "n28": ctx.count(20, 4),
                             "n100": ctx.count(6, 1)}),
                qp_call(ctx.count(200, 20)), humanoid(ctx.count(400, 10)), compilation(ctx.scratch, q)]
    ctx.write(NAME, TITLE, [
        "The commands and functions named in each section, on this machine with its load of the day. The "
        "yardstick is the median of numpy's `pinv` of a 3 x 7 matrix ([speed.md](../speed.md)); absolute times "
        "move several-fold with the machine's load, ratios much less.",
        *sections,
    ])
