"""Error against cost for every mean-field method, on one flow curve; writes the README table.

Flow curve of the HL model at alpha = 0.3 (and a Dirac partial relaxation x0 = 0.3,
alpha = 0.2) over Sigma = logspace(-10, 0, 21). The reference is the exact solver in
mpmath at 50 digits. Methods:

* ``asymptotic K terms``: the closed-form expansion sigma_Y + A Sigma^(1/2) + ...,
  truncated after K terms (its error is the truncation, largest at the largest Sigma,
  so it is quoted over Sigma <= 1e-6 and over the whole curve);
* ``exact``: float64 (pure, and with mpmath refinement of ill-conditioned points) and
  mpmath at 30 and 50 digits;
* ``bvp``: scipy.integrate.solve_bvp at several tolerances.

The lattice model is a different (spatial) model, so it has no error against this
reference; its cost is in benchmarks/results/lattice.md.

``method="auto"`` (:mod:`numerics.meanfield.auto`) at rtol 1e-2, 1e-6, 1e-11, for sigma_M alone
(the series allowed) and with D, below, near (alpha_c (1 - 1e-2)) and very near
(alpha_c (1 - 1e-6)) alpha_c, goes to benchmarks/results/tradeoff_auto.md (median and min of
5 repeats, the series memoized after the first call; the derivation cost is quoted apart).

    python -m benchmarks.tradeoff [--readme]    # --readme rewrites the table in README.md
    python -m benchmarks.tradeoff --quick       # 5 points, HL only, bvp at 1e-4; prints only
    python -m benchmarks.tradeoff --auto        # only the auto table (written)
"""
from __future__ import annotations

import argparse
import math
import pathlib
import time

import mpmath
import numpy as np

from asymptotics import expand
from alys.model import Dirac, Model
from numerics.meanfield import flow_curve, steady_state
from alys.io import atomic_write
from benchmarks.timing import best_time

ROOT = pathlib.Path(__file__).resolve().parents[1]
MARK_BEGIN, MARK_END = "<!-- tradeoff-table -->", "<!-- /tradeoff-table -->"


def rel_errors(values, reference):
    with mpmath.workdps(60):
        return np.array([float(abs(mpmath.mpf(v) / r - 1)) for v, r in zip(values, reference)])


def rows_for(name, model, S, bvp_tols=(1e-4, 1e-6, 1e-8, 1e-10)):
    ref = steady_state(model, S, dps=50).sigma_M
    small = S <= 1e-6
    rows = []

    t0 = time.perf_counter()
    ex = expand(model)
    derive = time.perf_counter() - t0
    terms = ex.evaluate()["sigma_M_terms"]
    s = int(ex.s)
    for k in range(1, len(terms) + 1):
        approx, wall = best_time(lambda: sum(terms[j] * S ** (j / s) for j in range(k)), 20)
        err = rel_errors(approx, ref)
        rows.append((name, f"asymptotic, {k} term{'s' if k > 1 else ''}", err[small].max(), err.max(),
                     1e6 * wall / S.size, f"expand() {derive:.1f} s ({'disk cache' if ex.get('cached') else 'derived'})"))
    for label, opts in (("exact float64, tol=inf", dict(tol=math.inf)), ("exact float64", {}),
                        ("exact mp30", dict(dps=30)), ("exact mp50", dict(dps=50))):
        ss, wall = best_time(lambda: steady_state(model, S, **opts), 3 if "dps" not in opts else 1)
        err = rel_errors(ss.sigma_M, ref)
        rows.append((name, label, err[small].max(), err.max(), 1e6 * wall / S.size,
                     f"estimate ≤ {np.max(ss.error_estimate):.0e}"))
    for tol in bvp_tols:
        fc, wall = best_time(lambda: flow_curve(model, Sigma=S, method="bvp", tol=tol), 1)
        err = rel_errors(fc.sigma_M, ref)
        rows.append((name, f"bvp tol={tol:g}", err[small].max(), err.max(), 1e6 * wall / S.size,
                     f"estimate ≤ {np.max(fc.error_estimate):.0e}"))
    return rows


def auto_rows(name, model, S, repeat=5):
    """Cost and true error of ``method="auto"`` at three tolerances (reference: exact at 50 digits)."""
    from numerics.meanfield.auto import auto_flow_curve
    ref = steady_state(model, S, dps=50).sigma_M
    rows = []
    for observables in (("sigma_M",), ("sigma_M", "D")):
        t0 = time.perf_counter()
        auto_flow_curve(model, Sigma=S, rtol=1e-2, observables=observables)     # memoizes the series
        first = time.perf_counter() - t0
        for rtol in (1e-2, 1e-6, 1e-11):
            walls = []
            for _ in range(repeat):
                t0 = time.perf_counter()
                curve = auto_flow_curve(model, Sigma=S, rtol=rtol, observables=observables)
                walls.append(time.perf_counter() - t0)
            err = rel_errors(curve.sigma_M, ref)
            counts = {m: curve.methods.count(m) for m in sorted(set(curve.methods))}
            rows.append((name, "+".join(observables), rtol, err.max(), float(np.max(curve.error_estimate)),
                         1e6 * np.median(walls) / S.size, 1e6 * min(walls) / S.size,
                         ", ".join(f"{k} {v}" for k, v in counts.items()), first))
    return rows


def _auto_table(rows):
    lines = ["| model | observables | rtol | max true rel. error | max estimate | µs/point median | µs/point min "
             "| methods (points) | first call s |", "|---|---|---:|---:|---:|---:|---:|---|---:|"]
    lines += [f"| {r[0]} | {r[1]} | {r[2]:g} | {r[3]:.1e} | {r[4]:.1e} | {r[5]:,.1f} | {r[6]:,.1f} | {r[7]} "
              f"| {r[8]:.2f} |" for r in rows]
    return "\n".join(lines)


def auto_main():
    S = np.logspace(-12, 0, 25)
    rows = []
    for name, model in (("HL α=0.3", Model(0.3)), ("partial x0=0.3, α=0.2", Model(0.2, residual=Dirac(0.3))),
                        ("HL α=α_c(1−1e−2)", Model("0.495")), ("HL α=α_c(1−1e−6)", Model("0.4999995"))):
        rows += auto_rows(name, model, S)
    note = ("\nσ_M over Σ = logspace(−12, 0, 25) against the exact solver at 50 digits (for the float64 and "
            "series points an independent reference). Produced by `python -m benchmarks.tradeoff --auto`.")
    table = _auto_table(rows)
    print(table + "\n" + note)
    atomic_write(ROOT / "benchmarks" / "results" / "tradeoff_auto.md", table + "\n" + note + "\n")


def _table(rows):
    lines = ["| model | method | max rel. error, Σ ≤ 1e-6 | max rel. error, Σ ≤ 1 | µs / point | note |",
             "|---|---|---:|---:|---:|---|"]
    lines += [f"| {r[0]} | {r[1]} | {r[2]:.1e} | {r[3]:.1e} | {r[4]:,.1f} | {r[5]} |" for r in rows]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--readme", action="store_true", help="rewrite the table in README.md")
    ap.add_argument("--quick", action="store_true", help="5 points, HL only, bvp at 1e-4; print, write nothing")
    ap.add_argument("--auto", action="store_true", help="only the method='auto' table")
    args = ap.parse_args(argv)
    if args.auto:
        auto_main()
        return
    if args.quick:
        rows = rows_for("HL α=0.3", Model(0.3), np.logspace(-10, 0, 5), bvp_tols=(1e-4,))
        print(_table(rows))
        return
    S = np.logspace(-10, 0, 21)
    rows = rows_for("HL α=0.3", Model(0.3), S) + rows_for("partial x0=0.3, α=0.2", Model(0.2, residual=Dirac(0.3)), S)
    table = _table(rows)
    note = ("\nσ_M over Σ = logspace(−10, 0, 21) against the exact solver at 50 digits; "
            "µs per point of the whole curve (best of repeats) on this 2-core machine. "
            "Produced by `python -m benchmarks.tradeoff --readme`.")
    print(table + "\n" + note)
    atomic_write(ROOT / "benchmarks" / "results" / "tradeoff.md", table + "\n" + note + "\n")
    if args.readme:
        readme = (ROOT / "README.md").read_text()
        i, j = readme.index(MARK_BEGIN), readme.index(MARK_END)
        atomic_write(ROOT / "README.md", readme[: i + len(MARK_BEGIN)] + "\n" + table + "\n" + note + "\n" + readme[j:])


if __name__ == "__main__":
    main()
