"""Run a sweep (a sweep file, or the vacuum sweep of a case) in parallel and aggregate it.

    jamrod sweep CASE_OR_SWEEPFILE [-j N] [--set key=value]... [--force] [-o DIR] [--resume]
    jamrod sweep CASE_OR_SWEEPFILE --emit slurm|commands DIR [--np N] [--set ...] [--var ...]
    jamrod sweep CASE_OR_SWEEPFILE --collect DIR [--set ...]

Runs land in runs/<sweep>/<key>-<value>[_dF]/; the table runs/<sweep>/sweep.csv has
columns v, tip_y_mean_last, k_eff, bond_energy_total, status, and sweep.png plots it.
k_eff = |dF| / |tip_y_mean_last(F + dF) - tip_y_mean_last(F)| from twin runs at tip
force F and F + dF (dF = tip_force_delta). A failed point is recorded; the rest run.

--resume goes on with a killed sweep: points that finished ok are kept (not rerun), the
others continue from their restart files or start again. --emit writes the points as run
folders in DIR and a Slurm job-array script (sweep.slurm) or a command list (commands.txt,
one `jamrod run ... --resume FOLDER` line per point) to run elsewhere; --collect DIR then
writes DIR/sweep.csv from what finished and lists what did not (exit code 1 until all are ok).
"""
from __future__ import annotations


def add_arguments(parser) -> None:
    parser.add_argument("sweep", metavar="CASE_OR_SWEEPFILE",
                        help="sweep file (cases/NAME.toml with a 'sweep' key) or a case (vacuum sweep of it)")
    parser.add_argument("-j", "--jobs", type=int, default=1, help="runs at a time (worker processes)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a case key for every point, repeatable")
    parser.add_argument("--var", dest="variables", action="append", default=[], metavar="NAME=VALUE",
                        help="pass -var NAME VALUE to LIGGGHTS in every run (e.g. steps=200), repeatable")
    parser.add_argument("--force", action="store_true", help="run points even above the stability limit")
    parser.add_argument("-o", "--output", metavar="DIR", help="sweep folder (default runs/<sweep>)")
    parser.add_argument("--resume", action="store_true",
                        help="go on with the sweep folder: keep ok points, resume or rerun the others")
    parser.add_argument("--emit", nargs=2, metavar=("slurm|commands", "DIR"),
                        help="write the points as run folders and a Slurm array script or a command list")
    parser.add_argument("--np", type=int, default=1, help="MPI ranks per run (--emit)")
    parser.add_argument("--collect", metavar="DIR", help="aggregate the runs in DIR into DIR/sweep.csv")


def _print_table(csv_path) -> list[dict]:
    import csv

    with open(csv_path) as fh:
        rows = list(csv.DictReader(fh))
    print(f"{'v':>6} {'tip_y_mean_last':>16} {'k_eff':>12} {'bond_energy':>12}  status")
    for r in rows:
        print(f"{r['v']:>6} {r['tip_y_mean_last']:>16} {r['k_eff']:>12} {r['bond_energy_total']:>12}  {r['status']}")
    return rows


def run(args) -> int:
    from ..case import cases
    from .options import parse_variables
    from ..run import sweeps
    from jamcommon.errors import UserError

    if args.jobs < 1:
        raise UserError(f"-j {args.jobs}: need at least 1")
    if args.np < 1:
        raise UserError(f"--np {args.np}: need at least 1 rank")
    modes = [m for m in ("resume", "emit", "collect") if getattr(args, m)]
    if len(modes) > 1:
        raise UserError(f"--{modes[0]} and --{modes[1]}: give one of --resume, --emit, --collect")
    overrides = dict(cases.parse_override(s) for s in args.overrides)
    variables = parse_variables(args.variables)
    if args.emit:
        kind, out_dir = args.emit
        path = sweeps.emit(args.sweep, kind, out_dir, np=args.np, overrides=overrides, force=args.force,
                           variables=variables or None)
        print(f"sweep {args.sweep}: run folders and {path.name} in {path.parent}/")
        if kind == "slurm":
            print(f"  submit: sbatch {path}")
        else:
            print(f"  run, e.g.: xargs -P 2 -d '\\n' -n 1 sh -c < {path}")
        print(f"  then: jamrod sweep {args.sweep} --collect {path.parent}")
        return 0
    if args.collect:
        csv_path, not_done = sweeps.collect(args.sweep, args.collect, overrides=overrides,
                                            variables=variables or None)
        _print_table(csv_path)
        if not_done:
            print(f"{len(not_done)} run(s) not finished ok (the table says so): "
                  + ", ".join(f"{name} ({status})" for name, status in not_done))
            return 1
        print(f"all runs ok; table {csv_path}")
        return 0
    csv_path = sweeps.run_sweep(args.sweep, jobs=args.jobs, overrides=overrides, force=args.force,
                                out_root=args.output, variables=variables or None, resume=args.resume)
    rows = _print_table(csv_path)
    return 0 if all(r["status"] == "ok" for r in rows) else 1
