"""jamrod's Python API (jamrod.run_case, jamrod.sweep, jamrod.open_run; docs/api.md): jamrod.api.run."""
from __future__ import annotations

from .run import Run, Sweep, open_run, open_sweep, run_case, sweep

__all__ = ["Run", "Sweep", "open_run", "open_sweep", "run_case", "sweep"]
