"""Progress bars for long runs: tqdm when installed, a plain stderr bar otherwise."""
from __future__ import annotations

import sys
import time

__all__ = ["progress", "get_map"]


class _Bar:
    """Minimal stderr progress bar; silent until ``delay`` seconds have passed."""

    def __init__(self, total, desc="", delay=2.0, stream=None):
        self.total, self.desc, self.delay = total, desc, delay
        self.stream = sys.stderr if stream is None else stream
        self.n, self.t0, self._last = 0, time.perf_counter(), 0.0

    def update(self, k=1):
        self.n += k
        now = time.perf_counter()
        if now - self.t0 >= self.delay and (now - self._last > 0.2 or self.n >= self.total):
            self._last = now
            frac = self.n / self.total if self.total else 1.0
            eta = (now - self.t0) * (1 / frac - 1) if frac > 0 else float("inf")
            bar = "#" * int(30 * frac)
            self.stream.write(f"\r{self.desc} [{bar:<30}] {100 * frac:5.1f}%  eta {eta:6.1f}s")
            self.stream.flush()

    def close(self):
        if time.perf_counter() - self.t0 >= self.delay:
            self.stream.write("\n")
            self.stream.flush()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def progress(total, desc="", enabled=True, delay=2.0):
    """A progress bar over ``total`` steps, drawn on stderr once a run exceeds ``delay`` s.

    Use as a context manager and call ``update(k)``. tqdm is used when installed.
    """
    if not enabled:
        return _Bar(total, desc, delay=float("inf"))
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return _Bar(total, desc, delay=delay)
    return tqdm(total=total, desc=desc, delay=delay, file=sys.stderr, leave=False)


def get_map(pool=None):
    """A ``map``-like callable from ``pool``.

    ``pool`` may be None (builtin ``map``), any callable with ``map``'s signature,
    or an object with a ``.map`` method (``concurrent.futures.Executor``,
    ``multiprocessing.Pool``, dask's or mpi4py's executors).
    """
    if pool is None:
        return map
    if hasattr(pool, "map"):
        return pool.map
    if callable(pool):
        return pool
    raise TypeError(f"pool must be a map-like callable or have a .map method, got {pool!r}")
