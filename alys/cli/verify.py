"""``alys verify``: every predicted exponent beside its measured value."""
from __future__ import annotations

import json
import os
import sys

from alys.io import atomic_write

from .common import UsageError


def add(sub):
    p = sub.add_parser("verify", help="every predicted exponent beside its measured value (the main job)")
    p.add_argument("--quick", action="store_true", help="reduced set, under ~30 s")
    p.add_argument("--no-lattice", action="store_true", help="mean-field rows only")
    p.add_argument("--strict", action="store_true", help="a failing lattice row also fails the exit status")
    p.add_argument("--out", default="alys-verify", help="folder for verify.json, verify.csv and PNGs")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                   help="processes for independent checks (default: up to 2)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args):
    from concurrent.futures import ProcessPoolExecutor
    from numerics.verify.table import verify, write_outputs
    if args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")

    done = []

    def show(row):
        # keep every finished row on disk, so an interrupted run loses nothing
        done.append(row)
        atomic_write(os.path.join(args.out, "verify.partial.json"), {"rows": done})
        if not args.json:
            print(f"  {'PASS' if row['pass'] else 'FAIL'}  {row['prediction']:16s} {row['case']} "
                  f"[{row['method']}, {row['wall_s']:.1f} s]", file=sys.stderr, flush=True)

    if args.workers > 1:
        with ProcessPoolExecutor(args.workers) as pool:
            result = verify(quick=args.quick, lattice=not args.no_lattice, pool=pool, progress=show)
    else:
        result = verify(quick=args.quick, lattice=not args.no_lattice, progress=show)
    written, note = write_outputs(result, args.out)
    partial = os.path.join(args.out, "verify.partial.json")
    if os.path.exists(partial):
        os.remove(partial)
    if args.json:
        print(json.dumps(result.to_json(), indent=1))
    else:
        print(result.table())
        print(f"\nwrote {', '.join(written)}" + (f"\n{note}" if note else ""))
        print(f"{'all mean-field rows pass' if result.ok else 'MEAN-FIELD FAILURE'}; "
              f"{sum(r['pass'] for r in result.rows)}/{len(result.rows)} rows pass; {result.wall_s:.0f} s")
    return 0 if (result.strict_ok if args.strict else result.ok) else 1
