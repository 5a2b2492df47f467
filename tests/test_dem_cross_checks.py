"""Cross-checks between the three implementations of the core: the C++ fix, the
Python analysis of its dumps, and the Newton solver, on real runs."""
from __future__ import annotations

import math

import numpy as np
import pytest

from postproc import read_dump
from jamrod.case import cases
from jamrod.run import runner
from postproc.log import column, read_log
from postproc.newton import solve
from postproc.newton.case import problem_from_case

from deckkit import atoms, header, thermo

pytestmark = pytest.mark.liggghts


def test_bond_energy_from_dump_equals_the_fix_energy(run_deck):
    # A bent 3-D chain vibrating with stretch and bending: the energies postproc computes
    # from a full-precision dump (17 digits) equal the fix's own f_core[1], f_core[2] to
    # round-off, 1e-9 relative, frame by frame.
    n, dx, kbond, EI = 15, 0.0075, 524.0, 2.45e-5
    s = np.arange(n) * dx
    x = np.column_stack([s, 0.004 * np.sin(30 * s), 0.003 * (1 - np.cos(25 * s))])
    deck = (header(box=(-0.05, 0.2, -0.1, 0.1, -0.1, 0.1), sort=False, neighbor=0.001) + "pair_style none\n"
            + atoms(1, x) + "set type 1 diameter 0.01 density 900\n"
            + f"fix core all chain/kelvinvoigt kbond {kbond} cbond 0.01 bend {EI} cbend 1e-9 rest {dx}\n"
            + "fix integ all nve\ntimestep 5e-5\n"
            + "dump d all custom 200 dump.atoms id type x y z\ndump_modify d sort id\n"
            + 'dump_modify d format "%d %d %.17g %.17g %.17g"\n'
            + thermo("f_core", "f_core[1]", "f_core[2]", every=200) + "run 2000\n")
    run = run_deck(deck)
    traj = read_dump(run.path("dump.atoms"))
    table = read_log(run.log_path)[-1]
    assert np.array_equal(traj.steps, table["Step"].to_numpy())
    energy = traj.select(type=1).bond_energy(kbond=kbond, bend=EI, rest_lengths=np.full(n - 1, dx))
    np.testing.assert_allclose(energy.stretch, column(table, "f_core[1]").to_numpy(), rtol=1e-9)
    np.testing.assert_allclose(energy.bend, column(table, "f_core[2]").to_numpy(), rtol=1e-9)
    np.testing.assert_allclose(energy.total, column(table, "f_core").to_numpy(), rtol=1e-9)
    assert energy.bend.min() > 0 and energy.stretch.max() > 0


def test_newton_matches_the_dem_core_at_rest(tmp_path):
    # core_only: the DEM rod damped to rest (5 s, kinetic energy < 1e-12 J) and the
    # Newton solver on the same discretisation (free length (N - 1.5) dx, clamp at the
    # midpoint of the held first edge) must agree on the tip position within 1% of the
    # tip deflection; both discretise the same energy, so the gap measures the DEM's
    # residual motion and its axial dashpot, far below that.
    p = cases.load_case("core_only")
    info = runner.run_case(p, run_dir=tmp_path / "core_only", analyze=True, plot=False, quiet=True)
    assert info["status"] == "ok", info["message"]
    core = read_dump(tmp_path / "core_only" / "dump.atoms").select(type=1)
    tip_dem = core.tip()[-1]
    prob = problem_from_case(p)
    sol = solve(prob.rod, **prob.kwargs)
    tip_newton = sol.tip + prob.offset
    deflection = math.hypot(*(tip_dem[:2] - np.array([p["core_length"], 0.0])))
    assert deflection > 0.05  # a large-deflection case: the tip hangs well below the base
    assert np.linalg.norm(tip_newton - tip_dem) < 0.01 * deflection
