"""Plain-data form of a derivation payload, for the disk cache: JSON trees of SymPy objects.

Each SymPy object is written as a JSON list ``[class name, *children]`` (atoms carry
their name, digits or assumptions). Reading builds objects from the classes in
:data:`ALLOWED` alone, each from its stored arguments (``cls(*args)``, unevaluated where
SymPy allows it, so the tree comes back exactly as stored). Nothing is parsed as code:
there is no ``eval``, ``sympify`` or pickle, and any other class name, shape or type
raises :class:`UnsafeData`.

``sympy.srepr`` text is not used because it does not round-trip: it prints ``-2*x`` as
``Mul(Integer(-1), Integer(2), x)`` and so cannot tell an evaluated product from an
unevaluated one (the derivation record keeps ``Sigma**1`` unevaluated on purpose).
"""
from __future__ import annotations

import re

import mpmath
import sympy as sp
from sympy.core.function import AppliedUndef, UndefinedFunction

from .record import Record, Step
from .renewal import Exponentials

__all__ = ["to_data", "from_data", "expr_to_data", "expr_from_data", "UnsafeData", "ALLOWED"]


class UnsafeData(ValueError):
    """Stored data that is not a payload this module wrote."""


#: The compound SymPy classes a cached payload may hold.
ALLOWED = {cls.__name__: cls for cls in (
    sp.Add, sp.Mul, sp.Pow, sp.exp, sp.log, sp.Abs, sp.sign, sp.Heaviside, sp.sin, sp.cos,
    sp.tanh, sp.sinh, sp.cosh, sp.erf, sp.Integral, sp.Derivative, sp.Subs, sp.Tuple, sp.Equality,
)}
#: Classes built with ``evaluate=False`` (the stored arguments are already canonical, or
#: deliberately unevaluated as in the record's ``Eq`` and ``Sigma**1``).
_UNEVALUATED = (sp.Add, sp.Mul, sp.Pow, sp.Equality, sp.exp, sp.log, sp.Abs, sp.sign, sp.Heaviside,
                sp.sin, sp.cos, sp.tanh, sp.sinh, sp.cosh, sp.erf)
_CONSTANTS = {"pi": sp.pi, "E": sp.E, "oo": sp.oo, "-oo": -sp.oo}
_MAX_DIGITS = 100_000
_FLOAT = re.compile(r"-?\d+(?:\.\d*)?(?:e[-+]?\d{1,9})?\Z", re.ASCII)


def _assumptions(sym):
    orig = getattr(sym, "_assumptions_orig", None)
    return dict(orig if orig is not None else sym.assumptions0)


def expr_to_data(expr):
    """A SymPy object as a JSON-ready tree."""
    if isinstance(expr, sp.Dummy):
        return ["Dummy", expr.name, expr.dummy_index, _assumptions(expr)]
    if isinstance(expr, sp.Symbol):
        return ["Symbol", expr.name, _assumptions(expr)]
    if isinstance(expr, sp.Integer):
        return ["Integer", str(expr.p)]
    if isinstance(expr, sp.Rational):
        return ["Rational", str(expr.p), str(expr.q)]
    if isinstance(expr, sp.Float):
        return ["Float", mpmath.libmp.to_str(expr._mpf_, expr._prec // 3 + 5), expr._prec]
    for name, value in _CONSTANTS.items():
        if expr == value and not expr.args:
            return ["Constant", name]
    if isinstance(expr, AppliedUndef):
        return ["Apply", expr.func.__name__] + [expr_to_data(a) for a in expr.args]
    name = type(expr).__name__
    if ALLOWED.get(name) is not type(expr):
        raise TypeError(f"cannot store the SymPy class {name} in the derivation cache")
    return [name] + [expr_to_data(a) for a in expr.args]


def _digits(text):
    if not (isinstance(text, str) and 0 < len(text) <= _MAX_DIGITS and text.lstrip("-").isdigit()
            and text.isascii()):
        raise UnsafeData("stored integer is not ASCII digits")
    return int(text)


def _assumption_dict(value):
    if not (isinstance(value, dict) and all(isinstance(k, str) and k.isidentifier() and isinstance(v, bool)
                                            for k, v in value.items())):
        raise UnsafeData("stored assumptions are not booleans")
    return value


def expr_from_data(data):
    """The SymPy object :func:`expr_to_data` wrote; :class:`UnsafeData` for anything else."""
    if not (isinstance(data, list) and data and isinstance(data[0], str)):
        raise UnsafeData("stored expression is not a [class, ...] list")
    tag, rest = data[0], data[1:]
    try:
        if tag == "Symbol" and len(rest) == 2 and isinstance(rest[0], str):
            return sp.Symbol(rest[0], **_assumption_dict(rest[1]))
        if tag == "Dummy" and len(rest) == 3 and isinstance(rest[0], str) and type(rest[1]) is int:
            return sp.Dummy(rest[0], dummy_index=rest[1], **_assumption_dict(rest[2]))
        if tag == "Integer" and len(rest) == 1:
            return sp.Integer(_digits(rest[0]))
        if tag == "Rational" and len(rest) == 2:
            return sp.Rational(_digits(rest[0]), _digits(rest[1]))
        if tag == "Float" and len(rest) == 2 and isinstance(rest[0], str) and type(rest[1]) is int:
            if not (_FLOAT.match(rest[0]) and 0 < rest[1] <= 100_000):
                raise UnsafeData("stored float is not a decimal")
            return sp.Float(rest[0], precision=rest[1])
        if tag == "Constant" and len(rest) == 1 and rest[0] in _CONSTANTS:
            return _CONSTANTS[rest[0]]
        if tag == "Apply" and rest and isinstance(rest[0], str):
            return UndefinedFunction(rest[0])(*[expr_from_data(a) for a in rest[1:]])
        cls = ALLOWED.get(tag)
        if cls is None:
            raise UnsafeData(f"{tag!r} is not an allowed class in a stored expression")
        args = [expr_from_data(a) for a in rest]
        return cls(*args, evaluate=False) if cls in _UNEVALUATED else cls(*args)
    except (TypeError, ValueError, AttributeError) as err:
        if isinstance(err, UnsafeData):
            raise
        raise UnsafeData(f"cannot rebuild {tag}: {err}") from None


def to_data(obj):
    """``obj`` as JSON-ready data: SymPy objects as ``{"sympy": tree}``, containers tagged."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, int):
        return {"int": str(obj)}
    if isinstance(obj, sp.Basic):
        return {"sympy": expr_to_data(obj)}
    if isinstance(obj, list):
        return {"list": [to_data(v) for v in obj]}
    if isinstance(obj, tuple):
        return {"tuple": [to_data(v) for v in obj]}
    if isinstance(obj, dict):
        return {"dict": [[to_data(k), to_data(v)] for k, v in obj.items()]}
    if isinstance(obj, Record):
        return {"record": {"title": obj.title, "steps": [
            [st.title, to_data(st.equations), st.action, to_data(st.result), st.note] for st in obj.steps]}}
    if isinstance(obj, Exponentials):
        return {"exponentials": {"base": to_data(obj.base), "symbols": to_data(obj.symbols)}}
    raise TypeError(f"cannot store a {type(obj).__name__} in the derivation cache")


def _text(value):
    if not isinstance(value, str):
        raise UnsafeData("expected text in the stored record")
    return value


def _record(value):
    if not (isinstance(value, dict) and isinstance(value.get("steps"), list)):
        raise UnsafeData("stored record has no steps")
    steps = []
    for st in value["steps"]:
        if not (isinstance(st, list) and len(st) == 5):
            raise UnsafeData("stored step is not [title, equations, action, result, note]")
        title, eqs, action, result, note = st
        equations = from_data(eqs)
        if not isinstance(equations, tuple):
            raise UnsafeData("stored step equations are not a tuple")
        steps.append(Step(_text(title), equations, _text(action), from_data(result), _text(note)))
    return Record(_text(value.get("title", "")), steps)


def from_data(data):
    """The object :func:`to_data` wrote; :class:`UnsafeData` for anything else."""
    if data is None or isinstance(data, (bool, str)):
        return data
    if not (isinstance(data, dict) and len(data) == 1):
        raise UnsafeData(f"unexpected {type(data).__name__} in stored payload")
    (tag, value), = data.items()
    if tag == "int":
        return _digits(value)
    if tag == "sympy":
        return expr_from_data(value)
    if tag in ("list", "tuple", "dict") and isinstance(value, list):
        if tag == "dict":
            if not all(isinstance(p, list) and len(p) == 2 for p in value):
                raise UnsafeData("stored dict is not a list of pairs")
            return {from_data(k): from_data(v) for k, v in value}
        items = [from_data(v) for v in value]
        return items if tag == "list" else tuple(items)
    if tag == "record":
        return _record(value)
    if tag == "exponentials" and isinstance(value, dict):
        symbols = from_data(value.get("symbols"))
        if not isinstance(symbols, dict):
            raise UnsafeData("stored exponentials lack their symbols")
        return Exponentials.from_state(from_data(value.get("base")), symbols)
    raise UnsafeData(f"unknown tag {tag!r} in stored payload")
