"""The Eshelby propagator of the lattice model, in Fourier and real space.

``Ghat(q) = -4 qx^2 qy^2 / (qx^2 + qy^2)^2`` is the stress change at wavevector
``q`` per unit of released ``sigma dt / tau_f`` (the kernel of the paper's
eq. (9)). The ``q = 0`` mode fixes the loading protocol:

* strain control needs ``Ghat(0) = -1``: the real-space propagator then sums to
  ``sum_r G(r) = -1``, so that a site's plastic strain lowers the mean stress by
  exactly its share and ``<sigma> = G0 (gamma - <gamma^pl>)``;
* stress control has ``Ghat(0) = 0``: the mean stress is conserved.

For the continuum form the self term tends to ``G(0) -> 1 - pi/2`` as
``L -> inf`` (the average of ``-sin^2(2 theta)`` over the Brillouin zone).
"""
from __future__ import annotations

import numpy as np
import scipy.fft as sfft

from alys.core.errors import InputError
from ._checks import check_L

__all__ = ["propagator", "real_space_propagator", "stability_bound", "wavevectors", "CONTROLS", "WAVEVECTORS"]

CONTROLS = ("strain", "stress")
WAVEVECTORS = ("continuum", "discrete")


def wavevectors(L, wavevector="continuum"):
    """Wavevector components on the full and the real-FFT axes.

    Parameters
    ----------
    L : int
        Linear lattice size.
    wavevector : {'continuum', 'discrete'}
        ``q = 2 pi k / L`` or the discrete-Laplacian form ``q = 2 sin(pi k / L)``,
        with ``k`` the integers in FFT order (|k| <= L/2).

    Returns
    -------
    qx : ndarray, shape (L,)
    qy : ndarray, shape (L//2 + 1,)
    """
    k = np.fft.fftfreq(L, d=1.0 / L)           # integers in FFT order
    kr = np.fft.rfftfreq(L, d=1.0 / L)
    if wavevector == "continuum":
        return 2 * np.pi * k / L, 2 * np.pi * kr / L
    if wavevector == "discrete":
        return 2 * np.sin(np.pi * k / L), 2 * np.sin(np.pi * kr / L)
    raise InputError(f"wavevector must be 'continuum' or 'discrete', got {wavevector!r}")


def propagator(L, wavevector="continuum", control="strain", dtype=np.float64):
    """Eshelby propagator on the real-FFT grid.

    Parameters
    ----------
    L : int
        Linear lattice size (>= 4).
    wavevector : {'continuum', 'discrete'}
        See :func:`wavevectors`.
    control : {'strain', 'stress'}
        Fixes the q = 0 mode: ``Ghat(0) = -1`` (strain) or ``0`` (stress).
    dtype : numpy dtype
        Real dtype of the returned array.

    Returns
    -------
    ndarray, shape (L, L//2 + 1)
        ``Ghat[kx, ky] = -4 qx^2 qy^2 / (qx^2 + qy^2)^2`` with axis 0 the first
        lattice index (full FFT ordering) and axis 1 the second (rfft ordering).
    """
    L = check_L(L)
    if control not in CONTROLS:
        raise InputError(f"control must be 'strain' or 'stress', got {control!r}")
    qx, qy = wavevectors(L, wavevector)
    qx2, qy2 = (qx ** 2)[:, None], (qy ** 2)[None, :]
    q2 = qx2 + qy2
    with np.errstate(invalid="ignore", divide="ignore"):
        G = -4.0 * qx2 * qy2 / q2 ** 2
    G[0, 0] = -1.0 if control == "strain" else 0.0
    return G.astype(dtype)


def real_space_propagator(L, wavevector="continuum", control="strain"):
    """Real-space propagator ``G(r)``.

    Parameters
    ----------
    L : int
    wavevector : {'continuum', 'discrete'}
    control : {'strain', 'stress'}

    Returns
    -------
    ndarray, shape (L, L)
        ``G[0, 0]`` is the self term; ``G.sum() == Ghat(0)`` (-1 or 0).
    """
    return sfft.irfft2(propagator(L, wavevector, control), s=(L, L))


def stability_bound(tau_f=1.0, Ghat_max=1.0):
    """Largest stable explicit-Euler step, ``dt < 2 tau_f / max|Ghat|`` (= 2 tau_f here).

    The redistribution operator ``P G P`` (``P`` the projector on plastic sites)
    has its spectrum in ``[-max|Ghat|, 0]``.
    """
    return 2.0 * tau_f / Ghat_max
