"""`make bench`: every benchmark of the project, one after the other (not tests).

Each prints its own ratios measured side by side in one run:
  bench_fixes.py          cost of fix chain/kelvinvoigt (sections too), vacuum/contact and vacuum/membrane in a step
  bench_postproc.py       dump read throughput (MB/s) on a generated ~1 GB dump
  bench_newton.py         Newton solve time for N = 21, 201, 2001
  bench_newton_vs_dem.py  Newton against the DEM core_only run to the same equilibrium
  bench_seed_set.py       the whole seed set (5 scenes + the vacuum sweep) end to end
  bench_core_contact.py   cost of fix core/contact per bead-step against the rest of the step
  bench_restart.py        cost of restart files against the run
  bench_bag_packing.py    bag scene set-up at 1e4 and 1e5 beads: packer, data file, LIGGGHTS read_data
  bench_bag.py            cost of fix membrane/bag per bag node-step against the rest of the step
  bench_lammps_peer.py    the same ~10,100-particle confined sleeve on jamrod and on LAMMPS (BPM core)
  bench_ranks.py          the same 10,155-bead bag scene on 1 and 2 MPI ranks (speed-up of the second rank)
  bench_fast_cases.py     each quasi-static fast case against its dynamic case (membrane probes; the bag probe's too in full)
  bench_launch.py         one-rank launches in three concurrent streams: how many are lost or retried
and finally the analysis of the default 3-D case against its LIGGGHTS run time.

    .venv/bin/python bench/run_all.py [--quick]   (--quick: a 100 MB dump, fewer repeats)
"""
from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH.parent))
sys.path.insert(0, str(BENCH))


def run(script: str, *args: str) -> None:
    print(f"\n===== {script} {' '.join(args)}", flush=True)
    proc = subprocess.run([sys.executable, str(BENCH / script), *args])
    if proc.returncode:
        print(f"({script} exited with {proc.returncode})")


def analysis_vs_simulation(out: Path) -> None:
    """jamrod analyze on the default 3-D case's run against that run's LIGGGHTS time."""
    from bench_postproc import time_analyze
    from jamrod.run import runner

    print("\n===== analysis of 3d_half_jammed against its simulation", flush=True)
    run_dir = out / "3d_half_jammed"
    info = runner.run_case("3d_half_jammed", run_dir=run_dir, analyze=False, plot=False, quiet=True)
    timing = time_analyze(run_dir)
    print(f"  LIGGGHTS run {info['wall_s']:.3f} s; analysis {timing['analyze_s']:.3f} s warm, "
          f"{timing['first_call_s']:.3f} s first call (imports) -> analysis / simulation = "
          f"{timing['analyze_s'] / info['wall_s']:.2f} warm, {timing['first_call_s'] / info['wall_s']:.2f} "
          "first call (target <= 1)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    quick = ["--repeat", "2"] if args.quick else []
    run("bench_fixes.py", *(["--steps", "5000", "--repeat", "2"] if args.quick else []))
    run("bench_postproc.py", *(["--size-mb", "100"] if args.quick else []))
    run("bench_newton.py", *quick)
    run("bench_newton_vs_dem.py", *quick)
    run("bench_section_rod.py", *quick)
    run("bench_seed_set.py")
    run("bench_core_contact.py", *(["--steps", "2000", "--repeat", "2"] if args.quick else []))
    run("bench_restart.py", *(["--repeats", "2"] if args.quick else []))
    run("bench_bag_packing.py", *(["--sizes", "10000"] if args.quick else []))
    run("bench_bag.py", *(["--steps", "400", "--repeat", "1"] if args.quick else ["--device"]))
    run("bench_lammps_peer.py", *(["--repeat", "1", "--isteps", "50"] if args.quick else []))
    run("bench_ranks.py", *(["--steps", "500", "--repeat", "1", "--isteps", "20"] if args.quick else []))
    run("bench_fast_cases.py", *(["--repeat", "1"] if args.quick else ["--bag"]))
    run("bench_launch.py", *(["--launches", "300"] if args.quick else ["--launches", "3000"]))
    analysis_vs_simulation(BENCH / "out" / "analysis")
    return 0


if __name__ == "__main__":
    sys.exit(main())
