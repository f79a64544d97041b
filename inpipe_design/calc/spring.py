"""Spring stiffness characterization of one arm (paper section III.A, eqs 6-17, Fig. 9).

Consistent statics of one arm in its meridian plane (docs/spring.md maps every symbol to the paper):

* eqs 6, 17: rolling needs traction f_s <= mu_s F_N, so F_N = f_s / mu_s;
* top wheel (worst case, all the weight on it): N_req = F_N + m g cos(eps);
* moment balance about the hinge O (replaces eqs 7, 13), traction in its worst direction:
  F_spring d = N_req l cos(beta) + f_s (H - r_O);
* eq 15: G(H) = F_spring_required / (s - s0); eq 16: K_required = max over H of G(H).

Pure functions on SI floats; they broadcast over numpy arrays and do no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from inpipe_design.calc.constants import STANDARD_GRAVITY
from inpipe_design.calc.geometry import (
    ArmGeometry,
    wall_normal_force,
)
from inpipe_design.calc.steps import CalcStep
from inpipe_design.calc.traction import coupled_traction
from inpipe_design.errors import InfeasibleDesignError

__all__ = [
    "ArmGeometry",
    "normal_force_required",
    "top_wheel_normal_force_required",
    "spring_force_required",
    "stiffness_required_at",
    "stiffness_required",
    "top_wheel_normal_force_available",
    "rolling_margin",
    "SpringCurve",
    "SpringCharacterization",
    "characterize_spring",
    "check_moment_arm",
    "wheel_press_terms",
    "TractionCoupling",
]


def normal_force_required(traction_per_wheel, friction_coefficient):
    """Normal force F_N [N] that lets a wheel give traction f_s [N] without slip: f_s / mu_s (eqs 6, 17).

    Parameters
    ----------
    traction_per_wheel : float or array_like
        Traction f_s one wheel must give [N].
    friction_coefficient : float
        Static friction coefficient mu_s between wheel and pipe [-] (paper: 0.8).

    Returns
    -------
    float or numpy.ndarray
        Normal force F_N [N] (paper: 6 N / 0.8 = 7.5 N).

    References
    ----------
    Kazeminasab et al., eq 6 (F_T(max) <= f_s(max)) and eq 17 (f_s(max) = mu_s F_N).
    """
    return traction_per_wheel / friction_coefficient


def top_wheel_normal_force_required(normal_force, mass, inclination=0.0, gravity=STANDARD_GRAVITY):
    """Top wheel's required press force N_req = F_N + m g cos(eps) [N] (paper Fig. 8a: all weight on it).

    Parameters
    ----------
    normal_force : float or array_like
        Normal force F_N for rolling [N] (:func:`normal_force_required`).
    mass : float
        Robot mass m [kg].
    inclination : float or array_like, optional
        Pipe inclination eps [rad] (positive: climbing).
    gravity : float, optional
        Acceleration of gravity g [m/s^2].

    Returns
    -------
    float or numpy.ndarray
        Required press force N_req [N].

    References
    ----------
    Kazeminasab et al., Fig. 8a and eq 7 (the weight adds to the press; eq 7 writes mg - F_N and eq 13
    F_N - mg, a sign slip; docs/spring.md section 6).
    """
    return normal_force + mass * gravity * np.cos(inclination)


def spring_force_required(pipe_radius, top_wheel_normal_force, traction_per_wheel, arm: ArmGeometry):
    """Spring force [N] that balances the top arm about O (replaces paper eqs 7 and 13).

    F_spring = [N_req l cos(beta) + f_s (H - r_O)] / d, with d = a t sin(beta) / s.

    Parameters
    ----------
    pipe_radius : float or array_like
        Inner pipe radius H [m].
    top_wheel_normal_force : float
        Press force N_req the top wheel needs [N].
    traction_per_wheel : float
        Traction f_s of the wheel [N], taken in its worst direction.
    arm : ArmGeometry
        Arm dimensions (hinge radius, arm length, wheel radius, spring anchors, free length).

    Returns
    -------
    float or numpy.ndarray
        Required spring force F_spring [N], shaped like ``pipe_radius``.

    Raises
    ------
    InfeasibleDesignError
        For a radius outside the arm's reach.

    References
    ----------
    Kazeminasab et al., eqs 7 and 13 (replaced: the wheel force acts at l cos(beta), traction's lever is
    H - r_O, and the sign of mg differs between eqs 7 and 13; docs/spring.md section 6).
    """
    beta = arm.beta(pipe_radius)
    moment = top_wheel_normal_force * arm.arm_length * np.cos(beta) + traction_per_wheel * (
        np.asarray(pipe_radius) - arm.hinge_radius
    )
    return moment / arm.moment_arm(beta)


def _extension(pipe_radius, arm: ArmGeometry):
    beta = arm.beta(pipe_radius)
    return arm.spring_length(beta) - arm.spring_free_length


def stiffness_required_at(pipe_radius, top_wheel_normal_force, traction_per_wheel, arm: ArmGeometry):
    """G(H) = F_spring_required / (s - s0) [N/m] (paper eq 15). Raises if the spring is slack (s <= s0).

    Parameters
    ----------
    pipe_radius : float or array_like
        Inner pipe radius H [m].
    top_wheel_normal_force : float
        Press force N_req the top wheel needs [N].
    traction_per_wheel : float
        Traction f_s of the wheel [N].
    arm : ArmGeometry
        Arm dimensions (hinge radius, arm length, wheel radius, spring anchors, free length).

    Returns
    -------
    float or numpy.ndarray
        Stiffness G(H) the spring needs at that radius [N/m], shaped like ``pipe_radius``.

    Raises
    ------
    InfeasibleDesignError
        When the spring is slack (s <= s0) at some radius (key ``spring.free_length``), or for a radius
        outside the arm's reach.

    References
    ----------
    Kazeminasab et al., eq 15 (K = G(theta) with the extension U(theta); here G(H) with U = s - s0, eq 14's
    constant free length, docs/spring.md).
    """
    extension = _extension(pipe_radius, arm)
    if np.any(extension <= 0.0):
        radius = np.atleast_1d(np.asarray(pipe_radius, dtype=float))[np.atleast_1d(extension <= 0.0)][0]
        raise InfeasibleDesignError(
            f"the spring is slack at pipe radius {radius:.6g} m (length s <= free length "
            f"s0 = {arm.spring_free_length:.6g} m): no stiffness can press the wheel there; "
            f"shorten spring.free_length or change the anchors",
            key="spring.free_length",
        )
    return spring_force_required(pipe_radius, top_wheel_normal_force, traction_per_wheel, arm) / extension


def stiffness_required(radius_min, radius_max, top_wheel_normal_force, traction_per_wheel, arm: ArmGeometry,
                       grid_points: int = 2001, rtol: float = 1e-5):
    """K_required = max of G(H) over [radius_min, radius_max] and the radius where it occurs (eq 16).

    A grid brackets the maximum, then a bounded scalar optimization refines it to ``rtol`` in H;
    the result is within 0.1 % of the true maximum (tests compare a 10,000-point grid).

    Parameters
    ----------
    radius_min, radius_max : float
        Radius range [H_min, H_max] the robot must cover [m] (paper: 4.5 in to 11 in).
    top_wheel_normal_force : float or callable
        Press force N_req the top wheel needs [N], or a function of the radius H [m] giving it.
    traction_per_wheel : float or callable
        Traction f_s of the wheel [N], or a function of the radius H [m] giving it.
    arm : ArmGeometry
        Arm dimensions (hinge radius, arm length, wheel radius, spring anchors, free length).
    grid_points : int, optional
        Points of the bracketing grid.
    rtol : float, optional
        Tolerance of the refinement in H, relative to the range width [-].

    Returns
    -------
    stiffness : float
        K_required = max G(H) [N/m].
    radius : float
        Radius H where the maximum occurs [m].

    Raises
    ------
    InfeasibleDesignError
        When the spring is slack somewhere in the range, or the range leaves the arm's reach.

    References
    ----------
    Kazeminasab et al., eq 16 (K = max G(theta)) and Fig. 9.
    """
    radii = np.linspace(radius_min, radius_max, grid_points)
    values = stiffness_required_at(radii, _at(top_wheel_normal_force, radii), _at(traction_per_wheel, radii), arm)
    best = int(np.argmax(values))
    lo = radii[max(best - 1, 0)]
    hi = radii[min(best + 1, grid_points - 1)]
    best_radius, best_value = float(radii[best]), float(values[best])
    if hi > lo:
        res = _minimize_scalar()(
            lambda h: -float(stiffness_required_at(h, _at(top_wheel_normal_force, h), _at(traction_per_wheel, h),
                                                   arm)),
            bounds=(lo, hi), method="bounded", options={"xatol": rtol * (radius_max - radius_min)},
        )
        if res.success and -res.fun > best_value:
            best_radius, best_value = float(res.x), float(-res.fun)
    return best_value, best_radius


def _at(value, radius):
    """``value(radius)`` for a function of the radius, else the value itself."""
    return value(radius) if callable(value) else value


def wheel_press_terms(pipe_radius, stiffness, arm: ArmGeometry):
    """The wheel press of a spring rate K as N = A - B f_s [N]: A the press at zero traction, B = dN/df_s.

    A = K (s - s0) d / (l cos(beta)), B = (l sin(beta) + R_w) / (l cos(beta)) (the arm's moment balance,
    :func:`inpipe_design.calc.geometry.wall_normal_force`, which is linear in the traction).

    Parameters
    ----------
    pipe_radius : float or array_like
        Pipe radius H [m].
    stiffness : float
        Spring rate K [N/m].
    arm : ArmGeometry
        Arm dimensions.

    Returns
    -------
    press_at_zero_traction : float or numpy.ndarray
        A [N].
    press_drop_per_traction : float or numpy.ndarray
        B [-].

    References
    ----------
    Kazeminasab et al., eqs 7 and 13 (moment balance of the arm; docs/spring.md).
    """
    beta = arm.beta(pipe_radius)
    tension = stiffness * (arm.spring_length(beta) - arm.spring_free_length)
    kw = {"arm_length": arm.arm_length, "wheel_radius": arm.wheel_radius, "anchor_arm": arm.anchor_arm,
          "anchor_body": arm.anchor_body, "arm_offset": arm.anchor_arm_offset, "body_offset": arm.anchor_body_offset}
    press = wall_normal_force(beta, tension, 0.0, **kw)
    return press, press - wall_normal_force(beta, tension, 1.0, **kw)


def top_wheel_normal_force_available(pipe_radius, stiffness, traction_per_wheel, mass, inclination,
                                     arm: ArmGeometry, gravity=STANDARD_GRAVITY):
    """Top wheel's normal force left for traction [N] with spring rate K.

    N_available = [K (s - s0) d - f_s (H - r_O)] / (l cos(beta)) - m g cos(eps).

    Parameters
    ----------
    pipe_radius : float or array_like
        Inner pipe radius H [m].
    stiffness : float
        Spring rate K [N/m].
    traction_per_wheel : float
        Traction f_s of the wheel [N].
    mass : float
        Robot mass m [kg].
    inclination : float
        Pipe inclination eps [rad].
    arm : ArmGeometry
        Arm dimensions (hinge radius, arm length, wheel radius, spring anchors, free length).
    gravity : float, optional
        Acceleration of gravity g [m/s^2].

    Returns
    -------
    float or numpy.ndarray
        Normal force N_available [N], shaped like ``pipe_radius``.

    Raises
    ------
    InfeasibleDesignError
        For a radius outside the arm's reach.

    References
    ----------
    Kazeminasab et al., eq 7 with the chosen K (replaced moment balance, docs/spring.md section 2).
    """
    beta = arm.beta(pipe_radius)
    tension = stiffness * (arm.spring_length(beta) - arm.spring_free_length)
    press = wall_normal_force(beta, tension, traction_per_wheel, arm_length=arm.arm_length,
                              wheel_radius=arm.wheel_radius, anchor_arm=arm.anchor_arm, anchor_body=arm.anchor_body,
                              arm_offset=arm.anchor_arm_offset, body_offset=arm.anchor_body_offset)
    return press - mass * gravity * np.cos(inclination)


def rolling_margin(pipe_radius, stiffness, traction_per_wheel, friction_coefficient, mass, inclination,
                   arm: ArmGeometry):
    """mu_s N_available / f_s [-]: the friction the top wheel can give over what it must give (>= 1 rolls).

    Parameters
    ----------
    pipe_radius : float or array_like
        Inner pipe radius H [m].
    stiffness : float
        Spring rate K [N/m].
    traction_per_wheel : float
        Traction f_s of the wheel [N].
    friction_coefficient : float
        Static friction coefficient mu_s [-].
    mass : float
        Robot mass m [kg].
    inclination : float
        Pipe inclination eps [rad].
    arm : ArmGeometry
        Arm dimensions (hinge radius, arm length, wheel radius, spring anchors, free length).

    Returns
    -------
    float or numpy.ndarray
        Rolling margin [-], shaped like ``pipe_radius``.

    Raises
    ------
    InfeasibleDesignError
        For a radius outside the arm's reach.

    References
    ----------
    Kazeminasab et al., eq 6 (F_T(max) <= f_s(max)) with eq 17.
    """
    available = top_wheel_normal_force_available(
        pipe_radius, stiffness, traction_per_wheel, mass, inclination, arm
    )
    return friction_coefficient * available / traction_per_wheel



def _minimize_scalar():
    """``scipy.optimize.minimize_scalar``, imported on first use (scipy.optimize is about 0.4 s of start-up; the
    batched spring step searches with ``calc.search`` instead)."""
    from scipy.optimize import minimize_scalar

    return minimize_scalar

@dataclass
class SpringCurve:
    """G(H) and the arm state over the radius range, one entry per radius [SI].

    Parameters
    ----------
    pipe_radius_m : numpy.ndarray
        Pipe radii H [m].
    arm_angle_rad : numpy.ndarray
        Arm angles beta [rad].
    spring_length_m : numpy.ndarray
        Spring lengths s [m].
    extension_m : numpy.ndarray
        Spring extensions s - s0 [m].
    moment_arm_m : numpy.ndarray
        Moment arms d of the spring about O [m].
    spring_force_N : numpy.ndarray
        Required spring forces [N].
    stiffness_N_per_m : numpy.ndarray
        Required stiffness G(H) [N/m] (the Fig. 9 curve).
    rolling_margin : numpy.ndarray
        Rolling margin of the chosen spring [-].
    traction_N : numpy.ndarray, optional
        Traction f_s(H) each wheel must give [N] (constant without the rolling-resistance coupling).
    wheel_normal_force_N : numpy.ndarray, optional
        Press of each wheel with the chosen spring, traction in its unloading direction [N].
    """

    pipe_radius_m: np.ndarray
    arm_angle_rad: np.ndarray
    spring_length_m: np.ndarray
    extension_m: np.ndarray
    moment_arm_m: np.ndarray
    spring_force_N: np.ndarray
    stiffness_N_per_m: np.ndarray
    rolling_margin: np.ndarray
    traction_N: np.ndarray | None = None
    wheel_normal_force_N: np.ndarray | None = None


@dataclass
class TractionCoupling:
    """The traction-press fixed point of the spring step [SI] (docs/spring.md, rolling resistance).

    Parameters
    ----------
    load_force_N : float
        Signed drag plus slope force L the wheels work against [N].
    rolling_resistance_coefficient : float
        c_rr [-].
    number_of_wheels : int
        Driven wheels n.
    iterations : list of dict
        One row per iteration: ``stiffness_N_per_m`` used for the press, ``stiffness_required_N_per_m`` and
        ``sizing_traction_N`` it gives.
    converged : bool
        Whether the chosen stiffness stopped changing (always True for a given K).
    sizing_pipe_radius_m : float
        Radius of the largest traction: where the motor and battery are sized [m].
    sizing_traction_N : float
        Largest traction per wheel over the range [N].
    rolling_resistance_N : float
        Rolling resistance per wheel at the sizing radius, c_rr N [N].
    wheel_normal_force_N : float
        Press of each wheel of the chosen spring at the sizing radius [N].
    """

    load_force_N: float
    rolling_resistance_coefficient: float
    number_of_wheels: int
    iterations: list[dict]
    converged: bool
    sizing_pipe_radius_m: float
    sizing_traction_N: float
    rolling_resistance_N: float
    wheel_normal_force_N: float

    def to_dict(self) -> dict:
        """The coupling as JSON-able data (SI, unit-suffixed keys).

        Returns
        -------
        dict
            Every field.
        """
        return {"load_force_N": self.load_force_N,
                "rolling_resistance_coefficient": self.rolling_resistance_coefficient,
                "number_of_wheels": self.number_of_wheels, "iterations": list(self.iterations),
                "converged": self.converged, "sizing_pipe_radius_m": self.sizing_pipe_radius_m,
                "sizing_traction_N": self.sizing_traction_N, "rolling_resistance_N": self.rolling_resistance_N,
                "wheel_normal_force_N": self.wheel_normal_force_N}


@dataclass
class SpringCharacterization:
    """Everything ``inpipe spring`` reports, SI floats; ``steps`` is the calculation sheet.

    Parameters
    ----------
    traction_per_wheel_N : float
        Sizing traction f_s of a wheel [N]: the largest over the range with the rolling-resistance coupling.
    normal_force_required_N : float
        Press F_N = f_s / mu_s for rolling at the worst-case radius [N].
    top_wheel_normal_force_required_N : float
        Top wheel's required press N_req at the worst-case radius [N].
    stiffness_required_N_per_m : float
        K_required = max G(H) [N/m].
    worst_case_pipe_radius_m : float
        Radius of the maximum of G [m].
    stiffness_chosen_N_per_m : float
        Spring rate K in use [N/m].
    stiffness_chosen_is_required : bool
        True when K was not given and K_required is used.
    free_length_m : float
        Spring free length s0 [m].
    peak_spring_force_N : float
        Largest spring force of the chosen spring over the range [N].
    peak_spring_force_pipe_radius_m : float
        Radius of that peak [m].
    min_rolling_margin : float
        Smallest rolling margin over the range [-].
    min_rolling_margin_pipe_radius_m : float
        Radius of that minimum [m].
    curve : SpringCurve
        The G(H) curve and the arm state.
    arm : ArmGeometry
        The arm dimensions used.
    steps : list of CalcStep, optional
        The calculation sheet.
    coupling : TractionCoupling or None, optional
        The traction-press fixed point (None when the traction was given).
    """

    traction_per_wheel_N: float
    normal_force_required_N: float
    top_wheel_normal_force_required_N: float
    stiffness_required_N_per_m: float
    worst_case_pipe_radius_m: float
    stiffness_chosen_N_per_m: float
    stiffness_chosen_is_required: bool
    free_length_m: float
    peak_spring_force_N: float
    peak_spring_force_pipe_radius_m: float
    min_rolling_margin: float
    min_rolling_margin_pipe_radius_m: float
    curve: SpringCurve
    arm: ArmGeometry
    steps: list[CalcStep] = field(default_factory=list)
    coupling: TractionCoupling | None = None


def check_moment_arm(radius_min, radius_max, arm: ArmGeometry, points: int = 201) -> None:
    """Refuse anchors whose spring cannot press the wheel somewhere in the range (moment arm d <= 0).

    Parameters
    ----------
    radius_min, radius_max : float
        Pipe radius range [m].
    arm : ArmGeometry
        Arm dimensions with the anchor offsets.
    points : int, optional
        Radii checked.

    Raises
    ------
    InfeasibleDesignError
        When d <= 0 at some radius, naming the anchor keys.
    """
    radii = np.linspace(radius_min, radius_max, points)
    d = arm.moment_arm(arm.beta(radii))
    if np.any(d <= 0.0):
        bad = float(radii[np.argmax(d <= 0.0)])
        raise InfeasibleDesignError(
            f"the spring cannot press the wheel at pipe radius {bad:.6g} m: its moment arm about the hinge is "
            f"{float(np.min(d)) * 1e3:.3g} mm <= 0 (it would pull the arm off the wall); change "
            f"robot.arm.spring_anchor_body_offset / robot.arm.spring_anchor_arm_offset (or the anchors a, t)",
            key="robot.arm.spring_anchor_body_offset")


def _coupled_traction_of(load_force, number_of_wheels, c_rr, stiffness, arm: ArmGeometry):
    """f_s(H) [N] for a spring rate K: :func:`~inpipe_design.calc.traction.coupled_traction` at each radius."""
    def traction(radius):
        press, drop = wheel_press_terms(radius, stiffness, arm)
        return coupled_traction(load_force, number_of_wheels, c_rr, press, drop)

    return traction


def characterize_spring(*, traction_per_wheel: float | None = None, friction_coefficient: float, mass: float,
                        inclination: float, radius_min: float, radius_max: float, arm: ArmGeometry,
                        stiffness: float | None = None, curve_points: int = 201, load_force: float | None = None,
                        number_of_wheels: int = 3, rolling_resistance_coefficient: float = 0.0,
                        tolerance: float = 1e-9, max_iterations: int = 60) -> SpringCharacterization:
    """Run the whole spring characterization (eqs 6-17) on SI inputs.

    With ``load_force`` the traction comes from the wheels' real press (the rolling-resistance coupling): at each
    radius f_s(H) = (L / n + c_rr A(H, K)) / (1 + c_rr B(H)) with the press of the spring in use; with K unset the
    chosen K is K_required at the fixed point K = max_H G(H; f_s(H; K)), iterated from the traction with no
    rolling resistance. Without it, ``traction_per_wheel`` is used at every radius (the paper's 6 N).

    Parameters
    ----------
    traction_per_wheel : float or None, optional
        Traction f_s one wheel must give [N] (paper: 6 N); used when ``load_force`` is None.
    friction_coefficient : float
        Static friction coefficient mu_s [-] (paper: 0.8).
    mass : float
        Robot mass m [kg].
    inclination : float
        Pipe inclination eps [rad].
    radius_min, radius_max : float
        Pipe radius range [m] (paper: 4.5 in to 11 in).
    arm : ArmGeometry
        Arm dimensions.
    stiffness : float or None, optional
        Chosen spring rate K [N/m]; None uses K_required.
    curve_points : int, optional
        Number of radii of the reported G(H) curve.
    load_force : float or None, optional
        Signed drag plus slope force L [N] for the coupling (None: fixed ``traction_per_wheel``).
    number_of_wheels : int, optional
        Driven wheels n.
    rolling_resistance_coefficient : float, optional
        c_rr [-] of the coupling.
    tolerance : float, optional
        Relative change of K that ends the fixed point [-].
    max_iterations : int, optional
        Iteration cap of the fixed point.

    Returns
    -------
    SpringCharacterization
        Required and chosen stiffness, worst-case radius, peak spring force, rolling margin, the curve, the
        coupling and the calculation steps.

    Raises
    ------
    InfeasibleDesignError
        When no traction is asked (f_s <= 0), the radius range leaves the arm's reach, the spring is slack
        inside the range or the anchors give no moment arm.
    ValueError
        When neither ``traction_per_wheel`` nor ``load_force`` is given.

    References
    ----------
    Kazeminasab et al., section III.A, eqs 6-17 and Fig. 9; docs/spring.md.
    """
    g = STANDARD_GRAVITY
    # Check the whole range is reachable before anything else (names the radius and the reach).
    arm.beta(np.array([radius_min, radius_max]))
    check_moment_arm(radius_min, radius_max, arm)
    coupling_rows: list[dict] = []
    converged = True
    if load_force is None:
        if traction_per_wheel is None:
            raise ValueError("characterize_spring needs traction_per_wheel or load_force")
        traction = float(traction_per_wheel)
        _check_traction(traction)
        n_req_of = float(top_wheel_normal_force_required(normal_force_required(traction, friction_coefficient),
                                                         mass, inclination, g))
        k_req, h_worst = stiffness_required(radius_min, radius_max, n_req_of, traction, arm)
        k = float(stiffness) if stiffness is not None else k_req
        traction_of = traction
    else:
        # First guess: the press that gives just the load (no rolling resistance), then the fixed point in K.
        guess = abs(float(load_force)) / number_of_wheels
        _check_traction(guess + rolling_resistance_coefficient)
        k = float(stiffness) if stiffness is not None else None
        if k is None:
            n0 = float(top_wheel_normal_force_required(guess / friction_coefficient, mass, inclination, g))
            k, _ = stiffness_required(radius_min, radius_max, n0, guess, arm)
        converged = stiffness is not None
        for _ in range(max_iterations):
            traction_of = _coupled_traction_of(load_force, number_of_wheels, rolling_resistance_coefficient, k, arm)

            def n_req_of(h, traction_of=traction_of):
                return top_wheel_normal_force_required(traction_of(h) / friction_coefficient, mass, inclination, g)

            k_req, h_worst = stiffness_required(radius_min, radius_max, n_req_of, traction_of, arm)
            sizing = float(np.max(traction_of(np.linspace(radius_min, radius_max, curve_points))))
            coupling_rows.append({"iteration": len(coupling_rows) + 1, "stiffness_N_per_m": k,
                                  "stiffness_required_N_per_m": k_req, "sizing_traction_N": sizing})
            if stiffness is not None:
                break
            change = abs(k_req - k) / k
            k = k_req
            if change < tolerance:
                converged = True
                traction_of = _coupled_traction_of(load_force, number_of_wheels, rolling_resistance_coefficient, k,
                                                   arm)
                break
        if stiffness is None and not converged:
            raise InfeasibleDesignError(
                f"the traction-press fixed point did not converge in {max_iterations} iterations (K went "
                f"{coupling_rows[0]['stiffness_N_per_m']:.5g} -> {k:.5g} N/m): the rolling resistance of the press "
                f"grows faster than the press; lower drag.rolling_resistance_coefficient or give spring.stiffness",
                key="drag.rolling_resistance_coefficient")

    radii = np.linspace(radius_min, radius_max, curve_points)
    radii = np.unique(np.append(radii, h_worst))
    beta = arm.beta(radii)
    s = arm.spring_length(beta)
    d = arm.moment_arm(beta)
    f_curve = np.broadcast_to(np.asarray(_at(traction_of, radii), dtype=float), radii.shape)
    n_req_curve = top_wheel_normal_force_required(f_curve / friction_coefficient, mass, inclination, g)
    force_req = spring_force_required(radii, n_req_curve, f_curve, arm)
    g_curve = stiffness_required_at(radii, n_req_curve, f_curve, arm)
    margin_curve = rolling_margin(radii, k, f_curve, friction_coefficient, mass, inclination, arm)
    press_curve = top_wheel_normal_force_available(radii, k, f_curve, 0.0, 0.0, arm)  # no weight share: the press
    curve = SpringCurve(radii, beta, s, s - arm.spring_free_length, d, force_req, g_curve, margin_curve,
                        f_curve.copy(), press_curve)

    # Rolling margin minimized over the range: grid then refine (margin is smooth in H).
    res = _minimize_scalar()(
        lambda h: float(rolling_margin(h, k, _at(traction_of, h), friction_coefficient, mass, inclination, arm)),
        bounds=(radius_min, radius_max), method="bounded",
        options={"xatol": 1e-6 * (radius_max - radius_min)},
    )
    i_min = int(np.argmin(margin_curve))
    min_margin, h_min_margin = float(margin_curve[i_min]), float(radii[i_min])
    if res.success and res.fun < min_margin:
        min_margin, h_min_margin = float(res.fun), float(res.x)

    # Peak spring force of the chosen spring: K (s - s0) is largest where s is longest (smallest beta).
    spring_force_chosen = k * (s - arm.spring_free_length)
    i_peak = int(np.argmax(spring_force_chosen))

    f_w = float(_at(traction_of, h_worst))
    f_n = float(normal_force_required(f_w, friction_coefficient))
    n_req = float(top_wheel_normal_force_required(f_n, mass, inclination, g))
    i_sizing = int(np.argmax(f_curve))
    h_sizing, f_sizing = float(radii[i_sizing]), float(f_curve[i_sizing])
    coupling = None
    if load_force is not None:
        # The largest traction, refined between the grid neighbours of the grid maximum.
        lo, hi = float(radii[max(i_sizing - 1, 0)]), float(radii[min(i_sizing + 1, radii.size - 1)])
        if hi > lo:
            res = _minimize_scalar()(lambda h: -float(traction_of(h)), bounds=(lo, hi), method="bounded",
                                  options={"xatol": 1e-9 * (radius_max - radius_min)})
            if res.success and -res.fun > f_sizing:
                h_sizing, f_sizing = float(res.x), float(-res.fun)
        press_sizing = float(top_wheel_normal_force_available(h_sizing, k, f_sizing, 0.0, 0.0, arm))
        coupling = TractionCoupling(float(load_force), float(rolling_resistance_coefficient), int(number_of_wheels),
                                    coupling_rows, converged, h_sizing, f_sizing,
                                    rolling_resistance_coefficient * press_sizing, press_sizing)
    f_margin = float(_at(traction_of, h_min_margin))
    steps = _steps(arm, h_worst, f_w, f_n, n_req, friction_coefficient, mass, inclination, k, k_req, radius_min,
                   radius_max, h_min_margin, min_margin, coupling, f_margin)
    return SpringCharacterization(
        traction_per_wheel_N=f_sizing,
        normal_force_required_N=f_n,
        top_wheel_normal_force_required_N=n_req,
        stiffness_required_N_per_m=k_req,
        worst_case_pipe_radius_m=h_worst,
        stiffness_chosen_N_per_m=k,
        stiffness_chosen_is_required=stiffness is None,
        free_length_m=arm.spring_free_length,
        peak_spring_force_N=float(spring_force_chosen[i_peak]),
        peak_spring_force_pipe_radius_m=float(radii[i_peak]),
        min_rolling_margin=min_margin,
        min_rolling_margin_pipe_radius_m=h_min_margin,
        curve=curve,
        arm=arm,
        steps=steps,
        coupling=coupling,
    )


def _check_traction(traction: float) -> None:
    if not traction > 0.0:
        # eqs 6, 17 size the press for a traction; with none asked the rolling margin mu_s N / f_s is undefined.
        raise InfeasibleDesignError(
            f"the sizing condition asks no traction of the wheels (f_s = {traction:.4g} N): nothing to "
            f"size the spring for; give a flow condition with drag, a slope or rolling resistance",
            key="robot.traction_per_wheel")


def _steps(arm: ArmGeometry, h_worst, f_w, f_n, n_req, mu, mass, inclination, k, k_req, radius_min, radius_max,
           h_min_margin, min_margin, coupling, f_margin) -> list[CalcStep]:
    g = STANDARD_GRAVITY
    beta_w = float(arm.beta(h_worst))
    s_w = float(arm.spring_length(beta_w))
    d_w = float(arm.moment_arm(beta_w))
    f_spring = float(spring_force_required(h_worst, n_req, f_w, arm))
    s0 = arm.spring_free_length
    offsets = arm.anchor_arm_offset != 0.0 or arm.anchor_body_offset != 0.0
    anchors = {"a": (arm.anchor_arm, "m"), "t": (arm.anchor_body, "m")}
    if offsets:
        anchors.update({"e_A": (arm.anchor_arm_offset, "m"), "e_B": (arm.anchor_body_offset, "m")})
    steps = []
    if coupling is not None:
        row = coupling.iterations[-1]
        steps.append(CalcStep(
            "Traction with the rolling resistance of the real press",
            "f_s(H) = (L / n + c_rr A) / (1 + c_rr B), N = A - B f_s, A = K (s - s0) d / (l cos(beta)), "
            "B = (l sin(beta) + R_w) / (l cos(beta))",
            "paper section III.A (f_s = F_d / 3 with c_rr = 0); docs/spring.md",
            {"L": (coupling.load_force_N, "N"), "n": (coupling.number_of_wheels, "1"),
             "c_rr": (coupling.rolling_resistance_coefficient, "1"), "K": (row["stiffness_N_per_m"], "N/m"),
             "H": (coupling.sizing_pipe_radius_m, "m"), "N": (coupling.wheel_normal_force_N, "N")},
            ("f_s", coupling.sizing_traction_N, "N"),
            note=f"largest traction over the range, at H = {coupling.sizing_pipe_radius_m:.5g} m (motor and battery "
                 f"are sized there); rolling resistance {coupling.rolling_resistance_N:.4g} N per wheel; "
                 f"{len(coupling.iterations)} iteration(s) of the K fixed point"))
    steps += [
        CalcStep("Normal force for rolling", "F_N = f_s / mu_s", "paper eqs 6, 17",
                 {"f_s": (f_w, "N"), "mu_s": (mu, "1")}, ("F_N", f_n, "N"),
                 note=f"traction at the worst-case radius H = {h_worst:.5g} m"),
        CalcStep("Top wheel press force", "N_req = F_N + m g cos(eps)", "paper Fig. 8a, eq 7 (weight on top wheel)",
                 {"F_N": (f_n, "N"), "m": (mass, "kg"), "g": (g, "m/s^2"), "eps": (inclination, "rad")},
                 ("N_req", n_req, "N")),
        CalcStep("Arm angle at the worst-case radius", "beta = asin((H - r_O - R_w) / l)",
                 "replaces paper eq 11",
                 {"H": (h_worst, "m"), "r_O": (arm.hinge_radius, "m"), "R_w": (arm.wheel_radius, "m"),
                  "l": (arm.arm_length, "m")}, ("beta", beta_w, "rad")),
        CalcStep("Spring length",
                 "s = sqrt(a^2 + t^2 + e_A^2 + e_B^2 + 2 (a t - e_A e_B) cos(beta) - 2 (t e_A + a e_B) sin(beta))"
                 if offsets else "s = sqrt(a^2 + t^2 + 2 a t cos(beta))", "replaces paper eq 14",
                 {**anchors, "beta": (beta_w, "rad")}, ("s", s_w, "m")),
        CalcStep("Spring free length", ("s0 = s(90 deg)" if offsets else "s0 = sqrt(a^2 + t^2)")
                 if arm.free_length is None else "s0 (given)",
                 "paper eq 14 (no pretension with the arm radial)", anchors, ("s0", s0, "m")),
        CalcStep("Spring moment arm about O",
                 "d = [(a t - e_A e_B) sin(beta) + (t e_A + a e_B) cos(beta)] / s" if offsets
                 else "d = a t sin(beta) / s", "replaces paper eq 12",
                 {**anchors, "beta": (beta_w, "rad"), "s": (s_w, "m")}, ("d", d_w, "m")),
        CalcStep("Spring force required", "F_spring = [N_req l cos(beta) + f_s (H - r_O)] / d",
                 "replaces paper eqs 7, 13",
                 {"N_req": (n_req, "N"), "l": (arm.arm_length, "m"), "beta": (beta_w, "rad"),
                  "f_s": (f_w, "N"), "H": (h_worst, "m"), "r_O": (arm.hinge_radius, "m"),
                  "d": (d_w, "m")}, ("F_spring", f_spring, "N")),
        CalcStep("Stiffness required (maximum of G over the range)", "K_required = max_H F_spring / (s - s0)",
                 "paper eqs 15, 16",
                 {"F_spring": (f_spring, "N"), "s": (s_w, "m"), "s0": (s0, "m"),
                  "H_min": (radius_min, "m"), "H_max": (radius_max, "m")},
                 ("K_required", k_req, "N/m"), note=f"maximum at H = {h_worst:.5g} m"),
        CalcStep("Rolling margin of the chosen spring (minimum over the range)",
                 "margin = mu_s {[K (s - s0) d - f_s (H - r_O)] / (l cos(beta)) - m g cos(eps)} / f_s",
                 "paper eq 6 with the chosen K",
                 {"K": (k, "N/m"), "mu_s": (mu, "1"), "f_s": (f_margin, "N"),
                  "H": (h_min_margin, "m")}, ("margin", min_margin, "1")),
    ]
    return steps
