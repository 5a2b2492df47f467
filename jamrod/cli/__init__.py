"""The `jamrod` command line: one module per subcommand (ASE style).

Each module ``jamrod.cli.<name>`` has a docstring whose first line is its
help text, ``add_arguments(parser)`` and ``run(args) -> int``. Modules are
imported only when their subcommand runs, so ``jamrod --help`` stays fast.

``main(argv=None)`` is callable from tests and returns the exit code.
Errors the user can fix (bad input files, bad keys) are raised as
``jamcommon.errors.UserError`` and printed as one line, as is a file that cannot be written or read
(OSError: its path and reason); ``-T`` shows the traceback.
"""
from __future__ import annotations

import argparse
import importlib
import sys

SUBCOMMANDS = [
    ("render", "jamrod.cli.render"),
    ("run", "jamrod.cli.run"),
    ("sweep", "jamrod.cli.sweep"),
    ("analyze", "jamrod.cli.analyze"),
    ("plot", "jamrod.cli.plot"),
    ("compare", "jamrod.cli.compare"),
    ("newton", "jamrod.cli.newton"),
    ("calibrate", "jamrod.cli.calibrate"),
    ("export", "jamrod.cli.export"),
    ("list", "jamrod.cli.listing"),
]

# One-line help for --help without importing every module.
HELP = {
    "render": "render a case file into a LIGGGHTS deck",
    "run": "render, run and analyse a case into runs/<case>/",
    "sweep": "run a family of cases in parallel and aggregate them",
    "analyze": "compute summary.json and CSV tables from a run folder",
    "plot": "draw the figures of one or more run folders",
    "compare": "tabulate and overlay several run folders",
    "newton": "solve a case's core quasi-statically with the Newton solver",
    "calibrate": "fit the effective-stiffness law of the Newton solver to sweep results",
    "export": "write a run folder's dump as ParaView files (VTK, .pvd time series)",
    "list": "list the cases and sweeps with their descriptions",
}


def version() -> str:
    """The installed package's version (its metadata, from pyproject.toml)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("jamrod")
    except PackageNotFoundError:
        return "unknown (not installed: pip install -e .)"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="jamrod", description="jamrod: granular-jamming soft segments on LIGGGHTS")
    parser.add_argument("-T", "--traceback", action="store_true", help="show the full traceback on errors")
    parser.add_argument("--version", action="version", version=f"jamrod {version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, _module in SUBCOMMANDS:
        sub.add_parser(name, help=HELP[name], add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    from jamcommon.errors import UserError

    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    top, rest = parser.parse_known_args(argv)
    if top.command is None:
        parser.print_help()
        return 2
    module = importlib.import_module(dict(SUBCOMMANDS)[top.command])
    sub = argparse.ArgumentParser(prog=f"jamrod {top.command}", description=(module.__doc__ or "").strip())
    module.add_arguments(sub)
    args = sub.parse_args(rest)
    try:
        return int(module.run(args) or 0)
    except UserError as exc:
        if top.traceback:
            raise
        print(f"jamrod {top.command}: error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # a folder that cannot be written or read: the file and the reason, not a traceback
        if top.traceback:
            raise
        where = exc.filename or "a file"
        print(f"jamrod {top.command}: error: {where}: {exc.strerror or exc} (a folder that cannot be written? "
              f"choose another with -o)", file=sys.stderr)
        return 1
