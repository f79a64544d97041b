"""Margins of the power chain: gear-motor operating point vs ratings, battery duration, voltage and current."""

from __future__ import annotations

from inpipe_design.calc.battery import HOUR, BatteryPack
from inpipe_design.calc.motor import GearMotor, OperatingPoint
from inpipe_design.config.catalog import CatalogEntry
from inpipe_design.verify.margins import Margin, at_least, at_most

__all__ = ["motor_margins", "battery_margins"]


def motor_margins(point: OperatingPoint, motor: GearMotor, driver: CatalogEntry, supply_voltage: float,
                  supply_source: str, *, end_of_discharge: tuple[float, str] | None = None) -> list[Margin]:
    """Torque, speed, voltage and current of one gear-motor at the extreme condition vs its ratings.

    ``end_of_discharge`` = (supply voltage [V], its source) adds the voltage headroom at the end of discharge
    (``motor.voltage_end_of_discharge``); ``motor.voltage`` is the headroom at the nominal supply.
    """
    margins = [
        at_most("motor.torque", point.motor_torque_N_m, motor.max_continuous_torque_N_m, "N*m",
                source=f"catalog {motor.motor_model}: max. continuous torque",
                description="motor shaft torque at the extreme condition (T_w / (n eta_g))"),
        at_most("motor.gearhead_torque", point.gearhead_output_torque_N_m, motor.gearhead_max_continuous_torque_N_m,
                "N*m", source=f"catalog {motor.gearhead_model}: max. continuous output torque",
                description="wheel torque f_s R_w carried by the gearhead"),
        at_most("motor.speed", point.motor_speed_rad_per_s, motor.max_speed_rad_per_s, "rad/s",
                source=f"catalogs {motor.motor_model}, {motor.gearhead_model}: lower of the speed limits",
                description=f"motor shaft speed n v / R_w = {point.motor_speed_rpm:.5g} rpm"),
        at_most("motor.voltage", point.terminal_voltage_V, supply_voltage - point.driver_drop_V, "V",
                source=f"eq 4 steady state; supply = {supply_source}, minus the {driver.name} bridge drop",
                description=f"terminal voltage vs supply {supply_voltage:.4g} V (nominal) minus driver drop"),
    ]
    if end_of_discharge is not None:
        v_eod, eod_source = end_of_discharge
        margins.append(at_most(
            "motor.voltage_end_of_discharge", point.terminal_voltage_V, v_eod - point.driver_drop_V, "V",
            source=f"eq 4 steady state; supply = {eod_source}, minus the {driver.name} bridge drop",
            description=f"terminal voltage vs supply {v_eod:.4g} V at the end of discharge minus driver drop"))
    margins += [
        at_most("motor.current", point.current_A, driver["max_continuous_current"], "A",
                source=f"catalog {driver.name}: max. continuous current per channel",
                description="armature current vs the driver's channel rating"),
        at_most("motor.driver_supply", supply_voltage, driver["max_supply_voltage"], "V",
                source=f"catalog {driver.name}: max. supply voltage", description="supply within the driver rating"),
    ]
    return margins


def battery_margins(pack: BatteryPack, *, discharge_time: float, target_duration: float, current: float,
                    required_voltage: float, terminal_voltage: float | None = None, corner: str = "nominal",
                    duration_cause: str = "", constraint_cause: str = "") -> list[Margin]:
    """Duration, voltage and current of the selected pack.

    ``terminal_voltage`` and ``current`` are the pack's terminal voltage under the load and the current it delivers
    at the supply ``corner`` (the battery step gives the end of discharge: the cut-off voltage minus the sag, the
    highest current); without ``terminal_voltage`` the pack's nominal voltage is compared. ``duration_cause`` says
    why no pack lasts long enough, ``constraint_cause`` why no pack meets the voltage and current constraints.
    """
    voltage = pack.nominal_voltage if terminal_voltage is None else terminal_voltage
    return [
        at_least("battery.duration", discharge_time / HOUR, target_duration / HOUR, "h",
                 source="paper Fig. 10: discharge time at the extreme condition's current",
                 description=f"{pack.name}: usable discharge time vs the required operation duration",
                 cause=duration_cause),
        at_least("battery.voltage", voltage, required_voltage, "V",
                 source="eq 4 terminal voltage + driver drop",
                 description="pack voltage vs what the motors need" if terminal_voltage is None else
                 f"terminal voltage of the {pack.nominal_voltage:.3g} V pack under load ({corner}) vs what the "
                 f"motors' bridges need", cause=constraint_cause),
        at_most("battery.current", current, pack.max_continuous_current, "A",
                source=f"pack {pack.name}: max. continuous discharge current",
                description=f"total current at the extreme condition ({corner}) vs the pack rating",
                cause=constraint_cause),
    ]
