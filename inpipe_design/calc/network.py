"""The robot in the pipes of a water network: drag, wall press and traction per pipe, trip timing and energy.

Each pipe is judged at its own radius H = D / 2 by the functions ``inpipe drag`` and ``inpipe spring`` use (no
second formula): the drag of the pipe's flow against the robot (:func:`~inpipe_design.calc.drag.drag_force` on the
frontal area and blockage at H), the traction each wheel must give with the rolling resistance of the chosen
spring's real press (:func:`~inpipe_design.calc.traction.coupled_traction` on
:func:`~inpipe_design.calc.spring.wheel_press_terms`), and the top wheel's rolling margin
(:func:`~inpipe_design.calc.spring.rolling_margin`). Then the trip: when the robot is in each pipe of a route, at
which departures every pipe stays inspectable under the hourly flows, the turn at each junction and the energy.

Pure functions on SI floats; they broadcast over numpy arrays (pipes, and hours by pipes).
"""

from __future__ import annotations

import numpy as np

from inpipe_design.calc.battery import BatteryPack, temperature_capacity_fraction
from inpipe_design.calc.constants import STANDARD_GRAVITY
from inpipe_design.calc.drag import (
    DragGeometry,
    blockage_factor,
    blockage_ratio,
    drag_force,
    frontal_area,
    relative_speed,
)
from inpipe_design.calc.geometry import ArmGeometry
from inpipe_design.calc.spring import rolling_margin, wheel_press_terms
from inpipe_design.calc.traction import coupled_traction

__all__ = [
    "pipe_drag",
    "press_traction",
    "trip_times",
    "departure_windows",
    "turn_angles",
    "usable_pack_energy",
]

def pipe_drag(pipe_radius, flow_speed, robot_speed, *, density, drag_coefficient, geometry: DragGeometry,
              blockage_model="continuity"):
    """Drag F_d [N] on the robot moving against the flow of a pipe of radius H, and the blockage ratio B [-].

    F_d = 1/2 rho C_d A(H) (v_robot + v_flow)^2 k_B(B), B = A(H) / (pi H^2): the drag step's law
    (:mod:`inpipe_design.calc.drag`) at each pipe's radius and flow.

    Parameters
    ----------
    pipe_radius : float or array_like
        Inner pipe radius H [m], inside the arm's reach.
    flow_speed : float or array_like
        Mean water speed |v_flow| in the pipe [m/s]; broadcasts with ``pipe_radius`` (e.g. hours x pipes).
    robot_speed : float
        Robot speed along the pipe [m/s].
    density : float
        Water density rho [kg/m^3].
    drag_coefficient : float
        Drag coefficient C_d [-].
    geometry : DragGeometry
        The robot's frontal geometry.
    blockage_model : {"continuity", "none"}, optional
        Blockage correction (:func:`~inpipe_design.calc.drag.blockage_factor`).

    Returns
    -------
    drag : numpy.ndarray
        Drag F_d [N], broadcast over ``pipe_radius`` and ``flow_speed``; NaN where the robot fills the pipe (B >= 1).
    blockage : numpy.ndarray
        Blockage ratio B [-], shaped like ``pipe_radius``.

    References
    ----------
    Kazeminasab et al., section III and Fig. 7 (the robot against the flow).
    """
    radius = np.asarray(pipe_radius, dtype=float)
    area = frontal_area(radius, geometry)
    blockage = np.asarray(blockage_ratio(area, radius), dtype=float)
    fits = blockage < 1.0
    factor = np.where(fits, blockage_factor(np.where(fits, blockage, 0.0), blockage_model), np.nan)
    v_rel = relative_speed(robot_speed, np.abs(np.asarray(flow_speed, dtype=float)), "opposing")
    return np.asarray(drag_force(density, drag_coefficient, area, v_rel, factor), dtype=float), blockage


def press_traction(pipe_radius, drag, *, stiffness, arm: ArmGeometry, mass, inclination, number_of_wheels,
                   friction_coefficient, rolling_resistance_coefficient, gravity=STANDARD_GRAVITY):
    """Traction f_s [N] each wheel gives against the drag at radius H, and the top wheel's rolling margin [-].

    The wheels work against L = F_d + m g sin(eps); with the rolling resistance of the chosen spring's press,
    f_s = (L / n + c_rr A) / (1 + c_rr B) (:func:`~inpipe_design.calc.traction.coupled_traction`); the top wheel
    rolls without slip when mu_s N_available / f_s >= 1 (:func:`~inpipe_design.calc.spring.rolling_margin`).

    Parameters
    ----------
    pipe_radius : float or array_like
        Inner pipe radius H [m], inside the arm's reach.
    drag : float or array_like
        Drag F_d on the robot [N], broadcasting with ``pipe_radius``.
    stiffness : float
        Spring rate K of the design [N/m].
    arm : ArmGeometry
        Arm dimensions (with the spring's free length).
    mass : float
        Robot mass m [kg].
    inclination : float
        Pipe inclination eps [rad].
    number_of_wheels : int
        Driven wheels n.
    friction_coefficient : float
        Static friction coefficient mu_s [-].
    rolling_resistance_coefficient : float
        Rolling resistance coefficient c_rr [-].
    gravity : float, optional
        Acceleration of gravity g [m/s^2].

    Returns
    -------
    traction : numpy.ndarray
        Traction f_s per wheel [N].
    margin : numpy.ndarray
        Rolling margin mu_s N_available / f_s of the top wheel [-] (>= 1 rolls).

    References
    ----------
    Kazeminasab et al., section III.A, eqs 6-17; docs/spring.md (rolling resistance from the real press).
    """
    radius = np.asarray(pipe_radius, dtype=float)
    load = np.asarray(drag, dtype=float) + mass * gravity * np.sin(inclination)
    press, drop = wheel_press_terms(radius, stiffness, arm)
    traction = np.asarray(coupled_traction(load, number_of_wheels, rolling_resistance_coefficient, press, drop),
                          dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        margin = rolling_margin(radius, stiffness, traction, friction_coefficient, mass, inclination, arm)
    return traction, np.asarray(margin, dtype=float)


def trip_times(lengths, speed):
    """When the robot enters and leaves each pipe of a route [s], leaving the first node at t = 0.

    Parameters
    ----------
    lengths : array_like
        Pipe lengths in travel order [m].
    speed : float
        Robot speed [m/s].

    Returns
    -------
    enter : numpy.ndarray
        Time the robot enters each pipe [s].
    leave : numpy.ndarray
        Time it leaves each pipe [s].
    """
    leave = np.cumsum(np.asarray(lengths, dtype=float)) / speed
    return np.concatenate(([0.0], leave[:-1])), leave


def departure_windows(passes, enter, leave, step, period_steps):
    """Which departures keep every pipe of a route inspectable while the robot is in it.

    The flows are piecewise constant over the hydraulic report steps (``passes[k, i]``: pipe i is inspectable under
    the flows of step k); a departure at step d finds pipe i at steps d + floor(enter_i / step) ...
    d + floor(leave_i / step); a step past the last one is taken modulo ``period_steps`` (the demand patterns
    repeat).

    Parameters
    ----------
    passes : array_like of bool
        Verdict per report step and route pipe, shape (steps, pipes).
    enter : array_like
        Time the robot enters each route pipe after departure [s].
    leave : array_like
        Time it leaves each route pipe [s].
    step : float
        Report time step of the flows [s].
    period_steps : int
        Steps after which the flows repeat (at least 1).

    Returns
    -------
    numpy.ndarray of bool
        One entry per departure step d in 0 .. steps - 1: the whole trip stays inspectable.
    """
    passes = np.asarray(passes, dtype=bool)
    steps = passes.shape[0]
    first = np.floor(np.asarray(enter, dtype=float) / step).astype(int)
    last = np.floor(np.asarray(leave, dtype=float) / step).astype(int)
    period = max(int(period_steps), 1)
    ok = np.ones(steps, dtype=bool)
    for i in range(passes.shape[1]):
        for offset in range(int(first[i]), int(last[i]) + 1):
            rows = np.arange(steps) + offset
            rows = np.where(rows < steps, rows, rows % period)
            ok &= passes[np.minimum(rows, steps - 1), i]
    return ok


def turn_angles(points):
    """Turn angle [rad] at each interior node of a polyline: 0 straight on, pi a U-turn; NaN without a direction.

    Parameters
    ----------
    points : array_like
        Node coordinates in travel order, shape (nodes, 2) [any length unit; the angle does not depend on it].

    Returns
    -------
    numpy.ndarray
        Turn angle at nodes 1 .. nodes - 2 [rad]; NaN where a segment has zero length (no coordinates).
    """
    xy = np.asarray(points, dtype=float).reshape(-1, 2)
    if xy.shape[0] < 3:
        return np.zeros(0)
    seg = np.diff(xy, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    a, b = seg[:-1], seg[1:]
    la, lb = length[:-1], length[1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        cos = np.clip((a * b).sum(axis=1) / (la * lb), -1.0, 1.0)
    return np.where((la > 0) & (lb > 0), np.arccos(cos), np.nan)


def usable_pack_energy(pack: BatteryPack, temperature, depth_of_discharge=None):
    """Energy a pack can deliver [W*h]: V_n C DoD f_T (nominal energy, usable depth of discharge, temperature).

    Parameters
    ----------
    pack : BatteryPack
        The pack.
    temperature : float
        Battery temperature [K].
    depth_of_discharge : float, optional
        Usable depth of discharge [-]; default the pack's ``usable_dod``.

    Returns
    -------
    float
        Usable energy [W*h].
    """
    dod = pack.usable_dod if depth_of_discharge is None else depth_of_discharge
    fraction = float(temperature_capacity_fraction(temperature, pack.cold_capacity_fraction_0C))
    return pack.energy_Wh * dod * fraction
