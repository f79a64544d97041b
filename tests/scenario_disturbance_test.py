"""Scenarios that test the robot (issue 12, item 3): disturbances, initial observer error, per-scenario pipe radius,
the step tilt reference and the gated ``tilt_tracking_error``.

Expected values come from hand calculations, not from the simulator: impulse-momentum for a one-sample torque
pulse, the spring step's arm angle asin((H - h - r_O - R_w) / l) for a wheel on a lip, the radial wall forces'
moments for the lip's tilt torque, the quadratic drag law for the flow step, the stall torque for what the motors
can hold, and a Welch spectrum for the band-limited turbulence.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from inpipe_design.calc.geometry import spring_length, spring_moment_arm
from inpipe_design.cli.main import app
from inpipe_design.config.loader import config_from_raw, default_config_path, load_raw
from inpipe_design.config.schema_control import Scenario
from inpipe_design.errors import ConfigError
from inpipe_design.sim.disturbance import band_limited_noise, lip_half_length

# The exact form of the issue (outside checks rely on it), with the other kinds as scenarios of their own.
ISSUE_YAML = """
- {name: psi-kick, drag: none, phi0: "0 deg", psi0: "0 deg", velocity: "0.2 m/s", duration: "8 s",
   disturbance: {kind: torque_step, axis: psi, magnitude: "0.3 N*m", start: "3 s", duration: "0.2 s"},
   estimate_error: {phi: "0 deg", psi: "5 deg"}}
- {name: flow, phi0: "0 deg", psi0: "0 deg", velocity: "0.2 m/s", duration: "8 s",
   disturbance: {kind: flow_step, speed: "1.0 m/s", start: "3 s"}}
- {name: bump, phi0: "0 deg", psi0: "0 deg", velocity: "0.2 m/s", duration: "8 s",
   disturbance: {kind: joint_bump, height: "3 mm", wheel: 1, start: "3 s"}}
- {name: turbulence, phi0: "0 deg", psi0: "0 deg", velocity: "0.2 m/s", duration: "8 s",
   disturbance: {kind: turbulence, rms: "0.05 N*m", bandwidth: "5 Hz", seed: 1}}
"""


def _config(scenarios: list[dict], overrides=()):
    raw, _ = load_raw(default_config_path())
    raw["scenarios"] = scenarios
    return config_from_raw(raw, origin="test", overrides=list(overrides))


def test_the_issue_form_loads_in_si():
    config = _config(yaml.safe_load(ISSUE_YAML))
    kick, flow, bump, turbulence = config.scenarios
    d = kick.disturbance
    assert (d.kind, d.axis, d.magnitude, d.start, d.duration) == ("torque_step", "psi", 0.3, 3.0, 0.2)
    assert kick.estimate_error.phi == 0.0 and kick.estimate_error.psi == pytest.approx(math.radians(5), rel=1e-12)
    assert (flow.disturbance.speed, flow.disturbance.start) == (1.0, 3.0)
    assert bump.disturbance.height == pytest.approx(0.003, rel=1e-12) and bump.disturbance.wheel == 1
    t = turbulence.disturbance
    assert (t.rms, t.bandwidth, t.seed, t.start_time) == (0.05, 5.0, 1, 0.0)
    assert kick.pipe_radius is None and kick.inclination is None and kick.reference == "ramp"
    assert kick.disturbance.to_dict() == {"kind": "torque_step", "axis": "psi", "magnitude_N_m": 0.3,
                                          "start_s": 3.0, "duration_s": 0.2}
    # A frequency given in rad/s is converted with 1 / (2 pi) (item 4).
    assert Scenario.model_validate({**yaml.safe_load(ISSUE_YAML)[3], "disturbance": {
        "kind": "turbulence", "rms": "0.05 N*m", "bandwidth": f"{10 * math.pi} rad/s"}}).disturbance.bandwidth == \
        pytest.approx(5.0, rel=1e-12)


@pytest.mark.parametrize("key, value, words", [
    ("scenarios.0.disturbance.magnitude", "0.3 N", "scenarios.0.disturbance.magnitude"),
    ("scenarios.0.disturbance.axis", "theta", "scenarios.0.disturbance.axis"),
    ("scenarios.0.disturbance.duration", "-1 s", "scenarios.0.disturbance.duration"),
    ("scenarios.2.disturbance.wheel", "4", "scenarios.2.disturbance.wheel"),
    ("scenarios.2.disturbance.height", "3", "scenarios.2.disturbance.height"),
    ("scenarios.3.disturbance.bandwidth", "5 m", "scenarios.3.disturbance.bandwidth"),
    ("scenarios.1.disturbance.height", "3 mm", "'height' is not one of them"),
    ("scenarios.0.estimate_error.psi", "5", "an angle needs a unit"),
    ("scenarios.0.pipe_radius", "-3 in", "scenarios.0.pipe_radius"),
    ("scenarios.0.inclination", "2 m", "scenarios.0.inclination"),
    ("scenarios.0.reference", "ramped", "'ramp' or 'step'"),
    ("scenarios.0.disturbance.start", "9 s", "before the end of the run"),
])
def test_bad_values_exit_2_naming_the_key(tmp_path, key, value, words):
    path = tmp_path / "design.yaml"
    raw, _ = load_raw(default_config_path())
    raw["scenarios"] = yaml.safe_load(ISSUE_YAML)
    path.write_text(yaml.safe_dump(raw))
    result = CliRunner().invoke(app, ["config", "validate", str(path), "--set", f"{key}={value}"])
    assert result.exit_code == 2, result.output
    text = result.output
    assert words in text and "Traceback" not in text
    assert len([line for line in text.splitlines() if line.strip()]) == 1


def test_missing_keys_and_misplaced_kinds_are_named():
    with pytest.raises(ConfigError, match=r"scenarios\.0\.disturbance: a torque_step disturbance needs 'duration'"):
        _config([{"name": "a", "phi0": "0 deg", "psi0": "0 deg", "velocity": "0.2 m/s", "duration": "2 s",
                  "disturbance": {"kind": "torque_step", "axis": "psi", "magnitude": "0.3 N*m", "start": "1 s"}}])
    with pytest.raises(ConfigError, match="needs drag: flow"):
        _config([{"name": "a", "drag": "none", "phi0": "0 deg", "psi0": "0 deg", "velocity": "0.2 m/s",
                  "duration": "2 s", "disturbance": {"kind": "flow_step", "speed": "1 m/s", "start": "1 s"}}])
    with pytest.raises(ConfigError, match="needs velocity > 0"):
        _config([{"name": "a", "phi0": "0 deg", "psi0": "0 deg", "velocity": "0 m/s", "duration": "2 s",
                  "disturbance": {"kind": "joint_bump", "height": "3 mm", "wheel": 2, "start": "1 s"}}])


def test_band_limited_noise_has_the_requested_rms_and_spectrum():
    from scipy.signal import welch

    ts, bandwidth, rms = 0.005, 5.0, 0.05
    signal = band_limited_noise(40000, ts, rms, bandwidth, np.random.default_rng(7))
    assert np.sqrt(np.mean(signal**2)) == pytest.approx(rms, rel=1e-12)
    np.testing.assert_array_equal(signal, band_limited_noise(40000, ts, rms, bandwidth, np.random.default_rng(7)))
    freqs, psd = welch(signal, fs=1 / ts, nperseg=4000)
    in_band = psd[(freqs > 0.5) & (freqs < bandwidth - 0.5)]
    assert psd[freqs > bandwidth + 1.0].max() < 1e-3 * in_band.mean()       # nothing above the bandwidth
    assert in_band.std() / in_band.mean() < 0.35                            # flat inside it (Welch scatter)
    # Parseval: the one-sided PSD integrates to the variance rms^2 spread over the band.
    assert np.trapezoid(psd, freqs) == pytest.approx(rms**2, rel=0.05)
    with pytest.raises(ValueError, match="Nyquist"):
        band_limited_noise(100, ts, rms, 150.0, np.random.default_rng(0))


@pytest.fixture(scope="module")
def loop():
    from inpipe_design.pipeline.design import run_until
    from inpipe_design.pipeline.simulate import build_setup

    config = _config(yaml.safe_load(ISSUE_YAML))
    done = run_until(config, "simulate", include_last=False)
    setup = build_setup(config, drag=done["drag"].payload, dynamics=done["dynamics"].payload,
                        lqr=done["lqr"].payload, pid=done["pid"].payload, battery=done["battery"].payload)
    return config, done, setup


def _scenario(name, disturbance=None, **extra):
    base = {"name": name, "drag": "none", "phi0": "0 deg", "psi0": "0 deg", "velocity": "0.2 m/s",
            "duration": "1.2 s", **extra}
    if disturbance is not None:
        base["disturbance"] = disturbance
    return Scenario.model_validate(base)


def _kick(name, magnitude, duration="0.2 s", start="0.3 s"):
    return _scenario(name, {"kind": "torque_step", "axis": "psi", "magnitude": magnitude, "start": start,
                            "duration": duration})


@pytest.fixture(scope="module")
def runs(loop):
    """One short batch of every kind on the paper design's closed loop."""
    from inpipe_design.pipeline.simulate import simulate_scenarios

    config, done, setup = loop
    scenarios = [
        _kick("kick-0.05", "0.05 N*m"), _kick("kick-0.1", "0.1 N*m"), _kick("kick-0.2", "0.2 N*m"),
        _kick("pulse", "0.2 N*m", duration="5 ms", start="0.5 s"),
        _scenario("bump", {"kind": "joint_bump", "height": "3 mm", "wheel": 1, "start": "0.3 s"}),
        _scenario("turbulence", {"kind": "turbulence", "rms": "0.05 N*m", "bandwidth": "5 Hz", "seed": 3}),
        _scenario("flow", {"kind": "flow_step", "speed": "1.0 m/s", "start": "0.3 s"}, drag="flow"),
        _scenario("estimate", estimate_error={"phi": "3 deg", "psi": "5 deg"}),
    ]
    results, _ = simulate_scenarios(config, setup, scenarios, dynamics=done["dynamics"].payload,
                                    drag=done["drag"].payload)
    return {r.scenario.name: r for r in results}


def test_a_larger_torque_step_gives_a_larger_peak_tilt(runs):
    # Well inside the motors' reach the closed loop is close to linear: the peak tilt grows with the step, about
    # in proportion (the sensor-noise floor of ~0.1 deg adds to each).
    peaks = [runs[n].metrics.peak_tilt_deg for n in ("kick-0.05", "kick-0.1", "kick-0.2")]
    assert peaks[0] < peaks[1] < peaks[2]
    assert 1.5 < peaks[2] / peaks[1] < 2.5
    for name in ("kick-0.05", "kick-0.1", "kick-0.2"):
        m = runs[name].metrics
        assert m.disturbance_start_s == 0.3 and math.isfinite(m.recovery_time_s)
        assert m.peak_slip_ratio == m.max_slip_ratio and m.peak_driver_current_A == m.driver_current_peak_A
        trace = runs[name].trace
        on = (trace["t_s"] >= 0.3 - 1e-9) & (trace["t_s"] < 0.5 - 1e-9)
        assert np.all(trace["disturbance_torque_psi_N_m"][on] == runs[name].scenario.disturbance.magnitude)
        assert np.all(trace["disturbance_torque_psi_N_m"][~on] == 0.0)
        assert np.all(trace["disturbance_torque_phi_N_m"] == 0.0)


def test_a_one_sample_torque_pulse_changes_the_yaw_rate_by_its_impulse(loop, runs):
    # Impulse-momentum over the 5 ms pulse, before the controller can answer (it reads the next sample and writes
    # one sample later): M_psipsi dpsidot = Q dt less the back EMF of the differential wheel rates,
    # dpsidot = Q / c (1 - exp(-c dt / M)), c = (n eta k_t)(n k_t) / R_a sum_i (dtheta_i/dpsi)^2 + c_w sum (.)^2.
    config, done, setup = loop
    p = done["dynamics"].payload.params
    m_psi = p.body_transverse_inertia + p.mass * p.com_offset**2 + 1.5 * p.wheel_inertia_effective * (
        p.hinge_radius / p.wheel_radius) ** 2
    motors = setup.motors
    jac2 = (p.hinge_radius / p.wheel_radius) ** 2 * sum(math.cos(math.radians(g)) ** 2 for g in (90, 210, 330))
    c = (motors.torque_per_amp * motors.torque_constant * motors.gear_ratio / motors.resistance + p.wheel_damping) \
        * jac2
    dt, q = 0.005, 0.2
    expected = q / c * (1 - math.exp(-c * dt / m_psi))
    trace = runs["pulse"].trace
    k = int(np.argmin(np.abs(trace["t_s"] - 0.5)))
    measured = math.radians(trace["body_rate_z_deg_per_s"][k + 1] - trace["body_rate_z_deg_per_s"][k])
    assert measured == pytest.approx(expected, rel=0.03)
    assert expected == pytest.approx(q * dt / m_psi, rel=0.2)  # the back EMF is a small correction


def test_the_joint_bump_moves_the_arm_as_the_spring_step_does_at_the_lip(loop, runs):
    config, done, setup = loop
    p = done["dynamics"].payload.params
    h, v = 0.003, 0.2
    mech = setup.mechanics
    # The wheel on the lip sits where a wheel in a pipe of radius H - h sits (spring step: beta0(H)).
    mech.wall_offset = np.array([[h, 0.0, 0.0]])
    try:
        beta = mech.arm_angles(np.zeros(1), np.zeros(1))[0]
        zero = np.zeros((1, 3))
        bumped = mech.accelerations(zero, zero, zero, np.zeros(1))[0]
    finally:
        mech.wall_offset = None
    plain_beta = mech.arm_angles(np.zeros(1), np.zeros(1))[0]
    plain = mech.accelerations(np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3)), np.zeros(1))[0]
    hand = math.asin((p.pipe_radius - h - p.hinge_radius - p.wheel_radius) / p.arm_length)
    assert beta[0] == pytest.approx(hand, abs=1e-10)
    np.testing.assert_allclose(beta[1:], plain_beta[1:], atol=1e-12)
    # Its tilt torque at the upright pose: the wall pushes radially at the contact (axial offset X = l cos beta),
    # moment X N about the wheel's tangent; with N l cos(beta) = K (s - s0) d (arm balance without traction) the
    # pitch torque of the top wheel (gamma = 90 deg) is the change of its spring moment, and there is no yaw torque.
    def spring_moment(b):
        s = spring_length(b, p.anchor_arm, p.anchor_body, p.anchor_arm_offset, p.anchor_body_offset)
        return p.stiffness * (s - p.free_length) * spring_moment_arm(b, p.anchor_arm, p.anchor_body,
                                                                     p.anchor_arm_offset, p.anchor_body_offset)

    m_tilt = p.body_transverse_inertia + p.mass * p.com_offset**2 + 1.5 * p.wheel_inertia_effective * (
        p.hinge_radius / p.wheel_radius) ** 2
    torque = m_tilt * (bumped - plain)
    assert abs(torque[1]) == pytest.approx(abs(spring_moment(hand) - spring_moment(plain_beta[0])), rel=1e-3)
    assert abs(torque[2]) < 1e-9 * abs(torque[1])
    # In the run: the lift peaks at h, lasts the wheel's passage 2 sqrt(2 R_w h - h^2) / V, under wheel 1 only.
    trace = runs["bump"].trace
    lift = trace["wall_offset1_m"]
    assert lift.max() == pytest.approx(h, abs=2e-6)
    passage = 2 * math.sqrt(2 * p.wheel_radius * h - h * h) / v
    assert passage == pytest.approx(2 * lip_half_length(p.wheel_radius, h) / v, rel=1e-12)
    assert np.count_nonzero(lift > 0) * 0.005 == pytest.approx(passage, abs=0.0051)
    assert np.all(trace["wall_offset2_m"] == 0) and np.all(trace["wall_offset3_m"] == 0)
    assert math.isfinite(runs["bump"].metrics.peak_tilt_deg)


def test_turbulence_torque_has_its_rms_in_the_trace(runs):
    trace = runs["turbulence"].trace
    for axis in ("phi", "psi"):
        torque = trace[f"disturbance_torque_{axis}_N_m"]
        assert np.sqrt(np.mean(torque**2)) == pytest.approx(0.05, rel=1e-9)
        spectrum = np.abs(np.fft.rfft(torque)) ** 2
        freqs = np.fft.rfftfreq(len(torque), 0.005)
        assert spectrum[freqs > 5.0].sum() < 1e-20 * spectrum.sum()
    assert not np.allclose(trace["disturbance_torque_phi_N_m"], trace["disturbance_torque_psi_N_m"])


def test_the_flow_step_changes_the_drag_law_flow(loop, runs):
    config, done, setup = loop
    trace = runs["flow"].trace
    after = trace["t_s"] >= 0.3 - 1e-9
    assert np.all(trace["flow_speed_m_per_s"][after] == 1.0)
    assert np.all(trace["flow_speed_m_per_s"][~after] == config.flow.flow_speed)
    c = setup.drag.coefficient
    v = trace["velocity_m_per_s"]
    np.testing.assert_allclose(trace["drag_force_N"][after], -c * (v[after] + 1.0) ** 2, rtol=1e-12)
    before = ~after
    before[0] = False  # the record at t = 0 is taken before the drag factor is first set (it acts from then on)
    np.testing.assert_allclose(trace["drag_force_N"][before], -c * (v[before] + 0.7) ** 2, rtol=1e-12)


def test_the_estimate_error_is_in_the_trace_at_t0(runs):
    trace = runs["estimate"].trace
    assert trace["psi_estimate_deg"][0] - trace["psi_deg"][0] == pytest.approx(5.0, abs=1e-9)
    # phi from gravity plus the error: the accelerometer's bias (0.003 g0) and noise move it by < 0.3 deg
    assert trace["phi_estimate_deg"][0] - trace["phi_deg"][0] == pytest.approx(3.0, abs=0.3)
    # The tilt reference starts at the estimate: the stabilizer drives the true tilt away from zero at first.
    assert trace["phi_reference_deg"][0] == pytest.approx(trace["phi_estimate_deg"][0], abs=1e-9)
    assert runs["estimate"].metrics.peak_tilt_deg > 1.0


def test_a_torque_beyond_the_motors_fails_with_exit_1_and_names_why(loop, tmp_path):
    config, done, setup = loop
    p = done["dynamics"].payload.params
    # The most the three motors can put on psi: the stall torque n eta k_t V_max / R_a of each wheel through
    # |dtheta_i/dpsi| = r_O |cos gamma_i| / R_w.
    stall = setup.motors.torque_per_amp * setup.voltage_limit / setup.motors.resistance
    reach = stall * p.hinge_radius / p.wheel_radius * sum(abs(math.cos(math.radians(g))) for g in (90, 210, 330))
    magnitude = 2.0 * reach
    raw, _ = load_raw(default_config_path())
    raw["scenarios"] = [{"name": "huge-kick", "drag": "none", "phi0": "0 deg", "psi0": "0 deg",
                         "velocity": "0.2 m/s", "duration": "1.2 s",
                         "disturbance": {"kind": "torque_step", "axis": "psi", "magnitude": f"{magnitude} N*m",
                                         "start": "0.3 s", "duration": "0.3 s"}}]
    path = tmp_path / "design.yaml"
    path.write_text(yaml.safe_dump(raw))
    # A short run: the tracking error is judged from 0.2 s on (criteria.transient_time).
    result = CliRunner().invoke(app, ["simulate", str(path), "--json", "--set", "criteria.transient_time=0.2 s"])
    assert result.exit_code == 1, result.output
    doc = json.loads(result.stdout)
    entry = doc["scenarios"][0]
    assert entry["disturbance"] == {"kind": "torque_step", "axis": "psi", "magnitude_N_m": pytest.approx(magnitude),
                                    "start_s": 0.3, "duration_s": 0.3}
    margins = {m["name"]: m for m in entry["margins"]}
    tracking = margins["sim.huge-kick.tilt_tracking_error"]
    assert not tracking["passed"]
    assert "torque_step" in tracking["cause"] and "on psi" in tracking["cause"]
    for key in ("peak_tilt_deg", "recovery_time_s", "tilt_tracking_error_deg", "peak_slip_ratio",
                "peak_driver_current_A"):
        assert key in entry["metrics"]
    assert entry["metrics"]["peak_tilt_deg"] > 10.0
    assert entry["metrics"]["left_model_at_s"] > 0.3  # it fell over after the step began: a wheel lost the wall
    assert "could not hold the body against the torque_step" in tracking["cause"]


def test_step_reference_has_no_tilt_trajectory(loop):
    from inpipe_design.pipeline.simulate import _scenario_key, scenario_setup

    config, done, setup = loop
    s = _scenario("s", reference="step", phi0="-4 deg")
    step = scenario_setup(config, setup, _scenario_key(config, s), dynamics=None, drag=None)
    assert setup.tilt_time > 0 and step.tilt_time == 0.0 and step.K is setup.K


def test_a_scenario_pipe_radius_reaches_the_mechanics(loop):
    from inpipe_design.pipeline.simulate import _scenario_key, scenario_setup

    config, done, setup = loop
    s = _scenario("r", pipe_radius="11 in", inclination="5 deg")
    other = scenario_setup(config, setup, _scenario_key(config, s), dynamics=done["dynamics"].payload,
                           drag=done["drag"].payload)
    p = other.mechanics.params
    assert p.pipe_radius == pytest.approx(11 * 0.0254) and p.inclination == pytest.approx(math.radians(5))
    beta = other.mechanics.arm_angles(np.zeros(1), np.zeros(1))[0]
    assert beta[0] == pytest.approx(math.asin((11 * 0.0254 - p.hinge_radius - p.wheel_radius) / p.arm_length))
    assert other.inclination == p.inclination and other.K is setup.K
    assert other.drag.coefficient != setup.drag.coefficient  # the drag law at that radius (frontal area, blockage)
    with pytest.raises(ConfigError, match="pipe_radius"):
        far = _scenario("far", pipe_radius="1 m")
        scenario_setup(config, setup, _scenario_key(config, far), dynamics=done["dynamics"].payload,
                       drag=done["drag"].payload)


def test_a_turbulence_band_above_the_nyquist_frequency_names_the_key(loop):
    from inpipe_design.pipeline.simulate import simulate_scenarios

    config, done, setup = loop
    fast = _scenario("fast", {"kind": "turbulence", "rms": "0.05 N*m", "bandwidth": "150 Hz"})
    with pytest.raises(ConfigError, match=r"scenarios\.0\.disturbance\.bandwidth: 150 Hz .* Nyquist"):
        simulate_scenarios(config, setup, [fast])


def test_a_disturbance_made_by_set_without_its_kind_names_the_set_option():
    """A --set that creates a scenario's disturbance without its kind (found by the fuzz test): the one-line error
    names the --set option, not the design file's line."""
    from inpipe_design.config import load_config
    from inpipe_design.errors import ConfigError

    with pytest.raises(ConfigError) as info:
        load_config(None, ["scenarios.0.disturbance.axis=psi"])
    message = str(info.value)
    assert message.startswith("--set scenarios.0.disturbance.axis: ") and "disturbance.kind" in message
    assert "\n" not in message
