"""Write a run folder's dump as ParaView files (binary VTK and .pvd time series).

    jamrod export RUN_DIR [--every N] [-o DIR]

Writes DIR (default RUN_DIR/paraview/) with one .vtu per exported frame of each body and a .pvd per
body: beads.pvd (radius, velocity, contact count, vacuum level), core.pvd (curvature, bending
moment), and for a bag run skin.pvd (strain and stress per triangle) and force_chains.pvd (contact
forces from dump.contacts). Open the .pvd files in ParaView: docs/postproc_export.md has the steps.
"""
from __future__ import annotations


def add_arguments(parser) -> None:
    parser.add_argument("run_dir", metavar="RUN_DIR", help="run folder, e.g. runs/3d_bag_jammed")
    parser.add_argument("--every", type=int, default=1, metavar="N",
                        help="every N-th dump frame (and the last one); default every frame")
    parser.add_argument("-o", "--output", metavar="DIR", help="export folder (default RUN_DIR/paraview)")


def run(args) -> int:
    from ..export import export_run

    result = export_run(args.run_dir, every=args.every, out_dir=args.output)
    steps = result["steps"]
    print(f"{args.run_dir}: {len(steps)} frames (steps {steps[0]}..{steps[-1]}) -> {result['out_dir']}/")
    for body, path in result["pvd"].items():
        print(f"  {body}: {path.name}")
    for note in result["notes"]:
        print(f"  note: {note}")
    print("  open the .pvd files in ParaView (docs/postproc_export.md)")
    return 0
