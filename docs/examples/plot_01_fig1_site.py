"""
Fig. 1: a lattice site's stress against strain, in the transient and in steady flow
===================================================================================

The paper's Fig. 1 is a sketch: a region loads elastically at slope :math:`G_0`, yields
at its threshold, relaxes to a residual stress and loads again; after a transient, the
stress fluctuates around the steady flow stress. Here it is measured on the package's
lattice model (eqs. (9)–(10), :class:`alys.LatticeModel`, :math:`L = 32`,
:math:`\\gamma_c = \\dot\\gamma = 0.01`, seed 1, from :math:`\\sigma = 0`). The run is
short enough (seconds) to be made when the page is built: it is advanced in strain steps
of 0.005, continuing from each run's ``final_state``, and the stress of a few sites is
recorded after each step, beside the lattice mean :math:`\\sigma_M`. The right panel
zooms on steady flow: between its own plastic events a site loads at slope
:math:`G_0 = 1` on average, blurred by the stress the other sites redistribute.
"""
import numpy as np
import matplotlib.pyplot as plt
import alys

lattice = alys.LatticeModel(32, gamma_c=0.01)
step, total, sites = 0.005, 3.0, [0, 345, 777]
state, strain, local, mean = None, [0.0], [np.zeros(len(sites))], [0.0]
for _ in range(int(round(total / step))):
    run = lattice.run(0.01, step, seed=1, discard=0, state=state, sample=step, progress=False)
    state = run.final_state
    strain.append(state.strain)
    local.append(state.sigma.ravel()[sites].copy())
    mean.append(float(state.sigma.mean()))
strain, local, mean = np.array(strain), np.array(local), np.array(mean)
steady = strain > 1.0
print(f"steady sigma_M (strain 1 to 3) = {mean[steady].mean():.4f}; "
      f"site stress range {local[steady].min():.3f} .. {local[steady].max():.3f}")

fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4), gridspec_kw={"width_ratios": [2, 1]})
for j, site in enumerate(sites):
    ax.plot(strain, local[:, j], lw=0.8, label=f"site {site}")
ax.plot(strain, mean, "k", lw=2, label=r"lattice mean $\sigma_M$")
ax.axvspan(0, 1.0, color="0.92", zorder=-1)
ax.text(0.5, 0.95, "transient", transform=ax.get_xaxis_transform(), ha="center", va="top")
ax.text(2.0, 0.95, "steady flow", transform=ax.get_xaxis_transform(), ha="center", va="top")
ax.set_xlabel(r"strain $\gamma$")
ax.set_ylabel(r"stress $\sigma_i$")
ax.legend(fontsize=8, loc="lower right")
zoom = (strain > 2.4) & (strain < 2.8)
bx.plot(strain[zoom], local[zoom, 0], ".-", lw=0.8, ms=3)
bx.set_xlabel(r"strain $\gamma$")
bx.set_title(f"site {sites[0]}, steady flow")
fig.tight_layout()
