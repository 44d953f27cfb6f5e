"""The QP backends behind ``qp-cascade``, ``qp-lexls`` and ``daqp-hier`` (docs/qp.md, *The backends*).

Every level of a QP hierarchy is one QP (types.py), solved by one backend in the caller's
process; this package is the only place that knows the backends: their table (table.py)
and a module per backend. Five are called through their own API (quadprog.py, proxqp.py,
osqp.py, clarabel.py, daqp.py), piqp through qpsolvers (qpsolvers.py). ``solve_level_qp`` turns any
outcome into a result with a status, ``optimal``, ``infeasible``, ``failed`` or
``timeout``: a backend that raises, returns NaN or stops early never raises here.

Time limits are the backends' own (proxqp, which has none, is bounded by its iteration
caps); the library sets no hard limit of its own (a C loop that never returns cannot be
stopped from inside the process): a caller who needs one runs the call in
:func:`sns_vs_qp.benchmark.isolation.isolated_call`. qpsolvers and the backends are
imported at the first solve, not with ``sns_vs_qp``.
"""

from .daqp import DAQP_INF as DAQP_INF
from .daqp import DAQP_INFEASIBLE as DAQP_INFEASIBLE
from .daqp import DAQP_SOLVED as DAQP_SOLVED
from .daqp import DAQP_TIME_LIMIT as DAQP_TIME_LIMIT
from .daqp import DaqpWorkspace as DaqpWorkspace
from .daqp import daqp_call as daqp_call
from .quadprog import QUADPROG_INFEASIBLE as QUADPROG_INFEASIBLE
from .table import BACKENDS as BACKENDS
from .table import check_backend as check_backend
from .table import check_time_limit as check_time_limit
from .table import installed_backends as installed_backends
from .table import solve_level_qp as solve_level_qp
from .types import Backend as Backend
from .types import BackendResult as BackendResult
from .types import Kept as Kept
from .types import LevelQP as LevelQP
from .types import all_finite as all_finite
