"""Stiffness of the sealed bag against vacuum, its convergence, and the radial tube on the same scene.

Runs the probe 3d_bag_probe (60 mm of the device's cross-section, docs/bag.md) through the displacement-
controlled loading protocol at v = 0, 0.5, 1, repeats the jammed point with the time step halved, twice the
core nodes, another packing seed and half the loading rate, and runs the radial-tube model 3d_tube_probe on the
same packing at v = 0 and 1. Each run's summary (postproc/loading.py: initial and secant stiffness, yield, loop
work, the quasi-static check) and its wall time per step go into results/bag_probe_results.json; the table is printed.

    .venv/bin/python studies/bag_probe_study.py [-j 2] [--only NAME ...] [--analyse-only] [--keep DIR]

The jammed points load at 7.5 mm/s (a 40 ms phase, about five periods of the jammed segment's first mode, ~8 ms)
with --force: the case's own rate bound is set by the unjammed segment (58 ms), which a jammed one is far from.
Each run's `quasi_static` flag (kinetic energy below 1 % of the load's work) says whether that held.

The figures are read from thermo rows at most ROW_STEPS steps and a fifth of the tip's rattle period apart
(reading()): the tip node rattles against the pusher's spring (period 2 pi sqrt(m_node / k_pusher), 0.21 ms on
17 core nodes), each row carries the pusher's instantaneous force, and rows far apart read single phases of that
rattle (docs/tradeoff.md, "The bag probe"). Every point sets its own thermo_count for its own run length; the row
spacing (steps and s) and the rattle period go into each run's entry of the JSON.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

RESULTS = ROOT / "results" / "bag_probe_results.json"
FAST = {"load_rate": 7.5e-3}   # m/s: the jammed points' rate (module docstring)
ROW_STEPS = 40                 # steps between thermo rows at most: 40 us at dt 1e-6 s, a fifth of the rattle's 0.21 ms
ROWS_PER_RATTLE = 5            # rows per rattle period at least: the least-squares slopes average its phases

# name: (case, overrides)
POINTS = {
    "bag_v1": ("3d_bag_probe", {"vacuum_level": 1.0, **FAST}),
    "bag_v1_rate_half": ("3d_bag_probe", {"vacuum_level": 1.0, "load_rate": 3.75e-3}),
    "bag_v1_dt_half": ("3d_bag_probe", {"vacuum_level": 1.0, "dt": 5.0e-7, **FAST}),
    "bag_v1_seed2": ("3d_bag_probe", {"vacuum_level": 1.0, "packing_seed": 2, **FAST}),
    "bag_v1_ncore33": ("3d_bag_probe", {"vacuum_level": 1.0, "n_core": 33, **FAST}),
    "bag_v0.5": ("3d_bag_probe", {"vacuum_level": 0.5, "load_rate": 3.75e-3}),
    "bag_v0": ("3d_bag_probe", {"vacuum_level": 0.0}),
    "tube_v1": ("3d_tube_probe", {"vacuum_level": 1.0, **FAST}),
    "tube_v0": ("3d_tube_probe", {"vacuum_level": 0.0}),
    # the tube's jammed sleeve creeps 0.6 mm sideways within ~15 ms of the ramp, past the 0.3 mm push: load it
    # after 30 ms of rest and over 2 mm
    "tube_v1_settled": ("3d_tube_probe", {"vacuum_level": 1.0, "tip_force_start": 0.03, "load_max": 2.0e-3,
                                          "load_rate": 5.0e-2}),
}
KEYS = ("initial_stiffness_N_per_m", "secant_stiffness_N_per_m", "yield_force_N", "peak_force_N",
        "peak_deflection_m", "residual_deflection_m", "hysteresis_J", "quasi_static", "ke_over_work_max",
        "solid_fraction", "coordination_number", "axial_force_cap_N")


def rattle_period(p: dict) -> float:
    """Period (s) of the tip node (lumped mass core_node_mass) on the pusher's spring load_pusher_k: 2 pi sqrt(m / k)."""
    return 2.0 * math.pi * math.sqrt(p["core_node_mass"] / p["load_pusher_k"])


def reading(name: str) -> dict:
    """thermo_count of a point: rows at most ROW_STEPS steps and a ROWS_PER_RATTLE-th of the rattle period apart
    over the point's own run length (the bag deck then takes the largest divisor of the dump interval's steps at or
    below steps // thermo_count); with the resulting spacing and the period, for the JSON."""
    from jamrod.case import cases

    case, overrides = POINTS[name]
    p = cases.load_case(case, overrides)
    period = rattle_period(p)
    target = max(1, min(ROW_STEPS, math.floor(period / (ROWS_PER_RATTLE * p["dt"]))))
    count = math.ceil(p["steps"] / target)   # steps // count <= target
    q = cases.load_case(case, dict(overrides, thermo_count=count))
    return {"thermo_count": count, "thermo_every": q["thermo_every"], "row_spacing_s": q["thermo_every"] * q["dt"],
            "rattle_period_s": period}


def run_point(name: str, out_root: str) -> dict:
    from jamrod.run import runner

    case, overrides = POINTS[name]
    read = reading(name)
    overrides = dict(overrides, thermo_count=read["thermo_count"])
    load0, t0 = _load(), time.time()
    info = runner.run_case(case, overrides=overrides, force=True, run_dir=Path(out_root) / name, quiet=True,
                           plot=False)
    return {"name": name, "status": info["status"], "wall_s": time.time() - t0, "steps": info["steps"],
            "n_particles": info["n_particles"], "loop_s": info.get("liggghts_loop_s"), "message": info["message"],
            "load_before": load0, "load_after": _load(), **read}


def _load() -> float:
    """The machine's 1-minute load (/proc/loadavg): 2 cores shared with other jobs, so loop times carry it."""
    return float(Path("/proc/loadavg").read_text().split()[0])


def analyse(name: str, out_root: Path, run: dict) -> dict:
    summ = out_root / name / "summary.json"
    row = dict(run, case=POINTS[name][0], overrides=dict(POINTS[name][1], thermo_count=run.get("thermo_count")))
    if summ.is_file():
        data = json.loads(summ.read_text())
        row.update({k: data.get(k) for k in KEYS})
    loop = row.get("loop_s")
    if loop and row.get("steps") and row.get("n_particles"):
        row["us_per_step"] = 1e6 * loop / row["steps"]
    return row


def table(rows: list[dict]) -> str:
    ref = next((r for r in rows if r["name"] == "bag_v1"), None)
    lines = [f"{'run':18s} {'status':9s} {'k0 N/m':>9s} {'vs bag_v1':>9s} {'ksec N/m':>9s} {'yield mN':>9s} "
             f"{'qs':>3s} {'KE/W':>7s} {'us/step':>8s} {'atoms':>6s} {'row':>4s}"]
    for r in rows:
        k0 = r.get("initial_stiffness_N_per_m")
        rel = (f"{100 * (k0 / ref['initial_stiffness_N_per_m'] - 1):+8.1f}%" if ref and k0 and
               ref.get("initial_stiffness_N_per_m") else f"{'':9s}")
        y = r.get("yield_force_N")
        lines.append(f"{r['name']:18s} {r['status']:9s} {k0 if k0 else math.nan:9.4g} {rel} "
                     f"{r.get('secant_stiffness_N_per_m') or math.nan:9.4g} {1e3 * y if y else math.nan:9.3g} "
                     f"{'y' if r.get('quasi_static') else 'n':>3s} {r.get('ke_over_work_max') or math.nan:7.2g} "
                     f"{r.get('us_per_step') or math.nan:8.0f} {r.get('n_particles') or 0:6d} {r.get('thermo_every') or 0:4d}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-j", type=int, default=1, help="runs at once (default 1)")
    ap.add_argument("--only", nargs="+", choices=sorted(POINTS), help="run only these points")
    ap.add_argument("--keep", default=str(ROOT / "runs" / "bag_probe_study"), help="run folders (default runs/bag_probe_study)")
    ap.add_argument("--analyse-only", action="store_true", help="tabulate the run folders already there")
    args = ap.parse_args(argv)
    out_root = Path(args.keep)
    names = args.only or list(POINTS)
    previous = json.loads(RESULTS.read_text()) if RESULTS.is_file() else {"runs": {}}
    runs = {}
    if args.analyse_only:
        for name in names:
            info = out_root / name / "run.json"
            if info.is_file():
                d = json.loads(info.read_text())
                runs[name] = {"name": name, "status": d["status"], "wall_s": d["wall_s"], "steps": d["steps"],
                              "n_particles": d["n_particles"], "loop_s": d.get("liggghts_loop_s"),
                              "message": d["message"], **reading(name)}
    else:
        with ProcessPoolExecutor(max_workers=args.j) as pool:
            for run in pool.map(run_point, names, [str(out_root)] * len(names)):
                runs[run["name"]] = run
                print(f"{run['name']}: {run['status']} in {run['wall_s']:.0f} s", flush=True)
    rows = [analyse(name, out_root, runs[name]) for name in names if name in runs]
    merged = dict(previous.get("runs", {}), **{r["name"]: r for r in rows})
    RESULTS.write_text(json.dumps({"about": __doc__.strip().splitlines()[0], "runs": merged}, indent=1) + "\n")
    print(table([merged[n] for n in POINTS if n in merged]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
