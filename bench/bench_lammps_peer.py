"""The same confined-sleeve scene on jamrod (LIGGGHTS 3.8 + fix chain/kelvinvoigt) and on LAMMPS (BPM). Not a test.

Scene (SI units, one packing written to both programs' data files):

* core: N_CORE = 100 nodes on the x axis, spacing DX = 4 mm, node spheres of radius
  5 mm (overlapping neighbours, the jamrod core's bumpy surface), nodes 1 and 2 held
  (the clamp: position and base direction); core modulus 50 kPa, Poisson 0.49, density
  900 kg/m^3 given to the node spheres as rho pi r^2 dx per node (jamrod's defaults);
* sleeve: ~10,000 beads, radius 2 mm +- 10 % (uniform), 1500 kg/m^3, packed without
  overlap in the annulus between the core surface and a confining cylinder (axis x,
  radius R holding N_BEADS = 10,000 at solid fraction 0.55 over x in [0, L]) by
  jamrod.case.bag_packing.pack_annulus (its count follows from the fraction: 9,987) or,
  without that module, by relax_annulus below (exactly N_BEADS); end walls x = 0 and x = L;
* contacts: Hertz-Mindlin with friction for bead-bead, bead-core and bead-wall, one
  material for all (E = 25 MPa, Poisson 0.33, restitution 0.5, friction 0.5): LIGGGHTS
  `pair gran model hertz tangential history`, LAMMPS `pair_style granular hertz/material
  ... tangential mindlin NULL X 0.5 damping coeff_restitution` whose damping equals
  LIGGGHTS' 2 sqrt(5/6) beta sqrt(S_n m*) and whose tangential damping factor
  X = sqrt(S_t/S_n) = sqrt(4 G*/E*) = sqrt(2 (1 - nu)/(2 - nu)) matches LIGGGHTS'
  gamma_t (LAMMPS source gran_sub_mod_damping.cpp; LIGGGHTS normal_model_hertz.h);
* gravity 9.81 m/s^2 along -y, time step 1e-5 s (0.12 of the mean bead's Rayleigh step),
  neighbour skin 1 mm, `bin`, every 1 delay 0 check yes, core-core pairs excluded,
  newton off, ghost velocities on, no drag.

Core models: jamrod `fix chain/kelvinvoigt kbond EA/dx cbond 0.1 bend EI cbend 4e-9
sections yes` (Euler-Bernoulli: Kelvin-Voigt axial bonds, discrete-elastic-rod bending,
contact couples turned into bending force pairs, torsionally rigid); LAMMPS
`bond_style bpm/rotational` (Wang 2009; Timoshenko-like: axial Kr = EA/dx, shear
Ks = 0.89 G A/dx, bending Kb = EI/dx, twist Kt = G J/dx on the nodes' orientations,
integrated by fix nve/bpm/sphere; dashpots gnorm = cbond, gslide = cbond,
groll = 2 cbend/dx^2, gtwist = 2 cbend/dx so that a bending rate w/dx gives the same
damping couple cbend w/dx).

A third run, "classic", is LAMMPS with its specialised pair gran/hertz/history (and the
walls' hertz/history) in place of pair_style granular: the same Hertz and Mindlin stiffnesses,
but a damping that grows as m* sqrt(d) where LIGGGHTS' grows as sqrt(m*) d^(1/4), matched for
two mean beads at the settled mean overlap only. It tells how much of the LAMMPS/jamrod
ratio is pair_style granular's generality (sub-model objects, every term computed per contact).

All runs: EQUIL steps of settling, then STEPS timed steps; the time is each program's
own "Loop time of T" of the timed run (the time-step loop only, no start-up or read_data).
Printed: the timing table (1 rank, and 2 ranks unless --ranks 1), the neighbour lists'
"Ave neighs/atom" and builds, and from the final positions (write_dump): contacts per
bead and the mean bead-bead overlap, the mean bead height and the tip deflection.

The LAMMPS side needs the PyPI wheel in .venv-peer (`make bench-peer-deps`).
Usage: .venv/bin/python bench/bench_lammps_peer.py [--steps N] [--equil N] [--ranks 1 2] [--repeat R]
"""
from __future__ import annotations

import argparse
import math
import os
import platform
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from jamrod.run import engine  # noqa: E402

PEER_VENV = ROOT / ".venv-peer"
QUIET_SHARE = 0.9  # CPU/wall of a run below which other processes took a share of its cores
SIDES = ("jamrod", "lammps", "classic")  # classic: LAMMPS with pair gran/hertz/history (timing reference)

# ---- geometry (m)
N_CORE = 100
DX = 0.004                      # node spacing
CORE_RADIUS = 0.005             # node sphere radius (jamrod's core radius)
N_BEADS = 10_000
BEAD_RADIUS = 0.002             # mean bead radius
SIZE_SPREAD = 0.10              # radii uniform in r (1 +- spread)
SOLID_FRACTION = 0.55           # beads' volume / annulus volume; sets the cylinder radius (random loose packing)
GAP = 0.0002                    # clearance between the core surface and the innermost bead centres' shell
SEED = 1
# ---- materials (jamrod's defaults: cases/defaults.toml)
CORE_E, CORE_NU, CORE_RHO = 5.0e4, 0.49, 900.0        # Pa, -, kg/m^3
BOND_DAMPING, BEND_DAMPING = 0.1, 4e-9                # N s/m, N m^2 s
BEAD_E, BEAD_NU, BEAD_RHO = 2.5e7, 0.33, 1500.0       # Pa, -, kg/m^3 (contacts of every body)
RESTITUTION, FRICTION = 0.5, 0.5
GRAVITY = 9.81                                        # m/s^2 along -y
# ---- run
DT = 1e-5                       # s
SKIN = 0.001                    # m
REFERENCE_OVERLAP = 1.37e-3 * BEAD_RADIUS  # m, the settled sleeve's mean bead-bead overlap (this bench's output)
SORT = "atom_modify sort 1000 0.0"  # spatial sort every 1000 steps, bins of half the neighbour cutoff, in both


def sleeve_length() -> float:
    return (N_CORE - 1) * DX


def outer_radius() -> float:
    """Cylinder radius holding N_BEADS at SOLID_FRACTION of the annulus CORE_RADIUS + GAP .. R."""
    mean_r3 = BEAD_RADIUS ** 3 * (1 + SIZE_SPREAD ** 2)  # E[r^3] of r uniform in r0 (1 +- s)
    volume = N_BEADS * 4.0 / 3.0 * math.pi * mean_r3
    return math.sqrt(volume / (SOLID_FRACTION * math.pi * sleeve_length()) + (CORE_RADIUS + GAP) ** 2)


# ------------------------------------------------------------------ packing
def relax_annulus(n: int, length: float, inner: float, outer: float, radii: np.ndarray, seed: int,
                  tol: float = 1e-4, max_iter: int = 20000) -> np.ndarray:
    """Non-overlapping centres of spheres `radii` in the annulus inner < rho < outer, 0 < x < length.

    The fallback when jamrod.case.bag_packing is absent. Random start, then overlap
    relaxation: every overlapping pair is pushed apart by 1.01 x its overlap (split equally),
    centres projected back inside the annulus, until the largest overlap is below tol x the
    mean radius (1e-4: 0.2 um, whose Hertz force is ~0.1 of a bead's weight). cKDTree pairs
    within 2 r_max each pass (~45 s for 10,000 beads at 0.55)."""
    rng = np.random.default_rng(seed)
    lo_rho, hi_rho = inner + radii, outer - radii
    rho = np.sqrt(rng.uniform(lo_rho ** 2, hi_rho ** 2))
    phi = rng.uniform(0, 2 * math.pi, n)
    x = rng.uniform(radii, length - radii)
    pos = np.column_stack([x, rho * np.cos(phi), rho * np.sin(phi)])
    rmax = radii.max()
    for it in range(max_iter):
        pairs = cKDTree(pos).query_pairs(2 * rmax, output_type="ndarray")
        d = pos[pairs[:, 1]] - pos[pairs[:, 0]]
        dist = np.linalg.norm(d, axis=1)
        over = radii[pairs[:, 0]] + radii[pairs[:, 1]] - dist
        hit = over > 0
        worst = over[hit].max() if hit.any() else 0.0
        if worst < tol * BEAD_RADIUS:
            break
        p, d, dist, over = pairs[hit], d[hit], dist[hit], over[hit]
        push = (0.5 * 1.01 * over / np.maximum(dist, 1e-12))[:, None] * d
        moves = np.zeros_like(pos)
        np.add.at(moves, p[:, 0], -push)
        np.add.at(moves, p[:, 1], push)
        pos += moves
        # back inside: the annulus in the y-z plane, the slab in x
        pos[:, 0] = np.clip(pos[:, 0], radii, length - radii)
        r = np.hypot(pos[:, 1], pos[:, 2])
        scale = np.clip(r, lo_rho, hi_rho) / np.maximum(r, 1e-12)
        pos[:, 1] *= scale
        pos[:, 2] *= scale
    else:
        raise SystemExit(f"packing: {n} beads did not relax in {max_iter} passes (largest overlap {worst:.3g} m); "
                         f"lower SOLID_FRACTION ({SOLID_FRACTION})")
    return pos


def make_scene(seed: int = SEED) -> dict:
    """Core nodes and sleeve beads: positions (m), radii (m), densities (kg/m^3), types (1 core, 2 bead)."""
    length = sleeve_length()
    rng = np.random.default_rng(seed + 1000)
    radii = BEAD_RADIUS * rng.uniform(1 - SIZE_SPREAD, 1 + SIZE_SPREAD, N_BEADS)
    inner, outer = CORE_RADIUS + GAP, outer_radius()
    beads = None
    try:  # the project's sleeve packer (its bead count follows from the solid fraction), where present
        from jamrod.case import bag_packing  # type: ignore
        packed = bag_packing.pack_annulus(length, inner, outer, BEAD_RADIUS, SIZE_SPREAD, SOLID_FRACTION, seed)
        beads, radii = np.asarray(packed[0], dtype=float), np.asarray(packed[1], dtype=float)
        source = "jamrod.case.bag_packing.pack_annulus"
    except (ImportError, AttributeError, TypeError):  # absent or another interface: the private packer
        beads = relax_annulus(N_BEADS, length, inner, outer, radii, seed)
        source = "relax_annulus (this file)"
    core = np.zeros((N_CORE, 3))
    core[:, 0] = np.arange(N_CORE) * DX
    # node spheres carry the core's mass rho pi r^2 dx
    core_density = CORE_RHO * math.pi * CORE_RADIUS ** 2 * DX / (4.0 / 3.0 * math.pi * CORE_RADIUS ** 3)
    return {"x": np.vstack([core, beads]),
            "radius": np.concatenate([np.full(N_CORE, CORE_RADIUS), radii]),
            "density": np.concatenate([np.full(N_CORE, core_density), np.full(len(beads), BEAD_RHO)]),
            "type": np.concatenate([np.ones(N_CORE, int), np.full(len(beads), 2)]),
            "outer_radius": outer, "length": length, "packer": source}


def write_data(scene: dict, path: Path, lammps_bpm: bool) -> None:
    """Data file: LIGGGHTS atom_style sphere (id type diameter density x y z) or LAMMPS
    bpm/sphere (id molecule type diameter density x y z, plus the core's Bonds; molecule 1 the core)."""
    x, n = scene["x"], len(scene["x"])
    pad = scene["outer_radius"] + 0.01
    lines = [f"confined sleeve: {N_CORE} core nodes + {n - N_CORE} beads", "", f"{n} atoms", "2 atom types"]
    if lammps_bpm:
        lines += [f"{N_CORE - 1} bonds", "1 bond types"]
    lines += ["", f"{-0.01:.6g} {scene['length'] + 0.01:.6g} xlo xhi", f"{-pad:.6g} {pad:.6g} ylo yhi",
              f"{-pad:.6g} {pad:.6g} zlo zhi", "", "Atoms" + (" # bpm/sphere" if lammps_bpm else ""), ""]
    for i in range(n):
        ids = f"{i + 1} {1 if scene['type'][i] == 1 else 0} {scene['type'][i]}" if lammps_bpm \
            else f"{i + 1} {scene['type'][i]}"
        values = (2 * scene["radius"][i], scene["density"][i], *x[i])
        lines.append(ids + " " + " ".join(repr(float(v)) for v in values))
    if lammps_bpm:
        lines += ["", "Bonds", ""] + [f"{k} 1 {k} {k + 1}" for k in range(1, N_CORE)]
    path.write_text("\n".join(lines) + "\n")


# ------------------------------------------------------------------ decks
def core_coefficients() -> dict:
    area = math.pi * CORE_RADIUS ** 2
    EI = CORE_E * math.pi * CORE_RADIUS ** 4 / 4
    G = CORE_E / (2 * (1 + CORE_NU))
    return {"kbond": CORE_E * area / DX, "EI": EI,
            "Ks": 0.89 * G * area / DX,                      # Timoshenko shear, circle kappa ~ 0.89
            "Kt": G * math.pi * CORE_RADIUS ** 4 / 2 / DX,   # G J / dx
            "Kb": EI / DX,
            "groll": 2 * BEND_DAMPING / DX ** 2, "gtwist": 2 * BEND_DAMPING / DX}


def tangential_damping_factor() -> float:
    """sqrt(S_t / S_n) = sqrt(8 G* / (2 E*)) for one material: sqrt(2 (1 - nu) / (2 - nu))."""
    return math.sqrt(2 * (1 - BEAD_NU) / (2 - BEAD_NU))


def common_tail(equil: int, steps: int) -> list[str]:
    return ["thermo_style custom step atoms ke", "thermo 1000", "thermo_modify norm no",
            f"run {equil}", f"run {steps}", "write_dump all custom final.dump id type radius x y z"]


def liggghts_deck(scene: dict, equil: int, steps: int) -> str:
    c, R, L = core_coefficients(), scene["outer_radius"], scene["length"]
    wall = "wall/gran model hertz tangential history primitive type 2"
    return "\n".join([
        "units si", "atom_style sphere", "atom_modify map array", "boundary m m m", "newton off",
        "communicate single vel yes", "read_data data.liggghts", SORT,
        f"neighbor {SKIN} bin", "neigh_modify every 1 delay 0 check yes exclude type 1 1", f"timestep {DT}",
        f"fix m_Y all property/global youngsModulus peratomtype {BEAD_E} {BEAD_E}",
        f"fix m_nu all property/global poissonsRatio peratomtype {BEAD_NU} {BEAD_NU}",
        "fix m_e all property/global coefficientRestitution peratomtypepair 2 " + f"{RESTITUTION} " * 4,
        "fix m_mu all property/global coefficientFriction peratomtypepair 2 " + f"{FRICTION} " * 4,
        "pair_style gran model hertz tangential history", "pair_coeff * *",
        "group core type 1", "group beads type 2", "group clamp id 1 2", "group free_core subtract core clamp",
        f"fix cyl beads {wall} xcylinder {R!r} 0 0",
        f"fix xlo beads {wall} xplane 0", f"fix xhi beads {wall} xplane {L!r}",
        f"fix grav all gravity {GRAVITY} vector 0 -1 0",
        f"fix core core chain/kelvinvoigt kbond {c['kbond']!r} cbond {BOND_DAMPING} bend {c['EI']!r} "
        f"cbend {BEND_DAMPING} rest {DX} sections yes",
        "fix ib beads nve/sphere", "fix ic free_core nve",
        *common_tail(equil, steps)]) + "\n"


def classic_hertz_coefficients() -> str:
    """`hertz/history Kn Kt gamma_n gamma_t mu 1` for LAMMPS' pair gran/hertz/history, whose force is
    sqrt(R* d) [(Kn d - m* gamma_n v_n) - (Kt s + m* gamma_t v_t)] (LAMMPS pair_gran docs):
    Kn = 4/3 E*, Kt = 8 G* give LIGGGHTS' Hertz-Mindlin stiffnesses exactly; its damping grows as
    m* sqrt(d) instead of LIGGGHTS' 2 sqrt(5/6) beta sqrt(2 E* m*) (R* d)^(1/4), so gamma_n matches
    that only for two mean beads at the overlap REFERENCE_OVERLAP (the settled sleeve's mean)."""
    e_star = BEAD_E / (2 * (1 - BEAD_NU ** 2))
    g_star = BEAD_E / (4 * (2 - BEAD_NU) * (1 + BEAD_NU))
    beta = -math.log(RESTITUTION) / math.sqrt(math.log(RESTITUTION) ** 2 + math.pi ** 2)
    mass = BEAD_RHO * 4.0 / 3.0 * math.pi * BEAD_RADIUS ** 3 * (1 + SIZE_SPREAD ** 2)
    m_star, r_star = mass / 2, BEAD_RADIUS / 2
    gamma_n = 2 * math.sqrt(5 / 6) * beta * math.sqrt(2 * e_star / m_star) * (r_star * REFERENCE_OVERLAP) ** -0.25
    return (f"hertz/history {4 / 3 * e_star!r} {8 * g_star!r} {gamma_n!r} "
            f"{gamma_n * tangential_damping_factor()!r} {FRICTION} 1")


def lammps_deck(scene: dict, equil: int, steps: int, pair: str = "granular") -> str:
    """pair "granular": pair_style granular (LIGGGHTS' contact law); "classic": gran/hertz/history."""
    c, R, L = core_coefficients(), scene["outer_radius"], scene["length"]
    if pair == "granular":
        contact = (f"granular hertz/material {BEAD_E} {RESTITUTION} {BEAD_NU} tangential mindlin NULL "
                   f"{tangential_damping_factor()!r} {FRICTION} damping coeff_restitution")
        pair_lines = ["pair_style granular", f"pair_coeff * * {contact.split(' ', 1)[1]}"]
    else:
        contact = classic_hertz_coefficients()
        pair_lines = [f"pair_style gran/{contact}", "pair_coeff * *"]
    never = 1e30  # critical forces / torques: unused with `break no`, required by bond_coeff
    return "\n".join([
        "units si", "atom_style bpm/sphere", "atom_modify map array", "boundary m m m", "newton off",
        "comm_modify vel yes", "special_bonds lj 0 1 1 coul 1 1 1", "read_data data.lammps", SORT,
        f"neighbor {SKIN} bin", "neigh_modify every 1 delay 0 check yes exclude type 1 1", f"timestep {DT}",
        *pair_lines,
        "bond_style bpm/rotational break no smooth no",
        f"bond_coeff 1 {c['kbond']!r} {c['Ks']!r} {c['Kt']!r} {c['Kb']!r} {never} {never} {never} {never} "
        f"{BOND_DAMPING} {BOND_DAMPING} {c['groll']!r} {c['gtwist']!r}",
        "group core type 1", "group beads type 2", "group clamp id 1 2", "group free_core subtract core clamp",
        f"region cyl cylinder x 0 0 {R!r} -1 {L + 1!r} side in open 1 open 2 units box",
        f"fix cyl beads wall/gran/region {contact} region cyl",
        f"fix xw beads wall/gran {contact} xplane 0 {L!r}",
        f"fix grav all gravity {GRAVITY} vector 0 -1 0",
        "fix ib beads nve/sphere", "fix ic free_core nve/bpm/sphere",
        *common_tail(equil, steps)]) + "\n"


# ------------------------------------------------------------------ running
def lammps_paths() -> tuple[Path, Path, dict]:
    """The wheel's lmp executable, its mpiexec and the environment that finds its libraries;
    SystemExit naming `make bench-peer-deps` when the wheel is missing."""
    found = sorted(PEER_VENV.glob("lib/python3*/site-packages/lammps/lmp"))
    if not found:
        raise SystemExit(f"LAMMPS wheel not found in {PEER_VENV} (no lib/python3*/site-packages/lammps/lmp): "
                         "run `make bench-peer-deps` (pip install 'lammps[mpi]' into .venv-peer)")
    # the wheel's MPICH libmpi.so.12 lands in the venv's lib/; liblammps.so sits beside lmp (RPATH)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env["LD_LIBRARY_PATH"] = ":".join(filter(None, [str(PEER_VENV / "lib"), os.environ.get("LD_LIBRARY_PATH")]))
    return found[-1], PEER_VENV / "bin" / "mpiexec", env


def cpu_share(run) -> tuple[object, float]:
    """run()'s result and the CPU time its child processes used over their wall time x ranks
    (1 = had the cores to themselves; lower = shared them with other processes)."""
    before, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    out = run()
    after, wall = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter() - t0
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return out, cpu / wall


def run_lammps(workdir: Path, np_: int) -> str:
    lmp, mpiexec, env = lammps_paths()
    cmd = [str(lmp), "-in", "in.lammps", "-log", "log.lammps", "-screen", "none", "-nocite"]
    if np_ > 1:
        cmd = [str(mpiexec), "-n", str(np_), *cmd]
    proc = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True)
    log = workdir / "log.lammps"
    text = log.read_text(errors="replace") if log.is_file() else ""
    if proc.returncode:
        err = [ln for ln in (text + proc.stdout + proc.stderr).splitlines() if ln.startswith("ERROR")]
        raise SystemExit(f"{workdir}: LAMMPS failed: {err[-1] if err else (proc.stderr or proc.stdout)[-500:]}")
    return text


def run_jamrod(workdir: Path, np_: int) -> str:
    proc = engine.run_liggghts("in.liggghts", workdir, np=np_, log="log.liggghts")
    if proc.returncode:
        raise SystemExit(f"{workdir}: LIGGGHTS failed: {engine.error_message(workdir, proc)}")
    return (workdir / "log.liggghts").read_text(errors="replace")


def breakdown(text: str) -> dict:
    """The timed run's share (%) of Pair, Neigh and the rest (bonds, fixes, comm, other) of its loop.

    LIGGGHTS 3.8 prints `Pair  time (%) = T (P)` lines, LAMMPS a `Pair | min | avg | max | %varavg | %total`
    table; the second such block of each log is the timed run's."""
    shares = {}
    for name in ("Pair", "Neigh"):
        lig = re.findall(rf"^{name}\s+time \(%\) = \S+ \(([0-9.eE+-]+)\)", text, re.M)
        lmp = re.findall(rf"^{name}\s+\|(?:[^|]*\|){{4}}\s*([0-9.eE+-]+)\s*$", text, re.M)
        found = lig or lmp
        shares[name] = float(found[1]) if len(found) > 1 else math.nan
    shares["rest"] = 100.0 - shares["Pair"] - shares["Neigh"]
    return shares


def loop_instructions(side: str, workdir: Path) -> int | None:
    """Instructions executed inside the time-step loop (callgrind, collecting only within
    Verlet::run, which both programs share from LAMMPS); None without valgrind.
    Independent of other processes' load, unlike the wall clock; blind to cache misses."""
    if shutil.which("valgrind") is None:
        return None
    cg = ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", "--collect-atstart=no",
          "--toggle-collect=LAMMPS_NS::Verlet::run(int)"]
    if side == "jamrod":
        cmd, env = [*cg, str(engine.find_launcher()), "-in", "in.liggghts", "-log", "none", "-screen", "none"], None
    else:
        lmp, _, env = lammps_paths()
        cmd = [*cg, str(lmp), "-in", "in.lammps", "-log", "none", "-screen", "none", "-nocite"]
    proc = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True)
    m = re.search(r"Collected : (\d+)", proc.stderr)
    if proc.returncode or not m:
        raise SystemExit(f"{workdir}: callgrind of {side} failed:\n{(proc.stderr or proc.stdout)[-800:]}")
    return int(m.group(1))


def parse_log(text: str, path: Path) -> dict:
    """The timed run's Loop time (the 2nd of the log), its Ave neighs/atom, builds and last KE."""
    loops = [float(v) for v in re.findall(r"^Loop time of ([0-9.eE+-]+)", text, re.M)]
    neighs = [float(v) for v in re.findall(r"^Ave neighs/atom = ([0-9.eE+-]+)", text, re.M)]
    builds = [int(v) for v in re.findall(r"^Neighbor list builds = (\d+)", text, re.M)]
    if len(loops) < 2 or len(neighs) < 2 or len(builds) < 2:
        raise SystemExit(f"{path}: expected two runs' Loop time / Ave neighs/atom / Neighbor list builds lines, "
                         f"found {len(loops)} / {len(neighs)} / {len(builds)}")
    rows = re.findall(r"^\s*(\d+)\s+(\d+)\s+([0-9.eE+-]+)\s*$", text, re.M)
    return {"loop_s": loops[1], "neighs": neighs[1], "builds": builds[1],
            "ke": float(rows[-1][2]) if rows else math.nan, **breakdown(text)}


def final_state(path: Path) -> dict:
    """From the final dump: contacts per bead, mean bead-bead overlap (m), mean bead y, tip deflection."""
    lines = path.read_text().splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("ITEM: ATOMS")) + 1
    a = np.array([[float(v) for v in ln.split()] for ln in lines[start:] if ln.strip()])
    a = a[np.argsort(a[:, 0])]
    typ, rad, x = a[:, 1].astype(int), a[:, 2], a[:, 3:6]
    beads = np.flatnonzero(typ == 2)
    tree = cKDTree(x)
    pairs = tree.query_pairs(2 * rad.max(), output_type="ndarray")
    dist = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
    over = rad[pairs[:, 0]] + rad[pairs[:, 1]] - dist
    touching = over > 0
    both_core = (typ[pairs[:, 0]] == 1) & (typ[pairs[:, 1]] == 1)
    bb = touching & (typ[pairs[:, 0]] == 2) & (typ[pairs[:, 1]] == 2)
    contacts = np.zeros(len(x))
    np.add.at(contacts, pairs[touching & ~both_core, 0], 1)
    np.add.at(contacts, pairs[touching & ~both_core, 1], 1)
    return {"contacts_per_bead": contacts[beads].mean(),
            "overlap_mean": over[bb].mean() if bb.any() else 0.0,
            "overlap_max": over[bb].max() if bb.any() else 0.0,
            "bead_y": x[beads, 1].mean(),
            "tip_y": x[typ == 1][-1, 1]}


def versions() -> dict:
    out = {"machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores"}
    try:
        cpu = Path("/proc/cpuinfo").read_text()
        m = re.search(r"^model name\s*:\s*(.+)$", cpu, re.M)
        if m:
            out["machine"] = f"{m.group(1).strip()}, {os.cpu_count()} cores"
    except OSError:
        pass
    dpkg = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "liggghts"], capture_output=True, text=True)
    out["liggghts"] = f"LIGGGHTS {dpkg.stdout.strip() or '?'} (Debian), launcher {engine.find_launcher()}"
    meta = sorted(PEER_VENV.glob("lib/python3*/site-packages/lammps-*.dist-info"))
    out["lammps"] = f"LAMMPS wheel {meta[-1].name[len('lammps-'):-len('.dist-info')] if meta else '?'} (PyPI 'lammps[mpi]', MPICH)"
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="timed steps")
    ap.add_argument("--equil", type=int, default=1000, help="settling steps before the timed run")
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=3, help="runs per setting (best Loop time kept)")
    ap.add_argument("--isteps", type=int, default=200,
                    help="steps counted by callgrind at 1 rank (0: skip; skipped without valgrind)")
    ap.add_argument("--workdir", type=Path, default=None)
    args = ap.parse_args(argv)
    lammps_paths()  # fail first, before the packing, when the wheel is missing
    engine.find_launcher()
    tmp = args.workdir or Path(tempfile.mkdtemp(prefix="jamrod-bench-peer-"))
    tmp.mkdir(parents=True, exist_ok=True)

    scene = make_scene()
    n = len(scene["x"])
    print(f"scene: {N_CORE} core nodes + {n - N_CORE} beads = {n} particles; sleeve L = {scene['length']:.3f} m, "
          f"cylinder R = {scene['outer_radius'] * 1e3:.2f} mm, beads r = {BEAD_RADIUS * 1e3:.1f} mm +- "
          f"{100 * SIZE_SPREAD:.0f} %, solid fraction {SOLID_FRACTION} (packer: {scene['packer']})")
    print(f"  dt = {DT} s, {args.equil} settling + {args.steps} timed steps, skin {SKIN} m, gravity {GRAVITY} m/s^2 -y")
    for k, v in versions().items():
        print(f"  {k}: {v}")

    print(f"  load average before the runs: {' '.join(f'{v:.2f}' for v in os.getloadavg())} (1, 5, 15 min)")
    runs = {}
    for np_ in args.ranks:
        for side in SIDES:
            work = tmp / f"{side}_np{np_}"
            work.mkdir(exist_ok=True)
            if side == "jamrod":
                write_data(scene, work / "data.liggghts", lammps_bpm=False)
                (work / "in.liggghts").write_text(liggghts_deck(scene, args.equil, args.steps))
            else:
                write_data(scene, work / "data.lammps", lammps_bpm=True)
                (work / "in.lammps").write_text(lammps_deck(scene, args.equil, args.steps,
                                                            "granular" if side == "lammps" else "classic"))
            runs[(side, np_)] = work
    counts = {}
    if args.isteps > 0 and shutil.which("valgrind"):
        # from the packing (no settling: every step under valgrind costs ~50x), 1 rank
        for side in ("jamrod", "lammps"):
            work = tmp / f"{side}_callgrind"
            work.mkdir(exist_ok=True)
            if side == "jamrod":
                write_data(scene, work / "data.liggghts", lammps_bpm=False)
                (work / "in.liggghts").write_text(liggghts_deck(scene, 0, args.isteps))
            else:
                write_data(scene, work / "data.lammps", lammps_bpm=True)
                (work / "in.lammps").write_text(lammps_deck(scene, 0, args.isteps))
            counts[side] = loop_instructions(side, work)
            print(f"  callgrind: {side} {counts[side] / 1e6:.0f} M instructions in {args.isteps} steps", flush=True)
    # Repeats interleave the two programs so that load from other processes hits both alike.
    results = {}
    for rep in range(args.repeat):
        for (side, np_), work in runs.items():
            runner = run_jamrod if side == "jamrod" else run_lammps
            text, share = cpu_share(lambda: runner(work, np_))
            info = parse_log(text, work / ("log.liggghts" if side == "jamrod" else "log.lammps"))
            info["cpu_share"] = share / np_
            info.update(final_state(work / "final.dump"))
            best = results.get((side, np_))
            if best is None or info["loop_s"] < best["loop_s"]:
                results[(side, np_)] = info
            print(f"  run {rep + 1}/{args.repeat}: {side} on {np_} rank(s): loop {info['loop_s']:.2f} s, "
                  f"CPU/wall {info['cpu_share']:.2f}", flush=True)

    print(f"\n{'ranks':>5} {'particles':>9} {'steps':>6} {'jamrod loop s':>13} {'LAMMPS loop s':>13} "
          f"{'LAMMPS/jamrod':>13}  (target >= 1.3) | {'classic loop s':>14} {'classic/jamrod':>14}")
    for np_ in args.ranks:
        j, m, h = results[("jamrod", np_)], results[("lammps", np_)], results[("classic", np_)]
        print(f"{np_:>5} {n:>9} {args.steps:>6} {j['loop_s']:>13.2f} {m['loop_s']:>13.2f} "
              f"{m['loop_s'] / j['loop_s']:>13.2f}                  | {h['loop_s']:>14.2f} "
              f"{h['loop_s'] / j['loop_s']:>14.2f}")
    print("LAMMPS: pair_style granular, jamrod's contact law; classic: LAMMPS' pair gran/hertz/history "
          "(the same stiffnesses, damping matched at the mean overlap only)")
    loaded = [f"{side} on {np_}" for (side, np_), r in results.items() if r["cpu_share"] < QUIET_SHARE]
    if loaded:
        print(f"WARNING: the best run of {', '.join(loaded)} rank(s) had CPU/wall < {QUIET_SHARE}: other processes "
              "shared the cores, so its row measures the machine's load as much as the program (--repeat more)")
    if counts:
        ratio = counts["lammps"] / counts["jamrod"]
        print(f"instructions in the time-step loop (callgrind, 1 rank, {args.isteps} steps from the packing): "
              f"jamrod {counts['jamrod'] / args.isteps / 1e6:.2f} M/step, LAMMPS "
              f"{counts['lammps'] / args.isteps / 1e6:.2f} M/step -> LAMMPS/jamrod {ratio:.2f}")
    print("\ncomparability (timed run's neighbour list; final positions):")
    print(f"{'side':>8} {'ranks':>5} {'neighs/atom':>11} {'builds':>6} {'contacts/bead':>13} "
          f"{'mean overlap/r':>14} {'max overlap/r':>13} {'mean bead y mm':>14} {'tip y mm':>8} {'KE J':>9}")
    for (side, np_), r in results.items():
        print(f"{side:>8} {np_:>5} {r['neighs']:>11.2f} {r['builds']:>6d} {r['contacts_per_bead']:>13.2f} "
              f"{r['overlap_mean'] / BEAD_RADIUS:>14.2e} {r['overlap_max'] / BEAD_RADIUS:>13.2e} "
              f"{r['bead_y'] * 1e3:>14.3f} {r['tip_y'] * 1e3:>8.3f} {r['ke']:>9.2e}")
    print("\nwhere the timed loop goes (% of each program's own loop time; rest = bonds/chain fix, walls, "
          "integration, comm, other):")
    for (side, np_), r in results.items():
        print(f"{side:>8} {np_:>5} rank(s): Pair {r['Pair']:5.1f}  Neigh {r['Neigh']:5.1f}  rest {r['rest']:5.1f}"
              f"   CPU/wall of the best run {r['cpu_share']:.2f}")
    print(f"(work files in {tmp})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
