"""[load]: the loading protocol, load -> unload -> reload cycles of the tip (fix load/cycle, docs/loading.md)."""
from __future__ import annotations

import math

from jamcommon.errors import UserError

from ..keys import Key

TABLES = {"load": {
    "mode": Key("str", "-", "force: a dead tip load in cycles; displacement: a stiff pusher driven at load.rate",
                choices=("force", "displacement")),
    "max": Key("float", "N or m", "peak load (force) or pusher travel (displacement) of every cycle; 0 with mode "
               "force: the constant tip force probe ([tip])", min=0),
    "rate": Key("float", "N/s or m/s", "loading and unloading rate", min=0, min_open=True),
    "cycles": Key("int", "-", "load -> unload cycles (the first loads, the others reload)", min=1, max=1000),
    "shape": Key("str", "-", "cosine: (1 - cos(pi s)) / 2 within each phase (mean rate load.rate, zero rate at the "
                 "reversals); triangle: constant rate", choices=("cosine", "triangle")),
    "direction": Key("vec3", "-", "direction of the load and of the measured deflection (normalised)"),
    "hold": Key("float", "s", "rest at zero load after the last unloading", min=0),
    "end": Key("str", "-", "release: the run goes through every cycle and the hold; peak: it ends at the first "
               "loading's peak (k0, k_sec and yield only; needs cycles = 1, hold = 0)", choices=("release", "peak")),
    "initial_range": Key("float", "m", "deflection up to which the initial stiffness is fitted (from a tenth of it); "
                         "0 = 2 % of the core's free length", min=0),
    "secant_at": Key("float", "m", "deflection of the secant stiffness; 0 = half the first loading's peak", min=0),
    "pusher_stiffness": Key("float", "-", "displacement control: pusher spring = this x 3 EI / L^3 of the bare core",
                            min=0, min_open=True),
    "ke_bound": Key("float", "-", "quasi-static bound: kinetic energy / work of the load", min=0, min_open=True),
}}

DERIVED = {
    "load_protocol": Key("bool", "-", "the tip follows the load -> unload cycles (load.max > 0)"),
    "load_unit_direction": Key("list", "-", "load.direction normalised"),
    "load_phase_time": Key("float?", "s", "duration of one load or unload phase, load.max / load.rate"),
    "load_pusher_k": Key("float?", "N/m", "the pusher's spring (displacement control)"),
    "load_end_time": Key("float?", "s", "end of the last unloading, tip.force_start + 2 cycles x phase time (end = "
                         "'peak': of the first loading, tip.force_start + phase time)"),
    "load_initial_range_m": Key("float?", "m", "the initial stiffness's deflection range d0 (load.initial_range, or "
                                "2 % of the free length)"),
}


def unused(c) -> dict:
    if c["load_max"] == 0:
        why = "load.max = 0 (no loading protocol)"
        from .. import schema

        return {k: why for k in schema.table_flats("load") if k not in ("load_max", "load_mode")}
    return {} if c["load_mode"] == "displacement" else \
        {"load_pusher_stiffness": "load.mode = \"force\" (the pusher is displacement control's)"}


def protocol_end(c) -> float:
    """End of the last unloading (s): tip_force_start + 2 load_cycles load_max / load_rate; with load_end =
    "peak", the end of the first loading, tip_force_start + load_max / load_rate."""
    phases = 1 if c["load_end"] == "peak" else 2 * c["load_cycles"]
    return c["tip_force_start"] + phases * c["load_max"] / c["load_rate"]


def derive(c) -> dict:
    """The loading protocol's derived values (DERIVED) and its checks."""
    path, lab = c.path, c.label
    norm = math.sqrt(sum(x * x for x in c["load_direction"]))
    if norm == 0.0:
        raise UserError(f"{path}: key {lab('load_direction')} = {c['load_direction']} is the zero vector")
    unit = [x / norm for x in c["load_direction"]]
    out = {"load_protocol": c["load_max"] > 0, "load_unit_direction": unit, "load_phase_time": None,
           "load_pusher_k": None, "load_end_time": None, "load_initial_range_m": None}
    if c["load_mode"] == "displacement" and c["load_max"] == 0:
        raise UserError(f"{path}: key {lab('load_max')} = 0 with load_mode = 'displacement': give the pusher's "
                        f"travel (m)")
    if not out["load_protocol"]:
        return out
    _check_protocol(c, unit)
    free_length = c["free_length"]
    phase = c["load_max"] / c["load_rate"]
    out.update(load_phase_time=phase, load_end_time=protocol_end(c),
               load_initial_range_m=c["load_initial_range"] or 0.02 * free_length)
    if c["load_mode"] == "displacement":
        out["load_pusher_k"] = c["load_pusher_stiffness"] * 3.0 * c["bend_EI"] / free_length ** 3
    return out


def _check_protocol(c, unit: list) -> None:
    path, lab = c.path, c.label
    free_length = c["free_length"]
    if c["load_mode"] == "displacement" and c["load_max"] >= free_length:
        raise UserError(f"{path}: key {lab('load_max')} = {c['load_max']:.4g} m: a tip displacement beyond the "
                        f"segment's free length {free_length:.4g} m")
    if c["dim"] == 2 and unit[2] != 0.0:
        raise UserError(f"{path}: key {lab('load_direction')} has a z component {unit[2]} in a 2-D case")
    if c.has("vacuum") and c["tip_force_start"] < c["vacuum_ramp_time"]:
        raise UserError(f"{path}: key {lab('tip_force_start')} = {c['tip_force_start']:g} s: the load starts before "
                        f"the vacuum is pulled (vacuum_ramp_time = {c['vacuum_ramp_time']:g} s)")
    if c["load_end"] == "peak" and (c["load_cycles"] != 1 or c["load_hold"] != 0.0):
        raise UserError(f"{path}: key {lab('load_end')} = 'peak' ends the run at the first loading's peak: set "
                        f"load_cycles = 1 and load_hold = 0.0 (got {c['load_cycles']}, {c['load_hold']:g})")
    if not c["bend"]:
        raise UserError(f"{path}: key {lab('load_max')} > 0 needs bend = true: a pure chain has no static response "
                        f"to load")
    if any(x != 0.0 for x in c["tip_force"]):
        raise UserError(f"{path}: key {lab('tip_force')} = {c['tip_force']} with load_max > 0: the protocol is the "
                        f"tip's load (tip_force, its ramp and tip_force_delta are the constant probe's); set "
                        f"tip_force = [0.0, 0.0, 0.0]")


def work_bound(c) -> float:
    """The cycles' load over 2 L per cycle (force control; the pusher's largest force, displacement control)."""
    if not c["load_protocol"]:
        return 0.0
    peak = c["load_max"] if c["load_mode"] == "force" else c["load_pusher_k"] * c["load_max"]
    return c["load_cycles"] * peak * 2.0 * c["core_length"]
