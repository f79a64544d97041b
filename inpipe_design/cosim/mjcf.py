"""The MJCF model of the robot in its pipe, built from the design's resolved model parameters (docs/cosim.md).

Nothing is typed by hand: every number comes from :class:`~inpipe_design.dynamics.parameters.ModelParameters`
(the dynamics step's payload, the same numbers the Lagrangian model integrates), the wheel's own inertia
(``robot.inertia.wheel``; the rest of I_e, the reflected rotor and gearhead inertia n^2 (I_R + I_gh), is the
wheel joint's armature) and ``pipe.friction_coefficient``.

Frames (as docs/model.md): world X along the pipe axis, Z up; gravity g (-sin eps, 0, -cos eps). At zero tilt the
body frame is the world frame, its origin the centre of the hinge plane (the Lagrangian's pivot). Module i sits at
gamma_i (90, 210, 330 deg) with the radial unit e_r = (0, cos gamma, sin gamma) and the hinge axis
w = e_x x e_r: the hinge O = r_O e_r, the arm O -> W of length l at beta from the axis, the spring from the body
anchor B = O - t e_x + e_B e_r to the arm anchor A = O + a e + e_A n (e = cos b e_x + sin b e_r,
n = -sin b e_x + cos b e_r), the wheel centre W = O + l e. The arm joint angle is beta - beta0.

* Central body: free joint, mass m - 3 (m_arm + m_wheel), placed so the whole robot's centre of mass is e_c ahead
  of the pivot, its inertia I_t, I_a less the arms' and wheels' share at the upright pose (so the robot's total
  inertia about the pivot is the Lagrangian's).
* Arms: hinge about w at O, a thin rod of mass m_arm (not configured: the Lagrangian's arm is massless; a small
  default, docs/cosim.md).
* Wheels: a sphere of radius R_w (the Lagrangian's crowned wheel: the contact on the radial line through the
  centre) on a hinge about w with damping c_w and armature I_e - I_wheel.
* Wheel-wall friction: explicit contact pairs, anisotropic. The contact frame of a sphere on a box face is MuJoCo's
  default frame of the face normal (``mju_makeFrame``): for a radial normal (0, cos, sin) its first tangent is the
  circumferential direction and its second the pipe axis (tests/cosim_test.py checks this), so the pair friction
  (mu_lateral, mu, ...) puts mu along the rolling direction and mu_lateral across it: mu with
  ``dynamics.lateral_friction`` on, ~0 (1e-4) with it off, the counterpart of the toolkit's switch.
* Springs: spatial tendons A-B with stiffness K and spring length s0.
* Pipe wall: a closed ring of ``segments`` thin boxes whose inner faces are tangent to the circle of radius H,
  one face centred on each wheel's station; friction mu on the wheel-wall pairs only (nothing else collides).
* Motors: one affine actuator per wheel, torque = G u + b theta_dot with G, b from the motor model
  (:class:`~inpipe_design.sim.plant.MotorElectrics`, quasi-static electrics; the control is the voltage u).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from inpipe_design.dynamics.parameters import WHEEL_ANGLES_DEG, ModelParameters

__all__ = ["CosimModelOptions", "ModuleGeometry", "module_geometry", "build_mjcf", "rotation_pitch_yaw_matrix"]


@dataclass(frozen=True)
class CosimModelOptions:
    """Choices of the multibody model the design file does not fix (SI units; docs/cosim.md argues each)."""

    arm_mass: float = 0.01              # kg per arm (the Lagrangian's arm is massless)
    wheel_mass: float = 0.02            # kg per wheel (robot.inertia.wheel's source says about 30 g; docs/cosim.md)
    segments: int = 96                  # wall boxes (a multiple of 3: a face centred on each station)
    wall_thickness: float = 0.005       # m
    timestep: float = 2.5e-4            # s
    contact_timeconst: float = 0.002    # s, solref[0] of the wheel-wall contact
    contact_solimp: str = "0.99 0.999 0.0002"  # stiff: ~0.1 mm penetration at 200 N (the arm angle moves < 0.1 %)
    pair_span_deg: float = 45.0         # wall boxes each wheel can touch: +/- this about its station [deg]
    lateral_friction_off: float = 1e-4  # across the rolling direction with dynamics.lateral_friction off [-]
    integrator: str = "implicitfast"
    #: ``free``: the body floats on its arms (6 DOF, the real robot); ``axis``: the Lagrangian's coordinates, the pivot
    #: (the hinge plane's centre) slides along the pipe axis, the body pitches about world Y and yaws about its own
    #: z (R = R_Y(phi) R_Z(psi)) and neither rolls nor leaves the axis (a slide and two hinges).
    pivot: str = "axis"


@dataclass(frozen=True)
class ModuleGeometry:
    """Points of module i at the arm angle beta (body frame, m): hinge O, wheel W, anchors A (arm), B (body)."""

    gamma: float
    radial: np.ndarray
    axis: np.ndarray
    hinge: np.ndarray
    wheel: np.ndarray
    anchor_arm: np.ndarray
    anchor_body: np.ndarray
    arm_direction: np.ndarray


def module_geometry(params: ModelParameters, index: int, beta: float) -> ModuleGeometry:
    """The body-frame points of module ``index`` (0 on top) at arm angle ``beta`` [rad] (module docstring)."""
    gamma = math.radians(WHEEL_ANGLES_DEG[index])
    e_x = np.array([1.0, 0.0, 0.0])
    e_r = np.array([0.0, math.cos(gamma), math.sin(gamma)])
    axis = np.cross(e_x, e_r)
    e = math.cos(beta) * e_x + math.sin(beta) * e_r
    n = -math.sin(beta) * e_x + math.cos(beta) * e_r
    hinge = params.hinge_radius * e_r
    return ModuleGeometry(gamma, e_r, axis, hinge, hinge + params.arm_length * e,
                          hinge + params.anchor_arm * e + params.anchor_arm_offset * n,
                          hinge - params.anchor_body * e_x + params.anchor_body_offset * e_r, e)


def rotation_pitch_yaw_matrix(phi: float, psi: float) -> np.ndarray:
    """R = R_Y(phi) R_Z(psi), body -> world (docs/model.md)."""
    c1, s1, c2, s2 = math.cos(phi), math.sin(phi), math.cos(psi), math.sin(psi)
    r_y = np.array([[c1, 0, s1], [0, 1, 0], [-s1, 0, c1]])
    r_z = np.array([[c2, -s2, 0], [s2, c2, 0], [0, 0, 1]])
    return r_y @ r_z


def _vec(v) -> str:
    return " ".join(f"{float(x):.10g}" for x in np.ravel(v))


def _full_inertia(matrix: np.ndarray) -> str:
    """MJCF fullinertia order: Ixx Iyy Izz Ixy Ixz Iyz."""
    m = matrix
    return _vec([m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2]])


def _point_inertia(mass: float, r: np.ndarray) -> np.ndarray:
    return mass * (float(r @ r) * np.eye(3) - np.outer(r, r))


def build_mjcf(params: ModelParameters, *, wheel_inertia: float, friction: float, lateral_friction: bool,
               motor_gain: float, motor_velocity_gain: float, x_range: tuple[float, float],
               options: CosimModelOptions = CosimModelOptions(), lock_wheels: bool = False,
               gravity: bool = True) -> str:
    """The MJCF text of the robot in a straight pipe of radius ``params.pipe_radius`` (module docstring).

    ``wheel_inertia`` [kg*m^2] is the wheel's own inertia about its axle (the joint armature carries the rest of
    I_e); ``friction`` the wheel-wall coefficient [-]; ``lateral_friction`` whether that friction also holds the
    wheels across their rolling direction; ``motor_gain`` G [N*m/V] and ``motor_velocity_gain`` b [N*m*s/rad] the
    wheel torque G u + b theta_dot of the motor model; ``x_range`` the pipe's extent along its axis [m].
    ``lock_wheels`` holds each wheel joint at its start angle (an equality constraint: the statics at rest).
    """
    p = params
    o = options
    beta0 = math.asin((p.pipe_radius - p.hinge_radius - p.wheel_radius) / p.arm_length)
    modules = [module_geometry(p, i, beta0) for i in range(3)]
    # Mass and inertia split: the robot's totals are the Lagrangian's m, e_c, I_t, I_a (about the pivot).
    m_arm, m_wheel = o.arm_mass, o.wheel_mass
    m_body = p.mass - 3.0 * (m_arm + m_wheel)
    if m_body <= 0.0:
        raise ValueError(f"robot.mass = {p.mass:g} kg leaves nothing for the body after the arms and wheels")
    arm_inertia = []
    others = np.zeros((3, 3))
    first_moment = np.zeros(3)
    for g in modules:
        centre = g.hinge + 0.5 * p.arm_length * g.arm_direction
        rod = m_arm * p.arm_length**2 / 12.0 * (np.eye(3) - np.outer(g.arm_direction, g.arm_direction))
        rod += 1e-9 * np.eye(3)
        arm_inertia.append((centre, rod))
        wheel_own = 0.6 * wheel_inertia * (np.eye(3) - np.outer(g.axis, g.axis)) + wheel_inertia * np.outer(
            g.axis, g.axis)
        others += rod + _point_inertia(m_arm, centre) + wheel_own + _point_inertia(m_wheel, g.wheel)
        first_moment += m_arm * centre + m_wheel * g.wheel
    body_com = (p.mass * np.array([p.com_offset, 0.0, 0.0]) - first_moment) / m_body
    total_about_pivot = np.diag([p.body_axial_inertia, p.body_transverse_inertia, p.body_transverse_inertia])
    body_about_pivot = total_about_pivot - others
    body_inertia = body_about_pivot - _point_inertia(m_body, body_com)
    # Where the arms and wheels alone carry more than 90 % of an axis' configured inertia (large radii), the body
    # keeps 10 % of it and the robot's total exceeds the Lagrangian's there (docs/cosim.md gives the numbers).
    floor = 0.1 * np.diag(_point_inertia(m_body, body_com) * 0.0 + total_about_pivot)
    body_inertia = np.diag(np.maximum(np.diag(body_inertia), floor))
    armature = p.wheel_inertia_effective - wheel_inertia
    if armature < 0.0:
        raise ValueError("the effective wheel inertia I_e is below the wheel's own inertia")

    H, th = p.pipe_radius, o.wall_thickness
    n_seg = o.segments
    if n_seg % 3 or n_seg < 72:
        raise ValueError(f"segments = {n_seg}: at least 72 and a multiple of 3")
    half_width = H * math.tan(math.pi / n_seg) * 1.02
    x0, x1 = x_range
    half_length, x_mid = 0.5 * (x1 - x0), 0.5 * (x0 + x1)
    walls = []
    for k in range(n_seg):
        theta = 2.0 * math.pi * k / n_seg + math.pi / 2.0  # a face centred at 90 deg (top), so at 210 and 330
        centre = np.array([x_mid, (H + th / 2) * math.cos(theta), (H + th / 2) * math.sin(theta)])
        y_axis = np.array([0.0, math.sin(theta), -math.cos(theta)])
        walls.append(f'    <geom name="wall{k}" type="box" size="{_vec([half_length, half_width, th / 2])}" '
                     f'pos="{_vec(centre)}" xyaxes="1 0 0 {_vec(y_axis)}" class="wall"/>')

    arms = []
    wheel_joint = f'damping="{p.wheel_damping:.10g}" armature="{armature:.10g}"'
    for i, (g, (arm_centre, rod)) in enumerate(zip(modules, arm_inertia, strict=True)):
        wheel_inertia_matrix = (0.6 * wheel_inertia * (np.eye(3) - np.outer(g.axis, g.axis))
                                + wheel_inertia * np.outer(g.axis, g.axis))
        arms.append(f"""      <body name="arm{i}" pos="0 0 0">
        <joint name="arm{i}" type="hinge" pos="{_vec(g.hinge)}" axis="{_vec(g.axis)}"/>
        <inertial pos="{_vec(arm_centre)}" mass="{m_arm:.6g}" fullinertia="{_full_inertia(rod)}"/>
        <geom type="capsule" fromto="{_vec(g.hinge)} {_vec(g.wheel)}" size="0.004" class="visual"/>
        <site name="anchor_arm{i}" pos="{_vec(g.anchor_arm)}" size="0.003"/>
        <body name="wheel{i}" pos="{_vec(g.wheel)}">
          <joint name="wheel{i}" type="hinge" axis="{_vec(g.axis)}" {wheel_joint}/>
          <inertial pos="0 0 0" mass="{m_wheel:.6g}" fullinertia="{_full_inertia(wheel_inertia_matrix)}"/>
          <geom name="wheel{i}" type="sphere" size="{p.wheel_radius:.10g}" class="wheel"/>
        </body>
      </body>""")
    sites_body = "\n".join(f'      <site name="anchor_body{i}" pos="{_vec(g.anchor_body)}" size="0.003"/>'
                           for i, g in enumerate(modules))
    spring = f'stiffness="{p.stiffness:.10g}" springlength="{p.free_length:.10g}"'
    tendons = "\n".join(f"""    <spatial name="spring{i}" {spring}>
      <site site="anchor_body{i}"/>
      <site site="anchor_arm{i}"/>
    </spatial>""" for i in range(3))
    actuators = "\n".join(
        f'    <general name="motor{i}" joint="wheel{i}" gainprm="{motor_gain:.10g}" biastype="affine" '
        f'biasprm="0 0 {motor_velocity_gain:.10g}" ctrllimited="false"/>' for i in range(3))
    if o.pivot == "free":
        body_joints = '      <freejoint name="body"/>'
    elif o.pivot == "axis":
        body_joints = ('      <joint name="body_x" type="slide" axis="1 0 0"/>\n'
                       '      <joint name="body_phi" type="hinge" axis="0 1 0"/>\n'
                       '      <joint name="body_psi" type="hinge" axis="0 0 1"/>')
    else:
        raise ValueError(f"pivot = {o.pivot!r}: 'free' or 'axis'")
    gravity = (p.gravity if gravity else 0.0) * np.array([-math.sin(p.inclination), 0.0, -math.cos(p.inclination)])
    # First tangent circumferential (across the rolling), second axial (along it): module docstring.
    mu_lateral = friction if lateral_friction else o.lateral_friction_off
    contact = (f'condim="3" friction="{mu_lateral:.6g} {friction:.6g} 0 0 0" '
               f'solref="{o.contact_timeconst:.6g} 1" solimp="{o.contact_solimp}"')
    # Each wheel meets the boxes within +/- pair_span of its station (the body rolls far less about the axis).
    span = int(round(math.radians(o.pair_span_deg) / (2.0 * math.pi / n_seg)))
    pairs = "\n".join(f'    <pair geom1="wheel{i}" geom2="wall{(station + j) % n_seg}" {contact}/>'
                       for i, station in enumerate((0, n_seg // 3, 2 * n_seg // 3)) for j in range(-span, span + 1))
    equality = ("  <equality>\n" + "\n".join(f'    <joint joint1="wheel{i}"/>' for i in range(3))
                + "\n  </equality>\n") if lock_wheels else ""
    return f"""<mujoco model="inpipe-robot">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{o.timestep:.6g}" gravity="{_vec(gravity)}" integrator="{o.integrator}" cone="elliptic"/>
  <default>
    <default class="wall">
      <geom contype="0" conaffinity="0"/>
    </default>
    <default class="wheel">
      <geom contype="0" conaffinity="0"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" mass="0"/>
    </default>
  </default>
  <worldbody>
{chr(10).join(walls)}
    <body name="body" pos="0 0 0">
{body_joints}
      <inertial pos="{_vec(body_com)}" mass="{m_body:.10g}" fullinertia="{_full_inertia(body_inertia)}"/>
      <geom type="cylinder" size="{p.hinge_radius:.6g} 0.05" euler="0 1.5707963 0" class="visual"/>
      <site name="imu" pos="0 0 0" size="0.005"/>
{sites_body}
{chr(10).join(arms)}
    </body>
  </worldbody>
  <contact>
{pairs}
  </contact>
{equality}  <tendon>
{tendons}
  </tendon>
  <actuator>
{actuators}
  </actuator>
</mujoco>
"""
