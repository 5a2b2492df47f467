"""Read LIGGGHTS/LAMMPS ``dump custom`` files (plain, or gzip by the ``.gz`` suffix) into a Trajectory.

How it reads (lammpsio-style, no per-line Python): the file is read once into
memory, the frame headers (``ITEM: TIMESTEP`` ... ``ITEM: ATOMS <columns>``)
are located with byte searches, and *all* atom lines of the file are then
parsed by ``pandas.read_csv`` (C parser) skipping the header lines: one call
per chunk of frames, chunks parsed in threads (one call for small files). Every column of the ``ITEM: ATOMS`` header is kept, unknown ones
(``radius``, ``f_vac``, ``c_*``...) included, and atoms are sorted by id in
every frame. Throughput ~175 MB/s on 2 cores, ~120 MB/s on one (bench/bench_postproc.py).

Frames whose atom count or id set changes (atoms lost from the box, inserted
later) are supported: the trajectory holds the union of all ids and an atom
absent from a frame is NaN there (a warning says so). A final frame cut short
(a run killed while writing: in its header, between lines or inside its last line) is dropped
with a warning; any other malformed
line is a `UserError` naming the file and the line.
"""
from __future__ import annotations

import gzip
import io
import os
import warnings
from pathlib import Path

import numpy as np

from jamcommon.errors import UserError
from .trajectory import Trajectory

CHUNK_BYTES = 8e6  # at least this many bytes of atom lines per parser call (and thread)

_POSITION_SETS = (("x", "y", "z"), ("xu", "yu", "zu"), ("xs", "ys", "zs"), ("xsu", "ysu", "zsu"))


def _read_bytes(path: Path) -> bytes:
    try:
        if path.suffix == ".gz":
            with gzip.open(path, "rb") as fh:
                return fh.read()
        return path.read_bytes()
    except FileNotFoundError:
        raise UserError(f"{path}: no such dump file") from None
    except IsADirectoryError:
        raise UserError(f"{path}: is a folder, not a dump file") from None
    except (OSError, EOFError, gzip.BadGzipFile) as exc:
        raise UserError(f"{path}: cannot read dump ({exc})") from None


class _Frame:
    __slots__ = ("step", "n", "box", "columns", "start", "end", "line", "header_lines")


def _scan_frames(buf: bytes, path: Path) -> list[_Frame]:
    """Locate every frame: its header values and the byte/line span of its atom block."""
    frames: list[_Frame] = []
    pos = 0
    line_no = 0  # 0-based line number of `pos`
    size = len(buf)

    def bad(lineno: int, what: str):
        raise UserError(f"{path}: line {lineno + 1}: {what}")

    def next_line(p: int):
        e = buf.find(b"\n", p)
        if e < 0:
            e = size
        return buf[p:e].strip(), e + 1

    while pos < size:
        if not buf.startswith(b"ITEM:", pos):
            if not buf[pos:pos + 200].strip():
                break  # trailing blank lines
            line, _ = next_line(pos)
            bad(line_no, f"expected an 'ITEM:' header line, found {line[:60]!r}")
        fr = _Frame()
        fr.step, fr.n, fr.box, fr.columns = None, None, None, None
        frame_line0 = line_no
        p, ln = pos, line_no
        while True:
            if p >= size:
                if frames:  # the writer stopped inside the last frame's header
                    warnings.warn(f"{path}: last frame is truncated (the file ends inside its header): dropped")
                    return frames
                bad(ln, "file ends inside a frame header")
            line, p2 = next_line(p)
            if not line.startswith(b"ITEM:"):
                bad(ln, f"expected an 'ITEM:' header line, found {line[:60]!r}")
            key = line[5:].strip()
            p, ln = p2, ln + 1
            if key.startswith(b"ATOMS") or key.startswith(b"ENTRIES"):  # a custom dump's atoms, a local dump's entries
                fr.columns = [c.decode() for c in key.split()[1:]]
                break
            try:
                if key == b"TIMESTEP":
                    val, p = next_line(p)
                    fr.step = int(val.split()[0])
                    ln += 1
                elif key in (b"NUMBER OF ATOMS", b"NUMBER OF ENTRIES"):
                    val, p = next_line(p)
                    fr.n = int(val.split()[0])
                    ln += 1
                elif key.startswith(b"BOX BOUNDS"):
                    rows = []
                    for _ in range(3):
                        val, p = next_line(p)
                        rows.append([float(v) for v in val.split()[:2]])
                        ln += 1
                    fr.box = rows
                else:  # ITEM: UNITS, ITEM: TIME ...: one value line each
                    _, p = next_line(p)
                    ln += 1
            except (ValueError, IndexError):
                bad(ln, f"cannot read the value of 'ITEM: {key.decode(errors='replace')}'")
        if fr.step is None or fr.n is None:
            bad(frame_line0, "frame header lacks 'ITEM: TIMESTEP' or 'ITEM: NUMBER OF ATOMS'")
        if not fr.columns:
            bad(ln - 1, "'ITEM: ATOMS' line names no columns")
        fr.start, fr.line, fr.header_lines = p, ln, ln - frame_line0
        nxt = buf.find(b"\nITEM:", p - 1)
        end = size if nxt < 0 else nxt + 1
        fr.end = end
        n_lines, cut_line = _atom_lines(buf, p, end)
        if n_lines != fr.n or nxt < 0 and cut_line:
            if nxt < 0 and n_lines <= fr.n:
                whole = n_lines - cut_line
                warnings.warn(f"{path}: last frame (step {fr.step}) is truncated ({whole} of {fr.n} atom lines): dropped")
                break
            bad(ln, f"frame at step {fr.step} declares {fr.n} atoms but has {n_lines} atom lines")
        frames.append(fr)
        pos, line_no = end, ln + n_lines
    return frames


def _atom_lines(buf: bytes, start: int, end: int) -> tuple[int, bool]:
    """(lines between start and end, whether the last has no newline: cut while it was written)."""
    cut_line = end > start and buf[end - 1:end] != b"\n"
    return buf.count(b"\n", start, end) + cut_line, cut_line


def read_frame(path, step: int | None = None) -> tuple[int, list[str], np.ndarray]:
    """(step, columns, values (n, ncol)) of one frame of a custom or ``dump local`` file: the last frame of
    ``step`` (a resumed run writes the steps after its restart file again), or the file's last frame.
    Only that frame's lines are parsed. UserError naming the file for a missing step or a malformed frame."""
    path = Path(path)
    buf = _read_bytes(path)
    frames = _scan_frames(buf, path)
    if not frames:
        raise UserError(f"{path}: no frames")
    pick = frames[-1] if step is None else next((fr for fr in reversed(frames) if fr.step == step), None)
    if pick is None:
        raise UserError(f"{path}: no frame at step {step} (steps {frames[0].step}..{frames[-1].step})")
    if pick.n == 0:
        return pick.step, pick.columns, np.zeros((0, len(pick.columns)))
    return pick.step, pick.columns, _parse_chunk(buf, [pick], len(pick.columns), path, r"\s+")


def read_frames(path) -> dict[int, tuple[list[str], np.ndarray]]:
    """{step: (columns, values (n, ncol))} of every frame of a custom or ``dump local`` file, the file
    scanned once (a resumed run's repeated step: its last frame). UserError as ``read_frame``."""
    path = Path(path)
    buf = _read_bytes(path)
    out = {}
    for fr in _scan_frames(buf, path):
        values = np.zeros((0, len(fr.columns))) if fr.n == 0 else \
            _parse_chunk(buf, [fr], len(fr.columns), path, r"\s+")
        out[fr.step] = (fr.columns, values)
    return out


def _locate_bad_line(buf: bytes, frames, ncol: int):
    """Error path only: the first atom line that does not hold `ncol` numbers, as (line, text)."""
    for fr in frames:
        for k, raw in enumerate(buf[fr.start:fr.end].split(b"\n")[:fr.n]):
            fields = raw.split()
            try:
                ok = len(fields) == ncol and len([float(f) for f in fields]) == ncol
            except ValueError:
                ok = False
            if not ok:
                return fr.line + k, raw.decode(errors="replace")[:80]
    return None, None


def _parse_chunk(buf: bytes, frames, ncol: int, path: Path, sep: str) -> np.ndarray:
    """Atom lines of consecutive frames, from the slice of `buf` they span, in one C-parser call."""
    import pandas as pd

    total = sum(fr.n for fr in frames)
    lo, hi = frames[0].start, frames[-1].end
    line0 = frames[0].line
    skip = set()
    for fr in frames[1:]:
        skip.update(range(fr.line - fr.header_lines - line0, fr.line - line0))
    df = pd.read_csv(io.BytesIO(buf[lo:hi]), sep=sep, header=None, skiprows=skip, nrows=total,
                     usecols=range(ncol), dtype=np.float64, engine="c", skip_blank_lines=False)
    data = df.to_numpy()
    if data.shape[0] != total:
        raise UserError(f"{path}: read {data.shape[0]} atom lines, the headers declare {total}")
    return data


def _chunks(frames, n_chunks: int):
    """Split frames into up to n_chunks runs of consecutive frames of similar byte size."""
    sizes = np.array([fr.end - fr.start for fr in frames], dtype=float)
    edges = np.searchsorted(np.cumsum(sizes), np.linspace(0, sizes.sum(), n_chunks + 1)[1:-1], side="right")
    bounds = [0, *sorted(set(int(e) for e in edges if 0 < e < len(frames))), len(frames)]
    return [frames[a:b] for a, b in zip(bounds[:-1], bounds[1:])]


def _threads() -> int:
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        n = os.cpu_count() or 1
    return max(1, min(n, 8))


def _parse_atoms(buf: bytes, frames, ncol: int, path: Path) -> np.ndarray:
    """All atom lines of all frames, (sum n, ncol) float64.

    One C-parser call per chunk of frames, the chunks parsed in threads (the
    parser releases the GIL): one call in all for files under ~16 MB.
    """
    import pandas as pd

    frames = [fr for fr in frames if fr.n > 0]
    if not frames:
        return np.empty((0, ncol))
    # Fast path: single-space separators (what LAMMPS writes, trailing space included).
    first = buf[frames[0].start:buf.find(b"\n", frames[0].start)]
    simple = not first.startswith(b" ") and b"  " not in first.rstrip() and b"\t" not in first
    size = frames[-1].end - frames[0].start
    n_chunks = min(_threads(), max(1, int(size // CHUNK_BYTES)), len(frames))
    chunks = _chunks(frames, n_chunks)
    for sep in ((" ", r"\s+") if simple else (r"\s+",)):
        try:
            if len(chunks) == 1:
                parts = [_parse_chunk(buf, chunks[0], ncol, path, sep)]
            else:
                from concurrent.futures import ThreadPoolExecutor

                with ThreadPoolExecutor(len(chunks)) as pool:
                    parts = list(pool.map(lambda c: _parse_chunk(buf, c, ncol, path, sep), chunks))
        except (ValueError, pd.errors.ParserError, IndexError) as exc:
            lineno, text = _locate_bad_line(buf, frames, ncol)
            if lineno is not None:
                raise UserError(f"{path}: line {lineno + 1}: expected {ncol} numbers, found {text!r}") from None
            if sep == " ":
                continue
            raise UserError(f"{path}: unreadable atom lines ({exc})") from None
        data = parts[0] if len(parts) == 1 else np.concatenate(parts)
        if sep == " " and np.isnan(data).any():
            continue  # irregular spacing shifted fields: parse again splitting on any whitespace
        return data
    return data


def read_dump(path, dt: float | None = None) -> Trajectory:
    """Read a custom dump into a `Trajectory` (every column kept, atoms sorted by id).

    Parameters
    ----------
    path : str or Path
        Dump file; gzip-compressed when the name ends in ``.gz``.
    dt : float, optional
        Timestep in s, so that ``traj.times = traj.steps * dt``; a run folder's
        ``params.json`` has it. Without it ``traj.times`` is None.

    Raises
    ------
    UserError
        Missing or unreadable file, malformed frame (file and line named),
        no ``id`` column, or frames whose column headers differ.
    """
    path = Path(path)
    buf = _read_bytes(path)
    frames = _scan_frames(buf, path)
    if not frames:
        raise UserError(f"{path}: no frames (no complete 'ITEM: TIMESTEP' ... 'ITEM: ATOMS' block)")
    columns = frames[0].columns
    for fr in frames[1:]:
        if fr.columns != columns:
            raise UserError(f"{path}: line {fr.line}: columns change at step {fr.step} "
                            f"({' '.join(fr.columns)} instead of {' '.join(columns)})")
    if "id" not in columns:
        raise UserError(f"{path}: dump has no column 'id' (columns: {' '.join(columns)})")
    ncol = len(columns)
    iid = columns.index("id")
    data = _parse_atoms(buf, frames, ncol, path)
    del buf

    counts = np.array([fr.n for fr in frames])
    steps = np.array([fr.step for fr in frames], dtype=np.int64)
    box = np.array([fr.box if fr.box is not None else [[np.nan, np.nan]] * 3 for fr in frames], dtype=float)

    if np.all(counts == counts[0]):
        arr = data.reshape(len(frames), counts[0], ncol)
        idcol = arr[:, :, iid]
        if not np.all(idcol[:, 1:] > idcol[:, :-1]):
            order = np.argsort(idcol, axis=1, kind="stable")
            order += (np.arange(len(frames)) * counts[0])[:, None]
            arr = data[order.ravel()].reshape(arr.shape)  # row gather: memcpy of whole rows
            idcol = arr[:, :, iid]
        if counts[0] > 1 and np.any(idcol[:, 1:] == idcol[:, :-1]):
            k = int(np.nonzero(np.any(idcol[:, 1:] == idcol[:, :-1], axis=1))[0][0])
            raise UserError(f"{path}: duplicate atom ids in the frame at step {steps[k]}")
        same = np.array_equal(idcol, np.broadcast_to(idcol[:1], idcol.shape))
    else:
        same = False
    if same:
        ids = idcol[0].astype(np.int64)
    else:
        # Changing atom set: union of ids, NaN where an atom is absent.
        all_ids = np.unique(data[:, iid])
        arr_out = np.full((len(frames), len(all_ids), ncol), np.nan)
        offsets = np.concatenate([[0], np.cumsum(counts)])
        for k in range(len(frames)):  # per frame, not per line
            block = data[offsets[k]:offsets[k + 1]]
            where = np.searchsorted(all_ids, block[:, iid])
            if len(np.unique(where)) != len(where):
                raise UserError(f"{path}: duplicate atom ids in the frame at step {steps[k]}")
            arr_out[k, where] = block
        arr, ids = arr_out, all_ids.astype(np.int64)
        warnings.warn(f"{path}: the atom set changes between frames ({counts.min()}..{counts.max()} atoms); "
                      "atoms absent from a frame are NaN there")

    position_columns = ("x", "y", "z")
    for names in _POSITION_SETS:
        if all(n in columns for n in names):
            position_columns = names
            break
    if position_columns[0] in ("xs", "xsu"):
        # scaled coordinates of an orthogonal box: x = lo + s (hi - lo)
        lo, hi = box[:, :, 0], box[:, :, 1]
        xyz = lo[:, None, :] + arr[:, :, [columns.index(c) for c in position_columns]] * (hi - lo)[:, None, :]
        arr = np.concatenate([arr, xyz], axis=2)
        columns = columns + ["x", "y", "z"]
        position_columns = ("x", "y", "z")
    return Trajectory(steps, ids, columns, arr, dt=dt, box=box, source=path, position_columns=position_columns)
