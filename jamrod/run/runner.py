"""Run one case into its run folder: render, check stability, run LIGGGHTS, analyse.

``run_case(case, overrides, np=1, force=False, run_dir=None)`` writes into
``runs/<case>/`` (or ``run_dir``):

    in.deck, params.json    the rendered deck and its resolved parameters
    log.liggghts            LIGGGHTS' log (thermo: energies of f_core and f_vac, tip position)
    dump.atoms              id type x y z vx vy vz radius [f_vac] every dump_every steps
    run.json                {case, status, n_particles, dt, steps, wall_s, returncode, message, ...}
    summary.json            postproc.analysis.analyze_run's (merging run.json), or run.json's
                            status alone when the analysis is missing or fails

``resume=True`` continues the interrupted run in ``run_dir`` from its last restart file
(``jamrod.run.resume``: same case or refused, dump cut at the seam, log appended). A run
stopped by Ctrl-C, SIGTERM or a signal that killed LIGGGHTS from outside has status
``interrupted``; while it goes, run.json says ``running`` with the step reached and the last
restart step.

status: ``ok``; ``interrupted``; ``refused`` (dt above the stability limit: by jamrod's check, or
by a fix's own); ``unstable`` (fix guard/blowup stopped the run, or NaN/inf or a
blown-up tip in the thermo output of a finished run; log and dumps kept);
``failed`` (any other LIGGGHTS error). A stopped run's status is read from the
prefix its fix puts before the message, ``jamrod-status: <status> ``
(src/run_status.h), and from nothing else: an error line without it is
``failed``. An existing
run folder is never overwritten: it is renamed ``<folder>.<timestamp>`` first.
Long runs print progress (step, simulated time, ETA) from the thermo lines
LIGGGHTS flushes to its log.
"""
from __future__ import annotations

import re
import signal
import subprocess
import sys
import threading
from collections.abc import Mapping
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from jamcommon import names
from jamcommon.errors import UserError
from jamcommon.jsonio import write_json
from jamcommon.run_folder import RunFolder
from postproc import log

from ..case import cases, stability
from ..deck import scene as decks
from ..paths import RUNS_DIR
from . import engine, report
from . import resume as resuming

LOG = RunFolder.LOG


def default_run_dir(p: dict) -> Path:
    """runs/<case>, or runs/<case>__key-value... when overrides were given."""
    name = p["case"]
    if p["overrides"]:
        tag = "__".join(f"{k}-{_slug(v)}" for k, v in sorted(p["overrides"].items()))
        name = f"{name}__{tag}"
    return RUNS_DIR / name


def _slug(v) -> str:
    if isinstance(v, (list, tuple)):
        return "_".join(_slug(x) for x in v)
    if isinstance(v, float):
        return f"{v:g}"
    return str(v).replace("/", "_").replace(" ", "")


def _archive(run_dir: Path) -> Path | None:
    """Move an existing, non-empty run folder aside (never lose results); returns its new path."""
    if not run_dir.exists() or not any(run_dir.iterdir()):
        return None
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    target = run_dir.with_name(f"{run_dir.name}.{stamp}")
    n = 1
    while target.exists():
        n += 1
        target = run_dir.with_name(f"{run_dir.name}.{stamp}-{n}")
    run_dir.rename(target)
    return target


def thermo_figures(log_path: Path) -> dict:
    """The last thermo row's tip position and energies, and whether every row is finite: the run's blow-up
    check (its reported figures are the analysis', postproc.analysis; the last part's: ``last_part``)."""
    table = log.thermo(log_path)
    if len(table) == 0 or "Time" not in table.columns:
        return {}
    out = {"thermo_rows": len(table), "time_final": float(table["Time"].iloc[-1])}
    for keyword, key in (("v_tip_y", "tip_y"), ("v_tip_x", "tip_x"), (names.fix_output(names.CHAIN_FIX), "bond_energy"),
                         ("KinEng", "kinetic_energy"), (names.fix_output(names.CONTACT_FIX), "contact_energy")):
        col = log.column(table, keyword)
        if col is not None:
            out[f"{key}_final"] = float(col.iloc[-1])
    out["finite"] = bool(np.isfinite(table.to_numpy(dtype=float)).all())
    return out


# ok: a run that finished; interrupted: one stopped by a signal from outside (Ctrl-C, SIGTERM);
# the stop statuses: one LIGGGHTS stopped with an error, read from its message prefix.
STATUSES = ("ok", "interrupted", "refused", "unstable", "failed")
# The statuses of a stopped run, each with its message prefix (src/run_status.h's JAMROD_STATUS_*).
STOP_STATUSES = ("refused", "unstable", "failed")
# The prefix opens the error line's message: "ERROR: " (error->all) or "ERROR on proc N: " (error->one) before it.
_PREFIXED = re.compile(r"^ERROR(?: on proc \d+)?: " + re.escape(names.STATUS_PREFIX) + r" (\w+) ")


def stop_status(message: str) -> str:
    """The status a stopped run's error line names in its prefix; ``failed`` without one."""
    m = _PREFIXED.match(message)
    return m.group(1) if m and m.group(1) in STOP_STATUSES else "failed"


def _classify(returncode: int, message: str, figures: dict, p: dict) -> str:
    if returncode != 0:
        return stop_status(message)
    if figures and not figures.get("finite", True):
        return "unstable"
    tip = figures.get("tip_y_final")
    if tip is not None and abs(tip) > 20 * p["core_length"]:
        return "unstable"
    return "ok"


class _Progress:
    """Prints step / simulated time / ETA from the log's thermo lines while a run goes."""

    def __init__(self, log_path: Path, p: dict, label: str, stream=sys.stdout, every: float = 2.0):
        self.log_path, self.p, self.label, self.stream, self.every = log_path, p, label, stream, every
        self.start = time.time()
        self.tty = hasattr(stream, "isatty") and stream.isatty()

    def poll(self) -> None:
        table = log.thermo(self.log_path)
        if len(table) == 0 or "Step" not in table.columns:
            return
        step = int(table["Step"].iloc[-1])
        total = self.p["steps"]
        frac = min(1.0, step / total) if total else 1.0
        el = time.time() - self.start
        s0 = self.p.get("start_step", 0)  # a resumed run started there
        done = (step - s0) / (total - s0) if total > s0 else 1.0
        eta = el * (1 - done) / done if done > 0 else float("nan")
        msg = (f"  {self.label}: step {step}/{total}  t = {step * self.p['dt']:.4g} s "
               f"({100 * frac:.0f} %)  elapsed {el:.1f} s  ETA {eta:.1f} s")
        if self.tty:
            self.stream.write("\r" + msg + "   ")
        else:
            self.stream.write(msg + "\n")
        self.stream.flush()

    def done(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def _resume_start(run_dir: Path, p, say) -> dict:
    """Where a resumed run starts: {"step", "restart", "resumed_from"}, or {"finished", "info"}.

    UserError if run_dir is not a run folder of this case (jamrod.run.resume.check_run_folder).
    """
    old = resuming.check_run_folder(run_dir, p)
    if old.get("status") == "ok":
        if not RunFolder(run_dir).has(RunFolder.SUMMARY):  # stopped between the run and its analysis
            say(f"{p['case']}: {run_dir} ran to its end; analysing it")
            _finish(Path(run_dir), old, analyze=True, plot=False, say=say)
        else:
            say(f"{p['case']}: {run_dir} already finished (status ok): nothing to resume")
        return {"finished": True, "info": old}
    found = resuming.newest_whole_restart(run_dir, LOG)
    history = old.get("resumed_from") or []
    if found is None:
        say(f"{p['case']}: {run_dir} has no whole restart file: running it from the start")
        return {"step": 0, "resumed_from": history}
    step, path = found
    return {"step": step, "restart": path, "resumed_from": history}


# Signals that stop a run from outside (Ctrl-C, a scheduler, kill, a closed terminal): the run is
# interrupted, and resumable. Any other end by a signal (a segfault, an abort) is a crash: failed.
_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL, signal.SIGHUP)


class _Stop(Exception):
    """SIGTERM (a scheduler's time limit, kill): stop the run like Ctrl-C."""


def _supervise(deck: str, run_dir: Path, np: int, variables, log_arg, timeout, progress, info) -> dict:
    """Run LIGGGHTS, record progress in run.json, keep the newest restart files; stop it on Ctrl-C/SIGTERM.

    Returns {"proc": CompletedProcess, "interrupted": bool} or {"error": exception}.
    """
    out_path = run_dir / RunFolder.STDOUT
    previous = None
    if threading.current_thread() is threading.main_thread():
        def _term(signum, frame):
            raise _Stop()
        previous = signal.signal(signal.SIGTERM, _term)
    interrupted = False
    try:
        proc = engine.start_liggghts(deck, run_dir, out_path, np=np, variables=variables, log=log_arg)
    except Exception as exc:  # launcher missing: reported as a failed run
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        return {"error": exc}
    t0 = time.time()
    info["status"] = "running"
    info["pid"] = proc.pid
    write_json(run_dir / RunFolder.RUN, info)
    next_poll = time.time() + 2.0
    try:
        while proc.poll() is None:
            try:
                proc.wait(0.2)
            except subprocess.TimeoutExpired:
                pass
            if timeout is not None and time.time() - t0 > timeout:
                proc.kill()
                proc.wait()
                return {"error": TimeoutError(f"the run took longer than {timeout:g} s (timeout)")}
            if time.time() >= next_poll and proc.poll() is None:
                _record_progress(run_dir, info)
                if progress:
                    progress.poll()
                next_poll = time.time() + (progress.every if progress and progress.tty else 10.0)
    except (KeyboardInterrupt, _Stop) as stop:
        interrupted = True
        # a Ctrl-C at the terminal has reached LIGGGHTS (or mpirun) already; SIGTERM to jamrod did not
        engine.stop_run(proc, signalled=isinstance(stop, KeyboardInterrupt))
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        if progress and progress.tty:
            progress.done()
    _record_progress(run_dir, info)
    resuming.prune_restarts(run_dir)
    text = out_path.read_text(errors="replace") if out_path.is_file() else ""
    return {"proc": subprocess.CompletedProcess(deck, proc.returncode, stdout=text, stderr=""),
            "interrupted": interrupted}


def _supervise_retrying(deck: str, run_dir: Path, np: int, variables, log_arg, timeout, progress, info,
                        say) -> dict:
    """_supervise, and once more when the launch died before LIGGGHTS started (engine.launch_failed:
    Open MPI's start-up failed); a second such failure is a failed run whose message is Open MPI's."""
    for attempt in (1, 2):
        before = engine.files_state(run_dir, (LOG, resuming.DUMP))
        result = _supervise(deck, run_dir, np, variables, log_arg, timeout, progress, info)
        proc = result.get("proc")
        if proc is None or result.get("interrupted") or not engine.launch_failed(
                proc.returncode, proc.stdout, engine.files_state(run_dir, (LOG, resuming.DUMP)) != before):
            return result
        why = engine.launch_message(proc.stdout, proc.returncode)
        if attempt == 2:
            return {"error": RuntimeError(f"LIGGGHTS did not start, twice: {why}")}
        info["launch_retry"] = why
        say(f"{info['case']}: the launch failed before LIGGGHTS started ({why}); trying once more")


def _record_progress(run_dir: Path, info: dict) -> None:
    """run.json: the step reached and the newest restart file (the folder tells how far it got)."""
    try:
        info["step_reached"] = resuming.last_step_seen(run_dir, LOG)
    except Exception:  # a log being written: try again at the next poll
        return
    files = resuming.restart_files(run_dir)
    info["last_restart"] = max(files) if files else None
    resuming.prune_restarts(run_dir)
    write_json(run_dir / RunFolder.RUN, info)


def _interrupted_message(run_dir: Path, p, info: dict) -> str:
    found = resuming.newest_whole_restart(run_dir, LOG)
    where = f"restart file of step {found[0]}" if found else "no whole restart file yet: it starts again"
    step = info.get("step_reached")
    at = f"at step {step} of {info['steps']}" if step is not None and step >= 0 else "before its first step"
    ranks = f" --np {info['np']}" if info.get("np", 1) > 1 else ""
    return (f"stopped {at} ({where}); "
            f"continue with: jamrod run {p['case']}{ranks} --resume {run_dir}")


def run_case(case: str | Path | Mapping, overrides: dict | None = None, np: int = 1, force: bool = False,
             run_dir: Path | str | None = None, analyze: bool = True, plot: bool = True,
             quiet: bool = False, variables: dict | None = None, timeout: float | None = None,
             resume: bool = False) -> dict:
    """Render, check, run and analyse one case; returns the run.json dict.

    ``case`` is a name/path (loaded with ``overrides``) or an already resolved
    case (``cases.Case``). ``variables`` are passed to LIGGGHTS as ``-var NAME VALUE`` (checked against the
    deck and the case: jamrod.run.variables; recorded in run.json). Raises UserError only for problems
    before a run folder exists (a broken case file, a --var the deck refuses, an output folder that cannot
    be written); everything after is reported through ``status``.
    """
    p = case if isinstance(case, Mapping) else cases.load_case(case, overrides)
    run_dir = Path(run_dir) if run_dir else default_run_dir(p)
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, flush=True))
    deck = decks.build(p)
    values, checked = _checked_variables(p, deck.text, variables)
    start = _resume_start(run_dir, p, say) if resume else None
    if start is not None and start.get("finished"):
        return start["info"]
    writable(run_dir)
    archived = None if resume else _archive(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    deck_path = decks.write(deck, run_dir)
    if archived:
        say(f"{p['case']}: previous results kept in {archived}")
    info = _record(p, run_dir, np, force, values, checked, start)
    rep = stability.assess(checked)
    info["stability"] = rep.as_dict()
    refusal = rep.message() if not rep.ok else stability.loading_rate_message(checked)
    if refusal and not force:
        info.update(status="refused", message=refusal)
        _finish(run_dir, info, analyze=False, plot=False, say=say)
        return info
    say(f"{p['case']}: {info['n_particles']} particles, dt = {info['dt']:g} s "
        f"({rep.fraction:.2f} of dt_crit {rep.dt_crit:.3g} s, {rep.limiting.name}), {info['steps']} steps"
        + (f", {np} MPI ranks" if np > 1 else ""))
    step0 = (start or {}).get("step", 0)
    if step0 > 0:
        kept = resuming.prepare(run_dir, step0)
        deck_path = run_dir / RunFolder.RESUME_DECK
        deck_path.write_text(decks.render_case(p, resume={"restart": start["restart"].name, "step": step0,
                                                          "log": LOG}))
        info["resumed_from"].append(step0)
        say(f"{p['case']}: resuming {run_dir} from {start['restart'].name} (step {step0}; {kept} dump frames kept)")
    t0 = time.time()
    progress = None if quiet else _Progress(run_dir / LOG, dict(p, steps=info["steps"], start_step=step0), p["case"])
    result = _supervise_retrying(deck_path.name, run_dir, np, variables, None if step0 > 0 else LOG, timeout,
                                 progress, info, say)
    info["wall_s"] = time.time() - t0
    _outcome(run_dir, p, info, result)
    _finish(run_dir, info, analyze=analyze, plot=plot, say=say)
    return info


def writable(folder: Path) -> None:
    """UserError naming the folder when it (or the nearest existing folder above it) cannot be written."""
    import os

    probe = Path(folder)
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise UserError(f"{folder}: {probe} is a file, not a folder: choose another output folder (-o)")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise UserError(f"{folder}: cannot write into {probe} (permission denied): choose another output folder "
                        f"(-o DIR)")


def _checked_variables(p, deck_text: str, variables: dict | None):
    """(the --var values as numbers, the case as the run sees it: with the --var values of case keys applied, so
    their checks and the stability check judge the values used); UserError for a --var the deck refuses."""
    from . import variables as deck_vars

    values, keyed = deck_vars.check(deck_text, variables or {})
    if not keyed:
        return values, p
    try:
        checked = cases.load_case(cases.source_path(p["source"]), {**p["overrides"], **keyed}, refuse_unused=False)
    except UserError as exc:
        raise UserError(f"--var {', '.join(f'{k}={v:g}' for k, v in keyed.items())}: {exc}") from None
    return values, checked


def _record(p, run_dir: Path, np: int, force: bool, values: dict, checked, start) -> dict:
    """run.json's first state: the case, its size, the time step and steps the run uses, how it was started."""
    n_particles = p["n_core"] + p["n_beads"] + p["n_membrane_nodes"]
    return {"case": p["case"], "status": None, "n_particles": n_particles, "dt": checked["dt"],
            "steps": int(values.get("steps", p["steps"])), "wall_s": 0.0, "returncode": None, "message": "",
            "np": np, "overrides": p["overrides"], "variables": dict(values),
            "run_dir": str(run_dir), "forced": bool(force), "restart_every": p["restart_every"],
            "resumed_from": list((start or {}).get("resumed_from", []))}


def _outcome(run_dir: Path, p, info: dict, result: dict) -> None:
    """The run's status, message and thermo figures into ``info``."""
    if "error" in result:
        info.update(status="failed", returncode=None, message=str(result["error"]))
        return
    proc = result["proc"]
    info["returncode"] = proc.returncode
    figures = thermo_figures(run_dir / LOG)
    info["figures"] = figures
    info["liggghts_loop_s"] = log.loop_time(run_dir / LOG)
    message = engine.error_message(run_dir, proc, LOG) if proc.returncode else ""
    status = "interrupted" if result.get("interrupted") or -proc.returncode in _STOP_SIGNALS else \
        _classify(proc.returncode, message, figures, p)
    if status == "interrupted":
        message = _interrupted_message(run_dir, p, info)
    if status == "unstable" and not message:
        message = "thermo output has NaN/inf or the tip left the scene: the run blew up"
    info.update(status=status, message=message)


def _finish(run_dir: Path, info: dict, analyze: bool, plot: bool, say) -> None:
    """Write run.json, then the analysis (or a fallback summary.json), then the figures; print the end lines."""
    folder = RunFolder(run_dir)
    write_json(folder.path(RunFolder.RUN), info)
    summary = _analyse(folder, info) if analyze and info["status"] == "ok" else None
    if summary is None:
        write_json(folder.path(RunFolder.SUMMARY), info)
    if info["status"] == "ok":  # the last part's figures, the analysis' definition whether it ran or not
        info.setdefault("figures", {}).update(_last_part(folder, summary))
    write_json(folder.path(RunFolder.RUN), info)
    figures_note = _plot(folder, info, plot)
    for line in report.end_lines(info, summary or {}, folder.dir, figures_note):
        say(line)


def _analyse(folder: RunFolder, info: dict) -> dict | None:
    """summary.json from postproc.analysis, or None (the failure recorded in info["analysis"])."""
    try:
        from postproc import analysis
    except ImportError as exc:
        info["analysis"] = f"unavailable: {exc}"
        return None
    try:
        summary = analysis.analyze_run(folder.dir)
    except Exception as exc:  # the run's results stay; the failure is recorded
        info["analysis"] = f"failed: {type(exc).__name__}: {exc}"
        return None
    return summary if folder.has(RunFolder.SUMMARY) else None


def _last_part(folder: RunFolder, summary: dict | None) -> dict:
    """tip_y_mean_last and the other last-part figures: summary.json's, or computed alike (no analysis)."""
    from postproc import analysis

    if summary is not None:
        return {k: summary.get(k) for k in analysis.LAST_PART_FIGURES}
    try:
        return analysis.last_part(folder.dir)
    except Exception as exc:  # an unreadable dump: the figures stay missing, the status says ok
        return {"last_part": f"not computed: {type(exc).__name__}: {exc}"}


def _plot(folder: RunFolder, info: dict, plot: bool) -> str:
    """Draw the figures of an ok run; the line that says where they are (or how to draw them)."""
    if info["status"] != "ok":
        return ""
    if not plot:
        return f"figures: jamrod plot {folder.dir}"
    try:
        from postproc import plots
    except ImportError:
        return f"figures: not drawn (postproc.plots missing); later: jamrod plot {folder.dir}"
    try:
        plots.plot_run(folder.dir)
    except Exception as exc:
        return f"figures: plotting failed ({type(exc).__name__}: {exc}); retry: jamrod plot {folder.dir}"
    return f"figures: {folder.dir}/*.png"
