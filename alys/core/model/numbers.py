"""Exact numbers: the one reader of user numbers (:func:`exact`) and the one exact -> mpmath view.

A rational parameter is stored as an :class:`ExactRational`, a ``fractions.Fraction``
that SymPy reads as its ``Rational`` (the ``_sympy_`` protocol) and that answers the
few SymPy questions the model asks (``is_Rational``, ``p``, ``q``). So a model given in
decimals needs no SymPy until something symbolic is asked of it: the numeric solvers
run without loading it (``import sympy`` is most of a one-point ``alys flowcurve``).
An irrational SymPy number given by the user (``sqrt(2)``) is kept as it is.
Decimals become rationals (``0.1 -> 1/10``); floats are read through their shortest
repr. Text is read by a strict grammar (ASCII decimal or fraction, bounded exponent),
never by ``sympify``.
"""
from __future__ import annotations

import dataclasses
import math
import re
import sys
from fractions import Fraction

import mpmath
import numpy as np

from alys.core.errors import InputError

__all__ = ["exact", "to_mpf", "spec_number", "MAX_EXPONENT", "ExactRational", "symbolic"]


class ExactRational(Fraction):
    """An exact rational parameter: a Fraction whose arithmetic stays exact and of this type.

    SymPy converts it to ``sympy.Rational`` wherever the two meet (``_sympy_``), so the
    symbolic engine sees the same number it always did.
    """

    __slots__ = ()
    is_Rational = True
    is_number = True
    is_real = True
    is_finite = True
    is_comparable = True

    @property
    def p(self):
        return self.numerator

    @property
    def q(self):
        return self.denominator

    @property
    def is_Integer(self):
        return self.denominator == 1

    @property
    def is_zero(self):
        return self.numerator == 0

    @property
    def is_positive(self):
        return self.numerator > 0

    @property
    def is_negative(self):
        return self.numerator < 0

    def _sympy_(self):
        import sympy as sp
        return sp.Rational(self.numerator, self.denominator)

    def __repr__(self):
        return str(self)

    def __reduce__(self):
        return (type(self), (self.numerator, self.denominator))


def _exact_result(method):
    def wrapped(self, *args):
        out = method(self, *args)
        return ExactRational(out) if type(out) is Fraction else out
    wrapped.__name__ = method.__name__
    return wrapped


for _name in ("__add__", "__radd__", "__sub__", "__rsub__", "__mul__", "__rmul__", "__truediv__",
              "__rtruediv__", "__pow__", "__rpow__", "__neg__", "__pos__", "__abs__", "__mod__", "__rmod__"):
    setattr(ExactRational, _name, _exact_result(getattr(Fraction, _name)))


def _is_sympy(value):
    sp = sys.modules.get("sympy")
    return sp is not None and isinstance(value, sp.Basic)

#: Largest ``|exponent|`` accepted in ``1eN`` (an exact 10**N of a billion digits never returns).
MAX_EXPONENT = 1000
#: Most characters of one number's text (far beyond any physical parameter; Python itself
#: refuses integers of more than 4300 digits).
MAX_DIGITS = 1000

#: An ASCII decimal: sign, digits, optional point, optional exponent. No underscores, no
#: full-width digits, no nan or inf.
_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE]([+-]?\d+))?\Z", re.ASCII)


def _decimal(text, name, original):
    if len(text) > MAX_DIGITS:
        raise InputError(f"{name}: a number of {len(text)} characters, more than the {MAX_DIGITS} one may have")
    match = _DECIMAL.match(text)
    if not match:
        raise InputError(f"{name} must be a number (decimal like 0.25, 1e-3 or a fraction like 1/3), "
                         f"got {original!r}")
    if match.group(1) is not None and abs(int(match.group(1))) > MAX_EXPONENT:
        raise InputError(f"{name}: exponent of {original!r} is outside [-{MAX_EXPONENT}, {MAX_EXPONENT}]")
    return Fraction(text)


def _from_text(text, name):
    body = text.strip()
    num, sep, den = body.partition("/")
    value = _decimal(num.strip(), name, text)
    if sep:
        divisor = _decimal(den.strip(), name, text)
        if divisor == 0:
            raise InputError(f"{name}: division by zero in {text!r}")
        value = value / divisor
    return ExactRational(value)


def exact(value, name):
    """Convert ``value`` to an exact SymPy number, naming ``name`` in errors.

    Parameters
    ----------
    value : int, float, Fraction, str, mpmath.mpf or sympy number
        Floats are read through their shortest decimal repr (``0.1`` -> ``1/10``), SymPy
        Floats through their printed digits; other SymPy numbers (``sqrt(2)``) are kept.
        Strings are ASCII decimals (``"0.25"``, ``"-1e-3"``) or fractions of two of
        them (``"1/3"``), with ``|exponent| <=`` :data:`MAX_EXPONENT`.
    name : str
        The parameter, named in every error.

    Raises
    ------
    InputError
        For booleans, NaN, infinities, underscores (``"1_0"``), non-ASCII digits,
        division by zero, an exponent out of range, or anything that is not a real number.
    """
    if isinstance(value, (bool, np.bool_)):
        raise InputError(f"{name} must be a real number, got the boolean {value!r}")
    if isinstance(value, ExactRational):
        return value
    if _is_sympy(value):
        # a SymPy number stays SymPy (the symbolic view of a model, see :func:`symbolic`)
        out = _from_text(str(value), name)._sympy_() if value.is_Float else value
    elif isinstance(value, (int, np.integer)):
        out = ExactRational(int(value))
    elif isinstance(value, Fraction):
        out = ExactRational(value)
    elif isinstance(value, (float, np.floating)):
        if not math.isfinite(float(value)):
            raise InputError(f"{name} must be finite, got {value!r}")
        out = _from_text(repr(float(value)), name)
    elif isinstance(value, mpmath.mpf):
        if not mpmath.isfinite(value):
            raise InputError(f"{name} must be finite, got {value!r}")
        return exact(mpmath.nstr(value, mpmath.mp.dps, min_fixed=-1e9, max_fixed=1e9), name)
    elif isinstance(value, str):
        out = _from_text(value, name)
    else:
        raise InputError(f"{name} must be a real number, got {value!r}")
    if not (out.is_real and out.is_finite):
        raise InputError(f"{name} must be a finite real number, got {value!r}")
    return out


def to_mpf(x):
    """mpmath view of an exact number at the current working precision."""
    if isinstance(x, Fraction):
        return mpmath.mpf(x.numerator) / x.denominator
    if x.is_Rational:
        return mpmath.mpf(int(x.p)) / int(x.q)
    import sympy as sp
    return mpmath.mpf(str(sp.N(x, mpmath.mp.dps + 10)))


def spec_number(x, strict=True):
    """``x`` as spec text that :func:`exact` reads back to ``x``: a short decimal when exact.

    An irrational ``x`` (``sqrt(2)``) has no such text: ``strict`` raises TypeError, else
    its SymPy string is returned (good for a key, not for parsing).
    """
    if x.is_Integer:
        return str(x)
    if not x.is_Rational:
        if strict:
            raise TypeError(f"the irrational parameter {x} cannot be written in a spec "
                            f"(specs hold decimals and fractions only)")
        return str(x)
    short = repr(float(x))
    return short if _DECIMAL.match(short) and _from_text(short, "x") == x else str(x)


def symbolic(obj):
    """The same object with every :class:`ExactRational` in it a ``sympy.Rational``.

    For a :class:`~alys.core.model.Model`, its distributions and laws (frozen dataclasses,
    rebuilt through their fields) and tuples of them: the view the symbolic engine
    works on. Other objects are returned as they are.
    """
    if isinstance(obj, ExactRational):
        return obj._sympy_()
    if isinstance(obj, tuple):
        out = tuple(symbolic(v) for v in obj)
        return obj if all(a is b for a, b in zip(out, obj)) else out
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        fields = [f for f in dataclasses.fields(obj) if f.init]
        values = {f.name: getattr(obj, f.name) for f in fields}
        converted = {k: symbolic(v) for k, v in values.items()}
        if all(converted[k] is values[k] for k in values):
            return obj
        return type(obj)(**converted)
    return obj
