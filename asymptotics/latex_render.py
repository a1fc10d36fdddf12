"""Typesetting of SymPy objects in the paper's notation, with long expressions broken up.

:class:`Printer` renames the engine's symbols and functions (``Sigma`` -> ``\\Sigma_{\\dot\\gamma}``,
``d`` -> ``D\\tau``, ``E`` -> an average, the Robin lengths ``rho_+-`` -> ``\\lambda_\\pm`` since
``\\rho`` is the threshold distribution). :func:`display` turns ``lhs = expr`` into a display
that fits the text width: a long quotient gets its numerator and denominator named, a long
factor its own name, and every long sum is broken over lines of an ``align*`` (which may break across pages).
"""
from __future__ import annotations

import re

import sympy as sp
from sympy.printing.latex import LatexPrinter

__all__ = ["Printer", "display", "width", "text", "LIMIT"]

#: Widest display line, in visible characters (about 330 pt at 10 pt; the text is 455 pt).
LIMIT = 62

#: Symbol names of the engine -> the paper's LaTeX.
SYMBOLS = {
    "Sigma": r"\Sigma_{\dot\gamma}", "sigma_M": r"\sigma_M", "sigma_M(0)": r"\sigma_M(0)",
    "sigma_Y": r"\sigma_Y", "sigma": r"\sigma", "sigma_c": r"\sigma_c", "alpha": r"\alpha",
    "alpha_c": r"\alpha_c", "d": r"D\tau", "epsilon": r"\varepsilon", "kappa": r"\kappa",
    "rho_+": r"\lambda_+", "rho_-": r"\lambda_-", "g_+": r"\tau\Gamma_+", "g_-": r"\tau\Gamma_-",
    "w": r"\rho(\sigma_c)", "pi_+": r"\pi_+", "gammadot": r"\dot\gamma", "Gamma": r"\Gamma",
    "Gamma_+": r"\Gamma_+", "Gamma_-": r"\Gamma_-", "G0": "G_0", "nu": r"\nu(\sigma,\sigma_c)",
    "tau": r"\tau", "eta": r"\eta", "eta(alpha)": r"\eta", "l/s": r"\ell/s", "F_m0": "F_{m0}",
    "F_01": "F_{01}", "prefactor": r"\sigma_M/\Sigma_{\dot\gamma}^{1/s}",
    "D_prefactor": r"D\tau/\Sigma_{\dot\gamma}^{2\ell/s}", "K": "K",
    "O(u^3, u eps, eps^2)": r"O(u^3, u\varepsilon, \varepsilon^2)",
    "f_out(c) + rho_+ f_out'(c)": r"f_{\rm out}(\sigma_c) + \lambda_+ f_{\rm out}'(\sigma_c)",
    "f_out(-c) - rho_- f_out'(-c)": r"f_{\rm out}(-\sigma_c) - \lambda_- f_{\rm out}'(-\sigma_c)",
    "v_0": "v_0", "C1": "C_1", "C2": "C_2", "A": "A",
}

#: Undefined functions of the engine -> LaTeX heads.
FUNCTIONS = {"P": r"\mathcal{P}", "Delta_+": r"\Delta_+", "Delta_-": r"\Delta_-", "rho": r"\rho",
             "f": "f", "p": "p", "phi": r"\phi", "psi": r"\psi"}


class Printer(LatexPrinter):
    """LaTeX in the paper's notation; ``names`` maps particular Symbol objects to LaTeX."""

    def __init__(self, names=None):
        super().__init__({"mul_symbol": None})
        self._names = dict(names or {})

    def _print_Symbol(self, expr, style="plain"):
        if expr in self._names:
            return self._names[expr]
        if expr.name in SYMBOLS:
            return SYMBOLS[expr.name]
        if re.fullmatch(r"G_\d+", expr.name):              # the stress series, not the modulus G_0
            return r"\mathcal{G}_{%s}" % expr.name[2:]
        if " " in expr.name:
            return r"\text{%s}" % text(expr.name)
        return super()._print_Symbol(expr, style)

    def _print_Function(self, expr, exp=None):
        name = type(expr).__name__
        args = ", ".join(self._print(a) for a in expr.args)
        if name == "E":                                    # renewal-reward average
            tex = r"\langle %s \rangle" % args
        elif name in FUNCTIONS:
            tex = f"{FUNCTIONS[name]}({args})"
        elif isinstance(expr, sp.core.function.AppliedUndef):
            tex = r"\operatorname{%s}(%s)" % (name.replace("_", r"\_"), args)
        else:
            return super()._print_Function(expr, exp)
        return tex if exp is None else f"{tex}^{{{exp}}}"

    def _print_Heaviside(self, expr, exp=None):
        tex = r"\theta(%s)" % self._print(expr.args[0])
        return tex if exp is None else f"{tex}^{{{exp}}}"

    def _print_Derivative(self, expr):
        f, (var, n) = expr.expr, expr.variable_count[0]
        if len(expr.variable_count) == 1 and isinstance(f, sp.core.function.AppliedUndef):
            power = "" if n == 1 else f"^{{{n}}}"
            return r"\partial_{%s}%s %s" % (self._print(var), power, self._print(f))
        return super()._print_Derivative(expr)


def text(s):
    """Plain text of the engine (``+-sigma_c``, ``<phi>``) made safe for LaTeX text mode."""
    table = {"\\": r"\textbackslash{}", "_": r"\_", "^": r"\^{}", "<": r"\textless{}",
             ">": r"\textgreater{}", "{": r"\{", "}": r"\}", "&": r"\&", "%": r"\%", "#": r"\#",
             "$": r"\$", "~": r"$\sim$"}
    return "".join(table.get(ch, ch) for ch in s)


def width(tex):
    """Visible width of a LaTeX math string, in characters (a fraction counts its wider part)."""
    tex = re.sub(r"\\(left|right|bigl|bigr|Bigl|Bigr|operatorname|mathcal|mathrm|rm|text|quad|,|;)", "", tex)
    tex = re.sub(r"\\[a-zA-Z]+", "x", tex)
    tex = re.sub(r"\^\{([^{}]*)\}", lambda m: "y" * ((len(m.group(1)) + 1) // 2), tex)
    return len(re.sub(r"[{}^_ ]", "", tex))


def _terms(pr, expr):
    """The printed terms of a sum, in the printer's order, each with its sign in front."""
    out = []
    for term in pr._as_ordered_terms(expr):
        t = pr._print(term)
        out.append(t if t.startswith("-") else "+ " + t)
    if out and out[0].startswith("+ "):
        out[0] = out[0][2:]
    return out


def _lines(pr, expr, room):
    """A sum broken into lines no wider than ``room`` (a single long term stays whole)."""
    if not isinstance(expr, sp.Add):
        return [pr._print(expr)]
    lines, cur = [], ""
    for t in _terms(pr, expr):
        if cur and width(cur + t) > room:
            lines.append(cur)
            cur = ""
        cur += (" " if cur else "") + t
    return lines + [cur]


def _shrink(expr, base, defs, pr, fresh):
    """``expr`` with its long factors replaced by new names, their definitions in ``defs``."""
    if width(pr._print(expr)) <= LIMIT or isinstance(expr, sp.Add):
        return expr
    num, den = sp.fraction(expr)
    if den != 1:
        parts = []
        for part, label in ((num, r"\mathcal{N}"), (den, r"\mathcal{D}")):
            if width(pr._print(part)) > LIMIT // 2:
                sym = fresh(f"{label}_{{{base}}}")
                slot = len(defs)
                defs.append((sym, None))          # defined after its use, before its parts
                defs[slot] = (sym, _shrink(part, base, defs, pr, fresh))
                parts.append(sym)
            else:
                parts.append(part)
        return sp.Mul(parts[0], sp.Pow(parts[1], -1, evaluate=False), evaluate=False)
    if isinstance(expr, sp.Mul):
        factors = []
        for f in expr.args:
            if isinstance(f, (sp.Add, sp.Pow)) and width(pr._print(f)) > LIMIT // 2:
                sym = fresh(rf"\mathcal{{S}}_{{{base}}}" if not defs else rf"\mathcal{{S}}_{{{base},{len(defs)}}}")
                defs.append((sym, f))
                factors.append(sym)
            else:
                factors.append(f)
        return sp.Mul(*factors, evaluate=False)
    return expr


def display(lhs, expr, pr, base="X", relation="="):
    """A LaTeX display of ``lhs = expr`` that fits the text width.

    ``lhs`` is LaTeX (str) or SymPy. Long quotients and factors are named (``\\mathcal N_X``,
    ``\\mathcal D_X``, ``\\mathcal S_{X,i}``), and every long sum is broken over the lines of an ``align*``.
    """
    lhs = lhs if isinstance(lhs, str) else pr._print(lhs)
    counter = {}

    def fresh(tex):
        counter[tex] = counter.get(tex, 0) + 1
        sym = sp.Symbol(f"_name{len(pr._names)}")
        pr._names[sym] = tex
        return sym

    defs = []
    top = _shrink(expr, base, defs, pr, fresh) if isinstance(expr, sp.Basic) else expr
    rows = _rows(lhs, top, pr, relation)
    for sym, value in defs:
        rows += _rows(pr._print(sym), value, pr, "=")
    body = " \\\\\n".join(rows)
    return "\\begin{align*}\n" + body + "\n\\end{align*}"


def _rows(lhs, expr, pr, relation):
    lines = _lines(pr, expr, LIMIT - min(width(lhs), 12)) if isinstance(expr, sp.Basic) else [str(expr)]
    rows = [f"{lhs} &{relation} {lines[0]}"]
    rows += [rf"&\quad {ln}" for ln in lines[1:]]
    return rows
