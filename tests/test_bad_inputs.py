"""Bad input to fix membrane/bag, fix core/contact, fix settle/stop and fix restart/verlet: a clear error that
names the fix and the culprit (keyword, triangle, node, group, restart, newton, periodic, dimension), never
a crash or a silent run.

Reference: the message, matched by the fix's style and a culprit word (regex, case-insensitive), so that
wording may change while the naming stays. Tests of checks the plugin does not make yet are in the group at
the end, marked xfail (strict: once the check exists they pass, and the mark must go).
"""
from __future__ import annotations

import re
import struct

import numpy as np
import pytest

import bagkit as bk
import test_core_contact as tcc
from deckkit import atom, header

pytestmark = pytest.mark.liggghts

NEEDS_SRC = pytest.mark.xfail(reason="needs the src check of branch plugin", strict=True)


def assert_names(run, style: str, culprit: str) -> None:
    """The run failed with one ERROR line naming `style` and matching `culprit` (a regex)."""
    assert run.returncode != 0, "the run did not stop"
    line = run.error
    assert line.count("\n") == 0 and "ERROR" in line, line
    assert style in line, line
    assert re.search(culprit, line, re.IGNORECASE), f"{culprit!r} not in: {line}"


# ----------------------------------------------------------------------------- fix membrane/bag

BAG = "Fix membrane/bag"


def bag_files(tmp_path, bag=None):
    bag = bag or bk.cylinder(0.01, 0.02, 8, 2)
    info = bk.write_bag(tmp_path, bag, 1000.0, 1e-3, 5e-4)
    return bag, info


def bag_line(tmp_path, extra="tip_cap free") -> str:
    return (f"fix bag bag membrane/bag mesh {tmp_path / 'bag.mesh'} youngs 1e6 thickness 1e-3 poisson 0.3 "
            f"pressure -100 level 1 {extra}\n")


def bag_deck(tmp_path, info, line=None, tail="run 0\n", head_extra="") -> str:
    return (bk.head(str(tmp_path / "bag.data")) + head_extra + bk.role_groups(info["ranges"])
            + (line if line is not None else bag_line(tmp_path)) + tail)


def edit_mesh(tmp_path, edit) -> None:
    mesh = tmp_path / "bag.mesh"
    lines = mesh.read_text().splitlines()
    edit(lines)
    mesh.write_text("\n".join(lines) + "\n")


def triangle_lines(lines):
    start = lines.index("Triangles") + 1
    return start, [i for i in range(start, len(lines)) if lines[i].strip()]


def test_bag_one_triangle_turned_inward_is_named(tmp_path, run_deck):
    _, info = bag_files(tmp_path)

    def flip(lines):
        start, _ = triangle_lines(lines)
        a, b, c, kind = lines[start].split()
        lines[start] = f"{a} {c} {b} {kind}"
    edit_mesh(tmp_path, flip)
    assert_names(run_deck(bag_deck(tmp_path, info), expect_ok=False), BAG, r"triangle")


def test_bag_every_triangle_inward_is_named(tmp_path, run_deck):
    _, info = bag_files(tmp_path)

    def flip_all(lines):
        _, rows = triangle_lines(lines)
        for i in rows:
            a, b, c, kind = lines[i].split()
            lines[i] = f"{a} {c} {b} {kind}"
    edit_mesh(tmp_path, flip_all)
    assert_names(run_deck(bag_deck(tmp_path, info), expect_ok=False), BAG, r"triangle.*point in|volume")


def test_bag_zero_area_triangle_is_named(tmp_path, run_deck):
    # a tetrahedron whose fourth node lies on the line through two others: two of its triangles have no area
    bag = bk.tetrahedron(0.01)
    bag.x[3] = 0.5 * (bag.x[0] + bag.x[1])
    _, info = bag_files(tmp_path, bag)
    assert_names(run_deck(bag_deck(tmp_path, info, bag_line(tmp_path, extra="")), expect_ok=False), BAG,
                 r"triangle.*(no area|zero)")


def test_bag_missing_atom_is_named(tmp_path, run_deck):
    # the data file lacks the atom of the mesh's last node
    bag, info = bag_files(tmp_path)
    last = bag.first_tag + len(bag.x) - 1
    data = tmp_path / "bag.data"
    lines = data.read_text().splitlines()
    body = lines.index("Atoms")
    lines = lines[:body] + [ln for ln in lines[body:] if not ln.startswith(f"{last} ")]
    assert lines[2] == f"{len(bag.x)} atoms"
    lines[2] = f"{len(bag.x) - 1} atoms"
    data.write_text("\n".join(lines) + "\n")
    info["ranges"] = {k: (a, min(b, last - 1)) for k, (a, b) in info["ranges"].items()}
    run = run_deck(bag_deck(tmp_path, info), expect_ok=False)
    assert_names(run, BAG, rf"node {last}\b.*(not exist|missing)")


def test_bag_duplicate_node_is_named(tmp_path, run_deck):
    _, info = bag_files(tmp_path)

    def duplicate(lines):
        k = lines.index("Nodes") + 1
        lines.insert(k + 1, lines[k])
        lines[1] = f"nodes {int(lines[1].split()[1]) + 1}"
    edit_mesh(tmp_path, duplicate)
    assert_names(run_deck(bag_deck(tmp_path, info), expect_ok=False), BAG, r"node \d+ .*(twice|duplicate)")


def test_bag_triangle_repeating_a_node_is_named(tmp_path, run_deck):
    _, info = bag_files(tmp_path)

    def repeat(lines):
        start, _ = triangle_lines(lines)
        a, b, c, kind = lines[start].split()
        lines[start] = f"{a} {a} {c} {kind}"
    edit_mesh(tmp_path, repeat)
    assert_names(run_deck(bag_deck(tmp_path, info), expect_ok=False), BAG, r"triangle.*repeats a node")


@pytest.mark.parametrize("extra, culprit", [
    ("tip_cap sideways", r"tip_cap"),
    ("tip_cap core", r"tip_cap core.*core"),
    ("", r"cap nodes.*(core|tip_cap)"),
])
def test_bag_bad_tip_cap_is_named(tmp_path, run_deck, extra, culprit):
    _, info = bag_files(tmp_path)
    assert_names(run_deck(bag_deck(tmp_path, info, bag_line(tmp_path, extra=extra)), expect_ok=False), BAG, culprit)


def test_bag_tip_cap_on_a_one_atom_core_is_named(tmp_path, run_deck):
    core = np.array([[0.02, 0.0, 0.0]])
    bag = bk.cylinder(0.01, 0.02, 8, 2)
    info = bk.write_bag(tmp_path, bag, 1000.0, 1e-3, 5e-4, core=core)
    deck = bag_deck(tmp_path, info, bag_line(tmp_path, extra="core core"), head_extra="group core id 1\n")
    assert_names(run_deck(deck, expect_ok=False), BAG, r"core group 'core' has 1 atoms?")


def test_bag_lost_node_is_named(tmp_path, run_deck):
    # a skin node thrown out of the box (5 cm in the first step, the box's margin is 1 cm): at the next
    # re-neighbouring it is gone, and the triangles that need it stop the run naming the node and the word lost
    bag, info = bag_files(tmp_path)
    skin = info["ranges"]["skin"][0]
    deck = bag_deck(tmp_path, info, tail=(f"group flier id {skin}\nvelocity flier set 0 0 5000\n"
                                          "fix nve skin nve\ntimestep 1e-5\nrun 200\n"))
    run = run_deck(deck, expect_ok=False)
    assert_names(run, BAG, rf"node {skin}\b.*lost")


def bag_restart(tmp_path, run_deck, region: bool):
    """A bag inflated for 100 steps writing restart.100, with or without a region level."""
    _, info = bag_files(tmp_path)
    zone = "region half level 0.5" if region else ""
    text = (bk.head(str(tmp_path / "bag.data")) + bk.role_groups(info["ranges"])
            + "region half block -1 0.01 -1 1 -1 1 units box\n" + bag_line(tmp_path, extra=f"tip_cap free {zone}")
            + "fix nve skin nve\ntimestep 1e-5\nrestart 100 restart.*\nrun 100\n")
    return run_deck(text), info


def resume_deck(tmp_path, restart, extra) -> str:
    return ("units si\natom_style sphere\natom_modify map array sort 0 0\nboundary f f f\nnewton off\n"
            f"communicate single vel yes\nread_restart {restart}\nneighbor 0.001 bin\n"
            "neigh_modify delay 0 exclude type 4 4\ntimestep 1e-5\n"
            "region half block -1 0.01 -1 1 -1 1 units box\n" + bag_line(tmp_path, extra=extra)
            + "fix nve skin nve\nrun 10\n")


def test_bag_restart_of_another_mesh_is_named(tmp_path, run_deck):
    first, info = bag_restart(tmp_path, run_deck, region=False)

    def drop_two(lines):  # another mesh: the two triangles of one quad split the other way
        start, rows = triangle_lines(lines)
        lines[rows[0]], lines[rows[1]] = lines[rows[1]], lines[rows[0]]
    edit_mesh(tmp_path, drop_two)
    run = run_deck(resume_deck(tmp_path, first.path("restart.100"), "tip_cap free"), expect_ok=False)
    assert_names(run, BAG, r"restart")


def test_bag_restart_with_fewer_zones_is_named(tmp_path, run_deck):
    first, _ = bag_restart(tmp_path, run_deck, region=True)
    run = run_deck(resume_deck(tmp_path, first.path("restart.100"), "tip_cap free"), expect_ok=False)
    assert_names(run, BAG, r"restart.*(zone|region)")


# ----------------------------------------------------------------------------- fix core/contact

CC = "Fix core/contact"


def core_deck(head=None, core_points=((0, 0, 0), (0.0075, 0, 0), (0.015, 0, 0)), line=None, tail="run 1\n") -> str:
    head = head or header(ntypes=2, sort=False)
    return (head + tcc.hooke_props() + tcc.atoms(1, core_points) + tcc.atoms(2, [(0.005, tcc.RC + tcc.RB - 1e-4, 0)])
            + f"set type 1 diameter {2 * tcc.RC} density {tcc.RHO_C}\nset type 2 diameter {2 * tcc.RB} "
              f"density {tcc.RHO_B}\n"
            + "group core type 1\ngroup beads type 2\n" + (line or tcc.contact_line())
            + "fix i beads nve/sphere\ntimestep 1e-5\n" + tail)


@pytest.mark.parametrize("head, culprit", [
    (header(ntypes=2, sort=False, dim=2, periodic="f f p", box=(-0.1, 0.1, -0.1, 0.1, -0.01, 0.01)),
     r"2-?d|dimension"),
    (header(ntypes=2, sort=False, periodic="p f f"), r"periodic"),
    (header(ntypes=2, sort=False).replace("newton off", "newton on"), r"newton"),
], ids=["2d", "periodic", "newton"])
def test_core_contact_box_and_settings_are_named(run_deck, head, culprit):
    points = ((0, 0, 0), (0.0075, 0, 0), (0.015, 0, 0))
    deck = core_deck(head=head, core_points=points)
    if "dimension 2" in head:  # atoms in the plane z = 0 (LIGGGHTS 2d)
        deck = deck.replace("fix i beads nve/sphere", "fix i beads nve/sphere\nfix e2 all enforce2d")
    assert_names(run_deck(deck, expect_ok=False), CC, culprit)


def test_core_contact_one_atom_core_is_named(run_deck):
    assert_names(run_deck(core_deck(core_points=((0, 0, 0),)), expect_ok=False), CC, r"group 'core' has 1 atoms?")


def test_core_contact_same_group_for_beads_and_core_is_named(run_deck):
    line = "fix cc core core/contact core core radius 0.005\n"
    assert_names(run_deck(core_deck(line=line), expect_ok=False), CC, r"group")


def test_core_contact_lost_core_atom_is_named(run_deck):
    # a core node thrown out of the box: the fix's axis is broken, and it says which atom
    tail = "group flier id 2\nvelocity flier set 0 0 100\nfix mc core nve\nrun 200\n"
    assert_names(run_deck(core_deck(tail=tail), expect_ok=False), CC, r"core atom (ID )?2\b.*lost")


# ----------------------------------------------------------------------------- fix settle/stop, fix restart/verlet

SETTLE_DECK = (header(box=(-1, 1, -1, 1, -1, 1), sort=False) + atom(1, 0.0) + "set atom 1 diameter 0.02 density 1000\n"
               + "group tip id 1\nfix settle all settle/stop {args}\nfix nve all nve/sphere\n"
               + "run_style verlet/settle\ntimestep 1e-4\nrun 10\n")


@pytest.mark.parametrize("args, culprit", [
    ("window 5 ke_max 1", r"every"),
    ("every 10 ke_max 1", r"window"),
    ("every 0 window 5 ke_max 1", r"\bevery\b.*\binteger\b.*\b0\b"),
    ("every 1.5 window 5 ke_max 1", r"\bevery\b.*\binteger\b.*\b1\.5\b"),
    ("every 10 window 5 ke_max -1", r"\bke_max\b.*>= ?0\b.*-1\b"),
    ("every 10 window 5 ratio_max -0.5", r"\bratio_max\b.*>= ?0\b.*-0\.5\b"),
    ("every 10 window 5 ke_max 1 after -2", r"after"),
    ("every 10 window 5 tip tip", r"tip.*vmax"),
    ("every 10 window 5 vmax 0 tip tip", r"vmax"),
    ("every 10 window 5 ke_max", r"ke_max.*needs a value"),
])
def test_settle_stop_argument_errors_are_named(run_deck, args, culprit):
    assert_names(run_deck(SETTLE_DECK.format(args=args), expect_ok=False), "Fix settle/stop", culprit)


RV_DECK = (header(box=(-1, 1, -1, 1, -1, 1), sort=False) + atom(1, 0.0) + "set atom 1 diameter 0.02 density 1000\n"
           + "group one id 1\n{fix}\nfix nve all nve/sphere\ntimestep 1e-4\nrun 10\n")


@pytest.mark.parametrize("fix, culprit", [
    ("fix rv one restart/verlet every 10", r"group must be all.*'one'"),
    ("fix rv all restart/verlet every", r"every.*needs"),
    ("fix rv all restart/verlet every -5", r"every.*>= 0.*-5"),
    ("fix rv all restart/verlet often 10", r"unknown keyword 'often'"),
])
def test_restart_verlet_argument_errors_are_named(run_deck, fix, culprit):
    assert_names(run_deck(RV_DECK.format(fix=fix), expect_ok=False), "Fix restart/verlet", culprit)


# The head of every fix's global restart state (src/restart_blob.h): the tag "jamrod" as a double, the layout
# version, the count of values that follow (doubles, little-endian on this machine as LIGGGHTS writes them).
BLOB_TAG = struct.pack("<d", 116873213357924.0)


@pytest.mark.parametrize("field, value, culprit", [
    (0, 1.0, r"restart file.*not in this build's layout"),
    (1, 7.0, r"restart file.*layout version 7\b.*reads version 1\b"),
    (2, 4.0, r"restart file holds 4 values.*expects 1\b"),
], ids=["tag", "version", "count"])
def test_restart_state_of_another_layout_is_named(run_deck, field, value, culprit):
    # fix restart/verlet's state (version 1, one value: the simulated time) written at step 10, its head
    # edited in the file: the resume must refuse it naming the fix, not read values into the wrong places
    deck = RV_DECK.format(fix="fix rv all restart/verlet every 10").replace("run 10", "restart 10 restart.*\nrun 10")
    first = run_deck(deck)
    data = bytearray(first.path("restart.10").read_bytes())
    at = data.find(BLOB_TAG)
    assert at >= 0 and data.find(BLOB_TAG, at + 1) < 0, "one fix state in the file"
    assert struct.unpack_from("<2d", data, at + 8) == (1.0, 1.0)
    struct.pack_into("<d", data, at + 8 * field, value)
    first.path("restart.bad").write_bytes(bytes(data))
    resume = ("units si\natom_style sphere\natom_modify map array sort 0 0\nboundary f f f\nnewton off\n"
              f"read_restart {first.path('restart.bad')}\nfix rv all restart/verlet every 10\n"
              "fix nve all nve/sphere\ntimestep 1e-4\nrun 10\n")
    assert_names(run_deck(resume, expect_ok=False), "Fix restart/verlet", culprit)


def test_restart_verlet_without_spins_is_named(run_deck):
    deck = ("units si\natom_style atomic\natom_modify map array sort 0 0\nboundary f f f\n"
            "region box block -1 1 -1 1 -1 1 units box\ncreate_box 1 box\ncreate_atoms 1 single 0 0 0 units box\n"
            "mass 1 1.0\nfix rv all restart/verlet every 10\nfix nve all nve\ntimestep 1e-4\nrun 10\n")
    assert_names(run_deck(deck, expect_ok=False), "Fix restart/verlet", r"atom_style sphere|torque|omega")


# ----------------------------------------------------------------------------- checks the plugin does not make yet
# Each passes once src/ checks the input and names the culprit (then its mark must go: strict xfail).

def test_bag_free_tip_cap_without_cap_nodes_is_named(tmp_path, run_deck):
    # `tip_cap free` given for a mesh without cap nodes: the keyword has nothing to act on
    bag = bk.cylinder(0.01, 0.02, 8, 2, cap="skin", base="skin")
    _, info = bag_files(tmp_path, bag)
    assert_names(run_deck(bag_deck(tmp_path, info, bag_line(tmp_path, extra="tip_cap free")), expect_ok=False),
                 BAG, r"tip_cap")
