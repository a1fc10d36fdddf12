"""One description of an ALYS mean-field model, shared by the symbolic and numeric sides.

The steady state of eq. (2) of Agoritsas & Martens depends on

* the closure coefficient ``alpha`` (``D = alpha * Gamma``),
* the a-priori yield-threshold distribution ``rho(sigma_c)`` (``thresholds``),
* the residual-stress distribution ``Delta_+(sigma)`` after a yield at ``+sigma_c``
  (``residual``); ``Delta_-(sigma) = Delta_+(-sigma)``,
* the effective laws ``G0(gammadot) = g0 gammadot**psi1`` and
  ``tau(gammadot) = tau0 gammadot**(-psi2)``, through ``Sigma = G0 gammadot tau``.

Every parameter is stored exactly, as a SymPy number (decimals become Rationals:
``0.1 -> 1/10``). Numeric code asks for float or mpmath views.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from functools import lru_cache

import mpmath
import numpy as np
import sympy as sp

__all__ = [
    "exact", "Distribution", "Dirac", "Discrete", "Uniform", "parse_spec",
    "Laws", "Model",
]

#: Tolerance on the sum of weights given as floats (they are renormalised exactly).
WEIGHT_SUM_TOL = 1e-12


def exact(value, name):
    """Convert ``value`` to an exact SymPy number, naming ``name`` in errors.

    Floats are read through their shortest decimal repr, so ``0.1`` becomes ``1/10``.
    Strings may be decimals or fractions (``"1/3"``).
    """
    if isinstance(value, sp.Basic):
        out = value
    elif isinstance(value, bool):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    elif isinstance(value, (int, np.integer)):
        out = sp.Integer(int(value))
    elif isinstance(value, Fraction):
        out = sp.Rational(value.numerator, value.denominator)
    elif isinstance(value, (float, np.floating)):
        if not math.isfinite(float(value)):
            raise ValueError(f"{name} must be finite, got {value!r}")
        out = sp.Rational(repr(float(value)))
    elif isinstance(value, mpmath.mpf):
        return exact(mpmath.nstr(value, mpmath.mp.dps, min_fixed=-1e9, max_fixed=1e9), name)
    elif isinstance(value, str):
        try:
            out = sp.Rational(value.strip())
        except (TypeError, ValueError, sp.SympifyError):
            raise ValueError(f"{name} must be a number, got {value!r}") from None
    else:
        raise ValueError(f"{name} must be a real number, got {value!r}")
    if not (out.is_real and out.is_finite):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    return out


def _mp(x):
    """mpmath view of an exact number at the current working precision."""
    if x.is_Rational:
        return mpmath.mpf(int(x.p)) / int(x.q)
    return mpmath.mpf(str(sp.N(x, mpmath.mp.dps + 10)))


class Distribution:
    """A probability distribution on the stress axis.

    Subclasses are frozen dataclasses with exact parameters. They give the exact
    form (``expect``), a quadrature rule (``nodes``) and a CLI spec (``spec``).
    """

    #: True when the distribution is a finite sum of point masses.
    atomic = True

    @property
    def support(self):
        """Exact ``(lo, hi)`` of the support."""
        raise NotImplementedError

    def atoms(self):
        """Exact ``(values, weights)`` of a point-mass distribution."""
        raise TypeError(f"{type(self).__name__} is not a point-mass distribution")

    def nodes(self, n=None, dps=None):
        """Quadrature rule ``(points, weights)`` for expectations.

        Point masses give their atoms exactly (``n`` ignored); continuous
        distributions give an ``n``-point Gauss-Legendre rule. With ``dps`` the
        arrays hold mpmath numbers at that precision, otherwise float64.
        """
        values, weights = self.atoms()
        if dps is None:
            return (np.array([float(v) for v in values]), np.array([float(w) for w in weights]))
        with mpmath.workdps(dps):
            return [_mp(v) for v in values], [_mp(w) for w in weights]

    def expect(self, f):
        """Exact expectation ``E[f(X)]`` of a SymPy-callable ``f``."""
        values, weights = self.atoms()
        return sp.Add(*[w * f(v) for v, w in zip(values, weights)])

    def mirror(self):
        """The distribution of ``-X``."""
        raise NotImplementedError

    def spec(self):
        """The CLI spec string, e.g. ``dirac:0``."""
        raise NotImplementedError


def _fmt(x):
    return str(x) if x.is_Integer else str(float(x)) if sp.Rational(repr(float(x))) == x else str(x)


@dataclass(frozen=True)
class Dirac(Distribution):
    """Point mass at ``x``."""

    x: object = 0

    def __post_init__(self):
        object.__setattr__(self, "x", exact(self.x, "Dirac position x"))

    @property
    def support(self):
        return (self.x, self.x)

    def atoms(self):
        return (self.x,), (sp.Integer(1),)

    def mirror(self):
        return Dirac(-self.x)

    def spec(self):
        return f"dirac:{_fmt(self.x)}"


@dataclass(frozen=True)
class Discrete(Distribution):
    """Point masses ``weights`` at ``values``; weights are >= 0 and sum to 1."""

    values: tuple = ()
    weights: tuple = ()

    def __post_init__(self):
        values = tuple(exact(v, f"Discrete values[{i}]") for i, v in enumerate(self.values))
        weights = tuple(exact(w, f"Discrete weights[{i}]") for i, w in enumerate(self.weights))
        if not values:
            raise ValueError("Discrete values must be non-empty")
        if len(values) != len(weights):
            raise ValueError(f"Discrete weights must match values in length "
                             f"({len(weights)} weights for {len(values)} values)")
        for i, w in enumerate(weights):
            if w < 0:
                raise ValueError(f"Discrete weights[{i}] must be >= 0, got {w}")
        total = sp.Add(*weights)
        if abs(float(total) - 1.0) > WEIGHT_SUM_TOL:
            raise ValueError(f"Discrete weights must sum to 1 (within {WEIGHT_SUM_TOL:g}), "
                             f"got {float(total):.15g}")
        if len(set(values)) != len(values):
            raise ValueError("Discrete values must be distinct")
        order = sorted(range(len(values)), key=lambda i: values[i])
        object.__setattr__(self, "values", tuple(values[i] for i in order))
        object.__setattr__(self, "weights", tuple(weights[i] / total for i in order))

    @property
    def support(self):
        return (self.values[0], self.values[-1])

    def atoms(self):
        return self.values, self.weights

    def mirror(self):
        return Discrete(tuple(-v for v in self.values), self.weights)

    def spec(self):
        return "discrete:" + ",".join(f"{_fmt(v)}@{_fmt(w)}" for v, w in zip(self.values, self.weights))


@lru_cache(maxsize=64)
def _gauss_legendre(n, dps):
    """Gauss-Legendre nodes and weights on [-1, 1] (mpmath for dps, else numpy)."""
    if dps is None:
        return np.polynomial.legendre.leggauss(n)
    with mpmath.workdps(dps + 10):
        xs, ws = [], []
        for k in range(1, n + 1):
            x = mpmath.cos(mpmath.pi * (k - mpmath.mpf(1) / 4) / (n + mpmath.mpf(1) / 2))
            for _ in range(100):
                p0, p1 = mpmath.mpf(1), x
                for j in range(2, n + 1):
                    p0, p1 = p1, ((2 * j - 1) * x * p1 - (j - 1) * p0) / j
                dp = n * (x * p1 - p0) / (x * x - 1)
                dx = p1 / dp
                x -= dx
                if abs(dx) < mpmath.mpf(10) ** (-(dps + 8)):
                    break
            xs.append(x)
            ws.append(2 / ((1 - x * x) * dp * dp))
        return tuple(xs[::-1]), tuple(ws[::-1])


@dataclass(frozen=True)
class Uniform(Distribution):
    """Uniform density on ``[a, b]`` with ``a < b``."""

    a: object = 0
    b: object = 1
    atomic = False

    def __post_init__(self):
        a, b = exact(self.a, "Uniform lower bound a"), exact(self.b, "Uniform upper bound b")
        if not a < b:
            raise ValueError(f"Uniform bounds must satisfy a < b, got a={a}, b={b}")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)

    @property
    def support(self):
        return (self.a, self.b)

    def nodes(self, n=None, dps=None):
        n = 32 if n is None else int(n)
        x, w = _gauss_legendre(n, dps)
        if dps is None:
            a, b = float(self.a), float(self.b)
            return 0.5 * (b - a) * x + 0.5 * (a + b), 0.5 * w
        with mpmath.workdps(dps):
            a, b = _mp(self.a), _mp(self.b)
            return [(b - a) / 2 * xi + (a + b) / 2 for xi in x], [wi / 2 for wi in w]

    def expect(self, f):
        x = sp.Dummy("x", real=True)
        return sp.integrate(f(x), (x, self.a, self.b), conds="none") / (self.b - self.a)

    def mirror(self):
        return Uniform(-self.b, -self.a)

    def spec(self):
        return f"uniform:{_fmt(self.a)},{_fmt(self.b)}"


def parse_spec(text, name):
    """Parse a CLI distribution spec: ``dirac:X``, ``uniform:A,B`` or ``discrete:V1@W1,V2@W2``.

    ``name`` (for example ``--residual``) is named in every error.
    """
    kind, sep, body = str(text).partition(":")
    kind = kind.strip().lower()
    try:
        if not sep:
            raise ValueError("missing ':'")
        if kind == "dirac":
            return Dirac(body)
        if kind == "uniform":
            a, b = body.split(",")
            return Uniform(a, b)
        if kind == "discrete":
            pairs = [item.split("@") for item in body.split(",")]
            if any(len(p) != 2 for p in pairs):
                raise ValueError("each atom must be VALUE@WEIGHT")
            return Discrete([p[0] for p in pairs], [p[1] for p in pairs])
        extra = _EXTRA_SPECS.get(kind)
        if extra is not None:
            return extra(body)
        raise ValueError(f"unknown kind {kind!r}")
    except ValueError as err:
        kinds = ", ".join(["dirac:X", "uniform:A,B", "discrete:V1@W1,V2@W2,..."]
                          + [f"{k}:..." for k in _EXTRA_SPECS])
        raise ValueError(f"{name} {text!r}: {err} (expected {kinds})") from None


#: Further spec kinds registered by distributions defined elsewhere: kind -> parser(body).
_EXTRA_SPECS = {}


@dataclass(frozen=True)
class Laws:
    """Effective rate laws ``G0 = g0 gammadot**psi1`` and ``tau = tau0 gammadot**(-psi2)``.

    Then ``Sigma = G0 gammadot tau = g0 tau0 gammadot**(1 + psi1 - psi2)``.
    """

    g0: object = 1
    psi1: object = 0
    tau0: object = 1
    psi2: object = 0

    def __post_init__(self):
        for name in ("g0", "psi1", "tau0", "psi2"):
            object.__setattr__(self, name, exact(getattr(self, name), name))
        for name in ("g0", "tau0"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")

    @property
    def sigma_exponent(self):
        """Exponent ``1 + psi1 - psi2`` of ``Sigma`` in ``gammadot``."""
        return 1 + self.psi1 - self.psi2

    def G0(self, gammadot):
        return float(self.g0) * np.asarray(gammadot, float) ** float(self.psi1)

    def tau(self, gammadot):
        return float(self.tau0) * np.asarray(gammadot, float) ** (-float(self.psi2))

    def Sigma(self, gammadot):
        """``Sigma(gammadot)``; ``gammadot`` must be > 0."""
        gammadot = _check_positive(gammadot, "gammadot")
        return float(self.g0 * self.tau0) * gammadot ** float(self.sigma_exponent)

    def gammadot(self, Sigma):
        """Invert ``Sigma(gammadot)``; needs ``1 + psi1 - psi2 > 0``."""
        Sigma = _check_positive(Sigma, "Sigma")
        e = float(self.sigma_exponent)
        if e <= 0:
            raise ValueError(f"1 + psi1 - psi2 must be > 0 to invert Sigma(gammadot), got {e:g}")
        return (Sigma / float(self.g0 * self.tau0)) ** (1.0 / e)


def _check_positive(x, name):
    x = np.asarray(x, dtype=float)
    if np.isnan(x).any():
        raise ValueError(f"{name} must not be NaN")
    if (x <= 0).any() or np.isinf(x).any():
        raise ValueError(f"{name} must be finite and > 0, got {x[(x <= 0) | np.isinf(x)].ravel()[0]:g}")
    return x


@dataclass(frozen=True)
class Model:
    """An ALYS mean-field model, eq. (2) of the paper.

    Parameters
    ----------
    alpha : number
        Closure coefficient in ``D = alpha * Gamma``; ``alpha > 0``.
    thresholds : Distribution
        Yield-threshold distribution ``rho(sigma_c)`` with support in ``(0, inf)``.
    residual : Distribution
        Residual stress ``Delta_+`` after a yield at ``+sigma_c``; its support must lie
        inside ``|sigma| < sigma_c_min``. ``Dirac(0)`` is full relaxation.
    laws : Laws
        Rate dependence of ``G0`` and ``tau``.

    Examples
    --------
    >>> Model(0.3)                      # Hebraud-Lequeux, sigma_c = 1, full relaxation
    Model(alpha=3/10, thresholds=Dirac(x=1), residual=Dirac(x=0), laws=Laws(g0=1, psi1=0, tau0=1, psi2=0))
    """

    alpha: object
    thresholds: Distribution = field(default_factory=lambda: Dirac(1))
    residual: Distribution = field(default_factory=lambda: Dirac(0))
    laws: Laws = field(default_factory=Laws)

    def __post_init__(self):
        alpha = exact(self.alpha, "alpha")
        if not alpha > 0:
            raise ValueError(f"alpha must be > 0, got {alpha}")
        object.__setattr__(self, "alpha", alpha)
        for name in ("thresholds", "residual"):
            if not isinstance(getattr(self, name), Distribution):
                raise ValueError(f"{name} must be a Distribution, got {getattr(self, name)!r}")
        if not isinstance(self.laws, Laws):
            raise ValueError(f"laws must be a Laws instance, got {self.laws!r}")
        lo, hi = self.thresholds.support
        if not lo > 0:
            raise ValueError(f"thresholds must be > 0, got support starting at {lo}")
        rlo, rhi = self.residual.support
        if not (-lo < rlo and rhi < lo):
            raise ValueError(f"residual support [{rlo}, {rhi}] must lie inside "
                             f"|sigma| < sigma_c_min = {lo}")

    @property
    def sigma_c_min(self):
        return self.thresholds.support[0]

    def replace(self, **changes):
        """A copy with some fields changed (validated again)."""
        fields = dict(alpha=self.alpha, thresholds=self.thresholds, residual=self.residual,
                      laws=self.laws)
        fields.update(changes)
        return Model(**fields)

    def key(self):
        """A stable string that identifies the model (used as cache key)."""
        law = self.laws
        return (f"alpha={self.alpha};thresholds={self.thresholds.spec()};"
                f"residual={self.residual.spec()};g0={law.g0};psi1={law.psi1};"
                f"tau0={law.tau0};psi2={law.psi2}")

    def to_dict(self):
        """JSON-ready description (exact values as strings, with float views)."""
        law = self.laws
        return {
            "alpha": str(self.alpha), "alpha_float": float(self.alpha),
            "thresholds": self.thresholds.spec(), "residual": self.residual.spec(),
            "g0": str(law.g0), "psi1": str(law.psi1), "tau0": str(law.tau0), "psi2": str(law.psi2),
        }


# =====================================================================================
# Continuous distributions for the boundary-value solver (numerics/bvp.py, issue 4).
# Appended section: the classes above are unchanged.
# =====================================================================================

def _finite_bounds(a, b, what):
    a, b = exact(a, f"{what} lower bound a"), exact(b, f"{what} upper bound b")
    if not a < b:
        raise ValueError(f"{what} bounds must satisfy a < b, got a={a}, b={b}")
    return a, b


def _weighted_legendre(lo, hi, density, n, dps):
    """``n``-point Gauss-Legendre rule on ``[lo, hi]`` weighted by ``density``.

    The weights are renormalised to sum to 1, which makes the rule exact for constants
    (a probability distribution stays one after quadrature).
    """
    n = 32 if n is None else int(n)
    if n < 1:
        raise ValueError(f"quadrature nodes n must be >= 1, got {n}")
    x, w = _gauss_legendre(n, dps)
    if dps is None:
        pts = 0.5 * (hi - lo) * x + 0.5 * (hi + lo)
        wts = 0.5 * (hi - lo) * w * density(pts)
        return pts, wts / wts.sum()
    with mpmath.workdps(dps):
        lo, hi = mpmath.mpf(lo), mpmath.mpf(hi)
        pts = [(hi - lo) / 2 * xi + (hi + lo) / 2 for xi in x]
        wts = [(hi - lo) / 2 * wi * density(p) for p, wi in zip(pts, w)]
        total = mpmath.fsum(wts)
        return pts, [wi / total for wi in wts]


@dataclass(frozen=True)
class Gaussian(Distribution):
    """Normal density of mean ``mu`` and standard deviation ``sd`` truncated to ``[a, b]``.

    Parameters
    ----------
    mu : number
        Mean of the untruncated normal.
    sd : number
        Standard deviation of the untruncated normal, ``sd > 0``.
    a, b : number
        Truncation interval, ``a < b``; it must carry a representable mass
        (``Phi((b-mu)/sd) - Phi((a-mu)/sd) > 1e-300``).

    Notes
    -----
    The density is ``phi((x - mu)/sd) / (sd Z)`` on ``[a, b]`` with the exact mass ``Z``,
    so it is normalised by construction. Quadrature nodes are Gauss-Legendre on
    ``[a, b]`` clipped to ``mu +- k sd`` (``k`` such that the neglected mass is below
    the working precision), with weights renormalised to sum to 1.
    """

    mu: object = 0
    sd: object = 1
    a: object = -1
    b: object = 1
    atomic = False

    def __post_init__(self):
        mu, sd = exact(self.mu, "Gaussian mean mu"), exact(self.sd, "Gaussian sd")
        if not sd > 0:
            raise ValueError(f"Gaussian sd must be > 0, got {sd}")
        a, b = _finite_bounds(self.a, self.b, "Gaussian")
        for name, value in (("mu", mu), ("sd", sd), ("a", a), ("b", b)):
            object.__setattr__(self, name, value)
        mass = self._mass(30)
        if not mass > mpmath.mpf("1e-300"):
            raise ValueError(f"Gaussian truncation [a, b] = [{a}, {b}] carries no representable "
                             f"mass for mu={mu}, sd={sd}")
        object.__setattr__(self, "_mass_float", float(mass))

    def _mass(self, dps):
        with mpmath.workdps(dps):
            mu, sd = _mp(self.mu), _mp(self.sd)
            za, zb = (_mp(self.a) - mu) / sd, (_mp(self.b) - mu) / sd
            return mpmath.ncdf(zb) - mpmath.ncdf(za) if za < 0 else mpmath.ncdf(-za) - mpmath.ncdf(-zb)

    @property
    def support(self):
        return (self.a, self.b)

    def pdf(self, x):
        """float64 density on the support (0 outside), vectorised."""
        x = np.asarray(x, dtype=float)
        mu, sd = float(self.mu), float(self.sd)
        z = self._mass_float
        inside = (x >= float(self.a)) & (x <= float(self.b))
        val = np.exp(-0.5 * ((x - mu) / sd) ** 2) / (sd * math.sqrt(2 * math.pi) * z)
        return np.where(inside, val, 0.0)

    def _window(self, dps):
        k = math.sqrt(2 * math.log(10) * ((dps or 16) + 4)) + 1
        mu, sd = float(self.mu), float(self.sd)
        lo, hi = max(float(self.a), mu - k * sd), min(float(self.b), mu + k * sd)
        return (lo, hi) if lo < hi else (float(self.a), float(self.b))

    def nodes(self, n=None, dps=None):
        lo, hi = self._window(dps)
        if dps is None:
            return _weighted_legendre(lo, hi, self.pdf, n, None)
        with mpmath.workdps(dps):
            mu, sd = _mp(self.mu), _mp(self.sd)
            return _weighted_legendre(lo, hi, lambda x: mpmath.exp(-((x - mu) / sd) ** 2 / 2), n, dps)

    def expect(self, f):
        z = sp.Dummy("z", real=True)
        za, zb = (self.a - self.mu) / self.sd, (self.b - self.mu) / self.sd
        weight = sp.exp(-z ** 2 / 2)
        norm = sp.integrate(weight, (z, za, zb), conds="none")
        return sp.integrate(sp.expand(f(self.mu + self.sd * z)) * weight, (z, za, zb),
                            conds="none") / norm

    def mirror(self):
        return Gaussian(-self.mu, self.sd, -self.b, -self.a)

    def spec(self):
        return f"gaussian:{_fmt(self.mu)},{_fmt(self.sd)},{_fmt(self.a)},{_fmt(self.b)}"


def _parse_gaussian(body):
    parts = body.split(",")
    if len(parts) != 4:
        raise ValueError("gaussian needs MU,SD,A,B")
    return Gaussian(*parts)


_EXTRA_SPECS["gaussian"] = _parse_gaussian


@dataclass(frozen=True)
class Density(Distribution):
    """Any user density on a finite ``support``, given as a SymPy expression or a callable.

    Parameters
    ----------
    expr : sympy expression, str or callable
        Non-negative density up to a constant factor. An expression (or a string SymPy
        can parse) has one free symbol; a callable takes a float array (or an mpmath
        number with ``dps``) and returns values of the same shape. A callable that
        accepts a SymPy symbol is read as an expression. At ``dps`` a numpy-only
        callable is evaluated in float64 (its accuracy limits the rule).
    support : (lo, hi)
        Finite interval, ``lo < hi``.

    Notes
    -----
    Normalisation rule: the density is divided by its integral over the support
    (exact for expressions SymPy integrates, else adaptive mpmath quadrature at 30
    digits), so an unnormalised non-negative function is accepted. A density that is
    negative or non-finite at any of 257 probe points, or whose integral is not
    positive and finite, is rejected with ValueError.
    """

    expr: object = None
    bounds: tuple = (0, 1)
    atomic = False

    def __init__(self, expr, support):
        object.__setattr__(self, "expr", _as_expression(expr))
        if not (isinstance(support, (tuple, list)) and len(support) == 2):
            raise ValueError(f"Density support must be a pair (lo, hi), got {support!r}")
        lo, hi = _finite_bounds(support[0], support[1], "Density support")
        object.__setattr__(self, "bounds", (lo, hi))
        self.__post_init__()

    def __post_init__(self):
        lo, hi = self.bounds
        probe = np.linspace(float(lo), float(hi), 257)
        values = self._raw(probe)
        if not np.all(np.isfinite(values)):
            raise ValueError("Density values must be finite on the support")
        if (values < 0).any():
            bad = probe[values < 0][0]
            raise ValueError(f"Density must be >= 0 on the support, got {values[values < 0][0]:g} "
                             f"at sigma={bad:g}")
        norm = self._norm()
        if not (mpmath.isfinite(norm) and norm > 0):
            raise ValueError(f"Density integral over the support must be positive and finite, got {norm}")
        object.__setattr__(self, "_norm_value", norm)

    @property
    def support(self):
        return self.bounds

    def _symbol(self):
        free = sorted(self.expr.free_symbols, key=str)
        return free[0] if free else sp.Symbol("x")

    def _raw(self, x, dps=None):
        """Unnormalised values: float arrays, or one mpmath number with ``dps``."""
        if isinstance(self.expr, sp.Basic):
            if dps is None:
                f = sp.lambdify(self._symbol(), self.expr, "numpy")
                return np.broadcast_to(np.asarray(f(np.asarray(x, float)), float), np.shape(x)).copy()
            return mpmath.mpf(sp.N(self.expr.subs(self._symbol(), sp.Float(str(x), dps + 5)), dps + 5))
        out = self.expr(x)
        return out if dps is not None else np.asarray(out, float)

    def _norm(self):
        lo, hi = self.bounds
        if isinstance(self.expr, sp.Basic):
            exact_norm = sp.integrate(self.expr, (self._symbol(), lo, hi), conds="none")
            if exact_norm.is_number and not exact_norm.has(sp.Integral):
                with mpmath.workdps(30):
                    return mpmath.mpf(str(sp.N(exact_norm, 30)))
        def integrand(t):
            if isinstance(self.expr, sp.Basic):
                return self._raw(t, 30)
            return mpmath.mpf(float(self._raw(np.array([float(t)]))[0]))

        with mpmath.workdps(30):
            return mpmath.quad(integrand, [_mp(lo), _mp(hi)])

    def pdf(self, x):
        """float64 normalised density on the support (0 outside), vectorised."""
        x = np.asarray(x, dtype=float)
        lo, hi = float(self.bounds[0]), float(self.bounds[1])
        inside = (x >= lo) & (x <= hi)
        return np.where(inside, self._raw(np.clip(x, lo, hi)) / float(self._norm_value), 0.0)

    def nodes(self, n=None, dps=None):
        lo, hi = float(self.bounds[0]), float(self.bounds[1])
        if dps is None:
            return _weighted_legendre(lo, hi, self.pdf, n, None)
        if isinstance(self.expr, sp.Basic):
            return _weighted_legendre(lo, hi, lambda t: self._raw(t, dps), n, dps)
        return _weighted_legendre(lo, hi, self._mp_callable, n, dps)

    def _mp_callable(self, t):
        """A numeric callable at an mpmath point (float accuracy if it is numpy-only)."""
        try:
            return mpmath.mpf(self.expr(t))
        except TypeError:
            return mpmath.mpf(float(self._raw(np.array([float(t)]))[0]))

    def expect(self, f):
        if not isinstance(self.expr, sp.Basic):
            raise TypeError("Density.expect needs a SymPy expression, not a numeric callable")
        x, (lo, hi) = self._symbol(), self.bounds
        norm = sp.integrate(self.expr, (x, lo, hi), conds="none")
        return sp.integrate(f(x) * self.expr, (x, lo, hi), conds="none") / norm

    def mirror(self):
        lo, hi = self.bounds
        if isinstance(self.expr, sp.Basic):
            x = self._symbol()
            return Density(self.expr.subs(x, -x), (-hi, -lo))
        f = self.expr
        return Density(lambda t: f(-t), (-hi, -lo))

    def spec(self):
        lo, hi = self.bounds
        body = str(self.expr) if isinstance(self.expr, sp.Basic) else \
            getattr(self.expr, "__qualname__", type(self.expr).__name__)
        return f"density:{body}@{_fmt(lo)},{_fmt(hi)}"


def _as_expression(expr):
    """A SymPy expression in one symbol, or the numeric callable itself."""
    if isinstance(expr, str):
        try:
            expr = sp.sympify(expr)
        except (sp.SympifyError, SyntaxError, TypeError):
            raise ValueError(f"Density expression {expr!r} cannot be parsed") from None
    if callable(expr) and not isinstance(expr, sp.Basic):
        try:
            trial = expr(sp.Symbol("x", real=True))
        except Exception:   # numeric-only callables (numpy ufuncs, branches) land here
            return expr
        if isinstance(trial, sp.Basic):
            expr = trial
        else:
            return expr
    if not isinstance(expr, sp.Basic):
        raise ValueError(f"Density expr must be a SymPy expression, string or callable, got {expr!r}")
    if len(expr.free_symbols) > 1:
        names = sorted(map(str, expr.free_symbols))
        raise ValueError(f"Density expression must have one free symbol, got {names}")
    return expr


__all__ += ["Gaussian", "Density"]
