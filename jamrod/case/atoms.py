"""Where a case's atoms start: the core's nodes, the beads and the data files a deck reads, by the bead layout.

``place(case, files=True) -> Placement`` is the one place that turns ``case.bead_layout`` into atoms:

- ``rings`` (or no sleeve): the core and beads_per_node beads around each node (jamrod/case/packing.py),
  written into the deck as ``create_atoms`` lines;
- ``random``: the core and a random multi-layer packing in ``sleeve.data`` (jamrod/case/bag.py);
- ``bag``: the same packing inside the bag, with the bag's nodes, in ``bag.data``, and the bag's
  triangles in ``bag.mesh``.

``files=False`` skips packing the data files (the deck's text does not depend on them).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from jamcommon.errors import UserError

from . import packing


@dataclass
class Placement:
    """core (n_core, 3) and beads (n, 3) positions (m) of create_atoms lines (beads empty when a data file holds
    them), the smallest bead gap (m), the data files {name: text} and the packing's figures."""

    core: np.ndarray
    beads: np.ndarray
    min_gap: float = 0.0
    files: dict = field(default_factory=dict)
    figures: dict = field(default_factory=dict)


def place(case, files: bool = True) -> Placement:
    """The case's atoms (module docstring); UserError when the beads do not fit."""
    layout = case["bead_layout"]
    core = packing.core_positions(case["n_core"], case["core_length"])
    if layout in ("random", "bag"):
        if not files:
            return Placement(core, np.zeros((0, 3)))
        from . import bag  # late: packing needs scipy

        texts, figures = bag.bag_files(case) if layout == "bag" else bag.random_sleeve_files(case)
        return Placement(core, np.zeros((0, 3)), files=texts, figures=figures)
    try:
        core, beads = packing.pack_case(case)
        gap = packing.check_no_overlaps(core, case["core_radius"], beads, case["bead_radius"]) if len(beads) else 0.0
    except packing.PackingError as exc:
        raise UserError(f"{case['source']}: keys beads_per_node/bead_radius/sleeve_*: {exc}{_rings_hint(case)}") \
            from None
    return Placement(core, beads, gap)


def _rings_hint(case) -> str:
    """With one bead ring per core node (sleeve.rings = 0), the most rings that fit (bisection over the ring
    count, each candidate packed for real), as the --set that keeps them."""
    if case["sleeve_rings"] != 0:
        return ""

    def fits(rings: int) -> bool:
        try:
            packing.pack_sleeve(case["n_core"], case["core_length"], case["core_radius"], case["bead_radius"],
                                case["beads_per_node"], case["sleeve_inner_radius"], case["sleeve_outer_radius"],
                                dim=case["dim"], seed=case["packing_seed"], jitter=case["packing_jitter"], n_rings=rings)
        except packing.PackingError:
            return False
        return True

    lo, hi = 1, case["n_core"]  # hi does not fit; find the largest that does
    if not fits(2):
        return ""
    lo = 2
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return (f". With sleeve.rings = 0 the sleeve has one ring of beads per core node ({case['n_core']} rings); "
            f"{lo} fit: set the rings apart from the nodes, e.g. --set sleeve_rings={lo}")
