"""Numerical stability at the extremes, through the real launcher.

1. The critical time step fix vacuum/contact predicts (the one it refuses above at
   `safety 1`; docs/verification.md, "Critical time step": dt omega = 2 (sqrt(1 + zeta^2) - zeta), with
   omega = sqrt(k(v) / m*), zeta = c / (2 sqrt(k m*))) against the time step at which a
   two-bead contact is observed to blow up, found by bisection with `check no` and
   fix guard/blowup as the detector, for gain 0, 20, 100, 1000 and k_base 500, 5000 N/m.
2. Scene extremes (vacuum level 0/1 at gain up to 1000, core modulus 1 kPa .. 1 GPa,
   tip force 0 and 10x, no gravity, a single bead, no beads): each run completes with
   bounded energy, or stops with a clear refusal or guard error -- never NaN or an
   exploded state silently.
"""
from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from postproc import read_dump
from jamrod.run import runner
from postproc import log
from postproc.log import column, read_log

from deckkit import atom, bead_mass, critical_dt, header, materials, thermo

pytestmark = pytest.mark.liggghts

R, RHO, C = 0.004, 1500.0, 0.125   # bead radius (m), density (kg/m^3), normal dashpot (N s/m): the scene's
M = bead_mass(R, RHO)
PRESS, START = 0.02, 0.01          # equilibrium and initial overlap, fractions of R


def pressed_pair_deck(dt: float, kbase: float, gain: float, check: str = "no", safety: float = 1.0,
                      steps: int = 1500) -> str:
    """Two beads pressed together by opposite constant forces (equilibrium overlap PRESS R at
    k(1)), released at overlap START R: a sustained contact oscillation that stays closed
    (overlap PRESS +- (PRESS - START)) while the integration is stable."""
    k = kbase * (1.0 + gain)
    force = PRESS * R * k
    gap = -START * R
    e0 = 0.5 * k * ((PRESS - START) * R) ** 2
    body = (atom(1, -(R + gap / 2)) + atom(1, R + gap / 2)
            + f"set group all diameter {2 * R} density {RHO}\n"
            + "group a id 1\ngroup b id 2\n"
            + f"fix push_a a addforce {force:.17g} 0 0\nfix push_b b addforce {-force:.17g} 0 0\n"
            + f"fix vac all vacuum/contact kbase {kbase} gain {gain} level 1 safety {safety} check {check}\n"
            + "fix integ all nve/sphere\n"
            # Blown up: an overlap over half a radius (25x the designed one), or a kinetic energy
            # 1000x the initial elastic energy of the oscillation. A stable Verlet run reaches
            # at most 1 / (1 - (omega dt / 2)^2) of it (> 1000 only within 0.05 % of the limit).
            + f"fix guard all guard/blowup every 1 overlap_max 0.5 ke_max {1e3 * e0:.6g}\n"
            + f"timestep {dt:.17g}\n"
            + thermo("time", "ke", "f_vac[3]", every=100)
            + f"run {steps}\n")
    # shrink-wrapped: a bead kicked out by an unstable contact is never lost (the guard names it)
    return header(box=(-0.05, 0.05) * 3, periodic="m m m") + materials(kbase, C, C, 0.5) + body


CHECK_NO = re.compile(r"check no: critical step ([0-9.eE+-]+) s")
REFUSED = re.compile(r"exceeds ([0-9.eE+-]+) x the critical step ([0-9.eE+-]+) s")


def blows_up(run_deck, dt, kbase, gain) -> tuple[bool, float]:
    """(guard stopped the run, the fix's logged critical step)."""
    run = run_deck(pressed_pair_deck(dt, kbase, gain), expect_ok=False)
    predicted = float(CHECK_NO.search(run.log).group(1))
    if run.returncode == 0:
        t = read_log(run.log_path)[-1]
        # stable: the overlap stays within its designed band (damping only shrinks it)
        assert column(t, "f_vac[3]").max() <= 2 * PRESS - START + 1e-6
        return False, predicted
    assert "Fix guard/blowup: run blew up at step" in run.error, run.error
    assert "overlap of atom IDs 1 and 2" in run.error or "kinetic energy of group 'all'" in run.error, run.error
    return True, predicted


CONFIGS = [(kb, g) for kb in (500.0, 5000.0) for g in (0.0, 20.0, 100.0, 1000.0)]


@pytest.mark.parametrize("kbase,gain", CONFIGS)
def test_predicted_critical_step_against_observed_blowup(run_deck, kbase, gain):
    k = kbase * (1.0 + gain)
    ref = critical_dt(k, C, M / 2)          # independent: the same formula in Python (tests/deckkit.py)
    # The fix's prediction, at safety 1: runs at 0.999 x, is refused at 1.001 x (naming the step).
    ok = run_deck(pressed_pair_deck(0.999 * ref, kbase, gain, check="yes", steps=300))
    assert ok.returncode == 0
    bad = run_deck(pressed_pair_deck(1.001 * ref, kbase, gain, check="yes", steps=300), expect_ok=False)
    m = REFUSED.search(bad.error)
    assert m, bad.error
    predicted = float(m.group(2))
    assert predicted == pytest.approx(ref, rel=1e-5)
    # Every run at or below the refused limit of the default safety (0.5) stays bounded:
    assert not blows_up(run_deck, 0.5 * predicted, kbase, gain)[0], "blew up at the default safety limit"
    # Observed: bisection on dt in [0.8, 1.25] x predicted (ends checked), 5 halvings -> 1.4 % bracket.
    lo, hi = 0.8 * predicted, 1.25 * predicted
    assert not blows_up(run_deck, lo, kbase, gain)[0], "blew up at 0.8 x the predicted limit"
    assert blows_up(run_deck, hi, kbase, gain)[0], "stable at 1.25 x the predicted limit"
    for _ in range(5):
        mid = 0.5 * (lo + hi)
        if blows_up(run_deck, mid, kbase, gain)[0]:
            hi = mid
        else:
            lo = mid
    observed = 0.5 * (lo + hi)
    print(f"kbase {kbase:g} gain {gain:g}: predicted {predicted:.4g} s, observed {observed:.4g} s "
          f"({observed / predicted:.3f})")
    # The target is 20 %; the test holds 5 %: the bracket is 1.4 % wide and the formula is exact for
    # a linear damped mode (velocity Verlet, dashpot at the half-step velocity); the margin covers
    # the unilateral contact's nonlinearity. Measured: 1.004 (the bracket's midpoint) in all 8.
    # Every stable bisection point (all below the observed limit) stayed bounded (blows_up asserts it).
    assert observed == pytest.approx(predicted, rel=0.05)


# ---------------------------------------------------------------- scene extremes

STEPS = 1500   # 0.075 s at the default dt: long enough for a blow-up to show (it grows per step)

EXTREMES = [
    # (id, case, overrides, force, expected status)
    ("v0-gain1000", "3d_jammed", {"vacuum_gain": 1000.0, "vacuum_level": 0.0}, False, "ok"),
    ("v1-gain1000", "3d_jammed", {"vacuum_gain": 1000.0, "vacuum_level": 1.0}, False, "refused"),
    ("v1-gain1000-forced", "3d_jammed", {"vacuum_gain": 1000.0, "vacuum_level": 1.0}, True, "refused"),
    ("v1-gain1000-fast", "3d_jammed", {"vacuum_gain": 1000.0, "vacuum_level": 1.0, "fidelity": "fast"}, False, "ok"),
    ("2d-v1-gain1000-fast", "2d_jammed", {"vacuum_gain": 1000.0, "fidelity": "fast"}, False, "ok"),
    ("E-1kPa", "3d_jammed", {"core_youngs_modulus": 1.0e3}, False, "ok"),
    ("E-1GPa", "3d_jammed", {"core_youngs_modulus": 1.0e9}, False, "refused"),
    ("E-1GPa-forced", "3d_jammed", {"core_youngs_modulus": 1.0e9}, True, "unstable"),
    ("E-1GPa-fast", "3d_jammed", {"core_youngs_modulus": 1.0e9, "fidelity": "fast"}, False, "ok"),
    ("tip-0", "3d_half_jammed", {"tip_force": [0.0, 0.0, 0.0]}, False, "ok"),
    ("tip-10x", "3d_half_jammed", {"tip_force": [0.0, -0.1, 0.0]}, False, "ok"),
    ("no-gravity", "3d_half_jammed", {"gravity": [0.0, 0.0, 0.0]}, False, "ok"),
    ("single-bead", "3d_jammed", {"sleeve_rings": 1, "beads_per_node": 1}, False, "ok"),
    ("no-beads", "3d_jammed", {"sleeve": False, "vacuum_model": "none"}, False, "ok"),
]


def _frames_finite(run_dir) -> tuple[int, np.ndarray, np.ndarray]:
    """(frames, first positions, last positions) of dump.atoms; asserts every frame is finite."""
    traj = read_dump(run_dir / "dump.atoms")
    x = np.asarray(traj.positions)
    assert np.all(np.isfinite(x)), "non-finite positions in the dump"
    v = np.stack([traj[c] for c in ("vx", "vy", "vz")], axis=-1)
    assert np.all(np.isfinite(v)), "non-finite velocities in the dump"
    return len(x), x[0], x[-1]


@pytest.mark.parametrize("name,case,overrides,force,expected", EXTREMES, ids=[e[0] for e in EXTREMES])
def test_extreme_scene_completes_bounded_or_stops_clearly(tmp_path, name, case, overrides, force, expected):
    from jamrod.case import cases

    p = cases.load_case(case, overrides)
    steps = max(STEPS, 2 * p["dump_every"] + 1)  # at least 3 dump frames, even at a small preset dt
    info = runner.run_case(p, run_dir=tmp_path / name, force=force, quiet=True, analyze=False, plot=False,
                           variables={"steps": steps} if p["steps"] > steps else None, timeout=120)
    summary = json.loads((tmp_path / name / "summary.json").read_text())
    assert info["status"] == summary["status"] == expected, info["message"]
    msg = info["message"]
    if expected == "ok":
        fig = info["figures"]
        assert fig["finite"], "thermo output has NaN/inf"
        # Energy: kinetic energy never exceeds the work the loads can do (initial elastic energy
        # is zero: no overlaps, straight rod; every dashpot dissipates) -- an independent physical
        # bound, 10x tighter than the guard's ke_max.
        ke = log.thermo(tmp_path / name / "log.liggghts")["KinEng"].to_numpy()
        assert ke.max() <= p["guard_load_work"], f"kinetic energy {ke.max():.3g} J above the loads' work"
        n, x0, x1 = _frames_finite(tmp_path / name)
        assert n >= 2
        # Nothing attached moves more than 2 L; a free bead falls at most g T^2 / 2 more.
        t = info["steps"] * p["dt"]
        g = math.sqrt(sum(c * c for c in p["gravity"]))
        assert np.linalg.norm(x1 - x0, axis=1).max() <= 2 * p["core_length"] + 0.5 * g * t * t
    elif expected == "refused":
        # both numbers: the time step and the critical step it exceeds
        assert re.search(r"time step [0-9.eE+-]+ s exceeds [0-9.]+ x the critical step [0-9.eE+-]+ s", msg), msg
        if force:
            assert "vacuum/contact" in msg  # LIGGGHTS' own check, jamrod's skipped with --force
        else:
            assert info["stability"]["dt"] > info["stability"]["dt_max"]
    else:  # unstable: the guard stopped it, naming step, atom and bound; the frames so far are finite
        assert re.search(r"Fix guard/blowup: run blew up at step \d+: .*atom ID \d+", msg), msg
        assert "exceeds ke_max" in msg or "overlap_max" in msg or "non-finite" in msg
        assert (tmp_path / name / "log.liggghts").is_file()
        _frames_finite(tmp_path / name)


def test_fidelity_fast_makes_the_1GPa_core_stable_automatically():
    # The chain's own limit binds at 1 GPa (zig-zag mode, dt_crit = 5.9e-6 s at 21 nodes, far below
    # the contact's 2.65e-4 s): stability.py refuses dt = 5e-5 s naming both numbers, and a fidelity
    # preset picks dt as a fraction of exactly that limit.
    from jamrod.case import cases
    from jamrod.case import stability

    p = cases.load_case("3d_jammed", {"core_youngs_modulus": 1.0e9})
    rep = stability.assess(p)
    assert rep.limiting.name == "chain" and not rep.ok
    m_node = p["core_node_mass"]
    omega = math.sqrt((4 * p["kbond"] + 16 * p["bend_EI"] / p["rest_length"] ** 3) / m_node)
    assert rep.dt_crit == pytest.approx(2.0 / omega, rel=0.01)  # lightly damped zig-zag (zeta 0.0015)
    with pytest.raises(stability.StabilityError, match=r"5e-05 s exceeds 0.5 x the critical step 5.911e-06 s"):
        stability.check(p)
    q = cases.load_case("3d_jammed", {"core_youngs_modulus": 1.0e9, "fidelity": "fast"})
    assert stability.assess(q).ok
    fraction = min(cases.FIDELITY_PRESETS["fast"]["dt_fraction"], 0.99 * q["stability_safety"])
    assert q["dt"] == pytest.approx(fraction * stability.assess(q).dt_crit)


def test_guard_arguments_are_checked(run_deck):
    base = header() + materials(500.0) + atom(1, 0.0) + f"set group all diameter {2 * R} density {RHO}\n"
    for args, text in (("every 0", "keyword 'every' must be an integer >= 1"),
                       ("ke_max -1", "keyword 'ke_max' must be >= 0"),
                       ("speed 3", "unknown keyword 'speed'"),
                       ("every", "keyword 'every' needs a value")):
        run = run_deck(base + f"fix g all guard/blowup {args}\nrun 1\n", expect_ok=False)
        assert run.returncode != 0 and text in run.error, run.error


def test_guard_stops_a_non_finite_state_naming_atom_and_step(run_deck):
    # An infinite force (1e308 x 10 overflows) makes the bead's state non-finite in the first step:
    # the guard must stop at step 1 (not write NaN on), naming the atom; the step-0 dump frame stays.
    # one bead, shrink-wrapped box, no pair style (no neighbour bins to trip over first)
    deck = ("units si\ndimension 3\natom_style sphere\natom_modify map array sort 0 0.0\nboundary m m m\n"
            "newton off\ncommunicate single vel yes\nregion box block -0.1 0.1 -0.1 0.1 -0.1 0.1 units box\n"
            "create_box 1 box\n" + atom(1, 0.0)
            + f"set group all diameter {2 * R} density {RHO}\n"
            + "group one id 1\nvariable big equal 1e308*10\nfix push one addforce v_big 0 0\n"
            + "fix integ all nve/sphere\nfix guard all guard/blowup\ntimestep 1e-5\n"
            + "dump d all custom 1 dump.atoms id x y z vx vy vz\nrun 10\n")
    run = run_deck(deck, expect_ok=False)
    assert re.search(r"Fix guard/blowup: run blew up at step 1: atom ID 1 has a non-finite (position|velocity)",
                     run.error), run.error
    traj = read_dump(run.path("dump.atoms"))
    assert traj.n_frames == 1 and np.all(np.isfinite(np.asarray(traj.positions)))


@pytest.mark.mpi
def test_guard_stop_is_collective_on_two_ranks(tmp_path):
    # error->all on every rank: the message reaches the log (error->one would not), status unstable.
    info = runner.run_case("3d_jammed", {"core_youngs_modulus": 1.0e9}, run_dir=tmp_path / "np2", np=2,
                           force=True, quiet=True, analyze=False, plot=False, variables={"steps": 200})
    assert info["status"] == "unstable", info["message"]
    # strict decoding: LIGGGHTS 3.8 appends a random "tip of the day" through a dangling pointer
    # after 1 error in 5 (garbage bytes); the launcher switches it off (src/main.cpp)
    log = (tmp_path / "np2" / "log.liggghts").read_bytes().decode("utf-8")
    assert "ERROR: jamrod-status: unstable Fix guard/blowup: run blew up at step" in log


def test_fidelity_presets_resolve_from_the_scene_limit():
    # Each preset: its n_core, the case's sleeve kept (21 rings x 6 = 126 beads whatever n_core),
    # dt = its fraction (capped at 0.99 x the refusal thresholds) of the scene's dt_crit, which
    # the stability check then accepts; a preset with an explicit dt or n_core is refused.
    from jamrod.case import cases
    from jamrod.case import stability
    from postproc.errors import UserError

    for name, preset in cases.FIDELITY_PRESETS.items():
        p = cases.load_case("3d_half_jammed", {"fidelity": name})
        assert p["n_core"] == preset["n_core"] and p["n_beads"] == 126 and p["sleeve_ring_count"] == 21
        rep = stability.assess(p)
        assert rep.ok
        assert p["dt"] == pytest.approx(min(preset["dt_fraction"], 0.495) * rep.dt_crit, rel=1e-12)
        assert p["steps"] == round(p["duration"] / p["dt"])
    with pytest.raises(UserError, match="fidelity = 'fast' sets dt and n_core itself"):
        cases.load_case("3d_half_jammed", {"fidelity": "fast", "dt": 1e-5})
    with pytest.raises(UserError, match="key 'fidelity' must be one of"):
        cases.load_case("3d_half_jammed", {"fidelity": "medium"})
