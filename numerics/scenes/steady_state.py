"""``kind = "steady_state"``: a mean-field flow curve that also gives the density ``P(sigma)`` (eq. (5)).

As ``flow_curve`` (:mod:`.meanfield`), plus the observable ``P`` and the key ``sigma``
(the stresses at which ``P`` is given; default :data:`.meanfield.P_POINTS` points over the
thresholds' range). The lattice does not run this kind.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from .meanfield import FlowCurve

__all__ = ["SteadyState"]


@dataclass(frozen=True, kw_only=True)
class SteadyState(FlowCurve):
    """A flow curve with ``P(sigma)`` at each point (see the module docstring)."""

    name: ClassVar[str] = "steady_state"
    density: ClassVar[bool] = True
    lattice_runs: ClassVar[bool] = False
