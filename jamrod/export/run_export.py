"""export_run: a run folder's dump frames as ParaView files (see the package docstring)."""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from jamcommon.errors import UserError

from ..api import files
from . import bodies
from .vtk_files import write_pvd, write_vtu

BODIES = ("beads", "skin", "core", "force_chains")


def selected_frames(n_frames: int, every: int) -> list[int]:
    """Frame indices 0, every, 2 every, ... and the last frame."""
    if not isinstance(every, int) or every < 1:
        raise UserError(f"--every {every!r}: expected a whole number >= 1 (every N-th dump frame)")
    picked = list(range(0, n_frames, every))
    if n_frames and picked[-1] != n_frames - 1:
        picked.append(n_frames - 1)
    return picked


def _skin(run_dir: Path, first, p: dict, notes: list):
    """The bag's skin (bag.mesh) or None, with a note saying why there is none."""
    mesh = files.optional_file(run_dir, files.BAG_MESH)
    if p.get("vacuum_model") != "bag":
        return None
    if mesh is None:
        notes.append(f"no {files.BAG_MESH} in {run_dir}: no skin file")
        return None
    from ..case.bag_mesh import MeshError, read_mesh

    try:
        tags, roles, tri, kinds = read_mesh(mesh)
    except MeshError as exc:
        raise UserError(str(exc)) from None
    if first.step != 0:
        notes.append(f"the dump's first frame is step {first.step}, not 0: the skin's strain is measured from it")
    try:
        return bodies.Skin(tags, roles, tri, kinds, first, p)
    except KeyError:
        raise UserError(f"{mesh}: names atom ids the dump's frames lack (not this run's mesh?)") from None


def _contacts(run_dir: Path, notes: list) -> dict | None:
    from postproc.dump import read_frames

    path = files.optional_file(run_dir, files.CONTACTS)
    if path is None:
        notes.append(f"no {files.CONTACTS}: no force chains (only bag decks write it, templates/blocks/output.j2); "
                     "contact counts from overlaps in the dump")
        return None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        frames = read_frames(path)
    notes += [str(w.message) for w in caught]
    return {step: bodies.unique_contacts(values) for step, (_, values) in frames.items()}


def export_run(run_dir, every: int = 1, out_dir=None, quiet: bool = True) -> dict:
    """Write the ParaView files of a run folder; returns {"out_dir", "steps", "pvd": {body: path},
    "files": [paths], "notes": [...]}. UserError for a folder without a dump or params.json."""
    from postproc.dump import read_dump

    run_dir = files.folder(run_dir)
    p = files.case_params(run_dir)
    notes: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        traj = read_dump(files.dump(run_dir), dt=p.get("dt"))
    notes += [str(w.message) for w in caught]
    if "type" not in traj:
        raise UserError(f"{files.dump(run_dir)}: no column 'type': cannot tell beads from the core")
    picked = selected_frames(traj.n_frames, every)
    out = Path(out_dir) if out_dir else run_dir / "paraview"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"{out}: cannot create the export folder ({exc.strerror})") from None
    first = bodies.Frame(traj, 0, p)
    skin = _skin(run_dir, first, p, notes)
    if not len(first.bead_i):
        notes.append("no beads in the dump: no beads file")
    contacts = _contacts(run_dir, notes) if len(first.bead_i) else None
    width = len(str(int(traj.steps.max())))
    series: dict[str, list] = {body: [] for body in BODIES}
    written = []
    dt = float(p.get("dt") or 0.0)
    for k in picked:
        fr = bodies.Frame(traj, k, p)
        time = fr.step * dt if dt else float(fr.step)
        frame_contacts = contacts.get(fr.step) if contacts is not None else None
        if contacts is not None and frame_contacts is None:
            notes.append(f"{files.CONTACTS} has no frame at step {fr.step}: no force chains there")
        sets = {"core": bodies.core_dataset(fr, p)}
        if len(first.bead_i):
            sets["beads"] = bodies.beads_dataset(fr, first.x, p, time, frame_contacts)
        if skin is not None:
            sets["skin"] = skin.dataset(fr)
        if frame_contacts is not None:
            sets["force_chains"] = bodies.chains_dataset(fr, frame_contacts, p)
        for body, data in sets.items():
            name = f"{body}_{fr.step:0{width}d}.vtu"
            written.append(_write(out / name, data))
            series[body].append((time, name))
    pvd = {body: write_pvd(out / f"{body}.pvd", entries) for body, entries in series.items() if entries}
    return {"out_dir": out, "steps": [int(traj.steps[k]) for k in picked], "pvd": pvd,
            "files": written + list(pvd.values()), "notes": notes}


def _write(path: Path, data: dict) -> Path:
    try:
        return write_vtu(path, data)
    except OSError as exc:
        raise UserError(f"{path}: cannot write ({exc.strerror})") from None


def frame_values(path: Path) -> dict:
    """A written .vtu read back through meshio: {"points", "cells", "point_data", "cell_data"} (arrays)."""
    import meshio

    mesh = meshio.read(path)
    return {"points": mesh.points, "cells": {b.type: b.data for b in mesh.cells},
            "point_data": {k: np.asarray(v) for k, v in mesh.point_data.items()},
            "cell_data": {k: np.asarray(v[0]) for k, v in mesh.cell_data.items()}}
