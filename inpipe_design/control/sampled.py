"""The sampled loop: zero-order hold, the controller's computation delay and the stable range of a loop gain.

The controller reads its sensors at t_k = k T, computes its output v_k and writes it ``d`` samples later
(``control.computation_delay``; d = 1: read the IMU, compute, write the PWM at the next sample). The actuator
holds what was written (zero-order hold), so over [t_k, t_k+1) the plant sees u_k = v_{k-d}:

    x_{k+1} = Ad x_k + Bd v_{k-d},   Ad = e^{A T},  Bd = int_0^T e^{A s} ds B.

With the d outputs still in flight as extra states, xi_k = [x_k, v_{k-1}, ..., v_{k-d}], the loop is a plain
discrete system xi_{k+1} = F xi_k + G v_k (:func:`delay_augmented`); the delay is z^-d on every input.

A gain g on one loop is tolerated as long as every eigenvalue of the closed loop stays inside the unit circle.
:func:`stable_gain_range` finds the interval of g around the nominal g = 1 on which the spectral radius is
below 1: a geometric scan outward from g = 1 (ratio :data:`SCAN_RATIO`, up to :data:`SCAN_MAX_GAIN` and down to
1 / :data:`SCAN_MAX_GAIN`) brackets the first crossing on each side, and bisection refines it; a loop still
stable at the end of the scan has the bound ``inf`` (above) or 0 (below; g = 0 itself is not tried: with an
integrator in the controller the loop is marginal there). An
interval of instability narrower than one scan ratio could be stepped over; the scan is fine enough for the
smooth root loci of these loops.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["GainRange", "zoh", "delay_augmented", "spectral_radius", "stable_gain_range",
           "SCAN_RATIO", "SCAN_MAX_GAIN"]

#: Ratio of successive gains of the outward scan of :func:`stable_gain_range` [-].
SCAN_RATIO = 1.01
#: The scan stops at this factor above (and its inverse below) the nominal gain [-]; beyond: never unstable.
SCAN_MAX_GAIN = 1e6


@dataclass(frozen=True)
class GainRange:
    """The interval of a loop gain factor g around 1 on which the sampled closed loop is stable.

    Parameters
    ----------
    lower : float
        Largest destabilizing factor below 1 [-] (0: stable down to vanishing gain; 1: the nominal loop is
        unstable).
    upper : float
        Smallest destabilizing factor above 1 [-] (``inf``: never within the scan; 1: the nominal loop is
        unstable).
    lower_frequency_rad_per_s : float
        Frequency angle(z) / T of the eigenvalue z that leaves the unit circle at ``lower`` [rad/s] (NaN if none).
    upper_frequency_rad_per_s : float
        The same at ``upper`` [rad/s] (NaN if none).
    nominal_radius : float
        Spectral radius of the closed loop at g = 1 [-].
    """

    lower: float
    upper: float
    lower_frequency_rad_per_s: float
    upper_frequency_rad_per_s: float
    nominal_radius: float

    @property
    def nominal_stable(self) -> bool:
        """True when the nominal loop (g = 1) is stable."""
        return self.nominal_radius < 1.0


def zoh(A: np.ndarray, B: np.ndarray, sample_time: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretization (Ad, Bd) of x' = A x + B u at ``sample_time``.

    Computed from one matrix exponential, expm([[A, B], [0, 0]] T) = [[Ad, Bd], [0, I]].

    Parameters
    ----------
    A : array_like
        State matrix (n, n) [SI, 1/s].
    B : array_like
        Input matrix (n, m) [SI, state units per input unit and second].
    sample_time : float
        Sample time T [s].

    Returns
    -------
    Ad : numpy.ndarray
        Discrete state matrix e^{A T} (n, n) [-].
    Bd : numpy.ndarray
        Discrete input matrix (n, m) [SI, state units per input unit].
    """
    import scipy.linalg

    A = np.asarray(A, float)
    B = np.asarray(B, float)
    n, m = B.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = A
    block[:n, n:] = B
    exp = scipy.linalg.expm(block * sample_time)
    return exp[:n, :n], exp[:n, n:]


def delay_augmented(Ad: np.ndarray, Bd: np.ndarray, delay: int) -> tuple[np.ndarray, np.ndarray]:
    """The discrete plant with ``delay`` samples between the controller output and the hold (module docstring).

    State xi = [x, v_{k-1}, ..., v_{k-delay}] of n + m delay entries, input v_k: xi_{k+1} = F xi_k + G v_k.
    The plant state x is the first n entries. ``delay = 0`` returns (Ad, Bd).

    Parameters
    ----------
    Ad : array_like
        Discrete state matrix (n, n) [-].
    Bd : array_like
        Discrete input matrix (n, m) [SI, state units per input unit].
    delay : int
        Computation delay d in whole samples (>= 0).

    Returns
    -------
    F : numpy.ndarray
        Augmented state matrix (n + m d, n + m d) [-].
    G : numpy.ndarray
        Augmented input matrix (n + m d, m) [SI, units of Bd on the plant rows, 1 on the first delay entry].

    Raises
    ------
    ValueError
        For a negative or non-integer delay.
    """
    if int(delay) != delay or delay < 0:
        raise ValueError(f"computation delay must be a whole number of samples >= 0, got {delay!r}")
    delay = int(delay)
    Ad = np.asarray(Ad, float)
    Bd = np.asarray(Bd, float)
    n, m = Bd.shape
    if delay == 0:
        return Ad.copy(), Bd.copy()
    size = n + m * delay
    F = np.zeros((size, size))
    G = np.zeros((size, m))
    F[:n, :n] = Ad
    F[:n, n + m * (delay - 1):] = Bd            # the oldest output v_{k-d} reaches the plant
    G[n:n + m, :] = np.eye(m)                   # v_k enters the queue
    for j in range(1, delay):                   # v_{k-j} -> v_{k-j-1}
        F[n + m * j:n + m * (j + 1), n + m * (j - 1):n + m * j] = np.eye(m)
    return F, G


def spectral_radius(matrix: np.ndarray) -> float:
    """Largest |eigenvalue| of a square matrix (< 1: the discrete system is stable).

    Parameters
    ----------
    matrix : array_like
        Square discrete state matrix [-].

    Returns
    -------
    float
        Spectral radius [-].
    """
    return float(np.max(np.abs(np.linalg.eigvals(np.asarray(matrix, float)))))


def _radius_and_angle(eigenvalues) -> tuple[float, float]:
    values = np.atleast_1d(np.asarray(eigenvalues))
    if values.size == 0:
        return 0.0, math.nan
    i = int(np.argmax(np.abs(values)))
    return float(np.abs(values[i])), abs(float(np.angle(values[i])))


def _bisect(eigenvalues, stable: float, unstable: float, rel_tol: float) -> tuple[float, float]:
    """Refine a bracket [stable gain, unstable gain] of the unit-circle crossing; returns (gain, angle)."""
    angle = _radius_and_angle(eigenvalues(unstable))[1]
    while abs(unstable - stable) > rel_tol * max(abs(stable), abs(unstable)):
        middle = 0.5 * (stable + unstable)
        radius, mid_angle = _radius_and_angle(eigenvalues(middle))
        if radius < 1.0:
            stable = middle
        else:
            unstable, angle = middle, mid_angle
    return 0.5 * (stable + unstable), angle


#: Gains of the outward scan evaluated per batched eigenvalue call (when ``eigenvalues_many`` is given) [-].
SCAN_CHUNK = 128


def _first_unstable(eigenvalues_many, gains: np.ndarray) -> int | None:
    """Index of the first gain of ``gains`` whose spectral radius is >= 1, scanning in chunks; None: none."""
    for start in range(0, gains.size, SCAN_CHUNK):
        chunk = gains[start:start + SCAN_CHUNK]
        radii = np.max(np.abs(np.asarray(eigenvalues_many(chunk))), axis=-1)
        unstable = np.flatnonzero(~(radii < 1.0))
        if unstable.size:
            return start + int(unstable[0])
    return None


def stable_gain_range(eigenvalues: Callable[[float], np.ndarray], sample_time: float, *,
                      rel_tol: float = 1e-10,
                      eigenvalues_many: Callable[[np.ndarray], np.ndarray] | None = None) -> GainRange:
    """Interval of the gain factor g around 1 with a stable closed loop, by eigenvalue bisection.

    Parameters
    ----------
    eigenvalues : callable
        ``eigenvalues(g) -> ndarray``: the closed-loop eigenvalues [-] (z-plane) with the loop gain times g.
    sample_time : float
        Sample time T [s], to turn the angle of the critical eigenvalue into a frequency.
    rel_tol : float, optional
        Relative width [-] to which each crossing is bisected.
    eigenvalues_many : callable, optional
        ``eigenvalues_many(g) -> ndarray (len(g), n)``: the same eigenvalues at an array of gains, one batched
        call; the outward scan then takes :data:`SCAN_CHUNK` gains per call (the same first unstable gain as
        one by one, tests/sampled_test.py).

    Returns
    -------
    GainRange
        Both bounds (module docstring), the frequencies at which the loop goes unstable there and the
        nominal spectral radius.
    """
    nominal = _radius_and_angle(eigenvalues(1.0))[0]
    if not nominal < 1.0:
        return GainRange(1.0, 1.0, math.nan, math.nan, nominal)
    steps = int(math.ceil(math.log(SCAN_MAX_GAIN) / math.log(SCAN_RATIO)))
    bounds = []
    for sign in (1, -1):  # upward for the upper bound, downward for the lower one
        scan = [SCAN_RATIO ** (sign * k) for k in range(1, steps + 1)]
        if eigenvalues_many is not None:
            first = _first_unstable(eigenvalues_many, np.array(scan))
        else:
            first = next((k for k, g in enumerate(scan) if _radius_and_angle(eigenvalues(g))[0] >= 1.0), None)
        if first is None:
            bounds.append((math.inf if sign > 0 else 0.0, math.nan))
            continue
        previous = 1.0 if first == 0 else scan[first - 1]
        bound, angle = _bisect(eigenvalues, previous, scan[first], rel_tol)
        bounds.append((bound, angle / sample_time))
    (upper, w_upper), (lower, w_lower) = bounds
    return GainRange(lower, upper, w_lower, w_upper, nominal)
