"""The dynamics step's nonlinear model (``inpipe_design.dynamics.model``) as the closed loop's mechanics.

One evaluation of the generated batch code per right-hand side: the arm angles beta_i(phi, psi) by Newton
(``DynamicModel.arm_angles_batch``), then M(q), F(q, qdot, tau = 0, F_x) and the wheel Jacobian J = dtheta/dq
(``DynamicModel.motion_batch``: only these terms, the slip Jacobian only with the lateral friction on).
The wheel torques enter linearly as generalized forces Q = J^T tau (paper eq 2), so the wheel rates
theta_dot = J qdot (needed for the back EMF, which sets tau) and the accelerations
M qddot = F(tau = 0) + J^T tau come from the same evaluation (tests/sim_test.py checks this against
``DynamicModel.rhs_batch`` with the torques applied directly).

The lateral (circumferential) wheel-wall friction (docs/model.md, section 7b) is added to the generalized
forces from the same evaluation: the slip Jacobian J_c gives the slip velocities v_c = J_c qdot,
``DynamicModel.lateral_friction`` the regularized Coulomb forces F_i (press N_i with the signed rolling
traction (tau_i - c_w theta_i') / R_w) and Q = J_c^T F; with ``lateral_friction_coefficient`` 0 nothing is added.

A joint bump (``sim.disturbance``) enters as ``wall_offset`` (B, 3) [m], the wall under each wheel moved radially
inward: the wall contact of that wheel is g_i + (H - R_w)^2 - (H - R_w - delta_i)^2 = 0 (the pipe radius enters
g_i only through its constant), so the arm angles solved with it carry the bump into the spring energy, the
constraint's derivatives and the normal forces. An external generalized force (tilt torques of the disturbances)
is added to the generalized forces of ``accelerations``.

A batch of designs (``sim.stack``): the parameters may be arrays (B,) of one value per run (``params`` with
array fields; ``wheel_radius`` is then (B,)); the generated code broadcasts them with the states, and the arm
angles, bump, friction and normal forces take them per run. Such mechanics evaluate batches of exactly B states.

The nonlinear tilt feedforward (``control.trajectory.tilt_feedforward: nonlinear``, :func:`tilt_feedforward`)
inverts the same evaluation: :meth:`DynamicsMechanics.hold_torque` solves J^T tau = M qddot - F(q, qdot, tau = 0)
for the three wheel torques that give the accelerations qddot, all three rows (x too), so with xddot = 0 the
wheels put no net axial force on the body. The lateral friction is left out of it: it is zero at rest (the slip
velocity J_c qdot is zero) and a damping on the tilt rates otherwise, which the LQR sees as a disturbance.

Normal forces for the slip check are ``DynamicModel.normal_forces`` (massless arm, moments about its hinge,
weight shared by ``ModelParameters.weight_share``) with the traction's magnitude (the unloading direction).
"""

from __future__ import annotations

import numpy as np

from inpipe_design.dynamics.model import DynamicModel, load_model, solve_symmetric3
from inpipe_design.dynamics.parameters import ModelParameters

__all__ = ["DynamicsMechanics", "mechanics_from_parameters", "tilt_feedforward"]


class DynamicsMechanics:
    """:class:`~inpipe_design.sim.plant.MechanicalModel` on the generated dynamics code; ``params`` may hold
    per-run arrays (B,) (module docstring)."""

    def __init__(self, model: DynamicModel, params: ModelParameters):
        self.model = model
        self.params = params
        self.values = params.values()
        self.wheel_radius = params.wheel_radius
        self._memo: tuple | None = None
        self._beta_last: np.ndarray | None = None
        self._beta_key: tuple | None = None
        self._friction = bool(np.any(np.asarray(params.lateral_friction_coefficient) != 0.0))
        #: The lateral friction's damping mu N / v_reg makes the tilt rates stiff (``closed_loop.resolve_method``).
        self.stiff = self._friction
        #: Radial inward offset of the wall under each wheel (B, 3) [m] (a joint bump); None: the pipe's wall.
        self.wall_offset: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the last evaluation and the arm angles' Newton start: a new batch of runs starts from upright,
        so its numbers do not depend on which batch this object integrated before (or in which process)."""
        self._memo = None
        self._beta_last = None
        self._beta_key = None

    def _evaluate(self, q: np.ndarray, qd: np.ndarray, axial_force, slip: bool = False) -> tuple:
        """(M entries (6), F at tau = 0 (3), J (N, 3, 3), beta (N, 3), J_c (N, 3, 3) or None) at a batch of
        states: one ``DynamicModel.motion_batch`` call; J_c only with the lateral friction on or ``slip``. The
        last states' terms are kept: the closed loop asks for the wheel rates and the accelerations of one state."""
        offset = b"" if self.wall_offset is None else np.asarray(self.wall_offset).tobytes()
        key = (q.tobytes(), qd.tobytes(), np.asarray(axial_force).tobytes(), offset)
        slip = slip or self._friction
        if self._memo is not None and self._memo[0] == key and (self._memo[1][4] is not None or not slip):
            return self._memo[1]
        n = q.shape[0]
        beta = self.arm_angles(q[:, 1], q[:, 2])
        force = np.broadcast_to(np.asarray(axial_force, float), (n,))
        out = self.model.motion_batch(q, qd, beta, force, self.values, slip=slip)
        jacobian = np.empty((n, 3, 3))
        for k in range(9):  # entries may be scalars (the x column 1 / R_w): assignment broadcasts them
            jacobian[:, k // 3, k % 3] = out[9 + k]
        slip_jacobian = None
        if slip:
            slip_jacobian = np.empty((n, 3, 3))
            for k in range(9):
                slip_jacobian[:, k // 3, k % 3] = out[24 + k]
        result = (out[0:6], out[6:9], jacobian, beta, slip_jacobian)
        self._memo = (key, result)
        return result

    def arm_angles(self, phi: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """beta_i (N, 3) from the wall contact g_i = 0 (``DynamicModel.arm_angles_batch``), Newton's method
        started from the previous solution (the state moves little between evaluations); the same tilt as the last
        call (the normal forces at a sample) returns the last solution. NaN where a wheel cannot reach the wall.
        With a ``wall_offset`` the bumped contact of that wheel is solved from there."""
        offset = self.wall_offset
        key = (np.asarray(phi).tobytes(), np.asarray(psi).tobytes(),
               b"" if offset is None else np.asarray(offset).tobytes())
        if self._beta_last is not None and self._beta_key == key:  # the same tilt again (the normal forces)
            return self._beta_last.copy()
        beta = self.model.arm_angles_batch(phi, psi, self.values, start=self._beta_last)
        if offset is not None and np.shape(offset) == np.shape(beta) and np.any(offset != 0.0):
            beta = self._bumped_arm_angles(phi, psi, beta, np.asarray(offset, float))
        self._beta_last, self._beta_key = beta, key
        return beta.copy()

    def _bumped_arm_angles(self, phi, psi, beta, offset) -> np.ndarray:
        """Newton on g_i + (H - R_w)^2 - (H - R_w - delta_i)^2 = 0 from the unbumped angles (module docstring)."""
        reach = np.asarray(self.params.pipe_radius - self.params.wheel_radius, float)
        reach = reach[..., None] if reach.ndim else reach  # a batch of designs: one reach per run
        shift = reach**2 - (reach - offset) ** 2
        b = [np.where(np.isfinite(beta[..., i]), beta[..., i], np.nan) for i in range(3)]
        for _ in range(30):
            out = self.model.wall_batch(phi, psi, *b, self.values)
            steps = [(out[i] + shift[..., i]) / out[3 + i] for i in range(3)]
            b = [b[i] - steps[i] for i in range(3)]
            if max(float(np.nanmax(np.abs(s))) if np.size(s) else 0.0 for s in steps) < 1e-12:
                break
        result = np.stack(b, axis=-1)
        result[(result <= 0.0) | (result >= np.pi / 2)] = np.nan
        return result

    def wheel_rates(self, q: np.ndarray, qd: np.ndarray, axial_force=0.0) -> np.ndarray:
        _, _, jacobian, _, _ = self._evaluate(q, qd, axial_force)
        return np.einsum("nij,nj->ni", jacobian, qd)

    def accelerations(self, q, qd, tau, axial_force, generalized_force=None) -> np.ndarray:
        """qddot (N, 3); ``generalized_force`` (N, 3) [N, N*m, N*m] is an external force on (x, phi, psi)."""
        mass, forcing, jacobian, beta, slip_jacobian = self._evaluate(q, qd, axial_force)
        generalized = np.einsum("nij,ni->jn", jacobian, tau)
        for k in range(3):
            generalized[k] += forcing[k]
        if generalized_force is not None:
            generalized = generalized + np.asarray(generalized_force, float).T
        if self._friction:
            *_, q_friction = self.model.lateral_friction(beta, qd, tau, jacobian, slip_jacobian, self.params)
            generalized = generalized + q_friction.T
        return np.stack(solve_symmetric3(*mass, *generalized), -1)

    def hold_torque(self, q, qd, qdd, axial_force=0.0) -> np.ndarray:
        """Wheel torques tau (N, 3) [N*m] that give the accelerations ``qdd``: J^T tau = M qdd - F(q, qd, tau = 0)
        (module docstring; lateral friction and external forces left out). NaN where a wheel cannot reach the
        wall or J^T is singular."""
        mass, forcing, jacobian, _, _ = self._evaluate(q, qd, axial_force)
        n = jacobian.shape[0]
        # motion_batch's entries may be scalars where they do not depend on the state: broadcast them to (N,).
        m00, m01, m02, m11, m12, m22 = (np.broadcast_to(np.asarray(m, float), (n,)) for m in mass)
        full = np.stack([np.stack([m00, m01, m02], -1), np.stack([m01, m11, m12], -1),
                         np.stack([m02, m12, m22], -1)], -2)
        forcing = np.stack([np.broadcast_to(np.asarray(f, float), (n,)) for f in forcing], -1)
        need = np.einsum("nij,nj->ni", full, np.asarray(qdd, float)) - forcing
        with np.errstate(invalid="ignore"):
            try:
                return np.linalg.solve(np.transpose(jacobian, (0, 2, 1)), need[..., None])[..., 0]
            except np.linalg.LinAlgError:  # a singular J^T in the batch: solve run by run, NaN where singular
                out = np.full(need.shape, np.nan)
                for n, (jt, b) in enumerate(zip(np.transpose(jacobian, (0, 2, 1)), need, strict=True)):
                    if np.all(np.isfinite(jt)) and abs(np.linalg.det(jt)) > 0:
                        out[n] = np.linalg.solve(jt, b)
                return out

    def lateral_friction(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, axial_force=0.0):
        """(slip velocity v_c, lateral force F) (N, 3) each [m/s, N] at a batch of states (``DynamicModel
        .lateral_friction``); zero force with the friction off."""
        _, _, jacobian, beta, slip_jacobian = self._evaluate(q, qd, axial_force, slip=True)
        slip, _, force, _ = self.model.lateral_friction(beta, qd, tau, jacobian, slip_jacobian, self.params)
        return slip, force

    def normal_forces(self, q: np.ndarray, traction: np.ndarray) -> np.ndarray:
        """Wall normal forces (N, 3) [N] by ``DynamicModel.normal_forces`` with |T_i|: the traction is taken in
        the direction that unloads the wheel (as the spring step's worst case), so the slip check is conservative
        for braking wheels too."""
        beta = self.arm_angles(q[:, 1], q[:, 2])
        return self.model.normal_forces(beta, np.abs(traction), self.params)


def mechanics_from_parameters(params: ModelParameters) -> DynamicsMechanics:
    """The mechanics of a design's model parameters (the dynamics step's ``DynamicsResult.params``)."""
    return DynamicsMechanics(load_model(), params)


def tilt_feedforward(mechanics: DynamicsMechanics):
    """The nonlinear model's torques along a tilt reference, as a function (x2_ref, x2_ref') -> tau (B, 3) [N*m].

    x2_ref = (phi, phidot, psi, psidot) (B, 4) and its derivative give q = (0, phi, psi), qdot = (0, phidot,
    psidot) and qddot = (0, phiddot, psiddot); the torques are :meth:`DynamicsMechanics.hold_torque` with no axial
    force (the speed loop carries the drag). It evaluates its own copy of the mechanics (its own Newton start and
    memo, the unbumped wall), so it does not disturb the plant's integration.
    """
    if not isinstance(mechanics, DynamicsMechanics):
        raise ValueError(f"control.trajectory.tilt_feedforward = 'nonlinear' needs the generated model's mechanics; "
                         f"this setup's is a {type(mechanics).__name__}")
    model = DynamicsMechanics(mechanics.model, mechanics.params)

    def feedforward(ref: np.ndarray, rate: np.ndarray) -> np.ndarray:
        ref, rate = np.asarray(ref, float), np.asarray(rate, float)
        zero = np.zeros(ref.shape[0])
        q = np.stack([zero, ref[:, 0], ref[:, 2]], -1)
        qd = np.stack([zero, ref[:, 1], ref[:, 3]], -1)
        qdd = np.stack([zero, rate[:, 1], rate[:, 3]], -1)
        return model.hold_torque(q, qd, qdd, zero)

    return feedforward
