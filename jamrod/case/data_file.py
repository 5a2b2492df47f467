"""LIGGGHTS data files (``read_data``) for ``atom_style sphere``, and the bag scene's atoms.

A data file is a header (first line a comment, then ``N atoms``, ``T atom types`` and the box
``xlo xhi`` / ``ylo yhi`` / ``zlo zhi``) and an ``Atoms`` section, one line per atom. For
atom_style sphere the columns are ``atom-ID atom-type diameter density x y z`` (LIGGGHTS 3.8
read_data and atom_style documentation; AtomVecSphere::data_atom), and LIGGGHTS gives an atom
of diameter d > 0 the mass density x pi d^3 / 6. So a node meant to carry a lumped mass m is
written with density m / (pi d^3 / 6).

Numbers are written with 17 significant digits (a double read back is the same double).
"""
from __future__ import annotations

import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from jamcommon import names


@dataclass
class Atoms:
    """Per-atom arrays: ids (n,), types (n,), diameters (n,) m, densities (n,) kg/m^3, positions (n, 3) m."""

    ids: np.ndarray
    types: np.ndarray
    diameters: np.ndarray
    densities: np.ndarray
    positions: np.ndarray

    def __len__(self) -> int:
        return len(self.ids)

    @property
    def masses(self) -> np.ndarray:
        """What LIGGGHTS makes of them: density x pi d^3 / 6 (kg)."""
        return self.densities * math.pi * self.diameters ** 3 / 6.0


def sphere_density(mass, diameter):
    """The density (kg/m^3) that gives a sphere of `diameter` (m) the `mass` (kg)."""
    return np.asarray(mass) / (math.pi * np.asarray(diameter) ** 3 / 6.0)


def make_atoms(atom_type: int, diameters, densities, positions, first_id: int = 1) -> Atoms:
    """One block of atoms of a type, IDs first_id, first_id + 1, ...; scalars broadcast."""
    x = np.asarray(positions, dtype=float).reshape(-1, 3)
    n = len(x)
    return Atoms(ids=first_id + np.arange(n), types=np.full(n, int(atom_type)),
                 diameters=np.broadcast_to(np.asarray(diameters, dtype=float), (n,)).copy(),
                 densities=np.broadcast_to(np.asarray(densities, dtype=float), (n,)).copy(), positions=x)


def concatenate(*blocks: Atoms) -> Atoms:
    """The blocks one after the other, IDs renumbered 1..N in that order."""
    out = Atoms(*(np.concatenate([getattr(b, f) for b in blocks]) for f in
                  ("ids", "types", "diameters", "densities", "positions")))
    out.ids = 1 + np.arange(len(out.ids))
    return out


def box_bounds(atoms: Atoms, margin: float | None = None) -> np.ndarray:
    """(3, 2) box lo/hi (m): the atoms' extent (centre +- radius) plus `margin` on each side
    (default: the largest diameter plus 10 % of the largest extent, room for the skin to bulge)."""
    if len(atoms) == 0:
        raise ValueError("box_bounds: no atoms")
    r = 0.5 * atoms.diameters[:, None]
    lo = np.min(atoms.positions - r, axis=0)
    hi = np.max(atoms.positions + r, axis=0)
    if margin is None:
        margin = float(atoms.diameters.max()) + 0.1 * float(np.max(hi - lo))
    return np.column_stack([lo - margin, hi + margin])


def data_text(atoms: Atoms, n_types: int = 4, margin: float | None = None, box: np.ndarray | None = None,
              description: str = "jamrod") -> str:
    """`atoms` as the text of a LIGGGHTS atom_style sphere data file; the box is ``box`` ((3, 2), m) or
    the atoms' extent plus ``margin`` (see box_bounds). ValueError naming the culprit atom."""
    bad = np.flatnonzero(~(atoms.diameters > 0) | ~(atoms.densities > 0))
    if len(bad):
        k = bad[0]
        raise ValueError(f"write_data: atom {atoms.ids[k]} has diameter {atoms.diameters[k]!r} m and density "
                         f"{atoms.densities[k]!r} kg/m^3 (both must be > 0)")
    bad = np.flatnonzero((atoms.types < 1) | (atoms.types > n_types))
    if len(bad):
        raise ValueError(f"write_data: atom {atoms.ids[bad[0]]} has type {atoms.types[bad[0]]}, "
                         f"not in 1..{n_types}")
    box = box_bounds(atoms, margin) if box is None else np.asarray(box, dtype=float)
    inside = np.all((atoms.positions >= box[:, 0]) & (atoms.positions <= box[:, 1]), axis=1)
    if not np.all(inside):
        k = int(np.flatnonzero(~inside)[0])
        raise ValueError(f"write_data: atom {atoms.ids[k]} at {atoms.positions[k].tolist()} m is outside "
                         f"the box {box.tolist()}")
    header = (f"LIGGGHTS data file: {description}\n\n{len(atoms)} atoms\n{n_types} atom types\n\n"
              f"{box[0, 0]:.17g} {box[0, 1]:.17g} xlo xhi\n{box[1, 0]:.17g} {box[1, 1]:.17g} ylo yhi\n"
              f"{box[2, 0]:.17g} {box[2, 1]:.17g} zlo zhi\n\nAtoms\n\n")
    out = io.StringIO()
    out.write(header)
    table = np.column_stack([atoms.ids, atoms.types, atoms.diameters, atoms.densities, atoms.positions])
    np.savetxt(out, table, fmt=["%d", "%d"] + ["%.17g"] * 5)
    return out.getvalue()


def write_data(path: Path | str, atoms: Atoms, n_types: int = 4, margin: float | None = None,
               box: np.ndarray | None = None, description: str = "jamrod") -> Path:
    """Write `atoms` as a LIGGGHTS atom_style sphere data file (data_text) to ``path``."""
    path = Path(path)
    path.write_text(data_text(atoms, n_types, margin, box, description))
    return path


def bag_scene_atoms(core_positions, core_radius: float, core_density: float, bead_positions, bead_radii,
                    bead_density: float, mesh=None, skin_density: float = 0.0, skin_thickness: float = 0.0) -> Atoms:
    """The bag scene's atoms in ID order: core nodes 1..n_core, beads, then the skin's nodes.

    core_positions (n_core, 3) m, evenly spaced: type CORE_TYPE, diameter 2 core_radius, the
    lumped mass core_density pi core_radius^2 dx of every node (dx = node spacing; the seed
    decks' m_i = rho A dx). bead_positions (n, 3), bead_radii (n,) m: type BEAD_TYPE, density
    bead_density (kg/m^3). mesh (bag_mesh.BagMesh): type MEMBRANE_TYPE, diameter 2 node_radius,
    mass skin_density (kg/m^3) x skin_thickness (m) x the node's lumped area. The skin's node
    i has ID n_core + n_beads + 1 + i, the tag to give bag_mesh.write_mesh as first_tag. Without a mesh:
    the core nodes and the beads only.
    """
    core = np.asarray(core_positions, dtype=float).reshape(-1, 3)
    if len(core) < 2:
        raise ValueError(f"bag_scene_atoms: {len(core)} core nodes (at least 2)")
    steps = np.linalg.norm(np.diff(core, axis=0), axis=1)
    dx = float(steps.mean())
    if not np.allclose(steps, dx, rtol=1e-9, atol=0.0):
        raise ValueError(f"bag_scene_atoms: core node spacings {steps.min():.6g}..{steps.max():.6g} m "
                         "are not even (the lumped mass rho A dx assumes one dx)")
    d_core = 2.0 * core_radius
    blocks = [make_atoms(names.CORE_TYPE, d_core,
                         sphere_density(core_density * math.pi * core_radius ** 2 * dx, d_core), core)]
    beads = np.asarray(bead_positions, dtype=float).reshape(-1, 3)
    if len(beads):
        blocks.append(make_atoms(names.BEAD_TYPE, 2.0 * np.asarray(bead_radii, dtype=float), bead_density, beads))
    if mesh is None:  # a sleeve without a bag (bead layout "random")
        return concatenate(*blocks)
    d_node = 2.0 * mesh.node_radius
    blocks.append(make_atoms(names.MEMBRANE_TYPE, d_node,
                             sphere_density(skin_density * skin_thickness * mesh.lumped_areas(), d_node),
                             mesh.nodes))
    return concatenate(*blocks)
