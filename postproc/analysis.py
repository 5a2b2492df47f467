"""Analysis of a run folder: tip trajectory, curvature, bond and contact energy, bead spread, k_eff.

A run folder (``runs/<case>/``) holds, from the deck renderer, ``params.json``;
from the runner, ``run.json`` (optional: case, status, n_particles, dt, steps,
wall_s, message); from LIGGGHTS, ``dump.atoms`` (or ``dump.atoms.gz``) and
``log.liggghts``. `analyze_run` writes next to them:

- ``summary.json``   scalars (schema in docs/postproc.md)
- ``tip.csv``        time, x, y, z, step                       (one row per dump frame)
- ``energy.csv``     time, stretch, bend, total, contact, step (J)
- ``curvature.csv``  time, step, s_<s_i>... : curvature (1/m) at interior node i, whose
                     arc position along the rest core is s_i (m) (column name ``s_0.0075``)
- ``centreline.csv`` step, time, node, s, x, y, z              (core nodes, every frame)

Definitions used throughout (see docs/postproc.md):

- the run's last part: the frames with step >= step_0 + (1 - w) (step_last - step_0), w = the case's
  ``keff_window`` (run.keff_window, 0.25 by default: the last quarter; a params.json without it: 0.25);
  a run fix settle/stop ended: the frames of its passing checks. ``tip_y_mean_last`` and every other
  ``*_mean_last`` figure average it, here and in a sweep's table, whether the run was analysed or not
  (``last_part``);
- bead spread: distance of each bead centre from the nearest segment of the core
  centreline (the polyline through the core nodes), m;
- effective stiffness from two runs differing only in tip load:
  k_eff = |F_y,high - F_y,low| / |tip_y_mean_last,high - tip_y_mean_last,low|, N/m.
"""
from __future__ import annotations

import contextlib
import json
import math
import re
import warnings
from pathlib import Path

import numpy as np

from jamcommon import names
from jamcommon.errors import UserError
from jamcommon.run_folder import RunFolder

from . import loading
from .loading import Protocol
from .params import flat, has_feature, vacuum_summary

DUMP_NAMES = RunFolder.DUMPS
LOG_NAME = RunFolder.LOG
SUMMARY_NAME = RunFolder.SUMMARY
LAST_PART = 0.25  # the last part's fraction for a params.json without keff_window

REQUIRED_SUMMARY_KEYS = ("case", "status", "n_particles", "dt", "steps", "wall_s", "tip_final", "tip_y_min",
                         "tip_y_mean_last", "bond_energy", "curvature_max", "bead_spread")


# ---------------------------------------------------------------------------- run folder input
def _read_json(path: Path, required: bool):
    if not path.is_file():
        if required:
            raise UserError(f"{path}: no such file")
        return {}
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: expected a JSON object")
    return data


def _run_dir(run_dir) -> Path:
    """The run folder's path; UserError when it is missing, not a folder, or no run folder (RunFolder.check)."""
    return RunFolder(run_dir).check().dir


def load_params(run_dir) -> dict:
    """params.json of a run folder (required) as one flat mapping (postproc.params), with defaults for the
    optional keys."""
    run_dir = _run_dir(run_dir)
    params = flat(_read_json(run_dir / RunFolder.PARAMS, required=True))
    params.setdefault("core_type", names.CORE_TYPE)
    params.setdefault("bead_type", names.BEAD_TYPE)
    params.setdefault("bend_EI", 0.0)
    params.setdefault("case", run_dir.name)
    return params


def find_dump(run_dir) -> Path | None:
    return RunFolder(run_dir).dump


# ---------------------------------------------------------------------------- geometry helpers
def distance_to_polyline(points: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Distance of each point (m, 3) from the polyline through ``nodes`` (n, 3), (m,) m.

    Minimum over segments of the point-to-segment distance (a single node: point distance).
    """
    points = np.asarray(points, dtype=float)
    nodes = np.asarray(nodes, dtype=float)
    if len(nodes) == 1:
        return np.linalg.norm(points - nodes[0], axis=-1)
    a, b = nodes[:-1], nodes[1:]  # (s, 3)
    ab = b - a
    ab2 = np.einsum("sk,sk->s", ab, ab)
    ap = points[:, None, :] - a[None, :, :]  # (m, s, 3)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(ab2 > 0, np.einsum("msk,sk->ms", ap, ab) / ab2, 0.0)
    t = np.clip(t, 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    d = np.linalg.norm(points[:, None, :] - closest, axis=-1)
    return np.nanmin(d, axis=1) if d.size else np.zeros(len(points))


def last_part_mask(steps: np.ndarray, fraction: float = LAST_PART, settled: tuple[int, int] | None = None) -> np.ndarray:
    """Frames of the run's last part: step >= step_0 + (1 - fraction) (step_last - step_0); a run that fix
    settle/stop ended (``settled``: its passing checks' first and last step) the frames of its passing checks
    (its last part can still hold the approach to rest), or the last frame when none falls among them."""
    steps = np.asarray(steps, dtype=float)
    if steps.size == 0:
        return np.zeros(0, dtype=bool)
    if settled is not None:
        window = (steps >= settled[0]) & (steps <= settled[1])
        return window if window.any() else steps == steps[-1]
    return steps >= steps[0] + (1.0 - fraction) * (steps[-1] - steps[0])


def last_quarter_mask(steps: np.ndarray) -> np.ndarray:
    """Frames of the last quarter of the run: step >= step_0 + 0.75 (step_last - step_0)."""
    return last_part_mask(steps, 0.25)


_SETTLED = re.compile(re.escape(names.STATUS_PREFIX) + r" settled at step (\d+) time \S+ \(criteria .*?; (\d+) passing checks "
                      r"every (\d+) steps.*action stop\)")


def settled_window(log_path: Path) -> tuple[int, int] | None:
    """First and last step of the passing checks of a run that fix settle/stop ended (action stop), else None.

    Read from the fix's log line "jamrod-status: settled at step N ... W passing checks every E steps ...
    action stop" (docs/runs.md, "Stopping when settled"): the checks at N - (W - 1) E .. N all found the
    scene at rest, so those frames, not the run's last quarter, are its settled state.
    """
    if not Path(log_path).is_file():
        return None
    m = None
    for m in _SETTLED.finditer(Path(log_path).read_text(errors="replace")):
        pass
    if m is None:
        return None
    step, window, every = (int(g) for g in m.groups())
    return step - (window - 1) * every, step


def _finite(x):
    """JSON-safe scalar: None for NaN/inf."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _vec(v):
    return [_finite(c) for c in np.asarray(v, dtype=float).ravel()]


def _nanstat(fn, a):
    a = np.asarray(a, dtype=float)
    a = a[np.isfinite(a)]
    return _finite(fn(a)) if a.size else None


# ---------------------------------------------------------------------------- thermo
def thermo_table(log_path: Path):
    """All thermo rows of a log as one DataFrame, one row per step (``postproc.log.thermo``)."""
    from .log import thermo

    return thermo(log_path)


def _on_steps(df, keyword: str, steps: np.ndarray) -> np.ndarray:
    """Thermo column ``keyword`` at the dump steps (exact step, else linear in step; NaN outside)."""
    from .log import column

    out = np.full(len(steps), np.nan)
    if df is None or len(df) == 0 or "Step" not in df.columns:
        return out
    col = column(df, keyword)
    if col is None:
        return out
    s = df["Step"].to_numpy(dtype=float)
    v = col.to_numpy(dtype=float)
    inside = (steps >= s[0]) & (steps <= s[-1])
    out[inside] = np.interp(np.asarray(steps, dtype=float)[inside], s, v)
    return out


# ---------------------------------------------------------------------------- the analysis
SUMMARY_FIGURES = ("n_frames", "t_final", "n_core", "n_beads", "tip_initial", "tip_final", "tip_y_min",
                   "tip_y_mean_last", "tip_y_std_last", "tip_mean_last", "bond_energy_mean_last", "bond_energy",
                   "bond_energy_fix",
                   "contact_energy_final", "curvature_max", "curvature_max_s", "curvature_max_all", "bead_spread")
TABLES = RunFolder.TABLES
FORCE_DEFLECTION = RunFolder.FORCE_DEFLECTION
FORCE_DEFLECTION_COLUMNS = ("time_s", "deflection_m", "force_N", "phase")


def analyze_run(run_dir, *, write: bool = True) -> dict:
    """Analyse one run folder; writes summary.json and the CSV tables (unless write=False).

    Returns the summary dict. A failed run (run.json status != "ok") is analysed
    as far as its files go, and keeps its status and message.
    """
    from .dump import read_dump

    run_dir = _run_dir(run_dir)
    params = load_params(run_dir)
    summary = _summary_header(params, RunFolder(run_dir).run_record())
    dump_path = find_dump(run_dir)
    if dump_path is None:
        if summary["status"] == "ok":
            raise UserError(f"{run_dir}: no {' or '.join(DUMP_NAMES)} (the run reports status ok)")
        summary["notes"].append("no dump: nothing to analyse beyond run.json")
        if write:
            _write_json(run_dir / SUMMARY_NAME, summary)
        return summary
    with _warnings_into(summary["notes"]):
        traj = read_dump(dump_path, dt=summary["dt"])
    core, beads = _split_bodies(traj, params, dump_path, summary["notes"])
    steps = traj.steps
    times = traj.times if traj.times is not None else steps.astype(float)
    if traj.times is None:
        summary["notes"].append("no dt in run.json or params.json: 'time' columns hold step numbers")
    rest = _rest_lengths(core, params)
    s_nodes = np.concatenate([[0.0], np.cumsum(rest)])
    if summary["n_particles"] is None:
        summary["n_particles"] = traj.n_atoms
    summary.update(n_frames=traj.n_frames, t_final=_finite(times[-1]), n_core=core.n_atoms, n_beads=beads.n_atoms)
    tip = core.tip()
    last = last_part_mask(steps, _last_part_fraction(params), settled_window(run_dir / LOG_NAME))
    summary.update(_tip_figures(tip, last))
    energy = _core_energies(core, params, rest, summary)
    thermo = _thermo_figures(run_dir / LOG_NAME, summary)
    summary["bond_energy_mean_last"] = _thermo_mean(thermo, names.fix_output(names.CHAIN_FIX), steps[last])
    contact = _on_steps(thermo, names.fix_output(names.CONTACT_FIX), steps)
    summary["contact_energy_final"] = _finite(contact[-1])
    kappa, s_int = _curvature_figures(core, rest, s_nodes, summary)
    if beads.n_atoms:
        summary["bead_spread"] = _bead_spread(beads, core.positions)
    curve = _protocol_summary(thermo, params, summary)
    if summary["status"] != "ok" and not np.isfinite(core.positions[-1]).all():
        summary["notes"].append("non-finite core positions in the last frame (the run blew up)")
    if has_feature(params, "bag"):
        with _warnings_into(summary["notes"]):
            summary.update(_bag_figures(run_dir, summary))
    if write:
        _write_tables(run_dir, steps, times, tip, energy, contact, kappa, s_int, core.positions, s_nodes)
        summary["files"] = [SUMMARY_NAME, *TABLES]
        if curve is not None:
            curve.to_csv(run_dir / FORCE_DEFLECTION, index=False, columns=list(FORCE_DEFLECTION_COLUMNS))
            summary["files"].append(FORCE_DEFLECTION)
        _write_json(run_dir / SUMMARY_NAME, summary)
    return summary


@contextlib.contextmanager
def _warnings_into(notes: list):
    """The readers' warnings (a truncated last frame dropped, atoms missing from frames) as summary notes,
    and still as warnings: a dump cut mid-frame is analysed without its last frame, and says so."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    for w in caught:
        text = str(w.message)
        if text not in notes:
            notes.append(text)
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def _last_part_fraction(params: dict) -> float:
    w = params.get("keff_window")
    return float(w) if isinstance(w, (int, float)) and 0 < w <= 1 else LAST_PART


def last_part(run_dir) -> dict:
    """The run's last-part figures alone (module docstring): tip_y_mean_last, tip_y_std_last, tip_mean_last
    from the dump's frames, bond_energy_mean_last from the thermo rows between the part's first and last
    frame. What a run not analysed reports, the same numbers analyze_run writes; {} without a dump."""
    from .dump import read_dump

    run_dir = _run_dir(run_dir)
    params = load_params(run_dir)
    dump_path = find_dump(run_dir)
    if dump_path is None:
        return {}
    traj = read_dump(dump_path)
    if "type" not in traj or traj.n_frames == 0:
        return {}
    core = traj.select(type=int(params["core_type"]))
    if core.n_atoms == 0:
        return {}
    steps = traj.steps
    last = last_part_mask(steps, _last_part_fraction(params), settled_window(run_dir / LOG_NAME))
    out = _tip_figures(core.tip(), last)
    thermo = thermo_table(run_dir / LOG_NAME) if (run_dir / LOG_NAME).is_file() else None
    out["bond_energy_mean_last"] = _thermo_mean(thermo, names.fix_output(names.CHAIN_FIX), steps[last])
    return {k: out[k] for k in LAST_PART_FIGURES}


LAST_PART_FIGURES = ("tip_y_mean_last", "tip_y_std_last", "tip_mean_last", "bond_energy_mean_last")


def _thermo_mean(thermo, keyword: str, steps: np.ndarray):
    """Mean of a thermo column over the rows from the first to the last of ``steps`` (None without rows)."""
    from .log import column

    if thermo is None or len(thermo) == 0 or "Step" not in thermo.columns or len(steps) == 0:
        return None
    col = column(thermo, keyword)
    if col is None:
        return None
    s = thermo["Step"].to_numpy()
    rows = (s >= steps[0]) & (s <= steps[-1])
    return _nanstat(np.mean, col.to_numpy(dtype=float)[rows])


def _protocol_summary(thermo, params: dict, summary: dict):
    """The loading protocol's force-deflection curve (None without one) and its figures into the summary."""
    protocol = Protocol.from_params(params)
    curve = _force_deflection(thermo, protocol) if protocol else None
    if curve is not None:
        summary.update(_protocol_figures(curve, protocol, params, summary["notes"]))
    elif protocol:
        summary["notes"].append("the run ended before the load started: no force-deflection curve")
    return curve


def _bag_figures(run_dir: Path, summary: dict) -> dict:
    """A bag run's packing, contact and cap figures (postproc.bag_analysis); a note instead when its inputs
    are missing from a run that did not finish."""
    from .bag_analysis import analyze_bag

    try:
        return analyze_bag(run_dir)
    except UserError as exc:
        if summary["status"] == "ok":
            raise
        summary["notes"].append(f"no bag figures: {exc}")
        return {}


def _force_deflection(thermo, protocol: Protocol):
    """The protocol's samples from the thermo table (DataFrame with FORCE_DEFLECTION_COLUMNS and KinEng), or None."""
    import pandas as pd

    from .log import column

    if thermo is None or len(thermo) == 0:
        return None
    d = column(thermo, names.fix_output(names.LOAD_FIX, 1))
    f = column(thermo, names.fix_output(names.LOAD_FIX, 2))
    if d is None or f is None or "Time" not in thermo.columns:
        return None
    t = thermo["Time"].to_numpy(dtype=float)
    phase = protocol.phase_names(t)
    ke = column(thermo, "KinEng")
    table = pd.DataFrame({"time_s": t, "deflection_m": d.to_numpy(dtype=float), "force_N": f.to_numpy(dtype=float),
                          "phase": phase, "kinetic_energy_J": ke.to_numpy(dtype=float) if ke is not None else np.nan})
    table = table[phase != ""].reset_index(drop=True)
    return table if len(table) else None  # the run ended before the load started


def _protocol_figures(curve, protocol: Protocol, params: dict, notes: list) -> dict:
    """Stiffness, yield, residual, hysteresis and the quasi-static check of a protocol run (postproc.loading)."""
    resp = loading.analyse(curve["time_s"], curve["deflection_m"], curve["force_N"], curve["kinetic_energy_J"],
                           protocol, initial_range=float(params.get("load_initial_range_m") or 0.0),
                           secant_at=float(params.get("load_secant_at") or 0.0),
                           ke_bound=float(params.get("load_ke_bound") or 0.01))
    if not resp.quasi_static:
        ratio = resp.ke_over_work_max
        notes.append("not quasi-static: kinetic energy reached "
                     + (f"{ratio:.3g}" if ratio is not None else "an unknown fraction")
                     + f" of the load's work (bound {params.get('load_ke_bound')}): load more slowly (load_rate)")
    if curve["time_s"].iloc[-1] < protocol.end - 1e-6 * protocol.phase_time:
        notes.append("the run ended before the protocol did: the later phases are missing")
    return resp.as_dict()


def _summary_header(params: dict, run: dict) -> dict:
    """What the run folder says before any dump is read (run.json over params.json); figures None."""
    summary = {
        "case": run.get("case", params.get("case")),
        "status": run.get("status", "unknown"),
        "message": run.get("message", ""),
        "n_particles": run.get("n_particles"),
        "dt": _finite(run.get("dt", params.get("dt"))),
        "steps": run.get("steps", params.get("steps")),
        "wall_s": _finite(run.get("wall_s")),
        "variables": run.get("variables") or {},
        "tip_force": params.get("tip_force"),
        "vacuum": vacuum_summary(params),
        "dim": params.get("dim"),
        "notes": [],
    }
    summary.update({key: None for key in SUMMARY_FIGURES})
    return summary


def _split_bodies(traj, params: dict, dump_path: Path, notes: list):
    """The core and the beads of a trajectory, by params.json's atom types; UserError without a core."""
    if "type" not in traj:
        raise UserError(f"{dump_path}: dump has no column 'type' (columns: {' '.join(traj.columns)})")
    traj.positions  # raises a UserError naming the file and column 'x' when positions are missing
    core_type, bead_type = int(params["core_type"]), int(params["bead_type"])
    core = traj.select(type=core_type)
    if core.n_atoms == 0:
        raise UserError(f"{dump_path}: no atoms of core_type {core_type} (types present: "
                        f"{sorted(set(traj.types.tolist()))})")
    if params.get("n_core") is not None and int(params["n_core"]) != core.n_atoms:
        notes.append(f"params.json n_core = {params['n_core']} but the dump has {core.n_atoms} core atoms")
    return core, traj.select(type=bead_type)


def _rest_lengths(core, params: dict) -> np.ndarray:
    """Rest length of every bond (m): params.json's rest_length, else the first frame's spacing."""
    n_core = core.n_atoms
    if params.get("rest_length") is not None and n_core >= 2:
        return np.full(n_core - 1, float(params["rest_length"]))
    return core.rest_lengths() if n_core >= 2 else np.zeros(0)


def _tip_figures(tip: np.ndarray, last: np.ndarray) -> dict:
    """Tip position first, last, lowest and over the run's last part (``last``: last_part_mask), m."""
    return {
        "tip_initial": _vec(tip[0]),
        "tip_final": _vec(tip[-1]),
        "tip_y_min": _nanstat(np.min, tip[:, 1]),
        "tip_y_mean_last": _nanstat(np.mean, tip[last, 1]),
        "tip_y_std_last": _nanstat(np.std, tip[last, 1]),
        "tip_mean_last": [_nanstat(np.mean, tip[last, k]) for k in range(3)],
    }


def _core_energies(core, params: dict, rest: np.ndarray, summary: dict):
    """Stretch, bend and total energy per frame (J), the formulas of fix chain/kelvinvoigt (postproc.geometry)."""
    if params.get("kbond") is not None and core.n_atoms >= 2:
        energy = core.bond_energy(kbond=float(params["kbond"]), bend=float(params.get("bend_EI") or 0.0),
                                  rest_lengths=rest)
        summary["bond_energy"] = {"stretch": _finite(energy.stretch[-1]), "bend": _finite(energy.bend[-1]),
                                  "total": _finite(energy.total[-1])}
        return energy.stretch, energy.bend, energy.total
    summary["notes"].append("no kbond in params.json (or fewer than 2 core nodes): no bond energy")
    nan = np.full(core.n_frames, np.nan)
    return nan, nan, nan


def _thermo_figures(log_path: Path, summary: dict):
    """The log's thermo table (None without a log); the chain fix's own last energies into the summary."""
    if not log_path.is_file():
        summary["notes"].append(f"no {LOG_NAME}: no contact energy")
        return None
    from .log import column

    thermo = thermo_table(log_path)
    chain = names.CHAIN_FIX
    fix = {}
    for key, keyword in (("stretch", names.fix_output(chain, 1)), ("bend", names.fix_output(chain, 2)),
                         ("total", names.fix_output(chain))):
        c = column(thermo, keyword) if len(thermo) else None
        fix[key] = _finite(c.iloc[-1]) if c is not None and len(c) else None
    if any(v is not None for v in fix.values()):
        fix["step"] = int(thermo["Step"].iloc[-1])
        summary["bond_energy_fix"] = fix
    return thermo


def _curvature_figures(core, rest: np.ndarray, s_nodes: np.ndarray, summary: dict):
    """Curvature at the interior nodes per frame (1/m) and their arc length; its largest values into the summary."""
    if core.n_atoms < 3:
        return np.zeros((core.n_frames, 0)), np.zeros(0)
    kappa = core.curvature(rest_lengths=rest)  # (F, n-2)
    s_int = s_nodes[1:-1]
    final = kappa[-1]
    if np.isfinite(final).any():
        i = int(np.nanargmax(np.where(np.isfinite(final), final, -np.inf)))
        summary["curvature_max"] = _finite(final[i])
        summary["curvature_max_s"] = _finite(s_int[i])
    summary["curvature_max_all"] = _nanstat(np.max, kappa)
    return kappa, s_int


def _bead_spread(beads, x: np.ndarray) -> dict:
    """Mean and largest bead distance from the core's centreline (m), last and first frame."""
    def spread(k):
        d = distance_to_polyline(beads.positions[k], x[k][np.isfinite(x[k]).all(axis=1)])
        return {"mean": _nanstat(np.mean, d), "max": _nanstat(np.max, d)}

    fin, ini = spread(-1), spread(0)
    return {"mean": fin["mean"], "max": fin["max"], "initial_mean": ini["mean"], "initial_max": ini["max"]}


def _write_tables(run_dir: Path, steps, times, tip, energy, contact, kappa, s_int, x, s_nodes) -> None:
    """tip.csv, energy.csv, curvature.csv and centreline.csv (schema in docs/postproc.md)."""
    import pandas as pd

    stretch, bend, total = energy
    pd.DataFrame({"time": times, "x": tip[:, 0], "y": tip[:, 1], "z": tip[:, 2], "step": steps}) \
        .to_csv(run_dir / RunFolder.TIP, index=False)
    pd.DataFrame({"time": times, "stretch": stretch, "bend": bend, "total": total, "contact": contact,
                  "step": steps}).to_csv(run_dir / RunFolder.ENERGY, index=False)
    curv = pd.DataFrame(kappa, columns=[f"s_{s:.6g}" for s in s_int])
    curv.insert(0, "step", steps)
    curv.insert(0, "time", times)
    curv.to_csv(run_dir / RunFolder.CURVATURE, index=False)
    F, n = x.shape[:2]
    pd.DataFrame({"step": np.repeat(steps, n), "time": np.repeat(times, n), "node": np.tile(np.arange(n), F),
                  "s": np.tile(s_nodes, F), "x": x[..., 0].ravel(), "y": x[..., 1].ravel(),
                  "z": x[..., 2].ravel()}).to_csv(run_dir / RunFolder.CENTRELINE, index=False)


def _write_json(path: Path, data: dict) -> None:
    from jamcommon.jsonio import write_json

    write_json(path, data)


def load_summary(run_dir, *, refresh: bool = False) -> dict:
    """summary.json of a run folder, running `analyze_run` first if it is missing (or refresh)."""
    run_dir = _run_dir(run_dir)
    path = run_dir / SUMMARY_NAME
    if refresh or not path.is_file():
        return analyze_run(run_dir)
    return _read_json(path, required=True)


def final_curvature(run_dir) -> tuple[np.ndarray, np.ndarray]:
    """(s_i, kappa_i) of curvature.csv's last frame: rest arc position (m) and curvature (1/m)
    of every interior node (analyses the run first if the table is missing)."""
    run_dir = _run_dir(run_dir)
    path = run_dir / RunFolder.CURVATURE
    if not path.is_file():
        analyze_run(run_dir)
    import pandas as pd

    table = pd.read_csv(path)
    cols = [c for c in table.columns if c.startswith("s_")]
    return np.array([float(c[2:]) for c in cols]), table[cols].iloc[-1].to_numpy()


def effective_stiffness(run_dir_low, run_dir_high) -> float:
    """k_eff = |F_y,high - F_y,low| / |tip_y_mean_last,high - tip_y_mean_last,low|, N/m.

    Two runs of the same segment under two tip loads (params.json ``tip_force``,
    component y, N); the deflections are the mean tip y over the last quarter of
    each run (summary.json ``tip_y_mean_last``, analysed if missing). A secant
    stiffness: the tip load increment per unit tip deflection increment.
    """
    forces, ys = [], []
    for d in (run_dir_low, run_dir_high):
        params = load_params(d)
        tf = params.get("tip_force")
        if not isinstance(tf, (list, tuple)) or len(tf) < 2:
            raise UserError(f"{Path(d) / 'params.json'}: no tip_force [fx, fy, fz]")
        y = load_summary(d).get("tip_y_mean_last")
        if y is None:
            raise UserError(f"{d}: no finite tip_y_mean_last (no dump, or the run blew up)")
        forces.append(float(tf[1]))
        ys.append(float(y))
    dF, dy = abs(forces[1] - forces[0]), abs(ys[1] - ys[0])
    if dF == 0:
        raise UserError(f"{run_dir_low} and {run_dir_high} have the same tip force {forces[0]} N: no stiffness")
    if dy == 0:
        raise UserError(f"{run_dir_low} and {run_dir_high} have the same mean tip y: infinite stiffness")
    return dF / dy
