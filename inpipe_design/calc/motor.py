"""Gear-motor model (paper eqs 4-5): the contract shared with the dynamics, and the steady operating point.

Eq 4 (armature): L di/dt = v - R i - K_v omega_m; eq 5 (shaft): omega_m' = n^2 T_m / (I_l + n^2 I_R),
with T_m = K_v i. In SI the torque constant k_t [N*m/A] and the back-EMF constant K_v [V*s/rad] are the
same number. Steady state (di/dt = 0, omega' = 0) with the no-load current I_0 for friction:

* motor torque through the gearhead: T_m = T_w / (n eta_g), T_w = f_s R_w the wheel torque;
* current: i = T_m / k_t + I_0;
* shaft speed: omega_m = n v / R_w;
* terminal voltage: v_m = R i + k_t omega_m;
* electrical power v_m i, shaft power T_m omega_m, wheel power T_w omega_w, efficiency P_wheel / P_el.

Pure functions on SI floats; they broadcast over numpy arrays.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields

import numpy as np

from inpipe_design.calc.steps import CalcStep

__all__ = [
    "GearMotor",
    "motor_torque_from_wheel",
    "motor_current",
    "motor_shaft_speed",
    "terminal_voltage",
    "OperatingPoint",
    "operating_point",
    "operating_points",
]


@dataclass(frozen=True)
class GearMotor:
    """One gear-motor in SI units (motor + gearhead), as the catalog gives it. Contract with the dynamics.

    Parameters
    ----------
    name : str
        Catalog name.
    nominal_voltage_V : float
        Nominal voltage V_n [V].
    terminal_resistance_ohm : float
        Terminal resistance R_m [ohm] (eq 4).
    terminal_inductance_H : float
        Terminal inductance L_m [H] (eq 4).
    torque_constant_N_m_per_A : float
        Torque constant k_t [N*m/A]; in SI also the back-EMF constant K_v [V*s/rad] of eqs 4-5.
    no_load_current_A : float
        No-load current I_0 [A], the friction current.
    rotor_inertia_kg_m2 : float
        Rotor inertia I_R [kg*m^2].
    max_continuous_torque_N_m : float
        Largest continuous torque at the motor shaft [N*m].
    max_speed_rad_per_s : float
        Largest speed of the motor shaft [rad/s].
    gear_ratio : float
        Gear ratio n, motor turns per wheel turn [-] (26 for GPX 22 UP 26:1).
    gear_efficiency : float
        Gearhead efficiency eta_g [-].
    gearhead_max_continuous_torque_N_m : float
        Largest continuous torque at the gearhead output [N*m].
    gearhead_inertia_kg_m2 : float
        Gearhead inertia referred to the motor shaft [kg*m^2], 0 if unknown.
    max_continuous_current_A : float, optional
        Largest continuous current I_n [A] (NaN if unknown).
    mass_kg : float, optional
        Mass of motor and gearhead [kg] (NaN if unknown).
    motor_model, gearhead_model : str, optional
        Catalog model names.
    unconfirmed : tuple of str, optional
        Catalog fields not confirmed against a datasheet.

    References
    ----------
    Kazeminasab et al., eqs 4-5 (R_m, L_m, K_v, n, I_R) and Table I (Maxon DCX22S with GPX22UP 26:1).
    """

    name: str
    nominal_voltage_V: float
    terminal_resistance_ohm: float
    terminal_inductance_H: float
    torque_constant_N_m_per_A: float       # k_t; back-EMF constant in SI is the same number (eq 4-5: K_v)
    no_load_current_A: float
    rotor_inertia_kg_m2: float             # I_R
    max_continuous_torque_N_m: float       # motor shaft
    max_speed_rad_per_s: float             # motor shaft
    gear_ratio: float                      # n, motor turns per wheel turn (26 for GPX 22 UP 26:1)
    gear_efficiency: float
    gearhead_max_continuous_torque_N_m: float
    gearhead_inertia_kg_m2: float          # referred to the motor shaft, 0 if unknown
    max_continuous_current_A: float = float("nan")
    mass_kg: float = float("nan")          # motor + gearhead
    motor_model: str = ""
    gearhead_model: str = ""
    unconfirmed: tuple[str, ...] = ()      # catalog fields not confirmed against a datasheet

    @property
    def back_emf_constant_V_s_per_rad(self) -> float:
        """K_v of eq 4 [V*s/rad], numerically k_t in SI."""
        return self.torque_constant_N_m_per_A

    @property
    def rated_power_W(self) -> float:
        """Rated electrical input power P = V_n I_n [W] (the motor's nominal point; P of paper eq 18)."""
        return self.nominal_voltage_V * self.max_continuous_current_A

    @property
    def no_load_speed_rad_per_s(self) -> float:
        """Motor shaft speed at no load w_0 = (V_n - R I_0) / k_t [rad/s] (eq 4 in steady state)."""
        return (self.nominal_voltage_V - self.terminal_resistance_ohm * self.no_load_current_A) / \
            self.torque_constant_N_m_per_A

    @property
    def motor_viscous_friction_N_m_s(self) -> float:
        """The no-load loss as a viscous friction at the motor shaft, b_m = k_t I_0 / w_0 [N*m*s/rad]."""
        return self.torque_constant_N_m_per_A * self.no_load_current_A / self.no_load_speed_rad_per_s

    @property
    def wheel_viscous_friction_N_m_s(self) -> float:
        """The no-load loss seen at the wheel, n^2 k_t I_0 / w_0 [N*m*s/rad] (the one home of this formula)."""
        return self.gear_ratio**2 * self.motor_viscous_friction_N_m_s

    @property
    def reflected_inertia_kg_m2(self) -> float:
        """n^2 (I_R + I_gearhead) [kg*m^2]: the rotor seen at the wheel (the n^2 I_R of eq 5)."""
        return self.gear_ratio**2 * (self.rotor_inertia_kg_m2 + self.gearhead_inertia_kg_m2)

    def to_dict(self) -> dict:
        """JSON-able copy of the fields (SI, unit-suffixed names as in the dataclass).

        Returns
        -------
        dict
            Field name -> value; ``unconfirmed`` as a list.
        """
        data = asdict(self)
        data["unconfirmed"] = list(self.unconfirmed)
        return data


def motor_torque_from_wheel(wheel_torque, gear_ratio, gear_efficiency):
    """Motor shaft torque T_m = T_w / (n eta_g) [N*m] for a driving wheel torque T_w [N*m].

    Parameters
    ----------
    wheel_torque : float or array_like
        Torque T_w at the wheel [N*m].
    gear_ratio : float
        Gear ratio n [-].
    gear_efficiency : float
        Gearhead efficiency eta_g [-].

    Returns
    -------
    float or numpy.ndarray
        Motor shaft torque T_m [N*m].

    References
    ----------
    Kazeminasab et al., eq 5 (gear ratio n between the motor and the load).
    """
    return wheel_torque / (gear_ratio * gear_efficiency)


def motor_current(motor_torque, torque_constant, no_load_current):
    """Armature current i = T_m / k_t + I_0 [A] (eq 5's T_m = K_v i plus the friction current).

    Parameters
    ----------
    motor_torque : float or array_like
        Motor shaft torque T_m [N*m].
    torque_constant : float
        Torque constant k_t [N*m/A].
    no_load_current : float
        No-load current I_0 [A].

    Returns
    -------
    float or numpy.ndarray
        Armature current i [A].

    References
    ----------
    Kazeminasab et al., eq 5 (T_m = K_v i).
    """
    return motor_torque / torque_constant + no_load_current


def motor_shaft_speed(robot_speed, wheel_radius, gear_ratio):
    """Motor shaft speed omega_m = n v / R_w [rad/s] for rolling without slip.

    Parameters
    ----------
    robot_speed : float or array_like
        Robot speed v along the pipe [m/s].
    wheel_radius : float
        Wheel radius R_w [m].
    gear_ratio : float
        Gear ratio n [-].

    Returns
    -------
    float or numpy.ndarray
        Motor shaft speed omega_m [rad/s].
    """
    return gear_ratio * np.asarray(robot_speed) / wheel_radius


def terminal_voltage(current, shaft_speed, resistance, back_emf_constant):
    """Steady terminal voltage v_m = R i + K_v omega_m [V] (eq 4 with di/dt = 0).

    Parameters
    ----------
    current : float or array_like
        Armature current i [A].
    shaft_speed : float or array_like
        Motor shaft speed omega_m [rad/s].
    resistance : float
        Terminal resistance R [ohm].
    back_emf_constant : float
        Back-EMF constant K_v [V*s/rad].

    Returns
    -------
    float or numpy.ndarray
        Terminal voltage v_m [V].

    References
    ----------
    Kazeminasab et al., eq 4 at steady state (di_m/dt = 0).
    """
    return resistance * current + back_emf_constant * shaft_speed


@dataclass
class OperatingPoint:
    """Steady operating point of one gear-motor [SI].

    Parameters
    ----------
    wheel_torque_N_m : float
        Wheel torque T_w = f_s R_w [N*m].
    wheel_speed_rad_per_s : float
        Wheel speed omega_w = v / R_w [rad/s].
    motor_torque_N_m : float
        Motor shaft torque T_m [N*m].
    motor_speed_rad_per_s : float
        Motor shaft speed omega_m [rad/s].
    motor_speed_rpm : float
        Motor shaft speed [rpm].
    current_A : float
        Armature current i [A].
    terminal_voltage_V : float
        Motor terminal voltage v_m [V].
    driver_drop_V : float
        Voltage drop of the driver bridge V_0 + R_d i [V].
    supply_voltage_required_V : float
        Supply voltage needed, v_m plus the driver drop [V].
    electrical_power_W : float
        Electrical input power v_m i [W].
    shaft_power_W : float
        Motor shaft power T_m omega_m [W].
    wheel_power_W : float
        Wheel power T_w omega_w [W].
    efficiency : float
        Gear-motor efficiency P_wheel / P_el [-] (NaN when no electrical power).
    gearhead_output_torque_N_m : float
        Torque at the gearhead output [N*m] (the wheel torque).
    steps : list of CalcStep, optional
        Calculation-sheet entries.
    """

    wheel_torque_N_m: float
    wheel_speed_rad_per_s: float
    motor_torque_N_m: float
    motor_speed_rad_per_s: float
    motor_speed_rpm: float
    current_A: float
    terminal_voltage_V: float
    driver_drop_V: float
    supply_voltage_required_V: float
    electrical_power_W: float
    shaft_power_W: float
    wheel_power_W: float
    efficiency: float
    gearhead_output_torque_N_m: float
    steps: list[CalcStep] = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-able copy of the fields without the calculation steps.

        Returns
        -------
        dict
            Field name (unit-suffixed) -> value.
        """
        # Field by field (asdict would deep-copy the calculation steps only to drop them); same values.
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name != "steps"}


def operating_point(motor: GearMotor, *, traction_per_wheel: float, wheel_radius: float, robot_speed: float,
                    driver_drop_offset: float = 0.0, driver_drop_resistance: float = 0.0) -> OperatingPoint:
    """Steady operating point of one gear-motor giving traction f_s [N] at robot speed v [m/s] (eqs 4-5).

    The driver's bridge drop V_drop = V_0 + R_d i adds to the terminal voltage the supply must give.

    Parameters
    ----------
    motor : GearMotor
        The gear-motor.
    traction_per_wheel : float
        Traction f_s the wheel must give [N].
    wheel_radius : float
        Wheel radius R_w [m].
    robot_speed : float
        Robot speed v [m/s].
    driver_drop_offset : float, optional
        Constant part V_0 of the driver's bridge drop [V].
    driver_drop_resistance : float, optional
        Resistive part R_d of the driver's bridge drop [ohm].

    Returns
    -------
    OperatingPoint
        Torques, speeds, current, voltages, powers and efficiency, with the calculation steps.

    References
    ----------
    Kazeminasab et al., eq 4 (armature, di/dt = 0) and eq 5 (T_m = K_v i, gear ratio n); Fig. 6 (tau_i drives
    wheel i).
    """
    values = _operating_values(motor, traction_per_wheel, wheel_radius, robot_speed)
    return _operating_point_at(motor, traction_per_wheel, wheel_radius, robot_speed, driver_drop_offset,
                               driver_drop_resistance, *(float(v) for v in values))


def operating_points(motor: GearMotor, *, traction_per_wheel, wheel_radius, robot_speed, driver_drop_offset=0.0,
                     driver_drop_resistance=0.0) -> list[OperatingPoint]:
    """Operating points of one gear-motor at N design points (the batched :func:`operating_point`, eqs 4-5).

    Parameters
    ----------
    motor : GearMotor
        The gear-motor all points use.
    traction_per_wheel : array_like
        Traction f_s each wheel must give, one per point [N].
    wheel_radius : float or array_like
        Wheel radius R_w [m].
    robot_speed : float or array_like
        Robot speed v [m/s].
    driver_drop_offset : float or array_like, optional
        Constant part V_0 of the driver's bridge drop [V].
    driver_drop_resistance : float or array_like, optional
        Resistive part R_d of the driver's bridge drop [ohm].

    Returns
    -------
    list of OperatingPoint
        One per point, equal to :func:`operating_point` on that point's inputs.

    References
    ----------
    Kazeminasab et al., eqs 4-5.
    """
    inputs = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, dtype=float)) for v in (
        traction_per_wheel, wheel_radius, robot_speed, driver_drop_offset, driver_drop_resistance)))
    values = _operating_values(motor, inputs[0], inputs[1], inputs[2])
    return [_operating_point_at(motor, *(float(v[k]) for v in inputs), *(float(v[k]) for v in values))
            for k in range(inputs[0].size)]


def _operating_values(motor: GearMotor, traction_per_wheel, wheel_radius, robot_speed):
    """Wheel torque and speed, motor torque, current, shaft speed and terminal voltage (broadcasting)."""
    wheel_torque = traction_per_wheel * wheel_radius
    wheel_speed = robot_speed / wheel_radius
    t_m = motor_torque_from_wheel(wheel_torque, motor.gear_ratio, motor.gear_efficiency)
    i = motor_current(t_m, motor.torque_constant_N_m_per_A, motor.no_load_current_A)
    w_m = motor_shaft_speed(robot_speed, wheel_radius, motor.gear_ratio)
    v_m = terminal_voltage(i, w_m, motor.terminal_resistance_ohm, motor.back_emf_constant_V_s_per_rad)
    return wheel_torque, wheel_speed, t_m, i, w_m, v_m


def _operating_point_at(motor: GearMotor, traction_per_wheel: float, wheel_radius: float, robot_speed: float,
                        driver_drop_offset: float, driver_drop_resistance: float, wheel_torque: float,
                        wheel_speed: float, t_m: float, i: float, w_m: float, v_m: float) -> OperatingPoint:
    """One :class:`OperatingPoint` with its calculation steps from the values of :func:`_operating_values`."""
    drop = driver_drop_offset + driver_drop_resistance * i
    p_el = v_m * i
    p_shaft = t_m * w_m
    p_wheel = wheel_torque * wheel_speed
    eff = p_wheel / p_el if p_el > 0 else float("nan")
    n, eta = motor.gear_ratio, motor.gear_efficiency
    steps = [
        CalcStep("Wheel torque", "T_w = f_s R_w", "paper Fig. 6 (tau_i drives wheel i)",
                 {"f_s": (traction_per_wheel, "N"), "R_w": (wheel_radius, "m")}, ("T_w", wheel_torque, "N*m")),
        CalcStep("Motor torque through the gearhead", "T_m = T_w / (n eta_g)", "paper eq 5 (ratio n)",
                 {"T_w": (wheel_torque, "N*m"), "n": (n, "1"), "eta_g": (eta, "1")}, ("T_m", t_m, "N*m")),
        CalcStep("Motor current", "i = T_m / k_t + I_0", "paper eq 5 (T_m = K_v i) + no-load current",
                 {"T_m": (t_m, "N*m"), "k_t": (motor.torque_constant_N_m_per_A, "N*m/A"),
                  "I_0": (motor.no_load_current_A, "A")}, ("i", i, "A")),
        CalcStep("Motor shaft speed", "omega_m = n v / R_w", "rolling without slip",
                 {"n": (n, "1"), "v": (robot_speed, "m/s"), "R_w": (wheel_radius, "m")},
                 ("omega_m", w_m, "rad/s"), note=f"{w_m * 30 / np.pi:.5g} rpm"),
        CalcStep("Terminal voltage", "v_m = R_m i + K_v omega_m", "paper eq 4 with di/dt = 0",
                 {"R_m": (motor.terminal_resistance_ohm, "ohm"), "i": (i, "A"),
                  "K_v": (motor.back_emf_constant_V_s_per_rad, "V*s/rad"), "omega_m": (w_m, "rad/s")},
                 ("v_m", v_m, "V")),
        CalcStep("Supply voltage needed (driver drop added)", "V_supply = v_m + V_0 + R_d i", "driver datasheet",
                 {"v_m": (v_m, "V"), "V_0": (driver_drop_offset, "V"), "R_d": (driver_drop_resistance, "ohm"),
                  "i": (i, "A")}, ("V_supply", v_m + drop, "V")),
        CalcStep("Electrical power per motor", "P_el = v_m i", "power balance",
                 {"v_m": (v_m, "V"), "i": (i, "A")}, ("P_el", p_el, "W")),
        CalcStep("Gear-motor efficiency", "eta = T_w omega_w / P_el", "power balance",
                 {"T_w": (wheel_torque, "N*m"), "omega_w": (wheel_speed, "rad/s"), "P_el": (p_el, "W")},
                 ("eta", eff, "1")),
    ]
    return OperatingPoint(
        wheel_torque_N_m=wheel_torque, wheel_speed_rad_per_s=wheel_speed, motor_torque_N_m=t_m,
        motor_speed_rad_per_s=w_m, motor_speed_rpm=w_m * 30.0 / np.pi, current_A=i, terminal_voltage_V=v_m,
        driver_drop_V=drop, supply_voltage_required_V=v_m + drop, electrical_power_W=p_el, shaft_power_W=p_shaft,
        wheel_power_W=p_wheel, efficiency=eff, gearhead_output_torque_N_m=wheel_torque, steps=steps,
    )
