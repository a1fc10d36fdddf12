"""A small mutation study: hand-written mutants of the core modules against the default suite.

Each mutant replaces one exact snippet of one file in a temporary copy of the tree and
runs the tests relevant to that module there (``PYTHONPATH`` puts the copy first; the
``ci`` hypothesis profile; a fresh derivation cache). A mutant is *killed* when those
tests fail. Prints the kill rate per module and writes nothing into the tree.

Usage: ``python benchmarks/mutation.py [--only NAME ...] [--timeout S]``
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROPS = "tests/properties"

#: (name, module, file, original snippet, mutated snippet, tests to run)
MUTANTS = [
    ("rate-min-times-60", "data import", "numerics/fitting/data/columns.py",
     '"1/min": 1.0 / 60.0,', '"1/min": 60.0,', ["tests/numerics/fitting", "tests/cli/test_data_cli.py"]),
    ("rate-law-drops-psi2", "rate law", "asymptotics/rates.py",
     "n = sigma_exponent * e", "n = sigma_exponent * (1 + laws.psi1)",
     ["tests/asymptotics", f"{PROPS}/test_prop_meanfield.py", f"{PROPS}/test_prop_tools.py"]),
    ("rate-amplitude-g0tau0", "rate law", "asymptotics/rates.py",
     "amplitude=None if amplitude is None else amplitude * g0t0 ** sigma_exponent,",
     "amplitude=None if amplitude is None else amplitude * g0t0,",
     ["tests/asymptotics", f"{PROPS}/test_prop_meanfield.py"]),
    ("exact-drops-quadrature-error", "exact solver", "numerics/meanfield/exact.py",
     'out["error_estimate"] = np.maximum(out["error_estimate"], quad)',
     'out["error_estimate"] = out["error_estimate"]',
     ["tests/numerics/meanfield", f"{PROPS}/test_prop_meanfield.py"]),
    ("exact-drops-condition", "exact solver", "numerics/meanfield/exact.py",
     "        err = 8 * _EPS * (1 + cond)\n", "        err = 8 * _EPS + 0 * cond\n",
     ["tests/numerics/meanfield", f"{PROPS}/test_prop_meanfield.py"]),
    ("window-error-drops-drift", "fits", "numerics/fitting/window.py",
     "n_ref=ref.n, n_stat=ref.n_err, n_sys=n_sys, n_total_err=total,",
     "n_ref=ref.n, n_stat=ref.n_err, n_sys=n_sys, n_total_err=ref.n_err,",
     ["tests/numerics/fitting", f"{PROPS}/test_prop_tools.py"]),
    ("verdict-ignores-alternative", "verify", "numerics/verify/table.py",
     'return "INCONCLUSIVE" if passes(measured, alternative, error) else "PASS"', 'return "PASS"',
     ["tests/numerics/verify"]),
    ("propagator-zero-mode", "lattice", "numerics/lattice/propagator.py",
     'G[0, 0] = -1.0 if control == "strain" else 0.0', "G[0, 0] = 0.0",
     ["tests/numerics/lattice", f"{PROPS}/test_prop_lattice_cli.py"]),
]


def _copy_tree(dest):
    for name in ("alys", "asymptotics", "numerics", "tests", "pyproject.toml"):
        src = os.path.join(ROOT, name)
        if os.path.isdir(src):
            shutil.copytree(src, os.path.join(dest, name),
                            ignore=shutil.ignore_patterns("__pycache__", ".hypothesis"))
        else:
            shutil.copy2(src, dest)


def run_mutant(mutant, timeout):
    """``(status, seconds, killer)``: status ``"killed"``, ``"survived"``, ``"timeout"`` or ``"stale"``
    (snippet not found); ``killer`` is the first failing test (or the last output line)."""
    name, _, path, old, new, tests = mutant
    with tempfile.TemporaryDirectory(prefix=f"alys-mutant-{name}-") as tmp:
        _copy_tree(tmp)
        target = os.path.join(tmp, path)
        with open(target, encoding="utf-8") as f:
            text = f.read()
        if old and text.count(old) != 1:
            return "stale", 0.0, ""
        with open(target, "w", encoding="utf-8") as f:         # old == "": the baseline, unchanged
            f.write(text.replace(old, new) if old else text)
        env = dict(os.environ, PYTHONPATH=tmp, CI="true", HYPOTHESIS_PROFILE="ci",
                   ALYS_CACHE_DIR=os.path.join(tmp, ".cache"))
        t0 = time.perf_counter()
        try:
            proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *tests],
                                  cwd=tmp, env=env, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return "timeout", time.perf_counter() - t0, ""
        lines = proc.stdout.strip().splitlines() or [""]
        killer = next((ln for ln in lines if ln.startswith(("FAILED", "ERROR"))), lines[-1])
        return ("killed" if proc.returncode != 0 else "survived"), time.perf_counter() - t0, killer


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", nargs="*", help="names of the mutants to run (default: all)")
    p.add_argument("--baseline", action="store_true",
                   help="first run every mutant's tests on the unmutated copy (they must pass)")
    p.add_argument("--timeout", type=float, default=600.0, help="seconds per mutant")
    args = p.parse_args(argv)
    chosen = [m for m in MUTANTS if not args.only or m[0] in args.only]
    if args.baseline:
        for tests in dict.fromkeys(tuple(m[5]) for m in chosen):
            status, wall, killer = run_mutant(("baseline", "", "pyproject.toml", "", "", list(tests)), args.timeout)
            verdict = "ok" if status == "survived" else status.upper()
            print(f"baseline {verdict:8s} {wall:6.1f} s  {' '.join(tests)}  {'' if verdict == 'ok' else killer[:80]}",
                  flush=True)
    per_module = {}
    for m in chosen:
        status, wall, killer = run_mutant(m, args.timeout)
        per_module.setdefault(m[1], []).append(status)
        print(f"{status:9s} {wall:6.1f} s  {m[1]:13s} {m[0]:30s} {killer[:100]}", flush=True)
    print()
    for module, statuses in per_module.items():
        counted = [s for s in statuses if s in ("killed", "survived")]
        print(f"{module:13s} {statuses.count('killed')}/{len(counted)} killed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
