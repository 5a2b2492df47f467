"""The files of a run folder that the Python API and the ParaView export read, through ``RunFolder``
(jamcommon.run_folder), the one place their names are written down.

Each reader takes the run folder and raises ``UserError`` naming the file when it is missing or
unreadable (``optional=True``: None instead when it is missing).
"""
from __future__ import annotations

from pathlib import Path

from jamcommon.errors import UserError
from jamcommon.run_folder import RunFolder
from postproc.params import flat

PARAMS = RunFolder.PARAMS
RUN = RunFolder.RUN
SUMMARY = RunFolder.SUMMARY
LOG = RunFolder.LOG
TIP = RunFolder.TIP
FORCE_DEFLECTION = RunFolder.FORCE_DEFLECTION
BAG_MESH = RunFolder.BAG_MESH
CONTACTS = RunFolder.CONTACTS
SWEEP_TABLE = RunFolder.SWEEP_TABLE
SWEEP_RECORD = RunFolder.SWEEP_RECORD


def folder(run_dir) -> Path:
    """The run folder, checked: a folder with params.json, run.json or summary.json."""
    return RunFolder(run_dir).check().dir


def is_run_folder(path) -> bool:
    """Whether ``path`` is a folder holding params.json, run.json or summary.json."""
    rf = RunFolder(path)
    return rf.dir.is_dir() and any(rf.has(n) for n in (PARAMS, RUN, SUMMARY))


def read_json(run_dir, name: str, optional: bool = False) -> dict | None:
    rf = RunFolder(run_dir)
    if optional and not rf.has(name):
        return None
    return rf.read_json(name, required=True)


def case_params(run_dir) -> dict:
    """params.json as one flat mapping of the case's keys (postproc.params.flat)."""
    return flat(RunFolder(run_dir).params())


def read_csv(run_dir, name: str, optional: bool = False):
    import pandas as pd

    path = RunFolder(run_dir).path(name)
    if not path.is_file():
        if optional:
            return None
        raise UserError(f"{path}: no such table (`jamrod analyze {run_dir}` writes it)")
    try:
        return pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: unreadable table ({exc})") from None


def dump(run_dir) -> Path:
    path = RunFolder(run_dir).dump
    if path is None:
        raise UserError(f"{run_dir}: no {' or '.join(RunFolder.DUMPS)}")
    return path


def optional_file(run_dir, name: str) -> Path | None:
    path = RunFolder(run_dir).path(name)
    return path if path.is_file() else None


def figures(run_dir) -> list[Path]:
    """The figures `jamrod plot` drew into the folder (*.png), sorted by name."""
    return sorted(Path(run_dir).glob("*.png"))
