"""Transient dynamics of eq. (1): start-up, creep, relaxation, SAOS and LAOS.

Method: spectral elements (GLL, degree ``p``) on layer-fitted meshes per threshold slice
(:mod:`.grid`), the weak form of eq. (1) with the closure ``D = alpha Gamma``
(:mod:`.operator`), rate or stress control (:mod:`.drive`), RODAS4 stepping with the
rank-2 closure Jacobian by Woodbury (:mod:`.integrate`), initial states (:mod:`.initial`:
``steady:S``, ``rest:S``, ``quench``, ``unstressed[:W]``), protocols (:mod:`.protocols`,
:mod:`.oscillatory`) and results (:mod:`.results`). Arguments are validated once, here
(:mod:`.checks`, ranges and defaults from :mod:`alys.core.limits`); keyword and file names
follow the quantity table (:mod:`alys.core.quantities`).
"""
from .initial import InitialState, parse_initial
from .oscillatory import laos, saos, steady_discrete
from .protocols import creep, relaxation, startup
from .results import Spectrum, TimeSeries

__all__ = ["startup", "creep", "relaxation", "saos", "laos", "steady_discrete", "TimeSeries",
           "Spectrum", "InitialState", "parse_initial"]
