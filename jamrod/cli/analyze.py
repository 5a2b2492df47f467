"""compute summary.json and CSV tables from a run folder

Reads RUN_DIR/params.json, run.json (if present), dump.atoms(.gz) and
log.liggghts; writes summary.json, tip.csv, energy.csv, curvature.csv and
centreline.csv into the folder and prints the main figures of merit.
See docs/postproc.md for the schema.
"""
from __future__ import annotations


def add_arguments(parser):
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="run folder(s), e.g. runs/3d_jammed")
    parser.add_argument("--json", action="store_true", help="print the whole summary.json instead of one line")


def _fmt(v, spec=".4g"):
    return "-" if v is None else format(v, spec)


def run(args) -> int:
    import json

    from postproc.analysis import analyze_run

    worst = 0
    for d in args.run_dirs:
        s = analyze_run(d)
        if args.json:
            print(json.dumps(s, indent=2))
            continue
        be = s.get("bond_energy") or {}
        spread = s.get("bead_spread") or {}
        print(f"{s['case']}: status {s['status']}, {s['n_frames']} frames, "
              f"tip_y_mean_last {_fmt(s['tip_y_mean_last'])} m, tip_y_min {_fmt(s['tip_y_min'])} m, "
              f"bond energy {_fmt(be.get('total'))} J, curvature_max {_fmt(s['curvature_max'])} 1/m, "
              f"bead spread {_fmt(spread.get('mean'))} m -> {d}/summary.json")
    return worst
