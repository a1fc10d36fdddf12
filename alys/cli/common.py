"""What every command shares: model options, number lists, tables and output."""
from __future__ import annotations

import json

from alys.errors import InputError
from alys.io import to_jsonable

__all__ = ["UsageError", "model_args", "build_model", "floats", "format_table", "emit"]


class UsageError(InputError):
    """Bad command-line input, reported as one line."""


def model_args(p, alpha_required=True):
    p.add_argument("--alpha", required=alpha_required, help="closure coefficient in D = alpha*Gamma (> 0)")
    p.add_argument("--residual", default="dirac:0",
                   help="residual stress Delta+: dirac:X, uniform:A,B, gaussian:MU,SD,A,B (default dirac:0, full relaxation)")
    p.add_argument("--thresholds", default="dirac:1",
                   help="yield thresholds rho: dirac:X, discrete:V1@W1,V2@W2,..., uniform:A,B, gaussian:MU,SD,A,B (default dirac:1)")
    p.add_argument("--g0", default="1", help="G0 = g0 * gammadot**psi1 (default 1)")
    p.add_argument("--psi1", default="0", help="exponent of G0(gammadot) (default 0)")
    p.add_argument("--tau0", default="1", help="tau = tau0 * gammadot**(-psi2) (default 1)")
    p.add_argument("--psi2", default="0", help="exponent of tau(gammadot) (default 0)")


def build_model(args):
    from alys.model import Laws, Model, parse_spec
    laws = Laws(g0=args.g0, psi1=args.psi1, tau0=args.tau0, psi2=args.psi2)
    return Model(args.alpha, thresholds=parse_spec(args.thresholds, "--thresholds"),
                 residual=parse_spec(args.residual, "--residual"), laws=laws)


def floats(values, name):
    out = []
    for v in values:
        try:
            out.append(float(v))
        except ValueError:
            raise UsageError(f"{name} must be numbers, got {v!r}") from None
    return out


def format_table(rows, columns):
    """Plain aligned table of dict rows."""
    def fmt(v):
        return f"{v:.12g}" if isinstance(v, float) else str(v)
    cells = [[fmt(r.get(c, "")) for c in columns] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(columns)]
    lines = ["  ".join(c.rjust(w) for c, w in zip(columns, widths))]
    lines += ["  ".join(v.rjust(w) for v, w in zip(row, widths)) for row in cells]
    return "\n".join(lines)


def emit(args, payload, text):
    print(json.dumps(to_jsonable(payload), indent=1) if args.json else text)
