"""``alys verify``: every predicted exponent beside its measured value.

Each check pairs a prediction of the asymptotic engine (``asymptotics.expand``) with a
measurement: a flow curve from a numerical method (``exact``, ``bvp`` or ``lattice``),
fitted with the Herschel-Bulkley law over a window of rates. The measured error bar is
the fit covariance combined with the drift of the exponent over every sub-window
(``numerics.fit.window_scan``): with precise mean-field numerics the covariance alone is
tiny, and the next-order correction is not. A row passes when
``|measured - predicted| <= 3 error``.

Mean-field rows test the package itself: one that fails makes the command exit non-zero.
Lattice rows test the spatial model against the mean-field prediction; a disagreement
there is a finding, reported as FAIL, and changes the exit status only with ``strict``.
"""
from __future__ import annotations

import csv
import io
import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from alys.result import Result, make_provenance
from alys.io import atomic_write, to_jsonable

__all__ = ["Check", "mean_field_checks", "run_check", "verify", "VerifyResult", "write_outputs"]

#: A row passes when the measured exponent is within this many error bars.
PASS_SIGMAS = 3.0


@dataclass(frozen=True)
class Check:
    """One prediction to measure.

    ``prediction`` is the JSON label (``1/2``, ``1/5`` or ``(1+psi1-psi2)/2``),
    ``case`` says which model, ``gammadot`` is the fitting grid.
    """

    prediction: str
    case: str
    method: str
    model: object = None
    gammadot: tuple = ()
    options: dict = field(default_factory=dict)
    lattice: dict = field(default_factory=dict)

    @property
    def kind(self):
        return "lattice" if self.method == "lattice" else "mean-field"


def _grid(lo, hi, n):
    return tuple(np.logspace(math.log10(lo), math.log10(hi), n))


def mean_field_checks(quick=False):
    """The mean-field rows: 1/2 below alpha_c, 1/5 at it, and the rate-law exponent."""
    from alys.model import Dirac, Discrete, Laws, Model, Uniform
    low = _grid(1e-10, 1e-6, 9 if quick else 13)
    crit = _grid(1e-14, 1e-10, 9 if quick else 13)
    checks = [
        Check("1/2", "HL, full relaxation, alpha=0.3", "exact", Model(0.3), low),
        Check("1/5", "HL at alpha_c = 1/2", "exact", Model(0.5), crit),
        Check("(1+psi1-psi2)/2", "HL alpha=0.3, psi1=0.2, psi2=0", "exact",
              Model(0.3, laws=Laws(psi1=0.2)), low),
    ]
    if quick:
        return checks
    checks[1:1] = [
        Check("1/2", "partial relaxation Dirac(0.3), alpha=0.2", "exact", Model(0.2, residual=Dirac(0.3)), low),
        Check("1/2", "partial relaxation Uniform(-0.2,0.4), alpha=0.2", "bvp",
              Model(0.2, residual=Uniform(-0.2, 0.4)), _grid(1e-10, 1e-6, 9)),
        Check("1/2", "disorder rho=0.3 d(1)+0.7 d(2), alpha=0.5", "exact",
              Model(0.5, Discrete([1, 2], [0.3, 0.7])), low),
        Check("1/2", "disorder rho=Uniform(0.5,1.5), alpha=0.3", "bvp",
              Model(0.3, Uniform(0.5, 1.5)), _grid(1e-10, 1e-6, 9)),
    ]
    checks[6:6] = [
        Check("1/5", "partial relaxation Dirac(0.3) at alpha_c = 0.455", "exact",
              Model("0.455", residual=Dirac(0.3)), crit),
    ]
    checks += [
        Check("(1+psi1-psi2)/2", "HL alpha=0.3, psi1=0, psi2=0.15", "exact",
              Model(0.3, laws=Laws(psi2=0.15)), low),
        Check("(1+psi1-psi2)/2", "HL alpha=0.3, psi1=0.1, psi2=0.1", "exact",
              Model(0.3, laws=Laws(psi1=0.1, psi2=0.1)), low),
        Check("(1+psi1-psi2)/2", "HL alpha=0.3, psi1=0.2, psi2=0.15", "exact",
              Model(0.3, laws=Laws(psi1=0.2, psi2=0.15)), low),
    ]
    return checks


def predicted_exponent(check):
    """The exponent the asymptotic engine derives for ``check.model``, in ``gammadot``."""
    from asymptotics import expand
    ex = expand(check.model)
    rates = ex.rates
    if not rates.get("valid", False):
        raise ValueError(f"{check.case}: no low-rate law ({rates.get('reason')})")
    return float(rates["n"]), ex


def run_check(check):
    """Measure one mean-field check; returns a row dict (see :class:`VerifyResult`)."""
    t0 = time.perf_counter()
    return _finish(_measure_mean_field(check), check, time.perf_counter() - t0)


def _finish(row, check, wall):
    row.update(prediction=check.prediction, case=check.case, method=check.method, kind=check.kind,
               wall_s=row.pop("lattice_wall_s", wall))
    err = row["error"]
    row["pass"] = bool(np.isfinite(err) and abs(row["measured"] - row["predicted"]) <= PASS_SIGMAS * err)
    return row


def _measure_mean_field(check):
    from numerics.fitting.hb import window_scan
    from numerics.meanfield.flow import flow_curve
    predicted, ex = predicted_exponent(check)
    curve = flow_curve(check.model, gammadot=np.array(check.gammadot), method=check.method, **check.options)
    scan = window_scan(curve.gammadot, curve.sigma_M)
    return {"predicted": predicted, "measured": float(scan.n_ref), "error": float(scan.n_total_err),
            "error_fit": float(scan.n_stat), "error_window": float(scan.n_sys),
            "window": [float(curve.gammadot.min()), float(curve.gammadot.max())],
            "regime": ex.regime, "alpha_c": float(ex.alpha_c), "points": int(curve.gammadot.size),
            "solver_error": float(np.max(curve.error_estimate))}


class VerifyResult(Result):
    """Rows of :func:`verify` with ``ok`` (every mean-field row passed) and ``table()``."""

    def table(self):
        """Plain-text table of the rows."""
        lines = [f"{'prediction':16s} {'predicted':>9s} {'measured ± error':>22s} {'window (gammadot)':>21s} "
                 f"{'method':>7s} {'wall s':>7s}  result  case"]
        for r in self.rows:
            w = r["window"]
            lines.append(f"{r['prediction']:16s} {r['predicted']:9.5f} {r['measured']:12.5f} ± {r['error']:<7.1e} "
                         f"{w[0]:9.1e}-{w[1]:<9.1e}  {r['method']:>7s} {r['wall_s']:7.1f}  "
                         f"{'PASS' if r['pass'] else 'FAIL':6s}  {r['case']}")
        return "\n".join(lines)

    def markdown(self):
        """The rows as a markdown table."""
        lines = ["| prediction | case | predicted | measured ± error | window (γ̇) | method | wall s | result |",
                 "|---|---|---:|---:|---|---|---:|---|"]
        for r in self.rows:
            w = r["window"]
            lines.append(f"| {r['prediction']} | {r['case']} | {r['predicted']:.5f} | {r['measured']:.5f} ± "
                         f"{r['error']:.1e} | {w[0]:.0e} – {w[1]:.0e} | {r['method']} | {r['wall_s']:.1f} | "
                         f"{'PASS' if r['pass'] else 'FAIL'} |")
        return "\n".join(lines)

    def to_csv(self, path=None):
        buf = io.StringIO()
        writer = csv.writer(buf)
        cols = ["prediction", "case", "predicted", "measured", "error", "error_fit", "error_window",
                "window_min", "window_max", "method", "kind", "wall_s", "pass"]
        writer.writerow(cols)
        for r in self.rows:
            flat = dict(r, window_min=r["window"][0], window_max=r["window"][1])
            writer.writerow([flat.get(c, "") for c in cols])
        text = buf.getvalue()
        if path is not None:
            atomic_write(path, text)
        return text

    def to_json(self):
        keys = ("prediction", "case", "predicted", "measured", "error", "error_fit", "error_window", "window",
                "method", "kind", "wall_s", "pass")
        return to_jsonable({"rows": [{k: r.get(k) for k in keys} | {"details": {k: v for k, v in r.items()
                                                                              if k not in keys}}
                                     for r in self.rows],
                            "ok": self.ok, "strict_ok": self.strict_ok, "provenance": self.provenance()})


def verify(quick=False, lattice=True, pool=None, progress=None):
    """Run every check; returns a :class:`VerifyResult`.

    Parameters
    ----------
    quick : bool
        A reduced set that runs in well under 30 s.
    lattice : bool
        Include the lattice rows (a few minutes on 2 cores at the default sizes).
    pool : Executor or map-like, optional
        Runs the checks in parallel (for example ``ProcessPoolExecutor(2)``).
    progress : callable, optional
        Called with each finished row.
    """
    from alys.progress import get_map
    t0 = time.perf_counter()
    rows = []
    for row in get_map(pool)(run_check, mean_field_checks(quick)):
        rows.append(row)
        if progress is not None:
            progress(row)
    if lattice:
        from .lattice import lattice_checks, lattice_rows
        checks = lattice_checks(quick)
        t1 = time.perf_counter()
        measured = lattice_rows(checks, pool=pool)
        wall = (time.perf_counter() - t1) / max(len(checks), 1)
        for check, row in zip(checks, measured):
            rows.append(_finish(row, check, wall))
            if progress is not None:
                progress(rows[-1])
    mean_ok = all(r["pass"] for r in rows if r["kind"] == "mean-field")
    out = VerifyResult(rows=rows, ok=mean_ok, strict_ok=mean_ok and all(r["pass"] for r in rows),
                       wall_s=time.perf_counter() - t0)
    out._provenance = make_provenance(
        {"quick": quick, "lattice": lattice}, "verify",
        pass_rule=f"|measured - predicted| <= {PASS_SIGMAS:g} error",
        error="hypot(fit covariance, drift over sub-windows of >= 5 points)")
    return out


def write_outputs(result, out):
    """Write ``verify.json``, ``verify.csv`` and the figures (if matplotlib is present) to ``out``."""
    os.makedirs(out, exist_ok=True)
    atomic_write(os.path.join(out, "verify.json"), result.to_json())
    result.to_csv(os.path.join(out, "verify.csv"))
    atomic_write(os.path.join(out, "verify.md"), result.markdown() + "\n")
    written = [os.path.join(out, name) for name in ("verify.json", "verify.csv", "verify.md")]
    try:
        import matplotlib
    except ImportError:
        return written, "matplotlib not installed: figures skipped (pip install 'alys[plot]')"
    matplotlib.use("Agg")
    from .lattice import figures
    written += figures(result, out)
    return written, None
