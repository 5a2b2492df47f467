"""fix settle/stop and run_style verlet/settle (src/fix_settle_stop.h, src/verlet_settle.h).

References: the damped harmonic oscillator's closed-form solution (the settling step of its
kinetic energy sampled at the checks, and the energy envelope E0 exp(-c t / m)); LIGGGHTS'
own kinetic energies (thermo ke, compute erotate/sphere); the unbalanced force ratio
recomputed from a dump of a bead column whose only pair force is the contact spring; the
same deck run to its end under plain verlet (action note); the same deck on 2 ranks.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from deckkit import atom, header, materials
from postproc.dump import read_dump
from postproc.log import column, read_log

SETTLED = re.compile(r"^jamrod-status: settled at step (\d+) time (\S+) \(", re.M)

# ---------------------------------------------------------------- damped oscillator
# One sphere of mass M on a spring K (fix spring tether, x only) with a drag C (fix viscous),
# released at rest from X0. Underdamped: zeta = C / (2 sqrt(K M)) = 0.016.
M, K, C, X0, DT = 1e-3, 1.0, 1e-3, 0.01, 1e-4
E0 = 0.5 * K * X0**2                        # J
KE_MAX = E0 / 100                            # J
EVERY, WINDOW = 50, 50                       # the window, 0.25 s, spans more than a period (0.199 s)
RADIUS = 0.01
DENSITY = M / (4.0 / 3.0 * math.pi * RADIUS**3)


def oscillator_deck(settle: str, run_style: str = "run_style verlet/settle", runs: str = "run 100000\n") -> str:
    return (header(box=(-1, 1, -1, 1, -1, 1), sort=False)
            + atom(1, X0) + f"set atom 1 diameter {2 * RADIUS}\nset atom 1 density {DENSITY:.17g}\n"
            + f"fix settle all settle/stop {settle}\n"
            + f"fix spring all spring tether {K} 0.0 NULL NULL 0.0\n"
            + f"fix drag all viscous {C}\nfix integrate all nve/sphere\n"
            + (run_style + "\n" if run_style else "")
            + f"timestep {DT}\n"
            + "compute erot all erotate/sphere\n"
            + "thermo_style custom step time ke c_erot f_settle[1] f_settle[2] f_settle[3]\n"
            + "thermo_modify format float %.17g norm no\nthermo 10000\n" + runs)


def oscillator_ke(t):
    """Kinetic energy of the damped oscillator at time t (closed form), J."""
    w0 = math.sqrt(K / M)
    beta = C / (2 * M)
    wd = math.sqrt(w0**2 - beta**2)
    v = -X0 * np.exp(-beta * t) * (w0**2 / wd) * np.sin(wd * t)
    return 0.5 * M * v**2


def first_settled_check(ke_at_checks, steps, window):
    """Step of the window-th consecutive check with ke <= KE_MAX."""
    count = 0
    for step, ke in zip(steps, ke_at_checks):
        count = count + 1 if ke <= KE_MAX else 0
        if count >= window:
            return int(step)
    return None


def settled_lines(log: str):
    return [(int(s), float(t)) for s, t in SETTLED.findall(log)]


@pytest.mark.liggghts
def test_oscillator_stops_at_the_analytic_settling_step(run_deck):
    """`run 100000` ends at the settling step of the closed-form solution.

    Tolerances: exact against the closed form sampled at the check steps (velocity Verlet's phase
    and amplitude errors at omega dt = 0.003 are ~1e-5, far below the margin of the nearest hump to
    KE_MAX, so the same checks pass: a window one check short or long is caught); against the envelope, the settling time lies in
    (t* + window - T/2 - one check, t* + window], t* = ln(E0 / KE_MAX) m / c: the last kinetic
    energy hump above KE_MAX peaks at most half a period T before t* (it peaks at the energy,
    E0 exp(-c t / m) to O(zeta) = 2 %: 0.016 s of the 0.1 s margin).
    """
    run = run_deck(oscillator_deck(f"every {EVERY} window {WINDOW} ke_max {KE_MAX}",
                                   runs="run 100000\nrun 1000\n"))
    (step, time), = settled_lines(run.log)

    checks = np.arange(EVERY, 100001, EVERY)
    expected = first_settled_check(oscillator_ke(checks * DT), checks, WINDOW)
    assert step == expected
    assert time == pytest.approx(step * DT, rel=1e-12)

    t_star = math.log(E0 / KE_MAX) * M / C
    period = 2 * math.pi / math.sqrt(K / M)
    window_time = WINDOW * EVERY * DT
    assert t_star + window_time - period / 2 - EVERY * DT < time <= t_star + window_time

    stopped, after = read_log(run.log_path)
    # the stop is the run's last step: its thermo line, the loop's step count
    assert int(stopped["Step"].iloc[-1]) == step
    assert f"for {step} steps with 1 atoms" in run.log
    assert column(stopped, "f_settle[1]").iloc[-1] == 1.0
    assert column(stopped, "f_settle[2]").iloc[-1] == pytest.approx(time, rel=1e-12)
    assert (column(stopped, "f_settle[1]").iloc[:-1] == 0.0).all()
    assert (column(stopped, "f_settle[2]").iloc[:-1] == -1.0).all()
    # the fix's energy is LIGGGHTS' translational + rotational kinetic energy (to round-off)
    ke = stopped["KinEng"] + column(stopped, "c_erot")
    assert np.allclose(column(stopped, "f_settle[3]"), ke, rtol=1e-12, atol=0.0)
    # the next run starts unsettled and is not cut short: its 1000 steps < the 2500-step window
    assert int(after["Step"].iloc[0]) == step and int(after["Step"].iloc[-1]) == step + 1000
    assert (column(after, "f_settle[1]") == 0.0).all()


@pytest.mark.liggghts
def test_after_delays_the_settling(run_deck):
    """With after 6 s (past the free settling at ~4.8 s) the first counted check is at 6 s
    exactly, so the run settles at 6 s + (window - 1) checks: exact (integer steps)."""
    run = run_deck(oscillator_deck(f"every {EVERY} window {WINDOW} ke_max {KE_MAX} after 6"))
    (step, time), = settled_lines(run.log)
    assert step == round(6.0 / DT) + (WINDOW - 1) * EVERY
    assert time >= 6.0


@pytest.mark.liggghts
def test_resumed_from_the_settled_state(run_deck, tmp_path):
    """A stopped run's state written by write_restart resumes: the resumed run's first thermo
    line has the stopped run's kinetic energy (fix restart/verlet restores the velocities:
    round-off), and its check count starts from zero: it settles again after exactly one
    window (every check passes, the energy only decays)."""
    restart = tmp_path / "settled.restart"
    deck = oscillator_deck(f"every {EVERY} window {WINDOW} ke_max {KE_MAX}",
                           runs=f"run 100000\nwrite_restart {restart}\n")
    deck = deck.replace("fix integrate all nve/sphere\n",
                        "fix integrate all nve/sphere\nfix resume all restart/verlet every 10000\n")
    first = run_deck(deck)
    (step, _), = settled_lines(first.log)
    ke_end = column(read_log(first.log_path)[-1], "f_settle[3]").iloc[-1]

    resumed = (f"units si\natom_style sphere\natom_modify map array sort 0 0\nnewton off\n"
               f"communicate single vel yes\nread_restart {restart}\nneighbor 0.002 bin\n"
               + deck[deck.index("fix settle"):deck.index("run 100000")] + "run 100000 upto\n")
    second = run_deck(resumed)
    (step2, _), = settled_lines(second.log)
    table = read_log(second.log_path)[-1]
    assert int(table["Step"].iloc[0]) == step
    assert column(table, "f_settle[3]").iloc[0] == pytest.approx(ke_end, rel=1e-9)
    assert step2 == step + WINDOW * EVERY


@pytest.mark.liggghts
def test_resumed_inside_the_window_settles_at_the_same_step(run_deck):
    """Resumed from the periodic restart file of step 46000, inside the window that ends at the
    settling step (45300 .. 47750), the run settles at the uninterrupted run's step (exact):
    the restart file carries the count of passing checks, fix restart/verlet the trajectory.
    Counting afresh settles at 46000 + 2500 = 48500 (measured with the fix under another ID)."""
    deck = oscillator_deck(f"every {EVERY} window {WINDOW} ke_max {KE_MAX}")
    deck = deck.replace("fix integrate all nve/sphere\n",
                        "fix integrate all nve/sphere\nfix resume all restart/verlet every 1000\n")
    deck = deck.replace("run 100000\n", "restart 1000 restart.*\nrun 100000\n")
    first = run_deck(deck)
    (step, time), = settled_lines(first.log)
    assert 46000 - (WINDOW - 1) * EVERY < step - (WINDOW - 1) * EVERY < 46000 < step
    resumed = (f"units si\natom_style sphere\natom_modify map array sort 0 0\nnewton off\n"
               f"communicate single vel yes\nread_restart {first.path('restart.46000')}\nneighbor 0.002 bin\n"
               + deck[deck.index("fix settle"):deck.index("restart 1000")] + "run 100000 upto\n")
    second = run_deck(resumed)
    assert settled_lines(second.log) == [(step, time)]
    # the set-up's energy is that of the restored v(S), not of the half-step velocities fix
    # restart/verlet puts on the atoms for the set-up's force (they differ by ~1e-3 here)
    start = read_log(second.log_path)[-1].iloc[0]
    assert int(start["Step"]) == 46000
    assert column(start.to_frame().T, "f_settle[3]").iloc[0] == pytest.approx(
        start["KinEng"] + column(start.to_frame().T, "c_erot").iloc[0], rel=1e-12)


# ---------------------------------------------------------------- bead column
# N beads stacked on a ground plane under gravity, contacts a pure spring (no pair damping),
# a drag on every bead: the only pair force is kn delta, so the ratio can be recomputed.
R, RHO, KN, DRAG, NB = 0.005, 1000.0, 1000.0, 0.02, 8


def column_deck(action: str, processors: str = "", dump: bool = False) -> str:
    deck = header(box=(-0.02, 0.02, -0.01, 0.09, -0.02, 0.02), processors=processors) + materials(KN)
    deck += "".join(atom(1, 0.0, R + i * (2 * R + 1e-4)) for i in range(NB))
    deck += f"set group all diameter {2 * R} density {RHO}\ngroup top id {NB}\n"
    deck += (f"fix settle all settle/stop every 100 window 10 ke_max 1e-9 ratio_max 1e-3 vmax 1e-4 tip top "
             f"action {action}\n")
    deck += ("fix ground all wall/gran model hooke/stiffness tangential no_history primitive type 1 yplane 0.0 "
             "absolute_damping on\n")
    deck += f"fix grav all gravity 9.81 vector 0 -1 0\nfix drag all viscous {DRAG}\nfix integ all nve/sphere\n"
    deck += "timestep 1e-5\n" + ("run_style verlet/settle\n" if action == "stop" else "")
    if dump:
        deck += ("dump d all custom 5000 dump.column id x y z fx fy fz\n"
                 'dump_modify d sort id format "%d %.17g %.17g %.17g %.17g %.17g %.17g"\n')
    deck += ("thermo_style custom step time ke f_settle[1] f_settle[2] f_settle[3] f_settle[4] f_settle[5]\n"
             "thermo_modify format float %.17g norm no\nthermo 5000\nrun 100000\n")
    return deck


@pytest.mark.liggghts
def test_column_stops_and_note_records_the_same_settling(run_deck):
    """action stop ends `run 100000` at the settling step; action note under plain verlet runs
    all 100000 steps and records the same step and time (the same trajectory: exact)."""
    stop = run_deck(column_deck("stop", dump=True))
    note = run_deck(column_deck("note"))
    (s_stop, t_stop), = settled_lines(stop.log)
    (s_note, t_note), = settled_lines(note.log)
    assert (s_stop, t_stop) == (s_note, t_note)
    assert 0 < s_stop < 100000
    assert int(read_log(stop.log_path)[-1]["Step"].iloc[-1]) == s_stop
    assert int(read_log(note.log_path)[-1]["Step"].iloc[-1]) == 100000
    # the settling step also gets a dump frame (the minimizer's convention), besides the every-5000 ones
    frames = read_dump(stop.path("dump.column"))
    assert int(frames.steps[-1]) == s_stop and int(frames.steps[-2]) == (s_stop // 5000) * 5000


@pytest.mark.liggghts
def test_column_ratio_matches_the_definition(run_deck):
    """f_settle[4] = sum |F_i| / sum (|P_i| + |F_i - P_i|), recomputed from the dump: F_i is the
    dumped force (end of step), P_i the contact springs kn (2R - gap) between neighbours, from
    the dumped positions (the force's own positions: no half-step term without pair damping).
    Tolerance 1e-9 relative: the positions (17 digits) enter the overlaps (~1e-5 m) as differences
    of ~0.05 m."""
    run = run_deck(column_deck("note", dump=True))
    frames = read_dump(run.path("dump.column"))
    table = read_log(run.log_path)[-1]
    ratio_at = dict(zip(table["Step"], column(table, "f_settle[4]")))
    checked = 0
    for k, step in enumerate(frames.steps[1:4], start=1):
        y = frames["y"][k]
        force = np.stack([frames["fx"][k], frames["fy"][k], frames["fz"][k]], axis=1)
        pair = np.zeros_like(force)
        overlap = np.maximum(2 * R - np.diff(y), 0.0)
        pair[1:, 1] += KN * overlap      # the bead below pushes up
        pair[:-1, 1] -= KN * overlap     # the bead above pushes down
        num = np.linalg.norm(force, axis=1).sum()
        den = (np.linalg.norm(pair, axis=1) + np.linalg.norm(force - pair, axis=1)).sum()
        assert ratio_at[int(step)] == pytest.approx(num / den, rel=1e-9)
        checked += 1
    assert checked == 3


@pytest.mark.liggghts
def test_free_fall_ratio_is_one(run_deck):
    """A bead without contacts: P = 0, so the ratio is |F| / |F| = 1 (exact)."""
    deck = (header(box=(-1, 1, -1, 1, -1, 1)) + materials(KN) + atom(1, 0.0, 0.0)
            + f"set group all diameter {2 * R} density {RHO}\n"
            + "fix settle all settle/stop every 10 window 1 ratio_max 1e-3 action note\n"
            + "fix grav all gravity 9.81 vector 0 -1 0\nfix integ all nve/sphere\ntimestep 1e-5\n"
            + "thermo_style custom step f_settle[4]\nthermo 10\nrun 100\n")
    table = read_log(run_deck(deck).log_path)[-1]
    assert (column(table, "f_settle[4]").iloc[1:] == 1.0).all()
    assert column(table, "f_settle[4]").iloc[0] == -1.0  # not measured at the set-up


@pytest.mark.liggghts
def test_rotation_group_selects_the_spin_energy(run_deck, tmp_path):
    """Two spinning beads without forces: the energy is (1/2) m |v|^2 + (1/2) (2/5) m r^2 |omega|^2
    summed over the rotation group's spins only (closed form; round-off)."""
    m = RHO * 4.0 / 3.0 * math.pi * R**3
    spin = 0.5 * 0.4 * m * R**2 * 3.0**2
    data = tmp_path / "spinning.data"
    data.write_text(f"two beads\n\n2 atoms\n1 atom types\n-1 1 xlo xhi\n-1 1 ylo yhi\n-1 1 zlo zhi\n\n"
                    f"Atoms\n\n1 1 {2 * R} {RHO} -0.5 0 0\n2 1 {2 * R} {RHO} 0.5 0 0\n\n"
                    f"Velocities\n\n1 0.2 0 0 0 0 3\n2 0 0 0 0 0 3\n")

    def energy(rotation):
        deck = ("units si\natom_style sphere\natom_modify map array\nboundary f f f\nnewton off\n"
                f"communicate single vel yes\nread_data {data}\nneighbor 0.002 bin\n" + materials(KN)
                + "group second id 2\n"
                + f"fix settle all settle/stop every 10 window 5 ke_max 1e-30 {rotation} action note\n"
                + "fix integ all nve/sphere\ntimestep 1e-5\n"
                + "thermo_style custom step f_settle[3]\nthermo_modify format float %.17g\nthermo 10\nrun 20\n")
        return column(read_log(run_deck(deck).log_path)[-1], "f_settle[3]").iloc[-1]

    trans = 0.5 * m * 0.2**2
    assert energy("") == pytest.approx(trans + 2 * spin, rel=1e-12)
    assert energy("rotation second") == pytest.approx(trans + spin, rel=1e-12)
    assert energy("rotation none") == pytest.approx(trans, rel=1e-12)


@pytest.mark.liggghts
@pytest.mark.mpi
def test_one_and_two_ranks_settle_at_the_same_step(run_deck):
    """The column split across 2 ranks (4 beads each, a contact across the boundary) settles
    at the same step and time: every quantity is reduced over the ranks (exact)."""
    one = run_deck(column_deck("stop"))
    two = run_deck(column_deck("stop", processors="processors 1 2 1"), np=2)
    assert "1 by 2 by 1 MPI processor grid" in two.log
    assert "Nlocal:    4 ave 4 max 4 min" in two.log
    assert settled_lines(one.log) == settled_lines(two.log)
    assert int(read_log(two.log_path)[-1]["Step"].iloc[-1]) == settled_lines(two.log)[0][0]


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize("settle, run_style, message", [
    ("every 10 window 5 ke_max 1 colour red", "run_style verlet/settle",
     "Fix settle/stop: unknown keyword 'colour'"),
    ("every 10 window 0 ke_max 1", "run_style verlet/settle", "keyword 'window' must be an integer >= 1"),
    ("every 10 window 5", "run_style verlet/settle", "no criterion given"),
    ("every 10 window 5 ke_max 1", "", "action stop needs 'run_style verlet/settle' before the run (the run style "
                                        "is 'verlet')"),
    ("every 10 window 5 vmax 1", "run_style verlet/settle", "vmax needs 'tip TIPGROUP'"),
    ("every 10 window 5 vmax 1 tip nowhere", "run_style verlet/settle", "tip group 'nowhere' does not exist"),
    ("every 10 window 5 ke_max 1 action halt", "run_style verlet/settle", "keyword 'action' must be stop or note, got 'halt'"),
    ("every 10 window 5 ke_max 1 rotation spinners", "run_style verlet/settle", "rotation group 'spinners' does not"),
    ("every 10 window 5 ke_max 1", "run_style verlet/settle extra", "run_style verlet/settle takes no arguments"),
])
@pytest.mark.liggghts
def test_errors_name_the_culprit(run_deck, settle, run_style, message):
    run = run_deck(oscillator_deck(settle, run_style=run_style, runs="run 10\n"), expect_ok=False)
    assert message in run.error


# ---------------------------------------------------------------- case keys and the rendered deck


def _render(name, **overrides):
    from jamrod.case import cases
    from jamrod.deck import scene as render

    p = cases.load_case(name, overrides)
    return p, render.render_case(p)


def test_rendered_deck_defines_the_fix_before_every_force_fix():
    """settle on: the fix (group free, the case's bounds, `after` = the end of the tip force's
    ramp, tip_force_start + tip_force_ramp = 1 + 1 s in the membrane case file) comes before
    every force-adding fix, and run_style verlet/settle is set for action stop only."""
    p, deck = _render("3d_membrane_jammed", settle_ke_max=1e-6, settle_tip_speed_max=1e-4)
    assert p.settle and p.settle_after_time == p.tip_force_start + p.tip_force_ramp == 2.0
    lines = deck.splitlines()
    fix_at = next(i for i, line in enumerate(lines) if line.startswith("fix settle "))
    assert lines[fix_at] == ("fix settle free settle/stop every ${settle_every} window ${settle_window} "
                             "ke_max ${settle_ke_max} rotation none vmax ${settle_tip_speed_max} tip tip after ${settle_after} "
                             "action stop")
    assert "variable settle_after index 2 " in deck
    force_fixes = [i for i, line in enumerate(lines)
                   if re.match(r"fix \S+ \S+ (vacuum/membrane|addforce|chain/kelvinvoigt|viscous|gravity)", line)]
    assert force_fixes and fix_at < min(force_fixes)
    assert deck.count("run_style verlet/settle") == 1
    _, noted = _render("3d_membrane_jammed", settle_ratio_max=1e-3, settle_action="note")
    assert "ratio_max ${settle_ratio_max}" in noted and "action note" in noted and "run_style" not in noted
    _, spun = _render("3d_membrane_jammed", settle_ke_max=1e-6, settle_ke_rotation=True)
    assert "ke_max ${settle_ke_max} rotation free_sleeve after" in spun  # the beads' spin, not the core's
    _, off = _render("3d_membrane_jammed")
    assert "settle" not in off


def test_settle_after_past_the_run_is_refused():
    from postproc.errors import UserError

    with pytest.raises(UserError, match="key 'settle_after'.*never settle"):
        _render("core_only", settle_ke_max=1e-9, settle_after=5.0)  # duration 5 s


@pytest.mark.liggghts
def test_rendered_core_only_stops_settled(run_deck):
    """core_only (gravity + damping, the cantilever the Newton solver matches) with a tip speed
    bound: `run ${steps}` ends before its 25000 steps, at the settling step; the tip then
    differs from the full run's by less than the bound x the first mode's time constant, which
    core_only.toml damps about critically (1 / omega_1 = 1 / 2.9 rad/s = 0.35 s): 3.5e-6 m.
    Under plain verlet action stop is refused, naming the run style."""
    _, deck = _render("core_only", settle_tip_speed_max=1e-5)
    deck = deck.replace("thermo_modify norm no flush yes", "thermo_modify norm no flush yes format float %.17g")
    stopped = run_deck(deck)
    full = run_deck(deck.replace("run_style verlet/settle", "run_style verlet"), expect_ok=False)
    assert "action stop needs 'run_style verlet/settle'" in full.error
    full = run_deck(deck.replace("action stop", "action note").replace("run_style verlet/settle", ""))
    (step, _), = settled_lines(stopped.log)
    a, b = read_log(stopped.log_path)[-1], read_log(full.log_path)[-1]
    assert int(a["Step"].iloc[-1]) == step < int(b["Step"].iloc[-1]) == 25000
    assert abs(column(a, "v_tip_y").iloc[-1] - column(b, "v_tip_y").iloc[-1]) < 3.5e-6
