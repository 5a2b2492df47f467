"""Speed-accuracy trade-off of the DEM (docs/tradeoff.md): time step, core discretisation, particle
rotation, 2-D vs 3-D, and the quasi-static Newton solver in place of dynamics.

    .venv/bin/python studies/tradeoff.py [-j 2] [--scenes 3d_half_jammed,2d_jammed] [--quick]
    make bench-tradeoff

For each scene (3d_half_jammed: tip on the ground; 2d_jammed: tip hangs free) it runs

- the time step dt = f x dt_crit (dt_crit: jamrod.case.stability, the smallest of the contact,
  ground and chain limits of that discretisation) for f = 0.495 (the largest step jamrod
  accepts: 0.99 x its 0.5 safety), 0.25, 0.1, 0.05, 0.025 (1/20 of the limit);
- n_core = 11, 21, 41, 81 with the same sleeve (sleeve_rings = 21: the same beads per length);
- particle rotation on (nve/sphere) and off (nve), at every n_core and f;
- the fidelity presets (jamrod.case.cases.FIDELITY_PRESETS);
- the Newton solver (postproc.newton) for the static equilibrium.

The reference is the finest run: n_core = 81, f = 0.025, rotation on. Errors against it:
final tip position and tip trajectory (RMS over the reference's times, the run's tip
interpolated in time), both over the reference's tip displacement; core elastic energy at the
end (relative); final curvature profile (RMS over arc length, interpolated, over the
reference's RMS curvature). Cost: wall time of the run (start-up included) and particle-steps
per second of LIGGGHTS' loop. Output: results/tradeoff.csv (every run; a copy beside the runs in
runs/tradeoff_study/), the Pareto plot docs/figures/tradeoff_pareto.png, a markdown table on stdout
and in results/tradeoff.md.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import shutil
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from jamrod.case import cases  # noqa: E402
from jamrod.run import runner  # noqa: E402
from jamrod.case import stability  # noqa: E402

OUT = REPO / "results"
FIGURE = REPO / "docs" / "figures" / "tradeoff_pareto.png"
RUNS = REPO / "runs" / "tradeoff_study"
SCENES = ("3d_half_jammed", "2d_jammed")
FRACTIONS = (0.495, 0.25, 0.1, 0.05, 0.025)
NODES = (11, 21, 41, 81)
RINGS = 21
REF = {"n_core": 81, "fraction": 0.025, "rotation": True}


def dem_settings(scene: str, quick: bool) -> list[dict]:
    out = []
    nodes = (11, 21, 41, 81) if not quick else (21, 81)
    fractions = FRACTIONS if not quick else (0.495, 0.1, 0.025)
    for n in nodes:
        for f in fractions:
            for rot in (True, False):
                out.append({"scene": scene, "method": "dem", "n_core": n, "fraction": f, "rotation": rot,
                            "tag": f"n{n}_f{f:g}_{'rot' if rot else 'norot'}"})
    # noise floor: a second converged run (dt 0.02 instead of 0.025 dt_crit): how far two runs that
    # both resolve the dynamics differ (a granular sleeve is chaotic: contact sequences diverge)
    out.append({"scene": scene, "method": "dem", "n_core": 81, "fraction": 0.02, "rotation": True,
                "tag": "n81_f0.02_rot_noise", "noise": True})
    for name in cases.FIDELITY_PRESETS:
        out.append({"scene": scene, "method": "preset", "fidelity": name, "tag": f"preset_{name}"})
    return out


def load(setting: dict) -> dict:
    if setting["method"] == "preset":
        return cases.load_case(setting["scene"], {"fidelity": setting["fidelity"]})
    ov = {"n_core": setting["n_core"], "sleeve_rings": RINGS, "rotation": setting["rotation"]}
    p = cases.load_case(setting["scene"], ov)
    dt = setting["fraction"] * stability.assess(p).dt_crit
    return cases.load_case(setting["scene"], dict(ov, dt=dt))


def run_one(setting: dict) -> dict:
    p = load(setting)
    run_dir = RUNS / setting["scene"] / setting["tag"]
    if run_dir.exists():
        shutil.rmtree(run_dir)
    info = runner.run_case(p, run_dir=run_dir, quiet=True, plot=False, timeout=1800)
    row = dict(setting, n_core=p["n_core"], dt=p["dt"], fraction=p["dt"] / stability.assess(p).dt_crit,
               rotation=p["rotation"], status=info["status"], wall_s=info["wall_s"],
               loop_s=info.get("liggghts_loop_s"), n_particles=info["n_particles"], steps=info["steps"],
               run_dir=str(run_dir), message=info["message"])
    if row["loop_s"]:
        row["particle_steps_per_s"] = row["n_particles"] * row["steps"] / row["loop_s"]
    return row


def newton_row(scene: str) -> dict:
    from postproc.newton import solve
    from postproc.newton.case import problem_from_case

    p = cases.load_case(scene)
    t0 = time.perf_counter()
    prob = problem_from_case(p)
    sol = solve(prob.rod, **prob.kwargs)
    wall = time.perf_counter() - t0
    x = sol.positions + prob.offset
    return {"scene": scene, "method": "newton", "tag": "newton", "n_core": p["n_core"], "status": "ok",
            "wall_s": wall, "tip_final": x[-1].tolist(), "iterations": sol.iterations}


# ---------------------------------------------------------------- errors

def _csv(path: Path) -> dict[str, np.ndarray]:
    with open(path) as fh:
        rows = list(csv.reader(fh))
    head, data = rows[0], np.array(rows[1:], dtype=float)
    return {h: data[:, i] for i, h in enumerate(head)}


def results(run_dir: Path) -> dict:
    tip = _csv(run_dir / "tip.csv")
    en = _csv(run_dir / "energy.csv")
    cur = _csv(run_dir / "curvature.csv")
    s = np.array([float(k[2:]) for k in cur if k.startswith("s_")])
    kappa = np.array([cur[k][-1] for k in cur if k.startswith("s_")])
    return {"t": tip["time"], "tip": np.stack([tip["x"], tip["y"], tip["z"]], axis=1),
            "energy": en["total"][-1], "s": s, "kappa": kappa}


def errors(run: dict, ref: dict, length: float) -> dict:
    straight = np.array([length, 0.0, 0.0])
    scale = np.linalg.norm(ref["tip"][-1] - straight)
    out = {"tip_err": float(np.linalg.norm(run["tip"][-1] - ref["tip"][-1]) / scale)}
    interp = np.stack([np.interp(ref["t"], run["t"], run["tip"][:, k]) for k in range(3)], axis=1)
    out["traj_rms_err"] = float(np.sqrt(np.mean(np.sum((interp - ref["tip"]) ** 2, axis=1))) / scale)
    w_run, w_ref = run["t"] >= 0.8 * run["t"][-1], ref["t"] >= 0.8 * ref["t"][-1]
    out["tip_mean_last_err"] = float(np.linalg.norm(run["tip"][w_run].mean(0) - ref["tip"][w_ref].mean(0)) / scale)
    out["bond_energy_err"] = float(abs(run["energy"] - ref["energy"]) / abs(ref["energy"]))
    k = np.interp(ref["s"], run["s"], run["kappa"])
    out["curvature_err"] = float(np.sqrt(np.mean((k - ref["kappa"]) ** 2)) / np.sqrt(np.mean(ref["kappa"] ** 2)))
    return out


# ---------------------------------------------------------------- report

def pareto(rows: list[dict], key: str = "tip_err") -> list[dict]:
    pts = sorted((r for r in rows if r.get(key) is not None and r["method"] == "dem"), key=lambda r: r["wall_s"])
    pts = [r for r in pts if not r.get("noise") and not r.get("is_reference")]
    front, best = [], math.inf
    for r in pts:
        if r[key] < best:
            front.append(r)
            best = r[key]
    return front


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 5), constrained_layout=True)
    colors = {11: "tab:red", 21: "tab:orange", 41: "tab:green", 81: "tab:blue"}
    for ax, scene in zip(axes, SCENES):
        sub = [r for r in rows if r["scene"] == scene and r.get("tip_err") is not None]
        noise_err = next((r["tip_err"] for r in sub if r.get("noise")), None)
        for r in sub:
            if r.get("is_reference") or r.get("noise"):
                continue
            if r["method"] == "dem":
                ax.scatter(r["wall_s"], max(r["tip_err"], 1e-6), c=colors.get(r["n_core"], "k"),
                           marker="o" if r["rotation"] else "^", s=18 + 60 * r["fraction"], alpha=0.8)
            elif r["method"] == "preset":
                # a preset equal to the reference setting has error 0: shown at the noise floor
                same = r["tip_err"] == 0.0 and noise_err is not None
                y = noise_err if same else max(r["tip_err"], 1e-6)
                ax.scatter(r["wall_s"], y, marker="*", s=220, c="k")
                ax.annotate(r["fidelity"] + (" (= reference, at the noise floor)" if same else ""), (r["wall_s"], y),
                            textcoords="offset points", xytext=(-60 if same else 6, 8), fontsize=9)
            else:
                ax.scatter(r["wall_s"], max(r["tip_err"], 1e-6), marker="s", s=80, c="tab:purple")
                ax.annotate("Newton (static)", (r["wall_s"], r["tip_err"]), textcoords="offset points",
                            xytext=(6, -12), fontsize=9)
        noise = next((r for r in sub if r.get("noise")), None)
        if noise is not None:
            ax.axhline(noise["tip_err"], color="gray", lw=1, ls=":")
            ax.annotate("noise floor (two converged runs)", (0.02, noise["tip_err"]), xycoords=("axes fraction", "data"),
                        textcoords="offset points", xytext=(0, 4), fontsize=8, color="gray")
        ref = next((r for r in sub if r.get("is_reference")), None)
        if ref is not None:
            ax.axvline(ref["wall_s"], color="tab:blue", lw=1, ls=":")
            ax.annotate("reference run", (ref["wall_s"], 0.9), xycoords=("data", "axes fraction"), rotation=90,
                        textcoords="offset points", xytext=(-10, -60), fontsize=8, color="tab:blue")
        front = pareto(sub)
        ax.plot([r["wall_s"] for r in front], [max(r["tip_err"], 1e-6) for r in front], "k--", lw=1,
                label="Pareto front (DEM)")
        for n, c in colors.items():
            ax.scatter([], [], c=c, label=f"n_core {n}")
        ax.scatter([], [], c="gray", marker="^", label="rotation off")
        ax.set_xscale("log")
        ax.set_yscale("log")
        positive = [r["tip_err"] for r in sub if r["tip_err"] > 0]
        if positive:
            ax.set_ylim(0.4 * min(positive), 1.5)
        ax.set_xlabel("wall time per run (s, start-up included)")
        ax.set_ylabel("final tip position error / reference tip displacement")
        ax.set_title(f"{scene} (marker size: dt / dt_crit)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fmt(x, spec=".3g"):
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def markdown(rows: list[dict]) -> str:
    lines = []
    for scene in SCENES:
        sub = [r for r in rows if r["scene"] == scene]
        if not sub:
            continue
        ref = next(r for r in sub if r.get("is_reference"))
        noise = next((r for r in sub if r.get("noise")), None)
        lines += [f"### {scene}", "",
                  f"Reference: n_core 81, dt = 0.025 dt_crit = {ref['dt']:.3g} s, rotation on: "
                  f"{ref['wall_s']:.1f} s wall, tip ({ref['tip_final'][0]:.4f}, {ref['tip_final'][1]:.4f}) m, "
                  f"tip displacement {ref['scale']:.4f} m (errors below are relative to it)."
                  + (f" Noise floor (a second converged run, dt = 0.02 dt_crit, against the reference): tip "
                     f"{fmt(noise.get('tip_err'))}, trajectory {fmt(noise.get('traj_rms_err'))}, bond energy "
                     f"{fmt(noise.get('bond_energy_err'))}, curvature {fmt(noise.get('curvature_err'))}."
                     if noise else ""), "",
                  "| setting | n_core | dt (s) | dt/dt_crit | rotation | wall (s) | Mparticle-steps/s | tip err | "
                  "tip err, last 20 % mean | trajectory RMS | bond energy err | curvature err |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        front = {id(r) for r in pareto(sub)}
        show = [r for r in sub if r["method"] != "dem" or id(r) in front or r.get("is_reference")]
        show += [r for r in sub if r["method"] == "dem" and not r["rotation"] and r["n_core"] == 21
                 and r["fraction"] > 0.4]
        seen = set()
        for r in sorted(show, key=lambda r: r["wall_s"]):
            if id(r) in seen:
                continue
            seen.add(id(r))
            name = {"dem": "DEM" + (" (Pareto)" if id(r) in front else ""), "preset": f"preset `{r.get('fidelity')}`",
                    "newton": "Newton (static)"}[r["method"]]
            if r.get("is_reference"):
                name = "DEM reference"
            lines.append(
                f"| {name} | {r.get('n_core', '-')} | {fmt(r.get('dt'))} | {fmt(r.get('fraction'), '.3f')} | "
                f"{'-' if r['method'] == 'newton' else ('on' if r.get('rotation', True) else 'off')} | "
                f"{r['wall_s']:.2f} | {fmt((r.get('particle_steps_per_s') or float('nan')) / 1e6, '.2f')} | "
                f"{fmt(r.get('tip_err'))} | {fmt(r.get('tip_mean_last_err'))} | {fmt(r.get('traj_rms_err'))} | {fmt(r.get('bond_energy_err'))} | "
                f"{fmt(r.get('curvature_err'))} |")
        lines.append("")
        pres = {r["fidelity"]: r for r in sub if r["method"] == "preset"}
        if "accurate" in pres:
            acc = pres["accurate"]["wall_s"]
            lines.append("Presets timed serially (best of 3). Speed-up = wall time of `accurate` / the preset's; in "
                         "brackets LIGGGHTS' loop time alone (start-up ~0.2 s excluded).")
            lines.append("")
            lines.append("| preset | n_core, dt | tip error | tip err, last 20 % mean | trajectory RMS | target | "
                         "speed-up vs accurate | target | met |")
            lines.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
            targets = {"fast": (0.05, 20.0), "balanced": (0.01, 5.0), "accurate": (None, None)}
            for name in ("fast", "balanced", "accurate"):
                if name not in pres:
                    continue
                r = pres[name]
                e_t, s_t = targets[name]
                speed = acc / r["wall_s"]
                loop_speed = (pres["accurate"].get("loop_s") or 0) / (r.get("loop_s") or 1)
                met = "-" if e_t is None else ("yes" if r["tip_err"] <= e_t and speed >= s_t else
                                                "**no**")
                lines.append(f"| {name} | {r['n_core']}, {r['dt']:.3g} s ({r['fraction']:.3g} dt_crit) | "
                             f"{fmt(r['tip_err'])} | {fmt(r.get('tip_mean_last_err'))} | {fmt(r.get('traj_rms_err'))} | "
                             f"{'-' if e_t is None else f'<= {e_t:g}'} | {speed:.1f}x ({loop_speed:.0f}x) | "
                             f"{'-' if s_t is None else f'>= {s_t:g}x'} | {met} |")
            lines.append("")
    return "\n".join(lines)


def read_rows(path: Path) -> list[dict]:
    """tradeoff.csv back into row dicts (numbers, booleans, lists parsed; empty cells dropped)."""
    rows = []
    with open(path) as fh:
        for raw in csv.DictReader(fh):
            r = {}
            for k, v in raw.items():
                if v in ("", None):
                    continue
                if v in ("True", "False"):
                    r[k] = v == "True"
                elif v.startswith("["):
                    r[k] = json.loads(v)
                else:
                    try:
                        r[k] = int(v) if k in ("n_core", "steps", "n_particles") else float(v)
                    except ValueError:
                        r[k] = v
            r.setdefault("noise", r.get("tag", "").endswith("_noise"))
            rows.append(r)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-j", type=int, default=2, help="parallel runs (default 2)")
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--quick", action="store_true", help="fewer settings (smoke run)")
    ap.add_argument("--report-only", action="store_true",
                    help="redraw the plot and table from results/tradeoff.csv (no runs)")
    args = ap.parse_args(argv)
    if args.report_only:
        rows = read_rows(OUT / "tradeoff.csv")
        for sc in SCENES:  # tables without a 'scale' column
            ref = next((r for r in rows if r["scene"] == sc and r.get("is_reference")), None)
            if ref is not None and "scale" not in ref:
                length = cases.load_case(sc)["core_length"]
                scale = float(np.linalg.norm(np.array(ref["tip_final"]) - np.array([length, 0, 0])))
                for r in rows:
                    if r["scene"] == sc:
                        r["scale"] = scale
        plot(rows, FIGURE)
        md = markdown(rows)
        (OUT / "tradeoff.md").write_text(md)
        print(md)
        return 0
    scenes = [s for s in args.scenes.split(",") if s]
    RUNS.mkdir(parents=True, exist_ok=True)
    settings = [s for sc in scenes for s in dem_settings(sc, args.quick)]
    # longest first, so the two workers finish together
    settings.sort(key=lambda s: -(load(s)["steps"] * (load(s)["n_core"] + load(s)["n_beads"])))
    t0 = time.time()
    rows = []
    with ThreadPoolExecutor(max_workers=args.j) as pool:
        for k, row in enumerate(pool.map(run_one, settings)):
            rows.append(row)
            print(f"  [{k + 1}/{len(settings)}] {row['scene']} {row['tag']}: {row['status']} "
                  f"{row['wall_s']:.2f} s", flush=True)
    study_s = time.time() - t0
    # Presets are timed again one at a time (best of 3): parallel runs on 2 cores share memory
    # bandwidth and the analysis threads, which makes single wall times noisy by ~30 %.
    for r in rows:
        if r["method"] == "preset":
            p = load(r)
            walls = []
            for rep in range(3):
                d = RUNS / r["scene"] / f"{r['tag']}_timing{rep}"
                if d.exists():
                    shutil.rmtree(d)
                info = runner.run_case(p, run_dir=d, quiet=True, analyze=False, plot=False, timeout=1800)
                walls.append((info["wall_s"], info.get("liggghts_loop_s")))
                shutil.rmtree(d)
            best = min(walls, key=lambda w: w[0])
            r["wall_s_parallel"], r["wall_s"], r["loop_s"] = r["wall_s"], best[0], best[1]
            print(f"  serial timing {r['scene']} {r['tag']}: {best[0]:.2f} s", flush=True)
    for sc in scenes:
        rows.append(newton_row(sc))
    for sc in scenes:
        sub = [r for r in rows if r["scene"] == sc]
        ref_row = next(r for r in sub if r["method"] == "dem" and r["n_core"] == REF["n_core"]
                       and abs(r["fraction"] - REF["fraction"]) < 1e-9 and r["rotation"])
        ref_row["is_reference"] = True
        ref = results(Path(ref_row["run_dir"]))
        length = cases.load_case(sc)["core_length"]
        scale = float(np.linalg.norm(ref["tip"][-1] - np.array([length, 0, 0])))
        for r in sub:
            r["scale"] = scale
            if r["method"] == "newton":
                r["tip_err"] = float(np.linalg.norm(np.array(r["tip_final"]) - ref["tip"][-1]) / scale)
                continue
            if r["status"] != "ok":
                continue
            res = results(Path(r["run_dir"]))
            r.update(errors(res, ref, length))
            r["tip_final"] = res["tip"][-1].tolist()
    fields = ["scene", "method", "tag", "fidelity", "n_core", "dt", "fraction", "rotation", "status", "wall_s",
              "wall_s_parallel",
              "loop_s", "n_particles", "steps", "particle_steps_per_s", "tip_err", "tip_mean_last_err", "traj_rms_err",
              "bond_energy_err", "curvature_err", "tip_final", "scale", "is_reference", "message"]
    for path in (RUNS / "tradeoff.csv", OUT / "tradeoff.csv"):
        with open(path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
            w.writeheader()
            for r in rows:
                w.writerow({k: (json.dumps(v) if isinstance(v, list) else v) for k, v in r.items()})
    plot(rows, FIGURE)
    md = markdown(rows)
    md += (f"\nStudy: {len(settings)} DEM runs in {study_s:.0f} s wall on {args.j} workers; "
           f"plot: docs/figures/tradeoff_pareto.png; table: results/tradeoff.csv\n")
    (OUT / "tradeoff.md").write_text(md)
    print(md)
    bad = [r for r in rows if r.get("status") not in ("ok",)]
    for r in bad:
        print(f"not ok: {r['scene']} {r['tag']}: {r['status']}: {r.get('message', '')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
