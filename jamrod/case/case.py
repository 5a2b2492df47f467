"""The resolved case: its inputs as given, its derived values apart, and the features it has.

``Case`` is a read-only mapping by flat name (``case["n_core"]``, also ``case.n_core``): a derived value
when there is one of that name (the few that resolve an input, ``resolves=True`` in their Key: the
membrane's radius when 0, the run's length under a loading protocol, no ground height without a
ground), else the input. ``case.inputs`` holds the inputs exactly as the files, the fidelity preset and
``--set`` gave them; ``case.derived`` what the feature modules computed from them. ``case.has(feature)``
says whether a feature module is on (``case.has("membrane")``), ``case.table("vacuum")`` gives a
table's inputs by their table names. Cases pickle (sweeps send them to worker processes).
"""
from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from . import schema
from .features import BY_NAME
from .keys import label


class View(Mapping):
    """Inputs and derived values by flat name, the active features, and how errors name the keys."""

    def __init__(self, inputs: dict, derived: dict, features: tuple, path, overrides: dict, spelled: dict):
        self._inputs, self._derived = dict(inputs), dict(derived)
        self._features, self._path, self._overrides, self._spelled = tuple(features), path, dict(overrides), \
            dict(spelled)

    # -- mapping by flat name
    def __getitem__(self, key):
        if key in self._derived:
            return self._derived[key]
        return self._inputs[key]

    def __iter__(self):
        yield from self._inputs
        yield from (k for k in self._derived if k not in self._inputs)

    def __len__(self) -> int:
        return len(set(self._inputs) | set(self._derived))

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self[name]
        except KeyError:
            raise AttributeError(f"case has no key or derived value {name!r}") from None

    def __getstate__(self):
        return self.__dict__

    def __setstate__(self, state):
        self.__dict__.update(state)

    # -- what derivations and checks need
    @property
    def inputs(self) -> Mapping:
        """The inputs as given (flat names): files over their base, the fidelity preset, --set."""
        return MappingProxyType(self._inputs)

    @property
    def path(self):
        """The case file (errors start with it)."""
        return self._path

    @property
    def overrides(self) -> dict:
        """The --set values (flat names), a copy."""
        return dict(self._overrides)

    def label(self, flat: str) -> str:
        """How an error names key ``flat``: as the user wrote it, with its table name (jamrod.case.keys.label)."""
        key = schema.KEYS.get(flat)
        return f"'{flat}'" if key is None else label(flat, key.dotted, self._spelled.get(flat))

    def has(self, feature: str) -> bool:
        """Whether the feature module ``feature`` (jamrod/case/features/<feature>.py) is on."""
        if feature not in BY_NAME:
            raise KeyError(f"no feature module {feature!r}")
        return feature in self._features

    def active_modules(self) -> list:
        """The modules of the features that are on, in derivation order."""
        return [BY_NAME[name] for name in self._features]

    def module(self, feature: str):
        return BY_NAME[feature]


class Case(View):
    """A resolved case (module docstring)."""

    @property
    def derived(self) -> Mapping:
        return MappingProxyType(self._derived)

    def table(self, table: str) -> dict:
        """The inputs of ``[table]`` by their names in it (``case.table("vacuum")["level"]``)."""
        return {schema.KEYS[flat].name: self._inputs[flat] for flat in schema.table_flats(table)}

    def tables(self) -> dict:
        """Every input by table: {table: {key: value}} (the case file's layout, in the modules' order)."""
        return {t: self.table(t) for t in schema.TABLES}

    @staticmethod
    def describe(name: str) -> str:
        """'meaning (unit)' of a key or derived value."""
        return schema.describe(name)

    def unused_keys(self) -> dict[str, str]:
        """{flat key: why} of the inputs the scene does not use: every key of a feature that is off (but the
        keys a feature that is on shares: SHARED_KEYS), and what each feature that is on says it leaves."""
        shared = {k for m in self.active_modules() for k in getattr(m, "SHARED_KEYS", ())}
        out = {}
        for name, module in BY_NAME.items():
            if name in self._features:
                out.update(module.unused(self) if hasattr(module, "unused") else {})
                continue
            why, switches = module.inactive_reason(self), getattr(module, "SWITCHES", ())
            for table in module.TABLES:
                out.update({flat: why for flat in schema.table_flats(table) if flat not in shared | set(switches)})
        return out

    def params_json(self) -> dict:
        """What params.json holds: the case once, every input (resolved where a derived value resolves it) and
        every derived value by flat name, and the atom types the analysis selects by."""
        from jamcommon import names

        bag = self.has("bag")
        out = {"case": self["case"], "features": list(self._features)}
        out.update({k: self[k] for k in self._inputs})
        out.update({k: v for k, v in self._derived.items() if k not in out})
        out.update(core_type=names.CORE_TYPE, bead_type=names.BEAD_TYPE,
                   membrane_type=names.MEMBRANE_TYPE if bag else None, cap_type=names.CAP_TYPE if bag else None)
        return out
