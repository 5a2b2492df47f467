"""fit the effective-stiffness law of the Newton solver to sweep results

    jamrod calibrate SWEEP_CSV [--quantity k_eff|tip_y] [--base-y Y] [-o law.json]

SWEEP_CSV is a vacuum sweep table (runs/<sweep>/sweep.csv, columns v, k_eff,
tip_y_mean_last, ...). Fits EI(v) = EI_core (1 + gain v^exponent) through
k_eff = k0 (1 + gain v^p) (or the tip deflection delta0 / (1 + gain v^p)) and
prints the parameters and the RMS relative fit error. With -o, writes the law as
JSON for `jamrod newton --law`. See docs/newton.md.
"""
from __future__ import annotations


def add_arguments(parser):
    parser.add_argument("csv", metavar="SWEEP_CSV", help="sweep table, e.g. runs/3d_vacuum_sweep/sweep.csv")
    parser.add_argument("--quantity", choices=("k_eff", "tip_y"), default="k_eff",
                        help="fit k_eff (default) or the tip deflection from tip_y_mean_last")
    parser.add_argument("--base-y", type=float, default=0.0, help="clamp height for --quantity tip_y, m")
    parser.add_argument("--fixed-exponent", action="store_true", help="fit the gain only (exponent 1)")
    parser.add_argument("-o", "--out", default=None, metavar="LAW_JSON", help="write the fitted law here")


def run(args) -> int:
    from pathlib import Path

    from jamcommon.errors import UserError
    from jamcommon.jsonio import write_json
    from postproc.newton.stiffness_law import fit_law

    path = Path(args.csv)
    if not path.is_file():
        raise UserError(f"sweep table {path} not found (run `jamrod sweep` first)")
    try:
        fit = fit_law(path, quantity=args.quantity, base_y=args.base_y,
                      fit_exponent=False if args.fixed_exponent else None)
    except ValueError as exc:
        raise UserError(f"{path}: {exc}") from None
    result = fit.to_dict()
    result["source"] = str(path)
    unit = "N/m" if fit.quantity == "k_eff" else "m"
    print(f"EI(v) = EI_core (1 + {fit.law.gain:.4g} v^{fit.law.exponent:.3g}); scale {fit.scale:.4g} {unit}; "
          f"RMS relative fit error {fit.rms_relative_error:.3%} (max {fit.max_relative_error:.3%}, "
          f"{fit.n_points} points" + (f", {fit.n_dropped} rows left out: failed, nan or inf" if fit.n_dropped else "") + ")")
    if fit.rms_relative_error > 0.2:
        print(f"warning: the table does not follow the law (RMS error {fit.rms_relative_error:.0%}). "
              "A tip resting on the ground makes k_eff noise: calibrate from a sweep whose tip hangs free.")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        write_json(args.out, result)
        print(f"-> {args.out}")
    return 0
