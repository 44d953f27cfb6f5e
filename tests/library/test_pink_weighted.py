"""pink-weighted, the plug-in of plugins/sns-vs-qp-pink: qp-weighted's QP through pink's
``solve_ik`` equals qp-weighted's answer on the same backend (docs/methods.md, *pink-weighted*)."""

import numpy as np
import pytest

from sns_vs_qp import solve
from sns_vs_qp.benchmark.specs import default_specs
from sns_vs_qp.errors import MethodError
from sns_vs_qp.methods import method_info
from sns_vs_qp.problem_sets import make_set

pytest.importorskip("sns_vs_qp_pink", reason="the pink-weighted plug-in (pip install -e plugins/sns-vs-qp-pink) "
                                             "is not installed")

#: Explicit weights, level 1 first (the first ``levels`` of them): not a geometric series, and
#: the last below the default damping, which outweighs it.
WEIGHTS = (1.0, 3e-2, 1e-4, 1e-7)


def _problems(total):
    """``total`` problems across random, lwr and hard."""
    share = total // 3
    return [p for kind, count in (("random", total - 2 * share), ("lwr", share), ("hard", share))
            for p in make_set(kind, count, 5)]


def _differences(problems, backend, options):
    """Per problem: ``|qdd_pink - qdd_qp| / (1 + |qdd_qp|)``, both statuses and the name."""
    rows = []
    for p in problems:
        extra = {"weights": WEIGHTS[: p.levels]} if options == "weights" else {}
        qp = solve(p, "qp-weighted", backend=backend, **extra)
        pink = solve(p, "pink-weighted", backend=backend, **extra)
        rows.append((float(np.linalg.norm(pink.qdd - qp.qdd) / (1.0 + np.linalg.norm(qp.qdd))),
                     qp.status, pink.status, p.name))
    return rows


@pytest.mark.parametrize("backend", ["quadprog", "daqp"])
@pytest.mark.parametrize("options", ["ratio", "weights"])
def test_equals_qp_weighted_on_1000_problems(backend, options):
    """On an exact active set, at the default ratio and at explicit weights: the command to
    1e-6 relative to 1 + |qdd|, the same status. Measured: at most 3.1e-7, on one random
    problem, 4e-8 to 6e-8 on lwr and hard; it is pink's round-off: its Hessian is the normal
    equations' ``damping I + sum_k W_k J_k^T J_k``, of condition up to 1.2e10 there (largest
    eigenvalue 1.2e4 in unit size), where qp-weighted's is ``diag(damping I, I)`` and its
    command lsq_linear's to 1e-14 (both costs equal to 1e-19)."""
    rows = _differences(_problems(1000), backend, options)
    assert len(rows) == 1000
    bad = [r for r in rows if r[0] > 1e-6 or r[1] != r[2]]
    assert not bad, bad[:5]


def test_is_registered_as_a_cross_check_the_default_run_leaves_out():
    info = method_info("pink-weighted")
    assert (info.aim, info.keeps_box) == ("none", True)
    assert "pink-weighted" not in {spec.method for spec in default_specs()}
    assert [s.options for s in default_specs(["pink-weighted[daqp,1e4]"])] == [{"backend": "daqp", "ratio": 1e4}]


@pytest.mark.parametrize("options, name", [
    ({"weights": [1.0]}, "weights"),
    ({"ratio": 0.5}, "ratio"),
    ({"damping": 0.0}, "damping"),
    ({"backend": "nope"}, "unknown QP backend"),
])
def test_a_wrong_option_is_a_method_error_naming_it(options, name):
    with pytest.raises(MethodError, match=name):
        solve(make_set("lwr", 1, 5)[0], "pink-weighted", **options)
