"""The docs' tables, built from the studies' results in results/.

    .venv/bin/python studies/tables.py --write     # rewrite every table block of README.md and docs/*.md (= make tables)
    .venv/bin/python studies/tables.py --check     # exit 1 and name the blocks that differ
    .venv/bin/python studies/tables.py --show NAME # print one table

A table block in a page is the text between

    <!-- table NAME -->
    <!-- /table -->

and NAME is one of TABLES below: a function of the results files it names (nothing else: no runs, no
jamrod imports), so a study that rewrites its results file and `make tables` update the page, and
tests/test_results_tables.py checks that every block equals its table. Rows name what was varied, in
the units of the case keys; run folders and their tags stay in the results files.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from statistics import mean

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "results"
DOCS = REPO / "docs"
BLOCK = re.compile(r"(<!-- table ([\w-]+) -->\n)(.*?)(<!-- /table -->)", re.DOTALL)

TABLES: dict = {}


def table(name: str, *files: str):
    """Register a builder of table NAME from the named files of results/."""
    def register(build):
        TABLES[name] = (files, build)
        return build
    return register


def load(name: str) -> dict:
    return json.loads((RESULTS / name).read_text())


def md(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def sig(x, digits: int = 3) -> str:
    """x to `digits` significant figures (whole numbers from 10^(digits-1) on), '-' for a missing value."""
    if x is None:
        return "-"
    if x == 0:
        return "0"
    if abs(x) >= 10 ** (digits - 1):
        return f"{x:.0f}"
    return f"{x:#.{digits}g}".rstrip(".")


def sci(x: float) -> str:
    """A small number as 7.5e-4 (two significant figures)."""
    mantissa, exponent = f"{x:.1e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


def fixed(x, places: int) -> str:
    return "-" if x is None else f"{x:.{places}f}"


def pct(x, digits: int = 2, signed: bool = True) -> str:
    """A relative change as a percentage, e.g. +9.6 %, -49 %, +150 %."""
    if x is None:
        return "-"
    if x == 0:
        return "0"
    sign = "+" if signed else ""
    if abs(100 * x) >= 10 ** digits:
        return f"{100 * x:{sign}.0f} %"
    return f"{100 * x:{sign}#.{digits}g}".rstrip(".") + " %"


def change(value, ref):
    if value is None or ref in (None, 0):
        return None
    return value / ref - 1.0


# ----------------------------------------------------------------------------------------------- membrane

@table("membrane-sweep", "membrane_results.json")
def membrane_sweep(res: dict) -> str:
    rows, base = [], res["sweep"][0]
    for r in res["sweep"]:
        rows.append([f"{r['v']:g}", f"{r['v'] * res['p_max_pa']:g}", fixed(1e3 * r["tip_y_mean_last"], 2),
                     fixed(r["k_eff"], 4), fixed(r["k_eff"] / base["k_eff"], 2),
                     fixed(base["tip_y_mean_last"] / r["tip_y_mean_last"], 1)])
    return md(["v", "p (Pa)", "tip y (mm)", "k_eff (N/m)", "k_eff / k_eff(0)", "secant / secant(0)"], rows)


@table("membrane-pressure-scan", "membrane_results.json")
def membrane_pressure_scan(res: dict) -> str:
    rows = [[f"{r['p_pa']:g}", fixed(r["k_eff"], 4), fixed(r["ratio"], 2)] for r in res["pressure_scan"]]
    return md(["p at v = 1 (Pa)", "k_eff (N/m)", "k_eff / k_eff(v = 0)"], rows)


@table("membrane-figures", "membrane_results.json")
def membrane_figures(res: dict) -> str:
    spread = res["bead_spread_max_m"]
    inside = 1e3 * (res["membrane_radius_m"] - res["bead_radius_m"])
    half, law, newton = res["half_jammed"], res["law_tip_y"], res["newton"]
    soft, stiff = half["curvature_mean_soft_half"], half["curvature_mean_stiff_half"]
    rows = [
        ["jammed / unjammed k_eff at p_max", f"{res['ratio_jammed_unjammed']:.2f} at {res['p_max_pa']:g} Pa"],
        [f"the same with every stress x {res['scaling']['factor']:g}",
         f"{res['scaling']['ratio_scaled']:.2f} ({pct(res['scaling']['relative_difference'])})"],
        ["largest bead distance from the core axis, every frame",
         f"{1e3 * spread['0']:.2f} mm at v = 0, {1e3 * max(v for k, v in spread.items() if k != '0'):.2f} mm "
         f"at v > 0 (R_m - r_b = {inside:.2f} mm)"],
        ["half jammed: mean curvature, soft / jammed half", f"{soft:.2f} / {stiff:.2f} 1/m ({soft / stiff:.1f}x)"],
        ["half jammed: tip y", f"{1e3 * half['tip_y_mean_last']:.2f} mm"],
        ["Newton with the fitted law: jammed tip y (DEM)",
         f"{1e3 * newton['tip_y']:.2f} mm ({1e3 * newton['dem_tip_y_mean_last']:.2f} mm), "
         f"{newton['wall_ms']:.0f} ms"],
        ["Newton with the fitted law: half-jammed tip y (DEM), not fitted",
         f"{1e3 * newton['half_tip_y']:.2f} mm ({1e3 * newton['dem_half_tip_y_mean_last']:.2f} mm)"],
        ["the fitted law (secant)", f"EI(v) = EI_core (1 + {law['law']['gain']:.1f} v^{law['law']['exponent']:.3f}), "
         f"RMS {100 * law['rms_relative_error']:.1f} %, largest {100 * law['max_relative_error']:.0f} %"],
    ]
    return md(["figure", "value"], rows)


def _convergence(points: list[dict]) -> str:
    groups: dict = {}
    for p in points:
        groups.setdefault((p["n_core"], p["dt"]), []).append(p)

    def cell(ps, key, scale, fmt):
        vals = [scale * p[key] for p in ps]
        if len(vals) == 1:
            return fmt.format(vals[0])
        return f"{fmt.format(mean(vals))} ({fmt.format(min(vals))}-{fmt.format(max(vals))})"

    rows = []
    for (n, dt), ps in sorted(groups.items(), key=lambda kv: (kv[0][0], -kv[0][1])):
        ps = sorted(ps, key=lambda p: p["seed"])
        ratio = "{:.3f}" if max(p["tangent"] for p in ps) < 2 else "{:.3g}"
        rows.append([n, f"{dt:.3g}", ", ".join(str(p["seed"]) for p in ps),
                     cell(ps, "tip_unjammed", 1e3, "{:.2f}"), cell(ps, "tip_jammed", 1e3, "{:.2f}"),
                     cell(ps, "secant", 1, ratio), cell(ps, "tangent", 1, ratio)])
    return md(["n_core", "dt (s)", "seeds", "deflection unjammed (mm)", "deflection jammed (mm)", "secant", "tangent"],
              rows)


@table("membrane-smooth-convergence", "membrane_convergence.json")
def membrane_smooth_convergence(res: dict) -> str:
    return _convergence([p for p in res["points"] if not p["probe"]])


@table("membrane-closed-packing", "membrane_convergence.json")
def membrane_closed_packing(res: dict) -> str:
    return _convergence([p for p in res["points"] if p["probe"].get("beads_per_node") == 7])


@table("stiffness-laws", "membrane_law.json", "initial_stiffness_law.json")
def stiffness_laws(membrane: dict, initial: dict) -> str:
    def row(what, fit, file):
        law = fit["law"]
        return [what, f"{law['gain']:.2f}", f"{law['exponent']:.3f}", f"{100 * fit['rms_relative_error']:.1f} %",
                f"{100 * fit['max_relative_error']:.1f} %", f"`results/{file}`"]
    return md(["law: EI(v) = EI_core (1 + g v^e), fitted to", "g", "e", "RMS error", "largest error", "file"], [
        row("membrane sweep, tip deflection at the probe load (used by `jamrod newton`)", membrane,
            "membrane_law.json"),
        row("membrane sweep, tangent k_eff", membrane["k_eff_fit"], "membrane_law.json"),
        row("load cycle, initial stiffness at rate 0 (v = p / 800 Pa)", initial, "initial_stiffness_law.json"),
    ])


# ----------------------------------------------------------------------------------------------- loading

def _rows_by_label(res: dict) -> dict:
    return {r["label"]: r for r in res["rows"]}


@table("loading-pressure", "loading_results.json")
def loading_pressure(res: dict) -> str:
    rows, by = [], _rows_by_label(res)
    for p in (0, 200, 400, 800, 1600):
        r, slow = by[f"p{p}"], by[f"p{p}_slow"]
        k = [r["initial_stiffness_N_per_m"], slow["initial_stiffness_N_per_m"], r["initial_stiffness_N_per_m_rate0"]]
        y = [r["yield_force_N"], slow["yield_force_N"], r["yield_force_N_rate0"]]
        lin = f"{1e3 * r['linear_range_m']:.1f}"
        if p == 0:
            lin += f" / {1e3 * slow['linear_range_m']:.1f}"
        rows.append([p, " / ".join(fixed(x, 3) for x in k), fixed(k[2] / r["bare_core_N_per_m"], 2),
                     " / ".join("-" if x is None else f"{1e3 * x:.2f}" for x in y),
                     f"{1e3 * r['residual_deflection_m']:.1f}", f"{1e3 * r['hysteresis_J']:.3f}", lin])
    return md(["p (Pa)", "k0 (N/m): rate / half rate / rate 0", "k0 at rate 0 / bare core",
               "yield (mN): rate / half / rate 0", "residual (mm)", "loop (mJ)",
               "linear within 10 % up to (mm; at 0 Pa rate / half rate)"], rows)


@table("loading-convergence", "loading_results.json")
def loading_convergence(res: dict) -> str:
    by = _rows_by_label(res)
    ref = by["p800"]
    keys = [("initial_stiffness_N_per_m", 1, 3), ("yield_force_N", 1e3, 2), ("residual_deflection_m", 1e3, 1),
            ("hysteresis_J", 1e3, 3)]

    def row(what, r):
        cells = [what]
        for key, scale, places in keys:
            c = fixed(scale * r[key], places)
            if r is not ref:
                c += f" ({pct(change(r[key], ref[key]))})"
            cells.append(c)
        return cells

    return md(["at 800 Pa", "k0 (N/m)", "yield (mN)", "residual (mm)", "loop (mJ)"], [
        row(f"reference: {ref['n_core']} nodes, dt {ref['dt']:g} s, packing seed {ref['packing_seed']}", ref),
        row(f"dt {by['dt_half']['dt']:g} s", by["dt_half"]),
        row("packing seed 2", by["seed_2"]),
        row("packing seed 3", by["seed_3"]),
        row(f"{by['n_core_41']['n_core']} nodes, dt {by['n_core_41']['dt']:g} s", by["n_core_41"]),
    ])


# ----------------------------------------------------------------------------------------------- bag probe

@table("bag-probe-levels", "bag_probe_results.json")
def bag_probe_levels(res: dict) -> str:
    rows = []
    for name, level in (("bag_v0", "0"), ("bag_v0.5", "0.5 (40 kPa)"), ("bag_v1", "1 (80 kPa)")):
        r = res["runs"][name]
        rows.append([level, sig(r["initial_stiffness_N_per_m"], 4), sig(r["secant_stiffness_N_per_m"], 4),
                     sig(r["yield_force_N"]), sig(r["peak_force_N"]), f"{1e3 * r['residual_deflection_m']:.3f}",
                     f"{1e6 * r['hysteresis_J']:.2g}", f"{r['solid_fraction']:.3f}",
                     f"{r['coordination_number']:.2f}", sig(r["axial_force_cap_N"])])
    return md(["v", "k0 (N/m)", "k_sec (N/m)", "yield (N)", "force at 0.3 mm (N)", "residual (mm)", "loop (uJ)",
               "solid fraction", "Z", "cap force (N)"], rows)


@table("bag-probe-convergence", "bag_probe_results.json", "bag_fast_results.json")
def bag_probe_convergence(probe: dict, fast: dict) -> str:
    ref = probe["runs"]["bag_v1"]
    figures = ("initial_stiffness_N_per_m", "secant_stiffness_N_per_m", "yield_force_N")
    perturbed = [
        ("another packing seed (the trajectory to the peak)", fast["runs"]["ref_peak_seed2_dense"]),
        ("time step 0.9 us instead of 1 us (to the peak)", fast["runs"]["ref_peak_dt0.9us_dense"]),
        ("33 core nodes instead of 17", probe["runs"]["bag_v1_ncore33"]),
        ("time step halved", probe["runs"]["bag_v1_dt_half"]),
        ("half the loading rate", probe["runs"]["bag_v1_rate_half"]),
    ]
    rows = [[what] + [pct(change(r[f], ref[f])) for f in figures] for what, r in perturbed]
    return md(["change from the jammed point (v = 1)", "k0", "k_sec", "yield"], rows)


@table("bag-tube-models", "bag_probe_results.json")
def bag_tube_models(res: dict) -> str:
    cols = [("bag, v = 0", "bag_v0"), ("bag, v = 1", "bag_v1"), ("tube, v = 0", "tube_v0"),
            ("tube, v = 1", "tube_v1_settled")]
    runs = [res["runs"][name] for _, name in cols]
    rows = [
        ["k0 (N/m)"] + [sig(r["initial_stiffness_N_per_m"]) for r in runs],
        ["yield force (N)"] + [sig(r["yield_force_N"], 2) if r["yield_force_N"] else "none" for r in runs],
        ["largest force (N)"] + [sig(r["peak_force_N"], 2) for r in runs],
        ["axial force on the tip cap (N)"] + [sig(r["axial_force_cap_N"]) if r["axial_force_cap_N"] is not None
                                               else "no caps" for r in runs],
        ["atoms, CPU per step"] + [f"{r['n_particles']:,}, {r['us_per_step'] / 1e3:.1f} ms" for r in runs],
    ]
    return md([""] + [c for c, _ in cols], rows)


# Rows of the bag probe's speed-accuracy front: results key -> what was changed from the reference.
BAG_FRONT_SPARSE = [
    ("ref_full", "the reference: whole protocol, dt 0.34 dt_crit"),
    ("ref_peak", "ended at the peak (`load_end = \"peak\"`)"),
    ("dt0.5_peak", "dt 0.5 dt_crit, to the peak"),
    ("dt0.7_peak", "dt 0.7 dt_crit, to the peak"),
    ("dt0.85", "dt 0.85 dt_crit, whole protocol"),
    ("short_peak", "vacuum over 2 ms, push from 4 ms, to the peak"),
    ("skin2_peak", "skin nodes 2 r_b apart, to the peak"),
    ("fast_dt0.5_short_skin2", "dt 0.5 dt_crit, short ramps, skin 2 r_b, to the peak"),
    ("fast_dt0.85_short_skin2", "dt 0.85 dt_crit, short ramps, skin 2 r_b, to the peak"),
]
BAG_FRONT_DENSE = [
    ("ref_peak_dense", "the reference, to the peak"),
    ("ref_peak_dt0.9us_dense", "dt 0.9 us (a perturbation)"),
    ("ref_peak_seed2_dense", "packing seed 2 (a perturbation)"),
    ("dt0.5_peak_dense", "dt 0.5 dt_crit"),
    ("skin2_peak_dense", "skin nodes 2 r_b apart"),
    ("fast_dt0.5_skin2_dense", "dt 0.5 dt_crit, skin 2 r_b"),
    ("fast_dt0.5_skin2_rate2_dense", "dt 0.5 dt_crit, skin 2 r_b, twice the rate"),
]


def _front(runs: dict, rows_of: list, ref_key: str) -> str:
    ref = runs[ref_key]
    figures = ("initial_stiffness_N_per_m", "secant_stiffness_N_per_m", "yield_force_N")
    rows = []
    for key, what in rows_of:
        r = runs[key]
        cells = [what, f"{r['steps']:,}", f"{ref['steps'] / r['steps']:.2f}x", f"{r['cpu_s']:.0f}"]
        for f in figures:
            cells += [sig(r[f], 4), "-" if r is ref else pct(change(r[f], ref[f]))]
        rows.append(cells)
    return md(["setting", "steps", "fewer steps", "CPU (s)", "k0 (N/m)", "change", "k_sec (N/m)", "change",
               "yield (N)", "change"], rows)


@table("bag-front-sparse", "bag_fast_results.json")
def bag_front_sparse(res: dict) -> str:
    return _front(res["runs"], BAG_FRONT_SPARSE, "ref_full")


@table("bag-front-dense", "bag_fast_results.json")
def bag_front_dense(res: dict) -> str:
    return _front(res["runs"], BAG_FRONT_DENSE, "ref_peak_dense")


# ------------------------------------------------------------------------------------- membrane probe, fast

CASE_DEFAULTS = {"vacuum_ramp_time": 0.5, "tip_force_start": 1.0, "tip_force_ramp": 1.0, "viscous_damping": 5e-4}
FAST_FRONT = ["ref", "ref_long", "settle_v1e-5_w0.5", "dt0.25", "dt0.5", "dt0.9", "n21_dt0.9",
              "dt0.9_short_c0.0005", "dt0.9_short_c0.0006", "dt0.9_short_c0.00075", "dt0.9_short_c0.001",
              "local0.3_c0", "local0.3_c5e-4", "local0.7_c0", "local0.7_c5e-4",
              "fast_c0.0006_v0.0003", "fast_c0.0006_v0.0001", "fast_c0.0006_v3e-05",
              "fast_c0.00075_v0.0003", "fast_c0.00075_v0.0001", "fast_c0.00075_v3e-05",
              "fast_c0.00075_ramp0.5_v0.0003_w0.25_f0.9", "fast_c0.00085_ramp0.5_v0.0003_w0.25_f0.9",
              "fast_c0.00075_ramp0.5_v0.0003_w0.25_f0.99", "fast_c0.00075_ramp0.5_v0.0005_w0.25_f0.99",
              "fast_c0.00075_ramp0.5_ke3e-10_w0.25_f0.99", "fast_c0.00075_ramp0.5_ratio1e-4_w0.25_f0.99",
              "preset_fast"]


def _setting(r: dict) -> str:
    """What a run of the membrane probe's front changed, from its overrides."""
    if r["tag"] == "preset_fast":
        return "**the fast case** (`3d_membrane_smooth_jammed_fast`)"
    o = r["overrides"]
    parts = [f"dt {r['dt_fraction']:.2g} dt_crit"]
    if "n_core" in o:
        parts.append(f"{o['n_core']} core nodes")
    ramps = [o.get(k, CASE_DEFAULTS[k]) for k in ("vacuum_ramp_time", "tip_force_start", "tip_force_ramp")]
    if ramps != [CASE_DEFAULTS[k] for k in ("vacuum_ramp_time", "tip_force_start", "tip_force_ramp")]:
        parts.append("ramps {:g}, {:g}, {:g} s".format(*ramps))
    if "local_damping" in o:
        parts.append(f"local damping {o['local_damping']:g}")
    if "viscous_damping" in o:
        parts.append("no drag" if o["viscous_damping"] == 0 else f"drag {sci(o['viscous_damping'])} N s/m")
    window = o.get("settle_window", 0) * o.get("settle_every", 100) * r["dt"] if "settle_window" in o else 0
    for key, what in (("settle_tip_speed_max", "tip speed {} m/s"), ("settle_ke_max", "kinetic energy {} J"),
                      ("settle_ratio_max", "force ratio {}")):
        if key in o:
            parts.append(("stop at " + what + " for {:.2f} s").format(sci(o[key]), window))
    if "duration" in o and o["duration"] != 10.0:
        parts.append(f"to {o['duration']:g} s")
    return ", ".join(parts)


@table("membrane-fast-front", "fast_preset_results.json")
def membrane_fast_front(res: dict) -> str:
    runs = {r["tag"]: r for r in res["runs"] if r["scene"] == "3d_membrane_smooth_jammed"}
    ref = runs["ref"]
    rows = []
    for tag in FAST_FRONT:
        r = runs[tag]
        setting = "the reference: the case (dt 0.18 dt_crit, ramps 0.5, 1, 1 s, drag 5e-4 N s/m, to 10 s)" \
            if r is ref else _setting(r)
        rows.append([setting, f"{r['steps_done']:,}", f"{ref['steps_done'] / r['steps_done']:.1f}x",
                     f"{1e3 * r['tip_y_mean_last']:.3f}", "-" if r is ref else pct(r["err_tip_y"], signed=False),
                     f"{1e3 * r['defl']:.3f}", "-" if r is ref else pct(r["err"], signed=False)])
    return md(["setting", "steps", "fewer steps", "tip_y_mean_last (mm)", "its error", "deflection (mm)", "its error"],
              rows)


@table("membrane-fast-case", "fast_preset_results.json")
def membrane_fast_case(res: dict) -> str:
    rows = []
    for scene, level in (("3d_membrane_smooth_jammed", "jammed (v = 1)"),
                         ("3d_membrane_smooth_unjammed", "unjammed (v = 0)")):
        runs = {r["tag"]: r for r in res["runs"] if r["scene"] == scene}
        ref, fast = runs["ref"], runs["preset_fast"]
        rows.append([level, "tip_y_mean_last", f"{1e3 * ref['tip_y_mean_last']:.3f} mm",
                     f"{1e3 * fast['tip_y_mean_last']:.3f} mm", pct(change(fast["tip_y_mean_last"],
                                                                          ref["tip_y_mean_last"])),
                     f"{ref['steps_done']:,} / {fast['steps_done']:,}: {ref['steps_done'] / fast['steps_done']:.1f}x"])
        rows.append([level, "k_eff (twin at F + dF)", f"{ref['k_eff']:.5f} N/m", f"{fast['k_eff']:.5f} N/m",
                     pct(change(fast["k_eff"], ref["k_eff"])),
                     f"{runs['ref_dF']['steps_done']:,} / {runs['preset_fast_dF']['steps_done']:,}"])
    return md(["scene", "figure", "dynamic case", "fast case", "difference", "steps"], rows)


# ----------------------------------------------------------------------------------------------- the report

@table("report-comparison", "report_comparison.json")
def report_comparison(res: dict) -> str:
    runs, sweep = res["runs"], res["sweep"]

    def each(model, key, fmt, unit, scenes=("3d_unjammed", "3d_jammed", "3d_half_jammed")):
        """Unjammed, jammed, half jammed; one value when the three print alike."""
        cells = [fmt(runs[s][model][key]) for s in scenes]
        return f"{cells[0]} {unit} in all three" if len(set(cells)) == 1 else ", ".join(cells) + f" {unit}"

    def two_d(model):
        u, j = runs["2d_unjammed"][model], runs["2d_jammed"][model]
        return f"jammed {j['tip_y_final_m']:.3f} m, unjammed {u['tip_y_final_m']:.3f} m"

    def tip(model):
        r = runs["2d_unjammed"][model]
        return f"{r['tip_y_final_m']:.3f} m (lowest {r['tip_y_min_m']:.3f} m)"

    def spread(model):
        return (f"{runs['3d_jammed'][model]['bead_spread_mean_m']:.3f} m jammed, "
                f"{runs['3d_unjammed'][model]['bead_spread_mean_m']:.3f} m unjammed")

    ys = [r["tip_y_mean_last_m"] for r in sweep]
    ks = [r["k_eff_N_per_m"] for r in sweep]
    rows = [
        ["2-D unjammed: the tip reaches about -0.2 m", tip("chain"), tip("rod"),
         "-0.2 m is more than the core's length: the report's bonds stretched"],
        ["2-D: jamming strongly reduces the deflection", two_d("chain"), two_d("rod"),
         "nothing holds the discs: they fall off the core, so stiffer contacts act on nothing"],
        ["3-D: every case sags to about -3e-2 m", each("chain", "tip_y_final_m", "{:.4f}".format, "m"),
         each("rod", "tip_y_final_m", "{:.4f}".format, "m"), "the tip rests on the ground (-0.03 m + the core's radius)"],
        ["unjammed curvature peaks above 200 1/m", each("chain", "curvature_max_per_m", "{:.0f}".format, "1/m"),
         each("rod", "curvature_max_per_m", "{:.0f}".format, "1/m"),
         "90-degree kinks at single nodes need a chain without bending"],
        ["bond energy 2.5e-3, 0.55, 0.29 J", each("chain", "bond_energy_total_J", sci, "J"),
         each("rod", "bond_energy_total_J", sci, "J"), "0.55 J is ~1 cm of stretch per bond: the report's chain blew apart"],
        ["jammed beads form a more diffuse cloud", spread("chain"), spread("rod"),
         "reproduced: nothing confines the beads"],
        ["the vacuum sweep is flat, k_eff nearly constant", "-",
         f"tip y {1e3 * min(ys):.3f} to {1e3 * max(ys):.3f} mm; k_eff {min(ks):.0f} to {max(ks):.0f} N/m, no trend",
         "the tip lies on the ground: k_eff is ground contact and noise"],
    ]
    return md(["the report says", "pure chain (the report's model)", "real rod (the default)", "why"], rows)


# ----------------------------------------------------------------------------------------------- the pages

def build(name: str) -> str:
    files, builder = TABLES[name]
    return builder(*(load(f) for f in files))


def blocks(text: str) -> list[tuple[str, str]]:
    """(name, current text) of every table block of a page."""
    return [(m.group(2), m.group(3)) for m in BLOCK.finditer(text)]


def pages() -> dict[Path, str]:
    """The pages that may hold tables: README.md and docs/*.md."""
    paths = [REPO / "README.md"] + sorted(DOCS.glob("*.md"))
    return {p: p.read_text(encoding="utf-8") for p in paths}


def render(text: str, where: str) -> str:
    def fill(m):
        name = m.group(2)
        if name not in TABLES:
            raise SystemExit(f"{where}: table block '{name}' is not a table of studies/tables.py")
        return m.group(1) + build(name) + m.group(4)
    return BLOCK.sub(fill, text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--write", action="store_true", help="rewrite the table blocks of README.md and docs/*.md")
    what.add_argument("--check", action="store_true", help="exit 1 if a block differs from its table")
    what.add_argument("--show", metavar="NAME", choices=sorted(TABLES), help="print one table")
    args = ap.parse_args(argv)
    if args.show:
        print(build(args.show), end="")
        return 0
    stale, seen = [], set()
    for path, text in pages().items():
        seen.update(name for name, _ in blocks(text))
        new = render(text, path.relative_to(REPO).as_posix())
        if new != text:
            stale.append(path.relative_to(REPO).as_posix())
            if args.write:
                path.write_text(new, encoding="utf-8")
    unused = sorted(set(TABLES) - seen)
    if unused:
        print("tables in no page: " + ", ".join(unused), file=sys.stderr)
    if args.check and stale:
        print("pages whose tables differ from results/: " + ", ".join(stale) + " (make tables)", file=sys.stderr)
        return 1
    for name in stale if args.write else []:
        print(f"wrote {name}")
    return 1 if unused else 0


if __name__ == "__main__":
    sys.exit(main())
