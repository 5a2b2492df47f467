"""Resuming an interrupted run from its last LIGGGHTS restart file.

A run writes ``restart.<step>`` every ``restart_every`` steps (case key ``restart_interval``).
``check_run_folder(run_dir, p)`` checks that the folder is a run of the same case (naming the
keys that changed), ``newest_whole_restart(run_dir, log)`` says where to go on from: the newest
restart file known to be whole. ``prepare(run_dir, step)`` cuts ``dump.atoms``
before the frames the resumed run writes again (it writes frame ``step`` at its set-up and every
later one), so the dump holds every frame once; the log is appended to, and
``postproc.log.thermo`` lets the rows of the resumed run replace those of the interrupted one
from its first step on.

When is a restart file whole? LIGGGHTS writes the dump frame of a step before that step's
restart file, and flushes every frame, so a frame or thermo row of a *later* step proves the
restart finished. The newest restart without such proof may have been cut by the kill: the one
before it is used, and if there is no proof for any, the run starts again from step 0.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

from jamcommon import jsonio
from postproc import log
from jamcommon.errors import UserError
from jamcommon.run_folder import RunFolder


DUMP = RunFolder.DUMP
KEEP_RESTARTS = 2  # the newest may be cut short by a kill; the one before is whole


def restart_files(run_dir: Path) -> dict[int, Path]:
    """{step: path} of the run folder's restart.<step> files."""
    return RunFolder(run_dir).restart_files()


def prune_restarts(run_dir: Path, keep: int = KEEP_RESTARTS) -> None:
    """Delete all but the newest `keep` restart files."""
    files = restart_files(run_dir)
    for step in list(files)[:-keep] if keep else list(files):
        files[step].unlink(missing_ok=True)


def frame_offsets(path: Path) -> list[tuple[int, int]]:
    """(step, byte offset) of every ``ITEM: TIMESTEP`` header of a dump file."""
    if not path.is_file():
        return []
    buf = path.read_bytes()
    out = []
    for m in re.finditer(rb"ITEM: TIMESTEP\r?\n\s*(\d+)", buf):
        out.append((int(m.group(1)), m.start()))
    return out


def last_step_seen(run_dir: Path, log_name: str) -> int:
    """The latest step the run is known to have reached: its last dump frame or thermo row."""
    steps = [s for s, _ in frame_offsets(Path(run_dir) / DUMP)]
    table = log.thermo(Path(run_dir) / log_name)
    if len(table) and "Step" in table.columns:
        steps.append(int(table["Step"].max()))
    return max(steps) if steps else -1


def newest_whole_restart(run_dir: Path, log_name: str) -> tuple[int, Path] | None:
    """(step, path) of the newest restart file proved whole by a later dump frame or thermo row."""
    seen = last_step_seen(run_dir, log_name)
    files = restart_files(run_dir)
    whole = [s for s in files if s < seen]
    if not whole:
        return None
    s = max(whole)
    return s, files[s]


def changed_keys(run_dir: Path, p) -> list[str]:
    """Case keys whose resolved value differs between the run folder's params.json and `p`."""
    try:
        old = json.loads(RunFolder(run_dir).path(RunFolder.PARAMS).read_text())
    except (OSError, ValueError) as exc:
        raise UserError(f"{run_dir}: params.json unreadable ({exc}): not a jamrod run folder") from None
    old = old.get("parameters", old)  # params.json of an older jamrod: the resolved case in "parameters"
    new = json.loads(jsonio.dumps(p.params_json()))
    ignore = {"overrides", "source"}  # how a value was given, not what it is
    out = []
    for key in sorted(set(old) | set(new)):
        if key in ignore:
            continue
        if old.get(key, "<absent>") != new.get(key, "<absent>"):
            out.append(f"{key} ({old.get(key, '<absent>')!r} -> {new.get(key, '<absent>')!r})")
    return out


def read_run_json(run_dir: Path) -> dict:
    try:
        return json.loads(RunFolder(run_dir).path(RunFolder.RUN).read_text())
    except (OSError, ValueError):
        return {}


def check_run_folder(run_dir: Path, p) -> dict:
    """The folder's run.json; UserError if it is not a run folder or its case changed since."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise UserError(f"--resume {run_dir}: no such run folder")
    if not RunFolder(run_dir).is_run_folder():
        raise UserError(f"--resume {run_dir}: not a run folder (no params.json and in.deck; "
                        f"`jamrod run` or `jamrod sweep --emit` writes them)")
    info = read_run_json(run_dir)
    if info.get("case") not in (None, p["case"]):
        raise UserError(f"--resume {run_dir}: the folder holds a run of case {info.get('case')!r}, not {p['case']!r}")
    changed = changed_keys(run_dir, p)
    if changed:
        raise UserError(f"--resume {run_dir}: the case changed since the run (keys {', '.join(changed)}): "
                        f"run it anew without --resume, or give the same --set values")
    return info


def prepare(run_dir: Path, step: int) -> int:
    """Cut dump.atoms before its first frame at or after `step`; returns the frames kept."""
    path = Path(run_dir) / DUMP
    offsets = frame_offsets(path)
    kept = [(s, off) for s, off in offsets if s < step]
    cut = next((off for s, off in offsets if s >= step), None)
    if cut is not None:
        with open(path, "r+b") as fh:
            fh.truncate(cut)
    return len(kept)
