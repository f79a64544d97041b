"""The numeric model against independent methods: finite differences, a brute-force potential,
hand-derived B2 and tilt inertia, symmetry of the 120 deg design, and the spring step's statics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from inpipe_design.calc.spring import ArmGeometry, top_wheel_normal_force_available
from inpipe_design.dynamics import model as model_module
from inpipe_design.dynamics.model import load_model
from inpipe_design.dynamics.parameters import ModelParameters

PAPER_LIKE = ModelParameters(
    mass=2.0, body_transverse_inertia=0.012, body_axial_inertia=0.0025, wheel_inertia_effective=3.7e-4,
    wheel_damping=3e-4, stiffness=42000.0, free_length=math.hypot(0.103, 0.036), anchor_arm=0.103,
    anchor_body=0.036, hinge_radius=0.05, arm_length=0.21, wheel_radius=0.025, pipe_radius=7 * 0.0254,
    gravity=9.80665, inclination=0.0, com_offset=0.0)
TILTED = PAPER_LIKE.with_(inclination=0.3, com_offset=0.04, wheel_damping=2e-3)


@pytest.fixture(scope="module")
def model():
    """The session's derived model (tests/conftest.py, ``derived_model_cache``)."""
    return load_model()


def _fd_jacobian(fun, z0, h=1e-6):
    cols = []
    for k in range(z0.size):
        e = np.zeros_like(z0)
        e[k] = h
        cols.append((fun(z0 + e) - fun(z0 - e)) / (2 * h))
    return np.stack(cols, axis=1)


@pytest.mark.parametrize("params", [PAPER_LIKE, TILTED], ids=["paper", "inclined-offset"])
def test_symbolic_A_B_match_finite_differences_of_f(model, params):
    lin = model.linearize(params)
    a_fd = _fd_jacobian(lambda z: model.rhs(z, (0.0, 0.0, 0.0), 0.0, params), np.zeros(6))
    b_fd = _fd_jacobian(lambda u: model.rhs(np.zeros(6), u[:3], u[3], params), np.zeros(4), h=1e-4)
    scale = np.abs(lin.A).max()
    np.testing.assert_allclose(lin.A, a_fd, atol=1e-6 * scale)
    np.testing.assert_allclose(lin.B, b_fd, atol=1e-6 * np.abs(lin.B).max())
    np.testing.assert_allclose(lin.A2, a_fd[2:, 2:], atol=1e-6 * scale)


def _brute_force_potential(phi, psi, p: ModelParameters):
    """Spring energy with each arm angle found by root bracketing on |W_perp| = H - R_w (numpy matrices)."""
    c1, s1, c2, s2 = math.cos(phi), math.sin(phi), math.cos(psi), math.sin(psi)
    rot = np.array([[c1, 0, s1], [0, 1, 0], [-s1, 0, c1]]) @ np.array([[c2, -s2, 0], [s2, c2, 0], [0, 0, 1]])
    total = 0.0
    for gamma in np.radians([90.0, 210.0, 330.0]):
        e_r = np.array([0.0, math.cos(gamma), math.sin(gamma)])

        def gap(beta, e_r=e_r):
            w = rot @ (p.hinge_radius * e_r + p.arm_length * (math.cos(beta) * np.array([1.0, 0, 0])
                                                               + math.sin(beta) * e_r))
            return math.hypot(w[1], w[2]) - (p.pipe_radius - p.wheel_radius)

        beta = brentq(gap, 1e-9, math.pi / 2 - 1e-9, xtol=1e-15)
        s = math.sqrt(p.anchor_arm**2 + p.anchor_body**2 + 2 * p.anchor_arm * p.anchor_body * math.cos(beta))
        total += 0.5 * p.stiffness * (s - p.free_length) ** 2
    return total


@pytest.mark.parametrize("radius_in", [4.5, 7.0, 11.0])
def test_tilt_stiffness_matches_brute_force_potential(model, radius_in):
    p = PAPER_LIKE.with_(pipe_radius=radius_in * 0.0254)
    h = 2e-4
    v = _brute_force_potential
    k_phi = (v(h, 0, p) - 2 * v(0, 0, p) + v(-h, 0, p)) / h**2
    k_psi = (v(0, h, p) - 2 * v(0, 0, p) + v(0, -h, p)) / h**2
    k = model.linearize(p).stiffness_matrix
    assert k[1, 1] == pytest.approx(k_phi, rel=2e-4, abs=1e-3)
    assert k[2, 2] == pytest.approx(k_psi, rel=2e-4, abs=1e-3)


def test_paper_design_unstable_in_its_test_pipe_and_stable_in_the_largest(model):
    """Paper section IV: 'inherently unstable' in the 14 in pipe; the sign follows the radius."""
    small = model.linearize(PAPER_LIKE)
    large = model.linearize(PAPER_LIKE.with_(pipe_radius=11 * 0.0254))
    assert small.tilt_stiffness_N_m_per_rad < 0 and np.max(np.linalg.eigvals(small.A2).real) > 0
    assert large.tilt_stiffness_N_m_per_rad > 0


def test_B2_and_tilt_inertia_match_hand_derivation(model):
    """At q = 0: dtheta_i/dphi = r_O sin(g_i)/R_w, dtheta_i/dpsi = -r_O cos(g_i)/R_w (docs/model.md, sec. 4);
    M_phiphi = I_t + m e_c^2 + I_e sum_i (dtheta_i/dphi)^2 = I_t + m e_c^2 + 1.5 I_e r_O^2 / R_w^2."""
    for p in (PAPER_LIKE, TILTED):
        lin = model.linearize(p)
        gam = np.radians([90.0, 210.0, 330.0])
        m_tilt = p.body_transverse_inertia + p.mass * p.com_offset**2 + 1.5 * p.wheel_inertia_effective * (
            p.hinge_radius / p.wheel_radius) ** 2
        assert lin.mass_matrix[1, 1] == pytest.approx(m_tilt, rel=1e-12)
        np.testing.assert_allclose(lin.B2[1], p.hinge_radius * np.sin(gam) / p.wheel_radius / m_tilt, rtol=1e-12,
                                   atol=1e-12)
        np.testing.assert_allclose(lin.B2[3], -p.hinge_radius * np.cos(gam) / p.wheel_radius / m_tilt, rtol=1e-12,
                                   atol=1e-9)
        m_axial = p.mass + 3 * p.wheel_inertia_effective / p.wheel_radius**2
        assert lin.mass_matrix[0, 0] == pytest.approx(m_axial, rel=1e-12)


def test_equal_torques_do_not_tilt_and_planes_decouple(model):
    lin = model.linearize(PAPER_LIKE)
    np.testing.assert_allclose(lin.B2 @ np.ones(3), 0.0, atol=1e-10)
    # Equal torques at a tilted, moving state still drive x but make no tilt acceleration from tau.
    state = np.array([0.0, 0.1, 0.0, 0.0, 0.0, 0.0])
    base = model.rhs(state, (0.0, 0.0, 0.0), 0.0, PAPER_LIKE)
    pushed = model.rhs(state, (0.2, 0.2, 0.2), 0.0, PAPER_LIKE)
    assert pushed[1] > base[1]
    np.testing.assert_allclose(pushed[[3, 5]], base[[3, 5]], atol=1e-9)
    for block in (lin.A2[0:2, 2:4], lin.A2[2:4, 0:2]):
        np.testing.assert_allclose(block, 0.0, atol=1e-9 * np.abs(lin.A2).max())
    np.testing.assert_allclose(lin.A2[0:2, 0:2], lin.A2[2:4, 2:4], rtol=1e-12)


def test_batch_rhs_equals_scalar_rhs(model):
    rng = np.random.default_rng(1)
    states = rng.normal(scale=0.05, size=(64, 6))
    tau = rng.normal(scale=0.1, size=(64, 3))
    force = rng.normal(scale=5.0, size=64)
    batch = model.rhs_batch(states, tau, force, TILTED)
    for i in (0, 17, 63):
        np.testing.assert_allclose(batch[i], model.rhs(states[i], tau[i], force[i], TILTED), rtol=1e-11, atol=1e-11)


def test_top_wheel_press_matches_spring_step_statics(model):
    """Quasi-static (drag balances the drive, no acceleration): the top wheel's normal force with the
    paper's all-weight-on-top assumption equals calc.spring.top_wheel_normal_force_available."""
    p = PAPER_LIKE.with_(wheel_damping=0.0, weight_share=(1.0, 0.0, 0.0))
    f_s = 6.0
    forces = model.wheel_forces(np.zeros(6), (f_s * p.wheel_radius,) * 3, -3 * f_s, p)
    np.testing.assert_allclose(forces.traction_N, f_s, rtol=1e-12)
    arm = ArmGeometry(p.hinge_radius, p.arm_length, p.wheel_radius, p.anchor_arm, p.anchor_body, p.free_length)
    expected = top_wheel_normal_force_available(p.pipe_radius, p.stiffness, f_s, p.mass, p.inclination, arm)
    assert forces.normal_N[0] == pytest.approx(float(expected), rel=1e-12)


def test_arm_cannot_reach_at_extreme_tilt(model):
    with pytest.raises(model_module.ModelDomainError):
        model.rhs(np.array([0.0, 0.0, 1.2, 0.0, 0.0, 0.0]), (0, 0, 0), 0.0, PAPER_LIKE)
    accelerations = model.rhs_batch(np.array([[0.0, 0.0, 1.2, 0.0, 0.0, 0.0]]), np.zeros(3), 0.0, PAPER_LIKE)[:, 1::2]
    assert np.isnan(accelerations).all()


@pytest.mark.parametrize("radius_in", [4.5, 7.0, 9.0, 11.0])
def test_tilt_stiffness_matches_closed_form(model, radius_in):
    """Hand result of docs/model.md section 5:
    k = 3/2 [K d^2 + F s'' + F d (l cos(b0)/(H - R_w) - r_O/(l cos(b0)))]."""
    p = PAPER_LIKE.with_(pipe_radius=radius_in * 0.0254)
    a, t, l_arm, r_o = p.anchor_arm, p.anchor_body, p.arm_length, p.hinge_radius
    b0 = math.asin((p.pipe_radius - r_o - p.wheel_radius) / l_arm)
    s = math.sqrt(a * a + t * t + 2 * a * t * math.cos(b0))
    d = a * t * math.sin(b0) / s
    tension = p.stiffness * (s - p.free_length)
    curvature = -a * t * math.cos(b0) / s - (a * t * math.sin(b0)) ** 2 / s**3
    c = math.cos(b0)
    k = 1.5 * (p.stiffness * d * d + tension * curvature
               + tension * d * (l_arm * c / (p.pipe_radius - p.wheel_radius) - r_o / (l_arm * c)))
    assert model.linearize(p).tilt_stiffness_N_m_per_rad == pytest.approx(k, rel=1e-10)


def _random_states(n, seed=3):
    rng = np.random.default_rng(seed)
    q = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-0.15, 0.15, n), rng.uniform(-0.15, 0.15, n)])
    return q, rng.uniform(-1.5, 1.5, (n, 3)), rng.uniform(-20, 20, n)


@pytest.mark.parametrize("per_element", [False, True], ids=["one-design", "batch-of-designs"])
def test_motion_batch_equals_the_full_generated_dynamics(model, per_element):
    """The closed loop's pruned, regrouped terms (motion_batch, motion_slip_batch) against the unpruned
    dynamics_batch, generated stage by stage: the same expressions, so equal to round-off."""
    n = 64
    q, qd, force = _random_states(n)
    params = TILTED.with_(lateral_friction_coefficient=0.4)
    if per_element:
        rng = np.random.default_rng(5)
        params = params.with_(mass=rng.uniform(1.5, 2.5, n), stiffness=rng.uniform(3e4, 5e4, n),
                              com_offset=rng.uniform(0.0, 0.04, n))
    beta = model.arm_angles_batch(q[:, 1], q[:, 2], params)
    full = [np.broadcast_to(v, (n,)) for v in model.dynamics_batch(q, qd, beta, np.zeros((n, 3)), force, params)]
    slopes = model.motion_batch(q, qd, beta, force, params)[18:24]
    for slip in (False, True):
        pruned = [np.broadcast_to(v, (n,)) for v in model.motion_batch(q, qd, beta, force, params, slip=slip)]
        assert len(pruned) == (33 if slip else 24)
        expected = full[:18] + (full[21:30] if slip else [])
        got = pruned[:18] + (pruned[24:33] if slip else [])
        for k, (e, g) in enumerate(zip(expected, got, strict=True)):
            np.testing.assert_allclose(g, e, rtol=0, atol=1e-12 * max(np.abs(e).max(), 1e-12), err_msg=f"entry {k}")
    # the arm slopes against central differences of the arm angles
    h = 1e-6
    for column, (dphi, dpsi) in enumerate(((h, 0.0), (0.0, h))):
        fd = (model.arm_angles_batch(q[:, 1] + dphi, q[:, 2] + dpsi, params)
              - model.arm_angles_batch(q[:, 1] - dphi, q[:, 2] - dpsi, params)) / (2 * h)
        np.testing.assert_allclose(np.stack(slopes[column::2], -1), fd, atol=1e-7)


def test_arm_angles_batch_warm_start_converges_to_the_cold_solution(model):
    """Newton from a start off by up to 0.05 rad stops (quadratic-convergence test) at the cold solution from the
    upright angle, to round-off, and the wall contact g_i = 0 holds there."""
    q, _, _ = _random_states(200, seed=11)
    cold = model.arm_angles_batch(q[:, 1], q[:, 2], TILTED)
    start = cold + np.random.default_rng(2).uniform(-0.05, 0.05, cold.shape)
    start[:3] = np.nan  # a run that left the domain restarts from upright
    warm = model.arm_angles_batch(q[:, 1], q[:, 2], TILTED, start=start)
    np.testing.assert_allclose(warm, cold, rtol=0, atol=1e-15)
    residual = model.wall_batch(q[:, 1], q[:, 2], *warm.T, TILTED)[:3]
    reach = TILTED.pipe_radius - TILTED.wheel_radius
    assert np.max(np.abs(residual)) < 1e-14 * reach**2
