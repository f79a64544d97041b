"""Overlaid traces of the two engines (Lagrangian vs MuJoCo): phi, psi and the velocity of each scenario."""

from __future__ import annotations

__all__ = ["plot_engine_overlay"]


def plot_engine_overlay(pairs: list[tuple[str, dict, dict]], band_deg: float, path) -> None:
    """One row per scenario (name, Lagrangian trace, MuJoCo trace), columns phi, psi, velocity; ``path`` .png/.pdf.

    Traces are the simulate step's per-scenario dicts (``t_s``, ``phi_deg``, ``psi_deg``, ``velocity_m_per_s``).
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    rows = max(1, len(pairs))
    fig, axes = plt.subplots(rows, 3, figsize=(11, 2.4 * rows), squeeze=False, sharex=True)
    columns = (("phi_deg", "phi [deg]"), ("psi_deg", "psi [deg]"), ("velocity_m_per_s", "velocity [m/s]"))
    for row, (name, lagrangian, mujoco) in enumerate(pairs):
        for col, (key, label) in enumerate(columns):
            ax = axes[row, col]
            ax.plot(lagrangian["t_s"], lagrangian[key], label="Lagrangian", lw=1.2)
            ax.plot(mujoco["t_s"], mujoco[key], label="MuJoCo", lw=1.2, ls="--")
            if key != "velocity_m_per_s":
                for sign in (-1, 1):
                    ax.axhline(sign * band_deg, color="0.6", lw=0.6, ls=":")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
            if col == 0:
                ax.set_title(name, loc="left", fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
