"""``alys transient``: time-dependent eq. (1) of a mean-field model (alys.numerics.transient).

Protocols: ``startup`` (imposed ``--Sigma`` or ``--gammadot`` for ``--t-end``), ``creep``
(imposed ``--sigma``), ``relaxation`` (after cessation, or after ``--strain``), ``saos``
(``--omega W1 W2 ...`` around ``--around-Sigma`` or an arrested state) and ``laos``
(``--gamma0``, one ``--omega``). ``--initial`` is ``steady:S``, ``rest:S`` or ``quench``.
``--json`` prints the whole result (arrays ``t``, ``sigma_M``, ``D``, ``Gamma``, ``strain``,
``gammadot``, ... and ``final``, ``overshoot``, ``error_estimate``, ``arrested``,
``fluidisation_time``; for saos ``omega``, ``G_storage``, ``G_loss``) with its provenance;
``--out FILE`` writes it atomically (CSV of the columns when FILE ends in ``.csv``).
"""
from __future__ import annotations

from .common import UsageError, build_model, emit, floats, format_table, integer, model_args, real

PROTOCOLS = ("startup", "creep", "relaxation", "saos", "laos")


def add(sub):
    p = sub.add_parser("transient", help="transient dynamics: startup, creep, relaxation, saos, laos")
    model_args(p)
    p.add_argument("--protocol", required=True, choices=PROTOCOLS, help="the protocol")
    rate = p.add_mutually_exclusive_group()
    rate.add_argument("--Sigma", type=real("--Sigma"), default=None,
                      help="startup: imposed Sigma = G0*gammadot*tau (!= 0; = gammadot in reduced units)")
    rate.add_argument("--gammadot", type=real("--gammadot"), default=None, help="startup: imposed shear rate (!= 0)")
    p.add_argument("--sigma", type=real("--sigma", 0, lo_open=True), default=None, help="creep: imposed stress (> 0)")
    p.add_argument("--t-end", type=real("--t-end", 0, lo_open=True), default=None,
                   help="duration (> 0), units of tau0")
    p.add_argument("--initial", default=None,
                   help="initial state: steady:S, rest:S or quench (default quench; relaxation: steady:0.01)")
    p.add_argument("--strain", type=real("--strain"), default=None, help="relaxation: step strain at t = 0")
    p.add_argument("--omega", nargs="+", default=None, help="saos: frequencies (> 0); laos: one frequency")
    p.add_argument("--around-Sigma", type=real("--around-Sigma", 0, lo_open=True), default=None,
                   help="saos: flowing steady state to oscillate about (default: the arrested rest:0.01)")
    p.add_argument("--gamma0", type=real("--gamma0", 0, lo_open=True), default=None, help="laos: strain amplitude")
    p.add_argument("--Sigma0", type=real("--Sigma0", 0), default=0.0, help="laos: superposed steady Sigma (default 0)")
    p.add_argument("--rtol", type=real("--rtol", 1e-13, 1e-2), default=1e-8,
                   help="time-step tolerance, [1e-13, 1e-2] (default 1e-8)")
    p.add_argument("--nodes", type=integer("--nodes", 2, 256), default=None,
                   help="Gauss-Legendre nodes of a continuous distribution (default 32)")
    p.add_argument("--degree", type=integer("--degree", 4, 16), default=None,
                   help="polynomial degree per element, 4 to 16 (default 8)")
    p.add_argument("--space-error", action="store_true",
                   help="startup: also run at degree - 2 and report error_estimate.sigma")
    p.add_argument("--checkpoint", default=None, help="startup, creep: checkpoint file (.npz) to write / resume")
    p.add_argument("--progress", action="store_true", help="progress bar on stderr")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--out", default=None, help="write the result to FILE (.csv: the columns; else JSON)")
    p.set_defaults(func=run)


def _need(args, *names):
    for name in names:
        if getattr(args, name.lstrip("-").replace("-", "_")) is None:
            raise UsageError(f"--protocol {args.protocol} needs {name}")


def run(args):
    import alys.numerics.transient as tr
    model = build_model(args)
    grid = {} if args.degree is None else {"p": args.degree}
    common = {"nodes": args.nodes, "grid": grid}
    if args.protocol == "startup":
        _need(args, "--t-end")
        if args.Sigma is None and args.gammadot is None:
            raise UsageError("--protocol startup needs --Sigma or --gammadot")
        res = tr.startup(model, gammadot=args.gammadot, Sigma=args.Sigma, t_end=args.t_end,
                         initial=args.initial or "quench", rtol=args.rtol, space_error=args.space_error,
                         checkpoint=args.checkpoint, resume=args.checkpoint is not None,
                         progress=args.progress, **common)
        text = _summary(res, ["final", "overshoot", "steady_error", "error_estimate"])
    elif args.protocol == "creep":
        _need(args, "--sigma", "--t-end")
        res = tr.creep(model, args.sigma, args.t_end, initial=args.initial or "quench", rtol=args.rtol,
                       checkpoint=args.checkpoint, resume=args.checkpoint is not None,
                       progress=args.progress, **common)
        text = _summary(res, ["arrested", "fluidisation_time", "final", "steady_gammadot", "error_estimate"])
    elif args.protocol == "relaxation":
        _need(args, "--t-end")
        res = tr.relaxation(model, args.t_end, initial=args.initial or "steady:0.01", strain=args.strain,
                            rtol=args.rtol, progress=args.progress, **common)
        text = _summary(res, ["final", "t_half", "error_estimate"])
    elif args.protocol == "saos":
        _need(args, "--omega")
        omega = floats(args.omega, "--omega", lo=0, lo_open=True)
        res = tr.saos(model, omega, around_Sigma=args.around_Sigma, around=args.initial or "rest:0.01", **common)
        rows = [{"omega": w, "G_storage": a, "G_loss": b} for w, a, b in zip(res.omega, res.G_storage, res.G_loss)]
        text = f"# {model.key()}  saos around {res.base['state']}\n" + \
            format_table(rows, ["omega", "G_storage", "G_loss"])
    else:
        _need(args, "--gamma0", "--omega")
        if len(args.omega) != 1:
            raise UsageError("--protocol laos takes one --omega")
        omega = floats(args.omega, "--omega", lo=0, lo_open=True)[0]
        res = tr.laos(model, args.gamma0, omega, Sigma0=args.Sigma0, initial=args.initial or "steady:0.01",
                      rtol=max(args.rtol, 1e-10), **common)
        text = _summary(res, ["G1_storage", "G1_loss", "harmonics", "periods", "shooting_iterations",
                              "periodicity_residual"])
    if args.out:
        if args.out.endswith(".csv"):
            res.to_csv(args.out)
        else:
            res.to_json(args.out)
    emit(args, dict(res), text, provenance=res.provenance())


def _summary(res, keys):
    lines = [f"# alys transient {res.get('protocol', '')}"]
    for k in keys:
        lines.append(f"{k}: {res.get(k)}")
    return "\n".join(lines)
