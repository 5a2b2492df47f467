"""Time step against accuracy for the membrane probe (docs/membrane.md, "Time step"). Not a test.

    .venv/bin/python studies/membrane_timestep.py [-j 2] [--reuse]

Runs 3d_membrane_jammed (v = 1) and its F + dF twin at dt = f x dt_crit (dt_crit of the scene
from jamrod.case.stability: the rolling tangential spring of a sticking bead pair, 2.4e-4 s) for
f = 0.495 (the largest step jamrod accepts), 0.25, the case's own 0.106, 0.05 and the reference
0.025. Prints, side by
side, the tip deflection and k_eff of each against the reference, and the wall time.
Runs in runs/membrane_timestep/; results in results/membrane_timestep.json.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from postproc import analysis  # noqa: E402
from jamrod.case import cases  # noqa: E402
from jamrod.run import runner  # noqa: E402
from jamrod.case import stability  # noqa: E402

OUT = ROOT / "runs" / "membrane_timestep"
RESULTS = ROOT / "results" / "membrane_timestep.json"
CASE = "3d_membrane_jammed"
REFERENCE = 0.025


def _job(args):
    overrides, out, reuse = args
    if reuse and (Path(out) / "summary.json").is_file():
        return json.loads((Path(out) / "run.json").read_text())
    t0 = time.time()
    info = runner.run_case(cases.load_case(CASE, overrides), run_dir=out, quiet=True, plot=False)
    return dict(info, wall_s=time.time() - t0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-j", type=int, default=2)
    ap.add_argument("--reuse", action="store_true")
    args = ap.parse_args(argv)
    base = cases.load_case(CASE)
    dt_crit = stability.assess(base).dt_crit
    own = base["dt"] / dt_crit
    fractions = sorted({0.495, 0.25, round(own, 4), 0.05, REFERENCE}, reverse=True)
    twin = [a + b for a, b in zip(base["tip_force"], base["tip_force_delta"])]
    jobs = []
    for f in fractions:
        for tag, extra in (("", {}), ("_dF", {"tip_force": twin})):
            jobs.append((dict(extra, dt=f * dt_crit), str(OUT / f"f{f:g}{tag}"), args.reuse))
    with ProcessPoolExecutor(max_workers=args.j) as pool:
        infos = list(pool.map(_job, jobs))
    bad = [j[1] for j, i in zip(jobs, infos) if i.get("status") != "ok"]
    if bad:
        print(f"not ok: {bad}")
        return 1
    rows = []
    for f in fractions:
        s = analysis.load_summary(OUT / f"f{f:g}")
        k = analysis.effective_stiffness(OUT / f"f{f:g}", OUT / f"f{f:g}_dF")
        wall = sum(i.get("wall_s", float("nan")) for j, i in zip(jobs, infos) if j[1].startswith(str(OUT / f"f{f:g}")))
        rows.append({"f": f, "dt": f * dt_crit, "tip_y": s["tip_y_mean_last"], "k_eff": k, "wall_s": wall})
    ref = next(r for r in rows if r["f"] == REFERENCE)
    print(f"{CASE}: dt_crit = {dt_crit:.3g} s (case dt = {base['dt']:.3g} s = {own:.3f} dt_crit); "
          f"reference f = {REFERENCE}: tip y {1e3 * ref['tip_y']:.4f} mm, k_eff {ref['k_eff']:.5f} N/m")
    print("| dt / dt_crit | dt (s) | tip y (mm) | tip error | k_eff (N/m) | k_eff error | wall, pair of runs (s) | speed-up vs reference |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['f']:g} | {r['dt']:.3g} | {1e3 * r['tip_y']:.4f} | {r['tip_y'] / ref['tip_y'] - 1:+.2%} | "
              f"{r['k_eff']:.5f} | {r['k_eff'] / ref['k_eff'] - 1:+.2%} | {r['wall_s']:.0f} | "
              f"{ref['wall_s'] / r['wall_s']:.1f}x |")
    RESULTS.write_text(json.dumps({"dt_crit": dt_crit, "rows": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
