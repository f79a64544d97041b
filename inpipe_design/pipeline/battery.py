"""Battery step: the Fig. 10 loop (eq 18, Peukert, DoD, temperature) at the extreme condition's current, and the
selected pack's terminal voltage under that load at nominal and at end of discharge (the voltage budget).

The gear-motor operating point (``calc.motor.operating_point``) does not depend on the supply: a PWM bridge
gives the motor the v_m it needs as long as V_s >= v_m + V_drop (the duty cycle absorbs the rest), and the
pack delivers the bridges' input power n (v_m + V_drop) i at its terminal voltage. So the battery step computes
that point first, then each pack's current and terminal voltage (a fixed point through its internal
resistance), then the loop; the motor step downstream checks the point against the selected pack's voltage.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from inpipe_design.calc.battery import (
    HOUR,
    BatteryPack,
    BatterySizing,
    PackScreening,
    SupplyPoint,
    capacity_for_duration,
    discharge_time,
    eq18_capacity,
    loaded_supply,
    pack_current,
    pack_from_cells,
    screen_packs,
    size_battery,
    temperature_capacity_fraction,
)
from inpipe_design.calc.motor import GearMotor, OperatingPoint
from inpipe_design.calc.steps import CalcStep
from inpipe_design.config.catalog import CatalogEntry, catalog_entry, load_catalog
from inpipe_design.config.schema import DesignConfig
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.drag import DragResult
from inpipe_design.pipeline.motor import number_of_drivers, sizing_operating_point
from inpipe_design.pipeline.result import StepResult
from inpipe_design.pipeline.traction import sizing_traction, sizing_traction_source
from inpipe_design.verify.power import battery_margins

__all__ = ["battery_pack", "candidate_packs", "target_duration", "run_battery", "BATTERY_CONFIG_KEYS",
           "PAPER_BATTERY"]

BATTERY_CONFIG_KEYS = ("battery", "flow", "motor.model", "motor.gearhead", "motor.driver", "robot.wheel_radius",
                       "robot.number_of_wheels")

#: The paper's numbers for the paper check (section III.B and V.A): 15 A h for 3 h at 12 V, three motors.
PAPER_BATTERY = {"capacity_Ah": 15.0, "duration_h": 3.0, "voltage_V": 12.0, "number_of_motors": 3,
                 "catalog_entry": "paper_super_liion_12v_15ah"}

_FULL_PACK_FIELDS = ("nominal_voltage", "capacity", "rated_hours", "peukert_exponent", "max_continuous_current",
                     "usable_dod", "cold_capacity_fraction_0C", "mass", "length", "width", "height",
                     "internal_resistance", "cutoff_voltage")


def battery_pack(entry: CatalogEntry) -> BatteryPack:
    """A catalog battery entry as a :class:`BatteryPack`: a finished pack, or cells x series x parallel."""
    v = entry.values
    if "cell" in v:
        if "series" not in v or "parallel" not in v or v["series"] < 1 or v["parallel"] < 1:
            raise ConfigError(f"catalog batteries entry '{entry.name}': a cell-built pack needs series >= 1 and "
                              f"parallel >= 1")
        cell = catalog_entry("cells", v["cell"], f"catalog batteries entry '{entry.name}' cell")
        return pack_from_cells(entry.name, cell.values, v["series"], v["parallel"],
                               description=f"{v['series']}S{v['parallel']}P of {cell.name}",
                               unconfirmed=tuple(f"cell.{k}" for k in cell.unconfirmed))
    missing = [k for k in _FULL_PACK_FIELDS if k not in v]
    if missing:
        raise ConfigError(f"catalog batteries entry '{entry.name}' is incomplete: give cell/series/parallel or "
                          f"{', '.join(missing)}")
    return BatteryPack(name=entry.name, description=str(v.get("description", "")),
                       unconfirmed=entry.unconfirmed, **{k: v[k] for k in _FULL_PACK_FIELDS})


def candidate_packs(config: DesignConfig) -> list[BatteryPack]:
    """The packs the loop may choose from: ``battery.model``, else ``battery.candidates``, else the catalog."""
    battery = config.battery
    if battery.model is not None:
        return [battery_pack(catalog_entry("batteries", battery.model, "battery.model"))]
    if battery.candidates is not None:
        if not battery.candidates:
            raise ConfigError(f"battery.candidates is empty; allowed: {', '.join(load_catalog('batteries'))}")
        return [battery_pack(catalog_entry("batteries", name, "battery.candidates")) for name in battery.candidates]
    return [battery_pack(entry) for entry in load_catalog("batteries").values()]


def target_duration(config: DesignConfig) -> tuple[float, str]:
    """The operation duration to meet [s]: ``battery.target_duration`` or mission length / robot speed."""
    battery = config.battery
    if battery.target_duration is not None:
        return battery.target_duration, "battery.target_duration"
    speed = config.flow.robot_speed
    if speed <= 0:
        raise ConfigError("battery.mission_length needs flow.robot_speed > 0 (duration = length / speed)")
    return battery.mission_length / speed, "battery.mission_length / flow.robot_speed"


def run_battery(config: DesignConfig, drag: DragResult, spring=None) -> StepResult:
    """Size the battery for the target duration at the extreme condition (paper section III.B, Fig. 10)."""
    if config.battery is None:
        raise ConfigError("battery: section missing; give battery.target_duration (or battery.mission_length) "
                          "and the case size battery.case_length, battery.case_width, battery.case_height")
    return battery_step(config, drag, spring, sizing_operating_point(config, drag, spring))


def battery_step(config: DesignConfig, drag: DragResult, spring, operating, *, load: _Load | None = None,
                 packs: list[BatteryPack] | None = None, tables: bool = True) -> StepResult:
    """The battery step on a computed ``operating = (gear-motor, driver, OperatingPoint)`` (Fig. 10 loop).

    The one body of the step, for :func:`run_battery` and the batched path (``pipeline.battery_batch``), which
    passes its own ``load`` (supplies computed for all points at once), the ``packs`` it built once, and
    ``tables=False`` (no tables or figures in a sweep row)."""
    battery = config.battery
    gear, driver, point = operating
    if load is None:
        load = _Load(config.robot.number_of_wheels, point,
                     number_of_drivers(config, driver) * (driver["quiescent_current"] + driver["logic_current"]),
                     battery.electronics_current)
    temperature = battery.temperature if battery.temperature is not None else config.flow.temperature
    target, target_source = target_duration(config)
    case = (battery.case_length, battery.case_width, battery.case_height)

    # Voltage and current are selection constraints at the end of discharge (the cut-off voltage with the sag, the
    # highest current): the loop picks among the packs that meet them, or the closest one, whose margins then fail.
    packs = candidate_packs(config) if packs is None else packs
    screening = screen_packs(
        packs, case=case,
        required_voltage=point.supply_voltage_required_V,
        current_for=load.current_end_of_discharge, voltage_for=load.voltage_end_of_discharge,
        corner="at the end of discharge",
        voltage_detail=f" (terminal {point.terminal_voltage_V:.4g} V + driver drop {point.driver_drop_V:.4g} V)")
    sizing = size_battery(packs=screening.candidates, current_for=load.current_for, number_of_motors=load.n_motors,
                          rated_power=gear.rated_power_W, motor_nominal_voltage=gear.nominal_voltage_V,
                          target_duration=target, temperature=temperature,
                          depth_of_discharge=battery.depth_of_discharge, tolerance=battery.tolerance,
                          max_iterations=battery.max_iterations)
    reason = sizing.reason if screening.constraints_met else f"{screening.shortfall}; {sizing.reason}"
    sizing = dataclasses.replace(sizing, reason=reason, supply_nominal=load.nominal(sizing.pack),
                                 supply_end_of_discharge=load.end_of_discharge(sizing.pack))
    return _result(config, sizing, drag, spring, gear, load, screening, target_source, temperature, packs,
                   tables=tables)


@dataclass
class _Load:
    """The design's load on a pack: n bridges at the operating point plus constant currents; memoized per pack."""

    n_motors: int
    point: OperatingPoint
    drivers_current: float
    electronics_current: float

    def __post_init__(self):
        self._nominal: dict[str, SupplyPoint] = {}
        self._end_of_discharge: dict[str, SupplyPoint] = {}

    def supply(self, pack: BatteryPack, open_circuit_voltage: float) -> SupplyPoint:
        return loaded_supply(open_circuit_voltage, pack.internal_resistance, number_of_motors=self.n_motors,
                             bridge_input_voltage=self.point.supply_voltage_required_V,
                             motor_current=self.point.current_A, drivers_current=self.drivers_current,
                             electronics_current=self.electronics_current)

    def nominal(self, pack: BatteryPack) -> SupplyPoint:
        if pack.name not in self._nominal:
            self._nominal[pack.name] = self.supply(pack, pack.nominal_voltage)
        return self._nominal[pack.name]

    def end_of_discharge(self, pack: BatteryPack) -> SupplyPoint:
        if pack.name not in self._end_of_discharge:
            self._end_of_discharge[pack.name] = self.supply(pack, pack.cutoff_voltage)
        return self._end_of_discharge[pack.name]

    def current_end_of_discharge(self, pack: BatteryPack) -> float:
        return self.end_of_discharge(pack).current

    def voltage_end_of_discharge(self, pack: BatteryPack) -> float:
        return self.end_of_discharge(pack).voltage

    def current_for(self, pack: BatteryPack) -> float:
        return self.nominal(pack).current

    def voltage_for(self, pack: BatteryPack) -> float:
        return self.nominal(pack).voltage

    def motors_current(self, voltage: float) -> float:
        return float(pack_current(voltage, number_of_motors=self.n_motors,
                                  bridge_input_voltage=self.point.supply_voltage_required_V,
                                  motor_current=self.point.current_A, drivers_current=0.0, electronics_current=0.0))


def supply_steps(pack: BatteryPack, load: _Load, nominal: SupplyPoint, eod: SupplyPoint) -> list[CalcStep]:
    """Calculation-sheet entries of the pack's terminal voltage at nominal and at end of discharge."""
    inputs = {"n": (load.n_motors, "1"), "v_m + V_drop": (load.point.supply_voltage_required_V, "V"),
              "i": (load.point.current_A, "A"), "I_drivers": (load.drivers_current, "A"),
              "I_el": (load.electronics_current, "A"), "R_int": (pack.internal_resistance, "ohm")}

    def note(point: SupplyPoint) -> str:
        state = (f"fixed point after {len(point.iterations)} iterations" if point.converged else
                 f"NO operating point: the pack cannot hold the load ({len(point.iterations)} iterations)")
        return f"{pack.name}: {state}; I = {point.current:.5g} A, sag R_int I = {point.sag:.4g} V"

    return [
        CalcStep("Pack terminal voltage under load, nominal", "V = V_pack - R_int I(V), I(V) = n (v_m + V_drop) i / V "
                 "+ I_drivers + I_el", "PWM bridge power balance, pack internal resistance",
                 {"V_pack": (pack.nominal_voltage, "V"), **inputs}, ("V", nominal.voltage, "V"), note=note(nominal)),
        CalcStep("Pack terminal voltage at the end of discharge", "V_eod = V_cutoff - R_int I(V_eod)",
                 "cut-off voltage with the internal-resistance sag at the load current",
                 {"V_cutoff": (pack.cutoff_voltage, "V"), **inputs}, ("V_eod", eod.voltage, "V"), note=note(eod)),
    ]


def supply_summary(point: SupplyPoint) -> dict:
    """JSON of one supply corner (SI, unit-suffixed)."""
    return {"open_circuit_voltage_V": point.open_circuit_voltage, "terminal_voltage_V": point.voltage,
            "current_A": point.current, "sag_V": point.sag if point.converged else None,
            "internal_resistance_ohm": point.internal_resistance, "iterations": len(point.iterations),
            "converged": point.converged}


def _result(config, sizing: BatterySizing, drag: DragResult, spring, gear: GearMotor, load: _Load,
            screening: PackScreening, target_source, temperature, candidates: list[BatteryPack], *,
            tables: bool = True) -> StepResult:
    pack, target = sizing.pack, sizing.target_duration
    rejected = screening.rejected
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

    # Energy budget over the target duration, against the pack's rated energy.
    rated_energy = pack.energy_Wh
    motors_wh = pack.nominal_voltage * motors_current * target / HOUR
    constant_current = load.drivers_current + load.electronics_current
    electronics_wh = pack.nominal_voltage * constant_current * target / HOUR
    budget = {"duration_h": target / HOUR, "rated_energy_Wh": rated_energy, "motors_Wh": motors_wh,
              "electronics_Wh": electronics_wh, "reserve_Wh": rated_energy - motors_wh - electronics_wh,
              "motors_fraction": motors_wh / rated_energy, "electronics_fraction": electronics_wh / rated_energy,
              "reserve_fraction": 1.0 - (motors_wh + electronics_wh) / rated_energy}

    paper = _paper_check(gear, load, temperature)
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
                 note=f"sizing traction f_s from the {sizing_traction_source(drag, spring)}"),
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
    packs = {p.name: p for p in candidates}
    iterations = []
    for k, it in enumerate(sizing.iterations):
        row = {"iteration": k + 1, **it.to_dict(), "selected": k == sizing.selected_iteration}
        row["terminal_voltage_V"] = load.voltage_for(packs[it.battery])
        iterations.append(row)
    budget_rows = nominal.iteration_rows("nominal") + eod.iteration_rows("end_of_discharge")
    summary = {
        "drag_force_N": drag.drag_force_N,
        "traction_per_wheel_N": sizing_traction(drag, spring),
        "traction_per_wheel_source": sizing_traction_source(drag, spring),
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
        "selection_constraints_met": screening.constraints_met,
        "selection_shortfall": screening.shortfall or None,
        "paper_check": paper,
        "last_assumed_duration_h": answer.duration / HOUR,
    }
    margins = battery_margins(pack, discharge_time=duration, target_duration=target, current=eod.current,
                              required_voltage=required_voltage, terminal_voltage=eod.voltage,
                              corner="end of discharge", duration_cause=_duration_shortfall(config, sizing, rejected),
                              constraint_cause=screening.shortfall)
    if not tables:
        return StepResult(name="battery", summary=summary, margins=margins, steps=steps, payload=sizing)
    curve_currents = np.geomspace(max(sizing.current / 10, 1e-3),
                                  max(sizing.current * 10, pack.max_continuous_current), 60)
    curve = pd.DataFrame({"current_A": curve_currents,
                          "discharge_time_h": discharge_time(pack, curve_currents, temperature, dod) / HOUR})
    table = pd.DataFrame(iterations)
    from inpipe_design.plots.power import plot_battery_iterations, plot_discharge_curve

    figures = {
        "battery_iterations.png": lambda path: plot_battery_iterations(iterations, target / HOUR, path),
        "discharge_curve.png": lambda path: plot_discharge_curve(curve, sizing.current, duration / HOUR,
                                                                 target / HOUR, pack.name, path),
    }
    return StepResult(name="battery", summary=summary, margins=margins, steps=steps,
                      tables={"battery_iterations.csv": table, "voltage_budget_iterations.csv":
                              pd.DataFrame(budget_rows), "discharge_curve.csv": curve},
                      figures=figures, payload=sizing)


def _duration_shortfall(config, sizing: BatterySizing, rejected: list[dict]) -> str:
    """Why the selected pack falls short of the target duration (the root cause of a failing battery.duration)."""
    battery = config.battery
    case = f"{battery.case_length * 1e3:.0f} x {battery.case_width * 1e3:.0f} x {battery.case_height * 1e3:.0f} mm"
    text = (f"no candidate pack that fits the {case} case lasts {sizing.target_duration / HOUR:.3g} h at "
            f"{sizing.current:.3g} A: the best, {sizing.pack.name} ({sizing.pack.capacity_Ah:.3g} A h), lasts "
            f"{sizing.discharge_time / HOUR:.3g} h")
    too_big = [r["battery"] for r in rejected if "does not fit the case" in r["reason"]]
    if too_big:
        text += f"; {len(too_big)} larger pack(s) do not fit the case (battery.case_length/width/height)"
    return text


def _paper_check(gearmotor: GearMotor, load: _Load, temperature) -> dict:
    """Eq 18 with the paper's numbers, the current they imply, and what the model says about them."""
    p = PAPER_BATTERY
    implied_current = p["capacity_Ah"] / p["duration_h"]
    implied_power = p["capacity_Ah"] * p["voltage_V"] / (p["number_of_motors"] * p["duration_h"])
    eq18 = float(eq18_capacity(p["number_of_motors"], gearmotor.rated_power_W, p["duration_h"] * HOUR,
                               gearmotor.nominal_voltage_V)) / HOUR
    paper_pack = battery_pack(catalog_entry("batteries", p["catalog_entry"], "paper check"))
    modelled_current = load.current_for(paper_pack)
    paper_time = float(discharge_time(paper_pack, modelled_current, temperature)) / HOUR
    if not math.isfinite(paper_time):
        paper_time = 0.0
    per_motor = implied_current / p["number_of_motors"]
    rated_current = gearmotor.max_continuous_current_A
    statement = (
        f"Eq 18 with this design's motors (P = V_n I_n = {gearmotor.rated_power_W:.4g} W each, "
        f"{p['number_of_motors']} motors, "
        f"{p['duration_h']:g} h, {p['voltage_V']:g} V) gives {eq18:.3g} A h (paper: {p['capacity_Ah']:g} A h, which "
        f"implies P = {implied_power:.3g} W per motor). The paper's {p['capacity_Ah']:g} A h / {p['duration_h']:g} h "
        f"implies a drawn current of {implied_current:.3g} A ({per_motor:.3g} A per motor; this motor's rated current "
        f"is {rated_current:.3g} A); at the modelled extreme condition the paper's pack delivers "
        f"{modelled_current:.3g} A, so it would last {paper_time:.3g} h at this model's current, "
        f"not {p['duration_h']:g} h.")
    return {"paper_capacity_Ah": p["capacity_Ah"], "paper_duration_h": p["duration_h"],
            "eq18_capacity_for_paper_duration_Ah": eq18, "paper_implied_current_A": implied_current,
            "paper_implied_power_per_motor_W": implied_power, "modelled_current_A": modelled_current,
            "paper_pack_discharge_time_at_modelled_current_h": paper_time, "statement": statement}
