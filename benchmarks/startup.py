"""Benchmark: start-up of the ``alys`` command line, before and after a change, in one run.

Times whole processes (wall clock, min and median over ``--runs`` runs) of

* ``python -c pass``                          the interpreter alone (the floor);
* ``alys --help``                             the parser of every command;
* ``alys fit --help``                         parsing only;
* ``alys coefficients --alpha 0.3``           the closed forms (SymPy, the derivation cache);
* ``alys fit tests/data/caggioni_pg_carbopol_2pct.csv``   a small real fit;
* ``alys flowcurve --alpha 0.3 --Sigma 1e-6`` one exact steady state;

for each ``alys`` executable given, alternating between them run by run so that load
on a shared machine hits both alike. Beside the wall clock it records each process's CPU
time (user + system, from ``os.wait4``), which load on a shared machine inflates far less. For each command it also runs ``python -X
importtime`` once and lists the top-level imports that dominate, and the module count.

Usage::

    python benchmarks/startup.py BEFORE_ALYS AFTER_ALYS [--runs 10] [--out benchmarks/results/startup.md]

e.g. ``python benchmarks/startup.py /tmp/venv-base/bin/alys /tmp/venv-dev/bin/alys``.
An executable's interpreter is read from its ``#!`` line, so each is timed against
its own ``python -c pass``.
"""
from __future__ import annotations

import argparse
import os
import platform
import re
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DATA = os.path.join("tests", "data", "caggioni_pg_carbopol_2pct.csv")

COMMANDS = {
    "python -c pass": None,
    "alys --help": ["--help"],
    "alys fit --help": ["fit", "--help"],
    "alys coefficients --alpha 0.3": ["coefficients", "--alpha", "0.3"],
    f"alys fit {DATA}": ["fit", DATA],
    "alys flowcurve --alpha 0.3 --Sigma 1e-6": ["flowcurve", "--alpha", "0.3", "--Sigma", "1e-6"],
}
#: Modules whose presence tells what a command loaded.
WATCH = ("sympy", "scipy.optimize", "scipy.integrate", "alys.asymptotics.expansion", "matplotlib",
         "importlib.metadata")
#: Top-level imports listed per command.
TOP = 6


def interpreter(exe):
    """The Python of a console script, from its ``#!`` line (else this one)."""
    with open(exe, "rb") as fh:
        first = fh.readline().decode(errors="replace").strip()
    return first[2:].strip() if first.startswith("#!") else sys.executable


def argv_for(exe, command):
    py = interpreter(exe)
    return [py, "-c", "pass"] if command is None else [py, exe, *command]


def wall(argv):
    """``(wall seconds, CPU seconds)`` of one whole process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT)
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    elapsed = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({proc.returncode}): {err.decode()[-500:]}")
    return elapsed, usage.ru_utime + usage.ru_stime


def import_profile(argv):
    """``(module count, [(seconds, top-level import)], set of WATCH modules loaded)``."""
    py, rest = argv[0], argv[1:]
    done = subprocess.run([py, "-X", "importtime", *rest], stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, cwd=ROOT, text=True)
    top, loaded, count = [], set(), 0
    for line in done.stderr.splitlines():
        m = re.match(r"import time:\s+(\d+) \|\s+(\d+) \| ( *)(\S+)", line)
        if not m:
            continue
        count += 1
        name = m.group(4)
        loaded.update(w for w in WATCH if name == w)
        if not m.group(3) and int(m.group(2)) >= 5000:  # top-level, >= 5 ms
            top.append((int(m.group(2)) * 1e-6, name))
    return count, sorted(top, reverse=True)[:TOP], loaded


def measure(exes, runs):
    times = {(exe, label): [] for exe in exes for label in COMMANDS}
    cpu = {(exe, label): [] for exe in exes for label in COMMANDS}
    for _ in range(runs):
        for label, command in COMMANDS.items():
            for exe in exes:  # alternate, so drifting load hits both alike
                w, c = wall(argv_for(exe, command))
                times[exe, label].append(w)
                cpu[exe, label].append(c)
    profiles = {(exe, label): import_profile(argv_for(exe, command))
                for exe in exes for label, command in COMMANDS.items() if command is not None}
    return times, cpu, profiles


def report(exes, names, times, cpu, profiles, runs):
    lines = ["# Start-up of the `alys` command line", "",
             f"Wall-clock time of whole processes, min and median of {runs} runs, alternating "
             "between the builds. `over pass` = min minus the min of `python -c pass` (what alys adds).",
             "", f"- machine: {platform.platform()}, Python {platform.python_version()}, "
             f"{os.cpu_count()} cores (shared)", ""]
    for exe, name in zip(exes, names):
        lines.append(f"- {name}: `{exe}` (interpreter `{interpreter(exe)}`)")
    lines += ["", "| command | " + " | ".join(f"{n} min | {n} median | {n} over pass" for n in names) + " |",
              "|---|" + "---:|" * (3 * len(names))]
    floor = {exe: min(times[exe, "python -c pass"]) for exe in exes}
    for label in COMMANDS:
        cells = []
        for exe in exes:
            t = times[exe, label]
            cells += [f"{min(t):.3f} s", f"{statistics.median(t):.3f} s",
                      "" if label == "python -c pass" else f"{min(t) - floor[exe]:.3f} s"]
        lines.append(f"| `{label}` | " + " | ".join(cells) + " |")
    lines += ["", "CPU time (user + system) of the same processes, min and median:", "",
              "| command | " + " | ".join(f"{n} CPU min | {n} CPU median" for n in names) + " |",
              "|---|" + "---:|" * (2 * len(names))]
    for label in COMMANDS:
        cells = []
        for exe in exes:
            c = cpu[exe, label]
            cells += [f"{min(c):.3f} s", f"{statistics.median(c):.3f} s"]
        lines.append(f"| `{label}` | " + " | ".join(cells) + " |")
    if len(exes) == 2:
        lines += ["", "Speed-up of the start-up (`over pass`, before / after):", ""]
        for label in list(COMMANDS)[1:]:
            a, b = (min(times[exe, label]) - floor[exe] for exe in exes)
            lines.append(f"- `{label}`: {a:.3f} s -> {b:.3f} s ({a / b:.1f}x)" if b > 0 else f"- `{label}`: {a:.3f} s -> {b:.3f} s")
    lines += ["", "## What the imports cost (`python -X importtime`, one run)", "",
              "Top-level imports by cumulative time (a deferred import inside a command's `run` "
              "counts as top-level), and which heavy modules the command loads at all.", ""]
    for label in list(COMMANDS)[1:]:
        lines += [f"`{label}`", ""]
        for exe, name in zip(exes, names):
            count, top, loaded = profiles[exe, label]
            heavy = ", ".join(w for w in WATCH if w in loaded) or "none of " + ", ".join(WATCH)
            lines.append(f"- {name}: {count} modules; loads {heavy}; top: "
                         + ", ".join(f"{mod} {t:.3f} s" for t, mod in top))
        lines.append("")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("exes", nargs="+", help="alys executables, e.g. the before and after builds")
    parser.add_argument("--names", nargs="+", help="a label per executable (default: before, after)")
    parser.add_argument("--runs", type=int, default=10, help="runs per command (default 10)")
    parser.add_argument("--out", default=os.path.join(HERE, "results", "startup.md"))
    args = parser.parse_args(argv)
    names = args.names or (["before", "after"] if len(args.exes) == 2 else
                           [f"build {i + 1}" for i in range(len(args.exes))])
    if len(names) != len(args.exes):
        parser.error("give one --names label per executable")
    times, cpu, profiles = measure(args.exes, args.runs)
    text = report(args.exes, names, times, cpu, profiles, args.runs)
    sys.path.insert(0, ROOT)
    from alys.core.io import atomic_write
    atomic_write(args.out, text + "\n")
    print(text)
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
