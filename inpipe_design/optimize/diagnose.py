"""Why no candidate passes: the binding constraints, in words, with the variables that would have to move.

A constraint *binds at every candidate* when no evaluated candidate meets it; otherwise it is reported with the
share of candidates it failed. At the candidate closest to feasibility (smallest total shortfall), a variable
at one end of its range (or its list of choices) is where the search pushed it: the advice is to widen that end.
"""

from __future__ import annotations

import math

from inpipe_design.optimize.evaluate import CandidateRow
from inpipe_design.optimize.solver import OptimizeResult, candidates
from inpipe_design.optimize.spec import OptimizePlan

__all__ = ["binding_constraints", "at_bounds", "infeasibility_report"]

#: A scaled variable this close to 0 or 1 is "at its bound".
_AT_BOUND = 0.02


def binding_constraints(result: OptimizeResult) -> list[dict]:
    """Each constraint some candidate failed: how many failed it, its best ratio; worst (every candidate) first."""
    rows = [r for r in candidates(result.history) if not r.error or r.ratios]
    out = []
    for name in result.constraint_names:
        ratios = [r.ratios.get(name, math.nan) for r in rows]
        failed = sum(1 for x in ratios if not (x >= 1.0))
        if failed:
            best = max((x for x in ratios if not math.isnan(x)), default=math.nan)
            out.append({"name": name, "failed_candidates": failed, "candidates": len(rows),
                        "every_candidate": failed == len(rows), "best_ratio": None if math.isnan(best) else best,
                        "ratio_at_closest": result.best.ratios.get(name)})
    out.sort(key=lambda d: (not d["every_candidate"], -(d["failed_candidates"] / max(d["candidates"], 1))))
    return out


def at_bounds(plan: OptimizePlan, row: CandidateRow) -> list[str]:
    """Advice for each variable of ``row`` at an end of its range: 'allow <key> above <high>'."""
    advice = []
    for var in plan.variables:
        value = row.overrides.get(var.leaf.key)
        if not isinstance(value, int | float):
            continue
        u = (value - var.low) / (var.high - var.low)
        if u >= 1.0 - _AT_BOUND:
            advice.append(f"allow {var.leaf.key} above {var.shown[1]}")
        elif u <= _AT_BOUND:
            advice.append(f"allow {var.leaf.key} below {var.shown[0]}")
    for choice in plan.choices:
        value = row.overrides.get(choice.leaf.key)
        if value not in choice.values or len(choice.values) < 2:
            continue
        index = choice.values.index(value)
        numeric = all(isinstance(v, int | float) for v in choice.values)
        if numeric and value == max(choice.values):
            advice.append(f"allow {choice.leaf.key} above {choice.shown[index]}")
        elif numeric and value == min(choice.values):
            advice.append(f"allow {choice.leaf.key} below {choice.shown[index]}")
    return advice


def infeasibility_report(plan: OptimizePlan, result: OptimizeResult) -> list[str]:
    """Lines in words: the binding constraints and, at the closest candidate, which ranges to widen."""
    binding = binding_constraints(result)
    advice = at_bounds(plan, result.best)
    hint = (": " + " or ".join(advice)) if advice else ""
    lines = []
    for entry in binding:
        closest = entry["ratio_at_closest"]
        at_closest = f", {closest:.4g} at the closest candidate" if closest is not None and not math.isnan(closest) \
            else ""
        best = entry["best_ratio"]
        best_text = f"best ratio {best:.4g}" if best is not None else "never evaluated"
        if entry["every_candidate"]:
            lines.append(f"{entry['name']} binds at every candidate ({best_text}{at_closest}){hint}")
        elif closest is not None and not (closest >= 1.0):
            lines.append(f"{entry['name']} fails at {entry['failed_candidates']} of {entry['candidates']} candidates "
                         f"and at the closest one ({best_text}{at_closest})")
    if result.best.error:
        lines.append(f"the closest candidate did not evaluate: {result.best.error}")
    return lines
