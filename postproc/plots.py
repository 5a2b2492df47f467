"""The report's figures, from run folders (matplotlib imported lazily, Agg backend, PNG).

Every axes-level function takes ``ax=None`` (a new figure when None) and
returns the Axes; figure-level functions return the Figure. Run folders are
analysed on demand (`postproc.analysis.load_summary`), so the CSV tables exist.

Figures (file names written by `plot_run` / `plot_compare`):

- ``final_3d.png``    3-D final configuration, core and sleeve (one panel per run: unjammed vs jammed)
- ``centreline.png``  core centreline snapshots over time (x-y side view)
- ``tip_y.png``       tip y vs time (compared cases overlaid)
- ``curvature.png``   curvature along the core at the final time (soft/stiff boundary marked)
- ``energy.png``      bond energy (stretch, bend, total) and contact energy vs time (one run)
- ``bond_energy.png`` final bond energy per case (bar chart)
- ``sweep.png``       vacuum sweep: mean tip y and k_eff vs v (from sweep.csv)
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from jamcommon.errors import UserError
from jamcommon.run_folder import RunFolder


def _pyplot():
    import matplotlib

    if matplotlib.get_backend().lower() != "agg":
        matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _new_ax(ax, projection=None):
    if ax is not None:
        return ax
    plt = _pyplot()
    fig = plt.figure(figsize=(6.4, 4.2))
    return fig.add_subplot(111, projection=projection)


class _Run:
    """A run folder's tables, read once."""

    def __init__(self, run_dir):
        from .analysis import _run_dir, load_params, load_summary

        self.dir = _run_dir(run_dir)
        self.params = load_params(self.dir)
        self.summary = load_summary(self.dir)
        self.label = str(self.summary.get("case") or self.dir.name)
        self._tables = {}

    def table(self, name):
        import pandas as pd

        if name not in self._tables:
            path = self.dir / name
            if not path.is_file():
                raise UserError(f"{path}: no such table (run `jamrod analyze {self.dir}`)")
            self._tables[name] = pd.read_csv(path)
        return self._tables[name]

    def has_dump(self):
        from .analysis import find_dump

        return find_dump(self.dir) is not None

    def trajectory(self):
        from .analysis import find_dump
        from .dump import read_dump

        path = find_dump(self.dir)
        if path is None:
            raise UserError(f"{self.dir}: no dump to draw")
        return read_dump(path, dt=self.summary.get("dt"))


def _runs(runs):
    if isinstance(runs, (str, Path, _Run)):
        runs = [runs]
    return [r if isinstance(r, _Run) else _Run(r) for r in runs]


# ---------------------------------------------------------------------------- single axes
def plot_tip_y(runs, ax=None):
    """Tip y (m) vs time (s), one line per run."""
    ax = _new_ax(ax)
    for r in _runs(runs):
        tip = r.table(RunFolder.TIP)
        ax.plot(tip["time"], tip["y"], label=r.label)
    ground = _runs(runs)[0].params.get("ground_y")
    if ground is not None:
        ax.axhline(ground, color="0.5", ls=":", lw=1, label="ground")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("tip y (m)")
    ax.set_title("Tip vertical position")
    ax.legend(fontsize="small")
    return ax


def plot_centrelines(run, ax=None, n_snapshots=6):
    """Core centreline (x-y side view, m) at ``n_snapshots`` times, coloured by time."""
    plt = _pyplot()
    ax = _new_ax(ax)
    (r,) = _runs(run)
    cl = r.table(RunFolder.CENTRELINE)
    steps = np.unique(cl["step"].to_numpy())
    pick = steps[np.unique(np.linspace(0, len(steps) - 1, min(n_snapshots, len(steps))).round().astype(int))]
    cmap = plt.get_cmap("viridis")
    for j, st in enumerate(pick):
        f = cl[cl["step"] == st]
        t = f["time"].iloc[0]
        ax.plot(f["x"], f["y"], "o-", ms=2.5, lw=1.2, color=cmap(j / max(len(pick) - 1, 1)), label=f"t = {t:.3g} s")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"Core centreline snapshots: {r.label}")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize="x-small")
    return ax


def _boundary_x(params):
    """The half profile's proximal/distal boundary x (m), None with one level."""
    return params.get("vacuum_boundary_x") if params.get("vacuum_profile") == "half" else None


def plot_curvature(runs, ax=None):
    """Curvature (1/m) along the core at the final time vs the node's rest position x (m).

    Runs with a half-jammed vacuum profile get their soft/stiff boundary
    (params.json vacuum_boundary_x) marked by a dashed vertical line.
    """
    ax = _new_ax(ax)
    marked = set()
    for r in _runs(runs):
        cu = r.table(RunFolder.CURVATURE)
        cols = [c for c in cu.columns if c.startswith("s_")]
        if not cols:
            continue
        cl = r.table(RunFolder.CENTRELINE)
        x0 = cl[cl["step"] == cl["step"].iloc[0]]["x"].to_numpy()[1:-1]
        (line,) = ax.plot(x0, cu[cols].iloc[-1].to_numpy(), "o-", ms=3, label=r.label)
        bx = _boundary_x(r.params)
        if bx is not None and bx not in marked:
            marked.add(bx)
            ax.axvline(bx, color=line.get_color(), ls="--", lw=1, label=f"soft/stiff boundary ({r.label})")
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.set_xlabel("position along the core at rest, x (m)")
    ax.set_ylabel("curvature κ (1/m)")
    ax.set_title("Curvature along the core, final time")
    ax.legend(fontsize="small")
    return ax


def plot_energy_time(run, ax=None):
    """Bond energy (stretch, bend, total) and contact energy (J) vs time (s) of one run."""
    ax = _new_ax(ax)
    (r,) = _runs(run)
    en = r.table(RunFolder.ENERGY)
    for key in ("stretch", "bend", "total", "contact"):
        if np.isfinite(en[key]).any():
            ax.plot(en["time"], en[key], label=key, ls="--" if key == "contact" else "-")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("energy (J)")
    ax.set_title(f"Core bond energy and contact energy: {r.label}")
    ax.legend(fontsize="small")
    return ax


def plot_bond_energy(runs, ax=None):
    """Final bond energy (J) per case: stretch, bend and total bars."""
    ax = _new_ax(ax)
    runs = _runs(runs)
    keys = ("stretch", "bend", "total")
    width = 0.8 / len(keys)
    vals = np.array([[((r.summary.get("bond_energy") or {}).get(k) or np.nan) for k in keys] for r in runs], dtype=float)
    pos = np.arange(len(runs))
    for j, k in enumerate(keys):
        ax.bar(pos + (j - 1) * width, vals[:, j], width, label=k)
    ax.set_xticks(pos, [r.label for r in runs], rotation=15)
    finite = vals[np.isfinite(vals) & (vals > 0)]
    if finite.size and finite.max() / finite.min() > 100:
        ax.set_yscale("log")
    ax.set_ylabel("bond energy at the final time (J)")
    ax.set_title("Core elastic (bond) energy per case")
    ax.legend(fontsize="small")
    return ax


def plot_final_3d(runs, fig=None):
    """3-D final configuration of core (line) and sleeve beads (points), one panel per run, m."""
    plt = _pyplot()
    runs = _runs(runs)
    if fig is None:
        fig = plt.figure(figsize=(5.2 * len(runs), 4.6))
    for j, r in enumerate(runs):
        ax = fig.add_subplot(1, len(runs), j + 1, projection="3d")
        traj = r.trajectory()
        core_t, bead_t = int(r.params["core_type"]), int(r.params["bead_type"])
        core, beads = traj.select(type=core_t), traj.select(type=bead_t)
        xc = core.positions[-1]
        ax.plot(xc[:, 0], xc[:, 2], xc[:, 1], "o-", color="C3", ms=3, lw=2, label="core")
        if beads.n_atoms:
            xb = beads.positions[-1]
            ax.scatter(xb[:, 0], xb[:, 2], xb[:, 1], s=8, color="C0", alpha=0.6, label="beads")
            allx = np.vstack([xc, xb])
        else:
            allx = xc
        allx = allx[np.isfinite(allx).all(axis=1)]
        if len(allx):
            # true proportions, but no axis flatter than 30 % of the longest so its ticks stay readable
            span = np.maximum(np.ptp(allx, axis=0), 0.3 * max(np.ptp(allx, axis=0).max(), 1e-9))
            ax.set_box_aspect((span[0], span[2], span[1]))
        # y (gravity) drawn upward: the plotted axes are x, z, y
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
        ax.set_zlabel("y (m)")
        t = traj.times[-1] if traj.times is not None else traj.steps[-1]
        ax.set_title(f"{r.label}, t = {t:.3g} s", fontsize="medium")
        ax.legend(fontsize="x-small")
    fig.suptitle("Final configuration: core and sleeve")
    return fig


def plot_sweep(sweep_csv, fig=None):
    """Vacuum sweep: mean tip y (m) and effective stiffness k_eff (N/m) vs vacuum level v."""
    import pandas as pd

    plt = _pyplot()
    path = Path(sweep_csv)
    if not path.is_file():
        raise UserError(f"{path}: no such sweep table")
    df = pd.read_csv(path)
    for col in ("v", "tip_y_mean_last", "k_eff"):
        if col not in df.columns:
            raise UserError(f"{path}: sweep table has no column '{col}'")
    df = df.sort_values("v")
    if fig is None:
        fig = plt.figure(figsize=(10, 4))
    a1, a2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    a1.plot(df["v"], df["tip_y_mean_last"], "o-")
    a1.set_xlabel("vacuum level v (-)")
    a1.set_ylabel("mean tip y, last quarter (m)")
    a1.set_title("Tip sag vs vacuum")
    a2.plot(df["v"], df["k_eff"], "s-", color="C1")
    a2.set_xlabel("vacuum level v (-)")
    a2.set_ylabel("effective stiffness k_eff (N/m)")
    a2.set_title("Effective stiffness vs vacuum")
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------------- writers
def plot_force_deflection(runs, ax=None):
    """Force (N) against deflection (m) along the load, one line per run, phases as line styles."""
    import pandas as pd

    ax = _new_ax(ax)
    styles = {"load": "-", "unload": "--", "reload": ":"}
    for i, r in enumerate(_runs(runs)):
        path = r.dir / RunFolder.FORCE_DEFLECTION
        if not path.is_file():
            continue
        df = pd.read_csv(path)
        for phase, style in styles.items():
            part = df[df["phase"] == phase]
            ax.plot(part["deflection_m"], part["force_N"], style, color=f"C{i}", lw=1.2,
                    label=f"{r.label} {phase}" if len(part) else None)
        yf = r.summary.get("yield_force_N")
        if yf is not None:
            ax.axhline(yf, color=f"C{i}", lw=0.6, alpha=0.6)
    ax.set_xlabel("tip deflection along the load (m)")
    ax.set_ylabel("load (N)")
    ax.legend(fontsize=7, loc="best")
    ax.set_title("force-deflection (horizontal line: yield force)")
    return ax


def _save(fig, path: Path, written: list):
    plt = _pyplot()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    written.append(path)


def plot_run(run_dir, out_dir=None) -> list[Path]:
    """Write the single-run figures of a run folder (default: into the folder itself); returns the paths.

    A folder with a ``sweep.csv`` also gets ``sweep.png``; a folder with only a
    sweep table (no params.json) gets only that.
    """
    from .analysis import _run_dir

    run_dir = _run_dir(run_dir)
    out = Path(out_dir) if out_dir is not None else run_dir
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    folder = RunFolder(run_dir)
    if folder.has(RunFolder.SWEEP_TABLE):
        _save(plot_sweep(folder.path(RunFolder.SWEEP_TABLE)), out / RunFolder.SWEEP_FIGURE, written)
        if not folder.has(RunFolder.PARAMS):
            return written
    r = _Run(run_dir)
    if not r.has_dump():
        raise UserError(f"{run_dir}: no dump to draw (status {r.summary.get('status')})")
    _save(plot_final_3d([r]), out / "final_3d.png", written)
    for name, fn in (("centreline.png", plot_centrelines), ("tip_y.png", plot_tip_y),
                     ("curvature.png", plot_curvature), ("energy.png", plot_energy_time)):
        ax = fn(r)
        _save(ax.figure, out / name, written)
    if folder.has(RunFolder.FORCE_DEFLECTION):
        _save(plot_force_deflection(r).figure, out / "force_deflection.png", written)
    return written


def plot_compare(run_dirs, out_dir) -> list[Path]:
    """Overlaid/side-by-side figures of several runs into out_dir; returns the paths."""
    plt = _pyplot()
    runs = _runs(run_dirs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    with_dump = [r for r in runs if r.has_dump()]
    if with_dump:
        _save(plot_final_3d(with_dump), out / "final_3d.png", written)
        fig, axes = plt.subplots(1, len(with_dump), figsize=(5.2 * len(with_dump), 4), squeeze=False)
        for ax, r in zip(axes[0], with_dump):
            plot_centrelines(r, ax=ax)
        fig.tight_layout()
        _save(fig, out / "centreline.png", written)
        _save(plot_tip_y(with_dump).figure, out / "tip_y.png", written)
        _save(plot_curvature(with_dump).figure, out / "curvature.png", written)
    _save(plot_bond_energy(runs).figure, out / "bond_energy.png", written)
    return written
