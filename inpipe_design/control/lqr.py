"""LQR stabilizer for the stabilizing states x2 = [phi, phidot, psi, psidot] (paper eqs 21-24).

Cost J = 1/2 int (x2^T Q x2 + u^T R u) dt (eq 21); P solves the continuous algebraic Riccati equation
A^T P + P A - P B R^-1 B^T P + Q = 0 (eq 23, written there with the opposite overall sign); the gain is
K = R^-1 B^T P (eq 22) and the control law u2 = -K x2 (eq 24).

Before solving, the pair is checked with the PBH (Popov-Belevitch-Hautus) test: every eigenvalue lambda of A
with Re(lambda) >= 0 must satisfy rank [A - lambda I, B] = n (stabilizable) and
rank [A - lambda I; Q^(1/2)] = n (detectable through the weights). Otherwise no stabilizing LQR exists
and :class:`InfeasibleDesignError` names the offending mode.

Robustness: with the loop broken at input i and the other inputs' loops closed,
L_i(s) = K_i (sI - A + B_o K_o)^-1 b_i (o = the other inputs). Its phase and gain margins come from
:func:`inpipe_design.control.loop_margins.loop_margins` (Nyquist definition). For a continuous LQR they prove
little (PM >= 60 deg and a gain range [1/2, inf) for a diagonal R); the loop that runs is sampled.

Sampled robustness (:func:`sampled_input_loop_margins`): the plant discretized with a zero-order hold at T and
the controller's computation delay of d samples as d delayed copies of the inputs
(:mod:`inpipe_design.control.sampled`), xi_{k+1} = F xi_k + G v_k, v = -K x. With a gain g on input i,
v_i = -g K_i x, the stable gain range is the interval of g around 1 on which the spectral radius of
F - G diag(1, .., g, .., 1) K_xi stays below 1 (eigenvalue bisection); the phase margin comes from the
discrete loop L_i(z) = K_xi,i (zI - F + G_o K_xi,o)^-1 g_i on z = e^{jwT}, 0 < w <= pi / T.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from inpipe_design.calc.steps import CalcStep
from inpipe_design.control.loop_margins import LoopMargins, loop_margins
from inpipe_design.control.sampled import delay_augmented, spectral_radius, stable_gain_range, zoh
from inpipe_design.errors import ConfigError, InfeasibleDesignError

__all__ = [
    "LqrDesign",
    "weight_matrix",
    "uncontrollable_modes",
    "undetectable_modes",
    "design_lqr",
    "input_loop_margins",
    "sampled_input_loop_margins",
    "sampled_spectral_radius",
]

# Relative tolerance of the PBH rank tests and of the weight checks.
_RANK_TOL = 1e-9


@dataclass(frozen=True)
class LqrDesign:
    """An LQR design: gain K [m x n], Riccati solution P, weights, closed-loop eigenvalues, loop margins.

    Parameters
    ----------
    K : numpy.ndarray
        Gain (m, n) of u = -K x [N*m/rad, N*m*s/rad] (eq 22).
    P : numpy.ndarray
        Symmetric solution (n, n) of the Riccati equation (eq 23) [SI, units of the cost].
    Q : numpy.ndarray
        State weight (n, n) of eq 21 [SI, 1/rad^2 and s^2/rad^2 on the diagonal].
    R : numpy.ndarray
        Input weight (m, m) of eq 21 [1/(N*m)^2].
    A : numpy.ndarray
        State matrix (n, n) [SI].
    B : numpy.ndarray
        Input matrix (n, m) [SI].
    closed_loop_eigenvalues : numpy.ndarray
        Eigenvalues of A - B K [1/s].
    open_loop_eigenvalues : numpy.ndarray
        Eigenvalues of A [1/s].
    loop_margins : list of LoopMargins
        Margins with the loop broken at each input in turn: of the sampled loop when the design was made for a
        sample time, else of the continuous loop (``LoopMargins.sampled`` says which).
    steps : list of CalcStep, optional
        Calculation-sheet entries.
    continuous_loop_margins : list of LoopMargins, optional
        Margins of the continuous-time loop (information only; the same as ``loop_margins`` without a sample
        time).
    sample_time : float or None, optional
        Sample time T of the sampled margins [s] (None: continuous only).
    computation_delay : int, optional
        Computation delay of the sampled margins in whole samples.

    References
    ----------
    Kazeminasab et al., eqs 21-24.
    """

    K: np.ndarray
    P: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    A: np.ndarray
    B: np.ndarray
    closed_loop_eigenvalues: np.ndarray
    open_loop_eigenvalues: np.ndarray
    loop_margins: list[LoopMargins]
    steps: list[CalcStep] = field(default_factory=list)
    continuous_loop_margins: list[LoopMargins] = field(default_factory=list)
    sample_time: float | None = None
    computation_delay: int = 0

    @property
    def A_closed(self) -> np.ndarray:
        """A - B K, the closed-loop state matrix [SI, units of A]."""
        return self.A - self.B @ self.K


def weight_matrix(value, size: int, key: str, *, positive_definite: bool) -> np.ndarray:
    """A validated symmetric weight matrix from a diagonal list or a full size x size nested list.

    ``positive_definite`` demands R > 0; otherwise Q >= 0 is demanded. Raises :class:`ConfigError`
    naming ``key``, the value and what is allowed.

    Parameters
    ----------
    value : array_like
        ``size`` diagonal entries or a ``size`` x ``size`` nested list [SI, weight units of eq 21].
    size : int
        Dimension of the matrix.
    key : str
        Config key named in the error message, e.g. ``"control.lqr.Q"``.
    positive_definite : bool
        Demand a positive definite matrix (R) rather than a positive semidefinite one (Q).

    Returns
    -------
    numpy.ndarray
        The symmetric weight matrix (size, size) [SI, units of ``value``].

    Raises
    ------
    ConfigError
        When the value is not numeric, has the wrong shape, is not finite, not symmetric, or not (semi)definite.

    References
    ----------
    Kazeminasab et al., eq 21 (Q weights the stabilizing states, R the inputs).
    """
    need = "> 0 (positive definite)" if positive_definite else ">= 0 (positive semidefinite)"
    try:
        matrix = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{key} = {value!r}: expected a list of {size} numbers (diagonal) or a "
                          f"{size}x{size} nested list") from None
    if matrix.ndim == 1 and matrix.shape == (size,):
        matrix = np.diag(matrix)
    if matrix.shape != (size, size):
        raise ConfigError(f"{key} = {value!r}: expected {size} diagonal entries or a {size}x{size} matrix, "
                          f"got shape {matrix.shape}")
    if not np.all(np.isfinite(matrix)):
        raise ConfigError(f"{key} = {value!r}: entries must be finite numbers")
    scale = max(np.max(np.abs(matrix)), 1.0)
    if not np.allclose(matrix, matrix.T, atol=_RANK_TOL * scale, rtol=0.0):
        raise ConfigError(f"{key} = {value!r}: the matrix must be symmetric")
    matrix = 0.5 * (matrix + matrix.T)
    smallest = float(np.min(np.linalg.eigvalsh(matrix)))
    bad = smallest <= _RANK_TOL * scale if positive_definite else smallest < -_RANK_TOL * scale
    if bad:
        raise ConfigError(f"{key} = {value!r}: smallest eigenvalue {smallest:.3g}, the matrix must be {need}")
    return matrix


def _pbh_defective(A: np.ndarray, other: np.ndarray, *, stack_rows: bool) -> list[complex]:
    """Eigenvalues lambda of A with Re >= 0 where the PBH matrix with ``other`` loses rank."""
    n = A.shape[0]
    bad = []
    for lam in np.linalg.eigvals(A):
        if lam.real < -_RANK_TOL * max(1.0, abs(lam)):
            continue
        shifted = A - lam * np.eye(n)
        test = np.vstack([shifted, other]) if stack_rows else np.hstack([shifted, other])
        singular = np.linalg.svd(test, compute_uv=False)
        if singular[n - 1] <= _RANK_TOL * max(singular[0], 1.0):
            bad.append(complex(lam))
    return bad


def uncontrollable_modes(A: np.ndarray, B: np.ndarray) -> list[complex]:
    """Unstable or marginal eigenvalues of A that B cannot move (PBH: rank [A - lambda I, B] < n).

    Parameters
    ----------
    A : array_like
        State matrix (n, n) [SI].
    B : array_like
        Input matrix (n, m) [SI].

    Returns
    -------
    list of complex
        The offending eigenvalues [1/s]; empty when (A, B) is stabilizable.

    References
    ----------
    Popov-Belevitch-Hautus rank test (module docstring).
    """
    return _pbh_defective(np.asarray(A, float), np.asarray(B, float), stack_rows=False)


def undetectable_modes(A: np.ndarray, Q: np.ndarray) -> list[complex]:
    """Unstable or marginal eigenvalues of A the cost does not see (PBH with C = Q^(1/2)).

    Parameters
    ----------
    A : array_like
        State matrix (n, n) [SI].
    Q : array_like
        Symmetric positive semidefinite state weight (n, n) [SI].

    Returns
    -------
    list of complex
        The offending eigenvalues [1/s]; empty when (Q^(1/2), A) is detectable.

    References
    ----------
    Popov-Belevitch-Hautus rank test (module docstring).
    """
    values, vectors = np.linalg.eigh(np.asarray(Q, float))
    root = vectors @ np.diag(np.sqrt(np.clip(values, 0.0, None))) @ vectors.T
    return _pbh_defective(np.asarray(A, float), root, stack_rows=True)


def _modes_text(modes: list[complex]) -> str:
    return ", ".join(f"{m.real:.4g}{m.imag:+.4g}j" for m in modes)


def input_loop_margins(A: np.ndarray, B: np.ndarray, K: np.ndarray) -> list[LoopMargins]:
    """Margins with the loop broken at each input in turn, the others closed (see the module docstring).

    Parameters
    ----------
    A : numpy.ndarray
        State matrix (n, n) [SI, e.g. 1/s and 1/s^2 for x2].
    B : numpy.ndarray
        Input matrix (n, m) [SI, e.g. rad/(s^2*N*m) for torques].
    K : numpy.ndarray
        State-feedback gain (m, n) of u = -K x [SI, e.g. N*m/rad, N*m*s/rad].

    Returns
    -------
    list of LoopMargins
        One entry per input, from L_i(s) = K_i (sI - A + B_o K_o)^-1 b_i.
    """
    n, m = B.shape
    result = []
    for i in range(m):
        others = [j for j in range(m) if j != i]
        a_other = A - B[:, others] @ K[others, :]
        b_i, k_i = B[:, i], K[i, :]

        def response(w, a_other=a_other, b_i=b_i, k_i=k_i):
            return complex(k_i @ np.linalg.solve(1j * w * np.eye(n) - a_other, b_i))

        def response_grid(w, a_other=a_other, b_i=b_i, k_i=k_i):
            w = np.asarray(w, float)
            matrices = 1j * w[:, None, None] * np.eye(n) - a_other
            return np.linalg.solve(matrices, np.broadcast_to(b_i, (w.size, n))[..., None])[..., 0] @ k_i

        poles = np.abs(np.linalg.eigvals(A - B @ K))
        w_low = max(1e-4, 1e-3 * float(np.min(poles[poles > 0])) if np.any(poles > 0) else 1e-4)
        w_high = 1e3 * max(1.0, float(np.max(poles)))
        result.append(loop_margins(response, w_low, w_high, response_grid=response_grid))
    return result


def _augmented_gain(K: np.ndarray, size: int) -> np.ndarray:
    """K acting on the plant part of the delay-augmented state (the queued outputs are not fed back)."""
    m, n = K.shape
    gain = np.zeros((m, size))
    gain[:, :n] = K
    return gain


def sampled_input_loop_margins(A: np.ndarray, B: np.ndarray, K: np.ndarray, sample_time: float,
                               computation_delay: int = 1) -> list[LoopMargins]:
    """Margins of the sampled loop broken at each input in turn, the others closed (module docstring).

    Zero-order hold at ``sample_time``, the controller output applied ``computation_delay`` samples after the
    measurement it is computed from. Gain range by eigenvalue bisection
    (:func:`inpipe_design.control.sampled.stable_gain_range`), phase margin from L_i(e^{jwT}) up to the
    Nyquist frequency pi / T. When the nominal sampled loop is unstable there is no margin at all: both gain
    factors are 1 and the phase margin 0.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix (n, n) [SI, e.g. 1/s and 1/s^2 for x2].
    B : numpy.ndarray
        Input matrix (n, m) [SI, e.g. rad/(s^2*N*m) for torques].
    K : numpy.ndarray
        State-feedback gain (m, n) of u = -K x [SI, e.g. N*m/rad, N*m*s/rad].
    sample_time : float
        Controller sample time T [s].
    computation_delay : int, optional
        Samples between reading the sensors and writing the output (>= 0).

    Returns
    -------
    list of LoopMargins
        One entry per input, ``sampled=True``; the gain margins are the bounds of the stable gain range and
        their phase crossovers the frequencies angle(z) / T at which an eigenvalue z leaves the unit circle.
    """
    A, B, K = (np.asarray(x, float) for x in (A, B, K))
    n, m = B.shape
    F, G = delay_augmented(*zoh(A, B, sample_time), computation_delay)
    size = F.shape[0]
    Kxi = _augmented_gain(K, size)
    poles = np.abs(np.linalg.eigvals(A - B @ K))
    w_low = max(1e-4, 1e-3 * float(np.min(poles[poles > 0])) if np.any(poles > 0) else 1e-4)
    nyquist = math.pi / sample_time
    result = []
    for i in range(m):
        def eigenvalues(g, i=i):
            gains = np.ones(m)
            gains[i] = g
            return np.linalg.eigvals(F - G @ (gains[:, None] * Kxi))

        def eigenvalues_many(g, i=i):  # the same matrices at an array of gains, one batched call
            gains = np.ones((np.size(g), m))
            gains[:, i] = g
            return np.linalg.eigvals(F - G @ (gains[:, :, None] * Kxi))

        gains = stable_gain_range(eigenvalues, sample_time, eigenvalues_many=eigenvalues_many)
        others = [j for j in range(m) if j != i]
        f_other = F - G[:, others] @ Kxi[others, :]
        g_i, k_i = G[:, i], Kxi[i, :]

        def response(w, f_other=f_other, g_i=g_i, k_i=k_i):
            z = np.exp(1j * w * sample_time)
            return complex(k_i @ np.linalg.solve(z * np.eye(size) - f_other, g_i))

        def response_grid(w, f_other=f_other, g_i=g_i, k_i=k_i):
            z = np.exp(1j * np.asarray(w, float) * sample_time)
            matrices = z[:, None, None] * np.eye(size) - f_other
            return np.linalg.solve(matrices, np.broadcast_to(g_i, (z.size, size))[..., None])[..., 0] @ k_i

        if gains.nominal_stable:
            frequency = loop_margins(response, min(w_low, 1e-3 * nyquist), nyquist, real_at_end=True,
                                     response_grid=response_grid)
            phase_margin, w_gc = frequency.phase_margin_deg, frequency.gain_crossover_rad_per_s
        else:
            phase_margin, w_gc = 0.0, math.nan
        result.append(LoopMargins(phase_margin, w_gc, gains.upper, gains.lower, gains.upper_frequency_rad_per_s,
                                  gains.lower_frequency_rad_per_s, sampled=True,
                                  computation_delay_samples=int(computation_delay)))
    return result


def sampled_spectral_radius(A: np.ndarray, B: np.ndarray, K: np.ndarray, sample_time: float,
                            computation_delay: int = 0) -> float:
    """Largest |eigenvalue| of the sampled loop (zero-order hold at ``sample_time`` [s], computation delay).

    The continuous design says nothing about the discrete implementation: below 1 the LQR also stabilizes
    when it runs at the controller's sample rate, its output written ``computation_delay`` samples after the
    measurement (ideal sensors). With no delay this is the spectral radius of Ad - Bd K.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix (n, n) [SI, e.g. 1/s and 1/s^2 for x2].
    B : numpy.ndarray
        Input matrix (n, m) [SI, e.g. rad/(s^2*N*m) for torques].
    K : numpy.ndarray
        State-feedback gain (m, n) of u = -K x [SI, e.g. N*m/rad, N*m*s/rad].
    sample_time : float
        Controller sample time T_s [s].
    computation_delay : int, optional
        Samples between reading the sensors and writing the output (>= 0).

    Returns
    -------
    float
        Spectral radius of the delay-augmented closed loop [-] (< 1: the sampled loop is stable).
    """
    F, G = delay_augmented(*zoh(np.asarray(A, float), np.asarray(B, float), sample_time), computation_delay)
    return spectral_radius(F - G @ _augmented_gain(np.asarray(K, float), F.shape[0]))


def design_lqr(A, B, Q, R, *, q_key: str = "control.lqr.Q", r_key: str = "control.lqr.R",
               sample_time: float | None = None, computation_delay: int = 0) -> LqrDesign:
    """Solve the LQR problem for (A, B) with weights Q, R (eqs 21-24) and evaluate its robustness.

    ``A`` [n x n], ``B`` [n x m] in SI (states rad, rad/s; inputs N*m). ``Q`` and ``R`` may be diagonal
    lists or full matrices. Refuses an unstabilizable or undetectable problem. With a ``sample_time`` the
    loop margins are those of the sampled loop (:func:`sampled_input_loop_margins`) and the continuous ones
    are kept as information.

    Parameters
    ----------
    A : array_like
        State matrix A2 (n, n) of eq 19 [SI: 1/s, 1/s^2].
    B : array_like
        Input matrix B2 (n, m) of eq 19 [SI: rad/(s^2*N*m)].
    Q : array_like
        State weight of eq 21, n diagonal entries or (n, n) [SI, 1/rad^2 and s^2/rad^2 on the diagonal].
    R : array_like
        Input weight of eq 21, m diagonal entries or (m, m) [1/(N*m)^2].
    q_key, r_key : str, optional
        Config keys named in error messages.
    sample_time : float or None, optional
        Controller sample time T [s]; None: continuous-time margins only.
    computation_delay : int, optional
        Samples between reading the sensors and writing the output (>= 0), for the sampled margins.

    Returns
    -------
    LqrDesign
        Gain, Riccati solution, weights, eigenvalues, loop margins and the calculation steps.

    Raises
    ------
    InfeasibleDesignError
        When A and B do not fit, (A, B) is not stabilizable, (Q^(1/2), A) is not detectable, or the Riccati
        solution does not stabilize the loop.
    ConfigError
        For a malformed Q or R (:func:`weight_matrix`).

    References
    ----------
    Kazeminasab et al., eq 21 (cost), eq 22 (K = R^-1 B2^T P), eq 23 (Riccati equation, printed with the
    opposite overall sign) and eq 24 (u2 = -K x2).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    if A.shape != (n, n):
        raise InfeasibleDesignError(f"A is {A.shape} but B is {B.shape}: A must be n x n with n = rows of B")
    Qm = weight_matrix(Q, n, q_key, positive_definite=False)
    Rm = weight_matrix(R, m, r_key, positive_definite=True)

    bad = uncontrollable_modes(A, B)
    if bad:
        raise InfeasibleDesignError(
            f"the pair (A2, B2) is not stabilizable: the mode(s) {_modes_text(bad)} cannot be moved by the "
            f"inputs (PBH rank test), so no state feedback stabilizes the robot; check the model inputs",
            key="control.lqr",
        )
    bad = undetectable_modes(A, Qm)
    if bad:
        raise InfeasibleDesignError(
            f"the weights do not see the unstable mode(s) {_modes_text(bad)} (the pair (Q^1/2, A2) is not "
            f"detectable), so the LQR would leave them unstable; give those states a positive weight",
            key=q_key,
        )

    try:
        P = scipy.linalg.solve_continuous_are(A, B, Qm, Rm)
    except (np.linalg.LinAlgError, ValueError) as exc:  # e.g. weights spanning too many decades
        raise InfeasibleDesignError(f"the Riccati equation has no solution with these weights ({exc}); "
                                    "bring Q and R within a few decades of each other", key=q_key) from None
    P = 0.5 * (P + P.T)
    K = np.linalg.solve(Rm, B.T @ P)
    closed = np.linalg.eigvals(A - B @ K)
    opened = np.linalg.eigvals(A)
    if not np.all(closed.real < 0):
        raise InfeasibleDesignError("the Riccati solution does not stabilize the loop (numerically ill-posed "
                                    "weights?)", key=q_key)
    residual = A.T @ P + P @ A - P @ B @ np.linalg.solve(Rm, B.T @ P) + Qm
    continuous = input_loop_margins(A, B, K)
    margins = continuous if sample_time is None else sampled_input_loop_margins(A, B, K, sample_time,
                                                                               computation_delay)

    steps = [
        CalcStep("open-loop stability", "max Re(eig(A2))", "paper eq 19",
                 {"n": (float(n), "1")}, ("max Re(lambda_ol)", float(np.max(opened.real)), "1/s"),
                 note="a positive value is the instability the stabilizer must remove"),
        CalcStep("Riccati equation", "A2^T P + P A2 - P B2 R^-1 B2^T P + Q = 0", "paper eq 23",
                 {"trace Q": (float(np.trace(Qm)), "1"), "trace R": (float(np.trace(Rm)), "1")},
                 ("|residual|_max", float(np.max(np.abs(residual))), "1"),
                 note="solved with scipy.linalg.solve_continuous_are", extra={"P": P}),
        CalcStep("LQR gain", "K = R^-1 B2^T P", "paper eq 22",
                 {"|P|_max": (float(np.max(np.abs(P))), "1")}, ("|K|_max", float(np.max(np.abs(K))), "N*m/rad"),
                 extra={"K": K}),
        CalcStep("closed-loop eigenvalues", "eig(A2 - B2 K)", "paper eq 24 (u2 = -K x2)",
                 {"|K|_max": (float(np.max(np.abs(K))), "N*m/rad")},
                 ("max Re(lambda_cl)", float(np.max(closed.real)), "1/s"),
                 note="all must be negative"),
    ]
    for i, lm in enumerate(continuous, 1):
        steps.append(CalcStep(
            f"loop margins at input {i}" + (" (continuous, information)" if sample_time is not None else ""),
            "L_i(s) = K_i (sI - A2 + B_o K_o)^-1 b_i", "Nyquist, loop broken at u_i",
            {"w_gc": (lm.gain_crossover_rad_per_s, "rad/s")}, ("PM", lm.phase_margin_deg, "deg"),
            note=f"gain margin factors: lower {lm.gain_margin_lower:.3g}, upper {_factor_text(lm.gain_margin_upper)}"))
    if sample_time is not None:
        for i, lm in enumerate(margins, 1):
            steps.append(CalcStep(
                f"sampled loop margins at input {i}",
                "L_i(z) = K_i (zI - F + G_o K_o)^-1 g_i, F, G: ZOH plant + d-sample delay; gain range: rho < 1",
                "ZOH at T_s, computation delay d, loop broken at u_i",
                {"T_s": (sample_time, "s"), "d": (float(computation_delay), "1"),
                 "w_gc": (lm.gain_crossover_rad_per_s, "rad/s")}, ("PM", lm.phase_margin_deg, "deg"),
                note=f"stable gain range (eigenvalue bisection): x{lm.gain_margin_lower:.3g} .. "
                     f"x{_factor_text(lm.gain_margin_upper)}"))
    return LqrDesign(K=K, P=P, Q=Qm, R=Rm, A=A, B=B, closed_loop_eigenvalues=closed,
                     open_loop_eigenvalues=opened, loop_margins=margins, steps=steps,
                     continuous_loop_margins=continuous, sample_time=sample_time,
                     computation_delay=int(computation_delay))


def _factor_text(factor: float) -> str:
    return "inf" if math.isinf(factor) else f"{factor:.3g}"
