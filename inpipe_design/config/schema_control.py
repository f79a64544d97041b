"""Config sections of the controller, the sensors, the simulated scenarios and their pass/fail criteria (issue 5).

Key paths are public contracts: ``control.sample_time``, ``control.computation_delay``, ``control.lqr.Q``,
``control.lqr.R``, ``control.lqr.min_decay_ratio``, ``control.pid.*``, ``sensors.imu.*``, ``sensors.encoder.*``,
``scenarios`` (list of ``{name, phi0, psi0, velocity, duration, supply, disturbance, estimate_error, pipe_radius,
inclination, reference}``) and ``criteria.*``.

LQR weights are plain numbers in SI units of the states (rad, rad/s) and inputs (N*m): a list is the
diagonal, a nested list the full matrix. The schema checks them as the LQR step does (shape, finite entries,
symmetric, Q >= 0, R > 0, same tolerances as :func:`inpipe_design.control.lqr.weight_matrix`) and refuses
weights so large that the Riccati equation is numerically meaningless (:data:`MAX_WEIGHT`,
:data:`MAX_WEIGHT_RATIO`); only what needs the model (stabilizability, detectability) is left to the step.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, WithJsonSchema, model_validator

from inpipe_design.config.fields import Qty, SafeName, Section, plain_number, shown_value

__all__ = ["Lqr", "Pid", "Trajectory", "Control", "Imu", "Encoder", "Sensors", "Scenario", "Criteria",
           "Disturbance", "EstimateError", "DISTURBANCE_KEYS",
           "Simulation", "MAX_WEIGHT", "MAX_WEIGHT_RATIO"]

#: Largest magnitude of any LQR weight entry.
MAX_WEIGHT = 1e12
#: Largest ratio of the largest Q weight to the smallest R weight (the gain grows like its square root;
#: beyond it the Hamiltonian of the Riccati equation has eigenvalues too close to the imaginary axis).
MAX_WEIGHT_RATIO = 1e12
# Relative tolerance of the symmetry and definiteness checks: the LQR step's (control/lqr.py _RANK_TOL).
_TOL = 1e-9


def _weights(size: int, *, positive_definite: bool, name: str):
    """Validator of a weight matrix given as ``size`` diagonal numbers or a ``size`` x ``size`` nested list."""
    need = "positive definite (R > 0)" if positive_definite else "positive semidefinite (Q >= 0)"
    shape = f"{size} diagonal weights or a {size}x{size} matrix ({size} lists of {size} numbers)"

    def _validate(value: Any) -> list[float] | list[list[float]]:
        if isinstance(value, tuple):
            value = list(value)
        if not isinstance(value, list):
            raise ValueError(f"expected {shape}")
        if any(isinstance(row, list | tuple) for row in value):
            if len(value) != size or not all(isinstance(row, list | tuple) and len(row) == size for row in value):
                lengths = [len(row) if isinstance(row, list | tuple) else 1 for row in value]
                raise ValueError(f"expected {shape}; got {len(value)} row(s) of length(s) {lengths}"[:200])
            result: Any = [[plain_number(item, f"row {i} column {j} = {shown_value(item, 40)}")
                            for j, item in enumerate(row)] for i, row in enumerate(value)]
            largest = max(abs(v) for row in result for v in row)
            asymmetry = max(abs(result[i][j] - result[j][i]) for i in range(size) for j in range(size))
        else:
            if len(value) != size:
                raise ValueError(f"expected {shape}; got {len(value)} number(s)")
            result = [plain_number(item, f"item {i} = {shown_value(item, 40)}") for i, item in enumerate(value)]
            largest, asymmetry = max(abs(v) for v in result), 0.0
        if largest > MAX_WEIGHT:
            raise ValueError(f"a weight of {largest:.3g} is above {MAX_WEIGHT:.0e}, too large for the Riccati "
                             f"equation; scale Q and R down together (the gain depends on their ratio only)")
        scale = max(largest, 1.0)
        if not asymmetry <= _TOL * scale:  # np.allclose(M, M.T, atol=_TOL * scale, rtol=0)
            raise ValueError("the matrix must be symmetric (row i, column j equal to row j, column i)")
        _, smallest = _largest_eigenvalue(result)
        if (smallest <= _TOL * scale) if positive_definite else (smallest < -_TOL * scale):
            floor = f"above {_TOL:.0e} x the largest entry" if positive_definite else ">= 0"
            raise ValueError(f"the matrix must be {need}: its smallest eigenvalue is {smallest:.3g}, and every "
                             f"eigenvalue (for a diagonal: every weight) must be {floor}")
        return result

    schema = {"anyOf": [{"type": "array", "items": {"type": "number"}, "minItems": size, "maxItems": size},
                        {"type": "array", "minItems": size, "maxItems": size,
                         "items": {"type": "array", "items": {"type": "number"}, "minItems": size,
                                   "maxItems": size}}],
              "description": f"{name}: {shape}, plain numbers in SI, {need}, entries at most {MAX_WEIGHT:.0e}"}
    return Annotated[Any, BeforeValidator(_validate), WithJsonSchema(schema)]


def _largest_eigenvalue(weights: Any) -> tuple[float, float]:
    """(largest, smallest) eigenvalue of a checked weight matrix or diagonal.

    A diagonal's eigenvalues are its entries: no numpy then (kept out of ``config validate``'s start-up).
    """
    if not any(isinstance(row, list | tuple) for row in weights):  # a diagonal: its entries
        return float(max(weights)), float(min(weights))
    import numpy as np

    matrix = np.array(weights, dtype=float)
    values = np.linalg.eigvalsh(0.5 * (matrix + matrix.T))
    return float(values[-1]), float(values[0])


class Lqr(Section):
    """LQR stabilizer weights (paper eq 21) and the robustness required of it."""

    Q: _weights(4, positive_definite=False, name="state weight on x2 = [phi, phidot, psi, psidot] (SI)")
    R: _weights(3, positive_definite=True, name="input weight on the wheel torques [1/(N*m)^2]")
    min_phase_margin: Qty("angle", ge=0, le=math.pi, doc="phase margin each input loop must keep") = math.radians(30)
    min_gain_margin: Qty("dimensionless", ge=1, doc="gain factor each input loop must tolerate up and down") = 2.0
    min_decay_ratio: Qty("dimensionless", ge=0, le=100, doc="slowest closed-loop decay rate, as a fraction of the "
                         "fastest open-loop growth rate, that the stabilizer must reach") = 0.5

    @model_validator(mode="after")
    def _weight_ratio(self) -> Lqr:
        q_largest, _ = _largest_eigenvalue(self.Q)
        _, r_smallest = _largest_eigenvalue(self.R)
        if q_largest / r_smallest > MAX_WEIGHT_RATIO:
            raise ValueError(f"the largest Q weight ({q_largest:.3g}) over the smallest R weight ({r_smallest:.3g}) "
                             f"is {q_largest / r_smallest:.3g}, above {MAX_WEIGHT_RATIO:.0e}: the Riccati equation "
                             f"is then numerically ill-posed; raise R or lower Q")
        return self


class Pid(Section):
    """Wheel-speed PID design by pole placement on the gear-motor model (paper eqs 4-5)."""

    method: Literal["pole_placement"] = "pole_placement"
    bandwidth: Qty("angular_speed", gt=0, doc="natural frequency w_n of the dominant closed-loop pole pair")
    damping: Qty("dimensionless", gt=0, le=2, doc="damping ratio zeta of the dominant pair")
    third_pole_factor: Qty("dimensionless", gt=0, doc="third pole at this multiple of w_n (PID); unset: PI, "
                           "third pole where the motor puts it") | None = None
    derivative_filter_ratio: Qty("dimensionless", gt=1, doc="N of the derivative filter tau_f = Kd / (N Kp)") = 10.0
    setpoint_weight: Qty("dimensionless", ge=0, le=1, doc="weight b of the reference in the proportional term") = 1.0
    anti_windup: Literal["back_calculation", "clamping"] = "back_calculation"
    speed_feedback: Literal["mean", "per_wheel"] = Field(
        default="mean", description="'mean': one loop on the robot speed (mean of the encoders) gives the common "
        "voltage; 'per_wheel': each wheel's own encoder, as in the paper (its integrators fight the LQR)")
    tracking_time: Qty("time", gt=0, doc="anti-windup tracking time T_t; default Ti (PI) or sqrt(Ti Td)") | None = (
        None
    )
    step_speed: Qty("speed", gt=0, le=5, doc="robot speed of the step used for the step metrics") = 0.35
    min_phase_margin: Qty("angle", ge=0, le=math.pi, doc="phase margin the sampled wheel loop must keep") = (
        math.radians(45))
    min_gain_margin: Qty("dimensionless", ge=1, doc="gain factor the sampled wheel loop must tolerate") = 2.0


class Trajectory(Section):
    """Trajectory generator of Fig. 12: the desired velocity ramps up; the tilt reference runs to zero."""

    acceleration: Qty("acceleration", gt=0, le=50, doc="ramp of the desired robot velocity") = 0.1
    tilt_time: Qty("time", ge=0, le=60, doc="time of the smooth tilt reference from the start pose to zero "
                   "(0: plain LQR on the tilt)") = 1.0
    tilt_feedforward: Literal["linear", "nonlinear"] = Field(
        default="linear", description="torques that keep the body on the tilt reference: 'linear' B2^+ (x2_ref' - "
        "A2 x2_ref) of eq 19; 'nonlinear' the nonlinear model's M qdd_ref - F(q_ref, qd_ref) = J^T tau with xdd = 0 "
        "(no axial force from the wheels); docs/control.md")


class Control(Section):
    """The combined LQR-velocity controller (paper section IV, Fig. 12)."""

    sample_time: Qty("time", gt=0, le=1, doc="controller sample time T_s")
    computation_delay: int = Field(
        default=1, ge=0, le=100, strict=True,
        description="whole samples between reading the sensors and writing the motor voltages (1: read the IMU, "
        "compute, write the PWM at the next sample); used by the sampled-loop margins and the simulation")
    supply_voltage: Qty("voltage", gt=0, le=100, doc="motor supply override (a fixed supply at both corners); "
                        "default the selected pack's terminal voltage under load") | None = None
    lqr: Lqr
    pid: Pid
    trajectory: Trajectory = Field(default_factory=Trajectory)


class Imu(Section):
    """The 6-axis IMU (paper: Bosch BMI160) as the simulation samples it."""

    model: str = "BMI160"
    sample_rate: Qty("frequency", gt=0, le=10000, doc="output data rate used by the observer")
    gyro_noise_density: Qty("noise_density_rate", ge=0, doc="gyroscope output noise density")
    gyro_bias: Qty("angular_speed", ge=0, doc="gyroscope zero-rate offset left after calibration, per axis")
    accel_noise_density: Qty("noise_density_accel", ge=0, doc="accelerometer output noise density")
    accel_bias: Qty("acceleration", ge=0, doc="accelerometer zero-g offset, per axis")
    mahony_kp: Qty("angular_speed", gt=0, doc="Mahony proportional gain k_P") = 2.0
    mahony_ki: Qty("angular_acceleration", ge=0, doc="Mahony integral (bias) gain k_I") = 0.5


class Encoder(Section):
    """The incremental wheel encoders (paper: ENX EASY 16) and the pulse timer (eq 25)."""

    model: str = "ENX 16 EASY"
    counts_per_turn: int = Field(ge=1, le=1_000_000, description="pulses per turn of the shaft it sits on")
    mounted_on: Literal["motor", "wheel"] = "motor"
    timer_resolution: Qty("time", ge=0, le=0.1, doc="resolution of the pulse-period timer")
    timeout: Qty("time", gt=0, le=10, doc="no pulse for this long reads as standstill") = 0.1
    speed_method: Literal["last_period", "mt"] = Field(
        default="last_period", description="'last_period': eq 25, one pitch over the last pulse period (the paper); "
        "'mt': the M/T method, (n - 1) pitches over the timer-read time from the first to the last of the n >= 3 "
        "pulses of a control sample (fewer: the last period); docs/control.md")


class Sensors(Section):
    imu: Imu
    encoder: Encoder


#: The keys each disturbance kind takes (``start`` of ``turbulence`` is optional, default 0 s; its ``seed`` 0).
DISTURBANCE_KEYS = {
    "torque_step": ("axis", "magnitude", "start", "duration"),
    "flow_step": ("speed", "start"),
    "joint_bump": ("height", "wheel", "start"),
    "turbulence": ("rms", "bandwidth", "seed", "start"),
}
_DISTURBANCE_OPTIONAL = {"turbulence": ("seed", "start")}


class Disturbance(Section):
    """A physical input to a simulated run (docs/model.md, "Disturbances of the simulated scenarios").

    * ``torque_step``: a generalized torque ``magnitude`` on phi or psi (``axis``) from ``start`` for ``duration``;
    * ``flow_step``: the flow speed of the drag law steps to ``speed`` at ``start`` (direction as ``flow``);
    * ``joint_bump``: wheel ``wheel`` (1: top) rides over a pipe-joint lip of ``height`` at ``start``;
    * ``turbulence``: a band-limited random tilt torque on phi and psi, RMS ``rms`` each, flat up to ``bandwidth``,
      drawn from ``seed``.
    """

    kind: Literal["torque_step", "flow_step", "joint_bump", "turbulence"]
    axis: Literal["phi", "psi"] | None = None
    magnitude: Qty("torque", ge=-100, le=100, doc="generalized torque of the step (signed)") | None = None
    start: Qty("time", ge=0, le=600, doc="time the disturbance starts") | None = None
    duration: Qty("time", gt=0, le=600, doc="how long the torque step acts") | None = None
    speed: Qty("speed", ge=0, le=10, doc="flow speed after the step") | None = None
    height: Qty("length", gt=0, le=0.05, doc="height of the joint lip (radially inward)") | None = None
    wheel: int | None = Field(default=None, ge=1, le=3, strict=True,
                              description="the wheel that rides over the lip (1: the top wheel, 2, 3)")
    rms: Qty("torque", ge=0, le=100, doc="RMS of the random tilt torque on each of phi and psi") | None = None
    bandwidth: Qty("frequency", gt=0, le=10000, doc="upper edge of the flat torque spectrum") | None = None
    seed: int | None = Field(default=None, ge=0, le=2**63 - 1, strict=True,
                             description="seed of the random tilt torque")

    @model_validator(mode="after")
    def _keys_of_kind(self) -> Disturbance:
        takes = DISTURBANCE_KEYS[self.kind]
        # A key given as null (e.g. a resolved config dumped with every field) counts as not given.
        given = {name for name in self.model_fields_set if name != "kind" and getattr(self, name) is not None}
        extra = sorted(given - set(takes))
        if extra:
            raise ValueError(f"a {self.kind} disturbance takes {', '.join(takes)}; "
                             f"'{extra[0]}' is not one of them")
        missing = [name for name in takes if name not in given and name not in _DISTURBANCE_OPTIONAL.get(self.kind, ())]
        if missing:
            raise ValueError(f"a {self.kind} disturbance needs '{missing[0]}' (keys: {', '.join(takes)})")
        return self

    @property
    def start_time(self) -> float:
        """When it starts [s] (0 for a turbulence without ``start``)."""
        return 0.0 if self.start is None else self.start

    def to_dict(self) -> dict:
        """JSON form, SI with unit suffixes."""
        names = {"magnitude": "magnitude_N_m", "start": "start_s", "duration": "duration_s",
                 "speed": "speed_m_per_s", "height": "height_m", "rms": "rms_N_m", "bandwidth": "bandwidth_Hz"}
        out: dict = {"kind": self.kind}
        for key in DISTURBANCE_KEYS[self.kind]:
            value = getattr(self, key)
            if key == "start":
                value = self.start_time
            if key == "seed" and value is None:
                value = 0
            out[names.get(key, key)] = value
        return out


class EstimateError(Section):
    """Initial error of the attitude observer: the estimate starts at the true tilt plus these offsets."""

    phi: Qty("angle", ge=-math.pi / 4, le=math.pi / 4, doc="initial error of the pitch estimate") = 0.0
    psi: Qty("angle", ge=-math.pi / 4, le=math.pi / 4, doc="initial error of the yaw estimate") = 0.0


class Scenario(Section):
    """One simulated run: initial tilts, desired velocity and duration; optionally a disturbance, an initial
    observer error, its own pipe radius and inclination (default the design's) and a step tilt reference."""

    name: SafeName
    phi0: Qty("angle", ge=-math.pi / 2, le=math.pi / 2, doc="initial pitch phi")
    psi0: Qty("angle", ge=-math.pi / 2, le=math.pi / 2, doc="initial yaw psi")
    velocity: Qty("speed", ge=0, le=5, doc="desired robot velocity V_d")
    duration: Qty("time", gt=0, le=600, doc="simulated time")
    drag: Literal["flow", "none"] = Field(default="flow", description="'flow': the drag of the design flow "
                                          "(flow section) at the robot's speed; 'none': a dry pipe")
    drag_fluctuation: Qty("dimensionless", ge=0, le=2, doc="relative std of a random drag fluctuation") = 0.0
    supply: Literal["nominal", "end_of_discharge"] = Field(
        default="nominal", description="motor supply of the run: the selected pack's terminal voltage under load at "
        "its nominal voltage, or at its cut-off voltage (end of discharge); the voltage limit is V_s - V_0")
    disturbance: Disturbance | None = None
    estimate_error: EstimateError | None = None
    pipe_radius: Qty("length", gt=0, le=5, doc="inner pipe radius of this run; default pipe.radius") | None = None
    inclination: Qty("angle", ge=-math.pi / 2, le=math.pi / 2,
                     doc="pipe inclination of this run; default pipe.inclination") | None = None
    reference: Literal["ramp", "step"] = Field(
        default="ramp", description="tilt reference: 'ramp' runs it smoothly from the first estimate to zero in "
        "control.trajectory.tilt_time; 'step' is zero from the start (plain LQR: tests the stabilizer itself)")
    seed: int = Field(default=0, ge=0, le=2**63 - 1,
                      description="seed of the run's sensor noise, biases and drag fluctuation")
    gate: bool = Field(default=True, description="false: simulated and reported with its metrics, but its criteria "
                       "are not design margins (for a documented discrepancy between this model and the paper)")
    source: str = ""

    @model_validator(mode="after")
    def _disturbance_fits(self) -> Scenario:
        d = self.disturbance
        if d is None:
            return self
        if d.start_time >= self.duration:
            raise ValueError(f"disturbance.start ({d.start_time:.6g} s) must be before the end of the run "
                             f"(duration {self.duration:.6g} s)")
        if d.kind == "flow_step" and self.drag != "flow":
            raise ValueError("a flow_step disturbance needs drag: flow (the run is in a dry pipe: drag: none)")
        if d.kind == "joint_bump" and not self.velocity > 0:
            raise ValueError("a joint_bump disturbance needs velocity > 0 (the wheel passes the lip at the robot's "
                             "desired velocity)")
        return self


class Criteria(Section):
    """Pass/fail thresholds of a simulated scenario (paper section V)."""

    attitude_band: Qty("angle", gt=0, doc="|phi|, |psi| must enter and stay in +/- this band") = math.radians(2)
    max_band_entry_time: Qty("time", gt=0, doc="latest time to enter the band for good") = 2.0
    max_body_rate: Qty("angular_speed", gt=0, doc="body-rate envelope after the band entry and the transient") = (
        math.radians(4))
    transient_time: Qty("time", ge=0, doc="start-up transient excluded from the body-rate envelope") = 1.0
    max_velocity_settling_time: Qty("time", gt=0, doc="latest time the velocity settles in its band") = 5.0
    velocity_band: Qty("dimensionless", gt=0, le=1, doc="relative band of the velocity settling time") = 0.1
    max_velocity_error: Qty("dimensionless", ge=0, le=1, doc="relative steady velocity error at the end") = 0.05
    max_slip_ratio: Qty("dimensionless", gt=0, doc="largest traction / (mu_s N) of any wheel at any time") = 1.0
    max_tilt_tracking_error: Qty("angle", gt=0, doc="largest |phi - phi_ref|, |psi - psi_ref| of the true state "
                                 "after the start-up transient (transient_time)") = math.radians(2)
    min_recoverable_tilt: Qty("angle", ge=0, le=math.pi / 2, doc="smallest initial tilt sqrt(phi0^2 + psi0^2) the "
                              "region of attraction may fail to recover from (region.min_unrecovered_tilt)") = (
        float(f"{math.radians(15):.12g}"))  # as the unit parser gives it: a resolved config reloads exactly


def _worker_count(value: Any) -> Any:
    """``simulation.workers``: "auto" or a whole number of processes, 1-256 (a bool or "2" is not a count)."""
    if value == "auto" and isinstance(value, str):
        return value
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 256:
        raise ValueError("must be 'auto' or a whole number of processes from 1 to 256")
    return value


class Simulation(Section):
    """Integrator settings of the closed-loop simulation (recorded in the output)."""

    method: Literal["auto", "RK4", "RK45", "DOP853", "Radau", "BDF", "LSODA"] = Field(
        default="auto", description="integrator: 'RK4' the fixed-step classic Runge-Kutta (step fixed_step), the "
        "others solve_ivp methods; 'auto': RK4, Radau when the lateral wheel friction (dynamics.lateral_friction) "
        "makes the tilt rates stiff (docs/model.md, section 7b), RK45 with the dynamic motor electrics")
    # at least 10 us: a hostile "1 ns" would mean millions of steps per sample (a hang, not an answer)
    fixed_step: Qty("time", ge=1e-5, le=0.1, doc="largest step of the fixed-step RK4; each control sample takes "
                    "ceil(T_s / fixed_step) equal steps, more when the plant's fastest mode needs them "
                    "(|lambda| h <= 2; tests/sim_fixed_step_test.py and docs/control.md give the error against "
                    "RK45)") = 5e-3
    rtol: Qty("dimensionless", gt=0, le=0.1, doc="relative tolerance of the integrator") = 1e-6
    workers: Annotated[Literal["auto"] | int, BeforeValidator(_worker_count)] = Field(
        default="auto", description="processes that integrate the simulate step's scenario batches side by side "
        "(one batch per distinct duration, pipe radius, inclination and reference; the traces are the same as "
        "one after another): 'auto' one per available core, 1 this process only")
    atol: Qty("dimensionless", gt=0, le=0.1, doc="absolute tolerance of the integrator (SI state units)") = 1e-8
    rate_atol: Qty("dimensionless", gt=0, le=0.1,
                   doc="absolute tolerance of the rates (xdot, phidot, psidot; SI) with an implicit method (Radau, "
                       "BDF, LSODA): the friction's creep rate settles within mu N / v_reg of each voltage step, a "
                       "boundary layer that 1e-8 would resolve in tiny steps") = 1e-5
    motor_electrics: Literal["auto", "dynamic", "quasi_static"] = Field(
        default="auto", description="motor current model: 'auto' is quasi-static when L/R_a < T_s/50")
