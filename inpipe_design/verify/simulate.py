"""Criteria of a simulated scenario -> pass/fail margins (``sim.<scenario>.<criterion>``)."""

from __future__ import annotations

import math
from dataclasses import replace

from inpipe_design.config.schema_control import Criteria
from inpipe_design.sim.metrics import RunMetrics
from inpipe_design.verify.margins import Margin, at_most

__all__ = ["scenario_margins"]


def scenario_margins(name: str, metrics: RunMetrics, criteria: Criteria, *, open_loop: bool = False,
                     driver_current_limit: float | None = None, driver_name: str = "the driver",
                     driver_peak_current_limit: float | None = None,
                     disturbance: str = "", disturbance_start: float | None = None) -> list[Margin]:
    """One margin per criterion. A band never entered counts as an infinite entry time (fails).

    ``disturbance`` describes the run's disturbance or test conditions (e.g. ``torque_step of 5 N*m on psi at 3 s``):
    a run that left the model names it as what it could not hold; with ``disturbance_start`` [s] the body-rate
    envelope leaves out the transient after it (sim.metrics); ``sim.<scenario>.tilt_tracking_error`` measures the true
    tilt against the controller's tilt reference after the start-up transient.

    With ``driver_current_limit`` [A] (the driver's continuous rating per channel) the closed loop also gets
    ``sim.<scenario>.driver_current_rms`` (the RMS over the run of any channel, against the continuous rating: it
    sets the heating) and ``sim.<scenario>.driver_current`` (peak |i| of any channel) against
    ``driver_peak_current_limit`` [A], the repetitive peak rating (the catalog's ``peak_current_repetitive``), or
    the continuous rating when the catalog gives no peak rating.
    """
    prefix = f"sim.{name}"
    lost = metrics.left_model_at_s
    against = f" against the {disturbance}" if disturbance else ""
    cause = (f"the run left the model at t = {lost:.3g} s (a wheel lost the wall): the controller could not hold "
             f"the body{against} (peak motor voltage {metrics.peak_voltage_V:.3g} V, peak current "
             f"{metrics.peak_current_A:.3g} A)" if math.isfinite(lost) else "")
    tracking = metrics.tilt_tracking_error_deg
    tracking_cause = (f"the true tilt left its reference by {tracking:.3g} deg{against} (peak motor voltage "
                      f"{metrics.peak_voltage_V:.3g} V, peak current {metrics.peak_current_A:.3g} A)"
                      if math.isfinite(tracking) else
                      f"no sample after the {criteria.transient_time:.3g} s transient (criteria.transient_time): "
                      f"the run is too short to judge")
    settle_again = (f", outside the {criteria.transient_time:.3g} s after the disturbance starts at "
                    f"{disturbance_start:.3g} s" if disturbance_start is not None else "")
    entry = metrics.band_entry_time_s if math.isfinite(metrics.band_entry_time_s) else math.inf
    envelope = metrics.body_rate_envelope_deg_per_s
    margins = [
        at_most(f"{prefix}.band_entry_time", entry, criteria.max_band_entry_time, "s",
                source="criteria.max_band_entry_time",
                description=f"|phi|, |psi| enter +/-{math.degrees(criteria.attitude_band):.3g} deg for good",
                cause=cause),
        at_most(f"{prefix}.body_rate", envelope if math.isfinite(envelope) else math.inf,
                math.degrees(criteria.max_body_rate), "deg/s", source="criteria.max_body_rate",
                description=f"largest |body rate| about any axis after the band entry and "
                            f"{criteria.transient_time:.3g} s{settle_again}", cause=cause),
        at_most(f"{prefix}.slip_ratio", metrics.max_slip_ratio, criteria.max_slip_ratio, "1",
                source="criteria.max_slip_ratio",
                description=f"max traction / (mu_s N) over wheels and time, worst at t = "
                            f"{metrics.max_slip_ratio_time_s:.3g} s", cause=cause),
        at_most(f"{prefix}.tilt_tracking_error", tracking if math.isfinite(tracking) else math.inf,
                math.degrees(criteria.max_tilt_tracking_error), "deg", source="criteria.max_tilt_tracking_error",
                description=f"largest |phi - phi_ref|, |psi - psi_ref| of the true state after "
                            f"{criteria.transient_time:.3g} s{against}; peak tilt {metrics.peak_tilt_deg:.3g} deg, "
                            f"recovery {metrics.recovery_time_s:.3g} s", cause=cause or tracking_cause),
    ]
    if not open_loop:
        settle = metrics.velocity_settling_time_s
        margins += [
            at_most(f"{prefix}.velocity_settling_time", settle if math.isfinite(settle) else math.inf,
                    criteria.max_velocity_settling_time, "s", source="criteria.max_velocity_settling_time",
                    description=f"velocity within +/-{criteria.velocity_band * 100:.3g} % of V_d for good",
                    cause=cause),
            at_most(f"{prefix}.velocity_error", metrics.velocity_steady_error, criteria.max_velocity_error, "1",
                    source="criteria.max_velocity_error", description="relative velocity error over the last second",
                    cause=cause),
        ]
        if driver_current_limit is not None:
            peaks = ", ".join(f"{v:.3g}" for v in metrics.driver_current_peak_per_channel_A)
            rms = ", ".join(f"{v:.3g}" for v in metrics.driver_current_rms_per_channel_A)
            continuous = f"catalog {driver_name}: max. continuous current per channel"
            if driver_peak_current_limit is None:
                peak_limit, peak_source = driver_current_limit, continuous + " (the catalog gives no peak rating)"
            else:
                peak_limit = driver_peak_current_limit
                peak_source = f"catalog {driver_name}: repetitive peak current per channel"
            margins += [
                at_most(f"{prefix}.driver_current", metrics.driver_current_peak_A, peak_limit, "A",
                        source=peak_source,
                        description=f"peak |current| of any driver channel (channels: {peaks} A)"),
                at_most(f"{prefix}.driver_current_rms", metrics.driver_current_rms_A, driver_current_limit, "A",
                        source=continuous,
                        description=f"RMS current over the run of any driver channel (channels: {rms} A)"),
            ]
    if math.isfinite(lost):
        margins = [_unjudged(m, lost, cause) for m in margins]
    return margins


def _unjudged(margin: Margin, lost: float, cause: str) -> Margin:
    """A run that left the model has no samples after ``lost``: a largest value measured before it only bounds the
    run's from below, so it can fail a margin but never pass one (a driver current of 0 A over the first 5 ms)."""
    if not margin.passed:
        return margin if margin.cause else replace(margin, cause=cause)
    return replace(margin, value=math.nan, passed=False, cause=cause,
                   description=f"not judged: the run ended at t = {lost:.3g} s; {margin.description}")
