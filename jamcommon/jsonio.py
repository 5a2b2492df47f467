"""The one JSON writer of run folders (params.json, run.json, summary.json, newton.json, sweep tables).

Strict JSON: NaN and infinities are written as null (a reader in another language must
parse the file), numpy scalars and arrays as numbers and lists, paths as strings.
"""
from __future__ import annotations

import json
import math
from pathlib import Path


def plain(obj):
    """``obj`` with every value JSON can hold: NaN/inf -> None, numpy -> Python, Path -> str."""
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if hasattr(obj, "tolist"):  # numpy arrays and scalars
        return plain(obj.tolist())
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "items"):  # read-only mappings (a resolved case)
        return plain(dict(obj.items()))
    return obj


def dumps(data) -> str:
    return json.dumps(plain(data), indent=2, allow_nan=False) + "\n"


def write_json(path, data) -> Path:
    """Write ``data`` to ``path`` as strict, indented JSON; returns the path."""
    path = Path(path)
    path.write_text(dumps(data))
    return path
