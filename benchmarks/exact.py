"""Cost and accuracy of the exact solver: float64 (refined and pure) and mpmath at 30 and 50 digits.

The error of each method is measured against mpmath at 60 digits over
Sigma in [1e-14, 1e3], for models in every regime. Prints a markdown table and writes it
to benchmarks/results/exact.md.

    python -m benchmarks.exact [--points 60]
"""
from __future__ import annotations

import argparse
import math
import pathlib

import mpmath
import numpy as np

from alys.model import Dirac, Discrete, Model, Uniform
from numerics.meanfield.exact import steady_state
from alys.io import atomic_write
from benchmarks.timing import best_time

MODELS = {
    "HL alpha=0.3": Model(0.3),
    "HL alpha=1e-3": Model(1e-3),
    "HL alpha=0.999 alpha_c": Model(0.4995),
    "HL alpha=alpha_c": Model(0.5),
    "HL alpha=0.8 (Newtonian)": Model(0.8),
    "partial x0=0.3, alpha=0.2": Model(0.2, residual=Dirac(0.3)),
    "2 thresholds + partial": Model(0.5, Discrete([1, 2], [0.3, 0.7]), Dirac(0.5)),
    "Uniform rho [0.5,1.5] (GL32)": Model(0.3, Uniform(0.5, 1.5)),
}


def rel_error(values, reference):
    """Largest relative error, computed in mpmath so that mp30 errors are visible."""
    with mpmath.workdps(70):
        return float(max(abs(mpmath.mpf(v) / r - 1) for v, r in zip(values, reference)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=60)
    ap.add_argument("--out", default=str(pathlib.Path(__file__).with_name("results") / "exact.md"))
    args = ap.parse_args(argv)
    S = np.logspace(-14, 3, args.points)
    rows = []
    for name, model in MODELS.items():
        n_ref = S if model.thresholds.atomic else S[::6]
        ref = steady_state(model, n_ref, dps=60)
        refs = ref.sigma_M, ref.D_tau
        methods = {
            "float64": dict(),
            "float64, tol=inf": dict(tol=math.inf),
            "mp30": dict(dps=30),
            "mp50": dict(dps=50),
        }
        for label, opts in methods.items():
            grid = S if ("dps" not in opts and model.thresholds.atomic) else n_ref
            ss, wall = best_time(lambda: steady_state(model, grid, **opts), 3 if "dps" not in opts else 1)
            pick = np.isin(grid, n_ref)
            err_s = rel_error(np.asarray(ss.sigma_M)[pick], refs[0])
            err_d = rel_error(np.asarray(ss.D_tau)[pick], refs[1])
            est = float(np.max(ss.error_estimate))
            rows.append((name, label, 1e6 * wall / grid.size, err_s, err_d, est,
                         int(np.sum(ss.refined)) if "dps" not in opts else grid.size))
            print(f"{name:32s} {label:17s} {rows[-1][2]:10.1f} us/pt  sigma_M {err_s:.1e}  D {err_d:.1e}",
                  flush=True)
    lines = ["| model | method | µs / point | max rel. error σ_M | max rel. error D | max error estimate | points in mpmath |",
             "|---|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r[0]} | {r[1]} | {r[2]:.0f} | {r[3]:.1e} | {r[4]:.1e} | {r[5]:.1e} | {r[6]} |")
    table = "\n".join(lines)
    note = (f"\nReference: mpmath at 60 digits; Sigma = logspace(-14, 3, {args.points}) "
            "(continuous rho: every 6th point). float64 re-solves ill-conditioned points in mpmath "
            "(default tol=1e-13); `tol=inf` is pure float64.\n")
    atomic_write(args.out, table + "\n" + note)
    print(table + note)


if __name__ == "__main__":
    main()
