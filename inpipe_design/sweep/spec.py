"""Sweep spec files: YAML -> pydantic check of the shape -> :class:`SweepPlan` with SI values.

A spec names a base design, the steps to run, a grid over config key paths and/or Monte Carlo draws,
and what to record (docs/sweeps.md). Errors come out like design-file errors: one line per problem
naming the file, line, key and what is allowed (:class:`~inpipe_design.errors.ConfigError`, exit 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from inpipe_design.config.fields import SafeName, shown_value
from inpipe_design.config.files import check_input_file
from inpipe_design.config.loader import (
    config_from_raw,
    config_to_si_dict,
    default_config_path,
    load_raw,
    parse_override,
    plain_errors,
)
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.design import STEP_ORDER, steps_with_needs
from inpipe_design.sweep.keys import ConfigLeaf, parse_leaf_value, resolve_leaf

__all__ = [
    "ALL_STEPS",
    "SweepSpec",
    "GridAxisPlan",
    "VaryPlan",
    "MonteCarloPlan",
    "SweepPlan",
    "load_sweep_spec",
    "plan_from_raw",
]

#: ``steps: [design]`` runs every registered step.
ALL_STEPS = "design"
#: Default cap of a sweep's point count (spec key ``max_points``) and the largest cap a spec may set.
DEFAULT_MAX_POINTS = 100_000
MAX_POINTS_LIMIT = 10_000_000


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class RangeSpec(_Strict):
    """``range: {start, stop, num}``: ``num`` evenly spaced values from start to stop, both included."""

    start: str | float
    stop: str | float
    num: int = Field(ge=1, le=1_000_000)


class GridAxis(_Strict):
    """One grid axis: explicit ``values`` or an evenly spaced ``range``."""

    values: list[Any] | None = Field(default=None, min_length=1)
    range: RangeSpec | None = None

    @model_validator(mode="after")
    def _one_of(self) -> GridAxis:
        if (self.values is None) == (self.range is None):
            raise ValueError("give exactly one of 'values: [...]' or 'range: {start, stop, num}'")
        return self


class Uniform(_Strict):
    low: str | float
    high: str | float


class Normal(_Strict):
    mean: str | float
    std: str | float


class LogNormal(_Strict):
    """X = median * exp(sigma * Z), Z standard normal; sigma is the standard deviation of ln X."""

    median: str | float
    sigma: float = Field(gt=0, le=10)


class Distribution(_Strict):
    uniform: Uniform | None = None
    normal: Normal | None = None
    lognormal: LogNormal | None = None

    @model_validator(mode="after")
    def _one_of(self) -> Distribution:
        given = [name for name in ("uniform", "normal", "lognormal") if getattr(self, name) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one distribution: uniform: {low, high}, normal: {mean, std} "
                             "or lognormal: {median, sigma}")
        return self


class MonteCarlo(_Strict):
    samples: int = Field(ge=1, le=10_000_000)
    seed: int = Field(default=0, ge=0)
    method: Literal["random", "latin_hypercube"] = "random"
    vary: dict[str, Distribution] = Field(min_length=1)


class Record(_Strict):
    """Which outputs and margins to record (fnmatch patterns on ``step.key`` names); None = all."""

    outputs: list[str] | None = None
    margins: list[str] | None = None


class SweepSpec(_Strict):
    name: SafeName | None = None
    description: str = ""
    base: str | None = None
    set: dict[str, Any] = Field(default_factory=dict)
    steps: list[str] = Field(default_factory=lambda: [ALL_STEPS], min_length=1)
    grid: dict[str, GridAxis] = Field(default_factory=dict)
    combine: Literal["product", "zip"] = "product"
    montecarlo: MonteCarlo | None = None
    record: Record = Field(default_factory=Record)
    plot_outputs: list[str] = Field(default_factory=list)
    #: Result files besides results.parquet (always written): ``csv`` adds results.csv.
    outputs: list[Literal["csv"]] = Field(default_factory=list)
    max_points: int = Field(default=DEFAULT_MAX_POINTS, ge=1, le=MAX_POINTS_LIMIT)

    @model_validator(mode="after")
    def _something_to_sweep(self) -> SweepSpec:
        if not self.grid and self.montecarlo is None:
            raise ValueError("a sweep needs a 'grid' or a 'montecarlo' section (or both)")
        return self


@dataclass(frozen=True)
class GridAxisPlan:
    leaf: ConfigLeaf
    values: tuple[Any, ...]


@dataclass(frozen=True)
class VaryPlan:
    """A Monte Carlo input: distribution name and its parameters in SI (``sigma`` dimensionless)."""

    leaf: ConfigLeaf
    distribution: Literal["uniform", "normal", "lognormal"]
    params: dict[str, float]


@dataclass(frozen=True)
class MonteCarloPlan:
    samples: int
    seed: int
    method: str
    vary: tuple[VaryPlan, ...]


@dataclass
class SweepPlan:
    """A checked sweep: base design (raw; resolved SI with the fixed ``set`` overrides), steps, grid axes,
    Monte Carlo draws, record."""

    name: str
    origin: str
    base_origin: str
    base_raw: dict
    fixed: dict
    base_si: dict
    steps: tuple[str, ...]
    grid: tuple[GridAxisPlan, ...]
    combine: str
    montecarlo: MonteCarloPlan | None
    record_outputs: tuple[str, ...] | None
    record_margins: tuple[str, ...] | None
    description: str = ""
    plot_outputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    lines: dict = field(default_factory=dict, repr=False)

    @property
    def inputs(self) -> tuple[ConfigLeaf, ...]:
        """Every varied config leaf, grid axes first."""
        mc = tuple(v.leaf for v in self.montecarlo.vary) if self.montecarlo else ()
        return tuple(axis.leaf for axis in self.grid) + mc


def _where(origin: str, lines: dict, loc: tuple) -> str:
    for cut in range(len(loc), 0, -1):
        if loc[:cut] in lines:
            return f"{origin}:{lines[loc[:cut]]}"
    return origin


def _format_validation(exc: ValidationError, origin: str, lines: dict, raw: Any = None) -> str:
    messages = []
    for loc, error, msg in plain_errors(exc.errors(), raw):
        key = ".".join(str(p) for p in loc) or "<top level>"
        if error["type"] == "extra_forbidden":
            text = f"unknown key '{key}'"
        elif error["type"] == "missing":
            text = f"missing key '{key}'"
        elif isinstance(error.get("input"), dict | list):
            text = f"{key}: {msg}"
        else:
            text = f"{key} = {shown_value(error.get('input'))}: {msg}"
        messages.append(f"{_where(origin, lines, loc)}: {text}")
    return "\n".join(messages)


def _resolve_base(base: str | None, spec_path: Path | None) -> Path:
    if base is None:
        return default_config_path()
    candidate = Path(base)
    if candidate.is_absolute() or candidate.is_file() or spec_path is None:
        return candidate
    # Relative to the working directory first (as in the example), then to the spec's folder.
    beside = spec_path.parent / candidate
    return beside if beside.is_file() else candidate


def _parse(leaf: ConfigLeaf, value: Any, where: str, key: str) -> Any:
    try:
        return parse_leaf_value(leaf, value)
    except ValueError as exc:
        raise ConfigError(f"{where}: {key} = {shown_value(value)}: {exc}") from None


def _check_reachable(leaf: ConfigLeaf, base_si: dict, where: str, key: str) -> None:
    """The base design must have every section (and list item) above a varied leaf."""
    node: Any = base_si
    parts = leaf.key.split(".")
    for depth, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            node = node[int(part)] if int(part) < len(node) else None
        else:
            node = node.get(part) if isinstance(node, dict) else None
        if node is None:
            section = ".".join(parts[: depth + 1])
            raise ConfigError(f"{where}: {key}: the base design has no '{section}' to vary '{leaf.key}' in; "
                              f"add it to the base design (or with the spec's 'set' section)")


def plan_from_raw(raw: dict, *, origin: str = "<sweep>", lines: dict | None = None,
                  spec_path: Path | None = None) -> SweepPlan:
    """Check a raw sweep spec and resolve it (base design, units, steps) into a :class:`SweepPlan`."""
    lines = lines or {}
    try:
        spec = SweepSpec.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(_format_validation(exc, origin, lines, raw)) from None
    _check_point_count(spec, origin, lines)

    steps = _resolve_steps(spec.steps, origin, lines)
    base_path = _resolve_base(spec.base, spec_path)
    base_raw, base_lines = load_raw(base_path)
    for key in spec.set:
        if key in spec.grid or (spec.montecarlo is not None and key in spec.montecarlo.vary):
            raise ConfigError(f"{_where(origin, lines, ('set', key))}: set.{key}: also varied; "
                              f"set a key or vary it, not both")
    try:
        base_config = config_from_raw(base_raw, origin=str(base_path), lines=base_lines,
                                      overrides=list(spec.set.items()))
    except ConfigError as exc:
        if not spec.set:
            raise
        raise ConfigError(f"{_where(origin, lines, ('set',))}: set (on base {base_path}): {exc}") from None
    base_si = config_to_si_dict(base_config)

    seen: dict[str, str] = {}
    grid = []
    for key, axis in spec.grid.items():
        where = _where(origin, lines, ("grid", key))
        leaf = _leaf(key, where, f"grid.{key}")
        _check_reachable(leaf, base_si, where, f"grid.{key}")
        seen[key] = "grid"
        if axis.values is not None:
            values = tuple(_parse(leaf, v, where, f"grid.{key}.values[{i}]") for i, v in enumerate(axis.values))
        else:
            if not leaf.numeric:
                raise ConfigError(f"{where}: grid.{key}.range: '{key}' is not a physical quantity; "
                                  f"list its values instead")
            start = _parse(leaf, axis.range.start, where, f"grid.{key}.range.start")
            stop = _parse(leaf, axis.range.stop, where, f"grid.{key}.range.stop")
            num = axis.range.num
            values = _spaced(start, stop, num)
            if not all(math.isfinite(v) for v in values):
                raise ConfigError(f"{where}: grid.{key}.range: the values from {start:.6g} to {stop:.6g} "
                                  f"{leaf.si_unit} are not all finite numbers")
        _check_distinct(values, leaf, where, f"grid.{key}" + (".values" if axis.values is not None else ".range"))
        grid.append(GridAxisPlan(leaf, values))
    if spec.combine == "zip" and grid:
        lengths = {axis.leaf.key: len(axis.values) for axis in grid}
        if len(set(lengths.values())) > 1:
            shown = ", ".join(f"{k}: {n}" for k, n in lengths.items())
            raise ConfigError(f"{_where(origin, lines, ('combine',))}: combine = 'zip' needs grid axes of equal "
                              f"length, got {shown}")

    montecarlo = None
    if spec.montecarlo is not None:
        vary = []
        for key, dist in spec.montecarlo.vary.items():
            where = _where(origin, lines, ("montecarlo", "vary", key))
            label = f"montecarlo.vary.{key}"
            leaf = _leaf(key, where, label)
            if not leaf.numeric:
                raise ConfigError(f"{where}: {label}: '{key}' is not a physical quantity and cannot be drawn "
                                  f"from a distribution; put it in the grid")
            if key in seen:
                raise ConfigError(f"{where}: {label}: '{key}' is also a grid axis; vary it in one place only")
            _check_reachable(leaf, base_si, where, label)
            seen[key] = "montecarlo"
            vary.append(_vary_plan(leaf, dist, where, label))
        mc = spec.montecarlo
        montecarlo = MonteCarloPlan(mc.samples, mc.seed, mc.method, tuple(vary))

    _check_record(spec.record, steps, origin, lines)
    running = steps_with_needs(steps)
    for index, output in enumerate(spec.plot_outputs):
        where = _where(origin, lines, ("plot_outputs",))
        if output.split(".")[0] not in STEP_ORDER or "." not in output:
            raise ConfigError(f"{where}: plot_outputs[{index}] = {output!r}: expected <step>.<summary key>, "
                              f"e.g. 'battery.duration_h'; steps: {', '.join(STEP_ORDER)}")
        if output.split(".")[0] not in running:  # its column would never exist: no figure, and no word of it
            raise ConfigError(f"{where}: plot_outputs[{index}] = {output!r}: the step "
                              f"'{output.split('.')[0]}' is not evaluated by this sweep (steps: {', '.join(running)})")
        if spec.record.outputs is not None and not _recorded(output, spec.record.outputs):
            raise ConfigError(f"{where}: plot_outputs[{index}] = {output!r}: not recorded (record.outputs: "
                              f"{', '.join(spec.record.outputs) or 'none'}); add it there to plot it")
    name = spec.name or (spec_path.stem if spec_path is not None else "sweep")
    return SweepPlan(
        name=name, origin=origin, base_origin=str(base_path), base_raw=base_raw, fixed=dict(spec.set),
        base_si=base_si,
        steps=steps, grid=tuple(grid), combine=spec.combine, montecarlo=montecarlo,
        record_outputs=tuple(spec.record.outputs) if spec.record.outputs is not None else None,
        record_margins=tuple(spec.record.margins) if spec.record.margins is not None else None,
        description=spec.description, plot_outputs=tuple(spec.plot_outputs), outputs=tuple(spec.outputs),
        lines=lines,
    )


def _check_point_count(spec: SweepSpec, origin: str, lines: dict) -> None:
    """Refuse a sweep of more than ``max_points`` points, counted from the axis lengths before any grid exists."""
    lengths = [len(axis.values) if axis.values is not None else axis.range.num for axis in spec.grid.values()]
    grid = (max(lengths) if spec.combine == "zip" else math.prod(lengths)) if lengths else 1
    count = grid * (spec.montecarlo.samples if spec.montecarlo is not None else 1)
    if count > spec.max_points:
        shown = f"{count:,}" if count < 10**30 else f"about 1e{len(str(count)) - 1}"
        at = ("max_points",) if "max_points" in spec.model_fields_set else ("grid",) if spec.grid else ("montecarlo",)
        raise ConfigError(f"{_where(origin, lines, at)}: the sweep has {shown} points, more than max_points = "
                          f"{spec.max_points:,}; reduce the grid or the samples, or raise max_points "
                          f"(at most {MAX_POINTS_LIMIT:,})")


def _leaf(key: str, where: str, label: str) -> ConfigLeaf:
    try:
        return resolve_leaf(key)
    except ValueError as exc:
        raise ConfigError(f"{where}: {label}: {exc}") from None


def _resolve_steps(names: list[str], origin: str, lines: dict) -> tuple[str, ...]:
    if ALL_STEPS in names:
        return tuple(STEP_ORDER)
    unknown = [n for n in names if n not in STEP_ORDER]
    if unknown:
        raise ConfigError(f"{_where(origin, lines, ('steps',))}: steps = {names!r}: unknown step "
                          f"'{unknown[0]}'; steps: {', '.join(STEP_ORDER)} (or '{ALL_STEPS}' for all)")
    return tuple(n for n in STEP_ORDER if n in names)


def _spaced(start: float, stop: float, num: int) -> tuple[float, ...]:
    """``num`` evenly spaced values from ``start`` to ``stop``, both included; the weighted form where the span
    itself overflows (1e308 to -1e308)."""
    if num == 1:
        return (start,)
    span = stop - start
    if math.isfinite(span):
        inner = [start + span * i / (num - 1) for i in range(1, num - 1)]
    else:
        inner = [start * (1 - i / (num - 1)) + stop * (i / (num - 1)) for i in range(1, num - 1)]
    low, high = min(start, stop), max(start, stop)
    return (start, *(min(max(v, low), high) for v in inner), stop)  # the ends exactly as given


def _check_distinct(values: tuple, leaf: ConfigLeaf, where: str, label: str) -> None:
    """A value twice on one axis is one design point counted twice (its row is reused as if it were stored)."""
    seen: dict[str, int] = {}
    for index, value in enumerate(values):
        if repr(value) in seen:
            unit = f" {leaf.si_unit}" if leaf.si_unit != "1" else ""
            shown = f"{value:.6g}{unit}" if isinstance(value, float) else repr(value)
            raise ConfigError(f"{where}: {label}: the value {shown} comes twice (items {seen[repr(value)]} and "
                              f"{index}); each value of an axis once")
        seen[repr(value)] = index


def _recorded(output: str, patterns: list[str]) -> bool:
    import fnmatch

    return any(fnmatch.fnmatchcase(output, pattern) for pattern in patterns)


def _check_record(record: Record, steps: tuple[str, ...], origin: str, lines: dict) -> None:
    """Every record pattern must be able to match something: its step part must name a step that runs."""
    import fnmatch

    running = steps_with_needs(steps)
    for section, patterns in (("outputs", record.outputs), ("margins", record.margins)):
        for index, pattern in enumerate(patterns or ()):
            head = pattern.split(".")[0]
            if not any(fnmatch.fnmatchcase(step, head) for step in running):
                raise ConfigError(f"{_where(origin, lines, ('record', section))}: record.{section}[{index}] = "
                                  f"{pattern!r}: matches no step of this sweep; names are <step>.<key> with "
                                  f"step one of {', '.join(running)}")


def _vary_plan(leaf: ConfigLeaf, dist: Distribution, where: str, label: str) -> VaryPlan:
    if dist.uniform is not None:
        low = _parse(leaf, dist.uniform.low, where, f"{label}.uniform.low")
        high = _parse(leaf, dist.uniform.high, where, f"{label}.uniform.high")
        if not high > low:
            raise ConfigError(f"{where}: {label}.uniform: high ({high:.6g} {leaf.si_unit}) must be greater than "
                              f"low ({low:.6g} {leaf.si_unit})")
        return VaryPlan(leaf, "uniform", {"low": low, "high": high})
    if dist.normal is not None:
        mean = _parse(leaf, dist.normal.mean, where, f"{label}.normal.mean")
        std = _parse_spread(leaf, dist.normal.std, where, f"{label}.normal.std")
        return VaryPlan(leaf, "normal", {"mean": mean, "std": std})
    median = _parse(leaf, dist.lognormal.median, where, f"{label}.lognormal.median")
    if not median > 0:
        raise ConfigError(f"{where}: {label}.lognormal.median = {median:.6g} {leaf.si_unit}: must be > 0")
    return VaryPlan(leaf, "lognormal", {"median": median, "sigma": float(dist.lognormal.sigma)})


def _parse_spread(leaf: ConfigLeaf, value: Any, where: str, label: str) -> float:
    """A standard deviation: a difference of the quantity, so a temperature spread is in kelvin, not degC."""
    if leaf.kind == "temperature" and isinstance(value, str) and "degC" in value.replace(" ", ""):
        raise ConfigError(f"{where}: {label} = {value!r}: give a temperature spread in K (e.g. '2 K'); "
                          f"'degC' would be read as an absolute temperature")
    std = _parse(leaf, value, where, label)
    if not (math.isfinite(std) and std > 0):
        raise ConfigError(f"{where}: {label} = {value!r}: must be > 0")
    return std


def load_sweep_spec(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> SweepPlan:
    """Read and check a sweep spec file; ``overrides`` (``--set key=value``) join its ``set`` section.

    They apply to the base design of every point, after the spec's own ``set`` values (a key in both takes the
    command line's value); a key the sweep varies cannot be set.
    """
    path = Path(path)
    check_input_file(path, "sweep spec")
    if not path.is_file():
        raise ConfigError(f"{path}: no such sweep spec")
    raw, lines = load_raw(path)
    if overrides:
        raw = _with_overrides(raw, overrides)
    return plan_from_raw(raw, origin=str(path), lines=lines, spec_path=path)


def _with_overrides(raw: dict, overrides: list[str] | tuple[str, ...]) -> dict:
    """The raw spec with ``--set`` overrides added to its ``set`` section."""
    fixed = dict(raw.get("set") or {}) if isinstance(raw.get("set") or {}, dict) else {}
    grid = raw.get("grid") if isinstance(raw.get("grid"), dict) else {}
    montecarlo = raw.get("montecarlo") if isinstance(raw.get("montecarlo"), dict) else {}
    vary = montecarlo.get("vary") if isinstance(montecarlo.get("vary"), dict) else {}
    for text in overrides:
        key, value = parse_override(text)
        if key in grid or key in vary:
            where = "grid" if key in grid else "montecarlo.vary"
            raise ConfigError(f"--set {key}: the sweep varies it ({where}.{key}); set a key or vary it, not both")
        fixed[key] = value
    return {**raw, "set": fixed}
