"""Figure of the region of attraction: the class of every grid point (phi0, psi0) at one velocity."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from inpipe_design.plots.output import save_figure

__all__ = ["CLASS_COLOURS", "CLASS_LABELS", "plot_region_map"]

#: One colour per class (verify.region.REGION_CLASSES).
CLASS_COLOURS = {"recovered": "#4daf4a", "recovered_with_slip": "#ffd92f", "missed_criterion": "#a6cee3",
                 "wheel_lift_off": "#e41a1c", "saturated_diverged": "#984ea3", "left_model": "#7f7f7f"}
CLASS_LABELS = {"recovered": "recovered", "recovered_with_slip": "recovered with slip (slip ratio > limit)",
                "missed_criterion": "entered the band, missed another criterion", "wheel_lift_off": "wheel lift-off",
                "saturated_diverged": "saturated and diverged", "left_model": "left the model (other reason)"}


def plot_region_map(phi0_deg, psi0_deg, classes, *, velocity: float, marks, limit_deg: float,
                    min_unrecovered_deg: float, path: Path) -> Figure:
    """The map: one square per grid point coloured by class; ``marks`` [(name, phi0_deg, psi0_deg)] as stars; the
    gate's circle |(phi0, psi0)| = ``limit_deg`` dashed and the smallest unrecovered tilt dotted."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    phi0_deg, psi0_deg = np.asarray(phi0_deg, float), np.asarray(psi0_deg, float)
    names = list(CLASS_COLOURS)
    phis, psis = np.unique(phi0_deg), np.unique(psi0_deg)
    grid = np.full((len(psis), len(phis)), np.nan)
    for phi, psi, cls in zip(phi0_deg, psi0_deg, classes, strict=True):
        grid[np.searchsorted(psis, psi), np.searchsorted(phis, phi)] = names.index(cls)

    def edges(values):
        if len(values) == 1:
            return np.array([values[0] - 0.5, values[0] + 0.5])
        mid = 0.5 * (values[1:] + values[:-1])
        return np.concatenate([[2 * values[0] - mid[0]], mid, [2 * values[-1] - mid[-1]]])

    fig = Figure(figsize=(8.6, 5.0), layout="constrained")
    ax = fig.add_subplot()
    ax.pcolormesh(edges(phis), edges(psis), grid, cmap=ListedColormap([CLASS_COLOURS[n] for n in names]),
                  vmin=-0.5, vmax=len(names) - 0.5, edgecolors="white", linewidth=0.3)
    angle = np.linspace(0.0, 2 * np.pi, 200)
    ax.plot(limit_deg * np.cos(angle), limit_deg * np.sin(angle), "k--", lw=1.0,
            label=f"criterion {limit_deg:.3g} deg")
    if np.isfinite(min_unrecovered_deg):
        ax.plot(min_unrecovered_deg * np.cos(angle), min_unrecovered_deg * np.sin(angle), "k:", lw=1.2,
                label=f"smallest unrecovered {min_unrecovered_deg:.3g} deg")
    for name, phi, psi in marks:
        ax.plot(phi, psi, marker="*", color="k", ms=11, mfc="white", ls="none")
        ax.annotate(name, (phi, psi), textcoords="offset points", xytext=(5, 5), fontsize=8)
    present = [n for n in names if n in set(classes)]
    handles = [Patch(color=CLASS_COLOURS[n], label=CLASS_LABELS[n]) for n in present]
    line_handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + line_handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_xlim(edges(phis)[0], edges(phis)[-1])
    ax.set_ylim(edges(psis)[0], edges(psis)[-1])
    ax.set_aspect("equal")
    ax.set_xlabel("initial pitch phi0 [deg]")
    ax.set_ylabel("initial yaw psi0 [deg]")
    ax.set_title(f"Region of attraction at {velocity:.3g} m/s (stars: the paper's experiments)", fontsize=10)
    return save_figure(fig, path)
