"""The ``alys`` command line (also ``python -m alys``).

Thin by design: each command (one module here) parses its arguments, calls the
library and prints. Every command takes ``--json``. Exit status: 0 success,
2 invalid input (one line naming the parameter), 3 a solver failed on valid input,
1 anything else (a bug of ours).
"""
from __future__ import annotations

import argparse
import sys

from alys.errors import InputError, SolverError

from . import coefficients, fit, flowcurve, lattice, verify

__all__ = ["main", "build_parser"]

COMMANDS = [verify, flowcurve, coefficients, fit, lattice]


def build_parser():
    parser = argparse.ArgumentParser(prog="alys", description=__doc__.splitlines()[0])
    from alys._version import __version__
    parser.add_argument("--version", action="version", version=f"alys {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add(sub)
    return parser


def main(argv=None):
    """Entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status = args.func(args)
    except (ValueError, InputError, ImportError) as err:   # bad input, or an option whose extra is missing
        print(f"alys {args.command}: error: {err}", file=sys.stderr)
        return 2
    except SolverError as err:  # solver failures carry their diagnostics in the message
        print(f"alys {args.command}: solver failed: {err}", file=sys.stderr)
        return 3
    return 0 if status is None else int(status)
