"""Reading and writing files: validated reads, JSON-ready conversion and atomic writes.

Imports no numpy: ``alys --help`` and the CLI's error paths should not pay for it.
numpy objects are recognised when numpy is already loaded (they cannot exist otherwise).
"""
from __future__ import annotations

import json
import math
import os
import stat
import sys
import tempfile

from .errors import InputError

__all__ = ["atomic_write", "to_jsonable", "read_bytes"]


def read_bytes(path, max_bytes, what="file"):
    """The bytes of a regular file of at most ``max_bytes``, refusing anything else first.

    The file is opened without blocking and checked on its descriptor (no race between a
    check and the open): a device (``/dev/zero``, ``/dev/urandom``), a FIFO, a socket or
    a folder is refused before a byte is read, so that a read can neither hang nor fill
    the memory.

    Parameters
    ----------
    path : str or path-like
    max_bytes : int
        Largest size accepted.
    what : str
        What the file is, for the messages (``"scene"``, ``"checkpoint"``, ...).

    Raises
    ------
    InputError
        ``FILE: problem``: missing, unreadable, not a regular file, or over ``max_bytes``.
    """
    where = os.fspath(path)
    try:
        fd = os.open(where, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise InputError(f"{where}: no such file") from None
    except OSError as err:
        raise InputError(f"{where}: cannot read this {what} ({err.strerror or err})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            if stat.S_ISDIR(st.st_mode):
                raise InputError(f"{where}: is a directory, not a {what}")
            raise InputError(f"{where}: not a regular file (a device, FIFO or socket); a {what} must be one")
        if st.st_size > max_bytes:
            raise InputError(f"{where}: file is {st.st_size} bytes, over the cap of {max_bytes} bytes for a {what}")
        chunks, size = [], 0
        while size <= max_bytes:
            chunk = os.read(fd, min(1 << 20, max_bytes + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > max_bytes:                       # it grew after the check
            raise InputError(f"{where}: file is over the cap of {max_bytes} bytes for a {what} (it grew)")
        return b"".join(chunks)
    except OSError as err:
        raise InputError(f"{where}: cannot read this {what} ({err.strerror or err})") from None
    finally:
        os.close(fd)


def _is_numpy(value):
    np = sys.modules.get("numpy")
    return np is not None and isinstance(value, (np.ndarray, np.generic))


def to_jsonable(value):
    """Convert numpy/mpmath/SymPy scalars and arrays into JSON-ready Python objects.

    Parameters
    ----------
    value : object
        A dict (callables are dropped, keys become strings), list, tuple, numpy array
        or scalar, mpmath or SymPy number, or plain Python value.

    Returns
    -------
    object
        Nested dicts, lists, ``bool``, ``int``, ``float``, ``str`` and ``None``.
        Non-finite numbers become the strings ``'nan'``, ``'inf'``, ``'-inf'``;
        anything that is not a number becomes its ``str``.

    Examples
    --------
    >>> to_jsonable({"x": (1, 2.5, float("nan")), "f": len})
    {'x': [1, 2.5, 'nan']}
    """
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items() if not callable(v)}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if _is_numpy(value):  # arrays to lists, numpy scalars to Python scalars
        return to_jsonable(value.tolist())
    if isinstance(value, (bool, int, str)) or value is None:
        return value
    try:
        out = float(value)
    except (TypeError, ValueError):
        return str(value)
    return out if math.isfinite(out) else str(out)


def _file_mode(path):
    """The mode a plain ``open(path, "w")`` would give: the old file's, else 0o666 less the umask."""
    try:
        return os.stat(path).st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def atomic_write(path, data, mode="w"):
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename).

    Parameters
    ----------
    path : str or os.PathLike
        Destination; its folder is created when missing.
    data : str, bytes, dict or list
        Text (or bytes with ``mode="wb"``); a dict or list is written as JSON
        through :func:`to_jsonable`.
    mode : {"w", "wb"}
        Text or binary.

    Returns
    -------
    str
        ``path``. A reader never sees a half-written file: on any failure the
        temporary file is removed and ``path`` is left as it was.

    Raises
    ------
    InputError
        ``path`` exists and is not a regular file (a device such as ``/dev/null``, a
        FIFO, a folder, or a link to one): renaming over it would destroy it.
    """
    path = os.fspath(path)
    if os.path.lexists(path) and not (os.path.isfile(path) and not os.path.islink(path)):
        raise InputError(f"{path} is not a regular file: refusing to replace it (write to a file path)")
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=os.path.basename(path))
    try:
        with os.fdopen(fd, mode) as fh:
            if isinstance(data, (dict, list)) and "b" not in mode:
                json.dump(to_jsonable(data), fh, indent=1)
            else:
                fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _file_mode(path))
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path
