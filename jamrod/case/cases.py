"""Case files: the parameters of one scene, read, checked and resolved to SI units.

The entry points, gathered from the modules that implement them:

- ``load_case(name_or_path, overrides)`` -> ``Case`` (jamrod.case.load; the Case: jamrod.case.case);
- ``parse_override("vacuum.level=0.5")`` -> (key, value) for ``--set`` (flat names work too);
- ``case_path``, ``list_cases``, ``CASES_DIR`` (jamrod.case.files: where cases live, the base chain);
- ``SCHEMA`` (every input by flat name), ``DERIVED``, ``FLAT_TO_TABLE`` (jamrod.case.schema, built from
  the feature modules in jamrod/case/features/, one per concern: its tables, keys, checks, derivation);
- ``FIDELITY_PRESETS`` (jamrod.case.fidelity).

docs/cases.md describes the tables, their keys and the flat-name mapping.
"""
from __future__ import annotations

from ..paths import CASES_DIR  # noqa: F401
from .case import Case  # noqa: F401
from .fidelity import FIDELITY_PRESETS  # noqa: F401
from .files import DEFAULTS, case_path, list_cases  # noqa: F401
from .load import load_case, parse_override, source_path  # noqa: F401
from .schema import DERIVED, FLAT_TO_TABLE, META_KEYS  # noqa: F401
from .schema import KEYS as SCHEMA  # noqa: F401
