"""How far apart two references are: the noise floor of the speed-accuracy study (docs/tradeoff.md). Not a test.

    .venv/bin/python studies/tradeoff_ensemble.py [-j 2]      (part of `make bench-tradeoff`, ~1 min)

A jammed sleeve is chaotic, so "within 1 % of the reference" needs the reference's own spread.
For each scene of studies/tradeoff.py, at the reference setting (81 nodes, dt = 0.025 dt_crit,
rotation on, 21 rings):

- the same experiment, time step changed by 4e-4 and 8e-4 of itself (round-off-size changes
  of every trajectory, nothing physical): their final tips against the reference;
- the same scene with other packings (packing_seed 2, 3, 4): a repeat of the experiment;
- the presets `fast` and `balanced`, against the reference and against the mean of the
  same-experiment ensemble.

Errors as in tradeoff.py: distance of final tips over the reference's tip displacement.
Runs in runs/tradeoff_study/<scene>/ens_*; prints one table per scene.
"""
from __future__ import annotations

import argparse
import shutil
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import tradeoff  # noqa: E402
from jamrod.case import cases  # noqa: E402
from jamrod.run import runner  # noqa: E402
from jamrod.case import stability  # noqa: E402

DT_CHANGES = (0.0, 4e-4, -4e-4, 8e-4)
SEEDS = (2, 3, 4)


def settings(scene: str) -> list[dict]:
    out = [{"scene": scene, "tag": f"ens_dt{d:+g}", "dt_change": d, "seed": 1} for d in DT_CHANGES]
    out += [{"scene": scene, "tag": f"ens_seed{s}", "dt_change": 0.0, "seed": s} for s in SEEDS]
    out += [{"scene": scene, "tag": f"ens_preset_{name}", "fidelity": name} for name in ("fast", "balanced")]
    return out


def run(setting: dict) -> dict:
    scene = setting["scene"]
    if "fidelity" in setting:
        p = cases.load_case(scene, {"fidelity": setting["fidelity"]})
    else:
        ov = {"n_core": tradeoff.REF["n_core"], "sleeve_rings": tradeoff.RINGS, "packing_seed": setting["seed"]}
        dt_crit = stability.assess(cases.load_case(scene, ov)).dt_crit
        p = cases.load_case(scene, dict(ov, dt=tradeoff.REF["fraction"] * (1.0 + setting["dt_change"]) * dt_crit))
    run_dir = tradeoff.RUNS / scene / setting["tag"]
    if run_dir.exists():
        shutil.rmtree(run_dir)
    info = runner.run_case(p, run_dir=run_dir, quiet=True, plot=False, timeout=1800)
    if info["status"] != "ok":
        raise SystemExit(f"{run_dir}: {info['status']}: {info['message']}")
    return dict(setting, run_dir=run_dir, length=p["core_length"], wall_s=info["wall_s"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-j", type=int, default=2)
    args = ap.parse_args(argv)
    jobs = [s for scene in tradeoff.SCENES for s in settings(scene)]
    with ThreadPoolExecutor(max_workers=args.j) as pool:
        done = list(pool.map(run, jobs))
    for scene in tradeoff.SCENES:
        rows = [r for r in done if r["scene"] == scene]
        res = {r["tag"]: tradeoff.results(r["run_dir"]) for r in rows}
        ref = res["ens_dt+0"]
        length = rows[0]["length"]
        scale = np.linalg.norm(ref["tip"][-1] - np.array([length, 0.0, 0.0]))
        same = [res[f"ens_dt{d:+g}"]["tip"][-1] for d in DT_CHANGES]
        mean = np.mean(same, axis=0)
        print(f"\n{scene}: reference tip {np.round(ref['tip'][-1], 5).tolist()} m, displacement {scale:.4g} m")
        print("| run | tip error vs the reference | vs the same-experiment mean | wall (s) |")
        print("| --- | --- | --- | --- |")
        for r in rows:
            tip = res[r["tag"]]["tip"][-1]
            print(f"| {r['tag']} | {np.linalg.norm(tip - ref['tip'][-1]) / scale:.3f} | "
                  f"{np.linalg.norm(tip - mean) / scale:.3f} | {r['wall_s']:.1f} |")
        spread = max(np.linalg.norm(t - mean) / scale for t in same)
        print(f"same-experiment spread (largest distance from their mean): {spread:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
