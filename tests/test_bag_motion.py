"""fix membrane/bag in motion: levels of zones on a moving skin, and the free tip cap as one rigid body.

References formed here, independent of the fix: the follower pressure -p v A n / 3 per node from the dumped
positions and the mesh (numpy), with v the level at each triangle's centroid; velocity Verlet's exact motion
under a constant force, a (n dt)^2 / 2 and a n dt, a = F / m for the cap's summed mass.
"""
from __future__ import annotations

import numpy as np
import pytest

import bagkit as bk
from test_membrane_bag import D_NODE, DT, DUMP, L, P_VAC, RHO, R, T0, bag_fix

pytestmark = pytest.mark.liggghts



# ---------------------------------------------------------------- zones on a moving skin
@pytest.mark.parametrize("tag", ["dynamic", "static"])
def test_a_triangle_changes_level_when_its_centroid_crosses_a_zone_boundary(tmp_path, run_deck, tag):
    """A closed bag (every node skin, 16 x 4 facets) carried rigidly along +x at 1 m/s by fix move through
    the boundary x = X_B of a region at level 1 (default 0): with `tag dynamic` each triangle takes -P v A n
    with v the level at its current centroid, with `tag static` the level at its centroid at the set-up.
    Reference: those forces formed with numpy from the dumped positions and the mesh, a third per node, in
    every one of 41 frames; the translation is rigid, so the skin's elastic force is round-off (~1e-14 N
    against P A = 1e-2 N). Tolerance 1e-9 of the largest pressure force. The frames include triangles
    straddling the boundary with their centroid on either side, the case the centroid rule decides."""
    bag = bk.cylinder(R, L, 16, 4, cap="skin", base="skin")
    info = bk.write_bag(tmp_path, bag, RHO, T0, D_NODE, margin=0.06)
    x_b = 0.5 * L
    region = f"region vac block -1 {x_b!r} -1 1 -1 1 units box\n"
    text = (bk.head(str(tmp_path / "bag.data"), dt=1e-4) + region
            + bag_fix(tmp_path, pressure=P_VAC, level="0", extra=f"region vac level 1 tag {tag}")
            + "fix mv bag move linear 1.0 0 0\n" + DUMP.format(every=10) + "run 400\n")
    run = run_deck(text)
    lines = run.path("dump.bag").read_text().splitlines()
    starts = [i for i, line in enumerate(lines) if line.startswith("ITEM: TIMESTEP")]
    n = len(bag.x)
    x0 = bag.x
    straddling = 0
    for s in starts:
        rows = np.array([[float(v) for v in line.split()] for line in lines[s + 9:s + 9 + n]])
        rows = rows[np.argsort(rows[:, 0])]
        x, f = rows[:, 1:4], rows[:, 7:10]
        where = x if tag == "dynamic" else x0
        a, b, c = (x[bag.tri[:, k]] for k in range(3))
        centroid = (where[bag.tri[:, 0]] + where[bag.tri[:, 1]] + where[bag.tri[:, 2]]) / 3.0
        level = (centroid[:, 0] <= x_b).astype(float)
        ref = np.zeros_like(x)
        per_node = -P_VAC * level[:, None] * 0.5 * np.cross(b - a, c - a) / 3.0
        for k in range(3):
            np.add.at(ref, bag.tri[:, k], per_node)
        scale = P_VAC * bag.areas().max() / 3.0
        assert np.abs(f - ref).max() < 1e-9 * scale, f"step {lines[s + 1]}"
        xs = x[bag.tri][:, :, 0]
        straddling += int(np.sum((xs.min(axis=1) < x_b) & (xs.max(axis=1) > x_b)))
    assert straddling > 50
    assert x[:, 0].min() > x_b, "the bag has crossed the boundary"


def test_free_cap_moves_as_one_rigid_body_of_its_nodes_mass(tmp_path, run_deck):
    """`tip_cap free` with no pressure and a skin of E = 1e-3 Pa (1e-9 of the others'): a constant axial
    load on the cap's nodes (fix addforce, before the bag fix, so the cap's sum sees it) accelerates the cap as
    one body of the summed nodes' mass, a = F / m_cap. Velocity Verlet is exact under a constant force:
    after n steps every cap node has moved by a (n dt)^2 / 2 and moves at a n dt, the same for all (no
    rotation). The skin's pull (the cap's ring stretched by 7e-5: E t strain 2 pi R ~ 5e-12 N against the load's
    1.7e-4 N, a 1e-8 effect on the displacement) and round-off: 1e-6."""
    bag = bk.cylinder(R, L, 16, 2)
    info = bk.write_bag(tmp_path, bag, RHO, T0, D_NODE, margin=0.02)
    cap = bag.tags("cap") - bag.first_tag
    m_cap = info["masses"][cap].sum()
    f_node, steps, dt = 1e-5, 400, DT
    F = f_node * len(cap)
    text = (bk.head(str(tmp_path / "bag.data"), dt=dt) + bk.role_groups(info["ranges"])
            + f"fix push cap addforce {f_node!r} 0 0\n"
            + bag_fix(tmp_path, pressure=0.0, level="0", extra="tip_cap free", youngs=1e-3)
            + "fix nve skin nve\n" + DUMP.format(every=steps) + f"run {steps}\n")
    run = run_deck(text)
    frame = bk.last_frame(run.path("dump.bag"))["data"]
    a, t = F / m_cap, steps * dt
    assert np.abs(frame[cap, 1] - bag.x[cap, 0] - 0.5 * a * t ** 2).max() < 1e-6 * 0.5 * a * t ** 2
    assert np.abs(frame[cap, 4] - a * t).max() < 1e-6 * a * t
    assert np.abs(frame[cap, 2:4] - bag.x[cap, 1:3]).max() < 1e-6 * 0.5 * a * t ** 2
