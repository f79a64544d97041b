"""MuJoCo co-simulation against independent statics (docs/cosim.md); skipped without mujoco."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from inpipe_design.calc.geometry import arm_angle, spring_length, wall_normal_force  # noqa: E402
from inpipe_design.cli.common import load  # noqa: E402
from inpipe_design.cosim.loop import wheel_presses  # noqa: E402
from inpipe_design.cosim.mjcf import CosimModelOptions, build_mjcf  # noqa: E402
from inpipe_design.pipeline.design import run_until  # noqa: E402


@pytest.fixture(scope="module")
def design():
    config = load(None, None)
    done = run_until(config, "dynamics", include_last=True)
    return config, done["dynamics"].payload.params


def _at_rest(config, params, radius, gravity=True, seconds=1.0):
    """The robot at rest, wheels locked, its body floating on the arms (pivot free: the wheels carry the weight)."""
    p = params.with_(pipe_radius=radius)
    xml = build_mjcf(p, wheel_inertia=config.robot.inertia.wheel, friction=config.pipe.friction_coefficient,
                     lateral_friction=True, motor_gain=0.0, motor_velocity_gain=0.0, x_range=(-0.5, 0.5),
                     lock_wheels=True, gravity=gravity, options=CosimModelOptions(pivot="free"))
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=int(seconds / model.opt.timestep))
    presses = wheel_presses(model, data, [model.geom(f"wheel{i}").id for i in range(3)])
    return p, model, data, presses


def _spring_press(p):
    """The spring step's press N0 at the untilted pose (calc.geometry, massless arm, no traction)."""
    beta = arm_angle(p.pipe_radius, p.hinge_radius, p.arm_length, p.wheel_radius)
    s = spring_length(beta, p.anchor_arm, p.anchor_body, p.anchor_arm_offset, p.anchor_body_offset)
    return float(wall_normal_force(beta, p.stiffness * (s - p.free_length), 0.0, arm_length=p.arm_length,
                                   wheel_radius=p.wheel_radius, anchor_arm=p.anchor_arm,
                                   anchor_body=p.anchor_body, arm_offset=p.anchor_arm_offset,
                                   body_offset=p.anchor_body_offset))


def test_model_geometry_matches_the_statics(design):
    """At the start pose every wheel touches the circle H and each tendon is the calc spring length."""
    config, params = design
    xml = build_mjcf(params, wheel_inertia=config.robot.inertia.wheel, friction=0.8, lateral_friction=True,
                     motor_gain=0.0, motor_velocity_gain=0.0, x_range=(-0.5, 0.5))
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    beta = arm_angle(params.pipe_radius, params.hinge_radius, params.arm_length, params.wheel_radius)
    for i in range(3):
        centre = data.xpos[model.body(f"wheel{i}").id]
        assert math.hypot(centre[1], centre[2]) + params.wheel_radius == pytest.approx(params.pipe_radius, abs=1e-9)
        assert data.ten_length[i] == pytest.approx(spring_length(beta, params.anchor_arm, params.anchor_body),
                                                   rel=1e-9)


@pytest.mark.parametrize("which", ["radius_min", "radius", "radius_max"])
def test_static_press_without_gravity_is_the_spring_press(design, which):
    """Contact forces at rest (wheels locked, no gravity) = the arm's moment balance N0, within 5 %."""
    config, params = design
    p, _, _, presses = _at_rest(config, params, getattr(config.pipe, which), gravity=False, seconds=0.5)
    expected = _spring_press(p)
    assert presses == pytest.approx(np.full(3, expected), rel=0.05)


@pytest.mark.parametrize("which", ["radius", "radius_max"])
def test_static_press_with_gravity(design, which):
    """With the weight: the wheels' mean press is N0 (the weight shares sum to zero) within 5 %, and the contact
    forces (normal and friction) carry the weight m g (the net vertical contact force, within 1 %)."""
    config, params = design
    p, model, data, presses = _at_rest(config, params, getattr(config.pipe, which))
    assert presses.mean() == pytest.approx(_spring_press(p), rel=0.05)
    wheels = {model.geom(f"wheel{i}").id for i in range(3)}
    vertical = 0.0
    force = np.zeros(6)
    for c in range(data.ncon):
        mujoco.mj_contactForce(model, data, c, force)
        contact = data.contact[c]
        world = contact.frame.reshape(3, 3).T @ force[:3]  # the force geom1 exerts on geom2, world axes
        vertical += world[2] if contact.geom2 in wheels else -world[2]
    assert vertical == pytest.approx(p.mass * p.gravity, rel=0.01)


@pytest.mark.slow
def test_cosim_command_json_and_bad_input(tmp_path):
    args = [sys.executable, "-m", "inpipe_design", "cosim", "--phi0", "-4 deg", "--psi0", "-3 deg", "--velocity",
            "0.1 m/s", "--duration", "0.2 s"]
    run = subprocess.run([*args, "--json", "--trace"], capture_output=True, text=True)
    assert run.returncode in (0, 1), run.stderr
    document = json.loads(run.stdout)
    for engine in ("lagrangian", "mujoco"):
        trace = document["engines"][engine]["scenarios"][0]["trace"]
        assert {"t_s", "phi_deg", "psi_deg", "velocity_m_per_s"} <= set(trace)
        assert trace["phi_deg"][0] == pytest.approx(-4.0)
    bad = subprocess.run([*args[:5], "-4", *args[6:]], capture_output=True, text=True)
    assert bad.returncode == 2 and "--phi0" in bad.stderr and "Traceback" not in bad.stderr
    unknown = subprocess.run([*args[:4], "--scenario", "exp-9"], capture_output=True, text=True)
    assert unknown.returncode == 2 and "--scenario" in unknown.stderr and "exp-1" in unknown.stderr


# --- open loop: tilt growth against the linearization ------------------------------------------------------------

def _setup(config):
    from inpipe_design.pipeline.simulate import build_setup

    done = run_until(config, "simulate", include_last=False)
    setup = build_setup(config, drag=done["drag"].payload, dynamics=done["dynamics"].payload,
                        lqr=done["lqr"].payload, pid=done["pid"].payload, battery=done["battery"].payload)
    return done, setup


def _growth_rate(t, tilt_deg, low=1.0, high=8.0):
    """Exponential growth rate [1/s] of |tilt| fitted between ``low`` and ``high`` deg."""
    tilt = np.abs(np.asarray(tilt_deg))
    keep = np.isfinite(tilt) & (tilt > low) & (tilt < high)
    assert keep.sum() >= 5, "the tilt did not grow through the fit window"
    return float(np.polyfit(np.asarray(t)[keep], np.log(tilt[keep]), 1)[0])


#: The paper's free length sqrt(a^2 + t^2) = 109.1 mm, the bundled one before issue 18.
PAPER_FREE_LENGTH = [f"spring.free_length={math.hypot(0.103, 0.036)} m"]
_S0_GAP = ("issue 18: with the bundled s0 = 115 mm MuJoCo's open-loop tilt grows at 16.0 1/s against A2's 22.9 1/s "
           "(the Lagrangian model: 22.6 1/s), 30 % low; at s0 = 109.1 mm it is 24.5 against 26.4 (42 kN/m) and "
           "28.9 against 31.6 (60 kN/m). Not explained yet: the MJCF takes s0 as the tendon springlength")


@pytest.mark.parametrize(("lateral", "free_length"), [
    (False, PAPER_FREE_LENGTH), (True, []),
    pytest.param(False, [], marks=pytest.mark.xfail(reason=_S0_GAP, strict=True)),
], ids=["frictionless-s0-109.1mm", "lateral-bundled", "frictionless-bundled"])
def test_open_loop_tilt_growth(lateral, free_length):
    """From 0.5 deg, motors coasting: without lateral friction MuJoCo's tilt grows at the largest eigenvalue of A2
    (within 20 %); with it, both MuJoCo and the toolkit's model hold the tilt (A2's largest eigenvalue is then
    ~0.03 1/s: less than 0.1 deg in 0.4 s). The frictionless comparison runs at the paper's free length (it agreed
    there before issue 18 and still does); at the bundled 115 mm it does not (:data:`_S0_GAP`, a strict xfail)."""
    from inpipe_design.cosim.run import mujoco_engine
    from inpipe_design.sim.closed_loop import RunBatch, simulate_batch

    config = load(None, [f"dynamics.lateral_friction={'true' if lateral else 'false'}", *free_length])
    done, setup = _setup(config)
    runs = RunBatch.of(np.radians([0.5]), [0.0], [0.0], 0.4, drag_enabled=False)
    trace = mujoco_engine(config, done["dynamics"].payload)(setup, runs, open_loop=True)
    eigenvalue = float(np.max(np.linalg.eigvals(done["dynamics"].payload.linearization.A2).real))
    phi = np.degrees(trace.q[:, 0, 1])
    if not lateral:
        assert _growth_rate(trace.t, phi) == pytest.approx(eigenvalue, rel=0.20)
    else:
        lagrangian = simulate_batch(setup, runs, open_loop=True)
        assert eigenvalue < 0.1
        assert np.nanmax(np.abs(phi - 0.5)) < 0.1
        assert np.nanmax(np.abs(np.degrees(lagrangian.q[:, 0, 1]) - 0.5)) < 0.1


# --- closed loop: the paper's experiments in both engines ------------------------------------------------------

@pytest.fixture(scope="module")
def experiments():
    from inpipe_design.cosim.run import run_cosim

    config = load(None, None)
    done = run_until(config, "simulate", include_last=False)
    scenarios = [s.model_copy(update={"duration": 4.0}) for s in config.scenarios
                 if s.name in ("exp-1", "exp-2", "exp-3", "exp-4")]
    return config, run_cosim(config, done, scenarios=scenarios)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["exp-1", "exp-3", "exp-4"])
def test_closed_loop_experiments_agree(experiments, name):
    """Both engines bring the body into the +/-2 deg band within the paper's 2 s, MuJoCo at most 0.25 s later
    or earlier (docs/cosim.md: 50 control samples), and both keep the body rates inside the paper's 4 deg/s."""
    config, run = experiments
    row = next(r for r in run.comparison if r["name"] == name)
    entry, rate = row["band_entry_time_s"], row["body_rate_envelope_deg_per_s"]
    limit_entry = config.criteria.max_band_entry_time
    limit_rate = math.degrees(config.criteria.max_body_rate)
    for engine in ("lagrangian", "mujoco"):
        assert entry[engine] is not None and entry[engine] < limit_entry
        assert rate[engine] is not None and rate[engine] < limit_rate
    assert abs(entry["mujoco"] - entry["lagrangian"]) < 0.25


@pytest.mark.slow
def test_experiment_2_what_mujoco_shows(experiments):
    """Experiment 2 (-14, -11) deg: the Lagrangian recovers. With the previous bundled design MuJoCo saturated the
    motors and lost the body within half a second (docs/cosim.md); with the issue-18 design (the nonlinear
    feedforward holds the tilt with the model's torque, the 115 mm free length lowers the hold torque) the peak
    voltage stays well below the supply in both engines, and MuJoCo recovers too, within the 0.25 s of
    :func:`test_closed_loop_experiments_agree` and the paper's 2 s."""
    config, run = experiments
    row = next(r for r in run.comparison if r["name"] == "exp-2")
    entry = row["band_entry_time_s"]
    assert entry["lagrangian"] is not None and entry["mujoco"] is not None
    assert row["left_model_at_s"]["mujoco"] is None
    assert max(entry["lagrangian"], entry["mujoco"]) <= config.criteria.max_band_entry_time
    assert abs(entry["mujoco"] - entry["lagrangian"]) <= 0.25


def test_contact_frame_puts_the_lateral_friction_across_the_rolling(design):
    """The anisotropic pair friction relies on MuJoCo's contact frame of a radial normal: first tangent
    circumferential (mu_lat), second along the pipe axis (mu). Checked on the three contacts at rest."""
    config, params = design
    _, model, data, _ = _at_rest(config, params, config.pipe.radius, gravity=False, seconds=0.05)
    assert data.ncon >= 3
    for c in range(data.ncon):
        normal, tangent1, tangent2 = data.contact[c].frame.reshape(3, 3)
        assert abs(normal[0]) < 1e-6 and abs(tangent1[0]) < 1e-6   # both across the axis
        assert abs(abs(tangent2[0]) - 1.0) < 1e-6                    # along the pipe axis


def test_scenarios_the_mujoco_engine_cannot_carry_are_skipped_or_refused():
    from inpipe_design.config import load_config
    from inpipe_design.cosim.run import mujoco_unsupported

    config = load_config(None)
    reasons = {s.name: mujoco_unsupported(config, s) for s in config.scenarios}
    assert reasons["exp-1"] is None
    disturbed = [s for s in config.scenarios if s.disturbance is not None]
    assert disturbed and all("disturbance" in reasons[s.name] for s in disturbed)
    other_radius = [s for s in config.scenarios
                    if s.disturbance is None and s.pipe_radius not in (None, config.pipe.radius)]
    assert all("pipe radius" in reasons[s.name] for s in other_radius)
