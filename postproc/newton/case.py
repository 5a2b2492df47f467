"""Build a Newton problem from a resolved case (``jamrod.case.cases.load_case``).

The Newton rod copies the DEM core's discretisation node for node: ``n_core`` nodes
at x_k = k dx_dem, dx_dem = core_length / (n_core - 1) (``packing.core_positions``),
nodes 0 and 1 held when ``bend`` is on. The clamp is then the midpoint of the first
edge, x = dx_dem / 2, and the free length is (n_core - 1.5) dx_dem (docs/model.md, "Clamp").
The solver's frame has its clamp at the origin, so its positions are shifted by
``offset`` = (dx_dem / 2, 0, 0) into the DEM frame.

Case keys read (every one required: the resolved case holds them all, this module has
no defaults of its own): n_core, core_length, core_radius, core_density,
core_youngs_modulus, bend, dim, gravity, tip_force, ground, ground_y, ground_k, sleeve,
bead_mass, beads_per_node, sleeve_ring_count, features (or vacuum_model), vacuum_gain, vacuum_profile,
vacuum_level, vacuum_level_proximal, vacuum_level_distal, vacuum_boundary_x. With a section
law (``section_problem_from_case``) also the protocol's: load_mode, load_max, load_cycles,
load_rate, load_shape, load_direction, load_hold, load_end, load_initial_range(_m),
load_secant_at, load_pusher_k, tip_force_start, and load_report_at when the case has it.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ..params import has_feature
from .rod import Rod
from .stiffness_law import StiffnessLaw, half_jammed


@dataclass
class CaseProblem:
    """A rod, the keyword arguments of ``solve`` (``solve_protocol``: and its protocol) and the shift
    into the DEM frame."""

    rod: Rod
    kwargs: dict
    offset: np.ndarray
    info: dict = field(default_factory=dict)
    protocol: object = None    # the loading protocol (section-law problems)


def problem_from_case(p: dict, law: StiffnessLaw | None = None, n_nodes: int | None = None,
                      sleeve_mass: bool = True) -> CaseProblem:
    """The Newton problem of a resolved case ``p`` (a mapping of the keys above, SI units).

    ``law``: the effective-stiffness law (default: gain = the case's ``vacuum_gain``,
    exponent 1). ``n_nodes``: override the node count (the free length stays the DEM's).
    ``sleeve_mass``: the core carries the beads' weight (beads_per_node * bead mass per
    node spacing) when the case has a sleeve.
    """
    n_dem = int(p["n_core"])
    dx_dem = float(p["core_length"]) / (n_dem - 1)
    # bend = false (the seed's chain): the DEM pins node 0 only; the solver still holds
    # nodes 0 and 1 (its first bond stays horizontal), a documented difference.
    free_length = (n_dem - 1.5) * dx_dem
    n = int(n_nodes or n_dem)
    rod = Rod.from_material(n, free_length, p["core_radius"], p["core_density"],
                            p["core_youngs_modulus"], dim=int(p["dim"]), bend=bool(p["bend"]))
    offset = np.array([0.5 * dx_dem, 0.0, 0.0])
    sleeve = 0.0
    if sleeve_mass and p["sleeve"]:
        bead_mass = p["bead_mass"]
        # beads_per_node per ring; sleeve_rings may differ from the core's node count
        sleeve = p["beads_per_node"] * bead_mass / dx_dem * p["sleeve_ring_count"] / n_dem
    law = law or StiffnessLaw(gain=float(p["vacuum_gain"]))
    if not has_feature(p, "vacuum") or not p["sleeve"]:
        v_profile, v_desc = 0.0, "none"
    elif p["vacuum_profile"] == "half":
        # boundary at x = fraction * L in the DEM frame, s = x - offset in the solver's
        s_b = p["vacuum_boundary_x"] - offset[0]
        v_profile = half_jammed(p["vacuum_level_proximal"], p["vacuum_level_distal"], 2.0 * s_b)
        v_desc = f"half: {p['vacuum_level_proximal']:g} for s < {s_b:.4g} m, {p['vacuum_level_distal']:g} beyond"
    else:
        v_profile = float(p["vacuum_level"])
        v_desc = f"uniform {v_profile:g}"
    ground_y = p["ground_y"] if p["ground"] else None
    kwargs = {"gravity": tuple(p["gravity"]),
              "tip_force": tuple(p["tip_force"]),
              "sleeve_line_density": sleeve, "v_profile": v_profile, "stiffness_law": law}
    if ground_y is not None:
        kwargs.update(ground=float(ground_y), contact_radius=float(p["core_radius"]),
                      ground_stiffness=float(p["ground_k"]))
    info = {"n_nodes": n, "free_length": free_length, "dx_dem": dx_dem, "EA": float(rod.EA_edge[0]),
            "EI": float(rod.EI_node[0]), "line_density": rod.line_density,
            "sleeve_line_density": sleeve, "vacuum": v_desc, "law": law.to_dict(),
            "ground_y": ground_y}
    return CaseProblem(rod=rod, kwargs=kwargs, offset=offset, info=info)


def section_problem_from_case(p: dict, law, n_nodes: int | None = None, sleeve_mass: bool = True,
                              steps_per_phase: int | None = None) -> CaseProblem:
    """The section-law problem of a resolved case: the rod and loads of ``problem_from_case``, the
    case's loading protocol (``protocol.LoadProtocol.from_case``) and ``law`` (a ``SectionLaw``).

    ``kwargs`` are those of ``section_solver.solve_protocol`` (gravity, v_profile, sleeve mass,
    ground); ``info["protocol"]`` is the protocol, ``info["section_law"]`` the law's summary.
    The law replaces the case's EI (and its stiffness law); EA stays the core's.
    """
    from .protocol import LoadProtocol

    if not p["bend"]:
        raise ValueError("key 'bend' = false: a pure chain has no bending for the section law to carry")
    prob = problem_from_case(p, n_nodes=n_nodes, sleeve_mass=sleeve_mass)
    protocol = LoadProtocol.from_case(p, steps_per_phase=steps_per_phase)
    kwargs = {k: v for k, v in prob.kwargs.items() if k not in ("tip_force", "stiffness_law")}
    info = {k: v for k, v in prob.info.items() if k not in ("law", "EI")}
    info.update(section_law=law.describe(), protocol=asdict(protocol))
    return CaseProblem(rod=prob.rod, kwargs=kwargs, offset=prob.offset, info=info, protocol=protocol)
