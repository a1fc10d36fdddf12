"""The checks of ``alys verify``, declared once, in the order of the table.

Adding a check is adding one entry to :data:`CHECKS`. ``quick=True`` puts it in the
``--quick`` set (at the reduced sizes of :meth:`~numerics.verify.checks.Check.reduced`);
lattice entries are left out with ``lattice=False``.

Mean-field rows: 1/2 below alpha_c (full and partial relaxation, disorder), 1/5 at
alpha_c, and the rate-law exponent ``(1+psi1-psi2)/2`` of eq. (4). Lattice rows, eqs.
(9)-(10): 1/2 for each ``gamma_c`` and for their collapse (Fig. 3); ``(1+psi1-psi2)/2``
for rate-dependent ``G0`` and ``gamma_c`` (Fig. 4), with free HB fits for two readings
of where ``G0(gammadot)`` enters and, for ``psi2``, the paper's calibrated rescaling.
Both readings are reported; none is chosen to pass.
"""
from __future__ import annotations

from alys.model import Dirac, Discrete, Laws, Model, Uniform

from .checks import CalibratedCheck, CollapseCheck, Grid, LatticeCheck, MeanFieldCheck

__all__ = ["CHECKS", "select", "GAMMA_CS"]

#: Rates below alpha_c and at it (13 points, 9 in the quick run), and the BVP grid.
LOW = Grid(1e-10, 1e-6, 13, quick_points=9)
CRITICAL = Grid(1e-14, 1e-10, 13, quick_points=9)
LOW_BVP = Grid(1e-10, 1e-6, 9)

#: Constant gamma_c of the lattice rows (Fig. 3).
GAMMA_CS = (0.01, 0.02, 0.04)

HB = "(1+psi1-psi2)/2"

CHECKS = [
    MeanFieldCheck("1/2", "HL, full relaxation, alpha=0.3", Model(0.3), LOW, quick=True),
    MeanFieldCheck("1/2", "partial relaxation Dirac(0.3), alpha=0.2", Model(0.2, residual=Dirac(0.3)), LOW),
    MeanFieldCheck("1/2", "partial relaxation Uniform(-0.2,0.4), alpha=0.2",
                   Model(0.2, residual=Uniform(-0.2, 0.4)), LOW_BVP, method="bvp"),
    MeanFieldCheck("1/2", "disorder rho=0.3 d(1)+0.7 d(2), alpha=0.5", Model(0.5, Discrete([1, 2], [0.3, 0.7])),
                   LOW),
    MeanFieldCheck("1/2", "disorder rho=Uniform(0.5,1.5), alpha=0.3", Model(0.3, Uniform(0.5, 1.5)), LOW_BVP,
                   method="bvp"),
    MeanFieldCheck("1/5", "HL at alpha_c = 1/2", Model(0.5), CRITICAL, quick=True),
    MeanFieldCheck("1/5", "partial relaxation Dirac(0.3) at alpha_c = 0.455",
                   Model("0.455", residual=Dirac(0.3)), CRITICAL),
    MeanFieldCheck(HB, "HL alpha=0.3, psi1=0.2, psi2=0", Model(0.3, laws=Laws(psi1=0.2)), LOW, quick=True),
    MeanFieldCheck(HB, "HL alpha=0.3, psi1=0, psi2=0.15", Model(0.3, laws=Laws(psi2=0.15)), LOW),
    MeanFieldCheck(HB, "HL alpha=0.3, psi1=0.1, psi2=0.1", Model(0.3, laws=Laws(psi1=0.1, psi2=0.1)), LOW),
    MeanFieldCheck(HB, "HL alpha=0.3, psi1=0.2, psi2=0.15", Model(0.3, laws=Laws(psi1=0.2, psi2=0.15)), LOW),
    LatticeCheck("1/2", "lattice L={L}, gamma_c=0.01", 0.01, quick=True),
    LatticeCheck("1/2", "lattice L={L}, gamma_c=0.02", 0.02),
    LatticeCheck("1/2", "lattice L={L}, gamma_c=0.04", 0.04),
    CollapseCheck("1/2", "lattice L={L}, collapse over gamma_c in [0.01, 0.02, 0.04]", GAMMA_CS),
    LatticeCheck(HB, "lattice L={L}, gamma_c0=0.01, psi1=0.2, psi2=0, G0 in loading, free HB fit", 0.01,
                 psi1=0.2, g0_in="loading"),
    LatticeCheck(HB, "lattice L={L}, gamma_c0=0.01, psi1=0.2, psi2=0, G0 in full, free HB fit", 0.01,
                 psi1=0.2, g0_in="full"),
    LatticeCheck(HB, "lattice L={L}, gamma_c0=0.01, psi1=0.1, psi2=0.05, G0 in loading, free HB fit", 0.01,
                 psi1=0.1, psi2=0.05, g0_in="loading"),
    LatticeCheck(HB, "lattice L={L}, gamma_c0=0.01, psi1=0, psi2=0.15, free HB fit", 0.01, psi2=0.15),
    CalibratedCheck(HB, "lattice L={L}, gamma_c0=0.01, psi1=0, psi2=0.15, sigma_y and tau(gamma_c) calibrated "
                    "on the constant-gamma_c curves", 0.01, psi2=0.15, calibrated_on=GAMMA_CS),
]


def select(quick=False, lattice=True, checks=None):
    """The checks of a run, in table order.

    Parameters
    ----------
    quick : bool
        Only the entries marked ``quick``, at their reduced sizes.
    lattice : bool
        Include the lattice entries.
    checks : sequence of Check, optional
        The list to select from (default :data:`CHECKS`).
    """
    chosen = [c for c in (CHECKS if checks is None else checks)
              if (c.quick or not quick) and (lattice or c.kind != "lattice")]
    return [c.reduced() for c in chosen] if quick else chosen
