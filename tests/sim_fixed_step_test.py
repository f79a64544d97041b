"""The fixed-step RK4 of the closed loop (issue 14 item 3) against the adaptive solver: the step size's justification.

The reference is solve_ivp's RK45 at rtol 1e-9 (the design's adaptive default is rtol 1e-6), on the bundled design
(configs/paper.yaml) with three runs of one batch: exp-1's tilt (-4, -3) deg, exp-4's (-9, -6) deg and a 3 deg
yaw at 0.35 m/s against the flow, 1.5 s each (the recovery transient, where the rates are largest). The sampled
side (sensors, observer, controller, computation delay) is the same code for both integrators; only the plant's
integration between the samples differs.

Expected values are not the code's own output: the error bound is the accuracy the criteria are read to (the
attitude band is 2 deg, the trace is printed to 0.01 deg), and the convergence check asks for the method's
fourth order on the smooth open-loop plant (halving the step divides the error by about 2^4 = 16).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from inpipe_design.config import load_config
from inpipe_design.pipeline.monte_carlo import design_setup
from inpipe_design.sim.closed_loop import RunBatch, resolve_method, simulate_batch, substeps_per_sample


@pytest.fixture(scope="module")
def paper_setup():
    return design_setup(load_config())


def _runs() -> RunBatch:
    return RunBatch.of(np.radians([-4.0, -9.0, 0.0]), np.radians([-3.0, -6.0, 3.0]), [0.1, 0.1, 0.35], 1.5,
                       seeds=[1, 2, 3], drag_enabled=[False, False, True])


def _tilts(setup) -> np.ndarray:
    trace = simulate_batch(setup, _runs())
    assert trace.integrator["runs_lost"] == 0
    return np.degrees(trace.q[:, :, 1:3])


@pytest.fixture(scope="module")
def reference(paper_setup):
    return _tilts(dataclasses.replace(paper_setup, method="RK45", rtol=1e-9, atol=1e-11))


def test_auto_is_the_fixed_step_rk4_for_the_bundled_design(paper_setup):
    # frictionless mechanics (configs/paper.yaml: dynamics.lateral_friction false) and quasi-static electrics
    assert resolve_method(paper_setup) == "RK4"
    # 5 ms sample, 5 ms step: one step per sample
    assert paper_setup.sample_time == pytest.approx(5e-3)
    assert substeps_per_sample(paper_setup) == 1


def test_fastest_mode_is_the_back_emf_damping_by_hand(paper_setup):
    """The stiffest mode of the upright plant is the axial back-EMF damping: per wheel (n k_t)^2 eta / R_a
    reflected to x by 1 / R_w^2, three wheels, against the mass plus the wheels' reflected inertia."""
    trace = simulate_batch(paper_setup, RunBatch.of([0.0], 0.0, 0.0, 0.01, drag_enabled=False))
    mech, motors = paper_setup.mechanics, paper_setup.motors
    p = mech.params
    damping = 3 * (motors.gear_ratio * motors.torque_constant) ** 2 * motors.gear_efficiency / motors.resistance
    mass = p.mass + 3 * p.wheel_inertia_effective / p.wheel_radius**2
    by_hand = damping / p.wheel_radius**2 / mass
    assert trace.integrator["fastest_mode_per_s"] == pytest.approx(by_hand, rel=0.05)
    # one 5 ms step is well inside RK4's stability interval (|lambda| h < 2.785)
    assert trace.integrator["fastest_mode_per_s"] * 5e-3 < 0.5


@pytest.mark.slow
def test_default_step_error_against_the_adaptive_solver(paper_setup, reference):
    fixed = _tilts(dataclasses.replace(paper_setup, method="RK4"))
    adaptive = _tilts(dataclasses.replace(paper_setup, method="RK45"))
    fixed_error = float(np.max(np.abs(fixed - reference)))
    adaptive_error = float(np.max(np.abs(adaptive - reference)))
    # Both are set by the encoders: a pulse edge that moves by a few nanoseconds shifts one speed reading by a
    # timer tick, and the loop carries it on (about 0.01 deg within 1.5 s for either integrator). The fixed step
    # must be within the 0.05 deg the criteria are read to and within 3x the design's adaptive default.
    assert fixed_error < 0.05, fixed_error
    assert fixed_error < 3 * adaptive_error + 1e-4, (fixed_error, adaptive_error)


def test_fourth_order_convergence_on_the_smooth_plant(paper_setup):
    """Open loop (the motors coast: no sampled feedback, no encoder edges) the plant is a smooth ODE: halving the
    step must divide the error by about 2^4 = 16."""
    runs = RunBatch.of(np.radians([1.0]), np.radians([0.5]), 0.0, 0.1, drag_enabled=False)
    reference = simulate_batch(dataclasses.replace(paper_setup, method="RK45", rtol=1e-11, atol=1e-13), runs,
                               open_loop=True).q[:, 0, 1:3]
    errors = []
    for step in (5e-3, 2.5e-3, 1.25e-3):
        q = simulate_batch(dataclasses.replace(paper_setup, method="RK4", fixed_step=step), runs, open_loop=True)
        errors.append(float(np.max(np.abs(q.q[:, 0, 1:3] - reference))))
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(12.0 < r < 20.0 for r in ratios), (errors, ratios)
    # the error of the default step is small against the tilt it integrates (it grows 7x in 0.1 s)
    assert errors[0] < 1e-5 * float(np.max(np.abs(reference)))


def test_a_run_is_the_same_alone_or_in_a_batch(paper_setup):
    # the fixed step is shared, not chosen by the batch's error control: run 2 alone gives the same trace
    setup = dataclasses.replace(paper_setup, method="RK4")
    batch = simulate_batch(setup, _runs())
    alone = simulate_batch(setup, RunBatch.of(np.radians([-9.0]), np.radians([-6.0]), 0.1, 1.5, seeds=2,
                                              drag_enabled=False))
    assert batch.integrator["steps_per_sample"] == alone.integrator["steps_per_sample"]
    np.testing.assert_allclose(batch.q[:, 1], alone.q[:, 0], rtol=0, atol=1e-9)


def test_step_count_rounds_up_and_follows_the_fastest_mode(paper_setup):
    assert substeps_per_sample(dataclasses.replace(paper_setup, fixed_step=2.5e-3)) == 2
    assert substeps_per_sample(dataclasses.replace(paper_setup, fixed_step=2e-3)) == 3
    # a mode of 1000 1/s needs |lambda| h <= 2: h <= 2 ms, three steps per 5 ms sample
    assert substeps_per_sample(paper_setup, fastest_mode=1000.0) == 3
    assert math.isclose(5e-3 / substeps_per_sample(paper_setup, 1000.0) * 1000.0, 5 / 3)
