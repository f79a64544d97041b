"""Independent route: sympy.physics.mechanics.LagrangesMethod (arm angles as constrained coordinates with
multipliers, frames and velocities from mechanics) gives the same linearization as the derivation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inpipe_design.dynamics.lagranges import lagranges_linearization
from inpipe_design.dynamics.model import load_model
from inpipe_design.dynamics.parameters import ModelParameters


@pytest.mark.slow  # sympy's LagrangesMethod derivation takes half a minute
def test_lagranges_method_linearization_matches():
    params = ModelParameters(
        mass=2.0, body_transverse_inertia=0.012, body_axial_inertia=0.0025, wheel_inertia_effective=3.7e-4,
        wheel_damping=3e-4, stiffness=42000.0, free_length=0.10911, anchor_arm=0.103, anchor_body=0.036,
        hinge_radius=0.05, arm_length=0.21, wheel_radius=0.025, pipe_radius=7 * 0.0254, gravity=9.80665,
        inclination=0.0, com_offset=0.0)
    values = {k: v for k, v in params.to_dict().items() if k != "weight_share"}
    a_lm, b_lm = lagranges_linearization(values)
    a_lm = np.array(a_lm.evalf(), dtype=float)
    b_lm = np.array(b_lm.evalf(), dtype=float)
    # LagrangesMethod orders the state (x, phi, psi, xdot, phidot, psidot); ours interleaves them.
    order = [0, 3, 1, 4, 2, 5]
    lin = load_model().linearize(params)
    np.testing.assert_allclose(lin.A, a_lm[np.ix_(order, order)], rtol=1e-9, atol=1e-9 * np.abs(lin.A).max())
    np.testing.assert_allclose(lin.B, b_lm[order], rtol=1e-9, atol=1e-9 * np.abs(lin.B).max())
    assert math.isclose(lin.A2[1, 0], a_lm[4, 1], rel_tol=1e-9)
