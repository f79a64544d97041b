"""The spring characterization of N design points at once (the batched ``characterize_spring``).

Every quantity is computed by the same broadcasting functions as the scalar path, on arrays of shape
``(N, radii)``: a parameter the points share (the arm, the radius range, often the mass) stays a ``(1, 1)``
array, so the arm geometry over the radius grid (asin, the spring length and moment arm) is computed once
for the whole batch and only the per-point arithmetic runs N times. The radius searches (the maximum of
G(H), the minimum rolling margin, the largest coupled traction) run on the same grids as the scalar path
and are refined by :func:`~inpipe_design.calc.search.minimize_bounded`, Brent's bounded method step for step
as scipy runs it for the scalar path, so each point gets the scalar path's numbers (tests/batch_steps_test.py
compares them to 1e-9 relative).

A point the batch cannot characterize (radius range outside the arm's reach, anchors without moment arm, no
traction asked, a slack spring, a traction-press fixed point that does not converge) gets ``None``: the caller
runs the scalar :func:`~inpipe_design.calc.spring.characterize_spring` on it, which raises the scalar path's
error with its message and key.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from inpipe_design.calc.constants import STANDARD_GRAVITY
from inpipe_design.calc.geometry import ArmGeometry, spring_length
from inpipe_design.calc.search import minimize_bounded
from inpipe_design.calc.spring import (
    SpringCharacterization,
    SpringCurve,
    TractionCoupling,
    _at,
    _coupled_traction_of,
    _extension,
    _steps,
    normal_force_required,
    rolling_margin,
    spring_force_required,
    top_wheel_normal_force_available,
    top_wheel_normal_force_required,
)

__all__ = ["characterize_springs"]

_ARM_FIELDS = ("hinge_radius", "arm_length", "wheel_radius", "anchor_arm", "anchor_body", "anchor_arm_offset",
               "anchor_body_offset")


def _column(values) -> np.ndarray:
    """Per-point values as a ``(N, 1)`` column, or ``(1, 1)`` when every point has the same value (shared)."""
    array = np.asarray(values, dtype=float).reshape(-1)
    if array.size and np.all(array == array[0]):
        return array[:1].reshape(1, 1)
    return array.reshape(-1, 1)


def _take(column: np.ndarray, rows: np.ndarray) -> np.ndarray:
    return column if column.shape[0] == 1 else column[rows]


def _take_arm(arm: ArmGeometry, rows: np.ndarray) -> ArmGeometry:
    fields = {name: _take(getattr(arm, name), rows) for name in (*_ARM_FIELDS, "free_length")}
    return dataclasses.replace(arm, **fields)


def _linspace(start: np.ndarray, stop: np.ndarray, num: int) -> np.ndarray:
    """``np.linspace`` of each row's bounds, shape ``(rows, num)`` (the scalar path's grid, row by row)."""
    return np.linspace(start[:, 0], stop[:, 0], num, axis=-1)


def _stiffness_at(radii, n_req, traction, arm: ArmGeometry):
    """G(H) and the extension s - s0 (stiffness_required_at without its slack check, which the caller does)."""
    extension = _extension(radii, arm)
    return spring_force_required(radii, n_req, traction, arm) / extension, extension


def _stiffness_required(rows: int, radius_min, radius_max, n_req_of, traction_of, arm: ArmGeometry,
                        grid_points: int = 2001, rtol: float = 1e-5):
    """The batched :func:`~inpipe_design.calc.spring.stiffness_required`: (K_required, H_worst, slack) per row.

    ``n_req_of`` is the top wheel's required press, or a function of the traction f_s giving it (so the
    coupled traction is evaluated once per radius; its values are those of the scalar path's two calls).
    """
    def terms(h):
        traction = _at(traction_of, h)
        return (n_req_of(traction) if callable(n_req_of) else n_req_of), traction

    radii = _linspace(radius_min, radius_max, grid_points)
    values, extension = _stiffness_at(radii, *terms(radii), arm)
    values = np.broadcast_to(values, (rows, grid_points))
    slack = np.any(np.broadcast_to(extension, (rows, grid_points)) <= 0.0, axis=1)
    grid = np.broadcast_to(radii, (rows, grid_points))
    index = np.arange(rows)
    best = np.argmax(values, axis=1)
    lo = grid[index, np.maximum(best - 1, 0)]
    hi = grid[index, np.minimum(best + 1, grid_points - 1)]
    best_radius, best_value = grid[index, best].copy(), values[index, best].copy()

    def negative(h):
        h = h[:, None]
        value, ext = _stiffness_at(h, *terms(h), arm)
        slack[:] |= np.broadcast_to(ext, (rows, 1))[:, 0] <= 0.0
        return -np.broadcast_to(value, (rows, 1))[:, 0]

    xatol = np.broadcast_to(rtol * (radius_max - radius_min), (rows, 1))[:, 0]
    res = minimize_bounded(negative, lo, hi, xatol)
    better = (hi > lo) & res.success & (-res.fun > best_value)
    return np.where(better, -res.fun, best_value), np.where(better, res.x, best_radius), slack


def characterize_springs(*, arms: Sequence[ArmGeometry], friction_coefficient, mass, inclination, radius_min,
                         radius_max, traction_per_wheel=None, stiffness=None, load_force=None, number_of_wheels=3,
                         rolling_resistance_coefficient=0.0, curve_points: int = 201, tolerance: float = 1e-9,
                         max_iterations: int = 60) -> list[SpringCharacterization | None]:
    """Characterize the springs of N design points (the batched :func:`~inpipe_design.calc.spring.characterize_spring`).

    Every array argument has one entry per point (or is a scalar shared by all). A NaN in ``load_force``
    means that point uses its fixed ``traction_per_wheel``; a NaN in ``stiffness`` means K_required is used.

    Parameters
    ----------
    arms : sequence of ArmGeometry
        The arm of each point (scalar fields).
    friction_coefficient : float or array_like
        Static friction coefficient mu_s of each point [-].
    mass : float or array_like
        Robot mass m [kg].
    inclination : float or array_like
        Pipe inclination eps [rad].
    radius_min, radius_max : float or array_like
        Pipe radius range of each point [m].
    traction_per_wheel : float or array_like or None, optional
        Fixed traction f_s [N] of the points without coupling.
    stiffness : float or array_like or None, optional
        Chosen spring rate K [N/m]; NaN or None uses K_required.
    load_force : float or array_like or None, optional
        Signed drag plus slope force L [N] of the coupled points; NaN or None: fixed traction.
    number_of_wheels : int or array_like, optional
        Driven wheels n [-].
    rolling_resistance_coefficient : float or array_like, optional
        c_rr [-] of the coupling.
    curve_points : int, optional
        Radii of the reported G(H) curve.
    tolerance : float, optional
        Relative change of K that ends the fixed point [-].
    max_iterations : int, optional
        Iteration cap of the fixed point.

    Returns
    -------
    list of SpringCharacterization or None
        One entry per point, equal to the scalar path's result; None where the scalar path raises (module
        docstring): run :func:`~inpipe_design.calc.spring.characterize_spring` on that point for its error.

    References
    ----------
    Kazeminasab et al., section III.A, eqs 6-17 and Fig. 9; docs/spring.md.
    """
    count = len(arms)

    def per_point(value, default=np.nan):
        value = default if value is None else value
        return np.broadcast_to(np.asarray(value, dtype=float), (count,)).copy()

    params = {"mu": per_point(friction_coefficient), "mass": per_point(mass), "eps": per_point(inclination),
              "rmin": per_point(radius_min), "rmax": per_point(radius_max), "traction": per_point(traction_per_wheel),
              "stiffness": per_point(stiffness), "load": per_point(load_force), "n": per_point(number_of_wheels),
              "crr": per_point(rolling_resistance_coefficient)}
    results: list[SpringCharacterization | None] = [None] * count
    coupled = ~np.isnan(params["load"])
    given = ~np.isnan(params["stiffness"])
    for mode_coupled in (False, True):
        for mode_given in (False, True):
            rows = np.flatnonzero((coupled == mode_coupled) & (given == mode_given))
            if rows.size:
                group = _group(rows, params, [arms[i] for i in rows], mode_coupled, mode_given, curve_points,
                               tolerance, max_iterations)
                for i, result in zip(rows, group, strict=True):
                    results[i] = result
    return results


def _feasible(count: int, p: dict, arm: ArmGeometry, coupled: bool) -> np.ndarray:
    """Points the scalar path would not refuse up front (reach, moment arm, traction asked), shape ``(N,)``."""
    ok = np.ones(count, dtype=bool)
    for radius in (p["rmin"], p["rmax"]):
        ratio = (radius - arm.hinge_radius - arm.wheel_radius) / arm.arm_length
        ok &= np.broadcast_to((ratio > 0.0) & (ratio < 1.0), (ok.size, 1))[:, 0]
    if not ok.any():
        return ok
    safe = {k: np.where(ok[:, None], v, v[np.argmax(ok)]) if v.shape[0] > 1 else v for k, v in p.items()}
    safe_arm = dataclasses.replace(arm, **{
        k: (np.where(ok[:, None], getattr(arm, k), getattr(arm, k)[np.argmax(ok)]) if getattr(arm, k).shape[0] > 1
            else getattr(arm, k)) for k in (*_ARM_FIELDS, "free_length")})
    radii = _linspace(safe["rmin"], safe["rmax"], 201)
    d = safe_arm.moment_arm(safe_arm.beta(radii))
    ok &= ~np.any(np.broadcast_to(d <= 0.0, (ok.size, 201)), axis=1)
    if coupled:
        guess = np.abs(p["load"]) / p["n"]
        ok &= np.broadcast_to(guess + p["crr"] > 0.0, (ok.size, 1))[:, 0]
    else:
        ok &= np.broadcast_to(p["traction"] > 0.0, (ok.size, 1))[:, 0]
    return ok


def _free_lengths(arms: list[ArmGeometry]) -> np.ndarray:
    """Each arm's ``spring_free_length`` [m], vectorized: the given s0, else default_free_length's own branch
    (sqrt(a^2 + t^2) without offsets, s(90 deg) with them), point by point."""
    a, t, e_a, e_b = (np.array([getattr(arm, k) for arm in arms], dtype=float) for k in (
        "anchor_arm", "anchor_body", "anchor_arm_offset", "anchor_body_offset"))
    given = np.array([np.nan if arm.free_length is None else arm.free_length for arm in arms], dtype=float)
    plain = (e_a == 0.0) & (e_b == 0.0)
    default = np.where(plain, np.hypot(a, t), spring_length(np.pi / 2.0, a, t, e_a, e_b))
    return np.where(np.isnan(given), default, given)


def _group(rows: np.ndarray, params: dict, arms: list[ArmGeometry], coupled: bool, given: bool, curve_points: int,
           tolerance: float, max_iterations: int) -> list[SpringCharacterization | None]:
    """One homogeneous group (coupled or not, K given or not) of points."""
    p = {k: _column(v[rows]) for k, v in params.items()}
    free_lengths = _free_lengths(arms)
    arm = ArmGeometry(**{k: _column([getattr(a, k) for a in arms]) for k in _ARM_FIELDS},
                      free_length=_column(free_lengths))
    out: list[SpringCharacterization | None] = [None] * rows.size
    ok = _feasible(rows.size, p, arm, coupled)
    keep = np.flatnonzero(ok)
    if keep.size == 0:
        return out
    p = {k: _take(v, keep) for k, v in p.items()}
    arm = _take_arm(arm, keep)
    n_points = keep.size
    g = STANDARD_GRAVITY
    mu, mass, eps, rmin, rmax = p["mu"], p["mass"], p["eps"], p["rmin"], p["rmax"]
    bad = np.zeros(n_points, dtype=bool)
    iterations: list[list[dict]] = [[] for _ in range(n_points)]

    if not coupled:
        traction = p["traction"]
        n_req_of = top_wheel_normal_force_required(normal_force_required(traction, mu), mass, eps, g)
        k_req, h_worst, slack = _stiffness_required(n_points, rmin, rmax, n_req_of, traction, arm)
        bad |= slack
        k = np.broadcast_to(p["stiffness"], (n_points, 1))[:, 0].copy() if given else k_req.copy()
        traction_of = traction
    else:
        load, n_wheels, crr = p["load"], p["n"], p["crr"]
        if given:
            k = np.broadcast_to(p["stiffness"], (n_points, 1))[:, 0].copy()
        else:
            guess = np.abs(load) / n_wheels
            n0 = top_wheel_normal_force_required(guess / mu, mass, eps, g)
            k, _, slack = _stiffness_required(n_points, rmin, rmax, n0, guess, arm)
            bad |= slack
        k_req = np.zeros(n_points)
        h_worst = np.zeros(n_points)
        active = ~bad
        converged = np.full(n_points, given)
        for _ in range(max_iterations):
            sub = np.flatnonzero(active)
            if sub.size == 0:
                break
            ps = {key: _take(v, sub) for key, v in p.items()}
            arm_s = _take_arm(arm, sub)
            k_s = k[sub]
            traction_s = _coupled_traction_of(ps["load"], ps["n"], ps["crr"], k_s[:, None], arm_s)

            def n_req_s(traction, ps=ps):
                return top_wheel_normal_force_required(traction / ps["mu"], ps["mass"], ps["eps"], g)

            k_req_s, h_worst_s, slack = _stiffness_required(sub.size, ps["rmin"], ps["rmax"], n_req_s, traction_s,
                                                            arm_s)
            sizing = np.max(np.broadcast_to(traction_s(_linspace(ps["rmin"], ps["rmax"], curve_points)),
                                            (sub.size, curve_points)), axis=1)
            for j, i in enumerate(sub):
                iterations[i].append({"iteration": len(iterations[i]) + 1, "stiffness_N_per_m": float(k_s[j]),
                                      "stiffness_required_N_per_m": float(k_req_s[j]),
                                      "sizing_traction_N": float(sizing[j])})
            k_req[sub], h_worst[sub] = k_req_s, h_worst_s
            bad[sub] |= slack
            if given:
                break
            change = np.abs(k_req_s - k_s) / k_s
            k[sub] = k_req_s
            done = change < tolerance
            converged[sub[done]] = True
            active[sub[done | slack]] = False
        bad |= ~converged
        traction_of = _coupled_traction_of(load, n_wheels, crr, k[:, None], arm)

    k_col = k[:, None]
    # The reported curve: the curve grid plus the worst-case radius (np.unique per point, done below).
    radii = np.sort(np.concatenate([np.broadcast_to(_linspace(rmin, rmax, curve_points), (n_points, curve_points)),
                                    h_worst[:, None]], axis=1), axis=1)
    duplicate = np.diff(radii, axis=1) == 0.0
    beta = arm.beta(radii)
    s = arm.spring_length(beta)
    d = arm.moment_arm(beta)
    shape = radii.shape
    f_curve = np.broadcast_to(np.asarray(_at(traction_of, radii), dtype=float), shape)
    n_req_curve = top_wheel_normal_force_required(f_curve / mu, mass, eps, g)
    force_req = np.broadcast_to(spring_force_required(radii, n_req_curve, f_curve, arm), shape)
    g_curve, extension = _stiffness_at(radii, n_req_curve, f_curve, arm)
    g_curve = np.broadcast_to(g_curve, shape)
    bad |= np.any(np.broadcast_to(extension, shape) <= 0.0, axis=1)
    margin_curve = np.broadcast_to(rolling_margin(radii, k_col, f_curve, mu, mass, eps, arm), shape)
    press_curve = np.broadcast_to(top_wheel_normal_force_available(radii, k_col, f_curve, 0.0, 0.0, arm), shape)
    s = np.broadcast_to(s, shape)
    d = np.broadcast_to(d, shape)
    beta = np.broadcast_to(beta, shape)
    s0 = np.broadcast_to(arm.free_length, (n_points, 1))
    index = np.arange(n_points)

    def column_at(h):
        return h[:, None]

    res = minimize_bounded(
        lambda h: np.broadcast_to(rolling_margin(column_at(h), k_col, _at(traction_of, column_at(h)), mu, mass, eps,
                                                 arm), (n_points, 1))[:, 0],
        np.broadcast_to(rmin[:, 0], (n_points,)),
        np.broadcast_to(rmax[:, 0], (n_points,)), np.broadcast_to(1e-6 * (rmax - rmin), (n_points, 1))[:, 0])
    i_min = np.argmin(margin_curve, axis=1)
    min_margin, h_min_margin = margin_curve[index, i_min], radii[index, i_min]
    lower = res.success & (res.fun < min_margin)
    min_margin, h_min_margin = np.where(lower, res.fun, min_margin), np.where(lower, res.x, h_min_margin)

    spring_force_chosen = k_col * (s - s0)
    i_peak = np.argmax(spring_force_chosen, axis=1)
    f_w = np.broadcast_to(_at(traction_of, h_worst[:, None]), (n_points, 1))[:, 0]
    f_n = normal_force_required(f_w, mu[:, 0])
    n_req = top_wheel_normal_force_required(f_n, mass[:, 0], eps[:, 0], g)
    i_sizing = np.argmax(f_curve, axis=1)
    h_sizing, f_sizing = radii[index, i_sizing], f_curve[index, i_sizing]
    press_sizing = None
    if coupled:
        last = shape[1] - 1
        lo = radii[index, np.maximum(i_sizing - 1, 0)]
        hi_index = np.minimum(i_sizing + 1, last)
        # np.unique drops a repeated radius: the upper neighbour is the next distinct one.
        hi_index = np.where(radii[index, hi_index] == h_sizing, np.minimum(hi_index + 1, last), hi_index)
        hi = radii[index, hi_index]
        res = minimize_bounded(lambda h: -np.broadcast_to(traction_of(column_at(h)), (n_points, 1))[:, 0], lo, hi,
                               np.broadcast_to(1e-9 * (rmax - rmin), (n_points, 1))[:, 0])
        higher = (hi > lo) & res.success & (-res.fun > f_sizing)
        h_sizing, f_sizing = np.where(higher, res.x, h_sizing), np.where(higher, -res.fun, f_sizing)
        press_sizing = np.broadcast_to(top_wheel_normal_force_available(column_at(h_sizing), k_col,
                                                                        column_at(f_sizing), 0.0, 0.0, arm),
                                       (n_points, 1))[:, 0]
    f_margin = np.broadcast_to(_at(traction_of, column_at(h_min_margin)), (n_points, 1))[:, 0]

    for j, i in enumerate(keep):
        if bad[j]:
            continue
        point_arm = arms[i]
        columns = slice(None)
        if duplicate[j].any():
            columns = np.delete(np.arange(shape[1]), int(np.argmax(duplicate[j])) + 1)
        curve = SpringCurve(radii[j, columns].copy(), beta[j, columns].copy(), s[j, columns].copy(),
                            (s[j, columns] - s0[j, 0]).copy(), d[j, columns].copy(), force_req[j, columns].copy(),
                            g_curve[j, columns].copy(), margin_curve[j, columns].copy(), f_curve[j, columns].copy(),
                            press_curve[j, columns].copy())
        pj = {key: float(v[j, 0] if v.shape[0] > 1 else v[0, 0]) for key, v in p.items()}
        coupling = None
        if coupled:
            coupling = TractionCoupling(pj["load"], pj["crr"], int(pj["n"]), iterations[j], True,
                                        float(h_sizing[j]), float(f_sizing[j]), pj["crr"] * float(press_sizing[j]),
                                        float(press_sizing[j]))
        h_w = float(h_worst[j])
        steps = _steps(point_arm, h_w, float(f_w[j]), float(f_n[j]), float(n_req[j]), pj["mu"], pj["mass"],
                       pj["eps"], float(k[j]), float(k_req[j]), pj["rmin"], pj["rmax"], float(h_min_margin[j]),
                       float(min_margin[j]), coupling, float(f_margin[j]))
        out[int(keep[j])] = SpringCharacterization(
            traction_per_wheel_N=float(f_sizing[j]),
            normal_force_required_N=float(f_n[j]),
            top_wheel_normal_force_required_N=float(n_req[j]),
            stiffness_required_N_per_m=float(k_req[j]),
            worst_case_pipe_radius_m=h_w,
            stiffness_chosen_N_per_m=float(k[j]),
            stiffness_chosen_is_required=not given,
            free_length_m=float(free_lengths[i]),
            peak_spring_force_N=float(spring_force_chosen[j, i_peak[j]]),
            peak_spring_force_pipe_radius_m=float(radii[j, i_peak[j]]),
            min_rolling_margin=float(min_margin[j]),
            min_rolling_margin_pipe_radius_m=float(h_min_margin[j]),
            curve=curve,
            arm=point_arm,
            steps=steps,
            coupling=coupling,
        )
    return out

