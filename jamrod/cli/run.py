"""Render, run and analyse one case into runs/<case>/.

    jamrod run CASE [--set key=value]... [--np N] [--force] [-o RUN_DIR]

Before running, the time step is checked against the scene's critical step
(jamrod/case/stability.py); --force runs anyway. An existing run folder is renamed
<folder>.<timestamp>, never overwritten. Exit code 0 only when the run is ok.
"""
from __future__ import annotations


def add_arguments(parser) -> None:
    parser.add_argument("case", help="case name (cases/NAME.toml) or case file")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a case key (TOML value syntax), repeatable")
    parser.add_argument("--np", type=int, default=1, help="MPI ranks (mpirun -np N)")
    parser.add_argument("--force", action="store_true", help="run even above the stability limit")
    parser.add_argument("-o", "--output", metavar="RUN_DIR", help="run folder (default runs/<case>)")
    parser.add_argument("--var", dest="variables", action="append", default=[], metavar="NAME=VALUE",
                        help="pass -var NAME VALUE to LIGGGHTS (e.g. steps=200), repeatable")


def run(args) -> int:
    from ..case import cases
    from ..run import runner
    from postproc.errors import UserError

    if args.np < 1:
        raise UserError(f"--np {args.np}: need at least 1 rank")
    overrides = dict(cases.parse_override(s) for s in args.overrides)
    variables = {}
    for s in args.variables:
        if "=" not in s:
            raise UserError(f"--var {s!r}: expected NAME=VALUE")
        k, v = s.split("=", 1)
        variables[k.strip()] = v.strip()
    info = runner.run_case(args.case, overrides, np=args.np, force=args.force, run_dir=args.output,
                           variables=variables or None)
    return 0 if info["status"] == "ok" else 1
