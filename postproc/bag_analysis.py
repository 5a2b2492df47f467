"""Figures of a sealed-bag run (vacuum_model = "bag", docs/bag.md): packing, contacts, cap statics, mean stress.

``analyze_bag(run_dir)`` reads the run folder's params.json, the last frame of ``dump.atoms`` (17 digits, written
so by the bag deck), the same step's frame of ``dump.contacts`` (the pair's contacts, compute pair/gran/local) and
that step's thermo row of ``log.liggghts`` (fix membrane/bag's f_bag[1..7], fix core/contact's f_cc[4]), and
returns the summary's bag figures (definitions in docs/bag.md, "What a bag run reports"). Imports nothing from
jamrod: a run folder is all it needs.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from jamcommon import names
from jamcommon.run_folder import RunFolder

from . import hertz
from .dump import read_frame
from jamcommon.errors import UserError
from .packing_stats import pair_gaps

# A bead with fewer contacts than this (of any kind) cannot be in force balance under normal forces that do
# not all pass through one line: a rattler.
RATTLER_CONTACTS = 2


# ---------------------------------------------------------------------------- inputs
def case_params(params: dict) -> dict:
    """params.json as one flat mapping of the resolved case (postproc.params.flat)."""
    from .params import flat

    return flat(params)


def read_local_dump(path, step: int | None = None) -> tuple[int, list[str], np.ndarray]:
    """(step, columns, entries (n, ncol)) of one frame of a ``dump local`` file (postproc.dump.read_frame)."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"{path}: no such file (a bag deck writes it: templates/blocks/output.j2)")
    return read_frame(path, step)


def thermo_row(log_path, step: int) -> dict:
    """The thermo row of ``step`` as {keyword: value}; UserError naming the log when it has none."""
    from .log import column, thermo

    table = thermo(log_path)
    if len(table) == 0 or "Step" not in table.columns:
        raise UserError(f"{log_path}: no thermo table")
    rows = np.flatnonzero(table["Step"].to_numpy() == step)
    if not len(rows):
        raise UserError(f"{log_path}: no thermo row at step {step} (the dump's last frame)")
    keys = [names.fix_output(names.BAG_FIX, k) for k in range(1, 8)] + [names.fix_output(names.CORE_CONTACT_FIX, 4)]
    out = {}
    for key in keys:
        c = column(table, key)
        if c is not None:
            out[key] = float(c.iloc[rows[-1]])
    return out


# ---------------------------------------------------------------------------- geometry
def polyline_coords(points, nodes) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Nearest point of the polyline through ``nodes`` to each point: (segment k, fraction s in [0, 1],
    arc length at that point, distance), the minimum over segments of the clamped projection."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    nodes = np.asarray(nodes, dtype=float)
    a, b = nodes[:-1], nodes[1:]
    ab = b - a
    ab2 = np.einsum("sk,sk->s", ab, ab)
    k, s, d = np.zeros(len(points), dtype=np.intp), np.zeros(len(points)), np.zeros(len(points))
    step = max(1, int(2e6 // max(1, len(a))))  # points per chunk: (chunk, segments, 3) arrays of ~50 MB
    for lo in range(0, len(points), step):
        pts = points[lo:lo + step]
        t = np.clip(np.einsum("msk,sk->ms", pts[:, None, :] - a[None], ab) / ab2, 0.0, 1.0)
        dist = np.linalg.norm(pts[:, None, :] - (a[None] + t[..., None] * ab[None]), axis=-1)
        kk = np.argmin(dist, axis=1)
        rows = np.arange(len(pts))
        k[lo:lo + step], s[lo:lo + step], d[lo:lo + step] = kk, t[rows, kk], dist[rows, kk]
    arc0 = np.concatenate([[0.0], np.cumsum(np.sqrt(ab2))])
    return k, s, arc0[k] + s * np.sqrt(ab2)[k], d


def sphere_volume_between(c, r, a: float, b: float) -> np.ndarray:
    """Volume of each sphere (centre coordinate c, radius r) between the planes a <= x <= b (exact slicing):
    integral of pi (r^2 - (x - c)^2) dx over the overlap of [c - r, c + r] and [a, b]."""
    lo = np.clip(a - c, -r, r)
    hi = np.clip(b - c, -r, r)
    prim = lambda u: math.pi * (r ** 2 * u - u ** 3 / 3.0)
    return np.maximum(prim(hi) - prim(lo), 0.0)


def skin_profile(nodes0, nodes, core, skin_radius: float):
    """Rings of the bag's cylinder (the nodes at radius skin_radius at the reference frame ``nodes0``, grouped by
    their reference x): (arc position (n_rings,), mean distance from the core polyline (n_rings,)), current."""
    rho0 = np.hypot(nodes0[:, 1], nodes0[:, 2])
    ring = np.abs(rho0 - skin_radius) < 1e-6 * skin_radius
    keys = np.round(nodes0[ring, 0], 9)
    _, _, arc, dist = polyline_coords(nodes[ring], core)
    uniq, inv = np.unique(keys, return_inverse=True)
    count = np.bincount(inv)
    return np.bincount(inv, arc) / count, np.bincount(inv, dist) / count


# ---------------------------------------------------------------------------- bead-core contacts (Hertz)
def core_contacts(x, v, r, m, core_x, core_v, core_mass, r_c, y_star, restitution) -> dict:
    """Bead-core contacts on the smooth core (docs/core_contact.md, a second implementation of fix
    core/contact's normal force): per contacting bead its index, overlap delta = r_c + r - d, unit normal n,
    lever arm r - delta/2 and normal force

        F_n = 4/3 Y* sqrt(R_e) delta^1.5 - g_n v_n,   R_e = sqrt(R' r),  R' = r r_c / (r + r_c),
        g_n = -2 sqrt(5/6) beta sqrt(2 Y* sqrt(R_e delta) m*),  beta = ln e / sqrt(ln^2 e + pi^2),
        m* = 1 / (1/m + (1 - s)^2 / m_a + s^2 / m_b),  v_n = (v - v_q) . n (spins have no normal part).
    """
    k, s, _, d = polyline_coords(x, core_x)
    delta = r_c + r - d
    on = np.flatnonzero(delta > 0.0)
    k, s, d, delta = k[on], s[on], d[on], delta[on]
    q = (1.0 - s)[:, None] * core_x[k] + s[:, None] * core_x[k + 1]
    n = (x[on] - q) / d[:, None]
    vq = (1.0 - s)[:, None] * core_v[k] + s[:, None] * core_v[k + 1]
    vn = np.einsum("ij,ij->i", v[on] - vq, n)
    ri = r[on]
    r_e = np.sqrt(ri * r_c / (ri + r_c) * ri)
    sq = np.sqrt(r_e * delta)
    elastic = 4.0 / 3.0 * y_star * sq * delta
    meff = 1.0 / (1.0 / m[on] + (1.0 - s) ** 2 / core_mass[k] + s ** 2 / core_mass[k + 1])
    beta = hertz.restitution_beta(restitution)
    gn = -2.0 * math.sqrt(5.0 / 6.0) * beta * np.sqrt(2.0 * y_star * sq * meff)
    return {"bead": on, "delta": delta, "normal": n, "arm": ri - 0.5 * delta, "force": elastic - gn * vn,
            "elastic": elastic}


# ---------------------------------------------------------------------------- the analysis
class _Frame:
    """The last dump frame of a bag run, split into bodies (indices into the frame's atoms)."""

    def __init__(self, traj, p: dict):
        self.step = int(traj.steps[-1])
        self.ids, self.types = traj.ids, traj.types.astype(int)
        self.x, self.r = traj.positions[-1], traj["radius"][-1]
        self.v = np.stack([traj["vx"][-1], traj["vy"][-1], traj["vz"][-1]], axis=1)
        self.x0 = traj.positions[0]
        self.core_t, self.bead_t = int(p.get("core_type", names.CORE_TYPE)), int(p.get("bead_type", names.BEAD_TYPE))
        self.skin_t = int(p.get("membrane_type", names.MEMBRANE_TYPE))
        self.cap_t = cap_t = int(p.get("cap_type", names.CAP_TYPE))
        self.core_i = np.flatnonzero(self.types == self.core_t)
        self.bead_i = np.flatnonzero(self.types == self.bead_t)
        self.skin_i = np.flatnonzero(self.types == self.skin_t)
        self.bag_i = np.flatnonzero((self.types == self.skin_t) | (self.types == cap_t))
        self.core, self.beads, self.rb = self.x[self.core_i], self.x[self.bead_i], self.r[self.bead_i]

    def id_range(self, first_last) -> np.ndarray:
        return np.flatnonzero((self.ids >= first_last[0]) & (self.ids <= first_last[1]))


def analyze_bag(run_dir) -> dict:
    """The bag figures of a run folder (see the module docstring); UserError naming a missing input."""
    from .dump import read_dump
    from .params import has_feature

    run = RunFolder(run_dir)
    p = case_params(run.params())
    if not has_feature(p, "bag"):
        raise UserError(f"{run.path(run.PARAMS)}: vacuum_model = {p.get('vacuum_model')!r}, not 'bag'")
    dump_path = run.dump
    if dump_path is None:
        raise UserError(f"{run.dir}: no {run.DUMP}")
    fr = _Frame(read_dump(dump_path), p)
    row = thermo_row(run.path(run.LOG), fr.step)
    out = {"n_beads": int(len(fr.bead_i)), "n_membrane_nodes": int(len(fr.bag_i)), "bag_step": fr.step}
    out.update(_packing_figures(fr, p))
    out.update(_cap_figures(fr, p, row))
    out.update(_stress_figures(fr, p, row, run.path(run.CONTACTS), out["pressure_Pa"]))
    return out


def _packing_figures(fr: _Frame, p: dict) -> dict:
    """Solid fraction of the middle third (exact slicing by its end planes) and the contact counts."""
    from scipy.spatial import cKDTree

    r_c, r_n = float(p["core_radius"]), float(p["skin_node_radius"])
    arc_len = float(np.sum(np.linalg.norm(np.diff(fr.core, axis=0), axis=1)))
    a, b = arc_len / 3.0, 2.0 * arc_len / 3.0
    _, _, s_skin, d_skin = polyline_coords(fr.x[fr.skin_i], fr.core)
    outer = float(np.mean(d_skin[(s_skin >= a) & (s_skin <= b)])) - r_n
    _, _, s_bead, d_bead = polyline_coords(fr.beads, fr.core)
    solid = np.sum(sphere_volume_between(s_bead, fr.rb, a, b)) / (math.pi * (outer ** 2 - r_c ** 2) * (b - a))

    # contacts by geometry (17-digit positions, tolerance 0): bead-bead, bead-bag node, bead-core
    n_beads = len(fr.bead_i)
    pairs, _ = pair_gaps(fr.beads, fr.rb, 0.0)
    nodes, rn = fr.x[fr.bag_i], fr.r[fr.bag_i]
    near = cKDTree(fr.beads).sparse_distance_matrix(cKDTree(nodes), float(fr.rb.max() + rn.max()),
                                                    output_type="ndarray")
    touching = near["v"] < fr.rb[near["i"]] + rn[near["j"]]
    bead_bag = np.bincount(near["i"][touching], minlength=n_beads)
    touch_core = d_bead < r_c + fr.rb
    total = np.bincount(pairs.ravel(), minlength=n_beads) + bead_bag + touch_core
    return {"solid_fraction": float(solid), "solid_fraction_outer_radius_m": outer,
            "coordination_number": float(2.0 * len(pairs) / n_beads),
            "coordination_number_all": float(np.mean(total)),
            "rattler_fraction": float(np.mean(total < RATTLER_CONTACTS)),
            "beads_on_core": int(np.sum(touch_core)), "beads_on_bag": int(np.sum(bead_bag > 0))}


def _cap_figures(fr: _Frame, p: dict, row: dict) -> dict:
    """The pressure and the tip cap's statics: beads (-f_bag[1]) + core - skin tension vs pressure (-f_bag[2])."""
    t_final = fr.step * float(p["dt"])
    ramp = float(p.get("vacuum_ramp_time") or 0.0)
    # the tip cap's chamber: the one level of a uniform bag, the distal chamber's of a two-chamber one
    level = float(p["vacuum_level_distal"] if p.get("vacuum_profile") == "half" else p["vacuum_level"])
    level *= min(1.0, t_final / ramp) if ramp > 0 else 1.0
    pressure = float(p["membrane_pressure"]) * level
    f_bag = lambda k: row[names.fix_output(names.BAG_FIX, k)]
    # the last bond's compression, k (l0 - l) - c dl/dt (src/rod_kernels.h kelvin_voigt_bond, pushing the tip out)
    bond = fr.core[-1] - fr.core[-2]
    length = float(np.linalg.norm(bond))
    rate = float(np.dot(fr.v[fr.core_i[-1]] - fr.v[fr.core_i[-2]], bond)) / length
    core_force = float(p["kbond"]) * (float(p["rest_length"]) - length) - float(p.get("bond_damping") or 0.0) * rate
    beads_force = -f_bag(1)
    radius = float(p["skin_radius"])
    skin = f_bag(6) * float(p["skin_thickness"]) * 2.0 * math.pi * radius
    cap_p = -f_bag(2)
    return {"pressure_Pa": pressure, "axial_force_cap_N": beads_force + core_force, "cap_beads_force_N": beads_force,
            "core_compression_force_N": core_force, "cap_pressure_force_N": cap_p, "skin_axial_force_N": skin,
            # ratios to the pressure's load: None in a bag that is not evacuated (v = 0)
            "cap_statics_residual": (beads_force + core_force - skin) / cap_p - 1.0 if cap_p else None,
            "cap_area_force_ratio": (beads_force + core_force) / (pressure * math.pi * radius ** 2) if pressure else None}


def _stress_figures(fr: _Frame, p: dict, row: dict, contacts_path: Path, pressure: float) -> dict:
    """Love-Weber mean stress: the pair's contacts from dump.contacts, the core's by the Hertz law; the
    granular volume between the core, the skin's contact surface and the caps' inner faces."""
    _, _, data = read_local_dump(contacts_path, fr.step)
    col = {c: k for k, c in enumerate(names.CONTACT_COLUMNS)}
    if data.shape[1] != len(names.CONTACT_COLUMNS):
        raise UserError(f"{contacts_path}: {data.shape[1]} columns, expected {len(names.CONTACT_COLUMNS)} "
                        f"({' '.join(names.CONTACT_COLUMNS)})")
    id1, id2 = data[:, col["id1"]].astype(np.int64), data[:, col["id2"]].astype(np.int64)
    _, first = np.unique(np.stack([np.minimum(id1, id2), np.maximum(id1, id2)], axis=1), axis=0, return_index=True)
    data, id1, id2 = data[first], id1[first], id2[first]  # a pair across two ranks is listed by both
    ids = fr.ids
    i1, i2 = np.searchsorted(ids, id1), np.searchsorted(ids, id2)  # the dump's ids are sorted
    bad = np.maximum(i1, i2) >= len(ids)
    if bad.any() or not (np.array_equal(ids[i1], id1) and np.array_equal(ids[i2], id2)):
        raise UserError(f"{contacts_path}: step {fr.step} names atom IDs the dump's last frame lacks")
    f = data[:, [col["fx"], col["fy"], col["fz"]]]  # on atom id1
    cp = data[:, [col["cx"], col["cy"], col["cz"]]]
    nrm = fr.x[i1] - fr.x[i2]
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    fn = np.einsum("ij,ij->i", f, nrm)  # compressive positive
    virial = 0.0
    boundary = {"skin": 0.0, "caps": 0.0}  # sum x_c . f_n over the beads' contacts with the bag (f_n on the bead)
    for side, other, sign in ((i1, i2, 1.0), (i2, i1, -1.0)):
        is_bead = fr.types[side] == fr.bead_t
        virial += float(np.sum(np.linalg.norm(cp[is_bead] - fr.x[side[is_bead]], axis=1) * fn[is_bead]))
        for key, t in (("skin", fr.skin_t), ("caps", fr.cap_t)):
            m = is_bead & (fr.types[other] == t)
            boundary[key] += float(np.sum(np.einsum("ij,ij->i", cp[m], sign * fn[m, None] * nrm[m])))
    bt, ct = fr.bead_t - 1, fr.core_t - 1
    young, poisson = p["material_youngs_modulus"], p["material_poisson_ratio"]
    y_star = hertz.effective_modulus(young[bt], poisson[bt], young[ct], poisson[ct])
    r_c, r_n = float(p["core_radius"]), float(p["skin_node_radius"])
    cc = core_contacts(fr.beads, fr.v[fr.bead_i], fr.rb, float(p["bead_density"]) * 4.0 / 3.0 * math.pi * fr.rb ** 3,
                       fr.core, fr.v[fr.core_i], np.full(len(fr.core_i), float(p["core_node_mass"])), r_c, y_star,
                       float(p["material_restitution"][bt][ct]))
    virial += float(np.sum(cc["arm"] * cc["force"]))
    x_cc = fr.beads[cc["bead"]] - cc["arm"][:, None] * cc["normal"]
    boundary["core"] = float(np.sum(np.einsum("ij,ij->i", x_cc, cc["normal"]) * cc["force"]))

    arcs, radii = skin_profile(fr.x0[fr.bag_i], fr.x[fr.bag_i], fr.core, float(p["skin_radius"]))
    _, _, s_base, _ = polyline_coords(fr.x[fr.id_range(p["bag_base_ids"])], fr.core)
    _, _, s_tip, _ = polyline_coords(fr.x[fr.id_range(p["bag_cap_ids"])], fr.core)
    grid = np.linspace(float(np.mean(s_base)) + r_n, float(np.mean(s_tip)) - r_n, 2001)  # the caps' inner faces
    ro = np.interp(grid, arcs, radii) - r_n
    volume = float(np.trapezoid(math.pi * (ro ** 2 - r_c ** 2), grid))
    sigma = virial / (3.0 * volume)
    # Its split by boundary (compressive positive, about the deck's origin: the clamp, on the axis): the normal
    # forces of skin, caps and core, and what the friction on the boundary and the beads' inertia add
    # (sigma - those three: sum_b sum_c (x_c - x_b) . f_c = sum_boundary x_c . f_c - sum_b x_b . F_b).
    parts = {key: -value / (3.0 * volume) for key, value in boundary.items()}
    parts["friction_and_inertia"] = sigma - sum(parts.values())
    return {"core_contact_force_N": float(np.sum(cc["force"])), "core_contacts": int(len(cc["bead"])),
            "core_contact_force_fix_N": row.get(names.fix_output(names.CORE_CONTACT_FIX, 4)),
            "pair_contacts": int(len(fn)), "granular_volume_m3": volume, "love_weber_mean_stress_Pa": sigma,
            "love_weber_over_pressure": sigma / pressure if pressure else None, "love_weber_parts_Pa": parts}
