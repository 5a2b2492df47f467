"""Convergence of the membrane probe with the core's discretisation, the time step and the packing seed.

    .venv/bin/python studies/membrane_convergence.py [-j 2] [--reuse] [--only TAG,...] [--list]
                                                   [--set KEY=VALUE ... --label NAME]

The probe (cases/3d_membrane_unjammed.toml and 3d_membrane_jammed.toml) with beads on the core's
smooth surface (core_surface = "smooth", fix core/contact) and Hertz-Mindlin contacts from the
materials of cases/defaults.toml (contact_law = "hertz"). Each point runs both levels and, for the
tangent stiffness, each with its twin load F + dF (4 runs):

    tip deflection        tip y before the load (mean over the 0.2 s before tip_force_start, thermo)
                          minus tip_y_mean_last at F (mean over the last keff_window of the run), m:
                          a jammed sleeve can pre-bend the core while it settles
    secant stiffening     tip deflection unjammed / jammed
    tangent stiffening    k_eff(jammed) / k_eff(unjammed), k_eff = dF / d(tip) from the twins

Points: n_core 21, 41, 81; dt, dt/2, dt/4 of the case's step (81 nodes: the largest step the
chain's zig-zag mode allows, 0.25 of its critical step, and its half); packing seeds 1, 2, 3. The
list is ordered by what it tells (n_core 21 vs 41, dt vs dt/2, two seeds first), so an
interrupted study still answers the main questions. Results: results/membrane_convergence.json
(every run's tip and the points' ratios), a table on stdout (the docs' table: docs/membrane.md,
"Convergence").

--set changes the probe for every run (e.g. the dense sleeve: --set beads_per_node=7 --set
sleeve_rings=21 --label dense7); --label prefixes its points' tags and runs.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from jamrod.case import cases, stability  # noqa: E402
from jamrod.run import runner  # noqa: E402
from postproc import analysis  # noqa: E402
from postproc.log import read_log  # noqa: E402

OUT = ROOT / "runs" / "membrane_convergence"
RESULTS = ROOT / "results" / "membrane_convergence.json"
LEVELS = {"jammed": "3d_membrane_jammed", "unjammed": "3d_membrane_unjammed"}
SMOOTH = {"core_surface": "smooth", "contact_law": "hertz"}


def base_dt(n_core: int) -> float:
    """The case's dt, or 0.99 x the largest step the stability check accepts at n_core (81 nodes)."""
    p = cases.load_case(LEVELS["jammed"], dict(SMOOTH, **EXTRA, n_core=n_core))
    limit = p["stability_safety"] * stability.assess(p).dt_crit
    return p["dt"] if p["dt"] <= limit else float(f"{0.99 * limit:.3g}")


EXTRA: dict = {}   # --set values for every run
LABEL = ""


def points() -> list[dict]:
    """(n_core, dt divisor, seed) in the order of what they tell."""
    order = [(21, 1, 1), (41, 1, 1), (21, 2, 1), (21, 1, 2), (41, 1, 2), (21, 2, 2), (41, 2, 1),
             (81, 1, 1), (21, 1, 3), (41, 1, 3), (21, 4, 1), (81, 2, 1), (81, 1, 2), (41, 4, 1), (81, 1, 3)]
    out = []
    for n, div, seed in order:
        dt = base_dt(n) / div
        out.append({"tag": f"{LABEL + '_' if LABEL else ''}n{n}_dt{div}_s{seed}", "n_core": n, "dt_divisor": div,
                    "dt": dt, "seed": seed, "probe": dict(EXTRA)})
    return out


def _job(args):
    tag, case, overrides, reuse = args
    out = OUT / tag
    if reuse and (out / "summary.json").is_file():
        return tag, json.loads((out / "run.json").read_text()).get("status", "ok")
    p = cases.load_case(case, overrides)
    return tag, runner.run_case(p, run_dir=out, quiet=True, plot=False)["status"]


def jobs_of(point: dict, reuse: bool) -> list:
    jobs = []
    for level, case in LEVELS.items():
        ov = dict(SMOOTH, **EXTRA, n_core=point["n_core"], dt=point["dt"], packing_seed=point["seed"])
        p = cases.load_case(case, ov)
        twin = dict(ov, tip_force=[a + b for a, b in zip(p["tip_force"], p["tip_force_delta"])])
        jobs.append((f"{point['tag']}_{level}", case, ov, reuse))
        jobs.append((f"{point['tag']}_{level}_dF", case, twin, reuse))
    return jobs


def _tip_before_load(run_dir: Path) -> float:
    """Mean tip y (m) of the thermo lines within 0.2 s before the tip load starts."""
    params = analysis.load_params(run_dir)
    start = params["tip_force_start"]  # load_params: the flat resolved case
    t = read_log(run_dir / "log.liggghts")[-1]
    time_, tip = t["Time"].to_numpy(), t["tip_y"].to_numpy()
    window = (time_ >= start - 0.2) & (time_ <= start)
    return float(tip[window].mean())


def figures(point: dict) -> dict | None:
    """Tips, k_eff and the ratios of a finished point (None when a run is missing or failed)."""
    out = dict(point)
    for level in LEVELS:
        for suffix in ("", "_dF"):
            run_json = OUT / f"{point['tag']}_{level}{suffix}" / "run.json"
            if not run_json.is_file() or json.loads(run_json.read_text()).get("status") != "ok":
                return None
    try:
        for level in LEVELS:
            d = OUT / f"{point['tag']}_{level}"
            out[f"tip_{level}"] = _tip_before_load(d) - analysis.load_summary(d)["tip_y_mean_last"]
            out[f"keff_{level}"] = analysis.effective_stiffness(d, OUT / f"{point['tag']}_{level}_dF")
    except Exception:  # noqa: BLE001 -- a run that failed or is missing: the point is left out
        return None
    out["secant"] = out["tip_unjammed"] / out["tip_jammed"]
    out["tangent"] = out["keff_jammed"] / out["keff_unjammed"]
    return out


def table(rows: list[dict]) -> str:
    lines = ["| n_core | dt (s) | seed | tip unjammed (mm) | tip jammed (mm) | secant | tangent |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in sorted(rows, key=lambda r: (r["n_core"], -r["dt"], r["seed"])):
        lines.append(f"| {r['n_core']} | {r['dt']:.3g} | {r['seed']} | {1e3 * r['tip_unjammed']:.3f} | "
                     f"{1e3 * r['tip_jammed']:.3f} | {r['secant']:.3f} | {r['tangent']:.3f} |")
    return "\n".join(lines)


def seed_table(rows: list[dict]) -> str:
    """The docs' table: per (n_core, dt) the mean over seeds, with the seeds' min-max beside it."""
    import numpy as np

    groups: dict = {}
    for r in rows:
        groups.setdefault((r["n_core"], r["dt"]), []).append(r)

    def cell(rs, key, scale=1.0, fmt="{:.3f}"):
        v = np.array([scale * r[key] for r in rs])
        if len(v) == 1:
            return fmt.format(v[0])
        return f"{fmt.format(v.mean())} ({fmt.format(v.min())}-{fmt.format(v.max())})"

    lines = ["| n_core | dt (s) | seeds | tip unjammed (mm) | tip jammed (mm) | secant | tangent |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for (n, dt), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], -kv[0][1])):
        seeds = ", ".join(str(r["seed"]) for r in sorted(rs, key=lambda r: r["seed"]))
        lines.append(f"| {n} | {dt:.3g} | {seeds} | {cell(rs, 'tip_unjammed', 1e3, '{:.2f}')} | "
                     f"{cell(rs, 'tip_jammed', 1e3, '{:.2f}')} | {cell(rs, 'secant')} | {cell(rs, 'tangent')} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-j", type=int, default=2, help="parallel runs (default 2)")
    ap.add_argument("--reuse", action="store_true", help="skip runs whose folder has a summary.json")
    ap.add_argument("--only", default="", help="comma-separated point tags (n21_dt1_s1,...)")
    ap.add_argument("--list", action="store_true", help="print the points and exit")
    ap.add_argument("--report", action="store_true", help="no runs: tabulate the points already run")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a case key for every run")
    ap.add_argument("--label", default="", help="prefix of the points' tags (with --set)")
    args = ap.parse_args(argv)
    global LABEL
    EXTRA.update(cases.parse_override(text) for text in args.set)
    LABEL = args.label
    if EXTRA and not LABEL:
        ap.error("--set needs --label (the points' tags must differ from the probe's)")
    pts = points()
    if args.only:
        keep = set(args.only.split(","))
        pts = [p for p in pts if p["tag"] in keep]
    if args.list:
        for p in pts:
            print(p["tag"], p["dt"])
        return 0
    if args.report:  # no runs: the figures of every point whose runs are there
        rows = [r for r in map(figures, pts) if r]
        old = json.loads(RESULTS.read_text()) if RESULTS.is_file() else {"points": []}
        merged = {r2["tag"]: r2 for r2 in old["points"]}
        merged.update({r2["tag"]: r2 for r2 in rows})
        RESULTS.write_text(json.dumps({"smooth": SMOOTH, "points": list(merged.values())}, indent=1) + "\n")
        print(table(rows))
        print(seed_table(rows))
        return 0
    OUT.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    rows = []
    with ProcessPoolExecutor(max_workers=args.j) as pool:
        futures = {}
        for p in pts:
            for job in jobs_of(p, args.reuse):
                futures[pool.submit(_job, job)] = p["tag"]
        pending = {p["tag"]: 4 for p in pts}
        for fut in as_completed(futures):
            tag, status = fut.result()
            point_tag = futures[fut]
            pending[point_tag] -= 1
            print(f"[{time.time() - t0:6.0f} s] {tag}: {status}", flush=True)
            if pending[point_tag] == 0:
                r = figures(next(p for p in pts if p["tag"] == point_tag))
                if r:
                    rows.append(r)
                    print(f"    {point_tag}: secant {r['secant']:.3f}, tangent {r['tangent']:.3f}", flush=True)
                old = json.loads(RESULTS.read_text()) if RESULTS.is_file() else {"points": []}
                merged = {r2["tag"]: r2 for r2 in old["points"]}
                merged.update({r2["tag"]: r2 for r2 in rows})
                RESULTS.write_text(json.dumps({"smooth": SMOOTH, "points": list(merged.values())}, indent=1) + "\n")
    rows = [r for r in rows if r["tag"].startswith(LABEL)]
    print(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
