"""Sweeps: a family of runs of one case over a swept key, run in parallel, aggregated.

A sweep file (``cases/3d_vacuum_sweep.toml``)::

    sweep = "vacuum.level"          # the swept case key (table.key, or its flat name)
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
- status: ok, or the worst status of the point's runs;
- then, when the runs' summary.json have them (SUMMARY_COLUMNS), the loading protocol's stiffness, yield
  and hysteresis and a bag's solid fraction, coordination number and cap force (``nan`` where a point has none).

and ``sweep.png`` plots tip_y_mean_last and k_eff against the swept value.
Given a plain case instead of a sweep file, the sweep is the seed's vacuum sweep
(vacuum_level 0, 0.1, ..., 1 with k_eff) of that case.

``run_sweep(..., resume=True)`` (``jamrod sweep NAME --resume``) goes on with a sweep folder:
points whose run.json says ``ok`` are kept as they are (not rerun, their folders untouched),
the others continue from their last restart file (``jamrod run --resume``) or start again.
``emit(...)`` (``--emit slurm|commands DIR``) writes every point as a rendered run folder plus
a Slurm job-array script (one point per array index) or a command list (one ``jamrod run
... --resume FOLDER`` line per point, for xargs, GNU parallel or any scheduler: a line run
twice continues where the first stopped); ``collect(...)`` (``--collect DIR``) aggregates the
same table from whatever finished and lists the points that did not. Every sweep folder has
``sweep.json``: the sweep, its ``--set`` and ``--var`` values and its points.
"""
from __future__ import annotations

import csv
import json
import math
import shlex
import shutil
import sys
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from ..case import cases, schema
from jamcommon import jsonio
from jamcommon.errors import UserError
from jamcommon.jsonio import write_json
from jamcommon.run_folder import RunFolder

DEFAULT_KEY = "vacuum_level"
DEFAULT_VALUES = [round(0.1 * i, 10) for i in range(11)]
STATUS_ORDER = ["ok", "unstable", "refused", "failed", "interrupted", "running", "pending", "missing"]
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
    key = schema.lookup(data["sweep"]) if isinstance(data["sweep"], str) else None
    if key is None:
        raise UserError(f"{path}: key 'sweep' = {data['sweep']!r} is not a case key (give it as table.key, "
                        f"e.g. \"vacuum.level\", or by its flat name)")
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


def check_variables(points: list[SweepPoint], variables: dict | None) -> None:
    """UserError for a --var the points' decks or cases refuse (jamrod.run.variables), before any point runs."""
    if not variables:
        return
    from ..deck import scene
    from . import runner

    for pt in points:
        runner._checked_variables(pt.params, scene.render_case(pt.params), variables)


def _run_point(params: dict, run_dir: str, force: bool, variables: dict | None, analyze: bool,
               resume: bool = False) -> dict:
    """Worker: one run (in its own process); never raises, a crash becomes status 'failed'.

    resume: continue the run folder (from its last restart file) when it holds a rendered run.
    """
    from . import runner

    try:
        folder = Path(run_dir)
        resume = resume and RunFolder(folder).is_run_folder()
        return runner.run_case(params, run_dir=run_dir, force=force, quiet=True, plot=False,
                               analyze=analyze, variables=variables, resume=resume)
    except Exception as exc:  # noqa: BLE001 - a sweep survives any one point
        return {"case": params.get("case"), "status": "failed", "message": f"{type(exc).__name__}: {exc}",
                "run_dir": run_dir}


def run_sweep(name_or_path, jobs: int = 1, overrides: dict | None = None, force: bool = False,
              out_root: Path | str | None = None, variables: dict | None = None, analyze: bool = True,
              plot: bool = True, quiet: bool = False, resume: bool = False) -> Path:
    """Run every point on `jobs` processes, write sweep.csv (+ sweep.png); returns the csv path.

    resume: go on with the sweep folder: ``ok`` points are kept, the others resumed or rerun.
    """
    from . import runner

    sw = load_sweep(name_or_path)
    points = sweep_points(name_or_path, overrides)
    check_variables(points, variables)
    root = Path(out_root) if out_root else runner.RUNS_DIR / sw["name"]
    runner.writable(root)
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, flush=True))
    results: dict[str, dict] = {}
    if resume:
        _check_sweep_folder(root, sw, points, overrides, variables)
        for pt in points:
            info = _point_info(root / pt.name)
            if info.get("status") == "ok" and RunFolder(root / pt.name).has(RunFolder.SUMMARY):
                results[pt.name] = info
        say(f"sweep {sw['name']}: resuming {root}/: {len(results)} of {len(points)} runs ok, kept")
    else:
        archived = runner._archive(root)  # a previous sweep is kept whole, never overwritten
        if archived:
            say(f"previous sweep kept in {archived}")
    root.mkdir(parents=True, exist_ok=True)
    write_json(root / RunFolder.SWEEP_RECORD, _sweep_record(sw, points, overrides, variables))
    todo = [pt for pt in points if pt.name not in results]
    say(f"sweep {sw['name']}: {sw['key']} over {len(sw['values'])} values, {len(todo)} runs, "
        f"{jobs} at a time -> {root}/")
    t0 = time.time()
    interrupted = False
    # Workers ignore Ctrl-C; their LIGGGHTS processes do not (engine.start_liggghts), stop, and come
    # back as `interrupted` runs, while points not yet started are cancelled.
    with ProcessPoolExecutor(max_workers=max(1, jobs), initializer=_ignore_sigint) as pool:
        futures = {pool.submit(_run_point, pt.params, str(root / pt.name), force, variables, analyze, resume): pt
                   for pt in todo}
        pending = set(futures)
        while pending:
            try:
                for fut in as_completed(pending):
                    pending.discard(fut)
                    pt = futures[fut]
                    try:
                        info = fut.result()
                    except Exception as exc:  # the worker process itself died
                        info = {"status": "failed", "message": f"worker died: {exc}"}
                    results[pt.name] = info
                    say(f"  [{len(results)}/{len(points)}] {pt.name}: {info.get('status')}"
                        + (f" ({info.get('message')})" if info.get("status") != "ok" else "")
                        + f"  {time.time() - t0:.1f} s")
            except KeyboardInterrupt:
                interrupted = True
                pending = {f for f in pending if not f.cancel()}
    if interrupted:
        say(f"sweep {sw['name']} interrupted: continue with `jamrod sweep {name_or_path} --resume"
            + (f" -o {root}" if out_root else "") + "` (the same --set and --var)")
    rows, csv_path = _write_table(sw, points, results, root, plot, say)
    n_ok = sum(r["status"] == "ok" for r in rows)
    say(f"sweep {sw['name']}: {n_ok}/{len(rows)} points ok in {time.time() - t0:.1f} s; table {csv_path}")
    return csv_path


def _ignore_sigint() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _sweep_record(sw: dict, points: list[SweepPoint], overrides: dict | None, variables: dict | None) -> dict:
    """sweep.json: what the sweep folder holds, so --resume and --collect can check it is this sweep."""
    return {"sweep": sw, "overrides": dict(overrides or {}), "variables": dict(variables or {}),
            "points": [{"name": pt.name, "value": pt.value, "twin": pt.twin, "overrides": pt.overrides}
                       for pt in points]}


def _check_sweep_folder(root: Path, sw: dict, points: list[SweepPoint], overrides, variables) -> None:
    """UserError unless `root` is a folder of this sweep (same points, --set and --var values)."""
    path = Path(root) / RunFolder.SWEEP_RECORD
    try:
        old = json.loads(path.read_text())
    except (OSError, ValueError):
        raise UserError(f"{root}: not a sweep folder (no readable sweep.json; `jamrod sweep` or "
                        f"`jamrod sweep --emit` writes it)") from None
    new = json.loads(jsonio.dumps(_sweep_record(sw, points, overrides, variables)))
    diff = [k for k in ("sweep", "overrides", "variables", "points") if old.get(k) != new[k]]
    if diff:
        detail = "; ".join(f"{k}: {old.get(k)!r} -> {new[k]!r}" for k in diff)
        raise UserError(f"{root}: holds another sweep ({detail}); run it anew without --resume")


def _point_info(folder: Path) -> dict:
    """A point's run.json (its run_dir set to where the folder is now), or {} when it has none."""
    try:
        info = json.loads((Path(folder) / RunFolder.RUN).read_text())
    except (OSError, ValueError):
        return {}
    info["run_dir"] = str(folder)
    return info


def emit(name_or_path, kind: str, out_dir: Path | str, np: int = 1, overrides: dict | None = None,
         force: bool = False, variables: dict | None = None) -> Path:
    """Write the sweep's points as rendered run folders and a Slurm script or command list.

    kind ``commands``: ``commands.txt``, one ``jamrod run`` line per point; ``slurm``: also
    ``sweep.slurm``, a job array with one point per index and ``np`` MPI ranks per task.
    Returns the file to hand to the scheduler.
    """
    from ..deck import scene as decks

    if kind not in ("slurm", "commands"):
        raise UserError(f"--emit {kind!r}: expected slurm or commands")
    sw = load_sweep(name_or_path)
    points = sweep_points(name_or_path, overrides)
    check_variables(points, variables)
    root = Path(out_dir).resolve()
    from .runner import writable

    writable(root)
    if root.exists() and any(root.iterdir()):
        raise UserError(f"--emit {kind} {out_dir}: the folder exists and is not empty (emit into a new one; "
                        f"`--collect {out_dir}` aggregates what is there)")
    root.mkdir(parents=True, exist_ok=True)
    lines = []
    for pt in points:
        folder = root / pt.name
        decks.write_case(pt.params, folder)
        write_json(folder / RunFolder.RUN, {"case": pt.params["case"], "status": "pending", "overrides": pt.overrides,
                                         "variables": dict(variables or {}), "np": np, "run_dir": str(folder)})
        lines.append(_run_command(pt, folder, np, force, variables))
    write_json(root / RunFolder.SWEEP_RECORD, _sweep_record(sw, points, overrides, variables))
    commands = root / "commands.txt"
    commands.write_text("".join(line + "\n" for line in lines))
    if kind == "commands":
        return commands
    script = root / "sweep.slurm"
    body = [
        "#!/bin/bash",
        f"# Slurm job array of sweep {sw['name']}: {len(points)} runs, one per array index, {np} MPI rank(s) each.",
        f"# Submit: sbatch {script}   (again after a time limit: each run continues from its restart file)",
        f"# Then: jamrod sweep {name_or_path} --collect {root}",
        f"#SBATCH --job-name={sw['name']}",
        f"#SBATCH --array=0-{len(points) - 1}",
        f"#SBATCH --ntasks={np}",
        f"#SBATCH --output={root}/slurm-%A_%a.out",
        "set -u",
        'case "${SLURM_ARRAY_TASK_ID:?run this script with sbatch}" in',
    ]
    for i, (pt, line) in enumerate(zip(points, lines)):
        body.append(f"  {i}) {line} ;;  # point {pt.name}")
    body += ['  *) echo "no sweep point for array index ${SLURM_ARRAY_TASK_ID}" >&2; exit 2 ;;', "esac", ""]
    script.write_text("\n".join(body))
    return script


def _toml(value) -> str:
    """A --set value in TOML syntax (what jamrod.case.cases.parse_override reads back)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def _run_command(pt: SweepPoint, folder: Path, np: int, force: bool, variables: dict | None) -> str:
    """`jamrod run CASE --set ... --resume FOLDER`: runs the point, or continues it if it was stopped."""
    exe = shutil.which("jamrod")
    words = [exe] if exe else [sys.executable, "-m", "jamrod"]
    words += ["run", str(cases.source_path(pt.params["source"]).resolve())]
    for key, value in pt.overrides.items():
        words += ["--set", f"{key}={_toml(value)}"]
    for key, value in (variables or {}).items():
        words += ["--var", f"{key}={value}"]
    if np > 1:
        words += ["--np", str(np)]
    if force:
        words.append("--force")
    words += ["--resume", str(folder)]
    return " ".join(shlex.quote(w) for w in words)


def collect(name_or_path, out_dir: Path | str, overrides: dict | None = None, variables: dict | None = None,
            plot: bool = True) -> tuple[Path, list[tuple[str, str]]]:
    """Aggregate an emitted (or local) sweep folder into its sweep.csv, whatever has finished.

    Returns the csv path and the (point, status) of every run that is not ``ok``.
    """
    sw = load_sweep(name_or_path)
    points = sweep_points(name_or_path, overrides)
    root = Path(out_dir)
    if not root.is_dir():
        raise UserError(f"--collect {out_dir}: no such folder")
    if variables is None and (root / RunFolder.SWEEP_RECORD).is_file():
        try:
            variables = json.loads((root / RunFolder.SWEEP_RECORD).read_text()).get("variables") or {}
        except ValueError:
            pass
    _check_sweep_folder(root, sw, points, overrides, variables)
    results = {}
    for pt in points:
        info = _point_info(root / pt.name)
        results[pt.name] = info if info else {"status": "missing"}
    rows, csv_path = _write_table(sw, points, results, root, plot, lambda *a: None)
    not_done = [(pt.name, results[pt.name].get("status") or "missing") for pt in points
                if results[pt.name].get("status") != "ok"]
    return csv_path, not_done


def _tip_mean(info: dict) -> float:
    """tip_y_mean_last of a run: from the analysis' summary.json if it has it, else the thermo figures."""
    import json

    summ = Path(info["run_dir"]) / RunFolder.SUMMARY if info.get("run_dir") else None
    if summ is not None and summ.is_file():
        try:
            data = json.loads(summ.read_text())
            if isinstance(data.get("tip_y_mean_last"), (int, float)):
                return float(data["tip_y_mean_last"])
        except (ValueError, OSError):
            pass
    return float((info.get("figures") or {}).get("tip_y_mean_last", math.nan))


# Summary keys a sweep table carries as extra columns when its runs report them: the loading protocol's
# stiffness and yield (postproc/loading.py) and a bag's settled packing and cap force (postproc/bag_analysis.py).
SUMMARY_COLUMNS = ("initial_stiffness_N_per_m", "secant_stiffness_N_per_m", "yield_force_N", "hysteresis_per_cycle_J",
                   "solid_fraction", "coordination_number", "axial_force_cap_N")


def _summary_figures(info: dict) -> dict:
    """The SUMMARY_COLUMNS a run's summary.json has (numbers only; a list is taken as its first cycle's value)."""
    import json

    summ = Path(info["run_dir"]) / RunFolder.SUMMARY if info.get("run_dir") else None
    if info.get("status") != "ok" or summ is None or not summ.is_file():
        return {}
    try:
        data = json.loads(summ.read_text())
    except (ValueError, OSError):
        return {}
    out = {}
    for key in SUMMARY_COLUMNS:
        value = data.get(key)
        if isinstance(value, list) and value:
            value = value[0]
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            out[key] = float(value)
    return out


def _write_table(sw: dict, points, results: dict, root: Path, plot: bool, say):
    """sweep.csv (and sweep.png) of the points' results; returns (rows, csv path). A plot failure is only said."""
    rows = aggregate(sw, points, results)
    csv_path = root / RunFolder.SWEEP_TABLE
    write_csv(csv_path, rows)
    if plot:
        try:
            plot_sweep(rows, root / RunFolder.SWEEP_FIGURE, sw["key"])
        except Exception as exc:  # the table is what a sweep is for: a plotting failure is reported, not fatal
            say(f"  sweep.png not drawn: {type(exc).__name__}: {exc}")
    return rows, csv_path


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
                     "bond_energy_total": energy, "status": status, **_summary_figures(info)})
    return rows


def write_csv(path: Path, rows: list[dict]) -> None:
    cols = ["v", "tip_y_mean_last", "k_eff", "bond_energy_total", "status"]
    cols += [c for c in SUMMARY_COLUMNS if any(c in r for r in rows)]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({c: (f"{r[c]:.10g}" if isinstance(r[c], float) else r[c]) if c in r else "nan" for c in cols})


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
