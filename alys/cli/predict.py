"""``alys predict``: what a fitted model predicts, in Pa, 1/s, s and rad/s.

``alys predict FIT.json --protocol flowcurve|startup|creep|relaxation|saos`` takes the JSON
of ``alys fit FILE --model --json`` (``--sample`` names one of several) and prints the
protocol's prediction with its units (:func:`alys.predict`). The time-dependent protocols
need ``--modulus G0`` [Pa] or ``--tau T`` [s]: the flow curve fixes only ``G0 tau``.
``--json`` prints the columns, ``units``, ``parameters`` and ``provenance``.
"""
from __future__ import annotations

from .common import emit, floats, format_table, quantity_option, real, save_plot


def add(sub):
    p = sub.add_parser("predict", help="predictions of a fitted model in physical units (startup, creep, SAOS ...)")
    p.add_argument("fit", help="JSON of 'alys fit FILE --model --json'")
    p.add_argument("--protocol", required=True, choices=["flowcurve", "startup", "creep", "relaxation", "saos"])
    p.add_argument("--sample", default=None, help="the sample of the fit file, when it holds several")
    p.add_argument("--modulus", type=real("--modulus", 0, lo_open=True), default=None, metavar="G0",
                   help="G0 measured under flow [Pa] (or --tau): splits the fitted G0 tau")
    p.add_argument("--tau", type=real("--tau", 0, lo_open=True), default=None, metavar="T",
                   help="time of plastic events [s] (or --modulus)")
    quantity_option(p, "shear_rate", nargs="+", default=None, metavar="GAMMADOT",
                    help="[1/s]: flowcurve rates; startup's imposed rate; the steady state relaxation starts from")
    quantity_option(p, "stress", type=real("--stress", 0, lo_open=True), default=None, help="[Pa]: creep's imposed stress")
    quantity_option(p, "duration", type=real("--duration", 0, lo_open=True), default=None,
                    help="[s]: of startup, creep and relaxation (default 100 tau)")
    quantity_option(p, "omega", nargs="+", default=None, help="[rad/s]: the frequencies of saos")
    p.add_argument("--initial", default="unstressed", choices=["unstressed", "quench"],
                   help="start of startup and creep (default unstressed: a fresh sample)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--plot", metavar="FILE", default=None, help="draw the prediction to FILE (.png, .pdf, .svg)")
    p.set_defaults(func=run)


def run(args):
    from alys.numerics.fitting.predict import predict
    rates = None if args.shear_rate is None else floats(args.shear_rate, "--shear-rate", lo=0, lo_open=True)
    if rates is not None and args.protocol != "flowcurve":
        rates = rates[0] if len(rates) == 1 else rates
    omega = None if args.omega is None else floats(args.omega, "--omega", lo=0, lo_open=True)
    result = predict(args.fit, args.protocol, sample=args.sample, modulus=args.modulus, tau=args.tau,
                     shear_rate=rates, stress=args.stress, duration=args.duration, omega=omega,
                     initial=args.initial)
    rows, cols = result.records(), result.columns()
    pars = result.parameters
    split = (f"G0 = {pars['G0']:.4g} Pa, tau = {pars['tau']:.4g} s" if args.modulus or args.tau
             else f"G0 tau = {pars['G0tau']:.4g} Pa s")
    head = (f"# {args.protocol} predicted by the fit in {args.fit}: sigma_c = {pars['sigma_c']:.4g} Pa, {split}"
            + (f"\n# {result.message}" if result.message else "")
            + "\n# units: " + ", ".join(f"{k} [{u}]" for k, u in result.units.items()))
    if args.plot:
        save_plot(result.plot, args.plot)
    emit(args, {"points": rows, "units": result.units, "parameters": pars}, head + "\n" + format_table(rows, cols),
         provenance=result.provenance())
    return 0
