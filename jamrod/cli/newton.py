"""solve a case's core quasi-statically with the Newton solver

    jamrod newton CASE [--set key=value]... [--nodes N] [--law law.json] [--json]
                       [--run RUN_DIR] [-o OUT_DIR]
    jamrod newton CASE --section-law LAW.json [--steps-per-phase N] [--set ...] [-o OUT_DIR]

CASE is a case name (cases/<case>.toml) or a path. The core is the case's rod
(same nodes and spacing as the DEM, clamp at the midpoint of the held first edge),
loaded by gravity, the tip force and, with a sleeve, the beads' weight; its
stiffness follows the effective-stiffness law at the case's vacuum levels
(default gain = the case's vacuum_gain; membrane cases: results/membrane_law.json, fitted to the
membrane sweep; `jamrod calibrate` fits one). Writes
OUT_DIR/newton.json and OUT_DIR/newton.png (default OUT_DIR: RUN_DIR, else
runs/<case>). With --run, the DEM core's final frame (RUN_DIR/dump.atoms, core
atoms of type 1) is overlaid and compared node by node. See docs/newton.md.

With --section-law the rod's bending follows a moment-curvature law with hysteresis
(docs/section_law.md) through the case's loading protocol: OUT_DIR/force_deflection.csv
and newton.json with the DEM summary's figures.
"""
from __future__ import annotations

from pathlib import Path

from jamcommon.run_folder import RunFolder

# The stiffness law fitted to the membrane vacuum sweep (`jamrod calibrate
# runs/3d_membrane_sweep/sweep.csv -o results/membrane_law.json`): the default for membrane cases.
from ..paths import MEMBRANE_LAW


def add_arguments(parser):
    parser.add_argument("case", metavar="CASE", help="case name (cases/<case>.toml) or path to a case file")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a case key (TOML value syntax), repeatable")
    parser.add_argument("--nodes", type=int, default=None, help="node count of the Newton rod (default: n_core)")
    parser.add_argument("--law", default=None, metavar="LAW_JSON", help="stiffness law from `jamrod calibrate -o`")
    parser.add_argument("--section-law", default=None, metavar="LAW_JSON",
                        help="moment-curvature section law (docs/section_law.md): solve the case's loading protocol "
                             "with hysteresis; writes force_deflection.csv")
    parser.add_argument("--steps-per-phase", type=int, default=None, metavar="N",
                        help="with --section-law: equilibria per load or unload phase (default 80)")
    parser.add_argument("--no-sleeve-mass", action="store_true", help="do not load the core with the beads' weight")
    parser.add_argument("--json", action="store_true", help="print newton.json to stdout")
    parser.add_argument("--run", default=None, metavar="RUN_DIR", help="DEM run folder to overlay (dump.atoms)")
    parser.add_argument("-o", "--out", default=None, metavar="OUT_DIR", help="output folder")


def load_case_params(case: str, overrides: dict) -> dict:
    """The resolved case (``jamrod.case.cases.load_case``): schema-checked, SI units."""
    from ..case.cases import load_case

    return load_case(case, overrides)


def _dem_core(run_dir: Path):
    """Final-frame DEM core positions ``(n, 3)`` and first-frame ones, or (None, None, message)."""
    from jamcommon.errors import UserError

    dump = RunFolder(run_dir).dump
    if dump is None:
        return None, None, f"no dump.atoms in {run_dir}: overlay skipped"
    try:
        from postproc import read_dump
    except ImportError:
        return None, None, "postproc.read_dump is not available: overlay skipped"
    try:
        core = read_dump(dump).select(type=1)
    except UserError as exc:
        return None, None, f"cannot read {dump}: {exc}; overlay skipped"
    x = core.positions
    return x[-1], x[0], None


def _plot(path: Path, x_newton, x_dem, title: str, ground_y):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 5))
    ax.plot(x_newton[:, 0], x_newton[:, 1], "o-", ms=3, label="Newton (quasi-static)")
    if x_dem is not None:
        ax.plot(x_dem[:, 0], x_dem[:, 1], "s--", ms=3, label="DEM core, final frame")
    ax.plot(x_newton[:2, 0], x_newton[:2, 1], "ks", ms=6, label="held nodes")
    if ground_y is not None:
        ax.axhline(ground_y, color="0.4", lw=1, label="ground")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args) -> int:
    from ..case.cases import parse_override

    params = load_case_params(args.case, dict(parse_override(t) for t in args.set))
    if args.section_law:
        return _run_section_law(args, params)
    return _run_elastic(args, params)


def _run_elastic(args, params) -> int:
    """The elastic rod (the stiffness law) under the case's static loads."""
    import time

    import numpy as np

    from jamcommon import jsonio
    from jamcommon.errors import UserError
    from jamcommon.jsonio import write_json
    from postproc.newton import ConvergenceError, StiffnessLaw, solve
    from postproc.newton.case import problem_from_case

    law = None
    if args.law:
        try:
            law = StiffnessLaw.load(args.law)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise UserError(f"--law {args.law}: not a stiffness-law JSON ({exc})") from None
    elif params.has("membrane") and MEMBRANE_LAW.is_file():
        # membrane scenes: the law fitted to the membrane sweep (docs/membrane.md)
        law = StiffnessLaw.load(MEMBRANE_LAW)
    if args.nodes is not None and args.nodes < 4:
        raise UserError(f"--nodes {args.nodes}: the rod needs at least 4 nodes")
    try:
        prob = problem_from_case(params, law=law, n_nodes=args.nodes, sleeve_mass=not args.no_sleeve_mass)
    except (KeyError, ValueError) as exc:
        raise UserError(f"case {args.case}: cannot build the Newton rod: {exc}") from None
    case = params.get("case", Path(args.case).stem)
    out = Path(args.out) if args.out else Path(args.run) if args.run else Path("runs") / case
    out.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    result = {"case": case, "model": prob.info}
    status = 0
    try:
        sol = solve(prob.rod, **prob.kwargs)
        x = sol.positions + prob.offset
        result.update(sol.to_dict())
        result["tip"] = x[-1].tolist()
        result["tip_y"] = float(x[-1, 1])
    except ConvergenceError as exc:
        sol, x = None, exc.positions + prob.offset
        result.update(status="not converged", message=str(exc), load_factor=exc.load_factor,
                      residual_history=exc.residual_history[-20:])
        status = 1
    result["wall_time_s"] = time.perf_counter() - t0
    result["frame"] = "DEM frame: node k of the undeformed core at x = k * dx_dem; clamp at x = dx_dem / 2"

    x_dem = None
    if args.run:
        x_dem, x_dem0, msg = _dem_core(Path(args.run))
        if msg:
            print(f"jamrod newton: {msg}")
            result["dem"] = {"overlay": msg}
        else:
            dem = {"source": str(RunFolder(args.run).dump), "tip": x_dem[-1].tolist()}
            if len(x_dem) == len(x) and sol is not None:
                d = np.linalg.norm(x_dem - x, axis=1)
                dem.update(tip_distance=float(d[-1]), max_node_distance=float(d.max()),
                           tip_y_difference=float(x[-1, 1] - x_dem[-1, 1]))
            else:
                dem["note"] = f"DEM core has {len(x_dem)} nodes, Newton rod {len(x)}: no node-by-node comparison"
            result["dem"] = dem

    write_json(out / RunFolder.NEWTON, result)
    title = f"{case}: Newton" + (" (NOT converged)" if status else f", tip y = {x[-1, 1]:.4g} m")
    _plot(out / RunFolder.NEWTON_FIGURE, x, x_dem, title, prob.info["ground_y"])
    if args.json:
        print(jsonio.dumps(result), end="")
    elif status:
        print(f"jamrod newton: {case}: not converged: {result['message']} -> {out}/newton.json")
    else:
        extra = ""
        if "tip_distance" in result.get("dem", {}):
            extra = f", DEM tip {result['dem']['tip'][1]:.4g} m (distance {result['dem']['tip_distance']:.3g} m)"
        print(f"{case}: tip ({x[-1, 0]:.4g}, {x[-1, 1]:.4g}, {x[-1, 2]:.4g}) m, {sol.iterations} iterations, "
              f"residual {sol.residual:.2g}, energy {sol.energy:.4g} J{extra} -> {out}/newton.json")
    return status


def _run_section_law(args, params) -> int:
    """``--section-law``: the case's protocol on the rod with the law (postproc.newton.section_report)."""
    from jamcommon.errors import UserError
    from jamcommon.jsonio import dumps
    from postproc.newton import SectionLaw
    from postproc.newton.case import section_problem_from_case
    from postproc.newton.section_report import solve_and_report

    if args.law:
        raise UserError("--law and --section-law: give one (--law scales an elastic EI, --section-law replaces it)")
    if args.run:
        raise UserError("--run with --section-law: the DEM overlay compares a static shape; compare "
                        "force_deflection.csv with the DEM run's instead")
    if args.steps_per_phase is not None and args.steps_per_phase < 1:
        raise UserError(f"--steps-per-phase {args.steps_per_phase}: give at least 1")
    if args.nodes is not None and args.nodes < 4:
        raise UserError(f"--nodes {args.nodes}: the rod needs at least 4 nodes")
    law = SectionLaw.load(args.section_law)        # SectionLawError names the file and the key
    try:
        prob = section_problem_from_case(params, law, n_nodes=args.nodes, sleeve_mass=not args.no_sleeve_mass,
                                         steps_per_phase=args.steps_per_phase)
    except (KeyError, ValueError) as exc:
        raise UserError(f"case {args.case}: cannot build the section-law rod: {exc}") from None
    case = params.get("case", Path(args.case).stem)
    out = Path(args.out) if args.out else Path("runs") / case
    try:
        result, status = solve_and_report(prob, law, out, case)
    except ValueError as exc:
        raise UserError(f"case {args.case} with --section-law {args.section_law}: {exc}") from None
    if args.json:
        print(dumps(result), end="")
    elif status:
        print(f"jamrod newton: {case}: not converged: {result['message']} -> {out}/newton.json")
    else:
        figures = " ".join(f"{k} {result[k]:.4g}" for k in ("initial_stiffness_N_per_m", "peak_force_N",
                                                             "residual_deflection_m") if result.get(k) is not None)
        print(f"{case} (section law {args.section_law}): tip ({result['tip'][0]:.4g}, {result['tip'][1]:.4g}) m, "
              f"{result['n_samples']} equilibria, {result['iterations']} iterations"
              + (f"; {figures}" if figures else "") + f" -> {out}/newton.json")
    return status
