"""fix chain/kelvinvoigt `sections yes`: core nodes as the rod's cross-sections (src/rod_sections.h).

A contact couple on a node must bend the rod, not vanish (a node integrated without its
torques is a rotational anchor to the world: the jammed sleeve then carries bending moment
out of the segment: docs/membrane.md, the `core_nodes` key). References, independent of the kernels:
the force pair of each edge solved from its moment equation with numpy's least squares, the
edges' rotation rate by central finite differences of their directions, the pair system's
zero net force and its moment = the perpendicular couples (angular momentum balance), the
power identity sum g.(v_b - v_a) = sum C.w (no energy made or lost), and 1 vs 2 ranks.
"""
from __future__ import annotations

import numpy as np
import pytest

from postproc import read_dump

from deckkit import atoms, header, materials, thermo

pytestmark = pytest.mark.liggghts

RC, RB = 0.005, 0.004
COLS = "id type x y z vx vy vz fx fy fz tqx tqy tqz omegax omegay omegaz"


def bent_core(n=5, dx=0.01, seed=7):
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 3))
    x[:, 0] = dx * np.arange(n)
    x[1:, 1:] = rng.normal(scale=1.5e-3, size=(n - 1, 2)).cumsum(axis=0)
    return x


def touching_beads(core, nodes, seed=8):
    """One bead per listed node, 1e-4 m into it, off the axis in a random direction."""
    rng = np.random.default_rng(seed)
    out = []
    for k in nodes:
        d = rng.normal(size=3)
        d[0] = 0.0
        d /= np.linalg.norm(d)
        out.append(core[k] + (RC + RB - 1e-4) * d)
    return np.array(out)


def one_step_deck(core, beads, sections: str, steps=0, procs="", extra_fixes="", core_fix="nve") -> str:
    """Bent core + frictional beads touching it, random velocities (viscous friction: a torque on every
    touched node at step 0). `run 0` evaluates every force once; the dump shows it."""
    n, m = len(core), len(beads)
    rng = np.random.default_rng(11)
    lines = [header(box=(-0.04, 0.08, -0.06, 0.06, -0.06, 0.06), ntypes=2, sort=False, processors=procs),
             materials(500.0, gamman=0.05, gammat=0.5, mu=0.5, ntypes=2),
             "neigh_modify exclude type 1 1\n",  # neighbouring core spheres overlap; the chain carries them
             atoms(1, core), atoms(2, beads),
             f"set type 1 diameter {2 * RC} density 1000\nset type 2 diameter {2 * RB} density 1500\n",
             "group core type 1\ngroup beads type 2\n"]
    for i in range(1, n + m + 1):
        v = rng.normal(scale=0.01, size=3)
        lines.append(f"group a{i} id {i}\nvelocity a{i} set {v[0]:.17g} {v[1]:.17g} {v[2]:.17g}\n")
    lines += [extra_fixes,
              f"fix core core chain/kelvinvoigt kbond 500 cbond 0 bend 2e-5 sections {sections}\n",
              f"fix integrate_core core {core_fix}\nfix integrate_beads beads nve/sphere\n",
              "timestep 1e-5\n",
              f"dump d all custom {max(steps, 1)} dump.d {COLS}\n",
              'dump_modify d sort id format "%d %d' + " %.17g" * 15 + '"\n',
              thermo("f_core", every=max(steps, 1)), f"run {steps}\n"]
    return "".join(lines)


def frame(run, f=0):
    t = read_dump(run.path("dump.d"))
    get = lambda *c: np.stack([t[name][f] for name in c], axis=-1)  # noqa: E731
    return {"type": t["type"][f], "x": get("x", "y", "z"), "v": get("vx", "vy", "vz"),
            "f": get("fx", "fy", "fz"), "tq": get("tqx", "tqy", "tqz"), "w": get("omegax", "omegay", "omegaz")}


def reference_transfer(x, v, tq):
    """Force pairs of the nodes' couples and the nodes' spin, derived without the kernels' formulas:
    each edge's pair g solves  l t x g = C - t (t.C),  t.g = 0  (least squares), and its rotation rate
    is t x dt/dt with dt/dt by central differences of the direction along the velocities."""
    n = len(x)
    share = np.array([1.0 if k in (0, n - 1) else 0.5 for k in range(n)])
    df, w, moment = np.zeros_like(x), np.zeros_like(x), np.zeros(3)
    for k in range(n - 1):
        e = x[k + 1] - x[k]
        l = np.linalg.norm(e)
        t = e / l
        C = share[k] * tq[k] + share[k + 1] * tq[k + 1]
        C_perp = C - t * (t @ C)
        skew = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
        g = np.linalg.lstsq(np.vstack([l * skew, t]), np.append(C_perp, 0.0), rcond=None)[0]
        df[k] -= g
        df[k + 1] += g
        moment += C_perp
        h = 1e-6
        direction = lambda s: (e + s * (v[k + 1] - v[k])) / np.linalg.norm(e + s * (v[k + 1] - v[k]))  # noqa: E731
        we = np.cross(t, (direction(h) - direction(-h)) / (2 * h))
        w[k] += share[k] * we
        w[k + 1] += share[k + 1] * we
    return df, w, moment


def test_couples_become_force_pairs_and_nodes_spin_with_the_rod(run_deck):
    # The same configuration with sections no (the nodes keep their contact torques) and yes.
    # Tolerances: 1e-9 relative (round-off of one force evaluation; the FD rate is O(h^2) = 1e-12).
    core = bent_core()
    beads = touching_beads(core, [1, 2, 4])
    off = frame(run_deck(one_step_deck(core, beads, "no")))
    on = frame(run_deck(one_step_deck(core, beads, "yes")))
    c = off["type"] == 1
    tq = off["tq"][c]
    assert np.abs(tq).max() > 1e-6  # the contacts do load the nodes with couples (N m)
    df, w_ref, moment = reference_transfer(off["x"][c], off["v"][c], tq)
    scale = np.abs(df).max()
    assert np.abs(on["f"][c] - off["f"][c] - df).max() < 1e-9 * scale
    assert np.abs(on["tq"][c]).max() == 0.0                  # no couple is left on a node
    assert np.abs(on["f"][~c] - off["f"][~c]).max() == 0.0    # beads feel the same contacts
    assert np.abs(on["w"][c] - w_ref).max() < 1e-9 * np.abs(w_ref).max()
    # angular momentum balance: the pairs add no force, and their moment is the couples' perpendicular part
    dF = on["f"][c] - off["f"][c]
    assert np.abs(dF.sum(axis=0)).max() < 1e-12 * scale
    assert np.abs(np.cross(off["x"][c], dF).sum(axis=0) - moment).max() < 1e-9 * np.abs(moment).max()
    # power: the pairs do on the centreline exactly the work the couples do on the spinning sections
    p_pairs = (dF * off["v"][c]).sum()
    p_couples = (tq * on["w"][c]).sum()
    assert p_pairs == pytest.approx(p_couples, rel=1e-9)


@pytest.mark.mpi
def test_one_and_two_ranks_give_the_same_trajectory_with_sections(run_deck):
    # 2000 steps of the frictional system, split at x = 0.02 m (edges and contacts cross ranks, the
    # torque forward communication is exercised). Same trajectory to round-off: 1e-10 m.
    core = bent_core(n=7)
    beads = touching_beads(core, [1, 3, 5, 6])
    runs = [run_deck(one_step_deck(core, beads, "yes", steps=2000, procs=p), np=n)
            for n, p in ((1, ""), (2, "processors 2 1 1"))]
    a, b = (frame(r, -1) for r in runs)
    assert np.abs(a["x"] - b["x"]).max() < 1e-10
    assert np.abs(a["w"] - b["w"]).max() < 1e-8 * np.abs(a["w"]).max()
    assert np.abs(a["x"] - frame(runs[0], 0)["x"]).max() > 1e-4  # it did move


@pytest.mark.parametrize("variant,message", [
    ("bad_word", "keyword 'sections' must be yes or no, got 'maybe'"),
    ("spinning_core", "fix integrate_core (nve/sphere) spins 5 core atoms"),
    ("torque_after", "fix vac (vacuum/contact) comes after it and adds torques"),
])
def test_sections_setup_errors_name_the_culprit(run_deck, variant, message):
    core = bent_core()
    beads = touching_beads(core, [2])
    deck = one_step_deck(core, beads, "yes", core_fix="nve/sphere" if variant == "spinning_core" else "nve")
    if variant == "bad_word":
        deck = deck.replace("sections yes", "sections maybe")
    if variant == "torque_after":
        deck = deck.replace("fix integrate_core", "fix vac beads vacuum/contact kbase 500 gain 1 level 0\n"
                                                  "fix integrate_core")
    run = run_deck(deck, expect_ok=False)
    assert run.returncode != 0
    assert message in run.error
