"""The benchmark runner: problem sets x methods (x backends) -> one tidy pandas DataFrame.

Each problem is solved by each method once for the results and timed over up to ``repeats``
calls (:func:`timed_solve`); the exact QP cascade (:data:`~.specs.REFERENCE`) is solved once per
problem and every method is compared with it. For the priority metric each method also
solves the stack cut after each level (untimed), unless it reports its command after each
level (``Solution.level_qdd``: ``qp-cascade``, ``qp-lexls``, the SNS family, ``tp-clip``
and ``tp-scaled``). Rows, one per (set, problem, method, level), are :data:`COLUMNS`.

A chunk of problems runs in a worker process (:func:`isolated_chunk`), each call within
:data:`~sns_vs_qp.tolerances.CALL_TIME_LIMIT`; its rows go to the run folder
(:class:`~sns_vs_qp.benchmark.store.RunFolder`, ``parts/<set>-<first>-<last>.parquet``) as
soon as it is done, so that ``resume=True`` goes on from there. A method that raises, crashes
or hangs costs only its own rows; a method given a ``subset`` solves only the first problems of
each set (docs/benchmark.md).
"""

from __future__ import annotations

import json
import statistics
import threading
import time
import traceback
import warnings
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..honesty import check
from ..methods import method_info, method_names, warm_up
from ..methods.qp.backends import installed_backends
from ..methods.qp.cascade import comparable_levels
from ..methods.registry import MethodInfo
from ..metrics import (
    agrees,
    bound_violation,
    direction_error,
    lexicographic_gap,
    priority_kept,
    scaled_residual,
    task_error,
    two_sided_row_use,
)
from ..problem import Problem
from ..problem_sets import ProblemSet
from ..solution import Solution, Status
from ..tolerances import CALL_TIME_LIMIT, REPEAT_BUDGET
from .environment import host_name, pinv_yardstick, versions
from .executors import Executor, sequential
from .isolation import Isolation, WorkerLost
from .specs import INNER_REFERENCE_LABEL, REFERENCE, MethodSpec
from .store import RunFolder, contiguous_chunks

#: The columns of the results, and what each holds.
COLUMNS = {
    "set": "problem set name (paper-4r, random, lwr, hard, lwr-torque)",
    "problem_id": "index of the problem in its set",
    "problem": "problem name",
    "n": "number of joints",
    "levels": "number of priority levels l",
    "method": "method label: registered name, with the backend in brackets when it has one",
    "status": "Solution.status; 'failed' when the method raised or its worker process died during the call, "
    "'timeout' when the call overran the runner's CALL_TIME_LIMIT (see 'error')",
    "error": "why the call failed: the exception's message, or how the worker process was lost; else ''",
    "level": "priority level k (0 = highest)",
    "m": "task dimension m_k",
    "scale": "task scaling factor s_k of the method",
    "reference_scale": "s_k of the reference (exact QP cascade)",
    "scale_gap": "scale - reference_scale at this level",
    "compared": "the level is held against the reference (cascade.comparable_levels): lex_gap and agree read it",
    "lex_gap": "lexicographic scale gap of the problem: the gap at the first compared level (down to the first "
    "configuration-space level under a task level) whose scale differs from the reference's (0 if none, NaN "
    "when not comparable: failed, timed out or clipped)",
    "lex_level": "level that decides lex_gap (-1 if none)",
    "task_error": "|J_k qdd + drift_k - xdd_k| on the applied command",
    "xdd_norm": "|xdd_k|, the size the task accuracies are relative to",
    "reference_task_error": "task_error of the reference (NaN, and reference_scale 0, when the reference's "
    "call was lost with its worker process)",
    "scaled_residual": "|J_k qdd + drift_k - s_k xdd_k|",
    "direction_error": "angle [rad] between achieved and desired task acceleration",
    "priority_kept": "the levels below k did not worsen level k's task error (same method, stack cut after k)",
    "agree": "every compared level's scale and task error equal the reference's (AGREE_TOL)",
    "agree_rows": "agree held against the reference on the problem itself, rows included (what the user gets): "
    "agree for a method that solved the problem's box, else against the reference on the rows",
    "honest": "the level achieves what the method reports (honesty.check with the method's declared promises: "
    "docs/honesty.md)",
    "honesty_clause": "the clause that failed ('' when honest): box, rows, scale, direction, optimal or first level",
    "honesty_value": "what the failed clause measured (NaN when honest)",
    "honesty_bound": "what it had to stay within (NaN when honest)",
    "box_violation": "max(0, lower - qdd, qdd - upper), infinity norm, of the problem, and its rows' largest "
    "(G_i qdd - h_i) / (1 + |h_i|) (metrics.bound_violation)",
    "row_use": "how far the command goes into rows that come in pairs (metrics.two_sided_row_use: on "
    "lwr-torque max |tau| / T_max); NaN without them",
    "box": "the box the method solved: 'box', or 'inner' for a method that takes only a box on a problem with "
    "rows (solve gives it the inner box)",
    "solve_time": "median over the timed calls of the method's own solve time, Solution.solve_time [s]",
    "call_time": "median over the timed calls of the wall time of the whole solve() call [s] (the method's "
    "own time plus the problem's conversion, checks and answer)",
    "build_time": "median over the timed calls of the time to build the method's matrices [s] (NaN when the "
    "method has none)",
    "iterations": "method iterations (NaN when the method does not count them)",
    "repeats": "number of timed calls (fewer than asked when a call failed or timed out, or the whole calls "
    "took REPEAT_BUDGET; 0 for a call lost with its worker)",
    "host": "the machine that solved the problem (socket.gethostname)",
    "yardstick_time": "that machine's pinv yardstick [s] (environment.pinv_yardstick), measured once per executor "
    "process: times divided by it compare across the machines of a cluster",
    "qdd": "the applied command (list of n floats)",
}

def _truncated(problem: Problem, levels: int) -> Problem:
    return Problem(tasks=problem.tasks[:levels], lower=problem.lower, upper=problem.upper, name=problem.name,
                   G=problem.G, h=problem.h, inner_lower=problem.inner_lower, inner_upper=problem.inner_upper)


def _failed(problem: Problem, label: str, error: str, status: Status = Status.FAILED) -> Solution:
    """The answer recorded for a call that gave none."""
    return Solution(qdd=np.full(problem.n, np.nan), scales=np.zeros(problem.levels), status=status, method=label,
                    solve_time=np.nan, extras={"error": error})


def _run(spec: MethodSpec, problem: Problem) -> Solution:
    try:
        return spec(problem)
    except Exception as exc:  # a failing method is a status in its row, never the end of the run
        return _failed(problem, spec.label, "".join(traceback.format_exception_only(exc)).strip())


def _timed_run(spec: MethodSpec, problem: Problem) -> tuple[Solution, float]:
    """One call and its wall time [s]."""
    start = time.perf_counter_ns()
    solution = _run(spec, problem)
    return solution, (time.perf_counter_ns() - start) * 1e-9


@dataclass
class Measured:
    """One call of the runner: a method's answer on a problem, its medians over the timed
    calls (:func:`timed_solve`) and the commands of the cut stacks (the priority metric)."""

    solution: Solution
    solve_time: float
    call_time: float
    build_time: float
    repeats: int
    cut: np.ndarray


def timed_solve(spec: MethodSpec, problem: Problem, repeats: int) -> Measured:
    """Solve once for the result, ``repeats`` calls in all, each a whole ``solve()`` call
    in this process. A call that failed or timed out is not repeated, nor one once the
    whole calls so far took :data:`~sns_vs_qp.tolerances.REPEAT_BUDGET` (a call that slow is
    timed well enough by fewer calls). ``cut`` is left empty here (:func:`measure`)."""
    solution, call_time = _timed_run(spec, problem)
    times, call_times = [solution.solve_time], [call_time]
    builds = [solution.extras.get("build_time", np.nan)]
    if solution.has_command:
        while len(times) < repeats and sum(call_times) < REPEAT_BUDGET:
            again, call_time = _timed_run(spec, problem)
            times.append(again.solve_time)
            call_times.append(call_time)
            builds.append(again.extras.get("build_time", np.nan))
    return Measured(solution, statistics.median(times), statistics.median(call_times), statistics.median(builds),
                    len(times), np.empty((0, problem.n)))


def measure(spec: MethodSpec, problem: Problem, repeats: int) -> Measured:
    """:func:`timed_solve`, and the command of the stack cut after each level but the last:
    the method's own ``Solution.level_qdd`` where it reports it, else solved again (untimed)."""
    measured = timed_solve(spec, problem, repeats)
    cut = measured.solution.level_qdd
    if cut is None:
        cut = [_run(spec, _truncated(problem, k + 1)).qdd for k in range(problem.levels - 1)]
    measured.cut = np.asarray(cut, dtype=float).reshape(-1, problem.n)[: problem.levels - 1]
    return measured


def lost_call(problem: Problem, label: str, status: Status, error: str) -> Measured:
    """What is recorded for a call lost with its worker: ``status`` and ``error``, no answer."""
    return Measured(_failed(problem, label, error, status), np.nan, np.nan, np.nan, 0,
                    np.full((problem.levels - 1, problem.n), np.nan))


def comparable_with_reference(solution: Solution, reference: Solution) -> bool:
    """Whether a method's scales can be held against the reference's.

    Not when either failed or timed out, nor for a clipped command (``tp-clip``: its
    scales are the nominal 1 of eqs. 2-3, not what the clipped command achieves). Levels
    are compared from the top down to the first configuration-space level under a task
    level (``cascade.comparable_levels``): SNS executes only the projection of such a
    level (Algorithm 4), the cascade asks ``qdd = s xdd`` of all n rows.
    """
    return solution.has_command and solution.status != Status.CLIPPED and reference.has_command


def held_against(solution: Solution, errors: list[float], reference: Solution, reference_errors: list[float],
                 compared: np.ndarray, sizes: list[float]) -> tuple[float, int, bool]:
    """``(lex_gap, lex_level, agree)`` of a method's answer (its task ``errors``) against a
    reference's, on the ``compared`` levels: ``(NaN, -1, False)`` when they are not comparable
    (:func:`comparable_with_reference`)."""
    if not comparable_with_reference(solution, reference):
        return np.nan, -1, False
    lex_gap, lex_level = lexicographic_gap(solution.scales[compared], reference.scales[compared])
    lex_level = int(compared[lex_level]) if lex_level >= 0 else -1
    agree = lex_level < 0 and all(agrees(errors[k], reference_errors[k], sizes[k]) for k in compared)
    return lex_gap, lex_level, agree


def problem_rows(set_name: str, problem_id: int, problem: Problem, reference: Solution,
                 measured: dict[str, Measured], promises: dict[str, MethodInfo],
                 inner_reference: Solution | None = None) -> list[dict]:
    """The tidy rows of :data:`COLUMNS` of one problem: each method's call (by label)
    held against the reference's answer on the problem it solved (``inner_reference``, the
    reference on the inner box, for a method that solved it) and, for ``agree_rows``, on the
    problem itself, and checked against what the method promises (``promises``, by label:
    honesty.check)."""
    sizes = [np.linalg.norm(t.xdd) + np.linalg.norm(t.drift) for t in problem.tasks]
    references = {False: reference, True: inner_reference if inner_reference is not None else reference}
    against = {inner: ([task_error(t, ref.qdd) for t in problem.tasks], np.arange(comparable_levels(problem, ref)))
               for inner, ref in references.items()}
    rows = []
    for label, call in measured.items():
        sol = call.solution
        inner = sol.extras.get("box") == "inner"
        reference, (ref_errors, compared) = references[inner], against[inner]
        errors = [task_error(t, sol.qdd) for t in problem.tasks]
        # error of level k when the stack ends at k (the last level: the full stack itself)
        alone = [task_error(problem.tasks[k], call.cut[k]) for k in range(problem.levels - 1)] + errors[-1:]
        info = promises[label]
        solved = problem.inner_problem() if inner else problem  # what it promises on
        verdicts = check(solved, sol, info.aim, info.keeps_box, info.accuracy, call.cut,
                         ref_errors[0] if np.isfinite(ref_errors[0]) else None)
        lex_gap, lex_level, agree = held_against(sol, errors, reference, ref_errors, compared, sizes)
        agree_rows = held_against(sol, errors, references[False], *against[False], sizes)[2] if inner else agree
        common = {
            "set": set_name,
            "problem_id": problem_id,
            "problem": problem.name,
            "n": problem.n,
            "levels": problem.levels,
            "method": label,
            "status": sol.status,
            "error": sol.extras.get("error", ""),
            "lex_gap": lex_gap,
            "lex_level": lex_level,
            "agree": agree,
            "agree_rows": agree_rows,
            "box_violation": bound_violation(problem, sol.qdd) if sol.status != Status.FAILED else np.nan,
            "row_use": two_sided_row_use(problem, sol.qdd),
            "box": sol.extras.get("box", "box"),
            "solve_time": call.solve_time,
            "call_time": call.call_time,
            "build_time": call.build_time,
            "iterations": np.nan if sol.iterations is None else float(sol.iterations),
            "repeats": call.repeats,
            "qdd": sol.qdd.tolist(),
        }
        for k, task in enumerate(problem.tasks):
            rows.append(
                {
                    **common,
                    "level": k,
                    "m": task.m,
                    "scale": float(sol.scales[k]),
                    "reference_scale": float(reference.scales[k]),
                    "scale_gap": float(sol.scales[k] - reference.scales[k]),
                    "compared": k < len(compared),
                    "task_error": errors[k],
                    "xdd_norm": float(np.linalg.norm(task.xdd)),
                    "reference_task_error": ref_errors[k],
                    "scaled_residual": scaled_residual(task, sol.qdd, sol.scales[k]),
                    "direction_error": direction_error(task, sol.qdd),
                    "priority_kept": priority_kept(errors[k], alone[k], sizes[k]),
                    "honest": verdicts[k].honest,
                    "honesty_clause": verdicts[k].clause,
                    "honesty_value": verdicts[k].value,
                    "honesty_bound": verdicts[k].bound,
                }
            )
    return rows


Items = list[tuple[int, Problem]]


def runs_on(spec: MethodSpec, problem_id: int, subset: Mapping[str, int]) -> bool:
    """Whether ``spec`` solves the problem ``problem_id`` of a set: every problem, or the first
    ``subset[label]`` when its label is in ``subset``."""
    return spec.label not in subset or problem_id < subset[spec.label]


def chunk_messages(set_name: str, items: Items, specs: list[MethodSpec], repeats: int,
                   lost: dict[tuple[int, str], tuple[str, str]],
                   subset: Mapping[str, int] | None = None) -> Iterator[tuple]:
    """The work of a chunk as messages: ``("call", problem_id, label)`` before each call
    (the reference's first, then, when a method that takes only a box runs on a problem with an
    inner box, the reference on it), ``("rows", problem_id, rows)`` after each problem. A call in
    ``lost`` (``(problem_id, label) -> (status, error)``) is not run: it is recorded as
    :func:`lost_call` says (the reference's answer then has NaN command and scales 0). A
    method of ``subset`` is not called past its first problems (:func:`runs_on`): no rows."""
    promises = {spec.label: method_info(spec.method) for spec in specs}
    for problem_id, problem in items:
        running = [spec for spec in specs if runs_on(spec, problem_id, subset or {})]
        work = [(REFERENCE.label, REFERENCE, problem)]
        if problem.inner_lower is not None and any(not promises[s.label].takes_rows for s in running):
            work.append((INNER_REFERENCE_LABEL, REFERENCE, problem.inner_problem()))  # for the box-only methods
        calls = {}
        for label, spec, solved in [*work, *((s.label, s, problem) for s in running)]:
            yield ("call", problem_id, label)
            if (problem_id, label) in lost:
                calls[label] = lost_call(problem, label, *lost[problem_id, label])
            elif spec is REFERENCE:
                calls[label] = Measured(_run(spec, solved), np.nan, np.nan, np.nan, 1, np.empty(0))
            else:
                calls[label] = measure(spec, problem, repeats)
        reference = calls.pop(REFERENCE.label).solution
        inner = calls.pop(INNER_REFERENCE_LABEL).solution if INNER_REFERENCE_LABEL in calls else None
        yield ("rows", problem_id, problem_rows(set_name, problem_id, problem, reference, calls, promises, inner))


def chunk_rows(set_name: str, items: Items, specs: list[MethodSpec], repeats: int,
               subset: Mapping[str, int] | None = None) -> list[dict]:
    """The rows of a chunk, solved in this process (no isolation)."""
    return [row for message in chunk_messages(set_name, items, specs, repeats, {}, subset) if message[0] == "rows"
            for row in message[2]]


def prepare_worker(methods: tuple[str, ...]) -> list[str]:
    """The warm-up of a chunk worker, before any call's time limit runs: the registry with
    its plug-ins, the QP backends, and each of ``methods`` warmed up (``sns-fast`` compiles or
    loads its kernel)."""
    installed_backends()
    for method in methods:
        warm_up(method)
    return method_names()


_PER_THREAD = threading.local()


def _isolation(methods: tuple[str, ...]) -> Isolation:
    """The chunk worker of the calling thread for ``methods``: one warmed up for them all, or
    for more (a sweep's points run subsets of its methods), else a new one (each thread of a
    Dask worker has its own)."""
    workers = _PER_THREAD.__dict__.setdefault("workers", {})
    for warmed, worker in workers.items():
        if set(methods) <= set(warmed):
            return worker
    workers[methods] = Isolation(warm_up=(prepare_worker, (methods,)))
    return workers[methods]


def isolated_chunk(set_name: str, items: Items, specs: list[MethodSpec], repeats: int,
                   call_time_limit: float, subset: Mapping[str, int] | None = None) -> list[dict]:
    """The rows of a chunk, solved in the calling thread's worker process, each call
    within ``call_time_limit`` seconds.

    Before each call (the reference or one method on one problem, its timing repeats and
    cut stacks included) the worker says which call it starts, and after each problem it
    sends the problem's rows; each message must come within ``call_time_limit`` of the
    previous one. When the worker dies or overruns, that call is recorded as ``failed`` or
    ``timeout`` with the reason in ``error`` (and warned about, RuntimeWarning), and the
    problems not yet done go to a fresh worker with that call marked, so that it is not run
    again.

    Parameters
    ----------
    set_name : str
        The set the problems belong to.
    items : list of (int, Problem)
        The chunk: each problem with its index in the set.
    specs : list of MethodSpec
        The methods to run on each problem, after the reference.
    repeats : int
        Timed calls per method and problem (:func:`timed_solve`).
    call_time_limit : float
        The hard limit [s] of one call.
    subset : mapping of str to int, optional
        Labels of ``specs`` that solve only the first problems of the set, and how many
        (:func:`runs_on`); by default every method solves every problem.

    Returns
    -------
    list of dict
        The rows of :data:`COLUMNS`, problem by problem in the order of ``items``.
    """
    rows: dict[int, list[dict]] = {}
    lost: dict[tuple[int, str], tuple[Status, str]] = {}
    while len(rows) < len(items):
        todo = [(i, p) for i, p in items if i not in rows]
        current = None
        try:
            methods = tuple(dict.fromkeys(spec.method for spec in (REFERENCE, *specs)))
            for message in _isolation(methods).stream(chunk_messages, (set_name, todo, specs, repeats, lost, subset),
                                                      call_time_limit):
                if message[0] == "call":
                    current = message[1:]
                else:
                    rows[message[1]], current = message[2], None
        except WorkerLost as loss:
            if current is None:
                raise RuntimeError(f"{set_name} problems {todo[0][0]}-{todo[-1][0]}: the chunk worker was lost "
                                   f"outside any method's call: {loss}") from loss
            status = Status.TIMEOUT if loss.timed_out else Status.FAILED
            lost[current] = (status, f"{loss}, the runner's time limit of one call" if loss.timed_out
                             else f"{loss} during the call")
            warnings.warn(f"{set_name} problem {current[0]}, {current[1]}: {loss}; recorded as {status}, the "
                          "chunk goes on in a fresh worker", RuntimeWarning, stacklevel=2)
    return [row for i, _ in items for row in rows[i]]


@dataclass(frozen=True)
class ChunkJob:
    """The unit of work of every executor: ``job(set_name, items)`` gives the rows of a
    chunk, isolated (:func:`isolated_chunk`) or, when ``isolated`` is False, in the
    calling process (:func:`chunk_rows`: a crash or a hang there is the run's), each with
    the host that solved it and the host's yardstick; a label of ``subset`` on its first
    problems only (:func:`runs_on`)."""

    specs: list[MethodSpec]
    repeats: int
    isolated: bool = True
    call_time_limit: float = CALL_TIME_LIMIT
    subset: Mapping[str, int] = field(default_factory=dict)

    def __call__(self, set_name: str, items: Items) -> list[dict]:
        host = {"host": host_name(), "yardstick_time": pinv_yardstick()}  # before the chunk's calls load the host
        if self.isolated:
            rows = isolated_chunk(set_name, items, self.specs, self.repeats, self.call_time_limit, self.subset)
        else:
            rows = chunk_rows(set_name, items, self.specs, self.repeats, self.subset)
        return [{**row, **host} for row in rows]


def to_frame(rows: list[dict]) -> pd.DataFrame:
    """Rows as a DataFrame with the columns of :data:`COLUMNS`, in that order."""
    return pd.DataFrame(rows, columns=list(COLUMNS))


def run_identity(sets: list[ProblemSet], specs: list[MethodSpec], repeats: int,
                 subset: Mapping[str, int] | None = None) -> dict:
    """What a run is, for its folder (``store.SETTINGS_FILE``): everything that changes which
    rows exist or their values (the sets with their counts and generator parameters, the
    methods with their options, the timing repeats, the reference, the versions of the
    package and of the solvers, and the ``subset`` of :func:`runs_on` when there is one); not
    how it is run (processes, Dask, progress bar)."""
    return json.loads(json.dumps({
        "sets": {s.name: {"count": len(s), "generator": s.generator} for s in sets},
        "methods": {spec.label: {"method": spec.method, "options": spec.options} for spec in specs},
        "repeats": repeats,
        "reference": {"method": REFERENCE.method, "options": REFERENCE.options},
        "versions": versions(),
        **({"subset": dict(subset)} if subset else {}),
    }, default=repr))


def run_benchmark(
    sets: list[ProblemSet],
    specs: list[MethodSpec],
    folder: str | Path | RunFolder,
    repeats: int = 5,
    executor: Executor = sequential,
    resume: bool = False,
    chunk_size: int = 25,
    progress: bool = True,
    isolated: bool = True,
    call_time_limit: float | None = None,
    subset: Mapping[str, int] | None = None,
) -> pd.DataFrame:
    """Run ``specs`` on every problem of ``sets``; rows stored in the run folder ``folder``
    (``store.RunFolder``: claimed here unless given open) chunk by chunk as they come.

    Each chunk of at most ``chunk_size`` consecutive problems is a :class:`ChunkJob`: in a
    worker process with a hard limit of ``call_time_limit`` seconds a call (default
    :data:`~sns_vs_qp.tolerances.CALL_TIME_LIMIT`), or in the executor's own process when
    ``isolated`` is False. A label of ``subset`` solves the first ``subset[label]`` problems of
    each set only (:func:`runs_on`; by default every method solves every problem). With
    ``resume``, only the problems that no readable chunk holds are solved. Returns the full
    results. On KeyboardInterrupt the chunks finished so far are kept and gathered into
    ``results.parquet`` before the interrupt goes on.
    """
    from tqdm import tqdm

    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    limit = CALL_TIME_LIMIT if call_time_limit is None else call_time_limit
    if not limit > 0.0:
        raise ValueError(f"call_time_limit must be > 0 seconds, got {limit}")
    owned = not isinstance(folder, RunFolder)
    identity = run_identity(sets, specs, repeats, subset)
    run = RunFolder.open(folder, identity, resume, list(COLUMNS)) if owned else folder
    try:
        done = run.done()
        chunks = [(s.name, [(i, s[i]) for i in ids]) for s in sets
                  for ids in contiguous_chunks([i for i in range(len(s)) if (s.name, i) not in done], chunk_size)]
        job = ChunkJob(specs, repeats, isolated, limit, dict(subset or {}))
        total = sum(len(items) for _, items in chunks)
        with tqdm(total=total, disable=not progress, unit="problem", desc="benchmark", mininterval=1.0) as bar:
            try:
                for rows in executor(chunks, job):
                    ids = sorted({r["problem_id"] for r in rows})
                    run.write(rows[0]["set"], ids, to_frame(rows))
                    bar.update(len(ids))
            finally:
                run.finalize(["set", "problem_id", "method", "level"])
        return run.read()
    finally:
        if owned:
            run.close()
