"""Command line: ``python -m sns_vs_qp run | sweep | report | bench | solve | simulate | methods | problems``.

Every error is one line on standard error (after argparse's usage line for a malformed
option) and exit status 2; ``--debug`` shows the traceback instead. Ctrl-C ends with one line
saying what was kept (for ``run``, the command that resumes) and exit status 130. Option
values are never changed silently: a count or a number of repeats or rounds is at least 1,
``--jobs`` follows joblib (-1: every core; 0 is an error), output folders must exist.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np

from .benchmark.environment import pinv_yardstick
from .benchmark.main_job import DEFAULT_SETS, FULL_COUNT, QUICK_COUNT, RunSettings, default_folder, main_run
from .benchmark.settings import DEFAULT_JOBS, TIMED_REPEATS, ExecutionSettings
from .benchmark.specs import method_spec
from .closed_loop.scenarios import PRESETS, SCENARIOS, SETTINGS, TABLE_I_COLUMNS, Settings, describe_differences, preset
from .closed_loop.simulation import TORQUE_BOXES, run_scenario
from .errors import MethodError, ProblemError, SnsVsQpError
from .jsonfile import as_path, check_output
from .methods import method_names, solve
from .metrics import bound_violation, task_errors
from .problem import load_problem
from .problem_sets import SET_NAMES, load_set, make_set, save_set
from .report.build import build_report
from .report.read import read_meta, read_results, run_paths
from .robots.catalogue import robot_names
from .robots.stacks import STACKS
from .timing import Stopwatch

#: Exit status of an error, and of an interrupted command (128 + SIGINT).
ERROR_STATUS, INTERRUPTED_STATUS = 2, 130


def _integer_at_least(minimum: int):
    """An argparse type: an integer >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
        return value

    return parse


_count, _natural = _integer_at_least(1), _integer_at_least(0)


def _jobs(text: str) -> int:
    """``--jobs`` as joblib reads it: n processes, -1 every core, -2 all but one, ...; not 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer (-1: every core), got {text!r}") from None
    if value == 0:
        raise argparse.ArgumentTypeError("0 runs nothing: give a number of processes, or -1 for every core")
    return value


def _method_label(text: str) -> str:
    """A ``--methods`` label (``benchmark.specs.method_spec``), checked as it is read."""
    try:
        method_spec(text)
    except MethodError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("methods: ")) from None
    return text


def _output_file(text: str, option: str) -> Path:
    """The file ``text`` an option writes, checked before any work: its folder exists, it is
    not a folder itself."""
    path = as_path(text, SnsVsQpError)
    check_output(path, f"{option} {text}", SnsVsQpError)
    return path


def _fmt(values: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.6g}" for v in values) + ")"


def cmd_solve(args: argparse.Namespace) -> int:
    """``solve``: each method on one problem (a problem file, or one of a set file), as a table."""
    if args.index is None:
        problem = load_problem(args.file)
    else:
        problem_set = load_set(args.file)
        if not 0 <= args.index < len(problem_set):
            raise ProblemError(f"{args.file}: --index {args.index} is outside the set's {len(problem_set)} problems")
        problem = problem_set[args.index]
    names = args.method or method_names()
    header = f"{problem.name or args.file}: n = {problem.n}, levels {list(problem.sizes)}"
    print(header)
    rows = []
    for name in names:
        sol = solve(problem, name)
        errors = task_errors(problem, sol.qdd)
        rows.append(
            [name, sol.status, _fmt(sol.qdd), _fmt(sol.scales), _fmt(errors),
             f"{bound_violation(problem, sol.qdd):.2g}", f"{sol.solve_time * 1e6:.0f}"]
        )
    titles = ["method", "status", "qdd", "scales", "task errors", "box viol.", "time [us]"]
    widths = [max(len(t), *(len(r[i]) for r in rows)) for i, t in enumerate(titles)]
    for line in [titles, ["-" * w for w in widths], *rows]:
        print("  ".join(cell.ljust(w) for cell, w in zip(line, widths)).rstrip())
    return 0


def _resume_command(args: argparse.Namespace, folder: Path) -> str:
    """The command that resumes the run (``run`` or ``sweep``) of ``args`` in ``folder``
    (quoted for the shell)."""
    words = ["python", "-m", "sns_vs_qp", args.command] + (["--quick"] if args.quick else [])
    for option in ("sets", "methods"):
        for value in getattr(args, option, None) or ():
            words += [f"--{option}", value]
    for option in ("count", "repeats", "dask"):
        if getattr(args, option, None) is not None:
            words += [f"--{option}", str(getattr(args, option))]
    if args.jobs != DEFAULT_JOBS:
        words += ["--jobs", str(args.jobs)]
    for flag in ("no_progress", "no_closed_loop", "no_sweep"):
        words += [f"--{flag.replace('_', '-')}"] if getattr(args, flag, False) else []
    return shlex.join([*words, "--resume", "--out", str(folder)])


def _run_and_report(args: argparse.Namespace, settings, run) -> None:
    """``run(settings)`` into ``settings.out`` (Ctrl-C names the command that resumes), then
    its report; prints where they are."""
    args.kept = (f"what was finished is kept in {settings.out}; resume with: "
                 f"{_resume_command(args, settings.out)}")
    folder = run(settings)
    report = build_report(folder)
    print(f"results: {folder / 'results.parquet'}")
    print(f"report:  {report}")


def cmd_run(args: argparse.Namespace) -> int:
    """``run``: the default benchmark (``benchmark.main_job.main_run``) and its report."""
    if args.resume and args.out is None:
        raise SnsVsQpError("run --resume: give the folder of the run to resume with --out")
    settings = RunSettings(
        out=Path(args.out) if args.out else default_folder(),
        quick=args.quick,
        sets=tuple(args.sets or DEFAULT_SETS),
        methods=tuple(args.methods) if args.methods else None,
        repeats=args.repeats,
        jobs=args.jobs,
        dask=args.dask,
        resume=args.resume,
        count=args.count,
        progress=not args.no_progress,
        closed_loop=False if args.no_closed_loop else None,
        sweep=not args.no_sweep,
    )
    with Stopwatch() as sw:
        _run_and_report(args, settings, main_run)
    print(f"took {sw.seconds:.1f} s (yardstick, numpy pinv of a 3 x 7: {pinv_yardstick() * 1e6:.0f} us)")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """``sweep``: the sweep (``benchmark.sweep.run_sweep``) and its report."""
    from .benchmark.sweep import run_sweep

    if args.resume and args.out is None:
        raise SnsVsQpError("sweep --resume: give the folder of the sweep to resume with --out")
    settings = ExecutionSettings(
        out=Path(args.out) if args.out else default_folder("sweep-"),
        quick=args.quick,
        methods=tuple(args.methods) if args.methods else None,
        repeats=args.repeats,
        jobs=args.jobs,
        dask=args.dask,
        resume=args.resume,
        progress=not args.no_progress,
    )
    with Stopwatch() as sw:
        _run_and_report(args, settings, run_sweep)
    print(f"took {sw.seconds:.1f} s")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """``report``: the HTML report of a run folder, rebuilt from that folder only."""
    results, folder = run_paths(args.folder)
    read_meta(folder)  # both checked before the report is drawn
    read_results(results)
    out = _output_file(args.out, "--out") if args.out else None
    args.kept = f"{out or folder / 'report.html'} was not written"
    print(f"report: {build_report(args.folder, out)}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """``bench``: the methods timed in one process, its tables (``benchmark.bench.run_bench``)."""
    from .benchmark.bench import run_bench

    with Stopwatch() as sw:
        for label, table in run_bench(args.count, args.rounds, args.seed).items():
            print(f"{label}: {args.count} problems x {args.rounds} rounds")
            print(table.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
            print()
    print(f"took {sw.seconds:.1f} s")
    return 0


def cmd_methods(args: argparse.Namespace) -> int:
    """``methods``: the registered methods, one a line."""
    for name in method_names():
        print(name)
    return 0


def _param(text: str) -> tuple[str, object]:
    """``KEY=VALUE`` of ``--param``; VALUE is read as JSON (number, list, ...) or else kept as text."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


def cmd_problems_make(args: argparse.Namespace) -> int:
    """``problems make``: a seeded problem set, saved as JSON Lines."""
    params = dict(args.param or [])
    for key in ("count", "seed", "robot", "stack"):
        if key in params:
            raise ProblemError(f"--param {key}=...: give the {key} with --{key}")
    params.update({key: getattr(args, key) for key in ("robot", "stack") if getattr(args, key) is not None})
    out = _output_file(args.out, "--out")
    args.kept = f"{out} was not written"
    with Stopwatch() as sw:
        problem_set = make_set(args.name, args.count, args.seed, **params)
    save_set(problem_set, out)
    print(f"{args.out}: set {problem_set.name!r}, {len(problem_set)} problems, made in {sw.seconds:.2f} s")
    return 0


def _counts(counter: Counter) -> str:
    """``key count, ...`` in the order of the keys."""
    return ", ".join(f"{key}: {count}" for key, count in sorted(counter.items()))


def cmd_problems_show(args: argparse.Namespace) -> int:
    """``problems show``: a set file's sizes, and its statuses with ``--method``."""
    problem_set = load_set(args.file)
    generator = dict(problem_set.generator)
    name = generator.pop("generator", problem_set.name)
    print(f"{args.file}: set {problem_set.name!r}, {len(problem_set)} problems")
    print(f"generator: {name}" + "".join(f", {k}={v}" for k, v in generator.items()))
    if not len(problem_set):
        return 0
    print(f"joints n: {_counts(Counter(p.n for p in problem_set))}")
    print(f"levels l: {_counts(Counter(p.levels for p in problem_set))}")
    print(f"level sizes m_k: {_counts(Counter(m for p in problem_set for m in p.sizes))}")
    kinds = Counter(p.meta.get("kind") for p in problem_set if "kind" in p.meta)
    if kinds:
        print(f"kinds: {_counts(kinds)}")
    widths = np.concatenate([p.upper - p.lower for p in problem_set])
    print(f"box width (upper - lower): min {widths.min():.3g}, median {np.median(widths):.3g}, max {widths.max():.3g}")
    statuses, levels = Counter(), Counter()
    for problem in problem_set:
        sol = solve(problem, args.method)
        statuses[sol.status] += 1
        for k, s in enumerate(sol.scales):
            levels[k, "1" if s == 1.0 else ("0" if s == 0.0 else "(0,1)")] += 1
    print(f"with {args.method}: {_counts(statuses)} (optimal = feasible: every level at scale 1)")
    for k in range(max(p.levels for p in problem_set)):
        print(f"  level {k + 1}: scale 1: {levels[k, '1']}, scale in (0, 1): {levels[k, '(0,1)']}, "
              f"not executed (scale 0): {levels[k, '0']}")
    return 0


def simulate_settings(args: argparse.Namespace) -> Settings:
    """The preset of ``simulate --preset``, with the fields the options give replaced."""
    given = {"max_time": args.max_time, "a_max_factor": args.a_max_factor, "epsilon": args.epsilon,
             "hexagon_shift": None if args.hexagon_shift is None else tuple(args.hexagon_shift)}
    return replace(preset(args.preset), **{key: value for key, value in given.items() if value is not None})


def _json_value(value):
    """A summary value as JSON: numpy scalars as Python numbers, NaN as null."""
    value = value.item() if isinstance(value, np.generic) else value
    return None if isinstance(value, float) and not np.isfinite(value) else value


def cmd_simulate(args: argparse.Namespace) -> int:
    """``simulate``: one closed-loop scenario, its summary (text or JSON) and trajectory file."""
    settings = simulate_settings(args)
    path = _output_file(args.trajectory, "--trajectory") if args.trajectory else None
    if path is not None:
        args.kept = f"{path} was not written"
    result = run_scenario(args.scenario, args.method, settings=settings, torque_box=args.torque_box,
                          **dict(args.option or []))
    if args.json:
        print(json.dumps({key: _json_value(value) for key, value in result.summary.items()}))
    else:
        _print_summary(result, settings)
    if path is not None:
        if path.suffix == ".parquet":
            result.trajectory.to_parquet(path)
        else:
            result.trajectory.to_csv(path, index=False)
        if not args.json:
            print(f"trajectory: {path}")
    return 0


def _print_summary(result, settings: Settings) -> None:
    spec = result.scenario
    print(f"{spec.name}: {spec.title}; controller {result.method} {result.options or ''}".rstrip())
    for key, value in result.summary.items():
        print(f"  {key}: {value:.6g}" if isinstance(value, float) else f"  {key}: {value}")
    print(f"  settings: {describe_differences(settings)} (the rest the paper's)")
    if spec.paper:
        print("  paper (Table I): " + ", ".join(f"{k} {v:g}" for k, v in zip(TABLE_I_COLUMNS, spec.paper)))


def _benchmark_options(what: str, quick: str, out: str, jobs: str, dask: str) -> argparse.ArgumentParser:
    """The options ``run`` and ``sweep`` share, as a parent parser; ``what`` is ``run`` or
    ``sweep``, the other arguments the help texts that differ between the two. ``run``'s
    ``--sets`` and ``--count`` are placed among them, where its help lists them."""
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument("--quick", action="store_true", help=quick)
    parent.add_argument("--out", help=out)
    if what == "run":
        parent.add_argument("--sets", action="append", choices=SET_NAMES,
                            help=f"set to run (repeatable); default: {', '.join(DEFAULT_SETS)}")
    parent.add_argument("--methods", action="append", type=_method_label, metavar="METHOD",
                        help="method label to run (repeatable): a name or name[arg,...], e.g. qp-cascade[daqp], "
                        "qp-weighted[osqp,1e4], sns-fast[optimal] (docs/benchmark.md); default: all")
    if what == "run":
        parent.add_argument("--count", type=_count,
                            help=f"problems per generated set (default {FULL_COUNT}, --quick {QUICK_COUNT})")
    parent.add_argument("--repeats", type=_count, help=f"timed calls per problem and method (default {TIMED_REPEATS})")
    parent.add_argument("--jobs", type=_jobs, default=DEFAULT_JOBS, help=jobs)
    parent.add_argument("--dask", metavar="ADDRESS", help=dask)
    parent.add_argument("--resume", action="store_true", help=f"go on with the interrupted {what} in --out")
    parent.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parent


def _add_problems(sub, debug: argparse.ArgumentParser) -> None:
    """The ``problems`` command and its ``make`` and ``show``."""
    p = sub.add_parser("problems", parents=[debug], help="make a problem set, or summarise a set file")
    problems = p.add_subparsers(dest="problems_command", required=True)
    p = problems.add_parser("make", parents=[debug], help="make a seeded problem set and save it as JSON Lines")
    p.add_argument("name", choices=SET_NAMES, help="set to make")
    p.add_argument("--count", type=_count, help="number of problems (default: the generator's)")
    p.add_argument("--seed", type=_natural, help="seed (default: the generator's, 0)")
    p.add_argument("--out", required=True, help="file to write (JSON Lines, format sns-vs-qp/set)")
    p.add_argument("--robot", help=f"set robot: {', '.join(robot_names())}, chain-N or a URDF path (default panda)")
    p.add_argument("--stack", choices=STACKS, metavar="STACK",
                   help="set robot: the task stack (default: the robot kind's; docs/robots.md): " + ", ".join(STACKS))
    p.add_argument("--param", action="append", type=_param, metavar="KEY=VALUE",
                   help="other generator parameter, e.g. box=torque-guaranteed (repeatable)")
    p.set_defaults(func=cmd_problems_make)
    p = problems.add_parser("show", parents=[debug],
                            help="summarise a set file: sizes, and how many are feasible/scaled/infeasible")
    p.add_argument("file", help="set file (JSON Lines, format sns-vs-qp/set)")
    p.add_argument("--method", default="sns", help="method that decides feasible/scaled/infeasible (default sns)")
    p.set_defaults(func=cmd_problems_show)


def _add_simulate(sub, debug: argparse.ArgumentParser) -> None:
    """The ``simulate`` command."""
    p = sub.add_parser("simulate", parents=[debug],
                       help="run a closed-loop scenario of Sect. VII-VIII and print its summary")
    p.add_argument("scenario", choices=list(SCENARIOS), help="S1, S2, S2-damp, S3, S4 (Sect. VII), E1, E2 (Sect. VIII)")
    p.add_argument("--method", choices=method_names(), help="controller (default: the paper's for the scenario)")
    p.add_argument("--option", action="append", type=_param, metavar="KEY=VALUE",
                   help="method option, e.g. backend=daqp (repeatable)")
    p.add_argument("--torque-box", choices=TORQUE_BOXES, help="torque-limited robot, this box for the method")
    p.add_argument("--preset", choices=list(PRESETS), default="paper",
                   help="the settings: paper (as stated, the default) or paper-calibrated (docs/closed_loop.md); "
                        "the options below replace its fields")
    p.add_argument("--max-time", type=float, help=f"stop the run at this time [s] (paper: {SETTINGS.max_time:g})")
    p.add_argument("--a-max-factor", type=float, metavar="F",
                   help="multiply the robot's acceleration limits by F (paper: 1)")
    p.add_argument("--hexagon-shift", type=float, nargs=2, metavar=("DY", "DZ"),
                   help="move the hexagon's centre by (0, DY, DZ) [m] (paper: 0 0)")
    p.add_argument("--epsilon", type=float, metavar="E", help=f"vertex tolerance [m] (paper: {SETTINGS.epsilon:g})")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object (NaN as null)")
    p.add_argument("--trajectory", help="write the trajectory to this file (.parquet, else CSV)")
    p.set_defaults(func=cmd_simulate)


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command (their options: docs/cli.md)."""
    parser = argparse.ArgumentParser(prog="python -m sns_vs_qp", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--debug", action="store_true", help="on an error, show the traceback")
    # --debug after the command too; SUPPRESS: not given there, it keeps the value given before
    debug = argparse.ArgumentParser(add_help=False)
    debug.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("solve", parents=[debug], help="solve one problem file with each method and print a table")
    p.add_argument("file", help="problem file (JSON, format sns-vs-qp/problem)")
    p.add_argument("--method", action="append", help="method name (repeatable); default: all")
    p.add_argument("--index", type=_natural, help="with a set file (JSON Lines): the problem's index in the set")
    p.set_defaults(func=cmd_solve)
    run = _benchmark_options(
        "run", quick=f"sets of {QUICK_COUNT} problems, no closed loop", out="output folder (default reports/<run-id>)",
        jobs=f"local processes (joblib: -1 every core, -2 all but one; default {DEFAULT_JOBS}, one per core); "
             "1: quieter timings",
        dask="run on the Dask scheduler at ADDRESS")
    p = sub.add_parser("run", parents=[debug, run],
                       help="the default benchmark: every method on every set, results and HTML report")
    p.add_argument("--no-closed-loop", action="store_true", help="leave out Table I and Figs. 1-4 (closed-loop runs)")
    p.add_argument("--no-sweep", action="store_true", help="leave out the quick sweep (sweep --quick into OUT/sweep)")
    p.set_defaults(func=cmd_run)
    sweep = _benchmark_options(
        "sweep", quick="n in 7, 14, 28, 8 problems a point, the slow methods on 3 (docs/sweep.md)",
        out="output folder (default reports/sweep-<run-id>)",
        jobs=f"local processes (joblib: -1 every core; default {DEFAULT_JOBS})",
        dask="run on the Dask scheduler at ADDRESS (README: a cluster)")
    p = sub.add_parser("sweep", parents=[debug, sweep],
                       help="the sweep: every method over n, levels, task sizes and box widths (docs/sweep.md)")
    p.set_defaults(func=cmd_sweep)
    p = sub.add_parser("bench", parents=[debug],
                       help="speed: methods timed in one process, ratios to the pinv yardstick and to sns-fast")
    p.add_argument("--count", type=_count, default=200, help="problems per set (default 200)")
    p.add_argument("--rounds", type=_count, default=3, help="rounds per problem and order of the calls (default 3)")
    p.add_argument("--seed", type=_natural, default=0, help="seed of the sets (default 0)")
    p.set_defaults(func=cmd_bench)
    p = sub.add_parser("report", parents=[debug], help="rebuild the HTML report of a run folder")
    p.add_argument("folder", help="the run folder (or its results.parquet); the report reads only that folder")
    p.add_argument("--out", help="HTML file to write (default: report.html beside the results)")
    p.set_defaults(func=cmd_report)
    p = sub.add_parser("methods", parents=[debug], help="list the registered methods")
    p.set_defaults(func=cmd_methods)
    _add_problems(sub, debug)
    _add_simulate(sub, debug)
    return parser


def _one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line."""
    return " ".join(line.strip() for line in str(exc).splitlines() if line.strip()) or type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); its exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv  # known before parsing: building the parser loads the plug-ins
    args = argparse.Namespace(kept="nothing was written")
    try:
        parser = build_parser()
        args = parser.parse_args(argv, namespace=args)
        return args.func(args)
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"interrupted: {args.kept}", file=sys.stderr)
        # an interrupt that passed an exec() (scipy's imports) ends CPython by SIGINT; this exec() clears that
        exec("None")
        return INTERRUPTED_STATUS
    except SnsVsQpError as exc:
        if debug:
            raise
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return ERROR_STATUS
    except Exception as exc:
        if debug:
            raise
        print(f"error: {type(exc).__name__}: {_one_line(exc)} (unexpected; --debug shows where)", file=sys.stderr)
        return ERROR_STATUS


if __name__ == "__main__":
    sys.exit(main())
