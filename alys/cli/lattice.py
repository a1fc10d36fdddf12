"""``alys lattice``: one steady run of the elasto-plastic lattice model."""
from __future__ import annotations

from .common import emit

def add(sub):
    p = sub.add_parser("lattice", help="2-D elasto-plastic lattice model (Eshelby propagator): one steady run")
    p.add_argument("--L", type=int, default=32, help="linear lattice size (>= 4, default 32)")
    p.add_argument("--gamma-c", type=float, default=0.01, help="local recovery strain gamma_c (or gamma_c0), > 0")
    p.add_argument("--gammadot", type=float, default=0.01, help="imposed shear rate, > 0")
    p.add_argument("--strain", type=float, default=6.0, help="total strain (default 6)")
    p.add_argument("--discard", type=float, default=3.0, help="transient strain discarded (default 3)")
    p.add_argument("--seed", type=int, default=1, help="seed (default 1)")
    p.add_argument("--psi1", type=float, default=0.0, help="G0 = g0*gammadot**psi1 (default 0)")
    p.add_argument("--psi2", type=float, default=0.0, help="gamma_c = gamma_c0*gammadot**(-psi2) (default 0)")
    p.add_argument("--g0", type=float, default=1.0, help="g0 (default 1)")
    p.add_argument("--g0-in", default="full", help="where G0(gammadot) enters: full, loading, loading+recovery")
    p.add_argument("--dt", type=float, default=0.01, help="Euler step (default 0.01, < 2)")
    p.add_argument("--preset", default=None, help="named parameter set (default, flat)")
    p.add_argument("--float32", action="store_true", help="single precision")
    p.add_argument("--backend", default="auto", choices=["auto", "numpy", "numba"],
                   help="per-step kernels (same numbers; numba needs alys[fast]; default auto)")
    p.add_argument("--checkpoint", default=None, help="checkpoint file (.npz) to write / resume")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args):
    import numpy as np
    from numerics.lattice.engine import LatticeModel
    model = LatticeModel(args.L, args.gamma_c, g0=args.g0, psi1=args.psi1, psi2=args.psi2, g0_in=args.g0_in,
                         dt=args.dt, preset=args.preset, dtype=np.float32 if args.float32 else np.float64,
                         backend=args.backend)
    r = model.run(args.gammadot, args.strain, args.seed, discard=args.discard, checkpoint=args.checkpoint)
    payload = r.summary()
    payload["seed"] = args.seed
    payload["seed_sequence"] = r.seed
    text = (f"# lattice L={args.L} gamma_c={args.gamma_c:g} gammadot={args.gammadot:g} seed={args.seed}\n"
            f"sigma_M = {r.sigma_M:.6f} +- {r.sigma_M_err:.1e}  plastic_fraction = {r.plastic_fraction_mean:.4f}"
            f"  steps = {r.steps} ({r.steps_jumped} jumped)  wall = {r.wall_s:.2f} s")
    emit(args, payload, text)
    return 0 if r.success else 3
