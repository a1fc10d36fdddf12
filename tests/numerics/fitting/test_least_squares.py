"""The shared least-squares machinery: covariance of a rank-deficient Jacobian, its
delta-method map, the residual bootstrap and the option checks."""
import math

import numpy as np
import pytest

from alys.core.errors import InputError
from alys.numerics.fitting.least_squares import check_count, correlation, format_report
from alys.numerics.stats import covariance, propagate, residual_bootstrap


def test_covariance_of_a_full_rank_jacobian_is_the_inverse():
    rng = np.random.default_rng(np.random.SeedSequence(1))
    J = rng.standard_normal((20, 3))
    cov, cond = covariance(J, 2.5)
    np.testing.assert_allclose(cov, 2.5 * np.linalg.inv(J.T @ J), rtol=1e-12)
    assert cond == pytest.approx(np.linalg.cond(J), rel=1e-12)


def test_an_undetermined_direction_has_infinite_variance():
    """Column 3 is zero: the data say nothing about that parameter. Its error is infinite
    (not zero), and the two determined parameters keep their finite errors."""
    rng = np.random.default_rng(np.random.SeedSequence(2))
    J = np.column_stack([rng.standard_normal((20, 2)), np.zeros(20)])
    cov, cond = covariance(J)
    assert cond == math.inf
    assert cov[2, 2] == math.inf
    np.testing.assert_allclose(cov[:2, :2], np.linalg.inv(J[:, :2].T @ J[:, :2]), rtol=1e-12)
    # a combination undetermined: columns 1 and 2 equal -> both infinite, column 0 finite
    K = np.column_stack([rng.standard_normal(20), J[:, 1], J[:, 1]])
    cov, _ = covariance(K)
    assert cov[1, 1] == math.inf and cov[2, 2] == math.inf
    assert np.isfinite(cov[0, 0])


def test_propagate_keeps_infinite_variances_where_they_reach():
    cov = np.array([[1.0, 0.5, 0.0], [0.5, 2.0, 0.0], [0.0, 0.0, np.inf]])
    T = np.array([[1.0, 0.0, 0.0], [0.0, 3.0, 0.0], [1.0, 0.0, 1.0], [0.0, 0.0, 2.0]])
    out = propagate(T, cov)
    assert out[0, 0] == 1.0 and out[1, 1] == 18.0 and out[0, 1] == 1.5
    assert out[0, 2] == 1.0                       # 0 * inf counts as 0: Cov(p0, p0 + p2) = 1
    assert out[2, 2] == math.inf and out[3, 3] == math.inf and math.isnan(out[2, 3])
    finite = cov.copy()
    finite[2, 2] = 4.0
    np.testing.assert_array_equal(propagate(T, finite), T @ finite @ T.T)


def test_residual_bootstrap_is_seeded_and_counts_failures():
    model = np.linspace(1.0, 2.0, 10)
    r = 0.01 * np.sin(np.arange(10.0))
    c = np.ones(10)
    calls = []

    def refit(ystar):
        calls.append(ystar)
        if len(calls) % 4 == 0:
            raise ValueError("bad resample")
        return (float(np.mean(ystar)),)

    a = residual_bootstrap(model, r, c, False, 1, 12, 5, refit)
    b = residual_bootstrap(model, r, c, False, 1, 12, np.random.SeedSequence(5), refit)
    assert a[0] == b[0] and a[1] == b[1] == 3 and a[2] == b[2] == 5
    assert len(a[0]) == 9


@pytest.mark.parametrize("value", [-1, True, 2.5, "3", None])
def test_check_count_refuses_non_integers_and_negatives(value):
    with pytest.raises(InputError, match="bootstrap must be >= 0"):
        check_count(value, "bootstrap", 0)
    assert check_count(np.int64(3), "bootstrap") == 3


def test_correlation_and_report():
    C = correlation(np.array([[4.0, 2.0], [2.0, np.inf]]))
    assert C[0, 0] == 1.0 and math.isnan(C[0, 1])
    text = format_report(["m"], [("a", 1)], [("x", 2.0, 0.1, False), ("y", 3.0, 0.0, True)],
                         correl=(["x", "y"], np.array([[1.0, 0.5], [0.5, 1.0]])))
    assert "x:        2 +/- 0.1 (5%)" in text and "y:        3 (fixed)" in text
    assert "C(x, y) = +0.5000" in text
