"""The batched frequency grid of the loop margins (``response_grid``) against the scalar responses it replaces.

The grid only brackets the crossings (Brent's method refines them with the scalar response), so the margins of
both paths agree to the refinement's tolerance; the grid values themselves agree to round-off."""

from __future__ import annotations

import numpy as np
import pytest

import inpipe_design.control.lqr as lqr_module
import inpipe_design.control.pid as pid_module
from inpipe_design.control.loop_margins import loop_margins
from inpipe_design.control.lqr import input_loop_margins, sampled_input_loop_margins


def _scalar_only(monkeypatch, module):
    """Make ``module`` call loop_margins without its grid and the gain-range scan without its batched eigenvalues:
    the per-frequency and per-gain paths of before."""
    import inpipe_design.control.sampled as sampled

    original_range = sampled.stable_gain_range

    def one_gain_at_a_time(eigenvalues, sample_time, *, rel_tol=1e-10, eigenvalues_many=None):
        if eigenvalues_many is not None:  # the batched eigenvalues equal the one-by-one ones
            gains = np.array([0.37, 1.0, 2.9, 41.0])
            for g, row in zip(gains, np.asarray(eigenvalues_many(gains)), strict=True):
                np.testing.assert_allclose(np.sort(np.abs(row)), np.sort(np.abs(eigenvalues(g))), rtol=1e-9)
        return original_range(eigenvalues, sample_time, rel_tol=rel_tol)

    monkeypatch.setattr(sampled, "stable_gain_range", one_gain_at_a_time)
    if hasattr(module, "stable_gain_range"):
        monkeypatch.setattr(module, "stable_gain_range", one_gain_at_a_time)

    def scalar(response, w_min, w_max, points=4000, *, real_at_end=False, response_grid=None):
        grid = np.geomspace(w_min, w_max, points)
        if response_grid is not None:  # the batched values equal the scalar ones on the whole grid
            batched = response_grid(grid)
            single = np.array([response(w) for w in grid])
            np.testing.assert_allclose(batched, single, rtol=1e-10, atol=1e-14 * np.max(np.abs(single)))
        return loop_margins(response, w_min, w_max, points, real_at_end=real_at_end)
    monkeypatch.setattr(module, "loop_margins", scalar)


def _plant(seed: int):
    """A 4-state tilt-like plant (two unstable double integrators with coupling) and an LQR-like gain."""
    rng = np.random.default_rng(seed)
    a = np.zeros((4, 4))
    a[0, 1] = a[2, 3] = 1.0
    a[1, 0], a[3, 2] = rng.uniform(100.0, 800.0, 2)
    a[1, 2], a[3, 0] = rng.uniform(-50.0, 50.0, 2)
    b = np.zeros((4, 3))
    b[1], b[3] = rng.uniform(-300.0, 300.0, (2, 3))
    from scipy.linalg import solve_continuous_are
    p = solve_continuous_are(a, b, np.eye(4), np.eye(3) * 1e-3)
    return a, b, np.linalg.solve(np.eye(3) * 1e-3, b.T @ p)


def _same(batched, scalar):
    assert len(batched) == len(scalar)
    for x, y in zip(batched, scalar, strict=True):
        for name in ("phase_margin_deg", "gain_crossover_rad_per_s", "gain_margin_upper", "gain_margin_lower",
                     "phase_crossover_upper_rad_per_s", "phase_crossover_lower_rad_per_s"):
            u, v = getattr(x, name), getattr(y, name)
            assert (np.isnan(u) and np.isnan(v)) or u == pytest.approx(v, rel=1e-9, abs=1e-12), name


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_continuous_input_margins_batched_grid_equals_scalar(monkeypatch, seed):
    a, b, k = _plant(seed)
    batched = input_loop_margins(a, b, k)
    _scalar_only(monkeypatch, lqr_module)
    _same(batched, input_loop_margins(a, b, k))


@pytest.mark.parametrize("seed", [0, 1])
def test_sampled_input_margins_batched_grid_equals_scalar(monkeypatch, seed):
    a, b, k = _plant(seed)
    batched = sampled_input_loop_margins(a, b, k, 0.005, computation_delay=1)
    _scalar_only(monkeypatch, lqr_module)
    _same(batched, sampled_input_loop_margins(a, b, k, 0.005, computation_delay=1))


# A DCX22S-like gear-motor on a 26:1 gear driving a light wheel (as in tests/pid_test.py).
MOTOR = dict(resistance=1.9, torque_constant=0.0116, rotor_inertia=8.7e-7, gear_ratio=26.0, gear_efficiency=0.8,
             load_inertia=4e-4, viscous_friction=1e-4)


@pytest.mark.parametrize("inductance", [2e-4, 0.0])
def test_pid_margins_batched_grid_equals_scalar(monkeypatch, inductance):
    drive = pid_module.WheelDrive(inductance=inductance, **MOTOR)
    design = pid_module.design_wheel_pid(drive, bandwidth=30.0, damping=0.8, sample_time=0.01, output_limit=12.0)
    batched = pid_module.discrete_loop_margins(design, 1)
    _scalar_only(monkeypatch, pid_module)
    _same([batched], [pid_module.discrete_loop_margins(design, 1)])
