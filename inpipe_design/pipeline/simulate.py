"""Simulate step: the configured (or an ad-hoc) scenarios through the nonlinear closed loop, metrics, criteria.

Consumes the upstream payloads: ``dynamics`` (the nonlinear model's parameters), ``lqr`` (K), ``pid`` (gains),
``drag`` (drag at the sizing condition, scaled with the relative speed squared and carried to the simulated
pipe radius with the frontal area and blockage there), ``battery`` (the selected pack's
terminal voltage under load at nominal and at end of discharge: each scenario's ``supply`` picks one, the voltage
limit of its run is V_s - V_0). No number is typed twice.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from inpipe_design.calc.battery import BatterySizing
from inpipe_design.calc.drag import blockage_factor, blockage_ratio, frontal_area
from inpipe_design.calc.steps import CalcStep
from inpipe_design.config.schema import DesignConfig
from inpipe_design.config.schema_control import Scenario
from inpipe_design.control.lqr import LqrDesign
from inpipe_design.control.observer import ImuModel
from inpipe_design.control.pid import PidDesign
from inpipe_design.errors import ConfigError, InfeasibleDesignError
from inpipe_design.pipeline.drag import DragResult, drag_geometry
from inpipe_design.pipeline.drive import DriveLimits, control_section, drive_limits, wheel_drive
from inpipe_design.pipeline.dynamics import DynamicsResult
from inpipe_design.pipeline.geometry import arm_geometry
from inpipe_design.pipeline.motor import driver_summary, motor_driver
from inpipe_design.pipeline.result import StepResult
from inpipe_design.pipeline.step_keys import SIMULATE_CONFIG_KEYS
from inpipe_design.pipeline.supply import SUPPLIES, supply_label
from inpipe_design.sim.closed_loop import (
    BatchTrace,
    RunBatch,
    SimSetup,
    reference_tilt,
    reference_velocity,
    simulate_batch,
)
from inpipe_design.sim.mechanics import mechanics_from_parameters
from inpipe_design.sim.metrics import RunMetrics, run_metrics
from inpipe_design.sim.parallel import integrate_in_stages, resolve_workers
from inpipe_design.sim.plant import DragLaw, MotorElectrics
from inpipe_design.verify.simulate import scenario_margins

__all__ = ["SIMULATE_CONFIG_KEYS", "ScenarioGroup", "scenario_groups",
           "ScenarioResult", "SimulationResult", "build_setup", "drag_law", "drag_at_radius",
           "DragAtRadius", "run_simulate", "simulate_scenarios", "sensors_section", "supply_limits",
           "pulses_per_wheel_turn"]



@dataclass
class ScenarioResult:
    scenario: Scenario
    metrics: RunMetrics
    margins: list
    trace: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(m.passed for m in self.margins)


@dataclass
class SimulationResult:
    """The simulate step's payload: every scenario's result, the integrator used, open or closed loop."""

    scenarios: list[ScenarioResult]
    integrator: dict
    open_loop: bool = False


def sensors_section(config: DesignConfig):
    if config.sensors is None:
        raise ConfigError("the design has no 'sensors' section: add sensors.imu and sensors.encoder "
                          "(see configs/paper.yaml)")
    return config.sensors


@dataclass(frozen=True)
class DragAtRadius:
    """The quadratic drag law of the simulation at its pipe radius, and how it follows from the sizing point [SI].

    c = F_d / v_rel^2 x (A k_B)(H) / (A k_B)(H_s): the drag step's point at the sizing radius H_s, carried to the
    radius H the simulation runs in (``pipe.radius``) with the frontal area A and the blockage factor k_B there
    (calc.drag). With the drag model this is 1/2 rho C_d A(H) k_B(H); a CFD drag (``flow.drag_force``) is scaled
    the same way. Without a ``drag`` section there is no geometry to scale by: the ratio is 1.
    """

    coefficient: float
    sizing_coefficient: float
    pipe_radius: float
    sizing_pipe_radius: float
    frontal_area: float
    sizing_frontal_area: float
    blockage_factor: float
    sizing_blockage_factor: float
    flow_speed: float

    @property
    def radius_ratio(self) -> float:
        """(A k_B)(H) / (A k_B)(H_s) [-]."""
        return self.coefficient / self.sizing_coefficient if self.sizing_coefficient > 0 else 1.0

    def to_dict(self) -> dict:
        return {"coefficient_N_s2_per_m2": self.coefficient, "sizing_coefficient_N_s2_per_m2": self.sizing_coefficient,
                "radius_ratio": self.radius_ratio, "pipe_radius_m": self.pipe_radius,
                "sizing_pipe_radius_m": self.sizing_pipe_radius, "frontal_area_m2": self.frontal_area,
                "sizing_frontal_area_m2": self.sizing_frontal_area, "blockage_factor": self.blockage_factor,
                "sizing_blockage_factor": self.sizing_blockage_factor, "flow_speed_m_per_s": self.flow_speed}

    def step(self) -> CalcStep:
        return CalcStep("Drag-law coefficient at the simulated pipe radius",
                        "c = F_d / v_rel^2 x (A k_B)(H) / (A k_B)(H_s)",
                        "paper section III drag F_d = 1/2 rho C_d A v_rel^2 k_B, blockage at the pipe radius",
                        {"F_d / v_rel^2": (self.sizing_coefficient, "N*s^2/m^2"), "A(H)": (self.frontal_area, "m^2"),
                         "k_B(H)": (self.blockage_factor, "1"), "A(H_s)": (self.sizing_frontal_area, "m^2"),
                         "k_B(H_s)": (self.sizing_blockage_factor, "1"), "H": (self.pipe_radius, "m"),
                         "H_s": (self.sizing_pipe_radius, "m")},
                        ("c", self.coefficient, "N*s^2/m^2"),
                        note=f"ratio {self.radius_ratio:.4g}; F_x = -c (v + v_flow)^2, "
                             f"v_flow = {self.flow_speed:.3g} m/s")


def drag_at_radius(config: DesignConfig, drag: DragResult | None) -> DragAtRadius | None:
    """The drag law at ``pipe.radius`` from the drag step's sizing point (:class:`DragAtRadius`); None: no drag."""
    if config.flow is None or drag is None or drag.drag_force_N is None:
        return None
    v_rel = float(drag.relative_speed_m_per_s)
    c_sizing = float(drag.drag_force_N) / v_rel**2 if v_rel > 0 else 0.0
    flow = config.flow.flow_speed if config.flow.direction == "opposing" else -config.flow.flow_speed
    h, h_s = config.pipe.radius, float(drag.pipe_radius_m)
    if config.drag is None:
        return DragAtRadius(c_sizing, c_sizing, h, h_s, math.nan, math.nan, math.nan, math.nan, flow)
    geometry = drag_geometry(config)

    def area_and_factor(radius: float) -> tuple[float, float]:
        area = float(frontal_area(radius, geometry))
        blockage = float(blockage_ratio(area, radius))
        if blockage >= 1.0:
            raise ConfigError(f"drag: the robot's frontal area {area:.4g} m^2 is not smaller than the pipe section "
                              f"at pipe.radius = {radius:.4g} m")
        return area, float(blockage_factor(blockage, config.drag.blockage))

    a, k = area_and_factor(h)
    a_s, k_s = area_and_factor(h_s)
    return DragAtRadius(c_sizing * (a * k) / (a_s * k_s), c_sizing, h, h_s, a, a_s, k, k_s, flow)


def drag_law(config: DesignConfig, drag: DragResult | None) -> DragLaw:
    """Quadratic drag law of the simulation at ``pipe.radius`` (:func:`drag_at_radius`), flow against the robot."""
    law = drag_at_radius(config, drag)
    return DragLaw(0.0, 0.0) if law is None else DragLaw(law.coefficient, law.flow_speed)


def supply_limits(config: DesignConfig, battery: BatterySizing | None) -> dict[str, DriveLimits]:
    """The motors' supply and voltage limit at each supply corner (``nominal``, ``end_of_discharge``)."""
    return {supply: drive_limits(config, battery, supply) for supply in SUPPLIES}


def pulses_per_wheel_turn(encoder, gear_ratio: float) -> float:
    """Encoder pulses per wheel turn N (eq 25): counts per turn, times the gear ratio for an encoder on the motor."""
    return encoder.counts_per_turn * (gear_ratio if encoder.mounted_on == "motor" else 1.0)


def build_setup(config: DesignConfig, *, drag: DragResult | None, dynamics: DynamicsResult, lqr: LqrDesign,
                pid: PidDesign, battery: BatterySizing | None) -> SimSetup:
    """The closed loop of the design from its upstream steps' payloads (voltage limit: the nominal supply)."""
    ctrl = control_section(config)
    sensors = sensors_section(config)
    drive, _ = wheel_drive(config, battery)
    corners = supply_limits(config, battery)
    limits = corners["nominal"]
    imu_cfg, enc = sensors.imu, sensors.encoder
    imu = ImuModel(sample_rate=imu_cfg.sample_rate, gyro_noise_density=imu_cfg.gyro_noise_density,
                   gyro_bias=imu_cfg.gyro_bias, accel_noise_density=imu_cfg.accel_noise_density,
                   accel_bias=imu_cfg.accel_bias)
    if not math.isclose(imu_cfg.sample_rate * ctrl.sample_time, 1.0, rel_tol=1e-6):
        raise ConfigError(f"sensors.imu.sample_rate = {imu_cfg.sample_rate:g} Hz: the observer runs once per "
                          f"control sample, so it must be 1 / control.sample_time = {1 / ctrl.sample_time:g} Hz")
    electrics = MotorElectrics.choose(drive.inductance, drive.resistance, ctrl.sample_time,
                                      config.simulation.motor_electrics)
    motors = MotorElectrics(drive.resistance, drive.inductance, drive.torque_constant, drive.gear_ratio,
                            drive.gear_efficiency, electrics)
    pulses = pulses_per_wheel_turn(enc, drive.gear_ratio)
    sim = config.simulation
    return SimSetup(
        mechanics=mechanics_from_parameters(dynamics.params),
        motors=motors,
        drag=drag_law(config, drag),
        K=lqr.K,
        pid_gains=pid.gains,
        voltage_limit=limits.output_limit,
        sample_time=ctrl.sample_time,
        ramp_acceleration=ctrl.trajectory.acceleration,
        imu=imu,
        mahony_kp=imu_cfg.mahony_kp,
        mahony_ki=imu_cfg.mahony_ki,
        pulses_per_wheel_turn=pulses,
        timer_resolution=enc.timer_resolution,
        encoder_timeout=enc.timeout,
        inclination=config.pipe.inclination,
        method=sim.method,
        fixed_step=sim.fixed_step,
        rtol=sim.rtol,
        atol=sim.atol,
        rate_atol=sim.rate_atol,
        speed_feedback=ctrl.pid.speed_feedback,
        A2=lqr.A,
        B2=lqr.B,
        tilt_time=ctrl.trajectory.tilt_time,
        voltage_limits={supply: lim.output_limit for supply, lim in corners.items()},
        computation_delay=ctrl.computation_delay,
        tilt_feedforward=ctrl.trajectory.tilt_feedforward,
        encoder_speed_method=enc.speed_method,
    )


def scenario_voltage_limit(setup: SimSetup, scenario: Scenario) -> float:
    """The voltage limit V_s - V_0 [V] of a scenario's run at its ``supply`` corner."""
    limits = setup.voltage_limits or {}
    if scenario.supply not in limits:
        if scenario.supply == "nominal":
            return setup.voltage_limit
        raise ConfigError(f"scenario {scenario.name}: supply {scenario.supply!r} has no voltage limit in this setup")
    return limits[scenario.supply]


def scenario_batch(scenarios: list[Scenario], setup: SimSetup | None = None) -> RunBatch:
    """One batch of scenarios of equal duration; with ``setup``, each run at its scenario's supply."""
    durations = {s.duration for s in scenarios}
    if len(durations) != 1:
        raise ValueError("a batch needs scenarios of one duration")
    limits = None if setup is None else [scenario_voltage_limit(setup, s) for s in scenarios]
    errors = [(s.estimate_error.phi, s.estimate_error.psi) if s.estimate_error is not None else (0.0, 0.0)
              for s in scenarios]
    return RunBatch.of([s.phi0 for s in scenarios], [s.psi0 for s in scenarios], [s.velocity for s in scenarios],
                       durations.pop(), [s.drag_fluctuation for s in scenarios], [s.seed for s in scenarios],
                       [s.drag == "flow" for s in scenarios], voltage_limit=limits,
                       disturbances=[s.disturbance for s in scenarios], estimate_error=errors)


def _scenario_key(config: DesignConfig, scenario: Scenario) -> tuple:
    """What must be shared by the runs of one batch: duration, pipe radius, inclination, tilt reference."""
    radius = config.pipe.radius if scenario.pipe_radius is None else scenario.pipe_radius
    inclination = config.pipe.inclination if scenario.inclination is None else scenario.inclination
    return scenario.duration, radius, inclination, scenario.reference


def scenario_setup(config: DesignConfig, setup: SimSetup, key: tuple, *, dynamics: DynamicsResult | None,
                   drag: DragResult | None, where: str = "scenarios") -> SimSetup:
    """The closed loop of a batch key (:func:`_scenario_key`): the design's setup, or one with the plant at another
    pipe radius or inclination (mechanics with the arm geometry there, the drag law there; the controller, K and
    its A2, B2 are the design's), or with the tilt reference a step (no tilt trajectory)."""
    _, radius, inclination, reference = key
    changes: dict = {}
    if reference == "step":
        changes["tilt_time"] = 0.0
    if radius != config.pipe.radius or inclination != config.pipe.inclination:
        if dynamics is None:
            raise ConfigError(f"{where}: a scenario's pipe_radius or inclination needs the dynamics step's model")
        try:
            arm_geometry(config).beta(radius)
        except InfeasibleDesignError as exc:
            raise ConfigError(f"{where}.pipe_radius: {radius:.6g} m is outside the arm's reach ({exc})") from None
        pipe = config.pipe.model_copy(update={"radius": radius, "inclination": inclination})
        changes.update(mechanics=mechanics_from_parameters(dynamics.params.with_(pipe_radius=radius,
                                                                                 inclination=inclination)),
                       drag=drag_law(config.model_copy(update={"pipe": pipe}), drag), inclination=inclination)
    return dataclasses.replace(setup, **changes) if changes else setup


def _check_turbulence(scenario: Scenario, index: int, sample_time: float) -> None:
    """A turbulence's band must hold a frequency the run resolves and stay below the controller's Nyquist."""
    d = scenario.disturbance
    if d is None or d.kind != "turbulence":
        return
    nyquist, lowest = 0.5 / sample_time, 1.0 / scenario.duration
    if not lowest <= d.bandwidth <= nyquist:
        raise ConfigError(f"scenarios.{index}.disturbance.bandwidth: {d.bandwidth:.6g} Hz is outside "
                          f"[{lowest:.6g}, {nyquist:.6g}] Hz: at least 1 / duration and at most the Nyquist "
                          f"frequency 1 / (2 control.sample_time) of the held torque")


def disturbance_text(scenario: Scenario) -> str:
    """One line naming a scenario's disturbance and its size, e.g. ``torque_step of 0.3 N*m on psi at 3 s``; without
    one, its other test conditions (pipe radius, inclination, estimate error) or ''."""
    d = scenario.disturbance
    if d is None:
        conditions = []
        if scenario.pipe_radius is not None:
            conditions.append(f"pipe radius {scenario.pipe_radius:.4g} m")
        if scenario.inclination is not None:
            conditions.append(f"inclination {math.degrees(scenario.inclination):.3g} deg")
        if scenario.estimate_error is not None:
            conditions.append(f"initial estimate error ({math.degrees(scenario.estimate_error.phi):.3g}, "
                              f"{math.degrees(scenario.estimate_error.psi):.3g}) deg")
        return " and the ".join(conditions)
    if d.kind == "torque_step":
        return f"torque_step of {d.magnitude:.3g} N*m on {d.axis} at {d.start:.3g} s for {d.duration:.3g} s"
    if d.kind == "flow_step":
        return f"flow_step to {d.speed:.3g} m/s at {d.start:.3g} s"
    if d.kind == "joint_bump":
        return f"joint_bump of {d.height * 1e3:.3g} mm under wheel {d.wheel} at {d.start:.3g} s"
    return (f"turbulence of {d.rms:.3g} N*m RMS up to {d.bandwidth:.3g} Hz (seed {d.seed or 0}) from "
            f"{d.start_time:.3g} s")


def _trace_of(trace: BatchTrace, b: int, v_ref: np.ndarray, tilt_ref: np.ndarray | None = None) -> dict:
    """The recorded series of run ``b``; a run that left the model ends at its last sample inside it.

    After the loss the simulator freezes the state and the controller keeps switching, so the samples from the lost
    time on are not physics: the trace (the CSV table and the plots) stops before ``lost_time``.
    """
    lost = float(trace.lost_time[b]) if trace.lost_time is not None else math.nan
    if not math.isfinite(lost):
        keep = slice(None)
    else:  # the samples before the lost instant (half a sample of slack for its float rounding)
        half = 0.5 * float(trace.t[1] - trace.t[0]) if len(trace.t) > 1 else 0.0
        keep = slice(0, int(np.searchsorted(trace.t, lost - half, side="right")))
    return {key: np.asarray(values)[keep] for key, values in _full_trace_of(trace, b, v_ref, tilt_ref).items()}


def _full_trace_of(trace: BatchTrace, b: int, v_ref: np.ndarray, tilt_ref: np.ndarray | None = None) -> dict:
    rates = np.degrees(trace.body_rate[:, b])
    extra: dict = {}
    if tilt_ref is not None:
        extra["phi_reference_deg"] = np.degrees(tilt_ref[:, b, 0])
        extra["psi_reference_deg"] = np.degrees(tilt_ref[:, b, 1])
    if trace.disturbance_force is not None:
        extra["disturbance_torque_phi_N_m"] = trace.disturbance_force[:, b, 1]
        extra["disturbance_torque_psi_N_m"] = trace.disturbance_force[:, b, 2]
    if trace.wall_offset is not None:
        extra.update({f"wall_offset{i + 1}_m": trace.wall_offset[:, b, i] for i in range(3)})
    if trace.flow_speed is not None:
        extra["flow_speed_m_per_s"] = trace.flow_speed[:, b]
    return {
        "t_s": trace.t,
        "phi_deg": np.degrees(trace.q[:, b, 1]),
        "psi_deg": np.degrees(trace.q[:, b, 2]),
        "phi_estimate_deg": np.degrees(trace.estimate[:, b, 0]),
        "psi_estimate_deg": np.degrees(trace.estimate[:, b, 1]),
        "velocity_m_per_s": trace.qd[:, b, 0],
        "velocity_estimate_m_per_s": trace.velocity_estimate[:, b],
        "velocity_reference_m_per_s": v_ref[:, b],
        "body_rate_x_deg_per_s": rates[:, 0],
        "body_rate_y_deg_per_s": rates[:, 1],
        "body_rate_z_deg_per_s": rates[:, 2],
        **{f"voltage{i + 1}_V": trace.voltage[:, b, i] for i in range(3)},
        **{f"current{i + 1}_A": trace.current[:, b, i] for i in range(3)},
        **{f"torque{i + 1}_N_m": trace.torque[:, b, i] for i in range(3)},
        **{f"normal_force{i + 1}_N": trace.normal_force[:, b, i] for i in range(3)},
        "drag_force_N": trace.drag_force[:, b],
        **extra,
    }


@dataclass(frozen=True)
class ScenarioGroup:
    """Scenarios that integrate as one batch: their indices, the closed loop and the runs (:func:`scenario_groups`)."""

    indices: list[int]
    setup: SimSetup
    batch: RunBatch
    label: str
    where: str


def scenario_groups(config: DesignConfig, setup: SimSetup, scenarios: list[Scenario], *,
                    dynamics: DynamicsResult | None = None, drag: DragResult | None = None) -> list[ScenarioGroup]:
    """The batches :func:`simulate_scenarios` integrates, in its order: scenarios grouped by duration, pipe
    radius, inclination and tilt reference, each with its closed loop (:func:`scenario_setup`) and runs."""
    by_key: dict[tuple, list[int]] = {}
    for index, s in enumerate(scenarios):
        by_key.setdefault(_scenario_key(config, s), []).append(index)
        _check_turbulence(s, index, setup.sample_time)
    groups = []
    for key, indices in by_key.items():
        where = f"scenarios ({scenarios[indices[0]].name})"
        group_setup = scenario_setup(config, setup, key, dynamics=dynamics, drag=drag, where=where)
        batch = scenario_batch([scenarios[i] for i in indices], group_setup)
        names = [scenarios[i].name for i in indices]
        label = f"{len(names)} scenario{'s' if len(names) != 1 else ''} ({', '.join(names)})"
        groups.append(ScenarioGroup(indices, group_setup, batch, label, where))
    return groups


def _integrate_groups(groups: list[ScenarioGroup], engine, open_loop: bool, workers: int) -> list:
    """Each group's ``BatchTrace`` (or the ``ValueError`` of its run), with the progress display: one stage per
    group one after another, one stage for all of them side by side (:func:`sim.parallel.integrate_in_stages`)."""
    runs = sum(len(g.indices) for g in groups)
    return integrate_in_stages([(g.setup, g.batch) for g in groups], engine, labels=[g.label for g in groups],
                               label=f"{runs} scenarios in {len(groups)} batches on {workers} processes",
                               workers=workers, open_loop=open_loop)


def simulate_scenarios(config: DesignConfig, setup: SimSetup, scenarios: list[Scenario], *,
                       open_loop: bool = False, dynamics: DynamicsResult | None = None,
                       drag: DragResult | None = None, engine=None) -> tuple[list[ScenarioResult], dict]:
    """Run ``scenarios`` on the closed loop ``setup`` and evaluate each against ``criteria``.

    The runs are batched by duration, pipe radius, inclination and tilt reference (:func:`scenario_setup`); a
    scenario with its own pipe radius or inclination needs ``dynamics`` (and ``drag`` for its drag law).
    ``engine(setup, batch, open_loop=...) -> BatchTrace`` integrates the plant: None is ``simulate_batch`` (the
    Lagrangian model); ``inpipe_design.cosim`` passes its MuJoCo engine.
    """
    engine = simulate_batch if engine is None else engine
    criteria = config.criteria
    driver = motor_driver(config)
    results: list[ScenarioResult | None] = [None] * len(scenarios)
    integrator: dict = {}
    groups = scenario_groups(config, setup, scenarios, dynamics=dynamics, drag=drag)
    # The groups are independent batches: side by side in forked processes where that is safe (sim.parallel;
    # the same traces as one after another). A MuJoCo engine keeps its own process.
    workers = (resolve_workers(config.simulation.workers, len(groups)) if engine is simulate_batch else 1)
    traces = _integrate_groups(groups, engine, open_loop, workers)
    for group, trace in zip(groups, traces, strict=True):
        indices, group_setup, batch, where = group.indices, group.setup, group.batch, group.where
        if isinstance(trace, ValueError):  # a disturbance the run cannot carry (e.g. a bandwidth above Nyquist)
            raise ConfigError(f"{where}.disturbance: {trace}") from None
        integrator = trace.integrator
        v_ref = reference_velocity(trace, batch, group_setup.ramp_acceleration)
        tilt_ref = reference_tilt(trace, group_setup)
        for b, index in enumerate(indices):
            scenario = scenarios[index]
            traction = np.abs(trace.torque[:, b]) / group_setup.mechanics.wheel_radius
            metrics = run_metrics(trace.t, trace.q[:, b, 1], trace.q[:, b, 2], trace.body_rate[:, b],
                                  trace.qd[:, b, 0], scenario.velocity, trace.voltage[:, b], trace.current[:, b],
                                  traction, trace.normal_force[:, b], band=criteria.attitude_band,
                                  velocity_band=criteria.velocity_band,
                                  friction_coefficient=config.pipe.friction_coefficient,
                                  lost_time=float(trace.lost_time[b]), transient_time=criteria.transient_time,
                                  disturbance_start=(scenario.disturbance.start_time
                                                     if scenario.disturbance is not None else None),
                                  phi_reference=tilt_ref[:, b, 0], psi_reference=tilt_ref[:, b, 1])
            margins = scenario_margins(scenario.name, metrics, criteria, open_loop=open_loop,
                                       driver_current_limit=driver["max_continuous_current"], driver_name=driver.name,
                                       driver_peak_current_limit=driver.get("peak_current_repetitive"),
                                       disturbance=disturbance_text(scenario),
                                       disturbance_start=(scenario.disturbance.start_time
                                                          if scenario.disturbance is not None else None))
            results[index] = ScenarioResult(scenario, metrics, margins, _trace_of(trace, b, v_ref, tilt_ref))
    return [r for r in results if r is not None], integrator


def run_simulate(config: DesignConfig, drag: DragResult | None, dynamics: DynamicsResult, lqr: LqrDesign,
                 pid: PidDesign, battery: BatterySizing | None = None, *, scenarios: list[Scenario] | None = None,
                 open_loop: bool = False, with_trace: bool = False, engine=None) -> StepResult:
    """The simulate step: every configured scenario (or ``scenarios``) and its pass/fail margins.

    ``engine``: the plant integrator (:func:`simulate_scenarios`); None, the Lagrangian model.
    """
    scenarios = list(config.scenarios) if scenarios is None else scenarios
    if not scenarios:
        raise ConfigError("no scenarios to simulate: add a 'scenarios' list to the design (see configs/paper.yaml) "
                          "or give --phi0 --psi0 --velocity")
    setup = build_setup(config, drag=drag, dynamics=dynamics, lqr=lqr, pid=pid, battery=battery)
    corners = supply_limits(config, battery)
    results, integrator = simulate_scenarios(config, setup, scenarios, open_loop=open_loop, dynamics=dynamics,
                                             drag=drag, engine=engine)
    entries = []
    for r in results:
        lim = corners[r.scenario.supply]
        entry = {"name": r.scenario.name, "passed": r.passed, "gate": r.scenario.gate,
                 "phi0_deg": math.degrees(r.scenario.phi0),
                 "psi0_deg": math.degrees(r.scenario.psi0), "velocity_m_per_s": r.scenario.velocity,
                 "duration_s": r.scenario.duration, "drag": r.scenario.drag, "supply": r.scenario.supply,
                 "supply_voltage_V": lim.supply_voltage, "supply_voltage_source": lim.supply_source,
                 "voltage_limit_V": lim.output_limit, "source": r.scenario.source,
                 "disturbance": r.scenario.disturbance.to_dict() if r.scenario.disturbance is not None else None,
                 "estimate_error": ({"phi_deg": math.degrees(r.scenario.estimate_error.phi),
                                     "psi_deg": math.degrees(r.scenario.estimate_error.psi)}
                                    if r.scenario.estimate_error is not None else None),
                 "pipe_radius_m": config.pipe.radius if r.scenario.pipe_radius is None else r.scenario.pipe_radius,
                 "inclination_deg": math.degrees(config.pipe.inclination if r.scenario.inclination is None
                                                 else r.scenario.inclination),
                 "reference": r.scenario.reference,
                 "metrics": r.metrics.to_dict(), "margins": [m.to_dict() for m in r.margins]}
        if with_trace:
            entry["trace"] = r.trace
        entries.append(entry)
    supplies = {supply: {"supply_voltage_V": lim.supply_voltage, "supply_voltage_source": lim.supply_source,
                         "driver_drop_offset_V": lim.drop_offset, "voltage_limit_V": lim.output_limit}
                for supply, lim in corners.items()}
    driver = motor_driver(config)
    law = drag_at_radius(config, drag)
    summary = {"open_loop": open_loop, "integrator": integrator, "supplies": supplies,
               "drag_law": law.to_dict() if law is not None else None,
               "driver": {**driver_summary(driver), "peak_current_repetitive_A": driver.get("peak_current_repetitive"),
                          "peak_current_non_repetitive_A": driver.get("peak_current_non_repetitive")},
               "scenarios": entries}
    steps = [CalcStep(f"Motor voltage limit, {supply_label(supply)} supply", "V_max = V_s - V_0",
                      "supply minus the driver's bridge drop offset (R_d i is in the armature resistance)",
                      {"V_s": (lim.supply_voltage, "V"), "V_0": (lim.drop_offset, "V")},
                      ("V_max", lim.output_limit, "V"),
                      note=f"V_s from {lim.supply_source}; scenarios: "
                           f"{', '.join(r.scenario.name for r in results if r.scenario.supply == supply) or 'none'}")
             for supply, lim in corners.items()]
    if law is not None:
        steps.append(law.step())
    if not open_loop:
        worst = max(results, key=lambda r: r.metrics.driver_current_peak_A)
        repetitive = driver.get("peak_current_repetitive")
        peak_text = (f"{repetitive:.3g} A" if repetitive is not None
                     else f"not given, the continuous {driver['max_continuous_current']:.3g} A instead")
        steps.append(CalcStep(
            "Peak driver-channel current of each scenario", "I_pk = max over channels and time of |i|",
            "simulated armature currents (one driver channel per motor)",
            {r.scenario.name: (r.metrics.driver_current_peak_A, "A") for r in results},
            ("I_pk", worst.metrics.driver_current_peak_A, "A"),
            note=f"largest in {worst.scenario.name}; {driver.name} repetitive peak rating {peak_text} per channel "
                 f"(margins sim.<scenario>.driver_current); the RMS against the continuous rating "
                 f"{driver['max_continuous_current']:.3g} A (sim.<scenario>.driver_current_rms)"))
    tables = {f"trace_{r.scenario.name}.csv": pd.DataFrame(r.trace) for r in results}
    from inpipe_design.plots.sim import plot_scenarios

    figures = {
        f"sim_{kind}.png": (lambda path, kind=kind: plot_scenarios(results, kind, config.criteria, path))
        for kind in ("velocity", "phi", "psi", "body_rates", "voltages")
    }
    # A scenario with ``gate: false`` is simulated and reported, but its criteria do not gate the design.
    margins = [m for r in results if r.scenario.gate for m in r.margins]
    return StepResult(name="simulate", summary=summary, margins=margins, steps=steps, tables=tables, figures=figures,
                      payload=SimulationResult(results, integrator, open_loop))
