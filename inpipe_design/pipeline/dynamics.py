"""Dynamics step: config + spring + gear-motor -> model parameters, A2, B2, checks, radius sweep."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from inpipe_design.calc.constants import STANDARD_GRAVITY
from inpipe_design.calc.motor import GearMotor
from inpipe_design.calc.spring import SpringCharacterization
from inpipe_design.calc.steps import CalcStep
from inpipe_design.config.schema import DesignConfig
from inpipe_design.dynamics.analysis import LinearChecks, linear_checks
from inpipe_design.dynamics.model import (
    C2,
    INPUT_NAMES,
    STABILIZING_STATES,
    Linearization,
    check_parameters,
    load_model,
)
from inpipe_design.dynamics.parameters import WHEEL_ANGLES_DEG, ModelParameters
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.geometry import arm_geometry
from inpipe_design.pipeline.motor import MotorSelection
from inpipe_design.pipeline.result import StepResult
from inpipe_design.pipeline.step_keys import DYNAMICS_CONFIG_KEYS
from inpipe_design.verify.dynamics import dynamics_margins

__all__ = ["DYNAMICS_CONFIG_KEYS", "DynamicsResult", "anchor_map", "model_parameters", "wheel_damping", "run_dynamics",
           "radius_sweep"]



@dataclass
class DynamicsResult:
    """The dynamics step's payload (picklable): parameters, linearization and checks, SI."""

    params: ModelParameters
    linearization: Linearization
    checks: LinearChecks
    sweep: pd.DataFrame

    @property
    def A2(self) -> np.ndarray:
        return self.linearization.A2

    @property
    def B2(self) -> np.ndarray:
        return self.linearization.B2

    @property
    def C2(self) -> np.ndarray:
        return self.linearization.C2

    @property
    def A2_control(self) -> np.ndarray:
        """The A2 the stabilizer is designed on: A2 without the lateral friction's damping (docs/model.md, 7b).

        The friction's linearization mu N / v_reg holds only for slip below v_reg (1 cm/s by default, tilt rates
        of a few deg/s); above it the force saturates at mu N. A controller designed on the damped A2 expects a
        damping the Coulomb friction cannot deliver and a feedforward that cancels it saturates the motors, so
        the LQR step and the tilt feedforward use the frictionless A2 and meet the friction in the plant.
        """
        return self.linearization.A2_without_friction


def wheel_damping(config: DesignConfig, motor: GearMotor) -> tuple[float, str]:
    """c_w [N*m*s]: ``dynamics.wheel_damping``, else the gear-motor's no-load loss as a viscous term.

    No-load: friction torque k_t I_0 at the no-load speed w_0 = (V_n - R I_0) / k_t, so the motor-side
    viscous equivalent is k_t I_0 / w_0, seen at the wheel as n^2 k_t I_0 / w_0.
    """
    if config.dynamics.wheel_damping is not None:
        return config.dynamics.wheel_damping, "dynamics.wheel_damping"
    return motor.wheel_viscous_friction_N_m_s, "gear-motor no-load loss n^2 k_t I_0 / w_0"


def _weight_share(config: DesignConfig) -> tuple[float, float, float]:
    """Fraction of m g cos(eps) each wheel's press loses.

    equal_compliance: the three arms are equally stiff radially, so a small sag d of the body under the
    weight W changes N_i by k d . e_i; sum_i N_i e_i = -W gives share_i = (2/3) sin(gamma_i).
    top_wheel: the paper's worst case (section III.A, Fig. 8a), all the weight off the top wheel.
    """
    if config.dynamics.weight_distribution == "top_wheel":
        return (1.0, 0.0, 0.0)
    return tuple(2.0 / 3.0 * math.sin(math.radians(g)) for g in WHEEL_ANGLES_DEG)


def model_parameters(config: DesignConfig, spring: SpringCharacterization, motor: GearMotor) -> ModelParameters:
    """The model's parameters for ``config``: the spring step's chosen spring and the design's gear-motor."""
    if config.robot.inertia is None:
        raise ConfigError("robot.inertia: section missing; the dynamic model needs body_transverse, body_axial "
                          "and wheel inertias (e.g. body_transverse: '0.012 kg*m^2')")
    inertia = config.robot.inertia
    damping, _ = wheel_damping(config, motor)
    arm = arm_geometry(config)
    params = ModelParameters(
        mass=config.robot.mass,
        body_transverse_inertia=inertia.body_transverse,
        body_axial_inertia=inertia.body_axial,
        wheel_inertia_effective=inertia.wheel + motor.reflected_inertia_kg_m2,
        wheel_damping=damping,
        stiffness=float(spring.stiffness_chosen_N_per_m),
        free_length=float(spring.free_length_m),
        anchor_arm=arm.anchor_arm,
        anchor_body=arm.anchor_body,
        anchor_arm_offset=arm.anchor_arm_offset,
        anchor_body_offset=arm.anchor_body_offset,
        hinge_radius=arm.hinge_radius,
        arm_length=arm.arm_length,
        wheel_radius=arm.wheel_radius,
        pipe_radius=config.pipe.radius,
        gravity=STANDARD_GRAVITY,
        inclination=config.pipe.inclination,
        com_offset=config.dynamics.com_offset,
        lateral_friction_coefficient=config.pipe.friction_coefficient if config.dynamics.lateral_friction else 0.0,
        lateral_friction_velocity=config.dynamics.lateral_friction_velocity,
        weight_share=_weight_share(config),
    )
    # The operating radius must be reachable (same check and message as the spring step).
    arm.beta(config.pipe.radius)
    check_parameters(params)
    return params


def radius_sweep(params: ModelParameters, radius_min: float, radius_max: float, points: int = 61) -> pd.DataFrame:
    """Tilt stiffness and the largest open-loop eigenvalue of A2 over the pipe-radius range."""
    model = load_model()
    radii = np.unique(np.append(np.linspace(radius_min, radius_max, points), params.pipe_radius))
    rows = []
    for lin, radius in zip(model.linearize_batch(params.with_(pipe_radius=radii)), radii, strict=True):
        eig = np.linalg.eigvals(lin.A2)
        eig_off = np.linalg.eigvals(lin.A2_without_friction)
        rows.append({
            "pipe_radius_m": float(radius),
            "arm_angle_deg": math.degrees(lin.arm_angle_rad),
            "spring_tension_N": params.stiffness * (lin.spring_length_m - params.free_length),
            "tilt_stiffness_N_m_per_rad": lin.tilt_stiffness_N_m_per_rad,
            "max_eigenvalue_real_1_per_s": float(np.max(eig.real)),
            "unstable": bool(np.max(eig.real) > 0.0),
            "max_eigenvalue_real_without_friction_1_per_s": float(np.max(eig_off.real)),
            "unstable_without_friction": bool(np.max(eig_off.real) > 0.0),
        })
    return pd.DataFrame(rows)


def anchor_map(params: ModelParameters, spring: SpringCharacterization, radius_min: float, radius_max: float,
               friction_coefficient: float, body_offsets: int = 15, free_lengths: int = 13,
               radii: int = 401) -> pd.DataFrame:
    """K_required, peak spring force and upright tilt stiffness over the body-anchor offset e_B and the free length.

    Each point is the spring a designer would need there: K = K_required = max_H G(H) for the design's sizing
    traction (held fixed: the map shows the geometry, not the rolling-resistance coupling), its peak force
    K (s(H_min) - s0), and the tilt stiffness d^2V/dphi^2 of the dynamic model with that spring at the operating
    pipe radius. Points where the spring is slack somewhere in the range, or its moment arm is not positive, are
    infeasible (NaN).
    """
    from inpipe_design.calc.geometry import ArmGeometry
    from inpipe_design.calc.spring import stiffness_required_at, top_wheel_normal_force_required

    arm = spring.arm
    e_b = np.unique(np.round(np.append(np.linspace(min(0.0, arm.anchor_body_offset) - 0.005,
                                                   max(arm.anchor_body_offset, 0.0) + 0.03, body_offsets),
                                       arm.anchor_body_offset), 12))
    h = np.linspace(radius_min, radius_max, radii)
    beta = arm.beta(h)
    lengths = [ArmGeometry(arm.hinge_radius, arm.arm_length, arm.wheel_radius, arm.anchor_arm, arm.anchor_body,
                           None, arm.anchor_arm_offset, float(e)).spring_length(beta) for e in e_b]
    # Free lengths from 80 % of the shortest spring to the longest that stays in tension at some e_B.
    shortest = min(float(np.min(v)) for v in lengths)
    longest = max(float(np.min(v)) for v in lengths)
    s0 = np.unique(np.append(np.linspace(0.8 * shortest, longest, free_lengths), spring.free_length_m))
    traction = spring.traction_per_wheel_N
    n_req = top_wheel_normal_force_required(traction / friction_coefficient, params.mass, params.inclination,
                                            params.gravity)
    rows = []
    for e in e_b:
        for free in s0:
            geometry = ArmGeometry(arm.hinge_radius, arm.arm_length, arm.wheel_radius, arm.anchor_arm,
                                   arm.anchor_body, float(free), arm.anchor_arm_offset, float(e))
            d = geometry.moment_arm(beta)
            extension = geometry.spring_length(beta) - free
            row = {"anchor_body_offset_m": float(e), "free_length_m": float(free), "feasible": False,
                   "stiffness_required_N_per_m": np.nan, "peak_spring_force_N": np.nan}
            if np.all(d > 0.0) and np.all(extension > 0.0):
                k_req = float(np.max(stiffness_required_at(h, n_req, traction, geometry)))
                row.update({"feasible": True, "stiffness_required_N_per_m": k_req,
                            "peak_spring_force_N": k_req * float(np.max(extension))})
            rows.append(row)
    frame = pd.DataFrame(rows)
    frame["tilt_stiffness_N_m_per_rad"] = np.nan
    ok = frame["feasible"].to_numpy()
    if ok.any():
        batch = params.with_(stiffness=frame.loc[ok, "stiffness_required_N_per_m"].to_numpy(),
                             free_length=frame.loc[ok, "free_length_m"].to_numpy(),
                             anchor_body_offset=frame.loc[ok, "anchor_body_offset_m"].to_numpy())
        lins = load_model().linearize_batch(batch)
        frame.loc[ok, "tilt_stiffness_N_m_per_rad"] = [lin.tilt_stiffness_N_m_per_rad for lin in lins]
    frame["is_design"] = np.isclose(frame["anchor_body_offset_m"], arm.anchor_body_offset) & np.isclose(
        frame["free_length_m"], spring.free_length_m)
    return frame


def friction_holding_moments(params: ModelParameters, lin: Linearization) -> np.ndarray:
    """Largest friction moment against pitch and yaw at the upright pose, sum_i mu N_i |J_c,i,k| [N*m].

    With every wheel at its Coulomb limit mu N_i (the sign of each chosen to oppose the tilt), this is the
    moment the lateral friction can hold; zero with the friction off.
    """
    press = np.maximum(lin.normal_force_N, 0.0)
    return params.lateral_friction_coefficient * press @ np.abs(lin.slip_jacobian[:, 1:])


def _steps(params: ModelParameters, lin: Linearization, motor: GearMotor, damping_source: str) -> list[CalcStep]:
    p = params
    m_tilt = float(lin.mass_matrix[1, 1])
    eig = np.linalg.eigvals(lin.A2)
    friction = [
        CalcStep("Lateral friction damping (upright)", "c_f = sum_i mu N_i / v_reg (dv_c,i / dphidot)^2, "
                 "dv_c,i/dphidot = -l cos(beta0) cos(gamma_i)",
                 "regularized Coulomb law, docs/model.md section 7b",
                 {"mu": (p.lateral_friction_coefficient, "1"), "v_reg": (p.lateral_friction_velocity, "m/s"),
                  "N_1": (float(lin.normal_force_N[0]), "N"), "N_2": (float(lin.normal_force_N[1]), "N"),
                  "N_3": (float(lin.normal_force_N[2]), "N")},
                 ("c_f", float(lin.friction_damping_matrix[1, 1]), "N*m*s/rad"),
                 note=f"yaw plane: {lin.friction_damping_matrix[2, 2]:.5g} N*m*s/rad (the top wheel presses less)"),
        CalcStep("Largest open-loop eigenvalue with the friction", "max Re eig(A2), A2 with -M^-1 C_f in its rates",
                 "eq 19", {"c_f": (float(lin.friction_damping_matrix[1, 1]), "N*m*s/rad"),
                           "k_phi": (lin.tilt_stiffness_N_m_per_rad, "N*m/rad")},
                 ("lambda_max", float(np.max(eig.real)), "1/s"),
                 note="about -k_phi / c_f: the friction turns the fall into a creep"
                 if float(np.max(eig.real)) > 0 else "stable"),
    ] if lin.lateral_friction else []
    return [
        CalcStep("Effective wheel inertia", "I_e = I_wheel + n^2 (I_R + I_gearhead)", "paper eq 5",
                 {"I_wheel": (p.wheel_inertia_effective - motor.reflected_inertia_kg_m2, "kg*m^2"),
                  "n": (motor.gear_ratio, "1"), "I_R": (motor.rotor_inertia_kg_m2, "kg*m^2"),
                  "I_gearhead": (motor.gearhead_inertia_kg_m2, "kg*m^2")},
                 ("I_e", p.wheel_inertia_effective, "kg*m^2")),
        CalcStep("Wheel viscous loss", "c_w = n^2 k_t I_0 / w_0, w_0 = (V_n - R I_0) / k_t"
                 if damping_source.startswith("gear-motor") else "c_w (given)", damping_source,
                 {"n": (motor.gear_ratio, "1"), "k_t": (motor.torque_constant_N_m_per_A, "N*m/A"),
                  "I_0": (motor.no_load_current_A, "A"), "V_n": (motor.nominal_voltage_V, "V"),
                  "R": (motor.terminal_resistance_ohm, "ohm")} if damping_source.startswith("gear-motor") else {},
                 ("c_w", p.wheel_damping, "N*m*s")),
        CalcStep("Upright arm angle", "beta0 = asin((H - r_O - R_w) / l)", "replaces paper eq 11",
                 {"H": (p.pipe_radius, "m"), "r_O": (p.hinge_radius, "m"), "R_w": (p.wheel_radius, "m"),
                  "l": (p.arm_length, "m")}, ("beta0", lin.arm_angle_rad, "rad")),
        CalcStep("Tilt inertia", "M_phiphi = I_t + m e_c^2 + (3/2) I_e r_O^2 / R_w^2",
                 "eq 2 (Lagrangian, docs/model.md)",
                 {"I_t": (p.body_transverse_inertia, "kg*m^2"), "m": (p.mass, "kg"), "e_c": (p.com_offset, "m"),
                  "I_e": (p.wheel_inertia_effective, "kg*m^2"), "r_O": (p.hinge_radius, "m"),
                  "R_w": (p.wheel_radius, "m")}, ("M_phiphi", m_tilt, "kg*m^2")),
        CalcStep("Tilt stiffness of the spring set", "k_phi = d^2 V / dphi^2 at phi = psi = 0",
                 "docs/model.md section 5 (from V, not assumed)",
                 {"K": (p.stiffness, "N/m"), "s_e": (lin.spring_length_m, "m"), "s0": (p.free_length, "m")},
                 ("k_phi", lin.tilt_stiffness_N_m_per_rad, "N*m/rad"),
                 note="negative: the preloaded springs release energy as the body tilts (unstable)"
                 if lin.tilt_stiffness_N_m_per_rad < 0 else "positive: the springs right the body"),
        CalcStep("Tilt eigenvalue (undamped estimate)", "lambda = sqrt(-k_phi / M_phiphi)", "eq 19",
                 {"k_phi": (lin.tilt_stiffness_N_m_per_rad, "N*m/rad"), "M_phiphi": (m_tilt, "kg*m^2")},
                 ("lambda", math.sqrt(max(-lin.tilt_stiffness_N_m_per_rad, 0.0) / m_tilt), "1/s"),
                 note="without the lateral friction" if lin.lateral_friction else ""),
        *friction,
    ]


def run_dynamics(config: DesignConfig, spring: SpringCharacterization, motor: MotorSelection) -> StepResult:
    """Linearize the design's model at phi = psi = 0 and report A2, B2, ranks, eigenvalues, sweep."""
    gear = motor.gearmotor
    params = model_parameters(config, spring, gear)
    _, damping_source = wheel_damping(config, gear)
    model = load_model()
    lin = model.linearize(params)
    checks = linear_checks(lin.A2, lin.B2, lin.C2)
    checks_off = linear_checks(lin.A2_without_friction, lin.B2, lin.C2)
    sweep = radius_sweep(params, config.pipe.radius_min, config.pipe.radius_max)
    anchors = anchor_map(params, spring, config.pipe.radius_min, config.pipe.radius_max,
                         config.pipe.friction_coefficient)
    payload = DynamicsResult(params, lin, checks, sweep)
    eig = checks.eigenvalues
    unstable = sweep[sweep["unstable"]]
    summary = {
        "state_names": list(STABILIZING_STATES),
        "input_names": list(INPUT_NAMES),
        "A2": lin.A2,
        "B2": lin.B2,
        "C2": C2,
        "C2_outputs": ["phidot", "psi"],
        "controllable": checks.controllable,
        "controllability_rank": checks.controllability_rank,
        "observable": checks.observable,
        "observability_rank": checks.observability_rank,
        "open_loop_eigenvalues": [[float(e.real), float(e.imag)] for e in eig],
        "unstable": bool(checks.max_real_part > 0.0),
        "max_eigenvalue_real_1_per_s": checks.max_real_part,
        "lateral_friction": lin.lateral_friction,
        "lateral_friction_coefficient": params.lateral_friction_coefficient,
        "lateral_friction_velocity_m_per_s": params.lateral_friction_velocity,
        "open_loop_eigenvalues_without_friction": [[float(e.real), float(e.imag)] for e in checks_off.eigenvalues],
        "unstable_without_friction": bool(checks_off.max_real_part > 0.0),
        "max_eigenvalue_real_without_friction_1_per_s": checks_off.max_real_part,
        "A2_without_friction": lin.A2_without_friction,
        "lqr_designed_on": "A2_without_friction",
        "friction_damping_matrix": lin.friction_damping_matrix,
        "slip_jacobian": lin.slip_jacobian,
        "wheel_normal_force_N": lin.normal_force_N,
        "friction_holding_moment_N_m": friction_holding_moments(params, lin),
        "tilt_stiffness_N_m_per_rad": lin.tilt_stiffness_N_m_per_rad,
        "tilt_inertia_kg_m2": float(lin.mass_matrix[1, 1]),
        "arm_angle_rad": lin.arm_angle_rad,
        "spring_length_m": lin.spring_length_m,
        "pipe_radius_m": params.pipe_radius,
        "equilibrium_residual": lin.residual,
        "is_equilibrium": bool(np.allclose(lin.residual, 0.0, atol=1e-12)),
        "A": lin.A,
        "B": lin.B,
        "full_state_names": ["x", "xdot", "phi", "phidot", "psi", "psidot"],
        "full_input_names": ["tau1", "tau2", "tau3", "F_x"],
        "parameters": params.to_dict(),
        "unstable_radius_range_m": [float(unstable["pipe_radius_m"].min()), float(unstable["pipe_radius_m"].max())]
        if len(unstable) else None,
        "radius_sweep": sweep.to_dict(orient="records"),
        "model_key": model.key,
    }
    from inpipe_design.plots.dynamics import plot_anchor_map, plot_radius_sweep

    return StepResult(
        name="dynamics",
        summary=summary,
        margins=dynamics_margins(checks),
        steps=_steps(params, lin, gear, damping_source),
        tables={"dynamics_radius_sweep.csv": sweep, "anchor_map.csv": anchors},
        figures={"dynamics_radius_sweep.png": lambda path: plot_radius_sweep(sweep, params.pipe_radius, path),
                 "anchor_map.png": lambda path: plot_anchor_map(anchors, path)},
        payload=payload,
    )
