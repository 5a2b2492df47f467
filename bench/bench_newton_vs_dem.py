"""Newton solver against the DEM for the same static equilibrium. Not a test.

Runs the `core_only` case (the rod alone, damped to rest over 5 s of simulated
time) through LIGGGHTS and solves the same rod with the Newton solver, then
prints both tips, their distance, and the speed-up, side by side: over the
whole DEM run (process start-up included: MPI_Init alone is ~0.3 s here) and
over LIGGGHTS' time-step loop only. Target: >= 100x.

    .venv/bin/python bench/bench_newton_vs_dem.py [--repeat 3]
"""
from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from postproc import read_dump  # noqa: E402
from jamrod.case import cases  # noqa: E402
from jamrod.run import runner  # noqa: E402
from postproc.newton import solve  # noqa: E402
from postproc.newton.case import problem_from_case  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    p = cases.load_case("core_only")
    tmp = Path(tempfile.mkdtemp(prefix="jamrod-bench-newton-dem-"))
    wall, loop = [], []
    for k in range(args.repeat):
        run_dir = tmp / f"run{k}"
        t0 = time.perf_counter()
        info = runner.run_case(p, run_dir=run_dir, analyze=False, plot=False, quiet=True)
        wall.append(time.perf_counter() - t0)
        if info["status"] != "ok":
            raise SystemExit(f"core_only DEM run failed: {info['message']}")
        loop.append(float(re.search(r"Loop time of ([0-9.eE+-]+)", (run_dir / "log.liggghts").read_text()).group(1)))
    tip_dem = read_dump(tmp / "run0" / "dump.atoms").select(type=1).tip()[-1]

    prob = problem_from_case(p)
    best = float("inf")
    for _ in range(max(5, args.repeat)):
        t0 = time.perf_counter()
        sol = solve(prob.rod, **prob.kwargs)
        best = min(best, time.perf_counter() - t0)
    tip_newton = sol.tip + prob.offset
    print(f"core_only ({p['n_core']} nodes, {p['steps']} steps of {p['dt']:g} s):")
    print(f"  DEM tip    {np.array2string(tip_dem, precision=5)}  run {min(wall):.3f} s "
          f"(time-step loop {min(loop):.4f} s)")
    print(f"  Newton tip {np.array2string(tip_newton, precision=5)}  solve {1e3 * best:.1f} ms, "
          f"{sol.iterations} iterations")
    print(f"  |tip difference| = {1e3 * np.linalg.norm(tip_newton - tip_dem):.3f} mm")
    print(f"  speed-up: {min(wall) / best:.0f}x over the whole DEM run, {min(loop) / best:.1f}x over its "
          "time-step loop alone (target >= 100x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
