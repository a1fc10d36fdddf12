"""Operational definitions of tau_f on synthetic series with a known answer."""
import numpy as np
import pytest

from alys.core.errors import InputError
from alys.numerics.fluidisation.times import (creep_times, startup_times, time_of_inflection, time_of_minimum,
                                         time_of_peak, time_within)


def test_within_exact_exponential():
    # sigma = 1 + e^{-t/5}: |sigma - 1| <= 1e-2 from t = 5 ln 100 on
    t = np.linspace(0, 60, 6001)
    y = 1 + np.exp(-t / 5)
    assert time_within(t, y, 1.0, 1e-2) == pytest.approx(5 * np.log(100), rel=1e-6)


def test_within_uses_last_exit_not_first_entry():
    t = np.linspace(0, 10, 1001)
    y = np.where(t < 2, 1.0, np.where(t < 4, 1.5, 1.0))      # inside, out, back in at t = 4
    assert time_within(t, y, 1.0, 1e-2) == pytest.approx(4.0, abs=0.011)


def test_within_none_when_unsettled_and_rejects_bad_input():
    t = np.linspace(0, 1, 11)
    assert time_within(t, 1 + t, 1.0, 1e-2) is None
    with pytest.raises(InputError, match="level"):
        time_within(t, t, 1.0, 2.0)
    with pytest.raises(InputError, match="increasing"):
        time_within(t[::-1], t, 1.0)


def test_peak_parabolic_vertex_in_log_t():
    t = np.geomspace(1e-2, 1e3, 301)
    y = 1 + 0.3 * np.exp(-np.log(t / 7.0) ** 2)               # maximum at t = 7
    assert time_of_peak(t, y) == pytest.approx(7.0, rel=1e-3)
    assert time_of_peak(t, 1 - np.exp(-t)) is None             # monotonic: no overshoot


def test_creep_minimum_and_inflection():
    t = np.geomspace(1e-2, 1e4, 801)
    tf = 300.0
    # a decay ~ 1/t at early times, then ln gammadot = 2 tanh(2 ln(t / tf)): steepest at tf
    gd = (1 + 1 / t) * np.exp(2 * np.tanh(2 * np.log(t / tf)))
    tm = time_of_minimum(t, gd)
    assert 1 < tm < tf / 3
    ti = time_of_inflection(t, gd)
    assert ti == pytest.approx(tf, rel=0.02)
    assert time_of_minimum(t, 1 / (1 + t)) is None             # arrest: no minimum inside
    assert time_of_inflection(t, 1 / (1 + t)) is None
    assert time_of_inflection(t, 1 + 1 / (1 + t) + 1e-9 * np.sin(t)) is None   # approach from above
    out = creep_times(t, gd, steady=gd[-1])
    assert set(out) == {"inflection", "minimum", "within_0.01", "within_0.001"} and out["within_0.01"] > ti


def test_startup_times_keys():
    t = np.linspace(0, 50, 2001)
    y = 1 + 0.2 * t * np.exp(-t)
    out = startup_times(t, y, 1.0)
    assert out["peak"] == pytest.approx(1.0, rel=1e-3)
    assert out["within_0.01"] < out["within_0.001"]
