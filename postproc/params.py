"""params.json as the analysis reads it: the resolved case once, one flat mapping by the case's flat key names.

jamrod writes params.json as every input (resolved) and every derived value of the case by flat name
(``n_core``, ``vacuum_profile``, ``vacuum_boundary_x``, ``load_phase_time``...), its ``features`` and
the atom types (``core_type``, ``bead_type``, ``membrane_type``, ``cap_type``). ``flat(params)`` returns
that mapping; a params.json of an older jamrod (curated keys, nested ``vacuum`` and ``load`` blocks,
the resolved case in ``parameters``) is read into the same names, so older run folders still analyse.
"""
from __future__ import annotations

# The nested blocks of an older params.json, by the flat names they stand for.
_OLD_VACUUM = {"model": "vacuum_model", "level": "vacuum_level", "profile": "vacuum_profile",
               "level_proximal": "vacuum_level_proximal", "level_distal": "vacuum_level_distal",
               "boundary_x": "vacuum_boundary_x", "gain": "vacuum_gain", "k_base": "contact_k_base",
               "ramp_time": "vacuum_ramp_time"}
_OLD_LOAD = {"protocol": "load_protocol", "mode": "load_mode", "max": "load_max", "rate": "load_rate",
             "cycles": "load_cycles", "shape": "load_shape", "direction": "load_unit_direction",
             "start": "tip_force_start", "phase_time": "load_phase_time", "end_time": "load_end_time",
             "hold": "load_hold", "end": "load_end", "pusher_k": "load_pusher_k", "secant_at": "load_secant_at",
             "initial_range": "load_initial_range_m", "ke_bound": "load_ke_bound"}


def flat(params: dict) -> dict:
    """The flat mapping of a params.json dict (module docstring)."""
    if not any(k in params for k in ("parameters", "vacuum", "load")):
        return dict(params)
    out = {k: v for k, v in params.items() if k not in ("parameters", "vacuum", "load")}
    for block, names in (("vacuum", _OLD_VACUUM), ("load", _OLD_LOAD)):
        values = params.get(block)
        if isinstance(values, dict):
            out.update({names[k]: v for k, v in values.items() if k in names})
    out.update(params.get("parameters") or {})
    return out


def has_feature(p: dict, feature: str) -> bool:
    """Whether the run's case has a feature module on (params.json ``features``; an older params.json: its
    vacuum model names the confinement)."""
    if "features" in p:
        return feature in p["features"]
    model = p.get("vacuum_model")
    return {"bag": model == "bag", "membrane": model in ("membrane", "both"),
            "vacuum_contact": model in ("contact", "both"), "vacuum": model not in (None, "none")}.get(feature, False)


def vacuum_summary(p: dict) -> dict | None:
    """The run's vacuum as summary.json reports it: model, levels, profile, boundary, gain, k_base, ramp time
    (and the membrane's radius, pressure, wall and chambers with a membrane)."""
    if "vacuum_model" not in p:
        return None
    on = p["vacuum_model"] != "none"
    half = p.get("vacuum_profile") == "half"
    level = p.get("vacuum_level")
    out = {"model": p["vacuum_model"], "level": (None if half else level) if on else 0.0,
           "profile": p.get("vacuum_profile"),
           "level_proximal": (p.get("vacuum_level_proximal") if half else level) if on else 0.0,
           "level_distal": (p.get("vacuum_level_distal") if half else level) if on else 0.0,
           "boundary_x": p.get("vacuum_boundary_x"), "gain": p.get("vacuum_gain"), "k_base": p.get("contact_k_base"),
           "ramp_time": p.get("vacuum_ramp_time")}
    if has_feature(p, "membrane"):
        out["membrane"] = {"radius": p.get("membrane_radius"), "pressure_max": p.get("membrane_pressure"),
                           "kwall": p.get("membrane_kwall"), "cwall": p.get("membrane_cwall"),
                           "band": p.get("membrane_band"), "chambers": p.get("membrane_chambers")}
    return out
