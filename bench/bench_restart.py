"""Benchmark: the cost of restart files (case key restart_interval) against the run.

    .venv/bin/python bench/bench_restart.py [--steps 2000] [--every 20] [--repeats 3]

For each scene, the same deck runs `steps` steps without restart files and with one every
`every` steps (many, so their cost stands out of the timing noise). LIGGGHTS books restart
writes, like dumps and thermo, under its output time ("Outpt time" of the log's timing
breakdown): the difference of the two runs' output times (min over repeats, run alternately)
over the number of writes is the time per restart write, t_write; with the step time
t_step = loop time / steps of the run without, the overhead at the case's own interval is
t_write / (restart_every x t_step). LIGGGHTS also re-neighbours on every restart step (so that
the contact history it writes is current): the difference of the loop times over the writes,
t_total, counts that too (noisier: the whole run's jitter enters it). Also the size of one
restart file.
Results go to bench/out/restart/.
"""
from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

SCENES = [
    ("3d_jammed", {}),
    ("3d_membrane_jammed", {}),
    ("3d_jammed 1.5 m (1,407 particles)", {"core_length": 1.5, "n_core": 201}),
]


def _loop(folder: Path, deck: str, steps: int) -> tuple[float, float]:
    """(loop time, output time) of one run (s)."""
    from jamrod.run import engine
    from postproc import log

    for old in folder.glob("restart.*"):
        old.unlink()
    proc = engine.run_liggghts(deck, folder, variables={"steps": steps})
    if proc.returncode:
        raise RuntimeError(engine.error_message(folder, proc))
    text = (folder / "log.liggghts").read_text()
    output = float(text.split("Outpt time (%) = ")[1].split()[0])
    return log.loop_time(folder / "log.liggghts"), output


def measure(name: str, overrides: dict, steps: int, every: int, repeats: int, out: Path) -> dict:
    from jamrod.case import cases
    from jamrod.deck import scene as render

    case = name.split(" ")[0]
    p = cases.load_case(case, overrides)
    folder = out / name.replace(" ", "_").replace("(", "").replace(")", "").replace(",", "")
    shutil.rmtree(folder, ignore_errors=True)
    render.write_case(cases.load_case(case, dict(overrides, restart_interval=0.0)), folder)
    (folder / "in.deck").rename(folder / "none.deck")
    render.write_case(cases.load_case(case, dict(overrides, restart_interval=every * p.dt)), folder)
    (folder / "in.deck").rename(folder / "with.deck")
    t_none, t_with = [], []
    for _ in range(repeats):
        t_none.append(_loop(folder, "none.deck", steps))
        t_with.append(_loop(folder, "with.deck", steps))
    size = max(f.stat().st_size for f in folder.glob("restart.*"))
    writes = steps // every
    per_write = (min(t[1] for t in t_with) - min(t[1] for t in t_none)) / writes
    per_total = (min(t[0] for t in t_with) - min(t[0] for t in t_none)) / writes
    per_step = min(t[0] for t in t_none) / steps
    return {"scene": name, "particles": p.n_core + p.n_beads, "per_write_ms": 1e3 * per_write,
            "per_total_ms": 1e3 * per_total, "overhead_total": per_total / (p.restart_every * per_step),
            "per_step_us": 1e6 * per_step, "steps_per_write": per_write / per_step,
            "default_every": p.restart_every, "overhead": per_write / (p.restart_every * per_step),
            "size_kb": size / 1024}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--every", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(REPO / "bench" / "out" / "restart"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"{args.steps} steps, a restart every {args.every} ({args.steps // args.every} writes), "
          f"min of {args.repeats} runs")
    print(f"{'scene':30} {'particles':>9} {'write (ms)':>10} {'step (us)':>10} {'= steps':>8} "
          f"{'size (kB)':>9} {'default every':>13} {'overhead':>9} {'total (ms)':>10} {'overhead':>9}")
    for name, ov in SCENES:
        r = measure(name, ov, args.steps, args.every, args.repeats, out)
        print(f"{r['scene']:30} {r['particles']:9d} {r['per_write_ms']:10.3f} {r['per_step_us']:10.1f} "
              f"{r['steps_per_write']:8.2f} {r['size_kb']:9.1f} {r['default_every']:13d} {100 * r['overhead']:8.3f}% "
              f"{r['per_total_ms']:10.3f} {100 * r['overhead_total']:8.3f}%")
    return 0


if __name__ == "__main__":
    sys.exit(main())
