"""fix vacuum/contact: the `mix` rules, static levels carried by atoms that change rank, and
every argument error, each against its reference.

References: the undamped linear contact's duration t_c = pi sqrt(m* / k) (docs/verification.md),
so k = m* (pi / t_c)^2 measures the stiffness a contact used; the initial-position rule of
`tag static` (a bead keeps the level of the zone it started in).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from postproc import read_dump
from postproc.log import column, read_log

from deckkit import atom, atoms, bead_mass, crossings, header, materials, thermo

pytestmark = pytest.mark.liggghts

R, RHO, KBASE, GAIN = 0.004, 1500.0, 1000.0, 20.0
M = bead_mass(R, RHO)


def k_of(level: float) -> float:
    return KBASE * (1 + GAIN * level)


def vacuum_deck(body: str, processors: str = "", box=0.05) -> str:
    return header(box=(-box, box) * 3, processors=processors) + materials(KBASE) + body


def contact_stiffness(run, gap_var="v_gap") -> float:
    """k = m* (pi / t_c)^2 from the one contact's start and end (linear interpolation)."""
    t = read_log(run.log_path)[-1]
    on_off = crossings(t["Time"].to_numpy(), column(t, gap_var).to_numpy() - 2 * R)
    assert len(on_off) == 2, f"expected one contact, got {len(on_off)} crossings"
    return (M / 2) * (math.pi / (on_off[1] - on_off[0])) ** 2


# ---------------------------------------------------------------- mix rules

@pytest.mark.parametrize("mix, expected", [("max", 1.0), ("mean", 0.6), ("min", 0.2)])
def test_mix_rule_sets_the_level_of_a_contact_between_zones(run_deck, mix, expected):
    # Bead 1 starts in region x < 0 (level 0.2), bead 2 in the default zone (level 1); they meet
    # head-on at x = 0. The contact's stiffness is k(v_mix): max -> k(1) = 21 kbase,
    # mean -> k(0.6) = 13 kbase, min -> k(0.2) = 5 kbase, read from the undamped t_c. At
    # dt = t_c(k(1)) / 100 the sampled t_c is within ~1e-4 (test_vacuum_fix's collision test):
    # tolerance 0.5 %, while neighbouring rules differ by 60 % or more. The per-atom output
    # (f_vac) must keep each bead's own level.
    gap, v0 = 2e-4, 0.2
    dt = math.pi * math.sqrt((M / 2) / k_of(1.0)) / 100
    steps = int(round((gap / v0 + 2.5 * math.pi * math.sqrt((M / 2) / k_of(0.2))) / dt))
    body = (atom(1, -R - gap / 2) + atom(1, R + gap / 2)
            + f"set group all diameter {2 * R} density {RHO}\n"
            + f"set atom 1 vx {v0 / 2}\nset atom 2 vx {-v0 / 2}\n"
            + "region left block INF 0 INF INF INF INF units box\n"
            + f"fix vac all vacuum/contact kbase {KBASE} gain {GAIN} level 1 region left level 0.2 mix {mix}\n"
            + f"fix integ all nve/sphere\ntimestep {dt:.17g}\n"
            + "variable gap equal x[2]-x[1]\n" + thermo("time", "v_gap")
            + "dump d all custom 100000 dump.lev id f_vac\ndump_modify d sort id\n"
            + f"run {steps}\n")
    run = run_deck(vacuum_deck(body))
    assert contact_stiffness(run) == pytest.approx(k_of(expected), rel=5e-3)
    levels = read_dump(run.path("dump.lev"))["f_vac"]
    assert np.array_equal(levels[:, 0], np.full(len(levels), 0.2)) and np.all(levels[:, 1] == 1.0)


# ---------------------------------------------------------------- static levels across ranks

@pytest.mark.mpi
@pytest.mark.parametrize("tag", ["static", "dynamic"])
def test_static_level_travels_with_an_atom_to_the_other_rank(run_deck, tag):
    # 2 ranks split at x = 0. Bead 1 starts at x = -0.03, inside region x < -0.02 (level 1), and
    # flies at 0.5 m/s to bead 2 at rest at x = +0.02 (default level 0, the other rank): the
    # contact happens on rank 1 after bead 1 has migrated. With `mix max` and `tag static` the
    # contact must have k(1) (bead 1 carried its level), with `tag dynamic` k(0) (its level
    # follows its position). Twelve more beads cross the split both ways without touching
    # anything; the per-atom level (f_vac) of every bead in every frame must be the
    # initial-position rule (static) or the current-position rule (dynamic): exact.
    # Contact reference and tolerance as in the mix test: t_c of the undamped contact, 0.5 %.
    rng = np.random.default_rng(2)
    free_x = np.concatenate([rng.uniform(-0.025, -0.005, 6), rng.uniform(0.005, 0.025, 6)])
    # two layers (z = -+0.03) of six, 16 mm apart in y: no free bead ever touches another
    free = np.column_stack([free_x, np.tile(np.linspace(-0.04, 0.04, 6), 2), np.repeat([-0.03, 0.03], 6)])
    free_v = np.where(free_x < 0, 1.0, -1.0) * rng.uniform(0.3, 0.4, 12)  # every free bead crosses x = 0
    dt = math.pi * math.sqrt((M / 2) / k_of(1.0)) / 100
    steps = int(round(0.11 / dt))
    body = (atom(1, -0.03) + atom(1, 0.02) + atoms(1, free)
            + f"set group all diameter {2 * R} density {RHO}\nset atom 1 vx 0.5\n"
            + "".join(f"set atom {i + 3} vx {v:.6g}\n" for i, v in enumerate(free_v))
            + "region deep block INF -0.02 INF INF INF INF units box\n"
            + f"fix vac all vacuum/contact kbase {KBASE} gain {GAIN} level 0 region deep level 1 mix max tag {tag}\n"
            + f"fix integ all nve/sphere\ntimestep {dt:.17g}\n"
            + "variable gap equal x[2]-x[1]\n" + thermo("time", "v_gap")
            + "dump d all custom 2000 dump.lev id x y z f_vac\n"
            + 'dump_modify d sort id format "%d %.17g %.17g %.17g %.17g"\n'
            + f"run {steps}\n")
    run = run_deck(vacuum_deck(body, processors="processors 2 1 1"), np=2)
    assert contact_stiffness(run) == pytest.approx(k_of(1.0 if tag == "static" else 0.0), rel=5e-3)
    traj = read_dump(run.path("dump.lev"))
    x, lev = traj.positions[:, :, 0], traj["f_vac"]
    assert (np.sign(x[0, 2:]) != np.sign(x[-1, 2:])).all()  # every free bead changed rank
    assert x[-1, 0] > 0  # bead 1 too
    rule = np.where((x[0] if tag == "static" else x) < -0.02, 1.0, 0.0)
    assert np.array_equal(lev, np.broadcast_to(rule, lev.shape))
    assert lev.max() == 1.0 and lev.min() == 0.0  # both zones occupied


# ---------------------------------------------------------------- argument errors

def error_deck(args: str, pre: str = "") -> str:
    return vacuum_deck(atom(1, -0.005) + atom(1, 0.005) + f"set group all diameter {2 * R} density {RHO}\n"
                       + pre + f"fix vac all vacuum/contact {args}\nfix integ all nve/sphere\ntimestep 1e-6\nrun 2\n")


ERRORS = [
    ("kbase", "", "Fix vacuum/contact: keyword 'kbase' needs a value"),
    ("kbase 1000 gain 20 level 0 tag", "", "Fix vacuum/contact: keyword 'tag' needs a value"),
    ("kbase 1000 gain 20 level 0 check maybe", "", "Fix vacuum/contact: keyword 'check' must be yes or no, got 'maybe'"),
    ("kbase 1000 gain 20 level 0 region", "",
     "Fix vacuum/contact: keyword 'region' needs a region ID, 'level' and a value"),
    ("kbase 1000 gain 20 level 0 region r lvl 1", "region r block 0 INF INF INF INF INF units box\n",
     "Fix vacuum/contact: expected 'level' after 'region r', got 'lvl'"),
    ("kbase 1000 gain 20 level 0 region r level 2", "region r block 0 INF INF INF INF INF units box\n",
     "Fix vacuum/contact: keyword 'level' of region r must be in [0, 1] (a vacuum level, or v_name), got 2"),
    ("kbase 1000 gain 20 level v_ax", "variable ax atom x\n",
     "Fix vacuum/contact: variable 'ax' must be equal-style"),
    ("kbase 1000 gain 20 level 0 region r level v_ax",
     "variable ax atom x\nregion r block 0 INF INF INF INF INF units box\n",
     "Fix vacuum/contact: variable 'ax' must be equal-style"),
]


@pytest.mark.parametrize("args, pre, message", ERRORS)
def test_argument_errors_name_the_culprit(run_deck, args, pre, message):
    run = run_deck(error_deck(args, pre), expect_ok=False)
    assert run.returncode != 0
    assert message in run.error, run.error


def test_point_particles_are_refused(run_deck):
    deck = (header(box=(-0.05, 0.05) * 3).replace("atom_style sphere", "atom_style atomic")
            + atom(1, -0.005) + atom(1, 0.005) + "mass 1 1e-3\n"
            + f"fix vac all vacuum/contact kbase {KBASE} gain {GAIN} level 0\nrun 0\n")
    run = run_deck(deck, expect_ok=False)
    assert "Fix vacuum/contact: needs atom_style sphere" in run.error, run.error


@pytest.mark.parametrize("missing", ["kn", "gamman_abs", "gammat_abs", "coefficientFriction"])
def test_missing_pair_property_is_named(run_deck, missing):
    # The pair (initialised before any fix) looks the properties up first, so its message is the
    # one a user sees: it must name the missing property.
    deck = error_deck(f"kbase {KBASE} gain {GAIN} level 0")
    deck = "".join(ln + "\n" for ln in deck.splitlines() if not ln.startswith(f"fix m_{missing} "))
    run = run_deck(deck, expect_ok=False)
    assert run.returncode != 0 and f"for {missing} as requested" in run.error, run.error


def test_ghost_velocities_are_required(run_deck):
    # Without `communicate single vel yes` the granular pair refuses first (it reads ghost
    # velocities too): the message must say so.
    deck = error_deck(f"kbase {KBASE} gain {GAIN} level 0").replace("communicate single vel yes",
                                                                    "communicate single vel no")
    run = run_deck(deck, expect_ok=False)
    assert run.returncode != 0 and "velocit" in run.error, run.error


def test_the_last_region_listed_decides_where_regions_overlap(run_deck):
    # Two regions overlapping on 0 < x < 0.01: A (x < 0.01) at level 0.3, then B (x > 0) at 0.7, default 0.1. An
    # atom's zone is the last listed region that holds it (src/vacuum_zones.h): the per-atom level (the fix's
    # per-atom vector) is 0.3 in A only, 0.7 in both and in B only, 0.1 outside both. Exact (the levels as given).
    xs = [-0.02, 0.005, 0.02]
    body = (atoms(1, [(x, 0.0, 0.0) for x in xs]) + f"set group all diameter {2 * R} density {RHO}\n"
            + "region A block -0.03 0.01 INF INF INF INF units box\nregion B block 0 INF INF INF INF INF units box\n"
            + f"fix vac all vacuum/contact kbase {KBASE} gain {GAIN} level 0.1 region A level 0.3 region B level 0.7\n"
            + "dump d all custom 1 dump.levels id f_vac\ndump_modify d sort id\nrun 0\n")
    run = run_deck(vacuum_deck(body))
    levels = read_dump(run.path("dump.levels"))["f_vac"][-1]
    assert levels.tolist() == [0.3, 0.7, 0.7]
    outside = run_deck(vacuum_deck(body.replace("-0.03 0.01", "-0.01 0.01")))
    assert read_dump(outside.path("dump.levels"))["f_vac"][-1].tolist() == [0.1, 0.7, 0.7]
