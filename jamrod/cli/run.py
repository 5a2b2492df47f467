"""Render, run and analyse one case into runs/<case>/.

    jamrod run CASE [--set key=value]... [--np N] [--force] [-o RUN_DIR]
    jamrod run CASE --resume [RUN_DIR]

--resume continues an interrupted run (Ctrl-C, a kill, a time limit) in RUN_DIR (default
runs/<case>[__overrides]) from its last restart file, appending to its dump and log; without
--set/--var it takes the run's own from its run.json, and a case that changed since is refused,
naming the keys. A finished run is left as it is; a run without a restart file starts over.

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
    parser.add_argument("--resume", nargs="?", const=True, default=None, metavar="RUN_DIR",
                        help="continue the interrupted run in RUN_DIR (default: the case's run folder)")


def run(args) -> int:
    from ..case import cases
    from .options import parse_variables
    from ..run import runner
    from jamcommon.errors import UserError

    if args.np < 1:
        raise UserError(f"--np {args.np}: need at least 1 rank")
    overrides = dict(cases.parse_override(s) for s in args.overrides)
    variables = parse_variables(args.variables)
    run_dir = args.output
    if args.resume is not None:
        from ..run import resume

        if isinstance(args.resume, str):
            if args.output and args.output != args.resume:
                raise UserError(f"--resume {args.resume} and -o {args.output}: give the run folder once")
            run_dir = args.resume
        if run_dir is None:
            run_dir = runner.default_run_dir(cases.load_case(args.case, overrides))
        old = resume.read_run_json(run_dir)
        if not args.overrides:
            overrides = dict(old.get("overrides") or {})
        if not args.variables:
            variables = dict(old.get("variables") or {})
    info = runner.run_case(args.case, overrides, np=args.np, force=args.force, run_dir=run_dir,
                           variables=variables or None, resume=args.resume is not None)
    return 0 if info["status"] == "ok" else 1
