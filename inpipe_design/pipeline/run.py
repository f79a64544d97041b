"""Run the whole design chain (every registered step, with the step cache) into a :class:`DesignRun`.

Generic over :data:`inpipe_design.pipeline.design.STEPS`: a step that registers itself there shows up
in ``results.json``, the CSV tables, the figures and the PDF (``inpipe_design.report.folder``) without
any change here.

Caching (see :mod:`inpipe_design.pipeline.cache`): a step whose cache key (its config values plus its
upstream keys) has an entry is not run; its result is rebuilt from the entry, its figures are the
stored PNGs and the signed Figure pickles (the PDF draws the Figures again as vector graphics).
When a step has to run and an upstream step came from the cache without its payload
(the payload holds what the cache's data-only format cannot), that upstream step is re-run first so the
downstream step sees a full result.
"""

from __future__ import annotations

import datetime as _dt
import tempfile
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from inpipe_design.config.loader import config_hash
from inpipe_design.config.schema import DesignConfig
from inpipe_design.pipeline import design as registry
from inpipe_design.pipeline.cache import CachedStep, StepCache, encode_payload
from inpipe_design.pipeline.result import StepResult
from inpipe_design.plots.output import figure_to_bytes
from inpipe_design.verify.margins import Margin

__all__ = ["StepRecord", "DesignRun", "Progress", "run_design", "run_until_cached"]


class Progress(Protocol):
    """Receives one call when a step starts and one when it is done."""

    def start(self, name: str, index: int, total: int) -> None: ...

    def finish(self, name: str, index: int, total: int, *, cached: bool, seconds: float) -> None: ...


@dataclass
class StepRecord:
    """How one step was obtained in this run."""

    name: str
    description: str
    needs: tuple[str, ...]
    cache_key: str
    cache_hit: bool = False
    rerun_for_payload: bool = False
    payload_cached: bool = False
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "description": self.description,
            "needs": list(self.needs),
            "cache_key": self.cache_key,
            "cache_hit": self.cache_hit,
            "rerun_for_payload": self.rerun_for_payload,
            "payload_cached": self.payload_cached,
            "seconds": self.seconds,
        }


@dataclass
class DesignRun:
    """Every step's result of one run, how it was obtained, and its figures.

    ``figures_png`` holds the PNG bytes of every figure (the report folder's files); ``figures_vector`` the pickled
    matplotlib Figure of those that returned one (the PDF draws them again as vector graphics, and falls back to the
    PNG for the others).
    """

    config: DesignConfig
    overrides: list[str]
    results: dict[str, StepResult]
    records: dict[str, StepRecord]
    figures_png: dict[str, dict[str, bytes]] = field(default_factory=dict)
    created_utc: str = ""
    figures_vector: dict[str, dict[str, bytes]] = field(default_factory=dict)

    @property
    def margins(self) -> list[Margin]:
        return [m for result in self.results.values() for m in result.margins]

    @property
    def failed_margins(self) -> list[Margin]:
        return [m for m in self.margins if not m.passed]

    @property
    def passed(self) -> bool:
        return not self.failed_margins

    @property
    def config_hash(self) -> str:
        return config_hash(self.config)

    def margin_step(self) -> dict[str, str]:
        """Margin name -> the step that produced it."""
        return {m.name: name for name, result in self.results.items() for m in result.margins}


def _png_writer(data: bytes) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        Path(path).write_bytes(data)

    return write


def _draw_figures(result: StepResult) -> tuple[dict[str, bytes], dict[str, bytes]]:
    """Render every figure of a step: PNG bytes, and the pickled Figure of each callable that returns one.

    The callables take a path (a temporary file here). One that returns its matplotlib Figure (every figure of
    ``inpipe_design.plots`` does) lets the PDF report draw it again as vector graphics; a Figure that does not
    pickle only costs the vector page (the PDF shows the PNG instead).
    """
    rendered: dict[str, bytes] = {}
    vectors: dict[str, bytes] = {}
    with tempfile.TemporaryDirectory(prefix="inpipe-fig-") as folder:
        for name, draw in result.figures.items():
            path = Path(folder) / name
            figure = draw(path)
            rendered[name] = path.read_bytes()
            blob = figure_to_bytes(figure)
            if blob is not None:
                vectors[name] = blob
    return rendered, vectors


def _from_entry(entry: CachedStep) -> tuple[StepResult, bool]:
    """A StepResult rebuilt from a cache entry, and whether its payload came back."""
    payload, payload_ok = None, entry.has_payload
    if payload_ok:
        try:
            payload = entry.payload()
        except Exception:  # noqa: BLE001 - an unreadable payload is treated as missing
            payload_ok = False
    figures = {name: _png_writer(data) for name, data in (entry.figures_png or {}).items()}
    result = StepResult(name=entry.name, summary=entry.summary, margins=list(entry.margins),
                        steps=list(entry.steps), tables=dict(entry.tables), figures=figures, payload=payload)
    return result, payload_ok


def run_design(config: DesignConfig, *, overrides: list[str] | None = None, cache: StepCache | None = None,
               draw_figures: bool | Iterable[str] = True, progress: Progress | None = None,
               steps: Iterable[str] | None = None) -> DesignRun:
    """Run every registered step in chain order; ``cache=None`` runs everything afresh.

    ``steps`` limits the run to those steps and what they need. ``draw_figures=False`` (the CI gate)
    skips rendering; a cache entry stored that way has no figures and is not used by a later run that
    needs them. ``draw_figures`` may also name the steps whose figures are wanted (the others run as with False).
    """
    wanted = set(registry.steps_with_needs(steps)) if steps is not None else None
    specs = [spec for spec in registry.all_steps()
             if (spec.name in wanted if wanted is not None else spec.enabled(config))]
    memo: dict[str, str] = {}
    records = {spec.name: StepRecord(spec.name, spec.description, tuple(spec.needs),
                                     registry.step_cache_key(config, spec.name, memo)) for spec in specs}
    done: dict[str, StepResult] = {}
    figures: dict[str, dict[str, bytes]] = {}
    vectors: dict[str, dict[str, bytes]] = {}
    without_payload: set[str] = set()

    def compute(spec: registry.StepSpec) -> StepResult:
        for need in spec.needs:
            if need in without_payload:
                rerun = registry.step_spec(need)
                done[need] = _keep_figures(compute(rerun), done[need])
                without_payload.discard(need)
                records[need].rerun_for_payload = True
        return registry.run_step(spec, config, done)

    drawn = ({spec.name for spec in specs} if draw_figures is True else set() if draw_figures is False
             else set(draw_figures))
    total = len(specs)
    for index, spec in enumerate(specs):
        record = records[spec.name]
        draw = spec.name in drawn
        if progress is not None:
            progress.start(spec.name, index, total)
        started = time.perf_counter()
        entry = cache.get(spec.name, record.cache_key) if cache is not None else None
        if entry is not None and draw and entry.figures_png is None:
            entry = None
        if entry is not None:
            result, payload_ok = _from_entry(entry)
            record.cache_hit, record.payload_cached = True, payload_ok
            if not payload_ok:
                without_payload.add(spec.name)
            figures[spec.name] = dict(entry.figures_png or {})
            vectors[spec.name] = dict(getattr(entry, "figures_vector", None) or {})
        else:
            result = compute(spec)
            figures[spec.name], vectors[spec.name] = _draw_figures(result) if draw else ({}, {})
            if cache is not None:
                blob = encode_payload(result.payload)
                record.payload_cached = blob is not None
                cache.put(CachedStep(spec.name, result.summary, result.margins, result.steps, result.tables,
                                     figures[spec.name] if draw else None, blob,
                                     figures_vector=vectors[spec.name]), record.cache_key)
        done[spec.name] = result
        record.seconds = time.perf_counter() - started
        if progress is not None:
            progress.finish(spec.name, index, total, cached=record.cache_hit, seconds=record.seconds)
    created = _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    return DesignRun(config, list(overrides or []), done, records, figures, created, vectors)


def _keep_figures(fresh: StepResult, cached: StepResult) -> StepResult:
    """A re-run for the payload keeps the cached figure writers (same inputs, same figures)."""
    fresh.figures = cached.figures
    return fresh


def run_until_cached(config: DesignConfig, last: str, *, include_last: bool = True, cache: StepCache | None = None,
                     figures: Iterable[str] = ()) -> dict[str, StepResult]:
    """:func:`~inpipe_design.pipeline.design.run_until` through the step cache that ``inpipe design`` writes.

    The standalone commands (``inpipe spring``, ``lqr``, ``simulate`` ...) run their steps this way, so a step
    ``inpipe design`` computed is read back, not computed again, and a step they compute is stored for it.
    ``cache=None`` is :func:`run_until` (no cache). ``figures`` names the steps whose figures the caller writes
    (a command with ``--out``): they come with them, as PNG writers of the drawn (or cached) bytes. The other
    steps draw none, and a step computed without its figures is stored without them (a later ``inpipe design``
    computes it again to draw them).
    Every returned result carries its payload: when one did not come back from the cache, the chain is computed.
    """
    if cache is None:
        return registry.run_until(config, last, include_last=include_last)
    names = [last] if include_last else list(registry.step_spec(last).needs)
    figures = set(figures)
    run = run_design(config, cache=cache, draw_figures=figures, steps=names)
    if any(record.cache_hit and not record.payload_cached and not record.rerun_for_payload
           for record in run.records.values()):
        return registry.run_until(config, last, include_last=include_last)
    for name in figures & set(run.results):  # drawn once: the writers write the bytes run_design drew or read
        run.results[name].figures = {figure: _png_writer(data) for figure, data in run.figures_png[name].items()}
    return run.results
