"""Reading and checking a scene: a small TOML file that says what is asked, not how to compute it.

A scene has two tables::

    [model]                      # as the CLI options: alpha, residual, thresholds, g0, psi1, tau0, psi2
    alpha = 0.3
    residual = "dirac:0.3"
    [protocol]
    kind = "flow_curve"          # or "steady_state"; "lattice_flow_curve" and transients: not yet
    Sigma = [1e-10, 1e-6, 1e-3]  # or gammadot; a list, or a log range {start, stop, num}
    observables = ["sigma_M", "D"]
    rtol = 1e-8                  # relative error asked of sigma_M
    method = "auto"              # optional: auto (default), exact or bvp

``observables``, ``rtol`` and ``method`` may also stand at the top, before any table.
Every error is an :class:`~alys.errors.InputError` naming the key and, for a file, its
line (``scene.toml:7: protocol.rtol must be ...``). Nothing in the file is executed:
distribution specs go through :func:`alys.model.parse_spec`.
"""
from __future__ import annotations

import math
import pathlib
import re
from dataclasses import dataclass, field

import numpy as np

from alys.errors import InputError, MissingExtra
from alys.model import Laws, Model, parse_spec

try:                                   # Python >= 3.11
    import tomllib
except ModuleNotFoundError:            # Python 3.10: the tomli backport, if installed
    try:
        import tomli as tomllib
    except ModuleNotFoundError:
        tomllib = None

__all__ = ["Scene", "load_scene", "KINDS", "OBSERVABLES", "METHODS", "DEFAULT_RTOL"]

#: Protocols a scene runs today.
KINDS = ("flow_curve", "steady_state")
#: Protocols reserved for later issues (a clear "not yet supported").
LATER = ("lattice_flow_curve", "transient", "startup", "creep", "step_stress", "step_strain", "oscillatory")
#: Observables a scene may ask for.
OBSERVABLES = ("sigma_M", "D", "Gamma", "Gamma_plus", "Gamma_minus", "P", "exponent")
#: Observables that need space or fluctuations (the lattice): not yet in scenes.
LATTICE_OBSERVABLES = ("spatial_correlations", "avalanches", "fluctuations")
#: Values of ``method``.
METHODS = ("auto", "exact", "bvp")
DEFAULT_RTOL = 1e-8
#: Largest number of points of a log range (a typo like num = 1e9 should not hang a run).
MAX_POINTS = 100_000

_MODEL_KEYS = ("alpha", "residual", "thresholds", "g0", "psi1", "tau0", "psi2")
_PROTOCOL_KEYS = ("kind", "Sigma", "gammadot", "sigma", "observables", "rtol", "method")
_TOP_KEYS = ("model", "protocol", "observables", "rtol", "method")


@dataclass(frozen=True)
class Scene:
    """A checked scene.

    Attributes
    ----------
    model : alys.model.Model
    kind : str
        One of :data:`KINDS`.
    grid_name : str
        ``"Sigma"`` or ``"gammadot"``.
    grid : ndarray, shape (N,)
    sigma : ndarray or None
        Stresses at which ``P`` is given (steady_state).
    observables : tuple of str
    rtol : float
    method : str
    source : str
        The file, or ``"<dict>"``.
    raw : dict
        The table as read (for the provenance).
    """

    model: Model
    kind: str
    grid_name: str
    grid: np.ndarray
    sigma: object
    observables: tuple
    rtol: float
    method: str
    source: str = "<dict>"
    raw: dict = field(default_factory=dict)


class _Where:
    """Names a key with its line in the TOML text (``FILE:LINE: key``)."""

    def __init__(self, source, text):
        self.source, self.lines = source, (text.splitlines() if text is not None else None)

    def line(self, table, key):
        if self.lines is None:
            return None
        current, first = "", None
        pattern = re.compile(rf"\s*(\"{re.escape(key)}\"|'{re.escape(key)}'|{re.escape(key)})\s*=")
        for n, line in enumerate(self.lines, 1):
            head = re.match(r"\s*\[\s*([^\]]+?)\s*\]", line)
            if head:
                current = head.group(1)
                if current == f"{table}.{key}" if table else current == key:
                    return n
                continue
            if pattern.match(line) or re.search(rf"[{{,]\s*{re.escape(key)}\s*=", line):
                if current == table:
                    return n
                first = first or n
        return first

    def error(self, table, key, why):
        name = f"{table}.{key}" if table else key
        n = self.line(table, key)
        where = f"{self.source}:{n}: " if n else (f"{self.source}: " if self.lines is not None else "scene: ")
        return InputError(f"{where}{name} {why}")


def _read(path_or_dict):
    if isinstance(path_or_dict, dict):
        return path_or_dict, _Where("<dict>", None), "<dict>"
    if not isinstance(path_or_dict, (str, pathlib.Path)):
        raise InputError(f"a scene is a path to a TOML file or a dict, got {type(path_or_dict).__name__}")
    if tomllib is None:
        raise MissingExtra("tomli", "scenes", "reading a scene on Python 3.10")
    path = pathlib.Path(path_or_dict)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read scene {str(path)!r}: {err}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"{path}: not valid TOML: {err}") from None
    return data, _Where(str(path), text), str(path)


def _unknown(table, data, allowed, where):
    for key in data:
        if key not in allowed:
            raise where.error(table, key, f"is not a scene key (allowed in [{table or 'top'}]: "
                                          f"{', '.join(allowed)})")


def _model(data, where):
    if not isinstance(data, dict):
        raise where.error("", "model", "must be a table [model]")
    _unknown("model", data, _MODEL_KEYS, where)
    if "alpha" not in data:
        raise InputError(f"{where.source}: [model] needs alpha (the closure coefficient, > 0)")
    values = {}
    for key, v in data.items():
        if isinstance(v, bool) or not isinstance(v, (int, float, str)):
            raise where.error("model", key, f"must be a number or a string, got {v!r}")
        values[key] = v
    try:
        thresholds = parse_spec(values.get("thresholds", "dirac:1"), "model.thresholds")
    except InputError as err:
        raise where.error("model", "thresholds", f"is invalid: {err}") from None
    try:
        residual = parse_spec(values.get("residual", "dirac:0"), "model.residual")
    except InputError as err:
        raise where.error("model", "residual", f"is invalid: {err}") from None
    laws = {k: str(values[k]) for k in ("g0", "psi1", "tau0", "psi2") if k in values}
    try:
        law = Laws(**laws)
    except (InputError, ValueError) as err:
        key = next((k for k in laws if k in str(err)), next(iter(laws), "g0"))
        raise where.error("model", key, f"is invalid: {err}") from None
    alpha = values["alpha"]
    try:
        return Model(str(alpha) if isinstance(alpha, str) else alpha, thresholds=thresholds,
                     residual=residual, laws=law)
    except (InputError, ValueError) as err:
        raise where.error("model", "alpha", f"is invalid: {err}") from None


def _grid(value, table, key, where, log=True):
    """A list of positive finite numbers, or a range table {start, stop, num}."""
    if isinstance(value, dict):
        _unknown(f"{table}.{key}", value, ("start", "stop", "num"), where)
        missing = [k for k in ("start", "stop", "num") if k not in value]
        if missing:
            raise where.error(table, key, f"range needs start, stop and num (missing {', '.join(missing)})")
        start, stop, num = value["start"], value["stop"], value["num"]
        if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= MAX_POINTS:
            raise where.error(table, key, f"num must be an integer in [1, {MAX_POINTS}], got {num!r}")
        ends = _numbers([start, stop], table, key, where, positive=log)
        out = np.logspace(math.log10(ends[0]), math.log10(ends[1]), num) if log else np.linspace(*ends, num)
        return out
    if not isinstance(value, list) or not value:
        raise where.error(table, key, f"must be a non-empty list of numbers or a range {{start, stop, num}}, "
                                      f"got {value!r}")
    return _numbers(value, table, key, where, positive=log)


def _numbers(values, table, key, where, positive=True):
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or (positive and v <= 0):
            rule = "finite numbers > 0" if positive else "finite numbers"
            raise where.error(table, key, f"must hold {rule}, got {v!r}")
        out.append(float(v))
    return np.array(out)


def _options(top, proto, where):
    """``observables``, ``rtol`` and ``method`` from [protocol] or the top level."""
    def pick(key, default):
        for table, data in (("protocol", proto), ("", top)):
            if key in data:
                return table, data[key]
        return None, default
    table, obs = pick("observables", ["sigma_M", "D"])
    if not isinstance(obs, list) or not obs or not all(isinstance(o, str) for o in obs):
        raise where.error(table, "observables", f"must be a non-empty list of names, got {obs!r}")
    for o in obs:
        if o in LATTICE_OBSERVABLES:
            raise where.error(table, "observables", f"{o!r} needs the lattice (space and fluctuations), "
                                                    f"which scenes do not run yet")
        if o not in OBSERVABLES:
            raise where.error(table, "observables", f"has unknown {o!r} (allowed: {', '.join(OBSERVABLES)})")
    table, rtol = pick("rtol", DEFAULT_RTOL)
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not 1e-300 <= rtol <= 0.1:
        raise where.error(table, "rtol", f"must be a number in [1e-300, 0.1], got {rtol!r}")
    table, method = pick("method", "auto")
    if method == "lattice":
        raise where.error(table, "method", "'lattice' is not yet supported in scenes (it comes with "
                                           "the [lattice] table of the sweeps issue)")
    if method not in METHODS:
        raise where.error(table, "method", f"must be one of {', '.join(METHODS)}, got {method!r}")
    return tuple(dict.fromkeys(obs)), float(rtol), method


def _protocol(top, data, where):
    if not isinstance(data, dict):
        raise where.error("", "protocol", "must be a table [protocol]")
    _unknown("protocol", data, _PROTOCOL_KEYS, where)
    kind = data.get("kind")
    if kind is None:
        raise InputError(f"{where.source}: [protocol] needs kind (one of {', '.join(KINDS)})")
    if kind in LATER:
        raise where.error("protocol", "kind", f"{kind!r} is not yet supported (scenes run {', '.join(KINDS)})")
    if kind not in KINDS:
        raise where.error("protocol", "kind", f"must be one of {', '.join(KINDS)}, got {kind!r}")
    given = [k for k in ("Sigma", "gammadot") if k in data]
    if len(given) == 2:
        raise where.error("protocol", "gammadot", "and protocol.Sigma are both given: give exactly one")
    if not given:
        raise InputError(f"{where.source}: [protocol] needs Sigma or gammadot (a list or {{start, stop, num}})")
    name = given[0]
    grid = _grid(data[name], "protocol", name, where)
    sigma = _grid(data["sigma"], "protocol", "sigma", where, log=False) if "sigma" in data else None
    if sigma is not None and kind != "steady_state":
        raise where.error("protocol", "sigma", "is for kind = 'steady_state' (the stresses of P)")
    return kind, name, grid, sigma


def load_scene(path_or_dict):
    """Read and check a scene.

    Parameters
    ----------
    path_or_dict : str, pathlib.Path or dict
        A TOML file, or the same tables as a dict (``{"model": {...}, "protocol": {...}}``).

    Returns
    -------
    Scene

    Raises
    ------
    InputError
        A missing file, invalid TOML, or a key out of its range: the message names the
        key and its line.
    MissingExtra
        Python 3.10 without ``tomli``.
    """
    data, where, source = _read(path_or_dict)
    _unknown("", data, _TOP_KEYS, where)
    for table in ("model", "protocol"):
        if table not in data:
            raise InputError(f"{source}: a scene needs a [{table}] table")
    model = _model(data["model"], where)
    kind, name, grid, sigma = _protocol(data, data["protocol"], where)
    observables, rtol, method = _options(data, data["protocol"], where)
    if "P" in observables and kind != "steady_state":
        raise where.error("protocol", "observables", "'P' needs kind = 'steady_state'")
    return Scene(model=model, kind=kind, grid_name=name, grid=grid, sigma=sigma, observables=observables,
                 rtol=rtol, method=method, source=source, raw=data)
