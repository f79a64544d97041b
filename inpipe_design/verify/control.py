"""Margins of the controller design: LQR loop robustness and closed-loop stability, PID wheel-loop margins."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from inpipe_design.control.loop_margins import LoopMargins
from inpipe_design.verify.margins import Margin, at_least, at_most

if TYPE_CHECKING:  # an annotation only: control.lqr imports scipy.linalg, which the PID margins never need
    from inpipe_design.control.lqr import LqrDesign

__all__ = ["lqr_margins", "pid_margins"]


def lqr_margins(design: LqrDesign, *, min_phase_margin: float, min_gain_margin: float,
                sampled_radius: float | None = None, min_decay_ratio: float = 0.0) -> list[Margin]:
    """Closed-loop stability (continuous and, when given, sampled) plus the margins of each input loop.

    The decay rate must reach ``min_decay_ratio`` times the fastest open-loop growth rate max Re(eig(A2))
    (a stable open loop asks only for decay > 0). The input-loop margins are those of ``design.loop_margins``:
    of the sampled loop when the design was made for a sample time.
    """
    decay = -float(np.max(design.closed_loop_eigenvalues.real))
    growth = float(np.max(design.open_loop_eigenvalues.real))
    margins = [at_least("lqr.stability_decay_rate", decay, min_decay_ratio * max(growth, 0.0), "1/s",
                        source="config: control.lqr.min_decay_ratio x max Re(eig(A2))",
                        description=f"-max Re(eig(A2 - B2 K)) against {min_decay_ratio:g} x the open-loop growth "
                                    f"rate {growth:.4g} 1/s: every mode decays, and not much slower than the "
                                    f"open loop diverges")]
    if sampled_radius is not None:
        delay = design.computation_delay
        margins.append(at_most("lqr.sampled_spectral_radius", sampled_radius, 1.0, "1",
                               source="ZOH discretization at control.sample_time, control.computation_delay",
                               description=f"max |eig| of the sampled loop with a {delay}-sample computation delay: "
                                           "below 1 the LQR also stabilizes at the sample rate"))
    for i, lm in enumerate(design.loop_margins, 1):
        kind = f"sampled loop (ZOH, {lm.computation_delay_samples}-sample computation delay)" if lm.sampled else "loop"
        where = f"{kind} broken at wheel torque u_{i}, the other loops closed"
        margins += _loop_margins(f"lqr.input{i}", lm, min_phase_margin, min_gain_margin, where)
    return margins


def pid_margins(lm: LoopMargins, *, min_phase_margin: float, min_gain_margin: float) -> list[Margin]:
    """Phase and gain margin of the sampled wheel-speed loop."""
    delay = f", {lm.computation_delay_samples}-sample computation delay" if lm.computation_delay_samples else ""
    return _loop_margins("pid", lm, min_phase_margin, min_gain_margin,
                         f"sampled loop C(z) P(z) broken at the voltage{delay}")


def _at_least_or_never(name: str, value: float, limit: float, unit: str, **text) -> Margin:
    """``at_least`` that also passes ``+inf`` (a loop that never reaches instability that way: no phase crossover
    for a gain margin, no gain crossover for a phase margin)."""
    if math.isinf(value) and value > 0:
        return Margin(name, value, float(limit), unit, "min", True, **text)
    return at_least(name, value, limit, unit, **text)


def _loop_margins(prefix: str, lm: LoopMargins, min_phase_margin: float, min_gain_margin: float,
                  where: str) -> list[Margin]:
    """Phase margin, upper and lower gain factor of one loop.

    The lower gain factor is a margin only when the loop has one (> 0): with 0 no gain reduction destabilizes it
    (the open-loop stable wheel-speed plant), and 0 <= 1 / min_gain_margin could never fail; it stays in the JSON
    (``gain_margin_lower``) as information.
    """
    margins = [
        _at_least_or_never(f"{prefix}.phase_margin", lm.phase_margin_deg, math.degrees(min_phase_margin), "deg",
                           source="config: control min_phase_margin",
                           description=f"{where} (inf: |L| < 1 at every frequency, no gain crossover)"),
        _at_least_or_never(f"{prefix}.gain_margin_upper", lm.gain_margin_upper, min_gain_margin, "1",
                 source="config: control min_gain_margin", description=f"gain increase factor to instability; {where}"),
    ]
    if lm.gain_margin_lower > 0:
        margins.append(at_most(f"{prefix}.gain_margin_lower", lm.gain_margin_lower, 1.0 / min_gain_margin, "1",
                               source="config: control min_gain_margin",
                               description=f"gain reduction factor to instability; {where}"))
    return margins
