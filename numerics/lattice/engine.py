"""Embedded 2-D scalar elasto-plastic lattice model with the Eshelby propagator.

This is the spatial model of the paper's section 5 (after Picard et al. 2005,
Nicolas, Martens & Barrat 2014, Liu et al. 2016). On an ``L x L`` periodic
lattice, site ``i`` carries a scalar stress ``sigma_i``, a state ``n_i`` in
{0, 1} (elastic / plastic) and a yield threshold ``sigma_c^i``.

Model and conventions
---------------------
**Dynamics** (strain control)::

    d sigma_i/dt = G0 gammadot + G0 sum_j G_ij d gamma^pl_j/dt,
    d gamma^pl_j/dt = n_j sigma_j / (G0 tau_f),          tau_f = 1 by default.

G0 cancels from the stress-redistribution term, which is
``sum_j G_ij n_j sigma_j / tau_f``; it survives in the loading term, in the local
strain used by the recovery criterion and in the threshold draw (see
``g0_in`` below).

**Propagator.** ``Ghat(q) = -4 qx^2 qy^2 / (qx^2 + qy^2)^2`` applied with real
FFTs. Default wavevectors ``q = 2 pi k / L`` (``wavevector='continuum'``, ``k``
in the FFT ordering, |k| <= L/2); ``wavevector='discrete'`` uses the
discrete-Laplacian form ``q = 2 sin(pi k / L)``. The q = 0 mode is
``Ghat(0) = -1`` under strain control, so that the real-space propagator sums
to ``sum_r G(r) = -1`` and ``<sigma> = G0 (gamma - <gamma^pl>)`` exactly; it is
``Ghat(0) = 0`` under stress control (``control='stress'``), where the mean
stress is conserved and there is no loading term. For the continuum form the
self term tends to ``G_ii -> 1 - pi/2`` as ``L -> inf`` (average of
``-sin^2(2 theta)`` over the square Brillouin zone).

**Yield and recovery.** A site yields (0 -> 1) when ``|sigma_i| >= sigma_c^i``.
It recovers (1 -> 0) when its local strain since yielding,
``int |d sigma_i/dt / G0 + d gamma^pl_i/dt| dt``, reaches ``gamma_c``. Both
transitions are decided from the state *before* the step: step ``k -> k+1``
first updates ``n`` from ``(sigma^k, acc^k)`` and then advances the stress with
the updated ``n``. A site that yields at step ``k`` therefore already relaxes
during that step, and the accumulated strain is reset to 0 when it yields.

**Thresholds.** Every yield draws the site's next threshold from exponentially
distributed energy barriers with a lower cut-off,
``E_c = E_min + Exp(mean E_mean)``, ``sigma_c = sqrt(4 G_thr E_c)``; the initial
thresholds are drawn the same way. Defaults ``E_mean = 1e-3``, ``E_min = 1e-4``,
``G_thr = 1``. Only the ratio of ``gamma_c`` to the local yield strain
``sigma_c / G0`` matters: the model with ``(E s^2, gamma_c, gammadot)`` is
exactly ``s`` times the model with ``(E, gamma_c / s, gammadot / s)``.

**Integration.** Explicit Euler with a fixed ``dt`` (default 0.01 tau_f). The
redistribution operator ``P G P`` (``P`` the projector on plastic sites) has its
spectrum in ``[-max|Ghat|, 0] = [-1, 0]``, so the step is stable only for
``dt < 2 tau_f / max|Ghat|``; larger ``dt`` is refused. When every site of a
member is elastic, the run jumps straight to the step at which the next site
yields: the loading is linear, so the jump is exact (up to rounding).

**Rate-dependent parameters** (paper's Fig. 4): ``G0 = g0 gammadot^psi1`` and
``gamma_c = gamma_c0 gammadot^(-psi2)``. Where ``G0(gammadot)`` enters is a
modelling choice, exposed as ``g0_in``, a subset of
``{'loading', 'recovery', 'threshold'}``:

- ``'loading'``: the drive ``G0 gammadot``;
- ``'recovery'``: the local strain ``|dsigma + n sigma dt / tau_f| / G0`` of the
  recovery criterion (this is where the plastic rate ``n sigma / (G0 tau_f)``
  enters);
- ``'threshold'``: the threshold modulus, ``G_thr -> G_thr gammadot^psi1``
  (the paper writes ``E_c = sigma_c^2 / 4 G0``).

Places not listed use the rate-independent ``g0`` (``G_thr`` for thresholds).
``g0_in='full'`` (default, the paper's equations read literally) is all three,
``g0_in='loading'`` is the loading only (the mean-field reading in which
``Sigma = G0 gammadot tau`` with thresholds and event durations independent of
``G0``). With ``psi1 = 0`` all readings coincide. Each reading maps exactly onto
the constant-``G0`` model (tested bitwise):

- ``'loading'``: ``sigma(gammadot) = sigma_1(gamma_c, G0 gammadot)``;
- ``'loading+recovery'``: ``sigma(gammadot) = sigma_1(gamma_c G0, G0 gammadot)``
  (events release less stress as ``G0`` falls, the apparent yield stress rises);
- ``'full'``: ``sigma(gammadot) = sqrt(G0) sigma_1(gamma_c sqrt(G0), sqrt(G0) gammadot)``
  (thresholds scale like ``sqrt(G0)``, the yield stress falls as ``gammadot -> 0``),

where ``sigma_1`` is the model with ``G0 = g0 = 1``. Only ``'loading'`` turns a
1/2 HB exponent into ``(1 + psi1)/2``; see benchmarks/results/lattice_summary.md.

**Reproducibility.** A run is bitwise reproducible from ``(parameters, seed)``:
the seed is turned into a ``numpy.random.SeedSequence`` and a PCG64 generator.
Batched members each own one generator (spawned from a common seed, or given
explicitly), and a member of a batch is bitwise equal to the same run done
alone.

References
----------
.. [1] G. Picard, A. Ajdari, F. Lequeux, L. Bocquet, Phys. Rev. E 71, 010501 (2005).
.. [2] A. Nicolas, K. Martens, J.-L. Barrat, EPL 107, 44003 (2014).
.. [3] C. Liu, E. E. Ferrero, F. Puosi, J.-L. Barrat, K. Martens,
       Phys. Rev. Lett. 116, 065501 (2016).
.. [4] H. Flyvbjerg, H. G. Petersen, J. Chem. Phys. 91, 461 (1989).
.. [5] M. Jonsson, Phys. Rev. E 98, 043304 (2018) (automatic choice of the blocking level).

Performance notes
-----------------
One step is a forward real FFT of ``p = n sigma dt / tau_f``, a multiplication by
the precomputed ``Ghat / N`` (done on the real view of the complex buffer), the
drive added to the q = 0 mode, an unnormalised inverse real FFT, and four
in-place passes; the yield test is a single comparison because plastic sites
carry an infinite threshold (and elastic sites an infinite recovery bound).
The FFTs are pocketfft's ``r2c``/``c2r`` with ``out=`` buffers and one thread
(two threads are slower at these sizes). With numba installed (``backend='auto'``
or ``'numba'``) the passes around the FFTs are fused into three compiled loops
(:mod:`numerics.lattice_numba`) doing the same floating-point operations, so the
runs are bitwise those of the numpy path. Memory is O(B L^2).
"""
from __future__ import annotations

import io
import json
import math
import os
import time

import numpy as np
import scipy.fft as sfft

from alys._version import __version__
from numerics.lattice import kernels as _nb
from alys.progress import progress as _progress
from alys.result import Result
from numerics.stats import blocking_error
from alys.io import atomic_write

try:  # direct pocketfft entry points: same transforms as scipy.fft, but with out= buffers
    from scipy.fft._pocketfft.pypocketfft import c2r as _c2r, r2c as _r2c
except ImportError:  # fall back to the public API (tested by forcing this branch)
    _r2c = _c2r = None

__all__ = ["LatticeModel", "LatticeRun", "LatticeState", "run_members", "propagator", "real_space_propagator",
           "stability_bound", "PRESETS"]

_PLACES = ("loading", "recovery", "threshold")
_READINGS = {"full": _PLACES, "loading": ("loading",), "loading+recovery": ("loading", "recovery"),
             "none": ()}

#: Named parameter sets. ``'default'`` is the issue's regime (events release a
#: sizeable fraction of the local stress). ``'flat'`` is E_mean = 1, in which an
#: event releases ~1 % of the local stress and the flow curve is flat: kept for
#: comparison, it is *not* the paper's regime. The published parameter values of
#: Nicolas-Martens-Barrat (2014) / Liu et al. (2016) could not be verified from
#: the sources available here, so no preset claims to be theirs.
PRESETS = {
    "default": dict(E_mean=1e-3, E_min=1e-4, G_thr=1.0),
    "flat": dict(E_mean=1.0, E_min=0.1, G_thr=1.0),
}


# ----------------------------------------------------------------------------- propagator

def _wavevectors(L, wavevector):
    k = np.fft.fftfreq(L, d=1.0 / L)           # integers in FFT order
    kr = np.fft.rfftfreq(L, d=1.0 / L)
    if wavevector == "continuum":
        return 2 * np.pi * k / L, 2 * np.pi * kr / L
    if wavevector == "discrete":
        return 2 * np.sin(np.pi * k / L), 2 * np.sin(np.pi * kr / L)
    raise ValueError(f"wavevector must be 'continuum' or 'discrete', got {wavevector!r}")


def propagator(L, wavevector="continuum", control="strain", dtype=np.float64):
    """Eshelby propagator on the real-FFT grid.

    Parameters
    ----------
    L : int
        Linear lattice size (>= 4).
    wavevector : {'continuum', 'discrete'}
        ``q = 2 pi k / L`` or the discrete-Laplacian form ``q = 2 sin(pi k / L)``.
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
    L = _check_L(L)
    if control not in ("strain", "stress"):
        raise ValueError(f"control must be 'strain' or 'stress', got {control!r}")
    qx, qy = _wavevectors(L, wavevector)
    qx2, qy2 = (qx ** 2)[:, None], (qy ** 2)[None, :]
    q2 = qx2 + qy2
    with np.errstate(invalid="ignore", divide="ignore"):
        G = -4.0 * qx2 * qy2 / q2 ** 2
    G[0, 0] = -1.0 if control == "strain" else 0.0
    return G.astype(dtype)


def real_space_propagator(L, wavevector="continuum", control="strain"):
    """Real-space propagator ``G(r)``, shape (L, L), with ``G[0, 0]`` the self term.

    ``G(r)`` is the stress change at distance ``r`` per unit of ``sigma dt / tau_f``
    released at the origin; ``G.sum() == Ghat(0)``.
    """
    return sfft.irfft2(propagator(L, wavevector, control), s=(L, L))


def stability_bound(tau_f=1.0, Ghat_max=1.0):
    """Largest stable explicit-Euler step, ``dt < 2 tau_f / max|Ghat|`` (= 2 tau_f)."""
    return 2.0 * tau_f / Ghat_max


# ----------------------------------------------------------------------------- checks

def _finite(name, value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _positive(name, value, allowed="> 0"):
    v = _finite(name, value)
    if not v > 0:
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return v


def _check_L(L):
    if isinstance(L, bool) or not isinstance(L, (int, np.integer)) or L < 4:
        raise ValueError(f"L must be an integer >= 4, got {L!r}")
    return int(L)


def _seed_sequence(seed):
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if seed is None:
        raise ValueError("seed is required (an int >= 0 or a numpy.random.SeedSequence) for reproducibility")
    if isinstance(seed, (bool, float)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an int >= 0 or a SeedSequence, got {seed!r}")
    return np.random.SeedSequence(int(seed))


def _seed_record(ss):
    return {"entropy": ss.entropy, "spawn_key": list(ss.spawn_key)}


# ----------------------------------------------------------------------------- state and results

class LatticeState(Result):
    """Configuration of one lattice member, enough to continue a run bitwise.

    Fields: ``sigma`` (L, L) stress; ``plastic`` (L, L) bool state ``n``;
    ``threshold`` (L, L) the threshold in force for elastic sites and the one
    already drawn for the next yield of plastic sites; ``strain_since_yield``
    (L, L) local strain accumulated since the last yield (meaningful on plastic
    sites); ``rng`` the PCG64 bit-generator state; ``strain`` and ``time``.
    """


class LatticeRun(Result):
    """Result of a lattice run (a dict with attribute access, like ``OptimizeResult``).

    Attributes
    ----------
    success : bool
    status : int
        0 finished, 1 stopped by ``max_wall_s`` (resume from the checkpoint).
    message : str
    strain, stress, plastic_fraction : ndarray, shape (m,)
        Time series on the strain grid (every ``sample`` of strain, state after
        the recorded step).
    sigma_M, sigma_M_err : float
        Steady mean of the stress over ``strain > discard`` and its
        Flyvbjerg-Petersen block-averaged standard error.
    plastic_fraction_mean : float
    blocking : dict
        Diagnostics of the error estimate.
    transient : dict
        The discarded part (``strain``, ``stress``).
    steps, steps_jumped : int
        Explicit steps advanced in total; how many of them were covered by exact
        elastic jumps.
    wall_s : float
    final_state : LatticeState
    params : dict
        Every model parameter, the effective ``G0``/``gamma_c`` at this rate.
    seed : dict
        SeedSequence ``entropy`` and ``spawn_key``.
    version, method : str
        Package version, ``'lattice'``.
    backend : str
        ``'numpy'`` or ``'numba'`` (same numbers; recorded for timings).
    error_estimate : float
        ``sigma_M_err``.
    """

    def provenance(self):
        """Parameters, seed, version and method, JSON-ready."""
        return {"params": self.params, "seed": self.seed, "version": self.version, "method": self.method}

    def summary(self):
        """Small JSON-ready dict of the headline numbers and provenance."""
        keys = ["success", "status", "message", "sigma_M", "sigma_M_err", "plastic_fraction_mean", "steps",
                "steps_jumped", "wall_s", "method", "backend", "version"]
        out = {k: self[k] for k in keys}
        out["plastic_fraction"] = self.plastic_fraction_mean
        out["seed"] = self.seed
        out["params"] = self.params
        return out


# ----------------------------------------------------------------------------- model

class LatticeModel:
    """The 2-D scalar elasto-plastic lattice model (see the module docstring).

    Parameters
    ----------
    L : int
        Linear size (>= 4), ``L x L`` periodic sites.
    gamma_c : float
        Local strain to recover, > 0. With ``psi2 != 0`` it is ``gamma_c0`` and
        ``gamma_c(gammadot) = gamma_c * gammadot**(-psi2)``.
    g0, psi1 : float
        ``G0(gammadot) = g0 * gammadot**psi1`` (g0 > 0, default 1, 0).
    psi2 : float
        Exponent of ``gamma_c(gammadot)`` (default 0).
    g0_in : str or tuple of str
        Where ``G0(gammadot)`` enters: a subset of ``('loading', 'recovery',
        'threshold')`` or one of ``'full'`` (all three, default), ``'loading'``,
        ``'loading+recovery'``, ``'none'``.
    E_mean, E_min, G_thr : float
        Threshold energies ``E_c = E_min + Exp(E_mean)``, ``sigma_c = sqrt(4 G_thr E_c)``
        (defaults 1e-3, 1e-4, 1). ``E_mean > 0, E_min >= 0, G_thr > 0``.
    tau_f : float
        Plastic relaxation time (> 0, default 1: the time unit).
    dt : float
        Euler step, ``0 < dt < 2 tau_f`` (default 0.01).
    wavevector : {'continuum', 'discrete'}
    control : {'strain', 'stress'}
        ``'stress'`` sets ``Ghat(0) = 0`` and removes the drive; then use
        :meth:`run_stress`.
    dtype : {numpy.float64, numpy.float32}
    preset : str, optional
        Name in :data:`PRESETS`; explicit keyword arguments override it.
    backend : {'auto', 'numpy', 'numba'}
        Per-step kernels: numpy ufuncs, or fused compiled loops (numba, the optional
        extra ``alys[fast]``). Both give bitwise-identical runs; ``'auto'`` (default)
        takes numba when it is installed.

    Raises
    ------
    ValueError
        Naming the parameter and its allowed range.
    ImportError
        ``backend='numba'`` without numba installed.
    """

    def __init__(self, L, gamma_c=0.01, *, g0=1.0, psi1=0.0, psi2=0.0, g0_in="full", E_mean=None, E_min=None,
                 G_thr=None, tau_f=1.0, dt=0.01, wavevector="continuum", control="strain", dtype=np.float64,
                 preset=None, backend="auto"):
        if backend not in ("auto", "numpy", "numba"):
            raise ValueError(f"backend must be 'auto', 'numpy' or 'numba', got {backend!r}")
        if backend == "numba" and not _nb.available():
            raise ImportError("backend='numba' needs numba: pip install 'alys[fast]'")
        self.backend = ("numba" if _nb.available() else "numpy") if backend == "auto" else backend
        base = dict(PRESETS["default"])
        if preset is not None:
            if preset not in PRESETS:
                raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {preset!r}")
            base.update(PRESETS[preset])
        self.preset = preset
        self.L = _check_L(L)
        self.gamma_c = _positive("gamma_c", gamma_c)
        self.g0 = _positive("g0", g0)
        self.psi1 = _finite("psi1", psi1)
        self.psi2 = _finite("psi2", psi2)
        self.E_mean = _positive("E_mean", base["E_mean"] if E_mean is None else E_mean)
        self.E_min = _finite("E_min", base["E_min"] if E_min is None else E_min)
        if self.E_min < 0:
            raise ValueError(f"E_min must be >= 0, got {E_min!r}")
        self.G_thr = _positive("G_thr", base["G_thr"] if G_thr is None else G_thr)
        self.tau_f = _positive("tau_f", tau_f)
        if isinstance(g0_in, str):
            if g0_in not in _READINGS:
                raise ValueError(f"g0_in must be one of {sorted(_READINGS)} or a subset of {_PLACES}, got {g0_in!r}")
            places = _READINGS[g0_in]
        else:
            places = tuple(g0_in)
            bad = [p for p in places if p not in _PLACES]
            if bad:
                raise ValueError(f"g0_in entries must be in {_PLACES}, got {bad!r}")
        self.g0_in = tuple(p for p in _PLACES if p in places)
        if control not in ("strain", "stress"):
            raise ValueError(f"control must be 'strain' or 'stress', got {control!r}")
        self.control = control
        if wavevector not in ("continuum", "discrete"):
            raise ValueError(f"wavevector must be 'continuum' or 'discrete', got {wavevector!r}")
        self.wavevector = wavevector
        dtype = np.dtype(dtype)
        if dtype not in (np.float64, np.float32):
            raise ValueError(f"dtype must be float64 or float32, got {dtype}")
        self.dtype = dtype
        self.Ghat = propagator(self.L, wavevector, control, np.float64)
        gmax = float(np.abs(self.Ghat).max())
        self.dt_max = stability_bound(self.tau_f, gmax)
        self.dt = _positive("dt", dt)
        if not self.dt < self.dt_max:
            raise ValueError(f"dt must satisfy 0 < dt < 2*tau_f/max|Ghat| = {self.dt_max:g} "
                             f"for a stable explicit step, got {dt!r}")

    # -- parameters ---------------------------------------------------------------------
    def params(self):
        """All model parameters as a JSON-ready dict."""
        return {"L": self.L, "gamma_c": self.gamma_c, "g0": self.g0, "psi1": self.psi1, "psi2": self.psi2,
                "g0_in": list(self.g0_in), "E_mean": self.E_mean, "E_min": self.E_min, "G_thr": self.G_thr,
                "tau_f": self.tau_f, "dt": self.dt, "wavevector": self.wavevector, "control": self.control,
                "dtype": self.dtype.name, "preset": self.preset}

    def at_rate(self, gammadot):
        """Effective parameters at ``gammadot``: ``G0_load``, ``G0_rec``, ``G_thr``, ``gamma_c``, ``G0``."""
        gd = _positive("gammadot", gammadot)
        G0 = self.g0 * gd ** self.psi1 if self.psi1 != 0 else self.g0
        fac = gd ** self.psi1 if self.psi1 != 0 else 1.0
        return {"gammadot": gd, "G0": G0,
                "G0_load": G0 if "loading" in self.g0_in else self.g0,
                "G0_rec": G0 if "recovery" in self.g0_in else self.g0,
                "G_thr_eff": self.G_thr * fac if "threshold" in self.g0_in else self.G_thr,
                "gamma_c_eff": self.gamma_c * gd ** (-self.psi2) if self.psi2 != 0 else self.gamma_c}

    def initial_state(self, seed, sigma0=0.0, gammadot=1.0):
        """Uniform stress ``sigma0``, all sites elastic, thresholds drawn from ``seed``'s stream."""
        ss = _seed_sequence(seed)
        rng = np.random.Generator(np.random.PCG64(ss))
        p = self.at_rate(gammadot)
        thr = self._draw(rng, self.L * self.L, p["G_thr_eff"]).reshape(self.L, self.L)
        L = self.L
        return LatticeState(sigma=np.full((L, L), float(sigma0)), plastic=np.zeros((L, L), bool), threshold=thr,
                            strain_since_yield=np.zeros((L, L)), rng=rng.bit_generator.state, strain=0.0,
                            time=0.0, seed=_seed_record(ss))

    def _draw(self, rng, k, G_thr):
        E = self.E_min + rng.exponential(self.E_mean, size=k)
        return np.sqrt(4.0 * G_thr * E)

    # -- running ------------------------------------------------------------------------
    def run(self, gammadot, strain, seed, discard=None, *, state=None, sample=1e-3, checkpoint=None,
            checkpoint_every=60.0, resume=True, max_wall_s=None, progress=None, sigma0=0.0):
        """Shear at constant ``gammadot`` for ``strain``; return a :class:`LatticeRun`.

        Parameters
        ----------
        gammadot : float
            Imposed shear rate, > 0.
        strain : float
            Total strain of this run, > 0 (steps = round(strain / (gammadot dt))).
        seed : int or numpy.random.SeedSequence
            Stream of the threshold draws. Ignored for the draws when ``state``
            is given (its generator state is continued) but kept as provenance.
        discard : float, optional
            Strain discarded as transient before the steady mean (default
            ``strain / 2``), ``0 <= discard < strain``.
        state : LatticeState, optional
            Configuration to start from (e.g. the previous rate of a sweep);
            default: ``sigma0`` everywhere, all elastic, fresh thresholds.
        sample : float
            Strain between recorded samples (rounded to whole steps).
        checkpoint : path, optional
            ``.npz`` file written every ``checkpoint_every`` s and when stopped.
            With ``resume=True`` an existing matching checkpoint is continued.
        max_wall_s : float, optional
            Stop (status 1) after this wall time, writing the checkpoint.
        progress : bool, optional
            stderr progress bar; default on (shown only after a few seconds).
        """
        return self.run_batch([gammadot], strain, [seed], discard, states=None if state is None else [state],
                              sample=sample, checkpoint=checkpoint, checkpoint_every=checkpoint_every,
                              resume=resume, max_wall_s=max_wall_s, progress=progress, sigma0=sigma0)[0]

    def run_batch(self, gammadot, strain, seeds, discard=None, *, gamma_c=None, states=None, sample=1e-3,
                  checkpoint=None, checkpoint_every=60.0, resume=True, max_wall_s=None, progress=None,
                  sigma0=0.0):
        """Advance ``B`` independent members in one ``(B, L, L)`` array.

        ``gammadot``, ``seeds`` and optionally ``gamma_c`` (per-member override of
        ``gamma_c``/``gamma_c0``) are sequences of length ``B`` (a scalar is
        broadcast; ``seeds`` may also be a single int/SeedSequence, spawned into
        ``B`` children). Each member has its own generator, so member ``b`` is
        bitwise equal to ``run(gammadot[b], strain, seeds[b])`` done alone.
        Returns a list of :class:`LatticeRun`.
        """
        gds = np.atleast_1d(np.asarray(gammadot, dtype=float))
        B = gds.size
        gcs = [self.gamma_c] * B if gamma_c is None else list(np.broadcast_to(np.asarray(gamma_c, float), (B,)))
        models = [self if gcs[b] == self.gamma_c else self._with(gamma_c=_positive("gamma_c", gcs[b]))
                  for b in range(B)]
        return run_members(models, gds, strain, seeds, discard, states=states, sample=sample,
                           checkpoint=checkpoint, checkpoint_every=checkpoint_every, resume=resume,
                           max_wall_s=max_wall_s, progress=progress, sigma0=sigma0)

    def _with(self, **changes):
        kw = dict(g0=self.g0, psi1=self.psi1, psi2=self.psi2, g0_in=self.g0_in, E_mean=self.E_mean,
                  E_min=self.E_min, G_thr=self.G_thr, tau_f=self.tau_f, dt=self.dt, wavevector=self.wavevector,
                  control=self.control, dtype=self.dtype, preset=self.preset, backend=self.backend)
        gc = changes.pop("gamma_c", self.gamma_c)
        L = changes.pop("L", self.L)
        kw.update(changes)
        return LatticeModel(L, gc, **kw)

    def run_stress(self, stress, duration, seed, *, sample=None):
        """Stress control: hold ``<sigma> = stress`` for ``duration``; return strain(t).

        Uses ``Ghat(0) = 0`` and no drive (requires ``control='stress'``). Starts
        from a uniform stress with fresh thresholds. Returns a
        :class:`LatticeRun` whose ``strain`` series is on a time grid ``t`` and
        whose ``gammadot`` is the mean plastic strain rate over the second half.
        """
        if self.control != "stress":
            raise ValueError("run_stress needs control='stress'")
        stress, time_ = _finite("stress", stress), _positive("duration", duration)
        st = self.initial_state(seed, stress)
        rng = np.random.Generator(np.random.PCG64())
        rng.bit_generator.state = st.rng
        L, N, dt = self.L, self.L * self.L, self.dt
        K = self.Ghat / N
        sig, n, thr, acc = st.sigma.copy(), st.plastic.copy(), st.threshold.copy(), np.zeros((L, L))
        steps = int(round(time_ / dt))
        every = max(1, int(round((sample or time_ / 1000) / dt)))
        t_rec, g_rec, pf_rec = [], [], []
        gamma, t0 = 0.0, _now()
        G0 = self.g0
        for k in range(steps):
            Y = (~n) & (np.abs(sig) >= thr)
            R = n & (acc >= self.gamma_c * G0)
            if Y.any():
                acc[Y] = 0.0
                thr[Y] = self._draw(rng, int(Y.sum()), self.G_thr)
            n = (n | Y) & ~R
            p = np.where(n, sig, 0.0) * (dt / self.tau_f)
            ds = sfft.irfft2(K * sfft.rfft2(p, workers=1), s=(L, L), norm="forward", workers=1)
            sig += ds
            acc += np.abs(ds + p)
            gamma += p.mean() / G0
            if (k + 1) % every == 0:
                t_rec.append((k + 1) * dt)
                g_rec.append(gamma)
                pf_rec.append(n.mean())
        t_rec, g_rec = np.array(t_rec), np.array(g_rec)
        h = len(t_rec) // 2
        rate = (g_rec[-1] - g_rec[h]) / (t_rec[-1] - t_rec[h]) if len(t_rec) > h + 1 else float("nan")
        return LatticeRun(success=True, status=0, message="finished", time=t_rec, strain=g_rec,
                          plastic_fraction=np.array(pf_rec), gammadot=rate, stress=stress, steps=steps,
                          wall_s=_now() - t0, params=self.params(), seed=_seed_record(_seed_sequence(seed)),
                          version=__version__, method="lattice", error_estimate=float("nan"))


def run_members(models, gammadot, strain, seeds, discard=None, *, states=None, sample=1e-3, checkpoint=None,
                checkpoint_every=60.0, resume=True, max_wall_s=None, progress=None, sigma0=0.0):
    """Advance members with *different* models (same ``L``, ``dt``, ``tau_f``, dtype, propagator) in one batch.

    ``models``, ``gammadot`` and ``seeds`` have one entry per member. This is how
    flow curves of several ``gamma_c`` or ``psi`` values advance together. Each
    member is bitwise equal to ``models[b].run(gammadot[b], strain, seeds[b])``.
    Returns a list of :class:`LatticeRun`.
    """
    models = list(models)
    B = len(models)
    gds = [_positive("gammadot", g) for g in np.broadcast_to(np.asarray(gammadot, float), (B,))]
    if isinstance(seeds, (int, np.integer, np.random.SeedSequence)) and not isinstance(seeds, bool):
        base = _seed_sequence(seeds)
        seeds = base.spawn(B) if B > 1 else [base]
    seeds = [_seed_sequence(s) for s in seeds]
    if len(seeds) != B:
        raise ValueError(f"seeds must have one entry per member ({B}), got {len(seeds)}")
    strain = _positive("strain", strain)
    discard = strain / 2 if discard is None else _finite("discard", discard)
    if not 0 <= discard < strain:
        raise ValueError(f"discard must satisfy 0 <= discard < strain = {strain:g}, got {discard!r}")
    sample = _positive("sample", sample)
    if states is not None and len(states) != B:
        raise ValueError(f"states must have one entry per member ({B})")
    m0 = models[0]
    for m in models:
        if m.control != "strain":
            raise ValueError("run/run_batch need control='strain'; use run_stress for control='stress'")
        if (m.L, m.dt, m.tau_f, m.dtype, m.wavevector) != (m0.L, m0.dt, m0.tau_f, m0.dtype, m0.wavevector):
            raise ValueError("batched models must share L, dt, tau_f, dtype and wavevector")
    members = []
    for b, m in enumerate(models):
        p = m.at_rate(gds[b])
        st = states[b] if states is not None and states[b] is not None else m.initial_state(seeds[b], sigma0, gds[b])
        members.append((m, p, st, seeds[b]))
    eng = _Engine(m0, members, strain, discard, sample)
    return eng.run(checkpoint, checkpoint_every, resume, max_wall_s, progress)


def _now():
    return time.perf_counter()


# ----------------------------------------------------------------------------- engine

class _Engine:
    """Batched explicit-Euler driver over (B, L, L) arrays (internal)."""

    def __init__(self, model, members, strain, discard, sample):
        self.model = model
        self.members = members
        L, B = model.L, len(members)
        self.L, self.B, self.N = L, B, L * L
        dt, dtype = model.dt, model.dtype
        self.dtype, self.backend = dtype, model.backend
        self.strain, self.discard, self.sample = strain, discard, sample
        self.K = (model.Ghat / self.N).astype(dtype)            # irfft is unscaled (norm='forward')
        # per-member constants (Python floats: identical alone and batched)
        self.load = [dt * p["G0_load"] * p["gammadot"] for _, p, _, _ in members]
        self.rec = [p["gamma_c_eff"] * p["G0_rec"] for _, p, _, _ in members]
        self.Gthr = [p["G_thr_eff"] for _, p, _, _ in members]
        self.total = [int(round(strain / (p["gammadot"] * dt))) for _, p, _, _ in members]
        if min(self.total) < 1:
            raise ValueError("strain is shorter than one step (strain >= gammadot*dt needed)")
        self.every = [max(1, int(round(sample / (p["gammadot"] * dt)))) for _, p, _, _ in members]
        self.kdisc = [int(round(discard / (p["gammadot"] * dt))) for _, p, _, _ in members]
        self.scale = dt / model.tau_f
        inf = np.inf
        # one stacked array (rows in lattice_numba): the compiled kernels take it as a single argument
        self.S = np.empty((_nb.ROWS, B, L, L), dtype)
        # stress; n dt/tau_f; threshold (+inf on plastic sites); threshold drawn for the next yield;
        # gamma_c*G0_rec on plastic sites (+inf on elastic); accumulated |dsigma + n sigma dt/tau_f|;
        # the plastic source n sigma dt/tau_f
        (self.sig, self.nmask, self.sc_eff, self.sc_next, self.rec_thr, self.acc, self.tmp) = self.S
        self.rngs = []
        self.k = np.zeros(B, np.int64)
        self.jumped = np.zeros(B, np.int64)
        self.nplastic = np.zeros(B, np.int64)
        self.t0_strain = np.zeros(B)
        for b, (m, p, st, ss) in enumerate(members):
            pl = np.asarray(st.plastic, bool)
            self.sig[b] = st.sigma
            self.nmask[b] = np.where(pl, self.scale, 0.0)
            self.sc_eff[b] = np.where(pl, inf, st.threshold)
            self.sc_next[b] = st.threshold
            self.rec_thr[b] = np.where(pl, self.rec[b], inf)
            self.acc[b] = np.asarray(st.strain_since_yield) * p["G0_rec"]
            rng = np.random.Generator(np.random.PCG64())
            rng.bit_generator.state = st.rng
            self.rngs.append(rng)
            self.nplastic[b] = int(pl.sum())
            self.t0_strain[b] = float(st.get("strain", 0.0))
        self.t0_time = [float(st.get("time", 0.0)) for _, _, st, _ in members]
        self.rec_k = [[] for _ in range(B)]
        self.rec_s = [[] for _ in range(B)]
        self.rec_pf = [[] for _ in range(B)]
        self.yb = np.empty((B, L, L), bool)
        self.rb = np.empty((B, L, L), bool)
        self.wall_before = 0.0

    # -- checkpoints ---------------------------------------------------------------------
    def _key(self):
        return json.dumps({"members": [
            {"model": m.params(), "p": p, "seed": _seed_record(ss)} for m, p, _, ss in self.members],
            "strain": self.strain, "discard": self.discard, "sample": self.sample}, sort_keys=True, default=float)

    def save_checkpoint(self, path, wall):
        buf = io.BytesIO()
        np.savez(buf, key=np.array(self._key()), sig=self.sig, nmask=self.nmask, sc_eff=self.sc_eff,
                 sc_next=self.sc_next, rec_thr=self.rec_thr, acc=self.acc, k=self.k, jumped=self.jumped,
                 nplastic=self.nplastic, rng=np.array(json.dumps([r.bit_generator.state for r in self.rngs])),
                 rec=np.array(json.dumps([self.rec_k, self.rec_s, self.rec_pf])), wall=np.array(wall))
        atomic_write(path, buf.getvalue(), mode="wb")

    def load_checkpoint(self, path):
        with np.load(path) as z:
            if str(z["key"]) != self._key():
                raise ValueError(f"checkpoint {path} was written for other parameters or seeds")
            for name in ("sig", "nmask", "sc_eff", "sc_next", "rec_thr", "acc"):
                getattr(self, name)[...] = z[name]
            self.k[...] = z["k"]
            self.jumped[...] = z["jumped"]
            self.nplastic[...] = z["nplastic"]
            for r, s in zip(self.rngs, json.loads(str(z["rng"]))):
                r.bit_generator.state = s
            self.rec_k, self.rec_s, self.rec_pf = json.loads(str(z["rec"]))
            self.wall_before = float(z["wall"])

    # -- the loop -----------------------------------------------------------------------
    def _transitions(self, all_active):
        """Yield/recovery decided from the current state (before the step)."""
        np.abs(self.sig, out=self.tmp)
        np.greater_equal(self.tmp, self.sc_eff, out=self.yb)
        np.greater_equal(self.acc, self.rec_thr, out=self.rb)
        N = self.N
        flat = self.f_rb.nonzero()[0]               # (no .any() pass first: the hits are sparse)
        if flat.size:
            if not all_active:
                flat = flat[self.active[flat // N]]
            self.f_nmask[flat] = 0
            self.f_rec_thr[flat] = np.inf
            self.f_sc_eff[flat] = self.f_sc_next[flat]
            if self.B == 1:
                self.nplastic[0] -= flat.size
            else:
                self.nplastic -= np.bincount(flat // N, minlength=self.B)
        flat = self.f_yb.nonzero()[0]
        if flat.size:
            if not all_active:
                flat = flat[self.active[flat // N]]
            if not flat.size:
                return
            if self.B == 1:
                draws = self._thresholds((flat.size,))
                self.f_rec_thr[flat] = self.rec[0]
                self.nplastic[0] += flat.size
            else:
                bs = flat // N
                counts = np.bincount(bs, minlength=self.B)
                draws = self._thresholds(counts)
                self.f_rec_thr[flat] = self.rec_arr[bs]
                self.nplastic += counts
            self.f_nmask[flat] = self.scale
            self.f_sc_eff[flat] = np.inf
            self.f_sc_next[flat] = draws
            self.f_acc[flat] = 0

    def _record(self, b, k_new, mean_sigma, pf):
        self.rec_k[b].append(int(k_new))
        self.rec_s[b].append(float(mean_sigma))
        self.rec_pf[b].append(float(pf))

    def _jump(self, b):
        """Member b is all elastic: jump to the step at which the first site yields."""
        k, total, load = int(self.k[b]), self.total[b], self.load[b]
        s = self.sig[b]
        # first m >= 1 with s + m*load >= sc on some site (loading is upward: sigma increases)
        with np.errstate(over="ignore", invalid="ignore"):
            m_need = float(np.min(self.sc_eff[b] - s)) / load
        m = max(1, int(math.ceil(m_need)) if math.isfinite(m_need) else total - k)
        m = min(m, total - k)
        mean0 = float(s.mean())
        ev = self.every[b]
        for kr in range((k // ev + 1) * ev, k + m + 1, ev):      # exact records inside the jump
            self._record(b, kr, mean0 + (kr - k) * load, 0.0)
        s += m * load
        self.k[b] = k + m
        self.jumped[b] += m
        # the accumulated strain of elastic sites is not used (reset at yield)

    def _fft_pair(self):
        """ds = irfft2(K * rfft2(p) + loading on q = 0), into self.ds (buffers reused)."""
        if _r2c is not None:
            _r2c(self.tmp, (1, 2), True, 0, self.P, 1)
            np.multiply(self.Pv, self.K2, out=self.Pv)          # real view: no complex*real casting
            self.P[:, 0, 0] += self.load_arr
            _c2r(self.P, (1, 2), self.L, False, 0, self.ds, 1)
        else:  # public scipy.fft API (allocates)
            P = sfft.rfft2(self.tmp, axes=(-2, -1), workers=1)
            P *= self.K
            P[:, 0, 0] += self.load_arr
            self.ds[...] = sfft.irfft2(P, s=(self.L, self.L), axes=(-2, -1), norm="forward", workers=1,
                                       overwrite_x=True)

    def _step(self, idx, all_step):
        sig, tmp, ds = self.sig, self.tmp, self.ds
        np.multiply(sig, self.nmask, out=tmp)                      # p = n sigma dt / tau_f
        self._fft_pair()
        if all_step:
            sig += ds
            ds += tmp
            np.abs(ds, out=ds)
            self.acc += ds                                           # |dsigma + dt n sigma / tau_f|
            self.k += 1
        else:
            for b in idx:
                sig[b] += ds[b]
                d = ds[b]
                d += tmp[b]
                np.abs(d, out=d)
                self.acc[b] += d
            self.k[idx] += 1

    # -- the same two stages, fused into compiled kernels (backend='numba') -------------
    def _transitions_fused(self, all_active):
        k = _nb.transitions(self.S2, self.active, self.rec_arr, self.scale, self.N, self.ybuf, self.ycount,
                            self.nplastic)
        if k:
            self.f_sc_next[self.ybuf[:k]] = self._thresholds(self.ycount)

    def _thresholds(self, counts):
        """New thresholds for ``counts[b]`` yields of each member, in flat (member-major) order."""
        if self.B == 1:
            return self.members[0][0]._draw(self.rngs[0], int(counts[0]), self.Gthr[0])
        draws = np.empty(int(np.sum(counts)))
        pos = 0
        for b in np.nonzero(counts)[0]:
            c = int(counts[b])
            draws[pos:pos + c] = self.members[b][0]._draw(self.rngs[b], c, self.Gthr[b])
            pos += c
        return draws

    def _step_fused(self, idx, all_step):
        # the source p was written by the transitions
        _r2c(self.tmp, (1, 2), True, 0, self.P, 1)
        _nb.spectral(self.Pv, self.K2, self.load_arr)
        _c2r(self.P, (1, 2), self.L, False, 0, self.ds, 1)
        N = self.N
        if all_step:
            for b in range(self.B):
                _nb.advance(self.S2, self.f_ds, b, N)
            self.k += 1
        else:
            for b in idx:
                _nb.advance(self.S2, self.f_ds, b, N)
            self.k[idx] += 1

    def run(self, checkpoint, checkpoint_every, resume, max_wall_s, show):
        t_start = _now()
        if checkpoint is not None and resume and os.path.exists(checkpoint):
            self.load_checkpoint(checkpoint)
        B, N, L = self.B, self.N, self.L
        cdt = np.complex64 if self.dtype == np.float32 else np.complex128
        self.P = np.empty((B, L, L // 2 + 1), cdt)
        self.ds = np.empty((B, L, L), self.dtype)
        self.Pv = self.P.view(self.dtype)
        self.K2 = np.repeat(self.K, 2, axis=-1)
        self.f_nmask, self.f_sc_eff, self.f_sc_next, self.f_rec_thr, self.f_acc = (
            a.reshape(-1) for a in (self.nmask, self.sc_eff, self.sc_next, self.rec_thr, self.acc))
        self.rec_arr = np.asarray(self.rec, dtype=float)
        self.f_yb, self.f_rb = self.yb.reshape(-1), self.rb.reshape(-1)
        if self.backend == "numba" and _r2c is not None:
            self.S2 = self.S.reshape(_nb.ROWS, -1)
            self.f_ds = self.ds.reshape(-1)
            self.ybuf = np.empty(B * N, np.int64)
            self.ycount = np.zeros(B, np.int64)
            self._transitions, self._step = self._transitions_fused, self._step_fused
        self.load_arr = np.asarray(self.load, dtype=float)
        total = np.asarray(self.total, np.int64)
        every = np.asarray(self.every, np.int64)
        next_rec = (self.k // every + 1) * every
        grand = int(total.sum())
        last_ck = _now()
        status, message = 0, "finished"
        bar = _progress(grand, f"lattice L={L} B={B}", enabled=True if show is None else bool(show))
        done_prev = int(self.k.sum())
        bar.update(done_prev)
        it = 0
        all_idx = np.arange(B)
        with bar:
            while True:
                self.active = self.k < total
                all_active = bool(self.active.all())
                if not all_active and not self.active.any():
                    break
                # fast lockstep stretch: every member plastic somewhere, no record or end within reach
                if all_active and not (self.nplastic == 0).any():
                    free = min(int((np.minimum(next_rec, total) - self.k).min()) - 1, 512)
                    while free > 0:
                        self._transitions(True)
                        if self.B == 1:
                            if self.nplastic[0] == 0:
                                break
                        elif (self.nplastic == 0).any():
                            break
                        self._step(all_idx, True)
                        free -= 1
                        it += 1
                # one general iteration: transitions, jumps of all-elastic members, step, records
                self._transitions(all_active)
                elastic = self.nplastic == 0
                if all_active and not elastic.any():
                    idx, all_step = all_idx, True
                else:
                    idx = np.nonzero(self.active)[0]
                    for b in idx[elastic[idx]]:
                        self._jump(b)
                    idx = idx[~elastic[idx]]
                    all_step = idx.size == B
                if idx.size:
                    pf = self.nplastic / N
                    self._step(idx, all_step)
                    hit = self.k >= next_rec
                    if hit.any():
                        for b in np.nonzero(hit)[0]:
                            if b in idx and self.k[b] == next_rec[b]:
                                self._record(b, self.k[b], self.sig[b].mean(), pf[b])
                next_rec = (self.k // every + 1) * every
                it += 1
                if it >= 512:
                    it = 0
                    done = int(self.k.sum())
                    bar.update(done - done_prev)
                    done_prev = done
                    now = _now()
                    if checkpoint is not None and now - last_ck >= checkpoint_every:
                        self.save_checkpoint(checkpoint, self.wall_before + now - t_start)
                        last_ck = now
                    if max_wall_s is not None and now - t_start >= max_wall_s:
                        status, message = 1, "stopped by max_wall_s; resume from the checkpoint"
                        break
            bar.update(int(self.k.sum()) - done_prev)
        wall = self.wall_before + _now() - t_start
        if checkpoint is not None:
            self.save_checkpoint(checkpoint, wall)
        return [self._result(b, wall, status, message) for b in range(B)]

    def _result(self, b, wall, status, message):
        m, p, st, ss = self.members[b]
        dt, gd = self.model.dt, p["gammadot"]
        k = np.asarray(self.rec_k[b], np.int64)
        strain = self.t0_strain[b] + k * (gd * dt)
        stress = np.asarray(self.rec_s[b])
        pf = np.asarray(self.rec_pf[b])
        steady = k > self.kdisc[b]
        mean, err, info = blocking_error(stress[steady])
        pl = self.nmask[b] != 0
        G0r = p["G0_rec"]
        final = LatticeState(sigma=self.sig[b].astype(np.float64), plastic=pl,
                             threshold=np.where(pl, self.sc_next[b], self.sc_eff[b]).astype(np.float64),
                             strain_since_yield=np.where(pl, self.acc[b] / G0r, 0.0).astype(np.float64),
                             rng=self.rngs[b].bit_generator.state,
                             strain=float(self.t0_strain[b] + int(self.k[b]) * gd * dt),
                             time=self.t0_time[b] + int(self.k[b]) * dt, seed=_seed_record(ss))
        params = dict(m.params())
        params.update({"gammadot": gd, "G0": p["G0"], "G0_load": p["G0_load"], "G0_rec": p["G0_rec"],
                       "G_thr_eff": p["G_thr_eff"], "gamma_c_eff": p["gamma_c_eff"], "strain": self.strain,
                       "discard": self.discard, "sample": self.sample})
        ok = status == 0 and bool(steady.sum() >= 2)
        msg = message if status else ("finished" if ok else "finished, but fewer than 2 steady samples")
        return LatticeRun(success=ok, status=status, message=msg, strain=strain, stress=stress,
                          plastic_fraction=pf, sigma_M=mean, sigma_M_err=err,
                          plastic_fraction_mean=float(pf[steady].mean()) if steady.any() else float("nan"),
                          blocking=info, transient={"strain": strain[~steady], "stress": stress[~steady]},
                          steps=int(self.k[b]), steps_jumped=int(self.jumped[b]), wall_s=wall,
                          final_state=final, params=params, seed=_seed_record(ss), version=__version__,
                          method="lattice", backend=self.backend, error_estimate=err)
