"""A random multi-layer packing of beads in an annulus about the x axis (the bag scene's sleeve).

``pack_annulus`` fills the annulus ``inner_radius <= r_perp <= outer_radius``, ``x0 <= x <= x1``
(r_perp = sqrt(y^2 + z^2), the distance from the x axis) with beads that lie wholly inside it:
``r_perp - r_i >= inner_radius``, ``r_perp + r_i <= outer_radius``, ``x0 + r_i <= x <= x1 - r_i``.

Method (overlap relaxation, as in the "collective rearrangement" packings of Jodrey and Tory 1985,
Phys. Rev. A 32, 2347):

1. Radii are drawn uniform in ``bead_radius (1 +- size_spread)`` (``size_spread = 0.1`` is +-10 %)
   from numpy's PCG64 generator seeded with ``seed``, one after the other until the beads'
   volume sum is nearest to ``solid_fraction`` x the annulus volume pi (R_o^2 - R_i^2)(x1 - x0).
2. Centres are drawn uniformly (by volume) in each bead's admissible region.
3. Each iteration moves the two beads of every overlapping pair apart along their line of
   centres by the overlap each (the overlap counted to a separation of r_i + r_j plus a
   margin of ``tol`` x bead_radius). Moving each by half the overlap would just resolve a lone
   pair; the whole overlap (over-relaxation by 2) resolves the crowd about 10x faster, measured
   at solid fraction 0.55. A bead's moves are summed, the sum capped at half the largest radius
   (larger steps make the pushes unstable at 0.6), then every bead is projected back into its
   admissible region (radially and axially). Pairs come from a Verlet list:
   scipy.spatial.cKDTree.query_pairs with r = 2 r_max + margin + skin, rebuilt once a bead has
   moved by more than skin/2 since the last build, so the list always holds every pair that
   can overlap. Memory is O(N) (the pair list), never N x N.
4. It stops when the largest overlap is below ``tol`` x bead_radius (default 1e-3); after
   ``max_iter`` iterations without that, or STALL_ITER iterations without the largest overlap
   dropping by 1 %, PackingError with the overlap reached.

Random loose packing of equal spheres is about 0.55 to 0.60 and random close packing about
0.64 (Scott and Kilgour 1969, J. Phys. D 2, 863); the walls of a thin annulus lower both.
Measured with this packer (+-10 % radii, annulus length 0.15 m, r_b 4 mm, seeds 1 and 2): the
largest fraction that relaxes is 0.44 to 0.45 in an annulus 1.44 bead diameters wide, 0.54 to 0.55
at 2.5, and at least 0.55 from 3 diameters on; 0.6 relaxes at 6 diameters (r_b 2 mm).
The same arguments give the same packing (bit for bit on one machine).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from postproc import packing_stats

from .packing import PackingError

# pi / sqrt(18): the densest packing of equal spheres (Kepler's conjecture, proved by Hales 2005).
KEPLER_FRACTION = math.pi / math.sqrt(18.0)
# Iterations without a 1 % drop of the largest overlap after which the relaxation gives up
# (successful packings at 0.55 to 0.6 improve by 1 % every few iterations).
STALL_ITER = 300


def annulus_volume(length: float, inner_radius: float, outer_radius: float) -> float:
    """pi (R_o^2 - R_i^2) L (m^3)."""
    return math.pi * (outer_radius ** 2 - inner_radius ** 2) * length


def draw_radii(rng: np.random.Generator, rb: float, spread: float, target_volume: float) -> np.ndarray:
    """Radii drawn one after the other until their sphere volumes sum nearest to target_volume."""
    mean_r3 = rb ** 3 * (1.0 + spread ** 2)  # E[r^3] for r uniform in rb (1 +- s)
    n_guess = int(1.1 * target_volume / (4.0 / 3.0 * math.pi * mean_r3)) + 16
    radii = np.empty(0)
    while True:
        more = rng.uniform(rb * (1.0 - spread), rb * (1.0 + spread), size=n_guess) if spread > 0 \
            else np.full(n_guess, rb)
        radii = np.concatenate([radii, more])
        cum = np.cumsum(4.0 / 3.0 * math.pi * radii ** 3)
        if cum[-1] >= target_volume:
            k = int(np.searchsorted(cum, target_volume))  # cum[k-1] < target <= cum[k]
            if k > 0 and target_volume - cum[k - 1] < cum[k] - target_volume:
                k -= 1
            return radii[:k + 1]


def _project(x: np.ndarray, r: np.ndarray, x0: float, x1: float, ri: float, ro: float) -> None:
    """Move every centre (in place) to the nearest point of its admissible region."""
    np.clip(x[:, 0], x0 + r, x1 - r, out=x[:, 0])
    rho = np.hypot(x[:, 1], x[:, 2])
    lo, hi = ri + r, ro - r
    target = np.clip(rho, lo, hi)
    moved = target != rho
    if np.any(moved):
        safe = np.where(rho[moved] > 0.0, rho[moved], 1.0)
        scale = target[moved] / safe
        # A centre exactly on the axis has no radial direction: it goes to +y.
        on_axis = rho[moved] == 0.0
        x[moved, 1] = np.where(on_axis, target[moved], x[moved, 1] * scale)
        x[moved, 2] = np.where(on_axis, 0.0, x[moved, 2] * scale)


def pack_annulus(length: float, inner_radius: float, outer_radius: float, bead_radius: float,
                 size_spread: float = 0.0, solid_fraction: float = 0.55, seed: int = 0,
                 x0: float | None = None, x1: float | None = None, tol: float = 1e-3,
                 max_iter: int = 3000) -> tuple[np.ndarray, np.ndarray]:
    """(centres (n, 3), radii (n,)) of beads packed at random in the annulus; deterministic per seed.

    length, inner_radius, outer_radius, bead_radius: m. ``x0``, ``x1`` (m, default 0 and
    ``length``): the annulus' axial ends. ``size_spread``: radii uniform in
    bead_radius (1 +- size_spread), in [0, 1). ``solid_fraction``: bead volume over annulus
    volume. ``tol``: the largest overlap accepted, as a fraction of bead_radius. ``max_iter``:
    relaxation iterations before PackingError.
    """
    x0 = 0.0 if x0 is None else float(x0)
    x1 = float(length) if x1 is None else float(x1)
    rb, s = float(bead_radius), float(size_spread)
    ri, ro = float(inner_radius), float(outer_radius)
    if not rb > 0:
        raise PackingError(f"bead_radius = {bead_radius!r} m must be > 0")
    if not 0.0 <= s < 1.0:
        raise PackingError(f"size_spread = {size_spread!r} must be in [0, 1)")
    if not 0.0 < solid_fraction:
        raise PackingError(f"solid_fraction = {solid_fraction!r} must be > 0")
    if solid_fraction > KEPLER_FRACTION:
        raise PackingError(f"solid_fraction = {solid_fraction:.4g} exceeds the densest sphere packing "
                           f"pi/sqrt(18) = {KEPLER_FRACTION:.4f}: lower solid_fraction")
    r_max = rb * (1.0 + s)
    if ri < 0 or ro - ri < 2 * r_max:
        raise PackingError(f"annulus {ri:.4g}..{ro:.4g} m is thinner than the largest bead diameter "
                           f"{2 * r_max:.4g} m")
    if x1 - x0 < 2 * r_max:
        raise PackingError(f"annulus length x0..x1 = {x0:.4g}..{x1:.4g} m is shorter than the largest "
                           f"bead diameter {2 * r_max:.4g} m")
    rng = np.random.default_rng(seed)
    r = draw_radii(rng, rb, s, solid_fraction * annulus_volume(x1 - x0, ri, ro))
    n = len(r)
    # Uniform by volume in each bead's own admissible annulus: r_perp^2 uniform in [lo^2, hi^2].
    u = rng.random((n, 3))
    lo, hi = ri + r, ro - r
    rho = np.sqrt(lo ** 2 + u[:, 0] * (hi ** 2 - lo ** 2))
    phi = 2.0 * math.pi * u[:, 1]
    x = np.column_stack([x0 + r + u[:, 2] * (x1 - x0 - 2 * r), rho * np.cos(phi), rho * np.sin(phi)])
    relax(x, r, x0, x1, ri, ro, tol * rb, max_iter, solid_fraction)
    return x, r


def relax(x: np.ndarray, r: np.ndarray, x0: float, x1: float, ri: float, ro: float,
          tol: float, max_iter: int, solid_fraction: float) -> int:
    """Overlap relaxation of centres ``x`` in place until every overlap < tol (m); the iterations used."""
    n = len(x)
    if n < 2:
        _project(x, r, x0, x1, ri, ro)
        return 0
    r_max = float(r.max())
    margin = tol                       # pushes aim at a gap of `tol`, so overlaps end below it
    skin = 0.2 * r_max                 # Verlet skin: list radius 2 r_max + margin + skin
    cap = 0.5 * r_max                  # largest move of a bead per iteration: keeps the pushes stable
    pairs = None
    x_built = None
    worst = math.inf
    best, best_it = math.inf, 0
    for it in range(1, max_iter + 1):
        if pairs is None or np.max(np.sum((x - x_built) ** 2, axis=1)) > (0.5 * skin) ** 2:
            pairs = cKDTree(x).query_pairs(2 * r_max + margin + skin, output_type="ndarray")
            x_built = x.copy()
            i, j = pairs[:, 0], pairs[:, 1]
            rsum = r[i] + r[j]
        d_vec = x[j] - x[i]
        d = np.sqrt(np.einsum("ij,ij->i", d_vec, d_vec))
        overlap = rsum - d
        worst = float(overlap.max()) if len(overlap) else -math.inf
        if worst < tol:
            return it - 1
        if worst < 0.99 * best:
            best, best_it = worst, it
        elif it - best_it >= STALL_ITER:
            break  # the largest overlap has not dropped by 1 % in STALL_ITER iterations: jammed
        push = overlap + margin
        hit = push > 0
        ih, jh, dh = i[hit], j[hit], d[hit]
        # The whole push to each bead along the line of centres (over-relaxation: the pair ends
        # apart by about twice its overlap; half the push each, the exact pair resolution,
        # converges some 10x slower in the crowd), zero if coincident.
        scale = push[hit] / np.where(dh > 0, dh, 1.0)
        dv = d_vec[hit] * scale[:, None]
        move = np.empty((n, 3))
        for c in range(3):
            move[:, c] = np.bincount(jh, dv[:, c], minlength=n) - np.bincount(ih, dv[:, c], minlength=n)
        m2 = np.einsum("ij,ij->i", move, move)
        big = m2 > cap ** 2
        move[big] *= (cap / np.sqrt(m2[big]))[:, None]
        x += move
        _project(x, r, x0, x1, ri, ro)
    width = (ro - ri) / (2.0 * float(np.mean(r)))
    raise PackingError(f"bead packing at solid_fraction {solid_fraction:.4g} not relaxed after {it} iterations: "
                       f"largest overlap {worst:.3g} m = {worst / float(np.mean(r)):.3g} mean bead radii (target "
                       f"< {tol:.3g} m); the annulus is {width:.3g} mean bead diameters wide (its walls lower the "
                       f"attainable fraction: about 0.44 at 1.4 diameters, 0.54 at 2.5, 0.55 at 3 with +-10 % radii); lower solid_fraction")


def check_packing(centres, radii, length: float, inner_radius: float, outer_radius: float,
                  x0: float | None = None, x1: float | None = None) -> dict:
    """Independent check of a packing: min_gap (m, negative = overlap), max_overlap (m, >= 0),
    solid_fraction (bead volume / annulus volume), wall_violation (m, how far the worst bead
    reaches out of the annulus; <= 0 inside), n."""
    x = np.asarray(centres, dtype=float)
    r = np.asarray(radii, dtype=float)
    x0 = 0.0 if x0 is None else float(x0)
    x1 = float(length) if x1 is None else float(x1)
    rho = np.hypot(x[:, 1], x[:, 2])
    reach = np.concatenate([inner_radius - (rho - r), rho + r - outer_radius, x0 - (x[:, 0] - r),
                            x[:, 0] + r - x1])
    gap = packing_stats.min_gap(x, r)
    return {"n": len(x), "min_gap": gap, "max_overlap": max(0.0, -gap),
            "solid_fraction": packing_stats.solid_fraction_in_cylinder(x, r, x0, x1, outer_radius, inner_radius),
            "wall_violation": float(reach.max()) if len(reach) else -math.inf}
