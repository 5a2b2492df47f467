"""Run a sweep (a sweep file, or the vacuum sweep of a case) in parallel and aggregate it.

    jamrod sweep CASE_OR_SWEEPFILE [-j N] [--set key=value]... [--force]

Runs land in runs/<sweep>/<key>-<value>[_dF]/; the table runs/<sweep>/sweep.csv has
columns v, tip_y_mean_last, k_eff, bond_energy_total, status, and sweep.png plots it.
k_eff = |dF| / |tip_y_mean_last(F + dF) - tip_y_mean_last(F)| from twin runs at tip
force F and F + dF (dF = tip_force_delta). A failed point is recorded; the rest run.
"""
from __future__ import annotations


def add_arguments(parser) -> None:
    parser.add_argument("sweep", metavar="CASE_OR_SWEEPFILE",
                        help="sweep file (cases/NAME.toml with a 'sweep' key) or a case (vacuum sweep of it)")
    parser.add_argument("-j", "--jobs", type=int, default=1, help="runs at a time (worker processes)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a case key for every point, repeatable")
    parser.add_argument("--force", action="store_true", help="run points even above the stability limit")
    parser.add_argument("-o", "--output", metavar="DIR", help="sweep folder (default runs/<sweep>)")


def run(args) -> int:
    from ..case import cases
    from ..run import sweeps
    from postproc.errors import UserError

    if args.jobs < 1:
        raise UserError(f"-j {args.jobs}: need at least 1")
    overrides = dict(cases.parse_override(s) for s in args.overrides)
    csv_path = sweeps.run_sweep(args.sweep, jobs=args.jobs, overrides=overrides, force=args.force,
                                out_root=args.output)
    import csv

    with open(csv_path) as fh:
        rows = list(csv.DictReader(fh))
    print(f"{'v':>6} {'tip_y_mean_last':>16} {'k_eff':>12} {'bond_energy':>12}  status")
    for r in rows:
        print(f"{r['v']:>6} {r['tip_y_mean_last']:>16} {r['k_eff']:>12} {r['bond_energy_total']:>12}  {r['status']}")
    return 0 if all(r["status"] == "ok" for r in rows) else 1
