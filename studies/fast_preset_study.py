"""Speed-accuracy front of the smooth-surface membrane probe (docs/tradeoff.md, "The membrane probe").

    .venv/bin/python studies/fast_preset_study.py [--only TAG,TAG] [--scene 3d_membrane_smooth_jammed]
    .venv/bin/python studies/fast_preset_study.py --analyse-only      # tables from the run folders
    .venv/bin/python studies/fast_preset_study.py --list

Runs one setting at a time (wall times are compared as ratios of LIGGGHTS' loop time, measured
close together; the machine load from /proc/loadavg is stored with every run) through
jamrod.run.runner.run_case with overrides of the case, into runs/fast_preset_study/<scene>/<tag>;
results into results/fast_preset_results.json.

Figure: the tip deflection under the probe load, delta = tip y before the load (mean of the dump
frames in the 0.2 s before tip_force_start, or the last frame before it) minus tip y at the end:
the mean of the last 20 % of the run for the reference (docs/membrane.md's definition), the final
frame for a run stopped by fix settle/stop. Error = |delta - delta_ref| / delta_ref. The
reference is the case as it is (fully dynamic, 10 s); `ref_long` (20 s) measures how far the
reference itself is from rest (its tip still swings by ~0.5 % at 10 s).
"""
from __future__ import annotations

import argparse
import csv
import json
import resource
import shutil
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from jamrod.case import cases, stability  # noqa: E402
from jamrod.run import runner  # noqa: E402
from postproc.analysis import analyze_run  # noqa: E402

OUT = REPO / "runs" / "fast_preset_study"
RESULTS = REPO / "results" / "fast_preset_results.json"
SCENE = "3d_membrane_smooth_jammed"


def _settle(v_tip: float, window_s: float, dt: float, every: int = 100) -> dict:
    """settle_* keys: tip speed <= v_tip (m/s) for window_s seconds of checks every `every` steps."""
    return {"settle_tip_speed_max": v_tip, "settle_every": every,
            "settle_window": max(1, round(window_s / (every * dt)))}


def settings(scene: str) -> list[dict]:
    """(tag, overrides, note) of every point of the front."""
    p = cases.load_case(scene)
    crit = stability.assess(p).dt_crit
    dt0 = p["dt"]
    short = {"vacuum_ramp_time": 0.2, "tip_force_start": 0.3}           # vacuum 0.2 s, load from 0.3 s
    out = [
        ("ref", {}, "the case as it is: dt 2.5e-5 s, 10 s, drag 5e-4 N s/m"),
        ("ref_long", {"duration": 20.0}, "the reference run on to 20 s: how far from rest it is at 10 s"),
        ("settle_v1e-5_w0.5", _settle(1e-5, 0.5, dt0), "settle stop only (tip speed 1e-5 m/s for 0.5 s)"),
    ]
    for f in (0.25, 0.5, 0.9):
        dt = f * crit
        base = {"dt": dt, "stability_safety": min(0.99, f / 0.99 + 1e-3)}
        out.append((f"dt{f:g}", base, f"dt = {f:g} dt_crit, 10 s"))
    fdt = 0.9 * crit
    base = {"dt": fdt, "stability_safety": 0.91}
    for c in (5e-4, 6e-4, 7.5e-4, 1e-3):
        out.append((f"dt0.9_short_c{c:g}", dict(base, **short, viscous_damping=c),
                    f"dt 0.9 dt_crit, vacuum 0.2 s, load at 0.3 s, drag {c:g}, 10 s"))
    out.append(("dt0.9_short_c6e-4_ramp0.5", dict(base, **short, viscous_damping=6e-4, tip_force_ramp=0.5),
                "dt 0.9 dt_crit, vacuum 0.2 s, load at 0.3 s ramped over 0.5 s, drag 6e-4, 10 s"))
    for c in (6e-4, 7.5e-4):
        for v in (3e-4, 1e-4, 3e-5):
            out.append((f"fast_c{c:g}_v{v:g}", dict(base, **short, viscous_damping=c, **_settle(v, 0.5, fdt)),
                        f"dt 0.9 dt_crit, short vacuum, drag {c:g}, settle: tip speed {v:g} m/s for 0.5 s"))
    for c, ramp, v, w, f in ((7.5e-4, 0.5, 3e-4, 0.5, 0.9), (7.5e-4, 0.5, 3e-4, 0.25, 0.9), (7.5e-4, 0.5, 1e-4, 0.25, 0.9),
                             (8.5e-4, 0.5, 3e-4, 0.25, 0.9), (7.5e-4, 0.5, 3e-4, 0.25, 0.99), (7.5e-4, 0.5, 5e-4, 0.25, 0.99)):
        dtf = f * crit
        out.append((f"fast_c{c:g}_ramp{ramp:g}_v{v:g}_w{w:g}_f{f:g}",
                    dict(short, dt=dtf, stability_safety=min(1.0, f + 0.01), viscous_damping=c, tip_force_ramp=ramp,
                         **_settle(v, w, dtf)),
                    f"dt {f:g} dt_crit, short vacuum, load ramp {ramp:g} s, drag {c:g}, settle: tip speed {v:g} m/s for {w:g} s"))
    dtf = 0.99 * crit
    for tag, bound in (("ke3e-10", {"settle_ke_max": 3e-10}), ("ratio1e-4", {"settle_ratio_max": 1e-4})):
        out.append((f"fast_c0.00075_ramp0.5_{tag}_w0.25_f0.99",
                    dict(short, dt=dtf, stability_safety=1.0, viscous_damping=7.5e-4, tip_force_ramp=0.5,
                         settle_every=100, settle_window=max(1, round(0.25 / (100 * dtf))), **bound),
                    f"dt 0.99 dt_crit, short vacuum, load ramp 0.5 s, drag 7.5e-4, settle: {tag} for 0.25 s"))
    for a in (0.3, 0.7):
        out.append((f"local{a:g}_c0", dict(base, **short, viscous_damping=0.0, local_damping=a),
                    f"dt 0.9 dt_crit, short vacuum, Cundall local damping {a:g}, no drag, 10 s"))
        out.append((f"local{a:g}_c5e-4", dict(base, **short, local_damping=a),
                    f"dt 0.9 dt_crit, short vacuum, Cundall local damping {a:g} with the drag 5e-4, 10 s"))
    p21 = cases.load_case(scene, {"n_core": 21})
    out.append(("n21_dt0.9", {"n_core": 21, "dt": 0.9 * stability.assess(p21).dt_crit, "stability_safety": 0.91},
                "21 core nodes, dt 0.9 dt_crit, 10 s"))
    out.append(("dt0.9_norestart", dict(base, restart_interval=0.0), "dt 0.9 dt_crit, no restart files, 10 s"))
    rows = [{"tag": t, "overrides": o, "note": n} for t, o, n in out]
    # the chosen setting as its case file (cases/<scene>_fast.toml), and its k_eff twin with the reference's
    fast = f"{scene}_fast"
    if (REPO / "cases" / f"{fast}.toml").is_file():
        rows.append({"tag": "preset_fast", "case": fast, "overrides": {}, "note": f"cases/{fast}.toml"})
        twin = {"tip_force": [a + b for a, b in zip(p["tip_force"], p["tip_force_delta"])]}
        rows.append({"tag": "preset_fast_dF", "case": fast, "overrides": twin, "note": "its k_eff twin, F + dF"})
        rows.append({"tag": "ref_dF", "overrides": twin, "note": "the reference's k_eff twin, F + dF"})
        rows.append({"tag": "ref_long_dF", "overrides": dict(twin, duration=20.0), "note": "ref_long's k_eff twin"})
        # per-step overheads the preset keeps: restart files every 0.1 s, the blow-up guard every step
        rows.append({"tag": "preset_fast_norestart", "case": fast, "overrides": {"restart_interval": 0.0},
                     "note": "the preset without restart files"})
        rows.append({"tag": "preset_fast_guard10", "case": fast, "overrides": {"guard_every": 10},
                     "note": "the preset with the blow-up guard every 10 steps"})
        rows.append({"tag": "preset_fast_v5e-4", "case": fast, "overrides": {"settle_tip_speed_max": 5e-4},
                     "note": "the preset with a looser settle bound, tip speed 5e-4 m/s"})
        # timing pairs run back to back (`--only ref_t1,preset_t1,ref_t2,preset_t2`)
        for k in (1, 2):
            rows.append({"tag": f"ref_t{k}", "overrides": {}, "note": "timing: the reference again"})
            rows.append({"tag": f"preset_t{k}", "case": fast, "overrides": {}, "note": "timing: the preset again"})
    return rows


# ---------------------------------------------------------------- figures

def _tip(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    with open(run_dir / "tip.csv") as fh:
        rows = list(csv.reader(fh))
    data = np.array(rows[1:], dtype=float)
    head = rows[0]
    return data[:, head.index("time")], data[:, head.index("y")]


def figures(run_dir: Path, start: float) -> dict:
    """Tip deflection (m) from one run folder, the load starting at `start` (s), with its parts (module docstring)."""
    t, y = _tip(run_dir)
    pre_mask = (t >= start - 0.2 - 1e-9) & (t <= start + 1e-9)
    y_pre = float(y[pre_mask].mean()) if pre_mask.any() else float(y[t <= start][-1])
    last = t >= 0.8 * t[-1]
    return {"t_end": float(t[-1]), "y_pre": y_pre, "y_final": float(y[-1]), "y_mean_last": float(y[last].mean()),
            "defl_final": y_pre - float(y[-1]), "defl_mean_last": y_pre - float(y[last].mean())}


def run_one(scene: str, s: dict) -> dict:
    p = cases.load_case(s.get("case", scene), s["overrides"])
    run_dir = OUT / scene / s["tag"]
    if run_dir.exists():
        shutil.rmtree(run_dir)
    load = Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").exists() else None
    # CPU time of the child processes (mpirun, LIGGGHTS, the analysis' none: run_case analyses in this
    # process): less sensitive than wall time to other jobs sharing the cores (no waiting counted)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    info = runner.run_case(p, run_dir=run_dir, quiet=True, plot=False, timeout=3600)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return {"tag": s["tag"], "scene": scene, "case": p["case"], "overrides": s["overrides"], "note": s["note"], "status": info["status"],
            "message": info["message"], "dt": p["dt"], "dt_fraction": p["dt"] / stability.assess(p).dt_crit,
            "steps_planned": p["steps"], "wall_s": info["wall_s"], "loop_s": info.get("liggghts_loop_s"), "cpu_s": cpu,
            "load_avg_1min": float(load) if load else None, "tip_force_start": p["tip_force_start"],
            "settle": p["settle"], "run_dir": str(run_dir.relative_to(REPO))}


def analyse(rows: list[dict]) -> list[dict]:
    by = {r["tag"]: r for r in rows}
    ref = by.get("ref")
    for r in rows:
        if r["status"] != "ok":
            continue
        d = REPO / r["run_dir"]
        r.update(figures(d, r["tip_force_start"]))
        # the pipeline's own figure (postproc.analysis: a stopped run's passing checks, else the last quarter)
        r["tip_y_mean_last"] = analyze_run(d, write=True)["tip_y_mean_last"]
        r["steps_done"] = _steps_done(d)
        r["defl"] = r["defl_final"] if r["settle"] else r["defl_mean_last"]
    if ref and ref["status"] == "ok":
        d_ref = ref["defl_mean_last"]
        for r in rows:
            if r.get("defl") is not None:
                r["err"] = abs(r["defl"] - d_ref) / d_ref
                r["err_final"] = abs(r["defl_final"] - d_ref) / d_ref
                r["err_tip_y"] = abs(r["tip_y_mean_last"] / ref["tip_y_mean_last"] - 1.0)
                if r.get("loop_s") and ref.get("loop_s"):
                    r["speedup_loop"] = ref["loop_s"] / r["loop_s"]
                    r["speedup_wall"] = ref["wall_s"] / r["wall_s"]
    # k_eff as the sweeps compute it (jamrod/run/sweeps.py): |dF| / |tip_y_mean_last(F + dF) - tip_y_mean_last(F)|
    for a, b in (("ref", "ref_dF"), ("ref_long", "ref_long_dF"), ("preset_fast", "preset_fast_dF")):
        if by.get(a, {}).get("tip_y_mean_last") is not None and by.get(b, {}).get("tip_y_mean_last") is not None:
            df = abs(float(np.linalg.norm(by[b]["overrides"]["tip_force"])) - _force(by[a]))
            by[a]["k_eff"] = df / abs(by[b]["tip_y_mean_last"] - by[a]["tip_y_mean_last"])
    for a in ("preset_fast", "ref_long"):
        if by.get(a, {}).get("k_eff") and by.get("ref", {}).get("k_eff"):
            by[a]["k_eff_err"] = abs(by[a]["k_eff"] / by["ref"]["k_eff"] - 1.0)
    if by.get("preset_fast", {}).get("k_eff") and by.get("ref_long", {}).get("k_eff"):
        by["preset_fast"]["k_eff_err_from_rest"] = abs(by["preset_fast"]["k_eff"] / by["ref_long"]["k_eff"] - 1.0)
    return rows


def _force(row: dict) -> float:
    """|tip force| (N) of a run, from its case."""
    return float(np.linalg.norm(cases.load_case(row.get("case", row["scene"]), row["overrides"])["tip_force"]))


def _steps_done(run_dir: Path) -> int | None:
    log = run_dir / "log.liggghts"
    if not log.exists():
        return None
    for line in log.read_text(errors="replace").splitlines():
        if line.startswith("Loop time of"):
            return int(line.split(" for ")[1].split()[0])
    return None


def table(rows: list[dict]) -> str:
    head = ("| setting | dt / dt_crit | steps | loop (s) | speed-up (loop) | deflection (mm) | error | tip_y_mean_last (mm) | error | load |\n"
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    lines = [head]
    for r in sorted(rows, key=lambda r: -(r.get("loop_s") or 0)):
        if r.get("defl") is None:
            lines.append(f"| `{r['tag']}` | {r['dt_fraction']:.2f} | - | - | - | {r['status']}: {r['message'][:60]} | - | - | - | - |")
            continue
        lines.append(f"| `{r['tag']}` | {r['dt_fraction']:.2f} | {r['steps_done']} | {r['loop_s']:.2f} | "
                     f"{r.get('speedup_loop', float('nan')):.1f}x | {1e3 * r['defl']:.3f} | "
                     f"{100 * r.get('err', float('nan')):.2f} % | {1e3 * r['tip_y_mean_last']:.3f} | "
                     f"{100 * r.get('err_tip_y', float('nan')):.2f} % | {r['load_avg_1min']} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scene", default=SCENE)
    ap.add_argument("--only", default="", help="comma-separated tags to run (default: all)")
    ap.add_argument("--analyse-only", action="store_true", help="re-read the stored results, no runs")
    ap.add_argument("--list", action="store_true")
    a = ap.parse_args(argv)
    todo = settings(a.scene)
    if a.list:
        for s in todo:
            print(s["tag"], json.dumps(s["overrides"]), "-", s["note"])
        return 0
    stored = json.loads(RESULTS.read_text()) if RESULTS.exists() else {"runs": []}
    rows = {(r["scene"], r["tag"]): r for r in stored["runs"]}
    if not a.analyse_only:
        only = set(filter(None, a.only.split(",")))
        for s in todo:
            if only and s["tag"] not in only:
                continue
            row = run_one(a.scene, s)
            rows[(a.scene, s["tag"])] = row
            print(s["tag"], row["status"], f"loop {row['loop_s']}", flush=True)
            RESULTS.write_text(json.dumps({"runs": list(rows.values())}, indent=1) + "\n")
    out = []
    for scene in sorted({k[0] for k in rows}):
        out += analyse([r for k, r in rows.items() if k[0] == scene])
    RESULTS.write_text(json.dumps({"runs": out}, indent=1) + "\n")
    for scene in sorted({r["scene"] for r in out}):
        print(f"\n### {scene}\n")
        print(table([r for r in out if r["scene"] == scene]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
