"""General spring-anchor geometry (issue: physics fidelity, item 1): A = a e + e_A n on the arm, B = (-t, e_B)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inpipe_design.calc.geometry import ArmGeometry, default_free_length, spring_length, spring_moment_arm
from inpipe_design.calc.spring import characterize_spring
from inpipe_design.dynamics.model import load_model
from inpipe_design.dynamics.parameters import ModelParameters
from inpipe_design.errors import InfeasibleDesignError

A, T = 0.103, 0.036  # paper section III.A
OFFSETS = [(0.0, 0.0), (0.004, 0.012), (-0.003, 0.02), (0.01, -0.005)]


def _vectors(beta, e_a, e_b):
    """Anchor A on the arm and B on the body in the arm plane (u along the axis, r radial), by the definition."""
    e = np.array([math.cos(beta), math.sin(beta)])
    n = np.array([-math.sin(beta), math.cos(beta)])
    return A * e + e_a * n, np.array([-T, e_b])


@pytest.mark.parametrize("e_a, e_b", OFFSETS)
@pytest.mark.parametrize("beta", [0.15, 0.6, 1.2])
def test_length_and_moment_arm_from_the_anchor_vectors(beta, e_a, e_b):
    anchor_arm, anchor_body = _vectors(beta, e_a, e_b)
    w = anchor_body - anchor_arm
    s = float(np.linalg.norm(w))
    d = (anchor_arm[0] * w[1] - anchor_arm[1] * w[0]) / s
    assert float(spring_length(beta, A, T, e_a, e_b)) == pytest.approx(s, rel=1e-13)
    assert float(spring_moment_arm(beta, A, T, e_a, e_b)) == pytest.approx(d, rel=1e-12)


@pytest.mark.parametrize("e_a, e_b", OFFSETS)
def test_virtual_work_moment_arm_is_minus_ds_dbeta(e_a, e_b):
    beta, h = 0.7, 1e-6
    ds = (spring_length(beta + h, A, T, e_a, e_b) - spring_length(beta - h, A, T, e_a, e_b)) / (2 * h)
    assert float(spring_moment_arm(beta, A, T, e_a, e_b)) == pytest.approx(-float(ds), rel=1e-8)


def test_zero_offsets_are_the_original_geometry():
    beta = np.linspace(0.05, 1.5, 7)
    s = np.sqrt(A**2 + T**2 + 2 * A * T * np.cos(beta))
    np.testing.assert_array_equal(spring_length(beta, A, T), s)
    np.testing.assert_allclose(spring_moment_arm(beta, A, T), A * T * np.sin(beta) / s, rtol=1e-15)
    assert default_free_length(A, T) == math.hypot(A, T)


def test_default_free_length_is_the_length_with_the_arm_radial():
    for e_a, e_b in OFFSETS:
        anchor_arm, anchor_body = _vectors(math.pi / 2, e_a, e_b)
        assert float(default_free_length(A, T, e_a, e_b)) == pytest.approx(
            float(np.linalg.norm(anchor_body - anchor_arm)), rel=1e-13)


def test_a_body_offset_away_from_the_axis_removes_the_kilonewton_spring():
    common = {"traction_per_wheel": 6.0, "friction_coefficient": 0.8, "mass": 2.0, "inclination": 0.0,
              "radius_min": 4.5 * 0.0254, "radius_max": 11 * 0.0254}
    plain = characterize_spring(arm=ArmGeometry(0.05, 0.21, 0.025, A, T), **common)
    offset = characterize_spring(arm=ArmGeometry(0.05, 0.21, 0.025, A, T, anchor_body_offset=0.02), **common)
    # At H = 4.5 in (beta = 10.8 deg) the moment arm grows from a t sin(b) / s to about (a t sin(b) + a e_B cos(b)) / s.
    beta = math.asin((4.5 * 0.0254 - 0.05 - 0.025) / 0.21)
    ratio = (A * T * math.sin(beta) + A * 0.02 * math.cos(beta)) / (A * T * math.sin(beta))
    assert ratio > 3.5
    assert offset.peak_spring_force_N < plain.peak_spring_force_N / 2.5
    assert plain.peak_spring_force_N > 1000.0  # the paper geometry needs a kilonewton spring


def test_anchors_that_pull_the_arm_off_the_wall_are_bad_input(cli):
    # e_B = -30 mm: at H = 4.5 in, (a t sin b + a e_B cos b) < 0, the spring turns the arm away from the wall.
    result = cli("spring", "--set", "robot.arm.spring_anchor_body_offset=-30 mm")
    assert result.exit_code == 2
    assert "robot.arm.spring_anchor_body_offset" in result.stderr and "Traceback" not in result.output
    assert len(result.stderr.strip().splitlines()) == 1


def _brute_force_potential(phi, psi, p: ModelParameters):
    """Spring energy with each arm angle by root bracketing and the spring as the distance of its anchor points."""
    from scipy.optimize import brentq

    c1, s1, c2, s2 = math.cos(phi), math.sin(phi), math.cos(psi), math.sin(psi)
    rot = np.array([[c1, 0, s1], [0, 1, 0], [-s1, 0, c1]]) @ np.array([[c2, -s2, 0], [s2, c2, 0], [0, 0, 1]])
    axis = np.array([1.0, 0.0, 0.0])
    total = 0.0
    for gamma in np.radians([90.0, 210.0, 330.0]):
        e_r = np.array([0.0, math.cos(gamma), math.sin(gamma)])

        def gap(beta, e_r=e_r):
            w = rot @ (p.hinge_radius * e_r + p.arm_length * (math.cos(beta) * axis + math.sin(beta) * e_r))
            return math.hypot(w[1], w[2]) - (p.pipe_radius - p.wheel_radius)

        beta = brentq(gap, 1e-9, math.pi / 2 - 1e-9, xtol=1e-15)
        along = math.cos(beta) * axis + math.sin(beta) * e_r
        normal = -math.sin(beta) * axis + math.cos(beta) * e_r
        anchor_arm = p.anchor_arm * along + p.anchor_arm_offset * normal
        anchor_body = -p.anchor_body * axis + p.anchor_body_offset * e_r
        s = float(np.linalg.norm(anchor_arm - anchor_body))
        total += 0.5 * p.stiffness * (s - p.free_length) ** 2
    return total


@pytest.fixture(scope="module")
def model():
    """The session's derived model (tests/conftest.py, ``derived_model_cache``)."""
    return load_model()


@pytest.mark.parametrize("e_a, e_b", [(0.004, 0.012), (0.0, 0.02)])
def test_dynamics_with_offsets_matches_brute_force_potential_and_finite_differences(model, e_a, e_b):
    s0 = float(default_free_length(A, T, e_a, e_b))
    p = ModelParameters(mass=2.0, body_transverse_inertia=0.012, body_axial_inertia=0.0025,
                        wheel_inertia_effective=3.7e-4, wheel_damping=3e-4, stiffness=8000.0, free_length=s0,
                        anchor_arm=A, anchor_body=T, hinge_radius=0.05, arm_length=0.21, wheel_radius=0.025,
                        pipe_radius=7 * 0.0254, gravity=9.80665, inclination=0.0, com_offset=0.0,
                        anchor_arm_offset=e_a, anchor_body_offset=e_b)
    h = 2e-4
    v = _brute_force_potential
    k_phi = (v(h, 0, p) - 2 * v(0, 0, p) + v(-h, 0, p)) / h**2
    lin = model.linearize(p)
    assert lin.stiffness_matrix[1, 1] == pytest.approx(k_phi, rel=2e-4, abs=1e-3)
    # A from the symbolic Jacobians against central differences of the nonlinear right-hand side.
    cols = []
    for k in range(6):
        e = np.zeros(6)
        e[k] = 1e-6
        cols.append((model.rhs(e, (0, 0, 0), 0.0, p) - model.rhs(-e, (0, 0, 0), 0.0, p)) / 2e-6)
    np.testing.assert_allclose(lin.A, np.stack(cols, axis=1), atol=1e-6 * np.abs(lin.A).max())


def test_moment_arm_check_names_the_anchor_keys():
    arm = ArmGeometry(0.05, 0.21, 0.025, A, T, anchor_body_offset=-0.03)
    with pytest.raises(InfeasibleDesignError, match="spring_anchor_body_offset"):
        characterize_spring(traction_per_wheel=6.0, friction_coefficient=0.8, mass=2.0, inclination=0.0,
                            radius_min=4.5 * 0.0254, radius_max=11 * 0.0254, arm=arm)
