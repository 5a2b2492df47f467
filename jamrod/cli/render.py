"""Render a case file into a LIGGGHTS deck (in.deck + params.json; a bag scene also bag.data + bag.mesh).

    jamrod render CASE [--set key=value]... [-o DIR]
    jamrod render --all            re-render every checked-in deck in decks/<case>/

CASE is a name in cases/ (cases/CASE.toml) or a path to a case file; a sweep
file renders one deck per sweep run under DIR. Without -o, a case renders into
decks/<case>/ when there are no --set overrides, else into ./<case>/.
"""
from __future__ import annotations


def add_arguments(parser) -> None:
    parser.add_argument("case", nargs="?", help="case name (cases/NAME.toml), case file or sweep file")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a case key (TOML value syntax), repeatable")
    parser.add_argument("-o", "--output", metavar="DIR", help="folder to write in.deck and params.json (and a bag's files) into")
    parser.add_argument("--all", action="store_true", help="re-render every case into decks/<case>/")


def run(args) -> int:
    from pathlib import Path

    from ..case import cases
    from ..deck import scene as decks
    from ..run import sweeps
    from jamcommon.run_folder import RunFolder
    from jamcommon.errors import UserError

    if args.all:
        if args.case or args.overrides or args.output:
            raise UserError("--all re-renders the checked-in decks: give no CASE, --set or -o with it")
        for path in decks.render_all():
            print(f"wrote {path}")
        return 0
    if not args.case:
        raise UserError("give a CASE (or --all)")
    overrides = dict(cases.parse_override(s) for s in args.overrides)
    if sweeps.is_sweep_file(args.case):
        out = Path(args.output or sweeps.sweep_name(args.case))
        for point in sweeps.sweep_points(args.case, overrides):
            deck = decks.write_case(point.params, out / point.name)
            print(f"wrote {deck}")
        return 0
    p = cases.load_case(args.case, overrides)
    if args.output:
        out = Path(args.output)
    elif overrides:
        out = Path(p["case"])
    else:
        out = decks.checked_in_dir(p["case"])
    folder = RunFolder(decks.write_case(p, out).parent)
    written = folder.existing((RunFolder.DECK, RunFolder.PARAMS, RunFolder.BAG_DATA, RunFolder.BAG_MESH,
                               RunFolder.SLEEVE_DATA))
    print("wrote " + ", ".join(str(folder.path(name)) for name in written))
    return 0
