"""The observer of Fig. 12: a simulated BMI160 IMU, the Mahony complementary filter, encoder speed (eq 25).

* :class:`ImuModel`: gyro and accelerometer samples = truth + constant bias + white noise. A noise density
  ND (datasheet, per sqrt(Hz)) sampled at f_s with the output filter at the Nyquist band gives a
  per-sample standard deviation sigma = ND sqrt(f_s / 2).
* :class:`MahonyFilter`: the explicit complementary filter of Mahony, Hamel & Pflimlin (2008, paper
  ref. 15) on unit quaternions with the accelerometer as the only vector reference:
  w_mes = v_a x v_hat (v_a the measured, v_hat = R_hat^T u the estimated "up" direction in body axes; u = e_z
  in a level pipe, (sin eps, 0, cos eps) in the pipe frame of a pipe rising at eps),
  b_hat' = -k_I w_mes, q_hat' = 1/2 q_hat (x) (w_gyro - b_hat + k_P w_mes).
  phi and psi are read from R_hat with the model's convention R = R_Y(phi) R_Z(psi) (docs/model.md):
  psi = asin(R_10), phi = atan2(R_02, R_22). Near phi = 0 gravity does not see psi: the filter then
  integrates the (bias-corrected) gyro for psi, which is what the real robot does too.
* :class:`EncoderSpeed`: speed from the time between the last two pulses, v = 2 pi R / (N T_c) (eq 25),
  T_c counted by a timer of finite resolution, so quantization of both the count and the time shows; or, by
  the M/T method (``sensors.encoder.speed_method: mt``), (n - 1) pitches over the time from the first to the last
  of the n >= 3 pulses of a sample, timed by the same timer.

Everything is vectorized over a leading batch shape. Units SI: rad, rad/s, m/s^2, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "ImuModel",
    "MahonyFilter",
    "EncoderSpeed",
    "SPEED_METHODS",
    "pitch_yaw_from_rotation",
    "rotation_pitch_yaw",
    "quaternion_to_rotation",
]

#: Encoder speed methods (``sensors.encoder.speed_method``): eq 25's last pulse period, or M/T.
SPEED_METHODS = ("last_period", "mt")


def rotation_pitch_yaw(phi, psi) -> np.ndarray:
    """Body -> world rotation R = R_Y(phi) R_Z(psi), shape (..., 3, 3).

    Parameters
    ----------
    phi : float or array_like
        Pitch angle [rad].
    psi : float or array_like
        Yaw angle [rad].

    Returns
    -------
    numpy.ndarray
        Rotation matrices (..., 3, 3) [-], broadcast over ``phi`` and ``psi``.
    """
    phi, psi = np.broadcast_arrays(np.asarray(phi, float), np.asarray(psi, float))
    c1, s1, c2, s2 = np.cos(phi), np.sin(phi), np.cos(psi), np.sin(psi)
    zero = np.zeros_like(c1)
    return np.stack([
        np.stack([c1 * c2, -c1 * s2, s1], -1),
        np.stack([s2, c2, zero], -1),
        np.stack([-s1 * c2, s1 * s2, c1], -1),
    ], -2)


def pitch_yaw_from_rotation(R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(phi, psi) [rad] of R = R_Y(phi) R_Z(psi): psi = asin(R_10), phi = atan2(R_02, R_22).

    Parameters
    ----------
    R : numpy.ndarray
        Rotation matrices (..., 3, 3) [-].

    Returns
    -------
    phi, psi : numpy.ndarray
        Pitch and yaw angles (...) [rad].
    """
    psi = np.arcsin(np.clip(R[..., 1, 0], -1.0, 1.0))
    phi = np.arctan2(R[..., 0, 2], R[..., 2, 2])
    return phi, psi


def quaternion_to_rotation(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (..., 3, 3) of unit quaternions q = (w, x, y, z), body -> world.

    Parameters
    ----------
    q : numpy.ndarray
        Unit quaternions (..., 4), scalar part first [-].

    Returns
    -------
    numpy.ndarray
        Rotation matrices (..., 3, 3) [-].
    """
    w, x, y, z = (q[..., i] for i in range(4))
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def _rotation_to_quaternion(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of rotation matrices (Shepperd's method, via the largest diagonal term)."""
    R = np.asarray(R, float)
    flat = R.reshape(-1, 3, 3)
    out = np.empty((flat.shape[0], 4))
    for k, m in enumerate(flat):
        trace = np.trace(m)
        if trace > 0:
            s = 2.0 * math.sqrt(1.0 + trace)
            out[k] = (0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s)
        else:
            i = int(np.argmax(np.diag(m)))
            j, h = (i + 1) % 3, (i + 2) % 3
            s = 2.0 * math.sqrt(1.0 + m[i, i] - m[j, j] - m[h, h])
            vec = np.zeros(3)
            vec[i] = 0.25 * s
            vec[j] = (m[j, i] + m[i, j]) / s
            vec[h] = (m[h, i] + m[i, h]) / s
            out[k] = (((m[h, j] - m[j, h]) / s), *vec)
    return out.reshape(R.shape[:-2] + (4,))


@dataclass(frozen=True)
class ImuModel:
    """A 6-axis IMU: sample rate [Hz], noise densities [rad/s/sqrt(Hz)], [m/s^2/sqrt(Hz)], biases [rad/s], [m/s^2].

    Parameters
    ----------
    sample_rate : float
        Sample rate f_s [Hz].
    gyro_noise_density : float
        Gyro noise density [rad/s/sqrt(Hz)].
    gyro_bias : float
        Magnitude of the constant gyro bias on each axis [rad/s].
    accel_noise_density : float
        Accelerometer noise density [m/s^2/sqrt(Hz)].
    accel_bias : float
        Magnitude of the constant accelerometer bias on each axis [m/s^2].

    References
    ----------
    Kazeminasab et al., section V.A.1 (Bosch Sensortec BMI160 at the centre of the central processor).
    """

    sample_rate: float
    gyro_noise_density: float
    gyro_bias: float
    accel_noise_density: float
    accel_bias: float

    @property
    def gyro_sigma(self) -> float:
        """Per-sample gyro noise sigma = ND sqrt(f_s / 2) [rad/s]."""
        return self.gyro_noise_density * math.sqrt(self.sample_rate / 2.0)

    @property
    def accel_sigma(self) -> float:
        """Per-sample accelerometer noise sigma = ND sqrt(f_s / 2) [m/s^2]."""
        return self.accel_noise_density * math.sqrt(self.sample_rate / 2.0)

    def draw_biases(self, rng: np.random.Generator, shape: tuple[int, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
        """Constant bias vectors of one run: each axis +/- the configured bias, the sign drawn from ``rng``.

        Parameters
        ----------
        rng : numpy.random.Generator
            Random generator for the signs.
        shape : tuple of int, optional
            Batch shape of the runs.

        Returns
        -------
        gyro, accel : numpy.ndarray
            Gyro bias (..., 3) [rad/s] and accelerometer bias (..., 3) [m/s^2].
        """
        gyro = self.gyro_bias * rng.choice([-1.0, 1.0], size=(*shape, 3))
        accel = self.accel_bias * rng.choice([-1.0, 1.0], size=(*shape, 3))
        return gyro, accel

    def measure(self, body_rate, specific_force, rng: np.random.Generator | None, gyro_bias, accel_bias,
                normals: tuple[np.ndarray, np.ndarray] | None = None):
        """One sample: (gyro [rad/s], accelerometer [m/s^2]) in body axes, shape (..., 3) each.

        The white noise is ``rng``'s, or the given standard normal draws ``normals`` = (gyro, accel).

        Parameters
        ----------
        body_rate : array_like
            True body angular velocity (..., 3) in body axes [rad/s].
        specific_force : array_like
            True specific force (..., 3) in body axes [m/s^2].
        rng : numpy.random.Generator or None
            Random generator for the noise; may be None when ``normals`` is given.
        gyro_bias : array_like
            Gyro bias (..., 3) [rad/s] (:meth:`draw_biases`).
        accel_bias : array_like
            Accelerometer bias (..., 3) [m/s^2].
        normals : tuple of numpy.ndarray, optional
            Standard normal draws (gyro, accel) [-] to use instead of ``rng``.

        Returns
        -------
        gyro : numpy.ndarray
            Gyro reading (..., 3) [rad/s].
        accel : numpy.ndarray
            Accelerometer reading (..., 3) [m/s^2].
        """
        body_rate = np.asarray(body_rate, float)
        specific_force = np.asarray(specific_force, float)
        if normals is None:
            normals = (rng.standard_normal(body_rate.shape), rng.standard_normal(specific_force.shape))
        gyro = body_rate + gyro_bias + self.gyro_sigma * normals[0]
        accel = specific_force + accel_bias + self.accel_sigma * normals[1]
        return gyro, accel


class MahonyFilter:
    """Mahony explicit complementary filter (module docstring), gains k_P [rad/s], k_I [rad/s^2].

    Parameters
    ----------
    kp : float
        Proportional gain k_P on the accelerometer error [rad/s].
    ki : float
        Integral gain k_I of the gyro-bias estimate [rad/s^2].
    dt : float
        Sample time [s].
    shape : tuple of int, optional
        Batch shape of the runs.
    inclination : float, optional
        Pipe inclination eps [rad]: the attitude is relative to the pipe frame, where "up" is
        (sin eps, 0, cos eps).

    References
    ----------
    Mahony, Hamel & Pflimlin, "Nonlinear complementary filters on the special orthogonal group", IEEE Trans.
    Automat. Contr. 53(5), 1203-1218, 2008 (Kazeminasab et al., ref. 15).
    """

    def __init__(self, kp: float, ki: float, dt: float, shape: tuple[int, ...] = (), inclination: float = 0.0):
        self.kp, self.ki, self.dt = kp, ki, dt
        # The attitude is relative to the pipe frame (docs/model.md), the accelerometer's reference is gravity:
        # in a pipe rising at ``inclination`` [rad] "up" is (sin eps, 0, cos eps) in pipe axes. Without this the
        # filter reports the tilt against the horizon and the stabilizer tilts the robot by the inclination.
        self.inclination = float(inclination)
        self.reference_up = np.array([math.sin(self.inclination), 0.0, math.cos(self.inclination)])
        self.q = np.zeros((*shape, 4))
        self.q[..., 0] = 1.0
        self.bias = np.zeros((*shape, 3))

    def initialize(self, accel: np.ndarray, psi=0.0, phi_offset=0.0) -> None:
        """Start from the attitude the accelerometer gives (phi from gravity, psi as given).

        Parameters
        ----------
        accel : numpy.ndarray
            Accelerometer reading (..., 3) in body axes [m/s^2].
        psi : float or array_like, optional
            Initial yaw [rad], which gravity does not show.
        phi_offset : float or array_like, optional
            Error added to the pitch from gravity [rad] (a scenario's initial estimate error).
        """
        up = np.asarray(accel, float)
        up = up / np.linalg.norm(up, axis=-1, keepdims=True)
        # For R = R_Y(phi) R_Z(psi) the up direction in body axes is (-s1 c2, s1 s2, c1).
        c2 = np.cos(psi)
        # In the inclined pipe up = R_Z(psi)^T R_Y(eps - phi) e_z: the level solution is phi - eps.
        phi = np.arctan2(-up[..., 0] / np.where(np.abs(c2) > 1e-9, c2, 1e-9), up[..., 2]) + self.inclination
        phi = phi + np.asarray(phi_offset, float)
        self.q = _rotation_to_quaternion(rotation_pitch_yaw(phi, np.broadcast_to(psi, np.shape(phi))))

    def update(self, gyro: np.ndarray, accel: np.ndarray) -> None:
        """Advance one sample with gyro [rad/s] and accelerometer [m/s^2] in body axes.

        Parameters
        ----------
        gyro : numpy.ndarray
            Gyro reading (..., 3) [rad/s].
        accel : numpy.ndarray
            Accelerometer reading (..., 3) [m/s^2].

        References
        ----------
        Mahony, Hamel & Pflimlin, "Nonlinear complementary filters on the special orthogonal group", IEEE Trans.
        Automat. Contr. 53(5), 1203-1218, 2008 (Kazeminasab et al., ref. 15).
        """
        q = self.q
        norm = np.linalg.norm(accel, axis=-1, keepdims=True)
        measured_up = accel / np.where(norm > 0, norm, 1.0)
        # Estimated up direction in body axes: R_hat^T up (the third row of R_hat in a level pipe).
        estimated_up = np.einsum("...ji,j->...i", quaternion_to_rotation(q), self.reference_up)
        error = np.cross(measured_up, estimated_up)
        self.bias = self.bias - self.ki * error * self.dt
        omega = gyro - self.bias + self.kp * error
        # q <- q (x) exp(omega dt / 2), exact for a constant rate over the sample.
        angle = np.linalg.norm(omega, axis=-1) * self.dt
        half = 0.5 * angle
        axis_scale = np.where(angle > 1e-12, np.sin(half) / np.where(angle > 1e-12, angle, 1.0), 0.5) * self.dt
        dq = np.concatenate([np.cos(half)[..., None], omega * axis_scale[..., None]], -1)
        self.q = _quaternion_product(q, dq)
        self.q /= np.linalg.norm(self.q, axis=-1, keepdims=True)

    def pitch_yaw(self) -> tuple[np.ndarray, np.ndarray]:
        """Estimated (phi, psi) [rad].

        Returns
        -------
        phi, psi : numpy.ndarray
            Estimated pitch and yaw (...) [rad].
        """
        return pitch_yaw_from_rotation(quaternion_to_rotation(self.q))

    def pitch_yaw_rates(self, gyro: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Estimated (phidot, psidot) [rad/s] from the bias-corrected gyro.

        Body rate (phidot sin psi, phidot cos psi, psidot) (docs/model.md), so
        phidot = w_x sin psi + w_y cos psi and psidot = w_z.

        Parameters
        ----------
        gyro : numpy.ndarray
            Gyro reading (..., 3) [rad/s].

        Returns
        -------
        phidot, psidot : numpy.ndarray
            Estimated pitch and yaw rates (...) [rad/s].
        """
        _, psi = self.pitch_yaw()
        rate = gyro - self.bias
        return rate[..., 0] * np.sin(psi) + rate[..., 1] * np.cos(psi), rate[..., 2]


def _quaternion_product(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    pw, px, py, pz = (p[..., i] for i in range(4))
    qw, qx, qy, qz = (q[..., i] for i in range(4))
    return np.stack([
        pw * qw - px * qx - py * qy - pz * qz,
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
    ], -1)


class EncoderSpeed:
    """Wheel speed from pulse timing (eq 25), vectorized over a batch of wheels.

    ``pulses_per_wheel_turn`` N [1], wheel radius [m], ``timer_resolution`` [s] of the pulse-time counter,
    ``timeout`` [s]: no pulse for that long reads as standstill. The wheel angle is sampled at the controller
    rate; pulse instants inside a sample interval are found by linear interpolation of the angle, and every
    pulse time is read off the timer (rounded down to a multiple of its resolution).

    ``method`` (``sensors.encoder.speed_method``): ``last_period`` is eq 25, one pitch 2 pi / N over the last
    pulse period T_c. With a period of a few timer ticks that reading jumps between neighbouring tick counts
    (0.35 m/s on the bundled design: T_c = 16.9 us against 4 us ticks, readings 0.295 or 0.369 m/s).
    ``mt`` is the M/T method: when a sample sees n >= 3 pulses, (n - 1) pitches over the timer-read time from
    the first to the last of them, so the one-tick error is spread over the whole span (here 295 periods,
    error below 0.1 %); with fewer pulses it falls back to the last period (with 2 pulses both are the same).

    Parameters
    ----------
    pulses_per_wheel_turn : float
        Encoder pulses per wheel turn N [-] (counts per motor turn times the gear ratio).
    wheel_radius : float
        Wheel radius R [m].
    timer_resolution : float
        Resolution of the pulse-time counter [s]; 0 for exact times.
    timeout : float
        Time without a pulse after which the speed reads zero [s].
    shape : tuple of int, optional
        Batch shape of the wheels.
    method : {"last_period", "mt"}, optional
        Speed from the last pulse period (eq 25, default) or by the M/T method over every pulse of a sample.

    Raises
    ------
    ValueError
        When ``method`` is neither ``last_period`` nor ``mt``.

    References
    ----------
    Kazeminasab et al., eq 25 (v = 2 pi R / (N T_c)). M/T method: T. Ohmae et al., "A microprocessor-controlled
    high-accuracy wide-range speed regulator for motor drives", IEEE Trans. Ind. Electron. 29(3), 1982.
    """

    def __init__(self, pulses_per_wheel_turn: float, wheel_radius: float, timer_resolution: float, timeout: float,
                 shape: tuple[int, ...] = (), method: str = "last_period"):
        if method not in SPEED_METHODS:
            raise ValueError(f"encoder speed method {method!r}: expected one of {', '.join(SPEED_METHODS)}")
        self.method = method
        #: Pitches spanned by the period stored in (previous_time, last_time): 1, or n - 1 after an M/T sample.
        self.pitches = np.ones(shape)
        self.pitch = 2.0 * math.pi / pulses_per_wheel_turn
        self.wheel_radius = wheel_radius
        self.resolution = timer_resolution
        self.timeout = timeout
        self.count = None
        self.last_time = np.full(shape, -np.inf)
        self.previous_time = np.full(shape, -np.inf)
        self.direction = np.zeros(shape)
        self.angle = None
        self.time = None

    def _quantize(self, t):
        return np.floor(t / self.resolution) * self.resolution if self.resolution > 0 else t

    def update(self, t: float, wheel_angle) -> np.ndarray:
        """Robot speed estimate v [m/s] (eq 25, signed) after the wheel reached ``wheel_angle`` [rad] at ``t``.

        Parameters
        ----------
        t : float
            Sample time instant [s].
        wheel_angle : float or array_like
            Wheel angle at ``t`` [rad], batch-shaped.

        Returns
        -------
        numpy.ndarray
            Signed speed estimate v [m/s] (zero before two pulses and after the timeout).

        References
        ----------
        Kazeminasab et al., eq 25 (v = 2 pi R / (N T_c)).
        """
        angle = np.asarray(wheel_angle, float)
        count = np.floor(angle / self.pitch)
        if self.count is None:
            self.count, self.angle, self.time = count, angle.copy(), t
            return np.zeros_like(angle)
        crossed = count - self.count
        moved = angle - self.angle
        span = t - self.time
        safe = np.where(moved != 0.0, moved, 1.0)
        # The last level crossed is count (moving forward) or count + 1 (moving backward).
        last_level = np.where(crossed > 0, count, count + 1) * self.pitch
        t_last = self.time + (last_level - self.angle) / safe * span
        t_before = t_last - np.abs(self.pitch / safe) * span
        many = np.abs(crossed) >= 2
        one = np.abs(crossed) == 1
        if self.method == "mt":
            # M/T: the first level crossed in this sample is count + 1 (forward) or count (backward) of the last
            # sample; from it to the last level lie |crossed| - 1 pitches.
            first_level = np.where(crossed > 0, self.count + 1, self.count) * self.pitch
            spread = np.abs(crossed) >= 3
            t_first = self.time + (first_level - self.angle) / safe * span
            t_before = np.where(spread, t_first, t_before)
            self.pitches = np.where(spread, np.abs(crossed) - 1.0, np.where(crossed != 0, 1.0, self.pitches))
        new_previous = np.where(many, self._quantize(t_before), np.where(one, self.last_time, self.previous_time))
        new_last = np.where(many | one, self._quantize(t_last), self.last_time)
        self.direction = np.where(crossed != 0, np.sign(crossed), self.direction)
        self.previous_time, self.last_time = new_previous, new_last
        self.count, self.angle, self.time = count, angle.copy(), t
        with np.errstate(invalid="ignore"):  # -inf - -inf before the first two pulses
            period = self.last_time - self.previous_time
        valid = np.isfinite(period) & (period > 0) & (t - self.last_time <= self.timeout)
        speed = np.where(valid, self.pitches * self.pitch * self.wheel_radius / np.where(valid, period, 1.0), 0.0)
        return self.direction * speed
