"""Files of an optimization: optimized.yaml, history.parquet/.csv, convergence.png, the comparison table.

``optimized.yaml`` is the base design file (its values and sources kept) with the spec's ``set`` values and the
optimized values written in, each as ``{value: "<number> <unit>", source: "inpipe optimize <spec> on <date>:
..."}`` as in configs/paper.yaml; it is checked to load as a design file before it is written.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from inpipe_design.config.loader import config_from_raw
from inpipe_design.config.units import UnitParseError, parse_quantity
from inpipe_design.optimize.evaluate import CandidateRow
from inpipe_design.optimize.solver import OptimizeResult
from inpipe_design.optimize.spec import MIN_MARGIN_RATIO, OptimizePlan
from inpipe_design.sweep.evaluate import input_column
from inpipe_design.verify.margins import margin_column

__all__ = ["in_unit_of", "design_yaml", "history_frame", "comparison_rows", "comparison_text",
           "write_comparison_pdf", "write_convergence", "OPTIMIZED_YAML", "CLOSEST_YAML", "HISTORY_NAME"]

OPTIMIZED_YAML = "optimized.yaml"
CLOSEST_YAML = "closest.yaml"
HISTORY_NAME = "history"


def _unit_of(text: str) -> str:
    """The unit part of a quantity text such as ``'30 mm'`` (empty for a bare number)."""
    parts = str(text).strip().split(None, 1)
    if len(parts) == 2:
        return parts[1]
    stripped = str(text).strip().lstrip("+-0123456789.eE")
    return stripped


def in_unit_of(value: float, example: str, kind: str | None) -> str:
    """``value`` [SI] written in the unit of ``example`` (the spec's bound, e.g. ``'30 mm'``), 6 significant digits."""
    unit = _unit_of(example)
    if not kind or not unit or kind == "temperature":
        from inpipe_design.config.units import DIMENSIONS

        si = DIMENSIONS[kind][1] if kind else "1"
        return f"{value:.6g}" if si == "1" else f"{value:.6g} {si}"
    try:
        factor = parse_quantity(f"1 {unit}", kind)
    except UnitParseError:
        return f"{value:.6g}"
    return f"{value / factor:.6g} {unit}"


def _set_raw(raw: dict, key: str, value: Any) -> None:
    node: Any = raw
    parts = key.split(".")
    for part in parts[:-1]:
        if isinstance(node, list):
            node = node[int(part)]
            continue
        if not isinstance(node.get(part), dict | list):
            node[part] = {}
        node = node[part]
    node[parts[-1]] = value


def _copy(node: Any) -> Any:
    if isinstance(node, dict):
        return {k: _copy(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_copy(v) for v in node]
    return node


def _shown_value(plan: OptimizePlan, key: str, value: Any) -> Any:
    for var in plan.variables:
        if var.leaf.key == key:
            return in_unit_of(float(value), var.shown[1], var.leaf.kind)
    for choice in plan.choices:
        if choice.leaf.key == key and value in choice.values:
            return choice.shown[choice.values.index(value)] if choice.leaf.numeric else value
    return value


def design_yaml(plan: OptimizePlan, row: CandidateRow, baseline: CandidateRow, *, date: str,
                optimum: bool = True, repaired: bool = False) -> str:
    """A design file: the base design with the spec's ``set`` and the candidate's values, each with its source
    (``repaired``: the optimum moved back toward the start point until its verify run passes, optimize/repair.py)."""
    raw = _copy(plan.base_raw)
    spec = Path(plan.origin).name
    for key, value in plan.fixed.items():
        _set_raw(raw, key, {"value": value, "source": f"inpipe optimize {spec}: fixed by the spec's 'set'"})
    objective = f"{plan.sense} {plan.objective}"
    found = (f"{objective} = {row.objective:.6g} (base design {baseline.objective:.6g})"
             if math.isfinite(row.objective) and math.isfinite(baseline.objective) else objective)
    what = "optimum" if optimum else "candidate closest to passing every constraint"
    if optimum and repaired:
        what = "optimum of the static search, moved toward the start point until its verify run passes"
    for key, value in row.overrides.items():
        _set_raw(raw, key, {"value": _shown_value(plan, key, value),
                            "source": f"inpipe optimize {spec} on {date}: {what}, {found}"})
    name = str(raw.get("name") or "design")
    raw["name"] = f"{name}-{plan.name}" if optimum else f"{name}-{plan.name}-closest"
    raw["description"] = (f"{raw.get('description') or ''} Optimized by inpipe optimize {spec} ({date}): "
                          f"{found}.").strip()
    body = yaml.safe_dump(raw, sort_keys=False, allow_unicode=True, width=120)
    config_from_raw(yaml.safe_load(body), origin=OPTIMIZED_YAML)  # must load back as a design file
    header = (f"# Written by `inpipe optimize {plan.origin}` on {date} from the base design {plan.base_origin}.\n"
              f"# The {what}: every optimized value's `source` says so; all other values are the base design's.\n")
    return header + body


def history_frame(plan: OptimizePlan, result: OptimizeResult) -> pd.DataFrame:
    """Every evaluation: index, batch, phase, variables (SI), objective, every constraint ratio, feasibility."""
    records = []
    objective_column = f"objective.{plan.objective}"
    for evaluation in result.history:
        row = evaluation.row
        record: dict[str, Any] = {"evaluation": evaluation.index, "batch": evaluation.batch, "phase": evaluation.phase}
        for leaf in plan.leaves:
            value = row.overrides.get(leaf.key, _base_value(plan, leaf.key))
            record[input_column(leaf)] = value
        record[objective_column] = row.objective
        for name in result.constraint_names:
            record[margin_column(name, "ratio")] = row.ratios.get(name, math.nan)
        record["feasible"] = bool(row.feasible)
        record["error"] = row.error
        records.append(record)
    return pd.DataFrame.from_records(records)


def _base_value(plan: OptimizePlan, key: str) -> Any:
    from inpipe_design.optimize.solver import _lookup

    return _lookup(plan.base_si, key)


def comparison_rows(plan: OptimizePlan, result: OptimizeResult) -> list[dict[str, Any]]:
    """Baseline vs optimum: the variables, the objective and every constraint ratio (>= 1 passes)."""
    base, best = result.baseline, result.best
    rows: list[dict[str, Any]] = []
    for leaf in plan.leaves:
        rows.append({"kind": "variable", "name": leaf.key, "unit": leaf.si_unit,
                     "baseline": _base_value(plan, leaf.key), "optimum": best.overrides.get(leaf.key)})
    label = plan.objective if plan.objective != MIN_MARGIN_RATIO else "min margin ratio"
    rows.append({"kind": "objective", "name": f"{plan.sense} {label}", "unit": "",
                 "baseline": _finite(base.objective), "optimum": _finite(best.objective)})
    for name in result.constraint_names:
        b, o = base.ratios.get(name), best.ratios.get(name)
        rows.append({"kind": "margin ratio", "name": name, "unit": "1", "baseline": _finite(b), "optimum": _finite(o),
                     "baseline_passed": None if b is None else bool(b >= 1.0),
                     "optimum_passed": None if o is None else bool(o >= 1.0)})
    return rows


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def _cell(value: Any, unset: str = "-") -> str:
    if value is None:
        return unset
    if isinstance(value, float):
        return f"{value:.5g}"
    return str(value)


def comparison_text(rows: list[dict[str, Any]], found: str = "optimum") -> str:
    """The comparison as an aligned text table (a failing ratio is marked FAIL); ``found`` heads the new column."""
    table = [("", "quantity", "baseline", found, "unit")]
    for row in rows:
        base = _cell(row["baseline"], "(default)" if row["kind"] == "variable" else "-")
        best = _cell(row["optimum"])
        if row["kind"] == "margin ratio":
            base += "" if row.get("baseline_passed") is not False else " FAIL"
            best += "" if row.get("optimum_passed") is not False else " FAIL"
        table.append((row["kind"], row["name"], base, best, row["unit"]))
    widths = [max(len(r[i]) for r in table) for i in range(5)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in table]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def write_comparison_pdf(rows: list[dict[str, Any]], path: Path, *, title: str, subtitle: str,
                         found: str = "optimum") -> None:
    """The comparison table on A4 pages (vector text)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.backends.backend_pdf import PdfPages

    per_page = 40
    with PdfPages(path) as pdf:
        for start in range(0, max(1, len(rows)), per_page):
            chunk = rows[start:start + per_page]
            fig = plt.figure(figsize=(8.27, 11.69))
            fig.text(0.06, 0.96, title, fontsize=13, weight="bold")
            fig.text(0.06, 0.935, subtitle, fontsize=8)
            cells = []
            colors = []
            for row in chunk:
                base, best = _cell(row["baseline"]), _cell(row["optimum"])
                cells.append([row["kind"], row["name"], base, best, row["unit"]])
                shade = []
                for key in ("baseline_passed", "optimum_passed"):
                    shade.append("#f8d0d0" if row.get(key) is False else "white")
                colors.append(["white", "white", *shade, "white"])
            ax = fig.add_axes((0.04, 0.04, 0.92, 0.87))
            ax.axis("off")
            table = ax.table(cellText=cells, cellColours=colors, colLabels=["", "quantity", "baseline", found, "unit"],
                             colWidths=[0.13, 0.5, 0.13, 0.13, 0.08], loc="upper left", cellLoc="left")
            table.auto_set_font_size(False)
            table.set_fontsize(7)
            table.scale(1.0, 1.25)
            pdf.savefig(fig)
            plt.close(fig)


def write_convergence(plan: OptimizePlan, result: OptimizeResult, frame: pd.DataFrame, path: Path) -> None:
    from inpipe_design.plots.optimize import plot_convergence

    label = plan.objective if plan.objective != MIN_MARGIN_RATIO else "min margin ratio"
    plot_convergence(frame["evaluation"].to_numpy(), frame[f"objective.{plan.objective}"].to_numpy(dtype=float),
                     frame["feasible"].to_numpy(dtype=bool), label=label,
                     baseline=result.baseline.objective, maximize=plan.sense == "maximize", path=path)
