"""Wheel-speed PID loops: DC gear-motor plant (paper eqs 4-5), pole-placement design, discrete controller.

Plant, on the wheel (load) side, with wheel speed w [rad/s] and motor speed n w:

    L di/dt = v - R i - k_t n w                    (eq 4, back EMF k_e = k_t in SI units)
    J_eq dw/dt = n eta k_t i - b w,  J_eq = n^2 I_R + I_l   (eq 5 with the reflected inertia; the paper's
                                                              n^2 T_m numerator is read as n T_m)

so  w(s)/v(s) = K0 / (a2 s^2 + a1 s + a0)  with  K0 = n eta k_t,  a2 = L J_eq,  a1 = R J_eq + L b,
a0 = R b + n^2 eta k_t^2.

Design (pole placement, continuous, then discretized): with a PI (derivative on the measurement) the
closed-loop polynomial a2 s^3 + (a1 + K0 Kd) s^2 + (a0 + K0 Kp) s + K0 Ki is matched to
a2 (s^2 + 2 zeta wn s + wn^2)(s + c): the dominant pair sits at the configured bandwidth wn and damping
zeta; the third pole c is where the plant puts it (Kd = 0) or c = p wn when a third-pole factor p is given
(then Kd follows and must be >= 0). With L = 0 the plant is first order and a PI places the pair exactly.

Discrete controller at the sample time Ts (2-DOF PID, set-point weight b on the proportional term, none on
the derivative):

    u_k = Kp (b r_k - y_k) + I_k + D_k,   D_k = (tau_f D_{k-1} - Kd (y_k - y_{k-1})) / (tau_f + Ts)
    I_{k+1} = I_k + Ki Ts (r_k - y_k) + (Ts / T_t) (sat(u_k) - u_k)    (back-calculation anti-windup)

or, with clamping, the integral is frozen while the output saturates in the direction of the error.
tau_f = Kd / (N Kp) is the derivative filter (N from the config).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from inpipe_design.calc.steps import CalcStep
from inpipe_design.control.loop_margins import LoopMargins, loop_margins
from inpipe_design.control.step_metrics import StepMetrics, step_metrics
from inpipe_design.errors import InfeasibleDesignError

__all__ = [
    "WheelDrive",
    "PidGains",
    "PidDesign",
    "DiscretePid",
    "design_wheel_pid",
    "simulate_speed_step",
    "discrete_loop_margins",
    "step_report",
    "with_gains",
]


@dataclass(frozen=True)
class WheelDrive:
    """One wheel's DC gear-motor drive in SI units.

    resistance [ohm], inductance [H], torque_constant [N*m/A], rotor_inertia [kg*m^2] (motor side, rotor plus
    gearhead), gear_ratio n [1], gear_efficiency eta [1], load_inertia I_l [kg*m^2] (wheel side), viscous
    friction b [N*m*s] (wheel side).

    Parameters
    ----------
    resistance : float
        Armature resistance R, motor plus driver bridge [ohm].
    inductance : float
        Armature inductance L [H]; 0 gives a first-order plant.
    torque_constant : float
        Torque constant k_t [N*m/A] (= back-EMF constant in SI).
    rotor_inertia : float
        Rotor plus gearhead inertia I_R on the motor side [kg*m^2].
    gear_ratio : float
        Gear ratio n [-].
    gear_efficiency : float
        Gear efficiency eta [-].
    load_inertia : float
        Load inertia I_l on the wheel side [kg*m^2].
    viscous_friction : float, optional
        Viscous friction b on the wheel side [N*m*s].

    References
    ----------
    Kazeminasab et al., eq 4 (armature) and eq 5 (shaft, n^2 I_R reflected to the load).
    """

    resistance: float
    inductance: float
    torque_constant: float
    rotor_inertia: float
    gear_ratio: float
    gear_efficiency: float
    load_inertia: float
    viscous_friction: float = 0.0

    @property
    def reflected_inertia(self) -> float:
        """J_eq = n^2 I_R + I_l [kg*m^2] (eq 5's denominator), at the wheel."""
        return self.gear_ratio**2 * self.rotor_inertia + self.load_inertia

    @property
    def gain(self) -> float:
        """K0 = n eta k_t [N*m/A]."""
        return self.gear_ratio * self.gear_efficiency * self.torque_constant

    def polynomial(self) -> tuple[float, float, float]:
        """(a2, a1, a0) of the plant denominator a2 s^2 + a1 s + a0.

        Returns
        -------
        a2 : float
            L J_eq [H*kg*m^2].
        a1 : float
            R J_eq + L b [ohm*kg*m^2].
        a0 : float
            R b + n^2 eta k_t^2 [ohm*N*m*s].

        References
        ----------
        Kazeminasab et al., eqs 4-5 (module docstring for the transfer function).
        """
        J, b = self.reflected_inertia, self.viscous_friction
        a2 = self.inductance * J
        a1 = self.resistance * J + self.inductance * b
        a0 = self.resistance * b + self.gear_ratio**2 * self.gear_efficiency * self.torque_constant**2
        return a2, a1, a0

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) with state [i, w] (or [w] when L = 0), input v, output w.

        Returns
        -------
        A, B, C, D : numpy.ndarray
            State-space matrices [SI: state i [A] and w [rad/s], input v [V], output w [rad/s]].

        References
        ----------
        Kazeminasab et al., eq 4 (armature) and eq 5 (shaft).
        """
        J, b, n = self.reflected_inertia, self.viscous_friction, self.gear_ratio
        kt, eta, R, L = self.torque_constant, self.gear_efficiency, self.resistance, self.inductance
        if L == 0.0:
            A = np.array([[-(b + n**2 * eta * kt**2 / R) / J]])
            B = np.array([[n * eta * kt / (R * J)]])
            return A, B, np.array([[1.0]]), np.zeros((1, 1))
        A = np.array([[-R / L, -kt * n / L], [n * eta * kt / J, -b / J]])
        B = np.array([[1.0 / L], [0.0]])
        return A, B, np.array([[0.0, 1.0]]), np.zeros((1, 1))


@dataclass(frozen=True)
class PidGains:
    """Gains of one discrete wheel-speed PID: Kp [V*s/rad], Ki [V/rad], Kd [V*s^2/rad], times [s], limits [V].

    Parameters
    ----------
    kp : float
        Proportional gain Kp [V*s/rad].
    ki : float
        Integral gain Ki [V/rad].
    kd : float
        Derivative gain Kd [V*s^2/rad] (0 for a PI).
    sample_time : float
        Sample time T_s [s].
    output_limit : float
        Output saturation +/- [V].
    derivative_filter_time : float, optional
        Derivative filter time constant tau_f [s].
    setpoint_weight : float, optional
        Set-point weight b on the proportional term [-].
    anti_windup : {"back_calculation", "clamping"}, optional
        Anti-windup scheme.
    tracking_time : float, optional
        Back-calculation tracking time T_t [s] (``inf``: no tracking).
    """

    kp: float
    ki: float
    kd: float
    sample_time: float
    output_limit: float
    derivative_filter_time: float = 0.0
    setpoint_weight: float = 1.0
    anti_windup: Literal["back_calculation", "clamping"] = "back_calculation"
    tracking_time: float = math.inf

    def to_dict(self) -> dict:
        """JSON-able form of the gains, unit-suffixed keys.

        Returns
        -------
        dict
            Key (e.g. ``kp_V_s_per_rad``) -> value.
        """
        return {
            "kp_V_s_per_rad": self.kp, "ki_V_per_rad": self.ki, "kd_V_s2_per_rad": self.kd,
            "sample_time_s": self.sample_time, "output_limit_V": self.output_limit,
            "derivative_filter_time_s": self.derivative_filter_time, "setpoint_weight": self.setpoint_weight,
            "anti_windup": self.anti_windup, "tracking_time_s": self.tracking_time,
        }


@dataclass(frozen=True)
class PidDesign:
    """A designed wheel-speed loop: gains, the placed continuous poles and the calculation sheet.

    Parameters
    ----------
    drive : WheelDrive
        The plant.
    gains : PidGains
        The discrete controller's gains.
    bandwidth : float
        Natural frequency wn of the dominant pole pair [rad/s].
    damping : float
        Damping ratio zeta of the dominant pair [-].
    third_pole : float
        Third closed-loop pole c [rad/s] (``inf`` for a first-order plant).
    closed_loop_poles : numpy.ndarray
        Placed continuous closed-loop poles [rad/s].
    steps : list of CalcStep, optional
        Calculation-sheet entries.
    """

    drive: WheelDrive
    gains: PidGains
    bandwidth: float
    damping: float
    third_pole: float
    closed_loop_poles: np.ndarray
    steps: list[CalcStep] = field(default_factory=list)


def _gains_on_loops(gains: PidGains, shape: tuple[int, ...]) -> PidGains:
    """``gains`` whose numbers are arrays (a batch of designs: one value per run) reshaped to broadcast against
    loops of ``shape``: an array's axes are the leading axes of ``shape``, the rest get length 1."""
    changes = {}
    for name in ("kp", "ki", "kd", "output_limit", "derivative_filter_time", "setpoint_weight", "tracking_time"):
        value = getattr(gains, name)
        if np.ndim(value):
            value = np.asarray(value, float)
            changes[name] = value.reshape(value.shape + (1,) * (len(shape) - value.ndim))
    return replace(gains, **changes) if changes else gains


class DiscretePid:
    """The discrete PID of the module docstring, vectorized over any array shape (one loop per element).

    Parameters
    ----------
    gains : PidGains
        Controller gains and limits; the numbers may be arrays over the leading axes of ``shape`` (per-run
        gains of a batch of designs), ``sample_time`` and ``anti_windup`` are one for all.
    shape : tuple of int, optional
        Array shape of the loops.
    """

    def __init__(self, gains: PidGains, shape: tuple[int, ...] = ()):
        self.gains = _gains_on_loops(gains, shape)
        self.integral = np.zeros(shape)
        self.derivative = np.zeros(shape)
        self.previous = None

    def reset(self, measurement) -> None:
        """Zero the integral and the derivative filter and take ``measurement`` as the previous sample.

        Parameters
        ----------
        measurement : float or array_like
            Current measured wheel speed [rad/s]; its shape becomes the loops' shape.
        """
        self.integral = np.zeros_like(np.asarray(measurement, dtype=float))
        self.derivative = np.zeros_like(self.integral)
        self.previous = np.array(measurement, dtype=float)

    def unsaturated(self, reference, measurement):
        """First half of a sample: the PID output before saturation [V] (updates the derivative filter).

        Parameters
        ----------
        reference : float or array_like
            Wheel-speed reference r [rad/s].
        measurement : float or array_like
            Measured wheel speed y [rad/s].

        Returns
        -------
        numpy.ndarray
            Unsaturated output u = Kp (b r - y) + I + D [V].
        """
        g = self.gains
        r = np.asarray(reference, dtype=float)
        y = np.asarray(measurement, dtype=float)
        if self.previous is None:
            self.reset(y)
        if np.any(g.kd > 0.0):
            self.derivative = (g.derivative_filter_time * self.derivative - g.kd * (y - self.previous)) / (
                g.derivative_filter_time + g.sample_time)
        self.previous = y.copy()
        self._error = r - y
        return g.kp * (g.setpoint_weight * r - y) + self.integral + self.derivative

    def integrate(self, raw, out) -> None:
        """Second half: advance the integral with anti-windup.

        ``raw`` is the unsaturated and ``out`` the applied output [V] (arrays shaped like the integral).

        Parameters
        ----------
        raw : numpy.ndarray
            Unsaturated output [V].
        out : numpy.ndarray
            Applied (saturated) output [V].
        """
        g = self.gains
        error = self._error
        if g.anti_windup == "clamping":
            pushing = (raw != out) & (np.sign(error) == np.sign(raw))
            self.integral = self.integral + np.where(pushing, 0.0, g.ki * g.sample_time * error)
        else:
            if np.ndim(g.tracking_time):  # per-run tracking times: T_t = inf gives no correction
                correction = np.where(np.isinf(g.tracking_time), 0.0, g.sample_time / g.tracking_time) * (out - raw)
            else:
                correction = 0.0 if math.isinf(g.tracking_time) else (g.sample_time / g.tracking_time) * (out - raw)
            self.integral = self.integral + g.ki * g.sample_time * error + correction

    def update(self, reference, measurement, feedforward=0.0, limit=None):
        """One sample: the saturated output [V] for ``reference`` and ``measurement`` [rad/s].

        ``feedforward`` [V] is added before the saturation (the combined controller adds the LQR term here).

        Parameters
        ----------
        reference : float or array_like
            Wheel-speed reference [rad/s].
        measurement : float or array_like
            Measured wheel speed [rad/s].
        feedforward : float or array_like, optional
            Voltage added before the saturation [V].
        limit : float or array_like, optional
            Output saturation +/- [V], broadcast over the loops (one supply per run); default the gains'
            ``output_limit``.

        Returns
        -------
        numpy.ndarray
            Saturated output voltage [V].
        """
        bound = self.gains.output_limit if limit is None else np.asarray(limit, dtype=float)
        raw = self.unsaturated(reference, measurement) + feedforward
        out = np.clip(raw, -bound, bound)
        self.integrate(raw, out)
        return out


def design_wheel_pid(drive: WheelDrive, *, bandwidth: float, damping: float, sample_time: float,
                     output_limit: float, third_pole_factor: float | None = None,
                     derivative_filter_ratio: float = 10.0, setpoint_weight: float = 1.0,
                     anti_windup: Literal["back_calculation", "clamping"] = "back_calculation",
                     tracking_time: float | None = None) -> PidDesign:
    """Pole-placement PID for ``drive`` (module docstring), discretized, with saturation and anti-windup.

    Dominant pair ``bandwidth`` wn [rad/s] and ``damping`` zeta, discretized at ``sample_time`` [s], output
    saturated at +/-``output_limit`` [V]. ``tracking_time`` T_t [s] defaults to sqrt(Ti Td) for a PID and
    Ti = Kp/Ki for a PI (Astrom & Hagglund).

    Parameters
    ----------
    drive : WheelDrive
        The plant.
    bandwidth : float
        Natural frequency wn of the dominant pair [rad/s]; wn T_s < 0.5 is required.
    damping : float
        Damping ratio zeta [-].
    sample_time : float
        Sample time T_s [s].
    output_limit : float
        Output saturation +/- [V].
    third_pole_factor : float or None, optional
        Third pole at p wn [-] (then Kd follows); None keeps the plant's own third pole (a PI).
    derivative_filter_ratio : float, optional
        N of the derivative filter tau_f = Kd / (N Kp) [-].
    setpoint_weight : float, optional
        Set-point weight b on the proportional term [-].
    anti_windup : {"back_calculation", "clamping"}, optional
        Anti-windup scheme.
    tracking_time : float or None, optional
        Back-calculation tracking time T_t [s]; None for the default above.

    Returns
    -------
    PidDesign
        Gains, placed poles and the calculation steps.

    Raises
    ------
    InfeasibleDesignError
        When the bandwidth is too high for the sample time or for a PI on this motor, a third pole factor is
        given for a first-order plant or needs a negative Kd, or the integral gain is not positive.

    References
    ----------
    Kazeminasab et al., eqs 4-5 (plant) and Fig. 11 (one PID per wheel tracks the reference velocity);
    K. J. Astrom, T. Hagglund, PID controllers (tracking time of the back-calculation anti-windup).
    """
    if not bandwidth * sample_time < 0.5:
        raise InfeasibleDesignError(
            f"bandwidth {bandwidth:.4g} rad/s is too high for the sample time {sample_time:.4g} s "
            f"(need wn Ts < 0.5, i.e. wn < {0.5 / sample_time:.4g} rad/s)", key="control.pid.bandwidth")
    a2, a1, a0 = drive.polynomial()
    K0 = drive.gain
    wn, zeta = bandwidth, damping
    if a2 == 0.0:
        if third_pole_factor is not None:
            raise InfeasibleDesignError("a first-order plant (zero inductance) takes a PI design: leave "
                                        "third_pole_factor unset", key="control.pid.third_pole_factor")
        kd, c = 0.0, math.inf
        kp = (2.0 * zeta * wn * a1 - a0) / K0
        ki = a1 * wn**2 / K0
        poles = np.roots([1.0, 2.0 * zeta * wn, wn**2])
    else:
        if third_pole_factor is None:
            c = a1 / a2 - 2.0 * zeta * wn
            kd = 0.0
            if c <= 0.0:
                raise InfeasibleDesignError(
                    f"bandwidth {wn:.4g} rad/s is beyond what a PI can place on this motor "
                    f"(need wn < a1 / (2 zeta a2) = {a1 / (2 * zeta * a2):.4g} rad/s)", key="control.pid.bandwidth")
        else:
            c = third_pole_factor * wn
            kd = (a2 * (2.0 * zeta * wn + c) - a1) / K0
            if kd < 0.0:
                raise InfeasibleDesignError(
                    f"third pole {c:.4g} rad/s is slower than the motor's own electrical pole, which would need a "
                    f"negative derivative gain; raise it above {(a1 / a2 - 2 * zeta * wn) / wn:.4g} or leave it "
                    f"unset for a PI", key="control.pid.third_pole_factor")
        kp = (a2 * (wn**2 + 2.0 * zeta * wn * c) - a0) / K0
        ki = a2 * wn**2 * c / K0
        poles = np.roots(np.polymul([1.0, 2.0 * zeta * wn, wn**2], [1.0, c]))
    if not ki > 0.0:
        raise InfeasibleDesignError("the design gives a non-positive integral gain", key="control.pid.bandwidth")
    tau_f = kd / (derivative_filter_ratio * kp) if kd > 0.0 and kp > 0.0 else 0.0
    if tracking_time is None:
        ti = kp / ki if kp > 0 else 1.0 / (wn * 2.0 * zeta)
        tracking_time = math.sqrt(ti * (kd / kp)) if kd > 0.0 and kp > 0.0 else ti
    gains = PidGains(kp=kp, ki=ki, kd=kd, sample_time=sample_time, output_limit=output_limit,
                     derivative_filter_time=tau_f, setpoint_weight=setpoint_weight, anti_windup=anti_windup,
                     tracking_time=tracking_time)
    steps = [
        CalcStep("reflected inertia", "J_eq = n^2 I_R + I_l", "paper eq 5",
                 {"n": (drive.gear_ratio, "1"), "I_R": (drive.rotor_inertia, "kg*m^2"),
                  "I_l": (drive.load_inertia, "kg*m^2")}, ("J_eq", drive.reflected_inertia, "kg*m^2")),
        CalcStep("plant DC gain", "w/v(0) = n eta k_t / (R b + n^2 eta k_t^2)", "paper eqs 4-5",
                 {"n": (drive.gear_ratio, "1"), "eta": (drive.gear_efficiency, "1"),
                  "k_t": (drive.torque_constant, "N*m/A"), "R": (drive.resistance, "ohm"),
                  "b": (drive.viscous_friction, "N*m*s")}, ("K_dc", K0 / a0, "rad/s/V")),
        CalcStep("mechanical time constant", "tau_m = a1 / a0 = (R J_eq + L b) / (R b + n^2 eta k_t^2)",
                 "paper eqs 4-5", {"a1": (a1, "kg*m^2*ohm"), "a0": (a0, "N*m*s*ohm")}, ("tau_m", a1 / a0, "s")),
        CalcStep("proportional gain", "Kp = (a2 (wn^2 + 2 zeta wn c) - a0) / K0" if a2 else
                 "Kp = (2 zeta wn a1 - a0) / K0", "pole placement", {"wn": (wn, "rad/s"), "zeta": (zeta, "1"),
                                                                      "K0": (K0, "N*m/A")}, ("Kp", kp, "V*s/rad")),
        CalcStep("integral gain", "Ki = a2 wn^2 c / K0" if a2 else "Ki = a1 wn^2 / K0", "pole placement",
                 {"wn": (wn, "rad/s"), "c": (c, "rad/s")}, ("Ki", ki, "V/rad")),
        CalcStep("derivative gain", "Kd = (a2 (2 zeta wn + c) - a1) / K0 (0 for a PI)", "pole placement",
                 {"c": (c, "rad/s")}, ("Kd", kd, "V*s^2/rad")),
    ]
    return PidDesign(drive=drive, gains=gains, bandwidth=wn, damping=zeta, third_pole=c, closed_loop_poles=poles,
                     steps=steps)


def _signal():
    """``scipy.signal``, imported on first use: about 0.6 s of start-up that only the PID step needs (a sweep of the
    algebraic steps imports this module through the step registry)."""
    import scipy.signal

    return scipy.signal


def _discrete_plant(drive: WheelDrive, step: float):
    A, B, C, D = drive.state_space()
    Ad, Bd, Cd, Dd, _ = _signal().cont2discrete((A, B, C, D), step, method="zoh")
    return Ad, Bd, Cd, Dd


def simulate_speed_step(design: PidDesign, reference: float, duration: float, *, load_torque: float = 0.0,
                        gains: PidGains | None = None, substeps: int = 20,
                        computation_delay: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step the wheel-speed reference from 0 to ``reference`` [rad/s] at t = 0, simulate ``duration`` [s].

    The plant is advanced exactly (zero-order hold) in ``substeps`` sub-intervals of each controller sample,
    so the record resolves the inter-sample response. ``load_torque`` [N*m] acts on the wheel. The voltage
    computed at a sample is applied ``computation_delay`` samples later (0 V until then).
    Returns (t [s], wheel speed [rad/s], voltage [V]) with the voltage as applied.

    Parameters
    ----------
    design : PidDesign
        The loop (plant and gains).
    reference : float
        Wheel-speed step [rad/s].
    duration : float
        Simulated time [s].
    load_torque : float, optional
        Constant load torque on the wheel [N*m].
    gains : PidGains or None, optional
        Gains to use instead of ``design.gains``.
    substeps : int, optional
        Plant sub-steps per controller sample.
    computation_delay : int, optional
        Samples between reading the encoder and writing the voltage (>= 0).

    Returns
    -------
    t : numpy.ndarray
        Times [s].
    speed : numpy.ndarray
        Wheel speed [rad/s].
    voltage : numpy.ndarray
        Controller output [V].
    """
    gains = design.gains if gains is None else gains
    drive = design.drive
    h = gains.sample_time / substeps
    Ad, Bd, Cd, _ = _discrete_plant(drive, h)
    A, _, _, _ = drive.state_space()
    # The load torque enters the speed equation like a voltage through the same ZOH map.
    load_input = np.zeros((A.shape[0], 1))
    load_input[-1, 0] = -1.0 / drive.reflected_inertia
    _, Ld, _, _, _ = _signal().cont2discrete((A, load_input, Cd, np.zeros((1, 1))), h, method="zoh")
    samples = int(round(duration / gains.sample_time))
    x = np.zeros(A.shape[0])
    pid = DiscretePid(gains)
    pending = [0.0] * int(computation_delay)
    times, speeds, volts = [], [], []
    for k in range(samples):
        y = float(Cd[0] @ x)
        pending.append(float(pid.update(reference, y)))
        v = pending.pop(0)
        for j in range(substeps):
            times.append((k * substeps + j) * h)
            speeds.append(float(Cd[0] @ x))
            volts.append(v)
            x = Ad @ x + Bd[:, 0] * v + Ld[:, 0] * load_torque
    return np.array(times), np.array(speeds), np.array(volts)


def _controller_polynomials(g: PidGains) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of C(z) (descending powers of z), the feedback path of the discrete PID."""
    num = np.array([g.kp, g.ki * g.sample_time - g.kp])
    den = np.array([1.0, -1.0])
    if g.kd > 0.0:
        filt = np.array([g.derivative_filter_time + g.sample_time, -g.derivative_filter_time])
        num = np.polyadd(np.polymul(num, filt), g.kd * np.polymul([1.0, -1.0], [1.0, -1.0]))
        den = np.polymul(den, filt)
    return num, den


def discrete_loop_margins(design: PidDesign, computation_delay: int = 0) -> LoopMargins:
    """Margins of the sampled loop z^-d C(z) P(z) broken at the voltage, P(z) the ZOH plant at Ts.

    C(z) = Kp + Ki Ts / (z - 1) + Kd (z - 1) / ((tau_f + Ts) z - tau_f), the feedback path of the
    discrete controller (set-point weighting does not change the loop); z^-d is the computation delay of d
    samples between reading the encoders and writing the voltage. The phase margin comes from the frequency
    response up to the Nyquist frequency; the gain range from eigenvalue bisection on the closed loop with the
    loop gain times g (:func:`inpipe_design.control.sampled.stable_gain_range`).

    Parameters
    ----------
    design : PidDesign
        The loop (plant and gains).
    computation_delay : int, optional
        Samples between reading the sensors and writing the output (>= 0).

    Returns
    -------
    LoopMargins
        Phase margin and the bounds of the stable gain range, ``sampled=True``.
    """
    from inpipe_design.control.sampled import delay_augmented, stable_gain_range

    g = design.gains
    Ad, Bd, Cd, Dd = _discrete_plant(design.drive, g.sample_time)
    n = Ad.shape[0]
    delay = int(computation_delay)
    num_c, den_c = _controller_polynomials(g)

    def response(w):
        z = np.exp(1j * w * g.sample_time)
        plant = complex((Cd @ np.linalg.solve(z * np.eye(n) - Ad, Bd))[0, 0] + Dd[0, 0])
        controller = g.kp + g.ki * g.sample_time / (z - 1.0)
        if g.kd > 0.0:
            controller += g.kd * (z - 1.0) / ((g.derivative_filter_time + g.sample_time) * z - g.derivative_filter_time)
        return controller * plant * z**-delay

    def response_grid(w):  # ``response`` on an array of frequencies: one batched solve
        z = np.exp(1j * np.asarray(w, float) * g.sample_time)
        matrices = z[:, None, None] * np.eye(n) - Ad
        solved = np.linalg.solve(matrices, np.broadcast_to(Bd[:, 0], (z.size, n))[..., None])[..., 0]
        plant = solved @ Cd[0] + Dd[0, 0]
        controller = g.kp + g.ki * g.sample_time / (z - 1.0)
        if g.kd > 0.0:
            controller = controller + g.kd * (z - 1.0) / ((g.derivative_filter_time + g.sample_time) * z
                                                          - g.derivative_filter_time)
        return controller * plant * z**-delay

    # Closed loop with the loop gain times k: plant and delay queue (F, G, output Cxi), controller (Ac, Bc, Cc, Dc)
    # fed by e = -y; v = k (Cc xc + Dc e).
    F, G = delay_augmented(Ad, Bd, delay)
    Cxi = np.zeros((1, F.shape[0]))
    Cxi[0, :n] = Cd[0]
    Ac, Bc, Cc, Dc = _signal().tf2ss(num_c, den_c)

    def eigenvalues(k):
        top = np.hstack([F - k * G @ Dc @ Cxi, k * G @ Cc])
        bottom = np.hstack([-Bc @ Cxi, Ac])
        return np.linalg.eigvals(np.vstack([top, bottom]))

    def eigenvalues_many(k):  # the same matrices at an array of loop gains, one batched call
        kG = np.asarray(k, float)[:, None, None] * G
        top = np.concatenate([F - kG @ Dc @ Cxi, kG @ Cc], axis=-1)
        bottom_row = np.hstack([-Bc @ Cxi, Ac])
        bottom = np.broadcast_to(bottom_row, (top.shape[0], *bottom_row.shape))
        return np.linalg.eigvals(np.concatenate([top, bottom], axis=-2))

    gains = stable_gain_range(eigenvalues, g.sample_time, eigenvalues_many=eigenvalues_many)
    nyquist = math.pi / g.sample_time
    if gains.nominal_stable:
        frequency = loop_margins(response, 1e-3 * design.bandwidth, nyquist, real_at_end=True,
                                 response_grid=response_grid)
        phase_margin, w_gc = frequency.phase_margin_deg, frequency.gain_crossover_rad_per_s
    else:
        phase_margin, w_gc = 0.0, math.nan
    return LoopMargins(phase_margin, w_gc, gains.upper, gains.lower, gains.upper_frequency_rad_per_s,
                       gains.lower_frequency_rad_per_s, sampled=True, computation_delay_samples=delay)


def step_report(design: PidDesign, reference: float, duration: float) -> StepMetrics:
    """Step metrics of a wheel-speed step to ``reference`` [rad/s] (linear, unsaturated unless it saturates).

    Parameters
    ----------
    design : PidDesign
        The loop.
    reference : float
        Wheel-speed step [rad/s].
    duration : float
        Simulated time [s].

    Returns
    -------
    StepMetrics
        Rise time, overshoot, settling time, peak time and steady-state error.
    """
    t, y, _ = simulate_speed_step(design, reference, duration)
    return step_metrics(t, y, reference)


def with_gains(design: PidDesign, **changes) -> PidDesign:
    """A copy of ``design`` with some gain fields changed.

    Parameters
    ----------
    design : PidDesign
        The design to copy.
    **changes
        :class:`PidGains` fields and their new values (e.g. ``kp=...`` in V*s/rad).

    Returns
    -------
    PidDesign
        The copy; poles and calculation steps are those of ``design``.
    """
    return replace(design, gains=replace(design.gains, **changes))
