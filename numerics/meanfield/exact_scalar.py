"""A scalar transcription of the exact solver's float64 path, point by point, for a point-mass model.

The vectorised solver (:mod:`.exact`) spends about 90 µs of numpy call overhead on every
evaluation of the closure, whatever the number of points; a single point needs some
ten of them. The same mathematics on floats costs a few µs per evaluation in plain
Python and a fraction of a µs compiled: :mod:`.exact` sends here the points of a model
whose thresholds and residual stresses are point masses (up to :data:`SCALAR_MAX` in plain
Python, any number compiled, :func:`max_points`); the points whose float64 estimate
exceeds ``tol`` then go up its longdouble and mpmath rungs.

The formulas, the root finder and the error estimate are those of :mod:`.exact` (its
docstring); the phi-functions use the same Taylor coefficients, summed only as far as the
first term below the float64 rounding of the result.

The functions take the model as tuples of floats and return status codes rather than
raise, so that numba (the optional extra ``alys[fast]``) compiles them as they are: with
numba a point costs a few µs, without it the same code runs as plain Python.
"""
from __future__ import annotations

import math

import numpy as np

from alys.core.result import SolverError

from .base import per_model

__all__ = ["SCALAR_MAX", "FIELDS", "SLOPE_SPACING", "max_points", "point_solver", "solve_points", "flux_points",
           "atoms"]

#: Most points solved one by one here in plain Python (~100 µs each against ~3 ms + 5 µs per
#: point vectorised); compiled (:func:`max_points`), every point of a point-mass model.
SCALAR_MAX = 32
_EPS = 2.0 ** -52


def _series_terms(kind):
    """Float Taylor coefficients (in -x) of a phi-type function, 22 terms as in :mod:`.exact`."""
    f = math.factorial
    rule = {"phi2": lambda j: 1 / f(j + 2), "chi2": lambda j: (j + 1) * (j + 2) / (2 * f(j + 3)),
            "chi3": lambda j: (j + 2) / f(j + 3)}[kind]
    return tuple(rule(j) for j in range(22))


_PHI2, _CHI2, _CHI3 = (_series_terms(k) for k in ("phi2", "chi2", "chi3"))
#: x below which the series can stop after n = 2, 3, ... terms: x**n / n! < eps / 32 (the
#: coefficients of every kind are at most 1 / n! from the n-th on, and the sums are >= 1/6).
_CUT = tuple((_EPS / 32 * math.factorial(n)) ** (1 / n) for n in range(2, 23))


def _horner(coef, x):
    n = 22
    for i in range(len(_CUT)):
        if x < _CUT[i]:
            n = i + 2
            break
    acc = coef[n - 1]
    mx = -x
    for j in range(n - 2, -1, -1):
        acc = acc * mx + coef[j]
    return acc


def _phi(x, e, moments):
    """``phi1, phi2, chi1`` (and ``chi2, chi3`` with ``moments``) at ``x >= 0``, ``e = exp(-x)``."""
    if x < 1.0:
        phi2 = _horner(_PHI2, x)
        phi1 = 1 - x * phi2
        chi1 = phi1 - phi2
        if not moments:
            return phi1, phi2, chi1, 0.0, 0.0
        return phi1, phi2, chi1, _horner(_CHI2, x), _horner(_CHI3, x)
    phi1 = -math.expm1(-x) / x
    phi2 = (1 - phi1) / x
    chi1 = (phi1 - e) / x
    if not moments:
        return phi1, phi2, chi1, 0.0, 0.0
    return phi1, phi2, chi1, (chi1 - e / 2) / x, (0.5 - chi1) / x


def _source(c, y, S, d, moments):
    """Unit-source response (``aR, aL, m[, mu, mu_abs]``) at ``S = Sigma``, any sign."""
    neg = S < 0
    if neg:
        S, y = -S, -y
    s = math.sqrt(S * S + 4 * d)
    lam_p = (S + s) / (2 * d)
    lam_m = 2 / (S + s)
    k = S / d
    L1, L2 = c - y, c + y
    x1, x2 = k * L1, k * L2
    E1, E2 = math.exp(-x1), math.exp(-x2)
    p1_1, p2_1, c1_1, _, c3_1 = _phi(x1, E1, moments)
    p1_2, _, c1_2, c2_2, _ = _phi(x2, E2, moments)
    qR = (L1 / d) * p1_1 + lam_m * E1
    rL = lam_p + (L2 / d) * p1_2
    den = rL + qR * E2
    aR, atL = rL / den, qR / den
    aL = atL * E2
    mRi = aR * ((L1 * L1 / d) * p2_1 + lam_m * L1 * p1_1)
    mLi = atL * (lam_p * L2 * p1_2 + (L2 * L2 / d) * c1_2)
    m = aR + mRi + mLi + aL
    if not moments:
        return (aL, aR, m, 0.0, 0.0) if neg else (aR, aL, m, 0.0, 0.0)
    uG = aR * ((L1 ** 3 / d) * c3_1 + lam_m * L1 ** 2 * c1_1)
    wG = atL * (lam_p * L2 ** 2 * c1_2 + (L2 ** 3 / d) * c2_2)
    tails_R, tails_L = aR * (c + 1 / lam_m), aL * (c + 1 / lam_p)
    mu = tails_R - tails_L + (c * mRi - uG) + (y * mLi - wG)
    mu_abs = tails_R + tails_L + c * (mRi + mLi)
    return (aL, aR, m, -mu, mu_abs) if neg else (aR, aL, m, mu, mu_abs)


class _Atoms:
    """The model as tuples of floats: the (threshold, residual atom, weight) pairs, the
    thresholds ``c``, residual atoms ``y`` and their weights ``v``, ``alpha`` and the gap
    ``shift`` between the largest threshold and the smallest residual stress."""

    def __init__(self, model):
        c, w = model.thresholds.nodes()
        y, v = model.residual.nodes()
        pairs = [(float(cj), float(yi), float(wj) * float(vi)) for cj, wj in zip(c, w) for yi, vi in zip(y, v)]
        self.pc, self.py, self.pw = (tuple(p[i] for p in pairs) for i in range(3))
        self.c = tuple(float(t) for t in c)
        self.y, self.v = tuple(float(t) for t in y), tuple(float(t) for t in v)
        self.alpha = float(model.alpha)
        self.shift = max(self.c) - min(self.y)

    def args(self):
        """The arguments of :func:`_solve_point` before ``Sigma``."""
        return self.pc, self.py, self.pw, self.c, self.y, self.v, self.alpha, self.shift


def _combine(pc, py, pw, S, d, moments):
    """``T``, ``f+``, ``f-`` and (with ``moments``) the weighted first moments at one point."""
    AL_p = AR_m = Mp = Mm = mu_p = mu_m = ab_p = ab_m = 0.0
    for i in range(len(pc)):
        c, y, W = pc[i], py[i], pw[i]
        plus = _source(c, y, S, d, moments)
        minus = plus if y == 0 else _source(c, -y, S, d, moments)   # full relaxation: one source
        AL_p += W * plus[1]
        AR_m += W * minus[0]
        Mp += W * plus[2]
        Mm += W * minus[2]
        if moments:
            mu_p += W * plus[3]
            mu_m += W * minus[3]
            ab_p += W * plus[4]
            ab_m += W * minus[4]
    f_plus, f_minus = AR_m / (AL_p + AR_m), AL_p / (AL_p + AR_m)
    T = f_plus * Mp + f_minus * Mm
    return T, f_plus, f_minus, f_plus * mu_p + f_minus * mu_m, f_plus * ab_p + f_minus * ab_m


def _closure(pc, py, pw, alpha, S, x):
    d = math.exp(x)
    return math.log(d * _combine(pc, py, pw, S, d, False)[0] / alpha)


def _root(pc, py, pw, alpha, shift, S, maxiter=200):
    """The closure root in ``x = ln d``: bracketed by secant steps from the guess
    ``d = alpha Gamma0`` (``Gamma0 = 1 / (1 + shift/|Sigma|)``, the yield rate of a drift
    ``Sigma`` across the gap ``shift``; within 0.2 of the root in ``ln d`` below alpha_c),
    then refined by the Illinois and secant iteration of :func:`.exact._root_d`.

    Returns ``(d, iterations, slope, status)``: status 0, or 1 (not bracketed) or 2 (no
    convergence within ``maxiter``)."""
    tol, flat = 4 * _EPS, 4 * _EPS
    top = math.log(alpha)           # d = alpha: the closure is >= 0 there
    xp = min(math.log(alpha / (1 + shift / abs(S))), top)
    fp = _closure(pc, py, pw, alpha, S, xp)
    seen_x, seen_f = [xp], [fp]
    if abs(fp) <= flat:
        return math.exp(xp), 1, _slope(pc, py, pw, alpha, S, xp, fp, seen_x, seen_f), 0
    xl = min(xp - fp, top)               # the closure's slope in ln d is ~1 below alpha_c
    reach = 1.1                          # overshoot of the secant, doubled while it falls short
    fl = fp
    for k in range(60):
        if xl == xp:                     # at d = alpha and still below: no root
            break
        fl = _closure(pc, py, pw, alpha, S, xl)
        seen_x.append(xl)
        seen_f.append(fl)
        if abs(fl) <= flat:              # landed on the root
            return math.exp(xl), k + 2, _slope(pc, py, pw, alpha, S, xl, fl, seen_x, seen_f), 0
        if (fl > 0) != (fp > 0):
            break
        slope = (fl - fp) / (xl - xp)
        # at and above alpha_c the closure flattens towards a far root: the secant falls short
        step = -reach * fl / slope if slope > 0 else 2 * (xl - xp)
        reach = min(2 * reach, 64.0)
        cap, least = 4 * abs(xl - xp) + 1, 16 * _EPS * max(1.0, abs(xl))
        step = math.copysign(min(max(abs(step), least), cap), step)
        xp, fp, xl = xl, fl, min(xl + step, top)
    if xl == xp:                         # (also when the march ran out: then fl is fp's side)
        fl = fp
    a, fa, b, fb = (xp, fp, xl, fl) if xp < xl else (xl, fl, xp, fp)
    if not fa <= 0 < fb:
        return math.nan, 0, math.nan, 1
    ga, gb = fa, fb
    xp, fp, xl, fl = a, fa, b, fb
    side = 0
    for it in range(maxiter):
        x = (a * fb - b * fa) / (fb - fa)
        den = fl - fp
        use = False
        if it > 0 and den != 0:
            sec = xl - fl * (xl - xp) / den
            if a < sec < b:
                x, use = sec, True
        if not a < x < b:
            # on an end (whose |f| is at rounding level): probe two ulps inside it, which
            # collapses the bracket if the root is there, rather than bisect from the far end
            nudge = 2 * _EPS * max(1.0, abs(a), abs(b))
            x = (a + b) / 2 if b - a <= 4 * nudge else (a + nudge if x <= a else b - nudge)
        fx = _closure(pc, py, pw, alpha, S, x)
        seen_x.append(x)
        seen_f.append(fx)
        if fx * gb > 0:
            b, fb, gb = x, fx, fx
            if side == -1:
                fa /= 2
            side = -1
        else:
            a, fa, ga = x, fx, fx
            if side == 1:
                fb /= 2
            side = 1
        small = tol * max(1.0, abs(x))
        done = b - a <= small or abs(fx) <= flat or (use and abs(x - xl) <= small)
        xp, fp, xl, fl = xl, fl, x, fx
        if done:
            break
    else:
        return math.nan, maxiter, math.nan, 2
    x, fx = (a, ga) if abs(ga) < abs(gb) else (b, gb)
    if abs(fl) <= min(abs(ga), abs(gb)):
        x, fx = xl, fl
    return math.exp(x), it + 1, _slope(pc, py, pw, alpha, S, x, fx, seen_x, seen_f), 0


#: Spacings (relative to max(1, |x|)) at which an iterate gives the slope of the closure as
#: well as the central difference does: rounding ~eps/h, truncation ~h f''/f'.
SLOPE_SPACING = (1e-7, 1e-5)


def _slope(pc, py, pw, alpha, S, x, fx, seen_x, seen_f):
    """``d closure / d ln d`` at the root ``x``: from the nearest earlier iterate when its
    spacing is in :data:`SLOPE_SPACING` (no new evaluation), else by a central difference."""
    scale = max(1.0, abs(x))
    lo, hi = SLOPE_SPACING[0] * scale, SLOPE_SPACING[1] * scale
    best, slope = math.inf, 0.0
    for i in range(len(seen_x)):
        h = abs(seen_x[i] - x)
        if lo <= h < best:
            best, slope = h, (seen_f[i] - fx) / (seen_x[i] - x)
    if best <= hi:
        return slope
    delta = 1e-6
    return (_closure(pc, py, pw, alpha, S, x + delta) - _closure(pc, py, pw, alpha, S, x - delta)) / (2 * delta)


def _flux(c, y, v, S, d, f_plus, f_minus):
    """Largest residual of eq. (6) over slices (as :func:`.exact._flux_residual`)."""
    worst = 0.0
    neg = S < 0
    for j in range(len(c)):
        jump = 0.0
        for side in range(2):
            frac, sign = (f_plus, 1.0) if side == 0 else (f_minus, -1.0)
            part = 0.0
            for i in range(len(y)):
                yy = sign * y[i]
                aR, aL, lam_p, lam_m, k = _edges(c[j], -yy if neg else yy, abs(S), d)
                Pc, Pmc, dPc, dPmc = aR * lam_m, aL * lam_p, -aR * lam_m * lam_m, aL * (k * lam_p + 1 / d)
                if neg:
                    Pc, Pmc, dPc, dPmc = Pmc, Pc, -dPmc, -dPc
                part += v[i] * (S * (Pc - Pmc) - d * (dPc - dPmc))
            jump += frac * part
        worst = max(worst, abs(jump - 1))
    return worst


def _edges(c, y, S, d):
    s = math.sqrt(S * S + 4 * d)
    lam_p, lam_m, k = (S + s) / (2 * d), 2 / (S + s), S / d
    L1, L2 = c - y, c + y
    E1, E2 = math.exp(-k * L1), math.exp(-k * L2)
    p1_1 = _phi(k * L1, E1, False)[0]
    p1_2 = _phi(k * L2, E2, False)[0]
    qR, rL = (L1 / d) * p1_1 + lam_m * E1, lam_p + (L2 / d) * p1_2
    den = rL + qR * E2
    return rL / den, qR / den * E2, lam_p, lam_m, k


def _solve_point(pc, py, pw, c, y, v, alpha, shift, S, eps, r_root, r_moment):
    """One point: ``(status, d, iterations, slope, f_plus, f_minus, g, g_plus, g_minus, sigma_M,
    abs_sigma, mass, condition, error estimate, mass - 1, closure residual, flux residual)``, all
    floats (one type, so that a compiled loop can index the row), status as :func:`_root`; the
    estimate is ``eps (r_root (1 + cond_root) + r_moment cond_moment)`` (:func:`.exact.rounding`),
    the same operations as the vectorised solver's."""
    d, iters, slope, status = _root(pc, py, pw, alpha, shift, S)
    it = float(iters)
    if status:
        return float(status), d, it, slope, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    T, f_plus, f_minus, mu, mu_abs = _combine(pc, py, pw, S, d, True)
    g = 1 / T
    sigma_M, abs_sigma = g * mu, g * mu_abs
    cond_m = abs_sigma / max(abs(sigma_M), 1e-300)
    cond_d = 1 / max(abs(slope), 1e-300)
    err = eps * (r_root * (1 + cond_d) + r_moment * cond_m)
    return (0.0, d, it, slope, f_plus, f_minus, g, g * f_plus, g * f_minus, sigma_M, abs_sigma, T * g,
            max(cond_m, cond_d), err, T * g - 1, d / (alpha * g) - 1, _flux(c, y, v, S, d, f_plus, f_minus))


def _solve_many(pc, py, pw, c, y, v, alpha, shift, S, eps, r_root, r_moment):
    """:func:`_solve_point` at every float of the array ``S``: rows of shape ``(len(S), 17)``, up to
    and including the first that failed (one call for the batch: no per-point argument unboxing)."""
    out = np.empty((len(S), 17))
    for n in range(len(S)):
        row = _solve_point(pc, py, pw, c, y, v, alpha, shift, S[n], eps, r_root, r_moment)
        for k in range(17):
            out[n, k] = row[k]
        if row[0] != 0.0:
            return out[:n + 1]
    return out


_COMPILED = []


def max_points():
    """How many points this module solves: :data:`SCALAR_MAX` in plain Python, any number
    when compiled (3-7 µs a point in one call against 10-20 µs vectorised)."""
    return math.inf if point_solver() is not _solve_point_py else SCALAR_MAX


def point_solver():
    """:func:`_solve_point`, compiled on first use when numba is installed (imported here,
    not at import time: numba costs half a second to import)."""
    return _compiled()[0]


def _compiled():
    """``(_solve_point, _solve_many)``, compiled when numba is installed."""
    if not _COMPILED:
        try:
            import numba
        except ImportError:
            _COMPILED.extend((_solve_point_py, _solve_many))
        else:
            jit = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy")
            names = ("_horner", "_phi", "_source", "_combine", "_closure", "_slope", "_root", "_edges", "_flux",
                     "_solve_point", "_solve_many")
            # every function reaches the others through this module's globals: compile them all
            for name in names:
                globals()[name] = jit(globals()[name])
            _COMPILED.extend((globals()["_solve_point"], globals()["_solve_many"]))
    return _COMPILED


_solve_point_py = _solve_point
atoms = per_model(_Atoms)

_FAILURES = {1: "closure root not bracketed", 2: "closure root did not converge"}


#: What :func:`solve_points` returns per point, in the order of :func:`_solve_point`.
FIELDS = ("d", "iterations", "slope", "f_plus", "f_minus", "g", "g_plus", "g_minus", "sigma_M", "abs_sigma",
          "mass", "condition", "error_estimate", "normalization", "closure", "flux")


def solve_points(model, S, eps, r_root, r_moment):
    """Float64 steady states at the floats ``S`` (one by one), with their round-off estimates
    (``eps``, ``r_root``, ``r_moment``: :func:`.exact.rounding`): an array of shape
    ``(len(FIELDS), len(S))``, rows in the order of :data:`FIELDS`."""
    S = np.ascontiguousarray(S, dtype=float)
    rows = _compiled()[1](*atoms(model).args(), S, eps, r_root, r_moment)
    if len(rows) and rows[-1, 0]:
        raise SolverError(_FAILURES[int(rows[-1, 0])], Sigma=[float(S[len(rows) - 1])], iterations=int(rows[-1, 2]))
    return rows[:, 1:].T


def flux_points(model, S, d, f_plus, f_minus):
    """The residual of eq. (6) (:func:`_flux`) at the points ``S`` of given roots ``d`` and
    yield split, as an array: for points re-solved in another precision (float64 rounding)."""
    _compiled()                 # from here on, this module's _flux is the compiled one (with numba)
    a, flux = atoms(model), globals()["_flux"]
    return np.array([flux(a.c, a.y, a.v, float(s), float(dd), float(fp), float(fm))
                     for s, dd, fp, fm in zip(S, d, f_plus, f_minus)])
