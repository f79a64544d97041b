"""Where the points run: in this process, on all local cores, or on a Dask cluster.

Every executor takes the same chunks of points and yields the same rows (in completion order; the
runner sorts them). Shared heavy work is done once, not per point: the runner evaluates the first point
in the parent before dispatch, which fills the disk cache (e.g. the symbolic derivation); each worker
then loads the cached model at its first point and keeps it in memory for the rest (the steps' own
in-process memo). The small :class:`SweepContext` is sent once per worker (process initializer /
Dask ``scatter(broadcast=True)``); only the points travel with each chunk.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import re
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any, Literal

from inpipe_design.errors import ConfigError
from inpipe_design.sweep.evaluate import SweepContext, evaluate_chunk
from inpipe_design.sweep.points import SweepPoint

__all__ = ["BATCH_CHUNK", "SIMULATION_CHUNK", "EXECUTORS", "Executor", "chunked", "default_chunk_size", "run_chunks",
           "local_workers", "check_scheduler_address"]

Executor = Literal["serial", "processes", "dask"]
EXECUTORS: tuple[str, ...] = ("serial", "processes", "dask")

Rows = list[dict[str, Any]]


def local_workers(workers: int | None) -> int:
    """Worker count: as given, else every core this process may use."""
    if workers is not None:
        if workers < 1:
            raise ConfigError(f"--workers = {workers}: must be >= 1")
        return workers
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


#: Points per chunk of a sweep whose steps all have a batched entry (``pipeline.batch.BATCH_STEPS``): a chunk is
#: one vectorized batch, large enough that the per-batch numpy overhead is small against the per-point work.
BATCH_CHUNK = 256
#: Points per chunk of a sweep with the simulation: their runs integrate as one stacked closed loop
#: (``pipeline.simulate_points``); 64 x the scenarios per point keeps the batch's arrays in the cache-friendly range.
SIMULATION_CHUNK = 64


def default_chunk_size(points: int, workers: int, *, batched: bool = False, simulated: bool = False) -> int:
    """About 8 chunks per worker (load balance) but at most 64 points each (progress, store writes).

    ``batched`` (every step of the sweep has a vectorized entry): about 4 chunks per worker, at most
    :data:`BATCH_CHUNK` points each; serially (one worker) chunks of :data:`BATCH_CHUNK`. ``simulated`` (the sweep
    runs the simulation, which integrates a chunk's points together): one chunk per worker, at most
    :data:`SIMULATION_CHUNK` points.
    """
    if simulated:
        return max(1, min(SIMULATION_CHUNK, -(-points // max(1, workers))))
    if batched:
        return BATCH_CHUNK if workers <= 1 else max(1, min(BATCH_CHUNK, points // (workers * 4) or 1))
    return max(1, min(64, points // (workers * 8) or 1))


def chunked(points: list[SweepPoint], size: int) -> list[list[SweepPoint]]:
    return [points[i:i + size] for i in range(0, len(points), size)]


def run_chunks(context: SweepContext, chunks: list[list[SweepPoint]], executor: str = "serial", *,
               workers: int | None = None, scheduler: str | None = None, client: Any = None) -> Iterator[Rows]:
    """Yield the rows of each chunk as it finishes."""
    if executor == "serial":
        yield from _serial(context, chunks)
    elif executor == "processes":
        yield from _processes(context, chunks, local_workers(workers))
    elif executor == "dask":
        yield from _dask(context, chunks, workers, scheduler, client)
    else:
        raise ConfigError(f"--executor = {executor!r}: not one of {', '.join(EXECUTORS)}")


def _serial(context: SweepContext, chunks: list[list[SweepPoint]]) -> Iterator[Rows]:
    for chunk in chunks:
        yield evaluate_chunk(context, chunk)


# Each worker process keeps the context it was started with; chunks then carry only their points.
_WORKER_CONTEXT: SweepContext | None = None


def _init_worker(context: SweepContext, environment: dict[str, str], parent_pid: int | None = None) -> None:
    global _WORKER_CONTEXT
    if parent_pid is not None:
        from inpipe_design.pipeline.workers import end_with

        end_with(parent_pid)  # a SIGKILLed sweep leaves no worker computing on
    # The forkserver outlives this sweep (it is started once per parent process), so it may carry an
    # older environment: use the parent's current INPIPE_* settings (e.g. INPIPE_CACHE_DIR).
    for name in [k for k in os.environ if k.startswith("INPIPE_") and k not in environment]:
        del os.environ[name]
    os.environ.update(environment)
    _WORKER_CONTEXT = context


def _inpipe_environment() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k.startswith("INPIPE_")}


def _evaluate_in_worker(points: list[SweepPoint]) -> Rows:
    return evaluate_chunk(_WORKER_CONTEXT, points)


# One BLAS/OpenMP thread per worker process, as Dask sets for its workers: the points are the
# parallelism, and idle BLAS threads spinning beside another process only burn the shared cores.
_SINGLE_THREADED = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _start_forkserver() -> multiprocessing.context.BaseContext:
    """The forkserver context, its server started with single-threaded BLAS and the package imported.

    forkserver rather than fork: workers start from a clean, single-threaded server (forking a process
    that runs the progress bar's thread can deadlock). The server lives as long as this process.
    """
    from multiprocessing import forkserver

    mp_context = multiprocessing.get_context("forkserver")
    mp_context.set_forkserver_preload(["inpipe_design.sweep.evaluate"])
    saved = {k: os.environ.get(k) for k in _SINGLE_THREADED}
    os.environ.update({k: saved[k] or v for k, v in _SINGLE_THREADED.items()})
    try:
        forkserver.ensure_running()
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
    return mp_context


def _processes(context: SweepContext, chunks: list[list[SweepPoint]], workers: int) -> Iterator[Rows]:
    mp_context = _start_forkserver()
    pool = ProcessPoolExecutor(max_workers=min(workers, max(1, len(chunks))), mp_context=mp_context,
                               initializer=_init_worker, initargs=(context, _inpipe_environment(), os.getpid()))
    try:
        # Keep a bounded number of chunks in flight so an interrupt stops quickly.
        pending = set()
        queue = iter(chunks)
        for chunk in queue:
            pending.add(pool.submit(_evaluate_in_worker, chunk))
            if len(pending) >= 2 * workers:
                break
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                yield future.result()
                chunk = next(queue, None)
                if chunk is not None:
                    pending.add(pool.submit(_evaluate_in_worker, chunk))
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


#: A Dask scheduler address: ``[protocol://]host:port`` (``inproc://`` names need no port).
_ADDRESS = re.compile(r"(?:(?:tcp|tls|ws|wss|ucx)://)?(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):\d{1,5}|inproc://\S+")


def check_scheduler_address(scheduler: str) -> None:
    """Refuse a ``--scheduler`` that is no address before anything is computed (Dask says so only on connecting)."""
    if not _ADDRESS.fullmatch(scheduler.strip()):
        shown = scheduler if len(scheduler) <= 60 else scheduler[:57] + "..."
        raise ConfigError(f"--scheduler {shown!r}: not a Dask scheduler address; give [tcp://]host:port, e.g. "
                          "--scheduler tcp://127.0.0.1:8786")


def _dask_client(workers: int | None, scheduler: str | None):
    try:
        from distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - distributed is a declared dependency
        raise ConfigError("--executor dask needs the 'distributed' package (pip install distributed)") from None
    if scheduler:
        try:
            check_scheduler_address(scheduler)
            return Client(scheduler, timeout="20s"), None
        except (OSError, ValueError, TypeError) as exc:
            raise ConfigError(f"--scheduler {scheduler}: cannot connect to the Dask scheduler ({exc})") from None
    cluster = LocalCluster(n_workers=local_workers(workers), threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster


def _dask(context: SweepContext, chunks: list[list[SweepPoint]], workers: int | None, scheduler: str | None,
          client: Any) -> Iterator[Rows]:
    from distributed import as_completed

    own_client, cluster = (None, None) if client is not None else _dask_client(workers, scheduler)
    client = client or own_client
    try:
        # The context goes to every worker once; the chunks carry only their points.
        shared = client.scatter(context, broadcast=True)
        futures = client.map(evaluate_chunk, [shared] * len(chunks), chunks, pure=False)
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:
            client.cancel(futures)
    finally:
        if own_client is not None:
            own_client.close()
        if cluster is not None:
            cluster.close()
