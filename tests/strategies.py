"""Hypothesis strategies shared by the property tests (a plain module, as helpers.py): garbage of
every kind an input may hold, and the rule that only the package's error may come of it."""

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from sns_vs_qp.errors import SnsVsQpError

#: Anything JSON holds (NaN and infinities too, which Python's json reads).
GARBAGE_JSON = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=6),
                            lambda inner: st.lists(inner, max_size=4)
                            | st.dictionaries(st.text(max_size=4), inner, max_size=3), max_leaves=12)
#: Anything at all an API caller may pass: JSON-like values, numpy arrays of any dtype and
#: shape, complex numbers, bytes, objects.
GARBAGE = (GARBAGE_JSON | st.complex_numbers() | st.binary(max_size=6) | st.just(object())
           | st.integers(min_value=10**20, max_value=10**400)
           | hnp.arrays(hnp.scalar_dtypes() | hnp.unicode_string_dtypes(), hnp.array_shapes(min_dims=0, max_dims=3,
                                                                                          max_side=3)))
FAST = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def accepted_or_ours(call, errors=(SnsVsQpError,)):
    """Run ``call``: it may succeed or raise one of ``errors`` (named, on one line), nothing else."""
    try:
        return call()
    except errors as exc:
        assert str(exc) and "\n" not in str(exc)
        return None
