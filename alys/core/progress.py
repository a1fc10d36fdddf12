"""Progress bars and injected parallelism for long runs.

``progress``
    A bar on stderr: tqdm when it is installed, a plain text bar otherwise. Both are
    silent until a run has lasted ``delay`` seconds, so quick runs print nothing.
``get_map``
    A ``map``-like callable from whatever the caller passes as ``pool=`` (emcee's
    convention): nothing, a callable, or an executor/pool with a ``.map`` method.
"""
from __future__ import annotations

import sys
import time

__all__ = ["progress", "get_map"]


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


def get_map(pool=None):
    """A ``map``-like callable from ``pool``.

    Parameters
    ----------
    pool : None, callable or object with a ``.map`` method
        ``None`` gives the builtin ``map`` (serial, in this process). An object with
        a ``.map`` method gives that method: ``concurrent.futures.Executor``
        (``ThreadPoolExecutor``, ``ProcessPoolExecutor``), ``multiprocessing.Pool``,
        dask's or mpi4py's executors. Any other callable with ``map``'s signature
        ``f(function, iterable)`` is used as it is.

    Returns
    -------
    callable
        ``f(function, iterable)`` returning an iterable of results in input order.

    Raises
    ------
    TypeError
        ``pool`` is none of the above.

    Examples
    --------
    >>> from concurrent.futures import ThreadPoolExecutor
    >>> list(get_map()(abs, [-1, 2]))
    [1, 2]
    >>> with ThreadPoolExecutor(2) as ex:
    ...     list(get_map(ex)(abs, [-3, 4]))
    [3, 4]
    """
    if pool is None:
        return map
    method = getattr(pool, "map", None)
    if callable(method):
        return method
    if callable(pool):
        return pool
    raise TypeError(f"pool must be a map-like callable or have a .map method, got {pool!r}")
