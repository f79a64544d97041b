"""Spring step: config (+ traction from the power chain) -> spring characterization and its margins."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from inpipe_design.calc.materials import pin_material, spring_wire
from inpipe_design.calc.pins import PinCheck, check_pin
from inpipe_design.calc.spring import SpringCharacterization, characterize_spring
from inpipe_design.calc.spring_design import ExtensionSpringSizing, size_extension_spring
from inpipe_design.config.schema import DesignConfig
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.drag import DragResult
from inpipe_design.pipeline.geometry import arm_geometry
from inpipe_design.pipeline.result import StepResult
from inpipe_design.verify.spring import pin_margins, spring_design_margins, spring_margins

__all__ = ["sizing_traction", "size_spring", "check_pins", "run_spring"]


def sizing_traction(config: DesignConfig, drag: DragResult | None = None) -> tuple[float, str]:
    """The traction f_s each wheel must give [N] and where it came from.

    ``robot.traction_per_wheel`` wins when set; otherwise it comes from the drag step.
    """
    if config.robot.traction_per_wheel is not None:
        return config.robot.traction_per_wheel, "robot.traction_per_wheel"
    if drag is not None:
        return float(drag.traction_per_wheel_N), "power chain (drag)"
    raise ConfigError(
        "robot.traction_per_wheel is not set and no drag result is available: set it (e.g. '6 N') "
        "or give the flow section so that it is derived from the drag"
    )


def size_spring(config: DesignConfig, result: SpringCharacterization) -> ExtensionSpringSizing:
    """A real extension spring (``spring.design``) for the chosen rate and its peak force over the range."""
    design = config.spring.design
    material = spring_wire(design.material)
    fixed = {}
    if design.wire_diameter is not None:
        # A fixed wire (spring.design.wire_diameter) is the only candidate: its stresses are then checked, not chosen.
        if not material.covers(design.wire_diameter):
            low, high = material.diameter_range
            raise ConfigError(f"spring.design.wire_diameter = {design.wire_diameter * 1e3:.4g} mm: outside the "
                              f"{low * 1e3:g}-{high * 1e3:g} mm range of the {material.name} strength data")
        fixed = {"wire_diameters": (design.wire_diameter,)}
    sizing = size_extension_spring(
        stiffness=result.stiffness_chosen_N_per_m,
        peak_force=result.peak_spring_force_N,
        material=material,
        spring_index=design.spring_index,
        allowable_fraction=design.allowable_fraction,
        **fixed,
    )
    if fixed:
        wire_step = dataclasses.replace(sizing.steps[1],
                                        name="Spring wire diameter (fixed by spring.design.wire_diameter)",
                                        formula="d = spring.design.wire_diameter; checked: K_W 8 F (C d) / (pi d^3) "
                                                "<= f A / d^m, sigma_A and tau_B below their allowables")
        sizing.steps[1] = wire_step
        if not sizing.stress_ok:
            sizing.shortfall = (f"the fixed wire spring.design.wire_diameter = {design.wire_diameter * 1e3:.4g} mm "
                                f"does not meet the body and hook stresses")
    return sizing


def check_pins(config: DesignConfig, result: SpringCharacterization) -> PinCheck | None:
    """The anchor pins (``pins``) under the peak spring force; None when the design names no pins."""
    if config.pins is None:
        return None
    return check_pin(force=result.peak_spring_force_N, diameter=config.pins.diameter, length=config.pins.length,
                     material=pin_material(config.pins.material))


def run_spring(config: DesignConfig, drag: DragResult | None = None) -> StepResult:
    """Characterize the springs of ``config`` (paper section III.A) and check its margins.

    With a flow condition the traction comes from the drag and slope plus the rolling resistance of the chosen
    spring's real press, solved as a fixed point over the radius range (docs/spring.md); a given
    ``robot.traction_per_wheel`` is used as it is.
    """
    arm = arm_geometry(config)
    common = {"friction_coefficient": config.pipe.friction_coefficient, "mass": config.robot.mass,
              "inclination": config.pipe.inclination, "radius_min": config.pipe.radius_min,
              "radius_max": config.pipe.radius_max, "arm": arm, "stiffness": config.spring.stiffness}
    if config.robot.traction_per_wheel is None and drag is not None and drag.load_force_N is not None:
        result = characterize_spring(load_force=drag.load_force_N, number_of_wheels=config.robot.number_of_wheels,
                                     rolling_resistance_coefficient=drag.rolling_resistance_coefficient, **common)
        traction_source = "drag and slope + rolling resistance of the chosen spring's press (coupled, docs/spring.md)"
    else:
        traction, traction_source = sizing_traction(config, drag)
        result = characterize_spring(traction_per_wheel=traction, **common)
    sizing = size_spring(config, result)
    pins = check_pins(config, result)
    margins = spring_margins(result) + spring_design_margins(sizing, result.free_length_m)
    extra_steps = list(sizing.steps)
    extra_summary: dict = {"spring_design": sizing.to_summary()}
    if pins is not None:
        margins += pin_margins(pins)
        extra_steps += pins.steps
        extra_summary["pins"] = pins.to_summary()
    curve = result.curve
    table = pd.DataFrame({
        "pipe_radius_m": curve.pipe_radius_m,
        "arm_angle_deg": np.degrees(curve.arm_angle_rad),
        "spring_length_m": curve.spring_length_m,
        "extension_m": curve.extension_m,
        "moment_arm_m": curve.moment_arm_m,
        "spring_force_N": curve.spring_force_N,
        "stiffness_N_per_m": curve.stiffness_N_per_m,
        "rolling_margin": curve.rolling_margin,
        "traction_N": curve.traction_N,
        "wheel_normal_force_N": curve.wheel_normal_force_N,
    })
    coupling = result.coupling
    summary = {
        "traction_per_wheel_N": result.traction_per_wheel_N,
        "traction_per_wheel_source": traction_source,
        "rolling_resistance_N": coupling.rolling_resistance_N if coupling else 0.0,
        "wheel_normal_force_N": coupling.wheel_normal_force_N if coupling else None,
        "coupling_iterations": len(coupling.iterations) if coupling else 0,
        "sizing_pipe_radius_m": coupling.sizing_pipe_radius_m if coupling else None,
        "coupling": coupling.to_dict() if coupling else None,
        "friction_coefficient": config.pipe.friction_coefficient,
        "traction_at_worst_case_radius_N": result.normal_force_required_N * config.pipe.friction_coefficient,
        "normal_force_required_N": result.normal_force_required_N,
        "top_wheel_normal_force_required_N": result.top_wheel_normal_force_required_N,
        "stiffness_required_N_per_m": result.stiffness_required_N_per_m,
        "worst_case_pipe_radius_m": result.worst_case_pipe_radius_m,
        "stiffness_chosen_N_per_m": result.stiffness_chosen_N_per_m,
        "stiffness_chosen_is_required": result.stiffness_chosen_is_required,
        "free_length_m": result.free_length_m,
        "peak_spring_force_N": result.peak_spring_force_N,
        "peak_spring_force_pipe_radius_m": result.peak_spring_force_pipe_radius_m,
        "min_rolling_margin": result.min_rolling_margin,
        "min_rolling_margin_pipe_radius_m": result.min_rolling_margin_pipe_radius_m,
        "pipe_radius_min_m": config.pipe.radius_min,
        "pipe_radius_max_m": config.pipe.radius_max,
        **extra_summary,
        "curve": table[["pipe_radius_m", "arm_angle_deg", "spring_length_m", "spring_force_N",
                        "stiffness_N_per_m", "extension_m", "rolling_margin"]].to_dict(orient="records"),
    }
    from inpipe_design.plots.spring import plot_arm_geometry, plot_spring_curve

    return StepResult(
        name="spring",
        summary=summary,
        margins=margins,
        steps=result.steps + extra_steps,
        tables={"spring_curve.csv": table},
        figures={
            "spring_curve.png": lambda path: plot_spring_curve(result, path),
            "arm_geometry.png": lambda path: plot_arm_geometry(result, config.pipe.radius_min,
                                                               config.pipe.radius_max, path),
        },
        payload=result,
    )
