"""The README's picture: a jammed bag segment and its force-deflection loop, from one run folder.

    .venv/bin/jamrod run 3d_bag_probe --set vacuum_level=1 --set load_rate=0.0075 --set thermo_count=2450 --force -o runs/device
    .venv/bin/python studies/device_figure.py runs/device -o docs/figures/device.png

Left: the last dump frame before the push (the evacuated segment at rest), in 3-D, cut open along the
plane of the core's axis: the core, and the beads and skin nodes of the far half of the bag.
Right: the tip's force against its deflection (force_deflection.csv of the run's analysis), by phase,
with the initial stiffness k0 and the yield force of summary.json marked. Everything drawn is read from
the run folder; nothing is fitted here.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from postproc import read_dump  # noqa: E402


def frame_before_push(traj, params: dict) -> int:
    """Index of the last dump frame at or before the start of the load (the settled, jammed segment)."""
    start = float(params["load"]["start"])
    dt = float(params["dt"])
    times = np.asarray(traj.steps, dtype=float) * dt
    before = np.nonzero(times <= start + 0.5 * dt)[0]
    return int(before[-1]) if before.size else 0


def draw(run_dir: Path, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    params = json.loads((run_dir / "params.json").read_text())
    summary = json.loads((run_dir / "summary.json").read_text())
    traj = read_dump(run_dir / "dump.atoms")
    k = frame_before_push(traj, params)
    x, types, radius = traj.positions[k], traj.types, traj["radius"][k]

    fig = plt.figure(figsize=(12, 4.4), dpi=110)
    grid = fig.add_gridspec(1, 2, width_ratios=(1.35, 1.0))
    ax = fig.add_subplot(grid[0], projection="3d")
    far = x[:, 2] > 0.0  # the half behind the cut, seen from -z
    skin = np.isin(types, [params["membrane_type"], params.get("cap_type", -1)]) & far
    beads = (types == params["bead_type"]) & far
    core = types == params["core_type"]
    scale = 6.0e7  # marker area (pt^2) per m^2 of radius: a bead drawn about its own size at this figure size
    ax.scatter(x[skin, 0], x[skin, 2], x[skin, 1], s=0.4, c="0.6", alpha=0.4, depthshade=False, label="skin")
    ax.scatter(x[beads, 0], x[beads, 2], x[beads, 1], s=scale * radius[beads] ** 2, c="burlywood",
               edgecolors="0.35", linewidths=0.2, depthshade=True, label="beads")
    ax.plot(x[core, 0], x[core, 2], x[core, 1], color="tab:blue", lw=4, label="core", zorder=10)
    ax.set_xlabel("x (mm)", labelpad=6)
    ax.set_zlabel("y (mm)")
    ax.set_yticks([])
    ax.xaxis.set_major_formatter(lambda v, _: f"{1e3 * v:.0f}")
    ax.zaxis.set_major_formatter(lambda v, _: f"{1e3 * v:.0f}")
    ax.set_box_aspect((np.ptp(x[:, 0]), np.ptp(x[:, 2]), np.ptp(x[:, 1])), zoom=1.25)
    ax.view_init(elev=12, azim=-80)
    pressure = params["parameters"]["membrane_pressure"] * params["vacuum"]["level"]
    ax.set_title(f"{params['case']} jammed at {pressure / 1e3:g} kPa, cut open at t = "
                 f"{traj.steps[k] * params['dt'] * 1e3:.0f} ms (before the push):\n"
                 "core (blue), beads, skin nodes (grey) of the far half", fontsize=9)

    fd = pd.read_csv(run_dir / "force_deflection.csv")
    bx = fig.add_subplot(grid[1])
    for phase, colour in (("load", "tab:red"), ("unload", "tab:blue"), ("reload", "tab:purple")):
        part = fd[fd["phase"] == phase]
        if len(part):
            bx.plot(1e3 * part["deflection_m"], part["force_N"], lw=0.8, color=colour, label=phase)
    k0, fy = summary.get("initial_stiffness_N_per_m"), summary.get("yield_force_N")
    if k0:
        d = np.linspace(0.0, 1.2e-4, 2)
        bx.plot(1e3 * d, k0 * d, "k--", lw=1, label=f"k0 = {k0:.0f} N/m")
    if fy:
        bx.axhline(fy, color="0.4", lw=0.8, ls=":", label=f"yield {fy:.2f} N")
    bx.set_xlabel("tip deflection (mm)")
    bx.set_ylabel("pusher force (N)")
    bx.set_title("force-deflection of the jammed segment", fontsize=9)
    bx.legend(fontsize=8)
    bx.grid(alpha=0.3)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path, help="a run folder of 3d_bag_probe at v = 1 (analysed)")
    ap.add_argument("-o", "--out", type=Path, default=ROOT / "docs" / "figures" / "device.png")
    args = ap.parse_args(argv)
    draw(args.run_dir, args.out)
    print(f"wrote {args.out} ({args.out.stat().st_size // 1024} kB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
