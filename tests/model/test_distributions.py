"""The distribution interface, specs that parse back, keys that never collide, safe density text."""
import os
import subprocess
import sys

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, strategies as st

from alys.core.errors import InputError
from alys.core.model import (Density, Dirac, Discrete, Distribution, Gaussian, Model, Uniform, parse_expression,
                        parse_spec)

x = sp.Symbol("x")

EXAMPLES = [Dirac("0.3"), Discrete([1, 2], ["1/3", "2/3"]), Uniform("-0.2", "0.4"),
            Gaussian(0, "0.2", "-0.5", "0.5"), Density("3*(1 - x**2)", (-1, 1))]


def test_distribution_is_abstract():
    with pytest.raises(TypeError):
        Distribution()

    class Partial(Distribution):
        @property
        def support(self):
            return (0, 1)
    with pytest.raises(TypeError):
        Partial()


@pytest.mark.parametrize("dist", EXAMPLES, ids=lambda d: type(d).__name__)
def test_every_family_answers_the_interface(dist):
    assert isinstance(dist, Distribution)
    lo, hi = dist.support
    pts, wts = dist.nodes(8)
    assert np.all((pts >= float(lo)) & (pts <= float(hi))) and wts.sum() == pytest.approx(1, rel=1e-14)
    mp_pts, mp_wts = dist.nodes(8, dps=30)
    with mpmath.workdps(30):
        assert abs(mpmath.fsum(mp_wts) - 1) < mpmath.mpf(10) ** -25
    assert sp.simplify(dist.expect(lambda s: 1) - 1) == 0
    assert dist.mirror().support == (-hi, -lo)
    assert parse_spec(dist.spec(), "--residual") == dist
    assert dist.key() == dist.spec()
    if dist.atomic:
        with pytest.raises(TypeError, match="point-mass"):
            dist.pdf(0.0)
    else:
        pdf = dist.pdf(np.array([float(lo) - 1, float(pts[3]), float(hi) + 1]))
        assert pdf[0] == 0 and pdf[2] == 0 and pdf[1] > 0


def test_uniform_pdf_is_the_constant_the_solver_used():
    lo, hi = 0.5, 1.5
    assert np.array_equal(Uniform(lo, hi).pdf(np.array([0.7, 1.2])), np.full(2, 1.0 / (hi - lo)))


def test_quadrature_node_count_is_validated():
    for bad in (0, 1.5, True):
        with pytest.raises(InputError, match="nodes n"):
            Uniform(0, 1).nodes(bad)


# ---------------------------------------------------------------- spec round trips

numbers = st.fractions(-5, 5, max_denominator=50)
decimals = st.decimals(-5, 5, places=4, allow_nan=False, allow_infinity=False).map(str)
value = st.one_of(numbers, decimals)


@st.composite
def discretes(draw):
    vals = draw(st.lists(numbers, min_size=1, max_size=5, unique=True))
    raw = draw(st.lists(st.integers(1, 20), min_size=len(vals), max_size=len(vals)))
    return Discrete(vals, [sp.Rational(r, sum(raw)) for r in raw])


@st.composite
def intervals(draw):
    a = draw(value)
    width = draw(st.fractions(sp.Rational(1, 20), 4, max_denominator=40))
    return a, sp.Rational(a) + sp.Rational(width.numerator, width.denominator)


@st.composite
def gaussians(draw):
    a, b = draw(intervals())
    mu = (sp.Rational(a) + b) / 2 + sp.Rational(draw(st.integers(-3, 3)), 7)
    return Gaussian(mu, draw(st.fractions(sp.Rational(1, 10), 3, max_denominator=30)), a, b)


POSITIVE = ["1", "1 + x**2", "exp(-x^2/2)", "2 + sin(3*x)", "sqrt(x**2 + 1)/3", "exp(x/3)*cosh(x)",
            "(x + 6)**(3/2)", "1/(1 + x**2)", "Abs(x) + 1/10", "2**x", "pi + E*x**2", "tanh(x) + 1.5"]


@st.composite
def densities(draw):
    a, b = draw(intervals())
    return Density(draw(st.sampled_from(POSITIVE)), (a, b))


FAMILIES = st.one_of(value.map(Dirac), discretes(), intervals().map(lambda ab: Uniform(*ab)), gaussians(),
                     densities())


@given(FAMILIES)
def test_every_spec_parses_back_to_an_equal_object(dist):
    text = dist.spec()
    back = parse_spec(text, "--thresholds")
    assert back == dist and back.spec() == text and back.key() == dist.key()


def test_density_spec_form():
    d = Density("3*(1 - x**2)", (-1, 1))
    assert d.spec() == "density:3 - 3*x**2@-1,1"
    assert Density(3 - 3 * sp.Symbol("s", real=True) ** 2, (-1, 1)) == d          # symbol renamed x
    assert Density(sp.Float("0.5") * x + 1, (0, 1)).expr == x / 2 + 1               # floats made exact


def test_a_callable_density_has_no_spec_and_a_key_of_its_own():
    f = lambda s: np.exp(-np.asarray(s) ** 2)          # noqa: E731
    g = lambda s: np.ones_like(np.asarray(s, float))   # noqa: E731
    d1, d2 = Density(f, (-0.5, 0.5)), Density(g, (-0.5, 0.5))
    with pytest.raises(TypeError, match="callable .* has no spec"):
        d1.spec()
    assert d1.key() != d2.key() and d1.key() != Density(f, (-0.5, 0.5)).key()
    assert not d1.cacheable
    m1, m2 = Model("0.3", residual=d1), Model("0.3", residual=d2)
    assert m1.key() != m2.key() and not m1.cacheable and Model("0.3").cacheable


def test_expression_outside_the_grammar_keys_on_its_content():
    d1 = Density(sp.atanh(x / 2) + 1, (0, 1))
    d2 = Density(sp.atanh(x / 3) + 1, (0, 1))
    with pytest.raises(TypeError, match="outside the spec grammar"):
        d1.spec()
    assert d1.key() != d2.key() and d1.key() == Density(sp.atanh(x / 2) + 1, (0, 1)).key()
    assert d1.cacheable


def test_irrational_parameters_have_no_spec_but_a_key():
    d = Dirac(sp.sqrt(2) / 4)
    with pytest.raises(TypeError, match="irrational"):
        d.spec()
    assert d.key() == "dirac:sqrt(2)/4"


# ---------------------------------------------------------------- safe density text

@pytest.mark.parametrize("text, expected", [
    ("3*(1 - x**2)", 3 - 3 * x ** 2), ("x^2", x ** 2), ("-x**2", -(x ** 2)), ("2**3**2", 512),
    ("exp(-x^2/2)", sp.exp(-x ** 2 / 2)), ("0.1*x", x / 10), ("1e-3 + x", x + sp.Rational(1, 1000)),
    ("sqrt(abs(x))", sp.sqrt(sp.Abs(x))), ("pi*E", sp.pi * sp.E), ("x**-2", x ** -2), ("+x - -x", 2 * x),
    ("log(1 + x) / tanh(2)", sp.log(1 + x) / sp.tanh(2)),
])
def test_expression_grammar(text, expected):
    assert parse_expression(text) == expected


@pytest.mark.parametrize("text, match", [
    ('__import__("os").getpid()', "unexpected character '_'"), ("x.real", "unexpected character"),
    ("lambda: 1", "unexpected character"), ("y + 1", "unknown name 'y'"), ("eval(1)", "unknown name 'eval'"),
    ("1/0", "division by zero"), ("0**-1", "division by zero"), ("9**9**9", "exponent"),
    ("((2**1000)**1000)**1000", "bits"), ("(" * 80 + "x" + ")" * 80, "nesting"), ("x +", "at the end"),
    ("(x", r"expected '\)'"), ("x x", "unexpected token"), ("", "empty"), ("1_0*x", "unexpected character"),
    ("x" * 3000, "longer than"), ("1e5000*x", "exponent"),
])
def test_expression_refusals(text, match):
    with pytest.raises(InputError, match=match):
        parse_expression(text, "Density expression")


def test_density_text_is_never_run(tmp_path, monkeypatch):
    marker = tmp_path / "ran"
    monkeypatch.setattr(os, "getpid", lambda: marker.write_text("ran"))
    with pytest.raises(InputError, match="Density expression"):
        Density('__import__("os").getpid()', (0.5, 1.5))
    with pytest.raises(InputError, match="--residual"):
        parse_spec('density:__import__("os").getpid()@-0.5,0.5', "--residual")
    assert not marker.exists()


def test_import_alys_model_is_light():
    code = ("import sys, alys.core.model; bad = sorted(m for m in sys.modules "
            "if m.startswith(('alys.asymptotics', 'alys.numerics'))); print(bad); assert not bad")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_symbolic_normalisation_has_a_budget_and_says_which_was_used():
    """Rejects: sympy.integrate asked of a deeply nested density (it took minutes), or a
    quadrature fallback that is not the same normalisation."""
    import time

    from alys.core.model import Density
    t0 = time.perf_counter()
    nested = Density("2+sin(sin(sin(sin(sin(sin(x))))))", (0.5, 1.5))
    assert nested.normalisation == "quadrature" and time.perf_counter() - t0 < 30
    simple = Density("exp(-x**2)", (0.5, 1.5))
    assert simple.normalisation == "exact"
    assert float(simple._norm_value) == pytest.approx(0.39490738721210863, rel=1e-15)
    import mpmath
    with mpmath.workdps(30):
        ref = mpmath.quad(lambda x: 2 + mpmath.sin(mpmath.sin(mpmath.sin(mpmath.sin(mpmath.sin(mpmath.sin(x)))))),
                          [0.5, 1.5])
    assert float(nested._norm_value) == pytest.approx(float(ref), rel=1e-15)
