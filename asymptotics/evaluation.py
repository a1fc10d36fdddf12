"""Evaluating closed forms of ``u``: exact to any precision near alpha_c, float64 where it is safe."""
from __future__ import annotations

import math

import mpmath
import numpy as np
import sympy as sp

from alys.core.model import to_mpf

from .domains import as_basic
from .renewal import u

__all__ = ["precise", "float64_range", "FLOAT64_RTOL", "mpf"]


def mpf(x):
    """mpmath view of a closed form or of a value already evaluated (float, mpf)."""
    if isinstance(x, (float, mpmath.mpf)):
        return mpmath.mpf(x)
    return to_mpf(as_basic(x))


def precise(expr):
    """``f(x, dps)``: the closed form ``expr(u)`` at ``u = x`` correct to ``dps`` digits.

    The closed forms are rational functions of ``u`` and ``exp(u x)`` whose numerator and
    denominator both vanish to high order as ``u -> 0`` (alpha -> alpha_c): at a fixed
    working precision the result silently loses every digit, or divides by an exact zero,
    and the garbage can even repeat from one precision to the next (both parts are then
    small multiples of the last bit). So the form is evaluated in interval arithmetic
    (``mpmath.iv``), doubling the precision until the enclosure is ``dps + 1`` digits wide.
    Forms holding integrals (quadrature over a continuous rho) cannot run on intervals;
    they are accepted when three successive precisions agree.
    """
    if expr.has(sp.Integral):
        fn = sp.lambdify(u, expr, "mpmath")

        def evaluate(x, dps):
            x, work, vals = mpmath.mpf(x), dps + 10, []
            while work <= 64 * (dps + 10):
                with mpmath.workdps(work):
                    vals.append(fn(x))
                    if len(vals) >= 3 and all(abs(v - vals[-1]) <= abs(vals[-1]) * mpmath.mpf(10) ** (-dps - 2)
                                              for v in vals[-3:-1]):
                        with mpmath.workdps(dps):
                            return +vals[-1]
                work *= 2
            raise ArithmeticError(f"closed form not resolved at u = {x} with {work // 2} digits")
        return evaluate
    iv = mpmath.iv
    fn = sp.lambdify(u, expr, [{"exp": iv.exp, "sqrt": iv.sqrt, "mpf": iv.mpf}, "mpmath"])

    def evaluate(x, dps):
        work, old = dps + 10, iv.dps
        try:
            while work <= 64 * (dps + 10):
                iv.dps = work
                try:
                    r = fn(iv.mpf(x))
                except ZeroDivisionError:
                    r = None
                if r is not None and not isinstance(r, iv.mpf):      # a constant form
                    return mpmath.mpf(r)
                if r is not None:
                    with mpmath.workdps(work):
                        a, b = (mpmath.mpf(e) for e in r._mpi_)      # the enclosure's endpoints
                        if mpmath.isfinite(a) and mpmath.isfinite(b) and \
                                b - a <= abs(a + b) / 2 * mpmath.mpf(10) ** (-dps - 1):
                            mid = (a + b) / 2
                            with mpmath.workdps(dps):
                                return +mid
                work *= 2
        finally:
            iv.dps = old
        raise ArithmeticError(f"closed form not resolved at u = {x} with {work // 2} digits")
    return evaluate


#: Relative accuracy the float64 evaluators guarantee (mpmath takes over where they cannot).
FLOAT64_RTOL = 1e-12


def float64_range(np_fn, precise, grid=np.logspace(-4, 3, 36)):
    """The interval of ``u`` in which the float64 form meets :data:`FLOAT64_RTOL`.

    Below it the terms cancel (alpha -> alpha_c): the error grows like a power of
    ``1/u``, so the largest failing grid point, plus one grid step of margin, bounds the
    region handed to mpmath. Above it some ``exp(u x)`` product overflows (alpha -> 0),
    which can give a finite wrong value as well as inf or NaN; the first overflow is
    located by bisection among ``u >= 1``, overflow being monotonic in ``u``.
    """
    def overflows(x):
        with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
            try:
                return not np.isfinite(float(np_fn(np.float64(x))))
            except (FloatingPointError, OverflowError, ZeroDivisionError):
                return True
    over = np.array([g >= 1 and overflows(g) for g in grid])   # below 1 a failure is cancellation
    hi = math.inf
    if over.any():
        k = int(np.argmax(over))
        a, b = (float(grid[k - 1]) if k else 0.0), float(grid[k])
        for _ in range(50):
            m = (a + b) / 2
            a, b = (a, m) if overflows(m) else (m, b)
        hi, grid = a, grid[:k]
    with np.errstate(all="ignore"):
        f64 = np.asarray(np_fn(grid), dtype=float) * np.ones_like(grid)
    ref = np.array([float(precise(g, 20)) for g in grid])
    bad = ~(np.abs(f64 - ref) <= FLOAT64_RTOL * np.abs(ref))
    if not bad.any():
        return 0.0, hi
    k = int(np.nonzero(bad)[0].max())
    return (float(grid[k + 2]), hi) if k + 2 < len(grid) else (math.inf, math.inf)
