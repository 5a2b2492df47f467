"""Cost of fix membrane/bag inside a step, per bag node-step and as a ratio to the rest of the step. Not a test.

The bag scene cannot run without its bag (the skin's nodes would fly off, the beads would not be pressed: a
different, cheaper step), so the fix's cost is measured the way bench_fixes measures the membrane's: the scene
with the fix, and with it twice at half thickness and half pressure (the same forces: the skin's stiffness is
E t, its load p; the trajectories agree to round-off, checked here), so the rest of the step is the same work
and fix = T(twice) - T(once), rest = T(once) - fix. Scenes: the 30 mm bag of the tests (947 beads, 2,960
bag nodes); with --device also the 150 mm device (4,907 beads, 11,654 bag nodes) and the device's cross-section 310 mm long (10,155
beads, as bench_ranks.py), settled for a short warm-up first.

Two measures side by side: LIGGGHTS' Loop time (best of REPEAT) and, with valgrind, the instructions of the
time-step loop (callgrind; repeat exactly on a shared machine).
Usage: .venv/bin/python bench/bench_bag.py [--steps N] [--repeat R] [--device]
"""
from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench_fixes import loop_instructions, loop_time  # noqa: E402
from jamrod.case import cases  # noqa: E402
from jamrod.deck import scene as decks  # noqa: E402
from postproc.dump import read_dump  # noqa: E402

SMALL = {"core_length": 0.03, "n_core": 9, "vacuum_ramp_time": 0.001}


def doubled(text: str) -> str:
    """The deck with fix membrane/bag replaced by two copies at half thickness and half pressure."""
    line = next(l for l in text.splitlines() if " membrane/bag " in l)
    half = line.replace("thickness ${skin_thickness}", "thickness $(v_skin_thickness*0.5)") \
               .replace("pressure ${membrane_pressure}", "pressure $(v_membrane_pressure*0.5)")
    if half == line:
        raise SystemExit("bench_bag: the deck's fix membrane/bag line changed: update doubled()")
    return text.replace(line, half.replace("fix bag ", "fix bag_half ", 1) + "\n" + half)


def timed_deck(overrides: dict, steps: int, warm: int, out: Path) -> str:
    """The case's deck (its bag.data and bag.mesh written into out), dumps only at the end, thermo rare."""
    p = cases.load_case("3d_bag_jammed", overrides)
    decks.write_case(p, out)
    text = (out / "in.deck").read_text()
    text = re.sub(r"^(dump|dump_modify|compute contacts) .*$", "", text, flags=re.M)
    text = re.sub(r"^thermo_style custom .*$", "thermo_style custom step ke", text, flags=re.M)
    text = re.sub(r"^restart .*$", "", text, flags=re.M)
    text = text.replace("variable steps index", f"variable steps index {steps} #")
    text = re.sub(r"^run \$\{steps\}", f"run {warm}\nwrite_dump all custom warm.dump id x y z\n"
                  f"run ${{steps}}\nwrite_dump all custom end.dump id x y z", text, flags=re.M)
    return text


def end_positions(folder: Path) -> np.ndarray:
    lines = (folder / "end.dump").read_text().splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")) + 1
    data = np.array([[float(v) for v in l.split()] for l in lines[start:]])
    return data[np.argsort(data[:, 0])][:, 1:]


def measure(name: str, overrides: dict, steps: int, warm: int, repeat: int, root: Path) -> dict:
    once_dir, twice_dir = root / f"{name}_once", root / f"{name}_twice"
    once = timed_deck(overrides, steps, warm, once_dir)
    timed_deck(overrides, steps, warm, twice_dir)
    twice = doubled(once)
    t1, t2 = loop_time(once, once_dir, repeat), loop_time(twice, twice_dir, repeat)
    drift = float(np.abs(end_positions(once_dir) - end_positions(twice_dir)).max())
    p = cases.load_case("3d_bag_jammed", overrides)
    fix, rest = t2 - t1, t1 - (t2 - t1)
    row = {"scene": name, "beads": p.n_beads, "bag_nodes": p.n_membrane_nodes, "steps": steps,
           "once_s": t1, "twice_s": t2, "ratio": fix / rest if rest > 0 else float("nan"),
           "ns_per_node_step": 1e9 * fix / (steps * p.n_membrane_nodes),
           "ns_per_bead_step": 1e9 * fix / (steps * p.n_beads), "twice_vs_once_m": drift}
    i1, i2 = loop_instructions(once, once_dir, steps // 4), loop_instructions(twice, twice_dir, steps // 4)
    if i1 is not None and i2 is not None:
        row["ratio_instructions"] = (i2 - i1) / (i1 - (i2 - i1))
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--device", action="store_true", help="also the 150 mm device and the 310 mm bag (slow)")
    args = ap.parse_args(argv)
    scenes = [("bag 30 mm", dict(SMALL))]
    if args.device:
        scenes.append(("device 150 mm", {"vacuum_ramp_time": 0.001}))
        scenes.append(("bag 310 mm", {"vacuum_ramp_time": 0.001, "core_length": 0.31}))
    with tempfile.TemporaryDirectory() as tmp:
        rows = [measure(f"s{i}", ov, args.steps, 1000, args.repeat, Path(tmp)) | {"scene": name}
                for i, (name, ov) in enumerate(scenes)]
    print("fix membrane/bag: cost / rest of the step (target <= 0.3), the fix and its doubled half-strength twin")
    print(f"{'scene':15s} {'beads':>6s} {'nodes':>6s} {'loop s':>8s} {'twice s':>8s} {'ratio':>6s} "
          f"{'instr.':>6s} {'ns/node':>8s} {'ns/bead':>8s} {'twin diff m':>11s}")
    for r in rows:
        print(f"{r['scene']:15s} {r['beads']:6d} {r['bag_nodes']:6d} {r['once_s']:8.3f} {r['twice_s']:8.3f} "
              f"{r['ratio']:6.3f} {r.get('ratio_instructions', float('nan')):6.3f} {r['ns_per_node_step']:8.1f} "
              f"{r['ns_per_bead_step']:8.1f} {r['twice_vs_once_m']:11.2g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
