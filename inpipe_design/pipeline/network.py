"""Network step: which pipes of an EPANET network the design can inspect, the coverage, and a route between two
nodes with its duration, energy and departure windows (docs/network.md).

A pipe is inspectable at its own radius H = D / 2 when H lies in [pipe.radius_min, pipe.radius_max], the chosen
spring's press lets the wheels give the traction against the drag of the pipe's flow (the robot moving against
it at the mission speed; ``calc.network`` on the drag step's and spring step's functions) and the motor operating
point at that traction passes the motor step's margins (``verify.power.motor_margins``, the pack's supply under
that load). The motor's quantities grow with the traction, so the motor check is the largest traction at which
every motor margin passes (:func:`motor_traction_limit`, by bisection on those functions).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from inpipe_design.calc.battery import HOUR, BatterySizing, loaded_supply
from inpipe_design.calc.drag import DEFAULT_DRAG_COEFFICIENT
from inpipe_design.calc.motor import operating_point
from inpipe_design.calc.network import (
    departure_windows,
    pipe_drag,
    press_traction,
    trip_times,
    turn_angles,
    usable_pack_energy,
)
from inpipe_design.calc.spring import SpringCharacterization
from inpipe_design.calc.water import water_density
from inpipe_design.config.schema import DesignConfig
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.drag import DragResult, drag_geometry
from inpipe_design.pipeline.hydraulics import NetworkHydraulics, load_network
from inpipe_design.pipeline.motor import MotorSelection
from inpipe_design.pipeline.result import StepResult
from inpipe_design.pipeline.step_keys import NETWORK_CONFIG_KEYS
from inpipe_design.verify.margins import Margin
from inpipe_design.verify.mission import mission_margins
from inpipe_design.verify.power import motor_margins

__all__ = ["NetworkInspection", "RoutePlan", "MotorLimit", "motor_traction_limit", "inspect_network", "plan_route",
           "run_network", "network_result", "mission_base_dir", "NETWORK_CONFIG_KEYS", "REASONS"]


#: Reason codes of a pipe the robot cannot inspect, in the order they are checked.
REASONS = {
    "diameter_below_range": "diameter below the robot's range (pipe.radius_min)",
    "diameter_above_range": "diameter above the robot's range (pipe.radius_max)",
    "robot_fills_pipe": "the robot's frontal area fills the pipe section",
    "wheels_slip": "the spring's press cannot give the traction against the flow (rolling margin < 1)",
    "motor_limit": "the motor operating point at that traction fails a motor margin",
}

#: Relative tolerance of the diameter range check (inch sizes converted to metres).
_RANGE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class MotorLimit:
    """The largest traction per wheel [N] at which every motor margin passes at the mission speed.

    ``limited_by`` names the margin that fails just above it; ``traction_N`` is -inf when one fails at no traction.
    """

    traction_N: float
    limited_by: str
    robot_speed_m_per_s: float


def _supplies(config: DesignConfig, motor: MotorSelection, battery: BatterySizing | None, point):
    """The supply voltage at nominal and at end of discharge [V] under the load of ``point`` (and their sources)."""
    override = config.motor.supply_voltage
    if override is not None or battery is None:
        volts = float(override) if override is not None else motor.supply_voltage_V
        return (volts, "motor.supply_voltage"), (volts, "motor.supply_voltage")
    pack = battery.pack
    load = {"number_of_motors": config.robot.number_of_wheels, "bridge_input_voltage": point.supply_voltage_required_V,
            "motor_current": point.current_A, "drivers_current": motor.drivers_current_A,
            "electronics_current": config.battery.electronics_current}
    nominal = loaded_supply(pack.nominal_voltage, pack.internal_resistance, **load)
    eod = loaded_supply(pack.cutoff_voltage, pack.internal_resistance, **load)
    return ((nominal.voltage, f"battery: {pack.name}, nominal, under this load"),
            (eod.voltage, f"battery: {pack.name}, end of discharge, under this load"))


def _motor_check(config: DesignConfig, motor: MotorSelection, battery: BatterySizing | None, traction: float,
                 speed: float) -> list[Margin]:
    """The motor step's margins for one wheel traction [N] at the robot speed [m/s]."""
    driver = motor.driver
    point = operating_point(motor.gearmotor, traction_per_wheel=traction, wheel_radius=config.robot.wheel_radius,
                            robot_speed=speed, driver_drop_offset=driver["drop_offset"],
                            driver_drop_resistance=driver["drop_resistance"])
    nominal, eod = _supplies(config, motor, battery, point)
    return motor_margins(point, motor.gearmotor, driver, nominal[0], nominal[1], end_of_discharge=eod)


def motor_traction_limit(config: DesignConfig, motor: MotorSelection, battery: BatterySizing | None,
                         speed: float, *, iterations: int = 60) -> MotorLimit:
    """The largest traction per wheel [N] whose operating point passes every motor margin (bisection)."""
    def failing(traction: float) -> list[str]:
        return [m.name for m in _motor_check(config, motor, battery, traction, speed) if not m.passed]

    at_zero = failing(0.0)
    if at_zero:
        return MotorLimit(-math.inf, at_zero[0], speed)
    low, high = 0.0, max(1.0, float(motor.point.wheel_torque_N_m / config.robot.wheel_radius))
    while not failing(high):
        low, high = high, 2.0 * high
        if high > 1e6:
            return MotorLimit(math.inf, "", speed)
    for _ in range(iterations):
        middle = 0.5 * (low + high)
        if failing(middle):
            high = middle
        else:
            low = middle
    return MotorLimit(low, failing(high)[0], speed)


@dataclass
class NetworkInspection:
    """The verdict on every pipe of a network [SI] (one entry per pipe of ``hydraulics.pipes``).

    ``passes[k, i]``: pipe i is inspectable under the flows of report step k. The verdict (``inspectable``,
    ``reason``, the forces) is at the pipe's peak flow, or at the flows of ``hour`` when one is given.
    """

    hydraulics: NetworkHydraulics
    robot_speed_m_per_s: float
    hour: float | None
    passes: np.ndarray
    traction_N_by_step: np.ndarray
    inspectable: np.ndarray
    verdict_speed_m_per_s: np.ndarray
    drag_N: np.ndarray
    traction_N: np.ndarray
    rolling_margin: np.ndarray
    reason_codes: list[str]
    reasons: list[str]
    motor_limit: MotorLimit
    radius_min_m: float
    radius_max_m: float

    @property
    def verdict_step(self) -> int | None:
        """Report step of the verdict (None: at each pipe's peak)."""
        return None if self.hour is None else self.hydraulics.step_at(self.hour * HOUR)

    def inspectable_hours(self, index: int) -> list[float]:
        """Report hours [h] at which pipe ``index`` is inspectable."""
        return [float(h) for h in self.hydraulics.hours[self.passes[:, index]]]

    def pipes_json(self) -> list[dict]:
        """One record per pipe (SI, unit-suffixed keys)."""
        h = self.hydraulics
        peak = h.peak_speed_m_per_s
        rows = []
        for i, name in enumerate(h.pipes):
            rows.append({
                "pipe": name, "start_node": h.start_nodes[i], "end_node": h.end_nodes[i],
                "diameter_m": float(h.diameter_m[i]), "length_m": float(h.length_m[i]),
                "max_flow_speed_m_per_s": float(peak[i]),
                "inspectable": bool(self.inspectable[i]),
                "reason": self.reasons[i] if not self.inspectable[i] else None,
                "reason_code": self.reason_codes[i] or None,
                "inspectable_hours": self.inspectable_hours(i),
                "verdict_flow_speed_m_per_s": float(self.verdict_speed_m_per_s[i]),
                "drag_force_N": _finite(self.drag_N[i]), "traction_per_wheel_N": _finite(self.traction_N[i]),
                "rolling_margin": _finite(self.rolling_margin[i]),
            })
        return rows

    def coverage(self) -> dict:
        """Inspectable length over the whole network, by diameter class, and the reasons counted."""
        h = self.hydraulics
        lengths, ok = h.length_m, self.inspectable
        total = float(lengths.sum())
        inspectable = float(lengths[ok].sum())
        classes = []
        diameters_mm = np.round(h.diameter_m * 1e3, 1)
        for d in np.unique(diameters_mm):
            sel = diameters_mm == d
            cls_total = float(lengths[sel].sum())
            cls_ok = float(lengths[sel & ok].sum())
            classes.append({"diameter_m": float(d) / 1e3, "pipes": int(sel.sum()),
                            "inspectable_pipes": int((sel & ok).sum()),
                            "total_length_m": cls_total, "inspectable_length_m": cls_ok,
                            "inspectable_length_fraction": cls_ok / cls_total if cls_total > 0 else 0.0})
        reasons = {}
        for code in REASONS:
            sel = np.array([c == code for c in self.reason_codes], dtype=bool) & ~ok
            if sel.any():
                reasons[code] = {"pipes": int(sel.sum()), "length_m": float(lengths[sel].sum()),
                                 "description": REASONS[code]}
        some_hours = (~ok) & self.passes.any(axis=0)
        return {"pipes": len(h.pipes), "inspectable_pipes": int(ok.sum()),
                "inspectable_length_m": inspectable, "total_length_m": total,
                "inspectable_length_fraction": inspectable / total if total > 0 else 0.0,
                "inspectable_some_hours_pipes": int(some_hours.sum()),
                "inspectable_some_hours_length_m": float(lengths[some_hours].sum()),
                "by_diameter": classes, "reasons": reasons}

    def verdict_classes(self) -> list[str]:
        """Per pipe, the figure's class: ``inspectable``, ``some_hours``, ``out_of_range`` or ``blocked``."""
        out = []
        for i in range(len(self.hydraulics.pipes)):
            if self.inspectable[i]:
                out.append("inspectable")
            elif self.reason_codes[i].startswith("diameter"):
                out.append("out_of_range")
            elif self.passes[:, i].any():
                out.append("some_hours")
            else:
                out.append("blocked")
        return out


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def _drag_law(config: DesignConfig, drag: DragResult):
    """drag(radius [m], flow speed [m/s], robot speed [m/s]) -> (F_d [N], blockage [-]) of the design."""
    flow = config.flow
    if flow is None:
        raise ConfigError("flow: section missing; the network step needs flow.temperature and flow.pressure (water "
                          "density) and the drag section")
    rho = float(water_density(flow.temperature, flow.pressure))
    if config.drag is not None and flow.drag_force is None:
        geometry = drag_geometry(config)
        c_d = config.drag.drag_coefficient if config.drag.drag_coefficient is not None else DEFAULT_DRAG_COEFFICIENT

        def law(radius, speed, robot_speed):
            return pipe_drag(radius, speed, robot_speed, density=rho, drag_coefficient=c_d, geometry=geometry,
                             blockage_model=config.drag.blockage)
        return law
    # A CFD drag (flow.drag_force): the quadratic law through the sizing point, as the simulation uses it.
    v_rel = float(drag.relative_speed_m_per_s or 0.0)
    coefficient = float(drag.drag_force_N) / v_rel**2 if v_rel > 0 else 0.0

    def fixed(radius, speed, robot_speed):
        radius = np.asarray(radius, dtype=float)
        v = robot_speed + np.abs(np.asarray(speed, dtype=float))
        return coefficient * v**2 * np.ones_like(radius), np.zeros_like(radius)
    return fixed


def inspect_network(config: DesignConfig, hydraulics: NetworkHydraulics, *, drag: DragResult,
                    spring: SpringCharacterization, battery: BatterySizing | None, motor: MotorSelection,
                    robot_speed: float | None = None, hour: float | None = None) -> NetworkInspection:
    """Judge every pipe at every report step, and the verdict at the peak flow (or at ``hour`` [h])."""
    speed = float(robot_speed if robot_speed is not None else config.flow.robot_speed)
    h = hydraulics
    radius = h.diameter_m / 2.0
    low, high = config.pipe.radius_min, config.pipe.radius_max
    below = radius < low * (1 - _RANGE_TOLERANCE)
    above = radius > high * (1 + _RANGE_TOLERANCE)
    inside = ~(below | above)
    arm = spring.arm
    law = _drag_law(config, drag)
    limit = motor_traction_limit(config, motor, battery, speed)
    common = {"stiffness": spring.stiffness_chosen_N_per_m, "arm": arm, "mass": config.robot.mass,
              "inclination": config.pipe.inclination, "number_of_wheels": config.robot.number_of_wheels,
              "friction_coefficient": config.pipe.friction_coefficient,
              "rolling_resistance_coefficient": drag.rolling_resistance_coefficient}

    def judge(r, flow_speed):
        forces, blockage = law(r, flow_speed, speed)
        traction, margin = press_traction(r, np.nan_to_num(forces, nan=0.0), **common)
        fits = np.broadcast_to(blockage < 1.0, traction.shape)
        ok = fits & (margin >= 1.0) & (traction <= limit.traction_N)
        return forces, traction, margin, fits, ok

    steps, n = h.speed_m_per_s.shape
    passes = np.zeros((steps, n), dtype=bool)
    traction_by_step = np.full((steps, n), np.nan)
    verdict_speed = h.peak_speed_m_per_s if hour is None else h.speed_m_per_s[h.step_at(hour * HOUR)]
    drag_n, traction_n, margin_n = (np.full(n, np.nan) for _ in range(3))
    fits_n, ok_n = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    if inside.any():
        r = radius[inside]
        _, t_all, _, _, ok_all = judge(r, h.speed_m_per_s[:, inside])
        passes[:, inside] = ok_all
        traction_by_step[:, inside] = t_all
        f, t, m, fits, ok = judge(r, verdict_speed[inside])
        drag_n[inside], traction_n[inside], margin_n[inside] = f, t, m
        fits_n[inside], ok_n[inside] = fits, ok
    codes, reasons = [], []
    for i in range(n):
        code, text = "", ""
        d_mm = h.diameter_m[i] * 1e3
        flow_txt = (f"at the peak flow {verdict_speed[i]:.3g} m/s" if hour is None
                    else f"at the flow of hour {hour:g}, {verdict_speed[i]:.3g} m/s")
        if below[i]:
            code, text = "diameter_below_range", (f"diameter {d_mm:.1f} mm below the robot's range "
                                                  f"{2e3 * low:.1f}..{2e3 * high:.1f} mm (pipe.radius_min)")
        elif above[i]:
            code, text = "diameter_above_range", (f"diameter {d_mm:.1f} mm above the robot's range "
                                                  f"{2e3 * low:.1f}..{2e3 * high:.1f} mm (pipe.radius_max)")
        elif not fits_n[i]:
            code, text = "robot_fills_pipe", f"the robot's frontal area fills the {d_mm:.1f} mm pipe section"
        elif not margin_n[i] >= 1.0:
            code, text = "wheels_slip", (f"wheels slip {flow_txt}: rolling margin {margin_n[i]:.3g} < 1 for the "
                                         f"traction {traction_n[i]:.3g} N per wheel against the drag {drag_n[i]:.3g} N")
        elif not traction_n[i] <= limit.traction_N:
            code, text = "motor_limit", (f"motor {flow_txt}: {limit.limited_by} fails at the traction "
                                         f"{traction_n[i]:.3g} N per wheel (limit {limit.traction_N:.3g} N at "
                                         f"{speed:.3g} m/s)")
        codes.append(code)
        reasons.append(text)
    return NetworkInspection(h, speed, hour, passes, traction_by_step, ok_n, np.asarray(verdict_speed, dtype=float),
                             drag_n, traction_n, margin_n, codes, reasons, limit, low, high)


@dataclass
class RoutePlan:
    """The shortest route over the inspectable pipes [SI], or why there is none.

    ``found`` is False when no chain of inspectable pipes joins the nodes; then ``blocking`` names the pipes of the
    shortest route over every pipe that the robot cannot inspect.
    """

    start: str
    end: str
    found: bool
    pipes: list[str] = field(default_factory=list)
    nodes: list[str] = field(default_factory=list)
    length_m: float = math.nan
    duration_s: float = math.nan
    departure_windows_h: list[float] = field(default_factory=list)
    departure_h: float | None = None
    departure_ok: bool = True
    energy: dict = field(default_factory=dict)
    turns: list[dict] = field(default_factory=list)
    legs: list[dict] = field(default_factory=list)
    blocking: list[dict] = field(default_factory=list)
    message: str = ""

    def to_dict(self) -> dict:
        """The route as JSON-able data (SI, unit-suffixed keys; ``duration_h``, ``energy_Wh`` and hours)."""
        return {"from": self.start, "to": self.end, "found": self.found, "pipes": list(self.pipes),
                "nodes": list(self.nodes), "length_m": _finite(self.length_m),
                "duration_s": _finite(self.duration_s),
                "duration_h": _finite(self.duration_s / HOUR) if np.isfinite(self.duration_s) else None,
                "energy_Wh": self.energy.get("energy_Wh"), "energy": dict(self.energy),
                "departure_windows": list(self.departure_windows_h), "departure_h": self.departure_h,
                "departure_ok": self.departure_ok, "turns": list(self.turns), "legs": list(self.legs),
                "blocking_pipes": [b["pipe"] for b in self.blocking], "blocking": list(self.blocking),
                "message": self.message}


def _simple_graph(hydraulics: NetworkHydraulics, allowed: set[str]):
    """An undirected networkx graph of the ``allowed`` pipes of WNTR's graph, weighted by length [m]."""
    import networkx as nx

    lengths = dict(zip(hydraulics.pipes, hydraulics.length_m, strict=True))
    graph = nx.Graph()
    graph.add_nodes_from(hydraulics.graph.nodes)
    for u, v, key in hydraulics.graph.edges(keys=True):
        if key not in allowed:
            continue
        length = float(lengths[key])
        if not graph.has_edge(u, v) or graph[u][v]["length"] > length:
            graph.add_edge(u, v, length=length, pipe=key)
    return graph


def _check_node(hydraulics: NetworkHydraulics, node: str, key: str) -> None:
    if node not in hydraulics.graph:
        raise ConfigError(f"{key} = {node!r}: not a node of network {hydraulics.name!r}")


def plan_route(config: DesignConfig, inspection: NetworkInspection, start: str, end: str, *,
               motor: MotorSelection, battery: BatterySizing | None, keys: tuple[str, str] = ("--from", "--to"),
               ) -> RoutePlan:
    """The shortest chain of inspectable pipes from ``start`` to ``end`` by length (networkx), with its trip."""
    import networkx as nx

    h = inspection.hydraulics
    _check_node(h, start, keys[0])
    _check_node(h, end, keys[1])
    inspectable = {p for p, ok in zip(h.pipes, inspection.inspectable, strict=True) if ok}
    graph = _simple_graph(h, inspectable)
    try:
        nodes = nx.shortest_path(graph, start, end, weight="length")
    except nx.NetworkXNoPath:
        return _no_route(inspection, start, end)
    index = {p: i for i, p in enumerate(h.pipes)}
    pipes = [graph[a][b]["pipe"] for a, b in zip(nodes[:-1], nodes[1:], strict=True)]
    cols = [index[p] for p in pipes]
    lengths = h.length_m[cols]
    speed = inspection.robot_speed_m_per_s
    enter, leave = trip_times(lengths, speed)
    plan = RoutePlan(start, end, True, pipes, list(nodes), float(lengths.sum()),
                     float(leave[-1]) if len(leave) else 0.0)
    steps = h.speed_m_per_s.shape[0]
    windows = departure_windows(inspection.passes[:, cols], enter, leave, h.report_step_s, h.period_steps) \
        if cols else np.ones(steps, dtype=bool)
    plan.departure_windows_h = [float(x) for x in h.hours[windows]]
    # The traction in each pipe while the robot is in it: from the departure's steps, else the pipe's peak.
    departure_step = inspection.verdict_step
    traction = np.zeros(len(cols))
    for j, col in enumerate(cols):
        if departure_step is None:
            traction[j] = np.nanmax(inspection.traction_N_by_step[:, col])
        else:
            offsets = range(int(enter[j] // h.report_step_s), int(leave[j] // h.report_step_s) + 1)
            rows = [min(h.step_at((departure_step + o) * h.report_step_s), steps - 1) for o in offsets]
            traction[j] = np.nanmax(inspection.traction_N_by_step[rows, col])
    if departure_step is not None:
        plan.departure_h = inspection.hour
        plan.departure_ok = bool(windows[departure_step])
        if not plan.departure_ok:
            failing = sorted({pipes[j] for j in range(len(cols)) if not inspection.passes[:, cols[j]].all()})
            plan.message = (f"leaving at hour {inspection.hour:g}, the trip meets flows too fast in pipe(s) "
                            f"{', '.join(failing[:10])}")
    plan.energy, legs = _trip_energy(config, motor, battery, traction, leave - enter, speed)
    angles = turn_angles([h.coordinates.get(n, (0.0, 0.0)) for n in nodes])
    plan.turns = [{"node": node, "turn_angle_deg": _finite(math.degrees(a)) if np.isfinite(a) else None}
                  for node, a in zip(nodes[1:-1], angles, strict=True)]
    plan.legs = [{"pipe": p, "length_m": float(lengths[j]), "enter_s": float(enter[j]), "leave_s": float(leave[j]),
                  "traction_per_wheel_N": float(traction[j]), **legs[j]} for j, p in enumerate(pipes)]
    return plan


def _no_route(inspection: NetworkInspection, start: str, end: str) -> RoutePlan:
    import networkx as nx

    h = inspection.hydraulics
    every = _simple_graph(h, set(h.pipes))
    plan = RoutePlan(start, end, False)
    try:
        nodes = nx.shortest_path(every, start, end, weight="length")
    except nx.NetworkXNoPath:
        plan.message = f"no chain of pipes joins {start} and {end} in network {h.name!r}"
        return plan
    index = {p: i for i, p in enumerate(h.pipes)}
    for a, b in zip(nodes[:-1], nodes[1:], strict=True):
        pipe = every[a][b]["pipe"]
        i = index[pipe]
        if not inspection.inspectable[i]:
            plan.blocking.append({"pipe": pipe, "reason": inspection.reasons[i]})
    names = ", ".join(b["pipe"] for b in plan.blocking[:10]) + (" ..." if len(plan.blocking) > 10 else "")
    plan.message = (f"no inspectable route from {start} to {end}; the shortest route over every pipe is blocked by "
                    f"{len(plan.blocking)} pipe(s): {names}")
    if inspection.hour is None:
        sometimes = _simple_graph(h, {p for i, p in enumerate(h.pipes) if inspection.passes[:, i].any()})
        if nx.has_path(sometimes, start, end):
            plan.message += ("; a route exists through pipes inspectable at some hours only (inspectable_hours): "
                             "--hour H judges a departure at hour H")
    return plan


def _trip_energy(config: DesignConfig, motor: MotorSelection, battery: BatterySizing | None, traction: np.ndarray,
                 travel_s: np.ndarray, speed: float) -> tuple[dict, list[dict]]:
    """Energy of the trip [W*h]: n motors' electric power v_m i at each pipe's traction times its travel time, the
    bridges' drop n V_drop i, and the constant loads (drivers, electronics) at the pack's nominal voltage."""
    n = config.robot.number_of_wheels
    driver = motor.driver
    legs, motors_j, bridges_j = [], 0.0, 0.0
    for f, t in zip(traction, travel_s, strict=True):
        point = operating_point(motor.gearmotor, traction_per_wheel=float(f), wheel_radius=config.robot.wheel_radius,
                                robot_speed=speed, driver_drop_offset=driver["drop_offset"],
                                driver_drop_resistance=driver["drop_resistance"])
        motors_j += n * point.electrical_power_W * t
        bridges_j += n * point.driver_drop_V * point.current_A * t
        legs.append({"motor_electrical_power_W": point.electrical_power_W, "motor_current_A": point.current_A})
    duration = float(np.sum(travel_s))
    electronics = config.battery.electronics_current if config.battery is not None else 0.0
    volts = battery.pack.nominal_voltage if battery is not None else motor.supply_voltage_V
    constant_j = (motor.drivers_current_A + electronics) * volts * duration
    energy = {"motors_Wh": float(motors_j / HOUR), "driver_bridges_Wh": float(bridges_j / HOUR),
              "electronics_and_drivers_Wh": float(constant_j / HOUR),
              "energy_Wh": float((motors_j + bridges_j + constant_j) / HOUR)}
    if battery is not None:
        temperature = config.battery.temperature if config.battery.temperature is not None else config.flow.temperature
        usable = usable_pack_energy(battery.pack, temperature, config.battery.depth_of_discharge)
        energy.update({"pack": battery.pack.name, "usable_energy_Wh": float(usable),
                       "energy_fraction": float(energy["energy_Wh"] / usable) if usable > 0 else math.inf})
    return energy, legs


def mission_base_dir(config: DesignConfig) -> Path | None:
    """The design file's folder (a relative ``mission.network`` is looked up there first)."""
    origin = Path(config.origin)
    return origin.parent if origin.is_file() else None


def run_network(config: DesignConfig, drag: DragResult, spring: SpringCharacterization, battery: BatterySizing,
                motor: MotorSelection) -> StepResult:
    """The mission of the design file: coverage of its network and the route, gated (``mission.*`` margins)."""
    mission = config.mission
    if mission is None:
        raise ConfigError("mission: section missing; give mission.network, mission.from and mission.to")
    hydraulics = load_network(mission.network, key="mission.network", base_dir=mission_base_dir(config))
    speed = mission.speed if mission.speed is not None else config.flow.robot_speed
    hour = mission.departure / HOUR
    inspection = inspect_network(config, hydraulics, drag=drag, spring=spring, battery=battery, motor=motor,
                                 robot_speed=speed, hour=hour)
    route = plan_route(config, inspection, mission.from_node, mission.to, motor=motor, battery=battery,
                       keys=("mission.from", "mission.to"))
    return network_result(config, inspection, route, battery, mission_gates=True)


def network_result(config: DesignConfig, inspection: NetworkInspection, route: RoutePlan | None,
                   battery: BatterySizing | None, *, mission_gates: bool = False) -> StepResult:
    """The step result of an inspection (and a route): summary, margins, pipe table and coverage figure.

    With a route its margins are ``mission.route_exists`` and ``mission.energy``; ``mission_gates`` (the design's
    mission) adds ``mission.duration`` and, with ``mission.min_coverage``, ``mission.coverage``.
    """
    import pandas as pd

    pipes = inspection.pipes_json()
    coverage = inspection.coverage()
    margins = mission_margins(config, coverage, route, battery if mission_gates else None,
                              with_coverage=mission_gates) if route is not None else []
    h = inspection.hydraulics
    summary = {
        "network": h.name, "network_source": h.source, "robot_speed_m_per_s": inspection.robot_speed_m_per_s,
        "verdict_hour_h": inspection.hour, "simulated_duration_h": float(h.period_steps * h.report_step_s / HOUR)
        if h.period_steps > 1 else 0.0, "report_step_s": h.report_step_s,
        "pipe_radius_min_m": inspection.radius_min_m, "pipe_radius_max_m": inspection.radius_max_m,
        "motor_traction_limit_N": _finite(inspection.motor_limit.traction_N),
        "motor_traction_limited_by": inspection.motor_limit.limited_by,
        "coverage": coverage, "pipes": pipes, "route": route.to_dict() if route is not None else None,
    }
    table = pd.DataFrame([{k: v for k, v in row.items() if k != "inspectable_hours"}
                          | {"inspectable_hour_count": len(row["inspectable_hours"])} for row in pipes])
    classes = inspection.verdict_classes()
    route_nodes = route.nodes if route is not None and route.found else []
    title = (f"{h.name}: {coverage['inspectable_length_fraction'] * 100:.1f} % of "
             f"{coverage['total_length_m'] / 1e3:.1f} km inspectable at {inspection.robot_speed_m_per_s:.3g} m/s"
             + (" (peak flows)" if inspection.hour is None else f" (flows of hour {inspection.hour:g})"))

    def figure(path):
        from inpipe_design.plots.network import plot_network_coverage

        return plot_network_coverage(h.coordinates, h.start_nodes, h.end_nodes, h.diameter_m, classes, route_nodes,
                                     title, path)

    return StepResult(name="network", summary=summary, margins=margins, tables={"network_pipes.csv": table},
                      figures={"network_coverage.png": figure}, payload=inspection)
