"""Scenes on the core's smooth surface and per-body materials (core_surface, contact_law; docs/core_contact.md, "Scenes").

References independent of the pipeline: the static equilibrium of a bead pressed on the core
(hooke: F = k_base delta; hertz: F = 4/3 Y* sqrt(R_e) delta^(3/2) with Y* formed here from the case's
bead and core materials and the sphere-on-cylinder radius R_e = sqrt(R' r)), the derivative of the
Hertz force by finite differences, and the case keys' error messages.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from jamrod.case import stability
from jamrod.case.cases import load_case
from jamrod.deck.scene import render_case
from jamrod.run import runner
from postproc import read_dump
from postproc.errors import UserError
from postproc.log import column, read_log

from deckkit import atoms, header, thermo

SMOOTH = {"core_surface": "smooth", "contact_law": "hertz"}


def _deck_values(text: str) -> dict:
    """Every `variable NAME index|equal VALUE` of a rendered deck whose value is a number."""
    out = {}
    for name, value in re.findall(r"^variable (\w+) (?:index|equal) (\S+)", text, flags=re.M):
        try:
            out[name] = float(value)
        except ValueError:
            pass
    return out


def _contact_lines(text: str, keep: tuple) -> str:
    """The rendered deck's lines starting with one of ``keep``, with its variables substituted."""
    values = _deck_values(text)
    lines = [ln.split("#")[0].rstrip() for ln in text.splitlines() if ln.startswith(keep)]
    return "\n".join(re.sub(r"\$\{(\w+)\}", lambda m: repr(values[m.group(1)]), ln) for ln in lines) + "\n"


def hertz_overlap(p, force: float) -> float:
    """delta of a bead pressed with ``force`` on the core's smooth surface, from the case's materials."""
    ystar = 1.0 / ((1 - p.core_poisson_ratio ** 2) / p.core_youngs_modulus
                   + (1 - p.bead_poisson_ratio ** 2) / p.bead_youngs_modulus)
    rb, rc = p.bead_radius, p.core_radius
    re_ = math.sqrt(rb * rc / (rb + rc) * rb)
    return (3.0 * force / (4.0 * ystar * math.sqrt(re_))) ** (2.0 / 3.0)


@pytest.mark.liggghts
@pytest.mark.parametrize("law", ["hertz", "hooke"])
def test_bead_on_the_scene_core_rests_at_the_overlap_its_materials_imply(run_deck, law):
    # The membrane probe's contact lines as the scene renders them (materials, pair, fix core/contact),
    # one bead pressed with the membrane's bead load p_max pi r^2 onto a held straight core at mid-segment.
    # Reference: the pair of materials' static law, formed here (hertz_overlap; hooke: F / k_base).
    # Tolerance 0.5 %: the damped normal oscillation (damping ratio 0.2 from restitution 0.5, or the
    # hooke dashpot) has decayed far below it after the run; a wrong modulus, radius or law misses by more.
    p = load_case("3d_membrane_jammed", dict(SMOOTH, contact_law=law))
    text = render_case(p)
    force = p.membrane_pressure * math.pi * p.bead_radius ** 2
    expect = hertz_overlap(p, force) if law == "hertz" else force / p.contact_k_base
    rc, rb, dx = p.core_radius, p.bead_radius, p.rest_length
    core = [(dx * k, 0.0, 0.0) for k in range(5)]
    bead = [(2.5 * dx, rc + rb - 0.9 * expect, 0.0)]
    deck = (header(box=(-0.05, 0.1, -0.05, 0.05, -0.05, 0.05), ntypes=3, sort=False)
            + "neigh_modify exclude type 1 1 exclude type 1 2\n"
            + _contact_lines(text, ("soft_particles", "fix m_", "fix kn ", "fix kt ", "fix gn ", "fix gt ",
                                    "fix mu ", "pair_style", "pair_coeff"))
            + atoms(1, core) + atoms(2, bead)
            + f"set type 1 diameter {2 * rc} density {p.core_density}\n"
            + f"set type 2 diameter {2 * rb} density {p.bead_density}\n"
            + "group core type 1\ngroup beads type 2\n" + _contact_lines(text, ("fix cc ",))
            + f"fix push beads addforce 0 {-force} 0\nfix integ beads nve/sphere\ntimestep 1e-5\n"
            + "dump d all custom 40000 dump.a id type x y z\ndump_modify d sort id format \"%d %d %.17g %.17g %.17g\"\n"
            + thermo("f_cc[1]", "f_cc[4]", every=40000) + "run 40000\n")
    assert ("law hertz" in deck) == (law == "hertz")
    run = run_deck(deck)
    x = read_dump(run.path("dump.a")).positions[-1]
    delta = rc + rb - math.hypot(x[-1, 1], x[-1, 2])
    assert delta == pytest.approx(expect, rel=5e-3)
    t = read_log(run.log_path)[-1]
    assert column(t, "f_cc[1]").iloc[-1] == 1
    assert column(t, "f_cc[4]").iloc[-1] == pytest.approx(force, rel=5e-3)


@pytest.mark.liggghts
def test_smooth_surface_case_renders_and_runs(tmp_path):
    # The jammed membrane probe on the smooth surface with Hertz materials, 400 steps: the deck has the
    # core contact before the chain fix, the node spheres excluded from the pair (fix core/contact's
    # set-up refuses a bead-core pair in the pair's list), and the run ends ok with finite contact output.
    p = load_case("3d_membrane_jammed", dict(SMOOTH, duration=0.01, thermo_count=4, restart_interval=0.0))
    text = render_case(p)
    assert text.index("core/contact") < text.index("chain/kelvinvoigt")
    assert "exclude type 1 1 exclude type 1 2" in text and "pair_style gran model hertz tangential history" in text
    info = runner.run_case(p, run_dir=tmp_path / "run", quiet=True, plot=False)
    assert info["status"] == "ok", info
    t = read_log(tmp_path / "run" / "log.liggghts")[-1]
    assert np.isfinite(column(t, "f_cc").to_numpy()).all()
    assert int(column(t, "Step").iloc[-1]) == p.steps


def test_existing_cases_keep_the_node_spheres_and_hooke():
    # Every case that does not opt in renders the seed's contacts (the checked-in decks are compared
    # line by line in test_decks.py): no core/contact, no hertz.
    for name in ("3d_jammed", "2d_unjammed", "3d_half_jammed"):
        text = render_case(load_case(name))
        assert "core/contact" not in text and "hertz" not in text


@pytest.mark.parametrize("overrides, key", [
    ({"core_surface": "capsule"}, "core_surface"),
    ({"contact_law": "mindlin"}, "contact_law"),
    ({"bead_poisson_ratio": 0.7}, "bead_poisson_ratio"),
    ({"core_restitution": 0.0}, "core_restitution"),
    ({"bead_youngs_modulus": -1.0}, "bead_youngs_modulus"),
])
def test_bad_material_and_surface_keys_name_the_key(overrides, key):
    with pytest.raises(UserError, match=f"'{key}'"):
        load_case("3d_membrane_jammed", overrides)


@pytest.mark.parametrize("case, overrides, key", [
    ("3d_jammed", {"contact_law": "hertz"}, "contact_law"),          # vacuum/contact scales hooke only
    ("3d_jammed", {"core_surface": "smooth"}, "core_surface"),       # nor fix core/contact's contacts
    ("core_only", {"core_surface": "smooth"}, "core_surface"),       # no beads
])
def test_inconsistent_combinations_name_the_key(case, overrides, key):
    with pytest.raises(UserError, match=f"key '{key}'"):
        load_case(case, overrides)


def test_restitution_of_a_pair_is_the_softer_bodys():
    # _derive_materials: the softer body's restitution (core 5e4 Pa against beads 2.5e7 Pa).
    p = load_case("3d_membrane_jammed", dict(SMOOTH, core_restitution=0.3, bead_restitution=0.8,
                                             ground_restitution=0.6))
    e = p.material_restitution
    assert e[0][1] == e[1][0] == 0.3            # bead-core: the core's
    assert e[1][1] == 0.8                       # bead-bead
    assert e[1][2] == pytest.approx(0.7)        # bead-ground, equal moduli: the mean


def test_hertz_mode_stiffness_is_the_force_derivative():
    # stability.hertz_stiffness: Sn = dF/d(delta) of F = 4/3 Y* sqrt(R) delta^1.5, against a central
    # difference of that force (1e-6 relative: the difference's truncation error at h = 1e-4 delta).
    y1, nu1, y2, nu2, r = 2.5e7, 0.33, 5e4, 0.49, 0.003
    sn, kt, delta = stability.hertz_stiffness(0.4, y1, nu1, y2, nu2, r)
    ystar = 1.0 / ((1 - nu1 ** 2) / y1 + (1 - nu2 ** 2) / y2)
    force = lambda d: 4.0 / 3.0 * ystar * math.sqrt(r) * d ** 1.5  # noqa: E731
    assert force(delta) == pytest.approx(0.4, rel=1e-12)
    h = 1e-4 * delta
    assert sn == pytest.approx((force(delta + h) - force(delta - h)) / (2 * h), rel=1e-6)
    # and the modes name the bead-surface contact of a smooth scene
    names = [m.name for m in stability.modes(load_case("3d_membrane_jammed", SMOOTH))]
    assert "hertz bead-surface" in names and "mindlin bead-bead" in names
