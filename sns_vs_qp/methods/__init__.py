"""Every method behind one ``solve``. Importing this package registers the built-in ones."""

# ruff: noqa: I001  (the built-in methods register in this order)
from .registry import method_info, method_names, method_options, register, solve, warm_up
from .sns import reference, fast, optimal  # noqa: F401  (registration)
from . import baselines  # noqa: F401
from .qp import cascade, lexls, daqp_hier, weighted  # noqa: F401

__all__ = ["method_info", "method_names", "method_options", "register", "solve", "warm_up"]
