"""Exact numbers: the one reader of user numbers (:func:`exact`) and the one exact -> mpmath view.

A parameter is stored as a SymPy number. Decimals become Rationals (``0.1 -> 1/10``);
floats are read through their shortest repr. Text is read by a strict grammar (ASCII
decimal or fraction, bounded exponent), never by ``sympify``.
"""
from __future__ import annotations

import math
import re
from fractions import Fraction

import mpmath
import numpy as np
import sympy as sp

from alys.core.errors import InputError

__all__ = ["exact", "to_mpf", "spec_number", "MAX_EXPONENT"]

#: Largest ``|exponent|`` accepted in ``1eN`` (an exact 10**N of a billion digits never returns).
MAX_EXPONENT = 1000

#: An ASCII decimal: sign, digits, optional point, optional exponent. No underscores, no
#: full-width digits, no nan or inf.
_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE]([+-]?\d+))?\Z", re.ASCII)


def _decimal(text, name, original):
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
    return sp.Rational(value.numerator, value.denominator)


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
    if isinstance(value, sp.Float):
        out = _from_text(str(value), name)      # its printed digits, as for a Python float
    elif isinstance(value, sp.Basic):
        out = value
    elif isinstance(value, (int, np.integer)):
        out = sp.Integer(int(value))
    elif isinstance(value, Fraction):
        out = sp.Rational(value.numerator, value.denominator)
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
    """mpmath view of an exact SymPy number at the current working precision."""
    if x.is_Rational:
        return mpmath.mpf(int(x.p)) / int(x.q)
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
