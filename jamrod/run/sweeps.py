"""Sweeps: a family of runs of one case over a swept key, run in parallel, aggregated.

A sweep file (``cases/3d_vacuum_sweep.toml``)::

    sweep = "vacuum_level"          # the swept case key
    base = "3d_unjammed"            # the case every point starts from
    values = [0.0, 0.1, ..., 1.0]
    keff = true                     # also run each point at tip force F + dF

``jamrod sweep NAME`` runs every point into ``runs/<sweep>/<key>-<value>/`` (and
``.../<key>-<value>_dF/`` for the F + dF twin) on ``-j`` worker processes; a
failed, refused or unstable point is recorded and the others go on. Then
``runs/<sweep>/sweep.csv`` has one row per value::

    v, tip_y_mean_last, k_eff, bond_energy_total, status

- tip_y_mean_last (m): tip y averaged over the last ``keff_window`` of the run (F run);
- k_eff (N/m) = |dF| / |tip_y_mean_last(F + dF) - tip_y_mean_last(F)|, dF = tip_force_delta:
  the tangent stiffness of the tip at (near) equilibrium, by finite difference of two runs;
- bond_energy_total (J): core elastic energy (stretch + bend, fix chain/kelvinvoigt's
  scalar) averaged over the same window (F run);
- status: ok, or the worst status of the point's runs.

and ``sweep.png`` plots tip_y_mean_last and k_eff against the swept value.
Given a plain case instead of a sweep file, the sweep is the seed's vacuum sweep
(vacuum_level 0, 0.1, ..., 1 with k_eff) of that case.
"""
from __future__ import annotations

import csv
import math
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from ..case import cases
from postproc.errors import UserError

DEFAULT_KEY = "vacuum_level"
DEFAULT_VALUES = [round(0.1 * i, 10) for i in range(11)]
STATUS_ORDER = ["ok", "unstable", "refused", "failed", "missing"]
SWEEP_KEYS = {"sweep", "base", "values", "keff", "description"}


@dataclass
class SweepPoint:
    name: str                   # folder name under runs/<sweep>/
    value: object               # the swept value
    twin: bool                  # True for the F + dF run of a k_eff pair
    overrides: dict
    params: dict = field(repr=False)


def _sweep_path(name_or_path) -> Path | None:
    p = Path(name_or_path)
    path = p if (p.suffix == ".toml" or p.parent != Path(".")) else cases.CASES_DIR / f"{p}.toml"
    return path if path.is_file() else None


def is_sweep_file(name_or_path) -> bool:
    path = _sweep_path(name_or_path)
    if path is None:
        return False
    try:
        return "sweep" in tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError:
        return False


def sweep_name(name_or_path) -> str:
    return Path(name_or_path).stem


def load_sweep(name_or_path) -> dict:
    """{name, key, base, values, keff} of a sweep file, or the default vacuum sweep of a case."""
    if not is_sweep_file(name_or_path):
        cases.case_path(name_or_path)  # UserError if it is neither
        return {"name": f"{sweep_name(name_or_path)}_vacuum_sweep", "key": DEFAULT_KEY,
                "base": str(name_or_path), "values": list(DEFAULT_VALUES), "keff": True}
    path = _sweep_path(name_or_path)
    data = tomllib.loads(path.read_text())
    unknown = set(data) - SWEEP_KEYS
    if unknown:
        raise UserError(f"{path}: unknown sweep key(s) {', '.join(sorted(unknown))} "
                        f"(allowed: {', '.join(sorted(SWEEP_KEYS))})")
    key = data["sweep"]
    if key not in cases.SCHEMA:
        raise UserError(f"{path}: key 'sweep' = {key!r} is not a case key")
    values = data.get("values")
    if not isinstance(values, list) or not values:
        raise UserError(f"{path}: key 'values' must be a non-empty list")
    base = data.get("base")
    if not isinstance(base, str):
        raise UserError(f"{path}: key 'base' must name the case the sweep starts from")
    keff = data.get("keff", False)
    if not isinstance(keff, bool):
        raise UserError(f"{path}: key 'keff' must be true or false")
    return {"name": path.stem, "key": key, "base": base, "values": values, "keff": keff}


def _point_name(key: str, value) -> str:
    v = f"{value:g}" if isinstance(value, float) else str(value)
    return f"{key}-{v}"


def sweep_points(name_or_path, overrides: dict | None = None) -> list[SweepPoint]:
    """Every run of the sweep, resolved (a broken point raises UserError before anything runs)."""
    sw = load_sweep(name_or_path)
    points = []
    for value in sw["values"]:
        ov = dict(overrides or {})
        ov[sw["key"]] = value
        p = cases.load_case(sw["base"], ov)
        points.append(SweepPoint(_point_name(sw["key"], value), value, False, ov, p))
        if sw["keff"]:
            ov2 = dict(ov)
            ov2["tip_force"] = [a + b for a, b in zip(p["tip_force"], p["tip_force_delta"])]
            p2 = cases.load_case(sw["base"], ov2)
            points.append(SweepPoint(_point_name(sw["key"], value) + "_dF", value, True, ov2, p2))
    return points


def _run_point(params: dict, run_dir: str, force: bool, variables: dict | None, analyze: bool) -> dict:
    """Worker: one run (in its own process); never raises, a crash becomes status 'failed'."""
    from . import runner

    try:
        return runner.run_case(params, run_dir=run_dir, force=force, quiet=True, plot=False,
                               analyze=analyze, variables=variables)
    except Exception as exc:  # noqa: BLE001 - a sweep survives any one point
        return {"case": params.get("case"), "status": "failed", "message": f"{type(exc).__name__}: {exc}",
                "run_dir": run_dir}


def run_sweep(name_or_path, jobs: int = 1, overrides: dict | None = None, force: bool = False,
              out_root: Path | str | None = None, variables: dict | None = None, analyze: bool = True,
              plot: bool = True, quiet: bool = False) -> Path:
    """Run every point on `jobs` processes, write sweep.csv (+ sweep.png); returns the csv path."""
    from . import runner

    sw = load_sweep(name_or_path)
    points = sweep_points(name_or_path, overrides)
    root = Path(out_root) if out_root else runner.RUNS_DIR / sw["name"]
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, flush=True))
    archived = runner._archive(root)  # a previous sweep is kept whole, never overwritten
    if archived:
        say(f"previous sweep kept in {archived}")
    root.mkdir(parents=True, exist_ok=True)
    say(f"sweep {sw['name']}: {sw['key']} over {len(sw['values'])} values, {len(points)} runs, "
        f"{jobs} at a time -> {root}/")
    t0 = time.time()
    results: dict[str, dict] = {}
    with ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
        futures = {pool.submit(_run_point, pt.params, str(root / pt.name), force, variables, analyze): pt
                   for pt in points}
        for fut in as_completed(futures):
            pt = futures[fut]
            try:
                info = fut.result()
            except Exception as exc:  # the worker process itself died
                info = {"status": "failed", "message": f"worker died: {exc}"}
            results[pt.name] = info
            say(f"  [{len(results)}/{len(points)}] {pt.name}: {info.get('status')}"
                + (f" ({info.get('message')})" if info.get("status") != "ok" else "")
                + f"  {time.time() - t0:.1f} s")
    rows = aggregate(sw, points, results)
    csv_path = root / "sweep.csv"
    write_csv(csv_path, rows)
    if plot:
        try:
            plot_sweep(rows, root / "sweep.png", sw["key"])
        except Exception as exc:  # the table is written; a plotting failure is only reported
            say(f"  sweep.png not drawn: {type(exc).__name__}: {exc}")
    n_ok = sum(r["status"] == "ok" for r in rows)
    say(f"sweep {sw['name']}: {n_ok}/{len(rows)} points ok in {time.time() - t0:.1f} s; table {csv_path}")
    return csv_path


def _tip_mean(info: dict) -> float:
    """tip_y_mean_last of a run: from the analysis' summary.json if it has it, else the thermo figures."""
    import json

    summ = Path(info["run_dir"]) / "summary.json" if info.get("run_dir") else None
    if summ is not None and summ.is_file():
        try:
            data = json.loads(summ.read_text())
            if isinstance(data.get("tip_y_mean_last"), (int, float)):
                return float(data["tip_y_mean_last"])
        except (ValueError, OSError):
            pass
    return float((info.get("figures") or {}).get("tip_y_mean_last", math.nan))


def aggregate(sw: dict, points: list[SweepPoint], results: dict[str, dict]) -> list[dict]:
    """One row per swept value (see module docstring)."""
    rows = []
    by_value: dict = {}
    for pt in points:
        by_value.setdefault(_point_name(sw["key"], pt.value), []).append(pt)
    for name, pts in by_value.items():
        base = next(pt for pt in pts if not pt.twin)
        info = results.get(base.name, {"status": "missing"})
        statuses = [results.get(pt.name, {"status": "missing"}).get("status") or "failed" for pt in pts]
        status = max(statuses, key=lambda s: STATUS_ORDER.index(s) if s in STATUS_ORDER else len(STATUS_ORDER))
        tip = _tip_mean(info) if info.get("status") == "ok" else math.nan
        energy = float((info.get("figures") or {}).get("bond_energy_mean_last", math.nan)) \
            if info.get("status") == "ok" else math.nan
        k_eff = math.nan
        twin = next((pt for pt in pts if pt.twin), None)
        if twin is not None:
            tinfo = results.get(twin.name, {})
            if info.get("status") == "ok" and tinfo.get("status") == "ok":
                tip2 = _tip_mean(tinfo)
                dF = math.sqrt(sum(d * d for d in base.params["tip_force_delta"]))
                dy = abs(tip2 - tip)
                k_eff = dF / dy if dy > 0 else math.inf
        rows.append({"v": base.value, "tip_y_mean_last": tip, "k_eff": k_eff,
                     "bond_energy_total": energy, "status": status})
    return rows


def write_csv(path: Path, rows: list[dict]) -> None:
    cols = ["v", "tip_y_mean_last", "k_eff", "bond_energy_total", "status"]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({c: (f"{r[c]:.10g}" if isinstance(r[c], float) else r[c]) for c in cols})


def plot_sweep(rows: list[dict], path: Path, key: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r["status"] == "ok"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.5), constrained_layout=True)
    a1.plot([r["v"] for r in ok], [r["tip_y_mean_last"] for r in ok], "o-")
    a1.set_xlabel(key)
    a1.set_ylabel("tip y, mean of last part (m)")
    fin = [r for r in ok if math.isfinite(r["k_eff"])]
    a2.plot([r["v"] for r in fin], [r["k_eff"] for r in fin], "s-", color="C1")
    a2.set_xlabel(key)
    a2.set_ylabel("k_eff = dF / |d tip y| (N/m)")
    bad = [r for r in rows if r["status"] != "ok"]
    if bad:
        a1.set_title("not ok: " + ", ".join(f"{r['v']} ({r['status']})" for r in bad), fontsize=8)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
