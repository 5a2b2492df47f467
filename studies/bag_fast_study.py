"""Speed-accuracy front of the sealed-bag stiffness probe (docs/tradeoff.md, "The bag probe").

    .venv/bin/python studies/bag_fast_study.py [--only TAG TAG ...]      # one run at a time
    .venv/bin/python studies/bag_fast_study.py --analyse-only             # tables from the run folders
    .venv/bin/python studies/bag_fast_study.py --list

Every point is 3d_bag_probe at v = 1 and the jammed points' rate 7.5e-3 m/s (studies/bag_probe_study.py's
`bag_v1`), with one lever changed at a time, then combined, through jamrod.run.runner.run_case into
runs/bag_fast_study/<tag>; results into results/bag_fast_results.json. Each run stores its steps, LIGGGHTS'
loop time, the CPU time of its processes (start-up included) and the machine's 1-minute load before
and after it (/proc/loadavg: the machine has 2 cores shared with other jobs, so loop times of runs far
apart are not comparable; steps are exact).

Figures (postproc/loading.py): k0, k_sec, the yield force, and for runs that keep the release the
residual deflection and the loop's work. Reference: `bag_v1` of results/bag_probe_results.json (the
dynamic run, 98,000 steps); noise floor: its seed-2 and dt/2 twins there (per figure, the larger
of the two moves). Errors are signed, (x - x_ref) / x_ref.

The thermo rows of the force-deflection curve are held at the reference's 0.8 ms (thermo_count; dt
snapped so that 0.8 ms is a whole number of steps): the bag deck puts rows at a divisor of the dump
interval, so a shorter run would otherwise be read more densely, and k0's fit over its ~12 rows moves
with the reading. The `_dense` points read every ~40 us instead, against `ref_peak_dense` (bag_v1's
trajectory read so; `errors_dense`): the pusher's force rattles at ~0.2 ms (see DENSE), and the
perturbations `ref_peak_dt0.9us_dense` and `ref_peak_seed2_dense` give the noise floor of that reading.
`ref_full` and `fast_case` are the timing pair, run back to back.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from jamrod.case import cases, stability  # noqa: E402

OUT = REPO / "runs" / "bag_fast_study"
RESULTS = REPO / "results" / "bag_fast_results.json"
REFERENCE = REPO / "results" / "bag_probe_results.json"
CASE = "3d_bag_probe"
BASE = {"vacuum_level": 1.0, "load_rate": 7.5e-3}   # bag_v1 (studies/bag_probe_study.py)
SAMPLE_S = 8.0e-4                                   # s, bag_v1's thermo interval: 800 steps of 1e-6 s
FIGURES = ("initial_stiffness_N_per_m", "secant_stiffness_N_per_m", "yield_force_N", "residual_deflection_m",
           "hysteresis_J")
KEYS = FIGURES + ("peak_force_N", "peak_deflection_m", "yield_deflection_m", "quasi_static", "ke_over_work_max",
                  "solid_fraction", "coordination_number", "axial_force_cap_N")


def dt_crit() -> float:
    """The probe's critical step (s): Mindlin bead-bead, jamrod/case/stability.py."""
    return stability.assess(cases.load_case(CASE, BASE)).dt_crit


def _dt(f: float, crit: float) -> dict:
    """dt at most f dt_crit, snapped so that SAMPLE_S is a whole number of steps (the thermo rows then fall on
    the reference's 0.8 ms grid), and a stability_safety just above it (jamrod refuses dt above safety x dt_crit)."""
    n = math.ceil(SAMPLE_S / (f * crit))
    return {"dt": SAMPLE_S / n, "stability_safety": min(1.0, round(f + 0.01, 3))}


PEAK = {"load_end": "peak", "load_hold": 0.0}               # the run ends at the first loading's peak
# thermo rows every ~40 us: the tip node rattles against the pusher's spring (K = 1.17e5 N/m on the tip's
# 1.26e-4 kg: a 0.2 ms period), so the force of a row is one phase of that rattle; at 0.8 ms k0's fit over ~12
# rows reads the rattle's phases, at 40 us it averages ~250 rows over several periods
DENSE = {"_sample_s": 4.0e-5}
SHORT_RAMP = {"vacuum_ramp_time": 0.002, "tip_force_start": 0.004}


def settings() -> list[tuple[str, dict, str]]:
    """(tag, overrides beyond BASE, note) of every point of the front."""
    crit = dt_crit()
    f85 = {"dt": 0.85 * crit, "stability_safety": 0.86}   # not snapped: rows every 229 steps, 0.57 ms
    out = [
        ("ref_peak", dict(PEAK), "bag_v1 ended at the first loading's peak (48 ms, no release)"),
        ("dt0.85", f85, "dt = 0.85 dt_crit, whole protocol (rows every 0.57 ms)"),
        ("dt0.5_peak", dict(_dt(0.5, crit), **PEAK), "dt = 0.5 dt_crit, ended at the peak"),
        ("dt0.7_peak", dict(_dt(0.7, crit), **PEAK), "dt = 0.7 dt_crit, ended at the peak"),
        ("short_peak", dict(SHORT_RAMP, **PEAK), "vacuum over 2 ms, push from 4 ms, ended at the peak"),
        ("skin2_peak", dict(PEAK, skin_node_spacing=0.002), "skin triangles of 2 r_b, ended at the peak"),
    ]
    for f in (0.85, 0.5):
        out.append((f"fast_dt{f:g}_short_skin2", dict(_dt(f, crit), **PEAK, **SHORT_RAMP, skin_node_spacing=0.002),
                    f"dt {f:g} dt_crit, short ramp, skin 2 r_b, ended at the peak"))
    dense = [("ref_peak_dense", dict(PEAK), "ref_peak, thermo every 40 us: the same trajectory read densely"),
             ("ref_peak_dt0.9us_dense", dict(PEAK, dt=9.0e-7), "ref_peak at dt 0.9e-6 s (a 10 % smaller step: a "
              "perturbation of the trajectory), thermo every 40 us"),
             ("ref_peak_seed2_dense", dict(PEAK, packing_seed=2), "ref_peak on packing seed 2, thermo every 40 us"),
             ("dt0.5_peak_dense", dict(_dt(0.5, crit), **PEAK), "dt0.5_peak, thermo every ~37 us"),
             ("skin2_peak_dense", dict(PEAK, skin_node_spacing=0.002), "skin2_peak, thermo every 40 us"),
             ("fast_dt0.5_skin2_dense", dict(_dt(0.5, crit), **PEAK, skin_node_spacing=0.002),
              "dt 0.5 dt_crit, skin 2 r_b, the case's ramps, ended at the peak, thermo every ~37 us"),
             ("fast_dt0.5_skin2_rate2_dense", dict(_dt(0.5, crit), **PEAK, skin_node_spacing=0.002, load_rate=1.5e-2),
              "fast_dt0.5_skin2 pushed at twice the rate (a 20 ms phase), thermo every ~37 us")]
    out += [(t, dict(o, **DENSE), note) for t, o, note in dense]
    # the timing pair, back to back: the reference as bag_v1 ran it (whole protocol) and the fast case file
    out += [("ref_full", {}, "bag_v1 again: the whole protocol (98,000 steps), for the timing pair"),
            ("fast_case", {"_case": "3d_bag_probe_fast"}, "cases/3d_bag_probe_fast as it is")]
    return out


def overrides_of(tag: str) -> tuple[dict, str]:
    for t, o, note in settings():
        if t == tag:
            return o, note
    raise KeyError(tag)


def resolve(o: dict) -> tuple[str, dict]:
    """(case, overrides) of a point: CASE with BASE and o, or o["_case"] with o alone (the fast case file), plus
    thermo_count giving thermo rows every SAMPLE_S of simulated time (the reference's), or every o["_sample_s"]
    (DENSE: the pusher force's rattle resolved); the deck takes the largest divisor of the dump interval's steps
    at or below that, so a dense grid is 37-40 us whatever dt."""
    o = dict(o)
    case = o.pop("_case", None)
    sample = o.pop("_sample_s", None if case else SAMPLE_S)
    ov = o if case else dict(BASE, **o)
    if sample is None:  # a case file as it is: its own thermo_count
        return case, ov
    p = cases.load_case(case or CASE, ov)
    return case or CASE, dict(ov, thermo_count=max(1, round(p["duration"] / sample)))


def _load() -> float:
    return float(Path("/proc/loadavg").read_text().split()[0])


def run_point(tag: str) -> dict:
    from jamrod.run import runner

    o, note = overrides_of(tag)
    case, o = resolve(o)
    run_dir = OUT / tag
    if run_dir.exists():
        shutil.rmtree(run_dir)
    load0, cpu0, t0 = _load(), os.times(), time.time()
    info = runner.run_case(case, overrides=o, force=True, run_dir=run_dir, quiet=True, plot=False)
    cpu1 = os.times()
    rec = {"tag": tag, "note": note, "case": case, "overrides": o, "status": info["status"], "steps": info["steps"],
           "n_particles": info["n_particles"], "dt": info["dt"], "loop_s": info.get("liggghts_loop_s"),
           "wall_s": time.time() - t0, "cpu_s": (cpu1.children_user - cpu0.children_user)
           + (cpu1.children_system - cpu0.children_system), "load_before": load0, "load_after": _load(),
           "message": info["message"]}
    (run_dir / "study.json").write_text(json.dumps(rec, indent=1) + "\n")
    return rec


def analyse(tag: str, ref: dict) -> dict | None:
    run_dir = OUT / tag
    if not (run_dir / "study.json").is_file():
        return None
    row = json.loads((run_dir / "study.json").read_text())
    summ = run_dir / "summary.json"
    if summ.is_file():
        data = json.loads(summ.read_text())
        row.update({k: data.get(k) for k in KEYS})
    row["errors"] = {k: (row[k] / ref[k] - 1.0 if row.get(k) is not None and ref.get(k) else None) for k in FIGURES}
    if is_dense(tag) and tag != "ref_peak_dense":  # also against the reference's trajectory read as densely
        dense = analyse("ref_peak_dense", ref)
        if dense is not None:
            row["errors_dense"] = {k: (row[k] / dense[k] - 1.0 if row.get(k) is not None and dense.get(k) else None)
                                   for k in FIGURES}
    row["step_ratio"] = ref["steps"] / row["steps"]
    return row


def is_dense(tag: str) -> bool:
    """The run's thermo rows are ~40 us apart (DENSE)."""
    return tag.endswith("_dense")


def reference() -> tuple[dict, dict]:
    """bag_v1 and the noise floor {figure: (seed-2 move, dt/2 move)} from results/bag_probe_results.json."""
    runs = json.loads(REFERENCE.read_text())["runs"]
    ref = runs["bag_v1"]
    floor = {k: [runs[t][k] / ref[k] - 1.0 if runs[t].get(k) is not None and ref.get(k) else None
                 for t in ("bag_v1_seed2", "bag_v1_dt_half")] for k in FIGURES}
    return ref, floor


def _pct(x) -> str:
    return f"{100 * x:+.1f} %" if x is not None else "-"


def table(rows: list[dict], ref: dict) -> str:
    head = (f"{'tag':26s} {'steps':>7s} {'x fewer':>7s} {'loop s':>7s} {'cpu s':>7s} {'load':>9s} {'k0':>7s} "
            f"{'err':>8s} {'k_sec':>7s} {'err':>8s} {'yield mN':>8s} {'err':>8s} {'resid um':>8s} {'loop uJ':>7s}")
    lines = [head, f"{'bag_v1 (reference)':26s} {ref['steps']:7d} {1:7.1f} {ref['loop_s']:7.1f} {'':>7s} {'':>9s} "
                   f"{ref['initial_stiffness_N_per_m']:7.0f} {'':>8s} {ref['secant_stiffness_N_per_m']:7.0f} {'':>8s} "
                   f"{1e3 * ref['yield_force_N']:8.1f} {'':>8s} {1e6 * ref['residual_deflection_m']:8.1f} "
                   f"{1e6 * ref['hysteresis_J']:7.1f}"]
    for r in rows:
        e = r["errors"]

        def num(k, scale=1.0, fmt="7.0f"):
            return format(scale * r[k], fmt) if r.get(k) is not None else f"{'-':>{fmt.split('.')[0]}}"
        peak = r["overrides"].get("load_end") == "peak"
        lines.append(f"{r['tag']:26s} {r['steps']:7d} {r['step_ratio']:7.1f} {r['loop_s'] or 0:7.1f} {r['cpu_s']:7.1f} "
                     f"{r['load_before']:4.1f}-{r['load_after']:<4.1f} {num('initial_stiffness_N_per_m')} "
                     f"{_pct(e['initial_stiffness_N_per_m']):>8s} {num('secant_stiffness_N_per_m')} "
                     f"{_pct(e['secant_stiffness_N_per_m']):>8s} {num('yield_force_N', 1e3, '8.1f')} "
                     f"{_pct(e['yield_force_N']):>8s} "
                     + (f"{'-':>8s} {'-':>7s}" if peak else
                        f"{num('residual_deflection_m', 1e6, '8.1f')} {num('hysteresis_J', 1e6, '7.1f')}"))
    dense = [r for r in rows if "errors_dense" in r]
    if dense:
        lines.append("against ref_peak_dense (bag_v1's trajectory, thermo every 40 us):")
        for r in dense:
            e = r["errors_dense"]
            lines.append(f"  {r['tag']:34s} k0 {_pct(e['initial_stiffness_N_per_m']):>8s}  k_sec "
                         f"{_pct(e['secant_stiffness_N_per_m']):>8s}  yield {_pct(e['yield_force_N']):>8s}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", nargs="+", help="run only these tags (in this order)")
    ap.add_argument("--analyse-only", action="store_true", help="tabulate the run folders already there")
    ap.add_argument("--list", action="store_true", help="list the tags and their overrides")
    args = ap.parse_args(argv)
    tags = [t for t, _, _ in settings()]
    if args.list:
        for t, o, note in settings():
            print(f"{t:28s} {note}\n{'':28s} {o}")
        return 0
    if args.only:
        unknown = [t for t in args.only if t not in tags]
        if unknown:
            ap.error(f"unknown tags {unknown}; --list shows them")
    ref, floor = reference()
    if not args.analyse_only:
        for tag in args.only or tags:
            rec = run_point(tag)
            print(f"{tag}: {rec['status']} {rec['steps']} steps, loop {rec['loop_s']} s, cpu {rec['cpu_s']:.1f} s, "
                  f"load {rec['load_before']:.2f}-{rec['load_after']:.2f}", flush=True)
    rows = [r for r in (analyse(t, ref) for t in tags) if r is not None]
    RESULTS.write_text(json.dumps({"about": __doc__.strip().splitlines()[0], "case": CASE, "base": BASE,
                                   "dt_crit": dt_crit(), "reference": {k: ref.get(k) for k in KEYS + ("steps", "loop_s")},
                                   "noise_floor": floor, "runs": {r["tag"]: r for r in rows}}, indent=1) + "\n")
    print(table(rows, ref))
    print("noise floor (seed 2, dt/2): " + ", ".join(f"{k.split('_')[0]} {_pct(a)} / {_pct(b)}"
                                                     for k, (a, b) in floor.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
