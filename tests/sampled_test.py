"""Sampled-loop margins (issue 12 item 1): ZOH + computation delay, the stable gain range by eigenvalue bisection
against python-control's discrete tools and a brute-force scan, the phase margin against python-control's
discrete margin, and a delay that makes a margin fail which passes in continuous time."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import scipy.signal

from inpipe_design.control.lqr import design_lqr, sampled_input_loop_margins, sampled_spectral_radius
from inpipe_design.control.sampled import delay_augmented, stable_gain_range, zoh
from inpipe_design.verify.control import lqr_margins

# A2, B2 of configs/paper.yaml as the dynamics step gives them (`inpipe lqr --json`, rounded): tilt stiffness
# 701.9 1/s^2 (open-loop poles +/-26.5 1/s), B2 rows (140, -70, -70) and (0, 122, -122) rad/s^2 per N*m.
A2 = np.array([[0.0, 1.0, 0.0, 0.0], [701.858, -0.129, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 701.858, -0.129]])
B2 = np.array([[0.0, 0.0, 0.0], [140.477, -70.238, -70.238], [0.0, 0.0, 0.0], [0.0, 121.656, -121.656]])
Q, R = [820.0, 1.0, 820.0, 1.0], [100.0, 100.0, 100.0]


def python_control_loop(K, T, delay):
    """The m x m discrete loop K P(z) z^-d with python-control: c2d (ZOH) of the plant, z^-d on every input."""
    m = B2.shape[1]
    plant = control.c2d(control.ss(A2, B2, np.eye(4), np.zeros((4, m))), T, method="zoh")
    late = control.ss(control.tf([1.0], [1.0] + [0.0] * delay, T)) if delay else control.ss([], [], [], [[1.0]], T)
    queue = control.append(*[late] * m)
    return control.ss([], [], [], K, T) * plant * queue


def static(matrix, T):
    return control.ss([], [], [], np.asarray(matrix, float), T)


def closed_radius(loop, gains, T):
    """Spectral radius of the loop closed with unit negative feedback after the input gains diag(gains)."""
    m = len(gains)
    closed = control.feedback(static(np.diag(gains), T) * loop, static(np.eye(m), T), sign=-1)
    return float(np.max(np.abs(control.poles(closed))))


def test_zoh_matches_scipy_and_the_delay_is_z_to_the_minus_d():
    T, d = 0.01, 2
    Ad, Bd = zoh(A2, B2, T)
    ref = scipy.signal.cont2discrete((A2, B2, np.eye(4), np.zeros((4, 3))), T, method="zoh")
    np.testing.assert_allclose(Ad, ref[0], rtol=1e-10)
    np.testing.assert_allclose(Bd, ref[1], rtol=1e-10, atol=1e-12)
    F, G = delay_augmented(Ad, Bd, d)
    assert F.shape == (4 + 3 * d, 4 + 3 * d)
    for w in (3.0, 50.0, 300.0):
        z = np.exp(1j * w * T)
        augmented = np.linalg.solve(z * np.eye(F.shape[0]) - F, G)[:4]
        direct = z**-d * np.linalg.solve(z * np.eye(4) - Ad, Bd)
        np.testing.assert_allclose(augmented, direct, rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match="whole number"):
        delay_augmented(Ad, Bd, 1.5)


@pytest.mark.parametrize(("T", "delay"), [(0.01, 1), (0.01, 0), (0.005, 1), (0.005, 2)])
def test_sampled_gain_range_against_python_control_closed_loop_poles(T, delay):
    design = design_lqr(A2, B2, Q, R)
    margins = sampled_input_loop_margins(A2, B2, design.K, T, delay)
    loop = python_control_loop(design.K, T, delay)
    for i, lm in enumerate(margins):
        assert lm.sampled is True and lm.computation_delay_samples == delay
        for bound in (lm.gain_margin_upper, lm.gain_margin_lower):
            assert math.isfinite(bound) and bound > 0.0
            inside = 1.0 + (1e-4 if bound < 1.0 else -1e-4)
            for factor, stable in ((inside, True), (1.0 / inside, False)):
                gains = np.ones(3)
                gains[i] = bound * factor
                assert (closed_radius(loop, gains, T) < 1.0) is stable, (i, bound, factor)


def test_sampled_gain_range_against_a_brute_force_scan():
    T, delay = 0.01, 1
    design = design_lqr(A2, B2, Q, R)
    lm = sampled_input_loop_margins(A2, B2, design.K, T, delay)[0]
    # Independent brute force: the spectral radius over a dense grid of g, with the delay built by hand as a
    # shift register of the three input samples.
    Ad, Bd, *_ = scipy.signal.cont2discrete((A2, B2, np.eye(4), np.zeros((4, 3))), T, method="zoh")
    big = np.block([[Ad, Bd], [np.zeros((3, 4)), np.zeros((3, 3))]])
    grid = np.linspace(0.01, 3.0, 2991)
    stable = []
    for g in grid:
        scaled = design.K.copy()
        scaled[0] *= g
        closed = big - np.vstack([np.zeros((4, 3)), np.eye(3)]) @ np.hstack([scaled, np.zeros((3, 3))])
        stable.append(np.max(np.abs(np.linalg.eigvals(closed))) < 1.0)
    stable_g = grid[np.array(stable)]
    assert lm.gain_margin_lower == pytest.approx(stable_g.min(), abs=1.01e-3)
    assert lm.gain_margin_upper == pytest.approx(stable_g.max(), abs=1.01e-3)
    assert np.all(np.diff(stable_g) < 1.5e-3)  # one interval


def test_sampled_phase_margin_and_gain_margin_against_python_control_margin():
    T, delay = 0.01, 1
    design = design_lqr(A2, B2, Q, R)
    margins = sampled_input_loop_margins(A2, B2, design.K, T, delay)
    loop = python_control_loop(design.K, T, delay)
    for i, lm in enumerate(margins):
        others = np.eye(3)
        others[i, i] = 0.0
        single = control.feedback(loop, static(others, T), sign=-1)[i, i]  # loop broken at u_i, others closed
        gm, pm, w_phase_crossover, w_gain_crossover = control.margin(single)
        assert lm.phase_margin_deg == pytest.approx(pm, abs=1e-3)
        assert lm.gain_crossover_rad_per_s == pytest.approx(w_gain_crossover, rel=1e-4)
        # python-control interpolates its phase crossover: the same gain margin to 1 %.
        assert lm.gain_margin_upper == pytest.approx(gm, rel=0.01)
        assert lm.phase_crossover_upper_rad_per_s == pytest.approx(w_phase_crossover, rel=0.01)


def test_no_delay_fast_sampling_tends_to_the_continuous_margins():
    design = design_lqr(A2, B2, Q, R)
    continuous = design.loop_margins[0]
    sampled = sampled_input_loop_margins(A2, B2, design.K, 1e-5, 0)[0]
    assert sampled.phase_margin_deg == pytest.approx(continuous.phase_margin_deg, abs=0.1)
    assert sampled.gain_margin_lower == pytest.approx(continuous.gain_margin_lower, rel=1e-3)
    assert sampled.gain_margin_upper > 100.0  # continuous: inf


def test_gain_range_never_destabilizing_is_inf_and_zero():
    # One closed-loop eigenvalue z = 0.5 - 0.5 g: |z| < 1 for -1 < g < 3, so stable down to vanishing gain and
    # unstable from g = 3 on, where z = -1 (the Nyquist frequency).
    def eigenvalues(g):
        return np.array([0.5 - 0.5 * g])

    r = stable_gain_range(eigenvalues, 0.1)
    assert r.upper == pytest.approx(3.0, rel=1e-9) and r.lower == 0.0
    assert r.upper_frequency_rad_per_s == pytest.approx(math.pi / 0.1)
    r = stable_gain_range(lambda g: np.array([0.5 / (1.0 + g)]), 0.1)
    assert math.isinf(r.upper) and r.lower == 0.0
    r = stable_gain_range(lambda g: np.array([1.5 - 0.0 * g]), 0.1)
    assert (r.lower, r.upper, r.nominal_stable) == (1.0, 1.0, False)


def test_the_delay_fails_a_margin_that_passes_in_continuous_time():
    # A faster LQR (ten times the angle weight): the continuous loop has the textbook PM >= 60 deg and an
    # infinite upper gain margin; sampled at 10 ms with one sample of computation delay the gain range shrinks
    # below the required factor 2 and the phase margin below 30 deg.
    fast = [8200.0, 1.0, 8200.0, 1.0]
    continuous = design_lqr(A2, B2, fast, R)
    records = {m.name: m for m in lqr_margins(continuous, min_phase_margin=math.radians(30), min_gain_margin=2.0)}
    assert all(m.passed for m in records.values())
    first = continuous.loop_margins[0]
    assert first.phase_margin_deg >= 60.0 and math.isinf(first.gain_margin_upper)

    sampled = design_lqr(A2, B2, fast, R, sample_time=0.01, computation_delay=1)
    radius = sampled_spectral_radius(A2, B2, sampled.K, 0.01, 1)
    records = {m.name: m for m in lqr_margins(sampled, min_phase_margin=math.radians(30), min_gain_margin=2.0,
                                              sampled_radius=radius)}
    for i in (1, 2, 3):
        assert not records[f"lqr.input{i}.gain_margin_upper"].passed
        assert not records[f"lqr.input{i}.phase_margin"].passed
        lower = records.get(f"lqr.input{i}.gain_margin_lower")  # absent when no gain reduction destabilizes (0)
        assert lower is None or lower.passed
    assert records["lqr.sampled_spectral_radius"].passed  # still stable: the margins, not the radius, fail
    # Without the delay the same sampled loop keeps a gain factor above 2: the delay is what breaks it.
    no_delay = design_lqr(A2, B2, fast, R, sample_time=0.01, computation_delay=0)
    assert no_delay.loop_margins[0].gain_margin_upper > 2.0


def test_a_loop_without_gain_crossover_passes_its_phase_margin():
    # |L| < 1 at every frequency: no gain crossover, PM = inf, which no phase lag can use up (it used to fail
    # at_least's finiteness test). The loop is still gated on its gain margins.
    from inpipe_design.control.loop_margins import LoopMargins
    from inpipe_design.verify.control import pid_margins

    lm = LoopMargins(math.inf, math.nan, 8.6, 0.0, 300.0, math.nan, sampled=True, computation_delay_samples=1)
    records = {m.name: m for m in pid_margins(lm, min_phase_margin=math.radians(45), min_gain_margin=2.0)}
    assert records["pid.phase_margin"].passed and records["pid.gain_margin_upper"].passed
    lm = LoopMargins(math.inf, math.nan, 1.5, 0.0, 300.0, math.nan, sampled=True, computation_delay_samples=1)
    records = {m.name: m for m in pid_margins(lm, min_phase_margin=math.radians(45), min_gain_margin=2.0)}
    assert records["pid.phase_margin"].passed and not records["pid.gain_margin_upper"].passed


def test_unstable_nominal_sampled_loop_has_no_margin():
    # Bryson's rule on all four states puts poles near -780 1/s: unstable at 10 ms (docs/control.md).
    design = design_lqr(A2, B2, [820.0, 205.0, 820.0, 205.0], [10.0, 10.0, 10.0], sample_time=0.01,
                        computation_delay=1)
    assert sampled_spectral_radius(A2, B2, design.K, 0.01, 1) > 1.0
    lm = design.loop_margins[0]
    assert (lm.gain_margin_lower, lm.gain_margin_upper, lm.phase_margin_deg) == (1.0, 1.0, 0.0)
    names = {m.name for m in lqr_margins(design, min_phase_margin=math.radians(30), min_gain_margin=2.0)
             if not m.passed}
    assert {"lqr.input1.phase_margin", "lqr.input1.gain_margin_upper", "lqr.input1.gain_margin_lower"} <= names


def test_decay_rate_limit_is_a_fraction_of_the_open_loop_growth_and_can_fail_alone(paper_path):
    # Issue 12 item 2: lqr.stability_decay_rate must reach control.lqr.min_decay_ratio (0.5) x the open-loop
    # growth rate 26.5 1/s. A heavier rate weight slows one closed-loop pair (Q = diag(820, q, 820, q): q = 10 puts
    # it at -13.3 1/s); raise q until a margin of the LQR step fails, and that margin alone.
    from inpipe_design.config import load_config
    from inpipe_design.pipeline.lqr import lqr_result

    growth = float(np.max(np.linalg.eigvals(A2).real))
    base = ["control.sample_time=5 ms", "control.computation_delay=1", "control.lqr.min_decay_ratio=0.5",
            "control.lqr.R=[100, 100, 100]"]
    q, failed, last = 1.0, [], None
    while not failed and q < 100.0:
        config = load_config(paper_path, base + [f"control.lqr.Q=[820, {q}, 820, {q}]"])
        result = lqr_result(config, A2, B2)
        failed = [m for m in result.margins if not m.passed]
        last = q
        q *= 1.5
    assert [m.name for m in failed] == ["lqr.stability_decay_rate"], [m.name for m in failed]
    record = failed[0]
    decay = -float(np.max(result.payload.closed_loop_eigenvalues.real))
    assert record.value == pytest.approx(decay) and record.limit == pytest.approx(0.5 * growth)
    assert 0.4 * growth < decay < 0.5 * growth  # it failed at the first step past the limit
    assert last > 1.0
    # The same design with the old limit (0) passes: the margin could not fail before.
    config = load_config(paper_path, base + [f"control.lqr.Q=[820, {last}, 820, {last}]",
                                             "control.lqr.min_decay_ratio=0"])
    assert all(m.passed for m in lqr_result(config, A2, B2).margins)
