"""Exact semi-analytic steady state of the ALYS model, the reference for every other method.

In units of ``tau`` the steady state of eq. (5) on a slice ``c = sigma_c`` of weight ``w`` is

    d P'' - Sigma P' - theta(|s| - c) P + w (g+ Delta+(s) + g- Delta-(s)) = 0,

with ``d = D tau``, ``g+- = tau Gamma+-`` the overstressed mass on each side and the
closure ``d = alpha (g+ + g-)``. For point-mass ``Delta+`` (atoms ``y``) the solution is
a sum of unit-source responses ``G(s; y, c)``, each piecewise exponential:

* the tails ``|s| > c`` are exact exponentials ``exp(lambda (|s| - c))`` with
  ``d lambda**2 -+ Sigma lambda - 1 = 0`` (Robin conditions at ``+-c``);
* inside, ``Sigma G - d G'`` is constant between sources, so ``G`` is an affine
  combination of ``1`` and ``exp(Sigma s / d)``.

The process is a renewal process: a site is reset at ``y`` (after a yield at ``+c``) or
at ``-y`` (after one at ``-c``), and is killed at rate 1 once overstressed. With
``a_R(y)`` the probability of being killed on the right and ``m(y)`` the mean lifetime,
the yield split solves a 2x2 column-stochastic balance, ``g = 1/<m>`` and the closure is
one scalar root in ``ln d``. All exponentials are scaled (arguments ``<= 0``) and the
small-argument functions ``(1 - e^-x)/x``, ... use series, so nothing overflows or cancels
between ``alpha = 1e-3`` and past ``alpha_c``, and for ``Sigma`` from 1e-14 to 1e3.

Two things are ill-conditioned, and their condition numbers are estimated per point: the
first moment ``sigma_M`` is a cancellation where it is much smaller than the stress scale
(the Newtonian regime as ``Sigma -> 0`` above alpha_c), and the closure root is nearly
degenerate near alpha_c at small ``Sigma`` (``d <m>(d)`` tends to ``alpha_c``). The error
estimate is ``eps (ROUNDING (1 + cond_root) + ROUNDING_MOMENT cond_moment)`` (:func:`rounding`).
Points where it exceeds ``tol`` are solved
again in longdouble (x87 extended, vectorised: the root polished from the float64 one by a
Newton and a secant step), and only where that is not enough either in mpmath at the
digits the condition number asks for. The points of a point-mass model take a scalar
transcription of the float64 path (:mod:`.exact_scalar`: up to 32 in plain Python, any
number when numba compiles it), free of numpy call overhead; one float ``Sigma`` that float64
meets also skips the array checks and the refinement machinery (:meth:`ExactSolver.solve`).

Continuous ``rho`` or ``Delta+`` (``Uniform``) are integrated by Gauss-Legendre
quadrature; the error estimate then includes the difference with half the nodes.
"""
from __future__ import annotations

import math
import time
from functools import lru_cache

import mpmath
import numpy as np

from alys.core.model import to_mpf
from alys.core.result import SolverError

from .base import SteadySolver, SteadyState
from .exact_kernel import (LONG_EPS, _edge_values, _Float, _Long, _Mp, _to_long, _unit_density,
                           unit_source)
from .exact_scalar import (SLOPE_SPACING, FIELDS as SCALAR_FIELDS, atoms, flux_points, max_points, point_solver,
                           solve_points)

__all__ = ["steady_state", "SteadyState", "ExactSolver", "unit_source", "quadrature_error", "rounding",
           "ROUNDING", "ROUNDING_MOMENT"]

_EPS = np.finfo(float).eps
_F64 = np.dtype(float)
#: Round-off estimate ``eps (ROUNDING (1 + cond_root) + ROUNDING_MOMENT cond_moment)``. Measured
#: over nine models x 35 Sigma in [1e-14, 1e3] (float64 against mpmath at 45 digits), the error is at
#: most 3.1 eps cond_root where the root dominates (median 0.9) and 0.82 eps cond_moment where the
#: first moment does (median 0.27): both constants leave a margin of about 2.
ROUNDING = 6
ROUNDING_MOMENT = 1.5
_ROW_ERROR = 1 + SCALAR_FIELDS.index("error_estimate")     # in a scalar row, after its status


def rounding(eps, cond_moment, cond_root):
    """The round-off estimate of ``sigma_M`` (relative) from the two condition numbers."""
    return eps * (ROUNDING * (1 + cond_root) + ROUNDING_MOMENT * cond_moment)


# ------------------------------------------------------------------------ assembly

class _Problem:
    """Quadrature nodes of a model, broadcast as (N, J, I) = (Sigma, slice, atom)."""

    def __init__(self, model, B, n):
        self.B = B
        self.alpha = B.const(float(model.alpha)) if B is _Float else B.const(model.alpha) if B is _Long \
            else to_mpf(model.alpha)
        self.c, self.w = _nodes(model.thresholds, n, B)
        self.y, self.v = _nodes(model.residual, n, B)
        self.cw = (self.w[:, None] * self.v[None, :])[None]   # (1, J, I)

    def _responses(self, Sigma, d, moments):
        c, y = self.c[None, :, None], self.y[None, None, :]
        S, dd = Sigma[:, None, None], d[:, None, None]
        return unit_source(c, y, S, dd, self.B, moments), unit_source(c, -y, S, dd, self.B, moments)

    def lifetime(self, Sigma, d):
        """Mean lifetime ``<m>`` and the right-yield fraction, per Sigma."""
        plus, minus = self._responses(Sigma, d, moments=False)
        return self._combine(plus, minus)[:2]

    def _combine(self, plus, minus):
        W = self.cw
        AL_p, AR_m = (W * plus["aL"]).sum(axis=(1, 2)), (W * minus["aR"]).sum(axis=(1, 2))
        f_plus = AR_m / (AL_p + AR_m)
        f_minus = AL_p / (AL_p + AR_m)
        T = f_plus * (W * plus["m"]).sum(axis=(1, 2)) + f_minus * (W * minus["m"]).sum(axis=(1, 2))
        return T, f_plus, f_minus

    def solve(self, Sigma, d):
        plus, minus = self._responses(Sigma, d, moments=True)
        T, f_plus, f_minus = self._combine(plus, minus)
        W = self.cw
        g = 1 / T
        mu = f_plus * (W * plus["mu"]).sum(axis=(1, 2)) + f_minus * (W * minus["mu"]).sum(axis=(1, 2))
        mu_abs = (f_plus * (W * plus["mu_abs"]).sum(axis=(1, 2))
                  + f_minus * (W * minus["mu_abs"]).sum(axis=(1, 2)))
        return {"g": g, "f_plus": f_plus, "f_minus": f_minus, "sigma_M": g * mu,
                "abs_sigma": g * mu_abs, "mass": T * g}


def _nodes(dist, n, B):
    if B is _Float:
        return dist.nodes(n)
    if B is _Long:
        x, w = dist.nodes(n, dps=30)
        return B.array([_to_long(v) for v in x]), B.array([_to_long(v) for v in w])
    x, w = dist.nodes(n, dps=B.dps)
    return B.array(x), B.array(w)


def _closure(prob, Sigma, x):
    """``h(x) = ln(d <m>(d) / alpha)`` at ``d = e^x``; the closure is ``h = 0``.

    Not ``x - ln(alpha / <m>)``: two terms of size ``|ln d|`` would carry a rounding of
    ``eps |ln d|``, amplified by the condition number of the root near alpha_c.
    """
    d = prob.B.exp(x)
    T, _ = prob.lifetime(Sigma, d)
    return prob.B.log(d * T / prob.alpha)


def _polish(prob, Sigma, x0, slope0, steps=2):
    """Refine float64 roots ``x0`` of the closure in the backend of ``prob``: one Newton step
    with the float64 slope, then secant steps. Returns ``x``, the last secant slope and a
    bound on the error left: the last step times ten times its ratio to the one before (the
    iteration converges superlinearly; a ratio near 1 leaves the whole last step)."""
    B = prob.B
    x_prev = B.array(x0)
    slope = B.array(slope0)
    h_prev = _closure(prob, Sigma, x_prev)
    x = x_prev - h_prev / slope
    steps_taken = [np.abs(_f(x - x_prev))]
    for _ in range(steps - 1):
        hx = _closure(prob, Sigma, x)
        dx = x - x_prev
        secant = np.where(dx != 0, (hx - h_prev) / np.where(dx != 0, dx, 1), slope)
        slope = np.where(np.isfinite(_f(secant)) & (_f(secant) != 0), secant, slope)
        step = -hx / slope
        x_prev, h_prev, x = x, hx, x + step
        steps_taken.append(np.abs(_f(x - x_prev)))
    last, before = steps_taken[-1], steps_taken[-2] if len(steps_taken) > 1 else np.inf
    with np.errstate(all="ignore"):
        left = last * np.minimum(1.0, 10 * np.where(before > 0, last / before, 1.0))
    return x, slope, np.where(np.isfinite(left), left, np.inf)


def _root_d(prob, Sigma, dps=None, x0=None, maxiter=200):
    """Solve the closure ``d = alpha / <m>(d)`` for ``d``, bracketed in ``x = ln d``.

    Returns ``d``, the iteration count and the slope ``dh/dx`` at the root (its
    inverse is the condition number of ``ln d``). ``x0`` (a float64 root) starts a
    narrow bracket, which cuts the mpmath iterations from ~40 to a few.
    """
    B = prob.B
    alpha = prob.alpha
    tol = 4 * B.const(B.eps) if dps is None else mpmath.mpf(10) ** (-(dps + 3))

    seen = [] if B is _Float else None     # (points, x, h) of each evaluation: slopes at the root

    def h(x, idx=slice(None)):
        fx = _closure(prob, Sigma[idx], x)
        if seen is not None:
            seen.append((np.arange(len(Sigma))[idx], x, fx))
        return fx

    # d <= alpha since <m> >= 1 (unit killing rate); d >= alpha g(d -> 0) if <m> decreases.
    shift = prob.c.max() - prob.y.min()
    g0 = 1 / (1 + shift / np.abs(Sigma))
    top = B.log(alpha + 0 * Sigma)
    flat = 4 * B.const(B.eps) if dps is None else mpmath.mpf(10) ** (-(dps + 3))
    marched = x0 is None
    if marched:
        a, fa, b, fb, xp, fp, xl, fl, on_root, evals = _march(h, B.log(alpha * g0), top, flat, B.eps)
    else:
        a, fa, b, fb, evals = _widen(h, B.array(x0), B.log(alpha * g0) - 1, top, B)
        xp, fp, xl, fl = a.copy(), fa.copy(), b.copy(), fb.copy()   # the last two iterates
        on_root = np.zeros(np.shape(Sigma), bool)
    unbracketed = ~on_root & ((fa > 0) | (fb < 0))
    if unbracketed.any():
        raise SolverError("closure root not bracketed", Sigma=_f(Sigma)[unbracketed][:3])
    side = np.zeros(np.shape(Sigma), int)
    active = ~on_root
    ga, gb = fa.copy(), fb.copy()               # unscaled values at the ends
    it = -1
    for it in range(maxiter):   # Illinois regula falsi, secant steps where they stay inside
        if not active.any():
            break
        i = np.flatnonzero(active)
        ai, bi, fai, fbi = a[i], b[i], fa[i], fb[i]
        x = (ai * fbi - bi * fai) / (fbi - fai)
        den = fl[i] - fp[i]
        sec = xl[i] - fl[i] * (xl[i] - xp[i]) / np.where(den != 0, den, 1)
        # a secant through the last two iterates converges superlinearly where Illinois only
        # halves its step (h is flat, then steep, at small Sigma)
        use = (den != 0) & (sec > ai) & (sec < bi) & (marched or it > 0)
        x = np.where(use, sec, x)
        x = np.where((x <= ai) | (x >= bi), (ai + bi) / 2, x)
        fx = h(x, i)
        left = fx * gb[i] > 0          # root in [a, x]
        a[i] = np.where(left, ai, x)
        b[i] = np.where(left, x, bi)
        fa[i] = np.where(left, np.where(side[i] == -1, fai / 2, fai), fx)
        fb[i] = np.where(left, fx, np.where(side[i] == 1, fbi / 2, fbi))
        ga[i] = np.where(left, ga[i], fx)
        gb[i] = np.where(left, fx, gb[i])
        side[i] = np.where(left, -1, 1)
        small = tol * np.maximum(1, abs(x))
        # |h| at a few roundings is a root as good as h = 0 (what the old x - ln(...) hit)
        done = (abs(b[i] - a[i]) <= small) | (abs(fx) <= flat) | (use & (abs(x - xl[i]) <= small))
        xp[i], fp[i], xl[i], fl[i] = xl[i], fl[i], x, fx
        active[i[done]] = False
    if active.any():
        raise SolverError("closure root did not converge", iterations=maxiter,
                          Sigma=_f(Sigma)[active][:3], worst_width=float(np.max(np.abs(_f(b - a)))))
    x, fx = np.where(abs(ga) < abs(gb), a, b), np.where(abs(ga) < abs(gb), ga, gb)
    last = abs(fl) <= np.minimum(abs(ga), abs(gb))
    x, fx = np.where(last, xl, x), np.where(last, fl, fx)
    slope = _iterate_slope(seen, x, fx) if seen else None
    far = np.arange(len(x)) if slope is None else np.flatnonzero(np.isnan(slope))
    if far.size:                 # no iterate at a usable spacing: a central difference
        delta = B.const(1e-6)
        central = (h(x[far] + delta, far) - h(x[far] - delta, far)) / (2 * delta)
        if slope is None:
            slope = central
        else:
            slope[far] = central
    return B.exp(x), evals + it + 1, slope


def _iterate_slope(seen, x, fx):
    """The closure's slope at the roots ``x`` from the nearest earlier iterate whose spacing is in
    :data:`.exact_scalar.SLOPE_SPACING` (relative to ``max(1, |x|)``; no new evaluation, the scalar
    path's rule); NaN where there is none."""
    idx = np.concatenate([p for p, _, _ in seen])
    X, F = np.concatenate([v for _, v, _ in seen]), np.concatenate([f for _, _, f in seen])
    H = abs(X - x[idx])
    scale = np.maximum(1.0, abs(x[idx]))
    ok = np.flatnonzero((H >= SLOPE_SPACING[0] * scale) & (H <= SLOPE_SPACING[1] * scale))
    slope = np.full(np.shape(x), np.nan)
    if ok.size:
        order = ok[np.lexsort((H[ok], idx[ok]))]          # by point, nearest first
        first = order[np.unique(idx[order], return_index=True)[1]]
        p = idx[first]
        slope[p] = (F[first] - fx[p]) / (X[first] - x[p])
    return slope


def _march(h, guess, top, flat, eps):
    """Bracket the closure root in ``x = ln d`` by secant steps from ``guess`` (the scalar
    path's march, :func:`.exact_scalar._root`, on arrays): the closure's slope is about 1 below
    alpha_c, and where it flattens (at and above alpha_c) the secant's reach doubles.

    Returns the bracket ``a, fa, b, fb``, the last two iterates ``xp, fp, xl, fl``, the points
    already on the root (``|h| <= flat``; there every returned x is the root) and the number
    of evaluations."""
    xp = np.minimum(guess, top)
    fp = h(xp)
    xl = np.where(abs(fp) <= flat, xp, np.minimum(xp - fp, top))
    fl = h(xl)
    evals, reach = 2, 1.1
    for _ in range(60):
        march = ((fl > 0) == (fp > 0)) & (xl != xp) & (abs(fl) > flat)
        if not march.any():
            break
        i = np.flatnonzero(march)
        dx = xl[i] - xp[i]
        slope = (fl[i] - fp[i]) / dx
        step = np.where(slope > 0, -reach * fl[i] / np.where(slope > 0, slope, 1), 2 * dx)
        reach = min(2 * reach, 64.0)
        cap, least = 4 * abs(dx) + 1, 16 * eps * np.maximum(1.0, abs(xl[i]))
        step = np.copysign(np.minimum(np.maximum(abs(step), least), cap), step)
        xp[i], fp[i] = xl[i], fl[i]
        xl[i] = np.minimum(xl[i] + step, top[i])
        fl[i] = h(xl[i], i)
        evals += 1
    on_root = (abs(fl) <= flat) | ((xl == xp) & (abs(fp) <= flat))
    fl = np.where(xl == xp, fp, fl)           # at d = alpha and still below: no root (not bracketed)
    swap = xp > xl
    a, fa = np.where(swap, xl, xp), np.where(swap, fl, fp)
    b, fb = np.where(swap, xp, xl), np.where(swap, fp, fl)
    a, fa = np.where(on_root, xl, a), np.where(on_root, fl, fa)
    b, fb = np.where(on_root, xl, b), np.where(on_root, fl, fb)
    return a, fa, b, fb, xp, fp, xl, fl, on_root, evals


def _widen(h, x0, floor, top, B):
    """A bracket ``a, fa, b, fb`` of ``+-1e-7 (1 + |x0|)`` around the roots ``x0`` of another
    precision, widened by 5 in ``ln d`` where it does not hold the root; and the evaluations."""
    step = B.const(1e-7) * (1 + abs(x0))
    lo = np.where(x0 - step > floor, x0 - step, floor)
    hi = np.where(x0 + step < top, x0 + step, top)
    f_lo, f_hi = h(lo), h(hi)
    evals = 2
    for _ in range(60):
        bad_lo, bad_hi = f_lo > 0, f_hi < 0
        if not (bad_lo.any() or bad_hi.any()):
            break
        lo = np.where(bad_lo, lo - 5, lo)
        hi = np.where(bad_hi, np.where(hi + 5 < top, hi + 5, top), hi)
        f_lo = np.where(bad_lo, h(lo), f_lo)
        f_hi = np.where(bad_hi, h(hi), f_hi)
        evals += 2
    return (*(np.array(v, dtype=B.dtype) for v in (lo, f_lo, hi, f_hi)), evals)


class ExactSolver(SteadySolver):
    """The exact semi-analytic solver (this module's docstring); ``method="exact"``.

    Options: ``dps`` (None: float64, vectorised; or digits in ``[MIN_DPS, MAX_DPS]``),
    ``nodes`` (Gauss-Legendre nodes per continuous distribution, >= 2) and ``tol``
    (relative error of ``sigma_M`` tolerated in float64, in ``[1e-15, inf]``).
    Negative ``Sigma`` (reversed shear) is allowed. Besides the common fields the result
    has ``condition``, ``flux_residual`` (eq. (6)), ``iterations``, ``refined`` and ``rung``
    (per point: ``"float64"``, ``"longdouble"`` or ``"mp<digits>"``, the precision used).
    """

    name = "exact"
    options = {"dps": None, "nodes": 32, "tol": 1e-13}
    signed = True
    # below 8 eps every float64 point would be re-solved in mpmath; inf means pure float64
    tol_range = (1e-15, math.inf, False, True)

    def solve(self, model, Sigma, **options):
        out = None
        if type(Sigma) is float:
            out = self._one_point(model, Sigma, **options)
        elif type(Sigma) is np.ndarray and Sigma.shape == (1,) and Sigma.dtype == _F64:   # from flow_curve
            out = self._one_point(model, float(Sigma[0]), **options)
        return super().solve(model, Sigma, **options) if out is None else out

    def _one_point(self, model, Sigma, dps=None, nodes=32, tol=1e-13, **unknown):
        """One float ``Sigma`` of a point-mass model that float64 meets: the scalar path without
        the array machinery, which would cost ten times the compiled point. None for anything
        else, which the general path then checks, solves, refines or refuses."""
        t0 = time.perf_counter()
        if (unknown or dps is not None or not 0 < abs(Sigma) < math.inf or type(tol) is not float
                or not tol >= self.tol_range[0] or type(nodes) is not int or nodes < 2
                or not (model.thresholds.atomic and model.residual.atomic)):
            return None
        row = point_solver()(*atoms(model).args(), Sigma, float(_EPS), ROUNDING, ROUNDING_MOMENT)
        if row[0] or not row[_ROW_ERROR] <= tol:       # failed (the general path raises) or needs a rung
            return None
        rows = dict(zip(SCALAR_FIELDS, np.array(row[1:]).reshape(-1, 1)))
        out = _from_rows(model, _float_problem(model, nodes), np.array([Sigma]), rows)
        out["tol"] = tol
        return self._finish(out, model, {"dps": None, "nodes": nodes, "tol": tol}, t0)

    def _solve(self, model, Sigma, S64, dps, nodes, tol):
        continuous = not (model.thresholds.atomic and model.residual.atomic)
        out = _solve(model, Sigma, S64, dps, nodes, tol)
        if continuous:
            coarse = _solve(model, Sigma, S64, dps, max(nodes // 2, 1), tol)   # never the rule itself
            quad = np.abs(_f(out["sigma_M"]) - _f(coarse["sigma_M"])) / np.abs(_f(out["sigma_M"]))
            out["error_estimate"] = np.maximum(out["error_estimate"], quad)
            out["method"] = f"exact+gl{nodes}"
        out["tol"] = tol
        return out


_SOLVER = ExactSolver()


def quadrature_error(model, Sigma, nodes, safety=2.0):
    """Relative error of ``sigma_M`` from the ``nodes``-point Gauss-Legendre rule over a
    continuous ``rho`` (point-mass residual stresses), or None where this solver cannot tell.

    It is ``safety`` times the change from ``nodes`` to ``2 nodes`` (the rule converges
    exponentially, so the change is the ``nodes``-point error), plus the float64 rounding of
    both. The BVP samples ``rho`` at the same nodes and uses this for its estimate.
    """
    if model.thresholds.atomic or not model.residual.atomic:
        return None
    S = np.asarray(Sigma, float)
    try:
        with np.errstate(all="ignore"):
            a = _solve(model, S, S, None, nodes, math.inf)
            b = _solve(model, S, S, None, 2 * nodes, math.inf)
    except SolverError:
        return None
    return safety * np.abs(a["sigma_M"] / b["sigma_M"] - 1) + a["error_estimate"] + b["error_estimate"]


def steady_state(model, Sigma, dps=None, nodes=32, tol=1e-13):
    """Exact steady state (eq. (5)) of an ALYS model at effective rate(s) ``Sigma``.

    Parameters
    ----------
    model : alys.core.model.Model
        Any thresholds; point-mass or continuous residual stress.
    Sigma : float, str, mpmath.mpf or array_like of them, shape (N,)
        Effective shear rate ``G0 gammadot tau``; nonzero, either sign (a negative
        ``Sigma`` is shear in the opposite direction). Strings and mpf keep their full
        precision in an mpmath solve. An empty ``Sigma`` gives an empty result.
    dps : int, optional
        Decimal digits of an mpmath solve, in ``[15, 1000]``; float64 (vectorised) when None.
    nodes : int
        Gauss-Legendre nodes per continuous distribution (>= 2).
    tol : float
        Relative error on ``sigma_M`` tolerated in float64, in ``[1e-15, inf]``. Points
        whose estimated error (round-off times the condition numbers of the closure root
        and of the first moment, :func:`rounding`) exceeds it are re-solved in longdouble,
        and where that is not enough either in mpmath at the digits they need (``rung``
        says which, per point). ``tol=inf`` gives pure float64 with its error estimate.

    Returns
    -------
    SteadyState
        Arrays of shape (N,); see :class:`ExactSolver` for the extra diagnostics.

    Raises
    ------
    InputError
        For ``Sigma`` that is zero, NaN, infinite or not a number, or an option out of
        its range (the message names it and the range).
    SolverError
        If the closure root cannot be bracketed or converged.

    Examples
    --------
    >>> from alys.core.model import Model
    >>> ss = steady_state(Model(0.3), [1e-6, 1e-2])
    >>> ss.sigma_M.round(6)
    array([0.220828, 0.263606])
    """
    return _SOLVER.solve(model, Sigma, dps=dps, nodes=nodes, tol=tol)


def _f(x):
    return np.asarray(x, dtype=float)


def _sensitivity(prob, S, d, sigma_M, h=1e-6):
    """``|dln sigma_M / dln d|`` at fixed Sigma by a central difference in float64."""
    up, down = prob.solve(S, d * (1 + h))["sigma_M"], prob.solve(S, d * (1 - h))["sigma_M"]
    return np.abs((up - down) / (2 * h * sigma_M))


@lru_cache(maxsize=64)
def _cached_problem(model, nodes, B):
    return _Problem(model, B, nodes)


def _float_problem(model, nodes, B=_Float):
    """The float64 (or longdouble) :class:`_Problem` (memoized: never mutated) of a hashable model."""
    try:
        return _cached_problem(model, nodes, B)
    except TypeError:
        return _Problem(model, B, nodes)


def _scalar(model, S64):
    """Whether the points go through the scalar transcription (:mod:`.exact_scalar`)."""
    return model.thresholds.atomic and model.residual.atomic and S64.size <= max_points()


def _assemble(model, prob, Sig, sigma_M, d, g, g_plus, g_minus, err, cond, normalization, closure, flux, iters,
              refined, rung, precision, sol):
    ss = SteadyState(
        Sigma=Sig, sigma_M=sigma_M, D_tau=d, Gamma_tau=g, Gamma_plus_tau=g_plus, Gamma_minus_tau=g_minus,
        error_estimate=err, condition=cond, normalization_residual=normalization, closure_residual=closure,
        flux_residual=flux, slices=prob.c, slice_weights=prob.w, method="exact", precision=precision,
        iterations=iters, refined=refined, rung=rung, success=True, message="closure root converged", model=model,
    )
    ss._density = _make_density(prob, Sig, d, sol)
    return ss


def _from_rows(model, prob, S64, rows):
    """The float64 result of the scalar path's rows (:data:`.exact_scalar.FIELDS`), met in float64."""
    n = len(S64)
    return _assemble(model, prob, S64, rows["sigma_M"], rows["d"], rows["g"], rows["g_plus"], rows["g_minus"],
                     rows["error_estimate"], rows["condition"], rows["normalization"], rows["closure"],
                     rows["flux"], int(max(rows["iterations"].tolist())), np.zeros(n, bool),
                     np.array(["float64"] * n, dtype=object), "float64", rows)


def _solve(model, Sigma, S64, dps, nodes, tol):
    prob = _float_problem(model, nodes)
    scalar = _scalar(model, S64)
    if scalar:
        # the scalar path's float64 pass, with its estimates (the same operations as below)
        rows = dict(zip(SCALAR_FIELDS, solve_points(model, S64, float(_EPS), ROUNDING, ROUNDING_MOMENT)))
        if dps is None and all(e <= tol for e in rows["error_estimate"].tolist()):   # (NaN: not)
            return _from_rows(model, prob, S64, rows)
        iters = int(max(rows["iterations"].tolist()))       # (ndarray.max costs µs on a few points)
        d, slope, flux = rows["d"], rows["slope"], rows["flux"]
        sol = {k: rows[k] for k in ("g", "f_plus", "f_minus", "sigma_M", "abs_sigma", "mass")}
    else:
        d, iters, slope = _root_d(prob, S64)
        sol, flux = prob.solve(S64, d), None
    cond_m = sol["abs_sigma"] / np.maximum(np.abs(sol["sigma_M"]), 1e-300)
    cond_d = 1 / np.maximum(np.abs(slope), 1e-300)
    cond = np.maximum(cond_m, cond_d)
    if dps is None:
        err = rounding(_EPS, cond_m, cond_d)
        refined = err > tol
        rung = np.full(S64.shape, "float64", dtype=object)
        if refined.any():
            sol, d, err = _refine(model, prob, S64, d, slope, sol, err, refined, cond, cond_d, nodes, tol,
                                  rung)
            flux = flux_points(model, S64, _f(d), _f(sol["f_plus"]), _f(sol["f_minus"])) if scalar else None
        Sig, precision = S64, "float64"
    else:
        refined = np.ones(S64.shape, bool)
        rung = np.full(S64.shape, f"mp{dps}", dtype=object)
        flux = None
        sol, d, prob = _solve_mp(model, Sigma, d, dps, nodes)
        Sig, precision = prob.Sigma, prob.B.name
        err = 8 * 10.0 ** (-dps) * (1 + cond)
    closure = _f(d) / (float(prob.alpha) * _f(sol["g"])) - 1
    if flux is None:
        flux = _flux_residual(prob, S64, _f(d), _f(sol["f_plus"]), _f(sol["f_minus"]))
    g = sol["g"]
    return _assemble(model, prob, Sig, sol["sigma_M"], d, g, g * sol["f_plus"], g * sol["f_minus"], err, cond,
                     _f(sol["mass"]) - 1, closure, flux, iters, refined, rung, precision, sol)


def _refine(model, prob, S64, d, slope, sol, err, refined, cond, cond_d, nodes, tol, rung):
    """Re-solve the points ``refined`` whose float64 estimate exceeds ``tol``: in longdouble
    first (vectorised, about twice the float64 cost), then in mpmath at the digits the
    condition number asks for where longdouble is not enough either. ``rung`` (per point)
    is set to the precision used."""
    sol = {k: v.copy() for k, v in sol.items()}
    d, err = d.copy(), err.copy()
    todo = np.flatnonzero(refined)
    start = None
    if LONG_EPS is not None:
        ld_sol, ld_d, ld_err, ld_x, ld_slope = _solve_long(model, S64[todo], d[todo], slope[todo], nodes)
        ok = ld_err <= tol
        start = (ld_x[~ok], ld_slope[~ok])
        for key in sol:
            sol[key][todo[ok]] = _f(ld_sol[key][ok])
        d[todo[ok]] = _f(ld_d[ok])
        err[todo[ok]] = ld_err[ok]
        rung[todo] = "longdouble"
        todo = todo[~ok]
    if todo.size:
        # Re-solve the root only where its float64 error, carried into sigma_M through
        # the sensitivity s = dln sigma_M/dln d, could exceed tol; elsewhere the float64
        # d is exact enough and only the first moment needs the digits.
        s = _sensitivity(prob, S64[todo], d[todo], sol["sigma_M"][todo])
        root_err = ROUNDING * _EPS * (1 + cond_d[todo]) * np.maximum(1.0, s)
        polish = bool((root_err > tol).any())
        need = int(18 + np.log10(cond[todo].max()) + 4)
        mp_sol, mp_d, _ = _solve_mp(model, S64[todo], d[todo], need, nodes, polish, start)
        for key in sol:
            sol[key][todo] = _f(mp_sol[key])
        d[todo] = _f(mp_d)
        err[todo] = 8 * _EPS if polish else np.maximum(8 * _EPS, root_err)
        rung[todo] = f"mp{need}"
    return sol, d, err


def _solve_long(model, S64, d64, slope64, nodes):
    """The longdouble rung at ``S64`` from the float64 roots ``d64`` (closure slopes ``slope64``):
    ``(sol, d, error estimate, ln d, slope)``, the estimate floored at the float64 rounding of
    the result."""
    prob = _float_problem(model, nodes, _Long)
    S = _Long.array(S64)
    x, slope, last = _polish(prob, S, np.log(d64), slope64)
    # the last step bounds the error left (it enters the estimate); a large one means the polish
    # did not settle the root: bracket it from scratch
    bad = ~np.isfinite(_f(x)) | (last > 1e-11)
    if bad.any():
        d_b, _, slope_b = _root_d(prob, S[bad], x0=np.log(d64[bad]))
        x[bad], slope[bad], last[bad] = np.log(d_b), slope_b, 0.0
    d = np.exp(x)
    sol = prob.solve(S, d)
    cond_m = _f(sol["abs_sigma"] / np.maximum(np.abs(sol["sigma_M"]), 1e-300))
    cond_d = _f(1 / np.maximum(np.abs(slope), 1e-300))
    err = rounding(_Long.eps, cond_m, cond_d) + last
    return sol, d, np.maximum(8 * _EPS, err), x, slope


def _solve_mp(model, Sigma, d64, dps, nodes, polish=True, start=None):
    """mpmath solve at ``dps`` digits from the float64 roots ``d64`` (kept if not ``polish``).

    ``start = (x, slope)``, longdouble roots ``ln d`` and closure slopes, is polished by
    Newton and secant steps (three evaluations instead of a bracket's eight or so).
    """
    B = _Mp(dps)
    with mpmath.workdps(dps + 10):
        prob = _Problem(model, B, nodes)
        prob.Sigma = B.array([mpmath.mpf(v) if isinstance(v, (str, mpmath.mpf)) else mpmath.mpf(float(v))
                              for v in np.ravel(np.asarray(Sigma, dtype=object))])
        if polish and start is not None:
            x0, slope0 = ([mpmath.mpf(np.format_float_scientific(v, unique=True)) for v in a] for a in start)
            x, _, left = _polish(prob, prob.Sigma, x0, slope0, steps=3)
            d = B.exp(x)
            bad = left > 10.0 ** -(dps - 2)
            if bad.any():
                d[bad], _, _ = _root_d(prob, prob.Sigma[bad], dps=dps, x0=np.log(d64[bad]).tolist())
        elif polish:
            d, _, _ = _root_d(prob, prob.Sigma, dps=dps, x0=np.log(d64).tolist())
        else:
            d = B.array(d64.tolist())
        sol = prob.solve(prob.Sigma, d)
    return sol, d, prob


def _flux_residual(prob, Sigma, d, f_plus, f_minus):
    """Largest relative residual of eq. (6) over slices: ``g w = [Sigma P - d P']_{-c}^{c}``.

    A slice's density is ``g w`` times a mix of unit-source responses, so the residual
    is that of the mix: each unit source must carry a flux jump of exactly 1.
    """
    c = _f(prob.c)[None, :, None]
    y, v = _f(prob.y)[None, None, :], _f(prob.v)[None, None, :]
    S, dd = Sigma[:, None, None], d[:, None, None]
    jump = 0
    for frac, yy in ((f_plus, y), (f_minus, -y)):
        Pc, Pmc, dPc, dPmc = _edge_values(c, yy, S, dd)
        flux = S * (Pc - Pmc) - dd * (dPc - dPmc)
        jump = jump + (frac[:, None] * (v * flux).sum(axis=2))
    # jump is per unit g w; eq. (6) says it equals 1 on every slice.
    return np.abs(jump - 1).max(axis=1)


def _make_density(prob, Sigma, d, sol):
    B = prob.B

    def density(sigma, point=0, slice=None):
        slices = range(len(prob.c)) if slice is None else [slice]
        total = 0
        for j in slices:
            for i in range(len(prob.y)):
                for frac, y in ((sol["f_plus"][point], prob.y[i]), (sol["f_minus"][point], -prob.y[i])):
                    G = _unit_density(sigma, prob.c[j], y, Sigma[point], d[point], B)
                    total = total + sol["g"][point] * prob.w[j] * prob.v[i] * frac * G
        return total

    return density
