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
:math:`\\Sigma`; the middle panel rescales the overstressed side by the predicted
scalings, and the curves collapse on :math:`e^{-x}`; the bars on the left mark the
layer's width :math:`\\sqrt{D\\tau}`. The third panel follows the two scalings down to
:math:`\\Sigma = 10^{-8}`: :math:`D\\tau/\\Sigma` tends to the closed-form :math:`C_1` of
eq. (2) (dotted), and :math:`\\mathcal P(\\sigma_c)/\\Sigma^{1/2}` to a constant.
"""
import numpy as np
import matplotlib.pyplot as plt
import alys

model = alys.Model(0.3)
Sigmas = np.array([1e-2, 1e-3, 1e-4, 1e-5])
ss = alys.steady_state(model, Sigmas)

fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(13, 3.8))
sigma = np.linspace(-1.15, 1.15, 2001)
for i, S in enumerate(Sigmas):
    P = ss.P(sigma, i)
    line, = ax.plot(sigma, P, label=rf"$\Sigma = 10^{{{int(np.log10(S))}}}$")
    width = np.sqrt(ss.D_tau[i])
    edge = np.array([-1 - width, 1 + width])            # the layer's width, sqrt(D tau), marked
    ax.plot(edge, ss.P(edge, i), "|", ms=12, mew=2, color=line.get_color())
    x = np.linspace(0, 6, 200)
    Pc = ss.P(np.array([1.0]), i)[0]
    bx.semilogy(x, ss.P(1 + x * width, i) / Pc, label=rf"$\Sigma = 10^{{{int(np.log10(S))}}}$")
    print(f"Sigma = {S:.0e}: D tau = {ss.D_tau[i]:.3e}, D tau / Sigma = {ss.D_tau[i] / S:.4f}, "
          f"P(sigma_c) / Sigma^1/2 = {Pc / np.sqrt(S):.4f}")
zoom = ax.inset_axes([0.58, 0.45, 0.4, 0.4])
near = np.linspace(0.9, 1.08, 400)
for i in range(len(Sigmas)):
    zoom.plot(near, ss.P(near, i), lw=1)
zoom.axvline(1, color="0.6", lw=0.8, ls="--")
zoom.set_title(r"near $+\sigma_c$", fontsize=7)
zoom.tick_params(labelsize=6)
for s in (-1, 1):
    ax.axvline(s, color="0.6", lw=0.8, ls="--")
ax.set_xlabel(r"$\sigma$")
ax.set_ylabel(r"$\mathcal{P}(\sigma)$")
ax.set_title(r"HL, $\alpha = 0.3$: steady density")
ax.legend(fontsize=7, loc="upper left")
bx.semilogy(x, np.exp(-x), "k:", label=r"$e^{-x}$")
bx.set_xlabel(r"$x = (\sigma - \sigma_c)/\sqrt{D\tau}$")
bx.set_ylabel(r"$\mathcal{P}(\sigma)/\mathcal{P}(\sigma_c)$")
bx.set_title("the layer, rescaled")
bx.legend(fontsize=8)
many = np.logspace(-8, -1, 15)
sm = alys.steady_state(model, many)
Pc = np.array([sm.P(np.array([1.0]), i)[0] for i in range(len(many))])
cx.semilogx(many, sm.D_tau / many, "o-", ms=3, label=r"$D\tau/\Sigma \to C_1$")
cx.semilogx(many, Pc / np.sqrt(many), "s-", ms=3, label=r"$\mathcal{P}(\sigma_c)/\Sigma^{1/2}$")
C1 = alys.expand(model).evaluate()["C1"]
cx.axhline(C1, color="C0", ls=":", lw=1)
cx.set_xlabel(r"$\Sigma$")
cx.set_title(r"the scalings: $D\tau \sim \Sigma$, $\mathcal{P}(\sigma_c) \sim \Sigma^{1/2}$")
cx.legend(fontsize=8)
print(f"closed form C1 = {C1:.6f}; D tau / Sigma at Sigma = 1e-8: {sm.D_tau[0] / many[0]:.6f}")
fig.tight_layout()
