"""Disturbances of the simulated runs as physical inputs of the plant (docs/model.md, "Disturbances").

Each run of a batch may carry one disturbance (the scenario's ``disturbance``: any object with the attributes of
``config.schema_control.Disturbance``, SI). :class:`BatchDisturbances` turns them into the inputs the closed loop
feeds the plant at time t:

* ``torque_step``: generalized torque Q_phi or Q_psi = magnitude for start <= t < start + duration [N*m];
* ``turbulence``: Q_phi, Q_psi = two independent band-limited Gaussian signals (:func:`band_limited_noise`),
  each with the requested RMS, flat spectrum from the lowest resolved frequency up to the bandwidth, drawn from
  the seed, held over each controller sample; zero before ``start``;
* ``flow_step``: the drag law's flow speed is ``speed`` from ``start`` on (the sign of the design flow's
  direction), the design flow before;
* ``joint_bump``: the wall under wheel i moves radially inward by the lip profile
  delta(t) = sqrt(R_w^2 - s^2) - (R_w - h), s = V_d (t - start) - s0, while |s| <= s0 = sqrt(2 R_w h - h^2): the
  wheel (radius R_w) rolls over a sharp lip of height h at the desired velocity V_d; the passage takes
  2 s0 / V_d. The mechanics solve the wall contact of that wheel with the wall offset (its arm turns, its spring
  changes length, the body feels the change of the spring energy through the constraint).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["BatchDisturbances", "band_limited_noise", "lip_profile", "lip_half_length"]


def band_limited_noise(samples: int, sample_time: float, rms: float, bandwidth: float,
                       rng: np.random.Generator) -> np.ndarray:
    """A Gaussian random signal of ``samples`` values every ``sample_time`` [s] with exactly the given RMS and a
    flat spectrum up to ``bandwidth`` [Hz], nothing above it.

    Random complex amplitudes (standard normal real and imaginary parts) on the FFT bins 0 < f <= bandwidth, zero
    elsewhere (no mean), inverse real FFT, scaled to the RMS [same unit as ``rms``]. Raises ValueError when the
    band holds no bin (bandwidth below 1 / (samples sample_time)) or reaches past the Nyquist frequency.
    """
    nyquist = 0.5 / sample_time
    if bandwidth > nyquist:
        raise ValueError(f"a bandwidth of {bandwidth:.6g} Hz is above the controller's Nyquist frequency "
                         f"{nyquist:.6g} Hz (1 / (2 T_s)); the held torque cannot carry it")
    freqs = np.fft.rfftfreq(samples, sample_time)
    band = (freqs > 0) & (freqs <= bandwidth)
    if not band.any():
        raise ValueError(f"a bandwidth of {bandwidth:.6g} Hz is below the lowest frequency the run resolves "
                         f"({1.0 / (samples * sample_time):.6g} Hz = 1 / duration)")
    spectrum = np.zeros(len(freqs), complex)
    spectrum[band] = rng.standard_normal(band.sum()) + 1j * rng.standard_normal(band.sum())
    signal = np.fft.irfft(spectrum, samples)
    return signal * (rms / float(np.sqrt(np.mean(signal**2)))) if rms > 0 else np.zeros(samples)


def lip_half_length(wheel_radius: float, height: float) -> float:
    """s0 = sqrt(2 R_w h - h^2) [m]: axial distance of the wheel centre from a sharp lip of height h [m] when the
    wheel of radius R_w [m] first touches it."""
    h = min(height, wheel_radius)
    return math.sqrt(2.0 * wheel_radius * h - h * h)


def lip_profile(s, wheel_radius: float, height: float) -> np.ndarray:
    """Radial lift delta(s) [m] of a wheel centre at axial distance s [m] from a sharp lip of height h [m]:
    sqrt(R_w^2 - s^2) - (R_w - h) for |s| <= s0, else 0 (a circle rolling over a point)."""
    s = np.asarray(s, float)
    inside = np.abs(s) <= lip_half_length(wheel_radius, height)
    return np.where(inside, np.sqrt(np.maximum(wheel_radius**2 - s**2, 0.0)) - (wheel_radius - height), 0.0)


class BatchDisturbances:
    """The inputs of B runs' disturbances over time (module docstring).

    Parameters: ``specs`` (B entries, a disturbance or None), ``steps`` (samples of the run, the last one
    included), ``sample_time`` [s], ``wheel_radius`` [m], ``velocity`` (B,) desired velocities [m/s],
    ``base_flow_speed`` [m/s] the drag law's signed flow speed.
    """

    def __init__(self, specs, steps: int, sample_time: float, wheel_radius: float, velocity, base_flow_speed: float):
        self.specs = list(specs)
        self.runs = len(self.specs)
        self.sample_time = sample_time
        self.wheel_radius = wheel_radius
        self.velocity = np.asarray(velocity, float)
        # Per-run (B,) wheel radii and flow speeds in a batch of designs (sim.stack), else one value.
        self.base_flow_speed = float(base_flow_speed) if np.ndim(base_flow_speed) == 0 else np.asarray(
            base_flow_speed, float)
        self.kinds = {s.kind for s in self.specs if s is not None}
        self._turbulence = np.zeros((steps + 1, self.runs, 2))
        for b, spec in enumerate(self.specs):
            if spec is not None and spec.kind == "turbulence":
                rng = np.random.default_rng(int(spec.seed or 0))
                for axis in range(2):
                    self._turbulence[:, b, axis] = band_limited_noise(steps + 1, sample_time, spec.rms,
                                                                      spec.bandwidth, rng)

    @property
    def any(self) -> bool:
        return bool(self.kinds)

    @property
    def has_torque(self) -> bool:
        return bool(self.kinds & {"torque_step", "turbulence"})

    @property
    def has_bump(self) -> bool:
        return "joint_bump" in self.kinds

    @property
    def has_flow(self) -> bool:
        return "flow_step" in self.kinds

    def turbulence_torque(self) -> np.ndarray:
        """The held turbulence torques (T, B, 2) = (Q_phi, Q_psi) [N*m] at the samples (before ``start`` too)."""
        return self._turbulence

    def generalized_force(self, t: float, sample: int) -> np.ndarray:
        """External generalized forces (B, 3) on (x, phi, psi) [N, N*m, N*m] at time t in sample ``sample``."""
        out = np.zeros((self.runs, 3))
        for b, spec in enumerate(self.specs):
            if spec is None:
                continue
            if spec.kind == "torque_step" and spec.start <= t < spec.start + spec.duration:
                out[b, 1 if spec.axis == "phi" else 2] = spec.magnitude
            elif spec.kind == "turbulence" and t >= spec.start_time:
                out[b, 1:3] = self._turbulence[min(sample, len(self._turbulence) - 1), b]
        return out

    def flow_speed(self, t: float) -> np.ndarray:
        """Signed flow speed of each run's drag law at time t (B,) [m/s]."""
        out = np.full(self.runs, self.base_flow_speed)
        sign = np.where(np.asarray(self.base_flow_speed) < 0, -1.0, 1.0) * np.ones(self.runs)
        for b, spec in enumerate(self.specs):
            if spec is not None and spec.kind == "flow_step" and t >= spec.start:
                out[b] = sign[b] * spec.speed
        return out

    def wall_offset(self, t: float) -> np.ndarray:
        """Radial inward offset of the wall under each wheel (B, 3) [m] at time t."""
        out = np.zeros((self.runs, 3))
        for b, spec in enumerate(self.specs):
            if spec is not None and spec.kind == "joint_bump" and t >= spec.start:
                radius = float(np.broadcast_to(self.wheel_radius, (self.runs,))[b])
                s0 = lip_half_length(radius, spec.height)
                s = self.velocity[b] * (t - spec.start) - s0
                out[b, spec.wheel - 1] = float(lip_profile(s, radius, spec.height))
        return out

    def torque_series(self, t: np.ndarray) -> np.ndarray:
        """Generalized forces (T, B, 3) at the sample times ``t`` (held values), for the trace."""
        return np.stack([self.generalized_force(float(tk), k) for k, tk in enumerate(t)])
