"""Load, unload, yield of the membrane probe against vacuum: the figures and numbers of docs/loading.md.

Runs the radial-tube membrane probe (cases/3d_membrane_jammed.toml, 21 nodes, 144 beads)
through one displacement-controlled cycle (pusher travel 80 mm = 0.55 L at 4 mm/s: 20 s phases,
3.8 first-mode periods of the bare core) at membrane pressures 0 .. 1600 Pa, then the
convergence checks at 800 Pa: dt halved, n_core doubled, two more packings, and every pressure
again at half the rate (viscous drag adds c v to the load: a figure's value at rate 0 is
2 x (half rate) - (rate)). Writes results/loading_results.json, the initial-stiffness law for the
Newton solver (results/initial_stiffness_law.json, levels v = p / 800 Pa) and
docs/figures/loading/*.png; prints the table.

    .venv/bin/python studies/loading_study.py [-j 2]      (~25 min on 2 cores; --keep runs only the missing points)
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from jamrod.case import cases  # noqa: E402
from jamrod.run import runner  # noqa: E402

OUT = ROOT / "runs" / "loading_study"
RESULTS = ROOT / "results" / "loading_results.json"
LAW = ROOT / "results" / "initial_stiffness_law.json"  # `jamrod newton CASE --law results/initial_stiffness_law.json`
FIGURES = ROOT / "docs" / "figures" / "loading"
PRESSURES = (0.0, 200.0, 400.0, 800.0, 1600.0)
KEYS = ("initial_stiffness_N_per_m", "secant_stiffness_N_per_m", "secant_at_m", "yield_force_N",
        "yield_deflection_m", "peak_force_N", "residual_deflection_m", "hysteresis_J", "quasi_static",
        "ke_over_work_max")


def protocol(pressure: float, **extra) -> dict:
    ov = dict(tip_force=[0.0, 0.0, 0.0], load_mode="displacement", load_max=0.08, load_rate=4e-3,
              tip_force_start=1.0, load_hold=2.0, thermo_count=4000, dump_interval=1.0, dt=5e-5,
              membrane_pressure=pressure)
    ov.update(extra)
    return ov


def run_one(job):
    label, overrides = job
    p = cases.load_case("3d_membrane_jammed", overrides)
    t = time.perf_counter()
    info = runner.run_case(p, run_dir=OUT / label, quiet=True, plot=False, timeout=3600)
    summary = json.loads((OUT / label / "summary.json").read_text())
    row = {"label": label, "status": info["status"], "wall_s": time.perf_counter() - t,
           "pressure_Pa": overrides["membrane_pressure"], "dt": p.dt, "n_core": p.n_core,
           "packing_seed": p.packing_seed, "bare_core_N_per_m": 3 * p.bend_EI / ((p.n_core - 1.5) * p.rest_length) ** 3}
    row.update({k: summary.get(k) for k in KEYS})
    return row


def figures(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    FIGURES.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 4))
    for r in rows:
        if not r["label"][1:].isdigit():  # the pressure sweep at the reference rate only
            continue
        df = pd.read_csv(OUT / r["label"] / "force_deflection.csv")
        ax.plot(df.deflection_m * 1e3, df.force_N * 1e3, lw=1, label=f"{r['pressure_Pa']:g} Pa")
    ax.set_xlabel("tip deflection (mm)")
    ax.set_ylabel("load (mN)")
    ax.legend(fontsize=8)
    ax.set_title("membrane probe, one displacement cycle")
    fig.savefig(FIGURES / "force_deflection.png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    sweep = [r for r in rows if r["label"][1:].isdigit()]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    ps = [r["pressure_Pa"] for r in sweep]
    def rate0(r, key):  # the rate-0 extrapolation where the half-rate run exists
        return r.get(key + "_rate0") if r.get(key + "_rate0") is not None else r[key]

    a1.plot(ps, [rate0(r, "initial_stiffness_N_per_m") / r["bare_core_N_per_m"] for r in sweep], "o-")
    a1.set_xlabel("membrane pressure (Pa)")
    a1.set_ylabel("initial stiffness / bare core's")
    a2.plot(ps, [(rate0(r, "yield_force_N") or float("nan")) * 1e3 for r in sweep], "o-")
    a1.set_title("rate 0 (extrapolated)", fontsize=9)
    a2.set_title("rate 0 (extrapolated)", fontsize=9)
    a2.set_xlabel("membrane pressure (Pa)")
    a2.set_ylabel("yield load (mN)")
    fig.tight_layout()
    fig.savefig(FIGURES / "stiffness_yield_vs_pressure.png", dpi=120, bbox_inches="tight")
    plt.close(fig)


def tangent_profile(label: str) -> list:
    """Tangent stiffness of the first loading over deflection bins (mm edges, N/m): how the sleeve softens."""
    import numpy as np
    import pandas as pd

    from postproc import loading

    df = pd.read_csv(OUT / label / "force_deflection.csv")
    load = df[df.phase == "load"]
    d, f = load.deflection_m.to_numpy(), load.force_N.to_numpy()
    out = []
    for lo, hi in zip(TANGENT_BINS_MM[:-1], TANGENT_BINS_MM[1:]):
        m = (d >= lo * 1e-3) & (d < hi * 1e-3)
        out.append(loading._slope(d[m], f[m]) if m.sum() >= 3 else float("nan"))
    return [None if not np.isfinite(x) else x for x in out]


TANGENT_BINS_MM = (0.0, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 80.0)


def linear_range(label: str, k0: float, start: float, tolerance: float = 0.1) -> float:
    """First deflection (m) past `start` where the first loading falls `tolerance` below the linear law F = k0 delta.

    The linear law is what the Newton solver predicts with the initial stiffness; past this
    deflection it overrates the segment by more than `tolerance` (the largest deflection of
    the loading when it never does).
    """
    import pandas as pd

    df = pd.read_csv(OUT / label / "force_deflection.csv")
    load = df[(df.phase == "load") & (df.deflection_m > start)]
    below = load.force_N < (1.0 - tolerance) * k0 * load.deflection_m
    return float(load.deflection_m[below].iloc[0]) if below.any() else float(load.deflection_m.max())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-j", type=int, default=2)
    ap.add_argument("--analyse-only", action="store_true", help="re-read runs/loading_study, run nothing")
    ap.add_argument("--keep", action="store_true", help="run only the points results/loading_results.json lacks")
    args = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    jobs = [(f"p{int(p)}", protocol(p)) for p in PRESSURES]
    jobs += [(f"p{int(p)}_slow", protocol(p, load_rate=2e-3)) for p in PRESSURES]
    jobs += [("dt_half", protocol(800.0, dt=2.5e-5)), ("n_core_41", protocol(800.0, n_core=41, dt=2.5e-5)),
             ("seed_2", protocol(800.0, packing_seed=2)), ("seed_3", protocol(800.0, packing_seed=3))]
    # Cundall's local damping in place of the viscous drag (docs/loading.md, "Local damping instead of drag")
    jobs += [(f"p{int(p)}_local", protocol(p, viscous_damping=0.0, local_damping=0.7)) for p in (0.0, 800.0)]
    done = {r["label"]: r for r in json.loads(RESULTS.read_text())["rows"]} if RESULTS.is_file() else {}
    if args.analyse_only:
        rows = list(done.values())
    else:
        todo = [j for j in jobs if not args.keep or j[0] not in done]
        with ProcessPoolExecutor(args.j) as pool:
            for row in pool.map(run_one, todo):
                done[row["label"]] = row
        rows = [done[label] for label, _ in jobs if label in done]
    for r in rows:
        r["tangent_by_deflection_N_per_m"] = tangent_profile(r["label"])
        summary = json.loads((OUT / r["label"] / "summary.json").read_text())
        r["initial_range_m"] = summary["initial_range_m"]
        r["linear_range_m"] = linear_range(r["label"], r["initial_stiffness_N_per_m"], r["initial_range_m"])
    # viscous drag adds c v to the load, so a figure moves linearly with the rate: the value at
    # rate 0 is 2 x (at half the rate) - (at the rate)
    by_label = {r["label"]: r for r in rows}
    for r in rows:
        slow = by_label.get(r["label"] + "_slow")
        if slow is None:
            continue
        for key in ("initial_stiffness_N_per_m", "yield_force_N"):
            a, b = r.get(key), slow.get(key)
            r[key + "_rate0"] = 2 * b - a if a is not None and b is not None else None
    # the initial-stiffness law for the Newton solver: levels v = p / 800 Pa (the cases' p_max) up to 1
    from postproc.newton.stiffness_law import fit_law

    sweep = [r for r in rows if r["label"][1:].isdigit() and r["pressure_Pa"] <= 800.0]
    table = {"v": [r["pressure_Pa"] / 800.0 for r in sweep],
             "k_eff": [r.get("initial_stiffness_N_per_m_rate0") or r["initial_stiffness_N_per_m"] for r in sweep]}
    import pandas as pd

    fit = fit_law(pd.DataFrame(table), quantity="k_eff")
    law = {"law": fit.law.to_dict(), "k0_N_per_m": fit.scale, "rms_relative_error": fit.rms_relative_error,
           "max_relative_error": fit.max_relative_error, "fitted_to": "initial stiffness, studies/loading_study.py"}
    RESULTS.write_text(json.dumps({"rows": rows, "initial_stiffness_law": law,
                                   "tangent_bins_mm": list(TANGENT_BINS_MM)}, indent=2) + "\n")
    LAW.write_text(json.dumps(law, indent=2) + "\n")
    figures(rows)
    print("initial-stiffness law:", json.dumps(law))
    cols = ("label", "status", "pressure_Pa", "initial_stiffness_N_per_m", "yield_force_N", "residual_deflection_m",
            "hysteresis_J", "quasi_static", "wall_s")
    print(" ".join(f"{c:>14}" for c in cols))
    for r in rows:
        print(" ".join(f"{r[c]:>14.4g}" if isinstance(r[c], float) else f"{str(r[c]):>14}" for c in cols))
    return 0


if __name__ == "__main__":
    sys.exit(main())
