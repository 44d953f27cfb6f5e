"""Fixtures shared by the library's tests: problems that several files solve, built once."""

import warnings

import pytest

from sns_vs_qp import solve
from sns_vs_qp.methods.qp.cascade import reference_solution
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.problem_sets.paper_4r import paper_4r_set
from sns_vs_qp.problem_sets.random import RandomSetParameters, random_problem, random_set


@pytest.fixture(scope="session")
def paper_4r():
    """The planar 4R problem of Sect. III (``paper_4r.json``); its arrays are read-only."""
    return paper_4r_set()[0]


@pytest.fixture(scope="session")
def release_problem():
    """Random problem (3, 37): sns stops at scale 0.811496 when the eighth saturation costs the
    rank; sns-optimal's check finds a saturated joint of the wrong sign, enables it again and
    reaches the largest scale, 0.81155183."""
    return random_problem(RandomSetParameters(seed=3), 37)


@pytest.fixture(scope="session")
def random_1000():
    """1,000 seeded random problems (seed 2027), which qp-cascade and sns-optimal are held to
    the exact reference on."""
    return list(random_set(count=1000, seed=2027))


@pytest.fixture(scope="session")
def exact_references(random_1000):
    """:func:`~sns_vs_qp.methods.qp.cascade.reference_solution` of each of ``random_1000``,
    computed with warnings as errors (as the QP tests run)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return [reference_solution(p) for p in random_1000]


@pytest.fixture(scope="session")
def sns_answers(random_1000):
    """``sns``'s answer to each of ``random_1000``, solved with warnings as errors (as the QP
    tests run): tests/library/test_qp_cascade.py holds them under the exact reference,
    tests/library/test_sns_optimal.py holds sns-optimal above them."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return [solve(p, "sns") for p in random_1000]


@pytest.fixture(scope="session")
def lwr_one_shape():
    """30 problems of the lwr set without damping (seed 2): n = 7, levels [3, 1], the one shape
    of sns-fast's work space."""
    return list(make_set("lwr", 30, 2, share_damping=0.0))
