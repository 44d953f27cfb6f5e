"""The worker process of :mod:`sns_vs_qp.benchmark.isolation`, run by path as a script.

It imports only the standard library itself, so that it starts in a fraction of a
second; what a call needs is imported when the call's function is unpickled (by its
module's name, from the caller's ``sys.path``). Its first act ties it to its parent: it
ignores Ctrl-C (the parent decides), on Linux it asks the kernel for SIGKILL when the parent
thread goes (``prctl(PR_SET_PDEATHSIG)``) and exits if the parent has already gone; then it
serves requests until its request pipe closes (:func:`serve`).
"""

import ctypes
import os
import pickle
import signal
import sys
from multiprocessing.connection import Connection

#: prctl's option number, and the signal asked for.
PR_SET_PDEATHSIG, SIGKILL = 1, 9


def tie_to_parent(parent: int) -> None:
    """Die with the parent process ``parent`` (Linux; elsewhere the closed pipe ends the loop),
    and leave Ctrl-C (SIGINT, sent to the whole foreground process group) to the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, SIGKILL)
        if os.getppid() != parent:  # it went before the request
            os._exit(1)


def serve() -> None:
    """Read ``(kind, func, args)`` requests on standard input and answer on standard output,
    until the input closes. ``kind`` "call" answers ``("value", func(*args))``; "stream"
    answers ``("item", x)`` for each item of the generator ``func(*args)``, then
    ``("end", None)``; an exception is answered ``("raised", exc)``. Standard input and
    output then go to the null device (some solvers print from C)."""
    requests = Connection(os.dup(0), writable=False)
    answers = Connection(os.dup(1), readable=False)
    null = os.open(os.devnull, os.O_RDWR)
    os.dup2(null, 0)
    os.dup2(null, 1)
    while True:
        try:
            request = requests.recv_bytes()
        except EOFError:
            return
        try:
            kind, func, args = pickle.loads(request)
            if kind == "stream":
                for item in func(*args):
                    answers.send(("item", item))
                answers.send(("end", None))
            else:
                answers.send(("value", func(*args)))
        except Exception as exc:
            answers.send(("raised", _picklable(exc)))


def _picklable(exc: Exception) -> Exception:
    """``exc``, or a RuntimeError with its text when it does not pickle."""
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:
        return RuntimeError(f"{type(exc).__name__}: {exc}")


if __name__ == "__main__":
    tie_to_parent(int(sys.argv[1]))
    serve()
