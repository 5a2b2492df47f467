"""[settle]: fix settle/stop, which ends (or notes) a run at rest (docs/runs.md, "Stopping when settled").

On when any bound (ke_max, ratio_max, tip_speed_max) is > 0; settled when every given bound holds at
``window`` consecutive checks from ``after`` on.
"""
from __future__ import annotations

from jamcommon.errors import UserError

from ..keys import Key

TABLES = {"settle": {
    "ke_max": Key("float", "J", "settled (with the other bounds given) when the free particles' kinetic energy "
                  "(translational + rotational) is at most this; 0 = not a criterion", min=0),
    "ke_rotation": Key("bool", "-", "ke_max's energy includes the beads' spin (false: translation only; a bead's spin "
                       "about its contact normal is undamped, no twisting friction)"),
    "ratio_max": Key("float", "-", "settled (with the other bounds given) when the unbalanced force ratio sum |F_i| / "
                     "sum (|P_i| + |F_i - P_i|) (F net force, P the pair style's) is at most this; 0 = not a "
                     "criterion", min=0, max=1),
    "tip_speed_max": Key("float", "m/s", "settled (with the other bounds given) when the tip node's speed is at most "
                         "this; 0 = not a criterion", min=0),
    "every": Key("int", "-", "steps between settle checks", min=1, max=1000000),
    "window": Key("int", "-", "consecutive passing checks that make the run settled", min=1, max=1000000),
    "after": Key("float", "s", "checks count from this time on; 0 = the end of the loads' ramps (vacuum ramp, tip "
                 "force ramp, loading protocol)", min=0),
    "action": Key("str", "-", "stop: the run ends at the settling step (run_style verlet/settle); note: it is only "
                  "recorded (log line, fix output)", choices=("stop", "note")),
}}

DERIVED = {
    "settle": Key("bool", "-", "the deck has fix settle/stop (settle.ke_max, ratio_max or tip_speed_max > 0)"),
    "settle_after_time": Key("float", "s", "time the settle checks count from: settle.after, or when 0 the end of "
                             "the loads' ramps"),
}


def is_on(c) -> bool:
    return c["settle_ke_max"] > 0 or c["settle_ratio_max"] > 0 or c["settle_tip_speed_max"] > 0


def unused(c) -> dict:
    if not is_on(c):
        why = "settle.ke_max, ratio_max and tip_speed_max are 0 (no settle criterion)"
        return {k: why for k in ("settle_ke_rotation", "settle_every", "settle_window", "settle_after",
                                 "settle_action")}
    return {} if c["settle_ke_max"] > 0 else {"settle_ke_rotation": "settle.ke_max = 0"}


def derive(c) -> dict:
    """settle (on or off), settle_after_time, and their check against the run's length.

    settle.after = 0 counts from the end of the last ramp of a load: the vacuum levels'
    (vacuum.ramp_time), the tip force's (tip.force_start + tip.force_ramp, when there is a tip force)
    and the loading protocol's last unloading (load_end_time): before then the scene is still being
    loaded, and a slow ramp can look settled.
    """
    on = is_on(c)
    after = c["settle_after"]
    if after == 0.0:
        ends = [0.0]
        if c.has("vacuum"):
            ends.append(c["vacuum_ramp_time"])
        if any(x != 0.0 for x in c["tip_force"]):
            ends.append(c["tip_force_start"] + c["tip_force_ramp"])
        if c["load_protocol"]:
            ends.append(c["load_end_time"])
        after = max(ends)
    if on and after >= c["duration"]:
        raise UserError(f"{c.path}: key {c.label('settle_after')}: the settle checks would count from {after:g} s, at "
                        f"or after the run's end ({c['duration']:g} s): the run can never settle")
    return {"settle": on, "settle_after_time": after}
