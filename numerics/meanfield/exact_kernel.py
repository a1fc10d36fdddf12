"""The exact solver's kernel: numeric backends and the unit-source response of one slice.

The backends run the same formulas on float64, longdouble (x87 extended, 64-bit mantissa) or
mpmath object arrays; the phi-functions ``(1 - e^-x)/x``, ... use Taylor series below
``x = 1`` so that nothing cancels, and every exponential is scaled (argument ``<= 0``). The
physics and the names are those of :mod:`.exact` (its docstring).
"""
from __future__ import annotations

import math
from fractions import Fraction
from functools import lru_cache

import mpmath
import numpy as np

from alys.core.model import to_mpf

__all__ = ["unit_source", "LONG_EPS"]

#: Below this argument the phi-functions use their Taylor series.
_SERIES_BELOW = 1.0
_EPS = np.finfo(float).eps

# --------------------------------------------------------------------------- backends

class _Float:
    """float64 numpy backend."""

    name = "float64"
    exp, expm1, sqrt, log = np.exp, np.expm1, np.sqrt, np.log
    dps = None
    dtype = float
    eps = _EPS
    terms = 22      # series length for x < 1: the first neglected term is below 1e-21

    @staticmethod
    def array(x):
        return np.asarray(x, dtype=float)

    @staticmethod
    def const(x):
        return float(x)


def _to_long(v):
    """An exact number (SymPy, Fraction, mpf, float) as np.longdouble, correctly rounded."""
    if isinstance(v, (float, int, np.floating)):
        return np.longdouble(v)
    with mpmath.workdps(30):
        if isinstance(v, Fraction):
            v = mpmath.mpf(v.numerator) / v.denominator
        return np.longdouble(mpmath.nstr(v if isinstance(v, mpmath.mpf) else to_mpf(v), 25))


class _Long:
    """x87 extended precision (``np.longdouble``, 64-bit mantissa) on numpy arrays: the same
    vectorised formulas as float64 with 2000 times smaller round-off, at about twice the cost.
    The rung between float64 and mpmath (:data:`LONG_EPS`; only where longdouble is wider)."""

    name = "longdouble"
    exp, expm1, sqrt, log = np.exp, np.expm1, np.sqrt, np.log
    dps = None
    dtype = np.longdouble
    eps = float(np.finfo(np.longdouble).eps)
    terms = 26

    @staticmethod
    def array(x):
        return np.asarray(x, dtype=np.longdouble)

    @staticmethod
    def const(x):
        return _to_long(x)


#: Round-off unit of the longdouble rung; None where longdouble is float64 (the rung is skipped).
LONG_EPS = _Long.eps if _Long.eps < 1e-18 else None


class _Mp:
    """mpmath backend on numpy object arrays (the same formulas, any precision)."""

    exp = staticmethod(np.frompyfunc(mpmath.exp, 1, 1))
    expm1 = staticmethod(np.frompyfunc(mpmath.expm1, 1, 1))
    sqrt = staticmethod(np.frompyfunc(mpmath.sqrt, 1, 1))
    log = staticmethod(np.frompyfunc(mpmath.log, 1, 1))

    dtype = object

    def __init__(self, dps):
        self.dps = int(dps)
        self.name = f"mp{self.dps}"
        self.eps = 10.0 ** -self.dps
        self.terms = _terms(self.dps)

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
def _coefficients(kinds, terms, dps, dtype=float):
    """Series coefficients of ``kinds`` as a (terms, len(kinds), 1, ...) array."""
    rows = [[_series(k, terms)[j] for k in kinds] for j in range(terms)]
    if dps is None:
        return np.array([[_to_long(c) if dtype is np.longdouble else float(c) for c in row] for row in rows],
                        dtype=dtype)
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


def _truncation(x_max, terms):
    """Series length at arguments ``<= x_max``: the fewest terms whose first neglected one,
    ``x_max**n / n!``, is no larger than at ``x = 1`` with all ``terms`` (the bound the full
    length guarantees on the whole range; a narrow Delta or a small Sigma/D needs a few)."""
    if x_max <= 0:
        return 1
    bound = -math.lgamma(terms + 1)
    log_x = math.log(x_max)
    for n in range(1, terms):
        if n * log_x - math.lgamma(n + 1) <= bound:
            return n
    return terms


def _phis(x, B, *kinds):
    """``phi1 = (1-e^-x)/x``, ``phi2 = (1-phi1)/x``, ``chi1 = phi1-phi2``,
    ``chi2 = (chi1 - e^-x/2)/x`` and ``chi3 = (1/2 - chi1)/x`` for ``x >= 0``,
    the requested ``kinds`` at once (one Horner pass over their stacked series)."""
    small = np.asarray(x < _SERIES_BELOW)    # a 0-d array for scalar mpf arguments too
    out_small = out_large = None
    if small.any():
        terms = _truncation(float(np.max(np.where(small, x, 0 * x))), B.terms)
        coef = _coefficients(kinds, B.terms, B.dps, B.dtype)[:terms]
        coef = coef.reshape((terms, len(kinds)) + (1,) * np.ndim(x))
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
