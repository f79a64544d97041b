"""Independent batches of closed-loop runs integrated side by side in forked worker processes.

The simulate step groups its scenarios into batches that cannot share one vectorized run (different durations,
pipe radii, inclinations or references: ``pipeline.simulate.scenario_groups``). Each batch is integrated on its
own, so on a machine with several cores they can run at the same time. Each batch is still integrated exactly as
in the serial loop (the same setup, runs and integrator), so every trace is the same number for number: the
processes change only which core does the work (tests/sim_parallel_test.py).

Workers are forked (POSIX ``fork``): a child inherits the built closed loops (the generated model, the
observers, the drag law) without pickling them, and only the recorded traces travel back. The pool is used only
where forking is safe and useful: more than one batch, more than one worker allowed, a ``fork`` start method, a
process that is not itself a daemonic pool worker (a sweep's process executor) and that runs no other thread (a
Dask worker, a GUI); otherwise the batches run one after another in this process.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import AbstractContextManager, nullcontext

from inpipe_design.sim import progress as sim_progress

__all__ = ["available_cores", "fork_allowed", "integrate_batches", "integrate_in_stages", "resolve_workers"]

# The batches of the running call, read by the forked children (inherited memory, never pickled).
_TASKS: list[tuple[object, object]] = []
_ENGINE: Callable | None = None
_OPEN_LOOP = False


def available_cores() -> int:
    """Cores this process may run on (the scheduler's affinity where the platform reports it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def resolve_workers(setting: int | str, batches: int) -> int:
    """Worker processes for ``batches`` batches: ``"auto"`` is one per available core, never more than batches."""
    wanted = available_cores() if setting == "auto" else int(setting)
    return max(1, min(wanted, batches))


def fork_allowed() -> bool:
    """True where forking this process is safe: a ``fork`` start method, not a daemonic worker, one thread."""
    if "fork" not in multiprocessing.get_all_start_methods():
        return False
    if multiprocessing.current_process().daemon:
        return False
    return threading.active_count() == 1


def _integrate(index: int):
    setup, batch = _TASKS[index]
    with sim_progress.reporting(None):  # a child's progress would interleave with the parent's display
        return _ENGINE(setup, batch, open_loop=_OPEN_LOOP)


def integrate_batches(tasks: Sequence[tuple[object, object]], engine: Callable, *, open_loop: bool = False,
                      workers: int = 1, costs: Sequence[float] | None = None,
                      on_done: Callable[[int], None] | None = None,
                      while_running: Callable[[], AbstractContextManager] | None = None,
                      ) -> list[object | BaseException]:
    """``engine(setup, batch, open_loop=...)`` for each (setup, batch) of ``tasks``, in order.

    Parameters
    ----------
    tasks : sequence of (SimSetup, RunBatch)
        Independent batches.
    engine : callable
        The integrator, e.g. :func:`inpipe_design.sim.closed_loop.simulate_batch`.
    open_loop : bool, optional
        Passed to ``engine``.
    workers : int, optional
        Processes to use (1: this process, one batch after another).
    costs : sequence of float, optional
        A relative cost per batch (e.g. its simulated seconds): the costliest batches are started first, so the
        last one to finish is a cheap one.
    on_done : callable, optional
        Called with a batch's index as each batch finishes.
    while_running : callable, optional
        A context manager factory entered once the workers are forked, around the wait for the results (a
        progress display may start its refresh thread there: forking after a thread started is unsafe).

    Returns
    -------
    list
        Per task its ``BatchTrace``, or the ``ValueError`` its integration raised (the caller names the batch).
        Other exceptions propagate.
    """
    global _TASKS, _ENGINE, _OPEN_LOOP
    results: list[object | BaseException] = [None] * len(tasks)
    running = while_running if while_running is not None else nullcontext
    if workers <= 1 or len(tasks) <= 1 or not fork_allowed():
        with running():
            for index, (setup, batch) in enumerate(tasks):
                try:
                    results[index] = engine(setup, batch, open_loop=open_loop)
                except ValueError as exc:
                    results[index] = exc
                    return results  # the caller stops at this batch: the later ones are not needed
                if on_done is not None:
                    on_done(index)
        return results
    order = sorted(range(len(tasks)), key=lambda i: -(costs[i] if costs is not None else 0.0))
    _TASKS, _ENGINE, _OPEN_LOOP = list(tasks), engine, open_loop
    try:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=context) as pool:
            # With fork, the pool forks all its workers at the first submit, before its own manager thread.
            futures = {pool.submit(_integrate, i): i for i in order}
            with running():
                for future in as_completed(futures):
                    index = futures[future]
                    try:
                        results[index] = future.result()
                    except ValueError as exc:
                        results[index] = exc
                    if on_done is not None:
                        on_done(index)
    finally:
        _TASKS, _ENGINE, _OPEN_LOOP = [], None, False
    return results


def integrate_in_stages(tasks: Sequence[tuple[object, object]], engine: Callable, *, labels: Sequence[str],
                        label: str, workers: int = 1, costs: Sequence[float] | None = None,
                        open_loop: bool = False) -> list[object | BaseException | None]:
    """:func:`integrate_batches` with the progress display of a step (the simulate step's scenario batches, the
    region map's chunks).

    One after another (one worker, one task, or a process that may not fork): a stage per task, ``labels[i]`` over
    its batch's simulated seconds; the first ``ValueError`` stops the loop, the tasks after it are ``None``. Side
    by side: one stage ``label`` for all, advanced by ``costs`` (default each batch's simulated seconds) as the
    batches finish; ``costs`` also orders them (the costliest first).
    """
    if workers <= 1 or len(tasks) <= 1 or not fork_allowed():
        traces: list[object | BaseException | None] = []
        for (setup, batch), text in zip(tasks, labels, strict=True):
            try:
                with sim_progress.stage(text, float(batch.duration)):
                    traces.append(engine(setup, batch, open_loop=open_loop))
            except ValueError as exc:
                traces.append(exc)
                break
        return traces + [None] * (len(tasks) - len(traces))
    weights = [float(batch.duration) for _, batch in tasks] if costs is None else [float(c) for c in costs]
    done = [0.0]

    def finished(index: int) -> None:
        done[0] += weights[index]
        sim_progress.advance(done[0])

    # The display starts once the workers are forked (its refresh thread must not exist at the fork).
    return integrate_batches(tasks, engine, open_loop=open_loop, workers=workers, costs=weights, on_done=finished,
                             while_running=lambda: sim_progress.stage(label, sum(weights)))
