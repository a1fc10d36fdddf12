"""Compiled per-step kernels of the lattice model (optional: ``pip install 'alys[fast]'``).

The numpy backend spends a step in the FFT pair plus about ten element-wise
passes and their call overhead. These numba kernels fuse the passes into
one loop before the FFT (transitions, then the plastic source ``n sigma dt``),
one on the spectrum (propagator and drive) and one after it (stress and
local-strain updates); in a lock-step stretch the loop after the FFT and the
one before the next FFT are one loop (:func:`advance_transitions`). They perform exactly the floating-point operations of
the numpy path, in the same order, without fast-math, so both backends give
bitwise-identical runs (tested). Without numba the same functions run as plain
Python: far too slow for production, but it lets the tests check their logic.

The arrays are rows of one stacked state array, so a call type-checks a
handful of arguments instead of a dozen.
"""
from __future__ import annotations

import numpy as np

try:
    import numba
except ImportError:  # the numpy engine is used instead
    numba = None

__all__ = ["available", "loaded", "transitions", "spectral", "advance", "advance_transitions", "ROWS",
           "SIG", "NMASK", "SC_EFF", "SC_NEXT", "REC_THR", "ACC", "TMP"]

#: Rows of the stacked state, shape (ROWS, B*N): stress, ``n dt/tau_f``, threshold
#: (+inf on plastic sites), next threshold, recovery bound (+inf on elastic sites),
#: accumulated local strain (stress units) and the plastic source ``n sigma dt/tau_f``.
SIG, NMASK, SC_EFF, SC_NEXT, REC_THR, ACC, TMP = range(7)
ROWS = 7


def available():
    """Whether numba is importable (then ``backend='auto'`` compiles these kernels)."""
    return numba is not None


def loaded():
    """Whether this process has already compiled or loaded the kernels (their one-off cost is paid)."""
    return numba is not None and bool(advance_transitions.signatures) and bool(transitions.signatures)


def _transitions(S, active, rec, scale, N, yields, ycount, nplastic, src):
    """Yield/recovery from the state before the step, then the source ``TMP = SIG * NMASK``.

    The source is also written to ``src`` (flat), the forward FFT's input in single
    precision for the ``'fftw32'`` backend (None: the FFT reads ``TMP`` itself).
    Writes the flat indices of the yielding sites (increasing) into ``yields`` and
    their number per member into ``ycount``; returns the total. The caller draws
    the new thresholds (``SC_NEXT``) so that the random stream is numpy's.
    """
    inf = np.inf
    k = 0
    for b in range(ycount.size):
        # per-member views indexed from 0: LLVM then drops the negative-index checks
        lo = b * N
        sig, nmask, sc_eff = S[SIG, lo:lo + N], S[NMASK, lo:lo + N], S[SC_EFF, lo:lo + N]
        sc_next, rec_thr, acc, tmp = S[SC_NEXT, lo:lo + N], S[REC_THR, lo:lo + N], S[ACC, lo:lo + N], S[TMP, lo:lo + N]
        ycount[b] = 0
        if active[b]:
            for j in range(N):
                if acc[j] >= rec_thr[j]:              # plastic site recovers (bound is +inf on elastic)
                    nmask[j] = 0.0
                    rec_thr[j] = inf
                    sc_eff[j] = sc_next[j]
                    nplastic[b] -= 1
                elif abs(sig[j]) >= sc_eff[j]:        # elastic site yields (threshold is +inf on plastic)
                    nmask[j] = scale
                    sc_eff[j] = inf
                    rec_thr[j] = rec[b]
                    acc[j] = 0.0
                    yields[k] = lo + j
                    k += 1
                    ycount[b] += 1
                    nplastic[b] += 1
                tmp[j] = sig[j] * nmask[j]
                if src is not None:
                    src[lo + j] = tmp[j]
        else:
            for j in range(N):
                tmp[j] = sig[j] * nmask[j]
                if src is not None:
                    src[lo + j] = tmp[j]
    return k


def _spectral(Pv, K2, load):
    """``P *= Ghat/N`` on the real view of the spectrum, then the drive on q = 0.

    The drive is added as the numpy engine adds a real number to a complex one:
    ``+ load`` on the real part and ``+ 0.0`` on the imaginary part (which turns a
    ``-0.0`` into ``0.0``).
    """
    B, n0, n1 = Pv.shape
    for b in range(B):
        for i in range(n0):
            for j in range(n1):
                Pv[b, i, j] *= K2[i, j]
        Pv[b, 0, 0] += load[b]
        Pv[b, 0, 1] += 0.0


def _advance(S, ds, b, N):
    """Member ``b``: ``SIG += ds`` and ``ACC += |ds + TMP|``."""
    lo = b * N
    sig, acc, tmp, d = S[SIG, lo:lo + N], S[ACC, lo:lo + N], S[TMP, lo:lo + N], ds[lo:lo + N]
    for j in range(N):
        sig[j] += d[j]
        acc[j] += abs(d[j] + tmp[j])


def _advance_transitions(S, ds, rec, consts, N, yields, ycount, nplastic, src, flags):
    """:func:`_advance` of every member, then :func:`_transitions` of the next step.

    Each site's update reads only that site, so doing both per site gives
    exactly the two loops' results (every member active: the lock-step case).
    It reads four rows, not seven: a site is plastic exactly when its ``SC_EFF``
    is ``+inf``, so ``NMASK`` is ``consts[0]`` (``dt/tau_f``) there and
    ``consts[1]`` (0) elsewhere, the recovery bound ``rec[b]`` there and ``+inf``
    elsewhere (what ``NMASK`` and ``REC_THR`` hold), and the source ``TMP`` is
    recomputed as ``SIG * NMASK`` (the same product of the same numbers, hence
    bitwise). Per member, a branch-free pass (:func:`_advance_sites`, which the
    compiler vectorises) updates every site and flags those that cross a bound
    (``flags``, uint8, length ``N``, a multiple of 8); a second pass
    (:func:`_settle`) applies the few transitions, in increasing site order.
    ``rec`` and ``consts`` have the state's dtype, as the rows they stand for.
    ``ds`` and ``src`` (the forward FFT's input, or None when that is ``TMP``
    itself) may be single precision (the ``'fftw32'`` backend).
    """
    k = 0
    scl, zro = consts[0], consts[1]
    for b in range(ycount.size):
        lo = b * N
        sig, nmask, sc_eff = S[SIG, lo:lo + N], S[NMASK, lo:lo + N], S[SC_EFF, lo:lo + N]
        sc_next, rec_thr, acc, tmp = S[SC_NEXT, lo:lo + N], S[REC_THR, lo:lo + N], S[ACC, lo:lo + N], S[TMP, lo:lo + N]
        sv = None if src is None else src[lo:lo + N]
        rb = rec[b]
        ycount[b] = 0
        if _advance_sites(sig, sc_eff, acc, ds[lo:lo + N], tmp, sv, flags, scl, zro, rb):
            count, change = _settle(sig, nmask, sc_eff, sc_next, rec_thr, acc, tmp, sv, flags, scl, zro, rb, lo,
                                    yields, k)
            k += count
            ycount[b] = count
            nplastic[b] += change
    return k


def _advance_sites(sig, sc_eff, acc, d, tmp, src, flags, scl, zro, rb):
    """The update of every site with the transition rule's bounds as data; returns the
    number of sites flagged. (Separate arrays, no stores behind a branch: vectorisable.)"""
    inf = np.inf
    hits = 0
    for j in range(sig.size):
        se = sc_eff[j]
        plastic = se == inf
        nm = scl if plastic else zro
        s0 = sig[j]
        dj = d[j]
        s = s0 + dj
        sig[j] = s
        a = acc[j] + abs(dj + s0 * nm)
        acc[j] = a
        bound = rb if plastic else inf
        hit = (a >= bound) | (abs(s) >= se)
        flags[j] = hit
        hits += hit
        t = s * nm
        tmp[j] = t
        if src is not None:
            src[j] = t
    return hits


def _settle(sig, nmask, sc_eff, sc_next, rec_thr, acc, tmp, src, flags, scl, zro, rb, lo, yields, k):
    """The transitions of the flagged sites (eq. (10)); returns (yields, change of the plastic count)."""
    inf = np.inf
    words = flags.view(np.uint64)        # eight sites per test: most words are zero
    count = change = 0
    for w in range(words.size):
        if words[w] == 0:
            continue
        for j in range(8 * w, 8 * w + 8):
            if not flags[j]:
                continue
            se = sc_eff[j]
            plastic = se == inf
            s = sig[j]
            if acc[j] >= (rb if plastic else inf):    # plastic site recovers
                nmask[j] = zro
                rec_thr[j] = inf
                sc_eff[j] = sc_next[j]
                change -= 1
                t = s * zro
            elif abs(s) >= se:                        # elastic site yields
                nmask[j] = scl
                sc_eff[j] = inf
                rec_thr[j] = rb
                acc[j] = 0.0
                yields[k + count] = lo + j
                count += 1
                change += 1
                t = s * scl
            else:
                continue
            tmp[j] = t
            if src is not None:
                src[j] = t
    return count, change


if numba is not None:
    _jit = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy")
    transitions, spectral, advance = _jit(_transitions), _jit(_spectral), _jit(_advance)
    _advance_sites, _settle = _jit(_advance_sites), _jit(_settle)
    advance_transitions = _jit(_advance_transitions)
else:
    transitions, spectral, advance = _transitions, _spectral, _advance
    advance_transitions = _advance_transitions
