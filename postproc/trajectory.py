"""Trajectory: every column of a LIGGGHTS/LAMMPS custom dump, as arrays over frames.

Shapes (PyElastica style): ``n_frames`` frames, ``n_atoms`` atoms sorted by id.

- ``steps``      (n_frames,)            int, timestep numbers
- ``times``      (n_frames,) or None    s, ``steps * dt`` when dt is known
- ``ids``        (n_atoms,)             int, ascending
- ``types``      (n_atoms,) or None     int (None when the dump has no ``type`` column)
- ``positions``  (n_frames, n_atoms, 3) m, unwrapped if the dump had ``xu yu zu``
- ``traj[name]`` (n_frames, n_atoms)    any dump column by its header name (``radius``, ``f_vac``...)
- ``box``        (n_frames, 3, 2)       lo/hi box bounds, or None

Atoms absent from a frame (a dump whose atom count changes, e.g. beads lost
from the box) are NaN in that frame. The rod methods (`tip`, `curvature`,
`bond_energy`) treat the atoms of the trajectory, in id order, as the nodes of
one chain: call them on ``traj.select(type=core_type)``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import geometry
from jamcommon.errors import UserError


@dataclass
class BondEnergy:
    """Elastic energy of a chain per frame, J, each of shape (n_frames,)."""

    stretch: np.ndarray
    bend: np.ndarray

    @property
    def total(self) -> np.ndarray:
        return self.stretch + self.bend

    def __getitem__(self, key: str) -> np.ndarray:
        # dict-style access: energy["stretch"], energy["total"]
        if key not in ("stretch", "bend", "total"):
            raise KeyError(key)
        return getattr(self, key)

    def as_dict(self) -> dict:
        return {"stretch": self.stretch, "bend": self.bend, "total": self.total}


class Trajectory:
    """Frames of a dump; see the module docstring for attributes and shapes."""

    def __init__(self, steps, ids, columns, data, *, dt=None, box=None, source=None,
                 position_columns=("x", "y", "z")):
        self.steps = np.asarray(steps, dtype=np.int64)
        self.ids = np.asarray(ids, dtype=np.int64)
        self.columns = list(columns)
        self._data = np.asarray(data, dtype=float)  # (n_frames, n_atoms, n_columns)
        self._index = {name: j for j, name in enumerate(self.columns)}
        self.dt = None if dt is None else float(dt)
        self.box = None if box is None else np.asarray(box, dtype=float)
        self.source = source
        self.position_columns = tuple(position_columns)
        if self._data.shape != (len(self.steps), len(self.ids), len(self.columns)):
            raise ValueError(f"data shape {self._data.shape} does not match "
                             f"(n_frames, n_atoms, n_columns) = ({len(self.steps)}, {len(self.ids)}, {len(self.columns)})")

    # ------------------------------------------------------------------ basic access
    @property
    def n_frames(self) -> int:
        return len(self.steps)

    @property
    def n_atoms(self) -> int:
        return len(self.ids)

    def __len__(self) -> int:
        return self.n_frames

    def __repr__(self) -> str:
        return (f"Trajectory({self.n_frames} frames, {self.n_atoms} atoms, columns={self.columns}"
                + (f", source={str(self.source)!r}" if self.source else "") + ")")

    def _where(self) -> str:
        return f"{self.source}: " if self.source else ""

    def _require(self, name: str) -> int:
        if name not in self._index:
            raise UserError(f"{self._where()}dump has no column '{name}' (columns: {' '.join(self.columns)})")
        return self._index[name]

    def __contains__(self, name: str) -> bool:
        return name in self._index

    def __getitem__(self, name: str) -> np.ndarray:
        """Column ``name`` for every frame and atom, shape (n_frames, n_atoms)."""
        return self._data[..., self._require(name)]

    @property
    def times(self):
        """steps * dt in s, (n_frames,), or None when dt is unknown."""
        return None if self.dt is None else self.steps * self.dt

    @property
    def types(self):
        if "type" not in self._index:
            return None
        t = self._data[..., self._index["type"]]
        # a type is constant in time; take the first frame where the atom exists
        first = np.argmax(~np.isnan(t), axis=0)
        return np.nan_to_num(t[first, np.arange(self.n_atoms)], nan=0).astype(np.int64)

    @property
    def positions(self) -> np.ndarray:
        """(n_frames, n_atoms, 3) m."""
        idx = [self._require(c) for c in self.position_columns]
        return self._data[..., idx]

    def frame(self, k: int):
        """One frame as a pandas DataFrame (one row per atom, every column)."""
        import pandas as pd

        return pd.DataFrame(self._data[k], columns=self.columns)

    # ------------------------------------------------------------------ selection
    def select(self, type=None, ids=None) -> "Trajectory":
        """Atoms of the given type(s) and/or ids, in id order, as a new Trajectory."""
        mask = np.ones(self.n_atoms, dtype=bool)
        if type is not None:
            self._require("type")
            mask &= np.isin(self.types, np.atleast_1d(type))
        if ids is not None:
            wanted = np.atleast_1d(np.asarray(ids, dtype=np.int64))
            missing = np.setdiff1d(wanted, self.ids)
            if missing.size:
                raise UserError(f"{self._where()}no atoms with ids {missing[:10].tolist()}")
            mask &= np.isin(self.ids, wanted)
        return Trajectory(self.steps, self.ids[mask], self.columns, self._data[:, mask], dt=self.dt,
                          box=self.box, source=self.source, position_columns=self.position_columns)

    # ------------------------------------------------------------------ rod quantities
    def _chain(self, minimum: int) -> np.ndarray:
        if self.n_atoms < minimum:
            raise UserError(f"{self._where()}a chain needs at least {minimum} nodes, selection has {self.n_atoms}")
        return self.positions

    def rest_lengths(self) -> np.ndarray:
        """Edge lengths of the first frame, (n_atoms - 1,) m: the deck starts from rest."""
        return geometry.edge_lengths(self._chain(2)[0])

    def tip(self) -> np.ndarray:
        """Position of the last node (largest id), (n_frames, 3) m."""
        return self._chain(1)[:, -1, :]

    def curvature(self, rest_lengths=None) -> np.ndarray:
        """Discrete curvature 2 tan(phi_i/2) / Voronoi length at interior nodes, (n_frames, n_atoms-2) 1/m.

        Voronoi lengths from ``rest_lengths`` (default: the first frame's edge
        lengths, the reference configuration, as in DisMech); see
        `postproc.geometry.curvature`.
        """
        x = self._chain(3)
        if rest_lengths is None:
            rest_lengths = self.rest_lengths()
        return geometry.curvature(x, np.asarray(rest_lengths, dtype=float))

    def arc_positions(self, rest_lengths=None) -> np.ndarray:
        """Arc position s of every node along the rest chain, (n_atoms,) m, s=0 at the first node."""
        if rest_lengths is None:
            rest_lengths = self.rest_lengths()
        return np.concatenate([[0.0], np.cumsum(rest_lengths)])

    def bond_energy(self, kbond, bend=0.0, rest_lengths=None) -> BondEnergy:
        """Elastic energy of the chain per frame, J: ``stretch``, ``bend``, ``total``, each (n_frames,).

        kbond (N/m) and bend = EI (N m^2; 0 for a pure chain) as in
        ``fix chain/kelvinvoigt``; formulas from `postproc.geometry`.
        """
        x = self._chain(2)
        if rest_lengths is None:
            rest_lengths = self.rest_lengths()
        rest_lengths = np.asarray(rest_lengths, dtype=float)
        stretch = geometry.stretch_energy(x, kbond, rest_lengths)
        if self.n_atoms >= 3 and np.any(np.asarray(bend) != 0):
            bending = geometry.bend_energy(x, bend, rest_lengths)
        else:
            bending = np.zeros(self.n_frames)
        return BondEnergy(stretch=np.asarray(stretch, dtype=float), bend=np.asarray(bending, dtype=float))
