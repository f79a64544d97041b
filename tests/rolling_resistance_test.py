"""Rolling resistance from the chosen spring's real press (issue: physics fidelity, item 2), by hand."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from inpipe_design.pipeline.design import run_until

A, T, R_O, L_ARM, R_W = 0.103, 0.036, 0.05, 0.21, 0.025  # paper a, t; assumed arm (configs/paper.yaml)
K, S0 = 60000.0, 0.115  # the bundled spring since issue 18 (before: 42 kN/m, s0 = sqrt(a^2 + t^2))


def _hand_press_terms(radius, stiffness, free_length=S0):
    """A = K (s - s0) d / (l cos b), B = (l sin b + R_w) / (l cos b): the arm's moments about its hinge."""
    beta = math.asin((radius - R_O - R_W) / L_ARM)
    s = math.sqrt(A * A + T * T + 2 * A * T * math.cos(beta))
    d = A * T * math.sin(beta) / s
    press = stiffness * (s - free_length) * d / (L_ARM * math.cos(beta))
    return press, (L_ARM * math.sin(beta) + R_W) / (L_ARM * math.cos(beta))


def test_sizing_traction_and_rolling_resistance_by_hand(paper_config):
    done = run_until(paper_config, "spring")
    spring, drag = done["spring"].summary, done["drag"].summary
    h = spring["sizing_pipe_radius_m"]
    assert (paper_config.spring.stiffness, paper_config.spring.free_length) == pytest.approx((K, S0))
    press, drop = _hand_press_terms(h, K)
    load = drag["drag_force_N"]  # horizontal pipe, opposing flow: L = F_d
    f_s = (load / 3 + 0.01 * press) / (1 + 0.01 * drop)  # 3 f = L + c_rr 3 (A - B f)
    assert spring["traction_per_wheel_N"] == pytest.approx(f_s, rel=1e-9)
    assert spring["wheel_normal_force_N"] == pytest.approx(press - drop * f_s, rel=1e-9)
    assert spring["rolling_resistance_N"] == pytest.approx(0.01 * (press - drop * f_s), rel=1e-9)
    # The sizing radius is where the hand traction is largest over the range (within the curve's grid step).
    radii = np.linspace(4.5 * 0.0254, 11 * 0.0254, 4001)
    traction = [(load / 3 + 0.01 * p) / (1 + 0.01 * b) for p, b in (_hand_press_terms(r, K) for r in radii)]
    assert spring["traction_per_wheel_N"] == pytest.approx(max(traction), rel=1e-5)
    # The real press is far above the minimum press the old estimate used (the review's 0.43 N vs about 5 N with
    # the pre-issue-18 spring; 3.98 N, 9.3 times, with the 60 kN/m spring and s0 = 115 mm). By hand the estimate
    # is c_rr (3 f0 / mu_s + m g), f0 = (F_d + c_rr m g) / (3 (1 - c_rr / mu_s)) (the drag step's first estimate).
    weight = paper_config.robot.mass * 9.80665
    f0 = (load + 0.01 * weight) / (3 * (1 - 0.01 / 0.8))
    assert drag["rolling_resistance_estimate_N"] == pytest.approx(0.01 * (3 * f0 / 0.8 + weight), rel=1e-9)
    assert 3 * spring["rolling_resistance_N"] > 9 * drag["rolling_resistance_estimate_N"]


def test_without_rolling_resistance_the_traction_is_the_papers_drag_over_three(paper_config):
    config = paper_config.model_copy(deep=True)
    config.drag.rolling_resistance_coefficient = 0.0
    done = run_until(config, "spring")
    assert done["spring"].summary["traction_per_wheel_N"] == pytest.approx(done["drag"].summary["drag_force_N"] / 3,
                                                                          rel=1e-12)


def test_unset_stiffness_is_the_fixed_point(paper_config):
    config = paper_config.model_copy(deep=True)
    config.spring.stiffness = None
    first = run_until(config, "spring")["spring"].summary
    k_star = first["stiffness_chosen_N_per_m"]
    assert first["coupling_iterations"] >= 2
    # A spring of exactly K* asks K_required = K* again: the press it gives is the press it was sized with.
    config.spring.stiffness = k_star
    again = run_until(config, "spring")["spring"].summary
    assert again["stiffness_required_N_per_m"] == pytest.approx(k_star, rel=1e-6)


def test_drag_and_spring_json_carry_the_coupling(cli):
    for command in ("drag", "spring"):
        document = json.loads(cli(command, "--json").stdout)
        for key in ("rolling_resistance_N", "wheel_normal_force_N", "coupling_iterations"):
            assert key in document, (command, key)
    drag = json.loads(cli("drag", "--json").stdout)
    spring = json.loads(cli("spring", "--json").stdout)
    assert drag["rolling_resistance_N"] == spring["rolling_resistance_N"]
