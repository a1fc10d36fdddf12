"""Fluidisation times, their exponents and the relation ``n = a/b`` of Divoux et al. (issue 17).

times      operational definitions of ``tau_f`` from one time series, each with its source
exponents  ``fit_power_law``, ``fit_exponent`` (window and definition errors), ``creep_exponent``
relation   ``relation_test``: ``n =? a/b`` with error propagation and a PASS/FAIL/INCONCLUSIVE verdict
study      the mean-field runs (``alys.numerics.transient``) per model and initial state, ``run_study``
lattice    the same exponents from the lattice protocols (``alys.numerics.lattice.protocols``)
plots      ``tau_f`` against ``gammadot`` and ``sigma - sigma_Y``, log-log with the fits
"""
from .exponents import ExponentFit, PowerLawFit, creep_exponent, fit_exponent, fit_power_law
from .relation import RelationTest, ratio, relation_test
from .times import creep_times, startup_times, time_of_inflection, time_of_minimum, time_of_peak, time_within

__all__ = ["time_within", "time_of_peak", "time_of_minimum", "time_of_inflection", "startup_times", "creep_times",
           "fit_power_law", "fit_exponent", "creep_exponent", "PowerLawFit", "ExponentFit", "ratio",
           "relation_test", "RelationTest"]
