"""Coefficient domains of :class:`alys.asymptotics.series.Series`: where the normal form lives.

A domain turns SymPy expressions into coefficients (``from_expr``), normalises what the
series arithmetic produces (``norm``), differentiates in ``u`` (``ddu``) and gives the
coefficients back as SymPy expressions (``to_expr``). Two are used:

:class:`RationalFunctions`
    The field ``QQ(u, Z_1, ..., Z_n)`` (``epsilon`` for ``u`` above alpha_c) of SymPy's
    sparse polynomials. Once the
    exponentials ``exp(u x)`` are named ``Z_x`` (:class:`alys.asymptotics.renewal.Exponentials`),
    every coefficient for point-mass distributions is a rational function of these
    symbols. Field elements stay reduced fractions of expanded polynomials through every
    product, so nothing is converted back and forth between expression trees and
    polynomials, which is where ``cancel`` on expressions spends its time. The
    arithmetic is exact over QQ: the values are those of the ``cancel`` normal form.
:class:`Expressions`
    Plain SymPy expressions normalised by a function (``cancel``, ``expand``). Needed
    where coefficients are not rational functions, e.g. integrals over a Uniform rho
    left for quadrature, and for series of placeholder symbols.
"""
from __future__ import annotations

import math

import sympy as sp
from sympy.polys.fields import FracElement, FracField

__all__ = ["Expressions", "RationalFunctions", "simplest"]


def simplest(value):
    """``value`` as an exact SymPy number: itself when it is Rational, else ``nsimplify(value)``.

    ``nsimplify`` must not see a Rational: SymPy 1.14 turns ``3211/20000`` into a product
    of fractional powers 4.8e-19 below it (found by the property suite). Nor is its answer
    taken unchecked: it guesses at float precision, and turned the viscosity at
    alpha = 1e10 (1.0000000000000001667, with radicals of 11 digits) into 0. A guess that
    differs from ``value`` at 50 digits is dropped and ``value`` kept.
    """
    if getattr(value, "is_Rational", False):
        return value
    guess = sp.nsimplify(value)
    if guess == value:
        return guess
    a, b = sp.N(value, 50), sp.N(guess, 50)
    return guess if abs(a - b) <= sp.Float(10, 50) ** -45 * max(abs(a), abs(b), sp.Float(10, 50) ** -300) else value


def as_basic(x):
    """``x`` as a SymPy object: Python numbers are converted, text is refused (never parsed)."""
    if isinstance(x, sp.Basic):
        return x
    if hasattr(x, "_sympy_"):          # the model's exact rationals
        return x._sympy_()
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError(f"expected a SymPy object or a number, got {type(x).__name__}")
    return sp.Integer(x) if isinstance(x, int) else sp.Float(x)


class Expressions:
    """SymPy expressions; ``norm`` is applied to every product and quotient coefficient.

    Parameters
    ----------
    norm : callable
        Normal form of an expression (``sympy.cancel`` by default).
    exponentials : Exponentials, optional
        Needed by :meth:`ddu` (``dZ_x/du = x Z_x``).
    """

    def __init__(self, norm=sp.cancel, exponentials=None):
        self.norm, self.exponentials = norm, exponentials
        self.zero, self.one = sp.Integer(0), sp.Integer(1)

    def from_expr(self, expr):
        return self.norm(as_basic(expr))

    def to_expr(self, coefficient):
        return coefficient

    def ddu(self, coefficient, reduce=True):
        """``d/du`` with ``dZ_x/du = x Z_x`` (``reduce`` is for the field's sake)."""
        return self.exponentials.diff(coefficient)


class RationalFunctions:
    """The rational-function field in the exact variables and the exponential symbols.

    Parameters
    ----------
    variables : tuple of Symbol
        The symbols kept exact in the frame (``u`` below alpha_c, ``epsilon`` above); the
        first one, if it is ``u``, is the one :meth:`ddu` differentiates in.
    exponentials : Exponentials
        Its ``symbols`` (``x -> Z_x``) must already name every exponential that will occur.

    Notes
    -----
    The field is built over ZZ: the fractions of integer polynomials are the same field
    as over QQ, and integer coefficients avoid SymPy's pure-Python rationals (without
    gmpy2 they were a third of the time of the series products).
    """

    def __init__(self, variables, exponentials):
        self.exponentials = exponentials
        rates = list(exponentials.symbols.items())                 # (x, Z_x)
        variables = tuple(variables)
        self.field = FracField(variables + tuple(Z for _, Z in rates), sp.ZZ)
        gens = self.field.gens
        self._u = gens[0] if variables and variables[0].name == "u" else None
        self._rates = [(self.field(x), gens[len(variables) + i]) for i, (x, _) in enumerate(rates)]
        self.zero, self.one = self.field.zero, self.field.one

    def from_expr(self, expr):
        """The field element of a rational expression (ValueError if it is not one).

        Terms are grouped by denominator and each group is reduced once: the averages are
        sums of many terms over a few denominators (``Z_c - 1/Z_c``, powers of ``u``),
        where adding term by term would take a gcd per term.
        """
        if isinstance(expr, FracElement):
            return expr
        groups = {}
        for term in sp.Add.make_args(as_basic(expr)):
            numer, denom = term.as_numer_denom()
            groups.setdefault(denom, []).append(numer)
        ring, out = self.field.ring, self.zero
        for denom, numers in groups.items():
            out = out + self.field.new(ring.from_expr(sp.Add(*numers)), ring.from_expr(denom))
        return out

    @staticmethod
    def norm(coefficient):
        return coefficient                      # field elements are always reduced

    @staticmethod
    def to_expr(coefficient):
        return coefficient.as_expr()

    def ddu(self, coefficient, reduce=True):
        """``d/du`` with ``dZ_x/du = x Z_x``.

        With ``reduce=False`` the quotient rule ``(n' d - n d')/d^2`` is returned without
        its gcd: the same value, for pieces that are only composed into an expression.
        """
        if reduce:
            out = coefficient.diff(self._u) if self._u is not None else self.zero
            for x, Z in self._rates:
                out = out + coefficient.diff(Z) * Z * x
            return out
        scale = math.lcm(*[int(x.denom.LC) for x, _ in self._rates], 1)

        def scaled_derivative(p):              # scale * dp/du, integer coefficients
            out = p.diff(self._u.numer) * scale if self._u is not None else p.ring.zero
            for x, Z in self._rates:
                out += p.diff(Z.numer) * Z.numer * (int(x.numer.LC) * scale // int(x.denom.LC))
            return out
        n, d = coefficient.numer, coefficient.denom
        return coefficient.raw_new(scaled_derivative(n) * d - n * scaled_derivative(d), d * d * scale)
