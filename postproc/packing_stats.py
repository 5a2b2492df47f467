"""Geometry of a sphere packing: pair gaps, coordination number, solid fraction in a cylinder.

Spheres are given as centres ``(n, 3)`` (m) and radii ``(n,)`` (m). The surface gap of a pair is
``|x_i - x_j| - r_i - r_j`` (negative: an overlap). Neighbour pairs come from a k-d tree
(scipy.spatial.cKDTree), so memory and time grow as O(N) for a packing of bounded density,
never with an N x N array. For the bead packer (jamrod.case.bag_packing) and for analyses of
bead dumps alike: it imports nothing from jamrod.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree


def _as_arrays(centres, radii) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(centres, dtype=float).reshape(-1, 3)
    r = np.broadcast_to(np.asarray(radii, dtype=float), (len(x),))
    return x, r


def pair_gaps(centres, radii, cutoff: float, tree: cKDTree | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(pairs (m, 2) with i < j, their surface gaps (m,)) for every pair with gap < ``cutoff`` (m).

    The k-d tree search radius is 2 r_max + cutoff, which contains every such pair.
    """
    x, r = _as_arrays(centres, radii)
    if len(x) < 2:
        return np.zeros((0, 2), dtype=np.intp), np.zeros(0)
    tree = cKDTree(x) if tree is None else tree
    pairs = tree.query_pairs(2.0 * float(r.max()) + cutoff, output_type="ndarray")
    d = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
    gaps = d - r[pairs[:, 0]] - r[pairs[:, 1]]
    keep = gaps < cutoff
    return pairs[keep], gaps[keep]


def min_gap(centres, radii) -> float:
    """Smallest surface gap (m) over all pairs (negative: the largest overlap); inf for < 2 spheres.

    Every sphere's nearest centre gives an upper bound g on the smallest gap; every pair with
    gap <= g lies within 2 r_max + g, so one k-d tree search with that radius is exact.
    """
    x, r = _as_arrays(centres, radii)
    if len(x) < 2:
        return math.inf
    tree = cKDTree(x)
    d, j = tree.query(x, k=2)
    bound = float(np.min(d[:, 1] - r - r[j[:, 1]]))
    _, gaps = pair_gaps(x, r, bound + 1e-12 * float(r.max()), tree=tree)
    return float(gaps.min()) if len(gaps) else bound


def coordination_number(centres, radii, tol: float) -> float:
    """Mean number of contacts per sphere, a contact being a pair with surface gap < ``tol`` (m).

    2 x (number of such pairs) / N: each contact counts for both its spheres.
    """
    x, r = _as_arrays(centres, radii)
    if len(x) == 0:
        return 0.0
    pairs, _ = pair_gaps(x, r, tol)
    return 2.0 * len(pairs) / len(x)


def solid_fraction_in_cylinder(centres, radii, x0: float, x1: float, outer_radius: float,
                               inner_radius: float = 0.0) -> float:
    """Volume of the spheres whose centre lies in the annular cylinder over the cylinder's volume.

    The cylinder is ``x0 <= x <= x1``, ``inner_radius <= sqrt(y^2 + z^2) <= outer_radius`` (m),
    about the x axis; volume pi (R_o^2 - R_i^2)(x1 - x0). A sphere counts whole or not at all
    (by its centre), so the value is exact for a packing that lies inside the cylinder and,
    for a sub-region of a packing, has an error of order (bead radius / region size).
    """
    x, r = _as_arrays(centres, radii)
    if not (x1 > x0 and outer_radius > inner_radius >= 0.0):
        raise ValueError(f"solid_fraction_in_cylinder: empty region x {x0!r}..{x1!r}, "
                         f"r {inner_radius!r}..{outer_radius!r}")
    rho = np.hypot(x[:, 1], x[:, 2])
    inside = (x[:, 0] >= x0) & (x[:, 0] <= x1) & (rho >= inner_radius) & (rho <= outer_radius)
    volume = math.pi * (outer_radius ** 2 - inner_radius ** 2) * (x1 - x0)
    return float(4.0 / 3.0 * math.pi * np.sum(r[inside] ** 3) / volume)
