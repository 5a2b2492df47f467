/* fix chain/kelvinvoigt: the core as an ID-ordered chain with Kelvin-Voigt
   axial bonds and discrete-elastic-rod bending. Physics: docs/model.md, "Core: Kelvin-Voigt bonds", "Core: bending", "Clamp";
   the formulas live in rod_kernels.h and match postproc/geometry.py.

   Parallel design: every rank walks the (short) chain, computes each bond or
   bending triple that touches an atom it owns, and applies forces to its owned
   atoms only. No reverse communication is needed, the result does not depend
   on the decomposition, and energies are counted once (bond: by the owner of
   its first atom; triple: by the owner of its middle atom). Ghost atoms must
   reach two bonds away: extend_cut_ghost() asks for that. */

#include "fix_chain_kelvinvoigt.h"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "atom.h"
#include "chain_gather.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_args.h"
#include "fix_common.h"
#include "force.h"
#include "group.h"
#include "modify.h"
#include "neighbor.h"
#include "rod_kernels.h"
#include "rod_sections.h"
#include "run_status.h"
#include "timestep_check.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
// Bonds may stretch before a triple loses its far ghost; 1.5x rest is generous
// for a rod (strains of a percent) and still cheap for the ghost shell.
const double GHOST_STRETCH_MARGIN = 1.5;
// A bond this many times the median spacing means the IDs are not in chain order.
const double CHAIN_ORDER_RATIO = 3.0;
}  // namespace

FixChainKelvinVoigt::FixChainKelvinVoigt(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), kbond(-1.0), cbond(-1.0), bend_EI(0.0), cbend(0.0), rest_given(-1.0),
      sections(0), energy_summed(0), stencils_stale(1) {
  energy_local.stretching = energy_local.bending = 0.0;
  energy_total = energy_local;
  jamrod::FixArgs args(lmp, "Fix chain/kelvinvoigt", narg, arg);
  bool have_kbond = false, have_cbond = false;
  while (args.more()) {
    if (args.is("sections")) {
      sections = args.choice("yes", "no") == 0 ? 1 : 0;
    } else if (args.is("kbond")) {
      kbond = args.non_negative("bond stiffness, N/m");
      have_kbond = true;
    } else if (args.is("cbond")) {
      cbond = args.non_negative("bond damping, N s/m");
      have_cbond = true;
    } else if (args.is("bend")) {
      bend_EI = args.non_negative("bending stiffness EI, N m^2");
    } else if (args.is("cbend")) {
      cbend = args.non_negative("bending damping, N m^2 s");
    } else if (args.is("rest")) {
      rest_given = args.positive("rest length, m");
    } else {
      args.unknown("kbond, cbond, bend, cbend, rest, sections");
    }
  }
  args.require(have_kbond, "kbond", "bond stiffness, N/m");
  args.require(have_cbond, "cbond", "bond damping, N s/m");
  if (cbend > 0.0 && bend_EI == 0.0)
    error->all(FLERR, "Fix chain/kelvinvoigt: cbend needs bending on ('bend EI' with EI > 0)");

  const int extensive[2] = {1, 1};
  jamrod::set_global_outputs(this, 1, 2, extensive);
  comm_forward = sections ? 3 : 0;  // the nodes' torques, to the ghosts that share their edges
}

int FixChainKelvinVoigt::setmask() {
  return POST_FORCE | MIN_POST_FORCE | THERMO_ENERGY;
}

void FixChainKelvinVoigt::init() {
  if (!atom->tag_enable) error->all(FLERR, "Fix chain/kelvinvoigt: atoms need IDs (atom_modify id yes)");
  if (atom->map_style == 0)
    error->all(FLERR, "Fix chain/kelvinvoigt: needs an atom map; add 'atom_modify map array' before the box is created");
  const bool damped = cbond > 0.0 || cbend > 0.0;
  if (damped && !comm->ghost_velocity && (comm->nprocs > 1 || domain->nonperiodic == 0 ||
                                          domain->xperiodic || domain->yperiodic || domain->zperiodic))
    error->all(FLERR, "Fix chain/kelvinvoigt: damping needs ghost velocities ('communicate single vel yes')");
  if (chain.empty()) {
    build_chain();
    measure_rest_lengths();
  } else {
    // The chain is fixed at the first run; a later run must see the same atoms.
    int nmine = 0;
    for (int i = 0; i < atom->nlocal; ++i) nmine += (atom->mask[i] & groupbit) ? 1 : 0;
    int nall = 0;
    MPI_Allreduce(&nmine, &nall, 1, MPI_INT, MPI_SUM, world);
    if (nall != (int)chain.size()) {
      char msg[256];
      snprintf(msg, sizeof(msg),
               JAMROD_STATUS_FAILED "Fix chain/kelvinvoigt: chain broken: the group has %d atoms, the chain had %d",
               nall, (int)chain.size());
      error->all(FLERR, msg);
    }
  }
  check_time_step();
  if (sections) check_sections_setup();
  stencils_stale = 1;
}

// `sections yes` replaces the nodes' own rotation: a fix that spins them, or a
// fix after this one that adds torques (lost: the transfer has already run), is
// a setup error.
void FixChainKelvinVoigt::check_sections_setup() {
  if (!atom->torque_flag || !atom->omega_flag)
    error->all(FLERR, "Fix chain/kelvinvoigt: sections yes needs per-atom torque and omega (atom_style sphere)");
  int me_index = -1;
  for (int i = 0; i < modify->nfix; ++i) {
    Fix *other = modify->fix[i];
    if (other == this) { me_index = i; continue; }
    const bool spins = strcmp(other->style, "nve/sphere") == 0;
    // vacuum/contact corrects every contact touching its group, core partners included
    const bool corrects_contacts = strcmp(other->style, "vacuum/contact") == 0;
    const bool adds_torque_later = me_index >= 0 && (strncmp(other->style, "wall/gran", 9) == 0 || corrects_contacts);
    if (!spins && !adds_torque_later) continue;
    int mine = 0, shared = 0;  // core atoms in the other fix's group
    for (int j = 0; j < atom->nlocal; ++j)
      mine += ((atom->mask[j] & groupbit) && (atom->mask[j] & other->groupbit)) ? 1 : 0;
    MPI_Allreduce(&mine, &shared, 1, MPI_INT, MPI_SUM, world);
    if (shared == 0 && !corrects_contacts) continue;
    char msg[320];
    if (spins)
      snprintf(msg, sizeof(msg),
               "Fix chain/kelvinvoigt: sections yes, but fix %s (nve/sphere) spins %d core atoms: "
               "integrate the core with fix nve (this fix sets the nodes' spin)", other->id, shared);
    else
      snprintf(msg, sizeof(msg),
               "Fix chain/kelvinvoigt: sections yes, but fix %s (%s) comes after it and adds torques to core atoms "
               "that would be lost: define fix %s after fix %s", other->id, other->style, id, other->id);
    error->all(FLERR, msg);
  }
}

// The group's atom IDs, gathered from all ranks and sorted: the chain order.
void FixChainKelvinVoigt::build_chain() {
  chain = jamrod::gather_chain_ids(world, atom->mask, atom->tag, atom->nlocal, groupbit);
  const int n = (int)chain.size();
  const int nmin = bend_EI > 0.0 ? 3 : 2;
  if (n < nmin) {
    char msg[256];
    snprintf(msg, sizeof(msg), "Fix chain/kelvinvoigt: group '%s' has %d atoms, a chain%s needs at least %d",
             group->names[igroup], n, bend_EI > 0.0 ? " with bending" : "", nmin);
    error->all(FLERR, msg);
  }
  for (int k = 1; k < n; ++k)
    if (chain[k] == chain[k - 1]) {
      char msg[256];
      snprintf(msg, sizeof(msg), "Fix chain/kelvinvoigt: atom ID %d appears twice in the group: IDs must be unique",
               chain[k]);
      error->all(FLERR, msg);
    }
}

// Initial spacing of every bond (or the `rest` value), and the check that
// ID order is a chain: no bond far longer than the median spacing.
void FixChainKelvinVoigt::measure_rest_lengths() {
  const int n = (int)chain.size();
  std::vector<double> mine(3 * n, 0.0), xs(3 * n, 0.0);
  for (int i = 0; i < atom->nlocal; ++i) {
    if (!(atom->mask[i] & groupbit)) continue;
    const int k = jamrod::chain_index(chain, atom->tag[i]);  // the chain holds every group atom
    for (int m = 0; m < 3; ++m) mine[3 * k + m] = atom->x[i][m];
  }
  MPI_Allreduce(&mine[0], &xs[0], 3 * n, MPI_DOUBLE, MPI_SUM, world);
  std::vector<double> spacing(n - 1);
  for (int k = 0; k < n - 1; ++k) {
    double d[3];
    jamrod::sub3(&xs[3 * (k + 1)], &xs[3 * k], d);
    domain->minimum_image(d);
    spacing[k] = std::sqrt(jamrod::dot3(d, d));
    if (spacing[k] == 0.0) {
      char msg[256];
      snprintf(msg, sizeof(msg), "Fix chain/kelvinvoigt: atoms ID %d and %d sit at the same position", chain[k],
               chain[k + 1]);
      error->all(FLERR, msg);
    }
  }
  std::vector<double> sorted(spacing);
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[(n - 1) / 2];
  for (int k = 0; k < n - 1; ++k)
    if (spacing[k] > CHAIN_ORDER_RATIO * median) {
      char msg[320];
      snprintf(msg, sizeof(msg),
               "Fix chain/kelvinvoigt: group '%s' is not a chain in atom-ID order: atoms ID %d and %d are %g m "
               "apart, %.1f times the median spacing %g m",
               group->names[igroup], chain[k], chain[k + 1], spacing[k], spacing[k] / median, median);
      error->all(FLERR, msg);
    }
  rest = spacing;
  if (rest_given > 0.0) rest.assign(n - 1, rest_given);
}

// Explicit integration of the chain is stable for dt < 2 (sqrt(1+z^2) - z) / w
// (docs/model.md, "Critical time step") with w the highest chain frequency: axial
// zig-zag w^2 = 4 k / m, bending zig-zag w^2 = 16 EI / (m dx^3) (a node
// displaced by +-a turns by 4a/dx): the spring 4 k + 16 EI / dx^3 with dashpot
// 4 c + 16 cbend / dx^3 on the lightest node. Warn: a deck may hold the light nodes.
void FixChainKelvinVoigt::check_time_step() {
  if (!atom->rmass_flag) return;
  double mmin_local = 1e300;
  for (int i = 0; i < atom->nlocal; ++i)
    if (atom->mask[i] & groupbit) mmin_local = std::min(mmin_local, atom->rmass[i]);
  double mmin = 0.0;
  MPI_Allreduce(&mmin_local, &mmin, 1, MPI_DOUBLE, MPI_MIN, world);
  const double dx = *std::min_element(rest.begin(), rest.end());
  const double k_zigzag = 4.0 * kbond + 16.0 * bend_EI / (dx * dx * dx);
  const double c_zigzag = 4.0 * cbond + 16.0 * cbend / (dx * dx * dx);
  if (k_zigzag / mmin <= 0.0) return;
  const jamrod::SpringMode mode = jamrod::spring_mode(k_zigzag, c_zigzag, mmin);
  if (update->dt > mode.dt_crit && comm->me == 0) {
    char msg[256];
    snprintf(msg, sizeof(msg), "Fix chain/kelvinvoigt: time step %g s exceeds the chain's stability limit %g s",
             update->dt, mode.dt_crit);
    error->warning(FLERR, msg);
  }
}

// Ghost shell: two bonds (a bending triple) with margin. LIGGGHTS 3.8's border test for
// spheres (Comm::decide, with atom radii and an orthogonal box) takes the atoms within half
// the ghost cutoff plus their radius of a subdomain face, so there the request is doubled.
double FixChainKelvinVoigt::extend_cut_ghost() {
  if (rest.empty()) return 0.0;
  double need = 2.0 * GHOST_STRETCH_MARGIN * *std::max_element(rest.begin(), rest.end());
  bool halved_by_border_test = domain->triclinic == 0 && atom->radius != NULL;
  return halved_by_border_test ? 2.0 * need : need;
}

void FixChainKelvinVoigt::setup(int vflag) { post_force(vflag); }
void FixChainKelvinVoigt::min_setup(int vflag) { post_force(vflag); }
void FixChainKelvinVoigt::min_post_force(int vflag) { post_force(vflag); }

// Local index of chain atom k, as the image nearest to local atom `near` (if >= 0).
int FixChainKelvinVoigt::local_index(int k, int near) {
  int i = atom->map(chain[k]);
  if (i >= 0 && near >= 0) i = domain->closest_image(near, i);
  return i;
}

std::string FixChainKelvinVoigt::broken_message(int k, int neighbour_k) {
  char msg[320];
  snprintf(msg, sizeof(msg),
           JAMROD_STATUS_FAILED "Fix chain/kelvinvoigt: chain broken at step " BIGINT_FORMAT ": atom ID %d, bonded to atom ID %d, is "
           "missing (lost from the box, deleted, or beyond the ghost cutoff: raise it with 'communicate single vel yes cutoff X')",
           update->ntimestep, chain[k], chain[neighbour_k]);
  return msg;
}

// Atoms only leave a rank (or its ghost shell) when it re-neighbours, so the
// chain is checked on those steps, collectively, and the message reaches the
// log on every rank count.
void FixChainKelvinVoigt::check_chain_complete() {
  const int n = (int)chain.size(), nlocal = atom->nlocal;
  const int span = bend_EI > 0.0 ? 2 : 1;  // a triple reaches two bonds away
  long long first = (long long)n * n;      // encoded k * n + neighbour_k, min over ranks
  for (int k = 0; k < n; ++k) {
    const int i = atom->map(chain[k]);
    if (i < 0 || i >= nlocal) continue;
    for (int d = -span; d <= span; ++d) {
      const int kk = k + d;
      if (d == 0 || kk < 0 || kk >= n) continue;
      if (atom->map(chain[kk]) < 0) {
        // name the missing atom and its bonded neighbour on the missing side
        const int nb = d < 0 ? kk + 1 : kk - 1;
        first = std::min(first, (long long)kk * n + nb);
      }
    }
  }
  long long all = 0;
  MPI_Allreduce(&first, &all, 1, MPI_LONG_LONG, MPI_MIN, world);
  if (all < (long long)n * n) error->all(FLERR, broken_message((int)(all / n), (int)(all % n)).c_str());
}

// Safety net between checks (should not trigger): error->one does not reach
// the log file in LIGGGHTS 3.8, so write the message there and to stderr first.
void FixChainKelvinVoigt::chain_broken(int k, int neighbour_k) {
  const std::string msg = broken_message(k, neighbour_k);
  fprintf(stderr, "ERROR: %s\n", msg.c_str());
  if (logfile) {
    fprintf(logfile, "ERROR: %s\n", msg.c_str());
    fflush(logfile);
  }
  error->one(FLERR, msg.c_str());
}

// Local indices of every bond and bending triple that touches an owned atom,
// with the nearest images. They stay valid until the next re-neighbouring,
// so the hot loop below does no ID lookups.
void FixChainKelvinVoigt::build_stencils() {
  check_chain_complete();
  const int nlocal = atom->nlocal, n = (int)chain.size();
  bonds.clear();
  triples.clear();
  for (int k = 0; k + 1 < n; ++k) {
    int a = atom->map(chain[k]), b = atom->map(chain[k + 1]);
    const bool own_a = a >= 0 && a < nlocal, own_b = b >= 0 && b < nlocal;
    if (!own_a && !own_b) continue;
    if (a < 0) chain_broken(k, k + 1);
    if (b < 0) chain_broken(k + 1, k);
    if (own_a) b = domain->closest_image(a, b);
    else a = domain->closest_image(b, a);
    Stencil st = {k, {a, b, -1}, {own_a, own_b, false}};
    bonds.push_back(st);
  }
  if (bend_EI <= 0.0) return;
  for (int k = 1; k + 1 < n; ++k) {
    const int b = atom->map(chain[k]);
    int a = atom->map(chain[k - 1]), c = atom->map(chain[k + 1]);
    const bool own_a = a >= 0 && a < nlocal, own_b = b >= 0 && b < nlocal, own_c = c >= 0 && c < nlocal;
    if (!own_a && !own_b && !own_c) continue;
    if (b < 0) chain_broken(k, own_a ? k - 1 : k + 1);
    if (a < 0) chain_broken(k - 1, k);
    if (c < 0) chain_broken(k + 1, k);
    a = domain->closest_image(b, a);
    c = domain->closest_image(b, c);
    Stencil st = {k, {a, b, c}, {own_a, own_b, own_c}};
    triples.push_back(st);
  }
}

// One step of the chain: the stencils' local indices (rebuilt on re-neighbouring),
// then each force law on the owned atoms, each with its energy.
void FixChainKelvinVoigt::post_force(int) {
  refresh_stencils();
  energy_local.stretching = energy_local.bending = 0.0;
  energy_summed = 0;
  apply_bonds();
  apply_bending();
  if (sections) transfer_section_couples();
}

void FixChainKelvinVoigt::refresh_stencils() {
  if (neighbor->ago != 0 && !stencils_stale) return;
  build_stencils();
  stencils_stale = 0;
}

// Kelvin-Voigt axial bonds (rod_kernels.h): forces on the owned ends, energy by the first atom's owner.
void FixChainKelvinVoigt::apply_bonds() {
  double **x = atom->x, **v = atom->v, **f = atom->f;
  for (size_t s = 0; s < bonds.size(); ++s) {
    const Stencil &st = bonds[s];
    const int a = st.idx[0], b = st.idx[1];
    double fa[3] = {0, 0, 0}, fb[3] = {0, 0, 0};
    const double e = jamrod::kelvin_voigt_bond(x[a], x[b], v[a], v[b], kbond, cbond, rest[st.k], fa, fb);
    if (st.own[0]) {
      for (int m = 0; m < 3; ++m) f[a][m] += fa[m];
      energy_local.stretching += e;
    }
    if (st.own[1])
      for (int m = 0; m < 3; ++m) f[b][m] += fb[m];
  }
}

// Discrete-elastic-rod bending of each triple (rod_kernels.h): forces on the owned nodes,
// energy by the middle node's owner.
void FixChainKelvinVoigt::apply_bending() {
  double **x = atom->x, **v = atom->v, **f = atom->f;
  for (size_t s = 0; s < triples.size(); ++s) {
    const Stencil &st = triples[s];
    const int a = st.idx[0], b = st.idx[1], c = st.idx[2];
    jamrod::Binormal B;
    jamrod::binormal(x[a], x[b], x[c], B);
    const double lsum = rest[st.k - 1] + rest[st.k];
    double fa[3] = {0, 0, 0}, fb[3] = {0, 0, 0}, fc[3] = {0, 0, 0};
    const double e = jamrod::der_bending(B, bend_EI, cbend, lsum, v[a], v[b], v[c], fa, fb, fc);
    if (st.own[1]) energy_local.bending += e;
    for (int m = 0; m < 3; ++m) {
      if (st.own[0]) f[a][m] += fa[m];
      if (st.own[1]) f[b][m] += fb[m];
      if (st.own[2]) f[c][m] += fc[m];
    }
  }
}

// rod_sections.h: each node's couple split over its edges as force pairs, its
// spin the matching mean of the edges' rotation rates. Ghost nodes' torques
// arrive by one forward communication, so every rank applies the pairs of the
// edges touching its owned nodes to those nodes only (as the bonds above).
void FixChainKelvinVoigt::transfer_section_couples() {
  comm->forward_comm_fix(this);
  double **x = atom->x, **v = atom->v, **f = atom->f, **torque = atom->torque, **omega = atom->omega;
  const int n = (int)chain.size();
  for (size_t s = 0; s < bonds.size(); ++s)
    for (int j = 0; j < 2; ++j)
      if (bonds[s].own[j])
        for (int m = 0; m < 3; ++m) omega[bonds[s].idx[j]][m] = 0.0;
  for (size_t s = 0; s < bonds.size(); ++s) {
    const Stencil &st = bonds[s];
    const int a = st.idx[0], b = st.idx[1];
    const double wa = jamrod::node_edge_weight(st.k, n), wb = jamrod::node_edge_weight(st.k + 1, n);
    double C[3], fa[3] = {0, 0, 0}, fb[3] = {0, 0, 0}, w[3];
    for (int m = 0; m < 3; ++m) C[m] = wa * torque[a][m] + wb * torque[b][m];
    jamrod::section_edge(x[a], x[b], v[a], v[b], C, fa, fb, w);
    for (int m = 0; m < 3; ++m) {
      if (st.own[0]) { f[a][m] += fa[m]; omega[a][m] += wa * w[m]; }
      if (st.own[1]) { f[b][m] += fb[m]; omega[b][m] += wb * w[m]; }
    }
  }
  for (size_t s = 0; s < bonds.size(); ++s)
    for (int j = 0; j < 2; ++j)
      if (bonds[s].own[j])
        for (int m = 0; m < 3; ++m) torque[bonds[s].idx[j]][m] = 0.0;
}

// Forward communication of the nodes' torques (3 values per atom: the count
// LIGGGHTS 3.8's Comm::forward_comm_fix expects back). Torques are not
// positions: no periodic shift.
int FixChainKelvinVoigt::pack_comm(int n, int *list, double *buf, int, int *) {
  double **torque = atom->torque;
  for (int i = 0; i < n; ++i)
    for (int m = 0; m < 3; ++m) buf[3 * i + m] = torque[list[i]][m];
  return 3;
}

void FixChainKelvinVoigt::unpack_comm(int n, int first, double *buf) {
  double **torque = atom->torque;
  for (int i = 0; i < n; ++i)
    for (int m = 0; m < 3; ++m) torque[first + i][m] = buf[3 * i + m];
}

double FixChainKelvinVoigt::compute_scalar() {
  return compute_vector(0) + compute_vector(1);
}

// 0: stretching energy; 1: bending energy (J), summed over ranks once per step.
double FixChainKelvinVoigt::compute_vector(int i) {
  if (!energy_summed) {
    double mine[2] = {energy_local.stretching, energy_local.bending}, all[2];
    MPI_Allreduce(mine, all, 2, MPI_DOUBLE, MPI_SUM, world);
    energy_total.stretching = all[0];
    energy_total.bending = all[1];
    energy_summed = 1;
  }
  return i == 0 ? energy_total.stretching : energy_total.bending;
}
