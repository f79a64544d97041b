"""Closed-loop simulation of a batch of runs: plant + sensors + observer + discrete controller (Fig. 12).

The continuous plant is integrated over each controller sample interval with the motor voltages held
(zero-order hold), by the fixed-step RK4 here or by ``scipy.integrate.solve_ivp`` (method and tolerances
recorded). All runs of a batch are stacked into one state vector, so one call advances every run: that is the
batch mode (with solve_ivp the runs share the step-size control, which the tolerances make safe; the fixed step is
the same for every run, so a run's result does not depend on its batch). Per-run state: q = (x, phi, psi), qdot,
the wheel angles theta (for the encoders) and, with dynamic electrics, the motor currents.

Integrator (``SimSetup.method``): ``auto`` is the fixed-step RK4, RK45 with the dynamic motor electrics, or
Radau when the mechanics says it is stiff (the lateral wheel-wall friction: damping mu N / v_reg on the tilt
rates, eigenvalues near -2e4 1/s; docs/model.md, 7b). RK4 takes ceil(T_s / ``fixed_step``) equal steps per
sample, more if the plant's fastest mode at the start (a finite-difference Jacobian) needs |lambda| h <= 2
(docs/control.md, "Fixed-step integrator").
Radau and BDF get a block-diagonal finite-difference Jacobian (the runs are independent: it costs one evaluation
per state of a run, not per state of the batch) that is kept from one sample to the next, LSODA the band of the
blocks; the implicit methods take ``rate_atol`` on the rates.

At each sample the sensors are read (BMI160 model at the controller rate, encoders by pulse timing, eq 25),
the Mahony filter updates, and the controller computes the next voltages. They reach the motors
``computation_delay`` samples later (``control.computation_delay``): the voltages computed at sample k are held
from sample k + delay on. The robot is held at its initial pose with the controller already running, so the
outputs in flight at t = 0 are the first sample's (the hold command), not 0 V. With ``open_loop`` no feedback
at all runs: the motors coast (zero current).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse
from scipy.integrate import solve_ivp

from inpipe_design.calc.constants import STANDARD_GRAVITY
from inpipe_design.control.combined import CombinedController, ramp_reference, tilt_reference
from inpipe_design.control.observer import EncoderSpeed, ImuModel, MahonyFilter, rotation_pitch_yaw
from inpipe_design.control.pid import PidGains
from inpipe_design.errors import ConfigError
from inpipe_design.sim import progress as sim_progress
from inpipe_design.sim.disturbance import BatchDisturbances
from inpipe_design.sim.mechanics import tilt_feedforward
from inpipe_design.sim.plant import DragLaw, MechanicalModel, MotorElectrics, drag_fluctuation

__all__ = ["SimSetup", "RunBatch", "BatchTrace", "SampledController", "simulate_batch", "resolve_method",
           "IMPLICIT_METHODS", "FIXED_STEP_METHODS", "substeps_per_sample", "fastest_mode",
           "RK4_MAX_STEPS_PER_SAMPLE", "RK4_STABILITY_LIMIT", "reference_velocity", "reference_tilt"]

#: solve_ivp methods that use a Jacobian (stiff solvers).
IMPLICIT_METHODS = ("Radau", "BDF", "LSODA")
#: Fixed-step methods, integrated here (not by solve_ivp): the classic fourth-order Runge-Kutta.
FIXED_STEP_METHODS = ("RK4",)


@dataclass(frozen=True)
class SimSetup:
    """Everything but the initial conditions: plant, sensors, controller, integrator (SI units).

    ``voltage_limit`` is the motors' voltage limit V_s - V_0 [V] of a run that gives none of its own;
    ``voltage_limits`` names the limits of the design's supply corners (e.g. ``nominal``, ``end_of_discharge``)
    for the caller that picks one per run (:class:`RunBatch` ``voltage_limit``).
    """

    mechanics: MechanicalModel
    motors: MotorElectrics
    drag: DragLaw
    K: np.ndarray
    pid_gains: PidGains
    voltage_limit: float
    sample_time: float
    ramp_acceleration: float
    imu: ImuModel
    mahony_kp: float
    mahony_ki: float
    pulses_per_wheel_turn: float
    timer_resolution: float
    encoder_timeout: float
    inclination: float = 0.0
    method: str = "RK45"
    fixed_step: float = 5e-3
    rtol: float = 1e-6
    atol: float = 1e-8
    rate_atol: float = 1e-5
    drag_correlation_time: float = 0.5
    speed_feedback: str = "mean"
    A2: np.ndarray | None = None
    B2: np.ndarray | None = None
    tilt_time: float = 0.0
    voltage_limits: dict[str, float] | None = None
    computation_delay: int = 0
    #: ``control.trajectory.tilt_feedforward``: "linear" B2^+ (x2_ref' - A2 x2_ref), "nonlinear" the model's
    #: J^T tau = M qdd_ref - F (sim.mechanics.tilt_feedforward).
    tilt_feedforward: str = "linear"
    #: ``sensors.encoder.speed_method``: "last_period" (eq 25) or "mt" (control.observer.EncoderSpeed).
    encoder_speed_method: str = "last_period"

    @property
    def gravity_world(self) -> np.ndarray:
        """Gravity in world axes [m/s^2] (X along the pipe, rising at the inclination; Z up)."""
        eps = self.inclination
        return STANDARD_GRAVITY * np.array([-math.sin(eps), 0.0, -math.cos(eps)])


@dataclass(frozen=True)
class RunBatch:
    """Initial conditions and commands of B runs (arrays of length B) sharing one duration [s].

    ``voltage_limit`` (B,) is each run's motor voltage limit [V] (its supply minus the driver drop); None: the
    setup's ``voltage_limit`` for every run. ``disturbances`` (B entries, a disturbance or None; sim.disturbance)
    and ``estimate_error`` (B, 2) [rad], the observer's initial error in (phi, psi).
    """

    phi0: np.ndarray
    psi0: np.ndarray
    velocity: np.ndarray
    duration: float
    drag_fluctuation: np.ndarray
    seeds: np.ndarray
    drag_enabled: np.ndarray
    voltage_limit: np.ndarray | None = None
    disturbances: tuple | None = None
    estimate_error: np.ndarray | None = None

    @property
    def size(self) -> int:
        return len(self.phi0)

    @staticmethod
    def of(phi0, psi0, velocity, duration, drag_fluctuation=0.0, seeds=0, drag_enabled=True,
           voltage_limit=None, disturbances=None, estimate_error=None) -> RunBatch:
        phi0 = np.atleast_1d(np.asarray(phi0, float))
        n = len(phi0)

        def full(value, dtype=float):
            return np.broadcast_to(np.asarray(value, dtype), (n,)).copy()

        errors = None if estimate_error is None else np.broadcast_to(np.asarray(estimate_error, float), (n, 2)).copy()
        return RunBatch(phi0, full(psi0), full(velocity), float(duration), full(drag_fluctuation),
                        full(seeds, np.int64), full(drag_enabled, bool),
                        None if voltage_limit is None else full(voltage_limit),
                        None if disturbances is None else tuple(disturbances), errors)

    def voltage_limits(self, default: float) -> np.ndarray:
        """Each run's voltage limit [V], ``default`` where the batch gives none."""
        if self.voltage_limit is not None:
            return self.voltage_limit
        return np.broadcast_to(np.asarray(default, float), (self.size,)).copy()  # one per run when stacked


@dataclass
class BatchTrace:
    """Recorded time series at the controller samples, arrays shaped (T, B, ...), SI units."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    voltage: np.ndarray
    current: np.ndarray
    torque: np.ndarray
    body_rate: np.ndarray
    estimate: np.ndarray          # (T, B, 2) phi_hat, psi_hat
    velocity_estimate: np.ndarray  # (T, B) mean of the encoders' eq 25 speeds
    normal_force: np.ndarray
    drag_force: np.ndarray
    integrator: dict = field(default_factory=dict)
    lost_time: np.ndarray | None = None  # (B,) time a run left the model's domain (a wheel off the wall), NaN
    disturbance_force: np.ndarray | None = None  # (T, B, 3) external generalized force on (x, phi, psi)
    wall_offset: np.ndarray | None = None        # (T, B, 3) radial inward offset of the wall under each wheel [m]
    flow_speed: np.ndarray | None = None         # (T, B) signed flow speed of the drag law [m/s]


def _wheel_axis(value):
    """A per-run number (B,) (a batch of designs, ``sim.stack``) as (B, 1) against (B, 3) wheel arrays; a scalar
    unchanged."""
    return np.asarray(value, float)[:, None] if np.ndim(value) == 1 else value


def _body_rate(phi_rate, psi, psi_rate):
    """Body angular velocity in body axes (phidot sin psi, phidot cos psi, psidot) [rad/s] (docs/model.md)."""
    return np.stack([phi_rate * np.sin(psi), phi_rate * np.cos(psi), psi_rate], -1)


def resolve_method(setup: SimSetup) -> str:
    """The integrator of ``setup``: ``auto`` -> Radau for stiff mechanics (``mechanics.stiff``), RK45 with the
    dynamic motor electrics (the armature's L / R_a, tens of microseconds, needs the error control), else the
    fixed-step RK4 (its step ``fixed_step`` is justified by tests/sim_fixed_step_test.py, docs/control.md)."""
    if setup.method != "auto":
        return setup.method
    if getattr(setup.mechanics, "stiff", False):
        return "Radau"
    return "RK45" if setup.motors.model == "dynamic" else "RK4"


#: Largest |lambda| h of the fixed-step RK4 (its stability interval on the negative real axis ends at 2.785).
RK4_STABILITY_LIMIT = 2.0


#: Most fixed RK4 steps per controller sample the fastest mode may ask for. The stiffest plant here (the lateral
#: wall friction, |lambda| ~ 2e4 1/s, which ``auto`` gives to Radau) needs T_s |lambda| / 2 = 50 at the 5 ms
#: sample; more than this is no plant to integrate with a fixed step, and a finite-difference Jacobian across the
#: domain's edge gives such a number (a run frozen in one evaluation and not in the next): it is refused, not
#: integrated for hours.
RK4_MAX_STEPS_PER_SAMPLE = 10_000


def substeps_per_sample(setup: SimSetup, fastest_mode: float = 0.0) -> int:
    """Fixed steps per controller sample: the sample time over ``fixed_step``, rounded up (the zero-order hold
    changes the voltages at the samples only, so each step lies inside one sample), and at least
    T_s |lambda|_max / :data:`RK4_STABILITY_LIMIT` for the plant's fastest mode ``fastest_mode`` [1/s]."""
    by_step = math.ceil(setup.sample_time / setup.fixed_step - 1e-9)
    by_mode = math.ceil(setup.sample_time * fastest_mode / RK4_STABILITY_LIMIT - 1e-9) if fastest_mode > 0 else 1
    if by_mode > RK4_MAX_STEPS_PER_SAMPLE:
        # A design the fixed step cannot carry, not a disturbance of one run: the whole step stops (exit 2).
        raise ConfigError(f"simulation.method = {setup.method}: the fixed-step RK4 would need {by_mode} steps a "
                          f"sample for the plant's fastest mode ({fastest_mode:.3g} 1/s; at most "
                          f"{RK4_MAX_STEPS_PER_SAMPLE}): use simulation.method Radau")
    return max(1, by_step, by_mode)


def fastest_mode(rhs, y: np.ndarray, runs: int, n_state: int, frozen=None) -> float:
    """Largest |eigenvalue| [1/s] of the plant's Jacobian over the runs at the state ``y`` (B, n_state), the
    voltages held: forward differences, one batch evaluation per state (the runs are independent).

    ``frozen``, if given, returns after the evaluations a (B,) mask of the runs the right-hand side froze (left the
    model) in any of them: their rows are differences between a frozen and a moving run, not derivatives, and are
    left out."""
    y = np.asarray(y, float)
    f0 = rhs(0.0, y.ravel()).reshape(runs, n_state)
    blocks = np.empty((runs, n_state, n_state))
    for j in range(n_state):
        step = 1e-7 * np.maximum(1.0, np.abs(y[:, j]))
        shifted = y.copy()
        shifted[:, j] += step
        blocks[:, :, j] = (rhs(0.0, shifted.ravel()).reshape(runs, n_state) - f0) / step[:, None]
    keep = np.all(np.isfinite(blocks), axis=(1, 2))
    if frozen is not None:
        keep &= ~np.asarray(frozen(), bool)
    blocks = blocks[keep]
    return float(np.max(np.abs(np.linalg.eigvals(blocks)))) if len(blocks) else 0.0


def _solver_options(method: str, setup: SimSetup, runs: int, n_state: int) -> dict:
    """Tolerances and Jacobian structure for solve_ivp: scalar atol for the explicit methods; for the implicit
    ones the rates' ``rate_atol`` and the batch's block-diagonal sparsity (band for LSODA)."""
    if method not in IMPLICIT_METHODS:
        return {"atol": setup.atol}
    atol = np.full((runs, n_state), setup.atol)
    atol[:, 3:6] = max(setup.atol, setup.rate_atol)
    options = {"atol": atol.ravel()}
    if method == "LSODA":
        options.update(lband=n_state - 1, uband=n_state - 1)
    return options


class _BatchJacobian:
    """Forward-difference Jacobian of the batch right-hand side for Radau and BDF, block-diagonal (a run's state
    does not enter another run's rates), kept from one sample to the next.

    Each state of a run is shifted in every run at once, so a Jacobian costs ``n_state + 1`` evaluations whatever
    the batch size. solve_ivp restarts at each sample (the voltages step), and an implicit method would compute
    a Jacobian at every start: the first request of a sample gets the last matrix instead (as if one integration
    went on across the sample boundary); a further request in that sample (Newton did not converge with it) gets
    a fresh one.
    """

    def __init__(self, fun, runs: int, n_state: int):
        self.fun, self.runs, self.n_state = fun, runs, n_state
        self.matrix = None
        self.reuse = False
        self.evaluations = 0
        self.computed = 0
        self.reused = 0

    def new_sample(self) -> None:
        self.reuse = self.matrix is not None

    def __call__(self, t, flat):
        if self.reuse:
            self.reuse = False
            self.reused += 1
            return self.matrix
        y = np.asarray(flat, float).reshape(self.runs, self.n_state)
        f0 = self.fun(t, y.ravel()).reshape(self.runs, self.n_state)
        blocks = np.empty((self.runs, self.n_state, self.n_state))
        for j in range(self.n_state):
            step = 1.5e-8 * np.maximum(1.0, np.abs(y[:, j]))
            shifted = y.copy()
            shifted[:, j] += step
            blocks[:, :, j] = (self.fun(t, shifted.ravel()).reshape(self.runs, self.n_state) - f0) / step[:, None]
        self.evaluations += self.n_state + 1
        self.computed += 1
        self.matrix = scipy.sparse.block_diag(list(blocks), format="csc")
        return self.matrix


class SampledController:
    """Sensors, observer and discrete controller of a batch of B runs, called once per control sample.

    The one home of the sampled side of the loop (module docstring): the seeded IMU biases and noise, the Mahony
    filter, the encoders, the LQR-PID controller with its computation delay and the drag fluctuation. The plant's
    integrator calls :meth:`sense` at each sample instant with the true pose and rates, records, then calls
    :meth:`command` for the voltages held over the next sample (``simulate_batch``; the MuJoCo co-simulation,
    ``inpipe_design.cosim.loop``, drives the same object).
    """

    def __init__(self, setup: SimSetup, runs: RunBatch, steps: int, *, open_loop: bool = False):
        B, ts = runs.size, setup.sample_time
        self.setup, self.runs, self.open_loop = setup, runs, open_loop
        mech, motors = setup.mechanics, setup.motors
        # Every run draws its biases and noise from its own seed, so a run is the same alone or in any batch.
        self.gyro_bias = np.empty((B, 3))
        self.accel_bias = np.empty((B, 3))
        self.normals = np.empty((steps + 1, B, 7))  # gyro (3), accelerometer (3), drag fluctuation innovation (1)
        for b, seed in enumerate(runs.seeds):
            rng = np.random.default_rng(int(seed))
            self.gyro_bias[b], self.accel_bias[b] = setup.imu.draw_biases(rng)
            self.normals[:, b, :] = rng.standard_normal((steps + 1, 7))
        self.fluctuation = np.zeros(B)
        self.controller = CombinedController(
            K=setup.K, pid_gains=setup.pid_gains, wheel_radius=mech.wheel_radius,
            armature_resistance=motors.resistance, torque_per_amp=motors.torque_per_amp,
            acceleration=setup.ramp_acceleration, shape=(B,), speed_feedback=setup.speed_feedback, A2=setup.A2,
            B2=setup.B2, tilt_time=setup.tilt_time, output_limit=runs.voltage_limits(setup.voltage_limit),
            feedforward=_feedforward(setup))
        self.mahony = MahonyFilter(setup.mahony_kp, setup.mahony_ki, ts, shape=(B,), inclination=setup.inclination)
        #: R_w, (B, 1) for a batch of designs (per-run radii, sim.stack) against the (B, 3) wheel arrays.
        self.wheel_radius = _wheel_axis(mech.wheel_radius)
        self.encoders = EncoderSpeed(setup.pulses_per_wheel_turn, self.wheel_radius, setup.timer_resolution,
                                     setup.encoder_timeout, shape=(B, 3), method=setup.encoder_speed_method)
        self.pending: deque = deque()  # voltages computed but not yet written (computation delay): oldest next
        self.drag_factor = np.zeros(B)
        self.drag_on = runs.drag_enabled.astype(float)

    def sense(self, k: int, t: float, rotation: np.ndarray, body_rate: np.ndarray, accel_world: np.ndarray,
              wheel_angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Read the sensors at sample ``k`` (time ``t`` [s]) and update the observer.

        ``rotation`` (B, 3, 3) body -> world, ``body_rate`` (B, 3) [rad/s] in body axes, ``accel_world`` (B, 3)
        [m/s^2] the body's acceleration, ``wheel_angles`` (B, 3) [rad]. Returns the estimated tilt states
        x2_hat = (phi, phidot, psi, psidot) (B, 4) and the encoders' wheel speeds (B, 3) [rad/s].
        """
        setup, runs = self.setup, self.runs
        specific_force = np.einsum("bji,bj->bi", rotation, accel_world - setup.gravity_world)
        gyro, accel = setup.imu.measure(body_rate, specific_force, None, self.gyro_bias, self.accel_bias,
                                        normals=(self.normals[k, :, 0:3], self.normals[k, :, 3:6]))
        if k == 0:
            # phi from gravity; psi (yaw about the body z axis) is not observable from gravity near phi = 0,
            # so the filter starts from the known placement psi0 and integrates the gyro (docs/control.md).
            # A scenario's estimate_error offsets the start of the estimate from the true tilt.
            error = runs.estimate_error if runs.estimate_error is not None else np.zeros((runs.size, 2))
            self.mahony.initialize(accel, psi=runs.psi0 + error[:, 1], phi_offset=error[:, 0])
        else:
            self.mahony.update(gyro, accel)
        phi_hat, psi_hat = self.mahony.pitch_yaw()
        phid_hat, psid_hat = self.mahony.pitch_yaw_rates(gyro)
        x2_hat = np.stack([phi_hat, phid_hat, psi_hat, psid_hat], -1)
        wheel_speed = self.encoders.update(t, wheel_angles) / self.wheel_radius
        return x2_hat, wheel_speed

    def command(self, k: int, t: float, x2_hat: np.ndarray, wheel_speed: np.ndarray) -> np.ndarray:
        """The voltages (B, 3) [V] held from sample ``k`` to ``k + 1``; advances the drag fluctuation.

        The controller's output is written ``computation_delay`` samples later (zero-order hold); open loop: 0 V.
        """
        setup, runs = self.setup, self.runs
        if self.open_loop:
            voltage = np.zeros((runs.size, 3))
        else:
            command = self.controller.update(t, runs.velocity, x2_hat, wheel_speed)
            if k == 0:  # held at the initial pose, the controller running: the outputs in flight hold it too
                self.pending.extend(command.copy() for _ in range(setup.computation_delay))
            self.pending.append(command)
            voltage = self.pending.popleft()
        self.fluctuation = drag_fluctuation(self.normals[k, :, 6], self.fluctuation, setup.sample_time,
                                            setup.drag_correlation_time)
        self.drag_factor = self.drag_on * np.maximum(0.0, 1.0 + runs.drag_fluctuation * self.fluctuation)
        return voltage


def _feedforward(setup: SimSetup):
    """The controller's tilt feedforward: None for the linear one (the controller's own), else the model's."""
    if setup.tilt_feedforward == "linear":
        return None
    if setup.tilt_feedforward != "nonlinear":
        raise ValueError(f"tilt_feedforward {setup.tilt_feedforward!r}: expected 'linear' or 'nonlinear'")
    return tilt_feedforward(setup.mechanics)


def simulate_batch(setup: SimSetup, runs: RunBatch, *, open_loop: bool = False) -> BatchTrace:
    """Simulate every run of ``runs`` for ``runs.duration`` seconds (module docstring)."""
    B = runs.size
    mech, motors = setup.mechanics, setup.motors
    dynamic = motors.model == "dynamic"
    n_mech = 9
    n_state = n_mech + (3 if dynamic else 0)
    ts = setup.sample_time
    steps = int(round(runs.duration / ts))
    method = resolve_method(setup)
    fixed_steps = 0
    if method in FIXED_STEP_METHODS and motors.model == "dynamic":
        raise ValueError("the fixed-step RK4 cannot carry the dynamic motor electrics (L / R_a is far below any "
                         "sensible step): use simulation.method RK45 or Radau, or motor_electrics quasi_static")
    solver_options = _solver_options(method, setup, B, n_state) if not fixed_steps else {}

    y = np.zeros((B, n_state))
    y[:, 1], y[:, 2] = runs.phi0, runs.psi0

    loop = SampledController(setup, runs, steps, open_loop=open_loop)

    voltage = np.zeros((B, 3))
    alive = np.ones(B, bool)        # runs still inside the model's domain
    lost_now = np.zeros(B, bool)    # set by the right-hand side when a run leaves it
    lost_time = np.full(B, np.nan)
    disturbances = BatchDisturbances(runs.disturbances or [None] * B, steps, ts, mech.wheel_radius, runs.velocity,
                                     setup.drag.flow_speed)
    if hasattr(mech, "reset"):
        mech.reset()  # the batch's numbers must not depend on the batch integrated before it
    bump_capable = hasattr(mech, "wall_offset")
    if disturbances.has_bump and not bump_capable:
        raise ValueError("a joint_bump disturbance needs mechanics with a wall_offset (sim.mechanics)")
    if bump_capable:
        mech.wall_offset = None
    sample = [0]  # the sample being integrated (the held turbulence value)

    def inputs_at(t):
        """(flow speed (B,) or None, generalized force (B, 3) or None) at time t; sets the bump's wall offset."""
        if disturbances.has_bump:
            mech.wall_offset = disturbances.wall_offset(t)
        flow = disturbances.flow_speed(t) if disturbances.has_flow else None
        force = disturbances.generalized_force(t, sample[0]) if disturbances.has_torque else None
        return flow, force

    def currents_of(state, volts, axial):
        q, qd = state[:, 0:3], state[:, 3:6]
        rates = mech.wheel_rates(q, qd, axial)
        if open_loop:
            return np.zeros((state.shape[0], 3)), rates
        if dynamic:
            return state[:, n_mech:], rates
        return motors.quasi_static_current(volts, rates), rates

    def rhs(_t, flat):
        state = flat.reshape(B, n_state)
        q, qd = state[:, 0:3], state[:, 3:6]
        flow, external = inputs_at(_t) if disturbances.any else (None, None)
        axial = setup.drag.force(qd[:, 0], loop.drag_factor, flow)
        current, rates = currents_of(state, voltage, axial)
        tau = motors.torque_per_amp * current
        if external is None:
            qdd = mech.accelerations(q, qd, tau, axial)
        else:
            qdd = mech.accelerations(q, qd, tau, axial, generalized_force=external)
        out = np.empty_like(state)
        out[:, 0:3] = qd
        out[:, 3:6] = qdd
        out[:, 6:9] = rates
        if dynamic:
            out[:, n_mech:] = 0.0 if open_loop else motors.current_rate(voltage, state[:, n_mech:], rates)
        # A run that left the model (a wheel off the wall: NaN) is frozen and marked lost.
        bad = ~np.all(np.isfinite(out), axis=1) | ~alive
        if np.any(bad):
            lost_now[bad & alive] = True
            out[bad] = 0.0
        return out.ravel()

    record = {k: [] for k in ("t", "q", "qd", "voltage", "current", "torque", "body_rate", "estimate",
                              "velocity_estimate", "normal_force", "drag_force", "disturbance_force",
                              "wall_offset", "flow_speed")}
    previous_qd = y[:, 3:6].copy()
    nfev = 0
    njev = 0
    jacobian = _BatchJacobian(rhs, B, n_state) if method in ("Radau", "BDF") else None
    if jacobian is not None:
        solver_options["jac"] = jacobian
    first_step = ts  # try the whole sample first; the error control shortens it when needed
    mode = 0.0
    if method in FIXED_STEP_METHODS:
        # the step is fixed, so its stability is checked once, at the start (the upright press is the stiffest)
        mode = fastest_mode(rhs, y, B, n_state, frozen=lost_now.copy)
        fixed_steps = substeps_per_sample(setup, mode)
        lost_now[:] = False  # a shifted state at the domain's edge is not the run's
        nfev += n_state + 1
    for k in range(steps + 1):
        t = k * ts
        q, qd = y[:, 0:3], y[:, 3:6]
        sample[0] = k
        flow_now, force_now = inputs_at(t) if disturbances.any else (None, None)
        # Sensors at the sample instant.
        R = rotation_pitch_yaw(q[:, 1], q[:, 2])
        accel_world = np.zeros((B, 3))
        accel_world[:, 0] = (qd[:, 0] - previous_qd[:, 0]) / ts if k > 0 else 0.0
        body_rate = _body_rate(qd[:, 1], q[:, 2], qd[:, 2])
        x2_hat, wheel_speed = loop.sense(k, t, R, body_rate, accel_world, y[:, 6:9])
        phi_hat, psi_hat = x2_hat[:, 0], x2_hat[:, 2]

        current, _ = currents_of(y, voltage, setup.drag.force(qd[:, 0], loop.drag_factor, flow_now))
        torque = motors.torque_per_amp * current
        traction = np.abs(torque) / _wheel_axis(mech.wheel_radius)
        record["t"].append(t)
        record["q"].append(np.where(alive[:, None], q, np.nan))
        record["qd"].append(np.where(alive[:, None], qd, np.nan))
        record["voltage"].append(voltage.copy())
        record["current"].append(current)
        record["torque"].append(torque)
        record["body_rate"].append(body_rate)
        record["estimate"].append(np.where(alive[:, None], np.stack([phi_hat, psi_hat], -1), np.nan))
        record["velocity_estimate"].append(np.where(alive, wheel_speed.mean(axis=1) * mech.wheel_radius, np.nan))
        record["normal_force"].append(mech.normal_forces(q, traction))
        record["drag_force"].append(setup.drag.force(qd[:, 0], loop.drag_factor, flow_now))
        record["disturbance_force"].append(np.zeros((B, 3)) if force_now is None else force_now)
        offset_now = mech.wall_offset if bump_capable else None
        record["wall_offset"].append(np.zeros((B, 3)) if offset_now is None else np.array(offset_now, float))
        record["flow_speed"].append(np.full(B, setup.drag.flow_speed) if flow_now is None else flow_now)
        sim_progress.advance(t)
        if k == steps:
            break

        voltage = loop.command(k, t, x2_hat, wheel_speed)
        previous_qd = qd.copy()
        if fixed_steps:
            new_y = _rk4(rhs, t, y.ravel(), ts / fixed_steps, fixed_steps).reshape(B, n_state)
            nfev += 4 * fixed_steps
        else:
            if jacobian is not None:
                jacobian.new_sample()
            solution = solve_ivp(rhs, (t, t + ts), y.ravel(), method=method, rtol=setup.rtol,
                                 first_step=min(first_step, (t + ts) - t), **solver_options)
            if not solution.success:
                raise RuntimeError(f"integration failed at t = {t:.4g} s: {solution.message} (rtol "
                                   f"{setup.rtol:g}, atol {setup.atol:g})")
            nfev += solution.nfev
            njev += 0 if jacobian is not None else getattr(solution, "njev", 0)
            if len(solution.t) > 1:
                first_step = min(ts, float(np.diff(solution.t)[-1]) * 1.5)
            new_y = solution.y[:, -1].reshape(B, n_state)
        lost = lost_now | ~np.all(np.isfinite(new_y), axis=1)
        if np.any(lost & alive):
            lost_time[lost & alive] = t + ts
            alive &= ~lost
        new_y[~alive] = y[~alive]
        lost_now[:] = False
        y = new_y

    if bump_capable:
        mech.wall_offset = None  # the mechanics may serve the next batch
    if jacobian is not None:
        nfev += jacobian.evaluations
        njev += jacobian.computed
    arrays = {key: np.asarray(value) for key, value in record.items()}
    integrator = {"method": method, "method_requested": setup.method, "rtol": setup.rtol, "atol": setup.atol,
                  "fixed_step_s": ts / fixed_steps if fixed_steps else None,
                  "steps_per_sample": fixed_steps or None,
                  "fastest_mode_per_s": mode if fixed_steps else None,
                  "rate_atol": max(setup.atol, setup.rate_atol) if method in IMPLICIT_METHODS else setup.atol,
                  "stiff_mechanics": bool(getattr(mech, "stiff", False)), "sample_time_s": ts,
                  "motor_electrics": motors.model, "rhs_evaluations": int(nfev), "jacobian_evaluations": int(njev),
                  "batch_size": B, "jacobian_reuses": jacobian.reused if jacobian is not None else 0,
                  "hold": "zero-order hold of the voltages over each sample",
                  "computation_delay_samples": int(setup.computation_delay)}
    integrator["runs_lost"] = int(np.sum(~alive))
    return BatchTrace(integrator=integrator, lost_time=lost_time, **arrays)


def _rk4(rhs, t: float, y: np.ndarray, h: float, steps: int) -> np.ndarray:
    """``steps`` classic fourth-order Runge-Kutta steps of size ``h`` [s] from (t, y): the fixed-step integrator.

    Every run of the batch takes the same steps, so a run's result does not depend on the others in its batch
    (the adaptive methods share one step-size control across the batch). The last stage reads the inputs just
    inside the step (at t + h (1 - 1e-9)): a disturbance that switches at a step's end (a torque step or a flow
    step starting at a sample) belongs to the next step, as its zero-order hold does; one that switches inside a
    step is integrated with an error of the order of the step."""
    end = 1.0 - 1e-9
    for j in range(steps):
        tj = t + j * h
        k1 = rhs(tj, y)
        k2 = rhs(tj + h / 2, y + (h / 2) * k1)
        k3 = rhs(tj + h / 2, y + (h / 2) * k2)
        k4 = rhs(tj + h * end, y + h * k3)
        y = y + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def reference_velocity(trace: BatchTrace, runs: RunBatch, acceleration: float) -> np.ndarray:
    """The trajectory generator's V_ref at the recorded times, (T, B) [m/s]."""
    return ramp_reference(trace.t[:, None], runs.velocity[None, :], acceleration)


def reference_tilt(trace: BatchTrace, setup: SimSetup) -> np.ndarray:
    """The controller's tilt reference (phi_ref, psi_ref) at the recorded times, (T, B, 2) [rad].

    With a tilt trajectory (``tilt_time`` > 0 and the model A2 given) it runs from the first estimate to zero as the
    controller's (``control.combined.tilt_reference``); otherwise (a step reference) it is zero.
    """
    out = np.zeros((len(trace.t), trace.q.shape[1], 2))
    if setup.A2 is None or setup.tilt_time <= 0:
        return out
    start = np.zeros((trace.q.shape[1], 4))
    start[:, 0], start[:, 2] = trace.estimate[0, :, 0], trace.estimate[0, :, 1]
    for k, t in enumerate(trace.t):
        ref, _ = tilt_reference(float(t), start, setup.tilt_time)
        out[k, :, 0], out[k, :, 1] = ref[:, 0], ref[:, 2]
    return out
