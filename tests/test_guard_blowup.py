"""fix guard/blowup: its outputs and stops against their definitions (src/fix_guard_blowup.h).

References computed here from the deck's own numbers: the group's kinetic energy sum m |v|^2 / 2, the largest
overlap over the smaller radius of a pair, and which atom or pair a stop names.
"""
from __future__ import annotations

import math

import pytest

from postproc.log import column, read_log

from deckkit import atoms, header, materials, thermo

pytestmark = pytest.mark.liggghts

R1, R2, RHO = 0.002, 0.003, 1000.0


def two_beads(guard: str, v=(0.3, -0.1), overlap=2e-4, steps=1) -> str:
    """Two beads of radii R1, R2 overlapping by `overlap` along x, moving along x at v (no integration of
    the contact's effect matters for one step: kn is soft), and a third far away at rest."""
    d = R1 + R2 - overlap
    return (header(sort=False) + materials(kn=1.0)
            + atoms(1, [(0.0, 0.0, 0.0), (d, 0.0, 0.0), (0.05, 0.05, 0.05)])
            + f"set atom 1 diameter {2 * R1}\nset atom 2 diameter {2 * R2}\nset atom 3 diameter {2 * R1}\n"
            + f"set group all density {RHO}\n"
            + f"group a1 id 1\ngroup a2 id 2\nvelocity a1 set {v[0]} 0 0\nvelocity a2 set {v[1]} 0 0\n"
            + f"fix guard all guard/blowup {guard}\nfix nve all nve/sphere\ntimestep 1e-7\n"
            + thermo("f_guard[1]", "f_guard[2]", "f_guard[3]") + f"run {steps}\n")


def mass(r: float) -> float:
    return RHO * 4.0 / 3.0 * math.pi * r ** 3


def test_outputs_are_the_kinetic_energy_and_the_overlap_over_the_smaller_radius(run_deck):
    # after one step of 1e-7 s: the beads moved by 3e-8 m (the overlap by 1.5e-4 of itself), the contact did
    # F v dt = 6e-12 J of work (4e-6 of the energy): tolerances 1e-5 (energy), 5e-4 (overlap)
    run = run_deck(two_beads("every 1 overlap_max 0.5"))
    t = read_log(run.log_path)[-1]
    ke = 0.5 * mass(R1) * 0.3 ** 2 + 0.5 * mass(R2) * 0.1 ** 2
    assert column(t, "f_guard[1]").iloc[-1] == pytest.approx(ke, rel=1e-5)
    assert column(t, "f_guard[2]").iloc[-1] == pytest.approx(2e-4 / R1, rel=5e-4)   # the smaller radius
    assert column(t, "f_guard[3]").iloc[-1] >= 1


@pytest.mark.parametrize("guard, message", [
    # checked at the set-up (step 0) already; atom 1 carries the most energy, 1.508e-6 J of 2.073e-6 J
    ("ke_max 1e-9", r"run blew up at step 0: kinetic energy of group 'all' 2\.0734\de-06 J exceeds ke_max 1e-09 J "
                    r"\(fastest: atom ID 1 with 1\.5079\de-06 J\)"),
    ("overlap_max 0.05", r"run blew up at step 0: overlap of atom IDs 1 and 2 is 0\.1 of the smaller radius"),
])
def test_a_bound_passed_stops_the_run_naming_the_culprit(run_deck, guard, message):
    import re
    run = run_deck(two_beads(guard), expect_ok=False)
    assert run.returncode != 0 and re.search("jamrod-status: unstable Fix guard/blowup: " + message, run.error), \
        run.error


def test_bounds_not_passed_let_the_run_finish(run_deck):
    ke = 0.5 * mass(R1) * 0.3 ** 2 + 0.5 * mass(R2) * 0.1 ** 2
    run = run_deck(two_beads(f"ke_max {1.01 * ke!r} overlap_max {0.11!r}", steps=3))
    assert run.returncode == 0
