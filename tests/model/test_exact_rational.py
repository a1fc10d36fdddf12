"""Exact parameters without SymPy: ExactRational, the symbolic view, and what a model costs to load.

Rejects: arithmetic that leaves the exact type (a Fraction without ``is_Rational``, or a
float), a SymPy view that is not the same number, a point-mass model or a one-point
solve that imports SymPy, and numbers too long to convert in bounded time.
"""
import subprocess
import sys
from fractions import Fraction

import pytest
import sympy as sp

from alys import InputError, Model
from alys.core.model import Dirac, Discrete, Laws
from alys.core.model.numbers import MAX_DIGITS, ExactRational, exact, symbolic, to_mpf


def test_arithmetic_stays_exact_and_of_its_type():
    a, b = exact("0.3", "a"), exact("1/7", "b")
    for value in (a + b, a - 1, 2 * a, a / b, a ** 2, -a, abs(-a), 1 - a, 1 / a):
        assert type(value) is ExactRational and value.is_Rational
    assert a + b == Fraction(3, 10) + Fraction(1, 7)
    assert isinstance(a * 0.5, float)            # a float stays a float, as with SymPy's Float
    assert (a.p, a.q) == (3, 10) and exact(4, "x").is_Integer and not a.is_Integer


def test_sympy_sees_the_same_rational():
    a = exact("0.3", "a")
    x = sp.Symbol("x")
    assert sp.Rational(3, 10) == a._sympy_() and type(a._sympy_()) is sp.Rational
    assert sp.expand((x + a) ** 2) == sp.expand((x + sp.Rational(3, 10)) ** 2)
    assert sp.sqrt(a * 10 / 3) == 1
    assert exact(sp.sqrt(2), "s") == sp.sqrt(2)      # an irrational SymPy number is kept


def test_the_symbolic_view_of_a_model():
    m = Model("0.3", thresholds=Discrete([1, 2], ["0.4", "0.6"]), residual=Dirac("0.25"),
              laws=Laws(g0=2, psi1="0.1"))
    s = symbolic(m)
    assert type(s.alpha) is sp.Rational and s.alpha == m.alpha
    assert all(type(w) is sp.Rational for w in s.thresholds.weights)
    assert type(s.laws.psi1) is sp.Rational and s.key() == m.key()
    assert symbolic(s) is s                        # nothing left to convert


def test_to_mpf_of_both_kinds():
    import mpmath
    with mpmath.workdps(40):
        assert to_mpf(exact("1/3", "x")) == mpmath.mpf(1) / 3
        assert to_mpf(sp.Rational(1, 3)) == mpmath.mpf(1) / 3


def test_a_long_number_is_refused_at_once():
    with pytest.raises(InputError, match=f"more than the {MAX_DIGITS}"):
        Model("1/" + "9" * 5000)
    with pytest.raises(InputError, match="alpha"):
        Model("9" * (MAX_DIGITS + 1))


def test_a_one_point_solve_of_a_point_mass_model_loads_no_sympy():
    code = ("import sys, alys; m = alys.Model(0.3, residual=alys.Dirac(0.2)); "
            "alys.steady_state(m, 1e-6); print('sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
