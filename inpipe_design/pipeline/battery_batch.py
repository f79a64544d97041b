"""The battery and motor steps of one point of a batch, on the batch's operating point (``pipeline.batch``).

The gear-motor operating point is computed for all points at once (``calc.motor.operating_points``); this
module finishes each point through the steps' own bodies, ``pipeline.battery.battery_step`` and
``pipeline.motor.motor_step``, on that operating point, with the nominal pack supplies of all points computed at
once (``calc.battery.loaded_supplies``) and without the tables and figures. The catalog packs are read once per
batch. tests/batch_steps_test.py holds the results equal to the scalar path's, and checks that the batched
battery and motor bodies ran (no fallback to the scalar path).
"""

from __future__ import annotations

import numpy as np

from inpipe_design.calc.battery import loaded_supplies
from inpipe_design.config.schema import DesignConfig
from inpipe_design.pipeline.battery import _Load, battery_step, candidate_packs
from inpipe_design.pipeline.design import run_step, step_spec
from inpipe_design.pipeline.motor import motor_step, number_of_drivers
from inpipe_design.pipeline.result import StepResult

__all__ = ["battery_result", "motor_result", "scalar_step"]


class _BatchLoad(_Load):
    """The battery step's load, its supplies (nominal and at the end of discharge) computed beforehand for the
    whole batch (same values)."""

    def __init__(self, *args, nominal: dict | None = None, end_of_discharge: dict | None = None):
        super().__init__(*args)
        self._batch_nominal = nominal or {}
        self._batch_end_of_discharge = end_of_discharge or {}

    def nominal(self, pack):
        found = self._batch_nominal.get(pack.name)
        return found if found is not None else super().nominal(pack)

    def end_of_discharge(self, pack):
        found = self._batch_end_of_discharge.get(pack.name)
        return found if found is not None else super().end_of_discharge(pack)


def prepare_supplies(configs: list[DesignConfig], memos: list[dict]) -> None:
    """The supply of every candidate pack of every point, nominal and at the end of discharge (the open-circuit
    voltage at the pack's cut-off), one lockstep fixed point for the batch (``calc.battery.loaded_supplies``):
    ``memo["nominal"]`` and ``memo["end_of_discharge"]`` = {pack name: SupplyPoint}."""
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
        memo["nominal"], memo["end_of_discharge"] = {}, {}
        for corner, voltage in (("nominal", "nominal_voltage"), ("end_of_discharge", "cutoff_voltage")):
            for pack in packs:
                pairs.append((j, corner, pack))
                loads.append((getattr(pack, voltage), pack.internal_resistance, config.robot.number_of_wheels,
                              point.supply_voltage_required_V, point.current_A, drivers,
                              config.battery.electronics_current))
    if not pairs:
        return
    columns = np.array(loads, dtype=float).T
    supplies = loaded_supplies(columns[0], columns[1], number_of_motors=columns[2], bridge_input_voltage=columns[3],
                               motor_current=columns[4], drivers_current=columns[5], electronics_current=columns[6])
    for (j, corner, pack), supply in zip(pairs, supplies, strict=True):
        memos[j][corner][pack.name] = supply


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
    _, driver, point = memo["operating"]
    load = _BatchLoad(config.robot.number_of_wheels, point,
                      number_of_drivers(config, driver) * (driver["quiescent_current"] + driver["logic_current"]),
                      config.battery.electronics_current, nominal=memo.get("nominal"),
                      end_of_discharge=memo.get("end_of_discharge"))
    return battery_step(config, drag, spring, memo["operating"], load=load, packs=_packs(config, memo), tables=False)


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
    return motor_step(config, drag, spring, battery, memo["operating"])
