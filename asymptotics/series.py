"""Truncated multivariate power series whose coefficients live in a domain.

The matched expansion only ever needs a handful of Taylor coefficients of small
pieces (Robin coefficients, 2x2 solves, ratios). Carrying them as truncated series
and keeping each coefficient in a normal form (:mod:`alys.asymptotics.domains`) keeps every
expression small, where ``series`` of a closed form would expand a large expression and
simplify it afterwards.
"""
from __future__ import annotations

import itertools

import sympy as sp

from .domains import Expressions

__all__ = ["Series"]

#: Default domain: SymPy expressions in ``cancel`` normal form.
CANCELLED = Expressions(sp.cancel)


class Series:
    """Truncated power series ``sum_m c_m x^m`` in variables with integer weights.

    Parameters
    ----------
    terms : dict
        Exponent tuple -> SymPy coefficient.
    weights : tuple of int
        Weight of each variable; a monomial ``x^m`` has weight ``sum(m_i w_i)``.
    order : int
        Monomials of weight above ``order`` are dropped.
    domain : Expressions or RationalFunctions, optional
        Where the coefficients live; its ``norm`` is applied to every coefficient a
        product or quotient creates (default: expressions normalised by ``cancel``).
    """

    __slots__ = ("terms", "weights", "order", "domain")

    def __init__(self, terms, weights, order, domain=CANCELLED):
        self.weights, self.order, self.domain = tuple(weights), int(order), domain
        self.terms = {m: c for m, c in terms.items() if c != 0 and self.weight(m) <= self.order}

    def weight(self, m):
        return sum(e * w for e, w in zip(m, self.weights))

    # -- construction ---------------------------------------------------------------
    def _like(self, terms):
        return Series(terms, self.weights, self.order, self.domain)

    def const(self, value):
        """The constant ``value`` in the same algebra."""
        return self._like({(0,) * len(self.weights): self.domain.from_expr(value)})

    @classmethod
    def variable(cls, index, weights, order, domain=CANCELLED):
        m = tuple(int(i == index) for i in range(len(weights)))
        return cls({m: domain.one}, weights, order, domain)

    def _coerce(self, other):
        return other if isinstance(other, Series) else self.const(other)

    # -- access ---------------------------------------------------------------------
    def __getitem__(self, m):
        if isinstance(m, int):
            m = (m,)
        return self.terms.get(tuple(m), self.domain.zero)

    @property
    def constant(self):
        return self[(0,) * len(self.weights)]

    def monomials(self):
        """Monomials up to ``order``, by increasing weight (the order of solution)."""
        ranges = [range(self.order // w + 1) for w in self.weights]
        out = [m for m in itertools.product(*ranges) if self.weight(m) <= self.order]
        return sorted(out, key=lambda m: (self.weight(m), m))

    def map(self, fn, domain=None):
        """Apply ``fn`` to every coefficient (e.g. a substitution or an expectation).

        ``domain`` is the domain of the results when it differs from this series' own.
        """
        return Series({m: fn(c) for m, c in self.terms.items()}, self.weights, self.order,
                      self.domain if domain is None else domain)

    def subs(self, *args):
        return self.map(lambda c: c.subs(*args))

    def diff(self, x):
        return self.map(lambda c: sp.diff(c, x))

    def truncate(self, order):
        return Series(self.terms, self.weights, order, self.domain)

    # -- arithmetic -----------------------------------------------------------------
    def __add__(self, other):
        other = self._coerce(other)
        terms = dict(self.terms)
        for m, c in other.terms.items():
            terms[m] = terms.get(m, 0) + c
        return self._like(terms)

    __radd__ = __add__

    def __neg__(self):
        return self._like({m: -c for m, c in self.terms.items()})

    def __sub__(self, other):
        return self + (-self._coerce(other))

    def __rsub__(self, other):
        return self._coerce(other) - self

    def __mul__(self, other):
        if not isinstance(other, Series):
            other = self.domain.from_expr(other)
            return self._like({m: self.domain.norm(c * other) for m, c in self.terms.items()})
        terms = {}
        for (m1, c1), (m2, c2) in itertools.product(self.terms.items(), other.terms.items()):
            m = tuple(a + b for a, b in zip(m1, m2))
            if self.weight(m) <= self.order:
                terms[m] = terms.get(m, 0) + c1 * c2
        return self._like({m: self.domain.norm(c) for m, c in terms.items()})

    __rmul__ = __mul__

    def reciprocal(self):
        """``1/self``; needs a non-zero constant term."""
        return self.const(1) / self

    def __truediv__(self, other):
        """Quotient by long division, one monomial at a time (no powers of the divisor).

        ``q_m = (n_m - sum_{b != 0} d_b q_{m-b}) / d_0``: each coefficient is normalised
        once, where ``self * (1/other)`` would normalise large products.
        """
        if not isinstance(other, Series):
            return self * (1 / self.domain.from_expr(other))
        d0 = other.constant
        if d0 == 0:
            raise ZeroDivisionError("division by a series without constant term")
        q = {}
        for m in self.monomials():
            acc = self[m]
            for b, db in other.terms.items():
                rest = tuple(x - y for x, y in zip(m, b))
                if any(b) and min(rest) >= 0 and rest in q:
                    acc -= db * q[rest]
            if acc != 0:
                q[m] = self.domain.norm(acc / d0)
        return self._like(q)

    def __rtruediv__(self, other):
        return self.reciprocal() * other

    def __pow__(self, k):
        out = self.const(1)
        for _ in range(int(k)):
            out = out * self
        return out

    def as_expr(self, symbols):
        """The truncated sum as a SymPy expression in ``symbols``."""
        return sp.Add(*[c * sp.Mul(*[x ** e for x, e in zip(symbols, m)])
                        for m, c in self.terms.items()])

    def __repr__(self):
        return f"Series({self.terms!r}, weights={self.weights}, order={self.order})"
