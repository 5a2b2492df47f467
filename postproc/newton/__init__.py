"""Standalone quasi-static Newton solver for the clamped core (discrete elastic rod).

    from postproc.newton import Rod, solve, ConvergenceError
    rod = Rod(n_nodes=41, length=0.2, EA=200.0, EI=1e-4, line_density=7.6e-3, dim=2)
    sol = solve(rod, gravity=(0, -9.81, 0), tip_force=(0, -0.01, 0))
    sol.tip, sol.positions, sol.iterations, sol.energy

A rod with a section law (moment-curvature backbones per vacuum level, hysteresis by
Masing's rule) through a loading protocol:

    from postproc.newton import SectionLaw, LoadProtocol, solve_protocol
    law = SectionLaw.load("law.json")
    result = solve_protocol(rod, law, LoadProtocol(load_max=0.5, cycles=2), v_profile=1.0)
    result.figures()["peak_force_N"], result.to_frame()

Modules: ``rod`` (the Rod dataclass and the clamp convention), ``energies``
(stretch and bend: strain, gradient, Hessian), ``solver`` (Newton with load
continuation), ``stiffness_law`` (EI(v), EA(v) and its fit to DEM sweeps),
``section_law`` (the section-law file), ``iwan`` (Masing hysteresis as Iwan elements),
``section_kernel`` (the rod's forces from the moments), ``protocol`` (the loading
protocol's steps), ``section_solver`` (the path of equilibria), ``section_figures``
(the DEM summary's figures of the curve). See docs/newton.md and docs/section_law.md.
"""
from .iwan import IwanSection
from .protocol import LoadProtocol
from .rod import Rod
from .section_law import SectionLaw, SectionLawError, section_law_from_backbones
from .section_solver import ProtocolConvergenceError, ProtocolResult, solve_protocol
from .solver import ConvergenceError, Solution, solve
from .stiffness_law import LawFit, StiffnessLaw, fit_law, half_jammed

__all__ = ["Rod", "solve", "ConvergenceError", "Solution", "StiffnessLaw", "LawFit", "fit_law",
           "half_jammed", "SectionLaw", "SectionLawError", "section_law_from_backbones", "IwanSection",
           "LoadProtocol", "solve_protocol", "ProtocolResult", "ProtocolConvergenceError"]
