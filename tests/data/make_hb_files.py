"""Write the synthetic rheometer exports ``tests/data/hb_*`` (see README.md).

Every file holds the Herschel-Bulkley law ``sigma = 10 Pa + 3 Pa s^0.5 * gammadot**0.5``
at the 21 rates ``gammadot = 10**(k/5 - 2)`` 1/s, k = 0..20 (0.01 to 100 1/s), in the
layout, encoding, order and units named in :data:`FILES`. Values are written to 6
significant digits; one file (``hb_german_reversed.csv``) has 1 % Gaussian noise on the
stress from ``numpy.random.SeedSequence(11)``.

Run ``python tests/data/make_hb_files.py`` to rewrite them; ``tests/numerics/fitting/
test_data.py`` checks that the stored files are what this script writes.
"""
import os

import numpy as np

SIGMA_Y, A, N = 10.0, 3.0, 0.5
RATES = 10.0 ** (np.arange(21) / 5 - 2)
HERE = os.path.dirname(os.path.abspath(__file__))


def hb_stress(noise=0.0, seed=11):
    """The stored stresses [Pa]: exact, or with relative Gaussian noise of std ``noise``."""
    sigma = SIGMA_Y + A * RATES ** N
    if noise:
        rng = np.random.default_rng(np.random.SeedSequence(seed))
        sigma = sigma * (1 + noise * rng.standard_normal(sigma.size))
    return sigma


def _g(x, comma=False):
    s = f"{x:.6g}"
    return s.replace(".", ",") if comma else s


def antonpaar(comma, lang="en"):
    """RheoCompass-style export: key: value preamble, interval line, header, units row, footer."""
    words = {"en": ("Project:\tFlow curves", "Test:\tFC_Carbopol_01", "Result:\tFlow Curve 1",
                    "Date / Time:\t12.03.2026 10:15:42", "Measuring System:\tCP50-1; SN12345",
                    "Interval and data points:\t1\t21",
                    "Interval data:\tPoint No.\tTime\tShear Rate\tShear Stress\tViscosity\tStatus",
                    "End of interval 1"),
             "de": ("Projekt:\tFließkurven", "Test:\tFK_Carbopol_01", "Ergebnis:\tFließkurve 1",
                    "Datum / Uhrzeit:\t12.03.2026 10:15:42", "Messsystem:\tCP50-1; SN12345",
                    "Intervalle und Messpunkte:\t1\t21",
                    "Intervalldaten:\tMesspunkt\tZeit\tScherrate\tSchubspannung\tViskosität\tStatus",
                    "Ende der Daten")}[lang]
    lines = list(words[:-1]) + ["\t\t[s]\t[1/s]\t[Pa]\t[Pa·s]\t[]"]
    for k, (x, y) in enumerate(zip(RATES, hb_stress()), 1):
        lines.append("\t".join(["", str(k), _g(10.0 * k, comma), _g(x, comma), _g(y, comma),
                                _g(y / x, comma), "Dy_auto"]))
    return lines + ["", words[-1]]


def german_reversed():
    lines = ["Prüfung: Fließkurve, Carbopol-Lösung 0,2 %", "Temperatur: 20 °C", "",
             "Schubspannung [Pa];Scherrate [1/s];Viskosität [Pa·s]"]
    for x, y in zip(RATES, hb_stress(noise=0.01)):
        lines.append(";".join([_g(y, True), _g(x, True), _g(y / x, True)]))
    return lines


def two_columns(header, xfac=1.0, yfac=1.0, sep=",", comma=False, before=(), after=()):
    lines = list(before) + list(header)
    lines += [sep.join([_g(x * xfac, comma), _g(y * yfac, comma)])
              for x, y in zip(RATES, hb_stress())]
    return lines + list(after)


def symbols():
    lines = ["t [s],τ [Pa],γ̇ [s⁻¹],η [Pa·s]"]
    for k, (x, y) in enumerate(zip(RATES, hb_stress()), 1):
        lines.append(",".join([_g(10.0 * k), _g(y), _g(x), _g(y / x)]))
    return lines


#: file name -> (lines, encoding, line end)
FILES = {
    "hb_antonpaar_utf16.txt": (lambda: antonpaar(comma=True, lang="de"), "utf-16", "\r\n"),
    "hb_antonpaar_utf8.txt": (lambda: antonpaar(comma=False), "utf-8", "\r\n"),
    "hb_german_reversed.csv": (german_reversed, "latin-1", "\r\n"),
    "hb_french.csv": (lambda: two_columns(
        ["Vitesse de cisaillement (1/s);Contrainte de cisaillement (Pa)"], sep=";", comma=True,
        before=["Échantillon : gel de Carbopol", "Température : 20 °C"]), "utf-8-sig", "\n"),
    "hb_symbols.csv": (symbols, "utf-8", "\n"),
    "hb_units_row_paren.txt": (lambda: two_columns(
        ["Shear rate\tShear stress", "(1/s)\t(Pa)"], sep="\t"), "utf-8", "\n"),
    "hb_rate_per_min.csv": (lambda: two_columns(
        ["Shear rate [1/min],Shear stress [Pa]"], xfac=60.0), "utf-8", "\n"),
    "hb_stress_mpa.txt": (lambda: two_columns(
        ["Shear Rate [1/s]\tShear Stress [mPa]"], yfac=1e3, sep="\t",
        after=["End of data: 21 points"]), "utf-8", "\n"),
}


def file_bytes(name):
    """The exact bytes of one file (Python's 'utf-16' codec writes a little-endian BOM here)."""
    make, encoding, end = FILES[name]
    text = end.join(make()) + end
    if encoding == "utf-16":
        return b"\xff\xfe" + text.encode("utf-16-le")
    return text.encode(encoding)


def main():
    for name in FILES:
        with open(os.path.join(HERE, name), "wb") as fh:
            fh.write(file_bytes(name))
        print("wrote", name)


if __name__ == "__main__":
    main()
