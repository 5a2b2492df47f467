"""Critical time step of a scene, estimated before it runs (docs/model.md, "Critical time step").

Explicit integration (velocity Verlet, dashpots at the half-step velocity) of a
mode of angular frequency omega and damping ratio zeta is stable for

    dt * omega < 2 (sqrt(1 + zeta^2) - zeta)

The scene's modes, each against its lightest mass:

- contact: the stiffest bead contact, k(v_max) = k_base (1 + gain v_max), against
  the lightest pair it can join (bead-bead m/2 or bead-core m_b m_n / (m_b + m_n)),
  zeta from the largest normal dashpot of the pair matrices (as fix vacuum/contact);
- tangential (static friction, ``contact_tangential = "history"``): the tangential
  spring kt = k_base of a sticking contact moves the contact point by translation and
  by rolling, so its mass is 1/m* = 1/m_i + 1/m_j + r_i^2/I_i + r_j^2/I_j
  (I = 2/5 m r^2 for a sphere; a core node that is a cross-section adds translation
  only, its spin being the rod's bending rate): for two beads
  omega^2 = 3.5 x that of the normal spring, the fastest mode of a packed frictional
  sleeve (3d_membrane_jammed: 5900 rad/s; at the step the membrane wall alone allowed,
  1.67e-4 s, the sleeve buzzed and never jammed: studies/membrane_timestep.py);
- hertz (``contact_law = "hertz"``, hertz_modes): each Hertz contact (bead-bead, bead-core or
  bead-surface with ``core_surface = "smooth"``, bead-ground) at contact_force_scale x the largest
  steady load, its tangent stiffness Sn = dF/d(delta) and Mindlin's kt against the masses above,
  the damping ratio from the pair's restitution (these replace the contact, tangential and ground
  modes, whose k_base the hertz law does not use);
- ground: k_ground against the lightest particle (a wall has infinite mass);
- chain: the core's zig-zag mode, omega^2 = (4 k_bond + 16 EI / dx^3) / m_node
  (axial and bending zig-zag stiffness of a node, as fix chain/kelvinvoigt),
  zeta = (4 c_bond + 16 c_bend / dx^3 + gamma_viscous) / (2 m_node omega).

The limit is the smallest of them. Each contact is that of an isolated pair; a
bead with z contacts vibrates up to ~sqrt(z) faster, which is why runs use a
safety fraction (0.5 by default) of the limit. ``check(p)`` raises
``StabilityError`` (a UserError) when dt exceeds it, giving both numbers.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from postproc import hertz
from jamcommon.errors import UserError


class StabilityError(UserError):
    """The case's time step is above its safety fraction of the critical step."""


@dataclass
class Mode:
    name: str
    stiffness: float       # N/m (effective)
    mass: float            # kg (effective)
    omega: float           # rad/s
    zeta: float            # damping ratio
    dt_crit: float         # s
    detail: str


def critical_step_of(omega: float, zeta: float) -> float:
    """2 (sqrt(1 + zeta^2) - zeta) / omega: the explicit stability limit of a damped mode (s)."""
    return 2.0 * (math.sqrt(1.0 + zeta * zeta) - zeta) / omega


def mode(name: str, k: float, m: float, c: float, detail: str) -> Mode:
    """A mode of stiffness k (N/m), mass m (kg) and dashpot c (N s/m)."""
    omega = math.sqrt(k / m)
    zeta = c / (2.0 * math.sqrt(k * m))
    return Mode(name, k, m, omega, zeta, critical_step_of(omega, zeta), detail)


def modes(p) -> list[Mode]:
    """The scene's fastest modes (see module docstring), for a resolved case; each feature that is on adds
    its own (``modes`` of jamrod/case/features/: the membrane's wall, the bag's skin)."""
    out = []
    m_n = p["core_node_mass"]
    m_b = p["bead_mass"]
    dx = p["rest_length"]
    if p["sleeve"] and p["contact_law"] == "hertz":
        out.extend(hertz_modes(p))
    elif p["sleeve"]:
        scaling = [f for f in p.active_modules() if hasattr(f, "contact_stiffness_factor")]  # fix vacuum/contact
        k = p["contact_k_base"]
        for f in scaling:
            k *= f.contact_stiffness_factor(p)
        v = p["vacuum_level_max"] if scaling else 0.0
        core = "bead-surface" if p["core_surface"] == "smooth" else "bead-core"  # fix core/contact: the same kn
        pairs = {"bead-bead": m_b / 2.0, core: m_b * m_n / (m_b + m_n)}
        pair, m_eff = min(pairs.items(), key=lambda kv: kv[1])
        c = p["contact_damping_normal"]
        if p["ground"]:
            c = max(c, p["ground_damping_normal"])
        out.append(mode("contact", k, m_eff, c, f"{pair} contact at v = {v:g}: k = {k:.4g} N/m, m* = {m_eff:.4g} kg"))
        if p["contact_tangential"] == "history":
            out.append(_tangential_mode(p, k, m_b, m_n))
    for f in p.active_modules():
        if hasattr(f, "modes") and p["sleeve"]:
            out.extend(f.modes(p))
    if p["ground"] and p["contact_law"] == "hooke":
        m_min = min(m_n, m_b) if p["sleeve"] else m_n
        out.append(mode("ground", p["ground_k"], m_min, p["ground_damping_normal"],
                        f"ground contact: k = {p['ground_k']:.4g} N/m, m = {m_min:.4g} kg"))
    k_chain = 4.0 * p["kbond"] + 16.0 * p["bend_EI"] / dx ** 3
    c_chain = 4.0 * p["bond_damping"] + (16.0 * p["bend_damping"] / dx ** 3 if p["bend"] else 0.0) \
        + p["viscous_damping"]
    out.append(mode("chain", k_chain, m_n, c_chain,
                    f"core zig-zag: 4 k_bond + 16 EI/dx^3 = {k_chain:.4g} N/m on a node of {m_n:.4g} kg"))
    if p["load_pusher_k"]:
        out.append(mode("pusher", p["load_pusher_k"], m_n, 0.0,
                        f"displacement-control pusher: k = {p['load_pusher_k']:.4g} N/m on the tip node of {m_n:.4g} kg"))
    return out


# A ramp of duration T drives a mode of period T1 quasi-statically when T >> T1: the
# inertial part of the response is of order (T1 / (2 pi T)) of the static one for a
# step in rate (the start and the reversals of each phase). T >= 3 T1 keeps it near 5 %
# at the reversals and much smaller between them; the run's own check (kinetic over
# the load's work, load_ke_bound) then judges the result.
QUASI_STATIC_PERIODS = 3.0


def first_mode_period(p: dict) -> float:
    """Period (s) of the bare core's first bending mode carrying the sleeve's mass.

    Clamped-free Euler-Bernoulli beam: omega_1 = 1.8751^2 sqrt(EI / (mu L^4)), L the free
    length (n_core - 1.5) dx, mu the line density of the core plus the beads it carries
    (docs/loading.md). A bag's skin adds its own bending stiffness, that of a thin tube
    E_m t pi R^3, and its mass (docs/bag.md). A jammed sleeve stiffens the segment and shortens
    its period, so this bound is conservative.
    """
    free_length = (p["n_core"] - 1.5) * p["rest_length"]
    mu = p["core_node_mass"] / p["rest_length"] + p["n_beads"] * p["bead_mass"] / p["core_length"]
    ei = p["bend_EI"]
    for f in p.active_modules():  # a bag's skin adds its own bending stiffness and mass
        if hasattr(f, "extra_bending"):
            d_ei, d_mu = f.extra_bending(p)
            ei += d_ei
            mu += d_mu
    omega = 1.8751 ** 2 * math.sqrt(ei / (mu * free_length ** 4))
    return 2.0 * math.pi / omega


def loading_rate_message(p: dict) -> str | None:
    """Why the protocol's rate is too high to be quasi-static (both numbers), or None when it is slow enough."""
    if not p["load_protocol"]:
        return None
    period = first_mode_period(p)
    if p["load_phase_time"] >= QUASI_STATIC_PERIODS * period:
        return None
    unit = "N/s" if p["load_mode"] == "force" else "m/s"
    slowest = p["load_max"] / (QUASI_STATIC_PERIODS * period)
    return (f"load_rate {p['load_rate']:.4g} {unit} is too high to be quasi-static: a phase lasts "
            f"{p['load_phase_time']:.4g} s, under {QUASI_STATIC_PERIODS:g} x the first bending period "
            f"{period:.4g} s of the segment (load_rate <= {slowest:.4g} {unit}); lower it, or --force to run anyway")


def restitution_damping_ratio(e: float) -> float:
    """Damping ratio of the Hertz dashpot from restitution e: sqrt(5/6) |beta|, beta = ln e / sqrt(ln^2 e + pi^2).

    LIGGGHTS 3.8's hertz damping gn = -2 sqrt(5/6) beta sqrt(Sn m*) (docs/core_contact.md, "Damping from
    restitution"), against 2 sqrt(Sn m*) of critical damping.
    """
    if e >= 1.0:
        return 0.0
    return math.sqrt(5.0 / 6.0) * abs(hertz.restitution_beta(e))


def hertz_stiffness(force: float, y1: float, nu1: float, y2: float, nu2: float, radius: float) -> tuple:
    """(Sn, kt, delta) of a Hertz-Mindlin contact at normal force ``force`` (N).

    Y* = 1 / ((1 - nu1^2)/Y1 + (1 - nu2^2)/Y2), G* = 1 / (2 (2 - nu1)(1 + nu1)/Y1 + 2 (2 - nu2)(1 + nu2)/Y2)
    (as LIGGGHTS 3.8 and fix core/contact form them); F = 4/3 Y* sqrt(R) delta^(3/2) gives delta;
    the tangent stiffness Sn = dF/d(delta) = 2 Y* sqrt(R delta), Mindlin's kt = 8 G* sqrt(R delta).
    ``radius``: the effective radius R (sphere pair r1 r2 / (r1 + r2), a sphere on a plane r,
    a sphere on the core's smooth surface sqrt(R' r), docs/core_contact.md).
    """
    ystar = hertz.effective_modulus(y1, nu1, y2, nu2)
    gstar = hertz.effective_shear_modulus(y1, nu1, y2, nu2)
    delta = (3.0 * force / (4.0 * ystar * math.sqrt(radius))) ** (2.0 / 3.0)
    root = math.sqrt(radius * delta)
    return 2.0 * ystar * root, 8.0 * gstar * root, delta


def hertz_contact_force(p: dict) -> float:
    """The force (N) at which the critical-step estimate takes a Hertz contact.

    contact_force_scale x the largest steady load a contact carries: the membrane pressure on a bead's
    pi r^2 (p_max, whatever the level: the scene's design load), the bead's weight, or the tip load.
    Hertz stiffness grows as F^(1/3), so the margin costs little step (10x the force: 2.2x the stiffness).
    """
    loads = [p["bead_mass"] * math.sqrt(sum(c * c for c in p["gravity"])),
             math.sqrt(sum(c * c for c in p["tip_force"]))]
    for f in p.active_modules():  # a confining pressure on a bead's pi r^2
        if hasattr(f, "contact_loads"):
            loads.extend(f.contact_loads(p))
    return p["contact_force_scale"] * max(max(loads), 1e-12)


def hertz_modes(p: dict) -> list:
    """Normal and tangential modes of the Hertz-Mindlin contacts (contact_law = "hertz").

    Each contact at hertz_contact_force: bead-bead (R = r/2, mass m/2), bead-core (node spheres:
    R = r r_c / (r + r_c); smooth surface: R_e = sqrt(R' r), R' = r r_c / (r + r_c), docs/core_contact.md;
    mass m_b m_n / (m_b + m_n), the contact at a node), bead-ground (R = r, the bead's mass). Normal:
    the tangent stiffness Sn, damping ratio from the pair's restitution. Tangential (history): Mindlin's
    kt with the sticking contact's translation-plus-rolling mass of _tangential_mode.
    """
    E, nu, e = p["material_youngs_modulus"], p["material_poisson_ratio"], p["material_restitution"]
    core, bead, ground = 0, 1, 2
    rb, rc = p["bead_radius"], p["core_radius"]
    m_b, m_n = p["bead_mass"], p["core_node_mass"]
    force = hertz_contact_force(p)
    r_cross = rb * rc / (rb + rc)
    smooth = p["core_surface"] == "smooth"
    pairs = [("bead-bead", bead, 0.5 * rb, m_b / 2.0, 2.0 / m_b),
             ("bead-surface" if smooth else "bead-core", core, math.sqrt(r_cross * rb) if smooth else r_cross,
              m_b * m_n / (m_b + m_n), 1.0 / m_b + 1.0 / m_n)]
    if p["ground"]:
        pairs.append(("bead-ground", ground, rb, m_b, 1.0 / m_b))
    rolling = 2.5 / m_b if p["rotation"] else 0.0           # r^2 / I of a solid sphere
    core_rolling = 2.5 / m_n if p["rotation"] and p["core_nodes"] == "spheres" and not smooth else 0.0
    out = []
    for name, other, radius, m_eff, inv_t in pairs:
        sn, kt, delta = hertz_stiffness(force, E[bead], nu[bead], E[other], nu[other], radius)
        zeta = restitution_damping_ratio(e[bead][other])
        c = 2.0 * zeta * math.sqrt(sn * m_eff)
        out.append(mode(f"hertz {name}", sn, m_eff, c,
                         f"Hertz {name} contact at {force:.3g} N (overlap {delta:.3g} m): Sn = {sn:.4g} N/m, "
                         f"m* = {m_eff:.4g} kg"))
        if p["contact_tangential"] == "history":
            inv = inv_t + (2.0 * rolling if name == "bead-bead" else rolling)
            if name == "bead-core":
                inv += core_rolling
            mt = 1.0 / inv
            out.append(mode(f"mindlin {name}", kt, mt, 2.0 * zeta * math.sqrt(kt * mt),
                             f"Mindlin {name} tangential spring at {force:.3g} N (static friction, rolling "
                             f"included): kt = {kt:.4g} N/m, m* = {mt:.4g} kg"))
    return out


def _tangential_mode(p: dict, kt: float, m_b: float, m_n: float) -> Mode:
    """The sticking contact's tangential spring, translation plus rolling (module docstring)."""
    rolling = 2.5 / m_b if p["rotation"] else 0.0  # r^2 / I = 5 / (2 m) for a solid sphere
    core_rolling = 2.5 / m_n if p["rotation"] and p["core_nodes"] == "spheres" else 0.0
    inverse = {"bead-bead": 2.0 / m_b + 2.0 * rolling, "bead-core": 1.0 / m_b + 1.0 / m_n + rolling + core_rolling}
    pair, inv = max(inverse.items(), key=lambda kv: kv[1])
    m_eff = 1.0 / inv
    return mode("tangential", kt, m_eff, p["contact_damping_tangential"],
                 f"{pair} tangential spring (static friction, rolling included): kt = {kt:.4g} N/m, "
                 f"m* = {m_eff:.4g} kg")


def suggested_dt(limit: float) -> float:
    """A time step just below ``limit`` (s) with two significant digits, rounded down."""
    exponent = math.floor(math.log10(limit)) - 1
    return math.floor(limit / 10.0 ** exponent) * 10.0 ** exponent


@dataclass
class Report:
    dt: float
    dt_crit: float
    safety: float
    limiting: Mode
    modes: list

    @property
    def ok(self) -> bool:
        return self.dt <= self.safety * self.dt_crit

    @property
    def fraction(self) -> float:
        return self.dt / self.dt_crit

    def as_dict(self) -> dict:
        return {"dt": self.dt, "dt_crit": self.dt_crit, "safety": self.safety,
                "dt_max": self.safety * self.dt_crit, "fraction": self.fraction,
                "limiting": self.limiting.name, "modes": [asdict(m) for m in self.modes]}

    def message(self) -> str:
        limit = self.safety * self.dt_crit
        return (f"time step {self.dt:.4g} s exceeds {self.safety:g} x the critical step "
                f"{self.dt_crit:.4g} s (limit {limit:.4g} s) of the {self.limiting.detail}, "
                f"damping ratio {self.limiting.zeta:.3g}: lower dt (--set dt={suggested_dt(limit):.2g}), or --force to run "
                f"anyway")


def assess(p: dict) -> Report:
    """Stability report for a resolved case dict."""
    ms = modes(p)
    lim = min(ms, key=lambda m: m.dt_crit)
    return Report(p["dt"], lim.dt_crit, p["stability_safety"], lim, ms)


def check(p: dict, force: bool = False) -> Report:
    """The report; raises StabilityError when dt > safety x dt_crit (unless force)."""
    rep = assess(p)
    if not rep.ok and not force:
        raise StabilityError(f"{p['case']}: {rep.message()}")
    return rep
