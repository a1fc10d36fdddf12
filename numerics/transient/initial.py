"""Initial states, explicit and recorded: ``steady:S``, ``rest:S`` and ``quench``.

``steady:S``
    the exact steady state (numerics.meanfield.exact) at ``Sigma = S`` (either sign),
    evaluated on the nodes;
``rest:S``
    that steady state after cessation of flow, relaxed at ``Sigma = 0`` for
    :data:`REST_TIME` tau. The plastic activity then still decays slowly (about 1e-2
    of its flowing value for ``alpha = 0.3``, ``S = 0.01``): the state keeps ageing, and a
    different waiting time is a different initial state;
``quench``
    uniform on ``|sigma| < sigma_c_min`` on every slice (a discontinuous datum: its
    Galerkin projection undershoots by a few 1e-3 near the jump at the first steps).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from alys.core.errors import InputError
from alys.numerics.meanfield import steady_state

from .drive import RateDrive
from .grid import tail_length
from .integrate import integrate

__all__ = ["InitialState", "parse_initial", "REST_TIME"]

_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d{1,3})?\Z", re.ASCII)

#: Relaxation time (tau units) that defines ``rest:S``.
REST_TIME = 40.0


@dataclass(frozen=True)
class InitialState:
    """A parsed initial-state spec: ``kind`` in ``steady``, ``rest``, ``quench`` and its ``Sigma``."""

    kind: str
    Sigma: float = None

    @property
    def spec(self):
        return self.kind if self.Sigma is None else f"{self.kind}:{self.Sigma!r}"

    def steady(self, model, nodes=None):
        """The exact steady state this spec starts from (None for a quench)."""
        if self.Sigma is None:
            return None
        return steady_state(model, [self.Sigma], nodes=32 if nodes is None else nodes)

    def scales(self, model, nodes=None):
        """(thinnest, widest) tail length of the state itself."""
        ss = self.steady(model, nodes)
        if ss is None:
            return math.inf, 0.0
        ell = tail_length(self.Sigma, float(ss.D_tau[0]))
        return ell, ell

    def values(self, op, model, nodes=None, shift=0.0):
        """Nodal values on ``op``'s meshes, translated by ``shift`` along sigma, mass 1.

        ``shift = G0 gamma0`` is an instantaneous step strain ``gamma0`` (or the elastic
        jump of a stress step): every local stress moves by it.
        """
        if self.kind == "quench":
            cmin = float(model.sigma_c_min)
            P = np.concatenate([np.where(np.abs(m.x - shift) <= cmin * (1 + 1e-12), w / (2 * cmin), 0.0)
                                for m, w in zip(op.meshes, op.weights)])
        elif self.kind == "steady":
            ss = self.steady(model, nodes)
            P = np.concatenate([ss.P(m.x - shift, slice=j) for j, m in enumerate(op.meshes)])
        else:
            ss = self.steady(model, nodes)
            P = np.concatenate([ss.P(m.x, slice=j) for j, m in enumerate(op.meshes)])
            P = relax(op, P / (op.M @ P), REST_TIME)
            if shift:
                P = op.shifted(P, shift)
        return P / (op.M @ P)

    def mean_stress(self, op, model, nodes=None):
        """``<sigma>`` of the state (before any shift)."""
        return float(op.m_sigma @ self.values(op, model, nodes))


def relax(op, P, s_end, rtol=1e-8):
    """``P`` after ``s_end`` tau at ``Sigma = 0``."""
    return integrate(RateDrive(op, 0.0), P, s_end, rtol=rtol).P


def parse_initial(spec):
    """Read ``steady:S``, ``rest:S`` or ``quench`` (an :class:`InitialState` passes through).

    Raises
    ------
    InputError
        Naming ``initial`` and the accepted forms.
    """
    if isinstance(spec, InitialState):
        return spec
    if not isinstance(spec, str):
        raise InputError(f"initial must be a string steady:S, rest:S or quench, got {spec!r}")
    text = spec.strip()
    if text == "quench":
        return InitialState("quench")
    kind, sep, value = text.partition(":")
    if kind not in ("steady", "rest") or not sep:
        raise InputError(f"initial must be steady:S, rest:S or quench, got {spec!r}")
    if not _DECIMAL.match(value.strip()) or not math.isfinite(float(value)):
        raise InputError(f"initial {kind}:S needs a finite decimal S, got {value!r}")
    S = float(value)
    if S == 0:
        raise InputError(f"initial {kind}:S needs S != 0 (a flowing steady state), got {value!r}")
    return InitialState(kind, float(S))
