"""Settings of the whole test session, set before any test module imports numpy.

OpenBLAS runs one thread per process: the suite's matrices are small (a few to 100 columns),
where a second BLAS thread mostly waits on the first, and on cores that other processes keep
busy (the worker processes the tests start, other jobs on the machine) that waiting costs more
than the solves. The worker processes inherit the setting; a value the caller sets is kept.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
