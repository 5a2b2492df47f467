"""The case's feature modules: each owns its TOML tables, their keys and units, its checks and derivation.

A feature module has

- ``TABLES``: {table: {key: Key}} (jamrod.case.keys): the case-file keys it owns, written once;
- ``DERIVED``: {name: Key}: the values its ``derive`` computes (flat names, read as ``case.name``);
- ``derive(c) -> dict``: every DERIVED value (also when the feature is off), from the inputs and the
  values of the modules before it (``c[name]``), raising UserError naming the keys of a bad
  combination. It never changes an input: a value the scene uses in place of an input (the membrane's
  radius when 0) is a DERIVED key with ``resolves=True``;
- optionally ``active(c) -> bool`` (default: always on) with ``inactive_reason(c)`` and ``SWITCHES`` (its
  keys that turn it on, used whatever their value), and ``unused(c) -> {flat key: why}``: the keys the
  scene does not use (a ``--set`` of one is refused, jamrod.case.load.check_used);
- optionally hooks the rest of the pipeline gathers from the active features, so that nothing else
  tests which features a scene has: ``modes(c)`` (critical time step, jamrod.case.stability),
  ``contact_loads(c)`` and ``contact_stiffness_factor(c)`` (its contact estimates), ``work_bound(c)``
  (the blow-up guard's energy bound), ``boundary_x(c)`` (the vacuum's proximal/distal boundary),
  ``extra_bending(c)`` (the segment's first mode), ``thermo(c)``, ``thermo_late(c)`` and
  ``dump_columns(c)`` (the deck's outputs), ``THERMO_AT_DUMPS``;
- a confinement model (a value of vacuum.model) also has ``MODELS`` (the vacuum.model values it
  serves), ``BLOCK`` (its deck block in templates/, whose macros ``inputs_head()``, ``inputs()`` and
  ``geometry()`` give its lines of the deck's input sections) and ``SHARED_KEYS`` (keys of other
  tables it uses, such as vacuum.pressure).

A new confinement model is one module here (listed in FEATURES), one block in templates/blocks/ and one
test file. FEATURES is the derivation order: a module reads the derived values of those before it.
"""
from __future__ import annotations

from . import (bag, contact, core, damping, ground, guard, load, materials, membrane, run, scene, settle, sleeve,
               tip, vacuum, vacuum_contact)

FEATURES = (scene, core, damping, sleeve, contact, materials, ground, tip, load, vacuum, vacuum_contact, membrane,
            bag, run, guard, settle)

BY_NAME = {m.__name__.rsplit(".", 1)[-1]: m for m in FEATURES}

# The confinement models: vacuum.model's values and the modules that serve each ("none": no vacuum fix).
CONFINEMENTS = tuple(m for m in FEATURES if hasattr(m, "MODELS"))
MODEL_NAMES = tuple(dict.fromkeys(name for m in CONFINEMENTS for name in m.MODELS)) + ("none",)


def name_of(module) -> str:
    return module.__name__.rsplit(".", 1)[-1]


def is_active(module, c) -> bool:
    return module.active(c) if hasattr(module, "active") else True
