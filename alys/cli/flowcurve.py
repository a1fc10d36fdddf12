"""``alys flowcurve``: the steady-state flow curve of a mean-field model."""
from __future__ import annotations

from .common import build_model, emit, floats, format_table, model_args

def add(sub):
    p = sub.add_parser("flowcurve", help="steady-state flow curve sigma_M(Sigma) of an ALYS model")
    model_args(p)
    grid = p.add_mutually_exclusive_group()
    grid.add_argument("--Sigma", nargs="+", help="effective rates Sigma = G0*gammadot*tau (> 0)")
    grid.add_argument("--gammadot", nargs="+", help="shear rates (> 0), mapped through the G0 and tau laws")
    p.add_argument("--method", default="exact", help="solver: exact (default) or bvp")
    p.add_argument("--precision", type=int, default=None,
                   help="decimal digits for an mpmath solve (default: float64)")
    p.add_argument("--tol", type=float, default=None, help="solver tolerance (bvp)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args):
    from numerics.meanfield.flow import flow_curve
    model = build_model(args)
    if args.Sigma is None and args.gammadot is None:
        args.Sigma = ["1e-8", "1e-6", "1e-4", "1e-2", "1"]
    kw = {"Sigma": floats(args.Sigma, "--Sigma")} if args.Sigma else {
        "gammadot": floats(args.gammadot, "--gammadot")}
    options = {}
    if args.precision is not None:
        options["dps"] = args.precision
    if args.tol is not None:
        options["tol"] = args.tol
    curve = flow_curve(model, method=args.method, **kw, **options)
    rows = curve.records()
    cols = ["gammadot", "Sigma", "sigma_M", "D", "Gamma", "Gamma_plus", "Gamma_minus", "error_estimate"]
    emit(args, rows, f"# {model.key()}  method={curve.method}\n" + format_table(rows, cols))
