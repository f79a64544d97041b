"""Region of attraction: the class of one simulated grid point, and the smallest tilt the map does not recover.

Classes (in the order they are decided; the first that applies wins):

* ``wheel_lift_off``: a wall normal force went negative at a sample inside the model (the wheel would leave the
  wall; the model keeps it pressed, so nothing after that is physics);
* ``saturated_diverged``: the run never entered the attitude band for good (or left the model), a motor voltage
  reached its limit V_s - V_0, and the tilt grew beyond its initial value (or the run left the model);
* ``left_model``: any other reason the run stopped or never entered the band (e.g. a wheel cannot reach the wall
  from the initial pose, or the band is never entered without saturating), with the reason;
* ``recovered_with_slip``: it entered the band for good, but the slip ratio traction / (mu_s N) exceeds
  ``criteria.max_slip_ratio`` (the wheels would skid: the recovery needs more friction than the wall gives);
* ``missed_criterion``: it entered the band within the slip limit, but another scenario criterion failed
  (late band entry, body rate, velocity, driver current), named in the reason;
* ``recovered``: it entered the band and met every scenario criterion.

The tilt of a point is the Euclidean norm |(phi0, psi0)| = sqrt(phi0^2 + psi0^2) of its initial pitch and yaw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from inpipe_design.verify.margins import Margin, at_least

__all__ = ["REGION_CLASSES", "RECOVERED", "PointClass", "classify_point", "tilt_norm", "min_unrecovered_tilt",
           "region_margin", "run_events"]

RECOVERED = "recovered"
#: Every class, in the order of the legend (recovered first).
REGION_CLASSES = ("recovered", "recovered_with_slip", "missed_criterion", "wheel_lift_off", "saturated_diverged",
                  "left_model")


@dataclass(frozen=True)
class PointClass:
    name: str
    reason: str


def tilt_norm(phi0, psi0):
    """|(phi0, psi0)| = sqrt(phi0^2 + psi0^2), in the unit of its inputs."""
    return np.hypot(phi0, psi0)


def run_events(t, normal_force, voltage, voltage_limit: float, phi, psi, lost_time: float = math.nan) -> dict:
    """Facts of one run from its samples, up to the time it left the model (NaN: it did not).

    Parameters: t (T,) [s]; normal_force, voltage (T, 3) [N, V]; voltage_limit [V]; phi, psi (T,) [rad].
    Returns ``lift_off_time_s`` (first sample with a normal force < 0, NaN: none), ``lift_off_force_N`` (the most
    negative normal force then), ``saturated`` (a voltage reached the limit), ``final_tilt_rad`` (the norm of the
    tilt at the last sample inside the model) and ``initial_tilt_rad``.
    """
    t = np.asarray(t, float)
    inside = t < lost_time if math.isfinite(lost_time) else np.ones(len(t), bool)
    inside &= np.isfinite(np.asarray(phi, float)) & np.isfinite(np.asarray(psi, float))
    if not inside.any():
        inside[:1] = True
    force = np.asarray(normal_force, float)[inside]
    low = np.nanmin(force, axis=1) if force.size else np.array([math.nan])
    negative = np.nonzero(low < 0.0)[0]
    volts = np.abs(np.asarray(voltage, float)[inside])
    saturated = bool(np.any(volts >= voltage_limit * (1.0 - 1e-9)))
    tilt = tilt_norm(np.asarray(phi, float)[inside], np.asarray(psi, float)[inside])
    return {"lift_off_time_s": float(t[inside][negative[0]]) if negative.size else math.nan,
            "lift_off_force_N": float(low[negative[0]]) if negative.size else math.nan,
            "saturated": saturated, "final_tilt_rad": float(tilt[-1]), "initial_tilt_rad": float(tilt[0])}


def classify_point(events: dict, band_entry_time_s: float, left_model_at_s: float, max_slip_ratio: float,
                   slip_limit: float, margins: list[Margin], *, duration: float, band_deg: float) -> PointClass:
    """The class of one run (module docstring) from :func:`run_events`, its metrics and its scenario margins."""
    lost = math.isfinite(left_model_at_s)
    if math.isfinite(events["lift_off_time_s"]):
        return PointClass("wheel_lift_off", f"a wall normal force reached {events['lift_off_force_N']:.3g} N at "
                                            f"t = {events['lift_off_time_s']:.3g} s")
    entered = math.isfinite(band_entry_time_s) and not lost
    if not entered:
        grew = lost or events["final_tilt_rad"] > events["initial_tilt_rad"]
        if events["saturated"] and grew:
            how = f"left the model at t = {left_model_at_s:.3g} s" if lost else (
                f"tilt {math.degrees(events['final_tilt_rad']):.3g} deg at the end")
            return PointClass("saturated_diverged", f"a motor voltage at its limit and the tilt grew ({how})")
        if lost:
            return PointClass("left_model", f"left the model at t = {left_model_at_s:.3g} s: a wheel cannot reach "
                                            f"the wall (no arm angle in its range)")
        return PointClass("left_model", f"never entered +/-{band_deg:.3g} deg for good in {duration:.3g} s")
    failed = [m for m in margins if not m.passed]
    others = ", ".join(f"{m.name.rsplit('.', 1)[-1]} {m.value:.3g} {m.unit}" for m in failed
                       if not m.name.endswith(".slip_ratio"))
    if max_slip_ratio > slip_limit:
        return PointClass("recovered_with_slip", f"slip ratio {max_slip_ratio:.3g} > {slip_limit:.3g}"
                                                 + (f"; also {others}" if others else ""))
    if failed:
        return PointClass("missed_criterion", others)
    return PointClass(RECOVERED, f"entered +/-{band_deg:.3g} deg at t = {band_entry_time_s:.3g} s")


def min_unrecovered_tilt(phi0, psi0, classes) -> float:
    """The smallest |(phi0, psi0)| of the points not recovered (unit of the inputs); inf when every point is."""
    phi0, psi0 = np.asarray(phi0, float), np.asarray(psi0, float)
    bad = np.asarray([c != RECOVERED for c in classes], bool)
    return float(np.min(tilt_norm(phi0[bad], psi0[bad]))) if bad.any() else math.inf


def region_margin(min_unrecovered_deg: float, grid_bound_deg: float, limit_deg: float, cause: str = "") -> Margin:
    """``region.min_unrecovered_tilt`` >= ``criteria.min_recoverable_tilt`` [deg].

    When every grid point is recovered the map only shows that the region holds the grid's inscribed circle:
    the value is then ``grid_bound_deg`` (the smaller half-range), a lower bound.
    """
    value = min_unrecovered_deg if math.isfinite(min_unrecovered_deg) else grid_bound_deg
    note = "" if math.isfinite(min_unrecovered_deg) else (" (every grid point recovered: the value is the grid's "
                                                          "smaller half-range, a lower bound)")
    return at_least("region.min_unrecovered_tilt", value, limit_deg, "deg", source="criteria.min_recoverable_tilt",
                    description="smallest initial tilt sqrt(phi0^2 + psi0^2) of the map's grid not recovered, "
                                "over its velocities" + note, cause=cause)
