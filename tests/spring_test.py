"""Spring statics (paper section III.A, eqs 6-17): paper numbers from inputs, hand checks, the true maximum."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inpipe_design.calc.geometry import spring_length
from inpipe_design.calc.spring import (
    ArmGeometry,
    characterize_spring,
    normal_force_required,
    rolling_margin,
    spring_force_required,
    stiffness_required,
    stiffness_required_at,
    top_wheel_normal_force_required,
)
from inpipe_design.errors import InfeasibleDesignError
from inpipe_design.pipeline.design import run_until
from inpipe_design.pipeline.geometry import arm_geometry

G0 = 9.80665  # standard gravity [m/s^2], exact by definition
PAPER_TRACTION_N = 6.0  # paper section III.A: 6 N per wheel (from the 18 N CFD drag)


def _inputs(cfg, traction=PAPER_TRACTION_N):
    return dict(
        traction_per_wheel=traction,
        friction_coefficient=cfg.pipe.friction_coefficient,
        mass=cfg.robot.mass,
        inclination=cfg.pipe.inclination,
        radius_min=cfg.pipe.radius_min,
        radius_max=cfg.pipe.radius_max,
        arm=arm_geometry(cfg),
        stiffness=cfg.spring.stiffness,
    )


def test_paper_normal_force_from_inputs(paper_config):
    """Paper eq 17: 6 N traction per wheel and mu_s = 0.8 need F_N = 7.5 N."""
    f_n = normal_force_required(PAPER_TRACTION_N, paper_config.pipe.friction_coefficient)
    assert f_n == pytest.approx(7.5, rel=1e-12)
    result = characterize_spring(**_inputs(paper_config))
    assert result.normal_force_required_N == pytest.approx(7.5, rel=1e-12)
    assert result.top_wheel_normal_force_required_N == pytest.approx(7.5 + 2.0 * G0, rel=1e-12)


def test_top_wheel_force_on_a_slope():
    assert top_wheel_normal_force_required(7.5, 2.0, math.radians(60)) == pytest.approx(7.5 + 2.0 * G0 * 0.5)


def test_hand_computed_stiffness_at_one_radius(paper_config):
    """G at H = 0.2 m, worked out with plain math from the paper's a, t, f_s, mu_s and the assumed arm.

    The free length is the bundled design's 115 mm (issue 18; the paper's sqrt(a^2 + t^2) = 109.1 mm gave 13.51 kN/m
    here): 331.6 N over s - s0 = 133.66 - 115 mm, 17.77 kN/m.
    """
    a, t = 0.103, 0.036
    r_o, arm_l, r_w, mass = 0.05, 0.21, 0.025, 2.0
    f_s, mu = 6.0, 0.8
    h = 0.2
    beta = math.asin((h - r_o - r_w) / arm_l)
    s = math.sqrt(a * a + t * t + 2 * a * t * math.cos(beta))
    s0 = 0.115  # configs/paper.yaml spring.free_length
    moment_arm = a * t * math.sin(beta) / s
    n_req = f_s / mu + mass * G0
    force = (n_req * arm_l * math.cos(beta) + f_s * (h - r_o)) / moment_arm
    expected = force / (s - s0)
    assert expected == pytest.approx(17.77e3, rel=1e-3)

    assert paper_config.spring.free_length == pytest.approx(s0)
    arm = arm_geometry(paper_config)
    n_code = top_wheel_normal_force_required(normal_force_required(f_s, mu), mass)
    assert float(spring_force_required(h, n_code, f_s, arm)) == pytest.approx(force, rel=1e-10)
    assert float(stiffness_required_at(h, n_code, f_s, arm)) == pytest.approx(expected, rel=1e-10)


def test_moment_balance_by_virtual_work(paper_config):
    """Rotate the arm by a small angle about O: the work of spring, wall force and traction sums to zero."""
    arm = arm_geometry(paper_config)
    f_s = PAPER_TRACTION_N
    n_req = f_s / paper_config.pipe.friction_coefficient + paper_config.robot.mass * G0
    a, t, r_o, arm_l = arm.anchor_arm, arm.anchor_body, arm.hinge_radius, arm.arm_length
    for h in (0.13, 0.18, 0.25):
        beta = math.asin((h - r_o - arm.wheel_radius) / arm_l)
        tension = float(spring_force_required(h, n_req, f_s, arm))
        dbeta = 1e-7
        # Spring: tension pulls B towards A, work = -T * (change of |AB|).
        work_spring = -tension * (spring_length(beta + dbeta, a, t) - spring_length(beta - dbeta, a, t)) / 2
        # Contact point C = (l cos(beta), H) of the rigid arm+wheel; a rotation d(beta) about O moves it by
        # d(beta) * z x (C - O) = d(beta) * (-(H - r_O), l cos(beta)).
        du, dr = -(h - r_o) * dbeta, arm_l * math.cos(beta) * dbeta
        work_wall = -n_req * dr  # the wall pushes the wheel inward (-r)
        work_traction = f_s * du  # traction along +u: the direction that needs the larger spring force
        assert work_spring + work_wall + work_traction == pytest.approx(0.0, abs=1e-6 * abs(work_wall))


def _grid_max(cfg, points=10_000):
    arm = arm_geometry(cfg)
    f_s = PAPER_TRACTION_N
    n_req = f_s / cfg.pipe.friction_coefficient + cfg.robot.mass * G0 * math.cos(cfg.pipe.inclination)
    radii = np.linspace(cfg.pipe.radius_min, cfg.pipe.radius_max, points)
    values = stiffness_required_at(radii, n_req, f_s, arm)
    return float(values.max()), float(radii[values.argmax()])


@pytest.mark.parametrize("overrides", [[], ["pipe.radius_max=0.28 m"], ["pipe.radius_min=6 in", "robot.mass=0.5 kg"]])
def test_maximum_is_the_true_maximum(paper_path, overrides):
    from inpipe_design.config import load_config

    cfg = load_config(paper_path, overrides)
    result = characterize_spring(**_inputs(cfg))
    grid_value, grid_radius = _grid_max(cfg)
    assert result.stiffness_required_N_per_m == pytest.approx(grid_value, rel=1e-3)
    assert result.stiffness_required_N_per_m >= grid_value * (1 - 1e-9)
    assert result.worst_case_pipe_radius_m == pytest.approx(grid_radius, abs=2e-3)


def test_paper_worst_case_is_the_smallest_pipe(paper_path):
    """With the arm flattest in the 4.5 in pipe the spring has the shortest moment arm: G is largest there.

    That holds for the paper's free length s0 = sqrt(a^2 + t^2) = 109.1 mm (set here explicitly; the bundled design
    has 115 mm since issue 18): by hand G(4.5 in) = 1193.6 N / 29.4 mm = 40.6 kN/m against G(11 in) = 86.7 N /
    7.5 mm = 11.5 kN/m.
    """
    from inpipe_design.config import load_config

    cfg = load_config(paper_path, [f"spring.free_length={math.hypot(0.103, 0.036)} m"])
    result = characterize_spring(**_inputs(cfg))
    assert result.worst_case_pipe_radius_m == pytest.approx(4.5 * 0.0254, abs=1e-9)


def test_bundled_worst_case_is_the_largest_pipe(paper_config):
    """With s0 = 115 mm (issue 18) the spring is nearly slack in the 11 in pipe: G is largest there.

    By hand (f_s = 6 N, mu_s = 0.8, N_req = 7.5 N + m g): at H = 11 in beta = asin((H - r_O - R_w) / l) = 76.74 deg,
    s = 116.65 mm, d = a t sin(beta) / s = 30.94 mm, F = [N_req l cos(beta) + f_s (H - r_O)] / d = 86.66 N over
    s - s0 = 1.65 mm: 52.7 kN/m; at 4.5 in 1193.6 N over 23.53 mm: 50.7 kN/m.
    """
    a, t, r_o, arm_l, r_w = 0.103, 0.036, 0.05, 0.21, 0.025
    n_req = 6.0 / 0.8 + 2.0 * G0

    def g(h):
        beta = math.asin((h - r_o - r_w) / arm_l)
        s = math.sqrt(a * a + t * t + 2 * a * t * math.cos(beta))
        force = (n_req * arm_l * math.cos(beta) + 6.0 * (h - r_o)) / (a * t * math.sin(beta) / s)
        return force / (s - 0.115)

    assert g(11 * 0.0254) == pytest.approx(52.7e3, rel=1e-3) and g(4.5 * 0.0254) == pytest.approx(50.7e3, rel=1e-3)
    result = characterize_spring(**_inputs(paper_config))
    assert result.worst_case_pipe_radius_m == pytest.approx(11 * 0.0254, abs=1e-9)
    assert result.stiffness_required_N_per_m == pytest.approx(g(11 * 0.0254), rel=1e-9)


def test_required_stiffness_rolls_with_margin_exactly_one(paper_config):
    """With K = K_required the top wheel has exactly the friction it needs at the worst radius (eq 16)."""
    inputs = _inputs(paper_config) | {"stiffness": None}
    result = characterize_spring(**inputs)
    assert result.stiffness_chosen_is_required
    assert result.min_rolling_margin == pytest.approx(1.0, rel=1e-6)
    assert np.all(result.curve.rolling_margin >= 1.0 - 1e-9)


def test_rolling_margin_of_a_stiffer_spring(paper_config):
    """Hand form: margin = mu [K (s - s0) d - f_s (H - r_O)] / (l cos(beta)) - m g) / f_s at H_min, s0 = 115 mm."""
    arm = arm_geometry(paper_config)
    k, h = 50_000.0, paper_config.pipe.radius_min
    a, t = arm.anchor_arm, arm.anchor_body
    beta = math.asin((h - arm.hinge_radius - arm.wheel_radius) / arm.arm_length)
    s = math.sqrt(a * a + t * t + 2 * a * t * math.cos(beta))
    d = a * t * math.sin(beta) / s
    press = (k * (s - 0.115) * d - 6.0 * (h - arm.hinge_radius)) / (arm.arm_length * math.cos(beta))
    expected = 0.8 * (press - 2.0 * G0) / 6.0
    assert float(rolling_margin(h, k, 6.0, 0.8, 2.0, 0.0, arm)) == pytest.approx(expected, rel=1e-10)


@settings(max_examples=25, deadline=None)
@given(st.floats(min_value=0.5, max_value=50.0), st.floats(min_value=1.1, max_value=5.0))
def test_required_stiffness_is_linear_in_traction_without_weight(traction, factor):
    arm = ArmGeometry(0.05, 0.21, 0.025, 0.103, 0.036)
    lo, hi = 0.1143, 0.2794

    def k_req(f_s):
        return stiffness_required(lo, hi, f_s / 0.8, f_s, arm)[0]

    assert k_req(factor * traction) == pytest.approx(factor * k_req(traction), rel=1e-6)


def test_slack_spring_is_an_error_naming_the_key(paper_config):
    inputs = _inputs(paper_config)
    inputs["arm"] = ArmGeometry(0.05, 0.21, 0.025, 0.103, 0.036, free_length=0.125)  # slack at the large pipes
    with pytest.raises(InfeasibleDesignError) as info:
        characterize_spring(**inputs)
    assert info.value.key == "spring.free_length"
    assert "slack at pipe radius" in str(info.value)


def test_paper_design_passes_every_margin(paper_config, tmp_cache):
    """The whole chain up to the spring (traction from the config or from the drag step)."""
    result = run_until(paper_config, "spring")["spring"]
    names = {m.name for m in result.margins}
    assert {"spring.rolling_margin", "spring.stiffness", "spring.design.shear_stress", "spring.design.body_coils",
            "spring.design.free_length", "spring.pins.shear_stress", "spring.pins.bending_stress"} <= names
    assert result.passed, [m for m in result.margins if not m.passed]
    assert set(result.summary["spring_design"]) >= {"wire_diameter_m", "mean_coil_diameter_m", "active_coils",
                                                     "shear_stress_Pa", "allowable_shear_stress_Pa"}
    assert set(result.summary["pins"]) >= {"shear_stress_Pa", "bending_stress_Pa", "yield_strength_Pa"}
