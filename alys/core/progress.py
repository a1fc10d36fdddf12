"""Progress of long runs: the one meaning of ``progress=``, and the stderr bar.

Every entry point of alys that runs for long takes ``progress=`` with one meaning
(:func:`reporter`):

``True``
    A bar on stderr (tqdm when installed, a plain text bar otherwise), silent until the
    run has lasted two seconds, so quick runs print nothing.
``False`` or ``None``
    Nothing.
a callable
    Called in the calling process as ``progress(done, total)`` (two ints) each time a
    unit of work ends (a verify row, a sweep task, a study run, a batch of lattice steps).

``progress``
    The bar itself.
``get_map``
    Kept here for earlier code; the pool convention lives in :mod:`alys.core.pool`.
"""
from __future__ import annotations

import inspect
import sys
import time
import warnings
from typing import Any, Callable, Optional

from .errors import InputError
from .pool import get_map

__all__ = ["progress", "reporter", "Reporter", "legacy_callback", "get_map"]


class _Bar:
    """Minimal stderr progress bar; silent until ``delay`` seconds have passed.

    Parameters
    ----------
    total : int
        Number of steps of the whole run.
    desc : str
        Label before the bar.
    delay : float
        Seconds before the first draw (``inf``: never draw).
    stream : file-like, optional
        Where to draw (default ``sys.stderr``, looked up when the bar is made).
    """

    def __init__(self, total, desc="", delay=2.0, stream=None):
        self.total, self.desc, self.delay = total, desc, delay
        self.stream = sys.stderr if stream is None else stream
        self.n, self.t0, self._last = 0, time.perf_counter(), 0.0
        self._drawn = False

    def update(self, k=1):
        """Advance by ``k`` steps; redraw at most five times a second."""
        self.n += k
        now = time.perf_counter()
        if now - self.t0 >= self.delay and (now - self._last > 0.2 or self.n >= self.total):
            self._last, self._drawn = now, True
            frac = min(self.n / self.total, 1.0) if self.total else 1.0
            eta = (now - self.t0) * (1 / frac - 1) if frac > 0 else float("inf")
            bar = "#" * int(30 * frac)
            self.stream.write(f"\r{self.desc} [{bar:<30}] {100 * frac:5.1f}%  eta {eta:6.1f}s")
            self.stream.flush()

    def close(self):
        """End the line if anything was drawn."""
        if self._drawn:
            self._drawn = False
            self.stream.write("\n")
            self.stream.flush()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def progress(total, desc="", enabled=True, delay=2.0, stream=None):
    """A progress bar over ``total`` steps, drawn on stderr once a run exceeds ``delay`` s.

    Parameters
    ----------
    total : int
        Number of steps.
    desc : str, optional
        Label shown before the bar.
    enabled : bool, optional
        ``False`` gives a bar that never draws (same interface).
    delay : float, optional
        Seconds of silence before the first draw (default 2).
    stream : file-like, optional
        Where to draw; default ``sys.stderr``. With a stream other than stderr the
        plain bar is used, so output lands exactly where asked.

    Returns
    -------
    bar
        A context manager with ``update(k=1)`` and ``close()``: ``tqdm.auto.tqdm``
        when tqdm is installed, else a plain text bar.

    Examples
    --------
    >>> with progress(3, "demo", enabled=False) as bar:
    ...     for _ in range(3):
    ...         bar.update()
    >>> bar.n
    3
    """
    if not enabled:
        return _Bar(total, desc, delay=float("inf"), stream=stream)
    if stream is None:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            pass
        else:
            return tqdm(total=total, desc=desc, delay=delay, file=sys.stderr, leave=False)
    return _Bar(total, desc, delay=delay, stream=stream)


_bar = progress


class Reporter:
    """What :func:`reporter` returns: ``update(k=1)``, ``close()``, a context manager.

    Attributes
    ----------
    n, total : int
        Units done and in all.
    """

    def __init__(self, total: int, callback: Optional[Callable[[int, int], Any]] = None, bar=None):
        self.n, self.total = 0, int(total)
        self._callback, self._bar = callback, bar

    def update(self, k: int = 1) -> None:
        """Count ``k`` more units done and report."""
        self.n += k
        if self._bar is not None:
            self._bar.update(k)
        if self._callback is not None:
            self._callback(self.n, self.total)

    def close(self) -> None:
        """End the bar's line, if one was drawn."""
        if self._bar is not None:
            self._bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def reporter(progress: Any, total: int, desc: str = "", delay: float = 2.0, stream=None,
             name: str = "progress") -> Reporter:
    """The :class:`Reporter` of a ``progress=`` argument (see the module docstring).

    Parameters
    ----------
    progress : bool, None or callable
        ``True``: a bar on stderr after ``delay`` s; ``False``/``None``: nothing; a
        callable: ``progress(done, total)`` after every unit.
    total : int
        Units of the whole run.
    desc : str
        Label of the bar.
    delay : float
        Seconds of silence before the bar's first draw.
    stream : file-like, optional
        Where the bar draws (default stderr).
    name : str
        The keyword named in the error message.

    Returns
    -------
    Reporter

    Raises
    ------
    InputError
        ``progress`` is none of these.

    Examples
    --------
    >>> seen = []
    >>> with reporter(lambda done, total: seen.append((done, total)), 2) as r:
    ...     r.update(); r.update()
    >>> seen
    [(1, 2), (2, 2)]
    """
    if progress is None or progress is False:
        return Reporter(total)
    if progress is True:
        return Reporter(total, bar=_bar(total, desc, delay=delay, stream=stream))
    if callable(progress):
        return Reporter(total, callback=progress)
    raise InputError(f"{name} must be True, False or a callable progress(done, total), got {progress!r}")


def legacy_callback(progress: Any, what: str, where: str) -> Optional[Callable]:
    """``progress`` if it is a callable of the earlier, one-argument kind, else None (warned).

    Earlier versions called ``progress`` with one object (``what``: a verify row, a sweep
    state dict). Such a callable still gets it for one version, with a
    ``DeprecationWarning``; one that takes ``(done, total)`` gets the new call.

    Parameters
    ----------
    progress : object
        The ``progress=`` argument.
    what : str
        What the old call passed, for the warning.
    where : str
        The function, for the warning.
    """
    if not callable(progress) or isinstance(progress, bool):
        return None
    try:
        sig = inspect.signature(progress)
    except (TypeError, ValueError):              # a builtin without a signature: the new call
        return None
    try:
        sig.bind(0, 0)
        return None
    except TypeError:
        pass
    try:
        sig.bind(0)
    except TypeError:
        return None
    warnings.warn(f"{where}: a progress callable taking one argument ({what}) is deprecated; progress is now "
                  f"called as progress(done, total)", DeprecationWarning, stacklevel=3)
    return progress
