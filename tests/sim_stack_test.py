"""sim.stack: runs of different design points in one vectorized closed loop.

Three really different designs of configs/paper.yaml (the paper's; a heavier robot on stiffer springs; a smaller
pipe with smaller wheels and a softer LQR weight). The stacked mechanics must give each run its own design's
right-hand side, and the stacked closed loop each run its own design's trace (the independent reference: each
design simulated alone, by the unstacked code).
"""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from inpipe_design.config import load_config
from inpipe_design.control.combined import CombinedController
from inpipe_design.pipeline.monte_carlo import design_setup
from inpipe_design.sim.closed_loop import RunBatch, simulate_batch
from inpipe_design.sim.mechanics import mechanics_from_parameters
from inpipe_design.sim.stack import stack_setups

# Issue 18 made the bundled spring 60 kN/m with s0 = 115 mm: the heavier robot's springs are now 70 kN/m (stiffer than
# the bundled), and the 22 mm wheels keep the paper's s0 = sqrt(a^2 + t^2) = 109.1 mm (with 115 mm the spring would
# be slack in the 11 in pipe: beta = asin((H - r_O - R_w) / l) = 81.0 deg, s = 114.3 mm).
DESIGNS = ([], ["robot.mass=2.6 kg", "spring.stiffness=70 kN/m"],
           ["pipe.radius=6 in", "robot.wheel_radius=22 mm", "control.lqr.Q=[200.0, 1.0, 200.0, 1.0]",
            "spring.free_length=109.11 mm"])
COUNTS = [2, 1, 2]


@pytest.fixture(scope="module")
def setups():
    return [design_setup(load_config("configs/paper.yaml", overrides)) for overrides in DESIGNS]


def _owner(counts):
    return np.repeat(np.arange(len(counts)), counts)


def _states(n, seed=1):
    rng = np.random.default_rng(seed)
    q = np.column_stack([rng.normal(size=n) * 0.1, rng.normal(size=n) * 0.05, rng.normal(size=n) * 0.05])
    return q, rng.normal(size=(n, 3)) * 0.2, rng.normal(size=(n, 3)) * 0.3, rng.normal(size=n)


def _relative(a, b):
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


def test_the_designs_differ(setups):
    p = [s.mechanics.params for s in setups]
    assert p[1].mass != p[0].mass and p[1].stiffness != p[0].stiffness
    assert p[2].pipe_radius != p[0].pipe_radius and p[2].wheel_radius != p[0].wheel_radius
    assert not np.allclose(setups[2].K, setups[0].K, rtol=1e-3)


@pytest.mark.parametrize("friction", [False, True])
def test_stacked_mechanics_give_each_run_its_own_design(setups, friction):
    if friction:  # the lateral wall friction on, with a different coefficient per design (one without)
        setups = [dataclasses.replace(s, mechanics=mechanics_from_parameters(
            s.mechanics.params.with_(lateral_friction_coefficient=mu)))
            for s, mu in zip(setups, (0.4, 0.0, 0.7), strict=True)]
    stacked = stack_setups(setups, COUNTS).mechanics
    assert np.shape(stacked.wheel_radius) == (sum(COUNTS),)
    q, qd, tau, force = _states(sum(COUNTS))
    owner = _owner(COUNTS)
    offset = np.zeros((sum(COUNTS), 3))
    offset[:, 0] = 0.002  # a joint bump under wheel 1 of every run: the bumped contact uses each run's radii
    for bump in (None, offset):
        stacked.wall_offset = bump
        acc = stacked.accelerations(q, qd, tau, force)
        rates = stacked.wheel_rates(q, qd, force)
        normal = stacked.normal_forces(q, np.abs(tau) / 0.025)
        slip, lateral = stacked.lateral_friction(q, qd, tau, force)
        for i, setup in enumerate(setups):
            own, m = setup.mechanics, owner == i
            own.wall_offset = None if bump is None else bump[m]
            assert _relative(acc[m], own.accelerations(q[m], qd[m], tau[m], force[m])) < 1e-12
            assert _relative(rates[m], own.wheel_rates(q[m], qd[m], force[m])) < 1e-12
            assert _relative(normal[m], own.normal_forces(q[m], np.abs(tau[m]) / 0.025)) < 1e-12
            own_slip, own_lateral = own.lateral_friction(q[m], qd[m], tau[m], force[m])
            assert _relative(slip[m], own_slip) < 1e-12
            np.testing.assert_allclose(lateral[m], own_lateral, rtol=1e-12, atol=1e-12)
            own.wall_offset = None
    if friction:
        assert np.any(np.abs(lateral) > 0.0)


def _runs(counts, subset=None):
    n = sum(counts)
    phi0, psi0 = np.deg2rad([3.0, -2.0, 4.0, 1.0, -3.0][:n]), np.deg2rad([1.0, 2.0, -1.0, 0.0, 2.0][:n])
    disturbances = [None] * n
    disturbances[1] = SimpleNamespace(kind="flow_step", speed=0.2, start=0.2)
    disturbances[4] = SimpleNamespace(kind="joint_bump", height=0.003, wheel=1, start=0.1)
    index = np.arange(n) if subset is None else np.flatnonzero(subset)
    return RunBatch.of(phi0[index], psi0[index], 0.3, 0.4, seeds=index + 7,
                       disturbances=[disturbances[i] for i in index])


@pytest.mark.slow
def test_the_stacked_closed_loop_runs_each_design_as_alone(setups):
    # The runs share the adaptive step control: with tight tolerances both integrations are near the exact
    # solution, so the traces agree far below the loop's own precision (here 1e-6 deg).
    tight = [dataclasses.replace(s, method="RK45", rtol=1e-9, atol=1e-11) for s in setups]
    stacked = simulate_batch(stack_setups(tight, COUNTS), _runs(COUNTS))
    owner = _owner(COUNTS)
    for i, setup in enumerate(tight):
        m = owner == i
        alone = simulate_batch(setup, _runs(COUNTS, m))
        assert np.all(np.isfinite(alone.q))
        assert np.rad2deg(np.max(np.abs(stacked.q[:, m, 1:] - alone.q[:, :, 1:]))) < 1e-6
        assert np.max(np.abs(stacked.q[:, m, 0] - alone.q[:, :, 0])) < 1e-9
        assert np.max(np.abs(stacked.voltage[:, m] - alone.voltage)) < 1e-5
        assert np.max(np.abs(stacked.estimate[:, m] - alone.estimate)) < 1e-7
        np.testing.assert_allclose(stacked.normal_force[:, m], alone.normal_force, rtol=1e-7)
        np.testing.assert_allclose(stacked.drag_force[:, m], alone.drag_force, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(stacked.flow_speed[:, m], alone.flow_speed, rtol=1e-15)
        np.testing.assert_allclose(stacked.wall_offset[:, m], alone.wall_offset, atol=1e-15)
    # A run given another design's numbers would be far off (different K, geometry and mass move the tilt by
    # much more than 1e-6 deg in 0.4 s); the disturbances were active.
    assert np.max(stacked.wall_offset[:, 4, 0]) > 0.002 and np.max(np.abs(stacked.flow_speed[:, 1])) > 0


def test_a_design_stacked_alone_is_the_unstacked_loop(setups):
    setup = setups[1]
    runs = RunBatch.of(np.deg2rad([2.0, -3.0]), np.deg2rad([1.0, 0.5]), 0.3, 0.3, seeds=[1, 2])
    plain = simulate_batch(setup, runs)
    stacked = simulate_batch(stack_setups([setup], [2]), runs)
    np.testing.assert_allclose(stacked.q, plain.q, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(stacked.voltage, plain.voltage, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("field, change", [
    ("sample_time", {"sample_time": 0.004}),
    ("speed_feedback", {"speed_feedback": "per_wheel"}),
    ("tilt_time", {"tilt_time": 0.5}),
    ("computation_delay", {"computation_delay": 0}),
    ("method", {"method": "Radau"}),
    ("ramp_acceleration", {"ramp_acceleration": 0.2}),
    ("A2 given", {"A2": None, "B2": None}),
])
def test_stack_refuses_setups_that_differ_in_a_shared_field(setups, field, change):
    other = dataclasses.replace(setups[1], **change)
    with pytest.raises(ValueError, match=field):
        stack_setups([setups[0], other], [1, 1])


def test_stack_refuses_a_different_motor_model_and_bad_counts(setups):
    other = dataclasses.replace(setups[1], motors=dataclasses.replace(setups[1].motors, model="dynamic"))
    with pytest.raises(ValueError, match="motors.model"):
        stack_setups([setups[0], other], [1, 1])
    other = dataclasses.replace(setups[1], pid_gains=dataclasses.replace(setups[1].pid_gains, anti_windup="clamping"))
    with pytest.raises(ValueError, match="pid_gains.anti_windup"):
        stack_setups([setups[0], other], [1, 1])
    with pytest.raises(ValueError, match="count"):
        stack_setups(setups, [1, 1])
    with pytest.raises(ValueError, match="positive"):
        stack_setups(setups[:2], [1, 0])


@pytest.mark.parametrize("speed_feedback", ["mean", "per_wheel"])
def test_stacked_controller_and_electrics_act_per_run(setups, speed_feedback):
    # Per-design PID variants: a PID with its derivative filter, a PI with back-calculation, a PI without tracking.
    variants = [{"kd": 2e-4, "derivative_filter_time": 0.01, "tracking_time": 0.05}, {"tracking_time": 0.08},
                {"tracking_time": np.inf}]
    setups = [dataclasses.replace(s, speed_feedback=speed_feedback,
                                  pid_gains=dataclasses.replace(s.pid_gains, **v))
              for s, v in zip(setups, variants, strict=True)]
    stacked = stack_setups(setups, COUNTS)
    n, owner = sum(COUNTS), _owner(COUNTS)
    rng = np.random.default_rng(3)
    x2 = rng.normal(size=(6, n, 4)) * np.array([0.05, 0.3, 0.05, 0.3])
    speed = 12.0 + rng.normal(size=(6, n, 3))
    velocity = np.full(n, 0.3)

    def controller(setup, size):
        mech, motors = setup.mechanics, setup.motors
        return CombinedController(K=setup.K, pid_gains=setup.pid_gains, wheel_radius=mech.wheel_radius,
                                  armature_resistance=motors.resistance, torque_per_amp=motors.torque_per_amp,
                                  acceleration=setup.ramp_acceleration, shape=(size,),
                                  speed_feedback=speed_feedback, A2=setup.A2, B2=setup.B2, tilt_time=setup.tilt_time,
                                  output_limit=np.broadcast_to(setup.voltage_limit, (size,)))

    both = controller(stacked, n)
    alone = [controller(s, c) for s, c in zip(setups, COUNTS, strict=True)]
    for k in range(6):
        out = both.update(k * stacked.sample_time, velocity, x2[k], speed[k])
        for i, own in enumerate(alone):
            m = owner == i
            expected = own.update(k * stacked.sample_time, velocity[m], x2[k, m], speed[k, m])
            np.testing.assert_allclose(out[m], expected, rtol=1e-13, atol=1e-13)
    current = rng.normal(size=(n, 3))
    volts = rng.normal(size=(n, 3)) * 5.0
    rates = rng.normal(size=(n, 3)) * 10.0
    for i, setup in enumerate(setups):
        m, motors = owner == i, setup.motors
        np.testing.assert_allclose((stacked.motors.torque_per_amp * current)[m], motors.torque_per_amp * current[m],
                                   rtol=1e-15)
        np.testing.assert_allclose(stacked.motors.quasi_static_current(volts, rates)[m],
                                   motors.quasi_static_current(volts[m], rates[m]), rtol=1e-14)
        np.testing.assert_allclose(stacked.motors.current_rate(volts, current, rates)[m],
                                   motors.current_rate(volts[m], current[m], rates[m]), rtol=1e-14)
        np.testing.assert_allclose(stacked.drag.force(rates[:, 0] * 0.01)[m], setup.drag.force(rates[m, 0] * 0.01),
                                   rtol=1e-15)


def test_model_rhs_batch_takes_one_parameter_set_per_state(setups):
    # DynamicModel.rhs_batch with (N,) parameter arrays (friction on in two of three designs) against one call
    # per state with that state's own scalar parameters.
    params = [s.mechanics.params.with_(lateral_friction_coefficient=mu)
              for s, mu in zip(setups, (0.5, 0.0, 0.8), strict=True)]
    model = setups[0].mechanics.model
    stacked = type(params[0])(**{f.name: np.array([getattr(p, f.name) for p in params])
                                 for f in dataclasses.fields(params[0])})
    rng = np.random.default_rng(5)
    states = rng.normal(size=(3, 6)) * np.array([0.1, 0.3, 0.05, 0.3, 0.05, 0.3])
    tau, force = rng.normal(size=(3, 3)) * 0.3, rng.normal(size=3)
    out = model.rhs_batch(states, tau, force, stacked)
    for i, p in enumerate(params):
        assert _relative(out[i], np.asarray(model.rhs(states[i], tau[i], force[i], p))) < 1e-11
