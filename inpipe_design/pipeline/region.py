"""Region step: a grid of initial tilts (phi0, psi0) through the batched closed loop, each point classified.

The closed loop is the simulate step's (:func:`pipeline.simulate.build_setup`): the same sensors, observer,
computation delay, controller, drag law and supply corners as the scenarios. One batch per velocity (``region.chunk``
runs at most per vectorized batch). Each run is judged by the scenario criteria (``verify.simulate``) and classified
(``verify.region``); the gate is ``region.min_unrecovered_tilt`` >= ``criteria.min_recoverable_tilt``, the tilt a
norm sqrt(phi0^2 + psi0^2) over the grid and every velocity.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import pandas as pd

from inpipe_design.calc.battery import BatterySizing
from inpipe_design.calc.steps import CalcStep
from inpipe_design.config.schema import DesignConfig
from inpipe_design.control.lqr import LqrDesign
from inpipe_design.control.pid import PidDesign
from inpipe_design.pipeline.drag import DragResult
from inpipe_design.pipeline.dynamics import DynamicsResult
from inpipe_design.pipeline.motor import motor_driver
from inpipe_design.pipeline.result import StepResult
from inpipe_design.pipeline.simulate import build_setup
from inpipe_design.pipeline.step_keys import REGION_CONFIG_KEYS
from inpipe_design.sim.batch import batch_metrics
from inpipe_design.sim.closed_loop import RunBatch, SimSetup, simulate_batch
from inpipe_design.sim.metrics import RunMetrics
from inpipe_design.sim.parallel import integrate_in_stages, resolve_workers
from inpipe_design.verify.region import (
    RECOVERED,
    REGION_CLASSES,
    PointClass,
    classify_point,
    min_unrecovered_tilt,
    region_margin,
    run_events,
    tilt_norm,
)
from inpipe_design.verify.simulate import scenario_margins

__all__ = ["REGION_CONFIG_KEYS", "RegionPoint", "RegionMap", "RegionResult", "region_grid", "experiment_tilts",
           "map_velocity", "map_velocities", "run_region"]

_EXPERIMENT = re.compile(r"exp-\d+")


@dataclass
class RegionPoint:
    phi0: float
    psi0: float
    point_class: PointClass
    metrics: RunMetrics
    events: dict


@dataclass
class RegionMap:
    """The classified grid at one velocity [SI]."""

    velocity: float
    points: list[RegionPoint]

    @property
    def phi0(self) -> np.ndarray:
        return np.array([p.phi0 for p in self.points])

    @property
    def psi0(self) -> np.ndarray:
        return np.array([p.psi0 for p in self.points])

    @property
    def classes(self) -> list[str]:
        return [p.point_class.name for p in self.points]

    @property
    def min_unrecovered_tilt(self) -> float:
        """Smallest |(phi0, psi0)| not recovered [rad]; inf when every point is."""
        return min_unrecovered_tilt(self.phi0, self.psi0, self.classes)

    @property
    def recovered_fraction(self) -> float:
        return sum(c == RECOVERED for c in self.classes) / len(self.points)

    def nearest_unrecovered(self) -> RegionPoint | None:
        bad = [p for p in self.points if p.point_class.name != RECOVERED]
        return min(bad, key=lambda p: float(tilt_norm(p.phi0, p.psi0))) if bad else None


@dataclass
class RegionResult:
    """The region step's payload: one map per velocity, the combined gate value [rad] and recovered fraction."""

    maps: list[RegionMap]
    min_unrecovered_tilt: float
    recovered_fraction: float
    integrator: dict


def region_grid(region) -> tuple[np.ndarray, np.ndarray]:
    """(phi0, psi0) [rad] of every grid point, phi0 the slow index: +/- the ranges in ``region.step`` increments."""
    def axis(half_range: float) -> np.ndarray:
        n = math.floor(half_range / region.step + 1e-9)
        return region.step * np.arange(-n, n + 1)

    phi, psi = np.meshgrid(axis(region.phi_range), axis(region.psi_range), indexing="ij")
    return phi.ravel(), psi.ravel()


def experiment_tilts(config: DesignConfig) -> list[tuple[str, float, float]]:
    """(name, phi0, psi0) [rad] of the configured scenarios named ``exp-<n>`` (the paper's experiments)."""
    return [(s.name, s.phi0, s.psi0) for s in config.scenarios if _EXPERIMENT.fullmatch(s.name)]


def _voltage_limit(setup: SimSetup, supply: str) -> float:
    return (setup.voltage_limits or {}).get(supply, setup.voltage_limit)


#: Simulated time of the screening pass [s]: a run that leaves the model within it is final there (nothing after
#: the loss is physics, and a run's first samples do not depend on its duration), the others run the full duration
#: in a second batch. It only saves time: every run that survives the screen is simulated again to the end.
SCREEN_TIME = 0.5


def _simulate_jobs(config: DesignConfig, setup: SimSetup,
                   jobs: list[tuple[float, np.ndarray, np.ndarray, float, str]]) -> list[list[tuple]]:
    """Per job (velocity [m/s], phi0, psi0 [rad], duration [s], what) the (metrics, events, left the model,
    integrator) of each point, ``region.chunk`` runs per batch.

    The batches are independent: side by side in forked processes where that is safe and ``simulation.workers``
    allows it (``sim.parallel``: each batch integrated as in the serial loop from upright, so the same numbers,
    tests/region_test.py), otherwise one after another.
    """
    region, criteria = config.region, config.criteria
    limit = _voltage_limit(setup, region.supply)
    items: list[tuple[int, RunBatch, str]] = []
    for j, (velocity, phi0, psi0, duration, what) in enumerate(jobs):
        for start in range(0, len(phi0), region.chunk):
            part = slice(start, min(len(phi0), start + region.chunk))
            batch = RunBatch.of(phi0[part], psi0[part], velocity, duration, 0.0, region.seed, region.drag == "flow",
                                voltage_limit=limit)
            items.append((j, batch, f"region map at {velocity:.3g} m/s, {what}, points {start + 1}-{part.stop} of "
                                    f"{len(phi0)}"))
    workers = resolve_workers(config.simulation.workers, len(items))
    label = (f"region map, {', '.join(sorted({what for *_, what in jobs}))}: {len(items)} batches on {workers} "
             "processes (progress in run-seconds)")
    traces = integrate_in_stages([(setup, batch) for _, batch, _ in items], simulate_batch,
                                 labels=[text for *_, text in items], label=label, workers=workers,
                                 costs=[float(batch.duration) * batch.size for _, batch, _ in items])
    for trace in traces:
        if isinstance(trace, BaseException):
            raise trace
    out: list[list[tuple]] = [[] for _ in jobs]
    for (j, batch, _), trace in zip(items, traces, strict=True):
        metrics = batch_metrics(setup, batch, trace, band=criteria.attitude_band, velocity_band=criteria.velocity_band,
                                friction_coefficient=config.pipe.friction_coefficient,
                                transient_time=criteria.transient_time)
        for b, m in enumerate(metrics):
            events = run_events(trace.t, trace.normal_force[:, b], trace.voltage[:, b], limit, trace.q[:, b, 1],
                                trace.q[:, b, 2], float(trace.lost_time[b]))
            out[j].append((m, events, bool(math.isfinite(trace.lost_time[b])), trace.integrator))
    return out


def map_velocities(config: DesignConfig, setup: SimSetup, velocities, phi0: np.ndarray, psi0: np.ndarray, *,
                   screen: bool = True) -> list[tuple[list[RegionPoint], dict]]:
    """Simulate and classify the grid points (phi0, psi0) [rad] at each of ``velocities`` [m/s].

    With ``screen`` every point first runs :data:`SCREEN_TIME`; those that left the model are classified from that
    run, the others are simulated for ``region.duration`` (``screen=False``: every point runs the full duration).
    Each pass runs the batches of every velocity together (side by side where allowed, :func:`_simulate_jobs`).
    Returns per velocity its points and the integrator's description.
    """
    region, criteria = config.region, config.criteria
    driver = motor_driver(config)
    velocities = [float(v) for v in velocities]
    n = len(phi0)
    runs: list[list[tuple | None]] = [[None] * n for _ in velocities]
    todo = [np.arange(n) for _ in velocities]
    if screen and SCREEN_TIME < region.duration:
        first = _simulate_jobs(config, setup, [(v, phi0, psi0, SCREEN_TIME, "screen") for v in velocities])
        for k, screened in enumerate(first):
            for i, run in enumerate(screened):
                if run[2]:
                    runs[k][i] = run
            todo[k] = np.array([i for i in range(n) if runs[k][i] is None], int)
    pending = [k for k in range(len(velocities)) if todo[k].size]
    full = _simulate_jobs(config, setup, [(velocities[k], phi0[todo[k]], psi0[todo[k]], region.duration, "full runs")
                                          for k in pending])
    for k, finished in zip(pending, full, strict=True):
        for i, run in zip(todo[k], finished, strict=True):
            runs[k][i] = run
    maps = []
    for k in range(len(velocities)):
        points: list[RegionPoint] = []
        for i, (m, events, _, _) in enumerate(runs[k]):
            margins = scenario_margins("region", m, criteria, driver_current_limit=driver["max_continuous_current"],
                                       driver_name=driver.name,
                                       driver_peak_current_limit=driver.get("peak_current_repetitive"))
            cls = classify_point(events, m.band_entry_time_s, m.left_model_at_s, m.max_slip_ratio,
                                 criteria.max_slip_ratio, margins, duration=region.duration,
                                 band_deg=math.degrees(criteria.attitude_band))
            points.append(RegionPoint(float(phi0[i]), float(psi0[i]), cls, m, events))
        maps.append((points, runs[k][-1][3] if runs[k] else {}))
    return maps


def map_velocity(config: DesignConfig, setup: SimSetup, velocity: float, phi0: np.ndarray,
                 psi0: np.ndarray, *, screen: bool = True) -> tuple[list[RegionPoint], dict]:
    """:func:`map_velocities` at one velocity [m/s]: its points and the integrator's description."""
    return map_velocities(config, setup, [velocity], phi0, psi0, screen=screen)[0]


def _table(maps: list[RegionMap]) -> pd.DataFrame:
    rows = []
    for rmap in maps:
        for p in rmap.points:
            m = p.metrics
            rows.append({"velocity_m_per_s": rmap.velocity, "phi0_deg": math.degrees(p.phi0),
                         "psi0_deg": math.degrees(p.psi0), "tilt_deg": math.degrees(float(tilt_norm(p.phi0, p.psi0))),
                         "class": p.point_class.name, "reason": p.point_class.reason,
                         "band_entry_time_s": m.band_entry_time_s, "max_slip_ratio": m.max_slip_ratio,
                         "min_normal_force_N": m.min_normal_force_N, "lift_off_time_s": p.events["lift_off_time_s"],
                         "left_model_at_s": m.left_model_at_s, "voltage_saturated": p.events["saturated"],
                         "peak_voltage_V": m.peak_voltage_V, "driver_current_peak_A": m.driver_current_peak_A,
                         "body_rate_envelope_deg_per_s": m.body_rate_envelope_deg_per_s,
                         "velocity_settling_time_s": m.velocity_settling_time_s})
    return pd.DataFrame(rows)


def _point_dict(p: RegionPoint | None) -> dict | None:
    if p is None:
        return None
    return {"phi0_deg": math.degrees(p.phi0), "psi0_deg": math.degrees(p.psi0),
            "tilt_deg": math.degrees(float(tilt_norm(p.phi0, p.psi0))), "class": p.point_class.name,
            "reason": p.point_class.reason, "max_slip_ratio": p.metrics.max_slip_ratio,
            "min_normal_force_N": p.metrics.min_normal_force_N}


def _finite_deg(value: float) -> float | None:
    return math.degrees(value) if math.isfinite(value) else None


def run_region(config: DesignConfig, drag: DragResult | None, dynamics: DynamicsResult, lqr: LqrDesign,
               pid: PidDesign, battery: BatterySizing | None = None) -> StepResult:
    """The region step: the map at every ``region.velocities``, the gate and its figures, table and sheet."""
    region, criteria = config.region, config.criteria
    setup = build_setup(config, drag=drag, dynamics=dynamics, lqr=lqr, pid=pid, battery=battery)
    phi0, psi0 = region_grid(region)
    mapped = map_velocities(config, setup, region.velocities, phi0, psi0)
    maps = [RegionMap(float(velocity), points) for velocity, (points, _) in zip(region.velocities, mapped, strict=True)]
    integrator: dict = mapped[-1][1] if mapped else {}
    worst = min(maps, key=lambda rm: rm.min_unrecovered_tilt)
    smallest = worst.min_unrecovered_tilt
    fraction = sum(rm.recovered_fraction * len(rm.points) for rm in maps) / sum(len(rm.points) for rm in maps)
    nearest = worst.nearest_unrecovered()
    cause = "" if nearest is None else (
        f"({math.degrees(nearest.phi0):.3g}, {math.degrees(nearest.psi0):.3g}) deg at {worst.velocity:.3g} m/s: "
        f"{nearest.point_class.name.replace('_', ' ')}, {nearest.point_class.reason}")
    bound = min(region.phi_range, region.psi_range)
    margin = region_margin(math.degrees(smallest) if math.isfinite(smallest) else math.inf, math.degrees(bound),
                           math.degrees(criteria.min_recoverable_tilt), cause)
    marks = experiment_tilts(config)
    summary = {
        "min_unrecovered_tilt_deg": _finite_deg(smallest),
        "recovered_fraction": fraction,
        "tilt_norm": "sqrt(phi0^2 + psi0^2) of the initial pitch and yaw",
        "classes": list(REGION_CLASSES),
        "grid": {"phi_range_deg": math.degrees(region.phi_range), "psi_range_deg": math.degrees(region.psi_range),
                 "step_deg": math.degrees(region.step), "points_per_velocity": len(phi0),
                 "duration_s": region.duration, "drag": region.drag, "supply": region.supply,
                 "voltage_limit_V": _voltage_limit(setup, region.supply), "seed": region.seed},
        "velocities": [{"velocity_m_per_s": rm.velocity,
                        "min_unrecovered_tilt_deg": _finite_deg(rm.min_unrecovered_tilt),
                        "recovered_fraction": rm.recovered_fraction,
                        "counts": {c: rm.classes.count(c) for c in REGION_CLASSES},
                        "nearest_unrecovered": _point_dict(rm.nearest_unrecovered())} for rm in maps],
        "experiments": [{"name": name, "phi0_deg": math.degrees(a), "psi0_deg": math.degrees(b),
                         "tilt_deg": math.degrees(float(tilt_norm(a, b)))} for name, a, b in marks],
        "integrator": integrator,
    }
    steps = [CalcStep("Smallest unrecovered initial tilt",
                      "min over the grid points not recovered of sqrt(phi0^2 + psi0^2)",
                      "issue 18: region of attraction on the nonlinear closed loop (paper section V.A.2 experiments)",
                      {f"{rm.velocity:.3g} m/s": (rm.min_unrecovered_tilt if math.isfinite(rm.min_unrecovered_tilt)
                                                  else bound, "rad") for rm in maps},
                      ("|(phi0, psi0)|_min", smallest if math.isfinite(smallest) else bound, "rad"),
                      note=(cause or "every grid point recovered") + f"; grid {len(phi0)} points per velocity, step "
                           f"{math.degrees(region.step):.3g} deg, recovered fraction {fraction:.3f}")]
    from inpipe_design.plots.region import plot_region_map

    def figure(rmap: RegionMap):
        return lambda path: plot_region_map(
            np.degrees(rmap.phi0), np.degrees(rmap.psi0), rmap.classes, velocity=rmap.velocity,
            marks=[(n, math.degrees(a), math.degrees(b)) for n, a, b in marks],
            limit_deg=math.degrees(criteria.min_recoverable_tilt),
            min_unrecovered_deg=math.degrees(rmap.min_unrecovered_tilt), path=path)

    figures = {f"region_{rm.velocity:.3g}_m_per_s.png".replace("0.", "0p"): figure(rm) for rm in maps}
    return StepResult(name="region", summary=summary, margins=[margin], steps=steps,
                      tables={"region_grid.csv": _table(maps)}, figures=figures,
                      payload=RegionResult(maps, smallest, fraction, integrator))
