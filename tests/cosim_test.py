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
from inpipe_design.cosim.mjcf import build_mjcf  # noqa: E402
from inpipe_design.pipeline.design import run_until  # noqa: E402


@pytest.fixture(scope="module")
def design():
    config = load(None, None)
    done = run_until(config, "dynamics", include_last=True)
    return config, done["dynamics"].payload.params


def _at_rest(config, params, radius, gravity=True, seconds=1.0):
    p = params.with_(pipe_radius=radius)
    xml = build_mjcf(p, wheel_inertia=config.robot.inertia.wheel, friction=config.pipe.friction_coefficient,
                     lateral_friction=True, motor_gain=0.0, motor_velocity_gain=0.0, x_range=(-0.5, 0.5),
                     lock_wheels=True, gravity=gravity)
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
    vertical = 0.0
    force = np.zeros(6)
    for c in range(data.ncon):
        mujoco.mj_contactForce(model, data, c, force)
        frame = data.contact[c].frame.reshape(3, 3)
        world = frame.T @ force[:3]  # on geom2 (the wheel: walls come first)
        vertical += world[2] if data.contact[c].geom2 >= 96 else -world[2]
    assert abs(vertical) == pytest.approx(p.mass * p.gravity, rel=0.01)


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
