"""The numeric dynamic model: nonlinear right-hand side, linearization and wheel forces (docs/model.md).

:func:`load_model` returns a :class:`DynamicModel` built from the generated code, from the disk cache
when it is there (no sympy import), else by deriving it once and caching it. State order everywhere:
``[x, xdot, phi, phidot, psi, psidot]`` [m, m/s, rad, rad/s, rad, rad/s]; inputs: wheel torques
``tau`` (3,) [N*m] and the external axial force ``F_x`` [N] (drag, positive along +x).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from inpipe_design.calc.geometry import arm_angle, spring_length, wall_normal_force
from inpipe_design.dynamics import cache as model_cache
from inpipe_design.dynamics import compiled
from inpipe_design.dynamics.friction import friction_damping_matrix, lateral_friction_force
from inpipe_design.dynamics.parameters import PARAMETER_SYMBOLS, ModelParameters
from inpipe_design.errors import InfeasibleDesignError

__all__ = [
    "STATE_NAMES",
    "INPUT_NAMES",
    "STABILIZING_STATES",
    "C2",
    "DynamicModel",
    "Linearization",
    "WheelForces",
    "ModelDomainError",
    "load_model",
    "solve_symmetric3",
    "upright_arm_angle",
]

STATE_NAMES = ("x", "xdot", "phi", "phidot", "psi", "psidot")
INPUT_NAMES = ("tau1", "tau2", "tau3")
STABILIZING_STATES = ("phi", "phidot", "psi", "psidot")
#: Paper eq 20 as printed: y2 = C2 x2 picks phidot and psi (an odd pair; docs/model.md).
C2 = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
_REQUIRED = (*(f"{n}_{k}" for n in ("wall", "dynamics", "linear") for k in ("scalar", "batch")), "motion_batch",
             "motion_slip_batch")
_NEWTON_TOL = 1e-13
_NEWTON_MAX = 40
#: Newton on the arm angles stops when the error its last step leaves, C s^2 with C = |s| / |s_previous|^2 (the
#: quadratic convergence measured by the last two steps), is below this [rad]: round-off on beta ~ 0.5 rad.
_NEWTON_LEFT = 1e-16


class ModelDomainError(ValueError):
    """A state outside the model: a wheel cannot stay on the wall at this tilt."""


@dataclass(frozen=True)
class Linearization:
    """The linear model at phi = psi = 0, qdot = 0, tau = 0, F_x = 0 (eqs 19-20), SI.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix (6, 6) on (x, xdot, phi, phidot, psi, psidot) [SI: 1/s, 1/s^2].
    B : numpy.ndarray
        Input matrix (6, 4) on (tau1, tau2, tau3, F_x) [SI: 1/(kg*m), rad/(s^2*N*m), 1/kg].
    A2 : numpy.ndarray
        Stabilizing-state matrix (4, 4) on x2 = (phi, phidot, psi, psidot) [SI: 1/s, 1/s^2] (eq 19).
    B2 : numpy.ndarray
        Input matrix (4, 3) on the wheel torques [rad/(s^2*N*m)] (eq 19).
    C2 : numpy.ndarray
        Output matrix (2, 4) of eq 20 as printed [-].
    stiffness_matrix : numpy.ndarray
        d^2 V / dq^2 at 0 (3, 3) [N/m, N, N*m/rad].
    mass_matrix : numpy.ndarray
        M(0) (3, 3) [kg, kg*m, kg*m^2].
    damping_matrix : numpy.ndarray
        -dF/dqdot at 0 (3, 3) [N*s/m, N*s, N*m*s/rad], the lateral friction's damping included.
    residual : numpy.ndarray
        F at the point (3,) [N, N*m, N*m]; zero at a true equilibrium.
    arm_angle_rad : float
        Upright arm angle beta0 [rad].
    spring_length_m : float
        Spring length at beta0 [m].
    slip_jacobian : numpy.ndarray
        J_c = d v_c / d qdot at 0 (3, 3): wheel i, coordinate (x, phi, psi) [-, m/rad].
    normal_force_N : numpy.ndarray
        Wall press N_i of each wheel at the point (3,) [N] (no traction).
    friction_damping_matrix : numpy.ndarray
        C_f = sum_i (mu_c N_i / v_reg) J_c,i^T J_c,i (3, 3) [N*s/m, N*s, N*m*s/rad]; zero with the friction off.
    A_without_friction : numpy.ndarray
        A (6, 6) of the same model without the lateral friction [SI].

    References
    ----------
    Kazeminasab et al., eq 19 (A2 = df2/dx2, B2 = df2/du at x2 = 0, u = 0) and eq 20 (C2).
    """

    A: np.ndarray                 # 6x6, full state
    B: np.ndarray                 # 6x4, inputs (tau1, tau2, tau3, F_x)
    A2: np.ndarray                # 4x4, x2 = (phi, phidot, psi, psidot)
    B2: np.ndarray                # 4x3
    C2: np.ndarray                # 2x4
    stiffness_matrix: np.ndarray  # d^2 V / dq^2 at 0 (3x3) [N/m, N, N*m/rad]
    mass_matrix: np.ndarray       # M(0) (3x3) [kg, kg*m, kg*m^2]
    damping_matrix: np.ndarray    # -dF/dqdot at 0 (3x3)
    residual: np.ndarray          # F at the point (3,): zero at a true equilibrium
    arm_angle_rad: float
    spring_length_m: float
    slip_jacobian: np.ndarray           # J_c at 0 (3x3) [-, m/rad]
    normal_force_N: np.ndarray          # N_i at the point (3,) [N]
    friction_damping_matrix: np.ndarray  # C_f (3x3), zero when the friction is off
    A_without_friction: np.ndarray      # 6x6

    @property
    def A2_without_friction(self) -> np.ndarray:
        """A2 (4, 4) of the model without the lateral friction [SI: 1/s, 1/s^2]."""
        return self.A_without_friction[2:, 2:].copy()

    @property
    def lateral_friction(self) -> bool:
        """Whether the lateral friction's damping is in A (a nonzero C_f)."""
        return bool(np.any(self.friction_damping_matrix != 0.0))

    @property
    def tilt_stiffness_N_m_per_rad(self) -> float:
        """d^2 V / dphi^2 at the upright pose [N*m/rad] (negative: the preloaded springs push the body over)."""
        return float(self.stiffness_matrix[1, 1])


@dataclass(frozen=True)
class WheelForces:
    """Per-wheel contact forces at a state [N]: normal press N_i and traction T_i (+x on the robot).

    Parameters
    ----------
    normal_N : numpy.ndarray
        Wall normal force N_i of each wheel (3,) [N].
    traction_N : numpy.ndarray
        Traction T_i of each wheel on the robot, +x forward (3,) [N].
    arm_angle_rad : numpy.ndarray
        Arm angles beta_i (3,) [rad].
    wheel_speed_rad_per_s : numpy.ndarray
        Wheel speeds theta_i' (3,) [rad/s].
    wheel_acceleration_rad_per_s2 : numpy.ndarray
        Wheel accelerations theta_i'' (3,) [rad/s^2].
    slip_velocity_m_per_s : numpy.ndarray, optional
        Circumferential slip velocity v_c,i of each contact (3,) [m/s].
    lateral_N : numpy.ndarray, optional
        Lateral (circumferential) friction force F_i on each wheel along v_c (3,) [N]; zero with it off.
    """

    normal_N: np.ndarray
    traction_N: np.ndarray
    arm_angle_rad: np.ndarray
    wheel_speed_rad_per_s: np.ndarray
    wheel_acceleration_rad_per_s2: np.ndarray
    slip_velocity_m_per_s: np.ndarray | None = None
    lateral_N: np.ndarray | None = None


def _values(params) -> tuple:
    return params.values() if isinstance(params, ModelParameters) else tuple(params)


def _parameters(params) -> ModelParameters:
    """``params`` by name: a :class:`ModelParameters`, or one built from the generated-code order."""
    return params if isinstance(params, ModelParameters) else ModelParameters(*params)


def _wheel_axis(p: ModelParameters) -> ModelParameters:
    """``p`` with every per-element parameter array (N,) given a trailing wheel axis (N, 1), so that it broadcasts
    against the (N, 3) wheel arrays (parameters of a batch of designs); scalars and ``weight_share`` unchanged."""
    changes = {name: np.asarray(getattr(p, name), float)[..., None] for name in PARAMETER_SYMBOLS
               if np.ndim(getattr(p, name))}
    return p.with_(**changes) if changes else p


def _subset(values: tuple, index: np.ndarray, size: int) -> tuple:
    """The generated-code parameters of the elements ``index`` of a batch of ``size``: per-element arrays
    (broadcast to (size,)) indexed, scalars kept."""
    return tuple(np.broadcast_to(np.asarray(v, float).reshape(-1), (size,))[index] if np.ndim(v) else v
                 for v in values)


def upright_arm_angle(params):
    """beta0 [rad] of the untilted robot: :func:`inpipe_design.calc.geometry.arm_angle`, unchecked (broadcasts).

    Parameters
    ----------
    params : ModelParameters or sequence of float
        Model parameters [SI], as :class:`ModelParameters` or its :meth:`~ModelParameters.values` tuple.

    Returns
    -------
    float or numpy.ndarray
        Upright arm angle beta0 [rad].

    References
    ----------
    Kazeminasab et al., eq 11 (beta = asin(H / L); replaced, docs/spring.md).
    """
    p = _parameters(params)
    return arm_angle(p.pipe_radius, p.hinge_radius, p.arm_length, p.wheel_radius, check=False)


def solve_symmetric3(m00, m01, m02, m11, m12, m22, f0, f1, f2):
    """Solve the symmetric 3x3 system M a = F (Cramer's rule on floats or arrays), the one home of this solve.

    Parameters
    ----------
    m00, m01, m02, m11, m12, m22 : float or array_like
        Upper triangle of the mass matrix M(q) [kg, kg*m, kg*m^2] (mixed SI by coordinate).
    f0, f1, f2 : float or array_like
        Generalized forces F [N, N*m, N*m] (mixed SI by coordinate).

    Returns
    -------
    tuple of float or numpy.ndarray
        Accelerations (xdd, phidd, psidd) [m/s^2, rad/s^2, rad/s^2].

    References
    ----------
    Kazeminasab et al., eq 2 (M(q) qddot = F).
    """
    c00 = m11 * m22 - m12 * m12
    c01 = m02 * m12 - m01 * m22
    c02 = m01 * m12 - m02 * m11
    det = m00 * c00 + m01 * c01 + m02 * c02
    c11 = m00 * m22 - m02 * m02
    c12 = m01 * m02 - m00 * m12
    c22 = m00 * m11 - m01 * m01
    return ((c00 * f0 + c01 * f1 + c02 * f2) / det, (c01 * f0 + c11 * f1 + c12 * f2) / det,
            (c02 * f0 + c12 * f1 + c22 * f2) / det)


class DynamicModel:
    """Fast numeric functions of the generated model (scalar ``math`` code and batch ``numpy`` code).

    Build it with :func:`load_model`. The closed loop's batch functions (:meth:`wall_batch`, :meth:`motion_batch`,
    the arm angles' Newton) run the compiled C kernels (``inpipe_design.dynamics.compiled``) when a C compiler is
    there and ``INPIPE_COMPILED`` is not ``0``, else the generated numpy code.

    Parameters
    ----------
    module : types.ModuleType
        The generated module (:func:`~inpipe_design.dynamics.codegen.generate_source`).
    source : str, optional
        Where the module came from: ``"cache"`` or ``"derived"``.
    root : pathlib.Path or None, optional
        The dynamics cache folder, where the compiled kernels go; default the one of ``$INPIPE_CACHE_DIR``.
    """

    def __init__(self, module, source: str = "cache", root: Path | None = None):
        self._m = module
        self.source = source
        self.key = module.KEY
        self._root = root
        self._compiled: compiled.CompiledKernels | None | bool = None  # None: not tried yet; False: unavailable
        self._wall = module.wall_scalar
        self._dyn = module.dynamics_scalar
        #: The derivation as text and LaTeX (Lagrangian, M, F, A2, B2 ...), keyed by name.
        self.symbolic_text: dict = dict(module.SYMBOLIC_TEXT)
        self.symbolic_latex: dict = dict(module.SYMBOLIC_LATEX)

    def compiled_kernels(self) -> compiled.CompiledKernels | None:
        """The compiled kernels (``dynamics.compiled``), compiled or loaded on the first call.

        None when ``INPIPE_COMPILED=0`` or they are not available (no compiler, a failing compile, a read-only
        cache): the numpy code is used.

        Returns
        -------
        CompiledKernels or None
            The kernels the batch functions call, or None for the numpy code.
        """
        if not compiled.enabled():
            return None
        if self._compiled is None:
            folder = model_cache.entry_path(self.key, self._root).parent
            self._compiled = compiled.load(self._m, folder) or False
        return self._compiled or None

    def _wall_function(self):
        """``wall_batch``'s function: the compiled kernel when available, else the generated numpy code."""
        kernels = self.compiled_kernels()
        if kernels is None:
            return self._m.wall_batch
        return lambda phi, psi, b1, b2, b3, p: kernels("wall", (phi, psi, b1, b2, b3), p)

    # -- arm angles -----------------------------------------------------------------------------------
    @staticmethod
    def upright_arm_angle(params) -> float:
        """beta0 = asin((H - r_O - R_w) / l) [rad] (calc.geometry.arm_angle, unchecked).

        Parameters
        ----------
        params : ModelParameters or sequence of float
            Model parameters [SI], as :class:`ModelParameters` or its :meth:`~ModelParameters.values` tuple.

        Returns
        -------
        float
            Upright arm angle beta0 [rad].

        References
        ----------
        Kazeminasab et al., eq 11 (beta = asin(H / L); replaced, docs/spring.md).
        """
        return float(upright_arm_angle(params))

    def arm_angles(self, phi: float, psi: float, params) -> tuple[float, float, float]:
        """beta_i(phi, psi) [rad] from g_i = 0 by Newton's method from the upright angle.

        Parameters
        ----------
        phi : float
            Pitch [rad].
        psi : float
            Yaw [rad].
        params : ModelParameters or sequence of float
            Model parameters [SI], as :class:`ModelParameters` or its :meth:`~ModelParameters.values` tuple.

        Returns
        -------
        tuple of float
            Arm angles (beta_1, beta_2, beta_3) [rad].

        Raises
        ------
        ModelDomainError
            When a wheel cannot stay on the wall at the state's tilt.
        """
        p = _values(params)
        start = float(upright_arm_angle(p))
        b1 = b2 = b3 = start
        for _ in range(_NEWTON_MAX):
            g1, g2, g3, d1, d2, d3 = self._wall(phi, psi, b1, b2, b3, p)
            s1, s2, s3 = g1 / d1, g2 / d2, g3 / d3
            b1, b2, b3 = b1 - s1, b2 - s2, b3 - s3
            if max(abs(s1), abs(s2), abs(s3)) < _NEWTON_TOL:
                break
        else:
            raise ModelDomainError(f"no wall contact found at phi = {phi:.4g} rad, psi = {psi:.4g} rad")
        for b in (b1, b2, b3):
            if not 0.0 < b < math.pi / 2:
                raise ModelDomainError(
                    f"at phi = {phi:.4g} rad, psi = {psi:.4g} rad an arm would leave its range (beta = {b:.4g} rad)")
        return b1, b2, b3

    def arm_angles_batch(self, phi, psi, params, start=None) -> np.ndarray:
        """beta_i for arrays of tilts, shape (..., 3); NaN where a wheel cannot reach the wall.

        Newton's method from ``start`` (..., 3) where given and finite (e.g. the previous solution of an
        integrator: 1-3 steps instead of ~5), else from the upright angle; it stops when the step is below 1e-13
        rad or, from the second step on, when the error the step leaves by the quadratic convergence the last two
        steps show, |s|^3 / |s_previous|^2, is below 1e-16 rad (round-off). An element whose warm start ends
        outside (0, pi/2) or does not converge is solved again from the upright angle: a start far from the tilt
        (another run's solution) can reach another root of g_i, and whether a wheel reaches the wall must not
        depend on where Newton started.

        Parameters
        ----------
        phi : float or array_like
            Pitch [rad].
        psi : float or array_like
            Yaw [rad].
        params : ModelParameters or sequence of float
            Model parameters [SI], as :class:`ModelParameters` or its :meth:`~ModelParameters.values` tuple; a
            parameter may be an array shaped like ``phi`` (one value per element: a batch of designs).
        start : numpy.ndarray, optional
            Starting arm angles (..., 3) [rad] for Newton's method; default the upright angle.

        Returns
        -------
        numpy.ndarray
            Arm angles (..., 3) [rad], NaN outside (0, pi/2).
        """
        p = _values(params)
        phi, psi = np.broadcast_arrays(np.asarray(phi, float), np.asarray(psi, float))
        shape, size = phi.shape, phi.size
        per_element = any(type(v) is not float and np.ndim(v) for v in p)
        warm = start is not None and np.shape(start) == shape + (3,)
        if warm:
            # Per element: a run of a batch that left the domain (NaN) starts from upright, the others keep their
            # warm start.
            b = np.array(start, float).reshape(-1, 3)
            cold = ~np.isfinite(b)
        else:
            b = np.empty((size, 3))
            cold = np.ones((size, 3), bool)
        if cold.any():
            upright = np.broadcast_to(np.asarray(upright_arm_angle(p), float).reshape(-1, 1), (size, 3))
            b[cold] = upright[cold]
        phi_flat, psi_flat = phi.ravel(), psi.ravel()
        wall = self._wall_function()
        # Only the elements not yet converged are iterated: one slow element (a run at the edge of the domain)
        # must not cost the whole batch its iterations. A NaN step (no contact) counts as done, as before. An
        # element is done when its step is below _NEWTON_TOL or, from the second step on, when the error the
        # step leaves (quadratic convergence: about |s|^3 / |s_previous|^2) is below _NEWTON_LEFT. The angles
        # are iterated as three contiguous arrays (the generated code runs faster on them than on columns).
        angles = [np.ascontiguousarray(b[:, i]) for i in range(3)]
        active = None  # None: every element (no indexing while all iterate)
        previous = None
        for _ in range(_NEWTON_MAX):
            if active is None:
                out = wall(phi_flat, psi_flat, *angles, p)
                steps = [out[i] / out[3 + i] for i in range(3)]
                for i in range(3):
                    angles[i] -= steps[i]
            else:
                if active.size == 0:
                    break
                p_active = _subset(p, active, size) if per_element else p
                out = wall(phi_flat[active], psi_flat[active], *(a[active] for a in angles), p_active)
                steps = [out[i] / out[3 + i] for i in range(3)]
                for i in range(3):
                    angles[i][active] -= steps[i]
            size_now = np.maximum(np.maximum(np.abs(steps[0]), np.abs(steps[1])), np.abs(steps[2]))
            going = size_now >= _NEWTON_TOL
            if previous is not None:
                going &= ~(size_now**3 < _NEWTON_LEFT * previous**2)
            if going.all():
                previous = size_now
                continue
            keep = np.flatnonzero(going)
            active = keep if active is None else active[keep]
            previous = size_now[keep]
        else:
            if active is None:  # not one element converged
                active = np.arange(size)
        b = np.stack(angles, -1)
        inside = (b > 0.0) & (b < math.pi / 2)  # False for NaN too
        if warm:
            # A warm-started element that left (0, pi/2) or did not converge is solved again from upright.
            again = ~inside.all(axis=1)
            if active is not None and active.size:
                again[active] = True
            if again.any():
                again = np.flatnonzero(again & ~cold.all(axis=1))
                if again.size:
                    p_again = _subset(p, again, size) if per_element else p
                    b[again] = self.arm_angles_batch(phi_flat[again], psi_flat[again], p_again)
                    inside[again] = np.isfinite(b[again])  # already NaN outside (0, pi/2)
        b[~inside] = np.nan
        return b.reshape(shape + (3,))

    def wall_batch(self, phi, psi, beta1, beta2, beta3, params) -> tuple:
        """Wall residuals g_1..3 [m^2] and their slopes dg_i/dbeta_i [m^2/rad] (docs/model.md, section 2).

        Parameters
        ----------
        phi, psi : float or array_like
            Pitch and yaw [rad].
        beta1, beta2, beta3 : float or array_like
            Arm angles [rad].
        params : ModelParameters or sequence of float
            Model parameters [SI], as :class:`ModelParameters` or its :meth:`~ModelParameters.values` tuple.

        Returns
        -------
        tuple
            (g_1, g_2, g_3) [m^2] and (dg_1/dbeta_1, dg_2/dbeta_2, dg_3/dbeta_3) [m^2/rad].
        """
        return self._wall_function()(phi, psi, beta1, beta2, beta3, _values(params))

    def dynamics_batch(self, q, qd, beta, tau, axial_force, params) -> tuple:
        """Raw terms of M(q) qddot = F at a batch of states (docs/model.md, section 8), one generated-code call.

        ``q``, ``qd`` (..., 3) = (x, phi, psi) and their rates, ``beta`` (..., 3) the arm angles [rad] at the
        tilt, ``tau`` (..., 3) [N*m], ``axial_force`` (...) [N]. Returns, in this order: the upper triangle of M
        (m00, m01, m02, m11, m12, m22), F (3, without the lateral friction), J = dtheta/dq (9, row-major: wheel
        i, coordinate k), qdot^T Hess(theta_i) qdot (3) and the slip Jacobian J_c = d v_c / d qdot (9, row-major);
        entries may be scalars where they do not depend on the state.

        Parameters
        ----------
        q : numpy.ndarray
            Coordinates (..., 3) = (x, phi, psi) [m, rad, rad].
        qd : numpy.ndarray
            Their rates (..., 3) [m/s, rad/s, rad/s].
        beta : numpy.ndarray
            Arm angles at the tilt (..., 3) [rad].
        tau : numpy.ndarray
            Wheel torques (..., 3) [N*m].
        axial_force : numpy.ndarray
            External axial force (...) [N].
        params : ModelParameters or sequence of float
            Model parameters [SI], as :class:`ModelParameters` or its :meth:`~ModelParameters.values` tuple.

        Returns
        -------
        tuple
            30 entries [SI]: M's upper triangle [kg, kg*m, kg*m^2], F [N, N*m], J [rad/m, -], the convective
            wheel accelerations [rad/s^2] and J_c [-, m/rad].
        """
        return self._m.dynamics_batch(q[..., 0], q[..., 1], q[..., 2], qd[..., 0], qd[..., 1], qd[..., 2],
                                      beta[..., 0], beta[..., 1], beta[..., 2], tau[..., 0], tau[..., 1],
                                      tau[..., 2], axial_force, _values(params))

    def motion_batch(self, q, qd, beta, axial_force, params, *, slip: bool = False) -> tuple:
        """The closed loop's terms of M(q) qddot = F at a batch of states, one generated-code call.

        What ``sim.mechanics`` reads and nothing else (``codegen``, ``motion_batch``): the upper triangle of M,
        F at zero wheel torque (the torques enter as J^T tau, paper eq 2), J = dtheta/dq and the arm slopes
        dbeta_i/dq; with ``slip`` the slip Jacobian J_c as well. The same expressions as
        :meth:`dynamics_batch` (to round-off: the common subexpressions are grouped differently).

        Parameters
        ----------
        q : numpy.ndarray
            Coordinates (..., 3) = (x, phi, psi) [m, rad, rad].
        qd : numpy.ndarray
            Their rates (..., 3) [m/s, rad/s, rad/s].
        beta : numpy.ndarray
            Arm angles at the tilt (..., 3) [rad].
        axial_force : numpy.ndarray
            External axial force (...) [N].
        params : ModelParameters or sequence of float
            Model parameters [SI], as :class:`ModelParameters` or its :meth:`~ModelParameters.values` tuple.
        slip : bool, optional
            Also return J_c (for the lateral friction).

        Returns
        -------
        tuple
            24 entries [SI], 33 with ``slip``: M's upper triangle (6) [kg, kg*m, kg*m^2], F at tau = 0 (3)
            [N, N*m], J (9, row-major: wheel i, coordinate k) [rad/m, -], dbeta_i/dphi and dbeta_i/dpsi
            (6, wheel by wheel) [-] and J_c (9, row-major) [-, m/rad]; with the numpy code, entries may be scalars
            where they do not depend on the state (the compiled kernels return arrays for all).
        """
        inputs = (q[..., 0], q[..., 1], q[..., 2], qd[..., 0], qd[..., 1], qd[..., 2], beta[..., 0], beta[..., 1],
                  beta[..., 2], axial_force)
        kernels = self.compiled_kernels()
        if kernels is not None:
            return kernels("motion_slip" if slip else "motion", inputs, _values(params))
        function = self._m.motion_slip_batch if slip else self._m.motion_batch
        return function(*inputs, _values(params))

    @staticmethod
    def normal_forces(beta, traction, params) -> np.ndarray:
        """Wall normal force of each wheel [N] from the massless arm's moments about its hinge.

        K (s_i - s0) d_i = N_i l cos(beta_i) + T_i (l sin(beta_i) + R_w) (the spring step's balance, paper
        eq 6 with l sin(beta) + R_w = H - r_O), less the weight share: N_i -= share_i m g cos(eps).
        ``beta``, ``traction`` [N] broadcast, last axis the three wheels.

        Parameters
        ----------
        beta : array_like
            Arm angles (..., 3) [rad].
        traction : array_like
            Traction T_i of each wheel (..., 3) [N].
        params : ModelParameters or sequence of float
            Model parameters [SI], with the ``weight_share`` used here; a parameter may be an array (...,) of one
            value per element (a batch of designs), ``weight_share`` (..., 3).

        Returns
        -------
        numpy.ndarray
            Normal forces N_i (..., 3) [N].

        References
        ----------
        Kazeminasab et al., eq 7 (moment balance about the hinge; replaced, docs/spring.md) and Fig. 8a.
        """
        p = _wheel_axis(_parameters(params))
        beta = np.asarray(beta, float)
        tension = p.stiffness * (spring_length(beta, p.anchor_arm, p.anchor_body, p.anchor_arm_offset,
                                               p.anchor_body_offset) - p.free_length)
        normal = wall_normal_force(beta, tension, traction, arm_length=p.arm_length, wheel_radius=p.wheel_radius,
                                   anchor_arm=p.anchor_arm, anchor_body=p.anchor_body,
                                   arm_offset=p.anchor_arm_offset, body_offset=p.anchor_body_offset)
        cos_eps = np.cos(p.inclination) if np.ndim(p.inclination) else math.cos(p.inclination)
        return normal - np.asarray(p.weight_share) * p.mass * p.gravity * cos_eps

    # -- lateral friction -----------------------------------------------------------------------------
    def lateral_friction(self, beta, qd, tau, wheel_jacobian, slip_jacobian, params):
        """Circumferential slip, wall press and regularized Coulomb friction of each wheel (docs/model.md, 7b).

        v_c,i = J_c,i qdot; N_i by :meth:`normal_forces` with the rolling traction
        T_i = (tau_i - c_w theta_i') / R_w (the wheel spin balance without the wheel's own acceleration term
        I_e theta_i'' / R_w, which would need the accelerations this force changes); F_i by
        :func:`~inpipe_design.dynamics.friction.lateral_friction_force`. Arrays broadcast, last axes the wheels
        (and the coordinates for the Jacobians).

        Parameters
        ----------
        beta : array_like
            Arm angles (..., 3) [rad].
        qd : array_like
            Rates (..., 3) = (xdot, phidot, psidot) [m/s, rad/s, rad/s].
        tau : array_like
            Wheel torques (..., 3) [N*m].
        wheel_jacobian : array_like
            J = dtheta/dq (..., 3, 3) [rad/m, -].
        slip_jacobian : array_like
            J_c = d v_c / d qdot (..., 3, 3) [-, m/rad].
        params : ModelParameters or sequence of float
            Model parameters [SI].

        Returns
        -------
        slip_velocity : numpy.ndarray
            v_c (..., 3) [m/s].
        normal_force : numpy.ndarray
            N_i (..., 3) [N] (not clipped).
        force : numpy.ndarray
            F_i (..., 3) [N] along the circumferential direction of v_c; zero where mu_c = 0.
        generalized_force : numpy.ndarray
            Q_k = sum_i F_i J_c,i,k (..., 3) [N, N*m, N*m].

        References
        ----------
        Kazeminasab et al., eq 17 (mu_s); the smoothed Coulomb law of Andersson et al. (2007).
        """
        p = _parameters(params)
        qd = np.asarray(qd, float)
        jac = np.asarray(wheel_jacobian, float)
        slip_jac = np.asarray(slip_jacobian, float)
        slip = np.einsum("...ik,...k->...i", slip_jac, qd)
        speed = np.einsum("...ik,...k->...i", jac, qd)
        wheel = _wheel_axis(p)  # per-element parameters (...,) -> (..., 1) against the wheels' axis
        traction = (np.asarray(tau, float) - wheel.wheel_damping * speed) / wheel.wheel_radius
        normal = self.normal_forces(beta, traction, p)
        force = lateral_friction_force(slip, normal, p.lateral_friction_coefficient, p.lateral_friction_velocity)
        return slip, normal, force, np.einsum("...ik,...i->...k", slip_jac, force)

    @staticmethod
    def _friction_on(p: ModelParameters) -> bool:
        return bool(np.any(np.asarray(p.lateral_friction_coefficient) != 0.0))

    # -- equations of motion --------------------------------------------------------------------------
    def _evaluate(self, state, tau, axial_force, pobj: ModelParameters):
        """Generated terms at one state, the lateral friction's generalized force added to F (out[6:9])."""
        x, xd, ph, phd, ps, psd = state
        p = pobj.values()
        b1, b2, b3 = self.arm_angles(ph, ps, p)
        out = list(self._dyn(x, ph, ps, xd, phd, psd, b1, b2, b3, tau[0], tau[1], tau[2], axial_force, p))
        if self._friction_on(pobj):
            jac = np.asarray(out[9:18], float).reshape(3, 3)
            slip_jac = np.asarray(out[21:30], float).reshape(3, 3)
            *_, q_friction = self.lateral_friction(np.array((b1, b2, b3)), np.array((xd, phd, psd)),
                                                   np.asarray(tau, float), jac, slip_jac, pobj)
            out[6:9] = [out[6 + k] + float(q_friction[k]) for k in range(3)]
        return out, (b1, b2, b3)

    def accelerations(self, state, tau=(0.0, 0.0, 0.0), axial_force: float = 0.0, params=None):
        """qddot = M(q)^-1 (F(q, qdot, tau, F_x) + Q_friction) [m/s^2, rad/s^2, rad/s^2].

        Parameters
        ----------
        state : array_like
            State (6,) = (x, xdot, phi, phidot, psi, psidot) [m, m/s, rad, rad/s, rad, rad/s].
        tau : array_like, optional
            Wheel torques (3,) [N*m].
        axial_force : float, optional
            External axial force F_x on the body, positive along +x [N].
        params : ModelParameters or sequence of float
            Model parameters [SI]; required (the None default is only a placeholder).

        Returns
        -------
        tuple of float
            (xddot, phiddot, psiddot) [m/s^2, rad/s^2, rad/s^2].

        Raises
        ------
        ModelDomainError
            When a wheel cannot stay on the wall at the state's tilt.

        References
        ----------
        Kazeminasab et al., eq 2 (Euler-Lagrange equations).
        """
        out, _ = self._evaluate(state, tau, axial_force, _parameters(params))
        return solve_symmetric3(*out[:9])

    def rhs(self, state, tau=(0.0, 0.0, 0.0), axial_force: float = 0.0, params=None) -> np.ndarray:
        """x_dot = f(x, u) (eq 3) for one state (6,) -> (6,).

        Parameters
        ----------
        state : array_like
            State (6,) = (x, xdot, phi, phidot, psi, psidot) [m, m/s, rad, rad/s, rad, rad/s].
        tau : array_like, optional
            Wheel torques (3,) [N*m].
        axial_force : float, optional
            External axial force F_x on the body, positive along +x [N].
        params : ModelParameters or sequence of float
            Model parameters [SI]; required (the None default is only a placeholder).

        Returns
        -------
        numpy.ndarray
            State derivative (6,) [m/s, m/s^2, rad/s, rad/s^2, rad/s, rad/s^2].

        Raises
        ------
        ModelDomainError
            When a wheel cannot stay on the wall at the state's tilt.

        References
        ----------
        Kazeminasab et al., eq 3 (x_dot = f(x, u)).
        """
        qdd = self.accelerations(state, tau, axial_force, params)
        return np.array((state[1], qdd[0], state[3], qdd[1], state[5], qdd[2]))

    def rhs_batch(self, states, tau, axial_force, params) -> np.ndarray:
        """f for a batch: states (N, 6), tau (N, 3), axial_force (N,) -> (N, 6); NaN rows off the wall.

        ``params`` may hold arrays of shape (N,) per parameter (a Monte Carlo over parameters).

        Parameters
        ----------
        states : array_like
            States (N, 6) = (x, xdot, phi, phidot, psi, psidot) [m, m/s, rad, rad/s, rad, rad/s].
        tau : array_like
            Wheel torques (N, 3) or broadcastable [N*m].
        axial_force : float or array_like
            External axial force (N,) or broadcastable [N].
        params : ModelParameters or sequence of float
            Model parameters [SI], as :class:`ModelParameters` or its :meth:`~ModelParameters.values` tuple.

        Returns
        -------
        numpy.ndarray
            State derivatives (N, 6) [SI]; NaN rows where a wheel cannot reach the wall.

        References
        ----------
        Kazeminasab et al., eq 3 (x_dot = f(x, u)).
        """
        states = np.asarray(states, float)
        tau = np.broadcast_to(np.asarray(tau, float), states.shape[:-1] + (3,))
        force = np.broadcast_to(np.asarray(axial_force, float), states.shape[:-1])
        pobj = _parameters(params)
        p = pobj.values()
        beta = self.arm_angles_batch(states[..., 2], states[..., 4], p)
        qd = states[..., 1::2]
        raw = self.dynamics_batch(states[..., 0::2], qd, beta, tau, force, p)
        out = np.broadcast_arrays(*[np.asarray(o, float) for o in raw[:9]], states[..., 0])[:9]
        if self._friction_on(pobj):
            shape = states.shape[:-1]
            jac = np.stack(np.broadcast_arrays(*[np.asarray(v, float) for v in raw[9:18]], states[..., 0])[:9],
                           -1).reshape(shape + (3, 3))
            slip_jac = np.stack(np.broadcast_arrays(*[np.asarray(v, float) for v in raw[21:30]], states[..., 0])[:9],
                                -1).reshape(shape + (3, 3))
            *_, q_friction = self.lateral_friction(beta, qd, tau, jac, slip_jac, pobj)
            out = [*out[:6], *(out[6 + k] + q_friction[..., k] for k in range(3))]
        qdd = solve_symmetric3(*out)
        result = np.empty_like(states)
        result[..., 0], result[..., 2], result[..., 4] = states[..., 1], states[..., 3], states[..., 5]
        result[..., 1], result[..., 3], result[..., 5] = qdd
        return result

    # -- contact forces -------------------------------------------------------------------------------
    def wheel_forces(self, state, tau=(0.0, 0.0, 0.0), axial_force: float = 0.0, params=None) -> WheelForces:
        """Normal force and traction of each wheel at a state, for the slip check T_i <= mu_s N_i.

        Wheel spin balance: I_e theta_i'' = tau_i - c_w theta_i' - R_w T_i, so
        T_i = (tau_i - c_w theta_i' - I_e theta_i'') / R_w. Massless arm, moments about its hinge:
        K (s_i - s0) d_i = N_i l cos(beta_i) + T_i (l sin(beta_i) + R_w) (the spring step's balance), and
        the weight is shared by ``weight_share`` (ModelParameters): N_i -= share_i m g cos(eps). The
        lateral friction (its slip velocity and force, :meth:`lateral_friction`) is reported too.

        Parameters
        ----------
        state : array_like
            State (6,) = (x, xdot, phi, phidot, psi, psidot) [m, m/s, rad, rad/s, rad, rad/s].
        tau : array_like, optional
            Wheel torques (3,) [N*m].
        axial_force : float, optional
            External axial force F_x on the body, positive along +x [N].
        params : ModelParameters or sequence of float
            Model parameters [SI]; required (the None default is only a placeholder).

        Returns
        -------
        WheelForces
            Normal forces, tractions, arm angles, wheel speeds and accelerations, slip velocities and lateral forces.

        Raises
        ------
        ModelDomainError
            When a wheel cannot stay on the wall at the state's tilt.

        References
        ----------
        Kazeminasab et al., eq 6 (F_T <= mu_s F_N, the slip check) and eq 17.
        """
        pobj = _parameters(params)
        out, beta = self._evaluate(state, tau, axial_force, pobj)
        qdd = solve_symmetric3(*out[:9])
        jac = np.asarray(out[9:18], float).reshape(3, 3)
        conv = np.asarray(out[18:21], float)
        slip_jac = np.asarray(out[21:30], float).reshape(3, 3)
        qd = np.array((state[1], state[3], state[5]))
        speed = jac @ qd
        accel = jac @ np.asarray(qdd) + conv
        traction = (np.asarray(tau, float) - pobj.wheel_damping * speed
                    - pobj.wheel_inertia_effective * accel) / pobj.wheel_radius
        beta = np.asarray(beta)
        slip, _, lateral, _ = self.lateral_friction(beta, qd, np.asarray(tau, float), jac, slip_jac, pobj)
        return WheelForces(self.normal_forces(beta, traction, pobj), traction, beta, speed, accel, slip, lateral)

    # -- linearization --------------------------------------------------------------------------------
    def linearize(self, params) -> Linearization:
        """A, B (and A2, B2, C2) at the upright pose, numbers from the symbolic Jacobians.

        With the lateral friction on (``lateral_friction_coefficient`` > 0), A's acceleration rows get the
        friction's damping -M^-1 C_f in the rate columns, C_f = sum_i (mu_c N_i / v_reg) J_c,i^T J_c,i with the
        press N_i of the untilted robot at rest (no traction): the exact Jacobian of the regularized law at
        v_c = 0 (it adds nothing in the angle columns nor in B, since the friction force is zero there).

        Parameters
        ----------
        params : ModelParameters or sequence of float
            Scalar model parameters [SI].

        Returns
        -------
        Linearization
            The linear model of eqs 19-20.

        Raises
        ------
        ValueError
            When a parameter is an array (use :meth:`linearize_batch`).

        References
        ----------
        Kazeminasab et al., eqs 19-20.
        """
        out = np.asarray(np.broadcast_arrays(*[np.asarray(v, float) for v in self._m.linear_batch(_values(params))]))
        if out.ndim != 1:
            raise ValueError("linearize takes scalar parameters; use linearize_batch for arrays")
        return self._linearization(out, _parameters(params))

    def _linearization(self, out, p: ModelParameters) -> Linearization:
        a = out[:36].reshape(6, 6)
        b = out[36:60].reshape(6, 4)
        k = out[60:69].reshape(3, 3)
        m = out[69:78].reshape(3, 3)
        c = out[78:87].reshape(3, 3)
        beta0 = float(out[90])
        slip_jac = out[92:101].reshape(3, 3)
        normal = np.asarray(self.normal_forces(np.full(3, beta0), np.zeros(3), p), float)
        damping = (friction_damping_matrix(slip_jac, normal, p.lateral_friction_coefficient,
                                           p.lateral_friction_velocity)
                   if p.lateral_friction_coefficient != 0.0 else np.zeros((3, 3)))
        a_full = a.copy()
        a_full[1::2, 1::2] -= np.linalg.solve(m, damping)
        return Linearization(a_full, b, a_full[2:, 2:].copy(), b[2:, :3].copy(), C2.copy(), k, m, c + damping,
                             out[87:90].copy(), beta0, float(out[91]), slip_jac.copy(), normal, damping, a.copy())

    def linearize_batch(self, params) -> list[Linearization]:
        """Linearizations for parameters holding arrays (e.g. a pipe-radius sweep).

        Parameters
        ----------
        params : ModelParameters or sequence of float
            Model parameters [SI]; any of them may be a 1-D array.

        Returns
        -------
        list of Linearization
            One linearization per element of the broadcast parameters.
        """
        pobj = _parameters(params)
        raw = self._m.linear_batch(pobj.values())
        arrays = np.broadcast_arrays(*[np.asarray(v, float) for v in raw])
        stacked = np.stack([np.atleast_1d(v) for v in arrays], axis=-1)
        fields = np.broadcast_arrays(*[np.atleast_1d(np.asarray(v, float)) for v in pobj.values()])
        rows = []
        for j, row in enumerate(stacked):
            values = [float(f[j]) for f in fields]
            rows.append(self._linearization(row, ModelParameters(*values, weight_share=pobj.weight_share)))
        return rows

    def A2(self, params) -> np.ndarray:
        """A2 = df2/dx2 at x2 = 0 (eq 19), 4x4.

        Parameters
        ----------
        params : ModelParameters or sequence of float
            Model parameters [SI], as :class:`ModelParameters` or its :meth:`~ModelParameters.values` tuple.

        Returns
        -------
        numpy.ndarray
            A2 (4, 4) on (phi, phidot, psi, psidot) [SI: 1/s, 1/s^2].

        References
        ----------
        Kazeminasab et al., eq 19.
        """
        return self.linearize(params).A2

    def B2(self, params) -> np.ndarray:
        """B2 = df2/du at u = 0 (eq 19), 4x3.

        Parameters
        ----------
        params : ModelParameters or sequence of float
            Model parameters [SI], as :class:`ModelParameters` or its :meth:`~ModelParameters.values` tuple.

        Returns
        -------
        numpy.ndarray
            B2 (4, 3) [rad/(s^2*N*m) in the acceleration rows].

        References
        ----------
        Kazeminasab et al., eq 19.
        """
        return self.linearize(params).B2


_LOADED: dict[tuple[str, str], DynamicModel] = {}
_LOCK = threading.Lock()


def load_model(*, root: Path | None = None, rebuild: bool = False) -> DynamicModel:
    """The model for the current sources: in-process memo, then the disk cache, else derive and cache.

    Parameters
    ----------
    root : pathlib.Path or None, optional
        Cache folder of the generated code; default under the step cache root.
    rebuild : bool, optional
        Derive again even when a memo or a cache entry exists.

    Returns
    -------
    DynamicModel
        The numeric model (``source`` is ``"cache"`` or ``"derived"``).
    """
    key = model_cache.model_key()
    memo_key = (key, str(root or model_cache.entry_path(key).parent))
    with _LOCK:
        if not rebuild and memo_key in _LOADED:
            return _LOADED[memo_key]
        module = None
        source = "cache"
        if not rebuild:
            try:
                module = model_cache.load_entry(key, _REQUIRED, root)
            except model_cache.CacheMiss:
                module = None
        if module is None:
            from inpipe_design.dynamics.codegen import generate_source
            from inpipe_design.dynamics.derivation import derive

            text = generate_source(derive(), key)
            source = "derived"
            stored = model_cache.store_entry(text, key, root)
            try:
                module = model_cache.load_entry(key, _REQUIRED, root) if stored else None
            except model_cache.CacheMiss:
                module = None
            if module is None:  # cache not writable: run the code from memory
                import types

                module = types.ModuleType(f"inpipe_dynamics_generated_{key}")
                exec(compile(text, f"<inpipe dynamics {key}>", "exec"), module.__dict__)  # noqa: S102
        model = DynamicModel(module, source, root)
        _LOADED[memo_key] = model
        return model


def check_parameters(params: ModelParameters) -> None:
    """Refuse parameters that make the model singular, naming the config key (exit code 2).

    Parameters
    ----------
    params : ModelParameters
        The model parameters [SI].

    Raises
    ------
    InfeasibleDesignError
        When a mass, inertia, wheel radius, arm length or stiffness is not positive, the wheel inertia or damping
        is negative, or the arm cannot reach the wall.
    """
    checks = [
        ("robot.inertia.body_transverse", params.body_transverse_inertia, "the tilt equations have no inertia"),
        ("robot.mass", params.mass, "the axial equation has no inertia"),
        ("robot.wheel_radius", params.wheel_radius, "theta = x / R_w is undefined"),
        ("robot.arm.length", params.arm_length, "the arm has no length"),
        ("spring.stiffness", params.stiffness, "the springs do not press the wheels"),
    ]
    for key, value, why in checks:
        if not (math.isfinite(value) and value > 0.0):
            raise InfeasibleDesignError(f"{value!r} makes the dynamic model singular: {why}; it must be > 0", key=key)
    if params.wheel_inertia_effective < 0.0 or params.wheel_damping < 0.0:
        raise InfeasibleDesignError("wheel inertia and damping must be >= 0", key="dynamics.wheel_damping")
    try:
        arm_angle(params.pipe_radius, params.hinge_radius, params.arm_length, params.wheel_radius)
    except InfeasibleDesignError:
        raise InfeasibleDesignError(
            f"the arm cannot reach the wall of the pipe of radius {params.pipe_radius:.6g} m: it needs "
            f"r_O + R_w < H < r_O + l + R_w = {params.hinge_radius + params.arm_length + params.wheel_radius:.6g} m",
            key="pipe.radius") from None
