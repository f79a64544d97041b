"""Drag on the robot in the pipe (paper section III, Fig. 7).

F_d = 1/2 rho C_d A v_rel^2 / (1 - B)^2, with

* v_rel = v_robot + v_flow against the flow, |v_robot - v_flow| with it;
* A(H) the robot's frontal area with the arms at the angle that puts the wheels on a pipe of radius H:
  body disc + visible arm strips + wheels seen edge-on (arm/wheel overlap neglected);
* B = A / (pi H^2) the blockage ratio, and the continuity blockage correction 1/(1 - B)^2: the water
  passing the body speeds up to v_rel / (1 - B) in the free annulus (mass conservation; the first-order
  solid + wake blockage of closed test sections, Barlow, Rae & Pope, Low-Speed Wind Tunnel Testing,
  3rd ed. 1999, ch. 9);
* C_d calibrated so the paper's robot gives the paper's CFD value, 18 N, at the extreme condition
  (docs/power.md: :data:`DEFAULT_DRAG_COEFFICIENT`, :func:`calibrate_drag_coefficient`).

Pure functions on SI floats; they broadcast over numpy arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inpipe_design.calc.geometry import arm_angle

__all__ = [
    "DragGeometry",
    "relative_speed",
    "drag_sign",
    "frontal_area",
    "blockage_ratio",
    "blockage_factor",
    "drag_force",
    "calibrate_drag_coefficient",
    "PaperCfdReference",
    "PAPER_CFD",
    "DEFAULT_DRAG_COEFFICIENT",
]


@dataclass(frozen=True)
class DragGeometry:
    """What the flow sees of the robot [m]: body, arms (shared arm geometry) and wheels.

    Parameters
    ----------
    body_diameter : float
        Diameter D_b of the central processor seen by the flow [m].
    arm_width : float
        Width w_a of one arm seen end-on [m].
    wheel_width : float
        Width w_w of one wheel [m].
    hinge_radius : float
        Radial position r_O of the arm hinges [m].
    arm_length : float
        Hinge-to-axle arm length l [m].
    wheel_radius : float
        Wheel radius R_w [m].
    number_of_arms : int, optional
        Number of arm modules n (3).
    """

    body_diameter: float
    arm_width: float
    wheel_width: float
    hinge_radius: float
    arm_length: float
    wheel_radius: float
    number_of_arms: int = 3


@dataclass(frozen=True)
class PaperCfdReference:
    """The paper's CFD result (section III, Fig. 7) the default drag coefficient is calibrated against.

    Parameters
    ----------
    drag_force_N : float, optional
        Maximum drag from the CFD run [N] ("around 18N").
    robot_speed_m_per_s : float, optional
        Robot speed [m/s] (50 cm/s).
    flow_speed_m_per_s : float, optional
        Flow speed [m/s] (70 cm/s, opposite to the robot).
    pipe_radius_m : float, optional
        Pipe radius H [m] of the extended robot (outer diameter 22 in).
    gauge_pressure_Pa : float, optional
        Line pressure above atmospheric [Pa] (413 kPa, section VI).
    temperature_K : float, optional
        Water temperature [K]; not given in the paper, 15 degC assumed.

    References
    ----------
    Kazeminasab et al., section III and Fig. 7 (CFD in SolidWorks); section VI (413 kPa).
    """

    drag_force_N: float = 18.0            # "the maximum drag force was computed to be around 18N"
    robot_speed_m_per_s: float = 0.5      # "The robot velocity is 50cm/s"
    flow_speed_m_per_s: float = 0.7       # "the flow velocity is 70cm/s", opposite directions
    pipe_radius_m: float = 11 * 0.0254    # "extended situation (outer diameter is 22 inch)"
    gauge_pressure_Pa: float = 413e3      # section VI: 413 kPa
    temperature_K: float = 288.15         # not given in the paper: 15 degC assumed (as configs/paper.yaml)


PAPER_CFD = PaperCfdReference()

#: C_d of the paper's robot, calibrated with :func:`calibrate_drag_coefficient` on the drag geometry of
#: configs/paper.yaml at :data:`PAPER_CFD` (continuity blockage); tests/drag_test.py recomputes it.
DEFAULT_DRAG_COEFFICIENT = 0.924


def relative_speed(robot_speed, flow_speed, direction="opposing"):
    """Water speed relative to the robot v_rel [m/s]: v_r + v_f when opposing, |v_r - v_f| when aiding.

    Parameters
    ----------
    robot_speed : float or array_like
        Robot speed v_r along the pipe [m/s].
    flow_speed : float or array_like
        Flow speed v_f [m/s].
    direction : {"opposing", "aiding"}, optional
        Whether the flow runs against the robot (the paper's extreme condition) or with it.

    Returns
    -------
    float or numpy.ndarray
        Relative speed v_rel >= 0 [m/s].

    Raises
    ------
    ValueError
        For any other ``direction``.
    """
    if direction == "opposing":
        return np.asarray(robot_speed) + flow_speed
    if direction == "aiding":
        return np.abs(np.asarray(robot_speed) - flow_speed)
    raise ValueError(f"direction must be 'opposing' or 'aiding', not {direction!r}")


def drag_sign(robot_speed, flow_speed, direction="opposing"):
    """Sign of the drag along the robot's motion [-].

    +1 when the water holds the robot back (against the flow, or a slower flow with it), -1 when a faster
    flow pushes it along, 0 when robot and flow move together.

    Parameters
    ----------
    robot_speed : float or array_like
        Robot speed v_r along the pipe [m/s].
    flow_speed : float or array_like
        Flow speed v_f [m/s].
    direction : {"opposing", "aiding"}, optional
        Whether the flow runs against the robot or with it.

    Returns
    -------
    numpy.ndarray
        +1, -1 or 0 [-], shaped like ``robot_speed``.

    Raises
    ------
    ValueError
        For any other ``direction``.
    """
    if direction == "opposing":
        return np.ones_like(np.asarray(robot_speed, dtype=float))
    if direction == "aiding":
        return np.sign(np.asarray(robot_speed, dtype=float) - flow_speed)
    raise ValueError(f"direction must be 'opposing' or 'aiding', not {direction!r}")


def frontal_area(pipe_radius, geometry: DragGeometry):
    """Frontal area A(H) [m^2] of the robot with its wheels on a pipe of radius H.

    A = pi D_b^2 / 4 + n w_a max(0, r_O + l sin(beta) - max(r_O, D_b / 2)) + n w_w 2 R_w,
    beta = asin((H - r_O - R_w) / l) (shared arm geometry, calc.geometry.arm_angle).

    Parameters
    ----------
    pipe_radius : float or array_like
        Inner pipe radius H [m].
    geometry : DragGeometry
        Body, arm and wheel dimensions.

    Returns
    -------
    float or numpy.ndarray
        Frontal area A [m^2], shaped like ``pipe_radius``.

    Raises
    ------
    InfeasibleDesignError
        For a radius outside the arm's reach (from :func:`~inpipe_design.calc.geometry.arm_angle`).
    """
    g = geometry
    beta = arm_angle(pipe_radius, g.hinge_radius, g.arm_length, g.wheel_radius)
    axle_radius = g.hinge_radius + g.arm_length * np.sin(beta)
    visible_arm = np.maximum(0.0, axle_radius - np.maximum(g.hinge_radius, g.body_diameter / 2.0))
    body = np.pi * g.body_diameter**2 / 4.0
    return body + g.number_of_arms * (g.arm_width * visible_arm + g.wheel_width * 2.0 * g.wheel_radius)


def blockage_ratio(area, pipe_radius):
    """B = A / (pi H^2) [-], the fraction of the pipe section the robot fills.

    Parameters
    ----------
    area : float or array_like
        Frontal area A of the robot [m^2].
    pipe_radius : float or array_like
        Inner pipe radius H [m].

    Returns
    -------
    float or numpy.ndarray
        Blockage ratio B [-].
    """
    return np.asarray(area) / (np.pi * np.asarray(pipe_radius) ** 2)


def blockage_factor(blockage, model="continuity"):
    """Multiplier of the unbounded drag for a body in a pipe: 1 / (1 - B)^2 (continuity) or 1 (none).

    Parameters
    ----------
    blockage : float or array_like
        Blockage ratio B [-].
    model : {"continuity", "none"}, optional
        Blockage correction: continuity (the flow past the body speeds up to v_rel / (1 - B)) or none.

    Returns
    -------
    float or numpy.ndarray
        Blockage factor k_B [-].

    Raises
    ------
    ValueError
        For any other ``model``.

    References
    ----------
    Barlow, Rae & Pope, Low-Speed Wind Tunnel Testing, 3rd ed. 1999, ch. 9 (solid and wake blockage).
    """
    if model == "none":
        return np.ones_like(np.asarray(blockage, dtype=float))
    if model == "continuity":
        return 1.0 / (1.0 - np.asarray(blockage)) ** 2
    raise ValueError(f"blockage model must be 'continuity' or 'none', not {model!r}")


def drag_force(density, drag_coefficient, area, relative_speed, blockage_multiplier=1.0):
    """F_d = 1/2 rho C_d A v_rel^2 k_B [N] (paper section III; k_B the blockage factor).

    Parameters
    ----------
    density : float or array_like
        Water density rho [kg/m^3].
    drag_coefficient : float
        Drag coefficient C_d [-].
    area : float or array_like
        Frontal area A [m^2].
    relative_speed : float or array_like
        Water speed relative to the robot v_rel [m/s].
    blockage_multiplier : float or array_like, optional
        Blockage factor k_B [-] (:func:`blockage_factor`); 1 for an unbounded flow.

    Returns
    -------
    float or numpy.ndarray
        Drag force magnitude F_d [N].

    References
    ----------
    Kazeminasab et al., section III and Fig. 7 (drag F_d from the CFD work, about 18 N at the extreme condition).
    """
    return 0.5 * density * drag_coefficient * area * np.asarray(relative_speed) ** 2 * blockage_multiplier


def calibrate_drag_coefficient(reference_drag, density, area, relative_speed, blockage_multiplier):
    """C_d that makes :func:`drag_force` give ``reference_drag`` [N]: 2 F / (rho A v^2 k_B) [-].

    Parameters
    ----------
    reference_drag : float
        Drag force F to reproduce [N] (the paper's 18 N).
    density : float
        Water density rho [kg/m^3].
    area : float
        Frontal area A [m^2].
    relative_speed : float
        Water speed relative to the robot v [m/s].
    blockage_multiplier : float
        Blockage factor k_B [-].

    Returns
    -------
    float
        Drag coefficient C_d [-].

    References
    ----------
    Kazeminasab et al., section III and Fig. 7 (18 N at 0.5 m/s against 0.7 m/s, 22 in outer diameter).
    """
    return 2.0 * reference_drag / (density * area * relative_speed**2 * blockage_multiplier)
