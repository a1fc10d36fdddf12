"""Reading and checking a scene: a small TOML file that says what is asked, not how to compute it.

A mean-field scene has two tables::

    [model]                      # as the CLI options: alpha, residual, thresholds, g0, psi1, tau0, psi2
    alpha = 0.3
    residual = "dirac:0.3"
    [protocol]
    kind = "flow_curve"          # or "steady_state"; transients: not yet
    Sigma = [1e-10, 1e-6, 1e-3]  # or gammadot; a list, or a log range {start, stop, num}
    observables = ["sigma_M", "D"]
    rtol = 1e-8                  # relative error asked of sigma_M
    method = "auto"              # optional: auto (default), exact, bvp or lattice

A lattice scene adds a ``[lattice]`` table (:mod:`.lattice`) and ``method = "lattice"``; its
protocol is a flow curve over ``gammadot`` (``kind`` may be left out) and ``[model]`` is
optional. Under ``auto`` the lattice runs only when an observable needs space or
fluctuations that mean field cannot give (``spatial_correlations``, ``fluctuations``).

**Sweeps.** Any key of ``[model]`` or ``[lattice]`` given as a list (``alpha = [0.2, 0.3]``,
``seeds = [1, 2]``) is swept: the scene is the grid of every combination
(:meth:`Scene.expand`), one task each, and each task computes the protocol's whole grid
(``Sigma``/``gammadot`` are the points of one curve, not a swept key).

**Transients.** ``kind`` = ``startup``, ``creep``, ``relaxation``, ``saos`` or ``laos`` runs
that protocol of eq. (1) with the transient solver (:mod:`alys.numerics.transient`), the keys
being the library's arguments::

    [protocol]
    kind = "startup"             # startup: gammadot or Sigma, t_end, initial, space_error
    gammadot = 0.1               # creep: sigma, t_end, initial; relaxation: t_end, initial, strain
    t_end = 30                   # saos: omega (list or range), around_Sigma, around
    initial = "rest:0.01"        # laos: gamma0, omega, Sigma0, initial, tol, periods_max, samples
    observables = ["sigma_M", "strain"]   # arrays kept in the output (TRANSIENT_OBSERVABLES)
    rtol = 1e-6                  # time-step tolerance in [1e-13, 1e-2] (none for saos)

with ``nodes`` and ``degree`` (the grid's polynomial degree) for every kind. ``method`` is
``"transient"`` or absent. A scalar protocol key given as a list (``sigma = [0.15, 0.3]``,
``initial = ["quench", "rest:0.01"]``) is swept like a ``[model]`` key: one run per value.

``observables``, ``rtol`` and ``method`` may also stand at the top, before any table.
Every error is an :class:`~alys.core.errors.InputError` naming the key and, for a file, its
line (``scene.toml:7: protocol.rtol must be ...``). Nothing in the file is executed:
distribution specs go through :func:`alys.core.model.parse_spec`.
"""
from __future__ import annotations

import itertools
import math
import pathlib
import re
from dataclasses import dataclass, field

import numpy as np

from alys.core.errors import InputError, MissingExtra
from alys.core.model import Laws, Model, parse_spec

from .lattice import LATTICE_GIVES, NEEDS_LATTICE, check_lattice, task_parameters

try:                                   # Python >= 3.11
    import tomllib
except ModuleNotFoundError:            # Python 3.10: the tomli backport, if installed
    try:
        import tomli as tomllib
    except ModuleNotFoundError:
        tomllib = None

__all__ = ["Scene", "load_scene", "KINDS", "TRANSIENT_KINDS", "OBSERVABLES", "TRANSIENT_OBSERVABLES", "METHODS",
           "DEFAULT_RTOL"]

#: Steady protocols (mean field or lattice).
STEADY_KINDS = ("flow_curve", "steady_state")
#: Transient protocols of eq. (1) (:mod:`alys.numerics.transient`).
TRANSIENT_KINDS = ("startup", "creep", "relaxation", "saos", "laos")
#: Protocols a scene runs.
KINDS = STEADY_KINDS + TRANSIENT_KINDS
#: Names of protocols a scene spells otherwise.
SPELLED = {"transient": "one of startup, creep, relaxation, saos, laos", "step_stress": "creep",
           "step_strain": "relaxation with a strain", "oscillatory": "saos or laos"}
#: Observables of a mean-field steady state.
OBSERVABLES = ("sigma_M", "D", "Gamma", "Gamma_plus", "Gamma_minus", "P", "exponent")
#: Observables not computed yet.
NOT_YET = ("avalanches",)
#: Values of ``method``.
METHODS = ("auto", "exact", "bvp", "lattice")
# The default rtol, the most points of a log range (a typo like num = 1e9 should not hang
# a run) and the most tasks of a scene's grid.
from alys.core.limits import DEFAULT_RTOL, MAX_POINTS, MAX_TASKS  # re-exported

_MODEL_KEYS = ("alpha", "residual", "thresholds", "g0", "psi1", "tau0", "psi2")
_PROTOCOL_KEYS = ("kind", "Sigma", "gammadot", "sigma", "observables", "rtol", "method")
_TOP_KEYS = ("model", "protocol", "lattice", "observables", "rtol", "method")


@dataclass(frozen=True)
class Scene:
    """A checked scene.

    Attributes
    ----------
    model : alys.core.model.Model or None
        At the first value of each swept key; None for a lattice scene without ``[model]``.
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
        As given (``"auto"`` when absent).
    source : str
        The file, or ``"<dict>"``.
    raw : dict
        The tables as read (for the provenance).
    lattice : dict or None
        The checked ``[lattice]`` table (first value of each list), see :mod:`.lattice`.
    axes : tuple of (str, str, tuple)
        ``(table, key, values)`` of each swept (list-valued) key; ``seeds`` is ``("lattice", "seed", ...)``.
    transient : dict or None
        A transient kind: the keyword arguments of its :mod:`alys.numerics.transient` function
        (JSON-ready; ``rtol`` included but for saos, whose ``rtol`` is nan: no time steps).
        ``grid_name`` and ``grid`` are then ``"omega"`` and the frequencies for saos, else None.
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
    lattice: dict = None
    axes: tuple = ()
    transient: dict = None

    @property
    def uses_lattice(self):
        """Whether the scene runs the lattice (``method = "lattice"``, or auto asking for it)."""
        return self.method == "lattice" or (self.method == "auto" and
                                            any(o in NEEDS_LATTICE for o in self.observables))

    @property
    def runs(self):
        """The method that runs: ``"lattice"``, ``"transient"``, or the mean-field ``method`` (``auto`` per point)."""
        return "lattice" if self.uses_lattice else self.method

    def axis_names(self):
        """Short names of the swept keys (``table.key`` where two tables sweep one key name)."""
        keys = [k for _, k, _ in self.axes]
        return [k if keys.count(k) == 1 else f"{t}.{k}" for t, k, _ in self.axes]

    def expand(self):
        """The grid: one ``(values, Scene)`` per combination of the swept keys.

        Returns
        -------
        list of (dict, Scene)
            ``values`` maps :meth:`axis_names` to the task's values; each Scene has no axes.
            A scene without swept keys gives ``[({}, self)]``.
        """
        if not self.axes:
            return [({}, self)]
        names = self.axis_names()
        out = []
        for combo in itertools.product(*(values for _, _, values in self.axes)):
            # a copy of each table (not deep: the swept lists are replaced, nothing else is changed)
            raw = {k: dict(v) if isinstance(v, dict) else v for k, v in self.raw.items()}
            for (table, key, _), value in zip(self.axes, combo):
                tab = raw[table]
                if table == "lattice" and key == "seed":
                    tab.pop("seeds", None)
                tab[key] = value
            out.append((dict(zip(names, combo)), load_scene(raw, source=self.source)))
        return out

    def task_parameters(self):
        """Everything that fixes a task's numbers, JSON-ready (a scene without axes)."""
        if self.axes:
            raise InputError("task_parameters() is for one task: expand() the scene first")
        if self.transient is not None:
            return {"kind": self.kind, "protocol": dict(self.transient), "observables": list(self.observables),
                    "method": self.method, "runs": self.runs, "model": self.model.to_dict()}
        params = {"kind": self.kind, "grid_name": self.grid_name, "grid": [float(x) for x in self.grid],
                  "observables": list(self.observables), "rtol": self.rtol, "method": self.method,
                  "runs": self.runs}
        if self.sigma is not None:
            params["sigma"] = [float(x) for x in self.sigma]
        if self.uses_lattice:
            params["lattice"] = task_parameters(self.lattice)
        else:
            params["model"] = self.model.to_dict()
        return params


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


def _build_model(values, where):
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


def _model(data, where):
    """``(model, values, axes)``: the model at the first value of each list, and the lists."""
    if not isinstance(data, dict):
        raise where.error("", "model", "must be a table [model]")
    _unknown("model", data, _MODEL_KEYS, where)
    if "alpha" not in data:
        raise InputError(f"{where.source}: [model] needs alpha (the closure coefficient, > 0)")
    values, axes = {}, []
    for key, v in data.items():
        items = v if isinstance(v, list) else [v]
        if not items:
            raise where.error("model", key, "is an empty list")
        for item in items:
            if isinstance(item, bool) or not isinstance(item, (int, float, str)):
                raise where.error("model", key, f"must be a number or a string (or a list of them), got {v!r}")
        if len(set(map(repr, items))) != len(items):
            raise where.error("model", key, f"repeats a value: {v!r}")
        values[key] = items[0]
        if len(items) > 1:
            axes.append((key, items))
    model = _build_model(values, where)
    for key, items in axes:
        for item in items[1:]:
            _build_model({**values, key: item}, where)
    return model, values, axes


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


def _pick(top, proto, key, default):
    for table, data in (("protocol", proto), ("", top)):
        if key in data:
            return table, data[key]
    return None, default


def _method(top, proto, where, has_lattice):
    table, method = _pick(top, proto, "method", "auto")
    if method not in METHODS:
        raise where.error(table, "method", f"must be one of {', '.join(METHODS)}, got {method!r}")
    if method == "lattice" and not has_lattice:
        raise where.error(table, "method", "'lattice' needs a [lattice] table (L, gamma_c, strain, ...)")
    if method in ("exact", "bvp") and has_lattice:
        raise where.error("", "lattice", f"is for method = 'lattice' or 'auto', not {method!r}")
    return method


def _observable(o, method, has_lattice, table, where):
    if o in NOT_YET:
        raise where.error(table, "observables", f"{o!r} is not computed yet")
    if method == "lattice":
        if o not in LATTICE_GIVES:
            raise where.error(table, "observables", f"{o!r} is not given by the lattice (it gives "
                                                    f"{', '.join(LATTICE_GIVES)})")
    elif o in NEEDS_LATTICE:
        fix = "add a [lattice] table" if method == "auto" else "use method = 'lattice' or 'auto'"
        if method != "auto" or not has_lattice:
            raise where.error(table, "observables", f"{o!r} needs the lattice (space and fluctuations, which "
                                                    f"mean field cannot give): {fix}")
    elif o not in OBSERVABLES:
        known = OBSERVABLES + NEEDS_LATTICE
        raise where.error(table, "observables", f"has unknown {o!r} (allowed: {', '.join(known)})")


def _options(top, proto, where, has_lattice):
    """``observables``, ``rtol`` and ``method`` from [protocol] or the top level."""
    method = _method(top, proto, where, has_lattice)
    table, obs = _pick(top, proto, "observables", ["sigma_M"] if method == "lattice" else ["sigma_M", "D"])
    if not isinstance(obs, list) or not obs or not all(isinstance(o, str) for o in obs):
        raise where.error(table, "observables", f"must be a non-empty list of names, got {obs!r}")
    for o in obs:
        _observable(o, method, has_lattice, table, where)
    lattice_asked = [o for o in obs if o in NEEDS_LATTICE]
    if method == "auto" and lattice_asked:
        other = [o for o in obs if o not in LATTICE_GIVES]
        if other:
            raise where.error(table, "observables", f"{lattice_asked[0]!r} runs the lattice, which does not "
                                                    f"give {other[0]!r} (it gives {', '.join(LATTICE_GIVES)})")
    table, rtol = _pick(top, proto, "rtol", DEFAULT_RTOL)
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not 1e-300 <= rtol <= 0.1:
        raise where.error(table, "rtol", f"must be a number in [1e-300, 0.1], got {rtol!r}")
    return tuple(dict.fromkeys(obs)), float(rtol), method


def _kind(data, where, lattice):
    kind = data.get("kind", "flow_curve" if lattice else None)
    if kind is None:
        raise InputError(f"{where.source}: [protocol] needs kind (one of {', '.join(KINDS)})")
    if kind in SPELLED:
        raise where.error("protocol", "kind", f"{kind!r} is not a scene kind: it is spelled {SPELLED[kind]}")
    if kind not in KINDS:
        hint = (" (a lattice flow curve is kind = 'flow_curve' with method = 'lattice' and a [lattice] table)"
                if "lattice" in str(kind) else "")
        raise where.error("protocol", "kind", f"must be one of {', '.join(KINDS)}, got {kind!r}{hint}")
    if lattice and kind != "flow_curve":
        raise where.error("protocol", "kind", f"the lattice runs kind = 'flow_curve', got {kind!r}")
    return kind


def _protocol(data, where, lattice):
    if not isinstance(data, dict):
        raise where.error("", "protocol", "must be a table [protocol]")
    kind = _kind(data, where, lattice)
    _unknown("protocol", data, _PROTOCOL_KEYS, where)
    given = [k for k in ("Sigma", "gammadot") if k in data]
    if len(given) == 2:
        raise where.error("protocol", "gammadot", "and protocol.Sigma are both given: give exactly one")
    if not given:
        raise InputError(f"{where.source}: [protocol] needs Sigma or gammadot (a list or {{start, stop, num}})")
    name = given[0]
    if lattice and name != "gammadot":
        raise where.error("protocol", name, "is not a lattice rate: the lattice is driven at a shear rate, "
                                            "give protocol.gammadot")
    grid = _grid(data[name], "protocol", name, where)
    sigma = _grid(data["sigma"], "protocol", "sigma", where, log=False) if "sigma" in data else None
    if sigma is not None and kind != "steady_state":
        raise where.error("protocol", "sigma", "is for kind = 'steady_state' (the stresses of P)")
    return kind, name, grid, sigma


# -- transient kinds --------------------------------------------------------------------

#: Arrays a transient kind can output (``t``, or ``omega`` for saos, always comes with them).
TRANSIENT_OBSERVABLES = {
    "startup": ("sigma_M", "D", "Gamma", "Gamma_plus", "Gamma_minus", "strain", "gammadot", "Sigma"),
    "creep": ("gammadot", "strain", "sigma_M", "Sigma", "D", "Gamma", "Gamma_plus", "Gamma_minus"),
    "relaxation": ("sigma_M", "D", "Gamma", "Gamma_plus", "Gamma_minus", "strain", "gammadot", "Sigma"),
    "saos": ("G_storage", "G_loss"),
    "laos": ("sigma_M", "strain", "gammadot", "Sigma", "D", "Gamma", "harmonics"),
}
#: Observables of a transient scene without ``observables`` (the arrays of ``alys transient --json``).
TRANSIENT_DEFAULT = {"startup": ("sigma_M", "D", "Gamma", "strain"), "creep": ("gammadot", "strain"),
                     "relaxation": ("sigma_M", "D"), "saos": ("G_storage", "G_loss"),
                     "laos": ("strain", "sigma_M", "harmonics")}
_GRID_KEYS = ("nodes", "degree")
#: Protocol keys of each transient kind (besides kind, observables, rtol, method).
TRANSIENT_KEYS = {
    "startup": ("gammadot", "Sigma", "t_end", "initial", "space_error") + _GRID_KEYS,
    "creep": ("sigma", "t_end", "initial") + _GRID_KEYS,
    "relaxation": ("t_end", "initial", "strain") + _GRID_KEYS,
    "saos": ("omega", "around_Sigma", "around") + _GRID_KEYS,
    "laos": ("gamma0", "omega", "Sigma0", "initial", "tol", "periods_max", "samples") + _GRID_KEYS,
}
_REQUIRED = {"startup": ("t_end",), "creep": ("sigma", "t_end"), "relaxation": ("t_end",), "saos": ("omega",),
             "laos": ("gamma0", "omega")}
#: The library's default initial state of each kind (``around`` for saos).
_INITIAL = {"startup": "quench", "creep": "quench", "relaxation": "steady:0.01", "saos": "rest:0.01",
            "laos": "steady:0.01"}
#: Rules of the numeric keys (besides finite): (rule in words, test).
_REAL = {"gammadot": (" != 0", lambda x: x != 0), "Sigma": (" != 0", lambda x: x != 0),
         "sigma": (" > 0", lambda x: x > 0), "t_end": (" > 0", lambda x: x > 0),
         "strain": ("", lambda x: True), "around_Sigma": (" > 0", lambda x: x > 0),
         "gamma0": (" > 0", lambda x: x > 0), "omega": (" > 0", lambda x: x > 0),
         "Sigma0": (" >= 0", lambda x: x >= 0), "tol": (" in (0, 0.1]", lambda x: 0 < x <= 0.1)}
#: Integer keys and their ranges (nodes and degree as ``alys transient``).
_INTEGER = {"nodes": (2, 256), "degree": (4, 16), "periods_max": (1, 100_000), "samples": (4, 4096)}
#: Time-step tolerance range of the transient solver.
TRANSIENT_RTOL = (1e-13, 1e-2)
#: Kinds that pass through gammadot = 0 (saos only around an arrested state).
_ZERO_RATE = ("relaxation", "laos")


def _transient_value(key, v, where):
    """One value of a transient protocol key, checked (an InputError names key and line)."""
    if key in ("initial", "around"):
        from alys.numerics.transient import parse_initial       # the solver's own reading of the spec
        if not isinstance(v, str):
            raise where.error("protocol", key, f"must be a string steady:S, rest:S or quench, got {v!r}")
        try:
            return parse_initial(v).spec
        except InputError as err:
            raise where.error("protocol", key, f"is invalid: {err}") from None
    if key == "space_error":
        if not isinstance(v, bool):
            raise where.error("protocol", key, f"must be true or false, got {v!r}")
        return v
    if key in _INTEGER:
        lo, hi = _INTEGER[key]
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise where.error("protocol", key, f"must be an integer in [{lo}, {hi}], got {v!r}")
        return v
    rule, ok = _REAL[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not ok(v):
        raise where.error("protocol", key, f"must be a finite number{rule}, got {v!r}")
    return float(v)


def _transient_protocol(kind, proto, where):
    """``(values, axes)`` of a transient [protocol]: the first value of each key, and the lists."""
    allowed = ("kind",) + TRANSIENT_KEYS[kind] + ("observables", "rtol", "method")
    for key in proto:
        if key not in allowed:
            raise where.error("protocol", key, f"is not a key of kind = {kind!r} (allowed: {', '.join(allowed)})")
    for key in _REQUIRED[kind]:
        if key not in proto:
            raise InputError(f"{where.source}: [protocol] of kind = {kind!r} needs {key}")
    if kind == "startup":
        given = [k for k in ("gammadot", "Sigma") if k in proto]
        if len(given) != 1:
            raise (where.error("protocol", "gammadot", "and protocol.Sigma are both given: give exactly one")
                   if given else InputError(f"{where.source}: [protocol] of kind = 'startup' needs gammadot or "
                                            f"Sigma (the imposed rate)"))
    values, axes = {}, []
    for key in TRANSIENT_KEYS[kind]:
        if key not in proto:
            continue
        v = proto[key]
        if kind == "saos" and key == "omega":
            values[key] = [float(w) for w in _grid(v, "protocol", key, where)]
            continue
        items = v if isinstance(v, list) else [v]
        if not items:
            raise where.error("protocol", key, "is an empty list")
        items = [_transient_value(key, item, where) for item in items]
        if len(set(map(repr, items))) != len(items):
            raise where.error("protocol", key, f"repeats a value: {v!r}")
        values[key] = items[0]
        if len(items) > 1:
            axes.append((key, items))
    return values, axes


def _library_arguments(kind, values, rtol):
    """The keyword arguments of the :mod:`alys.numerics.transient` function, defaults as the library's."""
    grid = {"p": values["degree"]} if "degree" in values else {}
    common = {"nodes": values.get("nodes"), "grid": grid}
    initial = values.get("initial", _INITIAL[kind])
    if kind == "startup":
        return {"gammadot": values.get("gammadot"), "Sigma": values.get("Sigma"), "t_end": values["t_end"],
                "initial": initial, "rtol": rtol, "space_error": values.get("space_error", False), **common}
    if kind == "creep":
        return {"sigma": values["sigma"], "t_end": values["t_end"], "initial": initial, "rtol": rtol, **common}
    if kind == "relaxation":
        return {"t_end": values["t_end"], "initial": initial, "strain": values.get("strain"), "rtol": rtol,
                **common}
    if kind == "saos":
        return {"omega": values["omega"], "around_Sigma": values.get("around_Sigma"),
                "around": values.get("around", _INITIAL["saos"]), **common}
    out = {"gamma0": values["gamma0"], "omega": values["omega"], "Sigma0": values.get("Sigma0", 0.0),
           "initial": initial, "rtol": rtol, **common}
    out.update({k: values[k] for k in ("tol", "periods_max", "samples") if k in values})
    return out


def _transient_options(kind, top, proto, where):
    """``(observables, rtol, method)`` of a transient kind, from [protocol] or the top level."""
    table, method = _pick(top, proto, "method", "transient")
    if method != "transient":
        raise where.error(table, "method", f"must be 'transient' (or absent) for kind = {kind!r}: a transient "
                                           f"protocol has one solver, got {method!r}")
    table, obs = _pick(top, proto, "observables", list(TRANSIENT_DEFAULT[kind]))
    if not isinstance(obs, list) or not obs or not all(isinstance(o, str) for o in obs):
        raise where.error(table, "observables", f"must be a non-empty list of names, got {obs!r}")
    allowed = TRANSIENT_OBSERVABLES[kind]
    for o in obs:
        if o not in allowed:
            raise where.error(table, "observables", f"has unknown {o!r} for kind = {kind!r} "
                                                    f"(allowed: {', '.join(allowed)})")
    table, rtol = _pick(top, proto, "rtol", None)
    if kind == "saos":
        if table is not None:
            raise where.error(table, "rtol", "does not apply to kind = 'saos': the linearised eq. (1) is "
                                             "solved directly, with no time steps")
        return tuple(dict.fromkeys(obs)), math.nan, method
    lo, hi = TRANSIENT_RTOL
    rtol = DEFAULT_RTOL if table is None else rtol
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not lo <= rtol <= hi:
        raise where.error(table, "rtol", f"must be a number in [{lo:g}, {hi:g}] (the time-step tolerance of "
                                         f"kind = {kind!r}), got {rtol!r}")
    return tuple(dict.fromkeys(obs)), float(rtol), method


def _check_zero_rate(kind, values, model_values, model_axes, where):
    """Kinds through gammadot = 0 need psi1 = psi2 = 0 (eq. (3) is 0 or infinite there)."""
    if kind not in _ZERO_RATE and not (kind == "saos" and "around_Sigma" not in values):
        return
    what = "saos around an arrested state" if kind == "saos" else f"kind = {kind!r}"
    swept = dict(model_axes)
    for key in ("psi1", "psi2"):
        for v in swept.get(key, [model_values.get(key, 0)]):
            if float(getattr(Laws(**{key: str(v)}), key)) != 0:
                raise where.error("model", key, f"must be 0 for {what}: it passes through gammadot = 0, where "
                                                f"G0(gammadot) or tau(gammadot) of eq. (3) is 0 or infinite")


def _transient_scene(data, proto, where, source):
    """The Scene of a transient kind (see the module docstring)."""
    kind = proto["kind"]
    if "lattice" in data:
        raise where.error("", "lattice", f"is for lattice flow curves, not kind = {kind!r}")
    observables, rtol, method = _transient_options(kind, data, proto, where)
    if "model" not in data:
        raise InputError(f"{source}: a scene needs a [model] table")
    model, model_values, model_axes = _model(data["model"], where)
    values, protocol_axes = _transient_protocol(kind, proto, where)
    _check_zero_rate(kind, values, model_values, model_axes, where)
    axes = [("model", k, tuple(v)) for k, v in model_axes] + [("protocol", k, tuple(v)) for k, v in protocol_axes]
    count = math.prod(len(v) for _, _, v in axes)
    if count > MAX_TASKS:
        raise InputError(f"{source}: the swept keys make {count} tasks (at most {MAX_TASKS})")
    omega = np.array(values["omega"]) if kind == "saos" else None
    return Scene(model=model, kind=kind, grid_name="omega" if kind == "saos" else None, grid=omega, sigma=None,
                 observables=observables, rtol=rtol, method=method, source=source, raw=data, axes=tuple(axes),
                 transient=_library_arguments(kind, values, rtol))


def load_scene(path_or_dict, source=None):
    """Read and check a scene.

    Parameters
    ----------
    path_or_dict : str, pathlib.Path or dict
        A TOML file, or the same tables as a dict (``{"model": {...}, "protocol": {...}}``).
    source : str, optional
        The name a dict scene goes by in the provenance (default ``"<dict>"``).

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
    data, where, src = _read(path_or_dict)
    source = src if source is None else str(source)
    _unknown("", data, _TOP_KEYS, where)
    if "protocol" not in data:
        raise InputError(f"{source}: a scene needs a [protocol] table")
    proto = data["protocol"] if isinstance(data["protocol"], dict) else {}
    if proto.get("kind") in TRANSIENT_KINDS:
        return _transient_scene(data, proto, where, source)
    lattice, lattice_axes = (check_lattice(data["lattice"], where) if "lattice" in data else (None, []))
    observables, rtol, method = _options(data, proto, where, lattice is not None)
    uses_lattice = method == "lattice" or (method == "auto" and any(o in NEEDS_LATTICE for o in observables))
    model, model_axes = None, []
    if "model" in data:
        model, _, model_axes = _model(data["model"], where)
    elif not uses_lattice:
        raise InputError(f"{source}: a scene needs a [model] table")
    kind, name, grid, sigma = _protocol(data["protocol"], where, uses_lattice)
    if "P" in observables and kind != "steady_state":
        raise where.error("protocol", "observables", "'P' needs kind = 'steady_state'")
    axes = [("model", k, tuple(v)) for k, v in model_axes] if not uses_lattice else []
    axes += [("lattice", k, tuple(v)) for k, v in lattice_axes] if uses_lattice else []
    count = math.prod(len(v) for _, _, v in axes)
    if count > MAX_TASKS:
        raise InputError(f"{source}: the swept keys make {count} tasks (at most {MAX_TASKS})")
    return Scene(model=model, kind=kind, grid_name=name, grid=grid, sigma=sigma, observables=observables,
                 rtol=rtol, method=method, source=source, raw=data, lattice=lattice, axes=tuple(axes))
