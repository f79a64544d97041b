"""Traction each wheel must give (paper section III.A: 6 N per wheel from the 18 N drag).

n f_s = F_d + m g sin(eps) + F_rr, with the rolling resistance of all wheels F_rr = c_rr sum(N) and the
smallest normal forces consistent with the spring sizing: every wheel pressed with at least F_N = f_s / mu_s
(eqs 6, 17) and the weight carried, sum(N) = n f_s / mu_s + m g cos(eps). Solved for f_s:

    f_s = (F_d + m g sin(eps) + c_rr m g cos(eps)) / (n (1 - c_rr / mu_s))      (driving)

F_d is signed: positive when the water holds the robot back (against the flow, or with a slower flow),
negative when a faster flow pushes it along. eps > 0 means the robot climbs. When drag and slope push the
robot forward harder than rolling resistance holds it, the wheels must brake; rolling resistance then helps:

    f_s = -(F_d + m g sin(eps) + c_rr m g cos(eps)) / (n (1 + c_rr / mu_s))     (braking)

Either way f_s is the friction magnitude the spring must make possible. With c_rr = 0, eps = 0 this is the
paper's f_s = F_d / 3.
"""

from __future__ import annotations

import numpy as np

from inpipe_design.calc.constants import STANDARD_GRAVITY
from inpipe_design.errors import InfeasibleDesignError

__all__ = ["traction_per_wheel", "rolling_resistance", "coupled_traction"]


def traction_per_wheel(drag, mass, inclination, number_of_wheels, friction_coefficient,
                       rolling_resistance_coefficient=0.0, gravity=STANDARD_GRAVITY):
    """Traction magnitude f_s [N] each of the n wheels must give; driving or braking (module docstring).

    The wheels work against the signed drag [N] (positive: holds the robot back), the slope eps [rad] and
    rolling resistance.

    Parameters
    ----------
    drag : float or array_like
        Signed drag F_d [N]: positive when the water holds the robot back, negative when it pushes it along.
    mass : float or array_like
        Robot mass m [kg].
    inclination : float or array_like
        Pipe inclination eps [rad] (positive: the robot climbs).
    number_of_wheels : int or array_like
        Number of driven wheels n [-].
    friction_coefficient : float or array_like
        Static friction coefficient mu_s [-].
    rolling_resistance_coefficient : float or array_like, optional
        Rolling resistance coefficient c_rr [-]; must be below ``friction_coefficient``.
    gravity : float, optional
        Acceleration of gravity g [m/s^2].

    Returns
    -------
    numpy.ndarray
        Traction magnitude f_s per wheel [N], broadcast over ``drag`` and ``inclination``.

    Raises
    ------
    InfeasibleDesignError
        When c_rr >= mu_s (key ``drag.rolling_resistance_coefficient``).

    References
    ----------
    Kazeminasab et al., section III.A (each wheel gives 6 N, the 18 N CFD drag over three wheels) and
    eqs 6, 17 (F_N = f_s / mu_s).
    """
    bad = ~(np.asarray(rolling_resistance_coefficient) < np.asarray(friction_coefficient))
    if np.any(bad):
        c_rr, mu = (float(np.broadcast_to(v, bad.shape)[bad][0]) if bad.ndim else float(v)
                    for v in (rolling_resistance_coefficient, friction_coefficient))
        raise InfeasibleDesignError(
            f"rolling resistance coefficient {c_rr:.4g} must be smaller than the "
            f"friction coefficient {mu:.4g}: the wheels could never out-pull their own resistance",
            key="drag.rolling_resistance_coefficient",
        )
    weight = mass * gravity
    load = np.asarray(drag) + weight * np.sin(inclination) + rolling_resistance_coefficient * weight * np.abs(
        np.cos(inclination))
    ratio = rolling_resistance_coefficient / friction_coefficient
    # load > 0: the wheels drive (their own resistance grows with f_s); load < 0: they brake (it helps).
    return np.where(load >= 0.0, load / (number_of_wheels * (1.0 - ratio)),
                    -load / (number_of_wheels * (1.0 + ratio)))


def rolling_resistance(traction, mass, inclination, number_of_wheels, friction_coefficient,
                       rolling_resistance_coefficient, gravity=STANDARD_GRAVITY):
    """F_rr = c_rr (n f_s / mu_s + m g |cos(eps)|) [N], the rolling resistance of all wheels.

    Parameters
    ----------
    traction : float or array_like
        Traction f_s per wheel [N].
    mass : float
        Robot mass m [kg].
    inclination : float or array_like
        Pipe inclination eps [rad].
    number_of_wheels : int
        Number of wheels n.
    friction_coefficient : float
        Static friction coefficient mu_s [-].
    rolling_resistance_coefficient : float
        Rolling resistance coefficient c_rr [-].
    gravity : float, optional
        Acceleration of gravity g [m/s^2].

    Returns
    -------
    float or numpy.ndarray
        Rolling resistance F_rr of all wheels [N].
    """
    return rolling_resistance_coefficient * (number_of_wheels * np.asarray(traction) / friction_coefficient
                                             + mass * gravity * np.abs(np.cos(inclination)))


def coupled_traction(load_force, number_of_wheels, rolling_resistance_coefficient, press_at_zero_traction,
                     press_drop_per_traction):
    """Traction f_s [N] per wheel when the rolling resistance comes from the wheels' real press.

    n f_s = L + c_rr n N with the press of each wheel N = A - B f_s (the spring's press at zero traction A,
    less what the traction takes off it, B f_s: :func:`inpipe_design.calc.geometry.wall_normal_force` is linear
    in the traction). Driving (L / n + c_rr A >= 0): f_s = (L / n + c_rr A) / (1 + c_rr B); braking, the rolling
    resistance helps: f_s = -(L / n + c_rr A) / (1 - c_rr B). Broadcasts over radii.

    Parameters
    ----------
    load_force : float or array_like
        Signed drag plus slope force L = F_d + m g sin(eps) the wheels work against [N].
    number_of_wheels : int
        Driven wheels n.
    rolling_resistance_coefficient : float
        Rolling resistance coefficient c_rr [-].
    press_at_zero_traction : float or array_like
        Press A of one wheel with no traction [N].
    press_drop_per_traction : float or array_like
        B = dN/df_s [-]: press lost per newton of traction.

    Returns
    -------
    float or numpy.ndarray
        Traction magnitude f_s [N] of each wheel.

    References
    ----------
    Kazeminasab et al., section III.A (f_s = F_d / 3 with c_rr = 0); docs/spring.md (rolling resistance from the
    real press).
    """
    n, c_rr = number_of_wheels, rolling_resistance_coefficient
    drive = np.asarray(load_force, dtype=float) / n + c_rr * np.asarray(press_at_zero_traction, dtype=float)
    b = np.asarray(press_drop_per_traction, dtype=float)
    return np.where(drive >= 0.0, drive / (1.0 + c_rr * b), -drive / (1.0 - c_rr * b))
