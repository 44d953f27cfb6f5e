"""The benchmark runner: problem sets x methods (x backends) -> one tidy pandas DataFrame.

Each problem is solved by each method once for the results; the same call and up to
``repeats - 1`` more are timed (:func:`timed_solve`), and the median of the method's own
``solve_time`` (``time.perf_counter_ns`` inside each method) is kept. The exact QP cascade
(:data:`REFERENCE`, "the best certified answer") is solved once per problem and every
method is compared with it. For the priority metric each method also solves the stack
cut after each level (untimed), unless it reports its command after each level
(``Solution.level_qdd``: the QP hierarchies, ``sns``, ``sns-optimal``).

Results are tidy: **one row per (set, problem, method, level)**; the columns are listed,
with their meaning, in :data:`COLUMNS`. Rows are written in chunks of problems
(``parts/part-*.parquet`` under the output folder) as soon as a chunk is done, so an
interrupted run keeps every finished chunk and ``resume=True`` goes on from there;
:func:`finalize` gathers the chunks into ``results.parquet``. A method that raises or
times out on a problem is a status in its rows; the run goes on.

Isolation. A chunk runs in a worker process (the QP watchdog's kind,
``qp_backends.Watchdog``) with its QP backends in that process (``watchdog=False``): one
transfer per chunk instead of one per level QP, for every backend whose solves are bounded
(its time limit, or few iterations); proxqp, which has no time limit, keeps the watchdog.
The reference (clarabel, exact) is solved in the chunk's process; its fallback through
the other backends may reach proxqp there, which the chunk's time limit covers. When the
worker dies (a crash in a backend) or overruns
:data:`~sns_vs_qp.tolerances.CHUNK_TIME_LIMIT` per problem, the chunk is solved
again here with every QP in the watchdog's worker (``isolation="qp"``, the slow and safe
way), so one bad solve costs one chunk's time, never the run.
"""

from __future__ import annotations

import atexit
import statistics
import traceback
import warnings
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..methods import method_options, methods, solve
from ..methods.qp.backends import BACKENDS, Watchdog, WorkerLost, installed_backends
from ..methods.qp.cascade import REFERENCE_BACKEND, comparable_levels
from ..methods.qp.hierarchy import solve_again
from ..metrics import (
    agrees,
    bound_violation,
    direction_error,
    lexicographic_gap,
    priority_kept,
    scaled_residual,
    task_error,
)
from ..problem import Problem
from ..problem_sets import ProblemSet
from ..solution import Solution
from ..tolerances import CHUNK_TIME_LIMIT, REPEAT_BUDGET

#: The columns of the results, and what each holds.
COLUMNS = {
    "set": "problem set name (paper-4r, random, lwr)",
    "problem_id": "index of the problem in its set",
    "problem": "problem name",
    "n": "number of joints",
    "levels": "number of priority levels l",
    "method": "method label: registered name, with the backend in brackets when it has one",
    "status": "Solution.status, or 'failed' when the method raised (see 'error')",
    "error": "the exception's message when the method raised, else ''",
    "level": "priority level k (0 = highest)",
    "m": "task dimension m_k",
    "scale": "task scaling factor s_k of the method",
    "reference_scale": "s_k of the reference (exact QP cascade)",
    "scale_gap": "scale - reference_scale at this level",
    "lex_gap": "lexicographic scale gap of the problem: the gap at the first compared level (down to the first "
    "configuration-space level under a task level) whose scale differs from the reference's (0 if none, NaN "
    "when not comparable: failed, timed out or clipped)",
    "lex_level": "level that decides lex_gap (-1 if none)",
    "task_error": "|J_k qdd + drift_k - xdd_k| on the applied command",
    "reference_task_error": "task_error of the reference",
    "scaled_residual": "|J_k qdd + drift_k - s_k xdd_k|",
    "direction_error": "angle [rad] between achieved and desired task acceleration",
    "priority_kept": "the levels below k did not worsen level k's task error (same method, stack cut after k)",
    "agree": "every compared level's scale and task error equal the reference's (AGREE_TOL)",
    "box_violation": "max(0, lower - qdd, qdd - upper), infinity norm, of the problem",
    "solve_time": "median over the repeats of the method's own solve time [s]",
    "build_time": "median time to build the method's matrices [s] (NaN when the method has none; a QP "
    "hierarchy's: the first call's, its repeats solve the same QPs again)",
    "iterations": "method iterations (NaN when the method does not count them)",
    "repeats": "number of timed calls (fewer than asked when a call failed or timed out, or the calls took "
    "REPEAT_BUDGET)",
    "qdd": "the applied command (list of n floats)",
}

#: The reference every method is compared with: the exact lexicographic QP cascade on its
#: certifying backend (``qp_cascade.reference_solution``).
REFERENCE_METHOD, REFERENCE_OPTIONS = "qp-cascade", {"backend": REFERENCE_BACKEND, "exact": True}

#: Methods run once per installed QP backend; the others run with their defaults.
BACKEND_SWEEP = ("qp-cascade",)


@dataclass(frozen=True)
class MethodSpec:
    """One column of the comparison: a registered method with options, under a label."""

    label: str
    method: str
    options: dict = field(default_factory=dict)

    def __call__(self, problem: Problem) -> Solution:
        return solve(problem, self.method, **self.options)


#: The reference as a spec.
REFERENCE = MethodSpec("reference", REFERENCE_METHOD, REFERENCE_OPTIONS)


def default_specs(names: Iterable[str] | None = None) -> list[MethodSpec]:
    """Every registered method (or ``names``), QP cascades once per installed backend."""
    specs = []
    for name in names or methods():
        if name in BACKEND_SWEEP and "backend" in method_options(name):
            specs += [MethodSpec(f"{name}[{b}]", name, {"backend": b}) for b in installed_backends()]
        else:
            specs.append(MethodSpec(name, name))
    return specs


def _truncated(problem: Problem, levels: int) -> Problem:
    return Problem(tasks=problem.tasks[:levels], lower=problem.lower, upper=problem.upper, name=problem.name)


def _failed(problem: Problem, label: str, exc: BaseException) -> Solution:
    return Solution(
        qdd=np.full(problem.n, np.nan),
        scales=np.zeros(problem.levels),
        status="failed",
        method=label,
        solve_time=np.nan,
        extras={"error": "".join(traceback.format_exception_only(exc)).strip()},
    )


def _run(spec: MethodSpec, problem: Problem) -> Solution:
    try:
        return spec(problem)
    except Exception as exc:  # a failing method is a status in its row, never the end of the run
        return _failed(problem, spec.label, exc)


def comparable_with_reference(solution: Solution, reference: Solution) -> bool:
    """Whether a method's scales can be held against the reference's.

    Not when either failed or timed out, nor for a clipped command (``tp-clip``: its
    scales are the nominal 1 of eqs. 2-3, not what the clipped command achieves). Levels
    are compared from the top down to the first configuration-space level under a task
    level (``qp_cascade.comparable_levels``): SNS executes only the projection of such a
    level (Algorithm 4), the cascade asks ``qdd = s xdd`` of all n rows.
    """
    return solution.status not in ("failed", "timeout", "clipped") and reference.status not in ("failed", "timeout")


def timed_solve(spec: MethodSpec, problem: Problem, repeats: int) -> tuple[Solution, float, float, int]:
    """Solve once for the result, ``repeats`` calls in all; median solve and build times and
    the number of calls. A call that failed or timed out is not repeated (its time is its
    time limit), nor one once the calls so far took :data:`~sns_vs_qp.tolerances.REPEAT_BUDGET`
    (a solve that slow is timed well enough by fewer calls). The repeats of a QP hierarchy
    ask its backend the level QPs of the first call again (``qp_hierarchy.solve_again``:
    the same QPs, not built again; their build time is the first call's)."""
    solution = _run(spec, problem)
    times = [solution.solve_time]
    builds = [solution.extras.get("build_time", np.nan)]
    if solution.status not in ("failed", "timeout") and repeats > 1:
        again = solve_again(solution, repeats - 1, REPEAT_BUDGET - solution.solve_time)  # a QP hierarchy
        if again is not None:
            times += again
        else:
            while len(times) < repeats and sum(times) < REPEAT_BUDGET:
                call = _run(spec, problem)
                times.append(call.solve_time)
                builds.append(call.extras.get("build_time", np.nan))
    return solution, statistics.median(times), statistics.median(builds), len(times)


def problem_rows(
    set_name: str, problem_id: int, problem: Problem, specs: list[MethodSpec], repeats: int,
    reference_spec: MethodSpec = REFERENCE,
) -> list[dict]:
    """Every method on one problem: the tidy rows of :data:`COLUMNS`."""
    reference = _run(reference_spec, problem)
    ref_errors = [task_error(t, reference.qdd) for t in problem.tasks]
    compared = np.arange(comparable_levels(problem))
    rows = []
    for spec in specs:
        sol, solve_time, build_time, calls = timed_solve(spec, problem, repeats)
        errors = [task_error(t, sol.qdd) for t in problem.tasks]
        # error of level k when the stack ends at k (the last level: the full stack itself),
        # from the method's own command after level k where it reports one, else solved again
        cut = sol.level_qdd
        if cut is None:
            cut = [_run(spec, _truncated(problem, k + 1)).qdd for k in range(problem.levels - 1)]
        alone = [task_error(problem.tasks[k], cut[k]) for k in range(problem.levels - 1)] + errors[-1:]
        sizes = [np.linalg.norm(t.xdd) + np.linalg.norm(t.drift) for t in problem.tasks]
        if comparable_with_reference(sol, reference):
            lex_gap, lex_level = lexicographic_gap(sol.scales[compared], reference.scales[compared])
            lex_level = int(compared[lex_level]) if lex_level >= 0 else -1
            agree = lex_level < 0 and all(agrees(errors[k], ref_errors[k], sizes[k]) for k in compared)
        else:
            lex_gap, lex_level, agree = np.nan, -1, False
        common = {
            "set": set_name,
            "problem_id": problem_id,
            "problem": problem.name,
            "n": problem.n,
            "levels": problem.levels,
            "method": spec.label,
            "status": sol.status,
            "error": sol.extras.get("error", ""),
            "lex_gap": lex_gap,
            "lex_level": lex_level,
            "agree": agree,
            "box_violation": bound_violation(problem, sol.qdd) if sol.status != "failed" else np.nan,
            "solve_time": solve_time,
            "build_time": build_time,
            "iterations": np.nan if sol.iterations is None else float(sol.iterations),
            "repeats": calls,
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
                    "task_error": errors[k],
                    "reference_task_error": ref_errors[k],
                    "scaled_residual": scaled_residual(task, sol.qdd, sol.scales[k]),
                    "direction_error": direction_error(task, sol.qdd),
                    "priority_kept": priority_kept(errors[k], alone[k], sizes[k]),
                }
            )
    return rows


def solve_chunk(set_name: str, items: list[tuple[int, Problem]], specs: list[MethodSpec], repeats: int,
                qp_watchdog: bool = True) -> list[dict]:
    """The rows of a chunk of problems, in this process; every QP (the reference's too) in
    the watchdog's worker, or here when not ``qp_watchdog``."""
    reference = REFERENCE
    if not qp_watchdog:
        specs, (reference,) = in_process(specs), in_process([REFERENCE])
    rows = []
    for problem_id, problem in items:
        rows += problem_rows(set_name, problem_id, problem, specs, repeats, reference)
    return rows


#: How a chunk is protected from a backend that crashes or hangs (module docstring).
ISOLATIONS = ("chunk", "qp")

_CHUNK_WORKER = Watchdog()
atexit.register(_CHUNK_WORKER.close)


def in_process(specs: list[MethodSpec]) -> list[MethodSpec]:
    """``specs`` with their QP backends solved in the calling process (``watchdog=False``)
    where the backend is ``bounded`` (``qp_backends.Backend``); proxqp keeps the watchdog."""
    def local(spec: MethodSpec) -> MethodSpec:
        options = method_options(spec.method)
        backend = spec.options.get("backend", options.get("backend"))  # None: daqp-hier, DAQP itself
        if "watchdog" not in options or "watchdog" in spec.options or (backend and not BACKENDS[backend].bounded):
            return spec
        return MethodSpec(spec.label, spec.method, {**spec.options, "watchdog": False})

    return [local(spec) for spec in specs]


def isolated_chunk(set_name: str, items: list[tuple[int, Problem]], specs: list[MethodSpec], repeats: int,
                   isolation: str = "chunk") -> list[dict]:
    """The rows of a chunk (the unit of work of every executor), isolated as ``isolation`` says."""
    if isolation == "chunk":
        try:
            return _CHUNK_WORKER.run(solve_chunk, (set_name, items, specs, repeats, False),
                                     CHUNK_TIME_LIMIT * len(items))
        except WorkerLost as lost:
            warnings.warn(f"{set_name} problems {items[0][0]}-{items[-1][0]}: chunk worker {lost}; "
                          "solving the chunk again with every QP in the watchdog", RuntimeWarning, stacklevel=2)
    return solve_chunk(set_name, items, specs, repeats)


def to_frame(rows: list[dict]) -> pd.DataFrame:
    """Rows as a DataFrame with the columns of :data:`COLUMNS`, in that order."""
    return pd.DataFrame(rows, columns=list(COLUMNS))


class ChunkStore:
    """Results written chunk by chunk under ``folder/parts``; gathered by :meth:`finalize`."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.parts = self.folder / "parts"
        self.parts.mkdir(parents=True, exist_ok=True)

    def done(self) -> set[tuple[str, int]]:
        """(set, problem_id) pairs already stored."""
        frame = self.read()
        return set(zip(frame["set"], frame["problem_id"])) if len(frame) else set()

    def write(self, rows: list[dict]) -> None:
        if not rows:
            return
        number = len(list(self.parts.glob("part-*.parquet")))
        path = self.parts / f"part-{number:06d}.parquet"
        to_frame(rows).to_parquet(path.with_suffix(".tmp"), index=False)
        path.with_suffix(".tmp").rename(path)  # a chunk is either whole or absent

    def read(self) -> pd.DataFrame:
        files = sorted(self.parts.glob("part-*.parquet"))
        if not files:
            return to_frame([])
        return pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)

    def finalize(self) -> Path:
        """Write ``results.parquet`` (sorted by set, problem, method, level) and return its path."""
        frame = self.read().sort_values(["set", "problem_id", "method", "level"], kind="stable")
        path = self.folder / "results.parquet"
        frame.reset_index(drop=True).to_parquet(path, index=False)
        return path


def _chunks(sets: list[ProblemSet], done: set, size: int) -> Iterator[tuple[str, list[tuple[int, Problem]]]]:
    for problem_set in sets:
        todo = [(i, p) for i, p in enumerate(problem_set) if (problem_set.name, i) not in done]
        for start in range(0, len(todo), size):
            yield problem_set.name, todo[start : start + size]


Executor = Callable[[list[tuple[str, list[tuple[int, Problem]]]], list[MethodSpec], int, str], Iterator[list[dict]]]


def sequential(chunks, specs, repeats, isolation="chunk"):
    """Chunks one after the other from this process."""
    for set_name, items in chunks:
        yield isolated_chunk(set_name, items, specs, repeats, isolation)


def with_joblib(jobs: int) -> Executor:
    """Chunks on ``jobs`` local processes (joblib), yielded as they finish."""
    from joblib import Parallel, delayed

    def run(chunks, specs, repeats, isolation="chunk"):
        parallel = Parallel(n_jobs=jobs, return_as="generator_unordered")
        yield from parallel(delayed(isolated_chunk)(name, items, specs, repeats, isolation) for name, items in chunks)

    return run


def with_dask(address) -> Executor:
    """Chunks on a Dask cluster (``address`` of its scheduler, or a ``distributed.Client``)."""
    from dask.distributed import Client, as_completed

    def run(chunks, specs, repeats, isolation="chunk"):
        client = address if isinstance(address, Client) else Client(address)
        futures = [client.submit(isolated_chunk, name, items, specs, repeats, isolation, pure=False)
                   for name, items in chunks]
        for future in as_completed(futures):
            yield future.result()

    return run


def run_benchmark(
    sets: list[ProblemSet],
    specs: list[MethodSpec],
    folder: str | Path,
    repeats: int = 5,
    executor: Executor = sequential,
    resume: bool = False,
    chunk_size: int = 25,
    progress: bool = True,
    isolation: str = "chunk",
) -> pd.DataFrame:
    """Run ``specs`` on every problem of ``sets``; rows stored in ``folder`` as they come.

    ``isolation`` is one of :data:`ISOLATIONS` (module docstring).

    Returns the full results (previous chunks included when ``resume``). On
    KeyboardInterrupt the chunks finished so far are kept and gathered into
    ``results.parquet`` before the interrupt goes on.
    """
    from tqdm import tqdm

    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    if isolation not in ISOLATIONS:
        raise ValueError(f"isolation must be one of {', '.join(ISOLATIONS)}, got {isolation!r}")
    store = ChunkStore(folder)
    if not resume:
        for old in store.parts.glob("part-*"):
            old.unlink()
    done = store.done() if resume else set()
    chunks = list(_chunks(sets, done, chunk_size))
    total = sum(len(items) for _, items in chunks)
    with tqdm(total=total, disable=not progress, unit="problem", desc="benchmark", mininterval=1.0) as bar:
        try:
            for rows in executor(chunks, specs, repeats, isolation):
                store.write(rows)
                bar.update(len({(r["set"], r["problem_id"]) for r in rows}))
        finally:
            store.finalize()
    return store.read()
