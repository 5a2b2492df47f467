"""Each quasi-static fast case against its fully dynamic case, run back to back. Not a test.

Pairs (docs/tradeoff.md, "The membrane probe" and "The bag probe"):
  3d_membrane_smooth_jammed    / 3d_membrane_smooth_jammed_fast    settled tip (tip_y_mean_last)
  3d_membrane_smooth_unjammed  / 3d_membrane_smooth_unjammed_fast  settled tip
  bag_v1                       / 3d_bag_probe_fast (with --bag)     k0, k_sec, yield force
bag_v1 is the fast case's reference: 3d_bag_probe at v = 1 and 7.5 mm/s, read every 40 steps
(studies/bag_probe_study.py's point, 98,000 steps).

Each pair runs dynamic then fast, REPEAT times in turn, through jamrod.run.runner.run_case (the same
path as `jamrod run`: start-up, analysis included in the whole run, figures off). Printed side by
side: the steps done, LIGGGHTS' loop time and the whole run's wall time (run.json wall_s) of each, their
ratios (best of REPEAT each), and each figure's relative difference (fast / dynamic - 1). The figures
are deterministic, so one run of each gives them; the times are the machine's, so quote them with the
1-minute load printed beside them. The bag pair takes ~4.5 min a repeat on an idle core (loops of 179 and 83 s), the membrane pairs ~40 s.

    .venv/bin/python bench/bench_fast_cases.py [--repeat 2] [--bag] [--keep DIR]
"""
from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "studies"))  # the bag probe's points

from bag_probe_study import POINTS, reading  # noqa: E402
from jamrod.run import runner  # noqa: E402
from postproc.analysis import analyze_run  # noqa: E402
from postproc.log import loop_steps  # noqa: E402  (a settled or peak-ended run stops before its plan)

MEMBRANE_FIGURES = ("tip_y_mean_last",)
BAG_FIGURES = ("initial_stiffness_N_per_m", "secant_stiffness_N_per_m", "yield_force_N")


def membrane_pairs() -> list[tuple]:
    """(label, dynamic case, its overrides, fast case, figures, force) of the membrane probes."""
    return [(c, c, {}, f"{c}_fast", MEMBRANE_FIGURES, False)
            for c in ("3d_membrane_smooth_jammed", "3d_membrane_smooth_unjammed")]


def bag_pair() -> tuple:
    """The bag probe's pair, run with force as studies/bag_probe_study.py runs bag_v1: the rate check bounds the
    push by the unjammed segment's first mode (docs/tradeoff.md, "The bag probe")."""
    case, overrides = POINTS["bag_v1"]
    return ("bag_v1", case, dict(overrides, thermo_count=reading("bag_v1")["thermo_count"]), "3d_bag_probe_fast",
            BAG_FIGURES, True)


def load_1min() -> float | None:
    p = Path("/proc/loadavg")
    return float(p.read_text().split()[0]) if p.exists() else None


def run_one(case: str, overrides: dict, run_dir: Path, force: bool = False) -> dict:
    if run_dir.exists():
        shutil.rmtree(run_dir)
    load = load_1min()
    info = runner.run_case(case, overrides=overrides, run_dir=run_dir, quiet=True, plot=False, timeout=7200,
                           force=force)
    if info["status"] != "ok":
        raise SystemExit(f"bench_fast_cases: {case} ended {info['status']}: {info['message']}")
    return {"loop_s": info.get("liggghts_loop_s"), "wall_s": info["wall_s"], "steps": loop_steps(run_dir / "log.liggghts"),
            "load": load, "summary": analyze_run(run_dir, write=False)}


def bench_pair(dynamic: str, case: str, overrides: dict, fast: str, figures: tuple, force: bool, repeat: int,
               work: Path) -> None:
    runs: dict[str, list[dict]] = {dynamic: [], fast: []}
    for k in range(repeat):
        for label, name, over in ((dynamic, case, overrides), (fast, fast, {})):
            r = run_one(name, over, work / f"{label}.{k}", force)
            runs[label].append(r)
            print(f"  run {k + 1} {label}: {r['steps']} steps, loop {r['loop_s']:.2f} s, whole run "
                  f"{r['wall_s']:.2f} s, load {r['load']}", flush=True)
    best = {c: (min(r["loop_s"] for r in rs), min(r["wall_s"] for r in rs)) for c, rs in runs.items()}
    d, f = runs[dynamic][0], runs[fast][0]
    print(f"\n{'case':34s} {'steps':>8s} {'loop s':>8s} {'whole s':>8s}")
    for c in (dynamic, fast):
        print(f"{c:34s} {runs[c][0]['steps']:8d} {best[c][0]:8.2f} {best[c][1]:8.2f}")
    print(f"fast / dynamic: {d['steps'] / f['steps']:.2f}x fewer steps, loop {best[dynamic][0] / best[fast][0]:.2f}x, "
          f"whole run {best[dynamic][1] / best[fast][1]:.2f}x (target >= 10x)")
    for name in figures:
        a, b = d["summary"].get(name), f["summary"].get(name)
        if a is None or b is None:
            print(f"  {name}: dynamic {a}, fast {b} (not defined in one of them)")
            continue
        print(f"  {name}: dynamic {a:.6g}, fast {b:.6g}, difference {100 * (b / a - 1):+.2f} % (target within 2 %"
              " or the reference's noise floor, docs/tradeoff.md)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2, help="runs of each case, in turn; the best times kept (2)")
    ap.add_argument("--bag", action="store_true", help="also the bag probe pair (~4.5 min a repeat)")
    ap.add_argument("--keep", type=Path, default=None, help="run folders here (default: a temporary folder)")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        raise SystemExit(f"bench_fast_cases: --repeat {args.repeat}: needs at least 1")
    with tempfile.TemporaryDirectory(prefix="bench_fast_") as tmp:
        work = args.keep or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        pairs = membrane_pairs() + ([bag_pair()] if args.bag else [])
        for dynamic, case, overrides, fast, figures, force in pairs:
            print(f"\n{fast} against {dynamic} ({case} {overrides or ''})", flush=True)
            bench_pair(dynamic, case, overrides, fast, figures, force, args.repeat, work)
    return 0


if __name__ == "__main__":
    sys.exit(main())
