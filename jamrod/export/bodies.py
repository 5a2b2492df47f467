"""One dump frame of a run as ParaView datasets: beads, skin, core and force chains (jamrod.export.vtk_files).

- beads: points with radius (m), velocity (m/s), contact_count and vacuum_level (-), id;
- skin: the bag's triangles (bag.mesh) with per-facet Green strain, Cauchy stress (Pa), principal
  values, von Mises stress, area ratio and elastic energy (postproc.skin_stress, fix membrane/bag's
  law), from the node positions against the reference frame;
- core: the core's nodes joined by line segments, with curvature (1/m) and bending moment EI kappa
  (N m) at the interior nodes (postproc.geometry's definition; NaN at the two end nodes, where the
  discrete curvature is not defined), curvature_vector (kappa b / Voronoi length), velocity, s (m);
- force_chains: one line per pair contact of dump.contacts (bead-bead, bead-skin, bead-cap), from
  centre to centre, with force = f . n (N, compressive positive, n from atom 2 to atom 1), the
  force vector on atom 1, overlap (m) and kind (0 bead-bead, 1 bead-skin, 2 bead-cap, 3 other).

contact_count: the bead's pair contacts from dump.contacts when the run wrote it (bag decks), else
the pairs of spheres that overlap in the dump (its printed digits); plus, on a smooth core
(core_surface = "smooth": beads meet the core's capsule, fix core/contact), the beads whose centre
is nearer the core's polyline than r_c + r.
"""
from __future__ import annotations

import numpy as np

from jamcommon import names
from postproc import geometry
from postproc.bag_analysis import polyline_coords
from postproc.packing_stats import pair_gaps
from postproc.params import vacuum_summary
from postproc.skin_stress import facet_fields

KINDS = {"bead-bead": 0, "bead-skin": 1, "bead-cap": 2, "other": 3}
ROLE_CODES = {"skin": 0, "base": 1, "cap": 2, "disc": 3}


class Frame:
    """Atoms of one dump frame: ids (sorted), types, positions, velocities, radii, extra columns."""

    def __init__(self, traj, k: int, p: dict):
        self.step = int(traj.steps[k])
        self.ids, self.types = traj.ids, traj.types.astype(int)
        self.x = traj.positions[k]
        self.v = np.stack([traj[c][k] if c in traj else np.zeros(traj.n_atoms) for c in ("vx", "vy", "vz")], axis=1)
        self.r = traj["radius"][k] if "radius" in traj else np.zeros(traj.n_atoms)
        self.vac = traj[names.fix_output(names.CONTACT_FIX)][k] if names.fix_output(names.CONTACT_FIX) in traj else None
        self.core_i = np.flatnonzero(self.types == int(p.get("core_type", names.CORE_TYPE)))
        self.bead_i = np.flatnonzero(self.types == int(p.get("bead_type", names.BEAD_TYPE)))

    def index_of(self, ids) -> np.ndarray:
        """Rows of the given atom ids (every id must be in the frame)."""
        ids = np.asarray(ids, dtype=np.int64)
        rows = np.searchsorted(self.ids, ids)
        if np.any(rows >= len(self.ids)) or not np.array_equal(self.ids[np.minimum(rows, len(self.ids) - 1)], ids):
            raise KeyError(f"atom ids absent from the frame at step {self.step}")
        return rows


def unique_contacts(data: np.ndarray) -> np.ndarray:
    """dump.contacts rows with each pair once (a pair across two ranks is listed by both)."""
    col = {c: k for k, c in enumerate(names.CONTACT_COLUMNS)}
    id1, id2 = data[:, col["id1"]].astype(np.int64), data[:, col["id2"]].astype(np.int64)
    key = np.stack([np.minimum(id1, id2), np.maximum(id1, id2)], axis=1)
    _, first = np.unique(key, axis=0, return_index=True)
    return data[np.sort(first)]


def vacuum_levels(fr: Frame, x_first: np.ndarray, p: dict, time: float) -> np.ndarray:
    """Each bead's vacuum level: fix vacuum/contact's per-atom output when dumped, else the level of its
    chamber (distal: x >= boundary_x; by the first frame's x for vacuum_tag static) on the ramp."""
    if fr.vac is not None:
        return fr.vac[fr.bead_i]
    vac = vacuum_summary(p) or {}
    if (vac.get("model") or "none") == "none":
        return np.zeros(len(fr.bead_i))
    ramp = float(vac.get("ramp_time") or 0.0)
    scale = min(1.0, time / ramp) if ramp > 0 else 1.0
    if vac.get("profile") != "half":
        return np.full(len(fr.bead_i), float(vac.get("level") or 0.0) * scale)
    xs = (x_first if p.get("vacuum_tag", "static") == "static" else fr.x)[fr.bead_i, 0]
    distal = xs >= float(vac["boundary_x"])
    return np.where(distal, float(vac["level_distal"]), float(vac["level_proximal"])) * scale


def contact_counts(fr: Frame, p: dict, contacts: np.ndarray | None) -> np.ndarray:
    """Contacts of each bead (see the module docstring), (n_beads,) int."""
    n_atoms = len(fr.ids)
    count = np.zeros(n_atoms, dtype=np.int64)
    smooth = p.get("core_surface") == "smooth"
    if contacts is not None:
        col = {c: k for k, c in enumerate(names.CONTACT_COLUMNS)}
        for c in ("id1", "id2"):
            ids = contacts[:, col[c]].astype(np.int64)
            rows = np.searchsorted(fr.ids, ids)
            ok = rows < n_atoms
            ok[ok] = fr.ids[rows[ok]] == ids[ok]
            np.add.at(count, rows[ok], 1)
    else:
        spheres = np.setdiff1d(np.arange(n_atoms), fr.core_i) if smooth else np.arange(n_atoms)
        spheres = spheres[fr.r[spheres] > 0]
        pairs, _ = pair_gaps(fr.x[spheres], fr.r[spheres], 0.0)
        np.add.at(count, spheres[pairs.ravel()], 1)
    out = count[fr.bead_i]
    if smooth and len(fr.core_i) >= 2 and len(fr.bead_i):
        _, _, _, d = polyline_coords(fr.x[fr.bead_i], fr.x[fr.core_i])
        out = out + (d < float(p["core_radius"]) + fr.r[fr.bead_i])
    return out


def beads_dataset(fr: Frame, x_first: np.ndarray, p: dict, time: float, contacts) -> dict:
    b = fr.bead_i
    return {"points": fr.x[b], "cells": ("vertex", np.arange(len(b))[:, None]),
            "point_data": {"radius": fr.r[b], "velocity": fr.v[b], "contact_count": contact_counts(fr, p, contacts),
                           "vacuum_level": vacuum_levels(fr, x_first, p, time), "id": fr.ids[b]}}


def core_dataset(fr: Frame, p: dict) -> dict:
    c = fr.core_i
    x = fr.x[c]
    n = len(c)
    rest = np.full(max(n - 1, 0), float(p["rest_length"])) if p.get("rest_length") else geometry.edge_lengths(x)
    kappa = np.full(n, np.nan)
    kvec = np.full((n, 3), np.nan)
    ei = np.asarray(p.get("bend_EI") or 0.0, dtype=float)
    if n >= 3:
        lv = geometry.voronoi_lengths(rest)
        kvec[1:-1] = geometry.curvature_binormal(x) / lv[:, None]
        kappa[1:-1] = geometry.curvature(x, rest)
    moment = np.full(n, np.nan)
    moment[1:-1] = ei * kappa[1:-1]  # EI: one value, or one per interior node
    return {"points": x, "cells": ("line", np.stack([np.arange(n - 1), np.arange(1, n)], axis=1)),
            "point_data": {"curvature": kappa, "bending_moment": moment, "curvature_vector": kvec,
                           "velocity": fr.v[c], "s": np.concatenate([[0.0], np.cumsum(rest)]), "id": fr.ids[c]}}


class Skin:
    """The bag's triangles (bag.mesh) on the frame's rows, and their reference positions."""

    def __init__(self, tags, roles, tri_tags, kinds, first: Frame, p: dict):
        self.tags = np.asarray(tags, dtype=np.int64)
        self.rows0 = first.index_of(self.tags)
        self.x0 = first.x[self.rows0]
        where = {int(t): k for k, t in enumerate(self.tags)}
        self.triangles = np.vectorize(where.__getitem__)(np.asarray(tri_tags, dtype=np.int64)).reshape(-1, 3)
        base_roles = np.array([str(r).split()[0] for r in roles])
        self.role_code = np.array([ROLE_CODES[r] for r in base_roles])
        self.elastic = np.any(base_roles[self.triangles] == "skin", axis=1)  # as fix membrane/bag's tr.elastic
        self.kind_code = (np.asarray(kinds) == "septum").astype(np.int64)
        self.law = (float(p["skin_youngs_modulus"]), float(p["skin_poisson_ratio"]), float(p["skin_thickness"]))

    def dataset(self, fr: Frame) -> dict:
        rows = fr.index_of(self.tags)
        x = fr.x[rows]
        f = facet_fields(self.x0, x, self.triangles, *self.law)
        cell = {"green_strain": f["green_strain"], "strain_max_principal": f["strain_principal"][:, 0],
                "strain_min_principal": f["strain_principal"][:, 1], "cauchy_stress": f["cauchy_stress"],
                "stress_max_principal": f["stress_principal"][:, 0], "stress_min_principal": f["stress_principal"][:, 1],
                "von_mises_stress": f["von_mises_stress"], "area_ratio": f["area_ratio"],
                "elastic_energy": np.where(self.elastic, f["elastic_energy"], 0.0),
                "elastic": self.elastic.astype(np.int64), "septum": self.kind_code}
        return {"points": x, "cells": ("triangle", self.triangles), "cell_data": cell,
                "point_data": {"velocity": fr.v[rows], "id": self.tags, "role": self.role_code}}


def chains_dataset(fr: Frame, contacts: np.ndarray, p: dict) -> dict:
    col = {c: k for k, c in enumerate(names.CONTACT_COLUMNS)}
    x1 = contacts[:, [col["x1"], col["y1"], col["z1"]]]
    x2 = contacts[:, [col["x2"], col["y2"], col["z2"]]]
    f = contacts[:, [col["fx"], col["fy"], col["fz"]]]
    d = x1 - x2
    n = d / np.maximum(np.linalg.norm(d, axis=1), 1e-300)[:, None]
    t1 = _types_of(fr, contacts[:, col["id1"]])
    t2 = _types_of(fr, contacts[:, col["id2"]])
    kind = np.full(len(contacts), KINDS["other"])
    bead, skin, cap = (int(p.get(k, dflt)) for k, dflt in (("bead_type", names.BEAD_TYPE),
                                                            ("membrane_type", names.MEMBRANE_TYPE),
                                                            ("cap_type", names.CAP_TYPE)))
    for other, code in ((bead, KINDS["bead-bead"]), (skin, KINDS["bead-skin"]), (cap, KINDS["bead-cap"])):
        kind[((t1 == bead) & (t2 == other)) | ((t2 == bead) & (t1 == other))] = code
    m = len(contacts)
    return {"points": np.concatenate([x1, x2]) if m else np.zeros((0, 3)),
            "cells": ("line", np.stack([np.arange(m), np.arange(m, 2 * m)], axis=1)),
            "cell_data": {"force": np.einsum("ij,ij->i", f, n), "force_vector": f,
                          "overlap": contacts[:, col["delta"]], "kind": kind,
                          "id1": contacts[:, col["id1"]].astype(np.int64), "id2": contacts[:, col["id2"]].astype(np.int64)}}


def _types_of(fr: Frame, ids) -> np.ndarray:
    ids = np.asarray(ids, dtype=np.int64)
    rows = np.minimum(np.searchsorted(fr.ids, ids), len(fr.ids) - 1)
    return np.where(fr.ids[rows] == ids, fr.types[rows], -1)
