"""A batch's numbers do not depend on the batch integrated before it on the same setup.

The defect this guards against (found as a CI run that never finished): the region map ran its chunks one after
another on one mechanics object, whose arm-angle Newton started from the previous evaluation's solution. The next
chunk's first evaluation started from another run's angles (tilts 20-40 deg away); for one run Newton reached a
root outside (0, pi/2), the run looked as if a wheel had left the wall, the finite-difference Jacobian of the
fixed-step RK4's stability check compared that frozen run with its moving neighbour and gave a mode of 2.7e9 1/s,
and the integrator set out to take 6.6 million steps a sample. Side by side in forked workers, which chunk a
worker had run before decided whether it happened.

The independent references: the wall equation g_i(beta) = 0 itself (``wall_batch``) for the arm angles, a hand
matrix for the fastest mode, and a fresh setup for the batch.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from inpipe_design.config import load_config
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.monte_carlo import design_setup
from inpipe_design.sim.closed_loop import (
    RK4_MAX_STEPS_PER_SAMPLE,
    RunBatch,
    fastest_mode,
    simulate_batch,
    substeps_per_sample,
)

# The region grid's corners and edges (+/-20 deg), as in tests/region_test.py's small map: the chunk of points 0-3
# then the chunk 4-7, at 0.1 m/s.
GRID = np.radians([(-20, -20), (-20, 0), (-20, 20), (0, -20), (0, 0), (0, 20), (20, -20), (20, 0), (20, 20)])


@pytest.fixture(scope="module")
def paper_setup():
    return design_setup(load_config())


def _chunk(points: slice, duration: float = 0.05) -> RunBatch:
    return RunBatch.of(GRID[points, 0], GRID[points, 1], 0.1, duration, 0.0, 0, True)


def test_a_far_warm_start_gives_the_angles_of_the_wall_equation(paper_setup):
    mech = paper_setup.mechanics
    model, values = mech.model, mech.values
    phi, psi = GRID[4:8, 0], GRID[4:8, 1]
    # Warm starts from the other chunk's tilts (a permutation of their solutions): far from these tilts.
    others = model.arm_angles_batch(GRID[0:4, 0], GRID[0:4, 1], values)
    for start in (others, others[::-1], np.full((4, 3), 0.05), np.full((4, 3), 1.5)):
        beta = model.arm_angles_batch(phi, psi, values, start=start)
        assert np.all(np.isfinite(beta)) and np.all((beta > 0) & (beta < math.pi / 2))
        residual = model.wall_batch(phi, psi, beta[:, 0], beta[:, 1], beta[:, 2], values)
        for i in range(3):  # g_i = 0 to round-off, relative to the slope (an angle error below 1e-12 rad)
            assert np.all(np.abs(residual[i] / residual[3 + i]) < 1e-12)
        # a batch of designs (one parameter set per element, here four copies of the one): the same angles
        per_element = tuple(np.full(4, v) for v in values)
        np.testing.assert_array_equal(model.arm_angles_batch(phi, psi, per_element, start=start), beta)


def test_the_second_chunk_integrates_as_if_it_ran_first(paper_setup):
    alone = simulate_batch(paper_setup, _chunk(slice(4, 8)))
    simulate_batch(paper_setup, _chunk(slice(0, 4)))
    after = simulate_batch(paper_setup, _chunk(slice(4, 8)))
    # one step a sample at the bundled design's 70 1/s upright mode (tests/sim_fixed_step_test.py, by hand)
    assert alone.integrator["steps_per_sample"] == after.integrator["steps_per_sample"] == 1
    assert after.integrator["runs_lost"] == 0
    for key in ("q", "qd", "voltage", "normal_force"):
        np.testing.assert_array_equal(getattr(after, key), getattr(alone, key), err_msg=key)


def _linear_rhs(matrix: np.ndarray, frozen_at_start: int | None = None):
    """y' = A y for each of the runs; run ``frozen_at_start`` returns 0 at the unshifted state (as the closed
    loop's right-hand side does for a run it froze) and moves when shifted."""
    n = matrix.shape[0]
    calls = [0]

    def rhs(_t, flat):
        y = flat.reshape(-1, n)
        out = y @ matrix.T
        if frozen_at_start is not None and calls[0] == 0:
            out[frozen_at_start] = 0.0
        calls[0] += 1
        return out.ravel()

    return rhs


def test_fastest_mode_leaves_out_the_runs_an_evaluation_froze():
    matrix = np.array([[-3.0, 1.0], [0.0, -70.0]])  # eigenvalues -3 and -70 (triangular)
    y = np.array([[0.2, 1e-3], [5.0, 2.0]])
    assert fastest_mode(_linear_rhs(matrix), y, 2, 2) == pytest.approx(70.0, rel=1e-6)
    # the second run frozen in the first evaluation: its "derivative" is (A y_shifted - 0) / h, about 1e8 1/s
    assert fastest_mode(_linear_rhs(matrix, frozen_at_start=1), y, 2, 2) > 1e6
    frozen = lambda: np.array([False, True])  # noqa: E731
    assert fastest_mode(_linear_rhs(matrix, frozen_at_start=1), y, 2, 2, frozen=frozen) == pytest.approx(70.0,
                                                                                                        rel=1e-6)


def test_a_mode_no_fixed_step_can_carry_is_refused_not_integrated(paper_setup):
    # T_s |lambda| / 2 steps a sample: at 5 ms, |lambda| = 4e6 1/s asks for 10,000 (the most), 8e6 for 20,000
    assert substeps_per_sample(paper_setup, fastest_mode=4e6) == RK4_MAX_STEPS_PER_SAMPLE
    with pytest.raises(ConfigError, match=r"^simulation.method = .*20000 steps a sample .* simulation.method Radau"):
        substeps_per_sample(paper_setup, fastest_mode=8e6)
