"""jamrod post-processing: dumps, rod geometry, analysis, figures, decks and the Newton solver.

Entry points other code relies on::

    from postproc import read_dump
    traj = read_dump("runs/3d_half_jammed/dump.core")
    core = traj.select(type=1)
    core.tip()          # (n_frames, 3)
    core.curvature()    # (n_frames, n_core - 2), 1/m
"""

__all__ = ["read_dump", "read_log", "Trajectory"]


def __getattr__(name):
    # Lazy imports keep `import postproc` cheap (the CLI imports submodules on demand).
    if name in ("read_dump", "Trajectory"):
        from . import dump, trajectory
        return {"read_dump": dump.read_dump, "Trajectory": trajectory.Trajectory}[name]
    if name == "read_log":
        from .log import read_log
        return read_log
    raise AttributeError(f"module 'postproc' has no attribute {name!r}")
