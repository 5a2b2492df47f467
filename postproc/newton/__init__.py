"""Standalone quasi-static Newton solver for the clamped core (discrete elastic rod).

    from postproc.newton import Rod, solve, ConvergenceError
    rod = Rod(n_nodes=41, length=0.2, EA=200.0, EI=1e-4, line_density=7.6e-3, dim=2)
    sol = solve(rod, gravity=(0, -9.81, 0), tip_force=(0, -0.01, 0))
    sol.tip, sol.positions, sol.iterations, sol.energy

Modules: ``rod`` (the Rod dataclass and the clamp convention), ``energies``
(stretch and bend: strain, gradient, Hessian), ``solver`` (Newton with load
continuation), ``stiffness_law`` (EI(v), EA(v) and its fit to DEM sweeps).
See docs/newton.md.
"""
from .rod import Rod
from .solver import ConvergenceError, Solution, solve
from .stiffness_law import LawFit, StiffnessLaw, fit_law, half_jammed

__all__ = ["Rod", "solve", "ConvergenceError", "Solution", "StiffnessLaw", "LawFit", "fit_law",
           "half_jammed"]
