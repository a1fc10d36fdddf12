"""The tasks of a sweep: one per combination of a scene's swept keys, keyed by a parameter hash.

A task is one :class:`alys.numerics.scenes.Scene` without swept keys (an item of
:meth:`Scene.expand`, made from the scene's checked values: the scene is read once): it
computes the protocol's whole grid (a mean-field flow curve, one downward lattice rate
sweep, one transient run). Its key is the SHA-256 of its full parameters
(:meth:`Scene.task_parameters`, which its kind defines: model or lattice table, grid,
observables, method, rtol, a transient protocol's library arguments) and the package
version; ``pkey`` is the same hash without the version (for ``reuse_any_version``). A
worker is sent the task's tables as plain data (:meth:`Task.payload`) and reads them once.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

from alys.core._version import __version__
from alys.core.io import to_jsonable

from alys.numerics.scenes import Scene, load_scene

__all__ = ["Task", "tasks", "task_key", "canonical"]


def canonical(obj):
    """Canonical JSON text of ``obj`` (sorted keys, no spaces, shortest float repr)."""
    return json.dumps(to_jsonable(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


def task_key(params, version=None):
    """``(key, pkey)``: hashes of ``params`` with and without the package version (default: this one)."""
    version = __version__ if version is None else version
    key = hashlib.sha256(canonical({"params": params, "version": version}).encode()).hexdigest()
    pkey = hashlib.sha256(canonical({"params": params}).encode()).hexdigest()
    return key, pkey


@dataclass(frozen=True)
class Task:
    """One task of a sweep.

    Attributes
    ----------
    index : int
        Its place in the scene's grid (the order of the output, not of the computation).
    values : dict
        The swept keys' values (``{"alpha": 0.3, "seed": 2}``).
    scene : Scene
        The task as a scene without swept keys.
    params : dict
        :meth:`Scene.task_parameters`.
    key, pkey : str
        :func:`task_key` of ``params``.
    version : str
        The package version in ``key``.
    """

    index: int
    values: dict
    scene: Scene
    params: dict
    key: str
    pkey: str
    version: str

    @property
    def method(self):
        """The method that runs (``lattice``, ``auto``, ``exact`` or ``bvp``)."""
        return self.scene.runs

    @property
    def tol(self):
        """The scene's ``rtol``."""
        return self.scene.rtol

    def payload(self) -> dict:
        """What a worker needs: the task's tables as plain data (read and checked there once;
        no object crosses the executor, so nothing a worker gets is unpickled)."""
        return {"scene": to_jsonable(self.scene.raw), "source": self.scene.source, "key": self.key}


def tasks(scene: str | Scene | dict, version: str | None = None) -> list[Task]:
    """The tasks of ``scene`` (path, dict or Scene), in grid order (``version``: default this one).

    Returns
    -------
    list of Task

    Raises
    ------
    InputError
        The scene is invalid.
    """
    scene = scene if isinstance(scene, Scene) else load_scene(scene)
    version = __version__ if version is None else version
    out = []
    for n, (values, sub) in enumerate(scene.expand()):
        params = sub.task_parameters()
        key, pkey = task_key(params, version)
        out.append(Task(n, values, sub, params, key, pkey, version))
    return out
