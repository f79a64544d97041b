"""Evaluate one sweep point: base design + the point's inputs -> the chosen steps -> one flat row.

The base design is parsed (units, pint) once; a point only sets SI floats in the resolved config and
re-validates it with ``context={"si": True}`` (range checks still apply, no unit parsing per point).
Every failure of a point, bad value or infeasible design or a bug, becomes the row's ``error``: one bad
point never stops the sweep.
"""

from __future__ import annotations

import fnmatch
import logging
import math
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel, ValidationError

from inpipe_design.config.schema import DesignConfig
from inpipe_design.errors import InpipeError
from inpipe_design.pipeline.design import run_step, step_spec, steps_with_needs
from inpipe_design.pipeline.result import StepResult
from inpipe_design.sim.batch_facts import BATCH_FACTS
from inpipe_design.sweep.keys import ConfigLeaf, unit_suffix
from inpipe_design.sweep.points import SweepPoint
from inpipe_design.verify.margins import Margin, margin_column

_log = logging.getLogger(__name__)

__all__ = [
    "SweepContext",
    "evaluate_batch",
    "input_column",
    "evaluate_point",
    "evaluate_chunk",
    "flatten_summary",
    "margin_columns",
]


@dataclass(frozen=True)
class SweepContext:
    """What every worker needs, small and picklable: the resolved base design, steps, record patterns."""

    base_si: dict
    base_origin: str
    steps: tuple[str, ...]
    inputs: tuple[ConfigLeaf, ...]
    record_outputs: tuple[str, ...] | None = None
    record_margins: tuple[str, ...] | None = None


def input_column(leaf: ConfigLeaf) -> str:
    """DataFrame column of a varied input, e.g. ``input.robot.mass_kg``."""
    return f"input.{leaf.key}{unit_suffix(leaf.si_unit)}"


def _set_path(data: dict, key: str, value: Any) -> None:
    """Set a dotted key path in the resolved config; a digit part indexes a list (``scenarios.0.phi0``)."""
    node: Any = data
    parts = key.split(".")
    for part in parts[:-1]:
        if isinstance(node, list):
            node = node[int(part)]
            continue
        if not isinstance(node.get(part), dict | list):
            node[part] = {}
        node = node[part]
    node[parts[-1]] = value


def _validation_message(exc: ValidationError) -> str:
    """A point's schema errors in plain words (the loader's translation of pydantic's messages)."""
    from inpipe_design.config.loader import plain_errors

    messages = []
    for loc, error, message in plain_errors(exc.errors()):
        key = ".".join(str(p) for p in loc)
        value = error.get("input")
        messages.append(f"{key}: {message}" if isinstance(value, dict) else f"{key} = {value!r}: {message}")
    return "; ".join(messages)


def _copy_tree(node: Any) -> Any:
    """Copy of nested dicts/lists of plain values (much faster than deepcopy for the resolved config)."""
    if isinstance(node, dict):
        return {k: _copy_tree(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_copy_tree(v) for v in node]
    return node


def _with_inputs(base: dict, inputs: dict[str, Any]) -> dict:
    """``base`` with the point's inputs set, copying only the containers on the inputs' key paths.

    The rest of the tree is shared with ``base`` (validation reads it and never writes it); the same as
    setting the inputs in a :func:`_copy_tree` copy, without copying the whole design per point.
    """
    data = dict(base)
    copied = {id(data)}
    for key, value in inputs.items():
        node: Any = data
        parts = key.split(".")
        for part in parts[:-1]:
            slot: Any = int(part) if isinstance(node, list) else part
            child = node[slot] if isinstance(node, list) else node.get(part)
            if not isinstance(child, dict | list):
                child = {}
            elif id(child) not in copied:
                child = dict(child) if isinstance(child, dict) else list(child)
            copied.add(id(child))
            node[slot] = child
            node = child
        node[parts[-1]] = value
    return data


#: The last base design validated, as (its resolved SI tree, the DesignConfig or None when it does not validate).
_BASE: list[tuple[dict, DesignConfig | None]] = []


def _base_config(base_si: dict) -> DesignConfig | None:
    """The base design of a sweep, validated once (per process) and kept while its sweep runs.

    Keyed by the tree's identity: a resolved tree is never changed in place (a plan that changes the base, such as
    the optimizer's repair rounds, makes a new tree), and the cache holds the tree, so its identity is not reused.
    """
    if _BASE and _BASE[0][0] is base_si:
        return _BASE[0][1]
    try:
        config = DesignConfig.model_validate(base_si, context={"si": True})
    except ValidationError:  # every point then validates in full and reports its own errors
        config = None
    _BASE[:] = [(base_si, config)]
    return config


def _validated_node(value: Any, raw: Any, validated: Any) -> Any:
    """``value`` (a node of a point's tree) with every section it shares with the base (``raw``) replaced by the
    base's validated section (``validated``), which pydantic takes as it is (``revalidate_instances='never'``).

    A section on an input's key path stays a dict and is validated again with the point's value: its range and
    cross-field checks (``model_validator``) run as for a whole tree. The schema has no check across sections
    (no validator on ``DesignConfig``), so a section the point leaves alone validates as it did in the base.
    """
    if isinstance(validated, BaseModel) and isinstance(value, dict) and isinstance(raw, dict):
        if value is raw:
            return validated
        return {key: _validated_node(child, raw.get(key), getattr(validated, key, None))
                for key, child in value.items()}
    if isinstance(value, list) and isinstance(raw, list) and isinstance(validated, list) \
            and len(value) == len(raw) == len(validated):
        if value is raw and all(isinstance(item, BaseModel) for item in validated):
            return list(validated)  # a list of sections no input touches (the scenarios)
        return [_validated_node(child, raw_child, validated_child)
                for child, raw_child, validated_child in zip(value, raw, validated, strict=True)]
    return value


def point_config(context: SweepContext, point: SweepPoint) -> DesignConfig:
    """The resolved design of one point; a value outside the schema's range raises ValidationError.

    Equal to validating the base tree with the point's inputs set (``context={"si": True}``), and it is that,
    except that the sections the inputs leave alone come validated from the base (:func:`_validated_node`).
    """
    data = _with_inputs(context.base_si, point.inputs)
    base = _base_config(context.base_si)
    if base is not None:
        data = _validated_node(data, context.base_si, base)
    config = DesignConfig.model_validate(data, context={"si": True})
    config._origin = f"{context.base_origin} (sweep point {point.index})"
    return config


def _scalar(value: Any) -> bool:
    return isinstance(value, bool | int | float | str) or value is None


_SCALAR_TYPES = frozenset({float, int, str, bool, type(None)})

# Keys a summary may carry that are not outputs: margins (own columns) and calculation-sheet steps.
_NOT_OUTPUTS = frozenset({"margins", "steps"})


def _named_records(value: Any) -> bool:
    if not isinstance(value, list) or not value or not all(isinstance(v, dict) and "name" in v for v in value):
        return False
    names = [str(v["name"]) for v in value]
    return len(set(names)) == len(names)


def flatten_summary(prefix: str, summary: dict, out: dict[str, Any]) -> None:
    """Scalars of a step summary as ``step.key``: nested dicts joined with dots; a list of named records
    (``scenarios: [{name: exp-1, metrics: {...}}, ...]``) by name (``simulate.scenarios.exp-1.metrics...``);
    other lists (curves, matrices) are not scalars and are left out, and so are embedded ``margins``
    (the sweep records every margin in its own columns)."""
    for key, value in summary.items():
        if key in _NOT_OUTPUTS:
            continue
        name = f"{prefix}.{key}"
        if type(value) in _SCALAR_TYPES:  # the common case first (same outcome as the checks below)
            out[name] = value
        elif isinstance(value, dict):
            flatten_summary(name, value, out)
        elif _named_records(value):
            for record in value:
                flatten_summary(f"{name}.{record['name']}", {k: v for k, v in record.items() if k != "name"}, out)
        elif _scalar(value):
            out[name] = value
        elif hasattr(value, "item") and getattr(value, "ndim", 1) == 0:  # numpy scalar
            out[name] = value.item()


def margin_columns(margin: Margin) -> dict[str, Any]:
    """Columns of one margin: value and limit in its unit, the safety ratio (>= 1 passes), passed."""
    suffix = unit_suffix(margin.unit)
    ratio = margin.ratio
    return {
        margin_column(margin.name, "value", suffix): margin.value,
        margin_column(margin.name, "limit", suffix): margin.limit,
        margin_column(margin.name, "ratio"): ratio if math.isfinite(ratio) else math.nan,
        margin_column(margin.name, "passed"): margin.passed,
    }


def _wanted(name: str, patterns: tuple[str, ...] | None) -> bool:
    return patterns is None or any(fnmatch.fnmatchcase(name, p) for p in patterns)


def _record(context: SweepContext, done: dict[str, StepResult], row: dict[str, Any]) -> list[Margin]:
    margins: list[Margin] = []
    for step_name, result in done.items():
        outputs: dict[str, Any] = {}
        flatten_summary(step_name, result.summary, outputs)
        integrator = result.summary.get("integrator") if isinstance(result.summary, dict) else None
        if isinstance(integrator, dict):  # facts of the batch the point ran in, not of the point
            for fact in BATCH_FACTS & set(integrator):
                outputs.pop(f"{step_name}.integrator.{fact}", None)
        if context.record_outputs is None:  # record everything (the default): no pattern to match per key
            row.update({f"output.{k}": v for k, v in outputs.items()})
        else:
            row.update({f"output.{k}": v for k, v in outputs.items() if _wanted(k, context.record_outputs)})
        for margin in result.margins:
            margins.append(margin)
            if _wanted(margin.name, context.record_margins):
                row.update(margin_columns(margin))
    return margins


def evaluate_point(context: SweepContext, point: SweepPoint) -> dict[str, Any]:
    """One row: identity, inputs, recorded outputs and margins, ``passed``, ``feasible`` and ``error``."""
    row: dict[str, Any] = {"point_index": point.index, "point_id": point.point_id,
                           "grid_index": point.grid_index, "sample": point.sample}
    for leaf in context.inputs:
        row[input_column(leaf)] = point.inputs.get(leaf.key)
    error = ""
    margins: list[Margin] = []
    done: dict[str, StepResult] = {}
    current = "config"
    try:
        config = point_config(context, point)
        for current in steps_with_needs(context.steps):
            done[current] = run_step(step_spec(current), config, done)
    except ValidationError as exc:
        error = f"config: {_validation_message(exc)}"
    except InpipeError as exc:
        error = f"{current}: {exc}"
    except Exception as exc:  # a bug in a step must not stop the other points; the row says what happened
        error = f"{current}: internal error: {type(exc).__name__}: {exc}"
    margins = _record(context, done, row)
    failed = [m.name for m in margins if not m.passed]
    row["feasible"] = not error
    row["passed"] = not error and not failed
    row["failed_margins"] = ",".join(failed)
    row["error"] = error
    return row


def _identity(context: SweepContext, point: SweepPoint) -> dict[str, Any]:
    row: dict[str, Any] = {"point_index": point.index, "point_id": point.point_id,
                           "grid_index": point.grid_index, "sample": point.sample}
    for leaf in context.inputs:
        row[input_column(leaf)] = point.inputs.get(leaf.key)
    return row


def _finish(context: SweepContext, row: dict[str, Any], done: dict[str, StepResult], error: str) -> dict[str, Any]:
    margins = _record(context, done, row)
    failed = [m.name for m in margins if not m.passed]
    row["feasible"] = not error
    row["passed"] = not error and not failed
    row["failed_margins"] = ",".join(failed)
    row["error"] = error
    return row


def _error_text(step: str, exc: BaseException) -> str:
    """A step's exception as the row's ``error`` (the words of :func:`evaluate_point`)."""
    if isinstance(exc, ValidationError):
        return f"config: {_validation_message(exc)}"
    if isinstance(exc, InpipeError):
        return f"{step}: {exc}"
    return f"{step}: internal error: {type(exc).__name__}: {exc}"


def evaluate_batch(context: SweepContext, points: list[SweepPoint]) -> list[dict[str, Any]]:
    """The rows of :func:`evaluate_point` for a batch of points, the steps run by ``pipeline.batch``.

    The algebraic steps (drag, spring, battery, motor) run vectorized over the batch; the others point by
    point. Each row equals the row :func:`evaluate_point` gives (tests/batch_steps_test.py).
    """
    from inpipe_design.pipeline.batch import run_steps_batch

    rows, configs, valid = [], [], []
    for point in points:
        row = _identity(context, point)
        rows.append(row)
        try:
            configs.append(point_config(context, point))
            valid.append(len(rows) - 1)
        except ValidationError as exc:
            _finish(context, row, {}, f"config: {_validation_message(exc)}")
        except Exception as exc:  # as evaluate_point: the row says what happened
            _finish(context, row, {}, _error_text("config", exc))
    for k, outcome in zip(valid, run_steps_batch(configs, context.steps), strict=True):
        error = "" if outcome.ok else _error_text(outcome.failed_step, outcome.error)
        _finish(context, rows[k], outcome.results, error)
    return rows


def evaluate_chunk(context: SweepContext, points: list[SweepPoint]) -> list[dict[str, Any]]:
    """Rows of a chunk of points (the unit of work shipped to a process or a Dask worker): one batch."""
    if len(points) == 1:
        return [evaluate_point(context, points[0])]
    try:
        return evaluate_batch(context, points)
    except Exception:  # a bug of the batched path must not lose the chunk: the points go one by one
        _log.warning("warning: the batched steps failed on a chunk of %d points; evaluating them one by one",
                     len(points), exc_info=True)
        return [evaluate_point(context, point) for point in points]
