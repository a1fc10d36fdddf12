"""What every command shares: model options, strict numbers, tables and output.

Numbers typed by a user are parsed strictly (:func:`parse_real`, :func:`parse_integer`):
ASCII decimal notation only, finite, inside the stated range. ``float()`` alone would
accept ``1_0``, full-width digits, ``nan`` and ``1e999`` (= inf), none of which a user
means as a rate or a tolerance. A bad value raises :class:`UsageError` (an
``InputError``), which ``alys.cli.main`` prints as one line with exit status 2.
"""
from __future__ import annotations

import argparse
import json
import math
import re

from alys.core.errors import InputError
from alys.core.io import to_jsonable

__all__ = ["UsageError", "model_args", "build_model", "parse_real", "parse_integer", "real", "integer",
           "floats", "format_table", "emit"]

#: A number in the usual sense: ASCII digits, optional sign, point and exponent. No
#: underscores, no full-width digits, no nan or inf.
_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d{1,3})?\Z", re.ASCII)
_INTEGER = re.compile(r"[+-]?\d{1,18}\Z", re.ASCII)


class UsageError(InputError):
    """Bad command-line input, reported as one line."""


def model_args(p, alpha_required=True):
    """Add the options that describe a mean-field model (``--alpha``, the distributions, the laws)."""
    p.add_argument("--alpha", required=alpha_required, help="closure coefficient in D = alpha*Gamma (> 0)")
    p.add_argument("--residual", default="dirac:0",
                   help="residual stress Delta+: dirac:X, uniform:A,B, gaussian:MU,SD,A,B, density:EXPR@A,B (EXPR in x) "
                        "(default dirac:0, full relaxation)")
    p.add_argument("--thresholds", default="dirac:1",
                   help="yield thresholds rho: dirac:X, discrete:V1@W1,V2@W2,..., uniform:A,B, gaussian:MU,SD,A,B, "
                        "density:EXPR@A,B (default dirac:1)")
    p.add_argument("--g0", default="1", help="G0 = g0 * gammadot**psi1 (default 1)")
    p.add_argument("--psi1", default="0", help="exponent of G0(gammadot) (default 0)")
    p.add_argument("--tau0", default="1", help="tau = tau0 * gammadot**(-psi2) (default 1)")
    p.add_argument("--psi2", default="0", help="exponent of tau(gammadot) (default 0)")


def build_model(args):
    """The :class:`alys.core.model.Model` described by the options of :func:`model_args`."""
    from alys.core.model import Laws, Model, parse_spec
    laws = Laws(g0=args.g0, psi1=args.psi1, tau0=args.tau0, psi2=args.psi2)
    return Model(args.alpha, thresholds=parse_spec(args.thresholds, "--thresholds"),
                 residual=parse_spec(args.residual, "--residual"), laws=laws)


def _range(lo, hi, lo_open, hi_open):
    left = "(" if lo_open else "["
    right = ")" if hi_open or hi is None else "]"
    return f"{left}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}{right}"


def _check_range(value, name, lo, hi, lo_open, hi_open):
    if ((lo is not None and (value < lo or (lo_open and value == lo)))
            or (hi is not None and (value > hi or (hi_open and value == hi)))):
        raise UsageError(f"{name} must be in {_range(lo, hi, lo_open, hi_open)}, got {value!r}")
    return value


def parse_real(text, name, lo=None, hi=None, lo_open=False, hi_open=False):
    """A finite float from ``text``, inside the range; ``UsageError`` names ``name``."""
    text = str(text).strip()
    if not _DECIMAL.match(text):
        raise UsageError(f"{name} must be a finite decimal number, got {text!r}")
    value = float(text)
    if not math.isfinite(value):
        raise UsageError(f"{name} must be a finite number, got {text!r}")
    return _check_range(value, name, lo, hi, lo_open, hi_open)


def parse_integer(text, name, lo=None, hi=None):
    """An integer from ``text`` (ASCII digits only), inside ``[lo, hi]``."""
    text = str(text).strip()
    if not _INTEGER.match(text):
        raise UsageError(f"{name} must be a whole number, got {text!r}")
    return _check_range(int(text), name, lo, hi, False, False)


def _argparse_type(parse, name, **bounds):
    def convert(text):
        try:
            return parse(text, name, **bounds)
        except UsageError as err:
            raise argparse.ArgumentTypeError(str(err)) from None
    convert.__name__ = name
    return convert


def real(name, lo=None, hi=None, lo_open=False, hi_open=False):
    """argparse ``type=`` for a finite float in a range, e.g. ``real("--tol", 0, 0.1, lo_open=True)``."""
    return _argparse_type(parse_real, name, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open)


def integer(name, lo=None, hi=None):
    """argparse ``type=`` for a whole number in ``[lo, hi]``."""
    return _argparse_type(parse_integer, name, lo=lo, hi=hi)


def floats(values, name, lo=None, hi=None, lo_open=False, hi_open=False):
    """A list of finite floats from strings, each checked like :func:`parse_real`."""
    return [parse_real(v, name, lo, hi, lo_open, hi_open) for v in values]


def format_table(rows, columns):
    """Plain right-aligned table of dict rows; floats with 12 significant digits.

    Parameters
    ----------
    rows : list of dict
        One dict per row; a missing key prints as an empty cell.
    columns : list of str
        The keys to show, in order; also the header.

    Returns
    -------
    str
        Header line and one line per row, columns separated by two spaces.

    Examples
    --------
    >>> print(format_table([{"x": 0.5, "n": 3}], ["x", "n"]))
      x  n
    0.5  3
    """
    def fmt(v):
        return f"{v:.12g}" if isinstance(v, float) else str(v)
    cells = [[fmt(r.get(c, "")) for c in columns] for r in rows]
    widths = [max([len(c)] + [len(row[i]) for row in cells]) for i, c in enumerate(columns)]
    lines = ["  ".join(c.rjust(w) for c, w in zip(columns, widths))]
    lines += ["  ".join(v.rjust(w) for v, w in zip(row, widths)) for row in cells]
    return "\n".join(lines)


def emit(args, payload, text, provenance=None):
    """Print the result of a command: ``text``, or with ``--json`` the ``payload``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options; ``args.json`` selects JSON.
    payload : dict or list
        The JSON form, converted by :func:`alys.core.io.to_jsonable` (non-finite numbers
        become strings, so the output is strict JSON).
    text : str
        The human-readable form.
    provenance : dict, optional
        Added to a dict payload under ``"provenance"`` (see the result contract).
    """
    if args.json:
        if provenance is not None:
            payload = {**payload, "provenance": provenance}
        print(json.dumps(to_jsonable(payload), indent=1))
    else:
        print(text)
