"""Pure physics and sizing functions: SI floats in and out, numpy broadcasting, units in the docstrings.

Flat re-exports, as pvlib does: ``from inpipe_design.calc import arm_angle, drag_force`` (or
``inpipe_design.calc.stiffness_required``). Each name loads its module on first use, so importing the
package stays cheap; the modules are

* ``geometry``: the arm in its meridian plane, spring length and moment arm, the wall press (paper eqs 6-14);
* ``spring``: G(H) and K_required (eqs 15-17); ``spring_design``: the extension spring (Shigley); ``pins``;
* ``drag``, ``water``, ``traction``: the drag at the sizing condition and the traction per wheel;
* ``motor``: the gear-motor operating point (eqs 4-5); ``battery``: eq 18, Peukert, the Fig. 10 loop;
* ``network``: the drag, press and traction in each pipe of a water network, a trip's timing and energy;
* ``materials``, ``constants``, ``steps`` (the calculation-sheet record).
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> the calc module that defines it (tests/calc_exports_test.py keeps this in step with the
#: modules' ``__all__``).
_EXPORTS: dict[str, str] = {
    # battery
    "pack_current": "battery",
    "SupplyPoint": "battery",
    "loaded_supply": "battery",
    "loaded_supplies": "battery",
    "screen_packs": "battery",
    "PackScreening": "battery",
    "BatteryPack": "battery",
    "pack_from_cells": "battery",
    "eq18_capacity": "battery",
    "peukert_discharge_time": "battery",
    "temperature_capacity_fraction": "battery",
    "discharge_time": "battery",
    "capacity_for_duration": "battery",
    "fits_case": "battery",
    "Iteration": "battery",
    "BatterySizing": "battery",
    "size_battery": "battery",
    "PACKAGING_MASS_FRACTION": "battery",
    "PACK_WALL": "battery",
    # constants
    "STANDARD_GRAVITY": "constants",
    # drag
    "DragGeometry": "drag",
    "relative_speed": "drag",
    "drag_sign": "drag",
    "frontal_area": "drag",
    "blockage_ratio": "drag",
    "blockage_factor": "drag",
    "drag_force": "drag",
    "calibrate_drag_coefficient": "drag",
    "PaperCfdReference": "drag",
    "PAPER_CFD": "drag",
    "DEFAULT_DRAG_COEFFICIENT": "drag",
    # geometry
    "ArmGeometry": "geometry",
    "arm_reach": "geometry",
    "arm_angle": "geometry",
    "spring_length": "geometry",
    "spring_moment_arm": "geometry",
    "default_free_length": "geometry",
    "contact_point": "geometry",
    "wall_normal_force": "geometry",
    # materials
    "StrengthFit": "materials",
    "SpringWireMaterial": "materials",
    "PinMaterial": "materials",
    "SPRING_WIRES": "materials",
    "PIN_MATERIALS": "materials",
    "PREFERRED_WIRE_DIAMETERS_M": "materials",
    "spring_wire": "materials",
    "pin_material": "materials",
    # motor
    "GearMotor": "motor",
    "motor_torque_from_wheel": "motor",
    "motor_current": "motor",
    "motor_shaft_speed": "motor",
    "terminal_voltage": "motor",
    "OperatingPoint": "motor",
    "operating_point": "motor",
    "operating_points": "motor",
    # network
    "pipe_drag": "network",
    "press_traction": "network",
    "trip_times": "network",
    "departure_windows": "network",
    "turn_angles": "network",
    "usable_pack_energy": "network",
    # pins
    "VON_MISES_SHEAR_FACTOR": "pins",
    "pin_shear_stress": "pins",
    "pin_bending_moment": "pins",
    "pin_bending_stress": "pins",
    "PinCheck": "pins",
    "check_pin": "pins",
    # spring
    "normal_force_required": "spring",
    "top_wheel_normal_force_required": "spring",
    "spring_force_required": "spring",
    "stiffness_required_at": "spring",
    "stiffness_required": "spring",
    "top_wheel_normal_force_available": "spring",
    "rolling_margin": "spring",
    "SpringCurve": "spring",
    "SpringCharacterization": "spring",
    "characterize_spring": "spring",
    "check_moment_arm": "spring",
    "wheel_press_terms": "spring",
    "TractionCoupling": "spring",
    # spring_design
    "HOOK_BEND_INDEX": "spring_design",
    "wahl_factor": "spring_design",
    "hook_bending_factor": "spring_design",
    "hook_torsion_factor": "spring_design",
    "hook_bending_stress": "spring_design",
    "hook_torsion_stress": "spring_design",
    "spring_rate": "spring_design",
    "active_coils": "spring_design",
    "coil_shear_stress": "spring_design",
    "body_coils": "spring_design",
    "body_length": "spring_design",
    "free_length_full_loops": "spring_design",
    "ExtensionSpringSizing": "spring_design",
    "size_extension_spring": "spring_design",
    "size_extension_springs": "spring_design",
    # spring_batch
    "characterize_springs": "spring_batch",
    # search
    "BoundedMinimum": "search",
    "minimize_bounded": "search",
    # steps
    "CalcStep": "steps",
    "fmt": "steps",
    # traction
    "traction_per_wheel": "traction",
    "rolling_resistance": "traction",
    "coupled_traction": "traction",
    # water
    "water_density": "water",
    "water_density_step": "water",
    "TANAKA_VALID_RANGE_K": "water",
    "STANDARD_ATMOSPHERE_PA": "water",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'inpipe_design.calc' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"inpipe_design.calc.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
