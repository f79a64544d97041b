"""Statistics of a sweep's results: pass rate with its confidence interval, margin drivers, worst cases.

Pure functions on the results DataFrame (columns as written by the sweep: ``input.*``, ``margin.*``,
``passed``); the robustness report draws them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from inpipe_design.verify.margins import margin_column, margin_name_of_column

__all__ = [
    "wilson_interval",
    "PassRate",
    "pass_rate",
    "margin_names",
    "input_columns",
    "MarginDriver",
    "margin_drivers",
    "worst_cases",
]


def wilson_interval(successes: int, trials: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (Wilson 1927; Agresti & Coull 1998).

    (p + z^2/2n -/+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n), with p = successes / trials and z the
    two-sided normal quantile. Unlike the normal approximation it stays inside [0, 1] and is usable
    at p = 0 or 1, which robustness sweeps hit often.
    """
    if trials <= 0:
        return (0.0, 1.0)
    from scipy.stats import norm  # on first use: scipy.stats is about 0.3 s of start-up

    z = float(norm.ppf(0.5 + confidence / 2.0))
    p = successes / trials
    denominator = 1.0 + z * z / trials
    center = (p + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denominator
    return (max(0.0, center - half), min(1.0, center + half))


@dataclass(frozen=True)
class PassRate:
    passed: int
    points: int
    rate: float
    low: float
    high: float
    confidence: float

    def to_dict(self) -> dict:
        return {"passed_points": self.passed, "points": self.points, "pass_rate": self.rate,
                "pass_rate_ci_low": self.low, "pass_rate_ci_high": self.high, "confidence": self.confidence}


def pass_rate(frame: pd.DataFrame, confidence: float = 0.95) -> PassRate:
    """Share of points that passed every margin (an infeasible point counts as a failure)."""
    points = len(frame)
    passed = int(frame["passed"].fillna(False).astype(bool).sum()) if points else 0
    low, high = wilson_interval(passed, points, confidence)
    return PassRate(passed, points, passed / points if points else math.nan, low, high, confidence)


def margin_names(frame: pd.DataFrame) -> list[str]:
    """Margin names recorded in the frame (from the ``margin.<name>.ratio`` columns)."""
    names = (margin_name_of_column(c) for c in frame.columns)
    return [n for n in names if n is not None]


def input_columns(frame: pd.DataFrame) -> list[str]:
    """Numeric input columns that actually vary."""
    return [c for c in frame.columns if c.startswith("input.") and pd.api.types.is_numeric_dtype(frame[c])
            and frame[c].nunique(dropna=True) > 1]


@dataclass(frozen=True)
class MarginDriver:
    """The input whose rank correlation with a margin's safety ratio is strongest."""

    margin: str
    failed_points: int
    evaluated_points: int
    driver: str | None
    rho: float
    correlations: dict[str, float]

    def to_dict(self) -> dict:
        return {"margin": self.margin, "failed_points": self.failed_points, "evaluated_points": self.evaluated_points,
                "driver": self.driver, "spearman_rho": None if math.isnan(self.rho) else self.rho,
                "correlations": {k: (None if math.isnan(v) else v) for k, v in self.correlations.items()}}


def margin_drivers(frame: pd.DataFrame, *, only_failing: bool = True) -> list[MarginDriver]:
    """For each margin (that fails somewhere, by default): Spearman's rho of its ratio with every input.

    Rank correlation, not linear: margins respond monotonically but not linearly to mass, friction,
    radius. The sign says the direction (rho < 0: raising the input lowers the margin).
    """
    inputs = input_columns(frame)
    drivers = []
    for name in margin_names(frame):
        ratio = frame[margin_column(name, "ratio")]
        passed = frame[margin_column(name, "passed")]
        evaluated = ratio.notna()
        failed = int((passed.fillna(True).astype(bool) == False).sum())  # noqa: E712 - nullable booleans
        if only_failing and failed == 0:
            continue
        correlations: dict[str, float] = {}
        for column in inputs:
            x = frame.loc[evaluated, column].to_numpy(dtype=float)
            y = ratio[evaluated].to_numpy(dtype=float)
            keep = np.isfinite(x) & np.isfinite(y)
            if keep.sum() < 3 or np.ptp(x[keep]) == 0 or np.ptp(y[keep]) == 0:
                correlations[column] = math.nan
                continue
            from scipy.stats import spearmanr  # on first use

            correlations[column] = float(spearmanr(x[keep], y[keep]).statistic)
        ranked = [(abs(v), k) for k, v in correlations.items() if not math.isnan(v)]
        driver = max(ranked)[1] if ranked else None
        drivers.append(MarginDriver(name, failed, int(evaluated.sum()), driver,
                                    correlations[driver] if driver else math.nan, correlations))
    return drivers


def worst_cases(frame: pd.DataFrame, count: int = 5) -> pd.DataFrame:
    """The ``count`` worst points: infeasible ones first, then by the smallest safety ratio of any margin."""
    ratios = [margin_column(n, "ratio") for n in margin_names(frame)]
    worst = frame[ratios].min(axis=1, skipna=True) if ratios else pd.Series(np.nan, index=frame.index)
    feasible = frame["feasible"].fillna(False).astype(bool)
    order = pd.DataFrame({"infeasible": ~feasible, "worst_ratio": worst.fillna(-np.inf)})
    ranked = order.sort_values(["infeasible", "worst_ratio"], ascending=[False, True], kind="stable").index
    columns = ["point_index"] + [c for c in frame.columns if c.startswith("input.")]
    result = frame.loc[ranked[:count], columns].copy()
    result["worst_ratio"] = worst.loc[ranked[:count]].to_numpy()
    chosen = ranked[:count]
    result["worst_margin"] = [
        margin_name_of_column(frame.loc[i, ratios].astype(float).idxmin())
        if ratios and frame.loc[i, ratios].notna().any() else "" for i in chosen
    ]
    result["failed_margins"] = frame.loc[chosen, "failed_margins"].to_numpy()
    result["error"] = frame.loc[chosen, "error"].to_numpy()
    return result.reset_index(drop=True)
