"""Case files: the parameters of one scene, read, checked and resolved to SI units.

A case file is TOML in ``cases/`` (``cases/<name>.toml``) with flat keys, one per
parameter, every one with its unit in a comment. ``base = "other_case"`` inherits
another case's values (``cases/defaults.toml`` is the root of every case), so a
case file states only what makes its scene different.

``load_case(name_or_path, overrides)`` returns a ``Case``: a frozen dataclass with one
field per key of ``SCHEMA`` (the inputs) and of ``DERIVED`` (values computed from them,
once), each field's unit and meaning in its metadata (``Case.describe(name)``). The
templates, the runner, the stability check and the Newton solver all read it, by
attribute (``case.n_core``) or as a read-only mapping (``case["n_core"]``). A misspelt
key, a wrong type or a value out of range raises ``UserError`` naming the file, the key
and the problem.
"""
from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, make_dataclass
from pathlib import Path
from typing import Any

from postproc.errors import UserError

from ..paths import CASES_DIR

DEFAULTS = "defaults"

from postproc.names import BEAD_TYPE, CAP_TYPE, CORE_TYPE, GROUND_TYPE, MEMBRANE_TYPE  # noqa: F401  (re-exported)


@dataclass(frozen=True)
class Key:
    """One case-file key: its type, unit, allowed range or choices and meaning."""

    type: str                    # "int" "float" "bool" "str" "vec3"
    unit: str
    doc: str
    min: float | None = None
    max: float | None = None
    choices: tuple = ()
    min_open: bool = False       # min is exclusive


SCHEMA: dict[str, Key] = {
    # identity
    "description": Key("str", "-", "what the scene shows"),
    "dim": Key("int", "-", "2 (x-y plane) or 3", choices=(2, 3)),
    # core
    "n_core": Key("int", "-", "number of core nodes", min=3, max=100000),
    "core_length": Key("float", "m", "core length L", min=0, min_open=True),
    "core_radius": Key("float", "m", "core radius r_c", min=0, min_open=True),
    "core_density": Key("float", "kg/m^3", "core density", min=0, min_open=True),
    "core_youngs_modulus": Key("float", "Pa", "core Young's modulus E", min=0, min_open=True),
    "bend": Key("bool", "-", "core has bending stiffness EI = E pi r^4 / 4 (false: the seed's pure chain)"),
    "core_nodes": Key("str", "-", "spheres: core nodes are free-spinning spheres (nve/sphere, the seed's); sections: they are the rod's cross-sections (fix chain/kelvinvoigt sections yes): contact torques bend the rod and the nodes spin with its bending rate, so beads grip the surface instead of rolling on it (membrane scenes)", choices=("spheres", "sections")),
    "bond_damping": Key("float", "N s/m", "axial dashpot c_bond of each bond", min=0),
    "bend_damping": Key("float", "N m^2 s", "bending dashpot cbend", min=0),
    "viscous_damping": Key("float", "N s/m", "global viscous drag on every free particle (fix viscous); 0 = none", min=0),
    "local_damping": Key("float", "-", "Cundall's local damping on every free particle (fix damping/local): each force "
                         "component reduced by this fraction of itself against the motion; 0 = none", min=0, max=0.99),
    # sleeve
    "sleeve": Key("bool", "-", "the scene has a bead sleeve"),
    "bead_radius": Key("float", "m", "bead radius", min=0, min_open=True),
    "bead_density": Key("float", "kg/m^3", "bead density", min=0, min_open=True),
    "beads_per_node": Key("int", "-", "beads placed around each core node", min=1, max=64),
    "sleeve_gap": Key("float", "m", "clearance between core surface and innermost bead surface", min=0),
    "sleeve_outer_beads": Key("float", "bead radii", "outer radius of the sleeve = r_c + this x r_bead", min=2),
    "packing_seed": Key("int", "-", "seed of the bead packing's random jitter", min=0),
    "sleeve_packing": Key("str", "-", "rings: beads_per_node beads on a ring around each node (jamrod/case/packing.py, "
                          "the seed's); random: a random multi-layer packing of the annulus at packing_solid_fraction "
                          "(jamrod/case/bag_packing.py, read from a data file; 3-D; a bag scene is always random)",
                          choices=("rings", "random")),
    "packing_jitter": Key("float", "-", "jitter of bead positions around their nominal ring sites (0 = exact rings, 1 = full cell)", min=0, max=1),
    # contacts
    "contact_k_base": Key("float", "N/m", "normal contact stiffness at v = 0 (bead-bead and bead-core)", min=0, min_open=True),
    "contact_damping_normal": Key("float", "N s/m", "normal dashpot (absolute)", min=0),
    "contact_damping_tangential": Key("float", "N s/m", "tangential dashpot (absolute), capped by Coulomb", min=0),
    "friction": Key("float", "-", "Coulomb friction coefficient", min=0),
    "contact_tangential": Key("str", "-", "tangential law of the pair: no_history (viscous, capped by Coulomb: no static friction) or history (tangential spring kt = k_base, capped by Coulomb: static friction; needs vacuum_model membrane or none)", choices=("no_history", "history")),
    # how beads touch the core, and the contact law (docs/core_contact.md, "Scenes")
    "core_surface": Key("str", "-", "spheres: beads touch the core's node spheres through the pair style (the seed's); "
                        "smooth: fix core/contact on the capsule of radius r_c around the core's centreline (no "
                        "grooves between nodes; node spheres excluded from the pair)", choices=("spheres", "smooth")),
    "contact_law": Key("str", "-", "hooke: hooke/stiffness with k_base and absolute dashpots (the seed scenes; fix "
                       "vacuum/contact corrects it); hertz: Hertz-Mindlin from each body's materials (Young's "
                       "modulus, Poisson ratio, restitution, friction)", choices=("hooke", "hertz")),
    # materials per body (contact_law = "hertz"; friction also for hooke)
    "bead_youngs_modulus": Key("float", "Pa", "bead Young's modulus (Hertz contacts)", min=0, min_open=True),
    "bead_poisson_ratio": Key("float", "-", "bead Poisson ratio", min=0, max=0.5),
    "bead_restitution": Key("float", "-", "bead coefficient of restitution", min=0, max=1, min_open=True),
    "core_poisson_ratio": Key("float", "-", "core Poisson ratio (its Young's modulus is core_youngs_modulus)",
                              min=0, max=0.5),
    "core_restitution": Key("float", "-", "core coefficient of restitution", min=0, max=1, min_open=True),
    "core_friction": Key("float", "-", "Coulomb friction coefficient of a bead on the core (hertz; hooke uses friction "
                         "for every pair)", min=0),
    "ground_youngs_modulus": Key("float", "Pa", "ground Young's modulus (Hertz contacts)", min=0, min_open=True),
    "ground_poisson_ratio": Key("float", "-", "ground Poisson ratio", min=0, max=0.5),
    "ground_restitution": Key("float", "-", "ground coefficient of restitution", min=0, max=1, min_open=True),
    "contact_force_scale": Key("float", "-", "hertz: the stability estimate takes contacts at this x the largest "
                               "steady contact load (membrane pressure on a bead, its weight, the tip load)", min=1),
    # ground
    "ground": Key("bool", "-", "the scene has a ground plane y = ground_y"),
    "ground_y": Key("float", "m", "ground plane height"),
    "ground_k": Key("float", "N/m", "ground normal stiffness (not vacuum-scaled)", min=0, min_open=True),
    "ground_damping_normal": Key("float", "N s/m", "ground normal dashpot (absolute)", min=0),
    "ground_damping_tangential": Key("float", "N s/m", "ground tangential dashpot (absolute)", min=0),
    "ground_friction": Key("float", "-", "ground Coulomb friction coefficient", min=0),
    # loads
    "gravity": Key("vec3", "m/s^2", "gravitational acceleration"),
    "tip_force": Key("vec3", "N", "constant force on the tip node"),
    "tip_force_start": Key("float", "s", "the tip force is applied from this time on (0: from the start)", min=0),
    "tip_force_ramp": Key("float", "s", "the tip force ramps linearly to full over this time after tip_force_start", min=0),
    "tip_force_delta": Key("vec3", "N", "extra tip force of the second run of a k_eff pair (sweeps)"),
    # loading protocol (jamrod.case.loading, docs/loading.md)
    "load_mode": Key("str", "-", "force: a dead tip load in cycles; displacement: a stiff pusher driven at load_rate",
                     choices=("force", "displacement")),
    "load_max": Key("float", "N or m", "peak load (force) or pusher travel (displacement) of every cycle; 0 with "
                    "load_mode force: the constant tip_force probe", min=0),
    "load_rate": Key("float", "N/s or m/s", "loading and unloading rate", min=0, min_open=True),
    "load_cycles": Key("int", "-", "load -> unload cycles (the first loads, the others reload)", min=1, max=1000),
    "load_shape": Key("str", "-", "cosine: (1 - cos(pi s)) / 2 within each phase (mean rate load_rate, zero rate at "
                      "the reversals); triangle: constant rate", choices=("cosine", "triangle")),
    "load_direction": Key("vec3", "-", "direction of the load and of the measured deflection (normalised)"),
    "load_hold": Key("float", "s", "rest at zero load after the last unloading", min=0),
    "load_end": Key("str", "-", "release: the run goes through every cycle and the hold; peak: it ends at the first "
                    "loading's peak (k0, k_sec and yield only; needs load_cycles = 1, load_hold = 0)",
                    choices=("release", "peak")),
    "load_initial_range": Key("float", "m", "deflection up to which the initial stiffness is fitted (from a tenth of "
                              "it); 0 = 2 % of the core's free length", min=0),
    "load_secant_at": Key("float", "m", "deflection of the secant stiffness; 0 = half the first loading's peak", min=0),
    "load_pusher_stiffness": Key("float", "-", "displacement control: pusher spring = this x 3 EI / L^3 of the bare core",
                                 min=0, min_open=True),
    "load_ke_bound": Key("float", "-", "quasi-static bound: kinetic energy / work of the load", min=0, min_open=True),
    # vacuum
    "vacuum_model": Key("str", "-", "contact: fix vacuum/contact (stiffness scaling); membrane: fix vacuum/membrane (confining pressure); both; bag: a sealed elastic skin with end caps around a multi-layer packing (fix membrane/bag, docs/bag.md); none: no vacuum fix", choices=("contact", "membrane", "both", "bag", "none")),
    "vacuum_gain": Key("float", "-", "gamma in k(v) = k_base (1 + gamma v)", min=0),
    "vacuum_profile": Key("str", "-", "uniform: one level; half: proximal/distal levels", choices=("uniform", "half")),
    "vacuum_level": Key("float", "-", "uniform vacuum level v", min=0, max=1),
    "vacuum_level_proximal": Key("float", "-", "level of beads with x < boundary (half profile)", min=0, max=1),
    "vacuum_level_distal": Key("float", "-", "level of beads with x >= boundary (half profile)", min=0, max=1),
    "vacuum_boundary_fraction": Key("float", "-", "proximal/distal boundary as a fraction of L", min=0, max=1),
    "vacuum_mix": Key("str", "-", "level of a contact from its pair's levels", choices=("max", "mean", "min")),
    "vacuum_tag": Key("str", "-", "static: a bead keeps the level of its start position; dynamic: of its current one", choices=("static", "dynamic")),
    "vacuum_ramp_time": Key("float", "s", "levels ramp linearly from 0 over this time; 0 = applied at t = 0", min=0),
    "vacuum_safety": Key("float", "-", "fix vacuum/contact refuses dt above this fraction of the contact's critical step", min=0, max=1, min_open=True),
    # membrane (fix vacuum/membrane, vacuum_model = "membrane" or "both"; docs/membrane.md)
    "membrane_radius": Key("float", "m", "membrane tube radius R_m around the core centreline; 0 = the sleeve's outer radius", min=0),
    "membrane_pressure": Key("float", "Pa", "vacuum pressure p_max at level 1 (p = v p_max on each outer bead's pi r^2)", min=0),
    "membrane_kwall": Key("float", "N/m", "membrane radial penalty stiffness", min=0, min_open=True),
    "membrane_cwall": Key("float", "N s/m", "membrane radial dashpot", min=0),
    "membrane_band": Key("float", "m", "drape depth H: beads whose outer surface is within H of R_m carry the pressure", min=0),
    "membrane_chambers": Key("bool", "-", "half profile: a septum at the boundary x = vacuum_boundary_x splits the sleeve into separate proximal/distal chambers (fix vacuum/membrane septum; needs vacuum_profile half)"),
    # sealed bag (fix membrane/bag, vacuum_model = "bag"; docs/bag.md)
    "skin_thickness": Key("float", "m", "skin (bag membrane) thickness t", min=0, min_open=True),
    "skin_youngs_modulus": Key("float", "Pa", "skin Young's modulus E_m (in-plane elasticity and bead contacts)",
                               min=0, min_open=True),
    "skin_poisson_ratio": Key("float", "-", "skin Poisson ratio", min=0, max=0.5),
    "skin_density": Key("float", "kg/m^3", "skin density (node mass = rho t x its share of the skin's area)",
                        min=0, min_open=True),
    "skin_friction": Key("float", "-", "Coulomb friction coefficient of a bead on the skin", min=0),
    "skin_restitution": Key("float", "-", "skin coefficient of restitution", min=0, max=1, min_open=True),
    "cap_youngs_modulus": Key("float", "Pa", "Young's modulus of the bag's rigid end caps (their bead contacts)",
                              min=0, min_open=True),
    "cap_poisson_ratio": Key("float", "-", "end caps' Poisson ratio", min=0, max=0.5),
    "cap_friction": Key("float", "-", "Coulomb friction coefficient of a bead on an end cap", min=0),
    "cap_restitution": Key("float", "-", "end caps' coefficient of restitution", min=0, max=1, min_open=True),
    "skin_node_spacing": Key("float", "m", "edge length of the skin's triangles; 0 = the bead radius", min=0),
    "bead_size_spread": Key("float", "-", "bead radii uniform in r_b (1 +- this) (bag packing)", min=0, max=0.5),
    "packing_solid_fraction": Key("float", "-", "bag packing: bead volume / annulus volume as packed (before the "
                                  "vacuum compacts it)", min=0.05, max=0.62),
    # run
    "dt": Key("float", "s", "time step", min=0, min_open=True),
    "duration": Key("float", "s", "simulated time T; with a loading protocol (load_max > 0) it is set to "
                    "tip_force_start + 2 load_cycles load_max / load_rate + load_hold (load_end = 'peak': "
                    "tip_force_start + load_max / load_rate)", min=0, min_open=True),
    "dump_interval": Key("float", "s", "simulated time between dump frames", min=0, min_open=True),
    "thermo_count": Key("int", "-", "number of thermo lines over the run (progress and energies)", min=1, max=100000),
    "restart_interval": Key("float", "s", "simulated time between LIGGGHTS restart files restart.<step> (`jamrod run "
                            "--resume` continues from the last one); 0 = none", min=0),
    "vtk": Key("bool", "-", "also write ParaView VTK files (dump custom/vtk)"),
    "stability_safety": Key("float", "-", "jamrod refuses dt above this fraction of the estimated critical step", min=0, max=1, min_open=True),
    "rotation": Key("bool", "-", "particles rotate (fix nve/sphere); false: translation only (fix nve), torques ignored"),
    "sleeve_rings": Key("int", "-", "bead rings along the core, beads_per_node each; 0 = one ring per core node", min=0, max=100000),
    "fidelity": Key("str", "-", "custom: the case's dt and n_core; fast | balanced | accurate: preset n_core and dt "
                    "(a fraction of the scene's critical step), see FIDELITY_PRESETS and docs/tradeoff.md",
                    choices=("custom", "fast", "balanced", "accurate")),
    "guard": Key("bool", "-", "fix guard/blowup stops a run that blows up (non-finite state, kinetic energy, overlap)"),
    "guard_every": Key("int", "-", "steps between blow-up checks", min=1, max=1000000),
    "guard_ke_factor": Key("float", "-", "kinetic-energy bound = this x the work the loads can do (guard_ke_max, J)", min=0, min_open=True),
    "guard_overlap_max": Key("float", "-", "largest allowed overlap over the smaller radius", min=0, min_open=True),
    "keff_window": Key("float", "-", "fraction of the run at its end averaged for tip_y_mean_last", min=0, max=1, min_open=True),
    # settle criterion (fix settle/stop, docs/runs.md "Stopping when settled"): on when any bound is > 0
    "settle_ke_max": Key("float", "J", "settled (with the other bounds given) when the free particles' kinetic energy (translational + "
                         "rotational) is at most this; 0 = not a criterion", min=0),
    "settle_ke_rotation": Key("bool", "-", "settle_ke_max's energy includes the beads' spin (false: translation only; a "
                              "bead's spin about its contact normal is undamped, no twisting friction)"),
    "settle_ratio_max": Key("float", "-", "settled (with the other bounds given) when the unbalanced force ratio sum |F_i| / sum (|P_i| + |F_i - P_i|) "
                            "(F net force, P the pair style's) is at most this; 0 = not a criterion", min=0, max=1),
    "settle_tip_speed_max": Key("float", "m/s", "settled (with the other bounds given) when the tip node's speed is at most this; 0 = not a criterion",
                                min=0),
    "settle_every": Key("int", "-", "steps between settle checks", min=1, max=1000000),
    "settle_window": Key("int", "-", "consecutive passing checks that make the run settled", min=1, max=1000000),
    "settle_after": Key("float", "s", "checks count from this time on; 0 = the end of the loads' ramps (vacuum ramp, "
                        "tip force ramp, loading protocol)", min=0),
    "settle_action": Key("str", "-", "stop: the run ends at the settling step (run_style verlet/settle); note: it "
                         "is only recorded (log line, fix output)", choices=("stop", "note")),
}

META_KEYS = {"base"}


def case_path(name_or_path: str | Path) -> Path:
    """cases/<name>.toml for a bare name, else the path itself; UserError if missing."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.parent != Path("."):
        path = p
    else:
        path = CASES_DIR / f"{p}.toml"
    if not path.is_file():
        known = ", ".join(sorted(list_cases())) or "none"
        raise UserError(f"case file {path} not found (cases in {CASES_DIR}: {known})")
    return path


def list_cases(cases_dir: Path = CASES_DIR) -> list[str]:
    """Names of the case files in cases/ (sweep files and defaults excluded)."""
    names = []
    for p in sorted(Path(cases_dir).glob("*.toml")):
        if p.stem == DEFAULTS:
            continue
        try:
            data = tomllib.loads(p.read_text())
        except (tomllib.TOMLDecodeError, OSError):
            names.append(p.stem)
            continue
        if "sweep" not in data:
            names.append(p.stem)
    return names


def _read_toml(path: Path) -> dict:
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{path}: not valid TOML: {exc}") from None


def _check(path: Path | str, key: str, value: Any) -> Any:
    """The value converted to its schema type; UserError naming file and key otherwise."""
    if key not in SCHEMA:
        close = [k for k in SCHEMA if k.split("_")[0] == key.split("_")[0]][:6]
        hint = f" (similar keys: {', '.join(close)})" if close else ""
        raise UserError(f"{path}: unknown key '{key}'{hint}")
    spec = SCHEMA[key]
    where = f"{path}: key '{key}'"
    t = spec.type
    if t == "bool":
        if not isinstance(value, bool):
            raise UserError(f"{where} must be true or false, got {value!r}")
        return value
    if t == "str":
        if not isinstance(value, str):
            raise UserError(f"{where} must be a string, got {value!r}")
    elif t == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise UserError(f"{where} must be an integer, got {value!r}")
    elif t == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise UserError(f"{where} must be a number ({spec.unit}), got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise UserError(f"{where} must be finite, got {value!r}")
    elif t == "vec3":
        if (not isinstance(value, (list, tuple)) or len(value) != 3
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            raise UserError(f"{where} must be a list of 3 numbers ({spec.unit}), got {value!r}")
        return [float(v) for v in value]
    if spec.choices and value not in spec.choices:
        raise UserError(f"{where} must be one of {', '.join(map(str, spec.choices))}, got {value!r}")
    if spec.min is not None and (value < spec.min or (spec.min_open and value == spec.min)):
        op = ">" if spec.min_open else ">="
        raise UserError(f"{where} = {value!r} out of range: must be {op} {spec.min} ({spec.unit})")
    if spec.max is not None and value > spec.max:
        raise UserError(f"{where} = {value!r} out of range: must be <= {spec.max} ({spec.unit})")
    return value


def _load_chain(path: Path, seen: tuple = ()) -> dict:
    """The file's values over its base's (recursively), checked key by key."""
    if path.resolve() in seen:
        raise UserError(f"{path}: 'base' chain loops back onto itself")
    data = _read_toml(path)
    base = data.pop("base", None if path.stem == DEFAULTS else DEFAULTS)
    if "sweep" in data:
        raise UserError(f"{path} is a sweep file, not a case: run it with `jamrod sweep {path.stem}`")
    values = {}
    if base is not None:
        if not isinstance(base, str):
            raise UserError(f"{path}: key 'base' must be a case name, got {base!r}")
        base_path = path.parent / f"{base}.toml"
        if not base_path.is_file():
            raise UserError(f"{path}: key 'base' names {base_path}, which does not exist")
        values.update(_load_chain(base_path, seen + (path.resolve(),)))
    for key, value in data.items():
        if isinstance(value, dict):
            raise UserError(f"{path}: table [{key}] not allowed: case files use flat keys")
        values[key] = _check(path, key, value)
    return values


def parse_override(text: str) -> tuple[str, Any]:
    """'key=value' (value in TOML syntax, bare words taken as strings) -> (key, value)."""
    if "=" not in text:
        raise UserError(f"--set {text!r}: expected key=value")
    key, raw = (s.strip() for s in text.split("=", 1))
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


# Values computed from the inputs, once, by ``_derive`` (never set in a case file).
DERIVED: dict[str, Key] = {
    "case": Key("str", "-", "case name: the case file's stem"),
    "source": Key("str", "-", "path of the case file"),
    "overrides": Key("dict", "-", "the --set values applied over the file's"),
    "sleeve_ring_count": Key("int", "-", "bead rings along the core (sleeve_rings, or n_core when 0)"),
    "rest_length": Key("float", "m", "rest spacing dx = L / (n_core - 1)"),
    "core_area": Key("float", "m^2", "core cross-section A = pi r_c^2"),
    "kbond": Key("float", "N/m", "axial bond stiffness E A / dx"),
    "bend_EI": Key("float", "N m^2", "bending stiffness E pi r_c^4 / 4 (0 when bend is false)"),
    "core_node_mass": Key("float", "kg", "lumped node mass rho A dx"),
    "bead_mass": Key("float", "kg", "bead mass rho 4/3 pi r^3 (a sphere in 2-D too)"),
    "n_beads": Key("int", "-", "number of beads"),
    "sleeve_inner_radius": Key("float?", "m", "annulus inner radius r_c + sleeve_gap (None without a sleeve)"),
    "sleeve_outer_radius": Key("float?", "m", "annulus outer radius r_c + sleeve_outer_beads r_b (None without a sleeve)"),
    "membrane_work_bound": Key("float", "J", "bound of the membrane pressure's work (0 without a membrane)"),
    "vacuum_level_max": Key("float", "-", "highest vacuum level of the scene"),
    "vacuum_boundary_x": Key("float", "m", "proximal/distal boundary x = vacuum_boundary_fraction L"),
    "steps": Key("int", "-", "time steps: duration / dt"),
    "dump_every": Key("int", "-", "steps between dump frames"),
    "thermo_every": Key("int", "-", "steps between thermo lines"),
    "restart_every": Key("int", "-", "steps between restart files (0: none)"),
    "clamped_ids": Key("list", "-", "atom IDs held by the clamp (1 and 2 with bending, else 1)"),
    "tip_id": Key("int", "-", "atom ID of the tip node (n_core)"),
    "guard_load_work": Key("float", "J", "upper bound of the work the loads can do (_guard_load_work)"),
    "guard_ke_max": Key("float", "J", "fix guard/blowup's kinetic-energy bound: guard_ke_factor x guard_load_work"),
    "fidelity_preset": Key("dict?", "-", "the preset's n_core, dt fraction and resulting dt (None for custom)"),
    "settle": Key("bool", "-", "the deck has fix settle/stop (settle_ke_max, settle_ratio_max or settle_tip_speed_max "
                  "> 0)"),
    "settle_after_time": Key("float", "s", "time the settle checks count from: settle_after, or when 0 the end of the "
                             "loads' ramps (_settle_after_time)"),
    "material_youngs_modulus": Key("list", "Pa", "Young's modulus per type (core, bead, ground; skin and cap nodes in a bag scene)"),
    "material_poisson_ratio": Key("list", "-", "Poisson ratio per type (core, bead, ground; skin and cap nodes in a bag scene)"),
    "material_restitution": Key("list", "-", "restitution per type pair (3x3, 5x5 in a bag scene): the softer body's "
                                "(_derive_materials)"),
    "material_friction": Key("list", "-", "Coulomb coefficient per type pair (3x3, 5x5 in a bag scene; hertz decks)"),
    "skin_radius": Key("float?", "m", "bag: radius of the skin's node centres (membrane_radius, or the sleeve's outer "
                       "radius + the node radius); None without a bag"),
    "skin_node_radius": Key("float?", "m", "bag: contact radius of a bag node, half the node spacing; None without a bag"),
    "n_membrane_nodes": Key("int", "-", "bag: nodes of the skin and its caps (0 without a bag)"),
    "bag_skin_ids": Key("list?", "-", "bag: first and last atom ID of the skin's free nodes"),
    "bag_base_ids": Key("list?", "-", "bag: first and last atom ID of the base cap's nodes (held with the clamp)"),
    "bag_cap_ids": Key("list?", "-", "bag: first and last atom ID of the tip cap's nodes (carried by the core's tip)"),
    "load_protocol": Key("bool", "-", "the tip follows the load -> unload cycles (load_max > 0)"),
    "load_unit_direction": Key("list", "-", "load_direction normalised"),
    "load_phase_time": Key("float?", "s", "duration of one load or unload phase, load_max / load_rate"),
    "load_pusher_k": Key("float?", "N/m", "the pusher's spring (displacement control)"),
    "load_end_time": Key("float?", "s", "end of the last unloading, tip_force_start + 2 cycles x phase time (load_end "
                         "= 'peak': of the first loading, tip_force_start + phase time)"),
    "load_initial_range_m": Key("float?", "m", "the initial stiffness's deflection range d0 (load_initial_range, or "
                                "2 % of the free length)"),
}

_PY_TYPES = {"int": int, "float": float, "bool": bool, "str": str, "vec3": list, "dict": dict, "list": list,
             "float?": float | None, "dict?": dict | None, "list?": list | None}


class _CaseMapping(Mapping):
    """Read-only mapping access to a Case's fields (templates and dict-style readers)."""

    def __getitem__(self, key):
        if key not in self.__dataclass_fields__:
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self):
        return iter(self.__dataclass_fields__)

    def __len__(self):
        return len(self.__dataclass_fields__)

    @classmethod
    def describe(cls, name: str) -> str:
        """'meaning (unit)' of field ``name``."""
        meta = cls.__dataclass_fields__[name].metadata
        return f"{meta['doc']} ({meta['unit']})"


Case = make_dataclass(
    "Case",
    [(name, _PY_TYPES[key.type], field(metadata={"unit": key.unit, "doc": key.doc, "derived": name in DERIVED}))
     for name, key in {**SCHEMA, **DERIVED}.items()],
    bases=(_CaseMapping,), frozen=True, eq=False,
    namespace={"__doc__": "A resolved case: every input of SCHEMA and every derived value of DERIVED, SI units."},
)
Case.__module__ = __name__  # importable by name, so sweeps can pickle it to worker processes


def load_case(name_or_path: str | Path, overrides: dict | None = None) -> Case:
    """Read, check and resolve a case: a frozen ``Case`` in SI units.

    ``overrides`` ({key: value}, e.g. from ``--set``) are checked like file values
    and win over them. Raises UserError naming the file and key for an unknown
    key, a wrong type, a value out of range or an inconsistent combination.
    """
    path = case_path(name_or_path)
    values = _load_chain(path)
    for key, value in (overrides or {}).items():
        values[key] = _check("--set", key, value)
    missing = [k for k in SCHEMA if k not in values]
    if missing:
        raise UserError(f"{path}: missing keys {', '.join(missing)} (and not in {DEFAULTS}.toml)")
    values.update(case=path.stem, source=str(path), overrides=dict(overrides or {}))
    if values["fidelity"] != "custom":
        values = _apply_fidelity(values, path)
    return Case(**_derive(values, path), fidelity_preset=values.get("fidelity_preset"))


# Fidelity presets (docs/tradeoff.md, measured by studies/tradeoff.py): core nodes and the
# time step as a fraction of the scene's critical step (jamrod.case.stability, the smallest of
# contact, ground and chain limits), so a preset stays stable whatever the stiffnesses.
# The sleeve is kept: its rings stay those of the case (sleeve_rings = the case's n_core).
# Measured (docs/tradeoff.md): below the refusal limit the time step hardly matters (errors of
# dt = 0.025 .. 0.495 dt_crit at 81 nodes are within the sleeve's chaotic noise floor); the core
# discretisation does. At 81 nodes the chain's limit is ~10x below the 21-node one, so balanced's
# dt (1.2e-5 s) is smaller than fast's (4.8e-5 s) although its fraction is larger.
FIDELITY_PRESETS: dict[str, dict] = {
    "fast": {"n_core": 41, "dt_fraction": 0.25},
    "balanced": {"n_core": 81, "dt_fraction": 0.495},
    "accurate": {"n_core": 81, "dt_fraction": 0.025},   # the study's reference setting
}


def _apply_fidelity(values: dict, path: Path) -> dict:
    """The inputs with n_core and dt of the preset named by values['fidelity'] (dt = fraction x dt_crit)."""
    from . import stability  # late: stability reads resolved cases

    name = values["fidelity"]
    clash = [k for k in ("dt", "n_core") if k in values["overrides"]]
    if clash:
        raise UserError(f"--set {', '.join(clash)}: fidelity = {name!r} sets dt and n_core itself; "
                        f"use fidelity = \"custom\" to choose them")
    preset = FIDELITY_PRESETS[name]
    out = dict(values, n_core=preset["n_core"], sleeve_rings=values["sleeve_rings"] or values["n_core"])
    # never above 0.99 x the refusal thresholds (jamrod's and fix vacuum/contact's): rounding of the
    # deck's numbers must not tip a preset over its own limit
    fraction = min(preset["dt_fraction"], 0.99 * out["stability_safety"], 0.99 * out["vacuum_safety"])
    at_preset_nodes = Case(**_derive(out, path), fidelity_preset=None)
    out["dt"] = fraction * stability.assess(at_preset_nodes).dt_crit
    out["fidelity_preset"] = dict(preset, dt=out["dt"], dt_fraction_used=fraction)
    return out


def _derive(values: dict, path: Path) -> dict:
    """Inputs (membrane_radius and ground_y resolved) plus every DERIVED value but fidelity_preset.

    Checks the cross-key consistency; a pure function of ``values``.
    """
    p = {k: values[k] for k in SCHEMA}
    p.update(case=values["case"], source=values["source"], overrides=values["overrides"])
    p["sleeve_ring_count"] = p["sleeve_rings"] or p["n_core"]
    n = p["n_core"]
    L = p["core_length"]
    rc = p["core_radius"]
    dx = L / (n - 1)
    area = math.pi * rc ** 2
    p["rest_length"] = dx
    p["core_area"] = area
    p["kbond"] = p["core_youngs_modulus"] * area / dx
    p["bend_EI"] = p["core_youngs_modulus"] * math.pi * rc ** 4 / 4 if p["bend"] else 0.0
    # Lumped node mass: the rod's mass per node spacing (the seed's m_i = rho A dx).
    p["core_node_mass"] = p["core_density"] * area * dx
    rb = p["bead_radius"]
    # A bead has its physical (sphere) mass in 2-D as well as in 3-D.
    p["bead_mass"] = p["bead_density"] * 4.0 / 3.0 * math.pi * rb ** 3
    if p["vacuum_model"] == "bag":
        p["sleeve_packing"] = "random"
    if p["sleeve"]:
        p["n_beads"] = p["sleeve_ring_count"] * p["beads_per_node"]
        p["sleeve_inner_radius"] = rc + p["sleeve_gap"]
        p["sleeve_outer_radius"] = rc + p["sleeve_outer_beads"] * rb
        if p["sleeve_outer_radius"] - p["sleeve_inner_radius"] < 2 * rb:
            raise UserError(f"{path}: keys 'sleeve_gap'/'sleeve_outer_beads': the annulus "
                            f"({p['sleeve_inner_radius']:.4g} to {p['sleeve_outer_radius']:.4g} m) "
                            f"is thinner than a bead diameter {2 * rb:.4g} m")
    else:
        p["n_beads"] = 0
        p["sleeve_inner_radius"] = p["sleeve_outer_radius"] = None
        if p["vacuum_model"] != "none":
            raise UserError(f"{path}: key 'vacuum_model' = {p['vacuum_model']!r} needs a sleeve "
                            f"(sleeve = false): set vacuum_model = \"none\"")
    if p["sleeve_packing"] == "random" and p["vacuum_model"] != "bag":
        from . import bag  # late: the packer imports numpy and scipy
        bag.derive_random_sleeve(p, path)
    p["membrane_work_bound"] = 0.0
    p.update(skin_radius=None, skin_node_radius=None, n_membrane_nodes=0, bag_skin_ids=None, bag_base_ids=None,
             bag_cap_ids=None)
    if p["vacuum_model"] in ("membrane", "both"):
        _derive_membrane(p, path)
    if p["vacuum_model"] == "bag":
        from . import bag  # late: the bag's geometry imports numpy and scipy
        bag.derive(p, path)
    p.update(_derive_materials(p, path))
    if p["contact_tangential"] == "history" and p["vacuum_model"] in ("contact", "both"):
        raise UserError(f"{path}: key 'contact_tangential' = 'history' with vacuum_model = {p['vacuum_model']!r}: "
                        f"fix vacuum/contact corrects a no_history pair only (use 'membrane' or 'no_history')")
    if p["vacuum_model"] == "none":
        levels = [0.0]
    elif p["vacuum_profile"] == "uniform":
        levels = [p["vacuum_level"]]
    else:
        levels = [p["vacuum_level_proximal"], p["vacuum_level_distal"]]
    p["vacuum_level_max"] = max(levels)
    p.setdefault("vacuum_boundary_x", p["vacuum_boundary_fraction"] * L)  # a bag's septum: bag.derive snaps it to a node
    if p["load_max"] > 0:  # the protocol sets the run's length: the cycles, then the hold at zero load
        if "duration" in p["overrides"]:
            raise UserError(f"--set duration: with a loading protocol (load_max > 0) the run lasts tip_force_start + "
                            f"2 load_cycles load_max / load_rate + load_hold (load_end = 'peak': tip_force_start + "
                            f"load_max / load_rate); change those instead")
        p["duration"] = _protocol_end(p) + p["load_hold"]
    steps = round(p["duration"] / p["dt"])
    if steps < 1:
        raise UserError(f"{path}: keys 'duration'/'dt': duration {p['duration']} s is shorter than one step")
    p["steps"] = steps
    p.update(_derive_loading(p, path))
    p["dump_every"] = max(1, round(p["dump_interval"] / p["dt"]))
    p["thermo_every"] = max(1, steps // p["thermo_count"])
    if p["vacuum_model"] == "bag":  # a thermo row at every dump frame: the bag's analysis pairs the two (bag_analysis.py)
        p["thermo_every"] = max(d for d in range(1, min(p["thermo_every"], p["dump_every"]) + 1)
                                if p["dump_every"] % d == 0)
    p["restart_every"] = max(1, round(p["restart_interval"] / p["dt"])) if p["restart_interval"] > 0 else 0
    p["clamped_ids"] = [1, 2] if p["bend"] else [1]
    p["tip_id"] = n
    if p["dim"] == 2:
        for key in ("gravity", "tip_force", "tip_force_delta"):
            if p[key][2] != 0.0:
                raise UserError(f"{path}: key '{key}' has a z component {p[key][2]} in a 2-D case")
    if not p["ground"]:
        p["ground_y"] = None
    p["guard_load_work"] = _guard_load_work(p)
    p["guard_ke_max"] = p["guard_ke_factor"] * p["guard_load_work"]
    p.update(_derive_settle(p, path))
    return p


def _derive_settle(p: dict, path: Path) -> dict:
    """settle (on or off), settle_after_time, and their check against the run's length.

    settle_after = 0 counts from the end of the last ramp of a load: the vacuum levels'
    (vacuum_ramp_time), the tip force's (tip_force_start + tip_force_ramp, when there is a tip
    force) and the loading protocol's last unloading (load_end_time): before then the scene is
    still being loaded, and a slow ramp can look settled.
    """
    on = p["settle_ke_max"] > 0 or p["settle_ratio_max"] > 0 or p["settle_tip_speed_max"] > 0
    after = p["settle_after"]
    if after == 0.0:
        ends = [0.0]
        if p["vacuum_model"] != "none":
            ends.append(p["vacuum_ramp_time"])
        if any(c != 0.0 for c in p["tip_force"]):
            ends.append(p["tip_force_start"] + p["tip_force_ramp"])
        if p["load_protocol"]:
            ends.append(p["load_end_time"])
        after = max(ends)
    if on and after >= p["duration"]:
        raise UserError(f"{path}: key 'settle_after': the settle checks would count from {after:g} s, at or after the "
                        f"run's end ({p['duration']:g} s): the run can never settle")
    return {"settle": on, "settle_after_time": after}


def _derive_materials(p: dict, path: Path) -> dict:
    """Per-type material lists and pair matrices (types core, bead, ground; skin and cap nodes in a bag scene)
    and the contact keys' checks.

    Restitution of a pair: that of the softer body (lower Young's modulus; the mean of the two when
    equal): the softer body takes most of the contact's strain energy, so its losses set the
    rebound, as its modulus sets the stiffness. Friction is a property of the pair of surfaces:
    bead-bead ``friction``, bead-core ``core_friction``, anything on the ground ``ground_friction``.
    """
    if p["contact_law"] == "hertz" and p["vacuum_model"] in ("contact", "both"):
        raise UserError(f"{path}: key 'contact_law' = 'hertz' with vacuum_model = {p['vacuum_model']!r}: fix "
                        f"vacuum/contact scales a hooke/stiffness pair only (use contact_law = 'hooke', or "
                        f"vacuum_model 'membrane' or 'none')")
    if p["core_surface"] == "smooth":
        if not p["sleeve"]:
            raise UserError(f"{path}: key 'core_surface' = 'smooth' needs a sleeve (sleeve = false): there are no "
                            f"beads to touch the core")
        if p["vacuum_model"] in ("contact", "both"):
            raise UserError(f"{path}: key 'core_surface' = 'smooth' with vacuum_model = {p['vacuum_model']!r}: fix "
                            f"vacuum/contact does not scale fix core/contact's bead-core contacts (use "
                            f"core_surface = 'spheres', or vacuum_model 'membrane' or 'none')")
    youngs = [p["core_youngs_modulus"], p["bead_youngs_modulus"], p["ground_youngs_modulus"]]
    poisson = [p["core_poisson_ratio"], p["bead_poisson_ratio"], p["ground_poisson_ratio"]]
    rest = [p["core_restitution"], p["bead_restitution"], p["ground_restitution"]]
    mu_g = p["ground_friction"]
    mu = [[p["friction"], p["core_friction"], mu_g], [p["core_friction"], p["friction"], mu_g], [mu_g, mu_g, mu_g]]
    if p["vacuum_model"] == "bag":  # types 4 and 5: the skin's nodes and the end caps' nodes, each its material
        youngs += [p["skin_youngs_modulus"], p["cap_youngs_modulus"]]
        poisson += [p["skin_poisson_ratio"], p["cap_poisson_ratio"]]
        rest += [p["skin_restitution"], p["cap_restitution"]]
        mu = [row + [mu_g, mu_g] for row in mu] + [[mu_g] * 5, [mu_g] * 5]
        mu[1][3] = mu[3][1] = p["skin_friction"]
        mu[1][4] = mu[4][1] = p["cap_friction"]
    n = len(youngs)
    e = [[rest[i] if youngs[i] < youngs[j] else rest[j] if youngs[j] < youngs[i] else 0.5 * (rest[i] + rest[j])
          for j in range(n)] for i in range(n)]
    return {"material_youngs_modulus": youngs, "material_poisson_ratio": poisson,
            "material_restitution": e, "material_friction": mu}


def _protocol_end(p: dict) -> float:
    """End of the last unloading (s): tip_force_start + 2 load_cycles load_max / load_rate; with load_end =
    "peak", the end of the first loading, tip_force_start + load_max / load_rate."""
    phases = 1 if p["load_end"] == "peak" else 2 * p["load_cycles"]
    return p["tip_force_start"] + phases * p["load_max"] / p["load_rate"]


def _derive_loading(p: dict, path: Path) -> dict:
    """The loading protocol's derived values (see DERIVED) and its checks."""
    norm = math.sqrt(sum(c * c for c in p["load_direction"]))
    if norm == 0.0:
        raise UserError(f"{path}: key 'load_direction' = {p['load_direction']} is the zero vector")
    unit = [c / norm for c in p["load_direction"]]
    out = {"load_protocol": p["load_max"] > 0, "load_unit_direction": unit, "load_phase_time": None,
           "load_pusher_k": None, "load_end_time": None,
           "load_initial_range_m": None}
    if p["load_mode"] == "displacement" and p["load_max"] == 0:
        raise UserError(f"{path}: key 'load_max' = 0 with load_mode = 'displacement': give the pusher's travel (m)")
    if not out["load_protocol"]:
        return out
    free_length = (p["n_core"] - 1.5) * p["rest_length"] if p["bend"] else (p["n_core"] - 1) * p["rest_length"]
    if p["load_mode"] == "displacement" and p["load_max"] >= free_length:
        raise UserError(f"{path}: key 'load_max' = {p['load_max']:.4g} m: a tip displacement beyond the segment's "
                        f"free length {free_length:.4g} m")
    if p["dim"] == 2 and unit[2] != 0.0:
        raise UserError(f"{path}: key 'load_direction' has a z component {unit[2]} in a 2-D case")
    if p["vacuum_model"] != "none" and p["tip_force_start"] < p["vacuum_ramp_time"]:
        raise UserError(f"{path}: key 'tip_force_start' = {p['tip_force_start']:g} s: the load starts before the vacuum "
                        f"is pulled (vacuum_ramp_time = {p['vacuum_ramp_time']:g} s)")
    if p["load_end"] == "peak" and (p["load_cycles"] != 1 or p["load_hold"] != 0.0):
        raise UserError(f"{path}: key 'load_end' = 'peak' ends the run at the first loading's peak: set "
                        f"load_cycles = 1 and load_hold = 0.0 (got {p['load_cycles']}, {p['load_hold']:g})")
    if not p["bend"]:
        raise UserError(f"{path}: key 'load_max' > 0 needs bend = true: a pure chain has no static response to load")
    if any(c != 0.0 for c in p["tip_force"]):
        raise UserError(f"{path}: key 'tip_force' = {p['tip_force']} with load_max > 0: the protocol is the tip's "
                        f"load (tip_force, its ramp and tip_force_delta are the constant probe's); set "
                        f"tip_force = [0.0, 0.0, 0.0]")
    phase = p["load_max"] / p["load_rate"]
    out.update(load_phase_time=phase, load_end_time=_protocol_end(p),
               load_initial_range_m=p["load_initial_range"] or 0.02 * free_length)
    if p["load_mode"] == "displacement":
        out["load_pusher_k"] = p["load_pusher_stiffness"] * 3.0 * p["bend_EI"] / free_length ** 3
    return out


def _guard_load_work(p: dict) -> float:
    """An upper bound of the work the loads can do on the particles (J); guard_ke_max = factor x this.

    The loads can give the particles at most: gravity on the whole mass over the
    largest drop of a particle attached to the rod (L + sleeve radius) plus a
    free fall over the run (g T^2 / 2, a bead that leaves the sleeve, no ground),
    the tip force over 2 L, the membrane pressure's work bound, and a floor of
    everything moving at 0.1 m/s (so that a load-free scene still has a bound).
    Energy is dissipated, never created: a physical run stays far below; an
    explicit blow-up grows exponentially past it.
    """
    mass = p["n_core"] * p["core_node_mass"] + p["n_beads"] * p["bead_mass"]
    g = math.sqrt(sum(c * c for c in p["gravity"]))
    reach = p["core_length"] + (p["sleeve_outer_radius"] if p["sleeve"] else p["core_radius"])
    work = mass * g * (reach + 0.5 * g * p["duration"] ** 2)
    work += math.sqrt(sum(c * c for c in p["tip_force"])) * 2.0 * p["core_length"]
    if p["load_protocol"]:  # the cycles' load (force control; the pusher's largest force, displacement control)
        peak = p["load_max"] if p["load_mode"] == "force" else p["load_pusher_k"] * p["load_max"]
        work += p["load_cycles"] * peak * 2.0 * p["core_length"]
    work += 0.5 * mass * 0.1 ** 2
    work += p["membrane_work_bound"]
    return work


def _derive_membrane(p: dict, path: Path) -> None:
    """membrane_radius (0 -> sleeve outer radius), the pressure's work bound and their checks.

    fix vacuum/membrane repeats the checks at set-up.
    """
    if p["dim"] != 3:
        raise UserError(f"{path}: key 'vacuum_model' = {p['vacuum_model']!r}: the membrane is a 3-D tube (dim = 3)")
    if p["membrane_chambers"] and p["vacuum_profile"] != "half":
        raise UserError(f"{path}: key 'membrane_chambers' = true needs vacuum_profile = 'half' (the septum sits at "
                        f"the proximal/distal boundary)")
    if p["membrane_radius"] == 0.0:
        p["membrane_radius"] = p["sleeve_outer_radius"]
    inner = p["core_radius"] + 2 * p["bead_radius"]
    if p["membrane_radius"] <= inner:
        raise UserError(f"{path}: key 'membrane_radius' = {p['membrane_radius']:.4g} m is inside the core: it must "
                        f"exceed core radius + bead diameter = {inner:.4g} m")
    # Bound of the pressure work (guard): every bead pushed at p_max pi r^2 across the whole radial play.
    p["membrane_work_bound"] = (p["n_beads"] * p["membrane_pressure"] * math.pi * p["bead_radius"] ** 2
                                * (p["membrane_radius"] - p["core_radius"]))
    if p["membrane_radius"] < p["sleeve_outer_radius"] - 1e-12:
        raise UserError(f"{path}: key 'membrane_radius' = {p['membrane_radius']:.4g} m cuts the sleeve (outer radius "
                        f"{p['sleeve_outer_radius']:.4g} m): beads would start outside the membrane")


def resolved_params_json(p: dict) -> dict:
    """The params.json the analysis reads: its fixed keys first, then everything resolved."""
    vac = {
        "model": p["vacuum_model"],
        "level": p["vacuum_level"] if p["vacuum_profile"] == "uniform" else None,
        "profile": p["vacuum_profile"],
        "level_proximal": p["vacuum_level_proximal"] if p["vacuum_profile"] == "half" else p["vacuum_level"],
        "level_distal": p["vacuum_level_distal"] if p["vacuum_profile"] == "half" else p["vacuum_level"],
        "boundary_x": p["vacuum_boundary_x"],
        "gain": p["vacuum_gain"],
        "k_base": p["contact_k_base"],
        "ramp_time": p["vacuum_ramp_time"],
    }
    if p["vacuum_model"] in ("membrane", "both"):
        vac["membrane"] = {"radius": p["membrane_radius"], "pressure_max": p["membrane_pressure"],
                           "kwall": p["membrane_kwall"], "cwall": p["membrane_cwall"], "band": p["membrane_band"],
                           "chambers": p["membrane_chambers"]}
    if p["vacuum_model"] == "none":
        vac.update(level=0.0, level_proximal=0.0, level_distal=0.0)
    out = {
        "case": p["case"],
        "dim": p["dim"],
        "n_core": p["n_core"],
        "core_type": CORE_TYPE,
        "bead_type": BEAD_TYPE,
        "membrane_type": MEMBRANE_TYPE if p["vacuum_model"] == "bag" else None,
        "cap_type": CAP_TYPE if p["vacuum_model"] == "bag" else None,
        "kbond": p["kbond"],
        "bend_EI": p["bend_EI"],
        "rest_length": p["rest_length"],
        "core_length": p["core_length"],
        "core_radius": p["core_radius"],
        "bead_radius": p["bead_radius"],
        "dt": p["dt"],
        "steps": p["steps"],
        "dump_every": p["dump_every"],
        "tip_force": p["tip_force"],
        "vacuum": vac,
        "ground_y": p["ground_y"],
        "n_beads": p["n_beads"],
        "clamped_ids": p["clamped_ids"],
        "tip_id": p["tip_id"],
        "core_node_mass": p["core_node_mass"],
        "bead_mass": p["bead_mass"],
        "gravity": p["gravity"],
        "bend": p["bend"],
        "duration": p["duration"],
        "load": {"protocol": p["load_protocol"], "mode": p["load_mode"], "max": p["load_max"], "rate": p["load_rate"],
                 "cycles": p["load_cycles"], "shape": p["load_shape"], "direction": p["load_unit_direction"], "start": p["tip_force_start"],
                 "phase_time": p["load_phase_time"], "end_time": p["load_end_time"], "hold": p["load_hold"],
                 "end": p["load_end"],
                 "pusher_k": p["load_pusher_k"], "secant_at": p["load_secant_at"],
                 "initial_range": p["load_initial_range_m"], "ke_bound": p["load_ke_bound"]},
        "parameters": {k: p[k] for k in sorted(p) if k not in ("source",)},
    }
    return out
