"""Running a scene: the protocol's points, each from the method its ``rtol`` allows."""
from __future__ import annotations

import json
import pathlib

import numpy as np

from alys.errors import InputError
from alys.io import atomic_write, to_jsonable
from alys.result import Result, make_provenance

from numerics.meanfield import flow_curve, steady_state
from numerics.meanfield.auto import auto_flow_curve

from .spec import load_scene

__all__ = ["run_scene", "SceneResult"]

#: Points of P(sigma) when the scene gives no ``sigma``.
P_POINTS = 101


class SceneResult(Result):
    """What a scene asked for.

    Attributes
    ----------
    kind : str
    points : list of dict
        One per grid point: the keys of a ``flowcurve`` point (``gammadot``, ``Sigma``,
        ``sigma_M``, ``sigma_M_err``, ``D``, ..., ``error_estimate``, ``method``) and ``reason``.
    observables : list of str
    rtol : float
    P : dict, optional
        steady_state with ``P``: ``{"sigma": [...], "P": [[...], ...]}`` (one row per point).
    exponent : float, optional
        The flow-curve exponent ``sigma_M - sigma_M(0) ~ Sigma^exponent`` (asymptotic expansion).
    curve : FlowCurve
        The flow curve behind ``points``.
    """

    def to_json(self):
        """The JSON object of ``alys run --json``: every key but ``curve``, plus ``provenance``."""
        payload = {k: v for k, v in self.items() if k != "curve"}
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
    return rows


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
    from asymptotics import expand        # the symbolic engine, only when the exponent is asked for
    try:
        return float(expand(model).exponent)
    except NotImplementedError as err:     # a model outside the engine's families
        raise InputError(f"observables: 'exponent' is not available for this model: {err}") from None


def run_scene(path_or_dict):
    """Run a scene (a TOML file or its dict) and return what it asks for.

    Parameters
    ----------
    path_or_dict : str, pathlib.Path or dict
        See :mod:`numerics.scenes.spec` for the format. Without ``method``, a scene
        means ``method = "auto"``: each point from the cheapest method whose error
        estimate meets ``rtol`` (:func:`numerics.meanfield.auto.auto_flow_curve`).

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
    scene = load_scene(path_or_dict)
    curve = _curve(scene)
    out = SceneResult(kind=scene.kind, observables=list(scene.observables), rtol=scene.rtol,
                      points=_points(curve, scene), curve=curve)
    if "P" in scene.observables:
        out["P"] = _density(scene)
    if "exponent" in scene.observables:
        out["exponent"] = _exponent(scene.model)
    methods = sorted({r["method"] for r in out["points"]})
    out._provenance = make_provenance(scene.model.to_dict(), scene.method, tol=scene.rtol,
                                      precision="per point" if scene.method == "auto" else None,
                                      scene=scene.source, kind=scene.kind, methods=methods)
    return out
