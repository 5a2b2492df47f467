"""Benchmark: the bag scene's set-up at 1e4 and 1e5 beads (packer, data file, LIGGGHTS read_data).

    .venv/bin/python bench/bench_bag_packing.py [--sizes 10000 100000] [--repeat 1]

For each bead count N: pack_annulus at solid fraction 0.55 with +-10 % radii (r_b 2 mm, annulus
5.5 to 30 mm, the length that holds N): its time (beads per minute) and peak memory, both the
Python heap's (tracemalloc: numpy arrays included) and the process' resident set (peak of a
fresh child process doing only that packing, minus that of a child that only imports); the
write time of the whole scene's data file (core, beads, skin mesh at 3 mm spacing) and the mesh
file; and the wall time of LIGGGHTS reading it (read_data + run 0) less that of a deck that only
prints (each the least of 3 runs). A ratio time(1e5) / time(1e4) near 10 means linear in N.
Results go to bench/out/bag_packing/.
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

RB, RI, RO, SPREAD, FRACTION = 0.002, 0.0055, 0.030, 0.1, 0.55   # m, m, m, -, -
SKIN_SPACING = 0.003                                              # m
CORE_DX = 0.005                                                   # m

READ_DECK = """units si
atom_style sphere
atom_modify map array sort 0 0.0
neighbor 0.001 bin
boundary f f f
read_data data.bag
run 0
"""


def length_for(n: int) -> float:
    bead = 4.0 / 3.0 * math.pi * RB ** 3 * (1.0 + SPREAD ** 2)  # E[r^3] = rb^3 (1 + s^2)
    return n * bead / FRACTION / (math.pi * (RO ** 2 - RI ** 2))


def _child(n: int, mode: str) -> dict:
    """In this process: 'import' only, or pack N beads; resident-set peak and (packing) tracemalloc peak."""
    import tracemalloc

    import numpy  # noqa: F401  (the imports' share of the resident set)
    import scipy.spatial  # noqa: F401

    from jamrod.case import bag_packing

    out = {}
    if mode == "pack":
        tracemalloc.start()
        bag_packing.pack_annulus(length_for(n), RI, RO, RB, size_spread=SPREAD, solid_fraction=FRACTION, seed=1)
        out["tracemalloc_peak_mb"] = tracemalloc.get_traced_memory()[1] / 2 ** 20
        tracemalloc.stop()
    out["maxrss_mb"] = _peak_rss_mb()
    return out


def _peak_rss_mb() -> float:
    """This process' resident-set peak (MB): VmHWM of /proc/self/status, which starts afresh at exec
    (ru_maxrss keeps the forking parent's peak across exec on Linux), else ru_maxrss."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return float(line.split()[1]) / 1024
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _run_child(n: int, mode: str) -> dict:
    proc = subprocess.run([sys.executable, __file__, "--child", mode, str(n)], capture_output=True, text=True)
    if proc.returncode:
        raise RuntimeError(proc.stderr[-2000:])
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _liggghts_wall(folder: Path, deck: str, repeat: int) -> float:
    from jamrod.run import engine

    (folder / "in.deck").write_text(deck)
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        proc = engine.run_liggghts("in.deck", folder)
        best = min(best, time.perf_counter() - t0)
        if proc.returncode:
            raise RuntimeError(engine.error_message(folder, proc))
    return best


def measure(n: int, repeat: int, out: Path) -> dict:
    from jamrod.case import bag_mesh, bag_packing, data_file, packing

    L = length_for(n)
    t_pack = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        x, r = bag_packing.pack_annulus(L, RI, RO, RB, size_spread=SPREAD, solid_fraction=FRACTION, seed=1)
        t_pack = min(t_pack, time.perf_counter() - t0)
    stats = bag_packing.check_packing(x, r, L, RI, RO)
    mem = _run_child(n, "pack")
    base = _run_child(n, "import")
    core = packing.core_positions(max(2, round(L / CORE_DX) + 1), L)
    mesh = bag_mesh.bag_mesh(L, RO + 0.5 * SKIN_SPACING, SKIN_SPACING, bead_radius=RB * (1 - SPREAD))
    atoms = data_file.bag_scene_atoms(core, 0.005, 1100.0, x, r, 2500.0, mesh, 1200.0, 5e-4)
    folder = out / f"n{n}"
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    data_file.write_data(folder / "data.bag", atoms)
    t_data = time.perf_counter() - t0
    t0 = time.perf_counter()
    bag_mesh.write_mesh(folder / "bag.mesh", mesh, first_tag=len(core) + len(r) + 1)
    t_mesh = time.perf_counter() - t0
    t_read = _liggghts_wall(folder, READ_DECK, 3)
    t_empty = _liggghts_wall(folder, 'print "start-up only"\n', 3)
    return {"n_beads": len(r), "n_atoms": len(atoms), "n_mesh_nodes": len(mesh.nodes), "pack_s": t_pack,
            "beads_per_min": 60.0 * len(r) / t_pack, "max_overlap_rb": stats["max_overlap"] / RB,
            "solid_fraction": stats["solid_fraction"], "tracemalloc_mb": mem["tracemalloc_peak_mb"],
            "rss_mb": mem["maxrss_mb"] - base["maxrss_mb"], "data_write_s": t_data, "mesh_write_s": t_mesh,
            "data_mb": (folder / "data.bag").stat().st_size / 2 ** 20, "liggghts_read_s": t_read - t_empty,
            "liggghts_wall_s": t_read}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--out", default=str(REPO / "bench" / "out" / "bag_packing"))
    ap.add_argument("--child", nargs=2, metavar=("MODE", "N"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(_child(int(args.child[1]), args.child[0])))
        return 0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [measure(n, args.repeat, out) for n in args.sizes]
    (out / "results.json").write_text(json.dumps(rows, indent=1))
    print(f"pack_annulus at solid fraction {FRACTION}, radii {RB * 1e3:g} mm (1 +- {SPREAD}), annulus "
          f"{RI * 1e3:g}..{RO * 1e3:g} mm; min of {args.repeat} run(s)")
    print(f"{'beads':>8} {'atoms':>8} {'pack (s)':>9} {'beads/min':>10} {'overlap/rb':>10} {'phi':>6} "
          f"{'heap (MB)':>9} {'RSS (MB)':>8} {'data (s)':>8} {'data MB':>7} {'mesh (s)':>8} {'read (s)':>8} "
          f"{'wall (s)':>8}")
    for w in rows:
        print(f"{w['n_beads']:8d} {w['n_atoms']:8d} {w['pack_s']:9.2f} {w['beads_per_min']:10.3g} "
              f"{w['max_overlap_rb']:10.2e} {w['solid_fraction']:6.4f} {w['tracemalloc_mb']:9.1f} {w['rss_mb']:8.1f} "
              f"{w['data_write_s']:8.3f} {w['data_mb']:7.1f} {w['mesh_write_s']:8.3f} {w['liggghts_read_s']:8.3f} "
              f"{w['liggghts_wall_s']:8.3f}")
    if len(rows) >= 2:
        a, b = rows[0], rows[-1]
        k = b["n_beads"] / a["n_beads"]
        print(f"ratios {b['n_beads']} / {a['n_beads']} beads (x{k:.3g}; ~{k:.3g} = linear): "
              f"pack {b['pack_s'] / a['pack_s']:.3g}, heap {b['tracemalloc_mb'] / a['tracemalloc_mb']:.3g}, "
              f"RSS {b['rss_mb'] / max(a['rss_mb'], 1e-9):.3g}, "
              f"data write {b['data_write_s'] / a['data_write_s']:.3g}, "
              f"LIGGGHTS read {b['liggghts_read_s'] / max(a['liggghts_read_s'], 1e-9):.3g} "
              f"(atoms x{b['n_atoms'] / a['n_atoms']:.3g})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
