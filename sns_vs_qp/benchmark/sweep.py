"""The sweep, ``python -m sns_vs_qp sweep``: how each method's time and answers change with the
size of the problem (docs/sweep.md).

The grid is a list of :class:`SweepPoint`: a generator of ``problem_sets.GENERATORS`` with its
parameters and a count, placed on an axis (n, the number of levels, the task sizes, the box
width, or a ``source`` of its own such as a robot). Each point is one set of the run folder,
named by its label, solved by :func:`~sns_vs_qp.benchmark.runner.run_benchmark`. A new source
is one more point, ``SweepPoint("robot", {"robot": "chain-28"}, 40)``: no code here knows the
generators. The slowest methods (:data:`SLOW`) run on the first :data:`SUBSET_COUNT` problems
of the points from :data:`SUBSET_N` joints on (in ``--quick``, the first
:data:`QUICK_SUBSET_COUNT` at every n), as a point of its own on the same problems.
"""

from __future__ import annotations

import json
import re
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from ..errors import RunFolderError
from ..problem_sets import GENERATORS, ProblemSet, make_set
from ..values import describe
from .main_job import SEED, default_folder, run_meta, save_sets
from .runner import COLUMNS, run_benchmark, run_identity
from .settings import ExecutionSettings
from .specs import MethodSpec, default_specs
from .store import RunFolder

#: The axes of the grid, and the generator parameter(s) each one sets on the sweep set.
AXES = {"n": ("n",), "levels": ("levels_min", "levels_max"), "task size": ("task_size_min", "task_size_max"),
        "box width": ("box_width_min", "box_width_max"), "source": ()}
#: Which of the sweep's methods run on a point: all of them, all but :data:`SLOW`, only :data:`SLOW`.
METHOD_GROUPS = ("all", "fast", "slow")
#: The slowest methods at large n (labels): the numpy ``sns`` and ``sns-optimal``, and the
#: cascades on the interior-point and ADMM backends proxqp and osqp (docs/sweep.md).
SLOW = ("sns", "sns-optimal", "qp-cascade[proxqp]", "qp-cascade[osqp]")
#: From this n on, :data:`SLOW` runs on the first :data:`SUBSET_COUNT` problems of a point only;
#: in ``--quick``, on the first :data:`QUICK_SUBSET_COUNT` at every n.
SUBSET_N, SUBSET_COUNT, QUICK_SUBSET_COUNT = 100, 8, 3
#: The n of the full grid and of ``--quick``, and their problems per point.
FULL_N, QUICK_N = (7, 14, 28, 56, 100), (7, 14, 28)
FULL_COUNT, QUICK_COUNT = 40, 8
#: The other axes of the full grid, at n = AXIS_N with AXIS_COUNT problems per point.
AXIS_N, AXIS_COUNT = 28, 20
LEVELS, TASK_SIZES, BOX_WIDTHS = (2, 3, 4), (1, 2, 4), (0.5, 1.5, 5.0)
#: Sources of their own, on both grids: ``(label, source, generator, parameters)``; the LWR
#: [3, 1] problems of ``bench`` (docs/speed.md).
SOURCES = (("lwr-3-1", "lwr [3, 1]", "lwr", {"share_damping": 0.0}),)
#: Generated serial chains (docs/robots.md) on the n axis, with their default stack: the n of
#: the full grid and of ``--quick``. Every method runs up to CHAIN_ALL_N; above it the slow
#: methods are left out.
CHAIN_N, QUICK_CHAIN_N, CHAIN_ALL_N, CHAIN_COUNT = (14, 28, 56, 100), (14,), 28, 20
#: The humanoid (Talos, its default stack) as a source of its own: its problems in the full grid
#: (in ``--quick`` QUICK_COUNT, the slow methods on the first QUICK_SUBSET_COUNT).
HUMANOID_COUNT = 20
#: Problems per chunk (a chunk is the unit of work of an executor and of ``--resume``).
CHUNK_SIZE = 10


@dataclass(frozen=True)
class SweepPoint:
    """One point of the grid: ``count`` problems of ``generator`` with ``params`` (all but
    count and seed; the seed is the run's), its ``axis`` and the ``value`` there, the
    ``source`` its curve belongs to, which ``methods`` group runs on it, and its ``label``,
    the name of its set in the run folder (by default made from the generator and params)."""

    generator: str
    params: dict = field(default_factory=dict)
    count: int = FULL_COUNT
    axis: str = "source"
    value: float | None = None
    source: str = ""
    methods: str = "all"
    label: str = ""

    def __post_init__(self) -> None:
        if self.generator not in GENERATORS:
            raise RunFolderError(f"sweep point: unknown generator {describe(self.generator)}; one of "
                                 f"{', '.join(GENERATORS)}")
        for key in ("count", "seed"):
            if key in self.params:
                raise RunFolderError(f"sweep point {self.generator}: {key} is the point's (count) or the run's "
                                     f"(seed), not a parameter")
        if type(self.count) is not int or self.count < 1:
            raise RunFolderError(f"sweep point {self.generator}: count: expected an integer >= 1, got "
                                 f"{describe(self.count)}")
        if self.axis not in AXES:
            raise RunFolderError(f"sweep point {self.generator}: axis: one of {', '.join(AXES)}, got "
                                 f"{describe(self.axis)}")
        if self.methods not in METHOD_GROUPS:
            raise RunFolderError(f"sweep point {self.generator}: methods: one of {', '.join(METHOD_GROUPS)}, got "
                                 f"{describe(self.methods)}")
        if not self.label:
            words = [self.generator] + [f"{k}{v}" for k, v in sorted(self.params.items())]
            object.__setattr__(self, "label", re.sub(r"[^A-Za-z0-9_.=+]", "_", "-".join(words)))
        if not self.source:
            object.__setattr__(self, "source", self.generator)

    def problem_set(self, seed: int = SEED) -> ProblemSet:
        """The point's problems, named by its label (ProblemError for a wrong parameter)."""
        made = make_set(self.generator, self.count, seed, **self.params)
        return ProblemSet(name=self.label, problems=made.problems, generator=made.generator)

    def specs(self, specs: list[MethodSpec]) -> list[MethodSpec]:
        """The methods of ``specs`` that run on this point."""
        if self.methods == "all":
            return list(specs)
        return [s for s in specs if (s.label in SLOW) == (self.methods == "slow")]


def random_point(n: int, count: int, axis: str = "n", value: float | None = None, methods: str = "all",
                 **params) -> SweepPoint:
    """A point of the random stacks (the ``sweep`` set) at ``n`` joints; ``params`` set its axis."""
    suffix = {"n": "", "levels": f"-levels{value}", "task size": f"-rows{value}", "box width": f"-box{value}"}[axis]
    label = f"sweep-n{n}{suffix}" + ("-subset" if methods == "slow" else "")
    return SweepPoint("sweep", {"n": n, **params}, count, axis, n if axis == "n" else value, "random stacks",
                      methods, label)


def grid(quick: bool) -> list[SweepPoint]:
    """The points of ``sweep --quick`` or of the full sweep (docs/sweep.md)."""
    count = QUICK_COUNT if quick else FULL_COUNT
    ns, subset_n, subset_count = (QUICK_N, QUICK_N[0], QUICK_SUBSET_COUNT) if quick else (FULL_N, SUBSET_N,
                                                                                           SUBSET_COUNT)
    points = [random_point(n, count, methods="fast" if n >= subset_n else "all") for n in ns]
    points += [random_point(n, subset_count, methods="slow") for n in ns if n >= subset_n]
    if not quick:
        for axis, values in (("levels", LEVELS), ("task size", TASK_SIZES), ("box width", BOX_WIDTHS)):
            low, high = AXES[axis]
            points += [random_point(AXIS_N, AXIS_COUNT, axis, v, **{low: v, high: v}) for v in values]
    points += [SweepPoint("robot", {"robot": f"chain-{n}"}, QUICK_COUNT if quick else CHAIN_COUNT, "n", n,
                          "generated chain", "all" if n <= CHAIN_ALL_N else "fast", f"chain-n{n}")
               for n in (QUICK_CHAIN_N if quick else CHAIN_N)]
    humanoid = {"generator": "robot", "params": {"robot": "talos"}, "source": "humanoid (talos)"}
    if quick:
        points += [SweepPoint(**humanoid, count=QUICK_COUNT, methods="fast", label="talos"),
                   SweepPoint(**humanoid, count=QUICK_SUBSET_COUNT, methods="slow", label="talos-subset")]
    else:
        points.append(SweepPoint(**humanoid, count=HUMANOID_COUNT, label="talos"))
    return points + [SweepPoint(generator, params, count, source=source, label=label)
                     for label, source, generator, params in SOURCES]


def point_dict(point: SweepPoint) -> dict:
    """The point as run-settings.json and run.json record it (JSON-ready)."""
    return json.loads(json.dumps(asdict(point)))


def run_sweep(settings: ExecutionSettings, points: list[SweepPoint] | None = None) -> Path:
    """Solve every point of ``points`` (default: :func:`grid` of ``settings.quick``) with the
    methods of ``settings`` (qp-cascade once per installed backend) in the run folder
    ``settings.out`` (default ``reports/sweep-<date>``), resumed when ``settings.resume``;
    write run.json. Returns the folder."""
    start = time.perf_counter()
    folder = settings.out or default_folder("sweep-")
    points = grid(settings.quick) if points is None else list(points)
    labels = [p.label for p in points]
    if len(set(labels)) != len(labels):
        raise RunFolderError(f"sweep: two points with one label in {labels}")
    specs = default_specs(settings.methods)
    points = [p for p in points if p.specs(specs)]
    sets = {p.label: p.problem_set() for p in points}
    repeats = settings.timed_repeats
    identity = {**run_identity(list(sets.values()), specs, repeats), "sweep": [point_dict(p) for p in points],
                "slow": list(SLOW)}
    executor, parallel = settings.executor()
    run = RunFolder.open(folder, identity, settings.resume, list(COLUMNS))
    try:
        save_sets(list(sets.values()), folder)
        for group in METHOD_GROUPS:
            chosen = [p for p in points if p.methods == group]
            if chosen:
                run_benchmark([sets[p.label] for p in chosen], chosen[0].specs(specs), run, repeats=repeats,
                              executor=executor, progress=settings.progress, chunk_size=CHUNK_SIZE)
    finally:
        run.close()
    problems = sum(len(s) for s in sets.values())
    meta = {
        **run_meta(specs, repeats, parallel),
        "sets": {s.name: {"count": len(s), "generator": s.generator} for s in sets.values()},
        "sweep": {"points": [point_dict(p) for p in points], "slow": list(SLOW), "quick": settings.quick},
        "settings_text": (f"sweep{' --quick' if settings.quick else ''}: {len(points)} points, {problems} problems; "
                          f"{len(specs)} methods; {repeats} timed calls per problem and method"),
        "duration_s": round(time.perf_counter() - start, 1),
    }
    (folder / "run.json").write_text(json.dumps(meta, indent=1))
    return folder
