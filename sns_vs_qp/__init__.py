"""sns_vs_qp: SNS (Saturation in the Null Space) against QP hierarchies, on one problem format."""

from .bounds import JointLimits, shape_bounds
from .errors import MethodError, ProblemError
from .methods import method_info, method_names, register, solve, warm_up
from .methods.solver import Solver
from .problem import Problem, Task, load_problem, save_problem
from .solution import Solution

__version__ = "0.2.0"

__all__ = [
    "JointLimits",
    "MethodError",
    "Problem",
    "ProblemError",
    "Solution",
    "Solver",
    "Task",
    "load_problem",
    "method_info",
    "method_names",
    "register",
    "save_problem",
    "shape_bounds",
    "solve",
    "warm_up",
]
