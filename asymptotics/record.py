"""An ordered record of a derivation: what equation, what was solved or matched, what came out.

Every field that carries mathematics holds SymPy objects (``Eq``, expressions, tuples or
dicts of them), so that a renderer can typeset them; :meth:`Record.text` is the plain-text
rendering used for now. A LaTeX appendix renderer only needs to walk :attr:`Record.steps`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

__all__ = ["Step", "Record", "Eq"]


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
