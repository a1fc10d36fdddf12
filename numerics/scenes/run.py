"""Running a scene: the protocol's points, each from the method its ``rtol`` allows.

A transient kind (startup, creep, relaxation, saos, laos) is one call of its
:mod:`alys.numerics.transient` function with the scene's arguments; its output keeps the
keys of ``alys transient --json`` but the arrays not asked for in ``observables``.

A scene with swept (list-valued) keys runs its tasks one after the other here; to run
them on workers with a results store, see :func:`alys.numerics.sweeps.sweep`.
"""
from __future__ import annotations

import json
import pathlib
from dataclasses import dataclass

import numpy as np

from alys.core.errors import InputError
from alys.core.io import atomic_write, to_jsonable
from alys.core.result import Result, make_provenance

from alys.numerics.meanfield import flow_curve, steady_state
from alys.numerics.meanfield.auto import auto_flow_curve

from .lattice import NEEDS_LATTICE, run_lattice, task_seed
from .spec import TRANSIENT_KINDS, TRANSIENT_OBSERVABLES, Scene, load_scene

__all__ = ["run_scene", "run_task", "SceneResult", "TransientRun", "transient_record"]

#: Points of P(sigma) when the scene gives no ``sigma``.
P_POINTS = 101


class SceneResult(Result):
    """What a scene asked for.

    Attributes
    ----------
    kind : str
    points : list of dict
        One per grid point (of every task): the keys of a ``flowcurve`` point (``gammadot``,
        ``Sigma``, ``sigma_M``, ``sigma_M_err``, ``D``, ..., ``error_estimate``, ``method``) and
        ``reason``; lattice points have ``gammadot``, ``seed``, ``sigma_M``, ``sigma_M_err``,
        ``error_estimate``, ``plastic_fraction``, ... (:func:`alys.numerics.scenes.lattice.run_lattice`).
        With swept keys each point also carries its task's values (``alpha``, ``seed``, ...).
    observables : list of str
    rtol : float
    P : dict, optional
        steady_state with ``P``: ``{"sigma": [...], "P": [[...], ...]}`` (one row per point).
    exponent : float, optional
        The flow-curve exponent ``sigma_M - sigma_M(0) ~ Sigma^exponent`` (asymptotic expansion).
    tasks : list of dict, optional
        With swept keys: per task, its ``values`` and what is not per point (``P``, ``exponent``, ``seed``).
    curve : FlowCurve, LatticeFlowCurve or TransientRun
        The flow curve behind ``points`` (of the first task), or its transient run.
    curves : list
        One curve per task.

    A transient kind holds, for one task, the keys of :func:`transient_record` (``t`` or
    ``omega``, the arrays asked for, ``final``, ``overshoot``, ``arrested``,
    ``fluidisation_time``, ``error_estimate``, ...) beside ``kind``, ``observables`` and
    ``rtol`` (nan for saos: no time steps); with swept keys, ``tasks`` holds one such
    record per task with its ``values``. Its ``points`` are the same arrays as rows (one per
    time or frequency) and stay out of the JSON.
    """

    def to_json(self):
        """The JSON object of ``alys run --json``: every key but ``curve(s)``, plus ``provenance``.

        A transient kind also leaves out ``points`` (its arrays are there already).
        """
        skip = ("curve", "curves") + (("points",) if self.get("kind") in TRANSIENT_KINDS else ())
        payload = {k: v for k, v in self.items() if k not in skip}
        return to_jsonable({**payload, "provenance": self.provenance()})

    def save(self, folder):
        """Write ``<folder>/scene.json`` (atomically); return its path."""
        folder = pathlib.Path(folder)
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise InputError(f"--out {str(folder)!r}: cannot create the folder: {err}") from None
        path = folder / "scene.json"
        atomic_write(path, json.dumps(self.to_json(), indent=1) + "\n")
        return path


def _curve(scene):
    grid = {scene.grid_name: scene.grid}
    if scene.method == "auto":
        return auto_flow_curve(scene.model, rtol=scene.rtol, observables=_mean_field(scene), **grid)
    options = {"tol": max(scene.rtol, 1e-15)} if scene.method == "exact" else \
        {"tol": min(max(scene.rtol, 1e-13), 0.05)}
    curve = flow_curve(scene.model, method=scene.method, **grid, **options)
    return curve


def _mean_field(scene):
    return tuple(o for o in scene.observables if o not in ("exponent", "P"))


def _points(curve, scene):
    rows = curve.records()
    if scene.method != "auto":
        tight = [r["error_estimate"] <= scene.rtol for r in rows]
        for r, ok in zip(rows, tight):
            r["reason"] = "method given in the scene" + ("" if ok else "; its estimate is above rtol")
    elif scene.lattice is not None:
        for r in rows:
            r["reason"] += "; mean field gives every observable asked for (the [lattice] table is not used)"
    return rows


def _lattice_reason(scene):
    rtol = scene.rtol
    if scene.method == "lattice":
        return lambda rel: "method given in the scene" + ("" if rel <= rtol else
                                                          "; its estimate (the statistical error) is above rtol")
    asked = next(o for o in scene.observables if o in NEEDS_LATTICE)
    head = f"{asked!r} needs space or fluctuations, which mean field cannot give"
    return lambda rel: (f"{head}; statistical error {rel:.1e}" +
                        (" meets rtol" if rel <= rtol else " is above rtol (lengthen strain or add seeds)"))


def _density(scene):
    """``P(sigma)`` summed over thresholds at each point, from the exact solver."""
    ss = steady_state(scene.model, scene.model.laws.Sigma(scene.grid) if scene.grid_name == "gammadot"
                      else scene.grid, method="exact", tol=max(scene.rtol, 1e-15))
    sigma = scene.sigma
    if sigma is None:
        top = float(max(np.max(np.asarray(ss.slices, float)), 1.0))
        sigma = np.linspace(-top, top, P_POINTS)
    rows = [np.asarray(ss.P(sigma, point=n), float).tolist() for n in range(len(scene.grid))]
    return {"sigma": np.asarray(sigma, float).tolist(), "P": rows, "method": "exact"}


def _exponent(model):
    from alys.asymptotics import expand        # the symbolic engine, only when the exponent is asked for
    try:
        return float(expand(model).exponent)
    except NotImplementedError as err:     # a model outside the engine's families
        raise InputError(f"observables: 'exponent' is not available for this model: {err}") from None


@dataclass(frozen=True)
class TransientRun:
    """The run behind a transient task: its ``model`` and the library's ``result``.

    Attributes
    ----------
    model : alys.core.model.Model
    result : alys.numerics.transient.TimeSeries or alys.numerics.transient.Spectrum
        Everything the protocol computed, whatever the scene's ``observables``.
    """

    model: object
    result: object


def transient_record(result, scene):
    """The keys of ``alys transient --json`` that a scene keeps: all but the arrays not asked for.

    Parameters
    ----------
    result : alys.numerics.transient.TimeSeries or alys.numerics.transient.Spectrum
    scene : Scene
        A transient kind.

    Returns
    -------
    dict
        ``t`` (``omega`` for saos), the ``observables`` and every summary key of the
        protocol (``final``, ``overshoot``, ``arrested``, ``fluidisation_time``,
        ``error_estimate``, ``health``, ``initial``, ...).
    """
    drop = set(TRANSIENT_OBSERVABLES[scene.kind]) - set(scene.observables)
    return {k: v for k, v in result.items() if k not in drop}


def _transient_task(scene):
    """``(points, extras, TransientRun)`` of a transient task (rows of its arrays, its summary)."""
    import alys.numerics.transient as transient
    result = getattr(transient, scene.kind)(scene.model, **scene.transient)
    record = transient_record(result, scene)
    axis = "omega" if scene.kind == "saos" else "t"
    columns = [axis] + [o for o in scene.observables if o != "harmonics"]
    data = [np.asarray(record[c], float) for c in columns]
    points = [{**{c: float(v[i]) for c, v in zip(columns, data)}, "method": "transient"}
              for i in range(len(data[0]))]
    extras = {k: v for k, v in record.items() if k not in columns}
    return points, extras, TransientRun(scene.model, result)


def run_task(scene, seed=None):
    """One task of a scene (a scene without swept keys).

    Parameters
    ----------
    scene : Scene
        A scene whose ``axes`` are empty (an item of :meth:`Scene.expand`).
    seed : numpy.random.SeedSequence, optional
        The lattice stream; default :func:`alys.numerics.scenes.lattice.task_seed` of the task.

    Returns
    -------
    points : list of dict
        A transient kind: one per time (``t`` and the array observables) or, for saos,
        per frequency, each with ``method = "transient"``.
    extras : dict
        What is not per point: ``P``, ``exponent`` (mean field), ``seed`` (the lattice's
        SeedSequence record); a transient kind's summary keys (:func:`transient_record`
        but the arrays).
    curve : FlowCurve, LatticeFlowCurve or TransientRun
    """
    if scene.axes:
        raise InputError("run_task() runs one task: expand() the scene first")
    if scene.transient is not None:
        return _transient_task(scene)
    extras = {}
    if scene.uses_lattice:
        ss = task_seed(scene.lattice, lattice_protocol(scene)) if seed is None else seed
        points, curve = run_lattice(scene.lattice, scene.grid, scene.observables, ss, _lattice_reason(scene))
        for p in points:
            p["seed"] = scene.lattice["seed"]
        extras["seed"] = {"entropy": ss.entropy, "spawn_key": list(ss.spawn_key)}
        return points, extras, curve
    curve = _curve(scene)
    if "P" in scene.observables:
        extras["P"] = _density(scene)
    if "exponent" in scene.observables:
        extras["exponent"] = _exponent(scene.model)
    return _points(curve, scene), extras, curve


def lattice_protocol(scene):
    """What besides the ``[lattice]`` table keys a lattice task's stream: its rates."""
    return {"gammadot": sorted((float(g) for g in scene.grid), reverse=True)}


def run_scene(path_or_dict):
    """Run a scene (a TOML file or its dict) and return what it asks for.

    Parameters
    ----------
    path_or_dict : str, pathlib.Path, dict or Scene
        See :mod:`alys.numerics.scenes.spec` for the format. Without ``method``, a scene
        means ``method = "auto"``: each point from the cheapest method whose error
        estimate meets ``rtol`` (:func:`alys.numerics.meanfield.auto.auto_flow_curve`), or the
        lattice when an observable needs space or fluctuations. Swept (list-valued) keys
        run one task per combination, in this process.

    Returns
    -------
    SceneResult
        Its ``provenance()`` records the model, ``method``, ``rtol`` and the scene file.

    Raises
    ------
    InputError
        The scene is invalid (the message names the key and its line).
    SolverError
        No method meets ``rtol`` at some point (names the best error and its method).
    """
    scene = path_or_dict if isinstance(path_or_dict, Scene) else load_scene(path_or_dict)
    tasks = scene.expand()
    if scene.transient is not None:
        return _run_transient(scene, tasks)
    points, curves, records = [], [], []
    for values, sub in tasks:
        rows, extras, curve = run_task(sub)
        points += [{**values, **r} for r in rows]
        curves.append(curve)
        records.append({"values": values, **extras})
    out = SceneResult(kind=scene.kind, observables=list(scene.observables), rtol=scene.rtol,
                      points=points, curve=curves[0], curves=curves)
    if len(tasks) == 1:
        out.update({k: v for k, v in records[0].items() if k != "values"})
    else:
        out["tasks"] = records
    methods = sorted({r["method"] for r in out["points"]})
    first = tasks[0][1]
    params = first.task_parameters().get("model") or first.task_parameters()["lattice"]
    extra = {"axes": {n: list(v) for n, (_, _, v) in zip(scene.axis_names(), scene.axes)}} if scene.axes else {}
    seed = records[0].get("seed") if len(tasks) == 1 else None
    out._provenance = make_provenance(params, scene.runs, tol=scene.rtol,
                                      precision="per point" if scene.runs == "auto" else None, seed=seed,
                                      scene=scene.source, kind=scene.kind, methods=methods, **extra)
    return out


def _run_transient(scene, tasks):
    """The SceneResult of a transient kind: its record (one task) or one record per task."""
    points, curves, records = [], [], []
    for values, sub in tasks:
        rows, _, run = run_task(sub)
        points += [{**values, **r} for r in rows]
        curves.append(run)
        records.append({"values": values, **transient_record(run.result, sub)})
    out = SceneResult(kind=scene.kind, observables=list(scene.observables), rtol=scene.rtol, points=points,
                      curve=curves[0], curves=curves)
    if len(tasks) == 1:
        out.update({k: v for k, v in records[0].items() if k != "values"})
    else:
        out["tasks"] = records
    provenance = curves[0].result.provenance()
    if scene.axes:
        provenance["axes"] = {n: list(v) for n, (_, _, v) in zip(scene.axis_names(), scene.axes)}
    out._provenance = {**provenance, "scene": scene.source, "kind": scene.kind}
    return out
