"""Figure of a water network with each pipe coloured by the robot's verdict, and a planned route."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from inpipe_design.plots.output import save_figure

__all__ = ["plot_network_coverage", "VERDICT_STYLES"]

#: Verdict class -> (colour, legend label).
VERDICT_STYLES = {
    "inspectable": ("#1a9850", "inspectable"),
    "some_hours": ("#fdae61", "inspectable at some hours only"),
    "blocked": ("#d73027", "in the diameter range, not inspectable (slip or motor)"),
    "out_of_range": ("#bdbdbd", "diameter outside the robot's range"),
}


def plot_network_coverage(coordinates: Mapping[str, tuple[float, float]], start_nodes: Sequence[str],
                          end_nodes: Sequence[str], diameters_m, verdicts: Sequence[str], route_nodes: Sequence[str],
                          title: str, path: Path) -> Figure:
    """Every pipe as a segment between its nodes' .inp coordinates, coloured by verdict; the route drawn on top."""
    from matplotlib.collections import LineCollection

    fig = Figure(figsize=(8.0, 7.0), layout="constrained")
    ax = fig.add_subplot()
    segments = np.array([[coordinates[a], coordinates[b]] for a, b in zip(start_nodes, end_nodes, strict=True)],
                        dtype=float).reshape(-1, 2, 2)
    diameters = np.asarray(diameters_m, dtype=float)
    log_d = np.log(np.maximum(diameters, 1e-6))
    widths = 0.6 + 2.4 * (log_d - log_d.min()) / max(float(np.ptp(log_d)), 1e-12)  # wider for a larger pipe
    verdicts = np.asarray(verdicts)
    for verdict in ("out_of_range", "blocked", "some_hours", "inspectable"):
        sel = verdicts == verdict
        if not sel.any():
            continue
        colour, label = VERDICT_STYLES[verdict]
        ax.add_collection(LineCollection(segments[sel], colors=colour, linewidths=widths[sel],
                                         label=f"{label} ({int(sel.sum())} pipes)", capstyle="round"))
    if len(route_nodes) > 1:
        xy = np.array([coordinates[n] for n in route_nodes], dtype=float)
        ax.plot(xy[:, 0], xy[:, 1], color="#2166ac", lw=3.0, alpha=0.8, label="route", zorder=5)
        ax.plot(*xy[0], "o", color="#2166ac", zorder=6)
        ax.plot(*xy[-1], "s", color="#2166ac", zorder=6)
        ax.annotate(route_nodes[0], xy[0], fontsize=8, xytext=(4, 4), textcoords="offset points")
        ax.annotate(route_nodes[-1], xy[-1], fontsize=8, xytext=(4, 4), textcoords="offset points")
    ax.autoscale()
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (.inp coordinates)")
    ax.set_ylabel("y (.inp coordinates)")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="best", fontsize=8)
    return save_figure(fig, path)
