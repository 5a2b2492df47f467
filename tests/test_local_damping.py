"""fix damping/local (Cundall's local damping) against the linear oscillator it makes piecewise exact.

A bead on a linear spring (the ground wall's Hooke contact would do, but a tether is cleaner:
fix spring tether, k) moves under F = -k x. Local damping subtracts alpha |F| against the
velocity, so the spring acts as k (1 + alpha) while the bead moves away from equilibrium and as
k (1 - alpha) while it returns (docs/model.md, "Local damping"): the speed at each crossing of
x = 0 falls by sqrt((1 - alpha) / (1 + alpha)) per half cycle, and the half period is
(pi / 2) sqrt(m / k) (1 / sqrt(1 + alpha) + 1 / sqrt(1 - alpha)). Both exact for the
continuous motion. Velocity Verlet at dt = T / 2000 is second-order accurate between the turning
points; at each turning point the damping force jumps (v changes sign), where the step is
first-order, an error of ~dt / (T / 2) = 1e-3 in the timing of that half cycle: tolerance 1e-3
on the crossing speeds, 3e-3 on the half periods.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from postproc.log import column, read_log

from deckkit import atoms, header, thermo

pytestmark = pytest.mark.liggghts

K, DENSITY, RADIUS, V0 = 2.0, 1000.0, 0.002, 0.01


def _deck(alpha: float, extra: str = "", fix_line: str | None = None, steps: int = 20000, dt: float = 1e-4) -> str:
    fix = fix_line if fix_line is not None else f"fix damp all damping/local alpha {alpha} torque no\n"
    return (header(sort=False) + atoms(1, [(0.0, 0.0, 0.0)])
            + f"set type 1 diameter {2 * RADIUS} density {DENSITY}\n"
            + f"velocity all set {V0} 0 0 units box\n"
            + f"fix tether all spring tether {K} 0.0 NULL NULL 0.0\n" + extra + fix
            + f"fix nve all nve\ntimestep {dt}\n"
            + "variable x equal x[1]\nvariable vx equal vx[1]\n"
            + thermo("time", "v_x", "v_vx", every=1) + f"run {steps}\n")


def _crossings(t, x, v):
    """Times and speeds where x changes sign (linear interpolation between steps)."""
    i = np.nonzero(np.sign(x[1:]) != np.sign(x[:-1]))[0]
    i = i[x[i] != 0.0]
    w = x[i] / (x[i] - x[i + 1])
    return t[i] + w * (t[i + 1] - t[i]), np.abs(v[i] + w * (v[i + 1] - v[i]))


@pytest.mark.parametrize("alpha", [0.1, 0.5])
def test_speed_at_each_crossing_and_half_period_follow_the_piecewise_oscillator(run_deck, alpha):
    m = DENSITY * 4 / 3 * math.pi * RADIUS ** 3
    period0 = 2 * math.pi * math.sqrt(m / K)
    dt = period0 / 2000
    run = run_deck(_deck(alpha, steps=int(4 * period0 / dt), dt=dt))
    table = read_log(run.log_path)[-1]
    t, x, v = (column(table, k).to_numpy() for k in ("Time", "v_x", "v_vx"))
    times, speeds = _crossings(t, x, v)
    assert len(speeds) >= 4
    ratio = math.sqrt((1 - alpha) / (1 + alpha))
    half = 0.5 * math.pi * math.sqrt(m / K) * (1 / math.sqrt(1 + alpha) + 1 / math.sqrt(1 - alpha))
    # the start at x = 0 is not counted; the n-th crossing comes n half cycles after it
    expected = V0 * ratio ** np.arange(1, len(speeds) + 1)
    assert np.allclose(speeds, expected, rtol=1e-3), (speeds, expected)
    assert np.allclose(np.diff(times), half, rtol=3e-3)


def test_alpha_zero_leaves_the_oscillator_undamped(run_deck):
    m = DENSITY * 4 / 3 * math.pi * RADIUS ** 3
    period0 = 2 * math.pi * math.sqrt(m / K)
    dt = period0 / 2000
    run = run_deck(_deck(0.0, steps=int(3 * period0 / dt), dt=dt))
    table = read_log(run.log_path)[-1]
    _, speeds = _crossings(*(column(table, k).to_numpy() for k in ("Time", "v_x", "v_vx")))
    assert np.allclose(speeds, V0, rtol=1e-5)


@pytest.mark.parametrize("fix_line, message", [
    ("fix damp all damping/local\n", "Fix damping/local: missing keyword 'alpha' (fraction of the force, in [0, 1))"),
    ("fix damp all damping/local alpha 1\n", "Fix damping/local: keyword 'alpha' must be in [0, 1) (fraction of the force), got 1"),
    ("fix damp all damping/local alpha 0.5 torque maybe\n", "Fix damping/local: keyword 'torque' must be yes or no, got 'maybe'"),
    ("fix damp all damping/local alpha 0.5 beta 2\n", "Fix damping/local: unknown keyword 'beta' (expected alpha, torque)"),
    ("fix damp all damping/local alpha 0.5\nfix push all addforce 1e-6 0 0\n",
     "Fix damping/local: fix 'push' (addforce) adds forces after it: define fix damping/local after it"),
])
def test_errors_name_the_culprit(run_deck, fix_line, message):
    run = run_deck(_deck(0.5, fix_line=fix_line, steps=10), expect_ok=False)
    assert run.returncode != 0 and message in run.error
