"""The skin's pure kernels: shell hinges, membrane laws, the bead-skin contact geometry
(src/shell_hinge.h, src/skin_law.h, src/skin_contact.h; docs/skin.md).

Each kernel has a C++ test program, tests/kernels/test_NAME.cpp, built with plain g++ by
`make build/test_NAME` (no LIGGGHTS). A program prints one line per check,
``check NAME ERROR TOLERANCE ok|FAIL``, and the numbers docs/skin.md quotes as ``value NAME X``.
The references (central differences, closed forms, an independent second implementation,
conservation laws, Lipschitz bounds) and the reason for each tolerance are in the programs'
comments next to each check; here every expected check must be printed, once, and be within its
bound. test_skin_modes finds the fastest mode of the bag's cylinder with bending added (the time
step). The hinge program also reads the bag's own cylinder mesh (jamrod/case/bag_mesh.py at the
probe's and the device's sizes), unrolled into a flat strip. The last test compares the St
Venant-Kirchhoff kernel with fix membrane/bag itself: its energy and forces from `run 0`.
"""
from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

import bagkit as bk
from jamrod.case import bag as bag_case
from jamrod.case import cases
from jamrod.case.bag_mesh import bag_mesh

ROOT = Path(__file__).resolve().parents[1]

HINGE_CHECKS = [
    "hinge_angle_exact", "hinge_fold_wraps", "hinge_right_angle_rest", "hinge_forces_fd", "hinge_force_balance",
    "hinge_moment_balance", "hinge_rigid_energy", "hinge_rigid_force", "hinge_rotated_energy",
    "hinge_rotated_forces", "hinge_equilateral_cylinder", "hinge_nu_sphere", "hinge_nu_saddle",
    "hinge_fastest_mode",
]
STRIP_CHECKS = ["hinge_bag_strip_cylinder", "hinge_bag_curved_reference"]
LAW_CHECKS = [
    "svk_energy_textbook", "svk_forces_textbook", "svk_forces_fd", "neo_hookean_forces_fd", "svk_rigid_energy",
    "svk_rigid_force", "svk_rotated_energy", "svk_rotated_forces", "neo_hookean_rigid_energy",
    "neo_hookean_rigid_force", "neo_hookean_rotated_energy", "neo_hookean_rotated_forces",
    "neo_hookean_uniaxial_lateral", "neo_hookean_uniaxial_load", "svk_uniaxial_lateral", "svk_uniaxial_load",
    "svk_cauchy_uniaxial",
    "neo_hookean_thickness",
    "tube_stresses_virtual_work", "tube_stresses_cauchy", "tube_axial_stretch_free", "tube_pressure",
    "discrete_tube_pressure", "discrete_tube_closed_end", "small_strain_energy_order", "small_strain_force_order",
    "small_strain_energy", "small_strain_force",
]
CONTACT_CHECKS = [
    "contact_nearest_point_independent", "contact_weights", "contact_every_feature_seen",
    "contact_flat_same_overlap", "contact_flat_normal", "contact_drag_overlap", "contact_drag_normal",
    "contact_drag_weights", "contact_drag_crossed_edge_and_vertex", "contact_off_edge_overlap",
    "contact_off_edge_normal", "contact_ridge_normal_continuous", "contact_ridge_overlap_continuous",
    "contact_valley_overlap_continuous", "contact_valley_normal_jump", "contact_spans_many_facets",
    "contact_one_overlap_exact", "contact_order_independent", "contact_prism_roughness",
    "contact_bag_roughness_order", "contact_force_balance", "contact_moment_balance", "contact_power", "contact_effective_mass",
    "contact_normal_rate", "contact_rates_every_kind",
]
MODES_CHECKS = [f"modes_{kind}_{a}" for a in ("1mm", "0.5mm", "0.25mm")
                for kind in ("membrane", "bending", "weyl_lower", "weyl_upper")]


def build(name: str) -> Path:
    proc = subprocess.run(["make", "-s", f"build/test_{name}"], cwd=ROOT, capture_output=True, text=True)
    if proc.returncode:
        pytest.fail(f"make build/test_{name} failed:\n{proc.stdout}\n{proc.stderr}")
    return ROOT / "build" / f"test_{name}"


class Output:
    """A test program's checks {name: (error, tolerance, ok)}, values {name: x} and exit status."""

    def __init__(self, text: str, status: int):
        self.text, self.status = text, status
        self.checks, self.values, self.repeated = {}, {}, []
        for line in text.splitlines():
            w = line.split()
            if w and w[0] == "check" and len(w) == 5:
                if w[1] in self.checks:
                    self.repeated.append(w[1])
                self.checks[w[1]] = (float(w[2]), float(w[3]), w[4] == "ok")
            elif w and w[0] == "value" and len(w) == 3:
                self.values[w[1]] = float(w[2])


def run(name: str, *args: str) -> Output:
    exe = build(name)
    proc = subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=300)
    return Output(proc.stdout + proc.stderr, proc.returncode)


def strip_file(path: Path, length: float, radius: float, spacing: float) -> Path:
    """The cylinder of bag_mesh(length, radius, spacing) unrolled: nodes (x, R phi), the triangles
    with all three nodes on the cylinder except those across the seam phi = 0 (format in
    tests/kernels/test_shell_hinge.cpp)."""
    mesh = bag_mesh(length, radius, spacing)
    on = np.abs(np.hypot(mesh.nodes[:, 1], mesh.nodes[:, 2]) - radius) < 1e-9 * radius
    tri = mesh.triangles[np.all(on[mesh.triangles], axis=1)]
    phi = np.mod(np.arctan2(mesh.nodes[:, 2], mesh.nodes[:, 1]), 2.0 * math.pi)
    tri = tri[np.ptp(phi[tri], axis=1) < math.pi]
    used = np.unique(tri)
    index = -np.ones(len(mesh.nodes), dtype=int)
    index[used] = np.arange(len(used))
    lines = [f"radius {radius!r}", f"nodes {len(used)}"]
    lines += [f"{float(mesh.nodes[i, 0])!r} {float(radius * phi[i])!r}" for i in used]
    lines.append(f"triangles {len(tri)}")
    lines += [" ".join(str(int(v)) for v in t) for t in index[tri]]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def hinge():
    return run("shell_hinge")


@pytest.fixture(scope="module", params=["3d_bag_probe", "3d_bag_jammed"])
def hinge_strip(request, tmp_path_factory):
    case = cases.load_case(request.param)
    path = tmp_path_factory.mktemp("strip") / "strip.txt"
    strip_file(path, case.core_length, case.skin_radius, bag_case.node_spacing(case))
    return run("shell_hinge", str(path))


@pytest.fixture(scope="module")
def law():
    return run("skin_law")


@pytest.fixture(scope="module")
def contact():
    return run("skin_contact")


@pytest.fixture(scope="module")
def modes():
    return run("skin_modes")


def assert_check(out: Output, name: str):
    assert name in out.checks, f"check {name} not printed:\n{out.text[-3000:]}"
    error, tolerance, ok = out.checks[name]
    assert ok and error <= tolerance, f"{name}: error {error:.3e} above its tolerance {tolerance:.3e}"


def assert_complete(out: Output, expected: list[str]):
    """Exactly the expected checks, each once, and an exit status of 0 (no check failed)."""
    assert not out.repeated, f"checks printed twice: {out.repeated}"
    assert sorted(out.checks) == sorted(expected), (sorted(set(out.checks) - set(expected)),
                                                    sorted(set(expected) - set(out.checks)))
    assert out.status == 0, out.text[-3000:]


@pytest.mark.parametrize("name", HINGE_CHECKS)
def test_hinge(hinge, name):
    assert_check(hinge, name)


@pytest.mark.parametrize("name", STRIP_CHECKS)
def test_hinge_on_the_bags_mesh(hinge_strip, name):
    """The bag's cylinder (probe and device sizes) bent to a cylinder: D kappa^2 / 2 per unit area
    within 2 % in every direction, from a flat and from its own curved reference."""
    assert_check(hinge_strip, name)


def test_hinge_program_complete(hinge, hinge_strip):
    assert_complete(hinge, HINGE_CHECKS)
    assert_complete(hinge_strip, HINGE_CHECKS + STRIP_CHECKS)


@pytest.mark.parametrize("name", LAW_CHECKS)
def test_skin_law(law, name):
    assert_check(law, name)


def test_skin_law_program_complete(law):
    assert_complete(law, LAW_CHECKS)


@pytest.mark.parametrize("name", CONTACT_CHECKS)
def test_skin_contact(contact, name):
    assert_check(contact, name)


def test_skin_contact_program_complete(contact):
    assert_complete(contact, CONTACT_CHECKS)


@pytest.mark.parametrize("name", MODES_CHECKS)
def test_skin_fastest_mode(modes, name):
    """The bag's cylinder with membrane and hinges: its fastest mode is the flat lattice's membrane or
    bending mode, whichever is faster (docs/skin.md, "Time step")."""
    assert_check(modes, name)


def test_skin_modes_program_complete(modes):
    assert_complete(modes, MODES_CHECKS)


def test_output_parser_sees_failures():
    """The parser reads a FAIL and a NaN as failures (so a broken program cannot pass)."""
    out = Output("check a 1.0e-3 1.0e-6 FAIL\ncheck b nan 1.0e-6 FAIL\ncheck c 0 0 ok\nvalue v 2.5\n", 2)
    for name in ("a", "b"):
        with pytest.raises(AssertionError):
            assert_check(out, name)
    assert_check(out, "c")
    assert out.values == {"v": 2.5}
    with pytest.raises(AssertionError):
        assert_complete(out, ["a", "b", "c"])


# ---- the St Venant-Kirchhoff kernel against fix membrane/bag itself

Y, NU, T0, RHO = 1.4e6, 0.49, 3e-4, 930.0


def fix_energy_and_forces(tmp_path, run_deck, bag, states):
    """fix membrane/bag's energy and per-node forces after `run 0` at each state (the first sets its
    reference), read from 17-digit thermo rows."""
    info = bk.write_bag(tmp_path, bag, RHO, T0, 5e-4)
    first, n = bag.first_tag, len(bag.x)
    fvars = "".join(f"variable f{i}{c} equal f{c}[{first + i}]\n" for i in range(n) for c in "xyz")
    cols = " ".join(f"v_f{i}{c}" for i in range(n) for c in "xyz")
    text = (bk.head(str(tmp_path / "bag.data")) + bk.role_groups(info["ranges"])
            + f"fix bag bag membrane/bag mesh {tmp_path / 'bag.mesh'} youngs {Y!r} thickness {T0!r} "
              f"poisson {NU!r} pressure 0.0 level 0\n"
            + fvars + f"thermo_style custom step f_bag {cols}\nthermo_modify format float %.17g norm no\n")
    for st in states:
        text += "".join(f"set atom {first + i} x {p[0]:.17g} y {p[1]:.17g} z {p[2]:.17g}\n" for i, p in enumerate(st))
        text += "run 0\n"
    log = run_deck(text).log
    rows = [bk.thermo_table(log, k)[0] for k in range(len(states))]
    return [(r[1], r[2:].reshape(n, 3)) for r in rows]


def kernel_energy_and_forces(tmp_path, bag, state):
    path = tmp_path / "svk.txt"
    lines = [f"youngs {Y!r} poisson {NU!r} thickness {T0!r}", f"nodes {len(bag.x)}"]
    lines += [" ".join(f"{float(v)!r}" for v in (*p0, *p)) for p0, p in zip(bag.x, state)]
    lines.append(f"triangles {len(bag.tri)}")
    lines += [" ".join(str(int(v)) for v in t) for t in bag.tri]
    path.write_text("\n".join(lines) + "\n")
    out = run("skin_law", "svk-file", str(path))
    assert out.status == 0, out.text
    rows = [line.split() for line in out.text.splitlines()]
    energy = float(next(r[1] for r in rows if r[0] == "energy"))
    forces = np.array([[float(v) for v in r[2:]] for r in rows if r[0] == "force"])
    return energy, forces


@pytest.mark.liggghts
def test_svk_kernel_is_the_bag_fix(tmp_path, run_deck):
    """A closed tetrahedron of skin deformed arbitrarily (~20 %) and stretched by 1.3 / 0.9 / 1.1: the
    kernel's St Venant-Kirchhoff energy and forces against fix membrane/bag's own (`run 0`, 17 printed
    digits). The kernel forms the reference and the Gram form with the fix's arithmetic, so they agree to
    the printing's round-off: 1e-14 of the energy and of the largest force."""
    bag = bk.tetrahedron(0.01)
    rng = np.random.default_rng(5)
    shapes = [bag.x + 0.002 * rng.standard_normal(bag.x.shape), bag.x @ np.diag([1.3, 0.9, 1.1]).T]
    fixed = fix_energy_and_forces(tmp_path, run_deck, bag, [bag.x, *shapes])
    for (energy, forces), shape in zip(fixed[1:], shapes):
        k_energy, k_forces = kernel_energy_and_forces(tmp_path, bag, shape)
        assert energy > 0.0
        assert k_energy == pytest.approx(energy, rel=1e-14)
        assert np.abs(k_forces - forces).max() < 1e-14 * np.abs(forces).max()
