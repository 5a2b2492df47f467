"""Fidelity presets: run.fidelity = fast | balanced | accurate sets core.n_nodes and run.dt (docs/tradeoff.md).

A preset is a layer of inputs between the case files and ``--set``: it sets the core's node count and the
time step as a fraction of the scene's critical step (jamrod.case.stability, the smallest of contact,
ground and chain limits), so a preset stays stable whatever the stiffnesses. The sleeve is kept: its
rings stay those of the case (sleeve.rings = the case's n_core). ``--set dt`` or ``n_core`` with a preset
is refused. Measured by studies/tradeoff.py (docs/tradeoff.md): below the refusal limit the time step
hardly matters (errors of dt = 0.025 .. 0.495 dt_crit at 81 nodes are within the sleeve's chaotic noise
floor); the core discretisation does. At 81 nodes the chain's limit is ~10x below the 21-node one, so
balanced's dt (1.2e-5 s) is smaller than fast's (4.8e-5 s) although its fraction is larger.
"""
from __future__ import annotations

from collections.abc import Callable

from jamcommon.errors import UserError

FIDELITY_PRESETS: dict[str, dict] = {
    "fast": {"n_core": 41, "dt_fraction": 0.25},
    "balanced": {"n_core": 81, "dt_fraction": 0.495},
    "accurate": {"n_core": 81, "dt_fraction": 0.025},   # the study's reference setting
}


def apply(values: dict, overrides: dict, resolve: Callable[[dict], object]) -> tuple[dict, dict]:
    """(the inputs with the preset's n_core, sleeve_rings and dt, the preset record) for values['fidelity'].

    ``resolve(inputs) -> Case`` resolves inputs (no preset), for the critical step at the preset's nodes.
    """
    from . import stability  # late: stability reads resolved cases

    name = values["fidelity"]
    clash = [k for k in ("dt", "n_core") if k in overrides]
    if clash:
        raise UserError(f"--set {', '.join(clash)}: fidelity = {name!r} sets dt and n_core itself; "
                        f"use fidelity = \"custom\" to choose them")
    preset = FIDELITY_PRESETS[name]
    out = dict(values, n_core=preset["n_core"], sleeve_rings=values["sleeve_rings"] or values["n_core"])
    # never above 0.99 x the refusal thresholds (jamrod's and fix vacuum/contact's): rounding of the
    # deck's numbers must not tip a preset over its own limit
    fraction = min(preset["dt_fraction"], 0.99 * out["stability_safety"], 0.99 * out["vacuum_safety"])
    out["dt"] = fraction * stability.assess(resolve(out)).dt_crit
    return out, dict(preset, dt=out["dt"], dt_fraction_used=fraction)
