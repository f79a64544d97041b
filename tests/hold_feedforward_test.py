"""The nonlinear tilt feedforward (``control.trajectory.tilt_feedforward: nonlinear``) against independent methods.

1. Virtual work at a static tilt: at rest (qdot = qddot = 0) the Euler-Lagrange equations reduce to
   sum_i tau_i dtheta_i/dq = dV/dq, V the spring and gravity potential, theta_i = (x + X_i(q)) / R_w. Here V and X_i
   are the kinematics' expressions (dynamics.kinematics) lambdified on their own, the arm angles beta_i(phi, psi)
   found by bracketing the wall contact g_i = 0 (scipy brentq), and every derivative is a central finite
   difference: none of the generated mass matrix, forcing, implicit derivatives or Jacobian is used.
2. Small tilt: the hold torque must approach the linear B2^+ (-A2 x2) of eq 19 (rows phidot', psidot'), with a
   relative difference that shrinks in proportion to the tilt (the linear one is the first-order term).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from scipy.optimize import brentq

from inpipe_design.dynamics import kinematics as kin
from inpipe_design.dynamics.symbols import ARM_ANGLES, ARM_TRIG, PARAMETERS, TRIG, phi, psi, x
from inpipe_design.errors import ConfigError
from inpipe_design.sim.mechanics import tilt_feedforward

TILTS_DEG = [(-12.5, 0.0), (-12.5, 7.5), (10.0, 10.0), (-14.0, -11.0), (4.0, -6.0)]


@pytest.fixture(scope="module")
def design():
    from inpipe_design.config import load_config
    from inpipe_design.pipeline.design import run_until

    config = load_config(None)
    done = run_until(config, "lqr")
    return done["dynamics"].payload.params, done["lqr"].payload


@pytest.fixture(scope="module")
def energy():
    """(V, X_1..3, g_1..3) as numpy functions of (x, phi, psi, beta1, beta2, beta3, *parameters)."""
    trig = {s: f(a) for a, (c, s_) in TRIG.items() for s, f in ((c, sp.cos), (s_, sp.sin))}
    trig |= {s: f(b) for b, (c, s_) in ARM_TRIG.items() for s, f in ((c, sp.cos), (s_, sp.sin))}
    p = PARAMETERS
    springs = sum(sp.Rational(1, 2) * p["stiffness"] * (kin.spring_length(*ARM_TRIG[b]) - p["free_length"]) ** 2
                  for b in ARM_ANGLES)
    com = kin.com_position()
    gravity = p["mass"] * p["gravity"] * (sp.sin(p["inclination"]) * com[0] + sp.cos(p["inclination"]) * com[2])
    args = (x, phi, psi, *ARM_ANGLES, *PARAMETERS.values())
    make = lambda e: sp.lambdify(args, sp.sympify(e).xreplace(trig), "math")  # noqa: E731
    return (make(springs + gravity), [make(kin.contact_axial_position(i)) for i in range(3)],
            [make(kin.wall_residual(i)) for i in range(3)])


def _arm_angles(walls, tilt, values):
    upright = math.asin((values.pipe_radius - values.hinge_radius - values.wheel_radius) / values.arm_length)
    betas = []
    for i, wall in enumerate(walls):
        def g(b, i=i, wall=wall):
            trial = [upright] * 3
            trial[i] = b
            return wall(0.0, *tilt, *trial, *values.values())
        betas.append(brentq(g, upright - 0.4, min(upright + 0.4, math.pi / 2 - 1e-9), xtol=1e-15, rtol=1e-15))
    return betas


def _virtual_work_torque(energy, params, tilt):
    """Torques from sum_i tau_i dtheta_i/dq = dV/dq by central differences (module docstring)."""
    potential, axial, walls = energy
    values = params.values()
    h = 1e-5

    def at(q):
        betas = _arm_angles(walls, q[1:], params)
        return potential(*q, *betas, *values), [a(*q, *betas, *values) for a in axial]

    grad_v, jac = np.zeros(3), np.zeros((3, 3))
    jac[:, 0] = 1 / params.wheel_radius
    grad_v[0] = (at([h, *tilt])[0] - at([-h, *tilt])[0]) / (2 * h)
    for k in (1, 2):
        up, down = np.array([0.0, *tilt]), np.array([0.0, *tilt])
        up[k] += h
        down[k] -= h
        (v_up, x_up), (v_down, x_down) = at(up), at(down)
        grad_v[k] = (v_up - v_down) / (2 * h)
        jac[:, k] = (np.array(x_up) - np.array(x_down)) / (2 * h) / params.wheel_radius
    return np.linalg.solve(jac.T, grad_v)


def _hold(params, tilts_rad):
    from inpipe_design.sim.mechanics import mechanics_from_parameters

    feedforward = tilt_feedforward(mechanics_from_parameters(params))
    ref = np.array([[p, 0.0, s, 0.0] for p, s in tilts_rad])
    return feedforward(ref, np.zeros_like(ref))


def test_static_hold_balances_the_potential_by_virtual_work(design, energy):
    params, _ = design
    tilts = [(math.radians(p), math.radians(s)) for p, s in TILTS_DEG]
    mine = _hold(params, tilts)
    for tilt, tau in zip(tilts, mine, strict=True):
        theirs = _virtual_work_torque(energy, params, tilt)
        np.testing.assert_allclose(tau, theirs, rtol=1e-6, atol=1e-6 * np.max(np.abs(theirs)))
        assert abs(tau.sum()) < 1e-9 * np.max(np.abs(tau))  # x row: no net axial force (level pipe)


def test_small_tilt_hold_approaches_the_linear_feedforward(design):
    params, lqr = design
    rows = [1, 3]
    pinv = np.linalg.pinv(np.asarray(lqr.B)[rows, :])
    errors = []
    for scale in (0.2, 0.1, 0.05):  # tilts of 0.23, 0.12, 0.06 deg
        tilt = (math.radians(-1.0 * scale), math.radians(0.6 * scale))
        x2 = np.array([tilt[0], 0.0, tilt[1], 0.0])
        linear = pinv @ (-(np.asarray(lqr.A) @ x2))[rows]
        hold = _hold(params, [tilt])[0]
        errors.append(np.linalg.norm(hold - linear) / np.linalg.norm(linear))
    assert errors[-1] < 2e-3  # at a tilt of 0.06 deg
    # first order: halving the tilt halves the relative difference
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.1)
    assert errors[1] / errors[2] == pytest.approx(2.0, rel=0.1)


def test_the_controller_uses_the_given_feedforward():
    from inpipe_design.control.combined import CombinedController, tilt_reference
    from inpipe_design.control.pid import PidGains

    seen = []

    def feedforward(ref, rate):
        seen.append((ref.copy(), rate.copy()))
        return np.full(ref.shape[:-1] + (3,), 0.25)

    gains = PidGains(kp=1.0, ki=0.0, kd=0.0, sample_time=5e-3, output_limit=10.0)
    controller = CombinedController(K=np.ones((3, 4)), pid_gains=gains, wheel_radius=0.025, armature_resistance=1.0,
                                    torque_per_amp=1.0, acceleration=0.1, shape=(2,), A2=np.eye(4), B2=np.ones((4, 3)),
                                    tilt_time=1.0, feedforward=feedforward)
    start = np.array([[0.2, 0.0, -0.1, 0.0], [0.1, 0.0, 0.0, 0.0]])
    torque = controller.stabilizer_torque(0.0, start)
    np.testing.assert_allclose(torque, 0.25)  # on the reference at t = 0: the LQR adds nothing
    ref, rate = tilt_reference(0.0, start, 1.0)
    np.testing.assert_allclose(seen[0][0], ref)
    np.testing.assert_allclose(seen[0][1], rate)


def test_config_key_reaches_the_closed_loop():
    from inpipe_design.config import load_config
    from inpipe_design.pipeline.design import run_until
    from inpipe_design.pipeline.simulate import build_setup
    from inpipe_design.sim.closed_loop import RunBatch, SampledController

    # issue 18: the bundled design (configs/paper.yaml) sets both options; the schema's defaults stay the paper's
    # linear eq-19 feedforward and eq-25 speed, so both values are checked to reach the loop from the config
    bundled = load_config(None)
    assert (bundled.control.trajectory.tilt_feedforward, bundled.sensors.encoder.speed_method) == ("nonlinear", "mt")
    for options, expected in ((["control.trajectory.tilt_feedforward=nonlinear", "sensors.encoder.speed_method=mt"],
                               ("nonlinear", "mt")),
                              (["control.trajectory.tilt_feedforward=linear",
                                "sensors.encoder.speed_method=last_period"], ("linear", "last_period"))):
        config = load_config(None, options)
        done = run_until(config, "simulate", include_last=False)
        setup = build_setup(config, drag=done["drag"].payload, dynamics=done["dynamics"].payload,
                            lqr=done["lqr"].payload, pid=done["pid"].payload, battery=done["battery"].payload)
        assert (setup.tilt_feedforward, setup.encoder_speed_method) == expected
        loop = SampledController(setup, RunBatch.of([math.radians(-12.5)], [0.0], 0.1, 1.0), steps=10)
        assert (loop.controller.feedforward is not None) == (expected[0] == "nonlinear")
        assert loop.encoders.method == expected[1]
    with pytest.raises(ConfigError, match="tilt_feedforward"):
        load_config(None, ["control.trajectory.tilt_feedforward=quadratic"])
