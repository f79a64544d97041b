"""Optimization spec files: YAML -> pydantic check of the shape -> :class:`OptimizePlan` with SI values.

A spec names a base design (as a sweep spec does), fixed ``set`` overrides, continuous ``variables`` with
bounds, discrete ``choices``, an ``objective`` (a dotted path into a step's JSON, or ``min_margin_ratio``),
``constraints``, the ``steps`` evaluated per candidate and the ``verify`` run of the optimum (docs/optimize.md).
Errors are the sweep spec's: one line naming the file, line, key and what is allowed (exit 2).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from inpipe_design.config.fields import SafeName, shown_value
from inpipe_design.config.files import check_input_file
from inpipe_design.config.loader import config_from_raw, config_to_si_dict, load_raw, parse_override
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.design import STEP_ORDER, steps_with_needs
from inpipe_design.sweep.keys import ConfigLeaf
from inpipe_design.sweep.spec import (
    ALL_STEPS,
    _check_reachable,
    _format_validation,
    _leaf,
    _parse,
    _resolve_base,
    _resolve_steps,
    _where,
)

__all__ = ["OptimizeSpec", "VariablePlan", "ChoicePlan", "OutputBound", "OptimizePlan", "MIN_MARGIN_RATIO",
           "ALL_MARGINS", "METHODS", "load_optimize_spec", "optimize_plan_from_raw"]

#: ``objective: {maximize: min_margin_ratio}``: the smallest ratio of the constrained margins.
MIN_MARGIN_RATIO = "min_margin_ratio"
#: ``constraints: all_margins``: every margin of the evaluated steps must have a ratio >= 1.
ALL_MARGINS = "all_margins"
METHODS = ("auto", "slsqp", "differential_evolution")
#: Default and largest cap of the evaluations of one run.
DEFAULT_MAX_EVALUATIONS = 20_000
MAX_EVALUATIONS_LIMIT = 1_000_000


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Bounds(_Strict):
    low: str | float
    high: str | float


class Objective(_Strict):
    minimize: str | None = None
    maximize: str | None = None

    @model_validator(mode="after")
    def _one_of(self) -> Objective:
        if (self.minimize is None) == (self.maximize is None):
            raise ValueError("give exactly one of 'minimize: <step>.<key>' or 'maximize: <step>.<key>' "
                             f"(or '{MIN_MARGIN_RATIO}')")
        return self


class OutputConstraint(_Strict):
    """An extra constraint on a step output: ``{output: spring.spring_design.outer_coil_diameter_m, max: "45 mm"}``."""

    output: str
    # Any: a bound pydantic cannot take as a float (an int past float range) is named by _plain_number, not
    # reported as the union's other branch ('all_margins')
    min: Any = None
    max: Any = None

    @model_validator(mode="after")
    def _a_bound(self) -> OutputConstraint:
        if self.min is None and self.max is None:
            raise ValueError("give 'min' and/or 'max' for the output")
        return self


class OptimizeSpec(_Strict):
    name: SafeName | None = None
    description: str = ""
    base: str | None = None
    set: dict[str, Any] = Field(default_factory=dict)
    variables: dict[str, Bounds] = Field(default_factory=dict)
    choices: dict[str, list[Any]] = Field(default_factory=dict)
    objective: Objective
    constraints: Literal["all_margins"] | list[str | OutputConstraint] = ALL_MARGINS
    steps: list[str] = Field(default_factory=lambda: ["spring"], min_length=1)
    verify: Literal["design", "none"] | list[str] = "design"
    repair: Literal["line_search", "none"] = "line_search"
    method: Literal["auto", "slsqp", "differential_evolution"] = "auto"
    seed: int = Field(default=0, ge=0)
    max_evaluations: int = Field(default=DEFAULT_MAX_EVALUATIONS, ge=10, le=MAX_EVALUATIONS_LIMIT)

    @model_validator(mode="after")
    def _something_to_vary(self) -> OptimizeSpec:
        if not self.variables and not self.choices:
            raise ValueError("an optimization needs 'variables' (continuous, {low, high}) and/or 'choices' "
                             "(discrete lists)")
        for key, values in self.choices.items():
            if not values:
                raise ValueError(f"choices.{key}: give at least one value")
        return self


@dataclass(frozen=True)
class VariablePlan:
    """A continuous variable: its config leaf and bounds in SI."""

    leaf: ConfigLeaf
    low: float
    high: float
    #: The spec's text of the bounds (for messages and the docs), e.g. ("0 mm", "30 mm").
    shown: tuple[str, str] = ("", "")


@dataclass(frozen=True)
class ChoicePlan:
    """A discrete variable: its config leaf and the allowed values (SI floats for a quantity)."""

    leaf: ConfigLeaf
    values: tuple[Any, ...]
    shown: tuple[str, ...] = ()


@dataclass(frozen=True)
class OutputBound:
    """``output >= min`` and/or ``output <= max`` on a step output (SI)."""

    output: str
    low: float | None
    high: float | None


@dataclass
class OptimizePlan:
    """A checked optimization: base design, fixed overrides, variables, objective, constraints, steps."""

    name: str
    origin: str
    base_origin: str
    base_raw: dict
    fixed: dict
    base_si: dict
    variables: tuple[VariablePlan, ...]
    choices: tuple[ChoicePlan, ...]
    objective: str
    sense: Literal["minimize", "maximize"]
    margin_patterns: tuple[str, ...]
    output_bounds: tuple[OutputBound, ...]
    steps: tuple[str, ...]
    verify: tuple[str, ...] | None
    method: str
    seed: int
    max_evaluations: int
    description: str = ""
    lines: dict = field(default_factory=dict, repr=False)
    #: When the optimum fails its verify run: ``line_search`` walks back toward the start (optimize/repair.py).
    repair: str = "line_search"

    @property
    def keys(self) -> tuple[str, ...]:
        """Every optimized config key, continuous first."""
        return tuple(v.leaf.key for v in self.variables) + tuple(c.leaf.key for c in self.choices)

    @property
    def leaves(self) -> tuple[ConfigLeaf, ...]:
        return tuple(v.leaf for v in self.variables) + tuple(c.leaf for c in self.choices)


def _check_objective_path(path: str, steps: tuple[str, ...], where: str, label: str) -> None:
    if path == MIN_MARGIN_RATIO:
        return
    head = path.split(".")[0]
    running = steps_with_needs(steps)
    if "." not in path or head not in running:
        raise ConfigError(f"{where}: {label} = {path!r}: expected <step>.<key> of a step this run evaluates "
                          f"({', '.join(running)}), e.g. 'spring.peak_spring_force_N', or '{MIN_MARGIN_RATIO}'")


def optimize_plan_from_raw(raw: dict, *, origin: str = "<optimize>", lines: dict | None = None,
                           spec_path: Path | None = None) -> OptimizePlan:
    """Check a raw optimization spec and resolve it (base design, units, steps) into an :class:`OptimizePlan`."""
    lines = lines or {}
    try:
        spec = OptimizeSpec.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(_format_validation(exc, origin, lines, raw)) from None

    steps = _resolve_steps(spec.steps, origin, lines)
    verify: tuple[str, ...] | None
    if spec.verify == "none":
        verify = None
    elif spec.verify == ALL_STEPS or (isinstance(spec.verify, list) and ALL_STEPS in spec.verify):
        verify = tuple(STEP_ORDER)
    elif not spec.verify:
        raise ConfigError(f"{_where(origin, lines, ('verify',))}: verify = []: names no step, so the optimum would "
                          f"pass a check of nothing; give 'design' (every step), 'none' or a list of: "
                          f"{', '.join(STEP_ORDER)}")
    else:
        unknown = [n for n in spec.verify if n not in STEP_ORDER]
        if unknown:
            raise ConfigError(f"{_where(origin, lines, ('verify',))}: verify = {spec.verify!r}: unknown step "
                              f"'{unknown[0]}'; give 'design' (every step), 'none' or a list of: "
                              f"{', '.join(STEP_ORDER)}")
        verify = tuple(n for n in STEP_ORDER if n in spec.verify)
    base_path = _resolve_base(spec.base, spec_path)
    base_raw, base_lines = load_raw(base_path)
    varied = set(spec.variables) | set(spec.choices)
    for key in spec.set:
        if key in varied:
            raise ConfigError(f"{_where(origin, lines, ('set', key))}: set.{key}: also optimized; "
                              f"set a key or optimize it, not both")
    for key in spec.variables:
        if key in spec.choices:
            raise ConfigError(f"{_where(origin, lines, ('choices', key))}: choices.{key}: also a continuous "
                              f"variable; give it in one place only")
    try:
        base_config = config_from_raw(base_raw, origin=str(base_path), lines=base_lines,
                                      overrides=list(spec.set.items()))
    except ConfigError as exc:
        if not spec.set:
            raise
        raise ConfigError(f"{_where(origin, lines, ('set',))}: set (on base {base_path}): {exc}") from None
    base_si = config_to_si_dict(base_config)

    variables = []
    for key, bounds in spec.variables.items():
        where = _where(origin, lines, ("variables", key))
        label = f"variables.{key}"
        leaf = _leaf(key, where, label)
        if not leaf.numeric:
            raise ConfigError(f"{where}: {label}: '{key}' is not a physical quantity; list its values under "
                              f"'choices' instead")
        _check_reachable(leaf, base_si, where, label)
        low = _parse(leaf, bounds.low, where, f"{label}.low")
        high = _parse(leaf, bounds.high, where, f"{label}.high")
        if not high > low:
            raise ConfigError(f"{where}: {label}: high ({high:.6g} {leaf.si_unit}) must be greater than low "
                              f"({low:.6g} {leaf.si_unit})")
        for end, value in (("low", low), ("high", high)):
            _check_allowed(base_si, key, value, where, f"{label}.{end}", leaf.si_unit)
        variables.append(VariablePlan(leaf, low, high, (str(bounds.low), str(bounds.high))))

    choices = []
    for key, values in spec.choices.items():
        where = _where(origin, lines, ("choices", key))
        label = f"choices.{key}"
        leaf = _leaf(key, where, label)
        _check_reachable(leaf, base_si, where, label)
        parsed = tuple(_parse(leaf, v, where, f"{label}[{i}]") for i, v in enumerate(values))
        for i, value in enumerate(parsed):
            _check_allowed(base_si, key, value, where, f"{label}[{i}]", leaf.si_unit if leaf.numeric else "")
        if len(set(map(repr, parsed))) != len(parsed):
            raise ConfigError(f"{where}: {label}: a value is listed twice")
        choices.append(ChoicePlan(leaf, parsed, tuple(str(v) for v in values)))

    objective_where = _where(origin, lines, ("objective",))
    sense = "minimize" if spec.objective.minimize is not None else "maximize"
    objective = spec.objective.minimize if sense == "minimize" else spec.objective.maximize
    _check_objective_path(objective, steps, objective_where, f"objective.{sense}")

    if spec.constraints == [] and objective == MIN_MARGIN_RATIO:
        raise ConfigError(f"{_where(origin, lines, ('constraints',))}: constraints = []: the objective "
                          f"{MIN_MARGIN_RATIO} is the smallest ratio of the constrained margins, and there are none; "
                          f"give margin names or '{ALL_MARGINS}'")
    patterns: list[str] = []
    bounds_out: list[OutputBound] = []
    items = [ALL_MARGINS] if spec.constraints == ALL_MARGINS else list(spec.constraints)
    for index, item in enumerate(items):
        where = _where(origin, lines, ("constraints", index) if spec.constraints != ALL_MARGINS else ("constraints",))
        if isinstance(item, str):
            patterns.append("*" if item == ALL_MARGINS else item)
            continue
        _check_objective_path(item.output, steps, where, f"constraints[{index}].output")
        if item.output == MIN_MARGIN_RATIO:
            raise ConfigError(f"{where}: constraints[{index}].output: give a step output; margins are "
                              f"constrained by name (e.g. 'spring.rolling_margin')")
        low = _plain_number(item.min, where, f"constraints[{index}].min", item.output)
        high = _plain_number(item.max, where, f"constraints[{index}].max", item.output)
        bounds_out.append(OutputBound(item.output, low, high))

    name = spec.name or (spec_path.stem if spec_path is not None else "optimize")
    return OptimizePlan(
        name=name, origin=origin, base_origin=str(base_path), base_raw=base_raw, fixed=dict(spec.set),
        base_si=base_si, variables=tuple(variables), choices=tuple(choices), objective=objective, sense=sense,
        margin_patterns=tuple(patterns), output_bounds=tuple(bounds_out), steps=steps, verify=verify,
        method=spec.method, seed=spec.seed, max_evaluations=spec.max_evaluations, description=spec.description,
        lines=lines, repair=spec.repair,
    )


def _check_allowed(base_si: dict, key: str, value: Any, where: str, label: str, unit: str) -> None:
    """A bound or choice the design file's schema refuses would only fail when the optimum is written, after the
    whole search: refuse it now, with the schema's reason."""
    from pydantic import ValidationError

    from inpipe_design.config.loader import plain_errors
    from inpipe_design.config.schema import DesignConfig

    data = copy.deepcopy(base_si)
    node: Any = data
    parts = key.split(".")
    for part in parts[:-1]:
        node = node[int(part)] if isinstance(node, list) else node[part]
    node[int(parts[-1]) if isinstance(node, list) else parts[-1]] = value
    try:
        DesignConfig.model_validate(data, context={"si": True})
    except ValidationError as exc:
        # only the key's own range: a relation between keys may hold again once the other variables move too
        own = [msg for loc, _, msg in plain_errors(exc.errors(), data) if ".".join(map(str, loc)) == key]
        if not own:
            return
        reason = own[0]
        shown = f"{value:.6g} {unit}".rstrip() if isinstance(value, float) else shown_value(value)
        raise ConfigError(f"{where}: {label} = {shown}: {key} does not allow it ({reason})") from None


def _output_kind(output: str) -> str | None:
    """The quantity kind of a step output from its SI unit suffix (``..._m`` -> length), longest suffix first."""
    from inpipe_design.config.units import DIMENSIONS
    from inpipe_design.sweep.keys import unit_suffix

    found = [(len(unit_suffix(unit)), kind) for kind, (_, unit) in DIMENSIONS.items()
             if unit != "1" and output.endswith(unit_suffix(unit))]
    return max(found)[1] if found else None


def _plain_number(value: Any, where: str, label: str, output: str) -> float | None:
    """A bound on an output in its SI unit: a bare number, or a quantity of the kind its unit suffix names."""
    if value is None:
        return None
    if isinstance(value, int | float) and not isinstance(value, bool):
        try:
            number = float(value)
        except OverflowError:  # an int of hundreds of digits
            raise ConfigError(f"{where}: {label} = {shown_value(value)}: out of float range (at most about "
                              "1.8e308)") from None
        if not math.isfinite(number):  # a NaN bound would hold never (min) or always (max), silently
            raise ConfigError(f"{where}: {label} = {shown_value(value)}: not a finite number; give a finite bound "
                              "in the output's SI unit")
        return number
    if not isinstance(value, str):
        raise ConfigError(f"{where}: {label} = {shown_value(value)}: give a number in the output's SI unit, or a "
                          "quantity with its unit")
    from inpipe_design.config.units import UnitParseError, parse_quantity

    kind = _output_kind(output)
    if kind is None:
        raise ConfigError(f"{where}: {label} = {shown_value(value)}: '{output}' has no unit suffix; give a bare "
                          "number")
    try:
        return parse_quantity(value, kind)
    except UnitParseError as exc:
        raise ConfigError(f"{where}: {label} = {shown_value(value)}: {exc}") from None


def load_optimize_spec(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> OptimizePlan:
    """Read and check an optimization spec; ``overrides`` (``--set key=value``) join its ``set`` section."""
    path = Path(path)
    check_input_file(path, "optimization spec")
    if not path.is_file():
        raise ConfigError(f"{path}: no such optimization spec")
    raw, lines = load_raw(path)
    if overrides:
        fixed = dict(raw.get("set") or {}) if isinstance(raw.get("set") or {}, dict) else {}
        for text in overrides:
            key, value = parse_override(text)
            fixed[key] = value
        raw = {**raw, "set": fixed}
    return optimize_plan_from_raw(raw, origin=str(path), lines=lines, spec_path=path)
