"""Motor step: the gear-motor of the design (catalog), its operating point at the extreme condition, and that point
checked against the selected pack's supply at nominal and at end of discharge (the voltage budget).

``gearmotor(config)`` is the contract the dynamics uses: the selected motor + gearhead in SI units. The step
runs after the battery step: the supply is the selected pack's terminal voltage under load
(``pipeline.supply.supply_voltage``), unless ``motor.supply_voltage`` overrides it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from inpipe_design.calc.battery import BatterySizing
from inpipe_design.calc.motor import GearMotor, OperatingPoint, operating_point
from inpipe_design.calc.steps import CalcStep
from inpipe_design.config.catalog import CatalogEntry, catalog_entry
from inpipe_design.config.schema import DesignConfig
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.drag import DragResult
from inpipe_design.pipeline.result import StepResult
from inpipe_design.pipeline.supply import supply_voltage
from inpipe_design.pipeline.traction import sizing_traction, sizing_traction_source
from inpipe_design.verify.power import motor_margins

__all__ = ["MotorSelection", "gearmotor", "motor_driver", "driver_summary", "number_of_drivers",
           "sizing_operating_point", "run_motor", "MOTOR_CONFIG_KEYS"]


@dataclass(frozen=True)
class MotorSelection:
    """The motor step's payload: the gear-motor and driver of the design, the supply, the operating point."""

    gearmotor: GearMotor
    driver: CatalogEntry
    number_of_drivers: int
    supply_voltage_V: float
    supply_voltage_source: str
    point: OperatingPoint
    supply_voltage_end_of_discharge_V: float = math.nan
    supply_voltage_end_of_discharge_source: str = ""

    @property
    def drivers_current_A(self) -> float:
        """Quiescent + logic current of all driver chips [A]."""
        return self.number_of_drivers * (self.driver["quiescent_current"] + self.driver["logic_current"])


def gearmotor(config: DesignConfig) -> GearMotor:
    """The gear-motor selected by ``motor.model`` and ``motor.gearhead`` (packaged catalogs), SI units."""
    motor = catalog_entry("motors", config.motor.model, "motor.model")
    gear = catalog_entry("gearheads", config.motor.gearhead, "motor.gearhead")
    max_speed = motor["max_speed"]
    if gear.get("max_input_speed") is not None:
        max_speed = min(max_speed, gear["max_input_speed"])
    unconfirmed = tuple(f"motor.{k}" for k in motor.unconfirmed) + tuple(f"gearhead.{k}" for k in gear.unconfirmed)
    return GearMotor(
        name=f"{motor.name} + {gear.name}",
        nominal_voltage_V=motor["nominal_voltage"],
        terminal_resistance_ohm=motor["terminal_resistance"],
        terminal_inductance_H=motor.get("terminal_inductance", 0.0),
        torque_constant_N_m_per_A=motor["torque_constant"],
        no_load_current_A=motor["no_load_current"],
        rotor_inertia_kg_m2=motor["rotor_inertia"],
        max_continuous_torque_N_m=motor["max_continuous_torque"],
        max_speed_rad_per_s=max_speed,
        gear_ratio=gear["ratio"],
        gear_efficiency=gear["max_efficiency"],
        gearhead_max_continuous_torque_N_m=gear["max_continuous_torque"],
        gearhead_inertia_kg_m2=gear.get("inertia_at_motor", 0.0),
        max_continuous_current_A=motor["max_continuous_current"],
        mass_kg=motor.get("mass", math.nan) + gear.get("mass", math.nan),
        motor_model=motor.name,
        gearhead_model=gear.name,
        unconfirmed=unconfirmed,
    )


def motor_driver(config: DesignConfig) -> CatalogEntry:
    """The motor driver selected by ``motor.driver``."""
    return catalog_entry("drivers", config.motor.driver, "motor.driver")


MOTOR_CONFIG_KEYS = ("motor", "robot.wheel_radius", "robot.number_of_wheels", "flow.robot_speed")


def driver_summary(driver: CatalogEntry) -> dict:
    """The driver's catalog values with SI unit-suffixed keys (the JSON contract)."""
    return {"name": driver.name, "description": driver.get("description", ""), "channels": driver["channels"],
            "max_continuous_current_A": driver["max_continuous_current"],
            "max_supply_voltage_V": driver["max_supply_voltage"], "drop_offset_V": driver["drop_offset"],
            "drop_resistance_ohm": driver["drop_resistance"], "quiescent_current_A": driver["quiescent_current"],
            "logic_current_A": driver["logic_current"]}


def number_of_drivers(config: DesignConfig, driver: CatalogEntry) -> int:
    """Driver chips for the robot's motors (one channel per motor): ceil(n / channels)."""
    return math.ceil(config.robot.number_of_wheels / driver["channels"])


def sizing_operating_point(config: DesignConfig, drag: DragResult,
                           spring=None) -> tuple[GearMotor, CatalogEntry, OperatingPoint]:
    """The gear-motor, the driver and the steady operating point at the sizing traction (eqs 4-5).

    The point does not depend on the supply: the PWM bridge gives v_m as long as V_s >= v_m + V_drop.
    """
    if config.flow is None:
        raise ConfigError("flow: section missing; the motor step needs flow.robot_speed (the sizing condition)")
    motor = gearmotor(config)
    driver = motor_driver(config)
    point = operating_point(motor, traction_per_wheel=sizing_traction(drag, spring),
                            wheel_radius=config.robot.wheel_radius, robot_speed=config.flow.robot_speed,
                            driver_drop_offset=driver["drop_offset"], driver_drop_resistance=driver["drop_resistance"])
    return motor, driver, point


def run_motor(config: DesignConfig, drag: DragResult, spring=None, battery: BatterySizing | None = None) -> StepResult:
    """Operating point of each gear-motor at the extreme condition (eqs 4-5) and its margins at both supplies."""
    return motor_step(config, drag, spring, battery, sizing_operating_point(config, drag, spring))


def motor_step(config: DesignConfig, drag: DragResult, spring, battery: BatterySizing | None, operating) -> StepResult:
    """The motor step on a computed ``operating = (gear-motor, driver, OperatingPoint)``: margins, summary, sheet.

    The one body of the step, for :func:`run_motor` and the batched path (``pipeline.battery_batch``), which
    computes the operating points of all its points at once."""
    motor, driver, point = operating
    traction = sizing_traction(drag, spring)
    override = config.motor.supply_voltage
    supply, supply_source = supply_voltage(override, "motor.supply_voltage", battery, "nominal")
    supply_eod, eod_source = supply_voltage(override, "motor.supply_voltage", battery, "end_of_discharge")
    margins = motor_margins(point, motor, driver, supply, supply_source, end_of_discharge=(supply_eod, eod_source))
    selection = MotorSelection(motor, driver, number_of_drivers(config, driver), supply, supply_source, point,
                               supply_eod, eod_source)
    from_pack = override is None and battery is not None
    budget_rows = []
    if from_pack:
        budget_rows = (battery.supply_nominal.iteration_rows("nominal")
                       + battery.supply_end_of_discharge.iteration_rows("end_of_discharge"))
    headroom = supply - point.driver_drop_V - point.terminal_voltage_V
    headroom_eod = supply_eod - point.driver_drop_V - point.terminal_voltage_V
    steps = [*point.steps, *_supply_steps(point, supply, supply_source, supply_eod, eod_source, battery, from_pack)]
    summary = {
        "gearmotor": motor.to_dict(),
        "rated_power_W": motor.rated_power_W,
        "driver": driver_summary(driver),
        "number_of_drivers": selection.number_of_drivers,
        "supply_voltage_V": supply,
        "supply_voltage_source": supply_source,
        "supply_voltage_end_of_discharge_V": supply_eod,
        "supply_voltage_end_of_discharge_source": eod_source,
        "voltage_headroom_V": headroom,
        "voltage_headroom_end_of_discharge_V": headroom_eod,
        "voltage_budget_iterations": budget_rows,
        "traction_per_wheel_N": traction,
        "traction_per_wheel_source": sizing_traction_source(drag, spring),
        "motor": point.to_dict(),
        "unconfirmed_catalog_values": list(motor.unconfirmed) + [f"driver.{k}" for k in driver.unconfirmed],
    }
    return StepResult(name="motor", summary=summary, margins=margins, steps=steps, payload=selection)


def _supply_steps(point: OperatingPoint, supply: float, source: str, supply_eod: float, eod_source: str,
                  battery: BatterySizing | None, from_pack: bool) -> list[CalcStep]:
    """Calculation-sheet entries of the voltage headroom at nominal and at end of discharge."""
    steps = []
    for label, v_s, src, key in (("nominal", supply, source, "nominal"),
                                 ("end of discharge", supply_eod, eod_source, "end_of_discharge")):
        note = f"V_s: {src}"
        if from_pack:
            sp = battery.supply_nominal if key == "nominal" else battery.supply_end_of_discharge
            note += (f" (V_oc = {sp.open_circuit_voltage:.4g} V - R_int I = {sp.internal_resistance:.4g} ohm x "
                     f"{sp.current:.4g} A; {len(sp.iterations)} iterations)")
        steps.append(CalcStep(f"Voltage headroom at the {label} supply", "dV = V_s - (V_0 + R_d i) - v_m",
                              "PWM bridge: the motor gets v_m while V_s >= v_m + V_drop",
                              {"V_s": (v_s, "V"), "V_drop": (point.driver_drop_V, "V"),
                               "v_m": (point.terminal_voltage_V, "V")},
                              ("dV", v_s - point.driver_drop_V - point.terminal_voltage_V, "V"), note=note))
    return steps
