"""The methods a run compares: a label per method and options (docs/benchmark.md).

A label is a registered name (its defaults) or ``name[arg,...]``, each ``arg`` a QP backend
(the ``backend`` option), a number (``ratio``) or a boolean option turned on (``optimal``):
``qp-cascade[daqp]``, ``qp-weighted[osqp,1e4]``, ``sns-fast[optimal]``. By default a run
compares every registered method but those registered with ``in_default_run=False``, ``qp-cascade``
once per installed backend and the methods of :data:`VARIANTS` under their labels.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from ..errors import MethodError
from ..methods import method_info, method_names, method_options, solve
from ..methods.qp.backends import BACKENDS, installed_backends
from ..methods.qp.cascade import REFERENCE_BACKEND
from ..problem import Problem
from ..solution import Solution

#: The reference every method is compared with: the exact lexicographic QP cascade on its
#: certifying backend (``cascade.reference_solution``).
REFERENCE_METHOD, REFERENCE_OPTIONS = "qp-cascade", {"backend": REFERENCE_BACKEND, "exact": True}

#: Methods run once per installed QP backend by default.
BACKEND_SWEEP = ("qp-cascade",)
#: Methods run under these labels by default: the compiled SNS plain and optimal, the weighted
#: QP at three weight ratios on one exact backend (weighted against strict, docs/methods.md).
VARIANTS = {
    "sns-fast": ("sns-fast", "sns-fast[optimal]"),
    "qp-weighted": ("qp-weighted[quadprog,1e2]", "qp-weighted[quadprog,1e4]", "qp-weighted[quadprog,1e6]"),
}
#: The cascade on its slowest backends, which take most of the time of the default run's timed
#: calls (docs/benchmark.md): there they solve the first :data:`SUBSET_COUNT` problems of each set
#: only (:func:`default_subset`); the methods ``--methods`` names solve every problem.
SUBSET_LABELS = ("qp-cascade[osqp]", "qp-cascade[clarabel]", "qp-cascade[proxqp]", "qp-cascade[piqp]")
#: How many problems of each set :data:`SUBSET_LABELS` solve in the default run.
SUBSET_COUNT = 100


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
#: The label of the reference solved on a problem's inner box (a problem with rows and an inner
#: box): the reference of the methods that take only a box.
INNER_REFERENCE_LABEL = "reference[inner]"


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def method_spec(label: str) -> MethodSpec:
    """The spec of one label (module docstring); MethodError naming the label and what in it
    is not a registered method, a backend, a number or a boolean option of the method."""
    name, bracket, rest = label.partition("[")
    if name not in method_names():
        raise MethodError(f"methods: {label!r}: unknown method {name!r}; one of {', '.join(method_names())}")
    if not bracket:
        return MethodSpec(label, name)
    defaults = method_options(name)
    if not rest.endswith("]") or not rest[:-1]:
        raise MethodError(f"methods: {label!r}: expected {name}[arg,...] with a backend, a number or an option")
    options: dict = {}
    for arg in rest[:-1].split(","):
        if arg in BACKENDS and "backend" in defaults:
            options["backend"] = arg
        elif type(defaults.get(arg)) is bool:
            options[arg] = True
        elif (value := _number(arg)) is not None and "ratio" in defaults:
            options["ratio"] = value
        else:
            raise MethodError(f"methods: {label!r}: {arg!r} is not a backend, a number (ratio) or a boolean "
                              f"option of {name!r} (its options: {', '.join(defaults) or 'none'})")
    return MethodSpec(label, name, options)


def default_specs(labels: Iterable[str] | None = None) -> list[MethodSpec]:
    """The specs of ``labels`` (a plain ``qp-cascade`` once per installed backend), or by
    default of every registered method in the default run (``MethodInfo.in_default_run``), with
    :data:`BACKEND_SWEEP` and :data:`VARIANTS`."""
    specs = []
    for label in labels or [name for name in method_names() if method_info(name).in_default_run]:
        if label in BACKEND_SWEEP and "backend" in method_options(label):
            specs += [MethodSpec(f"{label}[{b}]", label, {"backend": b}) for b in installed_backends()]
        elif labels is None and label in VARIANTS:
            specs += [method_spec(variant) for variant in VARIANTS[label]]
        else:
            specs.append(method_spec(label))
    return specs


def default_subset(specs: Sequence[MethodSpec], labels: Iterable[str] | None = None) -> dict[str, int]:
    """The labels of ``specs`` that solve only the first problems of each set, and how many:
    :data:`SUBSET_LABELS` on :data:`SUBSET_COUNT` in the default run (``labels`` None, as for
    :func:`default_specs`); none when ``labels`` names the methods."""
    if labels:
        return {}
    return {spec.label: SUBSET_COUNT for spec in specs if spec.label in SUBSET_LABELS}
