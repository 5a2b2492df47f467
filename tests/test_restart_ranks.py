"""A run on one rank, resumed from its restart file on two: every fix with per-atom or global state.

Reference: the uninterrupted one-rank run. The restart file carries each fix's state (the springs of fix
core/contact and of the pair, fix restart/verlet's half-step velocities and time, fix load/cycle's start and
work, fix settle/stop's count, the vacuum fixes' zones and work, fix membrane/bag's reference shapes and
work); a resume on two ranks redistributes the atoms, and in every scene here atoms lie on both ranks and
cross the split after the resume. Tolerance: positions within 1e-10 m, reductions within 1e-9 relative (the
two-rank runs differ from one rank's only by the order of floating-point sums; a state lost or counted on
both ranks moves them by far more, each test says how much).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import bagkit as bk
import test_core_contact as tcc
import test_membrane as tm
import test_membrane_bag as tmb
from deckkit import atoms, header, materials, thermo
from postproc import read_dump
from postproc.log import column, read_log

pytestmark = [pytest.mark.liggghts, pytest.mark.mpi]

HEAD = ("units si\natom_style sphere\natom_modify map array sort 0 0\nboundary {boundary}\nnewton off\n"
        "communicate single vel yes\n{processors}read_restart {restart}\nneighbor {neighbor} bin\nneigh_modify delay 0\n")


def resume_head(restart, processors="processors 2 1 1", boundary="f f f", neighbor=0.002) -> str:
    return HEAD.format(boundary=boundary, processors=processors + "\n" if processors else "", restart=restart,
                       neighbor=neighbor)


def last_positions(run, name="dump.a"):
    traj = read_dump(run.path(name))
    return traj, traj.positions[-1]


def table(run, name):
    return column(read_log(run.log_path)[-1], name).to_numpy()


# ----------------------------------------------------------------------------- fix chain/kelvinvoigt

def chain_body() -> str:
    """A 9-node cantilever along x straddling x = 0 (a node every 10 mm, the first two held); chain_fixes bends
    it by a force on its last node and damps it (bond and bending dashpots)."""
    core = [(0.01 * k - 0.04, 0.0, 0.0) for k in range(9)]
    return (header(sort=False) + atoms(1, core) + "set type 1 diameter 0.004 density 1000\n"
            + "group tip id 9\ngroup free id > 2\n")


def chain_fixes(rest: str, rv_every: int = 1000) -> str:
    return (f"fix chain all chain/kelvinvoigt kbond 200 cbond 0.05 bend 1e-4 cbend 1e-10 {rest}\n"
            "fix push tip addforce 0 -0.005 0.0025\n"
            f"fix nve free nve\nfix rv all restart/verlet every {rv_every}\ntimestep 1e-4\n"
            "dump d all custom 1000 dump.a id x y z vx vy vz\n"
            'dump_modify d sort id format "%d' + " %.17g" * 6 + '"\n'
            + thermo("f_chain", "f_chain[1]", "f_chain[2]", every=500))


def test_chain_rest_lengths_are_the_given_ones(run_deck):
    # `rest 0.011` on a chain laid out at 0.010: at the first force evaluation (run 0) every bond is
    # compressed by 1 mm, stretching energy 8 bonds x k (1e-3)^2 / 2 = 8e-4 J (exact: straight chain, no
    # bending); without `rest`, zero
    deck = chain_body() + "fix chain all chain/kelvinvoigt kbond 200 cbond 0 rest 0.011\n" + thermo("f_chain[1]") + "run 0\n"
    assert table(run_deck(deck), "f_chain[1]")[-1] == pytest.approx(8 * 0.5 * 200 * 1e-3 ** 2, rel=1e-9)


def chain_restart_runs(run_deck, rest: str, rv_every: int = 1000):
    straight = run_deck(chain_body() + chain_fixes(rest, rv_every) + "restart 1000 restart.*\nrun 2000\n")
    resumed = run_deck(resume_head(straight.path("restart.1000")) + chain_fixes(rest, rv_every) + "run 1000\n",
                       np=2)
    return straight, resumed


def test_chain_resumes_on_two_ranks(run_deck):
    # The bending chain (nodes crossing x = 0 as it swings; rest lengths given) resumed at step 1000 on 2
    # ranks: its state is the chain's order and rest lengths (from the deck) and fix restart/verlet's
    # half-step velocities; the energies of both halves summed over ranks.
    straight, resumed = chain_restart_runs(run_deck, "rest 0.01")
    ta, a = last_positions(straight)
    tb, b = last_positions(resumed)
    assert int(tb.steps[-1]) == 2000
    assert np.abs(a - b).max() < 1e-10
    assert np.abs(a - ta.positions[0]).max() > 1e-4
    ea, eb = table(straight, "f_chain")[-1], table(resumed, "f_chain")[-1]
    assert eb == pytest.approx(ea, rel=1e-9) and ea > 0


@pytest.mark.xfail(reason="fix chain/kelvinvoigt measures its rest lengths again at the first init after "
                          "read_restart (they are not in the restart file): needs a src change", strict=True)
def test_chain_without_rest_keeps_its_initial_spacing_after_a_restart(run_deck):
    # The same chain without `rest`: the rest lengths are the initial spacing (0.01 m); a resumed run must keep
    # them, not take the bent chain's spacing at the restart as its rest state.
    straight, resumed = chain_restart_runs(run_deck, "")
    assert np.abs(last_positions(straight)[1] - last_positions(resumed)[1]).max() < 1e-10


# ----------------------------------------------------------------------------- fix core/contact, fix restart/verlet

def test_core_contact_springs_resume_on_two_ranks(run_deck):
    # test_core_contact's scene: a bead sliding along a free core, its tangential spring loaded, crosses the
    # split x = 0 after the resume at step 300; the restart file carries every bead's spring and the dissipated
    # energy (rank 0 keeps the total, the others 0). A spring lost moves the beads by ~1e-8 m; the dissipated
    # energy counted on both ranks doubles it.
    rv = "fix rv all restart/verlet every 300\n"
    straight = run_deck(tcc.mpi_deck(extra=rv).replace("run 1200", "restart 300 restart.*\nrun 1200"))
    resume = (resume_head(straight.path("restart.300")) + tcc.MPI_PROPS + tcc.mpi_fixes(rv)
              + tcc.dump_lines(100) + thermo("f_cc[3]", every=100) + "run 900\n")
    resumed = run_deck(resume, np=2)
    a, b = tcc.frames(straight), tcc.frames(resumed)
    bead = 11
    x_at = dict(zip(a[0].steps.tolist(), a[1][:, bead, 0]))
    assert x_at[300] < 0.0 < x_at[1200], "the bead crosses the split after the resume"
    assert np.abs(a[1][-1] - b[1][-1]).max() < 1e-10
    da, db = table(straight, "f_cc[3]")[-1], table(resumed, "f_cc[3]")[-1]
    assert da > 0 and db == pytest.approx(da, rel=1e-9)


def heap_runs(run_deck, pair_tangential: str, wall_tangential: str, np_resume: int = 2, restart_step: int = 1500):
    """27 beads dropped into a heap on a ground wall, granular pair hooke/stiffness with both dashpots and
    friction: straight for 3000 steps on one rank writing restart files every `restart_step` (fix
    restart/verlet keeps the half-step values at multiples of 1500 only), and resumed from the first on
    `np_resume` ranks."""
    rng = np.random.default_rng(9)
    g = np.arange(3) * 0.0046 - 0.0046
    pts = np.array([(a, b, c) for a in g for b in g for c in g]) + 1e-4 * rng.standard_normal((27, 3))
    body = (atoms(1, pts) + "set group all diameter 0.004 density 1000\n")
    fixes = (materials(kn=500.0, gamman=0.02, gammat=0.05, mu=0.5).replace("tangential no_history",
                                                                          f"tangential {pair_tangential}")
             + f"fix ground all wall/gran model hooke/stiffness tangential {wall_tangential} primitive type 1 "
               "yplane -0.01 absolute_damping on\n"
             + "fix grav all gravity 9.81 vector 0 -1 0\nfix integ all nve/sphere\n"
             + "fix rv all restart/verlet every 1500\ntimestep 2e-5\n"
             + "dump d all custom 3000 dump.a id x y z vx vy vz\n"
             + 'dump_modify d sort id format "%d' + " %.17g" * 6 + '"\n' + thermo("ke", every=500))
    straight = run_deck(header(box=(-0.03, 0.03, -0.011, 0.03, -0.03, 0.03)) + body + fixes
                        + f"restart {restart_step} restart.*\nrun 3000\n")
    procs = "processors 2 1 1" if np_resume == 2 else ""
    resumed = run_deck(resume_head(straight.path(f"restart.{restart_step}"), processors=procs) + fixes
                       + f"run {3000 - restart_step}\n", np=np_resume)
    return last_positions(straight), last_positions(resumed)


def test_restart_verlet_half_steps_resume_on_two_ranks(run_deck):
    # The heap straddles x = 0, its contacts damped (normal and viscous tangential dashpots, no springs);
    # resumed at step 1500 on 2 ranks: fix restart/verlet's half-step velocities make the set-up repeat
    # step 1500's force (without them the dashpots see v(S): 1e-7 m and more).
    (ta, a), (_, b) = heap_runs(run_deck, "no_history", "no_history")
    assert np.abs(a - b).max() < 1e-10
    assert a[:, 0].min() < 0.0 < a[:, 0].max() and np.abs(a - ta.positions[0]).max() > 1e-3


def test_a_restart_file_without_half_steps_still_restores_the_force(run_deck):
    # The damped chain's restart file of step 1000 with fix restart/verlet keeping half-step values every 1500
    # steps only: the file holds none, so the set-up's force sees v(S) (the bond and bending dashpots differ
    # from step S's by c a dt / 2), but the force, torque and spin of step 1000 are restored and the first half
    # kick uses them: the resume on 2 ranks is the uninterrupted run, to 1e-12 m here (measured 0). With the
    # set-up's force the first kick is off by c a dt^2 / (4 m) per dashpot: 5e-10 m at the end.
    straight, resumed = chain_restart_runs(run_deck, "rest 0.01", rv_every=1500)
    assert np.abs(last_positions(straight)[1] - last_positions(resumed)[1]).max() < 1e-12


def test_pair_history_resumes_on_one_rank(run_deck):
    # With the pair's tangential springs (history), resumed on the same single rank: exact, to 1e-10 m.
    (_, a), (_, b) = heap_runs(run_deck, "history", "no_history", np_resume=1)
    assert np.abs(a - b).max() < 1e-10


@pytest.mark.xfail(reason="the pair's tangential springs read back on 2 ranks from a 1-rank restart file: the heap "
                          "ends 8e-8 m from the uninterrupted run (exact resumed on 1 rank, and 1 and 2 ranks agree "
                          "run straight): needs a src change", strict=True)
def test_pair_history_resumes_on_two_ranks(run_deck):
    (_, a), (_, b) = heap_runs(run_deck, "history", "no_history")
    assert np.abs(a - b).max() < 1e-10


@pytest.mark.xfail(reason="a fix wall/gran primitive's tangential history is not continued exactly by a resume "
                          "(measured 4e-6 m after 1500 steps, on 1 rank too): needs a src change in fix "
                          "restart/verlet", strict=True)
def test_ground_wall_history_resumes_on_one_rank(run_deck):
    (_, a), (_, b) = heap_runs(run_deck, "no_history", "history", np_resume=1)
    assert np.abs(a - b).max() < 1e-10


# ----------------------------------------------------------------------------- fix load/cycle

def load_fixes() -> str:
    return ("fix load tip load/cycle mode force max 2e-6 rate 4e-5 cycles 1 start 0.01 dir 1 0 0\n"
            "fix nve all nve\nfix rv all restart/verlet every 400\ntimestep 1e-4\n"
            "dump d all custom 400 dump.a id x y z vx vy vz\n"
            'dump_modify d sort id format "%d' + " %.17g" * 6 + '"\n'
            + thermo("time", "f_load[1]", "f_load[2]", "f_load[3]", "f_load[4]", every=100))


def test_load_cycle_resumes_on_two_ranks(run_deck):
    # A free tip pushed along +x by the cosine dead load (start 0.01 s, phases of 0.05 s), from x = -0.2 mm
    # across the split x = 0 after the resume at step 400 (mid-load); two other atoms sit on either rank. The
    # restart file carries the fix's start position, work and last force, fix restart/verlet the time: a
    # resume that restarts the work (or the clock) moves the work (or the load's phase) by tens of per cent.
    pts = [(-2e-4, 0.0, 0.0), (-0.05, 0.02, 0.0), (0.05, -0.02, 0.0)]
    base = (header(sort=False) + atoms(1, pts) + "set type 1 diameter 0.002 density 1000\ngroup tip id 1\n")
    straight = run_deck(base + load_fixes() + "restart 400 restart.*\nrun 1200\n")
    resumed = run_deck(resume_head(straight.path("restart.400")) + load_fixes() + "run 800\n", np=2)
    ta, a = last_positions(straight)
    x_tip = dict(zip(ta.steps.tolist(), ta.positions[:, 0, 0]))
    assert x_tip[400] < 0.0 < x_tip[1200]
    assert np.abs(a - last_positions(resumed)[1]).max() < 1e-10
    for key in ("f_load[1]", "f_load[3]", "f_load[4]"):
        wa, wb = table(straight, key), table(resumed, key)
        assert wb[-1] == pytest.approx(wa[-1], rel=1e-9), key
    assert table(straight, "f_load[3]")[-1] > 0


# ----------------------------------------------------------------------------- fix settle/stop

def test_settle_stop_count_resumes_on_two_ranks(run_deck):
    # test_settle_stop's damped oscillator (a bead on a tether at x = 0, so it crosses the split every half
    # period) and a resting bead on the other side, resumed inside the settling window from step 46000 on 2
    # ranks: the restart file carries the count of passing checks, and the run settles at the uninterrupted
    # run's step and time (exact; counting afresh would settle 2500 steps later).
    import test_settle_stop as tss
    deck = tss.oscillator_deck(f"every {tss.EVERY} window {tss.WINDOW} ke_max {tss.KE_MAX}")
    deck = deck.replace("set atom 1 diameter", atoms(1, [(-0.5, 0.5, 0.0)]) + "group mover id 1\nset atom 1 diameter")
    deck = (deck.replace("fix spring all spring", "fix spring mover spring")
            .replace("fix drag all viscous", "fix drag mover viscous")
            .replace("fix integrate all nve/sphere\n", "fix integrate all nve/sphere\nfix resume all restart/verlet every 1000\n")
            .replace("run 100000\n", "restart 1000 restart.*\nrun 100000\n"))
    first = run_deck(deck)
    (step, time), = tss.settled_lines(first.log)
    resumed = (resume_head(first.path("restart.46000"), neighbor=0.002)
               + deck[deck.index("fix settle"):deck.index("restart 1000")] + "run 100000 upto\n")
    second = run_deck(resumed, np=2)
    assert "2 by 1 by 1" in second.log
    assert tss.settled_lines(second.log) == [(step, time)]


# ----------------------------------------------------------------------------- fix vacuum/contact, fix vacuum/membrane

def test_vacuum_contact_static_tags_resume_on_two_ranks(run_deck):
    # test_vacuum_fix's heap with the zone x > 0 at level 1 tagged statically (beads keep the level of where
    # they were at the first set-up): resumed at step 2000 on 2 ranks, beads that moved across x = 0 keep
    # their tags from the restart file (re-tagged at the resume, the heap's contacts would change stiffness).
    import test_vacuum_fix as tvf
    rng = np.random.default_rng(5)
    g = np.arange(4) * 0.0095 - 0.014
    pts = np.array([(a, b, c) for a in g for b in g for c in g]) + 2e-4 * rng.standard_normal((64, 3))
    fixes = ("fix ground all wall/gran model hooke/stiffness tangential no_history primitive type 1 "
             "yplane -0.03 absolute_damping on\n"
             "region right block 0 INF INF INF INF INF units box\n"
             f"fix vac all vacuum/contact kbase {tvf.KBASE} gain {tvf.GAIN} level 0 region right level 1 tag static\n"
             "fix grav all gravity 9.81 vector 0 -1 0\nfix integ all nve/sphere\n"
             "fix rv all restart/verlet every 2000\ntimestep 2e-5\n"
             "dump d all custom 2000 dump.a id x y z vx vy vz f_vac\n"
             'dump_modify d sort id format "%d' + " %.17g" * 7 + '"\n' + thermo("ke", "f_vac", every=500))
    body = atoms(1, pts) + f"set group all diameter {2 * tvf.R} density {tvf.RHO}\n" + fixes
    straight = run_deck(tvf.vacuum_deck(body + "restart 2000 restart.*\nrun 4000\n", gamman=0.02, gammat=0.05,
                                        mu=0.5))
    props = materials(tvf.KBASE, 0.02, 0.05, 0.5)
    resumed = run_deck(resume_head(straight.path("restart.2000")) + props + fixes + "run 2000\n", np=2)
    ta, tb = read_dump(straight.path("dump.a")), read_dump(resumed.path("dump.a"))
    assert np.abs(ta.positions[-1] - tb.positions[-1]).max() < 1e-10
    assert np.array_equal(ta["f_vac"][-1], tb["f_vac"][-1])
    crossed = (np.sign(ta.positions[0][:, 0]) != np.sign(ta.positions[-1][:, 0]))
    assert crossed.any(), "some beads cross x = 0"
    assert np.array_equal(ta["f_vac"][-1], ta["f_vac"][0]), "static: the first frame's levels"


def test_vacuum_membrane_zones_and_work_resume_on_two_ranks(run_deck):
    # test_membrane's undamped scene (a free chain, 10 beads pressed by the ramped membrane), split at
    # x = 0.0115 m so nodes and beads lie on both ranks, resumed at step 2000: the restart file carries the
    # beads' zones and the pressure work's running sums; the work restarted from zero is off by its value.
    box = (-0.0885, 0.1115, -0.1, 0.1, -0.1, 0.1)
    rv = "fix rv all restart/verlet every 2000\n"
    # rest lengths given: without them the chain measures them again at the resume (see the chain's test above)
    text = tm.energy_deck("v_ramp", steps=4000, box=box, extra=rv + "restart 2000 restart.*\n")
    assert "cbond 0 bend" in text
    text = text.replace("cbond 0 bend", "cbond 0 rest 0.0075 bend")
    straight = run_deck(text)
    fixes = text[text.index("group core type 1"):]
    fixes = fixes[fixes.index("\n") + 1:]                   # the groups are in the restart file
    fixes = fixes[fixes.index("neigh_modify"):].replace("run 4000", "run 2000")
    props = text[text.index("fix m_kn"):text.index("pair_coeff * *\n") + len("pair_coeff * *\n")]
    resumed = run_deck(resume_head(straight.path("restart.2000"), processors="processors 2 1 1") + props
                       + fixes.replace("restart 2000 restart.*\n", ""), np=2)
    a, b = read_dump(straight.path("dump.atoms")), read_dump(resumed.path("dump.atoms"))
    assert np.abs(a.positions[-1] - b.positions[-1]).max() < 1e-10
    wa, wb = table(straight, "f_mem")[-1], table(resumed, "f_mem")[-1]
    assert abs(wa) > 1e-7 and wb == pytest.approx(wa, rel=1e-9)


# ----------------------------------------------------------------------------- fix membrane/bag

def test_bag_resumes_on_two_ranks(tmp_path, run_deck):
    # test_membrane_bag's inflating bag with its cap on the core, resumed at step 200 on 2 ranks cut at
    # x = L/2 through the middle ring (its nodes cross as the skin strains): the restart file carries the
    # reference shapes, the cap's frame and offsets and the pressure work (rank 0 holds it).
    _, info = tmb.core_bag_files(tmp_path)
    straight = run_deck(tmb.restart_deck(tmp_path, info, "core", "data"))
    resume = tmb.restart_deck(tmp_path, info, "core", str(straight.path("restart.200")))
    resume = resume.replace("read_restart", "processors 2 1 1\nread_restart")
    resumed = run_deck(resume, np=2)
    assert "2 by 1 by 1" in resumed.log
    a = bk.last_frame(straight.path("dump.bag"))["data"]
    b = bk.last_frame(resumed.path("dump.bag"))["data"]
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() < 1e-10
    assert np.abs(a[:, 4:7]).max() > 1e-4
    wa, wb = bk.thermo_table(straight.log)[-1][5], bk.thermo_table(resumed.log)[-1][5]
    assert wa != 0 and wb == pytest.approx(wa, rel=1e-9)
