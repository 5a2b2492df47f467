"""The files of a run folder that the Python API and the ParaView export read: the one place here that
names them (postproc.analysis and postproc.names name what the analysis and the decks write).

Each reader takes the run folder and raises ``UserError`` naming the file when it is missing or
unreadable (``optional=True``: None instead when it is missing).
"""
from __future__ import annotations

import json
from pathlib import Path

from postproc import analysis, names
from postproc.errors import UserError

PARAMS = "params.json"
RUN = "run.json"
SUMMARY = analysis.SUMMARY_NAME
LOG = analysis.LOG_NAME
TIP = "tip.csv"
FORCE_DEFLECTION = analysis.FORCE_DEFLECTION
BAG_MESH = names.BAG_MESH_FILE
CONTACTS = names.CONTACT_DUMP_FILE


def folder(run_dir) -> Path:
    """The run folder, checked: a folder with params.json, run.json or summary.json."""
    path = Path(run_dir)
    if not path.is_dir():
        raise UserError(f"{path}: no such run folder")
    if not any((path / name).is_file() for name in (PARAMS, RUN, SUMMARY)):
        raise UserError(f"{path}: not a run folder (no {PARAMS}, {RUN} or {SUMMARY}; `jamrod run` writes them)")
    return path


def read_json(run_dir, name: str, optional: bool = False) -> dict | None:
    path = Path(run_dir) / name
    if not path.is_file():
        if optional:
            return None
        raise UserError(f"{path}: no such file")
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: expected a JSON object")
    return data


def case_params(run_dir) -> dict:
    """params.json's keys with its resolved case (``parameters``) merged over them."""
    data = read_json(run_dir, PARAMS)
    merged = {k: v for k, v in data.items() if k != "parameters"}
    merged.update(data.get("parameters") or {})
    return merged


def read_csv(run_dir, name: str, optional: bool = False):
    import pandas as pd

    path = Path(run_dir) / name
    if not path.is_file():
        if optional:
            return None
        raise UserError(f"{path}: no such table (`jamrod analyze {run_dir}` writes it)")
    try:
        return pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: unreadable table ({exc})") from None


def dump(run_dir) -> Path:
    path = analysis.find_dump(run_dir)
    if path is None:
        raise UserError(f"{run_dir}: no {' or '.join(analysis.DUMP_NAMES)}")
    return path


def optional_file(run_dir, name: str) -> Path | None:
    path = Path(run_dir) / name
    return path if path.is_file() else None


def figures(run_dir) -> list[Path]:
    """The figures `jamrod plot` drew into the folder (*.png), sorted by name."""
    return sorted(Path(run_dir).glob("*.png"))
