"""Closed-loop simulation: metrics on synthetic traces, the engine on a linear test plant, and (when the dynamics
model is available) the paper scenarios and the open-loop growth rate of the nonlinear model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inpipe_design.calc.constants import STANDARD_GRAVITY
from inpipe_design.control.lqr import design_lqr
from inpipe_design.control.observer import ImuModel
from inpipe_design.control.pid import WheelDrive, design_wheel_pid
from inpipe_design.sim.closed_loop import RunBatch, SimSetup, simulate_batch
from inpipe_design.sim.metrics import run_metrics
from inpipe_design.sim.plant import DragLaw, MotorElectrics, drag_fluctuation


class LinearTiltPlant:
    """Test double of the mechanics: x2' = A2 x2 + B2 tau, m x'' = sum(tau) / R_w + F_x, rolling wheels."""

    wheel_radius = 0.025

    def __init__(self):
        self.A2 = np.array([[0, 1, 0, 0], [9.0, -0.5, 0, 0], [0, 0, 0, 1], [0, 0, 6.0, -0.5]])
        self.B2 = np.array([[0, 0, 0], [20.0, -10.0, -10.0], [0, 0, 0], [0.0, 17.0, -17.0]])
        self.mass = 2.5

    def accelerations(self, q, qd, tau, axial_force):
        x2 = np.stack([q[:, 1], qd[:, 1], q[:, 2], qd[:, 2]], -1)
        d = x2 @ self.A2.T + tau @ self.B2.T
        xdd = (tau.sum(1) / self.wheel_radius + axial_force) / self.mass
        return np.stack([xdd, d[:, 1], d[:, 3]], -1)

    def wheel_rates(self, q, qd, axial_force=0.0):
        return np.repeat(qd[:, [0]] / self.wheel_radius, 3, axis=1)

    def normal_forces(self, q, traction):
        return np.full(traction.shape, 20.0)


def linear_setup():
    plant = LinearTiltPlant()
    drive = WheelDrive(resistance=2.65, inductance=6e-5, torque_constant=0.0095, rotor_inertia=5.2e-7, gear_ratio=26,
                       gear_efficiency=0.8, load_inertia=plant.mass * plant.wheel_radius**2 / 3, viscous_friction=1e-4)
    pid = design_wheel_pid(drive, bandwidth=20, damping=0.9, sample_time=0.01, output_limit=10.5)
    lqr = design_lqr(plant.A2, plant.B2, [820, 205, 820, 205], [10, 10, 10])
    motors = MotorElectrics(2.65, 6e-5, 0.0095, 26, 0.8, "quasi_static")
    imu = ImuModel(100, math.radians(0.007), math.radians(0.1), 180e-6 * STANDARD_GRAVITY, 0.005 * STANDARD_GRAVITY)
    return plant, SimSetup(plant, motors, DragLaw(18 / 1.2**2, 0.0), lqr.K, pid.gains, 10.5, 0.01, 0.2, imu,
                           2.0, 0.5, 1024 * 26, 4e-6, 0.1)


def growth_rate(A2, trace, run=0):
    """Fitted exponential rate of the projection of x2(t) on the left eigenvector of A2's largest eigenvalue."""
    values, left = np.linalg.eig(A2.T)
    w = np.real(left[:, int(np.argmax(values.real))])
    x2 = np.stack([trace.q[:, run, 1], trace.qd[:, run, 1], trace.q[:, run, 2], trace.qd[:, run, 2]], -1)
    return np.polyfit(trace.t, np.log(np.abs(x2 @ w)), 1)[0]


def test_metrics_on_a_synthetic_run():
    t = np.linspace(0, 10, 1001)
    phi = np.radians(-10) * np.exp(-2 * t)  # |phi| <= 2 deg from t = ln(5)/2
    psi = np.zeros_like(t)
    rates = np.zeros((len(t), 3))
    rates[:, 1] = np.gradient(phi, t)
    velocity = 0.2 * (1 - np.exp(-t))
    traction = np.full((len(t), 3), 2.0)
    normal = np.full((len(t), 3), 10.0)
    normal[500, 0] = 2.0  # one instant where the top wheel unloads: 2 / (0.8 * 2) = 1.25
    m = run_metrics(t, phi, psi, rates, velocity, 0.2, np.zeros((len(t), 3)), np.zeros((len(t), 3)), traction,
                    normal, band=np.radians(2), velocity_band=0.1, friction_coefficient=0.8)
    assert m.band_entry_time_s == pytest.approx(math.log(5) / 2, abs=0.011)
    assert m.velocity_settling_time_s == pytest.approx(math.log(10), abs=0.011)
    assert m.max_slip_ratio == pytest.approx(1.25)
    assert m.max_slip_ratio_time_s == pytest.approx(5.0)
    assert m.body_rate_envelope_deg_per_s == pytest.approx(math.degrees(2 * np.radians(2)), rel=0.02)


def test_steady_error_ignores_a_ramp_still_running_in_the_last_second():
    # A 2 s run whose velocity ramps linearly to 0.1 m/s until 1.5 s and then holds it: settled at 1.35 s
    # (10 % band). Window 1.35..2 s (66 samples), relative deficits (1.5 - t) / 1.5 at t = 1.35..1.49 sum to
    # 1.2 / 1.5: error 0.8 / 66, not the 8.5 / 101 = 0.084 of the whole last second, which holds the ramp.
    t = np.linspace(0, 2, 201)
    velocity = np.minimum(t / 1.5, 1.0) * 0.1
    zeros = np.zeros((len(t), 3))
    m = run_metrics(t, zeros[:, 0], zeros[:, 0], zeros, velocity, 0.1, zeros, zeros, zeros, np.ones((len(t), 3)),
                    band=np.radians(2), velocity_band=0.1, friction_coefficient=0.8)
    assert m.velocity_settling_time_s == pytest.approx(1.35, abs=0.011)
    assert m.velocity_steady_error == pytest.approx(0.8 / 66, rel=1e-9)


def test_drag_fluctuation_is_unit_variance():
    rng = np.random.default_rng(3)
    w = np.zeros(20000)
    for _ in range(200):
        w = drag_fluctuation(rng, w, 0.01)
    assert np.std(w) == pytest.approx(1.0, rel=0.03)


def test_open_loop_growth_rate_of_the_engine_matches_the_plant_eigenvalue():
    plant, setup = linear_setup()
    runs = RunBatch.of(np.radians([0.05]), 0.0, 0.0, 2.0, drag_enabled=False)
    trace = simulate_batch(setup, runs, open_loop=True)
    rate = growth_rate(plant.A2, trace)
    assert rate == pytest.approx(max(np.linalg.eigvals(plant.A2).real), rel=1e-4)


def test_closed_loop_settles_a_tilted_linear_plant_and_tracks_velocity():
    _, setup = linear_setup()
    runs = RunBatch.of(np.radians([-4.0, 3.0]), np.radians([-3.0, 2.0]), [0.1, 0.2], 8.0, seeds=[1, 2])
    trace = simulate_batch(setup, runs)
    assert np.all(np.abs(np.degrees(trace.q[-100:, :, 1:3])) < 2.0)
    np.testing.assert_allclose(trace.qd[-1, :, 0], [0.1, 0.2], rtol=0.05)
    assert np.all(np.abs(trace.voltage) <= 10.5 + 1e-9)
    assert trace.integrator["rtol"] == setup.rtol and trace.integrator["method"] == setup.method


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_voltages_reach_the_motors_computation_delay_samples_after_they_are_computed(monkeypatch, delay):
    import dataclasses

    import inpipe_design.sim.closed_loop as closed_loop

    computed = []

    class Logged(closed_loop.CombinedController):
        def update(self, *args, **kwargs):
            out = super().update(*args, **kwargs)
            computed.append(np.array(out, copy=True))
            return out

    monkeypatch.setattr(closed_loop, "CombinedController", Logged)
    _, setup = linear_setup()
    setup = dataclasses.replace(setup, computation_delay=delay)
    trace = simulate_batch(setup, RunBatch.of(np.radians([-4.0]), np.radians([-3.0]), [0.1], 0.3, seeds=[1]))
    computed = np.array(computed)
    # trace.voltage[k + 1] is what the motors held over [t_k, t_k+1): the output of sample k - delay, and before
    # the first one arrives the first sample's (the robot is held at its start pose with the controller running).
    applied = trace.voltage[1:]
    expected = np.concatenate([np.repeat(computed[:1], delay, axis=0), computed[:len(computed) - delay]])
    np.testing.assert_array_equal(applied, expected)
    assert trace.integrator["computation_delay_samples"] == delay


def test_one_sample_of_delay_costs_damping_on_the_linear_plant():
    # The loop with the delay is the one the sampled margins describe: the same initial tilt rings longer.
    import dataclasses

    _, setup = linear_setup()
    runs = RunBatch.of(np.radians([-4.0]), np.radians([-3.0]), [0.0], 3.0, seeds=[1])
    prompt = simulate_batch(setup, runs)
    late = simulate_batch(dataclasses.replace(setup, computation_delay=3), runs)
    error = [np.sum(np.degrees(t.q[:, 0, 1]) ** 2) for t in (prompt, late)]
    assert error[1] > error[0]


def test_batch_equals_single_runs():
    _, setup = linear_setup()
    both = simulate_batch(setup, RunBatch.of(np.radians([-4.0, 3.0]), np.radians([-3.0, 2.0]), [0.1, 0.2], 1.0,
                                             seeds=[1, 2]))
    one = simulate_batch(setup, RunBatch.of(np.radians([3.0]), np.radians([2.0]), [0.2], 1.0, seeds=[2]))
    # Same seed, same run: only the integrator's shared step control differs (tolerance level).
    np.testing.assert_allclose(both.q[:, 1, 1], one.q[:, 0, 1], atol=1e-4)


@pytest.mark.slow
def test_dynamic_motor_electrics_approach_the_quasi_static_limit():
    # tau_e = L / R_a = 38 us << T_s: the stiff dynamic model (Radau) and the L -> 0 limit must agree.
    import dataclasses

    _, setup = linear_setup()
    runs = RunBatch.of(np.radians([-4.0]), np.radians([-3.0]), [0.1], 1.0, seeds=[1])
    quasi = simulate_batch(setup, runs)
    motors = dataclasses.replace(setup.motors, inductance=1e-4, model="dynamic")
    dynamic = simulate_batch(dataclasses.replace(setup, motors=motors, method="Radau"), runs)
    np.testing.assert_allclose(dynamic.q[:, 0, 1], quasi.q[:, 0, 1], atol=2e-4)
    np.testing.assert_allclose(dynamic.qd[:, 0, 0], quasi.qd[:, 0, 0], atol=5e-3)
    # Sampled currents differ by the encoder-quantization jitter both loops feed back; their mean agrees.
    assert np.mean(dynamic.current[5:, 0]) == pytest.approx(np.mean(quasi.current[5:, 0]), rel=0.1, abs=2e-3)
    assert dynamic.integrator["motor_electrics"] == "dynamic"


def test_motor_model_choice():
    assert MotorElectrics.choose(6e-5, 2.65, 0.01, "auto") == "quasi_static"
    assert MotorElectrics.choose(5e-3, 1.0, 0.01, "auto") == "dynamic"
    assert MotorElectrics.choose(6e-5, 2.65, 0.01, "dynamic") == "dynamic"


# --- the nonlinear model of the dynamics step (configs/paper.yaml) ---------------------------------------------

def _loop(overrides=()):
    from inpipe_design.config import load_config
    from inpipe_design.pipeline.design import run_until
    from inpipe_design.pipeline.simulate import build_setup

    config = load_config(None, list(overrides))
    done = run_until(config, "simulate", include_last=False)
    setup = build_setup(config, drag=done["drag"].payload, dynamics=done["dynamics"].payload,
                        lqr=done["lqr"].payload, pid=done["pid"].payload, battery=done["battery"].payload)
    return config, done, setup


@pytest.fixture(scope="module")
def paper_loop():
    """configs/paper.yaml as bundled (dynamics.lateral_friction: false there, docs/model.md section 7b)."""
    return _loop()


@pytest.fixture(scope="module")
def friction_loop():
    """configs/paper.yaml with the lateral wheel friction on (the schema's default)."""
    return _loop(["dynamics.lateral_friction=true"])


@pytest.fixture(scope="module")
def frictionless_loop():
    """configs/paper.yaml with dynamics.lateral_friction = false (the model before issue 11, item 3)."""
    return _loop(["dynamics.lateral_friction=false"])


def test_mechanics_adapter_matches_the_dynamics_right_hand_side(friction_loop):
    # Torques added as generalized forces J^T tau after one evaluation == the model's own rhs with the torques.
    from inpipe_design.dynamics.model import load_model

    config, done, setup = friction_loop
    rng = np.random.default_rng(5)
    n = 50
    q = np.column_stack([rng.normal(0, 1, n), rng.uniform(-0.2, 0.2, n), rng.uniform(-0.2, 0.2, n)])
    qd = rng.normal(0, 0.3, (n, 3))
    tau = rng.normal(0, 0.3, (n, 3))
    force = rng.normal(-5, 3, n)
    mine = setup.mechanics.accelerations(q, qd, tau, force)
    states = np.column_stack([q[:, 0], qd[:, 0], q[:, 1], qd[:, 1], q[:, 2], qd[:, 2]])
    theirs = load_model().rhs_batch(states, tau, force, done["dynamics"].payload.params)
    np.testing.assert_allclose(mine, theirs[:, [1, 3, 5]], rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("loop", ["friction_loop", "frictionless_loop"])
def test_open_loop_growth_rate_matches_the_largest_eigenvalue_of_A2(loop, request):
    # with the friction: a creep at 0.03 1/s (the tilt rates stay far below v_reg, where the law is linear)
    config, done, setup = request.getfixturevalue(loop)
    A2 = done["dynamics"].payload.A2
    runs = RunBatch.of([1e-5], 0.5e-5, 0.0, 0.2, drag_enabled=False)
    trace = simulate_batch(setup, runs, open_loop=True)
    rate = growth_rate(A2, trace)
    assert rate == pytest.approx(float(np.max(np.linalg.eigvals(A2).real)), rel=5e-3)


@pytest.fixture(scope="module")
def paper_runs(paper_loop):
    from inpipe_design.pipeline.simulate import simulate_scenarios

    config, done, setup = paper_loop
    return simulate_scenarios(config, setup, list(config.scenarios), dynamics=done["dynamics"].payload,
                              drag=done["drag"].payload)


@pytest.mark.slow
def test_paper_scenarios_run_at_both_supplies(paper_loop, paper_runs):
    config, done, setup = paper_loop
    results, integrator = paper_runs
    assert len(config.scenarios) >= 7  # the paper's simulated (3) and experimental (4) runs
    names = {r.scenario.name: r for r in results}
    for r in results:
        if r.scenario.supply == "end_of_discharge":  # a copy of a gated nominal run, at the end of discharge
            twin = names[r.scenario.name.removesuffix("-eod")].scenario
            assert twin.supply == "nominal" and twin.gate and r.scenario.gate
            assert (twin.phi0, twin.psi0, twin.velocity, twin.drag) == (r.scenario.phi0, r.scenario.psi0,
                                                                        r.scenario.velocity, r.scenario.drag)
    assert {"exp-1-eod", "exp-3-eod", "exp-4-eod"} <= set(names)
    assert any(n.startswith("sim-") and n.endswith("-eod") for n in names)
    # exp-2 was the one documented discrepancy of the paper's runs: with the previous bundled design the model
    # predicted the robot falls (see test_iteration_2_tilt_needs_more_torque_than_the_motors_have). With the
    # issue-18 design (60 kN/m, s0 115 mm, M/T speed, nonlinear feedforward) it recovers, as the paper's robot did,
    # and the independent MuJoCo engine agrees (tests/cosim_test.py::test_experiment_2_what_mujoco_shows); it stays
    # ungated in configs/paper.yaml. The issue-12 scenarios left ungated state why in their source
    # (docs/control.md) and do fail.
    ungated = [r.scenario.name for r in results if not r.scenario.gate]
    assert ungated == ["exp-2", "turbulence", "psi-kick-yaw-error", "radius-min", "exp-4-step"]
    assert names["exp-2"].passed
    for name in ungated[1:]:
        assert not names[name].passed, name
        assert "NOT GATED" in names[name].scenario.source
    # the frictionless, quasi-static plant: the fixed-step RK4, one 5 ms step per sample (tests/sim_fixed_step_test.py)
    assert integrator["method"] == "RK4" and integrator["method_requested"] == "auto"
    assert integrator["fixed_step_s"] == config.simulation.fixed_step == 5e-3


@pytest.mark.slow
def test_paper_scenarios_pass(paper_runs):
    results, _ = paper_runs
    failed = [m.name for r in results if r.scenario.gate for m in r.margins if not m.passed]
    assert not failed, failed


@pytest.mark.slow
def test_lateral_friction_holds_the_tilt_of_the_paper_scenarios(friction_loop):
    """Behaviour changed by issue 11, item 3 (docs/model.md, section 7b): the paper design fails its tilted
    scenarios. Hand check of why: the most the motors can tilt the body with is the stall torque
    n eta k_t V_s / R_a times sum_i |dtheta_i/dphi| = (r_O / R_w) (1 + 1/2 + 1/2), while the friction holds
    mu sum_i N_i |dv_c,i/dphidot| = mu l cos(beta0) (N_2 + N_3) cos 30 deg (the top wheel does not slide in pitch):
    the wheels never slide, the tilt only creeps (at v_reg scale) and stays out of the +/-2 deg band."""
    from inpipe_design.pipeline.simulate import simulate_scenarios

    config, done, setup = friction_loop
    p = done["dynamics"].payload.params
    stall = setup.motors.torque_per_amp * setup.voltage_limit / setup.motors.resistance
    pitch_by_motors = stall * 2.0 * p.hinge_radius / p.wheel_radius
    beta0 = math.asin((p.pipe_radius - p.hinge_radius - p.wheel_radius) / p.arm_length)
    press = done["dynamics"].payload.linearization.normal_force_N
    pitch_held = 0.8 * p.arm_length * math.cos(beta0) * (press[1] + press[2]) * math.cos(math.radians(30))
    assert pitch_by_motors < pitch_held / 2
    assert done["dynamics"].summary["friction_holding_moment_N_m"][0] == pytest.approx(pitch_held, rel=1e-12)

    paper_runs = [s for s in config.scenarios if s.disturbance is None and s.estimate_error is None
                  and s.pipe_radius is None and s.reference == "ramp"]  # the paper's own runs (not issue 12's)
    results, integrator = simulate_scenarios(config, setup, paper_runs)
    assert integrator["method"] == "Radau" and integrator["stiff_mechanics"] and integrator["runs_lost"] == 0
    for r in results:
        failed = {m.name.split(".")[-1] for m in r.margins if not m.passed}
        if r.scenario.phi0 == 0.0 and r.scenario.psi0 == 0.0:
            assert not failed, (r.scenario.name, failed)  # the sim-* runs start upright and stay there
        else:
            assert "band_entry_time" in failed and math.isnan(r.metrics.band_entry_time_s), r.scenario.name
            assert max(abs(r.trace["phi_deg"][-1]), abs(r.trace["psi_deg"][-1])) > 2.0  # still tilted after 10 s


def test_iteration_2_tilt_needs_more_torque_than_the_motors_have():
    # Hand check of why exp-2 (-14, -11 deg) fails with the paper's L298N drivers in the frictionless model: holding
    # x2 = (phi0, 0, psi0, 0) statically needs B2 tau = -A2 x2; the least-norm wheel torques exceed the stall
    # n eta k_t (V_s - V_0) / R_a through the L298's drop. The paper's spring too (42 kN/m, s0 = sqrt(a^2 + t^2), the
    # bundled one before issue 18): the issue-18 spring (60 kN/m, s0 115 mm) has a smaller negative tilt stiffness
    # (largest eigenvalue of A2 22.9 against 26.4 1/s), so its static hold needs less torque.
    config, done, setup = _loop(["motor.driver=st_l298n", "dynamics.lateral_friction=false",
                                 "spring.stiffness=42 kN/m", f"spring.free_length={math.hypot(0.103, 0.036)} m",
                                 "spring.design.wire_diameter=6 mm", "spring.design.spring_index=6"])
    A2, B2 = done["dynamics"].payload.A2, done["dynamics"].payload.B2
    x2 = np.radians([-14.0, 0.0, -11.0, 0.0])
    tau = np.linalg.lstsq(B2[[1, 3]], -(A2 @ x2)[[1, 3]], rcond=None)[0]
    stall = setup.motors.torque_per_amp * setup.voltage_limit / setup.motors.resistance
    assert np.max(np.abs(tau)) > stall
    # ... while iteration 1 (-4, -3 deg) is within reach.
    x2 = np.radians([-4.0, 0.0, -3.0, 0.0])
    tau = np.linalg.lstsq(B2[[1, 3]], -(A2 @ x2)[[1, 3]], rcond=None)[0]
    assert np.max(np.abs(tau)) < stall


def test_warm_started_arm_angles_equal_the_models(paper_loop):
    from inpipe_design.dynamics.model import load_model

    config, done, setup = paper_loop
    rng = np.random.default_rng(9)
    phi, psi = rng.uniform(-0.2, 0.2, 40), rng.uniform(-0.2, 0.2, 40)
    mech = setup.mechanics
    mech.arm_angles(phi * 0.9, psi * 0.9)  # a nearby previous solution
    np.testing.assert_allclose(mech.arm_angles(phi, psi),
                               load_model().arm_angles_batch(phi, psi, done["dynamics"].payload.params), atol=1e-12)


def test_each_run_saturates_at_its_own_voltage_limit():
    # Two runs of one batch, tilted alike, with supplies of 10.5 V and 3 V after the drop (issue 11: scenarios
    # at nominal and at end of discharge share a batch): each run's voltages stay within its own limit.
    _, setup = linear_setup()
    runs = RunBatch.of(np.radians([-4.0, -4.0]), np.radians([-3.0, -3.0]), [0.2, 0.2], 1.0, seeds=[1, 1],
                       voltage_limit=[10.5, 3.0])
    trace = simulate_batch(setup, runs)
    assert np.max(np.abs(trace.voltage[:, 0])) > 3.0
    assert np.max(np.abs(trace.voltage[:, 1])) == pytest.approx(3.0)
    # Without per-run limits every run gets the setup's limit.
    assert RunBatch.of([0.0, 0.0], 0.0, 0.1, 1.0).voltage_limits(10.5) == pytest.approx([10.5, 10.5])


def test_scenario_supply_picks_the_pack_corner():
    # The voltage limit of a run is V_s - V_0 at its scenario's supply: the pack's terminal voltage under load at
    # nominal or at end of discharge (battery step), minus the L298N's 1.5 V offset (the published drivers; the
    # bridge's resistive drop is in the motor circuit's R_a, not in the limit).
    from inpipe_design.pipeline.simulate import scenario_batch

    config, done, setup = _loop(["motor.driver=st_l298n", "dynamics.lateral_friction=false"])
    battery = done["battery"].payload
    assert setup.voltage_limit == pytest.approx(battery.supply_nominal.voltage - 1.5)
    assert setup.voltage_limits["end_of_discharge"] == pytest.approx(battery.supply_end_of_discharge.voltage - 1.5)
    assert done["pid"].payload.gains.output_limit == pytest.approx(setup.voltage_limit)
    nominal = config.scenarios[0]
    eod = nominal.model_copy(update={"name": "x-eod", "supply": "end_of_discharge"})
    batch = scenario_batch([nominal, eod], setup)
    assert batch.voltage_limit == pytest.approx([battery.supply_nominal.voltage - 1.5,
                                                 battery.supply_end_of_discharge.voltage - 1.5])


def test_driver_current_peak_and_rms_per_channel_by_hand():
    # Channel 1: 1 A constant (peak 1, RMS 1); channel 2: 2 A sine over whole periods (peak 2, RMS 2 / sqrt 2);
    # channel 3: +/-0.5 A square with one -2.5 A spike in 1001 samples (peak 2.5,
    # RMS sqrt((1000 x 0.25 + 6.25) / 1001)).
    from inpipe_design.config.schema_control import Criteria
    from inpipe_design.verify.simulate import scenario_margins

    t = np.linspace(0, 10, 1001)
    current = np.zeros((len(t), 3))
    current[:, 0] = 1.0
    current[:, 1] = 2.0 * np.sin(2 * np.pi * t)
    current[:, 2] = np.where(np.arange(len(t)) % 2 == 0, 0.5, -0.5)
    current[500, 2] = -2.5
    zeros = np.zeros((len(t), 3))
    m = run_metrics(t, zeros[:, 0], zeros[:, 0], zeros, np.full(len(t), 0.1), 0.1, zeros, current, zeros,
                    np.ones((len(t), 3)), band=np.radians(2), velocity_band=0.1, friction_coefficient=0.8)
    rms3 = math.sqrt((1000 * 0.25 + 6.25) / 1001)
    assert m.driver_current_peak_per_channel_A == pytest.approx((1.0, 2.0, 2.5), rel=1e-6)
    assert m.driver_current_rms_per_channel_A == pytest.approx((1.0, 2.0 / math.sqrt(2), rms3), rel=2e-3)
    assert m.driver_current_peak_A == pytest.approx(2.5)
    assert m.driver_current_rms_A == pytest.approx(2.0 / math.sqrt(2), rel=2e-3)
    margins = {x.name: x for x in scenario_margins("x", m, Criteria(), driver_current_limit=2.0, driver_name="L298N")}
    assert margins["sim.x.driver_current"].value == pytest.approx(2.5) and not margins["sim.x.driver_current"].passed
    assert margins["sim.x.driver_current"].limit == 2.0
    assert margins["sim.x.driver_current_rms"].passed
    # With the catalog's repetitive peak rating the peak is judged against it, the RMS against the continuous one:
    # the L298N's 2.5 A passes the 2.5 A spike, and a 0.7 A continuous rating fails the 1.41 A RMS alone.
    rated = {x.name: x for x in scenario_margins("x", m, Criteria(), driver_current_limit=0.7,
                                                 driver_peak_current_limit=2.5, driver_name="L298N")}
    assert rated["sim.x.driver_current"].limit == 2.5 and rated["sim.x.driver_current"].passed
    assert "repetitive peak" in rated["sim.x.driver_current"].source
    assert rated["sim.x.driver_current_rms"].limit == 0.7 and not rated["sim.x.driver_current_rms"].passed
    # A run that left the model: its frozen samples after that time do not count.
    lost = run_metrics(t, zeros[:, 0], zeros[:, 0], zeros, np.full(len(t), 0.1), 0.1, zeros, current, zeros,
                       np.ones((len(t), 3)), band=np.radians(2), velocity_band=0.1, friction_coefficient=0.8,
                       lost_time=4.0)
    assert lost.driver_current_peak_per_channel_A[2] == pytest.approx(0.5)


def test_drag_law_uses_the_blockage_at_the_simulated_pipe_radius(paper_loop):
    # Issue 11 item 7: c(H) / c(H_s) = A(H) k_B(H) / (A(H_s) k_B(H_s)), by hand from the paper design's geometry:
    # A = pi D_b^2 / 4 + n w_a (H - R_w - max(r_O, D_b / 2)) + n w_w 2 R_w (r_O + l sin(beta) = H - R_w),
    # B = A / (pi H^2), k_B = 1 / (1 - B)^2. H = 7 in (test pipe), H_s = 11 in (sizing).
    from inpipe_design.pipeline.simulate import drag_at_radius

    config, done, setup = paper_loop
    d, wa, ww = config.drag.body_diameter, config.drag.arm_width, config.drag.wheel_width
    r_o, r_w, n = config.robot.arm.hinge_radius, config.robot.wheel_radius, 3

    def a_kb(h):
        area = math.pi * d**2 / 4 + n * wa * (h - r_w - max(r_o, d / 2)) + n * ww * 2 * r_w
        return area * 1.0 / (1.0 - area / (math.pi * h * h)) ** 2

    hand = a_kb(7 * 0.0254) / a_kb(11 * 0.0254)
    assert hand == pytest.approx(0.8594, abs=1e-4)   # the sizing coefficient was 16 % high in the 7 in pipe
    law = drag_at_radius(config, done["drag"].payload)
    assert law.radius_ratio == pytest.approx(hand, rel=1e-9)
    drag = done["drag"].payload
    assert law.sizing_coefficient == pytest.approx(drag.drag_force_N / drag.relative_speed_m_per_s**2)
    assert setup.drag.coefficient == pytest.approx(law.coefficient, rel=1e-12)
    assert (law.pipe_radius, law.sizing_pipe_radius) == pytest.approx((7 * 0.0254, 11 * 0.0254))
