"""Write derivations/hl.txt: the plain-text derivation record of the HL model in all three regimes.

Run from the repository root: ``python derivations/make_hl.py`` (``python derivations/make.py``
regenerates it together with the LaTeX documents). Equation numbers in the record are the
paper's: (5)-(6) the steady state and its balance, (7) the layer ansatz, (8) the expansion
of sigma_M.
"""
import os

from alys.core.io import atomic_write
from alys.core.model import Model
from alys.asymptotics import expand

HERE = os.path.dirname(os.path.abspath(__file__))


def hl_text():
    """The text of hl.txt."""
    parts = []
    for alpha, label in (("0.3", "below alpha_c"), ("0.5", "at alpha_c"), ("1", "above alpha_c")):
        ex = expand(Model(alpha), order=2)
        values = ", ".join(f"{k} = {v:.15g}" for k, v in ex.evaluate().items()
                           if isinstance(v, float) and k not in ("alpha", "alpha_c", "exponent"))
        parts += [f"### Hebraud-Lequeux, sigma_c = 1, full relaxation, alpha = {alpha} ({label})", "",
                  ex.summary(), "", f"numerically: {values}", "", ex.record.text()]
    return "\n".join(parts)


def main():
    print(atomic_write(os.path.join(HERE, "hl.txt"), hl_text()))


if __name__ == "__main__":
    main()
