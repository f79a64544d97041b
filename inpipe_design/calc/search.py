"""Bounded scalar minimization of N independent functions at once (batched design points).

:func:`minimize_bounded` runs Brent's bounded method, step for step the algorithm of
``scipy.optimize.minimize_scalar(method="bounded")`` (scipy's ``_minimize_scalar_bounded``: golden section
with parabolic steps, the same tolerances and the same update rules), on N brackets in lockstep. Each point
keeps its own state and stops on its own test; a finished point is frozen while the others go on. With
function values equal to the scalar calls' values, it visits the same abscissae and returns the same
minimum as N scalar calls, which is what lets the batched design steps reproduce the scalar path
(tests/batch_steps_test.py).

Pure numpy, SI in and out, no I/O.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["BoundedMinimum", "minimize_bounded"]

_SQRT_EPS = float(np.sqrt(2.2e-16))
_GOLDEN_MEAN = 0.5 * (3.0 - float(np.sqrt(5.0)))


@dataclass(frozen=True)
class BoundedMinimum:
    """The minima of N bounded searches, one entry per point.

    Parameters
    ----------
    x : numpy.ndarray
        Abscissa of each minimum, in the unit of the bounds [SI].
    fun : numpy.ndarray
        Function value at ``x``, in the unit of the function [SI].
    success : numpy.ndarray of bool
        Per point: converged within the evaluation cap and no NaN met (scipy's ``success``).
    evaluations : numpy.ndarray of int
        Function evaluations each point used (scipy's ``nfev``).
    """

    x: np.ndarray
    fun: np.ndarray
    success: np.ndarray
    evaluations: np.ndarray


def minimize_bounded(func: Callable[[np.ndarray], np.ndarray], lower, upper, xatol,
                     max_evaluations: int = 500) -> BoundedMinimum:
    """Minimize N scalar functions, each on its own interval, by Brent's bounded method in lockstep.

    ``func`` takes the N abscissae (shape ``(N,)``) and returns the N function values; a point that has
    converged is evaluated again at its frozen abscissa (the value is ignored), so ``func`` must accept any
    abscissa inside the point's bracket.

    Parameters
    ----------
    func : callable
        ``func(x) -> f`` for arrays of shape ``(N,)``.
    lower, upper : array_like
        Bracket [lower, upper] of each point, ``lower <= upper`` [SI].
    xatol : array_like
        Absolute tolerance on the abscissa of each point (scipy's ``xatol``) [SI].
    max_evaluations : int, optional
        Evaluation cap per point (scipy's ``maxiter``, default 500).

    Returns
    -------
    BoundedMinimum
        Abscissa, value, success flag and evaluation count of each point.

    Raises
    ------
    ValueError
        When a lower bound exceeds its upper bound or a bound is not finite.

    References
    ----------
    Brent, Algorithms for Minimization without Derivatives (1973), ch. 5; scipy.optimize.fminbound.
    """
    a, b = np.broadcast_arrays(np.atleast_1d(np.asarray(lower, dtype=float)),
                               np.atleast_1d(np.asarray(upper, dtype=float)))
    a, b = a.copy(), b.copy()
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("minimize_bounded: the bounds must be finite")
    if np.any(a > b):
        raise ValueError("minimize_bounded: a lower bound exceeds its upper bound")
    xatol = np.broadcast_to(np.asarray(xatol, dtype=float), a.shape)

    fulc = a + _GOLDEN_MEAN * (b - a)
    nfc, xf = fulc.copy(), fulc.copy()
    rat = np.zeros_like(a)
    e = np.zeros_like(a)
    x = xf.copy()
    fx = np.asarray(func(x), dtype=float).reshape(a.shape).copy()
    num = np.ones(a.shape, dtype=int)
    fu = np.full_like(a, np.inf)
    ffulc, fnfc = fx.copy(), fx.copy()
    xm = 0.5 * (a + b)
    tol1 = _SQRT_EPS * np.abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    flag = np.zeros(a.shape, dtype=int)
    active = np.abs(xf - xm) > (tol2 - 0.5 * (b - a))

    with np.errstate(invalid="ignore", divide="ignore"):
        while np.any(active):
            golden = np.ones(a.shape, dtype=bool)
            parabola = np.abs(e) > tol1
            # Parabolic fit (computed everywhere, used where ``parabola``).
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            p = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            p = np.where(q > 0.0, -p, p)
            q = np.abs(q)
            r = e
            e_new = np.where(parabola, rat, e)
            accept = parabola & (np.abs(p) < np.abs(0.5 * q * r)) & (p > q * (a - xf)) & (p < q * (b - xf))
            rat_parabola = (p + 0.0) / q
            x_parabola = xf + rat_parabola
            near_end = ((x_parabola - a) < tol2) | ((b - x_parabola) < tol2)
            si_mid = np.sign(xm - xf) + ((xm - xf) == 0)
            rat_parabola = np.where(near_end, tol1 * si_mid, rat_parabola)
            rat_new = np.where(accept, rat_parabola, rat)
            golden = ~accept
            # Golden-section step.
            e_golden = np.where(xf >= xm, a - xf, b - xf)
            e_new = np.where(golden, e_golden, e_new)
            rat_new = np.where(golden, _GOLDEN_MEAN * e_golden, rat_new)
            e = np.where(active, e_new, e)
            rat = np.where(active, rat_new, rat)

            si = np.sign(rat) + (rat == 0)
            x = np.where(active, xf + si * np.maximum(np.abs(rat), tol1), x)
            fu_new = np.asarray(func(x), dtype=float).reshape(a.shape)
            fu = np.where(active, fu_new, fu)
            num = num + active

            better = active & (fu <= fx)
            worse = active & ~(fu <= fx)
            # fu <= fx: the new point is the best so far.
            a_new = np.where(better & (x >= xf), xf, a)
            b_new = np.where(better & ~(x >= xf), xf, b)
            # fu > fx: shrink toward xf and update the two runners-up.
            a_new = np.where(worse & (x < xf), x, a_new)
            b_new = np.where(worse & ~(x < xf), x, b_new)
            second = worse & ((fu <= fnfc) | (nfc == xf))
            third = worse & ~second & ((fu <= ffulc) | (fulc == xf) | (fulc == nfc))

            fulc_new = np.where(better | second, nfc, fulc)
            ffulc_new = np.where(better | second, fnfc, ffulc)
            fulc_new = np.where(third, x, fulc_new)
            ffulc_new = np.where(third, fu, ffulc_new)
            nfc_new = np.where(better, xf, nfc)
            fnfc_new = np.where(better, fx, fnfc)
            nfc_new = np.where(second, x, nfc_new)
            fnfc_new = np.where(second, fu, fnfc_new)
            xf = np.where(better, x, xf)
            fx = np.where(better, fu, fx)
            a, b = a_new, b_new
            fulc, ffulc, nfc, fnfc = fulc_new, ffulc_new, nfc_new, fnfc_new

            xm = 0.5 * (a + b)
            tol1 = _SQRT_EPS * np.abs(xf) + xatol / 3.0
            tol2 = 2.0 * tol1
            capped = active & (num >= max_evaluations)
            flag = np.where(capped, 1, flag)
            active = active & ~capped & (np.abs(xf - xm) > (tol2 - 0.5 * (b - a)))

    flag = np.where(np.isnan(xf) | np.isnan(fx) | np.isnan(fu), 2, flag)
    return BoundedMinimum(x=xf, fun=fx, success=flag == 0, evaluations=num)
