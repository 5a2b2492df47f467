"""Post-processing speed: dump read throughput (MB/s) and analysis time of a run folder.

    .venv/bin/python bench/bench_postproc.py                 # ~1 GB dump in /tmp, 147 and 20000 atoms/frame
    .venv/bin/python bench/bench_postproc.py --size-mb 100   # quick
    .venv/bin/python bench/bench_postproc.py --run-dir runs/3d_jammed   # time analyze_run on a real run

Target: >= 100 MB/s for `read_dump` (plain text). The generated dump has the
LIGGGHTS column set of our decks (id type x y z vx vy vz radius f_vac) with
full-precision values; frames cycle through a few distinct blocks, which
does not change the parsing work. Not a test: `make bench` runs it.

`time_analyze(run_dir)` is the hook for comparing analysis time with the
LIGGGHTS wall time of the same run (run.json ``wall_s``).
"""
from __future__ import annotations

import argparse
import gzip
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

COLUMNS = "id type x y z vx vy vz radius f_vac"


def write_dump(path: Path, size_mb: float, n_atoms: int, seed: int = 0) -> dict:
    """Write a dump of about size_mb MB; returns {frames, atoms, bytes}."""
    rng = np.random.default_rng(seed)
    blocks = []
    for _ in range(4):
        x = rng.standard_normal((n_atoms, 8)) * [0.05, 0.02, 0.01, 0.3, 0.3, 0.3, 0, 1e-3]
        x[:, 6] = np.where(np.arange(n_atoms) < 21, 0.005, 0.004)
        ids = rng.permutation(n_atoms) + 1  # unsorted, as MPI runs write them
        types = np.where(ids <= 21, 1, 2)
        lines = [f"{i} {t} " + " ".join(repr(float(v)) for v in row) + " \n" for i, t, row in zip(ids, types, x)]
        blocks.append("".join(lines).encode())
    frame_bytes = len(blocks[0]) + 160
    n_frames = max(1, int(size_mb * 1e6 / frame_bytes))
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "wb") as fh:
        for k in range(n_frames):
            fh.write(f"ITEM: TIMESTEP\n{k * 100}\nITEM: NUMBER OF ATOMS\n{n_atoms}\nITEM: BOX BOUNDS ff ff ff\n"
                     f"-0.5 0.5\n-0.5 0.5\n-0.5 0.5\nITEM: ATOMS {COLUMNS}\n".encode())
            fh.write(blocks[k % 4])
    return {"frames": n_frames, "atoms": n_atoms, "bytes": path.stat().st_size}


def bench_read(path: Path, repeat: int = 2) -> dict:
    """Best-of-`repeat` read_dump time; MB/s of the file on disk (decompressed MB/s too for .gz)."""
    from postproc.dump import read_dump

    read_dump(path)  # warm-up: imports, page cache
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        traj = read_dump(path)
        best = min(best, time.perf_counter() - t)
    size = path.stat().st_size
    out = {"file": str(path), "MB": size / 1e6, "seconds": best, "MB_per_s": size / 1e6 / best,
           "frames": traj.n_frames, "atoms": traj.n_atoms}
    if path.suffix == ".gz":
        with gzip.open(path, "rb") as fh:
            raw = len(fh.read())
        out["text_MB_per_s"] = raw / 1e6 / best
    return out


def time_analyze(run_dir, repeat: int = 3) -> dict:
    """Time `analyze_run(run_dir)`: first call (imports included) and best of `repeat`.

    With the LIGGGHTS wall time of the same run (run.json ``wall_s``) and the ratio best / wall.
    """
    t = time.perf_counter()
    from postproc.analysis import analyze_run

    analyze_run(run_dir)
    first = time.perf_counter() - t
    best = first
    for _ in range(max(0, repeat - 1)):
        t = time.perf_counter()
        analyze_run(run_dir)
        best = min(best, time.perf_counter() - t)
    run_json = Path(run_dir) / "run.json"
    wall = json.loads(run_json.read_text()).get("wall_s") if run_json.is_file() else None
    return {"run_dir": str(run_dir), "analyze_s": best, "first_call_s": first, "liggghts_wall_s": wall,
            "ratio": (best / wall) if wall else None}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size-mb", type=float, default=1000.0, help="dump size to generate (default 1000)")
    ap.add_argument("--atoms", type=int, nargs="+", default=[147, 20000], help="atoms per frame (default 147 20000)")
    ap.add_argument("--gz", action="store_true", help="also time a gzip-compressed dump (1/10 of the size)")
    ap.add_argument("--tmp", default="/tmp", help="folder for the generated dumps")
    ap.add_argument("--keep", action="store_true", help="keep the generated dumps")
    ap.add_argument("--run-dir", action="append", default=[], help="also time analyze_run on this run folder")
    args = ap.parse_args(argv)
    results = []
    for n in args.atoms:
        path = Path(args.tmp) / f"jamrod_bench_{n}.atoms"
        t = time.perf_counter()
        info = write_dump(path, args.size_mb, n)
        print(f"wrote {path}: {info['bytes'] / 1e6:.0f} MB, {info['frames']} frames x {n} atoms "
              f"({time.perf_counter() - t:.1f} s)", flush=True)
        r = bench_read(path)
        results.append(r)
        print(f"read_dump {n:>6} atoms/frame: {r['MB']:.0f} MB in {r['seconds']:.2f} s = {r['MB_per_s']:.0f} MB/s",
              flush=True)
        if not args.keep:
            os.remove(path)
        if args.gz:
            gz = path.with_suffix(".atoms.gz")
            write_dump(gz, args.size_mb / 10, n)
            r = bench_read(gz)
            results.append(r)
            print(f"read_dump {n:>6} atoms/frame (.gz): {r['MB']:.0f} MB compressed, "
                  f"{r['text_MB_per_s']:.0f} MB/s of text", flush=True)
            if not args.keep:
                os.remove(gz)
    for d in args.run_dir:
        r = time_analyze(d)
        results.append(r)
        print(f"analyze_run {d}: {r['analyze_s']:.3f} s warm, {r['first_call_s']:.2f} s first call with imports "
              f"(LIGGGHTS wall {r['liggghts_wall_s']} s)")
    ok = all(r.get("MB_per_s", 1e9) >= 100 for r in results if "MB_per_s" in r and not r["file"].endswith(".gz"))
    print("target >= 100 MB/s:", "met" if ok else "NOT met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
