"""Lateral (circumferential) wheel-wall friction (issue 11, item 3; docs/model.md, section 7b).

Independent checks: the slip Jacobian against finite differences of the contact's circumferential position
(numpy rotations and arm angles by root bracketing, no generated code), the friction power and the energy of a
free tilt motion, mu -> 0 against the frictionless model, the linearized damping against finite differences of
the nonlinear right-hand side and against the hand formula at the upright pose.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from inpipe_design.dynamics.friction import friction_damping_matrix, lateral_friction_force
from inpipe_design.dynamics.model import load_model
from inpipe_design.dynamics.parameters import ModelParameters

FRICTIONLESS = ModelParameters(
    mass=2.0, body_transverse_inertia=0.012, body_axial_inertia=0.0025, wheel_inertia_effective=3.7e-4,
    wheel_damping=3e-4, stiffness=42000.0, free_length=math.hypot(0.103, 0.036), anchor_arm=0.103,
    anchor_body=0.036, hinge_radius=0.05, arm_length=0.21, wheel_radius=0.025, pipe_radius=7 * 0.0254,
    gravity=9.80665, inclination=0.0, com_offset=0.0)
FRICTION = FRICTIONLESS.with_(lateral_friction_coefficient=0.8, lateral_friction_velocity=0.01)
GAMMA = np.radians([90.0, 210.0, 330.0])


@pytest.fixture(scope="module")
def model():
    """The session's derived model (tests/conftest.py, ``derived_model_cache``)."""
    return load_model()


def _rotation(phi, psi):
    c1, s1, c2, s2 = math.cos(phi), math.sin(phi), math.cos(psi), math.sin(psi)
    return np.array([[c1, 0, s1], [0, 1, 0], [-s1, 0, c1]]) @ np.array([[c2, -s2, 0], [s2, c2, 0], [0, 0, 1]])


def _contact_angles(phi, psi, p: ModelParameters) -> np.ndarray:
    """Circumferential angle alpha_i of each contact (= of its wheel centre), arm angles by root bracketing."""
    rot = _rotation(phi, psi)
    angles = []
    for gamma in GAMMA:
        e_r = np.array([0.0, math.cos(gamma), math.sin(gamma)])

        def centre(beta, e_r=e_r):
            return rot @ (p.hinge_radius * e_r + p.arm_length * (math.cos(beta) * np.array([1.0, 0, 0])
                                                                  + math.sin(beta) * e_r))

        beta = brentq(lambda b: math.hypot(*centre(b)[1:]) - (p.pipe_radius - p.wheel_radius), 1e-9,
                      math.pi / 2 - 1e-9, xtol=1e-15)
        w = centre(beta)
        angles.append(math.atan2(w[2], w[1]))
    return np.array(angles)


def _slip_jacobian_fd(phi, psi, p: ModelParameters, h=1e-6) -> np.ndarray:
    """J_c,i,k = (H - R_w) d alpha_i / dq_k + R_w (roll about the pipe axis per unit rate of q_k)."""
    jac = np.zeros((3, 3))
    for k, (dphi, dpsi) in ((1, (h, 0.0)), (2, (0.0, h))):
        d_alpha = (_contact_angles(phi + dphi, psi + dpsi, p) - _contact_angles(phi - dphi, psi - dpsi, p)) / (2 * h)
        d_rot = (_rotation(phi + dphi, psi + dpsi) - _rotation(phi - dphi, psi - dpsi)) / (2 * h)
        omega = d_rot @ _rotation(phi, psi).T           # skew matrix of the angular velocity per unit rate
        jac[:, k] = (p.pipe_radius - p.wheel_radius) * d_alpha + p.wheel_radius * omega[2, 1]
    return jac


def _raw(model, state, p, tau=(0.0, 0.0, 0.0)):
    beta = np.array(model.arm_angles(state[2], state[4], p))
    out = model.dynamics_batch(np.asarray(state[0::2])[None], np.asarray(state[1::2])[None], beta[None],
                               np.asarray(tau, float)[None], np.zeros(1), p)
    values = [float(np.asarray(v).ravel()[0]) for v in out]
    return beta, values


@pytest.mark.parametrize("phi,psi", [(0.0, 0.0), (0.12, -0.08), (-0.2, 0.15), (0.05, 0.25)])
def test_slip_jacobian_matches_finite_differences_of_the_contact_position(model, phi, psi):
    _, values = _raw(model, np.array([0.3, 0.0, phi, 0.0, psi, 0.0]), FRICTION)
    generated = np.array(values[21:30]).reshape(3, 3)
    np.testing.assert_allclose(generated, _slip_jacobian_fd(phi, psi, FRICTION), atol=2e-8)
    assert np.all(generated[:, 0] == 0.0)  # an axial motion slides no wheel sideways


def test_slip_jacobian_at_the_upright_pose_matches_the_hand_result(model):
    """Pitch moves wheel i's centre (l cos(beta0) ahead of the pivot) by -X phi vertically, yaw by +X psi
    sideways, so v_c,i = -X (cos(gamma_i) phidot + sin(gamma_i) psidot) with X = l cos(beta0)."""
    p = FRICTION
    lin = model.linearize(p)
    x_arm = p.arm_length * math.cos(math.asin((p.pipe_radius - p.hinge_radius - p.wheel_radius) / p.arm_length))
    expected = np.column_stack([np.zeros(3), -x_arm * np.cos(GAMMA), -x_arm * np.sin(GAMMA)])
    np.testing.assert_allclose(lin.slip_jacobian, expected, atol=1e-12)


def test_friction_never_does_positive_work_and_is_bounded(model):
    rng = np.random.default_rng(11)
    for _ in range(200):
        state = np.array([rng.normal(), rng.normal(0, 0.3), rng.uniform(-0.2, 0.2), rng.normal(0, 0.5),
                          rng.uniform(-0.2, 0.2), rng.normal(0, 0.5)])
        tau = rng.normal(0, 0.5, 3)
        p = FRICTION.with_(lateral_friction_velocity=float(rng.choice([1e-3, 1e-2, 1e-1])))
        forces = model.wheel_forces(state, tau, 0.0, p)
        power = float(forces.lateral_N @ forces.slip_velocity_m_per_s)
        assert power <= 0.0
        # the generalized force does the same work: Q . qdot = sum_i F_i v_c,i
        beta, values = _raw(model, state, p, tau)
        slip_jac = np.array(values[21:30]).reshape(3, 3)
        qd = state[1::2]
        assert float((slip_jac.T @ forces.lateral_N) @ qd) == pytest.approx(power, rel=1e-12, abs=1e-15)
        # |F_i| <= mu N_i^+ with N_i from the rolling traction (tau - c_w theta') / R_w
        speed = np.array(values[9:18]).reshape(3, 3) @ qd
        press = model.normal_forces(beta, (tau - p.wheel_damping * speed) / p.wheel_radius, p)
        assert np.all(np.abs(forces.lateral_N) <= p.lateral_friction_coefficient * np.maximum(press, 0.0) + 1e-12)


def test_law_limits_and_lifted_wheel():
    force = lateral_friction_force(np.array([-1.0, 0.0, 1e-4, 5.0]), np.array([10.0, 10.0, 10.0, -3.0]), 0.5, 0.01)
    assert force[0] == pytest.approx(5.0, rel=1e-12)        # sliding: mu N against the slip
    assert force[1] == 0.0
    assert force[2] == pytest.approx(-0.5 * 10.0 * math.tanh(0.01), rel=1e-12)
    assert force[3] == 0.0                                   # a lifted wheel (N < 0) has no friction


def _energy(model, state, p):
    """T + V: 1/2 qdot^T M qdot + spring energies (horizontal pipe, centre of mass on the pivot: no gravity term)."""
    beta, values = _raw(model, state, p)
    m00, m01, m02, m11, m12, m22 = values[:6]
    mass = np.array([[m00, m01, m02], [m01, m11, m12], [m02, m12, m22]])
    qd = state[1::2]
    s = np.sqrt(p.anchor_arm**2 + p.anchor_body**2 + 2 * p.anchor_arm * p.anchor_body * np.cos(beta))
    return 0.5 * qd @ mass @ qd + float(np.sum(0.5 * p.stiffness * (s - p.free_length) ** 2))


@pytest.mark.slow
@pytest.mark.parametrize("v_reg", [0.01, 0.05])
def test_free_tilt_motion_loses_the_friction_work(model, v_reg):
    """Open loop, no torques, no wheel damping: without the friction T + V is conserved; with it, T + V falls
    by exactly the friction's work int sum_i F_i v_c,i dt (integrated along the same solution)."""
    start = np.array([0.0, 0.05, 0.03, 0.4, -0.02, -0.3])
    for p, friction in ((FRICTIONLESS.with_(wheel_damping=0.0), False),
                        (FRICTION.with_(wheel_damping=0.0, lateral_friction_velocity=v_reg), True)):

        def rhs(_t, y, p=p):
            state = y[:6]
            forces = model.wheel_forces(state, (0.0, 0.0, 0.0), 0.0, p)
            return np.append(model.rhs(state, (0.0, 0.0, 0.0), 0.0, p),
                             forces.lateral_N @ forces.slip_velocity_m_per_s)

        sol = solve_ivp(rhs, (0.0, 0.05), np.append(start, 0.0), method="Radau", rtol=1e-10, atol=1e-12)
        assert sol.success
        e0, e1 = _energy(model, start, p), _energy(model, sol.y[:6, -1], p)
        work = sol.y[6, -1]
        if friction:
            assert work < -1e-3 and e1 < e0
            assert e1 - e0 == pytest.approx(work, rel=1e-5)
        else:
            assert work == 0.0
            assert e1 == pytest.approx(e0, rel=1e-9)


def test_zero_friction_recovers_the_frictionless_model(model):
    rng = np.random.default_rng(3)
    states = np.column_stack([rng.normal(0, 1, 40), rng.normal(0, 0.3, 40), rng.uniform(-0.2, 0.2, 40),
                              rng.normal(0, 0.5, 40), rng.uniform(-0.2, 0.2, 40), rng.normal(0, 0.5, 40)])
    tau = rng.normal(0, 0.3, (40, 3))
    force = rng.normal(0, 5, 40)
    off = model.rhs_batch(states, tau, force, FRICTION.with_(lateral_friction_coefficient=0.0))
    # The frictionless model: M^-1 F straight from the generated terms, as before the friction existed.
    beta = model.arm_angles_batch(states[:, 2], states[:, 4], FRICTIONLESS)
    out = model.dynamics_batch(states[:, 0::2], states[:, 1::2], beta, tau, force, FRICTIONLESS)
    m = [np.broadcast_to(np.asarray(v, float), (40,)) for v in out[:9]]
    c00, c01, c02 = m[3] * m[5] - m[4] ** 2, m[2] * m[4] - m[1] * m[5], m[1] * m[4] - m[2] * m[3]
    mass = np.stack([np.stack([m[0], m[1], m[2]], -1), np.stack([m[1], m[3], m[4]], -1),
                     np.stack([m[2], m[4], m[5]], -1)], -2)
    expected = np.linalg.solve(mass, np.stack(m[6:9], -1)[..., None])[..., 0]
    assert np.all(np.isfinite(c00 + c01 + c02))
    np.testing.assert_allclose(off[:, 1::2], expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(off, model.rhs_batch(states, tau, force, FRICTIONLESS))
    # mu -> 0 continuously: the difference shrinks linearly with mu
    for mu in (1e-6, 1e-9):
        small = model.rhs_batch(states, tau, force, FRICTION.with_(lateral_friction_coefficient=mu))
        assert np.max(np.abs(small - off)) < 1e6 * mu
    lin_off, lin_zero = model.linearize(FRICTIONLESS), model.linearize(FRICTION.with_(lateral_friction_coefficient=0))
    np.testing.assert_array_equal(lin_zero.A, lin_off.A)
    np.testing.assert_array_equal(lin_zero.friction_damping_matrix, 0.0)


def test_batch_and_scalar_rhs_agree_with_friction(model):
    rng = np.random.default_rng(8)
    states = rng.normal(scale=0.05, size=(32, 6))
    tau = rng.normal(scale=0.2, size=(32, 3))
    force = rng.normal(scale=5.0, size=32)
    p = FRICTION.with_(inclination=0.2, com_offset=0.03)
    batch = model.rhs_batch(states, tau, force, p)
    for i in (0, 9, 31):
        np.testing.assert_allclose(batch[i], model.rhs(states[i], tau[i], force[i], p), rtol=1e-11, atol=1e-11)


def _fd_rate_jacobian(model, p, h):
    cols = []
    for k in (1, 3, 5):
        e = np.zeros(6)
        e[k] = h
        cols.append((model.rhs(e, (0.0, 0.0, 0.0), 0.0, p) - model.rhs(-e, (0.0, 0.0, 0.0), 0.0, p)) / (2 * h))
    return np.stack(cols, axis=1)


@pytest.mark.parametrize("v_reg", [0.01, 0.001])
def test_linearized_friction_damping_matches_finite_differences(model, v_reg):
    p = FRICTION.with_(lateral_friction_velocity=v_reg)
    lin = model.linearize(p)
    # rates far below v_reg / X: the regularized law is linear there
    fd = _fd_rate_jacobian(model, p, h=1e-5 * v_reg)
    np.testing.assert_allclose(lin.A[:, 1::2], fd, atol=1e-6 * np.abs(lin.A).max())
    off = model.linearize(FRICTIONLESS)
    np.testing.assert_allclose(lin.A_without_friction, off.A, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(lin.A[:, 0::2], off.A[:, 0::2], rtol=1e-12, atol=1e-12)  # angle columns unchanged
    np.testing.assert_allclose(lin.B, off.B, rtol=1e-12, atol=1e-12)


def test_friction_damping_matches_the_hand_formula(model):
    """c_phi = (mu X^2 / v_reg) sum_i N_i cos^2(gamma_i), c_psi = (mu X^2 / v_reg) sum_i N_i sin^2(gamma_i); the
    press N_i from the spring step's statics: K (s - s0) d / (l cos(beta0)) - share_i m g."""
    p = FRICTION
    lin = model.linearize(p)
    b0 = math.asin((p.pipe_radius - p.hinge_radius - p.wheel_radius) / p.arm_length)
    s = math.sqrt(p.anchor_arm**2 + p.anchor_body**2 + 2 * p.anchor_arm * p.anchor_body * math.cos(b0))
    d = p.anchor_arm * p.anchor_body * math.sin(b0) / s
    press = p.stiffness * (s - p.free_length) * d / (p.arm_length * math.cos(b0)) - np.array(
        p.weight_share) * p.mass * p.gravity
    np.testing.assert_allclose(lin.normal_force_N, press, rtol=1e-12)
    gain = p.lateral_friction_coefficient * (p.arm_length * math.cos(b0)) ** 2 / p.lateral_friction_velocity
    expected = np.diag([0.0, gain * press @ np.cos(GAMMA) ** 2, gain * press @ np.sin(GAMMA) ** 2])
    np.testing.assert_allclose(lin.friction_damping_matrix, expected, atol=1e-9 * expected.max())
    np.testing.assert_allclose(friction_damping_matrix(lin.slip_jacobian, press, 0.8, 0.01), expected,
                               atol=1e-9 * expected.max())
    # damped A2: phiddot = a phi - c phidot with c = c_phi / M + the wheel damping's share (A2 without friction);
    # the growth rate is the positive root of s^2 + c s - a = 2 a / (c + sqrt(c^2 + 4 a))
    a, m_tilt = lin.A2_without_friction[1, 0], lin.mass_matrix[1, 1]
    c = expected[1, 1] / m_tilt - lin.A2_without_friction[1, 1]
    growth = 2 * a / (c + math.sqrt(c * c + 4 * a))
    assert np.max(np.linalg.eigvals(lin.A2[:2, :2]).real) == pytest.approx(growth, rel=1e-8)
    assert 0.0 < growth < 0.05 < np.max(np.linalg.eigvals(lin.A2_without_friction).real)


def test_config_switch_reaches_the_model_parameters(paper_config):
    from inpipe_design.config.loader import load_config

    # The schema's default is on (configs/paper.yaml turns it off, with its reason).
    from inpipe_design.config.schema_dynamics import Dynamics
    from inpipe_design.errors import ConfigError
    from inpipe_design.pipeline.design import run_until

    assert Dynamics().lateral_friction is True
    paper_config = load_config(None, ["dynamics.lateral_friction=true"])
    assert paper_config.dynamics.lateral_friction_velocity == pytest.approx(0.01)
    on = run_until(paper_config, "dynamics")["dynamics"].payload.params
    assert on.lateral_friction_coefficient == paper_config.pipe.friction_coefficient == 0.8
    off_config = load_config(None, ["dynamics.lateral_friction=false", "dynamics.lateral_friction_velocity=2 cm/s"])
    off = run_until(off_config, "dynamics")["dynamics"].payload.params
    assert off.lateral_friction_coefficient == 0.0 and off.lateral_friction_velocity == pytest.approx(0.02)
    for bad in ("0 m/s", "0.01"):
        with pytest.raises(ConfigError, match="lateral_friction_velocity"):
            load_config(None, [f"dynamics.lateral_friction_velocity={bad}"])
