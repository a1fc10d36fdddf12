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

The first moment ``sigma_M`` alone is a cancellation where it is much smaller than the
stress scale (the Newtonian regime as ``Sigma -> 0``). Its condition number is
estimated per point, and ill-conditioned points are re-evaluated in mpmath at the
digits the condition number asks for, at the float64 ``d`` (which is well conditioned).

Continuous ``rho`` or ``Delta+`` (``Uniform``) are integrated by Gauss-Legendre
quadrature; the error estimate then includes the difference with half the nodes.
"""
from __future__ import annotations

import math
from fractions import Fraction
from functools import lru_cache

import mpmath
import numpy as np

from alys.model import to_mpf
from alys.result import SolverError

from .base import SteadySolver, SteadyState

__all__ = ["steady_state", "SteadyState", "ExactSolver", "unit_source"]

#: Below this argument the phi-functions use their Taylor series.
_SERIES_BELOW = 1.0
_EPS = np.finfo(float).eps


# --------------------------------------------------------------------------- backends

class _Float:
    """float64 numpy backend."""

    name = "float64"
    exp, expm1, sqrt, log = np.exp, np.expm1, np.sqrt, np.log
    dps = None

    @staticmethod
    def array(x):
        return np.asarray(x, dtype=float)

    @staticmethod
    def const(x):
        return float(x)


class _Mp:
    """mpmath backend on numpy object arrays (the same formulas, any precision)."""

    exp = staticmethod(np.frompyfunc(mpmath.exp, 1, 1))
    expm1 = staticmethod(np.frompyfunc(mpmath.expm1, 1, 1))
    sqrt = staticmethod(np.frompyfunc(mpmath.sqrt, 1, 1))
    log = staticmethod(np.frompyfunc(mpmath.log, 1, 1))

    def __init__(self, dps):
        self.dps = int(dps)
        self.name = f"mp{self.dps}"

    @staticmethod
    def array(x):
        flat = [v if isinstance(v, mpmath.mpf) else mpmath.mpf(v) for v in np.ravel(np.asarray(x, dtype=object))]
        return np.array(flat, dtype=object).reshape(np.shape(x))

    @staticmethod
    def const(x):
        return mpmath.mpf(x)


@lru_cache(maxsize=None)
def _series(kind, terms):
    """Taylor coefficients (in -x) of the phi-type functions, as Fractions."""
    f = math.factorial
    rule = {
        "phi1": lambda j: Fraction(1, f(j + 1)),
        "phi2": lambda j: Fraction(1, f(j + 2)),
        "chi1": lambda j: Fraction(j + 1, f(j + 2)),
        "chi2": lambda j: Fraction((j + 1) * (j + 2), 2 * f(j + 3)),
        "chi3": lambda j: Fraction(j + 2, f(j + 3)),
    }[kind]
    return tuple(rule(j) for j in range(terms))


_KINDS = ("phi1", "phi2", "chi1", "chi2", "chi3")


@lru_cache(maxsize=None)
def _coefficients(kinds, terms, dps):
    """Series coefficients of ``kinds`` as a (terms, len(kinds), 1, ...) array."""
    rows = [[_series(k, terms)[j] for k in kinds] for j in range(terms)]
    if dps is None:
        return np.array([[float(c) for c in row] for row in rows])
    with mpmath.workdps(dps + 10):
        return np.array([[mpmath.mpf(c.numerator) / c.denominator for c in row] for row in rows],
                        dtype=object)


@lru_cache(maxsize=None)
def _terms(dps):
    """Series length whose first neglected term is below 10**-(dps + 12)."""
    n, fact = 1, 1
    while fact < 10 ** (dps + 12):
        n += 1
        fact *= n
    return n


def _direct(kinds, x, B):
    """Closed forms for ``x >= _SERIES_BELOW`` (no cancellation there)."""
    e = B.exp(-x)
    phi1 = -B.expm1(-x) / x
    chi1 = (phi1 - e) / x
    value = {"phi1": lambda: phi1, "phi2": lambda: (1 - phi1) / x, "chi1": lambda: chi1,
             "chi2": lambda: (chi1 - e / 2) / x, "chi3": lambda: (B.const(0.5) - chi1) / x}
    return [value[k]() for k in kinds]


def _phis(x, B, *kinds):
    """``phi1 = (1-e^-x)/x``, ``phi2 = (1-phi1)/x``, ``chi1 = phi1-phi2``,
    ``chi2 = (chi1 - e^-x/2)/x`` and ``chi3 = (1/2 - chi1)/x`` for ``x >= 0``,
    the requested ``kinds`` at once (one Horner pass over their stacked series)."""
    small = np.asarray(x < _SERIES_BELOW)    # a 0-d array for scalar mpf arguments too
    out_small = out_large = None
    if small.any():
        terms = 22 if B.dps is None else _terms(B.dps)
        coef = _coefficients(kinds, terms, B.dps).reshape((terms, len(kinds)) + (1,) * np.ndim(x))
        xs = -np.where(small, x, 0 * x)
        series = coef[-1] + 0 * xs
        for c in coef[-2::-1]:
            series = series * xs + c
        out_small = list(series)
    if not small.all():
        out_large = _direct(kinds, np.where(small, 1 + 0 * x, x), B)
    if out_large is None:
        return out_small
    if out_small is None:
        return out_large
    return [np.where(small, s, l) for s, l in zip(out_small, out_large)]


# ------------------------------------------------------------------ unit-source response

def unit_source(c, y, Sigma, d, B=_Float, moments=True):
    """Response to a unit source at ``y`` on a slice with threshold ``c`` (``|y| < c``).

    Parameters
    ----------
    c, y, Sigma, d : array_like
        Broadcastable; ``Sigma`` may have either sign, ``d > 0``.
    B : backend
        ``_Float`` (float64) or an ``_Mp`` instance.
    moments : bool
        Also return the first moment and its cancellation magnitude.

    Returns
    -------
    dict
        ``aR``, ``aL``: probabilities of being killed at ``s > c`` and ``s < -c``;
        ``m``: mean lifetime ``int G``; ``mu``: ``int s G``; ``mu_abs``: a bound on
        ``int |s| G`` (the scale of the terms summed into ``mu``).

    Notes
    -----
    For ``Sigma < 0`` the mirror image of the problem with ``-y`` and ``|Sigma|`` is
    used: ``G(s; y, Sigma) = G(-s; -y, -Sigma)``.
    """
    neg = Sigma < 0
    S = np.where(neg, -Sigma, Sigma)
    y = np.where(neg, -y, y)
    q = _pieces(c, y, S, d, B, moments)
    out = {"aR": np.where(neg, q["aL"], q["aR"]), "aL": np.where(neg, q["aR"], q["aL"]),
           "m": q["mRt"] + q["mRi"] + q["mLi"] + q["mLt"]}
    if moments:
        L1, L2 = q["L1"], q["L2"]
        uG = q["aR"] * ((L1 ** 3 / d) * q["chi3_1"] + q["lam_m"] * L1 ** 2 * q["chi1_1"])
        wG = q["atL"] * (q["lam_p"] * L2 ** 2 * q["chi1_2"] + (L2 ** 3 / d) * q["chi2_2"])
        tails_R = q["aR"] * (c + 1 / q["lam_m"])
        tails_L = q["aL"] * (c + 1 / q["lam_p"])
        mu = tails_R - tails_L + (c * q["mRi"] - uG) + (y * q["mLi"] - wG)
        out["mu"] = np.where(neg, -mu, mu)
        out["mu_abs"] = tails_R + tails_L + c * (q["mRi"] + q["mLi"])
    return out


def _pieces(c, y, S, d, B, moments=False):
    """Killing probabilities and piece masses for ``S = Sigma >= 0``."""
    s = B.sqrt(S * S + 4 * d)
    lam_p = (S + s) / (2 * d)          # growth rate of the left tail
    lam_m = 2 / (S + s)                # decay rate of the right tail, cancellation-free
    k = S / d
    L1, L2 = c - y, c + y
    x1, x2 = k * L1, k * L2
    E1, E2 = B.exp(-x1), B.exp(-x2)
    at_1 = _phis(x1, B, "phi1", "phi2", *(("chi1", "chi3") if moments else ()))
    at_2 = _phis(x2, B, "phi1", "chi1", *(("chi2",) if moments else ()))
    p1_1, p1_2 = at_1[0], at_2[0]
    qR = (L1 / d) * p1_1 + lam_m * E1   # G(y)/aR from the right
    rL = lam_p + (L2 / d) * p1_2        # G(y)/atL from the left
    den = rL + qR * E2
    aR, atL = rL / den, qR / den        # atL = aL * exp(k L2), finite for any k
    aL = atL * E2
    out = {
        "aR": aR, "aL": aL, "atL": atL, "lam_p": lam_p, "lam_m": lam_m, "k": k, "L1": L1, "L2": L2,
        "mRt": aR,
        "mRi": aR * ((L1 * L1 / d) * at_1[1] + lam_m * L1 * p1_1),
        "mLi": atL * (lam_p * L2 * p1_2 + (L2 * L2 / d) * at_2[1]),
        "mLt": aL,
    }
    if moments:
        out.update(chi1_1=at_1[2], chi3_1=at_1[3], chi1_2=at_2[1], chi2_2=at_2[2])
    return out


def _unit_density(sig, c, y, Sigma, d, B=_Float):
    """Pointwise ``G(sig; y, c)`` and the one-sided derivatives used by eq. (6)."""
    if Sigma < 0:
        return _unit_density(-sig, c, -y, -Sigma, d, B)
    q = _pieces(c, y, Sigma, d, B)
    lam_p, lam_m, k, aR, aL, atL, L2 = (q[n] for n in ("lam_p", "lam_m", "k", "aR", "aL", "atL", "L2"))
    sig = B.array(sig)
    u = np.where((sig >= y) & (sig < c), c - sig, 0 * sig)
    right_in = aR * ((u / d) * _phis(k * u, B, "phi1")[0] + lam_m * B.exp(-k * u))
    w = np.where((sig >= -c) & (sig < y), y - sig, 0 * sig)
    v = L2 - w
    left_in = atL * B.exp(-k * w) * (lam_p + (v / d) * _phis(k * v, B, "phi1")[0])
    right_tail = aR * lam_m * B.exp(-lam_m * np.where(sig >= c, sig - c, 0 * sig))
    left_tail = aL * lam_p * B.exp(lam_p * np.where(sig < -c, sig + c, 0 * sig))
    return np.where(sig >= c, right_tail, np.where(sig >= y, right_in,
                    np.where(sig >= -c, left_in, left_tail)))


def _edge_values(c, y, Sigma, d):
    """``P(+-c)`` and the inner one-sided ``P'(+-c)`` of a unit source (float64, broadcast)."""
    neg = Sigma < 0
    q = _pieces(c, np.where(neg, -y, y), np.abs(Sigma), d, _Float)
    aR, aL, lam_p, lam_m, k = q["aR"], q["aL"], q["lam_p"], q["lam_m"], q["k"]
    Pc, Pmc, dPc, dPmc = aR * lam_m, aL * lam_p, -aR * lam_m * lam_m, aL * (k * lam_p + 1 / d)
    return (np.where(neg, Pmc, Pc), np.where(neg, Pc, Pmc),
            np.where(neg, -dPmc, dPc), np.where(neg, -dPc, dPmc))


# ------------------------------------------------------------------------ assembly

class _Problem:
    """Quadrature nodes of a model, broadcast as (N, J, I) = (Sigma, slice, atom)."""

    def __init__(self, model, B, n):
        self.B = B
        self.alpha = B.const(float(model.alpha)) if B.dps is None else to_mpf(model.alpha)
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
    if B.dps is None:
        return dist.nodes(n)
    x, w = dist.nodes(n, dps=B.dps)
    return B.array(x), B.array(w)


def _root_d(prob, Sigma, dps=None, x0=None, maxiter=200):
    """Solve the closure ``d = alpha / <m>(d)`` for ``d``, bracketed in ``x = ln d``.

    Returns ``d``, the iteration count and the slope ``dh/dx`` at the root (its
    inverse is the condition number of ``ln d``). ``x0`` (a float64 root) starts a
    narrow bracket, which cuts the mpmath iterations from ~40 to a few.
    """
    B = prob.B
    alpha = prob.alpha
    tol = 4 * _EPS if dps is None else mpmath.mpf(10) ** (-(dps + 3))

    def h(x, idx=slice(None)):
        T, _ = prob.lifetime(Sigma[idx], B.exp(x))
        return x - B.log(alpha / T)

    # d <= alpha since <m> >= 1 (unit killing rate); d >= alpha g(d -> 0) if <m> decreases.
    shift = prob.c.max() - prob.y.min()
    g0 = 1 / (1 + shift / np.abs(Sigma))
    top = B.log(alpha + 0 * Sigma)
    lo, hi = B.log(alpha * g0) - 1, top
    if x0 is not None:
        x0 = B.array(x0)
        step = B.const(1e-7) * (1 + abs(x0))
        lo = np.where(x0 - step > lo, x0 - step, lo)
        hi = np.where(x0 + step < hi, x0 + step, hi)
    f_lo, f_hi = h(lo), h(hi)
    for _ in range(60):   # widen the bracket where it does not hold the root
        bad_lo, bad_hi = f_lo > 0, f_hi < 0
        if not (bad_lo.any() or bad_hi.any()):
            break
        lo = np.where(bad_lo, lo - 5, lo)
        hi = np.where(bad_hi, np.where(hi + 5 < top, hi + 5, top), hi)
        f_lo = np.where(bad_lo, h(lo), f_lo)
        f_hi = np.where(bad_hi, h(hi), f_hi)
    a, b, fa, fb = (np.array(v, dtype=object if B.dps else float) for v in (lo, hi, f_lo, f_hi))
    if (f_lo > 0).any() or (f_hi < 0).any():
        raise SolverError("closure root not bracketed", Sigma=_f(Sigma)[(f_lo > 0) | (f_hi < 0)][:3])
    side = np.zeros(np.shape(Sigma), int)
    active = np.ones(np.shape(Sigma), bool)
    for it in range(maxiter):   # Illinois regula falsi on the unconverged points
        i = np.flatnonzero(active)
        ai, bi, fai, fbi = a[i], b[i], fa[i], fb[i]
        x = (ai * fbi - bi * fai) / (fbi - fai)
        x = np.where((x <= ai) | (x >= bi), (ai + bi) / 2, x)
        fx = h(x, i)
        left = fx * fbi > 0          # root in [a, x]
        a[i] = np.where(left, ai, x)
        b[i] = np.where(left, x, bi)
        fa[i] = np.where(left, np.where(side[i] == -1, fai / 2, fai), fx)
        fb[i] = np.where(left, fx, np.where(side[i] == 1, fbi / 2, fbi))
        side[i] = np.where(left, -1, 1)
        done = (abs(b[i] - a[i]) <= tol * np.maximum(1, abs(x))) | (fx == 0)
        active[i[done]] = False
        if not active.any():
            break
    else:
        raise SolverError("closure root did not converge", iterations=maxiter,
                          Sigma=_f(Sigma)[active][:3], worst_width=float(np.max(np.abs(_f(b - a)))))
    x = np.where(abs(fa) < abs(fb), a, b)
    delta = B.const(1e-6)
    slope = (h(x + delta) - h(x - delta)) / (2 * delta)
    return B.exp(x), it + 1, slope


class ExactSolver(SteadySolver):
    """The exact semi-analytic solver (this module's docstring); ``method="exact"``.

    Options: ``dps`` (None: float64, vectorised; or digits in ``[MIN_DPS, MAX_DPS]``),
    ``nodes`` (Gauss-Legendre nodes per continuous distribution, >= 2) and ``tol``
    (relative error of ``sigma_M`` tolerated in float64, in ``[1e-15, inf]``).
    Negative ``Sigma`` (reversed shear) is allowed. Besides the common fields the result
    has ``condition``, ``flux_residual`` (eq. (6)), ``iterations`` and ``refined``.
    """

    name = "exact"
    options = {"dps": None, "nodes": 32, "tol": 1e-13}
    signed = True
    # below 8 eps every float64 point would be re-solved in mpmath; inf means pure float64
    tol_range = (1e-15, math.inf, False, True)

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


def steady_state(model, Sigma, dps=None, nodes=32, tol=1e-13):
    """Exact steady state (eq. (5)) of an ALYS model at effective rate(s) ``Sigma``.

    Parameters
    ----------
    model : alys.model.Model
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
        whose estimated error (round-off times the condition number of the closure root
        or of the first moment) exceeds it are re-solved in mpmath at the digits they
        need. ``tol=inf`` gives pure float64 with its error estimate.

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
    >>> from alys.model import Model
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


def _solve(model, Sigma, S64, dps, nodes, tol):
    prob = _Problem(model, _Float, nodes)
    d, iters, slope = _root_d(prob, S64)
    sol = prob.solve(S64, d)
    cond_m = sol["abs_sigma"] / np.maximum(np.abs(sol["sigma_M"]), 1e-300)
    cond_d = 1 / np.maximum(np.abs(slope), 1e-300)
    cond = np.maximum(cond_m, cond_d)
    if dps is None:
        refined = 8 * _EPS * (1 + cond) > tol
        err = 8 * _EPS * (1 + cond)
        if refined.any():
            # Re-solve the root only where its float64 error, carried into sigma_M through
            # the sensitivity s = dln sigma_M/dln d, could exceed tol; elsewhere the float64
            # d is exact enough and only the first moment needs the digits.
            s = _sensitivity(prob, S64[refined], d[refined], sol["sigma_M"][refined])
            root_err = 8 * _EPS * (1 + cond_d[refined]) * np.maximum(1.0, s)
            polish = bool((root_err > tol).any())
            need = int(18 + np.log10(cond[refined].max()) + 4)
            mp_sol, mp_d, _ = _solve_mp(model, S64[refined], d[refined], need, nodes, polish)
            sol = {k: v.copy() for k, v in sol.items()}
            d = d.copy()
            for key in sol:
                sol[key][refined] = _f(mp_sol[key])
            d[refined] = _f(mp_d)
            err[refined] = 8 * _EPS if polish else np.maximum(8 * _EPS, root_err)
        Sig, precision = S64, "float64"
    else:
        refined = np.ones(S64.shape, bool)
        sol, d, prob = _solve_mp(model, Sigma, d, dps, nodes)
        Sig, precision = prob.Sigma, prob.B.name
        err = 8 * 10.0 ** (-dps) * (1 + cond)
    ss = SteadyState(
        Sigma=Sig, sigma_M=sol["sigma_M"], D_tau=d, Gamma_tau=sol["g"], Gamma_plus_tau=sol["g"] * sol["f_plus"],
        Gamma_minus_tau=sol["g"] * sol["f_minus"], error_estimate=err, condition=cond,
        normalization_residual=_f(sol["mass"]) - 1, closure_residual=None, flux_residual=None,
        slices=prob.c, slice_weights=prob.w, method="exact", precision=precision, iterations=iters,
        refined=refined, success=True, message="closure root converged", model=model,
    )
    ss["closure_residual"] = _f(d) / (float(model.alpha) * _f(sol["g"])) - 1
    ss["flux_residual"] = _flux_residual(prob, S64, _f(d), _f(sol["f_plus"]), _f(sol["f_minus"]))
    ss._density = _make_density(prob, Sig, d, sol)
    return ss


def _solve_mp(model, Sigma, d64, dps, nodes, polish=True):
    """mpmath solve at ``dps`` digits from the float64 roots ``d64`` (kept if not ``polish``)."""
    B = _Mp(dps)
    with mpmath.workdps(dps + 10):
        prob = _Problem(model, B, nodes)
        prob.Sigma = B.array([mpmath.mpf(v) if isinstance(v, (str, mpmath.mpf)) else mpmath.mpf(float(v))
                              for v in np.ravel(np.asarray(Sigma, dtype=object))])
        if polish:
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
