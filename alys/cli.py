"""The ``alys`` command line (also ``python -m numerics``).

Thin by design: each command parses its arguments, calls the library and prints.
Every command takes ``--json``. Bad input exits with status 2 and a one-line message.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

from .io import atomic_write, to_jsonable

__all__ = ["main"]


class UsageError(ValueError):
    """Bad command-line input, reported as one line."""


def _model_args(p, alpha_required=True):
    p.add_argument("--alpha", required=alpha_required, help="closure coefficient in D = alpha*Gamma (> 0)")
    p.add_argument("--residual", default="dirac:0",
                   help="residual stress Delta+: dirac:X, uniform:A,B, gaussian:MU,SD,A,B (default dirac:0, full relaxation)")
    p.add_argument("--thresholds", default="dirac:1",
                   help="yield thresholds rho: dirac:X, discrete:V1@W1,V2@W2,..., uniform:A,B, gaussian:MU,SD,A,B (default dirac:1)")
    p.add_argument("--g0", default="1", help="G0 = g0 * gammadot**psi1 (default 1)")
    p.add_argument("--psi1", default="0", help="exponent of G0(gammadot) (default 0)")
    p.add_argument("--tau0", default="1", help="tau = tau0 * gammadot**(-psi2) (default 1)")
    p.add_argument("--psi2", default="0", help="exponent of tau(gammadot) (default 0)")


def _model(args):
    from .model import Laws, Model, parse_spec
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
    from numerics.meanfield.flow import flow_curve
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


# --- fit -------------------------------------------------------------------------------

def _add_fit(sub):
    p = sub.add_parser("fit", help="Herschel-Bulkley fit of measured flow curves, with exponent "
                                   "error bars and their drift over fitting windows")
    p.add_argument("file", help="CSV or whitespace text: shear-rate and stress columns, "
                                "optional sample and stress-error columns")
    p.add_argument("--x-col", help="shear-rate column (header name or 1-based position)")
    p.add_argument("--y-col", help="stress column (header name or 1-based position)")
    p.add_argument("--group-col", help="sample column (header name or 1-based position)")
    p.add_argument("--err-col", help="stress-error column, or 'none' to ignore a detected one")
    p.add_argument("--branches", default="split", choices=["split", "flag", "up", "down", "error"],
                   help="up-and-down sweeps: split into two curves (default), flag, keep one, error")
    p.add_argument("--min-points", type=int, default=5,
                   help="smallest fitting window of the window scan (default 5)")
    p.add_argument("--residuals", default="relative", choices=["relative", "absolute"],
                   help="minimise relative (default) or absolute residuals")
    p.add_argument("--bootstrap", type=int, default=0, help="residual-bootstrap refits (default 0)")
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    p.add_argument("--model", action="store_true",
                   help="also fit the mean-field model (sigma_c, alpha, G0*tau) and report alpha/alpha_c")
    p.add_argument("--partial", action="store_true",
                   help="with the model fit, free the residual stress x0 (partial relaxation); implies --model")
    p.add_argument("--json", action="store_true", help="print JSON, one object per sample")
    p.set_defaults(func=_run_fit)


def _run_fit(args):
    from numerics.fitting.data import read_flow_curves
    from numerics.fitting.hb import fit_hb, window_scan
    if args.min_points < 4:
        raise UsageError(f"--min-points must be >= 4, got {args.min_points}")
    if args.bootstrap < 0:
        raise UsageError(f"--bootstrap must be >= 0, got {args.bootstrap}")
    table = read_flow_curves(args.file, x_col=args.x_col, y_col=args.y_col,
                             group_col=args.group_col, err_col=args.err_col, branches=args.branches)
    for w in table.warnings:
        print(f"alys fit: warning: {w}", file=sys.stderr)
    out = []
    for s in table.samples:
        f = fit_hb(s.gammadot, s.sigma, s.sigma_err, residuals=args.residuals,
                   bootstrap=args.bootstrap, seed=args.seed)
        row = {"sample": s.sample, "branch": s.branch, "npoints": f.ndata,
               "window": list(f.window), "sigma_y": f.sigma_y, "sigma_y_err": f.sigma_y_err,
               "A": f.A, "A_err": f.A_err, "n": f.n, "n_err": f.n_err, "tau": f.tau,
               "tau_err": f.tau_err, "redchi": f.redchi, "residuals": f.residual_kind,
               "success": f.success, "message": f.message}
        if f.bootstrap is not None:
            row["bootstrap_std"] = dict(zip(["sigma_y", "A", "n"], f.bootstrap.std))
        if f.ndata >= args.min_points:
            scan = window_scan(s.gammadot, s.sigma, s.sigma_err, min_points=args.min_points,
                               residuals=args.residuals)
            row.update(n_err_window=scan.n_sys, n_err_total=scan.n_total_err,
                       n_range=list(scan.n_range), windows=scan.records())
        else:
            row.update(n_err_window=None, n_err_total=None, n_range=None, windows=[])
        if args.model or args.partial:
            from numerics.fitting.modelfit import fit_model
            row["model"] = fit_model(s.gammadot, s.sigma, s.sigma_err, partial=args.partial,
                                     residuals=args.residuals,
                                     source=f"{args.file}:{s.sample}").summary()
        out.append(row)
    units = table.units
    head = (f"# {args.file}: shear rate {table.columns['x']!r} [{units['x'] or '?'}], "
            f"stress {table.columns['y']!r} [{units['y'] or '?'}]"
            + (f", errors {table.columns['err']!r}" if table.columns["err"] else "")
            + "; values in 1/s and Pa where the unit is known"
            + "\n# n_err: covariance; n_win: drift over windows of >= "
            + f"{args.min_points} points; n_tot = hypot(n_err, n_win)")
    cols = ["sample", "npoints", "sigma_y", "sigma_y_err", "A", "A_err", "n", "n_err",
            "n_win", "n_tot", "redchi", "windows"]
    rows = [{**r, "n_win": r["n_err_window"] if r["n_err_window"] is not None else "",
             "n_tot": r["n_err_total"] if r["n_err_total"] is not None else "",
             "windows": len(r["windows"])} for r in out]
    text = head + "\n" + _table(rows, cols)
    if args.model or args.partial:
        mcols = ["sample", "sigma_c", "sigma_c_err", "alpha", "alpha_err", "G0tau", "G0tau_err",
                 "x0", "x0_err", "alpha_over_alpha_c", "alpha_over_alpha_c_err", "regime",
                 "sigma_Y", "redchi"]
        text += ("\n\n# mean-field model: sigma_M = sigma_c F(alpha/sigma_c^2, x0/sigma_c; "
                 "G0tau gammadot/sigma_c)\n"
                 + _table([{**r["model"], "sample": r["sample"]} for r in out], mcols))
    _emit(args, out, text)
    ok = all(r["success"] and r.get("model", {}).get("success", True) for r in out)
    return 0 if ok else 1


# --- lattice ---------------------------------------------------------------------------

def _add_lattice(sub):
    p = sub.add_parser("lattice", help="2-D elasto-plastic lattice model (Eshelby propagator): one steady run")
    p.add_argument("--L", type=int, default=32, help="linear lattice size (>= 4, default 32)")
    p.add_argument("--gamma-c", type=float, default=0.01, help="local recovery strain gamma_c (or gamma_c0), > 0")
    p.add_argument("--gammadot", type=float, default=0.01, help="imposed shear rate, > 0")
    p.add_argument("--strain", type=float, default=6.0, help="total strain (default 6)")
    p.add_argument("--discard", type=float, default=3.0, help="transient strain discarded (default 3)")
    p.add_argument("--seed", type=int, default=1, help="seed (default 1)")
    p.add_argument("--psi1", type=float, default=0.0, help="G0 = g0*gammadot**psi1 (default 0)")
    p.add_argument("--psi2", type=float, default=0.0, help="gamma_c = gamma_c0*gammadot**(-psi2) (default 0)")
    p.add_argument("--g0", type=float, default=1.0, help="g0 (default 1)")
    p.add_argument("--g0-in", default="full", help="where G0(gammadot) enters: full, loading, loading+recovery")
    p.add_argument("--dt", type=float, default=0.01, help="Euler step (default 0.01, < 2)")
    p.add_argument("--preset", default=None, help="named parameter set (default, flat)")
    p.add_argument("--float32", action="store_true", help="single precision")
    p.add_argument("--backend", default="auto", choices=["auto", "numpy", "numba"],
                   help="per-step kernels (same numbers; numba needs alys[fast]; default auto)")
    p.add_argument("--checkpoint", default=None, help="checkpoint file (.npz) to write / resume")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_run_lattice)


def _run_lattice(args):
    import numpy as np
    from numerics.lattice.engine import LatticeModel
    model = LatticeModel(args.L, args.gamma_c, g0=args.g0, psi1=args.psi1, psi2=args.psi2, g0_in=args.g0_in,
                         dt=args.dt, preset=args.preset, dtype=np.float32 if args.float32 else np.float64,
                         backend=args.backend)
    r = model.run(args.gammadot, args.strain, args.seed, discard=args.discard, checkpoint=args.checkpoint)
    payload = r.summary()
    payload["seed"] = args.seed
    payload["seed_sequence"] = r.seed
    text = (f"# lattice L={args.L} gamma_c={args.gamma_c:g} gammadot={args.gammadot:g} seed={args.seed}\n"
            f"sigma_M = {r.sigma_M:.6f} +- {r.sigma_M_err:.1e}  plastic_fraction = {r.plastic_fraction_mean:.4f}"
            f"  steps = {r.steps} ({r.steps_jumped} jumped)  wall = {r.wall_s:.2f} s")
    _emit(args, payload, text)
    return 0 if r.success else 3


# --- coefficients ----------------------------------------------------------------------

def _add_coefficients(sub):
    p = sub.add_parser("coefficients",
                       help="closed-form low-rate coefficients (matched asymptotics) of an ALYS model")
    _model_args(p)
    p.add_argument("--order", type=int, default=2,
                   help="highest power k of Sigma^(k/s) in sigma_M (default 2: the O(Sigma) term)")
    p.add_argument("--symbolic", action="store_true", help="print the closed forms (SymPy and LaTeX)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_run_coefficients)


def _run_coefficients(args):
    import sympy as sp
    from asymptotics import expand
    if args.order < 0:
        raise UsageError(f"--order must be >= 0, got {args.order}")
    model = _model(args)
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
    _emit(args, payload, "\n".join(lines))


# --- verify ----------------------------------------------------------------------------

def _add_verify(sub):
    p = sub.add_parser("verify", help="every predicted exponent beside its measured value (the main job)")
    p.add_argument("--quick", action="store_true", help="reduced set, under ~30 s")
    p.add_argument("--no-lattice", action="store_true", help="mean-field rows only")
    p.add_argument("--strict", action="store_true", help="a failing lattice row also fails the exit status")
    p.add_argument("--out", default="alys-verify", help="folder for verify.json, verify.csv and PNGs")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                   help="processes for independent checks (default: up to 2)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_run_verify)


def _run_verify(args):
    from concurrent.futures import ProcessPoolExecutor
    from numerics.verify.table import verify, write_outputs
    if args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")

    done = []

    def show(row):
        # keep every finished row on disk, so an interrupted run loses nothing
        done.append(row)
        atomic_write(os.path.join(args.out, "verify.partial.json"), {"rows": done})
        if not args.json:
            print(f"  {'PASS' if row['pass'] else 'FAIL'}  {row['prediction']:16s} {row['case']} "
                  f"[{row['method']}, {row['wall_s']:.1f} s]", file=sys.stderr, flush=True)

    if args.workers > 1:
        with ProcessPoolExecutor(args.workers) as pool:
            result = verify(quick=args.quick, lattice=not args.no_lattice, pool=pool, progress=show)
    else:
        result = verify(quick=args.quick, lattice=not args.no_lattice, progress=show)
    written, note = write_outputs(result, args.out)
    partial = os.path.join(args.out, "verify.partial.json")
    if os.path.exists(partial):
        os.remove(partial)
    if args.json:
        print(json.dumps(result.to_json(), indent=1))
    else:
        print(result.table())
        print(f"\nwrote {', '.join(written)}" + (f"\n{note}" if note else ""))
        print(f"{'all mean-field rows pass' if result.ok else 'MEAN-FIELD FAILURE'}; "
              f"{sum(r['pass'] for r in result.rows)}/{len(result.rows)} rows pass; {result.wall_s:.0f} s")
    return 0 if (result.strict_ok if args.strict else result.ok) else 1


# --- registry --------------------------------------------------------------------------

COMMANDS = [_add_verify, _add_flowcurve, _add_coefficients, _add_fit, _add_lattice]


def build_parser():
    parser = argparse.ArgumentParser(prog="alys", description=__doc__.splitlines()[0])
    from ._version import __version__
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
    except (ValueError, UsageError, ImportError) as err:   # bad input, or an option whose extra is missing
        print(f"alys {args.command}: error: {err}", file=sys.stderr)
        return 2
    except Exception as err:  # solver failures carry their diagnostics in the message
        from .result import SolverError
        if isinstance(err, SolverError):
            print(f"alys {args.command}: solver failed: {err}", file=sys.stderr)
            return 3
        raise
    return 0 if status is None else int(status)
