"""The simulated plant: mechanics (from the dynamics model), gear-motor electrics (eq 4), drag disturbance.

The closed loop (:mod:`inpipe_design.sim.closed_loop`) needs from the mechanics only the small interface
:class:`MechanicalModel`, on batches: coordinates q = (x, phi, psi), rates qdot, wheel torques tau (N*m at the
wheel) and the axial force F_x (drag, N) give the accelerations; the wheel rates theta_dot = J_w(q) qdot feed
the back EMF and the encoders; the wheel normal forces feed the slip check.

Motor electrics per wheel (eq 4, back EMF K_v = k_t in SI; armature resistance R_a includes the driver bridge):

* ``dynamic``: L di/dt = v - R_a i - k_t n theta_dot, tau = n eta k_t i;
* ``quasi_static``: i = (v - k_t n theta_dot) / R_a (the limit L -> 0; chosen automatically when
  L / R_a < T_s / 50, where the current settles within e^-50 of a sample: the model is then not stiff).

A batch of designs (``sim.stack``) gives the electrics and the drag law per-run arrays (B,) for their numbers:
the electrics then act on (B, 3) wheel arrays through a trailing wheel axis (``torque_per_amp`` is (B, 1)), the
drag law's (B,) numbers broadcast with the (B,) robot speeds.

Coasting (open loop): the bridge is off, i = 0 and tau = 0.

Drag: F_x = -sign(v_rel) c v_rel^2 (1 + sigma w(t)), v_rel = xdot + v_flow (flow against the robot),
c = F_d,sizing / v_rel,sizing^2 carried to the simulated pipe radius (pipeline.simulate.drag_at_radius), w an
Ornstein-Uhlenbeck process (unit variance, correlation time tau_c) held over each control sample, seeded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

__all__ = ["MechanicalModel", "MotorElectrics", "DragLaw", "drag_fluctuation"]


class MechanicalModel(Protocol):
    """What the closed loop needs from the dynamic model (arrays with a leading batch axis)."""

    wheel_radius: float

    def accelerations(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, axial_force: np.ndarray) -> np.ndarray:
        """qddot (B, 3) for q, qdot (B, 3), wheel torques tau (B, 3) [N*m] and F_x (B,) [N].

        A model that takes a keyword ``generalized_force`` (B, 3) [N, N*m, N*m] (an external force on x, phi,
        psi) can run the torque disturbances (sim.disturbance); one with a ``wall_offset`` attribute (B, 3) [m]
        the joint bump. The closed loop passes them only to runs that have such a disturbance."""

    def wheel_rates(self, q: np.ndarray, qd: np.ndarray, axial_force: np.ndarray) -> np.ndarray:
        """theta_dot (B, 3) [rad/s] of the wheels (rolling without slip); ``axial_force`` is passed so that a
        model may evaluate rates and accelerations of one state together."""

    def normal_forces(self, q: np.ndarray, traction: np.ndarray) -> np.ndarray:
        """Normal force (B, 3) [N] each wheel presses on the wall with, given its traction (B, 3) [N].

        A model that keeps state between evaluations (a solver's warm start) has ``reset()``, which the closed
        loop calls at the start of each batch."""


def _wheel_axis(value):
    """A per-run array (B,) as (B, 1), against the (B, 3) wheel arrays; a scalar unchanged."""
    value = np.asarray(value, float) if np.ndim(value) else value
    return value[..., None] if np.ndim(value) else value


@dataclass(frozen=True)
class MotorElectrics:
    """The three gear-motors' electrical side: R_a [ohm], L [H], k_t [N*m/A], n, eta; model choice.

    The numbers may be per-run arrays (B,) (a batch of designs, module docstring); ``model`` is one for all.
    """

    resistance: float
    inductance: float
    torque_constant: float
    gear_ratio: float
    gear_efficiency: float
    model: Literal["dynamic", "quasi_static"]

    @property
    def torque_per_amp(self) -> float | np.ndarray:
        """n eta k_t [N*m/A] at the wheel; (B, 1) for per-run numbers (it multiplies (B, 3) currents)."""
        return _wheel_axis(self.gear_ratio * self.gear_efficiency * self.torque_constant)

    @staticmethod
    def choose(inductance: float, resistance: float, sample_time: float, requested: str) -> str:
        """``auto`` -> quasi-static when L / R_a < T_s / 50, else dynamic."""
        if requested != "auto":
            return requested
        return "quasi_static" if inductance / resistance < sample_time / 50.0 else "dynamic"

    def back_emf(self, wheel_rate: np.ndarray) -> np.ndarray:
        return _wheel_axis(self.torque_constant * self.gear_ratio) * wheel_rate

    def quasi_static_current(self, voltage: np.ndarray, wheel_rate: np.ndarray) -> np.ndarray:
        return (voltage - self.back_emf(wheel_rate)) / _wheel_axis(self.resistance)

    def current_rate(self, voltage: np.ndarray, current: np.ndarray, wheel_rate: np.ndarray) -> np.ndarray:
        return ((voltage - _wheel_axis(self.resistance) * current - self.back_emf(wheel_rate))
                / _wheel_axis(self.inductance))


@dataclass(frozen=True)
class DragLaw:
    """Quadratic drag on the robot: coefficient c [N*s^2/m^2], flow speed against the robot [m/s]; either may be a
    per-run array (B,) (a batch of designs)."""

    coefficient: float
    flow_speed: float

    def force(self, robot_speed: np.ndarray, factor: np.ndarray | float = 1.0,
              flow_speed: np.ndarray | float | None = None) -> np.ndarray:
        """Axial force F_x [N] on the robot (negative: against the motion); ``flow_speed`` [m/s] replaces the law's
        own (a flow step)."""
        flow = self.flow_speed if flow_speed is None else flow_speed
        v_rel = np.asarray(robot_speed, float) + flow
        return -np.sign(v_rel) * self.coefficient * v_rel**2 * factor


def drag_fluctuation(innovation, state: np.ndarray, sample_time: float, correlation_time: float = 0.5) -> np.ndarray:
    """Next value of a unit-variance Ornstein-Uhlenbeck process sampled every ``sample_time`` [s] (exact
    discretization); ``innovation`` is a standard normal draw shaped like ``state``, or a numpy Generator."""
    if isinstance(innovation, np.random.Generator):
        innovation = innovation.standard_normal(np.shape(state))
    decay = math.exp(-sample_time / correlation_time)
    return decay * state + math.sqrt(1.0 - decay**2) * np.asarray(innovation)
