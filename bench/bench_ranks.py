"""The same >= 10,000-bead jamrod scene on 1 and on 2 MPI ranks, side by side. Not a test.

Scene: case 3d_bag_jammed with core_length = 0.31 m (`jamrod render 3d_bag_jammed --set
core_length=0.31`): 41 core nodes, 10,155 beads (params.json n_beads; the script stops if a
render gives fewer than 10,000) and 23,309 bag nodes, i.e. 33,505 atoms, with every fix of a bag
run (membrane/bag, core/contact, chain/kelvinvoigt with sections, guard/blowup, restart/verlet)
and its thermo every 200 steps. It runs STEPS steps from the packing (`-var steps`; dump and
restart files pushed past the run's end, so the loop is the physics and the thermo only).

Measured per run: LIGGGHTS' "Loop time" of the run (the time-step loop, no start-up or
read_data), the CPU seconds the ranks used per wall second and rank (1 = the cores to
themselves; less = other processes took a share), the 1-minute load average before the run.
The 1- and 2-rank runs alternate, REPEAT times, and the best loop time of each is kept; the
ratio of the bests is the speed-up of the second rank (target >= 1.8).

What the machine could give: two 1-rank runs started together (no MPI between them) take the
time T_pair each; 2 T_1 / T_pair is the throughput two independent jobs got from the machine at
that moment, the yardstick for the 2-rank speed-up then (which can pass it a little: each rank's
half of the atoms fits the caches better). The script warns when a best run had
less than QUIET_SHARE CPU per wall second and rank, or this bound is below 1.8: the ratio then
measures the machine's load, not the program.

Load-free (with valgrind, --isteps > 0): instructions in the time-step loop (callgrind, collecting
within Verlet::run) of ISTEPS steps, at 1 rank and on each of 2 ranks, without those executed
inside the MPI libraries (libmpi, libopen-pal, Open MPI's mca_* components: polling while a rank
waits, which depends on the load). 1-rank instructions / the busier rank's is the speed-up the
work's split allows: it shows replicated work (O(all atoms) per rank) and imbalance, not the
latency of the synchronisations or the cache.

On a machine other jobs keep busy, --autogroup-nice N (Linux, root; e.g. -20) runs the script in
a session of its own whose scheduling weight is raised (`echo N > /proc/self/autogroup`; the
kernel's autogroups share the cores between sessions, so a plain `nice` does not reach past the
session): the runs then get the cores for their few minutes, at the other jobs' expense.

Usage: .venv/bin/python bench/bench_ranks.py [--steps N] [--repeat R] [--isteps N] [--workdir DIR] [--no-pair]
       [--autogroup-nice N]
"""
from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from jamrod.run import engine  # noqa: E402

CASE = "3d_bag_jammed"
CORE_LENGTH = 0.31          # m: 10,155 beads in the bag's annulus (the case's 0.3 m gives 9,822)
MIN_BEADS = 10_000
QUIET_SHARE = 0.9           # CPU per wall second and rank below which a run shared its cores
TARGET = 1.8
NEVER = 10 ** 9             # steps: dump and restart intervals past any run's end


def render(workdir: Path) -> dict:
    """Render the scene into workdir; its params.json (n_beads, n_core)."""
    cmd = [sys.executable, "-m", "jamrod", "render", CASE, "--set", f"core_length={CORE_LENGTH}", "-o", str(workdir)]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if proc.returncode:
        raise SystemExit(f"render failed ({' '.join(cmd)}):\n{proc.stderr or proc.stdout}")
    params = json.loads((workdir / "params.json").read_text())
    if params["n_beads"] < MIN_BEADS:
        raise SystemExit(f"{workdir}/params.json: n_beads = {params['n_beads']} < {MIN_BEADS}: "
                         f"raise CORE_LENGTH ({CORE_LENGTH} m) in {__file__}")
    return params


def variables(steps: int) -> dict:
    return {"steps": steps, "dump_every": NEVER, "restart_every": NEVER}


def parse(log: Path) -> dict:
    """Loop time, processor grid, atoms per rank (min/max), the loop's Pair/Neigh/Comm/Other seconds."""
    text = log.read_text(errors="replace")
    loops = re.findall(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs", text, re.M)
    if not loops:
        raise SystemExit(f"{log}: no 'Loop time of' line")
    grid = re.findall(r"^\s*(\d+ by \d+ by \d+) MPI processor grid", text, re.M)
    nlocal = re.findall(r"^Nlocal:\s+\S+ ave (\S+) max (\S+) min", text, re.M)
    parts = {name: float(v) for name, v in re.findall(r"^(Pair|Neigh|Comm|Outpt|Other)\s+time \(%\) = (\S+)", text, re.M)}
    return {"loop_s": float(loops[-1][0]), "grid": grid[-1] if grid else "?",
            "nlocal": (float(nlocal[-1][1]), float(nlocal[-1][0])) if nlocal else (0.0, 0.0), **parts}


def run_once(workdir: Path, np_: int, steps: int, log: str = "log.liggghts") -> dict:
    """One run: its parsed log, CPU per wall second and rank, and the load average before it."""
    load = os.getloadavg()[0]
    before, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    proc = engine.run_liggghts("in.deck", workdir, np=np_, variables=variables(steps), log=log)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode:
        raise SystemExit(f"{workdir}: {np_} rank(s): {engine.error_message(workdir, proc, log)}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {**parse(workdir / log), "share": cpu / (wall * np_), "load": load, "cpu_s": cpu, "wall_s": wall}


def run_pair(workdir: Path, steps: int) -> tuple[float, float]:
    """Two 1-rank runs of the deck started together: their loop times (s)."""
    procs = []
    for name in ("a", "b"):
        out = workdir / f"pair_{name}.out"
        procs.append(engine.start_liggghts("in.deck", workdir, out, np=1, variables=variables(steps),
                                           log=f"log.pair_{name}"))
    for p in procs:
        p.wait()
    times = []
    for name, p in zip(("a", "b"), procs):
        if p.returncode:
            raise SystemExit(f"{workdir}: paired 1-rank run {name} failed (see {workdir}/pair_{name}.out)")
        times.append(parse(workdir / f"log.pair_{name}")["loop_s"])
    return times[0], times[1]


MPI_OBJECTS = re.compile(r"\[[^\]]*/(libmpi|libopen-pal|libopen-rte|mca_)[^\]]*\]\s*$")


def loop_instructions(workdir: Path, np_: int, steps: int) -> list[tuple[int, int]] | None:
    """Per rank: (instructions in Verlet::run, of them inside the MPI libraries); None without valgrind."""
    if shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None:
        return None
    for old in workdir.glob("cg.out.*"):
        old.unlink()
    cg = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={workdir}/cg.out.%p", "--collect-atstart=no",
          "--toggle-collect=LAMMPS_NS::Verlet::run(int)"]
    cmd = engine.liggghts_command("in.deck", np=np_, variables=variables(steps), log=None)
    at = cmd.index(str(engine.find_launcher()))  # valgrind runs each rank, under mpirun at 2 ranks
    cmd = cmd[:at] + cg + cmd[at:]
    env = engine.launch_environment(np_)
    proc = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True)
    files = sorted(workdir.glob("cg.out.*"))
    if proc.returncode or len(files) != np_:
        raise SystemExit(f"{workdir}: callgrind at {np_} rank(s) failed:\n{(proc.stderr or proc.stdout)[-800:]}")
    out = []
    for f in files:
        text = subprocess.run(["callgrind_annotate", "--inclusive=no", "--threshold=100", str(f)],
                              capture_output=True, text=True).stdout
        total, mpi = 0, 0
        for line in text.splitlines():
            m = re.match(r"^\s*([0-9,]+) \(\s*[0-9.]+%\)\s+(.*)$", line)
            if not m:
                continue
            n = int(m.group(1).replace(",", ""))
            if "PROGRAM TOTALS" in m.group(2):
                total = n
            elif MPI_OBJECTS.search(m.group(2)):
                mpi += n
        out.append((total, mpi))
    return out


SESSION_FLAG = "JAMROD_BENCH_RANKS_SESSION"


def raise_weight(nice: int, argv: list[str]) -> None:
    """Re-run this script under `setsid` (a session, hence an autogroup, of its own) and set that
    autogroup's nice; returns in the re-run process, exits with the re-run's code in the first."""
    if os.environ.get(SESSION_FLAG) != str(nice):
        env = dict(os.environ, **{SESSION_FLAG: str(nice)})
        sys.exit(subprocess.run(["setsid", "-w", sys.executable, __file__, *argv], env=env).returncode)
    try:
        Path("/proc/self/autogroup").write_text(f"{nice}\n")
    except OSError as exc:
        raise SystemExit(f"--autogroup-nice {nice}: cannot write /proc/self/autogroup ({exc}); "
                         "needs Linux with autogroups, and root for a negative value") from exc
    print(f"session autogroup: {Path('/proc/self/autogroup').read_text().strip()}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="time steps per run (2000)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per rank count, the best kept (3)")
    ap.add_argument("--workdir", type=Path, default=None, help="folder for the deck and logs (a fresh temporary one)")
    ap.add_argument("--no-pair", action="store_true", help="skip the two simultaneous 1-rank runs")
    ap.add_argument("--isteps", type=int, default=100, help="steps counted by callgrind (100; 0 skips it)")
    ap.add_argument("--autogroup-nice", type=int, default=None, metavar="N",
                    help="run in a session of its own with autogroup nice N (-20 .. 19; root for N < 0)")
    args = ap.parse_args(argv)
    if args.autogroup_nice is not None:
        raise_weight(args.autogroup_nice, argv if argv is not None else sys.argv[1:])
    workdir = args.workdir or Path(tempfile.mkdtemp(prefix="bench_ranks_"))
    workdir.mkdir(parents=True, exist_ok=True)
    params = render(workdir)
    print(f"scene: {CASE} --set core_length={CORE_LENGTH}: {params['n_core']} core nodes, {params['n_beads']} beads "
          f"(+ the bag's nodes), {args.steps} steps; launcher {engine.find_launcher()}; workdir {workdir}")
    runs = {1: [], 2: []}
    for r in range(args.repeat):
        for np_ in (1, 2):
            res = run_once(workdir, np_, args.steps, log=f"log.np{np_}")
            runs[np_].append(res)
            print(f"  run {r + 1} np={np_}: loop {res['loop_s']:.3f} s, CPU {res['cpu_s']:.2f} s / wall {res['wall_s']:.2f} s "
                  f"= {res['share']:.2f} per rank, load {res['load']:.2f}", flush=True)
    best = {np_: min(rs, key=lambda d: d["loop_s"]) for np_, rs in runs.items()}
    print(f"\n{'ranks':>5} {'grid':>11} {'Nlocal min..max':>17} {'loop s':>8} {'Pair':>7} {'Neigh':>7} {'Comm':>7} "
          f"{'Other':>7} {'CPU/wall/rank':>13} {'load':>5}")
    for np_, b in best.items():
        print(f"{np_:>5} {b['grid']:>11} {b['nlocal'][0]:>8.0f}..{b['nlocal'][1]:<8.0f} {b['loop_s']:>8.3f} "
              f"{b.get('Pair', 0):>7.3f} {b.get('Neigh', 0):>7.3f} {b.get('Comm', 0):>7.3f} {b.get('Other', 0):>7.3f} "
              f"{b['share']:>13.2f} {b['load']:>5.2f}")
    ratio = best[1]["loop_s"] / best[2]["loop_s"]
    print(f"\n1 -> 2 ranks: {best[1]['loop_s']:.3f} s -> {best[2]['loop_s']:.3f} s, speed-up {ratio:.2f} (target >= {TARGET})")
    warn = []
    shared = [np_ for np_, b in best.items() if b["share"] < QUIET_SHARE]
    if shared:
        warn.append(f"best run(s) at {shared} rank(s) had < {QUIET_SHARE} CPU per wall second and rank")
    if not args.no_pair:
        ta, tb = run_pair(workdir, args.steps)
        bound = 2 * best[1]["loop_s"] / max(ta, tb)
        print(f"two 1-rank runs together: {ta:.3f} s and {tb:.3f} s -> the machine gave {bound:.2f} runs' worth "
              f"of throughput; the 2-rank run's speed-up is {ratio / bound:.2f} of it")
        if bound < TARGET:
            warn.append(f"two independent runs got only {bound:.2f}x throughput")
    if args.isteps > 0:
        one, two = loop_instructions(workdir, 1, args.isteps), loop_instructions(workdir, 2, args.isteps)
        if one and two:
            work1 = one[0][0] - one[0][1]
            works = [t - m for t, m in two]
            print(f"instructions in {args.isteps} steps' loop outside MPI (callgrind): 1 rank {work1 / 1e9:.3f} G; "
                  f"2 ranks " + " + ".join(f"{w / 1e9:.3f} G" for w in works) +
                  f" (sum {sum(works) / work1:.3f} of 1 rank's; MPI polling " +
                  ", ".join(f"{m / 1e9:.3f} G" for _, m in two) +
                  f") -> the split allows {work1 / max(works):.2f}x")
    if warn:
        print("WARNING: the machine was shared (" + "; ".join(warn) + "): the ratio measures its load, "
              "not the program; rerun when `uptime` shows a load below 0.5")
    return 0


if __name__ == "__main__":
    sys.exit(main())
