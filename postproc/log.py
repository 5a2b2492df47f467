"""Read the thermo tables of a LIGGGHTS/LAMMPS log file.

``read_log(path)`` returns one pandas DataFrame per thermo table (one per
``run`` command), columns named from the table's header line (the line whose
first word is ``Step``, e.g. ``Step Atoms KinEng f_vac f_core[1] f_core[2]``).

A table ends at the ``Loop time`` line, at an ``ERROR`` line, or at the end of
the file: the partial table of a run that died is kept. Lines inside a table
that are not a row of numbers of the header's width (``WARNING: ...`` and
``INFO: ...`` messages LIGGGHTS prints between thermo rows, a last row cut short
when the run was killed) are skipped. ``Step`` is an integer column, the others
float. ``thermo_style multi`` blocks are not tables and are not read.

Column names: LIGGGHTS 3.8 (old-LAMMPS ``Thermo::parse_fields``) prints a
``c_ID``/``f_ID``/``v_ID`` keyword as the first 8 characters of ``ID[...]``
without the prefix: ``f_vac`` appears as ``vac``, ``f_core[1]`` as ``core[1]``.
Use `column(df, "f_core[1]")`, which accepts either spelling.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from jamcommon.errors import UserError


def _numbers(fields, width):
    if len(fields) != width:
        return None
    try:
        return [float(f) for f in fields]
    except ValueError:
        return None


def read_log(path) -> list:
    """Thermo tables of a log file, as a list of DataFrames (possibly empty)."""
    import pandas as pd

    path = Path(path)
    try:
        text = path.read_text(errors="replace")
    except FileNotFoundError:
        raise UserError(f"{path}: no such log file") from None
    except OSError as exc:
        raise UserError(f"{path}: cannot read log ({exc})") from None

    tables = []
    header, rows = None, []

    def close():
        if header is not None:
            df = pd.DataFrame(np.array(rows, dtype=float).reshape(len(rows), len(header)), columns=header)
            if "Step" in df.columns:
                df["Step"] = df["Step"].round().astype(np.int64)
            tables.append(df)

    for line in text.splitlines():
        fields = line.split()
        if not fields:
            continue
        if fields[0] == "Step" and len(fields) > 1 and _numbers(fields, len(fields)) is None:
            close()  # a header directly after a table (no Loop time line) starts a new table
            header, rows = fields, []
            continue
        if header is None:
            continue
        if fields[0] == "Loop" and line.lstrip().startswith("Loop time") or fields[0].startswith("ERROR"):
            close()
            header, rows = None, []
            continue
        values = _numbers(fields, len(header))
        if values is not None:
            rows.append(values)
    close()
    return tables


def thermo_name(keyword: str) -> str:
    """The header LIGGGHTS 3.8 prints for a thermo keyword: ``f_core[1]`` -> ``core[1]``."""
    if keyword[:2] in ("c_", "f_", "v_"):
        return keyword[2:][:8]
    return keyword


def column(df, keyword: str):
    """Column ``keyword`` of a thermo table under either spelling (``f_vac`` or ``vac``), or None."""
    for name in (keyword, thermo_name(keyword)):
        if name in df.columns:
            return df[name]
    return None


def thermo(path):
    """All thermo rows of a log as one DataFrame, one row per step, in step order.

    A step printed twice (the last row of one ``run`` and the first of the next) keeps its
    last row. A table that starts at step S replaces every earlier row from S on: the log of a
    run resumed from its restart file at S (``jamrod run --resume``, the log appended to) reads
    as one run, without the rows the interrupted part printed past S. An empty DataFrame when the log has no table (or does not exist yet, while a
    run starts).
    """
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        return pd.DataFrame()
    tables = read_log(path)
    if not tables:
        return pd.DataFrame()
    if any("Step" not in t.columns for t in tables):
        df = pd.concat(tables, ignore_index=True, sort=False)
        if "Step" in df.columns:
            df = df.drop_duplicates("Step", keep="last").sort_values("Step").reset_index(drop=True)
        return df
    parts = []
    for t in tables:
        if len(t) == 0:
            continue
        first = int(t["Step"].iloc[0])
        parts = [q[q["Step"] < first] for q in parts]
        parts.append(t)
    df = pd.concat(parts or tables[:1], ignore_index=True, sort=False)
    return df.drop_duplicates("Step", keep="last").sort_values("Step").reset_index(drop=True)


def _loop_sum(path, field, kind):
    """Sum of one field of the log's ``Loop time of T on P procs for N steps ...`` lines; None if none."""
    path = Path(path)
    if not path.is_file():
        return None
    total = None
    for line in path.read_text(errors="replace").splitlines():
        if line.startswith("Loop time of "):
            try:
                total = (total or kind(0)) + kind(line.split()[field])
            except (IndexError, ValueError):
                pass
    return total


def loop_time(path) -> float | None:
    """Wall time of the time-step loops (s): the sum of the log's ``Loop time of T`` lines; None if none."""
    return _loop_sum(path, 3, float)


def loop_steps(path) -> int | None:
    """Steps of the time-step loops: the sum of the log's ``... for N steps`` (a run ended early counts
    the steps it did); None if none."""
    return _loop_sum(path, 8, int)
