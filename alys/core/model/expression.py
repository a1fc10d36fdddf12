"""A parser of mathematical expressions in ``x`` that builds SymPy objects and runs nothing.

``sympify`` evaluates Python (``sympify('__import__("os").getpid()')`` calls it), so a
density given as text goes through this small tokenizer and recursive-descent parser
instead. The grammar::

    expr   := term (('+' | '-') term)*
    term   := unary (('*' | '/') unary)*
    unary  := ('+' | '-') unary | power
    power  := atom (('**' | '^') unary)?          (right-associative: 2**3**2 = 2**9)
    atom   := NUMBER | 'x' | CONSTANT | FUNCTION '(' expr ')' | '(' expr ')'

NUMBER is an ASCII decimal (read exactly: ``0.1 -> 1/10``, ``|exponent| <= 1000``);
CONSTANT is ``pi`` or ``E``; FUNCTION is one of :data:`FUNCTIONS`. The text of any
expression built from these (``str(expr)``) parses back to the same expression.
"""
from __future__ import annotations

import re

import sympy as sp

from alys.core.errors import InputError

from .numbers import exact, symbolic

__all__ = ["parse_expression", "FUNCTIONS", "VARIABLE", "MAX_LENGTH"]

#: The one variable of a density.
VARIABLE = sp.Symbol("x")

#: Functions a density may use, by name.
FUNCTIONS = {
    "exp": sp.exp, "log": sp.log, "sqrt": sp.sqrt, "sin": sp.sin, "cos": sp.cos, "tan": sp.tan,
    "sinh": sp.sinh, "cosh": sp.cosh, "tanh": sp.tanh, "asin": sp.asin, "acos": sp.acos,
    "atan": sp.atan, "Abs": sp.Abs, "abs": sp.Abs, "erf": sp.erf, "erfc": sp.erfc,
}
_CONSTANTS = {"pi": sp.pi, "E": sp.E, "x": VARIABLE}

#: Longest text accepted, and deepest nesting (keeps the recursion and the numbers small).
MAX_LENGTH = 2000
_MAX_DEPTH = 60
#: Largest |numeric exponent| in ``a**b`` (9**9**9 would never finish).
_MAX_POWER = 1000
#: Largest exact number a power may build, in bits ((2**1000)**1000**... would never finish).
_MAX_BITS = 100_000

_TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z][A-Za-z0-9]*)"
                    r"|(?P<op>\*\*|[-+*/^()]))", re.ASCII)


def _tokens(text, what):
    out, pos, text = [], 0, text.rstrip()
    while pos < len(text):
        match = _TOKEN.match(text, pos)
        if not match:
            bad = text[pos:].lstrip()[:1]
            raise InputError(f"{what}: unexpected character {bad!r} at position {pos} "
                             f"(allowed: numbers, x, + - * / ** ^, parentheses, pi, E, "
                             f"{', '.join(sorted(set(FUNCTIONS)))})")
        kind = match.lastgroup
        value = match.group(kind)
        out.append(("op", "**") if (kind, value) == ("op", "^") else (kind, value))
        pos = match.end()
    return out


class _Parser:
    def __init__(self, tokens, what):
        self.tokens, self.i, self.what, self.depth = tokens, 0, what, 0

    def peek(self):
        return self.tokens[self.i] if self.i < len(self.tokens) else (None, None)

    def take(self, op=None):
        tok = self.peek()
        if op is not None and tok != ("op", op):
            self.fail(f"expected {op!r}")
        self.i += 1
        return tok

    def fail(self, why):
        tok = self.peek()
        where = "at the end" if tok[0] is None else f"at {tok[1]!r} (token {self.i + 1})"
        raise InputError(f"{self.what}: {why} {where}")

    def expr(self):
        self.depth += 1
        if self.depth > _MAX_DEPTH:
            self.fail(f"nesting deeper than {_MAX_DEPTH}")
        out = self.term()
        while self.peek() in (("op", "+"), ("op", "-")):
            out = out + self.term() if self.take()[1] == "+" else out - self.term()
        self.depth -= 1
        return out

    def term(self):
        out = self.unary()
        while self.peek() in (("op", "*"), ("op", "/")):
            if self.take()[1] == "*":
                out = out * self.unary()
            else:
                den = self.unary()
                if den == 0:
                    self.fail("division by zero")
                out = out / den
        return out

    def unary(self):
        if self.peek() in (("op", "+"), ("op", "-")):
            self.depth += 1
            if self.depth > _MAX_DEPTH:
                self.fail(f"nesting deeper than {_MAX_DEPTH}")
            sign = self.take()[1]
            out = self.unary()
            self.depth -= 1
            return out if sign == "+" else -out
        return self.power()

    def power(self):
        base = self.atom()
        if self.peek() == ("op", "**"):
            self.take()
            self.depth += 1
            if self.depth > _MAX_DEPTH:
                self.fail(f"nesting deeper than {_MAX_DEPTH}")
            exponent = self.unary()
            self.depth -= 1
            if exponent.is_number and not abs(exponent) <= _MAX_POWER:
                raise InputError(f"{self.what}: exponent {exponent} is outside "
                                 f"[-{_MAX_POWER}, {_MAX_POWER}]")
            if base == 0 and exponent.is_number and exponent.is_negative:
                raise InputError(f"{self.what}: division by zero (0 to a negative power)")
            if base.is_Rational and exponent.is_Rational and \
                    abs(exponent) * max(int(base.p).bit_length(), int(base.q).bit_length()) > _MAX_BITS:
                raise InputError(f"{self.what}: a power builds a number of more than "
                                 f"{_MAX_BITS} bits")
            return base ** exponent
        return base

    def atom(self):
        kind, value = self.peek()
        if kind == "num":
            self.take()
            return symbolic(exact(value, self.what))   # an expression is SymPy throughout
        if kind == "name":
            self.take()
            if value in FUNCTIONS:
                self.take("(")
                arg = self.expr()
                self.take(")")
                return FUNCTIONS[value](arg)
            if value in _CONSTANTS:
                return _CONSTANTS[value]
            self.i -= 1
            self.fail(f"unknown name {value!r} (the variable is x; functions: "
                      f"{', '.join(sorted(set(FUNCTIONS)))})")
        if (kind, value) == ("op", "("):
            self.take()
            out = self.expr()
            self.take(")")
            return out
        self.fail("expected a number, x, a function or '('")


def parse_expression(text, what="expression"):
    """The SymPy expression written in ``text`` (see the module grammar); nothing is run.

    Parameters
    ----------
    text : str
        e.g. ``"3*(1 - x**2)"``, ``"exp(-x^2/2)"``.
    what : str
        Named in every error (``"Density expression"``).

    Raises
    ------
    InputError
        For any text outside the grammar, longer than :data:`MAX_LENGTH` or nested deeper
        than 60 levels, naming the position.
    """
    if not isinstance(text, str):
        raise InputError(f"{what} must be text, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise InputError(f"{what} is longer than {MAX_LENGTH} characters ({len(text)})")
    parser = _Parser(_tokens(text, what), what)
    if not parser.tokens:
        raise InputError(f"{what} is empty")
    out = parser.expr()
    if parser.peek()[0] is not None:
        parser.fail("unexpected token")
    return out
