"""``alys lattice``: one steady run of the elasto-plastic lattice model (paper's eqs. (9), (10))."""
from __future__ import annotations

import sys

from .common import emit, integer, real

#: Strain between recorded samples of a run (the library's default).
LATTICE_SAMPLE = 1e-3


def add(sub):
    """Register the ``lattice`` subcommand."""
    p = sub.add_parser("lattice", help="2-D elasto-plastic lattice model (Eshelby propagator): one steady run")
    p.add_argument("--L", type=integer("--L", 4, 4096), default=32,
                   help="linear lattice size (4 to 4096, default 32)")
    p.add_argument("--gamma-c", type=real("--gamma-c", 0, lo_open=True), default=0.01,
                   help="local recovery strain gamma_c (or gamma_c0), > 0")
    p.add_argument("--gammadot", type=real("--gammadot", 0, lo_open=True), default=0.01,
                   help="imposed shear rate, > 0")
    p.add_argument("--strain", type=real("--strain", 0, lo_open=True), default=6.0,
                   help="total strain, > 0 (default 6)")
    p.add_argument("--discard", type=real("--discard", 0), default=3.0,
                   help="transient strain discarded, 0 <= discard < strain (default 3)")
    p.add_argument("--seed", type=integer("--seed", 0), default=1, help="seed, >= 0 (default 1)")
    p.add_argument("--psi1", type=real("--psi1"), default=0.0, help="G0 = g0*gammadot**psi1 (default 0)")
    p.add_argument("--psi2", type=real("--psi2"), default=0.0,
                   help="gamma_c = gamma_c0*gammadot**(-psi2) (default 0)")
    p.add_argument("--g0", type=real("--g0", 0, lo_open=True), default=1.0, help="g0, > 0 (default 1)")
    p.add_argument("--g0-in", default="full", help="where G0(gammadot) enters: full, loading, loading+recovery")
    p.add_argument("--dt", type=real("--dt", 0, 2, lo_open=True, hi_open=True), default=0.01,
                   help="Euler step, in (0, 2) (default 0.01)")
    p.add_argument("--preset", default=None, help="named parameter set (default, flat)")
    p.add_argument("--float32", action="store_true", help="single precision")
    p.add_argument("--backend", default="auto", choices=["auto", "numpy", "numba"],
                   help="per-step kernels (same numbers; numba needs alys[fast]; default auto)")
    p.add_argument("--checkpoint", default=None,
                   help="checkpoint file (.npz) to write / resume (checked writable before the run)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args):
    """Run the model; exit 0 on success, 3 (one line on stderr) when the run has too few steady samples."""
    import numpy as np
    from numerics.lattice import LatticeModel
    model = LatticeModel(args.L, args.gamma_c, g0=args.g0, psi1=args.psi1, psi2=args.psi2, g0_in=args.g0_in,
                         dt=args.dt, preset=args.preset, dtype=np.float32 if args.float32 else np.float64,
                         backend=args.backend)
    r = model.run(args.gammadot, args.strain, args.seed, discard=args.discard, sample=LATTICE_SAMPLE,
                  checkpoint=args.checkpoint)
    payload = r.summary()
    payload["seed"] = args.seed
    payload["seed_sequence"] = r.seed
    text = (f"# lattice L={args.L} gamma_c={args.gamma_c:g} gammadot={args.gammadot:g} seed={args.seed}\n"
            f"sigma_M = {r.sigma_M:.6f} +- {r.sigma_M_err:.1e}  plastic_fraction = {r.plastic_fraction_mean:.4f}"
            f"  steps = {r.steps} ({r.steps_jumped} jumped)  wall = {r.wall_s:.2f} s")
    emit(args, payload, text, provenance=r.provenance())
    if r.success:
        return 0
    # the result is printed all the same; stderr says in one line why the exit status is 3
    print(f"alys lattice: run failed: {r.message} (samples every {LATTICE_SAMPLE:g} of strain, at least one "
          f"step, after --discard; lengthen --strain or lower --discard)", file=sys.stderr)
    return 3
