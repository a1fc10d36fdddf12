"""``alys coefficients``: the closed-form low-rate coefficients."""
from __future__ import annotations

from .common import UsageError, build_model, emit, model_args

def add(sub):
    p = sub.add_parser("coefficients",
                       help="closed-form low-rate coefficients (matched asymptotics) of an ALYS model")
    model_args(p)
    p.add_argument("--order", type=int, default=2,
                   help="highest power k of Sigma^(k/s) in sigma_M (default 2: the O(Sigma) term)")
    p.add_argument("--symbolic", action="store_true", help="print the closed forms (SymPy and LaTeX)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args):
    import sympy as sp
    from asymptotics import expand
    if args.order < 0:
        raise UsageError(f"--order must be >= 0, got {args.order}")
    model = build_model(args)
    try:
        ex = expand(model, order=args.order)
    except NotImplementedError as err:          # a model outside the engine's families
        raise UsageError(str(err)) from None
    values = ex.evaluate()
    keep = ["regime", "alpha", "alpha_c", "l", "s", "exponent", "parameter", "sigma_Y", "A", "C1",
            "C2", "prefactor", "D_prefactor", "viscosity", "D0", "sigma_M_terms"]
    payload = {k: values[k] for k in keep if k in values}
    payload["D_exponent"] = float(ex.D_exponent)
    rates = ex.rates
    payload["rate_law"] = ({"valid": True, "n": values.get("rate_exponent"),
                            "amplitude": values.get("rate_amplitude"),
                            "paper_eq5_amplitude": values.get("rate_amplitude_paper")} if rates["valid"]
                           else {"valid": False, "reason": rates["reason"]})
    if args.symbolic:
        payload["symbolic"] = {k: {"sympy": sp.sstr(v), "latex": sp.latex(v)}
                               for k, v in ex.closed_forms().items()}
    lines = [f"# {model.key()}", f"regime      {ex.regime}", f"alpha_c     {ex.alpha_c}  ({float(ex.alpha_c):.12g})",
             f"l, s        {ex.l}, {ex.s}", f"exponent    {ex.exponent}   (D tau ~ Sigma^{ex.D_exponent})"]
    lines += [f"{k:<11} {payload[k]:.12g}" for k in keep[6:15] if k in payload]
    law = payload["rate_law"]
    if not rates["valid"]:
        lines.append(f"rate law    {rates['reason']}")
    elif law["amplitude"] is None:
        lines.append(f"rate law    sigma_M - sigma_M(0) ~ K gammadot^{float(law['n']):g} (K needs --order >= 1)")
    else:
        lines.append(f"rate law    sigma_M - sigma_M(0) ~ {law['amplitude']:.12g} gammadot^{float(law['n']):g}")
    if args.symbolic:
        lines += ["", ex.summary(), "", ex.latex()]
    emit(args, payload, "\n".join(lines))
