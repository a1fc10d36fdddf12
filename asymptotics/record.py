"""An ordered record of a derivation: what equation, what was solved or matched, what came out.

Every field that carries mathematics holds SymPy objects (``Eq``, expressions, tuples or
dicts of them), so that a renderer can typeset them; :meth:`Record.text` is the plain-text
rendering used for now. A LaTeX appendix renderer only needs to walk :attr:`Record.steps`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

__all__ = ["Step", "Record", "Eq", "model_statement"]


def Eq(lhs, rhs):
    """An unevaluated ``sympy.Eq`` (evaluating one asks SymPy to decide equality: slow)."""
    return sp.Eq(lhs, rhs, evaluate=False)


@dataclass
class Step:
    """One step of a derivation.

    Attributes
    ----------
    title : str
        Short name of the step ("closure at leading order").
    equations : tuple
        The equations worked on (SymPy ``Eq`` or expressions).
    action : str
        What was done with them ("solved for u_1", "matched at +-sigma_c").
    result : object
        The outcome as SymPy objects (an ``Eq``, a dict ``symbol -> expr`` or a tuple).
    note : str
        Evaluation remarks, e.g. which integrals were left to quadrature.
    """

    title: str
    equations: tuple = ()
    action: str = ""
    result: object = None
    note: str = ""

    def text(self, index):
        lines = [f"[{index}] {self.title}"]
        for eq in self.equations:
            lines.append(f"    {_plain(eq)}")
        if self.action:
            lines.append(f"    -> {self.action}")
        if self.result is not None:
            items = self.result.items() if isinstance(self.result, dict) else None
            if items is not None:
                lines += [f"    {_plain(k)} = {_plain(v)}" for k, v in items]
            else:
                lines.append(f"    => {_plain(self.result)}")
        if self.note:
            lines.append(f"    ({self.note})")
        return "\n".join(lines)


def _plain(obj):
    if isinstance(obj, sp.Basic):
        return sp.sstr(obj)
    if isinstance(obj, (tuple, list)):
        return "(" + ", ".join(_plain(o) for o in obj) + ")"
    return str(obj)


@dataclass
class Record:
    """The ordered steps of one expansion."""

    title: str = ""
    steps: list = field(default_factory=list)

    def add(self, title, equations=(), action="", result=None, note=""):
        if isinstance(equations, sp.Basic):
            equations = (equations,)
        self.steps.append(Step(title, tuple(equations), action, result, note))
        return self.steps[-1]

    def text(self):
        """Plain-text rendering, one numbered block per step."""
        head = [self.title, "=" * len(self.title)] if self.title else []
        return "\n\n".join(["\n".join(head)] + [st.text(i + 1) for i, st in enumerate(self.steps)]).strip() + "\n"

    def __len__(self):
        return len(self.steps)

    def __iter__(self):
        return iter(self.steps)


def model_statement(model):
    """The model the derivation starts from, as a :class:`Step`: eq. (1), the closure and the laws.

    Built from the model description itself (its distributions and laws as SymPy objects),
    so that a renderer states exactly the model the engine expanded.
    """
    sig, sc, t, gd = sp.symbols("sigma sigma_c t gammadot", real=True)
    P = sp.Function("P")(sig, sc, t)
    D, G0, Gp, Gm, Gam, nu = (sp.Symbol(n) for n in ("D", "G0", "Gamma_+", "Gamma_-", "Gamma", "nu"))
    Dp, Dm, rho = sp.Function("Delta_+"), sp.Function("Delta_-"), sp.Function("rho")
    evolution = Eq(P.diff(t), -G0 * sp.Symbol("gammadot") * P.diff(sig) + D * P.diff(sig, 2) - nu * P
                   + Gp * Dp(sig, sc) * rho(sc) + Gm * Dm(sig, sc) * rho(sc))
    laws = model.laws
    return Step(
        "model",
        equations=(evolution, Eq(D, sp.Symbol("alpha") * Gam), Eq(Gam, Gp + Gm),
                   Eq(rho(sc), _density(model.thresholds, sc)),
                   Eq(Dp(sig, sc), _density(model.residual, sig)),
                   Eq(Dm(sig, sc), Dp(-sig, sc)),
                   Eq(sp.Symbol("alpha"), model.alpha),
                   Eq(G0, laws.g0 * gd ** laws.psi1), Eq(sp.Symbol("tau"), laws.tau0 * gd ** -laws.psi2)),
        action="eq. (1) with the closure D = alpha Gamma and the laws of eq. (3)")


def _density(dist, x):
    """A distribution of :mod:`alys.core.model` as a SymPy density in ``x`` (DiracDelta for atoms)."""
    if getattr(dist, "atomic", True) and hasattr(dist, "atoms"):
        values, weights = dist.atoms()
        return sp.Add(*(w * sp.DiracDelta(x - v) for v, w in zip(values, weights)), evaluate=False)
    a, b = dist.support
    if type(dist).__name__ == "Uniform":
        return sp.Piecewise((1 / (b - a), (x >= a) & (x <= b)), (0, True))
    return sp.Function(r"rho_" + type(dist).__name__)(x)
