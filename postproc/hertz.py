"""Hertz-Mindlin pair constants as LIGGGHTS 3.8 (and fix core/contact) form them (docs/core_contact.md).

Shared by the stability estimate (jamrod/case/stability.py) and the bag analysis' bead-core contacts
(postproc/bag_analysis.py).
"""
from __future__ import annotations

import math


def effective_modulus(y1: float, nu1: float, y2: float, nu2: float) -> float:
    """Y* = 1 / ((1 - nu_1^2) / Y_1 + (1 - nu_2^2) / Y_2) (Pa)."""
    return 1.0 / ((1.0 - nu1 ** 2) / y1 + (1.0 - nu2 ** 2) / y2)


def effective_shear_modulus(y1: float, nu1: float, y2: float, nu2: float) -> float:
    """G* = 1 / (2 (2 - nu_1)(1 + nu_1) / Y_1 + 2 (2 - nu_2)(1 + nu_2) / Y_2) (Pa)."""
    return 1.0 / (2.0 * (2.0 - nu1) * (1.0 + nu1) / y1 + 2.0 * (2.0 - nu2) * (1.0 + nu2) / y2)


def restitution_beta(e: float) -> float:
    """beta = ln e / sqrt(ln^2 e + pi^2) of LIGGGHTS' restitution damping g_n = -2 sqrt(5/6) beta sqrt(Sn m*)."""
    le = math.log(e)
    return le / math.sqrt(le * le + math.pi ** 2)
