"""Isolated calls: a function run in a worker process under a hard time limit.

The library's methods run in the caller's process with no hard time limit of their own (a
C loop that never returns cannot be stopped from inside the process, and a crash takes the
process with it). A caller who needs one runs the call here::

    try:
        solution = isolated_call(solve, (problem, "qp-cascade"), time_limit=1.0)
    except WorkerLost as lost:  # killed at its time limit (lost.timed_out) or crashed
        ...

:class:`Isolation` is the worker behind it, with :meth:`Isolation.stream` for the benchmark
runner's chunks. The worker is a fresh interpreter running :mod:`sns_vs_qp.benchmark.worker`
over two pipes (not a ``multiprocessing`` child, which a Dask or pool worker may not start)
and dies with its caller (docs/benchmark.md, *Isolation*).
"""

from __future__ import annotations

import atexit
import os
import queue
import signal
import subprocess
import sys
import threading
import time
import weakref
from collections.abc import Callable, Iterator
from multiprocessing.connection import Connection
from pathlib import Path

from ..tolerances import WORKER_STARTUP_LIMIT

#: The worker's program (benchmark/worker.py), run by path so that the worker imports
#: nothing of this package before its first request; its argument is the parent's pid.
WORKER_FILE = str(Path(__file__).with_name("worker.py"))
WORKER_COMMAND = f"import runpy; runpy.run_path({WORKER_FILE!r}, run_name='__main__')"


class WorkerLost(Exception):
    """The worker did not answer: it overran its time limit (``timed_out``) and was killed,
    or it died (a crash in the call)."""

    def __init__(self, message: str, timed_out: bool):
        super().__init__(message)
        self.timed_out = timed_out


class _Spawner:
    """Starts the worker processes from one long-lived daemon thread.

    A worker asks the kernel for SIGKILL when its parent goes (``prctl(PR_SET_PDEATHSIG)``),
    which the kernel sends when the *thread* that started it ends: hence one thread for all.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._requests: queue.SimpleQueue = queue.SimpleQueue()

    def popen(self, *args, **kwargs) -> subprocess.Popen:
        with self._lock:
            if self._thread is None or not self._thread.is_alive():  # not yet, or in a forked child
                self._thread = threading.Thread(target=self._run, name="sns_vs_qp isolation", daemon=True)
                self._thread.start()
        done: queue.SimpleQueue = queue.SimpleQueue()
        self._requests.put((args, kwargs, done))
        process = done.get()
        if isinstance(process, BaseException):
            raise process
        return process

    def _run(self) -> None:
        while True:
            args, kwargs, done = self._requests.get()
            try:
                done.put(subprocess.Popen(*args, **kwargs))
            except BaseException as exc:
                done.put(exc)


_SPAWNER = _Spawner()


class _Worker:
    """One worker process and the two ends of its pipes; its warm-up request is sent at
    once, its answer is the sign that the worker is ready."""

    def __init__(self, warm_up: tuple[Callable, tuple] | None) -> None:
        request_r, request_w = os.pipe()
        answer_r, answer_w = os.pipe()
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
        try:
            self.process = _SPAWNER.popen([sys.executable, "-c", WORKER_COMMAND, str(os.getpid())],
                                          stdin=request_r, stdout=answer_w, env=env)
        finally:
            os.close(request_r)
            os.close(answer_w)
        self.send = Connection(request_w, readable=False)
        self.recv = Connection(answer_r, writable=False)
        self.send.send(("call", *(warm_up or (int, ()))))  # int(): a worker that needs no warm-up
        self.ready = False

    def wait_ready(self) -> None:
        """Wait for the warm-up's answer (at most WORKER_STARTUP_LIMIT); raise the warm-up's
        exception, or RuntimeError when the worker did not start."""
        if self.ready:
            return
        answer = _received(self.recv) if self.recv.poll(WORKER_STARTUP_LIMIT) else None
        if answer is None:
            self.kill()
            raise RuntimeError(f"the isolation worker did not start within {WORKER_STARTUP_LIMIT:g} s: "
                               f"{sys.executable} {WORKER_FILE}")
        if answer[0] == "raised":
            self.kill()
            raise answer[1]
        self.ready = True

    def kill(self) -> None:
        self.process.kill()
        self.process.wait()
        self.send.close()
        self.recv.close()

    def loss(self) -> str:
        """How the process ended (it closed its end of the pipe), for the message of a lost call."""
        try:
            code = self.process.wait(timeout=WORKER_STARTUP_LIMIT)
        except subprocess.TimeoutExpired:
            self.process.kill()
            code = self.process.wait()
        if code < 0:
            return f"the worker process died ({signal.Signals(-code).name})"
        return f"the worker process exited with status {code}"


def _received(conn: Connection):
    """The next message on ``conn``, or None when the other end died."""
    try:
        return conn.recv()
    except (EOFError, OSError):
        return None


_OPEN: weakref.WeakSet = weakref.WeakSet()


class Isolation:
    """A worker process for calls under a hard time limit.

    The function goes to the worker by its importable name, its arguments by pickle; the
    worker imports from the caller's ``sys.path``. After a worker is lost (killed or dead) a
    spare is kept started and warmed up, so that the next call does not wait for a new
    interpreter and its imports. Not for concurrent use by several threads: give each
    thread its own.

    Parameters
    ----------
    warm_up : tuple of (callable, tuple), optional
        ``(func, args)``, called in every new worker before its first call (imports,
        plug-ins), outside any call's time limit, within
        :data:`~sns_vs_qp.tolerances.WORKER_STARTUP_LIMIT`.
    """

    def __init__(self, warm_up: tuple[Callable, tuple] | None = None) -> None:
        self._warm_up = warm_up
        self._worker: _Worker | None = None
        self._spare: _Worker | None = None
        self._keep_spare = False
        _OPEN.add(self)

    def call(self, func: Callable, args: tuple, time_limit: float):
        """``func(*args)`` in the worker: its value, its exception raised again, or
        :class:`WorkerLost` when it took more than ``time_limit`` seconds or the worker died."""
        for value in self._exchange("call", func, args, time_limit):
            return value

    def stream(self, func: Callable, args: tuple, time_limit: float) -> Iterator:
        """The items of the generator ``func(*args)`` run in the worker, each within
        ``time_limit`` seconds of the previous one (of the start, for the first); raises
        :class:`WorkerLost` as :meth:`call` does. Closing the iterator before its end
        kills the worker."""
        return self._exchange("stream", func, args, time_limit)

    def _exchange(self, kind: str, func: Callable, args: tuple, time_limit: float) -> Iterator:
        worker = self._active()
        finished = False
        try:
            try:
                worker.send.send((kind, func, args))
            except OSError:  # it died since it was last seen
                raise WorkerLost(worker.loss(), timed_out=False) from None
            while True:
                if not worker.recv.poll(time_limit):
                    raise WorkerLost(f"killed after {time_limit:g} s", timed_out=True)
                answer = _received(worker.recv)
                if answer is None:
                    raise WorkerLost(worker.loss(), timed_out=False)
                tag, value = answer
                if tag == "raised":
                    finished = True
                    raise value
                if tag == "end":
                    finished = True
                    return
                finished = tag == "value"
                yield value
                if finished:
                    return
        finally:
            if not finished:  # lost, or left mid-way (interrupted): the worker is busy or dead
                self._lose()

    def _active(self) -> _Worker:
        if self._worker is not None and self._worker.process.poll() is not None:
            self._lose()
        if self._worker is None:
            self._worker, self._spare = self._spare or _Worker(self._warm_up), None
            if self._keep_spare:
                self._spare = _Worker(self._warm_up)
        try:
            self._worker.wait_ready()
        except BaseException:
            self._worker = None
            raise
        return self._worker

    def _lose(self) -> None:
        """Kill the active worker; from now on keep a spare started."""
        self._worker.kill()
        self._worker = None
        self._keep_spare = True
        if self._spare is None:
            self._spare = _Worker(self._warm_up)

    def close(self) -> None:
        """Stop the workers, if any."""
        for worker in (self._worker, self._spare):
            if worker is not None:
                worker.kill()
        self._worker = self._spare = None


@atexit.register
def _close_all() -> None:
    for isolation in list(_OPEN):
        isolation.close()


_PER_THREAD = threading.local()


def isolated_call(func: Callable, args: tuple, time_limit: float):
    """``func(*args)`` in a worker process of the calling thread, killed after
    ``time_limit`` seconds: its value, its exception raised again, or :class:`WorkerLost`
    (``timed_out`` True when killed, False when the worker died). ``func`` must be
    importable by name and its arguments and value picklable."""
    if not hasattr(_PER_THREAD, "isolation"):
        _PER_THREAD.isolation = Isolation()
    return _PER_THREAD.isolation.call(func, args, time_limit)


#: How often [s] a local executor process checks that the run's process is still there.
PARENT_POLL = 0.5
_TIED = threading.Event()


def tie_executor_process() -> None:
    """Make this process, a local executor's worker (a joblib process that solves chunks by
    starting isolated workers), end with the run: it leaves Ctrl-C to the run's process, and a
    daemon thread ends it within :data:`PARENT_POLL` seconds once its parent has gone, however
    the parent went (SIGKILL included; joblib's processes outlive a killed parent otherwise).
    Its own isolated workers then die with it (``PR_SET_PDEATHSIG``). Idempotent."""
    if _TIED.is_set():
        return
    _TIED.set()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL)
        os._exit(1)

    threading.Thread(target=watch, name="sns_vs_qp parent watch", daemon=True).start()
