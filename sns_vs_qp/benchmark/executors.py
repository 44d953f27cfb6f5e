"""Where the chunks of a run are solved: here, on local processes (joblib), or on a Dask
cluster. Each executor calls the run's job on every chunk and yields the rows as they come;
the job itself (benchmark/runner.py, ``ChunkJob``) isolates every call."""

from __future__ import annotations

from collections.abc import Callable, Iterator

from .isolation import tie_executor_process

#: The chunks of a run: each a set's name and its ``(problem_id, problem)`` items.
Chunks = list[tuple[str, list]]
#: An executor runs ``job(set_name, items)`` on every chunk and yields the rows as they come.
Executor = Callable[[Chunks, Callable[[str, list], list[dict]]], Iterator[list[dict]]]


def sequential(chunks: Chunks, job: Callable[[str, list], list[dict]]) -> Iterator[list[dict]]:
    """Chunks one after the other from this process."""
    for set_name, items in chunks:
        yield job(set_name, items)


def _in_local_process(job: Callable[[str, list], list[dict]], name: str, items: list) -> list[dict]:
    """``job(name, items)`` in a joblib process tied to the run's (isolation.tie_executor_process)."""
    tie_executor_process()
    return job(name, items)


def with_joblib(jobs: int) -> Executor:
    """Chunks on ``jobs`` local processes (joblib's count: -1 for every core), yielded as they
    finish; the processes end with the run, however it ends."""
    from joblib import Parallel, delayed

    def run(chunks: Chunks, job: Callable[[str, list], list[dict]]) -> Iterator[list[dict]]:
        parallel = Parallel(n_jobs=jobs, return_as="generator_unordered")
        yield from parallel(delayed(_in_local_process)(job, name, items) for name, items in chunks)

    return run


def with_dask(address) -> Executor:
    """Chunks on a Dask cluster (``address`` of its scheduler, or a ``distributed.Client``);
    when the run stops early, its tasks still on the cluster are cancelled."""
    from dask.distributed import Client, as_completed

    def run(chunks: Chunks, job: Callable[[str, list], list[dict]]) -> Iterator[list[dict]]:
        client = address if isinstance(address, Client) else Client(address)
        futures = [client.submit(job, name, items, pure=False) for name, items in chunks]
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:  # interrupted or failed: the run's tasks left on the cluster are cancelled
            client.cancel([future for future in futures if not future.done()])
            if client is not address:
                client.close()

    return run
