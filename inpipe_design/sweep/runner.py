"""Run a sweep: expand the points, skip those already stored, evaluate the rest, write the results."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from inpipe_design.pipeline.batch import BATCH_STEPS
from inpipe_design.pipeline.design import steps_with_needs
from inpipe_design.sweep.evaluate import SweepContext, evaluate_chunk
from inpipe_design.sweep.executors import chunked, default_chunk_size, local_workers, run_chunks
from inpipe_design.sweep.heap import FinishedRows
from inpipe_design.sweep.points import SweepPoint, expand_points
from inpipe_design.sweep.spec import SweepPlan
from inpipe_design.sweep.store import PointStore, rows_to_frame, write_results

__all__ = ["SweepOutcome", "make_context", "run_sweep"]

#: Points the parent evaluates before dispatch, at most, to find one that runs every step.
_PARENT_POINTS = 3

#: progress(done, total) after every finished chunk; ``done`` counts points reused from the store.
Progress = Callable[[int, int], None]

_log = logging.getLogger(__name__)


@dataclass
class SweepOutcome:
    """The finished sweep: its rows as a DataFrame and what happened."""

    frame: pd.DataFrame
    points: int
    evaluated: int
    reused: int
    files: list[Path] = field(default_factory=list)
    #: Points whose stored rows failed their checksum or were incomplete, and were evaluated again.
    rejected: int = 0

    @property
    def passed(self) -> int:
        return int(self.frame["passed"].fillna(False).astype(bool).sum()) if len(self.frame) else 0

    @property
    def infeasible(self) -> int:
        return int((~self.frame["feasible"].fillna(False).astype(bool)).sum()) if len(self.frame) else 0


def make_context(plan: SweepPlan) -> SweepContext:
    return SweepContext(base_si=plan.base_si, base_origin=plan.base_origin, steps=plan.steps,
                        inputs=plan.inputs, record_outputs=plan.record_outputs, record_margins=plan.record_margins)


def _unique_pending(points: list[SweepPoint], stored: dict[str, Any]) -> list[SweepPoint]:
    seen: set[str] = set()
    pending = []
    for point in points:
        if point.point_id not in stored and point.point_id not in seen:
            seen.add(point.point_id)
            pending.append(point)
    return pending


def run_sweep(plan: SweepPlan, out: Path, *, executor: str = "serial", workers: int | None = None,
              scheduler: str | None = None, client: Any = None, chunk_size: int | None = None,
              progress: Progress | None = None, csv: bool | None = None) -> SweepOutcome:
    """Evaluate every point of ``plan`` not yet in ``out``'s store; write results.parquet, and results.csv when
    ``csv`` (None: when the spec's ``outputs`` lists ``csv``)."""
    out = Path(out)
    points = expand_points(plan)
    store = PointStore(out)
    stored = store.load()
    pending = _unique_pending(points, stored)
    rejected = sum(1 for p in pending if p.point_id in store.rejected)
    ignored = len(store.rejected) + store.unreadable
    if ignored:  # one line on stderr (logging's last-resort handler when the caller configured none)
        _log.warning(f"warning: {store.path}: {ignored} stored row(s) or chunk(s) failed their checksum or were "
                     f"incomplete (edited or damaged) and were ignored; {rejected} of this sweep's points are "
                     f"evaluated again")
    context = make_context(plan)
    done = len(points) - sum(1 for p in points if p.point_id not in stored)
    if progress is not None:
        progress(done, len(points))

    # Rows finished (and reused) stay alive until the results are written: keep the collector off them.
    with FinishedRows() as kept:
        if pending:
            parallel = executor != "serial"
            n_workers = local_workers(workers) if parallel and scheduler is None and client is None else (workers or 1)
            # Points sharing an id (a repeated grid value) are evaluated once and counted for each copy.
            copies = pd.Series([p.point_id for p in points]).value_counts().to_dict()
            with store:
                def finished(rows: list[dict[str, Any]]) -> None:
                    nonlocal done
                    store.append(rows)
                    for row in rows:
                        stored[row["point_id"]] = row
                        done += copies.get(row["point_id"], 1)
                    kept.keep()
                    if progress is not None:
                        progress(done, len(points))

                todo = pending
                if parallel:
                    # The first point runs here, before any worker starts: it does the heavy shared work once
                    # (e.g. derives the symbolic model into the disk cache) and its row is kept. A point that
                    # fails early may not reach that work, so try the next (a few at most).
                    for _ in range(_PARENT_POINTS):
                        if not todo:
                            break
                        rows = evaluate_chunk(context, todo[:1])
                        finished(rows)
                        todo = todo[1:]
                        if rows[0]["feasible"]:
                            break
                # Sweeps of batched steps only run in vectorized chunks, and so do sweeps with the simulation (their
                # points' runs integrate together); others one point per chunk serially.
                chain = steps_with_needs(plan.steps)
                batched = all(step in BATCH_STEPS for step in chain)
                simulated = "simulate" in chain
                size = chunk_size or (default_chunk_size(len(todo), n_workers if parallel else 1, batched=batched,
                                                         simulated=simulated)
                                      if parallel or batched or simulated else 1)
                if todo:
                    for rows in run_chunks(context, chunked(todo, size), executor, workers=workers,
                                           scheduler=scheduler, client=client):
                        finished(rows)

        rows = []
        for point in points:
            row = dict(stored[point.point_id])
            row.update(point_index=point.index, grid_index=point.grid_index, sample=point.sample)
            rows.append(row)
        frame = rows_to_frame(rows)
        files = write_results(frame, out, csv=("csv" in plan.outputs) if csv is None else csv)
    return SweepOutcome(frame=frame, points=len(points), evaluated=len(pending), reused=len(points) - len(pending),
                        files=files, rejected=rejected)
