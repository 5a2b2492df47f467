"""draw the figures of one or more run folders

For each RUN_DIR (analysed first if it has no summary.json): final_3d.png,
centreline.png, tip_y.png, curvature.png and energy.png; a folder holding a
sweep.csv (columns v, tip_y_mean_last, k_eff) also gets sweep.png. Figures go
into the run folder, or into DIR (DIR/<run folder name>/ with several runs).
"""
from __future__ import annotations


def add_arguments(parser):
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="run folder(s) or a sweep folder")
    parser.add_argument("-o", "--out", metavar="DIR", default=None, help="output folder (default: each run folder)")


def run(args) -> int:
    from pathlib import Path

    from postproc.plots import plot_run

    for d in args.run_dirs:
        out = None
        if args.out is not None:
            out = Path(args.out) if len(args.run_dirs) == 1 else Path(args.out) / Path(d).resolve().name
        for path in plot_run(d, out):
            print(path)
    return 0
