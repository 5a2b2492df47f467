"""Benchmark: the whole seed set end to end (five scenes + the 11-point vacuum sweep).

    .venv/bin/python bench/bench_seed_set.py [-j 2] [--out bench/out/seed_set]

Runs 2d_unjammed, 2d_jammed, 3d_unjammed, 3d_jammed, 3d_half_jammed (each with
analysis and figures, as `jamrod run` does) and 3d_vacuum_sweep (22 runs: 11
levels x {F, F + dF}, analysed, with sweep.csv/png) with the default parameters,
`-j` runs at a time, and prints wall-clock time and the share spent inside
LIGGGHTS (sum of the engine subprocess times vs everything else: rendering,
packing, analysis, plots, process start-up). Target: under 60 s on 2 cores.
Results go to --out (default bench/out/seed_set), not runs/.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

SCENES = ["2d_unjammed", "2d_jammed", "3d_unjammed", "3d_jammed", "3d_half_jammed"]
SWEEP = "3d_vacuum_sweep"
TARGET_S = 60.0


def _scene(name: str, out: str) -> dict:
    from jamrod.run import runner

    t0 = time.time()
    info = runner.run_case(name, run_dir=Path(out) / name, quiet=True)
    info["total_s"] = time.time() - t0
    return info


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-j", "--jobs", type=int, default=2)
    ap.add_argument("--out", default=str(REPO / "bench" / "out" / "seed_set"))
    args = ap.parse_args(argv)
    from jamrod.run import engine
    from jamrod.run import sweeps

    engine.find_launcher()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        scene_infos = list(pool.map(_scene, SCENES, [str(out)] * len(SCENES)))
    t_scenes = time.time() - t0
    t1 = time.time()
    csv_path = sweeps.run_sweep(SWEEP, jobs=args.jobs, out_root=out / SWEEP, quiet=True)
    t_sweep = time.time() - t1
    wall = time.time() - t0

    sweep_infos = [json.loads(p.read_text()) for p in sorted((out / SWEEP).glob("*/run.json"))]
    runs = scene_infos + sweep_infos
    engine_s = sum(r.get("wall_s") or 0.0 for r in runs)
    loop_s = sum(r.get("liggghts_loop_s") or 0.0 for r in runs)
    # Process time spent, all workers together: engine share of it.
    busy_s = wall * args.jobs
    print(f"seed set: {len(SCENES)} scenes + {SWEEP} ({len(sweep_infos)} runs) = {len(runs)} LIGGGHTS runs, "
          f"-j {args.jobs}")
    print(f"{'run':<28} {'status':<9} {'particles':>9} {'steps':>6} {'engine s':>9} {'loop s':>8}")
    for r in scene_infos:
        print(f"{r['case']:<28} {r['status']:<9} {r['n_particles']:>9} {r['steps']:>6} "
              f"{r['wall_s']:>9.2f} {r.get('liggghts_loop_s') or 0:>8.2f}")
    ok_sweep = sum(r["status"] == "ok" for r in sweep_infos)
    print(f"{SWEEP + ' (22 runs)':<28} {f'{ok_sweep}/{len(sweep_infos)} ok':<9} {'':>9} {'':>6} "
          f"{sum(r['wall_s'] for r in sweep_infos):>9.2f} {sum(r.get('liggghts_loop_s') or 0 for r in sweep_infos):>8.2f}")
    print(f"wall clock: {wall:.1f} s (scenes {t_scenes:.1f} s, sweep {t_sweep:.1f} s); target < {TARGET_S:.0f} s: "
          f"{'met' if wall < TARGET_S else 'MISSED'}")
    print(f"time in LIGGGHTS subprocesses: {engine_s:.1f} s of {busy_s:.1f} worker-seconds "
          f"({100 * engine_s / busy_s:.0f} %), of which timestep loops {loop_s:.1f} s; "
          f"Python (render, analysis, figures, start-up, idle workers): {busy_s - engine_s:.1f} s "
          f"({100 * (busy_s - engine_s) / busy_s:.0f} %)")
    print(f"sweep table: {csv_path}")
    (out / "bench.json").write_text(json.dumps({"wall_s": wall, "scenes_s": t_scenes, "sweep_s": t_sweep,
                                                "engine_s": engine_s, "loop_s": loop_s, "jobs": args.jobs,
                                                "n_runs": len(runs)}, indent=2) + "\n")
    bad = [r for r in runs if r["status"] != "ok"]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
