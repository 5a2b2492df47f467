"""Initial positions: the straight core along +x and a bead sleeve around it.

The core's nodes sit at x_i = i dx on the x axis (node 0 at the origin, the clamp).
Beads fill the annulus between ``inner_radius`` (core surface + gap) and
``outer_radius`` around the axis, ``beads_per_node`` of them per node, as in the
seed report (3-D: 6 per node, 126 beads; 2-D: a ring around each node in the
x-y plane, i.e. beads above and below the core).

Each bead has a nominal site on a ring around its node (3-D: equally spaced
angles, neighbouring rings turned by half a step; 2-D: alternately at the
inner and outer edge of the band above/below the core, a zigzag), and is moved
from it by a seeded random jitter. A jittered position that would overlap an
already placed bead or a core node is redrawn with a smaller jitter; the
nominal sites themselves are checked, so the packing either has no overlap or
raises. ``check_no_overlaps`` asserts it independently. The same seed always
gives the same positions (numpy's PCG64 generator).

Arrays: positions have shape ``(n, 3)`` (z = 0 in 2-D), SI units.
"""
from __future__ import annotations

import math

import numpy as np


class PackingError(ValueError):
    """The requested beads do not fit in the annulus without overlaps."""


def core_positions(n_core: int, length: float) -> np.ndarray:
    """Straight core along +x: node i at (i L/(n-1), 0, 0); shape ``(n_core, 3)``."""
    x = np.zeros((n_core, 3))
    x[:, 0] = np.linspace(0.0, length, n_core)
    return x


def _nominal(i: int, k: int, n: int, dim: int, rho_lo: float, rho_hi: float) -> tuple[float, float]:
    """(angle about the x axis, radial distance) of bead k of node i's ring."""
    if dim == 3:
        return 2 * math.pi * (k + 0.5 * (i % 2)) / n, 0.5 * (rho_lo + rho_hi)
    # 2-D: sides alternate above (+y) / below (-y); each side zigzags between band edges.
    side = k % 2
    angle = math.pi / 2 if side == 0 else 3 * math.pi / 2
    layer = (i + k // 2) % 2
    return angle, rho_lo if layer == 0 else rho_hi


def pack_sleeve(n_core: int, length: float, core_radius: float, bead_radius: float,
                beads_per_node: int, inner_radius: float, outer_radius: float, dim: int = 3,
                seed: int = 0, jitter: float = 0.5, clearance: float | None = None,
                max_tries: int = 400, n_rings: int | None = None) -> np.ndarray:
    """Bead centres around a straight core, ``(n_core * beads_per_node, 3)``; deterministic.

    Centres lie at radial distance in [inner_radius + r_b, outer_radius - r_b] from
    the x axis and within half a node spacing (axially) of their node. ``jitter``
    in [0, 1] scales the random displacement from the nominal ring site; the
    minimum surface-to-surface clearance is ``clearance`` (default 1 % of r_b).
    Random sequential addition first; if a bead finds no room, the packing starts
    again with every bead within the guaranteed margin of its nominal site.
    Raises PackingError if the nominal sites themselves overlap.
    ``n_rings`` (default ``n_core``): number of bead rings, evenly spaced from the
    base to the tip, ``beads_per_node`` beads each; with ``n_rings`` fixed, the
    sleeve is the same for any core discretisation (the core only enters the
    overlap check).
    """
    if dim == 2 and beads_per_node % 2:
        raise PackingError(f"2-D sleeve: beads_per_node = {beads_per_node} must be even "
                           f"(beads sit in pairs above and below the core)")
    rb = bead_radius
    clearance = 0.01 * rb if clearance is None else clearance
    rho_lo = inner_radius + rb
    rho_hi = outer_radius - rb
    if rho_hi < rho_lo:
        raise PackingError(f"annulus {inner_radius:.4g}..{outer_radius:.4g} m narrower than a bead")
    core = core_positions(n_core, length)
    n_rings = int(n_rings or n_core)
    rings = core_positions(n_rings, length)  # ring centres on the axis
    if n_rings == 1:  # a lone ring sits at mid-length (not on the clamp)
        rings[0, 0] = 0.5 * length
    dx = length / max(n_rings - 1, 1)
    rng = np.random.default_rng(seed)
    dangle = 2 * math.pi / beads_per_node if dim == 3 else 0.0
    placed: list[np.ndarray] = []
    d_bead = 2 * rb + clearance
    d_core = core_radius + rb + clearance

    def fits(p: np.ndarray) -> bool:
        if placed:
            arr = np.asarray(placed)
            if np.min(np.linalg.norm(arr - p, axis=1)) < d_bead:
                return False
        return np.min(np.linalg.norm(core - p, axis=1)) >= d_core

    def site(angle: float, rho: float, x: float) -> np.ndarray:
        if dim == 2:
            return np.array([x, rho * math.sin(angle), 0.0])
        return np.array([x, rho * math.cos(angle), rho * math.sin(angle)])

    nominal = np.array([site(*_nominal(i, k, beads_per_node, dim, rho_lo, rho_hi), rings[i, 0])
                        for i in range(n_rings) for k in range(beads_per_node)])
    # Half the smallest spare distance between nominal sites: moving every bead by
    # less than this can never create an overlap (the fallback below relies on it).
    spare = [np.min(np.linalg.norm(nominal[:, None] - core[None], axis=-1)) - d_core]
    if len(nominal) > 1:
        dd = np.linalg.norm(nominal[:, None] - nominal[None], axis=-1)
        spare.append(np.min(dd[np.triu_indices(len(nominal), 1)]) - d_bead)
    margin = 0.5 * min(spare)
    if margin < 0:
        raise PackingError(f"{beads_per_node} beads of radius {rb:.4g} m per node spacing {dx:.4g} m "
                           f"do not fit in the annulus {inner_radius:.4g}..{outer_radius:.4g} m")

    def rsa() -> bool:
        """Random sequential addition around the nominal sites, shrinking the jitter on failure."""
        placed.clear()
        for i in range(n_rings):
            for k in range(beads_per_node):
                angle0, rho0 = _nominal(i, k, beads_per_node, dim, rho_lo, rho_hi)
                scale = jitter
                for attempt in range(max_tries):
                    u = rng.uniform(-1.0, 1.0, size=3)
                    angle = angle0 + scale * 0.5 * dangle * u[0]
                    rho = float(np.clip(rho0 + scale * 0.5 * (rho_hi - rho_lo) * u[1], rho_lo, rho_hi))
                    p = site(angle, rho, rings[i, 0] + scale * 0.5 * dx * u[2])
                    if fits(p):
                        placed.append(p)
                        break
                    if attempt % 20 == 19:
                        scale *= 0.7
                else:
                    return False
        return True

    if not rsa():
        # Fallback (tight annuli, e.g. the 2-D zigzag): each bead moved from its
        # nominal site by at most `margin`, in a random direction: overlap-free by construction.
        placed.clear()
        for p0 in nominal:
            u = rng.normal(size=3)
            if dim == 2:
                u[2] = 0.0
            u *= jitter * margin * rng.uniform() / max(np.linalg.norm(u), 1e-300)
            radial = np.array([0.0, p0[1], p0[2]]) / math.hypot(p0[1], p0[2])
            rho = math.hypot((p0 + u)[1], (p0 + u)[2])
            if rho < rho_lo or rho > rho_hi:  # keep inside the band: mirror the radial part
                u -= 2.0 * np.dot(u, radial) * radial
            placed.append(p0 + u)
    beads = np.asarray(placed)
    check_no_overlaps(core, core_radius, beads, bead_radius)
    return beads


def check_no_overlaps(core: np.ndarray, core_radius: float, beads: np.ndarray, bead_radius: float) -> float:
    """Smallest surface gap (m) among bead-bead and bead-core pairs; PackingError if any overlap.

    Core-core pairs are excluded (the bonded nodes of the core overlap by design
    and their contacts are switched off in the deck).
    """
    gaps = []
    if len(beads) > 1:
        diff = beads[:, None, :] - beads[None, :, :]
        d = np.linalg.norm(diff, axis=-1)
        iu = np.triu_indices(len(beads), 1)
        gaps.append(np.min(d[iu]) - 2 * bead_radius)
    if len(beads):
        d = np.linalg.norm(beads[:, None, :] - core[None, :, :], axis=-1)
        gaps.append(np.min(d) - core_radius - bead_radius)
    gap = float(min(gaps)) if gaps else math.inf
    if gap <= 0:
        raise PackingError(f"initial overlap of {-gap:.3g} m in the packing")
    return gap


def pack_case(p: dict) -> tuple[np.ndarray, np.ndarray]:
    """(core positions, bead positions) for a resolved case dict (beads empty without a sleeve)."""
    core = core_positions(p["n_core"], p["core_length"])
    if not p["sleeve"]:
        return core, np.zeros((0, 3))
    beads = pack_sleeve(p["n_core"], p["core_length"], p["core_radius"], p["bead_radius"],
                        p["beads_per_node"], p["sleeve_inner_radius"], p["sleeve_outer_radius"],
                        dim=p["dim"], seed=p["packing_seed"], jitter=p["packing_jitter"],
                        n_rings=p.get("sleeve_ring_count") or p["n_core"])
    return core, beads
