"""tabulate and overlay several run folders

Prints one row per RUN_DIR (case, status, mean tip y over the last quarter,
lowest tip y, final bond energy, peak curvature, bead spread) and writes the
overlaid figures final_3d.png, centreline.png, tip_y.png, curvature.png and
bond_energy.png into DIR (default: <parent of the first run>/compare).
With --stiffness and exactly two runs differing in tip load, also prints
k_eff = |dF_y| / |d tip_y_mean_last| (N/m).
"""
from __future__ import annotations

COLUMNS = [("case", "case", None), ("status", "status", None),
           ("tip_y_mean_last", "tip_y_last (m)", ".4g"), ("tip_y_min", "tip_y_min (m)", ".4g"),
           ("bond_energy.total", "E_bond (J)", ".3e"), ("bond_energy.bend", "E_bend (J)", ".3e"),
           ("curvature_max", "kappa_max (1/m)", ".4g"), ("bead_spread.mean", "spread (m)", ".4g"),
           ("wall_s", "wall (s)", ".3g")]


def add_arguments(parser):
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="run folders to compare")
    parser.add_argument("-o", "--out", metavar="DIR", default=None,
                        help="folder for the figures (default: <parent of the first RUN_DIR>/compare)")
    parser.add_argument("--no-plots", action="store_true", help="only print the table")
    parser.add_argument("--stiffness", action="store_true", help="with two runs: print k_eff from their tip loads")


def _get(summary, dotted):
    v = summary
    for part in dotted.split("."):
        v = v.get(part) if isinstance(v, dict) else None
    return v


def table(summaries) -> str:
    """The comparison table as text, one row per summary."""
    rows = [[h for _, h, _ in COLUMNS]]
    for s in summaries:
        row = []
        for key, _, spec in COLUMNS:
            v = _get(s, key)
            row.append("-" if v is None else (format(v, spec) if spec else str(v)))
        rows.append(row)
    widths = [max(len(r[j]) for r in rows) for j in range(len(COLUMNS))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows)


def run(args) -> int:
    from pathlib import Path

    from postproc.analysis import effective_stiffness, load_summary
    from jamcommon.errors import UserError

    summaries = [load_summary(d) for d in args.run_dirs]
    print(table(summaries))
    if args.stiffness:
        if len(args.run_dirs) != 2:
            raise UserError("--stiffness needs exactly two run folders (low and high tip load)")
        k = effective_stiffness(*args.run_dirs)
        print(f"k_eff = {k:.6g} N/m")
    if not args.no_plots:
        from postproc.plots import plot_compare

        out = Path(args.out) if args.out else Path(args.run_dirs[0]).resolve().parent / "compare"
        for path in plot_compare(args.run_dirs, out):
            print(path)
    return 0
