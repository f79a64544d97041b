"""The simulate step of several design points in stacked closed loops (pipeline.simulate_points, issue 14 item 3)
against the same step run point by point (the scalar path, ``run_step``): an independent path through the same
physics, so the two must agree run by run.

The points differ in mass, spring stiffness, LQR weights and wheel friction; their scenarios differ in duration,
pipe radius, disturbance and supply, so the stacked loops pool runs of several points and several groups. With the
fixed-step RK4 (the default) a run does not depend on its batch, so the metrics agree to rounding.
"""

from __future__ import annotations

import math

import pytest

from inpipe_design.config import load_config
from inpipe_design.pipeline.batch import run_steps_batch
from inpipe_design.pipeline.design import run_step, step_spec, steps_with_needs
from inpipe_design.pipeline.simulate_points import simulate_points

SCENARIOS = ('scenarios=[{name: tilt, drag: none, phi0: "-4 deg", psi0: "-3 deg", velocity: "0.1 m/s", '
             'duration: "1.5 s"}, '
             '{name: kick, drag: none, phi0: "0 deg", psi0: "0 deg", velocity: "0.2 m/s", duration: "1 s", '
             'disturbance: {kind: torque_step, axis: psi, magnitude: "0.2 N*m", start: "0.3 s", duration: "0.1 s"}}, '
             '{name: wide, phi0: "2 deg", psi0: "0 deg", velocity: "0.1 m/s", duration: "1.5 s", '
             'pipe_radius: "8 in", supply: end_of_discharge}]')

POINTS = [
    [],
    ["robot.mass=2.3 kg"],
    ["spring.stiffness=48 kN/m", "pipe.friction_coefficient=0.6"],
    ["control.lqr.Q=[1, 30, 1, 30]"],
]


@pytest.fixture(scope="module")
def configs():
    return [load_config(None, [SCENARIOS, *overrides]) for overrides in POINTS]


@pytest.fixture(scope="module")
def upstream(configs):
    needs = steps_with_needs(step_spec("simulate").needs)
    out = []
    for config in configs:
        done = {}
        for name in needs:
            done[name] = run_step(step_spec(name), config, done)
        out.append(done)
    return out


def _metrics(result):
    return {s.scenario.name: s.metrics.to_dict() for s in result.payload.scenarios}


@pytest.mark.slow
def test_stacked_points_equal_the_scalar_step(configs, upstream):
    stacked = simulate_points(configs, upstream)
    for config, done, result in zip(configs, upstream, stacked, strict=True):
        assert not isinstance(result, BaseException), result
        scalar = run_step(step_spec("simulate"), config, done)
        assert [m.name for m in result.margins] == [m.name for m in scalar.margins]
        assert [m.passed for m in result.margins] == [m.passed for m in scalar.margins]
        got, want = _metrics(result), _metrics(scalar)
        assert got.keys() == want.keys()
        for name in want:
            for key, value in want[name].items():
                if isinstance(value, float | int | list | tuple) and not isinstance(value, bool):
                    assert got[name][key] == pytest.approx(value, rel=1e-9, abs=1e-12, nan_ok=True), (name, key)
                else:
                    assert got[name][key] == value, (name, key)
        # the runs of this point were integrated with the others: the recorded batch says so
        assert result.summary["integrator"]["stacked_batch_size"] > result.summary["integrator"]["batch_size"]


@pytest.mark.slow
def test_the_points_really_differ(configs, upstream):
    # a stacked loop that mixed up the points' designs would give them the same metrics
    stacked = simulate_points(configs, upstream)
    entries = [_metrics(r)["tilt"]["band_entry_time_s"] for r in stacked]
    peaks = [_metrics(r)["tilt"]["driver_current_peak_A"] for r in stacked]
    assert len({round(p, 9) for p in peaks}) == len(configs), peaks
    assert all(math.isfinite(e) for e in entries)


@pytest.mark.slow
def test_run_steps_batch_takes_the_stacked_path_and_keeps_point_errors(configs):
    bad = load_config(None, [SCENARIOS.replace('pipe_radius: "8 in"', 'pipe_radius: "30 in"')])
    points = run_steps_batch([*configs[:2], bad], ["simulate"])
    assert points[0].ok and points[1].ok
    assert points[0].results["simulate"].summary["integrator"]["stacked_batch_size"] >= 2
    # the bad point fails with the scalar step's own message; the others are not affected
    assert not points[2].ok and points[2].failed_step == "simulate"
    assert "pipe_radius" in str(points[2].error)
