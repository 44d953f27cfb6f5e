"""The experiments' isolation (benchmark/isolation.py): a call in a worker process under a
hard time limit; a hang or a crash is a WorkerLost and the next call runs on a spare; the
worker dies with its caller and starts inside daemonic processes."""

import ctypes
import multiprocessing
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from sns_vs_qp.benchmark.isolation import Isolation, WorkerLost, isolated_call

#: Time limit of the calls that should answer at once (a fresh worker first imports the package).
PROMPT = 120.0


@pytest.fixture
def isolation():
    worker = Isolation()
    yield worker
    worker.close()


def test_a_call_answers_in_another_process_and_raises_what_the_function_raises():
    assert isolated_call(os.getppid, (), PROMPT) == os.getpid()
    assert isolated_call(sum, ([1, 2, 3],), PROMPT) == 6
    with pytest.raises(ValueError, match="invalid literal"):
        isolated_call(int, ("x",), PROMPT)
    assert isolated_call(os.getppid, (), PROMPT) == os.getpid()  # the same worker goes on


@pytest.mark.slow
def test_a_hung_call_is_killed_at_its_time_limit_and_the_next_one_runs(isolation):
    isolation.call(int, (), PROMPT)  # started and warm
    start = time.perf_counter()
    with pytest.raises(WorkerLost, match="killed after 0.5 s") as lost:
        isolation.call(time.sleep, (60.0,), 0.5)
    assert lost.value.timed_out and time.perf_counter() - start < 10.0
    assert isolation.call(os.getppid, (), PROMPT) == os.getpid()


@pytest.mark.slow
def test_a_crash_is_a_lost_worker_and_the_next_call_runs(isolation):
    with pytest.raises(WorkerLost, match=r"died \(SIGSEGV\)") as lost:
        isolation.call(ctypes.string_at, (0,), PROMPT)
    assert not lost.value.timed_out
    with pytest.raises(WorkerLost, match="exited with status 3"):
        isolation.call(os._exit, (3,), PROMPT)
    assert isolation.call(sum, ([4, 5],), PROMPT) == 9


@pytest.mark.slow
def test_after_a_loss_a_spare_worker_takes_the_next_call(isolation):
    first = isolation.call(os.getpid, (), PROMPT)
    with pytest.raises(WorkerLost):
        isolation.call(time.sleep, (60.0,), 0.2)
    spare = isolation._spare
    assert spare is not None  # started at the loss, while the caller goes on
    assert isolation.call(os.getpid, (), PROMPT) == spare.process.pid != first
    assert isolation._spare is not None and isolation._spare is not spare  # and replaced


@pytest.mark.slow
def test_a_stream_gives_each_item_within_the_time_limit(isolation):
    assert list(isolation.stream(map, (abs, [-1, -2, 3]), PROMPT)) == [1, 2, 3]
    got = []
    with pytest.raises(WorkerLost, match="killed after 0.5 s"):
        for item in isolation.stream(map, (time.sleep, [0.0, 0.0, 60.0, 0.0]), 0.5):  # the third item hangs
            got.append(item)
    assert got == [None, None]
    assert list(isolation.stream(map, (abs, [-4]), PROMPT)) == [4]


@pytest.mark.slow
def test_a_worker_started_from_a_thread_outlives_the_thread(isolation):
    """The kernel's parent-death signal follows the thread that started the worker: the
    workers are started by the module's own long-lived thread, not by the caller's."""
    pids = []
    caller = threading.Thread(target=lambda: pids.append(isolation.call(os.getpid, (), PROMPT)))
    caller.start()
    caller.join()
    time.sleep(0.5)
    assert isolation.call(os.getpid, (), PROMPT) == pids[0]


def _gone(pid: int) -> bool:
    """No process ``pid``, or only its zombie."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


#: A caller that starts a worker, prints its pid, then waits to be killed.
CALLER = """
import os, sys, time
from sns_vs_qp.benchmark.isolation import isolated_call
print(isolated_call(os.getpid, (), 120.0), flush=True)
time.sleep(600)
"""


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_the_worker_dies_with_a_caller_killed_by_sigkill():
    caller = subprocess.Popen([sys.executable, "-c", CALLER], stdout=subprocess.PIPE, text=True)
    try:
        worker = int(caller.stdout.readline())
        assert not _gone(worker)
        caller.send_signal(signal.SIGKILL)
        caller.wait(30)
        deadline = time.monotonic() + 10.0
        while not _gone(worker) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _gone(worker)
    finally:
        caller.kill()
        caller.wait()


def _in_daemon() -> tuple[bool, int]:
    return multiprocessing.current_process().daemon, isolated_call(os.getppid, (), PROMPT) == os.getpid()


@pytest.mark.slow
def test_a_worker_starts_inside_a_daemonic_pool_worker():
    with multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn").Pool(1) as pool:
        assert pool.apply(_in_daemon) == (True, True)
