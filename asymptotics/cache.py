"""Memory and disk cache of derived expansions, keyed by ``Model.key()`` and the order.

:func:`asymptotics.expand` stores the derivation of the model without rate laws; the
laws are applied to a copy after loading, so entries do not depend on ``psi1``, ``psi2``.

The disk cache lives in ``$ALYS_CACHE_DIR`` or ``$XDG_CACHE_HOME/alys`` (default
``~/.cache/alys``), under ``asymptotics/``. It only ever holds derived results, so it is
safe to delete at any time. Entries are pickles written atomically; an entry that
cannot be read (truncated, corrupt, from another schema) is ignored and rebuilt.
"""
from __future__ import annotations

import hashlib
import os
import pickle
from pathlib import Path

from alys.io import atomic_write

__all__ = ["cache_dir", "load", "store", "clear_memory", "SCHEMA"]

#: Bumped whenever the content of a cached expansion changes (2: without the rate laws,
#: coefficients in the rational-function normal form).
SCHEMA = 2

_memory = {}


def cache_dir():
    """The folder holding cached expansions (not created here)."""
    root = os.environ.get("ALYS_CACHE_DIR")
    if not root:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        root = os.path.join(base, "alys")
    return Path(root) / "asymptotics"


def _key(model_key, order):
    return f"schema={SCHEMA};order={order};{model_key}"


def _path(key):
    return cache_dir() / (hashlib.sha256(key.encode()).hexdigest()[:32] + ".pkl")


def load(model_key, order, disk=True):
    """The cached payload, or None when absent or unreadable."""
    key = _key(model_key, order)
    if key in _memory:
        return _memory[key]
    if not disk:
        return None
    path = _path(key)
    try:
        with open(path, "rb") as fh:
            stored_key, payload = pickle.load(fh)
    except Exception:               # absent, truncated, corrupt or foreign: rebuild it
        return None
    if stored_key != key:
        return None
    _memory[key] = payload
    return payload


def store(model_key, order, payload, disk=True):
    """Keep ``payload`` in memory and (best effort) on disk."""
    key = _key(model_key, order)
    _memory[key] = payload
    if disk:
        try:
            atomic_write(_path(key), pickle.dumps((key, payload), protocol=pickle.HIGHEST_PROTOCOL), mode="wb")
        except OSError:             # read-only or full disk: the memory cache still works
            pass
    return payload


def clear_memory():
    """Forget the in-memory entries (the disk cache is left alone)."""
    _memory.clear()
