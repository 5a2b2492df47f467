"""[guard]: fix guard/blowup, which stops a run that blows up (non-finite state, kinetic energy, overlap)."""
from __future__ import annotations

import math

from ..keys import Key
from . import load

TABLES = {"guard": {
    "enabled": Key("bool", "-", "fix guard/blowup stops a run that blows up (non-finite state, kinetic energy, "
                   "overlap)", flat="guard"),
    "every": Key("int", "-", "steps between blow-up checks", min=1, max=1000000),
    "ke_factor": Key("float", "-", "kinetic-energy bound = this x the work the loads can do (guard_ke_max, J)", min=0,
                     min_open=True),
    "overlap_max": Key("float", "-", "largest allowed overlap over the smaller radius", min=0, min_open=True),
}}

DERIVED = {
    "guard_load_work": Key("float", "J", "upper bound of the work the loads can do (load_work)"),
    "guard_ke_max": Key("float", "J", "fix guard/blowup's kinetic-energy bound: guard.ke_factor x guard_load_work"),
}


def unused(c) -> dict:
    if not c["guard"]:
        return {k: "guard.enabled = false" for k in ("guard_every", "guard_ke_factor", "guard_overlap_max")}
    return {} if c["sleeve"] else {"guard_overlap_max": "sleeve.enabled = false (no contacts to overlap)"}


def load_work(c) -> float:
    """An upper bound of the work the loads can do on the particles (J).

    Gravity on the whole mass over the largest drop of a particle attached to the rod (L + sleeve
    radius) plus a free fall over the run (g T^2 / 2, a bead that leaves the sleeve, no ground), the
    tip force over 2 L, the work bound of every feature that loads the scene (a loading protocol, a
    confining pressure: their ``work_bound``), and a floor of everything moving at 0.1 m/s (so that a
    load-free scene still has a bound). Energy is dissipated, never created: a physical run stays far
    below; an explicit blow-up grows exponentially past it.
    """
    mass = c["n_core"] * c["core_node_mass"] + c["n_beads"] * c["bead_mass"]
    g = math.sqrt(sum(x * x for x in c["gravity"]))
    reach = c["core_length"] + (c["sleeve_outer_radius"] if c["sleeve"] else c["core_radius"])
    work = mass * g * (reach + 0.5 * g * c["duration"] ** 2)
    work += math.sqrt(sum(x * x for x in c["tip_force"])) * 2.0 * c["core_length"]
    protocol = load.work_bound(c)
    work += protocol
    work += 0.5 * mass * 0.1 ** 2
    for m in c.active_modules():  # a confining pressure's bound (the protocol's is added above)
        if hasattr(m, "work_bound") and m is not load:
            work += m.work_bound(c)
    return work


def derive(c) -> dict:
    work = load_work(c)
    return {"guard_load_work": work, "guard_ke_max": c["guard_ke_factor"] * work}
