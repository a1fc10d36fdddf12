"""
The speed/accuracy trade of the solvers
=======================================

Every method of :func:`alys.flow_curve` (the closed-form series, the exact solver in
float64 and with its precision ladder, the BVP solver, mpmath, ``method="auto"``) and the
lattice, placed by its cost per point and its true error against an independent
reference, for three model families below, near and at :math:`\\alpha_c`. **Read from
the committed measurement** ``benchmarks/results/tradeoff.json``, made by::

    python -m benchmarks.tradeoff --readme

(date, machine and load are on the :doc:`/benchmarks/results/tradeoff` page; timings of a
shared 2-core machine). The dotted line is the float64 round-off.
"""
import json
from pathlib import Path

import numpy as np
import matplotlib.pyplot as plt

root = next(p for p in [Path.cwd(), *Path.cwd().parents] if (p / "pyproject.toml").is_file())
rows = json.loads((root / "benchmarks/results/tradeoff.json").read_text())


def kind(method):
    for k in ("asymptotic", "exact mp", "exact float64", "exact tol", "bvp", "auto", "lattice"):
        if method.startswith(k):
            return k
    return method


styles = {"asymptotic": ("C0", "v"), "exact float64": ("C1", "o"), "exact tol": ("C2", "D"),
          "exact mp": ("C3", "*"), "bvp": ("C4", "s"), "auto": ("C5", "^"), "lattice": ("k", "X")}
labels = {"asymptotic": "asymptotic (3 terms)", "exact float64": "exact, float64", "exact tol": "exact, tol=1e-13",
          "exact mp": "exact, mpmath 30 digits", "bvp": "BVP", "auto": "auto", "lattice": "lattice (its error bar)"}
fig, ax = plt.subplots(figsize=(7, 5))
seen = set()
for r in rows:
    k = kind(r["method"])
    err = r["err_max"]
    if not np.isfinite(err) or err <= 0:
        continue
    color, marker = styles.get(k, ("0.5", "."))
    ax.loglog(r["one_med_us"], max(err, 1e-17), marker, color=color, ms=6, alpha=0.75,
              label=None if k in seen else labels.get(k, k))
    seen.add(k)
ax.axhline(2.2e-16, color="0.5", ls=":", lw=1)
ax.set_xlabel("cost of one point, µs (median)")
ax.set_ylabel(r"max relative error of $\sigma_M$ over the curve")
ax.set_title(f"{len(rows)} measured (model, method) pairs")
ax.legend(fontsize=8, loc="upper right")
print("methods:", sorted({r["method"] for r in rows}))
