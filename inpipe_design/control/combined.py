"""The combined LQR-velocity controller of Fig. 12, discrete, vectorized over a batch of runs.

Per sample k (period T_s):

1. trajectory generator: V_ref a smooth ramp to V_d with peak acceleration a (``ramp_reference``), wheel references
   w_ref,i = V_ref / R_w for the straight path (eq 25's "wheels approximately equal"); stabilizing-state
   references are zero;
2. LQR stabilizer: tau_lqr = -K x2_hat (eq 24), wheel torques [N*m] from the observer's x2_hat. With a tilt
   trajectory (Fig. 12: "the trajectory generator computes the desired values for the stabilizing states"),
   the reference x2_ref(t) runs smoothly from the first estimate to zero in ``tilt_time`` and
   tau = -K (x2_hat - x2_ref) + B2^+ (x2_ref' - A2 x2_ref): the model feedforward keeps the body on the
   reference, the LQR removes the deviations, and the start avoids the saturated kick of -K x2(0). With
   ``control.trajectory.tilt_feedforward: nonlinear`` the feedforward is a given function of (x2_ref, x2_ref')
   instead (the simulation passes the nonlinear model's J^T tau = M qdd_ref - F, ``sim.mechanics``): the linear
   one grows wrong with the tilt (at phi = -12.5 deg it asks 1.6 times the model's hold torque);
3. torque -> voltage: the PID loops already supply the voltage that holds the wheel speed (back EMF and load);
   the LQR torque is added as the extra armature voltage that drives its current through the armature
   resistance, dV_i = R_a tau_lqr,i / (n eta k_t) (quasi-static current: L / R_a is far below T_s). This is
   fed forward into each PID before its saturation, so the anti-windup sees the total voltage;
4. PID loops (:class:`~inpipe_design.control.pid.DiscretePid`): v_i = sat(PID(w_ref,i, w_hat,i) + dV_i) with
   the saturation at the supply minus the driver drop.

Speed feedback (``control.pid.speed_feedback``): with ``per_wheel`` each loop feeds back its own encoder, as the
paper describes; its integrators then also act on the differential wheel torques, the subspace the LQR uses
(equal torques do not tilt the body, B2 times (1, 1, 1) = 0), and the two fight: the tilt drifts slowly. With
``mean`` (default) the three loops are one: the PID feeds back the robot speed, the mean of the three encoder
readings (eq 25's "wheel velocities approximately equal"), and gives the common voltage; its anti-windup tracks
the mean saturation deficit. The PID then acts only on the common torque and the LQR alone on the differential
torques.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from inpipe_design.control.pid import DiscretePid, PidGains

__all__ = ["CombinedController", "ramp_reference", "tilt_reference"]


def tilt_reference(t, x2_start: np.ndarray, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Stabilizing-state reference from the start pose to zero, and its derivative.

    x2_ref = (phi, phidot, psi, psidot) h(t), and its derivative; h = (1 + cos(pi t / T)) / 2 for t < T, then 0
    (smooth in position and rate). Precisely x2_ref = (phi0 h, phi0 h', psi0 h, psi0 h') with phi0, psi0 of the
    start pose.

    Parameters
    ----------
    t : float
        Time since the start [s].
    x2_start : numpy.ndarray
        Start pose (..., 4) = (phi, phidot, psi, psidot) [rad, rad/s, rad, rad/s]; only phi and psi are used.
    duration : float
        Duration T of the trajectory [s]; T <= 0 gives a zero reference.

    Returns
    -------
    ref : numpy.ndarray
        x2_ref (..., 4) [rad, rad/s, rad, rad/s].
    rate : numpy.ndarray
        Its time derivative (..., 4) [rad/s, rad/s^2, rad/s, rad/s^2].

    References
    ----------
    Kazeminasab et al., Fig. 12 (the trajectory generator computes the desired stabilizing states).
    """
    phi0, psi0 = x2_start[..., 0], x2_start[..., 2]
    if duration <= 0 or t >= duration:
        zero = np.zeros_like(x2_start)
        return zero, zero
    w = math.pi / duration
    h, dh, ddh = 0.5 * (1 + math.cos(w * t)), -0.5 * w * math.sin(w * t), -0.5 * w * w * math.cos(w * t)
    ref = np.stack([phi0 * h, phi0 * dh, psi0 * h, psi0 * dh], -1)
    rate = np.stack([phi0 * dh, phi0 * ddh, psi0 * dh, psi0 * ddh], -1)
    return ref, rate


def ramp_reference(t, desired_velocity, acceleration):
    """Trajectory generator: a smooth velocity ramp V_ref(t) [m/s] to the desired velocity V_d.

    V_ref = V_d (1 - cos(pi t / T)) / 2 for t < T, then V_d [m/s], with
    T = pi |V_d| / (2 a) so that its peak acceleration is ``acceleration`` [m/s^2]. The acceleration starts and
    ends at zero: a step in acceleration is what the accelerometer would read as a sudden tilt.

    Parameters
    ----------
    t : float or array_like
        Time since the start [s].
    desired_velocity : float or array_like
        Desired robot velocity V_d along the pipe [m/s].
    acceleration : float
        Peak acceleration a of the ramp [m/s^2].

    Returns
    -------
    numpy.ndarray
        Reference velocity V_ref [m/s], broadcast over ``t`` and ``desired_velocity``.

    References
    ----------
    Kazeminasab et al., Figs. 11-12 (desired linear velocity V_d, trajectory generator).
    """
    desired = np.asarray(desired_velocity, float)
    t = np.asarray(t, float)
    duration = np.pi * np.abs(desired) / (2.0 * acceleration)
    phase = np.clip(t / np.where(duration > 0, duration, 1.0), 0.0, 1.0)
    return np.where(duration > 0, desired * 0.5 * (1.0 - np.cos(np.pi * phase)), desired)


def _matvec(matrix, vector):
    """``matrix`` (i, j) or one per run (..., i, j) times ``vector`` (..., j)."""
    subscripts = "ij,...j->...i" if np.ndim(matrix) == 2 else "...ij,...j->...i"
    return np.einsum(subscripts, matrix, vector)


def _wheel_axis(value, shape: tuple[int, ...]):
    """A per-run number (``shape`` or ``shape`` + (1,)) as ``shape`` + (1,); a scalar unchanged."""
    return np.reshape(np.asarray(value, float), shape + (1,)) if np.ndim(value) else value


@dataclass
class CombinedController:
    """Fig. 12 controller for a batch of ``shape`` runs (module docstring).

    Parameters
    ----------
    K : numpy.ndarray
        LQR gain (3, 4) [N*m/rad, N*m*s/rad] (eq 22), or one per run (*shape, 3, 4) (a batch of designs).
    pid_gains : PidGains
        Gains of the wheel-speed PID.
    wheel_radius : float or numpy.ndarray
        Wheel radius R_w [m], or one per run (``shape``, or ``shape`` + (1,)).
    armature_resistance : float or numpy.ndarray
        Armature resistance R_a, motor plus driver bridge [ohm], or one per run.
    torque_per_amp : float or numpy.ndarray
        Wheel torque per ampere n eta k_t [N*m/A], or one per run.
    acceleration : float
        Peak acceleration of the velocity ramp of the trajectory generator [m/s^2].
    shape : tuple of int, optional
        Batch shape of the runs.
    use_lqr : bool, optional
        Add the LQR stabilizer (False: the PID loops alone).
    A2 : numpy.ndarray or None, optional
        State matrix (4, 4) of eq 19 for the tilt feedforward [SI: 1/s, 1/s^2], or one per run (*shape, 4, 4);
        None: no tilt trajectory.
    B2 : numpy.ndarray or None, optional
        Input matrix (4, 3) of eq 19 [rad/(s^2*N*m) in the acceleration rows], or one per run (*shape, 4, 3).
    tilt_time : float, optional
        Duration T of the tilt trajectory from the start pose to zero [s]; 0 for the plain -K x2_hat.
    speed_feedback : {"mean", "per_wheel"}, optional
        Every loop sees the mean of the three wheel speeds (default), or each its own encoder.
    output_limit : float or numpy.ndarray or None, optional
        Voltage saturation +/- [V] per run (broadcast to ``shape``: runs at different supplies); default the PID
        gains' ``output_limit``.
    feedforward : callable or None, optional
        Tilt feedforward (x2_ref (..., 4), x2_ref' (..., 4)) -> torques (..., 3) [N*m] in place of the linear
        B2^+ (x2_ref' - A2 x2_ref); None: the linear one. Used only with a tilt trajectory (A2 given, tilt_time > 0).

    References
    ----------
    Kazeminasab et al., Fig. 12 (combined LQR-velocity controller), eq 24 (u2 = -K x2), Fig. 11 (velocity PIDs).
    """

    K: np.ndarray                 # 3 x 4 LQR gain [N*m/rad, N*m*s/rad]
    pid_gains: PidGains
    wheel_radius: float           # [m]
    armature_resistance: float    # R_a [ohm], motor plus driver bridge
    torque_per_amp: float         # n eta k_t [N*m/A] at the wheel
    acceleration: float           # ramp of the trajectory generator [m/s^2]
    shape: tuple[int, ...] = ()
    use_lqr: bool = True
    A2: np.ndarray | None = None  # model for the tilt feedforward (None: no tilt trajectory)
    B2: np.ndarray | None = None
    tilt_time: float = 0.0        # duration T of the tilt trajectory from the start pose to zero [s]
    speed_feedback: str = "mean"  # "mean": every loop sees the mean of the three wheel speeds; "per_wheel": its own
    output_limit: float | np.ndarray | None = None  # saturation per run [V]; None: the PID gains' limit
    feedforward: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None  # None: linear B2^+ (x2_ref' - A2 x2_ref)

    def __post_init__(self):
        wheels = 3 if self.speed_feedback == "per_wheel" else 1
        self.pids = DiscretePid(self.pid_gains, (*self.shape, wheels))
        self.x2_start = None
        limit = self.pid_gains.output_limit if self.output_limit is None else self.output_limit
        self._limit = np.broadcast_to(np.asarray(limit, dtype=float), self.shape)[..., None]
        # Per-run numbers (a batch of designs) get a trailing wheel axis against the (..., 3) wheel arrays.
        self._radius, self._resistance, self._torque_per_amp = (
            _wheel_axis(v, self.shape) for v in (self.wheel_radius, self.armature_resistance, self.torque_per_amp))

    def stabilizer_torque(self, t: float, x2_hat: np.ndarray) -> np.ndarray:
        """Wheel torques [N*m] of the LQR stabilizer with the feedforward along the tilt trajectory.

        LQR on the error to the tilt trajectory plus the model feedforward that keeps the body on it:
        tau = -K (x2_hat - x2_ref) + B2^+ (x2_ref' - A2 x2_ref); plain -K x2_hat without a trajectory. The first
        call stores ``x2_hat`` as the start pose of the trajectory.

        Parameters
        ----------
        t : float
            Time since the start [s].
        x2_hat : numpy.ndarray
            Estimated stabilizing states (..., 4) = (phi, phidot, psi, psidot) [rad, rad/s, rad, rad/s].

        Returns
        -------
        numpy.ndarray
            Stabilizer torques (..., 3) [N*m].

        References
        ----------
        Kazeminasab et al., eq 24 (u2 = -K x2) and Fig. 12 (trajectory generator for the stabilizing states).
        """
        if self.A2 is None or self.tilt_time <= 0:
            return self.lqr_torque(x2_hat)
        if self.x2_start is None:
            self.x2_start = np.array(x2_hat, float)
        ref, rate = tilt_reference(t, self.x2_start, self.tilt_time)
        if self.feedforward is not None:
            return self.lqr_torque(x2_hat - ref) + self.feedforward(ref, rate)
        rows = [1, 3]  # the acceleration rows of x2' = A2 x2 + B2 tau
        need = (rate - _matvec(self.A2, ref))[..., rows]
        feedforward = _matvec(np.linalg.pinv(np.asarray(self.B2)[..., rows, :]), need)
        return self.lqr_torque(x2_hat - ref) + feedforward

    def lqr_torque(self, x2_hat: np.ndarray) -> np.ndarray:
        """tau_lqr = -K x2_hat, shape (..., 3) [N*m].

        Parameters
        ----------
        x2_hat : numpy.ndarray
            Estimated stabilizing states (..., 4) = (phi, phidot, psi, psidot) [rad, rad/s, rad, rad/s].

        Returns
        -------
        numpy.ndarray
            LQR torques (..., 3) [N*m].

        References
        ----------
        Kazeminasab et al., eq 24 (u2 = -K x2).
        """
        return -_matvec(self.K, x2_hat)

    def voltage_for_torque(self, torque: np.ndarray) -> np.ndarray:
        """dV = R_a tau / (n eta k_t) [V].

        Parameters
        ----------
        torque : numpy.ndarray
            Extra wheel torques (..., 3) [N*m].

        Returns
        -------
        numpy.ndarray
            Extra armature voltages (..., 3) [V] (quasi-static current through R_a).
        """
        return self._resistance * torque / self._torque_per_amp

    def update(self, t: float, desired_velocity, x2_hat: np.ndarray, wheel_speed_hat: np.ndarray):
        """Motor voltages (..., 3) [V] for the estimated states and wheel speeds [rad/s] at time ``t``.

        Parameters
        ----------
        t : float
            Time since the start [s].
        desired_velocity : float or array_like
            Desired robot velocity V_d [m/s].
        x2_hat : numpy.ndarray
            Estimated stabilizing states (..., 4) = (phi, phidot, psi, psidot) [rad, rad/s, rad, rad/s].
        wheel_speed_hat : numpy.ndarray
            Estimated wheel speeds (..., 3) [rad/s].

        Returns
        -------
        numpy.ndarray
            Saturated motor voltages (..., 3) [V].

        References
        ----------
        Kazeminasab et al., Fig. 12 (combined controller) and eq 25 (wheel speeds approximately equal).
        """
        v_ref = ramp_reference(t, desired_velocity, self.acceleration)
        w_ref = np.broadcast_to(np.asarray(v_ref, float)[..., None] / self._radius, wheel_speed_hat.shape)
        feedforward = self.voltage_for_torque(self.stabilizer_torque(t, x2_hat)) if self.use_lqr else 0.0
        limit = self._limit
        if self.speed_feedback == "per_wheel":
            return self.pids.update(w_ref, wheel_speed_hat, feedforward, limit=limit)
        # One speed loop on the mean wheel speed gives the common voltage; the anti-windup tracks the mean
        # saturation deficit, so the integral never picks up a differential part.
        common = self.pids.unsaturated(w_ref[..., :1], np.mean(wheel_speed_hat, axis=-1, keepdims=True))
        raw = common + feedforward
        out = np.clip(raw, -limit, limit)
        self.pids.integrate(common, common + np.mean(out - raw, axis=-1, keepdims=True))
        return out
