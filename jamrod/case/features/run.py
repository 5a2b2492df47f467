"""[run]: time step, length, output intervals and the run's own checks (stability, the fidelity preset)."""
from __future__ import annotations

from jamcommon.errors import UserError

from ..keys import Key
from .load import protocol_end

TABLES = {"run": {
    "dt": Key("float", "s", "time step", min=0, min_open=True, flat="dt"),
    "duration": Key("float", "s", "simulated time T; with a loading protocol (load.max > 0) the run lasts "
                    "tip.force_start + 2 load.cycles load.max / load.rate + load.hold (load.end = 'peak': "
                    "tip.force_start + load.max / load.rate) instead", min=0, min_open=True, flat="duration"),
    "dump_interval": Key("float", "s", "simulated time between dump frames", min=0, min_open=True,
                         flat="dump_interval"),
    "thermo_count": Key("int", "-", "number of thermo lines over the run (progress and energies)", min=1, max=100000,
                        flat="thermo_count"),
    "restart_interval": Key("float", "s", "simulated time between LIGGGHTS restart files restart.<step> (`jamrod run "
                            "--resume` continues from the last one); 0 = none", min=0, flat="restart_interval"),
    "vtk": Key("bool", "-", "also write ParaView VTK files (dump custom/vtk)", flat="vtk"),
    "rotation": Key("bool", "-", "particles rotate (fix nve/sphere); false: translation only (fix nve), torques "
                    "ignored", flat="rotation"),
    "stability_safety": Key("float", "-", "jamrod refuses dt above this fraction of the estimated critical step",
                            min=0, max=1, min_open=True, flat="stability_safety"),
    "keff_window": Key("float", "-", "the run's last part, as a fraction of its frames: tip_y_mean_last and the "
                       "other *_mean_last figures average it (a run fix settle/stop ended: its passing checks)",
                       min=0, max=1, min_open=True, flat="keff_window"),
    "fidelity": Key("str", "-", "custom: the case's dt and n_core; fast | balanced | accurate: preset n_core and dt "
                    "(a fraction of the scene's critical step), see jamrod/case/fidelity.py and docs/tradeoff.md",
                    choices=("custom", "fast", "balanced", "accurate"), flat="fidelity"),
}}

DERIVED = {
    "duration": Key("float", "s", "the run's simulated time: run.duration, or with a loading protocol the protocol's "
                    "end + load.hold", resolves=True),
    "steps": Key("int", "-", "time steps: duration / dt"),
    "dump_every": Key("int", "-", "steps between dump frames"),
    "thermo_every": Key("int", "-", "steps between thermo lines (a bag: a divisor of dump_every, so every dump frame "
                        "has its thermo row)"),
    "restart_every": Key("int", "-", "steps between restart files (0: none)"),
}


def unused(c) -> dict:
    if c["load_max"] > 0:
        return {"duration": "load.max > 0: the loading protocol sets the run's length (change its keys instead)"}
    return {}


def derive(c) -> dict:
    duration = c.inputs["duration"]
    if c["load_max"] > 0:  # the protocol sets the run's length: the cycles, then the hold at zero load
        if "duration" in c.overrides:
            raise UserError(f"--set duration: with a loading protocol (load_max > 0) the run lasts tip_force_start + "
                            f"2 load_cycles load_max / load_rate + load_hold (load_end = 'peak': tip_force_start + "
                            f"load_max / load_rate); change those instead")
        duration = protocol_end(c) + c["load_hold"]
    steps = round(duration / c["dt"])
    if steps < 1:
        raise UserError(f"{c.path}: keys {c.label('duration')}/{c.label('dt')}: duration {duration} s is shorter than "
                        f"one step")
    dump_every = max(1, round(c["dump_interval"] / c["dt"]))
    thermo_every = max(1, steps // c["thermo_count"])
    if any(getattr(m, "THERMO_AT_DUMPS", False) for m in c.active_modules()):
        thermo_every = max(d for d in range(1, min(thermo_every, dump_every) + 1) if dump_every % d == 0)
    restart = max(1, round(c["restart_interval"] / c["dt"])) if c["restart_interval"] > 0 else 0
    return {"duration": duration, "steps": steps, "dump_every": dump_every, "thermo_every": thermo_every,
            "restart_every": restart}
