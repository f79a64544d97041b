"""The battery and motor steps of one point of a batch, on the batch's operating point (``pipeline.batch``).

The gear-motor operating point is computed for all points at once (``calc.motor.operating_points``); this
module finishes each point as ``pipeline.battery.run_battery`` and ``pipeline.motor.run_motor`` do: the same
public battery functions (``candidate_packs``, ``target_duration``, ``screen_packs``, ``size_battery``,
``loaded_supply`` through the step's load), the same summary, margins and calculation steps, without the
tables and figures. The catalog packs are read once per batch. tests/batch_steps_test.py holds the results
equal to the scalar path's.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from inpipe_design.calc.battery import (
    HOUR,
    BatterySizing,
    capacity_for_duration,
    eq18_capacity,
    loaded_supplies,
    screen_packs,
    size_battery,
    temperature_capacity_fraction,
)
from inpipe_design.calc.steps import CalcStep
from inpipe_design.config.schema import DesignConfig
from inpipe_design.pipeline.battery import (
    _duration_shortfall,
    _Load,
    _paper_check,
    candidate_packs,
    supply_steps,
    supply_summary,
    target_duration,
)
from inpipe_design.pipeline.design import run_step, step_spec
from inpipe_design.pipeline.motor import (
    MotorSelection,
    _supply_steps,
    driver_summary,
    number_of_drivers,
)
from inpipe_design.pipeline.result import StepResult
from inpipe_design.pipeline.supply import supply_voltage
from inpipe_design.pipeline.traction import sizing_traction, sizing_traction_source
from inpipe_design.verify.power import battery_margins, motor_margins

__all__ = ["battery_result", "motor_result", "scalar_step"]



class _BatchLoad(_Load):
    """The battery step's load, its nominal supplies computed beforehand for the whole batch (same values)."""

    def __init__(self, *args, nominal: dict | None = None):
        super().__init__(*args)
        self._batch_nominal = nominal or {}

    def nominal(self, pack):
        found = self._batch_nominal.get(pack.name)
        return found if found is not None else super().nominal(pack)


def prepare_supplies(configs: list[DesignConfig], memos: list[dict]) -> None:
    """The nominal supply of every candidate pack of every point, one lockstep fixed point for the batch
    (``calc.battery.loaded_supplies``): ``memo["nominal"] = {pack name: SupplyPoint}``."""
    pairs: list[tuple[int, object]] = []
    loads = []
    for j, (config, memo) in enumerate(zip(configs, memos, strict=True)):
        if "operating" not in memo or config.battery is None or "nominal" in memo:
            continue
        try:
            packs = _packs(config, memo)
        except Exception:  # the scalar path reports it
            continue
        _, driver, point = memo["operating"]
        drivers = number_of_drivers(config, driver) * (driver["quiescent_current"] + driver["logic_current"])
        memo["nominal"] = {}
        for pack in packs:
            pairs.append((j, pack))
            loads.append((pack.nominal_voltage, pack.internal_resistance, config.robot.number_of_wheels,
                          point.supply_voltage_required_V, point.current_A, drivers,
                          config.battery.electronics_current))
    if not pairs:
        return
    columns = np.array(loads, dtype=float).T
    supplies = loaded_supplies(columns[0], columns[1], number_of_motors=columns[2], bridge_input_voltage=columns[3],
                               motor_current=columns[4], drivers_current=columns[5], electronics_current=columns[6])
    for (j, pack), supply in zip(pairs, supplies, strict=True):
        memos[j]["nominal"][pack.name] = supply


def _packs(config: DesignConfig, memo: dict) -> list:
    """candidate_packs(config), built once per candidate list and batch (``memo["shared"]``, one dict for all the
    points of a ``run_steps_batch`` call)."""
    battery = config.battery
    key = ("packs", battery.model, None if battery.candidates is None else tuple(battery.candidates))
    shared = memo.setdefault("shared", {})
    if key not in shared:
        shared[key] = candidate_packs(config)
    return shared[key]


def scalar_step(name: str, config: DesignConfig, done: dict[str, StepResult]):
    """The scalar path of one step on one point: its result, or the exception it raises."""
    try:
        return run_step(step_spec(name), config, done)
    except Exception as exc:  # the point's error, recorded; the other points go on
        return exc


def battery_result(config: DesignConfig, done: dict[str, StepResult], memo: dict):
    """``run_battery(config, drag, spring)`` on the memoized operating point; the result or the exception."""
    try:
        return _battery(config, done, memo)
    except Exception:  # the scalar path raises it again, with its message
        return scalar_step("battery", config, done)


def _battery(config: DesignConfig, done: dict[str, StepResult], memo: dict) -> StepResult:
    drag = done["drag"].payload
    spring = done["spring"].payload if "spring" in done else None
    battery = config.battery
    gear, driver, point = memo["operating"]
    load = _BatchLoad(config.robot.number_of_wheels, point,
                      number_of_drivers(config, driver) * (driver["quiescent_current"] + driver["logic_current"]),
                      battery.electronics_current, nominal=memo.get("nominal"))
    temperature = battery.temperature if battery.temperature is not None else config.flow.temperature
    target, target_source = target_duration(config)
    case = (battery.case_length, battery.case_width, battery.case_height)
    packs = _packs(config, memo)
    in_case, rejected = screen_packs(
        packs, case=case, required_voltage=point.supply_voltage_required_V,
        current_for=load.current_for, voltage_for=load.voltage_for,
        voltage_key="battery.model" if battery.model else "battery.candidates",
        voltage_detail=f" (terminal {point.terminal_voltage_V:.4g} V + driver drop {point.driver_drop_V:.4g} V)")
    sizing = size_battery(packs=in_case, current_for=load.current_for, number_of_motors=load.n_motors,
                          rated_power=gear.rated_power_W, motor_nominal_voltage=gear.nominal_voltage_V,
                          target_duration=target, temperature=temperature,
                          depth_of_discharge=battery.depth_of_discharge, tolerance=battery.tolerance,
                          max_iterations=battery.max_iterations)
    sizing = dataclasses.replace(sizing, supply_nominal=load.nominal(sizing.pack),
                                 supply_end_of_discharge=load.end_of_discharge(sizing.pack))
    return _battery_step(config, sizing, drag, spring, gear, load, rejected, target_source, temperature, packs)


def _battery_step(config, sizing: BatterySizing, drag, spring, gear, load: _Load, rejected, target_source,
                  temperature, packs) -> StepResult:
    """pipeline.battery._result without the tables and figures."""
    pack, target = sizing.pack, sizing.target_duration
    point = load.point
    nominal, eod = sizing.supply_nominal, sizing.supply_end_of_discharge
    n_motors = load.n_motors
    rated_power = gear.rated_power_W
    v_n = gear.nominal_voltage_V
    required_voltage = point.supply_voltage_required_V
    motors_current = load.motors_current(nominal.voltage)
    dod = config.battery.depth_of_discharge if config.battery.depth_of_discharge is not None else pack.usable_dod
    f_t = float(temperature_capacity_fraction(temperature, pack.cold_capacity_fraction_0C))
    speed = config.flow.robot_speed
    c_eq18_target = float(eq18_capacity(n_motors, rated_power, target, v_n))
    c_needed = float(capacity_for_duration(target, sizing.current, pack.rated_hours, pack.peukert_exponent, dod * f_t))
    answer = sizing.iterations[sizing.selected_iteration]
    duration = sizing.discharge_time

    rated_energy = pack.energy_Wh
    motors_wh = pack.nominal_voltage * motors_current * target / HOUR
    constant_current = load.drivers_current + load.electronics_current
    electronics_wh = pack.nominal_voltage * constant_current * target / HOUR
    budget = {"duration_h": target / HOUR, "rated_energy_Wh": rated_energy, "motors_Wh": motors_wh,
              "electronics_Wh": electronics_wh, "reserve_Wh": rated_energy - motors_wh - electronics_wh,
              "motors_fraction": motors_wh / rated_energy, "electronics_fraction": electronics_wh / rated_energy,
              "reserve_fraction": 1.0 - (motors_wh + electronics_wh) / rated_energy}

    paper = _paper_check(gear, load, temperature)
    source = sizing_traction_source(drag, spring)
    steps = [
        CalcStep("Minimum capacity for the target duration", "C = n P h / V_n", "paper eq 18",
                 {"n": (n_motors, "1"), "P": (rated_power, "W"), "h": (target / HOUR, "h"), "V_n": (v_n, "V")},
                 ("C", c_eq18_target / HOUR, "A*h"), note="P = V_n I_n, the motor's rated electrical input"),
        *point.steps[:6],
        *supply_steps(pack, load, nominal, eod),
        CalcStep("Current drawn at the extreme condition", "I = n (v_m + V_drop) i / V + I_drivers + I_el",
                 "eq 4 operating point, PWM bridge power balance at the loaded terminal voltage",
                 {"n": (n_motors, "1"), "v_m + V_drop": (required_voltage, "V"),
                  "i": (point.current_A, "A"), "V": (nominal.voltage, "V"),
                  "I_drivers": (load.drivers_current, "A"), "I_el": (load.electronics_current, "A")},
                 ("I", sizing.current, "A"),
                 note=f"sizing traction f_s from the {source}"),
        CalcStep("Discharge time of the selected pack", "t = DoD f_T H (C / (I H))^k", "Peukert's law",
                 {"DoD": (dod, "1"), "f_T": (f_t, "1"), "H": (pack.rated_hours / HOUR, "h"),
                  "C": (pack.capacity_Ah, "A*h"), "I": (sizing.current, "A"), "k": (pack.peukert_exponent, "1")},
                 ("t", duration / HOUR, "h"),
                 note=f"{pack.name}, row {sizing.selected_iteration + 1} of {len(sizing.iterations)} of the Fig. 10 "
                      f"loop; {sizing.reason}"),
        CalcStep("Capacity that exactly meets the target at this current", "C_req = I H (h / (DoD f_T H))^(1/k)",
                 "Peukert's law inverted",
                 {"I": (sizing.current, "A"), "H": (pack.rated_hours / HOUR, "h"), "h": (target / HOUR, "h"),
                  "DoD": (dod, "1"), "f_T": (f_t, "1"), "k": (pack.peukert_exponent, "1")},
                 ("C_req", c_needed / HOUR, "A*h")),
        CalcStep("Inspection range", "L = v t", "robot speed x operation duration",
                 {"v": (speed, "m/s"), "t": (duration / HOUR, "h")}, ("L", speed * duration, "m")),
    ]
    by_name = {p.name: p for p in packs}
    iterations = []
    for k, it in enumerate(sizing.iterations):
        row = {"iteration": k + 1, **it.to_dict(), "selected": k == sizing.selected_iteration}
        row["terminal_voltage_V"] = load.voltage_for(by_name[it.battery])
        iterations.append(row)
    budget_rows = nominal.iteration_rows("nominal") + eod.iteration_rows("end_of_discharge")
    summary = {
        "drag_force_N": drag.drag_force_N,
        "traction_per_wheel_N": sizing_traction(drag, spring),
        "traction_per_wheel_source": source,
        "motor": point.to_dict(),
        "capacity_Ah": pack.capacity_Ah,
        "capacity_required_Ah": c_needed / HOUR,
        "capacity_eq18_Ah": c_eq18_target / HOUR,
        "duration_h": duration / HOUR,
        "target_duration_h": target / HOUR,
        "target_duration_source": target_source,
        "converged": sizing.converged,
        "convergence_reason": sizing.reason,
        "selected_iteration": sizing.selected_iteration + 1,
        "iterations": iterations,
        "battery": pack.to_dict(),
        "current_A": sizing.current,
        "current_split_A": {"motors": motors_current, "drivers": load.drivers_current,
                            "electronics": load.electronics_current},
        "supply_voltage_V": nominal.voltage,
        "supply_voltage_end_of_discharge_V": eod.voltage,
        "current_end_of_discharge_A": eod.current,
        "supply_voltage_required_V": required_voltage,
        "voltage_budget": {"nominal": supply_summary(nominal), "end_of_discharge": supply_summary(eod)},
        "voltage_budget_iterations": budget_rows,
        "battery_temperature_K": temperature,
        "temperature_capacity_fraction": f_t,
        "depth_of_discharge": dod,
        "inspection_range_m": speed * duration,
        "target_inspection_range_m": speed * target,
        "energy_budget": budget,
        "rejected_packs": rejected,
        "paper_check": paper,
        "last_assumed_duration_h": answer.duration / HOUR,
    }
    margins = battery_margins(pack, discharge_time=duration, target_duration=target, current=sizing.current,
                              required_voltage=required_voltage, terminal_voltage=nominal.voltage,
                              duration_cause=_duration_shortfall(config, sizing, rejected))
    return StepResult(name="battery", summary=summary, margins=margins, steps=steps, payload=sizing)


def motor_result(config: DesignConfig, done: dict[str, StepResult], memo: dict):
    """``run_motor(config, drag, spring, battery)`` on the memoized operating point; the result or the exception."""
    try:
        return _motor(config, done, memo)
    except Exception:  # the scalar path raises it again, with its message
        return scalar_step("motor", config, done)


def _motor(config: DesignConfig, done: dict[str, StepResult], memo: dict) -> StepResult:
    drag = done["drag"].payload
    spring = done["spring"].payload if "spring" in done else None
    battery = done["battery"].payload if "battery" in done else None
    motor, driver, point = memo["operating"]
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

