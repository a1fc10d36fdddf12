"""The BVP error estimate where the suite's defaults hide its parts: with few rho slices the
slice error dominates and must show up in ``error_estimate`` (the half-slice solve), and the
estimate is never below the changes it is defined from (tol -> 10 tol, nodes -> nodes // 2)."""
import numpy as np
from alys.model import Model, Uniform
from numerics.meanfield import bvp, exact

UNIFORM_THRESHOLDS = Model("0.3", thresholds=Uniform(1, 2))
S = np.array([1e-4, 1.0])


def rel(a, b):
    return np.abs(np.asarray(a) / np.asarray(b) - 1)


def test_estimate_bounds_the_slice_error_of_a_coarse_rho():
    ss = bvp.steady_state(UNIFORM_THRESHOLDS, S, tol=1e-9, nodes=4)
    ref = exact.steady_state(UNIFORM_THRESHOLDS, S)
    err = rel(ss.sigma_M, ref.sigma_M)
    assert err.max() > 1e-8                      # the slices, not tol, limit the accuracy here
    assert np.all(ss.error_estimate >= err)


def test_estimate_is_at_least_the_half_slice_and_loose_tol_changes():
    nodes, tol = 4, 1e-9
    ss = bvp.steady_state(UNIFORM_THRESHOLDS, S, tol=tol, nodes=nodes)
    half = bvp.steady_state(UNIFORM_THRESHOLDS, S, tol=tol, nodes=nodes // 2, estimate=False)
    loose = bvp.steady_state(UNIFORM_THRESHOLDS, S, tol=10 * tol, nodes=nodes, estimate=False)
    assert np.all(ss.error_estimate >= 0.5 * rel(half.sigma_M, ss.sigma_M))
    assert np.all(ss.error_estimate >= 0.5 * rel(loose.sigma_M, ss.sigma_M))
    assert np.all(rel(half.sigma_M, ss.sigma_M) > 0)


def test_estimate_of_a_dirac_model_reflects_the_loose_solve():
    # atomic thresholds: no slice error, the estimate is the tol -> 10 tol change, which
    # is a real change (not zero) and bounds the true error
    m = Model("0.3")
    ss = bvp.steady_state(m, S, tol=1e-6)
    ref = exact.steady_state(m, S)
    assert np.all(ss.error_estimate > 1e-15)
    assert np.all(ss.error_estimate + 1e-14 >= rel(ss.sigma_M, ref.sigma_M))
