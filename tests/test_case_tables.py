"""Case files as tables of feature modules: the layout, the flat names, the base lookup, inputs kept apart from
derived values, and the keys a scene does not use.

References: for the flat names, a flat file written from a case's own inputs (a second spelling of the
same values) must resolve to the same case; for the unused keys, the rendered deck itself: a key the case
says it does not use must leave the deck text (and the stability check) exactly as they are when its
value changes. No tolerance: decks and values compare exactly.
"""
from __future__ import annotations

import json
import math
import re
import tomllib

import pytest

from jamcommon import jsonio
from jamcommon.errors import UserError
from jamrod.case import cases, schema, stability
from jamrod.case.features import FEATURES, MODEL_NAMES
from jamrod.deck import scene

SMALL_BAG = {"core_length": 0.03, "n_core": 9, "vacuum_ramp_time": 0.004, "duration": 0.008, "dump_interval": 0.001}
# One case of each kind of scene: ring sleeve with fix vacuum/contact (2-D and 3-D, half profile), membrane
# (half, chambers off), smooth Hertz core, loading protocol, random sleeve in a tube, the bare core, a bag.
KINDS = [("3d_jammed", {}), ("2d_jammed", {}), ("3d_half_jammed", {}), ("3d_membrane_half_jammed", {}),
         ("3d_membrane_smooth_jammed", {}), ("3d_membrane_load_cycle", {}), ("3d_tube_probe", {}),
         ("core_only", {}), ("3d_bag_half_jammed", SMALL_BAG)]


def _plain(case) -> dict:
    return json.loads(jsonio.dumps(dict(case.items())))


def test_every_case_file_uses_tables():
    allowed = {"base", "description"}
    for path in sorted(cases.CASES_DIR.glob("*.toml")):
        data = tomllib.loads(path.read_text())
        if "sweep" in data:
            assert schema.lookup(data["sweep"]) is not None and "." in data["sweep"], path.name
            continue
        flat = [k for k, v in data.items() if not isinstance(v, dict) and k not in allowed]
        assert not flat, f"{path.name}: flat keys {flat}"


def test_flat_names_and_table_names_are_one_mapping():
    dotted = [k.dotted for k in schema.KEYS.values()]
    assert len(set(dotted)) == len(dotted) == len(schema.KEYS)
    assert all(schema.lookup(k.dotted) == flat and schema.lookup(flat) == flat for flat, k in schema.KEYS.items())
    # the stable case names other tools rely on are flat names of the mapping
    for flat in ("load_mode", "load_max", "load_rate", "load_cycles", "gravity", "vacuum_level", "membrane_pressure"):
        assert flat in schema.KEYS
    assert set(MODEL_NAMES) == {"contact", "membrane", "both", "bag", "none"}
    assert schema.KEYS["vacuum_model"].choices == MODEL_NAMES


@pytest.mark.parametrize("name", ["3d_half_jammed", "3d_membrane_load_cycle", "core_only", "3d_tube_probe"])
def test_an_old_flat_file_resolves_to_the_same_case(name, tmp_path):
    case = cases.load_case(name)
    lines = []
    for flat, value in case.inputs.items():
        lines.append(f"{flat} = {json.dumps(value)}")  # JSON scalars and lists are TOML too
    path = tmp_path / f"{name}.toml"
    path.write_text('base = "defaults"\n' + "\n".join(lines) + "\n")
    flat_case = cases.load_case(path)
    assert dict(flat_case.inputs) == dict(case.inputs)
    a, b = _plain(flat_case), _plain(case)
    assert {k: v for k, v in a.items() if k not in ("case", "source")} == \
        {k: v for k, v in b.items() if k not in ("case", "source")}


def test_set_takes_the_flat_name_or_the_table_name():
    a = cases.load_case("3d_unjammed", {"vacuum_level": 0.3, "core.bend": False})
    b = cases.load_case("3d_unjammed", {"vacuum.level": 0.3, "bend": False})
    assert _plain(a) == _plain(b) and a.vacuum_level == 0.3 and a.bend_EI == 0.0
    assert a["overrides"] == {"vacuum_level": 0.3, "bend": False}  # recorded by flat name (run folder names)
    with pytest.raises(UserError, match=r"--set: unknown key 'vacuum\.lvl' \(similar keys: vacuum\.model"):
        cases.load_case("3d_unjammed", {"vacuum.lvl": 0.3})


def test_base_is_found_beside_the_file_then_in_the_project(tmp_path):
    mine = tmp_path / "elsewhere" / "mine.toml"
    mine.parent.mkdir()
    mine.write_text('base = "3d_half_jammed"\n[core]\nyoungs_modulus = 3.0e4\n')
    p = cases.load_case(mine)  # 3d_half_jammed and defaults from the project's cases/
    assert p.core_youngs_modulus == 3.0e4 and p.vacuum_profile == "half" and p.case == "mine"
    (mine.parent / "3d_half_jammed.toml").write_text('[vacuum]\nlevel_distal = 0.4\n')  # a local base wins
    assert cases.load_case(mine).vacuum_level_distal == 0.4
    mine.write_text('base = "nowhere"\n')
    with pytest.raises(UserError, match=r"key 'base' names 'nowhere', but there is no .*nowhere\.toml nor "
                                        r".*cases/nowhere\.toml"):
        cases.load_case(mine)


def test_derived_values_never_change_an_input():
    # the membrane's radius 0 resolves to the sleeve's outer radius; a loading protocol sets the run's
    # length; a scene without a ground has no ground height: each a derived value, the input as given
    m = cases.load_case("3d_membrane_unjammed")
    assert m.inputs["membrane_radius"] == 0.0 and m.membrane_radius == pytest.approx(m.sleeve_outer_radius)
    c = cases.load_case("core_only", {"load_max": 0.01, "load_rate": 0.001, "tip_force": [0.0, 0.0, 0.0]})
    assert c.inputs["duration"] == 5.0 and c.duration == pytest.approx(0.0 + 2 * 0.01 / 0.001 + 1.0)
    assert c.inputs["ground_y"] == -0.03 and c.ground_y is None
    for case in (m, c):
        shadowed = [k for k in case.derived if k in case.inputs]
        assert all(schema.DERIVED[k].resolves for k in shadowed), shadowed


def test_every_feature_module_owns_tables_and_derives_what_it_declares():
    p = cases.load_case("3d_membrane_half_jammed")
    for module in FEATURES:
        assert module.TABLES and all(hasattr(module, a) for a in ("DERIVED", "derive"))
        assert set(module.DERIVED) <= set(p.derived)
    assert p.has("membrane") and p.has("vacuum") and not p.has("bag") and not p.has("vacuum_contact")
    assert p["features"] == [n for n in p["features"]]  # a list, in derivation order


def _perturbed(key, value):
    """Another allowed value of a key (None when there is none to try)."""
    if key.type == "bool":
        return not value
    if key.choices:
        other = [c for c in key.choices if c != value]
        return other[0] if other else None
    if key.type == "vec3":
        return [v + 0.125 for v in value]
    if key.type == "int":
        v = value + 1
        return v if key.max is None or v <= key.max else value - 1
    if key.type == "float":
        v = value * 1.375 + 0.0625 * (key.max if key.max is not None else 1.0)
        if key.max is not None and v > key.max:
            v = 0.5 * (value + (key.min or 0.0)) if value > (key.min or 0.0) else None
        return v
    return None


@pytest.mark.parametrize("name, base", KINDS, ids=[k[0] for k in KINDS])
def test_a_key_the_scene_does_not_use_leaves_the_deck_as_it_is(name, base, monkeypatch):
    import functools

    from jamrod.case import bag_mesh

    # the bag's mesh is a pure function of its arguments: built once for the many loads below
    monkeypatch.setattr(bag_mesh, "bag_mesh", functools.lru_cache(maxsize=None)(bag_mesh.bag_mesh))
    case = cases.load_case(name, base)
    deck = scene.render_case(case)
    rep = stability.assess(case)
    checked = 0
    for flat, why in case.unused_keys().items():
        key = schema.KEYS[flat]
        value = _perturbed(key, case.inputs[flat])
        if value is None or flat in base:
            continue
        try:
            other = cases.load_case(name, {**base, flat: value}, refuse_unused=False)
        except UserError:
            continue  # the other value fails another check: nothing to compare
        assert scene.render_case(other) == deck, f"{name}: {flat} changes the deck, yet is unused ({why})"
        assert stability.assess(other).dt_crit == rep.dt_crit, f"{name}: {flat} changes the critical step"
        checked += 1
    assert checked >= 5, f"{name}: only {checked} unused keys compared"


@pytest.mark.parametrize("name, overrides, refused", [
    ("3d_jammed", {"membrane_pressure": 1200.0}, r"'membrane_pressure' has no effect with vacuum\.model = 'contact'"),
    ("3d_jammed", {"skin_thickness": 1e-3}, r"'skin_thickness' has no effect with vacuum\.model = 'contact'"),
    ("3d_half_jammed", {"vacuum_level": 0.5}, r"'vacuum_level' has no effect with vacuum\.profile = \"half\""),
    ("3d_membrane_jammed", {"vacuum.contact.gain": 10.0}, r"'vacuum\.contact\.gain' has no effect with vacuum\.model = "
                                                           r"'membrane'"),
    ("core_only", {"bead_radius": 0.003}, r"'bead_radius' has no effect with sleeve\.enabled = false"),
])
def test_set_of_an_unused_key_is_refused_with_the_reason(name, overrides, refused):
    with pytest.raises(UserError, match=refused + r".*the rendered deck would be the same"):
        cases.load_case(name, overrides)
    # the same key where the scene uses it is taken
    cases.load_case("3d_membrane_jammed", {"membrane_pressure": 1200.0})
    cases.load_case("3d_jammed", {"vacuum_level": 0.5})


def test_docs_list_every_table_key_and_its_flat_name():
    text = (cases.CASES_DIR.parent / "docs" / "cases.md").read_text()
    rows = set(re.findall(r"^\| `([^`]+)` \| `([^`]+)` \|", text, re.M))
    for flat, key in schema.KEYS.items():
        assert (key.name, flat) in rows, f"docs/cases.md: no row for {key.dotted} ({flat})"
        assert (flat, key.dotted) in rows, f"docs/cases.md: no flat-name row for {flat}"
    tables = set(re.findall(r"^### `\[([^\]]+)\]`", text, re.M))
    assert tables == {t for t in schema.TABLES if t}
    assert math.isfinite(len(rows))
