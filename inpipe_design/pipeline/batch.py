"""Batched design steps: N design points through drag, spring, battery and motor at once.

:func:`run_steps_batch` is the entry for sweeps and optimizer populations. The algebraic steps run vectorized
over the points (numpy broadcasting; the spring's radius searches on a shared grid with a batched Brent
refinement, ``calc.spring_batch``); the simulate step integrates the runs of every point together, in stacked
closed loops (``pipeline.simulate_points``); every other step (pid, dynamics, lqr) runs point by point through
the registry, as ``run_step`` does. Each point gets the same :class:`~inpipe_design.pipeline.result.StepResult`
as the scalar path: the same typed payload, the same summary (the JSON), the same margins (from the same
``verify`` functions) and calculation steps; ``tables`` and ``figures`` are left empty (the CSV files and plots
of one design are what the scalar path, ``inpipe design``, writes). tests/batch_steps_test.py holds the two
paths equal to 1e-9 relative on random designs.

A point the vectorized path cannot take as it is (a missing section, an input the scalar path refuses, an
infeasible design) runs that step on the scalar path, so its error is the scalar path's error, word for word.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from inpipe_design.calc.constants import STANDARD_GRAVITY
from inpipe_design.calc.drag import (
    DEFAULT_DRAG_COEFFICIENT,
    PAPER_CFD,
    DragGeometry,
    blockage_factor,
    blockage_ratio,
    drag_force,
    drag_sign,
    frontal_area,
    relative_speed,
)
from inpipe_design.calc.geometry import arm_angle
from inpipe_design.calc.materials import spring_wire
from inpipe_design.calc.motor import operating_points
from inpipe_design.calc.spring_batch import characterize_springs
from inpipe_design.calc.spring_design import size_extension_springs
from inpipe_design.calc.steps import CalcStep
from inpipe_design.calc.traction import rolling_resistance, traction_per_wheel
from inpipe_design.calc.water import water_density, water_density_step
from inpipe_design.config.schema import DesignConfig
from inpipe_design.pipeline.battery_batch import battery_result, motor_result, prepare_supplies
from inpipe_design.pipeline.battery_batch import scalar_step as _scalar
from inpipe_design.pipeline.design import steps_with_needs
from inpipe_design.pipeline.drag import DragResult, sizing_pipe_radius
from inpipe_design.pipeline.geometry import arm_geometry
from inpipe_design.pipeline.motor import gearmotor, motor_driver
from inpipe_design.pipeline.result import StepResult
from inpipe_design.pipeline.spring import check_pins, size_spring, sizing_traction
from inpipe_design.verify.spring import pin_margins, spring_design_margins, spring_margins

__all__ = ["BATCH_STEPS", "PointSteps", "run_steps_batch"]

#: The steps with a vectorized entry; the others run point by point.
BATCH_STEPS = ("drag", "spring", "battery", "motor")


@dataclass
class PointSteps:
    """What the steps gave one design point: the result of each step that ran, and the error that stopped it.

    Parameters
    ----------
    results : dict
        Step name -> :class:`StepResult`, in chain order, for the steps that finished.
    failed_step : str or None
        The step that raised (None when every step finished).
    error : Exception or None
        What it raised (the scalar path's exception: ``InpipeError``, or a bug's exception).
    """

    results: dict[str, StepResult] = field(default_factory=dict)
    failed_step: str | None = None
    error: BaseException | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


#: A batched step: (configs, each point's finished results, a memo shared by the steps of one call) -> one
#: StepResult or exception per point.
_BatchStep = Callable[[list[DesignConfig], list[dict[str, StepResult]], list[dict]], list]


def run_steps_batch(configs: Sequence[DesignConfig], steps: Iterable[str]) -> list[PointSteps]:
    """Run ``steps`` (and every step they need, in chain order) on N design points; one :class:`PointSteps` each.

    Parameters
    ----------
    configs : sequence of DesignConfig
        The resolved design of each point (``config.loader.load_config``, or a sweep point's config).
    steps : iterable of str
        Step names (``"drag"``, ``"spring"``, ``"battery"``, ``"motor"``, ``"pid"``, ... ``"simulate"``).

    Returns
    -------
    list of PointSteps
        Per point, the results of the steps it finished and the error of the step that stopped it. A point's
        error never stops the other points.
    """
    points = [PointSteps() for _ in configs]
    shared: dict = {}  # per-call memo of the steps (e.g. the candidate packs), one dict for every point
    memos: list[dict] = [{"shared": shared} for _ in configs]
    for name in steps_with_needs(steps):
        alive = [i for i, p in enumerate(points) if p.ok]
        if not alive:
            break
        batch = _BATCH.get(name)
        chosen = [configs[i] for i in alive]
        done = [points[i].results for i in alive]
        if batch is not None:
            outcomes = batch(chosen, done, [memos[i] for i in alive])
        else:
            outcomes = [_scalar(name, c, d) for c, d in zip(chosen, done, strict=True)]
        for i, outcome in zip(alive, outcomes, strict=True):
            if isinstance(outcome, BaseException):
                points[i].failed_step, points[i].error = name, outcome
            else:
                points[i].results[name] = outcome
    return points


def _column(values) -> np.ndarray:
    return np.asarray(values, dtype=float)


# ---------------------------------------------------------------------------------------------------- drag


def _drag_batch(configs: list[DesignConfig], done: list[dict], memos: list[dict]) -> list:
    out: list = [None] * len(configs)
    groups: dict[tuple, list[int]] = {}
    for i, config in enumerate(configs):
        if config.flow is not None and config.drag is not None:
            groups.setdefault((config.flow.direction, config.drag.blockage), []).append(i)
    for (direction, blockage_model), rows in groups.items():
        _drag_group([configs[i] for i in rows], direction, blockage_model, rows, out)
    return [o if o is not None else _scalar("drag", c, d) for o, c, d in zip(out, configs, done, strict=True)]


def _drag_group(configs: list[DesignConfig], direction: str, blockage_model: str, rows: list[int], out: list) -> None:
    radius = _column([sizing_pipe_radius(c) for c in configs])
    hinge = _column([c.robot.arm.hinge_radius for c in configs])
    length = _column([c.robot.arm.length for c in configs])
    wheel = _column([c.robot.wheel_radius for c in configs])
    ratio = (radius - hinge - wheel) / length
    mu = _column([c.pipe.friction_coefficient for c in configs])
    c_rr = _column([c.drag.rolling_resistance_coefficient for c in configs])
    # The scalar path refuses these points (reach, c_rr >= mu); they take it for its message.
    ok = (ratio > 0.0) & (ratio < 1.0) & (c_rr < mu)
    keep = np.flatnonzero(ok)
    if keep.size == 0:
        return
    cs = [configs[k] for k in keep]
    radius, hinge, length, wheel, mu, c_rr = (v[keep] for v in (radius, hinge, length, wheel, mu, c_rr))
    v_robot = _column([c.flow.robot_speed for c in cs])
    v_flow = _column([c.flow.flow_speed for c in cs])
    temperature = _column([c.flow.temperature for c in cs])
    pressure = _column([c.flow.pressure for c in cs])
    n = _column([c.robot.number_of_wheels for c in cs])
    geometry = DragGeometry(body_diameter=_column([c.drag.body_diameter for c in cs]),
                            arm_width=_column([c.drag.arm_width for c in cs]),
                            wheel_width=_column([c.drag.wheel_width for c in cs]), hinge_radius=hinge,
                            arm_length=length, wheel_radius=wheel, number_of_arms=n)
    v_rel = relative_speed(v_robot, v_flow, direction)
    rho = water_density(temperature, pressure)
    area = frontal_area(radius, geometry)
    blockage = blockage_ratio(area, radius)
    k_b = blockage_factor(np.where(blockage < 1.0, blockage, 0.0), blockage_model)
    given_cd = [c.drag.drag_coefficient for c in cs]
    c_d = _column([DEFAULT_DRAG_COEFFICIENT if v is None else v for v in given_cd])
    model = drag_force(rho, c_d, area, v_rel, k_b)
    beta = arm_angle(radius, hinge, length, wheel)
    override = [c.flow.drag_force for c in cs]
    f_d = np.where([v is not None for v in override], [0.0 if v is None else v for v in override], model)
    mass = _column([c.robot.mass for c in cs])
    eps = _column([c.pipe.inclination for c in cs])
    slope = mass * STANDARD_GRAVITY * np.sin(eps)
    sign = drag_sign(v_robot, v_flow, direction)
    f_s = traction_per_wheel(sign * f_d, mass, eps, n, mu, c_rr)
    f_rr = rolling_resistance(f_s, mass, eps, n, mu, c_rr)
    load = sign * f_d + slope + c_rr * mass * STANDARD_GRAVITY * np.abs(np.cos(eps))
    for j, config in enumerate(cs):
        if not blockage[j] < 1.0:
            continue  # the scalar path's "frontal area is not smaller than the pipe section"
        values = {"radius": radius[j], "v_rel": v_rel[j], "rho": rho[j], "area": area[j], "blockage": blockage[j],
                  "k_b": k_b[j], "c_d": c_d[j], "model": model[j], "beta": beta[j], "f_d": f_d[j], "slope": slope[j],
                  "sign": sign[j], "f_s": f_s[j], "f_rr": f_rr[j], "load": load[j], "c_rr": c_rr[j]}
        out[rows[int(keep[j])]] = _drag_result(config, {k: float(v) for k, v in values.items()}, given_cd[j])


def _drag_result(config: DesignConfig, v: dict, given_cd: float | None) -> StepResult:
    """run_drag's StepResult from the batched numbers (tables and figures left out)."""
    flow, drag = config.flow, config.drag
    radius, v_rel, rho = v["radius"], v["v_rel"], v["rho"]
    area, blockage, k_b, c_d, model, beta = v["area"], v["blockage"], v["k_b"], v["c_d"], v["model"], v["beta"]
    c_d_source = ("drag.drag_coefficient" if given_cd is not None else
                  f"default, calibrated on the paper's CFD ({PAPER_CFD.drag_force_N:g} N, docs/power.md)")
    steps: list[CalcStep] = [
        water_density_step(flow.temperature, flow.pressure),
        CalcStep("Relative water speed", "v_rel = v_robot + v_flow" if flow.direction == "opposing"
                 else "v_rel = |v_robot - v_flow|", "paper section III (robot against the flow)",
                 {"v_robot": (flow.robot_speed, "m/s"), "v_flow": (flow.flow_speed, "m/s")}, ("v_rel", v_rel, "m/s")),
        CalcStep("Frontal area of the robot", "A = pi D_b^2/4 + n w_a (r_O + l sin(beta) - max(r_O, D_b/2)) "
                 "+ n w_w 2 R_w", "robot geometry at H (shared arm geometry)",
                 {"D_b": (drag.body_diameter, "m"), "w_a": (drag.arm_width, "m"),
                  "w_w": (drag.wheel_width, "m"), "beta": (beta, "rad"), "H": (radius, "m")},
                 ("A", area, "m^2")),
        CalcStep("Blockage ratio", "B = A / (pi H^2)", "continuity blockage (Barlow, Rae & Pope 1999, ch. 9)",
                 {"A": (area, "m^2"), "H": (radius, "m")}, ("B", blockage, "1")),
        CalcStep("Blockage factor", "k_B = 1 / (1 - B)^2" if drag.blockage == "continuity" else "k_B = 1",
                 "annulus speed v_rel / (1 - B)", {"B": (blockage, "1")}, ("k_B", k_b, "1")),
        CalcStep("Drag force (model)", "F_d = 1/2 rho C_d A v_rel^2 k_B", "paper section III (CFD, Fig. 7)",
                 {"rho": (rho, "kg/m^3"), "C_d": (c_d, "1"), "A": (area, "m^2"), "v_rel": (v_rel, "m/s"),
                  "k_B": (k_b, "1")}, ("F_d", model, "N"), note=f"C_d: {c_d_source}"),
    ]
    if flow.drag_force is not None:
        f_d, source = flow.drag_force, "flow.drag_force (override)"
    else:
        f_d, source = model, "drag model"
    mass, eps = config.robot.mass, config.pipe.inclination
    n, mu = config.robot.number_of_wheels, config.pipe.friction_coefficient
    c_rr, slope, sign, f_s, f_rr, load = v["c_rr"], v["slope"], v["sign"], v["f_s"], v["f_rr"], v["load"]
    formula = ("f_s = (F_d + m g sin(eps) + c_rr m g cos(eps)) / (n (1 - c_rr / mu_s))" if load >= 0 else
               "f_s = -(F_d + m g sin(eps) + c_rr m g cos(eps)) / (n (1 + c_rr / mu_s)) (braking)")
    steps.append(CalcStep(
        "Traction per wheel (first estimate: minimum press)", formula,
        "paper section III.A (f_s = F_d / 3 with c_rr = 0, eps = 0)",
        {"F_d": (sign * f_d, "N"), "m": (mass, "kg"), "g": (STANDARD_GRAVITY, "m/s^2"), "eps": (eps, "rad"),
         "c_rr": (c_rr, "1"), "n": (n, "1"), "mu_s": (mu, "1")}, ("f_s", f_s, "N"),
        note=f"rolling resistance of all wheels at the minimum press F_rr = {f_rr:.4g} N, slope force {slope:.4g} N; "
             "the spring step couples the rolling resistance with the chosen spring's real press"))
    fixed = config.robot.traction_per_wheel
    summary: dict = {"pipe_radius_m": radius, "relative_speed_m_per_s": v_rel, "water_density_kg_per_m3": rho,
                     "flow_direction": flow.direction,
                     "frontal_area_m2": area, "blockage_ratio": blockage, "blockage_factor": k_b,
                     "blockage_model": drag.blockage, "drag_coefficient": c_d,
                     "drag_coefficient_source": c_d_source, "drag_force_model_N": model,
                     "drag_force_N": f_d, "drag_source": source, "drag_sign": sign, "wheels_brake": bool(load < 0),
                     "slope_force_N": slope, "load_force_N": sign * f_d + slope, "rolling_resistance_estimate_N": f_rr,
                     "rolling_resistance_coefficient": c_rr,
                     "traction_per_wheel_N": fixed if fixed is not None else f_s,
                     "traction_per_wheel_source": "robot.traction_per_wheel" if fixed is not None
                     else "drag (first estimate at the minimum press; the spring step couples it with the real press)",
                     "traction_per_wheel_from_drag_N": f_s,
                     "paper_cfd_drag_force_N": PAPER_CFD.drag_force_N}
    payload = DragResult(traction_per_wheel_N=summary["traction_per_wheel_N"],
                         traction_per_wheel_source=summary["traction_per_wheel_source"], drag_force_N=f_d,
                         drag_source=source, relative_speed_m_per_s=v_rel, pipe_radius_m=radius,
                         load_force_N=sign * f_d + slope, rolling_resistance_coefficient=c_rr)
    return StepResult(name="drag", summary=summary, steps=steps, payload=payload)


# -------------------------------------------------------------------------------------------------- spring


def _spring_batch(configs: list[DesignConfig], done: list[dict], memos: list[dict]) -> list:
    out: list = [None] * len(configs)
    arms, traction, load, crr, sources, rows = [], [], [], [], [], []
    for i, (config, d) in enumerate(zip(configs, done, strict=True)):
        drag = d["drag"].payload if "drag" in d else None
        try:
            arm = arm_geometry(config)
            if config.robot.traction_per_wheel is None and drag is not None and drag.load_force_N is not None:
                traction.append(math.nan)
                load.append(drag.load_force_N)
                crr.append(drag.rolling_resistance_coefficient)
                sources.append("drag and slope + rolling resistance of the chosen spring's press (coupled, "
                               "docs/spring.md)")
            else:
                f_s, source = sizing_traction(config, drag)
                traction.append(f_s)
                load.append(math.nan)
                crr.append(0.0)
                sources.append(source)
        except Exception:  # the scalar path raises it again, with its message
            continue
        arms.append(arm)
        rows.append(i)
    if rows:
        cs = [configs[i] for i in rows]
        stiffness = [c.spring.stiffness for c in cs]
        results = characterize_springs(
            arms=arms, friction_coefficient=[c.pipe.friction_coefficient for c in cs],
            mass=[c.robot.mass for c in cs], inclination=[c.pipe.inclination for c in cs],
            radius_min=[c.pipe.radius_min for c in cs], radius_max=[c.pipe.radius_max for c in cs],
            traction_per_wheel=traction, stiffness=[math.nan if k is None else k for k in stiffness],
            load_force=load, number_of_wheels=[c.robot.number_of_wheels for c in cs],
            rolling_resistance_coefficient=crr)
        sizings = _spring_sizings(cs, results)
        for j, (config, result, sizing) in enumerate(zip(cs, results, sizings, strict=True)):
            if result is not None and sizing is not None:
                try:
                    out[rows[j]] = _spring_result(config, result, sizing, sources[j])
                except Exception:  # e.g. an unknown pin material: the scalar path says which
                    pass
    return [o if o is not None else _scalar("spring", c, d) for o, c, d in zip(out, configs, done, strict=True)]


def _spring_sizings(configs: list[DesignConfig], results: list) -> list:
    """The extension spring of each characterized point, one batched wire choice per material."""
    sizings: list = [None] * len(configs)
    groups: dict[str, list[int]] = {}
    for j, (config, result) in enumerate(zip(configs, results, strict=True)):
        if result is None:
            continue
        if config.spring.design.wire_diameter is not None:
            # A fixed wire is the only candidate: nothing to choose on a grid, so the scalar sizing is the batch's.
            try:
                sizings[j] = size_spring(config, result)
            except Exception:  # e.g. a wire outside the material's data: the scalar path says so
                pass
            continue
        groups.setdefault(config.spring.design.material, []).append(j)
    for material_key, rows in groups.items():
        try:
            material = spring_wire(material_key)
        except Exception:
            continue
        designs = [configs[j].spring.design for j in rows]
        sized = size_extension_springs(
            stiffness=[results[j].stiffness_chosen_N_per_m for j in rows],
            peak_force=[results[j].peak_spring_force_N for j in rows], material=material,
            spring_index=[d.spring_index for d in designs], allowable_fraction=[d.allowable_fraction for d in designs])
        for j, sizing in zip(rows, sized, strict=True):
            sizings[j] = sizing
    return sizings


def _spring_result(config: DesignConfig, result, sizing, traction_source: str) -> StepResult:
    """run_spring's StepResult from a batched characterization and sizing (tables and figures left out)."""
    pins = check_pins(config, result)
    margins = spring_margins(result) + spring_design_margins(sizing, result.free_length_m)
    extra_steps = list(sizing.steps)
    extra_summary: dict = {"spring_design": sizing.to_summary()}
    if pins is not None:
        margins += pin_margins(pins)
        extra_steps += pins.steps
        extra_summary["pins"] = pins.to_summary()
    curve = result.curve
    records = [{"pipe_radius_m": h, "arm_angle_deg": beta, "spring_length_m": s, "spring_force_N": f,
                "stiffness_N_per_m": g, "extension_m": x, "rolling_margin": m} for h, beta, s, f, g, x, m in zip(
        curve.pipe_radius_m.tolist(), np.degrees(curve.arm_angle_rad).tolist(), curve.spring_length_m.tolist(),
        curve.spring_force_N.tolist(), curve.stiffness_N_per_m.tolist(), curve.extension_m.tolist(),
        curve.rolling_margin.tolist(), strict=True)]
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
        "curve": records,
    }
    return StepResult(name="spring", summary=summary, margins=margins, steps=result.steps + extra_steps,
                      payload=result)




# ------------------------------------------------------------------------------------ gear-motor operating point


def _operating(configs: list[DesignConfig], done: list[dict], memos: list[dict]) -> None:
    """The sizing operating point of each point (pipeline.motor.sizing_operating_point), batched per gear-motor
    and driver, memoized for the battery and motor steps: ``memo["operating"] = (gearmotor, driver, point)``."""
    from inpipe_design.pipeline.traction import sizing_traction as chain_traction

    parts: dict[tuple, tuple] = {}
    groups: dict[tuple, list[int]] = {}
    for j, (config, d, memo) in enumerate(zip(configs, done, memos, strict=True)):
        if "operating" in memo or config.flow is None or "drag" not in d:
            continue
        key = (config.motor.model, config.motor.gearhead, config.motor.driver)
        if key not in parts:
            try:
                parts[key] = (gearmotor(config), motor_driver(config))
            except Exception:
                parts[key] = None
        if parts[key] is not None:
            groups.setdefault(key, []).append(j)
    for key, rows in groups.items():
        motor, driver = parts[key]
        traction = [chain_traction(done[j]["drag"].payload, done[j]["spring"].payload if "spring" in done[j]
                                   else None) for j in rows]
        points = operating_points(motor, traction_per_wheel=traction,
                                  wheel_radius=[configs[j].robot.wheel_radius for j in rows],
                                  robot_speed=[configs[j].flow.robot_speed for j in rows],
                                  driver_drop_offset=driver["drop_offset"],
                                  driver_drop_resistance=driver["drop_resistance"])
        for j, point in zip(rows, points, strict=True):
            memos[j]["operating"] = (motor, driver, point)


# ------------------------------------------------------------------------------------------------- battery


def _battery_batch(configs: list[DesignConfig], done: list[dict], memos: list[dict]) -> list:
    _operating(configs, done, memos)
    prepare_supplies(configs, memos)
    return [battery_result(c, d, m) if "operating" in m and c.battery is not None
            else _scalar("battery", c, d) for c, d, m in zip(configs, done, memos, strict=True)]


# --------------------------------------------------------------------------------------------------- motor


def _motor_batch(configs: list[DesignConfig], done: list[dict], memos: list[dict]) -> list:
    _operating(configs, done, memos)
    return [motor_result(c, d, m) if "operating" in m else _scalar("motor", c, d)
            for c, d, m in zip(configs, done, memos, strict=True)]


def _simulate_batch(configs: list[DesignConfig], done: list[dict], memos: list[dict]) -> list:
    # every point's scenarios in stacked closed loops (pipeline.simulate_points)
    from inpipe_design.pipeline.simulate_points import simulate_points

    return simulate_points(configs, done)


_BATCH: dict[str, _BatchStep] = {"drag": _drag_batch, "spring": _spring_batch, "battery": _battery_batch,
                                 "motor": _motor_batch, "simulate": _simulate_batch}
