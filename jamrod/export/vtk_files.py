"""ParaView's files: one binary VTK XML unstructured grid (.vtu) per frame through meshio, and the
.pvd collection that makes them one time series (written here: meshio writes no .pvd).

A dataset is a dict ``{"points": (n, 3), "cells": (kind, (m, k) int), "point_data": {name: array},
"cell_data": {name: array}}``, kind one of meshio's ``vertex``, ``line``, ``triangle``. Arrays of
shape (n, 3, 3) (tensors) are written as 9 components, which ParaView reads as a tensor.
"""
from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np


def _flat(value: np.ndarray) -> np.ndarray:
    value = np.asarray(value)
    return value.reshape(len(value), 9) if value.ndim == 3 else value


def write_vtu(path: Path, dataset: dict) -> Path:
    """One dataset as a .vtu file: zlib-compressed binary; an empty one as ASCII (meshio's binary
    writer and reader do not take zero points, a VTK reader does)."""
    import meshio

    kind, cells = dataset["cells"]
    mesh = meshio.Mesh(np.asarray(dataset["points"], dtype=float).reshape(-1, 3),
                       [(kind, np.asarray(cells, dtype=np.int64))],
                       point_data={k: _flat(v) for k, v in dataset.get("point_data", {}).items()},
                       cell_data={k: [_flat(v)] for k, v in dataset.get("cell_data", {}).items()})
    meshio.write(path, mesh, file_format="vtu", binary=len(mesh.points) > 0 and len(cells) > 0)
    return Path(path)


def write_pvd(path: Path, entries: list[tuple[float, str]]) -> Path:
    """A ParaView collection of (time in s, file name relative to the .pvd) entries."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "<Collection>"]
    lines += [f'<DataSet timestep="{t:.17g}" group="" part="0" file={quoteattr(name)}/>' for t, name in entries]
    lines += ["</Collection>", "</VTKFile>", ""]
    Path(path).write_text("\n".join(lines))
    return Path(path)


def read_pvd(path: Path) -> list[tuple[float, Path]]:
    """(time, file) of every entry of a .pvd collection, the files resolved beside it."""
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    return [(float(ds.get("timestep")), Path(path).parent / ds.get("file")) for ds in root.iter("DataSet")]
