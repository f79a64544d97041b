"""Classical stability margins of a scalar loop transfer L from its frequency response.

Used by the LQR (loop broken at one input, the other loops closed) and by the PID wheel loops.
The frequency response is evaluated on a log grid and every crossing is refined with Brent's method:

* phase margin: at each gain crossover |L(jw)| = 1, the angle between L(jw) and the critical point -1,
  ``PM = 180 deg - |arg L(jw)|`` with ``arg`` in (-180, 180]; the smallest over all crossovers counts;
* gain margins: at each phase crossover Im L(jw) = 0 (w = 0 included) with Re L(jw) < 0, the gain factor ``k = -1/Re L``
  that would move the Nyquist curve onto -1. Factors above 1 bound the gain from above, below 1 from below.

This is the Nyquist-plot definition; it needs the nominal closed loop to be stable (checked by the callers).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["LoopMargins", "loop_margins"]


@dataclass(frozen=True)
class LoopMargins:
    """Margins of one loop. Gain margins are factors (1 = none), ``inf``/``0`` when never reached.

    Parameters
    ----------
    phase_margin_deg : float
        Smallest phase margin over all gain crossovers [deg] (``inf`` without a crossover).
    gain_crossover_rad_per_s : float
        Frequency of that crossover [rad/s] (NaN without one).
    gain_margin_upper : float
        Smallest gain factor above 1 that destabilizes the loop [-] (``inf`` if none).
    gain_margin_lower : float
        Largest gain factor below 1 that destabilizes the loop [-] (0 if none).
    phase_crossover_upper_rad_per_s : float
        Phase crossover of the upper gain margin [rad/s] (NaN if none).
    phase_crossover_lower_rad_per_s : float
        Phase crossover of the lower gain margin [rad/s] (NaN if none).
    sampled : bool, optional
        True for the margins of the discrete loop (zero-order hold, computation delay), False for a
        continuous-time loop.
    computation_delay_samples : int or None, optional
        Computation delay of the sampled loop in whole samples (None for a continuous-time loop).
    """

    phase_margin_deg: float
    gain_crossover_rad_per_s: float
    gain_margin_upper: float
    gain_margin_lower: float
    phase_crossover_upper_rad_per_s: float
    phase_crossover_lower_rad_per_s: float
    sampled: bool = False
    computation_delay_samples: int | None = None

    @property
    def gain_margin_upper_dB(self) -> float:
        """Upper gain margin 20 log10(k) [dB] (-inf for a factor of 0)."""
        return 20.0 * math.log10(self.gain_margin_upper) if self.gain_margin_upper > 0 else -math.inf

    @property
    def gain_margin_lower_dB(self) -> float:
        """Lower gain margin 20 log10(k) [dB] (-inf for a factor of 0)."""
        return 20.0 * math.log10(self.gain_margin_lower) if self.gain_margin_lower > 0 else -math.inf

    def to_dict(self) -> dict:
        """JSON-able form of the margins, with both gain margins also in dB.

        Returns
        -------
        dict
            Field name (unit-suffixed) -> value.
        """
        return {
            "phase_margin_deg": self.phase_margin_deg,
            "gain_crossover_rad_per_s": self.gain_crossover_rad_per_s,
            "gain_margin_upper": self.gain_margin_upper,
            "gain_margin_upper_dB": self.gain_margin_upper_dB,
            "gain_margin_lower": self.gain_margin_lower,
            "gain_margin_lower_dB": self.gain_margin_lower_dB,
            "phase_crossover_upper_rad_per_s": self.phase_crossover_upper_rad_per_s,
            "phase_crossover_lower_rad_per_s": self.phase_crossover_lower_rad_per_s,
            "sampled": self.sampled,
            "computation_delay_samples": self.computation_delay_samples,
        }


def _crossings(values: np.ndarray) -> np.ndarray:
    """Indices i where ``values`` changes sign between i and i + 1."""
    signs = np.sign(values)
    return np.nonzero(signs[:-1] * signs[1:] < 0)[0]


def _phase_crossovers(response, grid: np.ndarray, values: np.ndarray, real_at_end: bool) -> list[float]:
    """Frequencies where L is real: the refined sign changes of Im L, w = 0 when L(0) is finite, and the
    upper end of the band when ``real_at_end`` (a sampled loop is real at the Nyquist frequency)."""
    from scipy.optimize import brentq  # on first use: scipy.optimize is about 0.4 s of start-up

    found = [brentq(lambda x: response(x).imag, grid[i], grid[i + 1], xtol=1e-12, rtol=1e-12)
             for i in _crossings(values.imag)]
    if real_at_end:
        found.append(float(grid[-1]))
    try:
        with np.errstate(all="ignore"):
            at_zero = response(0.0)
    except (np.linalg.LinAlgError, ZeroDivisionError):  # a pole at s = 0 (integrator): no DC crossing
        at_zero = None
    if at_zero is not None and np.isfinite(at_zero):
        found.append(0.0)
    return found


def loop_margins(response: Callable[[float], complex], w_min: float, w_max: float,
                 points: int = 4000, *, real_at_end: bool = False,
                 response_grid: Callable[[np.ndarray], np.ndarray] | None = None) -> LoopMargins:
    """Phase and gain margins of the loop whose frequency response is ``response(w)`` [rad/s].

    ``w_min .. w_max`` [rad/s] is the searched band (for a discrete loop: up to the Nyquist frequency, with
    ``real_at_end`` since L(e^{j pi}) is real there).

    Parameters
    ----------
    response : callable
        ``response(w) -> complex``: the loop transfer L(jw) at the frequency w [rad/s].
    w_min, w_max : float
        Searched frequency band [rad/s].
    points : int, optional
        Points of the logarithmic grid on which crossings are bracketed before Brent's method refines them.
    real_at_end : bool, optional
        Count ``w_max`` as a phase crossover (a sampled loop is real at the Nyquist frequency).
    response_grid : callable, optional
        ``response_grid(w) -> L`` on an array of frequencies at once (one batched solve instead of ``points``
        scalar calls); the crossings are still refined with ``response``.

    Returns
    -------
    LoopMargins
        Phase margin, gain margins and their frequencies (Nyquist definition).
    """
    from scipy.optimize import brentq  # on first use: scipy.optimize is about 0.4 s of start-up

    grid = np.geomspace(w_min, w_max, points)
    values = (np.asarray(response_grid(grid), complex) if response_grid is not None
              else np.array([response(w) for w in grid]))

    phase_margin, w_gc = math.inf, math.nan
    magnitude_minus_one = np.abs(values) - 1.0
    for i in _crossings(magnitude_minus_one):
        w = brentq(lambda x: abs(response(x)) - 1.0, grid[i], grid[i + 1], xtol=1e-12, rtol=1e-12)
        margin = 180.0 - abs(math.degrees(np.angle(response(w))))
        if margin < phase_margin:
            phase_margin, w_gc = margin, w

    upper, lower = math.inf, 0.0
    w_upper, w_lower = math.nan, math.nan
    candidates = [(w, response(w).real) for w in _phase_crossovers(response, grid, values, real_at_end)]
    for w, real in candidates:
        if real >= 0.0:
            continue
        factor = -1.0 / real
        if factor >= 1.0 and factor < upper:
            upper, w_upper = factor, w
        elif factor < 1.0 and factor > lower:
            lower, w_lower = factor, w
    return LoopMargins(phase_margin, w_gc, upper, lower, w_upper, w_lower)
