"""Small LIGGGHTS deck fragments for the plugin's verification tests.

The scene decks live in templates/; these are the minimal set-ups the tests
need (two beads, a free chain, a cantilever), written out explicitly so each
test reads as the experiment it performs. SI units.
"""
from __future__ import annotations

import math

import numpy as np


def header(box=(-0.1, 0.1, -0.1, 0.1, -0.1, 0.1), ntypes=1, periodic="f f f", neighbor=0.002,
           dim=3, sort=True, processors: str = "") -> str:
    lo_hi = " ".join(f"{v:.17g}" for v in box)
    lines = [
        "units si",
        f"dimension {dim}",
        "atom_style sphere",
        # sort 0 0: atoms keep their order (and chains without a pair have no bin size)
        "atom_modify map array" + ("" if sort else " sort 0 0"),
        f"boundary {periodic}",
        "newton off",
        "communicate single vel yes",
        processors,
        f"region box block {lo_hi} units box",
        f"create_box {ntypes} box",
        f"neighbor {neighbor} bin",
        "neigh_modify delay 0",
    ]
    return "\n".join(line for line in lines if line) + "\n"


def materials(kn: float, gamman: float = 0.0, gammat: float = 0.0, mu: float = 0.0, ntypes: int = 1) -> str:
    """hooke/stiffness properties (same value for every type pair) and the pair style."""
    def mat(name, value):
        values = " ".join([f"{value:.17g}"] * (ntypes * ntypes))
        return f"fix m_{name} all property/global {name} peratomtypepair {ntypes} {values}\n"

    # kt is required by hooke/stiffness even though tangential no_history never reads it.
    return (mat("kn", kn) + mat("kt", kn) + mat("gamman_abs", gamman) + mat("gammat_abs", gammat)
            + mat("coefficientFriction", mu)
            + "pair_style gran model hooke/stiffness tangential no_history absolute_damping on\n"
            + "pair_coeff * *\n")


def atom(atom_type: int, x, y=0.0, z=0.0) -> str:
    return f"create_atoms {atom_type} single {x:.17g} {y:.17g} {z:.17g} units box\n"


def atoms(atom_type: int, points) -> str:
    return "".join(atom(atom_type, *p) for p in np.asarray(points, dtype=float))


def bead_mass(radius: float, density: float) -> float:
    return density * 4.0 / 3.0 * math.pi * radius**3


def thermo(*keywords: str, every: int = 1) -> str:
    return (f"thermo_style custom step {' '.join(keywords)}\n"
            "thermo_modify format float %.17g norm no lost error\n"
            f"thermo {every}\n")


def linear_collision(k: float, c: float, m_eff: float, v0: float) -> dict:
    """Linear spring-dashpot head-on collision, tensile tail included
    (docs/verification.md, "Linear spring-dashpot collision").

    Returns contact duration t_c, restitution e and maximum overlap delta_max.
    """
    w0 = math.sqrt(k / m_eff)
    zeta = c / (2.0 * math.sqrt(k * m_eff))
    wd = w0 * math.sqrt(1.0 - zeta**2)
    return {
        "t_c": math.pi / wd,
        "e": math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta**2)),
        "delta_max": v0 / w0 * math.exp(-zeta * math.acos(zeta) / math.sqrt(1.0 - zeta**2)),
        "omega0": w0,
        "zeta": zeta,
    }


def critical_dt(k: float, c: float, m_eff: float) -> float:
    """Velocity Verlet stability limit with an explicit dashpot: dt w = 2 (sqrt(1+z^2) - z)."""
    w0 = math.sqrt(k / m_eff)
    zeta = c / (2.0 * math.sqrt(k * m_eff))
    return 2.0 * (math.sqrt(1.0 + zeta**2) - zeta) / w0


def crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Times where y changes sign, by linear interpolation between samples."""
    s = np.sign(y)
    idx = np.nonzero(s[:-1] * s[1:] < 0)[0]
    return t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
