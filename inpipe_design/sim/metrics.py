"""Metrics of one simulated run (paper section V yardsticks) from a recorded trace.

* band entry: first time after which |phi| and |psi| stay within the attitude band to the end;
* peaks of |phi|, |psi| after the entry; body-rate envelope (min, max of each body-axis rate) after it and
  after the start-up transient (``criteria.transient_time``); with a disturbance, the same transient from its
  start is left out too (the states settle again after it, as after the start; the response to the disturbance
  is judged by ``tilt_tracking_error_deg``, a persistent disturbance such as turbulence by the envelope after it);
* velocity: rise time (10-90 % of V_d), settling time into +/- velocity_band V_d (entered for good),
  steady relative error (mean over the last second, from the settling time on);
* peak motor voltage and current (any motor); per driver channel (one motor each) the peak |current| and the
  RMS current over the run (up to the time a run left the model), and their largest values over the channels;
* slip ratio: the largest traction / (mu_s N) of any wheel at any sample (pure rolling needs <= 1);
* disturbance metrics (issue 12): ``peak_tilt_deg`` the largest |phi| or |psi| from the disturbance's start
  (t = 0 without one); ``recovery_time_s`` from that start until both stay within the attitude band to the end;
  ``tilt_tracking_error_deg`` the largest |phi - phi_ref|, |psi - psi_ref| of the true state against the
  controller's tilt reference from the start-up transient (``criteria.transient_time``) on; ``peak_slip_ratio``
  and ``peak_driver_current_A`` (the same values as ``max_slip_ratio`` and ``driver_current_peak_A``);
* a run that left the model (a wheel off the wall) fails every criterion: its samples after that are NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from inpipe_design.control.step_metrics import entry_time, step_metrics

__all__ = ["RunMetrics", "run_metrics", "channel_currents", "disturbance_metrics"]


@dataclass(frozen=True)
class RunMetrics:
    band_entry_time_s: float
    peak_abs_phi_after_entry_deg: float
    peak_abs_psi_after_entry_deg: float
    body_rate_min_deg_per_s: float
    body_rate_max_deg_per_s: float
    body_rate_envelope_deg_per_s: float
    velocity_rise_time_s: float
    velocity_settling_time_s: float
    velocity_steady_error: float
    final_velocity_m_per_s: float
    peak_voltage_V: float
    peak_current_A: float
    max_slip_ratio: float
    max_slip_ratio_time_s: float
    min_normal_force_N: float
    left_model_at_s: float = math.nan  # a wheel lost the wall (the run fell over) at this time
    driver_current_peak_A: float = math.nan       # largest peak |i| of any driver channel
    driver_current_rms_A: float = math.nan        # largest RMS current of any driver channel
    driver_current_peak_per_channel_A: tuple[float, ...] = ()
    driver_current_rms_per_channel_A: tuple[float, ...] = ()
    peak_tilt_deg: float = math.nan               # largest |phi| or |psi| from the disturbance start
    recovery_time_s: float = math.nan             # from the disturbance start until both stay in the band
    tilt_tracking_error_deg: float = math.nan     # largest |state - tilt reference| after the transient
    peak_slip_ratio: float = math.nan             # = max_slip_ratio (the issue-12 name)
    peak_driver_current_A: float = math.nan       # = driver_current_peak_A (the issue-12 name)
    disturbance_start_s: float = 0.0              # where peak_tilt_deg and recovery_time_s are counted from

    def to_dict(self) -> dict:
        data = dict(self.__dict__)
        for key in ("driver_current_peak_per_channel_A", "driver_current_rms_per_channel_A"):
            data[key] = list(data[key])
        return data


def run_metrics(t, phi, psi, body_rate, velocity, desired_velocity, voltage, current, traction, normal_force,
                *, band: float, velocity_band: float, friction_coefficient: float,
                lost_time: float = math.nan, transient_time: float = 0.0, disturbance_start: float | None = None,
                phi_reference=None, psi_reference=None) -> RunMetrics:
    """Metrics of one run from arrays over time: phi, psi [rad], body_rate (T, 3) [rad/s], velocity [m/s],
    voltage, current, traction, normal_force (T, 3) [V, A, N, N]; ``disturbance_start`` [s] (None: no
    disturbance); the controller's tilt reference ``phi_reference``, ``psi_reference`` (T,) [rad] (None: zero)."""
    t = np.asarray(t, float)
    inside = (np.abs(phi) <= band) & (np.abs(psi) <= band)
    entry = entry_time(t, inside)
    after = t >= entry if math.isfinite(entry) else np.zeros_like(t, bool)
    settled = after & (t >= transient_time)
    if disturbance_start is not None:  # the disturbance's own transient
        settled &= ~((t >= disturbance_start) & (t < disturbance_start + transient_time))
    if after.any():
        peak_phi = float(np.degrees(np.max(np.abs(phi[after]))))
        peak_psi = float(np.degrees(np.max(np.abs(psi[after]))))
    else:
        peak_phi = peak_psi = math.nan
    if settled.any():
        rates = np.degrees(body_rate[settled])
        rate_min, rate_max = float(rates.min()), float(rates.max())
        envelope = max(abs(rate_min), abs(rate_max))
    else:
        rate_min = rate_max = envelope = math.nan

    if math.isfinite(lost_time):
        rise = settle = steady = math.inf
    elif desired_velocity > 0:
        vm = step_metrics(t, velocity, desired_velocity, band=velocity_band)
        rise, settle = vm.rise_time_s, vm.settling_time_s
        # The last second, but not before the velocity settled: in a short run the last second can still hold
        # the reference ramp, which is not a steady error.
        start = t[-1] - 1.0
        if math.isfinite(settle):
            start = max(start, t[0] + settle)
        last = t >= start
        steady = abs(float(np.mean(velocity[last])) - desired_velocity) / desired_velocity
    else:
        rise = settle = 0.0
        steady = 0.0
    ratio = np.abs(traction) / np.maximum(friction_coefficient * normal_force, 1e-12)
    ratio = np.where(normal_force > 0, ratio, np.inf)
    ratio = np.where(np.isnan(normal_force), -np.inf, ratio)  # samples after a run left the model
    worst = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    peak_channels, rms_channels = channel_currents(t, current, lost_time)
    start = 0.0 if disturbance_start is None else float(disturbance_start)
    peak_tilt, recovery, tracking = disturbance_metrics(t, phi, psi, band=band, start=start,
                                                        transient_time=transient_time, lost_time=lost_time,
                                                        phi_reference=phi_reference, psi_reference=psi_reference)
    slip = float(ratio[worst])
    driver_peak = float(np.max(peak_channels))
    return RunMetrics(
        band_entry_time_s=float(entry),
        peak_abs_phi_after_entry_deg=peak_phi,
        peak_abs_psi_after_entry_deg=peak_psi,
        body_rate_min_deg_per_s=rate_min,
        body_rate_max_deg_per_s=rate_max,
        body_rate_envelope_deg_per_s=envelope,
        velocity_rise_time_s=float(rise),
        velocity_settling_time_s=float(settle),
        velocity_steady_error=float(steady),
        final_velocity_m_per_s=float(velocity[-1]),
        peak_voltage_V=float(np.max(np.abs(voltage))),
        peak_current_A=float(np.max(np.abs(current))),
        max_slip_ratio=float(ratio[worst]),
        max_slip_ratio_time_s=float(t[worst[0]]),
        min_normal_force_N=float(np.nanmin(normal_force)) if np.any(np.isfinite(normal_force)) else math.nan,
        left_model_at_s=float(lost_time),
        driver_current_peak_A=float(np.max(peak_channels)),
        driver_current_rms_A=float(np.max(rms_channels)),
        driver_current_peak_per_channel_A=tuple(float(v) for v in peak_channels),
        driver_current_rms_per_channel_A=tuple(float(v) for v in rms_channels),
        peak_tilt_deg=peak_tilt,
        recovery_time_s=recovery,
        tilt_tracking_error_deg=tracking,
        peak_slip_ratio=slip,
        peak_driver_current_A=driver_peak,
        disturbance_start_s=start,
    )


def disturbance_metrics(t, phi, psi, *, band: float, start: float = 0.0, transient_time: float = 0.0,
                        lost_time: float = math.nan, phi_reference=None, psi_reference=None) -> tuple[float, ...]:
    """(peak tilt [deg], recovery time [s], tilt tracking error [deg]) of one run (module docstring).

    A run that left the model recovers never (inf) and tracks with an infinite error; with no sample from
    ``start`` on (a start at the end) the peak and recovery are NaN.
    """
    t = np.asarray(t, float)
    phi, psi = np.asarray(phi, float), np.asarray(psi, float)
    lost = math.isfinite(lost_time)
    # Half a sample of slack: a start on a sample instant counts that sample.
    half = 0.5 * float(t[1] - t[0]) if len(t) > 1 else 0.0
    since = t >= start - half
    tilt = np.fmax(np.abs(phi), np.abs(psi))
    if since.any() and np.any(np.isfinite(tilt[since])):
        peak = float(np.degrees(np.nanmax(tilt[since])))
    else:
        peak = math.nan
    if lost:
        recovery = math.inf
    elif since.any():
        entry = entry_time(t[since], tilt[since] <= band)
        recovery = max(0.0, entry - start) if math.isfinite(entry) else math.inf
    else:
        recovery = math.nan
    phi_ref = np.zeros_like(phi) if phi_reference is None else np.asarray(phi_reference, float)
    psi_ref = np.zeros_like(psi) if psi_reference is None else np.asarray(psi_reference, float)
    after = t >= transient_time - half
    error = np.fmax(np.abs(phi - phi_ref), np.abs(psi - psi_ref))
    if lost:
        tracking = math.inf
    elif after.any():
        tracking = float(np.degrees(np.max(error[after])))
    else:
        tracking = math.nan
    return peak, float(recovery), tracking


def channel_currents(t, current, lost_time: float = math.nan) -> tuple[np.ndarray, np.ndarray]:
    """Peak |i| and RMS current sqrt(mean(i^2)) per driver channel [A] of a run's sampled currents (T, channels).

    Samples from the time a run left the model on are left out (its state is frozen there).
    """
    t = np.asarray(t, float)
    current = np.asarray(current, float).reshape(len(t), -1)
    keep = t < lost_time if math.isfinite(lost_time) else np.ones(len(t), bool)
    if not keep.any():
        keep[:1] = True
    values = current[keep]
    return np.max(np.abs(values), axis=0), np.sqrt(np.mean(values**2, axis=0))
