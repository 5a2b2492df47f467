"""Bead packing: counts, no overlaps, inside the annulus, deterministic per seed."""
from __future__ import annotations

import numpy as np
import pytest

from jamrod.case import cases
from jamrod.case import packing


@pytest.mark.parametrize("name", ["3d_unjammed", "2d_unjammed"])
def test_case_packing_counts_and_no_overlap(name):
    p = cases.load_case(name)
    core, beads = packing.pack_case(p)
    assert core.shape == (p["n_core"], 3)
    assert beads.shape == (p["n_core"] * p["beads_per_node"], 3)
    assert p["n_beads"] == len(beads)
    gap = packing.check_no_overlaps(core, p["core_radius"], beads, p["bead_radius"])
    assert gap > 0
    # Every bead centre within the annulus (by its centre's reach) around the x axis.
    rho = np.hypot(beads[:, 1], beads[:, 2])
    assert rho.min() + p["bead_radius"] >= p["core_radius"] + p["bead_radius"]
    assert rho.max() + p["bead_radius"] <= p["sleeve_outer_radius"] + 1e-12
    if p["dim"] == 2:
        assert np.all(beads[:, 2] == 0.0)


def test_seed_packing_has_126_beads_in_3d():
    p = cases.load_case("3d_jammed")
    _, beads = packing.pack_case(p)
    assert len(beads) == 126


def test_deterministic_for_a_seed_and_different_for_another():
    args = dict(n_core=21, length=0.15, core_radius=0.005, bead_radius=0.004, beads_per_node=6,
                inner_radius=0.0055, outer_radius=0.017, dim=3)
    a = packing.pack_sleeve(seed=3, **args)
    b = packing.pack_sleeve(seed=3, **args)
    c = packing.pack_sleeve(seed=4, **args)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_overlap_detected():
    core = packing.core_positions(3, 0.02)
    beads = np.array([[0.0, 0.02, 0.0], [0.005, 0.02, 0.0]])  # 5 mm apart, radii 4 mm: overlap
    with pytest.raises(packing.PackingError, match="overlap"):
        packing.check_no_overlaps(core, 0.005, beads, 0.004)


def test_too_many_beads_raise():
    with pytest.raises(packing.PackingError, match="do not fit"):
        packing.pack_sleeve(21, 0.15, 0.005, 0.004, 20, 0.0055, 0.017, dim=3, seed=1)
