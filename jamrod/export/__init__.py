"""ParaView files of a run folder: ``export_run(run_dir, every=1, out_dir=None)`` (``jamrod export``).

Writes into ``out_dir`` (default ``<run>/paraview/``) one binary .vtu per exported dump frame of each
body (jamrod.export.bodies: ``beads_<step>.vtu``, ``core_<step>.vtu``, and for a bag run
``skin_<step>.vtu`` and, from dump.contacts, ``force_chains_<step>.vtu``) and a ``.pvd`` time series
per body (``beads.pvd``...: open these in ParaView). docs/postproc_export.md has the ParaView steps.
"""
from __future__ import annotations

from .run_export import export_run

__all__ = ["export_run"]
