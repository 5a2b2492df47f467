"""The original report's scenes with its pure chain and with the real rod: the figures the README compares.

    .venv/bin/python studies/report_comparison.py [-j 2]      (~1 min on 2 cores)

Runs 2d_unjammed, 2d_jammed, 3d_unjammed, 3d_jammed and 3d_half_jammed with the defaults of
cases/defaults.toml (the real rod, bend = true) and with bend = false (the report's pure chain: node 1
pinned, no bending stiffness), and the vacuum sweep 3d_vacuum_sweep (22 runs, the real rod), into
runs/report_comparison/. Writes results/report_comparison.json: per run its status and, at the final
frame (T = 0.4 s in 2-D, 0.3 s in 3-D), the tip's y, the lowest tip y over the run, the largest
curvature, the core's elastic energy (stretch + bend) and the beads' mean and largest distance from the
core's axis; for the sweep, tip_y_mean_last and k_eff at every level. studies/tables.py builds the
README's comparison table from it.
"""
from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from jamrod.run import runner, sweeps  # noqa: E402

OUT = ROOT / "runs" / "report_comparison"
RESULTS = ROOT / "results" / "report_comparison.json"
SCENES = ("2d_unjammed", "2d_jammed", "3d_unjammed", "3d_jammed", "3d_half_jammed")
MODELS = {"rod": {}, "chain": {"bend": False}}  # the real rod (defaults) and the report's pure chain


def run_one(job: tuple[str, str]) -> tuple[str, str, dict]:
    scene, model = job
    run_dir = OUT / f"{scene}__{model}"
    info = runner.run_case(scene, overrides=MODELS[model], run_dir=run_dir, plot=False, quiet=True)
    summary = json.loads((run_dir / "summary.json").read_text()) if (run_dir / "summary.json").is_file() else {}
    spread = summary.get("bead_spread") or {}
    return scene, model, {
        "status": info.get("status"),
        "t_final_s": summary.get("t_final"),
        "tip_y_final_m": (summary.get("tip_final") or [None, None])[1],
        "tip_y_min_m": summary.get("tip_y_min"),
        "curvature_max_per_m": summary.get("curvature_max"),
        "bond_energy_total_J": (summary.get("bond_energy") or {}).get("total"),
        "bead_spread_mean_m": spread.get("mean"),
        "bead_spread_max_m": spread.get("max"),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-j", type=int, default=2, help="runs at a time (default 2)")
    args = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    runs: dict = {scene: {} for scene in SCENES}
    with ProcessPoolExecutor(max_workers=max(1, args.j)) as pool:
        for scene, model, row in pool.map(run_one, [(s, m) for s in SCENES for m in MODELS]):
            runs[scene][model] = row
            print(f"{scene} ({model}): {row['status']}", flush=True)
    csv = sweeps.run_sweep("3d_vacuum_sweep", jobs=args.j, out_root=OUT / "3d_vacuum_sweep", plot=False, quiet=True)
    import pandas as pd
    table = pd.read_csv(csv)
    sweep = [{"v": float(r.v), "tip_y_mean_last_m": float(r.tip_y_mean_last), "k_eff_N_per_m": float(r.k_eff),
              "status": r.status} for r in table.itertuples()]
    RESULTS.write_text(json.dumps({"about": __doc__.strip().splitlines()[0], "runs": runs, "sweep": sweep},
                                  indent=1) + "\n")
    print(f"wrote {RESULTS.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
