"""
Fig. 2: the layer of overstressed sites at ±σ_c
===============================================

Below :math:`\\alpha_c` the steady density of eq. (5) decays beyond :math:`\\sigma_c` as
:math:`e^{-(|\\sigma| - \\sigma_c)/\\sqrt{D\\tau}}`, in a layer whose width shrinks as
:math:`\\Sigma^{1/2}` (:math:`D\\tau \\approx C_1\\Sigma`, eq. (2)), while the density at the
threshold scales as :math:`\\Sigma^{1/2}` too (the layer ansatz of eq. (7) with
:math:`(\\ell, s) = (1, 2)`). The exact steady state (:func:`alys.steady_state`,
:meth:`alys.SteadyState.P`) of the HL model at :math:`\\alpha = 0.3` shows both: the left
panel is :math:`\\mathcal P(\\sigma)` near :math:`\\pm\\sigma_c` for several
:math:`\\Sigma`; the right panel rescales the overstressed side by the predicted
scalings, and the curves collapse on :math:`e^{-x}`.
"""
import numpy as np
import matplotlib.pyplot as plt
import alys

model = alys.Model(0.3)
Sigmas = np.array([1e-2, 1e-3, 1e-4, 1e-5])
ss = alys.steady_state(model, Sigmas)

fig, (ax, bx) = plt.subplots(1, 2, figsize=(9, 3.8))
sigma = np.linspace(-1.15, 1.15, 2001)
for i, S in enumerate(Sigmas):
    P = ss.P(sigma, i)
    ax.plot(sigma, P, label=rf"$\Sigma = 10^{{{int(np.log10(S))}}}$")
    width = np.sqrt(ss.D_tau[i])
    x = np.linspace(0, 6, 200)
    Pc = ss.P(np.array([1.0]), i)[0]
    bx.semilogy(x, ss.P(1 + x * width, i) / Pc, label=rf"$\Sigma = 10^{{{int(np.log10(S))}}}$")
    print(f"Sigma = {S:.0e}: D tau = {ss.D_tau[i]:.3e}, D tau / Sigma = {ss.D_tau[i] / S:.4f}, "
          f"P(sigma_c) / Sigma^1/2 = {Pc / np.sqrt(S):.4f}")
for s in (-1, 1):
    ax.axvline(s, color="0.6", lw=0.8, ls="--")
ax.set_xlabel(r"$\sigma$")
ax.set_ylabel(r"$\mathcal{P}(\sigma)$")
ax.set_title(r"HL, $\alpha = 0.3$: steady density")
ax.legend(fontsize=8)
bx.semilogy(x, np.exp(-x), "k:", label=r"$e^{-x}$")
bx.set_xlabel(r"$x = (\sigma - \sigma_c)/\sqrt{D\tau}$")
bx.set_ylabel(r"$\mathcal{P}(\sigma)/\mathcal{P}(\sigma_c)$")
bx.set_title("the layer, rescaled")
bx.legend(fontsize=8)
fig.tight_layout()
