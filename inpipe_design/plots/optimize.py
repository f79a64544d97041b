"""The convergence figure of ``inpipe optimize``: every evaluation's objective and the best passing one so far."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_convergence"]


def plot_convergence(evaluation: np.ndarray, objective: np.ndarray, feasible: np.ndarray, *, label: str,
                     baseline: float | None, maximize: bool, path: Path) -> None:
    """Objective of each evaluation (passing / failing markers) and the running best of the passing ones."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from inpipe_design.plots.output import save_figure

    evaluation = np.asarray(evaluation, dtype=float)
    objective = np.asarray(objective, dtype=float)
    feasible = np.asarray(feasible, dtype=bool)
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    finite = np.isfinite(objective)
    ax.plot(evaluation[finite & ~feasible], objective[finite & ~feasible], "x", color="tab:red", ms=3,
            alpha=0.5, label="fails a constraint")
    ax.plot(evaluation[finite & feasible], objective[finite & feasible], ".", color="tab:green", ms=4,
            alpha=0.6, label="passes every constraint")
    best = np.where(feasible & finite, objective, np.nan)
    if np.any(np.isfinite(best)):
        running = (np.fmax.accumulate(np.nan_to_num(best, nan=-np.inf)) if maximize
                   else np.fmin.accumulate(np.nan_to_num(best, nan=np.inf)))
        running = np.where(np.isfinite(running), running, np.nan)
        ax.step(evaluation, running, where="post", color="black", lw=1.5, label="best passing so far")
    if baseline is not None and np.isfinite(baseline):
        ax.axhline(baseline, color="tab:blue", ls="--", lw=1, label="baseline design")
    ax.set_xlabel("evaluation")
    ax.set_ylabel(label)
    ax.set_title(f"convergence: {'maximize' if maximize else 'minimize'} {label}", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
