"""Method labels (docs/benchmark.md): what a run compares by default and what ``--methods``
takes."""

from __future__ import annotations

import pytest

from sns_vs_qp.benchmark.specs import SUBSET_COUNT, SUBSET_LABELS, VARIANTS, default_specs, default_subset, method_spec
from sns_vs_qp.errors import MethodError
from sns_vs_qp.methods.qp.backends import installed_backends


def test_the_default_run_compares_the_variants_and_every_backend_of_the_cascade():
    labels = [spec.label for spec in default_specs()]
    for variants in VARIANTS.values():
        assert set(variants) <= set(labels)
    assert {f"qp-cascade[{b}]" for b in installed_backends()} <= set(labels)
    assert "qp-weighted" not in labels and "qp-cascade" not in labels
    assert len(labels) == len(set(labels))


def test_a_label_gives_the_method_its_options():
    assert method_spec("qp-weighted[osqp,1e4]").options == {"backend": "osqp", "ratio": 1e4}
    assert method_spec("sns-fast[optimal]").options == {"optimal": True}
    assert method_spec("qp-cascade[daqp]").options == {"backend": "daqp"}
    assert method_spec("qp-lexls").options == {}
    specs = default_specs(["qp-weighted[quadprog,1e6]", "sns-fast"])
    assert [(s.label, s.method) for s in specs] == [("qp-weighted[quadprog,1e6]", "qp-weighted"),
                                                    ("sns-fast", "sns-fast")]


@pytest.mark.parametrize(("label", "message"), [
    ("snss", "unknown method 'snss'"),
    ("sns-fast[", r"expected sns-fast\[arg,...\]"),
    ("sns-fast[]", r"expected sns-fast\[arg,...\]"),
    ("sns[optimal]", "'optimal' is not a backend, a number \\(ratio\\) or a boolean option of 'sns'"),
    ("qp-cascade[1e3]", "'1e3' is not a backend"),
    ("qp-weighted[quadprog,fast]", "'fast' is not a backend"),
])
def test_a_wrong_label_is_a_method_error_naming_it(label, message):
    with pytest.raises(MethodError, match=message):
        method_spec(label)


def test_the_slow_backends_solve_the_first_problems_in_the_default_run_only():
    specs = default_specs()
    subset = default_subset(specs)
    assert subset == {s.label: SUBSET_COUNT for s in specs if s.label in SUBSET_LABELS}
    assert {f"qp-cascade[{b}]" for b in installed_backends()} & set(SUBSET_LABELS) == set(subset)
    assert SUBSET_COUNT == 100
    named = ["qp-cascade[osqp]", "sns"]
    assert default_subset(default_specs(named), named) == {}
