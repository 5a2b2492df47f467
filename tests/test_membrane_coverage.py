"""fix vacuum/membrane: the pressure fade, the wall's dashpot and push-only clamp, levels and
chambers carried by beads that change rank, and every argument error.

References: the force law of docs/membrane.md written out here (penetration
s = dist(x, polyline) + r - R_m; pressure weight w = 1 for s >= -H, (s + H + W) / W in the
fade, 0 below; wall max(0, kwall s + cwall v_rel) for s > 0 with v_rel the bead's outward
speed relative to the lever-rule point of its segment; reaction on the segment's nodes by
the lever rule), the initial-position rule of `tag static`, decomposition independence.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from postproc import read_dump
from postproc.log import column, read_log

from deckkit import atoms, header, thermo

pytestmark = pytest.mark.liggghts

RC, RB, RHO_B = 0.005, 0.004, 1500.0
RM = 0.014  # membrane radius: > RC + 2 RB = 0.013
H, W = RB / 2, RB / 8  # default drape band r/2 and fade band/4
AREA = math.pi * RB**2


def body(core, beads, fix_line: str, extra: str = "", dump_every: int = 1, dump_vel: bool = False) -> str:
    cols = "id type x y z vx vy vz fx fy fz" if dump_vel else "id type x y z fx fy fz"
    return (atoms(1, core) + atoms(2, beads)
            + f"set type 1 diameter {2 * RC} density 1000\nset type 2 diameter {2 * RB} density {RHO_B}\n"
            + "group core type 1\ngroup beads type 2\n" + extra + fix_line
            + f"dump f all custom {dump_every} dump.f {cols}\n"
            + 'dump_modify f sort id format "%d %d' + " %.17g" * (len(cols.split()) - 2) + '"\n')


def forces(traj, frame=-1) -> np.ndarray:
    return np.stack([traj[c][frame] for c in ("fx", "fy", "fz")], axis=-1)


def straight_core(n: int, x0: float = 0.0, dx: float = 0.01) -> np.ndarray:
    return np.array([(x0 + k * dx, 0.0, 0.0) for k in range(n)])


# ---------------------------------------------------------------- pressure fade

def test_pressure_fades_with_the_documented_weight(run_deck):
    # Three beads in the fade zone -(H + W) < s < -H at target weights 0.2, 0.55, 0.9, one at
    # s = -H exactly (w = 1) and one just below -(H + W) (w = 0), each on its own segment of a
    # straight core, pointing different ways. Force on a bead: w p pi r^2 toward the axis,
    # w = (s + H + W) / W from its actual position; reaction on the segment's nodes by the lever
    # rule. Round-off only: tolerance 1e-9 of p pi r^2.
    p = 400.0
    core = straight_core(6)
    dirs = [(0, 1, 0), (0, 0, 1), (0, -1, 0), (0, 0, -1), (0, 0.6, 0.8)]
    s_target = [-H - 0.8 * W, -H - 0.45 * W, -H - 0.1 * W, -H, -H - W - 1e-5]
    beads = np.array([(0.005 + 0.01 * k, 0, 0) + (RM - RB + s) * np.array(d, float)
                      for k, (s, d) in enumerate(zip(s_target, dirs))])
    deck = header(ntypes=2, sort=False) + body(core, beads, f"fix mem beads vacuum/membrane core core radius {RM} "
                                               f"pressure {p} level 1 kwall 2000\n")
    run = run_deck(deck + thermo("f_mem[2]", "f_mem[3]") + "run 0\n")
    f = forces(read_dump(run.path("dump.f")))
    nc = len(core)
    radial = np.linalg.norm(beads[:, 1:], axis=1)
    s = radial + RB - RM
    w = np.clip((s + H + W) / W, 0.0, 1.0)
    assert w[:3] == pytest.approx([0.2, 0.55, 0.9], abs=1e-9)
    n = beads.copy()
    n[:, 0] = 0.0
    n /= radial[:, None]
    ref = -(w * p * AREA)[:, None] * n
    assert np.abs(f[nc:] - ref).max() < 1e-9 * p * AREA
    react = np.zeros_like(core)
    for k in range(len(beads)):  # bead k at t = 1/2 on segment k
        react[k] += 0.5 * -ref[k]
        react[k + 1] += 0.5 * -ref[k]
    assert np.abs(f[:nc] - react).max() < 1e-9 * p * AREA
    t = read_log(run.log_path)[-1]
    assert column(t, "f_mem[2]").iloc[-1] == pytest.approx((w * p * AREA).sum(), rel=1e-9)
    assert column(t, "f_mem[3]").iloc[-1] == 4  # the w = 0 bead is not on the membrane


# ---------------------------------------------------------------- wall dashpot and clamp

def test_wall_dashpot_and_push_only_clamp(run_deck):
    # Four beads 0.2 mm outside the membrane (s = 2e-4 m), each at the middle of its own segment,
    # with radial (outward +y) speeds; the core nodes move too, so the dashpot sees the speed
    # relative to the lever-rule point: v_rel = v_b - ((1-t) v_a + t v_c). Wall force
    # max(0, kwall s + cwall v_rel) on top of the full pressure p pi r^2:
    #   moving out  (v_rel = +0.1):  kwall s + cwall v_rel
    #   still       (v_rel =  0  ):  kwall s
    #   receding    (v_rel = -0.2):  kwall s + cwall v_rel (still pushing, less)
    #   receding fast (v_rel = -0.6): 0, the membrane never pulls: only the pressure remains.
    # Reference: these formulas; round-off only: 1e-9 of the largest force.
    p, kwall, cwall, sgap = 300.0, 2000.0, 1.0, 2e-4
    core = straight_core(5)
    v_core = np.array([0.0, 0.05, -0.1, 0.2, 0.0])  # y speeds of the nodes
    v_rel = np.array([0.1, 0.0, -0.2, -0.6])
    t = 0.5
    v_point = (1 - t) * v_core[:-1] + t * v_core[1:]
    beads = np.array([(0.005 + 0.01 * k, RM - RB + sgap, 0.0) for k in range(4)])
    v_bead = v_point + v_rel
    vel = ("".join(f"set atom {k + 1} vy {v:.17g}\n" for k, v in enumerate(v_core))
           + "".join(f"set atom {len(core) + k + 1} vy {v:.17g}\n" for k, v in enumerate(v_bead)))
    fix = f"fix mem beads vacuum/membrane core core radius {RM} pressure {p} level 1 kwall {kwall} cwall {cwall}\n"
    run = run_deck(header(ntypes=2, sort=False) + body(core, beads, fix, extra=vel) + "timestep 1e-6\nrun 0\n")
    f = forces(read_dump(run.path("dump.f")))
    wall = np.maximum(0.0, kwall * sgap + cwall * v_rel)
    assert wall[3] == 0.0 and kwall * sgap + cwall * v_rel[3] < 0  # the clamp is exercised
    total = wall + p * AREA
    nc = len(core)
    scale = total.max()
    assert np.abs(f[nc:, 1] + total).max() < 1e-9 * scale
    assert np.abs(f[nc:, [0, 2]]).max() < 1e-12 * scale
    react = np.zeros(nc)
    react[:-1] += (1 - t) * total
    react[1:] += t * total
    assert np.abs(f[:nc, 1] - react).max() < 1e-9 * scale


# ---------------------------------------------------------------- errors

def error_deck(fix_args: str, head: str | None = None, pre: str = "", beads=((0.005, 0.0095, 0.0),)) -> str:
    core = [(0, 0, 0), (0.01, 0, 0)]
    head = header(ntypes=2, sort=False) if head is None else head
    return (head + body(core, beads, f"fix mem {fix_args}\n", extra=pre)
            + "fix i beads nve/sphere\ntimestep 1e-5\nrun 1\n")


BASE = f"core core radius {RM} pressure 100 level 1 kwall 1000"
ERRORS = [
    ("septum_decreasing", f"beads vacuum/membrane {BASE} septum 0.01 0.005",
     "Fix vacuum/membrane: keyword 'septum' positions must be > 0 and increasing (m), got 0.005"),
    ("septum_zero", f"beads vacuum/membrane {BASE} septum 0",
     "Fix vacuum/membrane: keyword 'septum' positions must be > 0 and increasing (m), got 0"),
    ("septum_equal", f"beads vacuum/membrane {BASE} septum 0.004 0.004",
     "Fix vacuum/membrane: keyword 'septum' positions must be > 0 and increasing (m), got 0.004"),
    ("septum_without_position", f"beads vacuum/membrane septum tag static {BASE}",
     "Fix vacuum/membrane: keyword 'septum' needs at least one arc position (m)"),
    ("kwall_zero", f"beads vacuum/membrane core core radius {RM} pressure 100 level 1 kwall 0",
     "Fix vacuum/membrane: keyword 'kwall' must be > 0 (N/m), got 0"),
    ("kwall_negative", f"beads vacuum/membrane core core radius {RM} pressure 100 level 1 kwall -5",
     "Fix vacuum/membrane: keyword 'kwall' must be > 0 (N/m), got -5"),
    ("radius_zero", "beads vacuum/membrane core core radius 0 pressure 100 level 1 kwall 1000",
     "Fix vacuum/membrane: keyword 'radius' must be > 0 (m), got 0"),
    ("cwall_negative", f"beads vacuum/membrane {BASE} cwall -1",
     "Fix vacuum/membrane: keyword 'cwall' must be >= 0 (N s/m), got -1"),
    ("band_negative", f"beads vacuum/membrane {BASE} band -0.001",
     "Fix vacuum/membrane: keyword 'band' must be >= 0 (m), got -0.001"),
    ("fade_zero", f"beads vacuum/membrane {BASE} fade 0", "Fix vacuum/membrane: keyword 'fade' must be > 0 (m), got 0"),
    ("unknown_keyword", f"beads vacuum/membrane {BASE} colour red",
     "Fix vacuum/membrane: unknown keyword 'colour' (expected core, radius, pressure, level, region, kwall, cwall, "
     "band, fade, tag, septum)"),
    ("keyword_without_value", f"beads vacuum/membrane {BASE} cwall",
     "Fix vacuum/membrane: keyword 'cwall' needs a value"),
    ("missing_core", f"beads vacuum/membrane radius {RM} pressure 100 level 1 kwall 1000",
     "Fix vacuum/membrane: missing keyword 'core' (group of the core chain)"),
    ("missing_level", f"beads vacuum/membrane core core radius {RM} pressure 100 kwall 1000",
     "Fix vacuum/membrane: missing keyword 'level' (default vacuum level, 0..1)"),
    ("missing_kwall", f"beads vacuum/membrane core core radius {RM} pressure 100 level 1",
     "Fix vacuum/membrane: missing keyword 'kwall' (membrane radial stiffness, N/m)"),
    ("same_groups", f"core vacuum/membrane {BASE}",
     "Fix vacuum/membrane: the bead group and the core group must differ"),
    ("overlapping_groups", f"all vacuum/membrane {BASE}",
     "Fix vacuum/membrane: 2 atoms are in both the bead group 'all' and the core group 'core'"),
    ("variable_wrong_style", f"beads vacuum/membrane core core radius {RM} pressure 100 level v_ax kwall 1000",
     "Fix vacuum/membrane: variable 'ax' must be equal-style"),
    ("region_level_out_of_range", f"beads vacuum/membrane {BASE} region r level 1.5",
     "Fix vacuum/membrane: keyword 'level' of region r must be in [0, 1] (a vacuum level, or v_name), got 1.5"),
]


@pytest.mark.parametrize("name, args, message", ERRORS, ids=[e[0] for e in ERRORS])
def test_argument_errors_name_the_culprit(run_deck, name, args, message):
    pre = "variable ax atom x\nregion r block 0 INF INF INF INF INF units box\n"
    run = run_deck(error_deck(args, pre=pre), expect_ok=False)
    assert run.returncode != 0
    assert message in run.error, run.error


def test_two_dimensional_box_is_refused(run_deck):
    head = header(box=(-0.1, 0.1, -0.1, 0.1, -0.001, 0.001), ntypes=2, sort=False, dim=2, periodic="f f p")
    run = run_deck(error_deck(f"beads vacuum/membrane {BASE}", head=head, beads=((0.005, 0.0095, 0.0),)),
                   expect_ok=False)
    assert "Fix vacuum/membrane: the membrane is a 3-D tube (dimension 3)" in run.error, run.error


@pytest.mark.parametrize("periodic", ["p f f", "f f p"])
def test_periodic_box_is_refused(run_deck, periodic):
    head = header(ntypes=2, sort=False, periodic=periodic)
    run = run_deck(error_deck(f"beads vacuum/membrane {BASE}", head=head), expect_ok=False)
    assert ("Fix vacuum/membrane: needs a non-periodic box (the core polyline is not unwrapped)"
            in run.error), run.error


def test_newton_on_and_single_node_core_are_refused(run_deck):
    run = run_deck(error_deck(f"beads vacuum/membrane {BASE}").replace("newton off", "newton on"), expect_ok=False)
    assert "Fix vacuum/membrane: needs 'newton off' (it adds forces to owned atoms only)" in run.error, run.error
    one = error_deck(f"beads vacuum/membrane {BASE}").replace("group core type 1", "group core id 1")
    one = one.replace("group beads type 2", "group beads id 3")
    run = run_deck(one, expect_ok=False)
    assert ("Fix vacuum/membrane: core group 'core' has 1 atoms, the membrane's axis needs at least 2"
            in run.error), run.error


def test_lost_core_atom_stops_the_run(run_deck):
    # A core node leaving the box (`thermo_modify lost ignore` drops it): the axis is broken and
    # the fix must stop naming the node.
    deck = error_deck(f"beads vacuum/membrane {BASE}").replace(
        "fix i beads nve/sphere", "fix i all nve/sphere\nset atom 2 vx 500\nthermo_modify lost ignore"
    ).replace("run 1", "run 100")
    run = run_deck(deck, expect_ok=False)
    assert "Fix vacuum/membrane: core atom ID 2 is lost (the membrane's axis is broken)" in run.error, run.error


# ---------------------------------------------------------------- 2 ranks: levels and chambers move with beads

@pytest.mark.mpi
@pytest.mark.parametrize("tag", ["static", "dynamic"])
def test_levels_travel_with_beads_to_the_other_rank(run_deck, tag):
    # A held straight core from x = -0.04 to 0.04 m, 2 ranks split at x = 0. Eight beads in the
    # drape band (s = -H/2: w = 1) are carried along x by `fix move` (their radius fixed), four
    # each way, all across the split; region x < -0.016 has level 1, the default 0.25. The
    # pressure force on a bead is level x p pi r^2, so |F| / (p pi r^2) is the bead's level:
    # with `tag static` it must be the level of its start position in every frame, with
    # `tag dynamic` that of its current position. Exact up to round-off: 1e-12.
    p = 500.0
    core = straight_core(9, x0=-0.04)
    x0 = np.array([-0.03, -0.02, -0.012, -0.006, 0.006, 0.012, 0.02, 0.03])
    vx = np.where(x0 < 0, 0.5, -0.5)
    ang = np.linspace(0, 2 * np.pi, 9)[:-1]
    rad = RM - RB - H / 2
    beads = np.column_stack([x0, rad * np.cos(ang), rad * np.sin(ang)])
    moves = "".join(f"group m{k} id {len(core) + k + 1}\nfix mv{k} m{k} move linear {v} 0 0\n"
                    for k, v in enumerate(vx))
    fix = (f"fix mem beads vacuum/membrane core core radius {RM} pressure {p} level 0.25 "
           f"region deep level 1 kwall 2000 tag {tag}\n")
    deck = (header(ntypes=2, sort=False, processors="processors 2 1 1")
            + body(core, beads, fix, extra="region deep block INF -0.016 INF INF INF INF units box\n",
                   dump_every=500)
            + moves + "timestep 1e-5\nrun 6000\n")
    run = run_deck(deck, np=2)
    traj = read_dump(run.path("dump.f"))
    nc = len(core)
    x = traj.positions[:, nc:, 0]
    level = np.linalg.norm(np.stack([traj[c][:, nc:] for c in ("fx", "fy", "fz")], axis=-1), axis=-1) / (p * AREA)
    assert (np.sign(x[0]) != np.sign(x[-1])).all()  # every bead changed rank
    where = x[:1] if tag == "static" else x
    rule = np.broadcast_to(np.where(where < -0.016, 1.0, 0.25), level.shape)
    assert np.abs(level - rule).max() < 1e-12
    assert (rule == 1.0).any() and (rule == 0.25).any()


def septum_deck(processors: str) -> str:
    # Held core from x = -0.02 to 0.02 m, septum at arc 0.03 m (x = 0.01), no pressure. Bead 1
    # (chamber 0) starts at x = -0.01 moving +x at 0.1 m/s: it crosses the rank split at x = 0,
    # hits the septum, bounces and crosses back. Bead 2 (chamber 1) starts at x = 0.0175 moving -x
    # at 0.02 m/s, bounces at t = 0.175 s and is still over the core (x < 0.02) at the end.
    core = straight_core(5, x0=-0.02)
    beads = [(-0.01, 0.007, 0.0), (0.0175, 0.0, 0.007)]
    fix = f"fix mem beads vacuum/membrane core core radius {RM} pressure 0 level 1 kwall 2000 septum 0.03\n"
    return (header(ntypes=2, sort=False, processors=processors)
            + body(core, beads, fix, extra="set atom 6 vx 0.1\nset atom 7 vx -0.02\n", dump_every=20,
                   dump_vel=True)
            + "fix integ beads nve/sphere\ntimestep 1e-5\n" + thermo("f_mem[8]", every=200) + "run 40000\n")


@pytest.mark.mpi
def test_septum_holds_beads_that_change_rank(run_deck):
    # Each bead's chamber walls are set at set-up and must travel with it: on 2 ranks bead 1
    # stays behind x = 0.01 - r (overlap bound 1e-4 m: kwall 2000 N/m stops 0.1 m/s at
    # v sqrt(m / k) = 4.5e-5 m) after crossing ranks, bead 2 beyond 0.01 + r; both bounce
    # (undamped wall). 1 and 2 ranks give the same trajectory to round-off (1e-10 m).
    one = read_dump(run_deck(septum_deck("")).path("dump.f"))
    two = read_dump(run_deck(septum_deck("processors 2 1 1"), np=2).path("dump.f"))
    assert np.abs(one.positions - two.positions).max() < 1e-10
    x = two.positions[:, 5:, 0]
    assert x[0, 0] < 0 and (x[:, 0] > 0).any() and x[-1, 0] < 0  # bead 1 crossed the split twice
    assert 0.01 < (x[:, 0] + RB).max() <= 0.01 + 1e-4
    assert 0.01 - 1e-4 <= (x[:, 1] - RB).min() < 0.01
    assert two["vx"][-1, 5] < -0.099 and two["vx"][-1, 6] > 0.0199


def test_core_group_deleted_between_runs_is_named(run_deck):
    # The fix keeps the core group's name: a later run must find it again or stop naming it.
    deck = error_deck(f"beads vacuum/membrane {BASE}").replace("run 1\n", "run 0\ngroup core delete\nrun 0\n")
    run = run_deck(deck, expect_ok=False)
    assert "Fix vacuum/membrane: core group 'core' no longer exists" in run.error, run.error
