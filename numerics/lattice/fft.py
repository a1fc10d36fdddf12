"""FFTW transforms for the lattice engine (optional: ``pip install 'alys[fftw]'``, pyFFTW).

The ``'fftw'`` backend replaces pocketfft's ``r2c``/``c2r`` pair (about 70 % of
a step at L = 128) by FFTW plans made with ``FFTW_MEASURE``, about twice as
fast here. FFTW's algorithms round differently from pocketfft's, so the
``'fftw'`` backend is *not* bitwise equal to the numpy path:

* one step agrees with the numpy path to round-off (relative ``~1e-15``);
* trajectories then separate as chaotic dynamics do (after a few hundred
  yield events at L = 32), and the steady statistics agree within their error
  bars (tested: seed-averaged ``sigma_M`` against the numpy path; measured in
  ``benchmarks/results/lattice.md``);
* a run is bitwise reproducible inside one process (the plan is found once and
  kept in FFTW's wisdom). Across processes the plan found by measuring may
  differ; :func:`export_wisdom` / :func:`import_wisdom` fix it, which makes
  runs bitwise reproducible across processes on one machine;
* a batch plans one ``(B, L, L)`` transform, so a batch member is equal to the
  same run alone only statistically (the numpy and numba backends: bitwise).

The plans work on the engine's own buffers (the plastic source, the spectrum
and the stress change are scratch arrays, so measuring may overwrite them).
"""
from __future__ import annotations

import functools
import importlib.util
import json

import numpy as np

from alys.core.errors import InputError
from alys.core.io import atomic_write

__all__ = ["available", "Pair", "export_wisdom", "import_wisdom", "FLAGS"]

#: Planner flags: measured plans (``FFTW_ESTIMATE`` is 1.5-2x slower here), one thread.
FLAGS = ("FFTW_MEASURE",)


@functools.lru_cache(maxsize=None)
def available():
    """Whether pyFFTW is installed (then ``backend='fftw'`` can be used)."""
    return importlib.util.find_spec("pyfftw") is not None


def _pyfftw(what):
    # imported on first use: pyFFTW (and the dask it pulls in) costs 0.2 s at import
    if not available():
        raise InputError(f"{what} needs pyFFTW: pip install 'alys[fftw]'")
    import pyfftw
    return pyfftw


class Pair:
    """A forward ``r2c`` and an inverse unnormalised ``c2r`` plan over fixed buffers.

    Parameters
    ----------
    real : ndarray, shape (B, L, L)
        Input of the forward transform (float64 or float32, C-contiguous).
    spectrum : ndarray, shape (B, L, L//2 + 1)
        Output of the forward and input of the inverse transform (destroyed by it).
    out : ndarray, shape (B, L, L)
        Output of the inverse transform: ``sum_q spectrum(q) e^{iqr}`` (no 1/N).
    """

    def __init__(self, real, spectrum, out):
        pyfftw = _pyfftw("backend='fftw'")
        self.forward = pyfftw.FFTW(real, spectrum, axes=(1, 2), direction="FFTW_FORWARD", flags=FLAGS,
                                   threads=1)
        self.inverse = pyfftw.FFTW(spectrum, out, axes=(1, 2), direction="FFTW_BACKWARD",
                                   flags=FLAGS + ("FFTW_DESTROY_INPUT",), threads=1)


def export_wisdom(path):
    """Write FFTW's accumulated wisdom (its plans, plain text) to ``path`` as JSON.

    Parameters
    ----------
    path : path-like
    """
    pyfftw = _pyfftw("export_wisdom")
    atomic_write(path, json.dumps([w.decode("ascii") for w in pyfftw.export_wisdom()]))


def import_wisdom(path):
    """Load wisdom written by :func:`export_wisdom` so that later plans are the same ones.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    tuple of bool
        Whether each of FFTW's double, single and long-double wisdom was accepted.

    Raises
    ------
    InputError
        The file is not a wisdom file written by :func:`export_wisdom`.
    """
    pyfftw = _pyfftw("import_wisdom")
    try:
        with open(path, encoding="ascii") as fh:
            items = json.load(fh)
        if not (isinstance(items, list) and len(items) == 3 and all(isinstance(w, str) for w in items)):
            raise ValueError("expected a JSON list of three strings")
        wisdom = tuple(w.encode("ascii") for w in items)
    except (OSError, UnicodeError, ValueError) as err:
        raise InputError(f"wisdom file {path}: not written by export_wisdom ({err})") from None
    return tuple(bool(x) for x in pyfftw.import_wisdom(wisdom))


def aligned_empty(shape, dtype, align=64):
    """``numpy.empty`` whose data start on an ``align``-byte boundary (FFTW's SIMD codelets need it)."""
    dtype = np.dtype(dtype)
    n = int(np.prod(shape)) * dtype.itemsize
    raw = np.empty(n + align, np.uint8)
    off = (-raw.ctypes.data) % align
    return raw[off:off + n].view(dtype).reshape(shape)
