"""exact(): numbers in the usual sense only; every refusal is an InputError naming the parameter."""
import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import sympy as sp

from alys.core.errors import InputError
from alys.core.model import Dirac, Laws, Model, exact, parse_spec, to_mpf


@pytest.mark.parametrize("value, expected", [
    ("1/3", sp.Rational(1, 3)), ("0.1", sp.Rational(1, 10)), (" 2 ", 2), ("1e-3", sp.Rational(1, 1000)),
    ("+.5", sp.Rational(1, 2)), ("-2.5e2", -250), ("1.5/3", sp.Rational(1, 2)), ("1E1000", sp.Integer(10) ** 1000),
    (0.1, sp.Rational(1, 10)), (7, 7), (np.int64(3), 3), (np.float64(0.25), sp.Rational(1, 4)),
    (Fraction(2, 7), sp.Rational(2, 7)), (mpmath.mpf("0.25"), sp.Rational(1, 4)),
    (sp.Float("0.3", 30), sp.Rational(3, 10)), (sp.sqrt(2), sp.sqrt(2)),
])
def test_numbers_in_the_usual_sense_are_exact(value, expected):
    assert exact(value, "x") == expected


@pytest.mark.parametrize("value, match", [
    ("1_0", "must be a number"), ("１", "must be a number"), ("٣", "must be a number"),
    ("nan", "must be a number"), ("inf", "must be a number"), ("-Infinity", "must be a number"),
    ("", "must be a number"), ("x", "must be a number"), ("1/2/3", "must be a number"),
    ("0x10", "must be a number"), ("1e", "must be a number"),
    (True, "boolean"), (np.bool_(False), "boolean"), (math.nan, "finite"), (math.inf, "finite"),
    (mpmath.mpf("inf"), "finite"), (sp.nan, "finite real"), (sp.oo, "finite real"), (sp.I, "finite real"),
    ("1/0", "division by zero"), ("0.5/0.0", "division by zero"),
    ("1e1000000000", r"outside \[-1000, 1000\]"), ("1e-1001", r"outside \[-1000, 1000\]"),
    (None, "real number"), ([1], "real number"),
])
def test_refusals_name_the_parameter(value, match):
    with pytest.raises(InputError, match=match) as err:
        exact(value, "alpha")
    assert "alpha" in str(err.value)


@pytest.mark.parametrize("build, name", [
    (lambda: Model("1/0"), "alpha"), (lambda: Laws(psi1="1/0"), "psi1"), (lambda: Laws(g0="1_0"), "g0"),
    (lambda: parse_spec("dirac:1/0", "--residual"), "--residual"),
    (lambda: parse_spec("uniform:0,1e99999", "--thresholds"), "--thresholds"),
])
def test_model_validation_is_an_input_error(build, name):
    with pytest.raises(InputError, match=name):
        build()


def test_huge_exponent_is_refused_at_once():
    # without the bound this never returns (10**1000000000 is computed exactly)
    with pytest.raises(InputError):
        Model("1e1000000000")
    assert Dirac("1e-1000").x == sp.Rational(1, 10 ** 1000)


def test_to_mpf_is_exact_for_rationals():
    with mpmath.workdps(50):
        assert to_mpf(sp.Rational(1, 3)) == mpmath.mpf(1) / 3
        assert abs(to_mpf(sp.sqrt(2)) - mpmath.sqrt(2)) < mpmath.mpf(10) ** -49
