"""Reading measured flow curves from CSV or whitespace-separated text.

A file holds a shear-rate column and a stress column, optionally a stress-error column
and a sample (group) column. Columns are found from their headers (``shear_rate``,
``Shear rate (1/s)``, ``gammadot``, ``Stress [Pa]``, ``Stress_Pa``, ``sample_id``, ...),
or given by name or 1-based position. Units are read from the headers and converted to
1/s and Pa. Rheometer preambles (lines before the table), a units row under the header,
``#`` comments, ``;`` or tab delimiters with decimal commas are all accepted.

A sweep that goes up and comes back down is split into ``<sample>/up`` and
``<sample>/down`` (or flagged, or one branch kept; see ``branches``).

Every problem is a one-line :class:`ValueError` naming the file, the line and the cause.
"""
from __future__ import annotations

import math
import os
import re

import numpy as np

from alys.result import Result

__all__ = ["read_flow_curves", "parse_flow_curves", "RATE_UNITS", "STRESS_UNITS"]

#: Rate units and their factor to 1/s.
RATE_UNITS = {"1/s": 1.0, "s-1": 1.0, "s^-1": 1.0, "s⁻¹": 1.0, "1/sec": 1.0, "/s": 1.0,
              "1_s": 1.0, "hz": 1.0, "1/min": 1.0 / 60.0, "min-1": 1.0 / 60.0}
#: Stress units (case-sensitive, mPa is not MPa) and their factor to Pa.
STRESS_UNITS = {"Pa": 1.0, "pa": 1.0, "PA": 1.0, "mPa": 1e-3, "kPa": 1e3, "kpa": 1e3,
                "MPa": 1e6, "dyn/cm2": 0.1, "dyn/cm^2": 0.1, "dyn/cm²": 0.1,
                "dyne/cm2": 0.1, "dyne/cm^2": 0.1, "N/m2": 1.0, "N/m^2": 1.0}
_AMBIGUOUS_STRESS = {"mpa": 1e-3, "MPA": 1e-3}     # milli- or mega-: say so, assume milli

_NPARAMS = 3
_COMMENT = ("#", "%", "//")
_GROUP_WORDS = ("sample", "group", "series", "curve", "label", "name", "run", "id",
                "specimen", "batch")
_BRANCHES = ("split", "flag", "up", "down", "error")


def _fail(where, line, msg):
    loc = f"{where}:{line}: " if line else f"{where}: "
    raise ValueError(loc + msg)


# --- header parsing ---------------------------------------------------------------------

def _split_unit(header):
    """``'Shear rate (1/s)'`` -> ``('shear rate', '1/s')``; unit None when absent."""
    h = header.strip().strip('"').strip("'")
    m = re.search(r"[\(\[\{]\s*([^\)\]\}]*?)\s*[\)\]\}]\s*$", h)
    if m:
        return h[:m.start()].strip(), m.group(1).strip()
    m = re.match(r"^(.*?\S)\s+(?:/|in)\s+(\S.*)$", h)          # TRIOS 'Stress / Pa', 'stress in Pa'
    if m and (_unit_kind(m.group(2)) is not None):
        return m.group(1).strip(), m.group(2).strip()
    m = re.match(r"^(.*?)[_\s]+([^_\s]+)$", h)                  # 'Stress_Pa', 'shear_rate_1/s'
    if m and _unit_kind(m.group(2)) is not None:
        return m.group(1).strip(), m.group(2).strip()
    return h, None


def _unit_kind(unit):
    u = unit.strip().replace(" ", "")
    if u.lower() in RATE_UNITS:
        return "rate"
    if u in STRESS_UNITS or u in _AMBIGUOUS_STRESS:
        return "stress"
    return None


def _norm(name):
    s = name.lower().replace("γ̇", "gammadot").replace("γ", "gamma").replace("σ", "sigma")
    s = s.replace("τ", "tau")
    s = re.sub(r"[_\-\.\s/]+", " ", s).strip()
    return s


def _is_x(n):
    words = n.split()
    return ("shear rate" in n or "shearrate" in n or "strain rate" in n or "gammadot" in n
            or "gamma dot" in n or "gdot" in words or n in ("rate", "sr", "x")
            or ("rate" in words and "time" not in words))


def _is_err(n):
    words = n.split()
    return any(w in words for w in ("err", "error", "std", "stdev", "sd", "sem", "stderr",
                                    "uncertainty", "uncert", "dsigma", "delta"))


def _is_y(n):
    words = n.split()
    if _is_err(n) or "viscosity" in n or "eta" in words:
        return False
    return ("stress" in n or "sigma" in words or n.startswith("sigma") or n in ("tau", "y")
            or "sigma m" in n)


def _is_group(n):
    words = n.split()
    return any(w in words for w in _GROUP_WORDS) or n in ("sample id", "sampleid")


def _pick(headers, test, what, exclude=()):
    hits = [i for i, h in enumerate(headers) if i not in exclude and test(_norm(_split_unit(h)[0]))]
    return hits


def _resolve(spec, headers, what, where):
    """Column given as a header name (case-insensitive) or a 1-based position."""
    if spec is None:
        return None
    s = str(spec).strip()
    for i, h in enumerate(headers):
        if h.strip().lower() == s.lower():
            return i
    for i, h in enumerate(headers):
        if _norm(_split_unit(h)[0]) == _norm(s):
            return i
    if re.fullmatch(r"\d+", s):
        k = int(s)
        if 1 <= k <= len(headers):
            return k - 1
        _fail(where, 0, f"{what} column {k} out of range (file has {len(headers)} columns)")
    _fail(where, 0, f"no {what} column named {s!r}; columns are {headers}")


# --- tokenising -------------------------------------------------------------------------

def _delimiter(lines):
    """Pick the delimiter that splits the sampled lines into a constant number (>1) of fields."""
    from collections import Counter
    tail = lines[-10:]                                        # the table's end: no preamble there
    for d in ("\t", ";", ","):                                # ',' last: it may be a decimal comma
        (width, hits), = Counter(len(_fields(l, d)) for l in tail).most_common(1)
        if width > 1 and hits >= 0.6 * len(tail):             # tolerate a malformed row or two
            return d
    return None                                               # whitespace


def _fields(line, delim):
    if delim is None:
        return line.split()
    import csv
    return [f.strip() for f in next(csv.reader([line], delimiter=delim))]


def _number(tok, decimal_comma):
    t = tok.strip().strip('"')
    if decimal_comma:
        t = t.replace(",", ".")
    return float(t)


def _numeric(tok, decimal_comma):
    """Parses as a float (NaN included: such a row is data, reported at its line)."""
    try:
        _number(tok, decimal_comma)
    except ValueError:
        return False
    return True


# --- public API -------------------------------------------------------------------------

def read_flow_curves(path, *, x_col=None, y_col=None, group_col=None, err_col=None,
                     branches="split", min_points=_NPARAMS, allow_nonpositive_stress=False):
    """Read flow curves from a CSV or whitespace-separated text file.

    Parameters
    ----------
    path : str or path-like
    x_col, y_col, group_col, err_col : str or int, optional
        Header name or 1-based position of the shear-rate, stress, sample and stress-error
        columns; default: detected from the headers. ``err_col='none'`` ignores an error
        column that would otherwise be detected.
    branches : {'split', 'flag', 'up', 'down', 'error'}
        What to do with a sample whose rates go up then down (or down then up): split it
        into ``<sample>/up`` and ``<sample>/down`` (default), keep it whole with a
        warning, keep one branch, or raise.
    min_points : int
        Fewest points a sample (after splitting) may have; default 3, the number of
        Herschel–Bulkley parameters.
    allow_nonpositive_stress : bool
        Accept stresses <= 0 (only absolute-residual fits can use them).

    Returns
    -------
    Result
        ``samples``: list of Result(``sample``, ``gammadot`` [1/s], ``sigma`` [Pa],
        ``sigma_err`` or None, ``lines`` (1-based line numbers), ``branch``);
        ``columns`` (header of each role), ``units`` (as read, and the factors
        applied), ``delimiter``, ``warnings``, ``path``.

    Raises
    ------
    ValueError
        One line ``FILE:LINE: problem`` for files with no numeric table, undetectable
        columns, unreadable numbers, NaN, rates <= 0, stresses <= 0, or samples with
        fewer than ``min_points`` points.
    """
    where = os.fspath(path)
    try:
        with open(where, encoding="utf-8-sig") as fh:
            text = fh.read()
    except UnicodeDecodeError:
        with open(where, encoding="latin-1") as fh:
            text = fh.read()
    name = os.path.splitext(os.path.basename(where))[0]
    return parse_flow_curves(text, where=where, default_sample=name, x_col=x_col,
                             y_col=y_col, group_col=group_col, err_col=err_col,
                             branches=branches, min_points=min_points,
                             allow_nonpositive_stress=allow_nonpositive_stress)


def parse_flow_curves(text, *, where="<text>", default_sample="sample", x_col=None, y_col=None,
                      group_col=None, err_col=None, branches="split", min_points=_NPARAMS,
                      allow_nonpositive_stress=False):
    """Parse flow curves from the text of a file; see :func:`read_flow_curves`."""
    if branches not in _BRANCHES:
        raise ValueError(f"branches must be one of {_BRANCHES}, got {branches!r}")
    raw = text.splitlines()
    body = [(i + 1, l) for i, l in enumerate(raw)
            if l.strip() and not l.lstrip().startswith(_COMMENT)]
    if not body:
        _fail(where, 0, "empty file: no data lines")
    delim = _delimiter([l for _, l in body[-min(len(body), 20):]])
    decimal_comma = delim in (";", "\t", None) and any(
        re.search(r"\d,\d", l) for _, l in body[-min(len(body), 20):])
    rows = [(ln, _fields(l, delim)) for ln, l in body]

    # the table starts at the first line with >= 2 numeric fields
    start = next((k for k, (_, f) in enumerate(rows)
                  if sum(_numeric(t, decimal_comma) for t in f) >= 2), None)
    if start is None:
        _fail(where, 0, "no numeric columns: no line has two or more numbers")
    width = len(rows[start][1])

    # header: nearest line above the table with the same width; a units row may sit between
    headers, unit_row, warnings = None, None, []
    if delim is None:
        # whitespace tables often have headers with spaces ('Shear rate (1/s)   Stress (Pa)'):
        # fall back to runs of 2+ blanks for a header line that does not fit the width
        raw_of = dict(body)
        rows[:start] = [(ln, f if len(f) == width else re.split(r"\s{2,}|\t", raw_of[ln].strip()))
                        for ln, f in rows[:start]]
    above = [r for r in rows[:start] if len(r[1]) == width]
    if above:
        last = [_split_unit(f"u ({t})")[1] if t else "" for t in above[-1][1]]
        if len(above) >= 2 and any(_unit_kind(u) for u in last if u) and not any(
                _is_x(_norm(t)) or _is_y(_norm(t)) for t in above[-1][1]):
            unit_row = above[-1][1]
            headers = above[-2][1]
        else:
            headers = above[-1][1]
        skipped = start - len(above)
        if skipped > 0:
            warnings.append(f"skipped {skipped} preamble line(s) before the header")
    if headers is None:
        headers = [f"column {i + 1}" for i in range(width)]
        warnings.append("no header line: columns taken by position")
    headers = [h if h else f"column {i + 1}" for i, h in enumerate(headers)]

    # --- column roles
    ix = _resolve(x_col, headers, "shear-rate", where)
    iy = _resolve(y_col, headers, "stress", where)
    ig = _resolve(group_col, headers, "sample", where)
    no_err = err_col is not None and str(err_col).lower() == "none"
    ie = None if no_err else _resolve(err_col, headers, "stress-error", where)
    first = rows[start][1]
    numeric_cols = [i for i in range(width) if _numeric(first[i], decimal_comma)]
    if ix is None:
        hits = _pick(headers, _is_x, "shear-rate", exclude={iy, ig, ie})
        ix = hits[0] if hits else None
    if iy is None:
        hits = _pick(headers, _is_y, "stress", exclude={ix, ig, ie})
        iy = hits[0] if hits else None
    if ig is None and group_col is None:
        hits = [i for i in _pick(headers, _is_group, "sample", exclude={ix, iy})
                if i not in (ix, iy)]
        ig = hits[0] if hits else None
    if ie is None and not no_err:
        hits = [i for i in _pick(headers, _is_err, "error", exclude={ix, iy, ig})
                if i not in (ix, iy, ig) and (
                    "stress" in _norm(headers[i]) or "sigma" in _norm(headers[i])
                    or len(_norm(_split_unit(headers[i])[0]).split()) == 1)]
        ie = hits[0] if hits else None
        if ie is not None:
            warnings.append(f"using column {headers[ie]!r} as stress errors (err_col='none' to ignore)")
    if ix is None or iy is None:
        free = [i for i in numeric_cols if i not in (ig, ie, ix, iy)]
        if ix is None and iy is None and len(free) == 2 and not any(
                _pick(headers, _is_x, "x") + _pick(headers, _is_y, "y")):
            ix, iy = free
            warnings.append(f"columns not named: shear rate = {headers[ix]!r}, stress = {headers[iy]!r}")
        else:
            role = "shear-rate" if ix is None else "stress"
            flag = "--x-col" if ix is None else "--y-col"
            _fail(where, 0, f"cannot tell which column is the {role}; columns are {headers} "
                            f"(give it with {flag})")
    if ix == iy:
        _fail(where, 0, f"shear rate and stress are the same column {headers[ix]!r}")

    # --- units
    units, factors = {}, {}
    for role, i, kind, table in (("x", ix, "rate", RATE_UNITS), ("y", iy, "stress", STRESS_UNITS)):
        unit = _split_unit(headers[i])[1]
        if unit is None and unit_row is not None:
            unit = unit_row[i] or None
        fac = 1.0
        if unit is not None:
            key = unit.replace(" ", "")
            if kind == "rate" and key.lower() in RATE_UNITS:
                fac = RATE_UNITS[key.lower()]
            elif kind == "stress" and key in STRESS_UNITS:
                fac = STRESS_UNITS[key]
            elif kind == "stress" and key in _AMBIGUOUS_STRESS:
                fac = _AMBIGUOUS_STRESS[key]
                warnings.append(f"stress unit {unit!r} is ambiguous (mPa or MPa); read as mPa")
            else:
                warnings.append(f"unknown {kind} unit {unit!r} in {headers[i]!r}: values used as they are")
        units[role], factors[role] = unit, fac
    if ie is not None:
        unit = _split_unit(headers[ie])[1] or (unit_row[ie] if unit_row is not None else None)
        factors["err"] = STRESS_UNITS.get((unit or "").replace(" ", ""), factors["y"])
        units["err"] = unit

    # --- data rows
    names = {"x": headers[ix], "y": headers[iy], "err": headers[ie] if ie is not None else None}
    groups, order = {}, []
    for ln, f in rows[start:]:
        if len(f) != width:
            _fail(where, ln, f"expected {width} fields (as in the table's first line), got {len(f)}")
        vals = {}
        for role, i in (("x", ix), ("y", iy), ("err", ie)):
            if i is None:
                continue
            tok = f[i]
            if tok == "":
                _fail(where, ln, f"empty cell in column {headers[i]!r}")
            try:
                v = _number(tok, decimal_comma)
            except ValueError:
                _fail(where, ln, f"cannot read {tok!r} as a number in column {headers[i]!r}")
            if not math.isfinite(v):
                _fail(where, ln, f"{tok!r} is NaN or inf in column {headers[i]!r}")
            vals[role] = v * factors[role]
        if vals["x"] <= 0:
            _fail(where, ln, f"shear rate must be > 0, got {f[ix]} in column {headers[ix]!r}")
        if vals["y"] <= 0 and not allow_nonpositive_stress:
            _fail(where, ln, f"stress must be > 0 for relative-residual fits, got {f[iy]} "
                             f"in column {headers[iy]!r}")
        if ie is not None and vals["err"] <= 0:
            _fail(where, ln, f"stress error must be > 0, got {f[ie]} in column {headers[ie]!r}")
        g = f[ig] if ig is not None else default_sample
        if g not in groups:
            groups[g] = []
            order.append(g)
        groups[g].append((ln, vals["x"], vals["y"], vals.get("err")))

    samples = []
    for g in order:
        pts = groups[g]
        for label, branch, part in _branches(g, pts, branches, where, warnings):
            lines = [p[0] for p in part]
            if len(part) < min_points:
                _fail(where, lines[-1], f"sample {label!r} (lines {lines[0]}-{lines[-1]}) has "
                                        f"{len(part)} point(s), fewer than the {min_points} needed "
                                        f"(a Herschel-Bulkley fit has {_NPARAMS} parameters)")
            samples.append(Result(
                sample=label, branch=branch, lines=lines,
                gammadot=np.array([p[1] for p in part]), sigma=np.array([p[2] for p in part]),
                sigma_err=None if ie is None else np.array([p[3] for p in part])))
    cols = {"x": names["x"], "y": names["y"], "group": headers[ig] if ig is not None else None,
            "err": names["err"]}
    return Result(samples=samples, columns=cols,
                  units={"x": units["x"], "y": units["y"], "err": units.get("err"),
                         "x_factor": factors["x"], "y_factor": factors["y"],
                         "converted_to": {"x": "1/s", "y": "Pa"}},
                  delimiter={None: "whitespace", "\t": "tab"}.get(delim, delim),
                  decimal_comma=bool(decimal_comma), warnings=warnings, path=where)


def _branches(name, pts, mode, where, warnings):
    """Split a sample into monotone sweep branches, or flag them."""
    x = np.array([p[1] for p in pts])
    d = np.sign(np.diff(x))
    d = d[d != 0]
    if d.size == 0 or np.all(d > 0):
        return [(name, "up", pts)]
    if np.all(d < 0):
        return [(name, "down", pts)]
    turns = int(np.count_nonzero(np.diff(d)))
    if mode == "error":
        _fail(where, pts[0][0], f"sample {name!r} changes sweep direction {turns} time(s)")
    if turns != 1 or mode == "flag":
        warnings.append(f"sample {name!r} changes sweep direction {turns} time(s); "
                        "fitted as one curve")
        return [(name, "mixed", pts)]
    k = int(np.argmax(x)) if d[0] > 0 else int(np.argmin(x))
    first, second = pts[:k + 1], pts[k + 1:]
    up, down = (first, second) if d[0] > 0 else (second, first)
    warnings.append(f"sample {name!r} has up and down branches (lines "
                    f"{pts[0][0]}-{pts[k][0]} and {pts[k + 1][0]}-{pts[-1][0]})"
                    + ("; split" if mode == "split" else f"; kept the {mode} branch"))
    if mode == "up":
        return [(name, "up", up)]
    if mode == "down":
        return [(name, "down", down)]
    return [(f"{name}/up", "up", up), (f"{name}/down", "down", down)]
