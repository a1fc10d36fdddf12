"""Checkpoints of a lattice run: atomic ``.npz`` files that resume bitwise.

A checkpoint holds the engine's arrays, step counters, generator states and the
records so far, plus a key (the members' parameters and seeds and the run's
protocol; under stress control and relaxation also a digest of each member's
starting configuration). Only arrays and JSON text are stored: nothing is
unpickled.
"""
from __future__ import annotations

import io
import json
import os
import tempfile
import zipfile

import numpy as np

from alys.core.errors import InputError
from alys.core.io import atomic_write

__all__ = ["check_writable", "save", "load", "ARRAYS"]

#: Engine arrays stored as they are.
ARRAYS = ("sig", "nmask", "sc_eff", "sc_next", "rec_thr", "acc")
_COUNTERS = ("k", "jumped", "nplastic", "gpl")


def check_writable(path):
    """Refuse, before any work, a checkpoint path that cannot be written.

    Parameters
    ----------
    path : path-like

    Raises
    ------
    InputError
        ``path`` is a directory, its folder does not exist, or a file cannot be
        created there.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise InputError(f"checkpoint {path}: is a directory, expected a file path")
    if not os.path.isdir(folder):
        raise InputError(f"checkpoint {path}: folder {folder} does not exist")
    try:                            # a real probe: permission bits do not bind root
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".alys-probe-")
        os.close(fd)
        os.remove(probe)
    except OSError as err:
        raise InputError(f"checkpoint {path}: cannot write in {folder} ({err.strerror})") from None


def save(path, eng, wall):
    """Write ``eng``'s state atomically to ``path`` (``wall``: wall time so far)."""
    buf = io.BytesIO()
    arrays = {name: getattr(eng, name) for name in ARRAYS + _COUNTERS}
    np.savez(buf, key=np.array(eng.key()), rng=np.array(json.dumps([r.bit_generator.state for r in eng.rngs])),
             rec=np.array(json.dumps([eng.rec_k, eng.rec_s, eng.rec_pf, eng.rec_g])), wall=np.array(wall),
             **arrays)
    atomic_write(path, buf.getvalue(), mode="wb")


def load(path, eng):
    """Restore ``eng``'s state from ``path``.

    Raises
    ------
    InputError
        The file is empty, truncated, not a checkpoint, or was written for other
        parameters or seeds (the message names the file).
    """
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["key"]) != eng.key():
                raise InputError(f"checkpoint {path} was written for other parameters or seeds")
            stored = {name: z[name] for name in ARRAYS + _COUNTERS if name in z.files or name != "gpl"}
            rngs = json.loads(str(z["rng"]))
            rec = json.loads(str(z["rec"]))
            if len(rec) == 3:          # written before stress control shared the engine
                rec.append([[] for _ in rec[0]])
            wall = float(z["wall"])
    except InputError:
        raise
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile) as err:
        raise InputError(f"checkpoint {path} is empty, truncated or not a lattice checkpoint "
                         f"({type(err).__name__}: {err}); delete it or pass resume=False") from None
    for name, value in stored.items():
        target = getattr(eng, name)
        if target.shape != value.shape:
            raise InputError(f"checkpoint {path} does not match this run (array {name!r})")
        target[...] = value
    for r, s in zip(eng.rngs, rngs):
        r.bit_generator.state = s
    eng.rec_k, eng.rec_s, eng.rec_pf, eng.rec_g = rec
    eng.wall_before = wall
