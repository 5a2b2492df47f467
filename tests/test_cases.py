"""Case files: every case loads, values resolve, broken files give errors naming the key."""
from __future__ import annotations

import math

import pytest

from jamrod.case import cases
from jamrod.case import stability
from postproc.errors import UserError

NEWTON_KEYS = ["n_core", "core_length", "core_radius", "core_density", "core_youngs_modulus", "bend",
               "gravity", "tip_force", "dim", "ground_y", "vacuum_level", "vacuum_profile",
               "vacuum_level_proximal", "vacuum_level_distal", "bead_radius", "bead_density", "beads_per_node"]
SCENES = ["2d_unjammed", "2d_jammed", "3d_unjammed", "3d_jammed", "3d_half_jammed", "core_only"]


def test_every_scene_has_a_case_file():
    assert set(SCENES) <= set(cases.list_cases())
    assert "3d_vacuum_sweep" not in cases.list_cases()  # a sweep file, not a case


@pytest.mark.parametrize("name", SCENES)
def test_case_resolves(name):
    p = cases.load_case(name)
    for key in NEWTON_KEYS:
        assert key in p, key
    assert isinstance(p["bend"], bool)
    assert p["steps"] == round(p["duration"] / p["dt"])
    assert p["kbond"] == pytest.approx(p["core_youngs_modulus"] * math.pi * p["core_radius"] ** 2
                                       / p["rest_length"])
    assert stability.assess(p).ok  # every checked-in case is inside its stability limit


def test_seed_values():
    p = cases.load_case("3d_half_jammed")
    assert (p["n_core"], p["n_beads"], p["core_length"], p["ground_y"]) == (21, 126, 0.15, -0.03)
    assert p["vacuum_profile"] == "half" and p["vacuum_level_distal"] > p["vacuum_level_proximal"]
    assert p["bend_EI"] == pytest.approx(5e4 * math.pi * 0.005 ** 4 / 4)
    q = cases.load_case("2d_jammed")
    assert (q["dim"], q["dt"], q["duration"], q["vacuum_level"], q["ground_y"]) == (2, 1e-4, 0.4, 1.0, None)
    c = cases.load_case("core_only")
    assert c["bend"] and not c["sleeve"] and c["vacuum_model"] == "none" and c["n_beads"] == 0


def test_overrides_win_and_are_checked():
    p = cases.load_case("3d_unjammed", {"vacuum_level": 0.3, "bend": False})
    assert p["vacuum_level"] == 0.3 and p["bend_EI"] == 0.0 and p["clamped_ids"] == [1]
    with pytest.raises(UserError, match=r"'vacuum_level'.*out of range"):
        cases.load_case("3d_unjammed", {"vacuum_level": 1.5})


def test_parse_override():
    assert cases.parse_override("vacuum_level=0.5") == ("vacuum_level", 0.5)
    assert cases.parse_override("bend=false") == ("bend", False)
    assert cases.parse_override("tip_force=[0,-0.02,0]") == ("tip_force", [0, -0.02, 0])
    assert cases.parse_override("vacuum_profile=half") == ("vacuum_profile", "half")


@pytest.mark.parametrize("text, match", [
    ('base = "defaults"\nvacum_level = 0.5\n', r"unknown key 'vacum_level'"),
    ('base = "defaults"\nn_core = "many"\n', r"key 'n_core' must be an integer"),
    ('base = "defaults"\ncore_length = -0.1\n', r"key 'core_length' = -0.1 out of range"),
    ('base = "defaults"\nvacuum_profile = "quarter"\n', r"key 'vacuum_profile' must be one of"),
    ('base = "defaults"\ngravity = [0, -9.81]\n', r"key 'gravity' must be a list of 3 numbers"),
    ('base = "nosuchcase"\n', r"key 'base' names"),
    ('base = "defaults"\nbend = 1\n', r"key 'bend' must be true or false"),
    ('base = "defaults"\nground_k = -900.0\n', r"key 'ground_k' = -900.0 out of range"),
    ('base = "defaults"\ncore_length = \n', r"not valid TOML"),
    # a flat key's message ends with its table name
    ('base = "defaults"\nvacuum_level = 1.5\n', r"key 'vacuum_level' = 1.5 out of range: must be <= 1 \(-\) "
                                                  r"\(flat names: vacuum_level = vacuum\.level\)$"),
    # tables: the key by its table name
    ('[vacuum]\nlevel = 1.5\n', r"key 'vacuum\.level' = 1.5 out of range: must be <= 1 \(-\) "
                                 r"\(flat names: vacuum_level = vacuum\.level\)$"),
    ('[core]\nn_nodes = "many"\n', r"key 'core\.n_nodes' must be an integer"),
    ('[core]\nlenght = 0.1\n', r"unknown key 'core\.lenght' \(similar keys: core\.n_nodes, core\.length"),
    ('[cor]\nlength = 0.1\n', r"unknown table \[cor\]"),
    ('[vacuum.membran]\nradius = 0.1\n', r"unknown table \[vacuum\.membran\]"),
])
def test_broken_case_file_names_file_and_key(tmp_path, text, match):
    path = tmp_path / "broken.toml"
    path.write_text(text)
    # The base lookup is relative to the case file: give it the defaults.
    (tmp_path / "defaults.toml").write_text((cases.CASES_DIR / "defaults.toml").read_text())
    with pytest.raises(UserError, match=match) as err:
        cases.load_case(path)
    assert "broken.toml" in str(err.value)


def test_missing_case_lists_known_ones():
    with pytest.raises(UserError, match=r"not found.*3d_jammed"):
        cases.load_case("no_such_case")


def test_stability_refusal_above_and_not_below():
    p = cases.load_case("2d_jammed")
    rep = stability.assess(p)
    limit = rep.safety * rep.dt_crit
    below = cases.load_case("2d_jammed", {"dt": 0.95 * limit})
    stability.check(below)  # no error
    above = cases.load_case("2d_jammed", {"dt": 1.05 * limit})
    with pytest.raises(stability.StabilityError, match=r"exceeds 0.5 x the critical step") as err:
        stability.check(above)
    assert f"{rep.dt_crit:.4g}" in str(err.value) and f"{1.05 * limit:.4g}" in str(err.value)
    assert stability.check(above, force=True).ok is False


def test_stability_numbers_match_formula():
    p = cases.load_case("3d_jammed")
    rep = stability.assess(p)
    k = p["contact_k_base"] * (1 + p["vacuum_gain"])
    m = p["bead_mass"] / 2
    zeta = p["contact_damping_normal"] / (2 * math.sqrt(k * m))
    assert rep.limiting.name == "contact"
    assert rep.dt_crit == pytest.approx(2 * (math.sqrt(1 + zeta ** 2) - zeta) / math.sqrt(k / m))
    # jammed contact is stiffer: the unjammed case allows a larger step
    assert stability.assess(cases.load_case("3d_unjammed")).dt_crit > rep.dt_crit


def test_stability_includes_the_rolling_tangential_spring_of_static_friction():
    # A sticking contact's tangential spring kt = k_base moves the contact point by translation
    # and rolling: for two equal solid spheres 1/m* = 2/m + 2 r^2/I = 7/m, i.e. omega^2 = 3.5 x the
    # normal spring's (2 k/m). Exact formula; it is the membrane scenes' limiting mode, and the
    # time step at which the jammed probe never settled (1.67e-4 s) is refused.
    p = cases.load_case("3d_membrane_jammed")
    rep = stability.assess(p)
    assert rep.limiting.name == "tangential"
    k, m = p["contact_k_base"], p["bead_mass"]
    normal = next(md for md in rep.modes if md.name == "contact")
    assert rep.limiting.omega == pytest.approx(math.sqrt(3.5) * math.sqrt(2 * k / m), rel=1e-12)
    assert normal.omega == pytest.approx(math.sqrt(2 * k / m), rel=1e-12)
    zeta = p["contact_damping_tangential"] / (2 * math.sqrt(k * m / 7))
    assert rep.dt_crit == pytest.approx(2 * (math.sqrt(1 + zeta ** 2) - zeta) / rep.limiting.omega, rel=1e-12)
    with pytest.raises(stability.StabilityError, match="tangential spring"):
        stability.check(cases.load_case("3d_membrane_jammed", {"dt": 1.67e-4}))
    # the membrane cases refuse above 0.25 dt_crit (a packed sticking sleeve buzzes at 0.5)
    assert rep.safety == 0.25 and rep.ok
    with pytest.raises(stability.StabilityError, match="exceeds 0.25 x the critical step"):
        stability.check(cases.load_case("3d_membrane_jammed", {"dt": 0.3 * rep.dt_crit}))
    # without static friction (the report's scenes) there is no such mode
    assert "tangential" not in [md.name for md in stability.assess(cases.load_case("3d_jammed")).modes]
