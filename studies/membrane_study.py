"""Membrane study (docs/membrane.md): runs the membrane probe scenes and writes the
figures and numbers the docs quote.

    .venv/bin/python studies/membrane_study.py [-j 2] [--reuse]

1. the membrane vacuum sweep (cases/3d_membrane_sweep.toml, k_eff twin runs) -> sweep.csv;
2. the half-jammed scene (cases/3d_membrane_half_jammed.toml) -> curvature with boundary;
3. the scaling check: the jammed/unjammed ratio at the case's scale and with every stress x4
   (pressure, contact and wall stiffness, core modulus, tip loads; damping x2, times /2: an
   exact similarity of m x'' = F(x, x'), see scaled()), run as its own simulations;
4. the pressure scan at v = 1 beyond p_max (ratio against the pressure);
5. the Newton law fitted to sweep.csv -> results/membrane_law.json (used by `jamrod newton`
   for membrane cases), and Newton predictions of the jammed and half-jammed scenes.

21 runs, ~4 min on 2 workers.

Outputs: runs/membrane_study/ (runs), docs/figures/membrane/*.png, results/membrane_results.json.
--reuse skips runs whose folder already has a summary.json.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from postproc import analysis, read_dump  # noqa: E402
from jamrod.case import cases  # noqa: E402
from jamrod.run import runner  # noqa: E402
from jamrod.run import sweeps  # noqa: E402

OUT = ROOT / "runs" / "membrane_study"
FIG = ROOT / "docs" / "figures" / "membrane"
RESULTS = ROOT / "results" / "membrane_results.json"
LAW = ROOT / "results" / "membrane_law.json"  # read by `jamrod newton` (jamrod/paths.py)
SCALE = 4.0


def _twin(p: dict) -> dict:
    return [a + b for a, b in zip(p["tip_force"], p["tip_force_delta"])]


def _job(args):
    case, overrides, out, reuse = args
    if reuse and (Path(out) / "summary.json").is_file():
        return json.loads((Path(out) / "run.json").read_text()).get("status", "ok")
    p = cases.load_case(case, overrides)
    return runner.run_case(p, run_dir=out, quiet=True, plot=False)["status"]


def pair_jobs(tag: str, case: str, overrides: dict, reuse: bool) -> list:
    p = cases.load_case(case, overrides)
    twin = dict(overrides, tip_force=_twin(p))
    return [(case, overrides, str(OUT / tag), reuse), (case, twin, str(OUT / f"{tag}_dF"), reuse)]


def keff(tag: str) -> float:
    return analysis.effective_stiffness(OUT / tag, OUT / f"{tag}_dF")


def scaled(s: float) -> dict:
    """Overrides of the stress similarity by s: forces and stiffnesses x s, damping x sqrt(s),
    times / sqrt(s), masses and lengths unchanged. m x'' = F(x, x') maps onto itself, so the
    scaled run is the same motion in scaled time (up to round-off): what a device at s x the
    pressure, with s x stiffer beads and core, would show (docs/membrane.md, "Scaling")."""
    p = cases.load_case("3d_membrane_unjammed")
    r = s ** 0.5
    out = {k: s * p[k] for k in ("membrane_pressure", "contact_k_base", "membrane_kwall", "core_youngs_modulus")}
    out.update({k: r * p[k] for k in ("bond_damping", "bend_damping", "viscous_damping", "contact_damping_normal",
                                      "contact_damping_tangential", "membrane_cwall")})
    out.update({k: p[k] / r for k in ("dt", "duration", "dump_interval", "vacuum_ramp_time", "tip_force_start",
                                      "tip_force_ramp")})
    out.update({k: [s * c for c in p[k]] for k in ("tip_force", "tip_force_delta")})
    return out


def bead_spread_series(run_dir: Path):
    """(time, max bead distance from the core polyline) over every frame."""
    p = json.loads((run_dir / "params.json").read_text())
    traj = read_dump(analysis.find_dump(run_dir), dt=p["dt"])
    core, beads = traj.select(type=1).positions, traj.select(type=2).positions
    d = np.array([analysis.distance_to_polyline(beads[f], core[f]).max() for f in range(traj.n_frames)])
    return traj.times, d


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-j", type=int, default=2)
    ap.add_argument("--reuse", action="store_true")
    args = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    FIG.mkdir(parents=True, exist_ok=True)
    base = cases.load_case("3d_membrane_unjammed")
    p_max = base["membrane_pressure"]
    sw = sweeps.load_sweep("3d_membrane_sweep")
    levels = [float(v) for v in sw["values"]]
    scan = [round(f * p_max, 6) for f in (1.25, 1.6, 2.5)]  # beyond the sweep's v p_max

    jobs = []
    for v in levels:
        jobs += pair_jobs(f"sweep_v{v:g}", "3d_membrane_unjammed", {"vacuum_level": v}, args.reuse)
    for v in (0.0, 1.0):
        jobs += pair_jobs(f"scale{SCALE:g}_v{v:g}", "3d_membrane_unjammed", dict(scaled(SCALE), vacuum_level=v), args.reuse)
    for pr in scan:
        jobs += pair_jobs(f"scan_p{pr:g}", "3d_membrane_unjammed", {"vacuum_level": 1.0, "membrane_pressure": pr},
                          args.reuse)
    jobs.append(("3d_membrane_half_jammed", {}, str(OUT / "half"), args.reuse))
    t0 = time.time()
    with ProcessPoolExecutor(max_workers=args.j) as pool:
        status = dict(zip([j[2] for j in jobs], pool.map(_job, jobs)))
    bad = {k: v for k, v in status.items() if v != "ok"}
    print(f"{len(jobs)} runs in {time.time() - t0:.0f} s; not ok: {bad or 'none'}")

    # sweep table in the sweeps' format, for fit_law and the docs
    rows = []
    for v in levels:
        s = analysis.load_summary(OUT / f"sweep_v{v:g}")
        rows.append({"v": v, "tip_y_mean_last": s["tip_y_mean_last"], "k_eff": keff(f"sweep_v{v:g}"),
                     "bond_energy_total": (s.get("bond_energy") or {}).get("total"), "status": s["status"]})
    sweep_csv = OUT / "sweep.csv"
    sweeps.write_csv(sweep_csv, rows)
    k = np.array([r["k_eff"] for r in rows])

    from postproc.newton.stiffness_law import fit_law

    fit = fit_law(sweep_csv)  # tangent stiffness k_eff(v): the stiffening figure
    fit_y = fit_law(sweep_csv, quantity="tip_y")  # secant (tip deflection at the probe load): predicts the scenes
    law = dict(fit_y.to_dict(), k_eff_fit=fit.to_dict(), case="3d_membrane_unjammed", p_max_pa=p_max,
               source="runs/membrane_study/sweep.csv (studies/membrane_study.py)",
               note="law: fitted to the tip deflection at the probe load (secant), so `jamrod newton` reproduces "
                    "the membrane scenes' sag; k_eff_fit: the tangent stiffness k_eff(v) of the twin runs")
    LAW.write_text(json.dumps(law, indent=2) + "\n")

    # Newton prediction of the jammed membrane scene with the fitted law (wall time)
    from postproc.newton import StiffnessLaw, solve
    from postproc.newton.case import problem_from_case

    pj = cases.load_case("3d_membrane_jammed")
    prob = problem_from_case(pj, law=StiffnessLaw.load(LAW))
    t1 = time.perf_counter()
    sol = solve(prob.rod, **prob.kwargs)
    newton_ms = 1e3 * (time.perf_counter() - t1)
    newton_tip_y = float((sol.positions + prob.offset)[-1, 1])
    newton_half = problem_from_case(cases.load_case("3d_membrane_half_jammed"), law=StiffnessLaw.load(LAW))
    newton_half_tip_y = float((solve(newton_half.rod, **newton_half.kwargs).positions + newton_half.offset)[-1, 1])
    dem_jammed_tip_y = rows[-1]["tip_y_mean_last"]

    ratio = float(k[-1] / k[0])
    ratio_scaled = keff(f"scale{SCALE:g}_v1") / keff(f"scale{SCALE:g}_v0")
    scan_rows = [{"p_pa": pr, "k_eff": keff(f"scan_p{pr:g}"), "ratio": keff(f"scan_p{pr:g}") / k[0]} for pr in scan]
    scan_rows.append({"p_pa": p_max, "k_eff": float(k[-1]), "ratio": ratio})
    scan_rows.sort(key=lambda r: r["p_pa"])

    # bead confinement over every frame, every level
    rm, rb = base["membrane_radius"], base["bead_radius"]
    spread = {}
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for v in levels:
        t, d = bead_spread_series(OUT / f"sweep_v{v:g}")
        spread[f"{v:g}"] = float(d.max())
        ax.plot(t, d * 1e3, label=f"v = {v:g}")
    ax.axhline((rm - rb) * 1e3, color="k", ls="--", lw=1, label="R_m - r_bead")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("largest bead distance from the core centreline (mm)")
    ax.set_title("Beads stay inside the membrane at every vacuum level")
    ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(FIG / "bead_spread.png", dpi=120)
    plt.close(fig)

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.plot(levels, k / k[0], "o-", label="DEM, twin runs")
    vv = np.linspace(0, 1, 101)
    a1.plot(vv, fit.scale * fit.law.bending_factor(vv) / k[0], "-", lw=1,
            label=f"fit: 1 + {fit.law.gain:.3g} v^{fit.law.exponent:.3g}")
    a1.axhspan(4, 8, color="C2", alpha=0.15, label="experiments 4-8x")
    a1.set_xlabel("vacuum level v (-)")
    a1.set_ylabel("k_eff(v) / k_eff(0)")
    a1.set_title(f"Membrane jamming, p_max = {p_max:g} Pa")
    a1.legend(fontsize="small")
    a2.plot([r["p_pa"] for r in scan_rows], [r["ratio"] for r in scan_rows], "s-", color="C1")
    a2.axhspan(4, 8, color="C2", alpha=0.15)
    a2.axvline(p_max, color="k", ls=":", lw=1)
    a2.set_xlabel("membrane pressure p at v = 1 (Pa)")
    a2.set_ylabel("k_eff / k_eff(unjammed)")
    a2.set_title("Stiffening vs pressure at v = 1")
    fig.tight_layout()
    fig.savefig(FIG / "stiffening.png", dpi=120)
    plt.close(fig)

    from postproc import plots

    for tag in ("half", "sweep_v0", "sweep_v1"):
        analysis.analyze_run(OUT / tag)
    profiles = {tag: analysis.final_curvature(OUT / tag) for tag in ("sweep_v0", "sweep_v1", "half")}
    bx = base["vacuum_boundary_fraction"] * base["core_length"]

    fig, ax = plt.subplots(figsize=(6.5, 4))
    for tag, label in (("sweep_v0", "uniform v = 0"), ("sweep_v1", f"uniform v = 1 ({p_max:g} Pa)"),
                       ("half", "half jammed: x < L/2 v = 0, x >= L/2 v = 1")):
        ax.plot(*profiles[tag], "o-", ms=3, label=label)
    ax.axvline(bx, color="k", ls="--", lw=1, label="soft/stiff boundary (params.json vacuum.boundary_x)")
    ax.set_xlabel("position along the core at rest, x (m)")
    ax.set_ylabel("curvature (1/m)")
    ax.set_title("Curvature along the core, final frame (membrane probe)")
    ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(FIG / "curvature_half.png", dpi=120)
    plt.close(fig)
    fig = plots.plot_final_3d([OUT / "sweep_v1"])
    fig.savefig(FIG / "final_3d_jammed.png", dpi=120, bbox_inches="tight")
    plt.close(fig)

    cu = analysis.load_summary(OUT / "half")
    s_nodes, kap = profiles["half"]
    soft, stiff = kap[s_nodes < bx].mean(), kap[s_nodes >= bx].mean()

    results = {
        "p_max_pa": p_max, "contact_k_base": base["contact_k_base"], "membrane_kwall": base["membrane_kwall"],
        "sweep": rows, "ratio_jammed_unjammed": ratio,
        "scaling": {"factor": SCALE, "ratio_scaled": ratio_scaled, "relative_difference": ratio_scaled / ratio - 1.0},
        "pressure_scan": scan_rows,
        "bead_spread_max_m": spread, "membrane_radius_m": rm, "bead_radius_m": rb,
        "half_jammed": {"curvature_mean_soft_half": float(soft), "curvature_mean_stiff_half": float(stiff),
                        "tip_y_mean_last": cu["tip_y_mean_last"]},
        "law_tip_y": fit_y.to_dict(), "law_k_eff": fit.to_dict(),
        "newton": {"tip_y": newton_tip_y, "dem_tip_y_mean_last": dem_jammed_tip_y, "wall_ms": newton_ms,
                   "half_tip_y": newton_half_tip_y, "dem_half_tip_y_mean_last": cu["tip_y_mean_last"]},
    }
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    print(json.dumps({k: results[k] for k in ("ratio_jammed_unjammed", "scaling", "bead_spread_max_m", "half_jammed",
                                              "newton")}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
