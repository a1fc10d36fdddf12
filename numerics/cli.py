"""The ``alys`` command line (also ``python -m numerics``).

Thin by design: each command parses its arguments, calls the library and prints.
Every command takes ``--json``. Bad input exits with status 2 and a one-line message.
"""
from __future__ import annotations

import argparse
import json
import sys

from .result import to_jsonable

__all__ = ["main"]


class UsageError(ValueError):
    """Bad command-line input, reported as one line."""


def _model_args(p, alpha_required=True):
    p.add_argument("--alpha", required=alpha_required, help="closure coefficient in D = alpha*Gamma (> 0)")
    p.add_argument("--residual", default="dirac:0",
                   help="residual stress Delta+: dirac:X, uniform:A,B, ... (default dirac:0, full relaxation)")
    p.add_argument("--thresholds", default="dirac:1",
                   help="yield thresholds rho: dirac:X, discrete:V1@W1,V2@W2,..., uniform:A,B (default dirac:1)")
    p.add_argument("--g0", default="1", help="G0 = g0 * gammadot**psi1 (default 1)")
    p.add_argument("--psi1", default="0", help="exponent of G0(gammadot) (default 0)")
    p.add_argument("--tau0", default="1", help="tau = tau0 * gammadot**(-psi2) (default 1)")
    p.add_argument("--psi2", default="0", help="exponent of tau(gammadot) (default 0)")


def _model(args):
    from asymptotics.model import Laws, Model, parse_spec
    laws = Laws(g0=args.g0, psi1=args.psi1, tau0=args.tau0, psi2=args.psi2)
    return Model(args.alpha, thresholds=parse_spec(args.thresholds, "--thresholds"),
                 residual=parse_spec(args.residual, "--residual"), laws=laws)


def _floats(values, name):
    out = []
    for v in values:
        try:
            out.append(float(v))
        except ValueError:
            raise UsageError(f"{name} must be numbers, got {v!r}") from None
    return out


def _table(rows, columns):
    """Plain aligned table of dict rows."""
    def fmt(v):
        return f"{v:.12g}" if isinstance(v, float) else str(v)
    cells = [[fmt(r.get(c, "")) for c in columns] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(columns)]
    lines = ["  ".join(c.rjust(w) for c, w in zip(columns, widths))]
    lines += ["  ".join(v.rjust(w) for v, w in zip(row, widths)) for row in cells]
    return "\n".join(lines)


def _emit(args, payload, text):
    print(json.dumps(to_jsonable(payload), indent=1) if args.json else text)


# --- flowcurve -------------------------------------------------------------------------

def _add_flowcurve(sub):
    p = sub.add_parser("flowcurve", help="steady-state flow curve sigma_M(Sigma) of an ALYS model")
    _model_args(p)
    grid = p.add_mutually_exclusive_group()
    grid.add_argument("--Sigma", nargs="+", help="effective rates Sigma = G0*gammadot*tau (> 0)")
    grid.add_argument("--gammadot", nargs="+", help="shear rates (> 0), mapped through the G0 and tau laws")
    p.add_argument("--method", default="exact", help="solver: exact (default) or bvp")
    p.add_argument("--precision", type=int, default=None,
                   help="decimal digits for an mpmath solve (default: float64)")
    p.add_argument("--tol", type=float, default=None, help="solver tolerance (bvp)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_run_flowcurve)


def _run_flowcurve(args):
    from .flow import flow_curve
    model = _model(args)
    if args.Sigma is None and args.gammadot is None:
        args.Sigma = ["1e-8", "1e-6", "1e-4", "1e-2", "1"]
    kw = {"Sigma": _floats(args.Sigma, "--Sigma")} if args.Sigma else {
        "gammadot": _floats(args.gammadot, "--gammadot")}
    options = {}
    if args.precision is not None:
        options["dps"] = args.precision
    if args.tol is not None:
        options["tol"] = args.tol
    curve = flow_curve(model, method=args.method, **kw, **options)
    rows = curve.records()
    cols = ["gammadot", "Sigma", "sigma_M", "D", "Gamma", "Gamma_plus", "Gamma_minus", "error_estimate"]
    _emit(args, rows, f"# {model.key()}  method={curve.method}\n" + _table(rows, cols))


# --- registry --------------------------------------------------------------------------

COMMANDS = [_add_flowcurve]


def build_parser():
    parser = argparse.ArgumentParser(prog="alys", description=__doc__.splitlines()[0])
    from . import __version__
    parser.add_argument("--version", action="version", version=f"alys {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for add in COMMANDS:
        add(sub)
    return parser


def main(argv=None):
    """Entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status = args.func(args)
    except (ValueError, UsageError) as err:
        print(f"alys {args.command}: error: {err}", file=sys.stderr)
        return 2
    except Exception as err:  # solver failures carry their diagnostics in the message
        from .result import SolverError
        if isinstance(err, SolverError):
            print(f"alys {args.command}: solver failed: {err}", file=sys.stderr)
            return 3
        raise
    return 0 if status is None else int(status)
