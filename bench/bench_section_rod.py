"""Benchmark of the section-law rod: a device prediction and a design sweep (not a test).

    .venv/bin/python bench/bench_section_rod.py [--repeat 5] [--points 1000]

1. A device prediction: the 150 mm device (41 nodes, the bag device's core: EA 339 N,
   0.034 kg/m with the beads), jammed (v = 1), under gravity, displacement-controlled
   load -> unload -> reload -> unload to 5 mm of pusher travel (a pusher 100 x the jammed
   rod's 3 EI0 / L^3, so the tip reaches ~5 mm), 80 equilibria a phase.
   Target: < 1 s.
2. A design sweep of 1,000 points: free length 60-300 mm x vacuum 0-1 x payload
   0.05-0.5 N (10 x 10 x 10), each the payload put on the tip and taken off again (force
   control, 4 equilibria a phase), reporting the deflection under the payload and the set
   it leaves. Target: < 60 s.

The law: three backbones (v = 0, 0.5, 1; 25 points each, M = M_p tanh(EI0 kappa / M_p)
+ 2 % EI0 kappa) of the device's order of magnitude (EI0 0.1 N m^2 jammed, the 60 mm
probe's k0 L^3 / 3) until the bending cell makes the DEM's: the cost depends on the
number of points (73 on the union grid: 71 Iwan elements and a spring a node), not on their values.

The DEM's time for the same point: the 150 mm device's force-deflection protocol
(case 3d_bag_device_probe) has no run yet: pending. The nearest DEM figure, the 60 mm
probe's 0.3 mm push (results/ or docs/bag_probe_results.json, run bag_v1), is printed
beside it when the file is there.

Times are wall-clock, best of ``--repeat`` (CPU time beside); the machine's load
average is printed with them (2 cores shared: a loaded machine stretches them).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from postproc.newton import LoadProtocol, Rod, section_law_from_backbones, solve_protocol  # noqa: E402

LENGTH, NODES, EA, LINE_DENSITY = 0.15, 41, 339.3, 0.0337
DEVICE_TARGET_S, SWEEP_TARGET_S = 1.0, 60.0


def device_law():
    """The placeholder law (module docstring): 25-point backbones at v = 0, 0.5, 1."""
    curves = []
    for v, ei0, m_p in ((0.0, 1.5e-3, 2e-3), (0.5, 0.075, 0.07), (1.0, 0.10, 0.13)):
        kappa = np.linspace(0.0, 5.0 * m_p / ei0, 25)
        curves.append((v, kappa, m_p * np.tanh(ei0 * kappa / m_p) + 0.02 * ei0 * kappa))
    return section_law_from_backbones(curves, source="bench placeholder law")


def device_rod(length=LENGTH):
    return Rod(n_nodes=NODES, length=length, EA=EA, EI=1e-3, line_density=LINE_DENSITY, dim=2)


def device_prediction(law, repeat: int) -> dict:
    protocol = LoadProtocol(mode="displacement", load_max=5e-3, cycles=2, rate=5e-3,
                            pusher_stiffness=100 * 3 * 0.10 / LENGTH**3)
    best, cpu, res = np.inf, np.inf, None
    for _ in range(max(1, repeat)):
        t0, c0 = time.perf_counter(), time.process_time()
        res = solve_protocol(device_rod(), law, protocol, v_profile=1.0)
        best, cpu = min(best, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    f = res.figures()
    return {"seconds": best, "cpu_seconds": cpu, "equilibria": len(res.time_s), "iterations": res.iterations,
            "cuts": res.cuts, **{k: f[k] for k in ("initial_stiffness_N_per_m", "peak_force_N", "yield_force_N",
                                                  "residual_deflection_m", "hysteresis_J", "tip_deflection_max_m")}}


def design_sweep(law, points: int) -> dict:
    n = max(1, round(points ** (1 / 3)))
    lengths, levels, payloads = np.linspace(0.06, 0.30, n), np.linspace(0.0, 1.0, n), np.linspace(0.05, 0.5, n)
    rows, iterations = [], 0
    t0, c0 = time.perf_counter(), time.process_time()
    for length in lengths:
        rod = device_rod(length)
        for v in levels:
            for payload in payloads:
                protocol = LoadProtocol(load_max=float(payload), cycles=1, steps_per_phase=4, rate=1.0)
                res = solve_protocol(rod, law, protocol, v_profile=float(v))
                iterations += res.iterations
                rows.append((length, v, payload, res.deflection_m.max(), res.deflection_m[-1]))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rows = np.array(rows)
    return {"points": len(rows), "seconds": wall, "cpu_seconds": cpu, "per_point_ms": 1e3 * wall / len(rows),
            "iterations": iterations, "deflection_range_m": [float(rows[:, 3].min()), float(rows[:, 3].max())],
            "set_range_m": [float(rows[:, 4].min()), float(rows[:, 4].max())]}


def dem_probe_time():
    """The 60 mm probe's jammed DEM point (wall s, steps), from the study's results file, or None."""
    for path in (ROOT / "results" / "bag_probe_results.json", ROOT / "docs" / "bag_probe_results.json"):
        if path.is_file():
            run = json.loads(path.read_text()).get("runs", {}).get("bag_v1")
            if run and run.get("wall_s"):
                return {"source": str(path.relative_to(ROOT)), "wall_s": run["wall_s"], "steps": run.get("steps")}
    return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--points", type=int, default=1000)
    args = ap.parse_args(argv)
    law = device_law()
    load = os.getloadavg()[0]
    dev = device_prediction(law, args.repeat)
    print(f"device prediction (150 mm, {NODES} nodes, v = 1, gravity, load-unload-reload-unload to 5 mm): "
          f"{dev['seconds']:.3f} s wall (best of {args.repeat}; CPU {dev['cpu_seconds']:.3f} s), target "
          f"{DEVICE_TARGET_S:g} s; {dev['equilibria']} equilibria, {dev['iterations']} Newton iterations, "
          f"{dev['cuts']} step cuts; load average {load:.1f}")
    print("  k0 {initial_stiffness_N_per_m:.4g} N/m, peak {peak_force_N:.4g} N, yield {yf}, residual "
          "{residual_deflection_m:.4g} m, loop {hysteresis_J:.3g} J, largest deflection {tip_deflection_max_m:.4g} m"
          .format(**dev, yf=f"{dev['yield_force_N']:.4g} N" if dev["yield_force_N"] is not None else "none"))
    dem = dem_probe_time()
    print("  DEM, the same point (3d_bag_device_probe, 150 mm): pending, no run yet")
    if dem:
        print(f"  DEM, nearest figure: the 60 mm probe's 0.3 mm push at v = 1 (bag_v1, {dem['source']}): "
              f"{dem['wall_s']:.0f} s wall, {dem['steps']} steps -> the rod is {dem['wall_s'] / dev['seconds']:.3g}x faster "
              "on a shorter device and a tenth of the push")
    sweep = design_sweep(law, args.points)
    print(f"design sweep: {sweep['points']} points (length 0.06-0.30 m x v 0-1 x payload 0.05-0.5 N, on and off): "
          f"{sweep['seconds']:.2f} s wall (CPU {sweep['cpu_seconds']:.2f} s), {sweep['per_point_ms']:.1f} ms a point, "
          f"target {SWEEP_TARGET_S:g} s; {sweep['iterations']} Newton iterations; deflection "
          f"{sweep['deflection_range_m'][0]:.3g}-{sweep['deflection_range_m'][1]:.3g} m, set "
          f"{sweep['set_range_m'][0]:.3g}-{sweep['set_range_m'][1]:.3g} m; load average {os.getloadavg()[0]:.1f}")
    if dem:
        print(f"  DEM: pending for these points; at the 60 mm probe's {dem['wall_s']:.0f} s a point the sweep would "
              f"take {sweep['points'] * dem['wall_s'] / 86400:.1f} days on one core")
    return 0


if __name__ == "__main__":
    sys.exit(main())
