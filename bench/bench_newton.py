"""Benchmark of the Newton solver: solve time against N and its scaling (not a test).

    .venv/bin/python bench/bench_newton.py [--repeat 5]

Problem: the API example (L = 0.2 m, EA = 200 N, EI = 1e-4 N m^2, 7.6e-3 kg/m) under
gravity and a 0.01 N downward tip load (F L^2 / EI = 4: large deflection), from the
straight rod. Targets: N = 21 < 50 ms, 201 < 0.5 s, 2001 < 5 s.
``time_solve(n_nodes)`` is importable (the DEM speed-up comparison uses it).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from postproc.newton import Rod, solve  # noqa: E402

TARGETS = {21: 0.05, 201: 0.5, 2001: 5.0}


def time_solve(n_nodes: int, repeat: int = 3, dim: int = 2, **solve_kwargs) -> dict:
    """Best wall time of ``repeat`` solves of the benchmark rod with ``n_nodes`` nodes.

    Returns {"n_nodes", "seconds", "iterations", "load_steps", "tip"}; extra keywords
    go to ``solve`` (defaults: gravity (0, -9.81, 0), tip_force (0, -0.01, 0)).
    """
    kwargs = {"gravity": (0.0, -9.81, 0.0), "tip_force": (0.0, -0.01, 0.0)}
    kwargs.update(solve_kwargs)
    rod = Rod(n_nodes=n_nodes, length=0.2, EA=200.0, EI=1e-4, line_density=7.6e-3, dim=dim)
    best, sol = float("inf"), None
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        sol = solve(rod, **kwargs)
        best = min(best, time.perf_counter() - t0)
    return {"n_nodes": n_nodes, "seconds": best, "iterations": sol.iterations,
            "load_steps": sol.n_load_steps, "tip": sol.tip.tolist()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--dim", type=int, default=2, choices=(2, 3))
    args = parser.parse_args(argv)
    rows = [time_solve(n, args.repeat, args.dim) for n in (21, 201, 2001)]
    print(f"Newton solver, dim = {args.dim}, best of {args.repeat}")
    print(f"{'N':>6} {'time [s]':>10} {'target':>8} {'iter':>5} {'steps':>5} {'ms/iter':>8}  tip y [m]")
    for r in rows:
        t = TARGETS[r["n_nodes"]]
        print(f"{r['n_nodes']:>6} {r['seconds']:>10.4f} {t:>8.2f} {r['iterations']:>5} {r['load_steps']:>5} "
              f"{1e3 * r['seconds'] / r['iterations']:>8.3f}  {r['tip'][1]:.6f}"
              f"{'' if r['seconds'] < t else '  ABOVE TARGET'}")
    for a, b in zip(rows, rows[1:]):
        ratio = b["seconds"] / a["seconds"]
        per_iter = (b["seconds"] / b["iterations"]) / (a["seconds"] / a["iterations"])
        print(f"N {a['n_nodes']} -> {b['n_nodes']} (x{b['n_nodes'] / a['n_nodes']:.0f}): time x{ratio:.2f}, "
              f"time per iteration x{per_iter:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
