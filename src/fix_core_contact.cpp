/* fix core/contact: granular contact between beads and the core's smooth surface.

   Geometry (docs/core_contact.md). The surface is the union of the capsules of
   radius R_C around the segments of the current core polyline. The point of
   that union nearest to a bead centre x lies on the line from x to its
   nearest point q of the polyline (nearest over all segments: a bead near a
   joint touches the joint's sphere on the convex side of a bend, the nearer
   cylinder on the concave side), so with d = |x - q| and n = (x - q) / d:
     overlap delta = R_C + r - d,  contact point p = q + (R_C - delta/2) n.
   q = (1 - s) x_a + s x_b on segment a-b; the core's material velocity and
   spin there are the same weights of its nodes' (v_q, w_q).

   Relative velocity at p (bead minus core surface):
     v_rel = v - v_q - (r - delta/2) w x n - (R_C - delta/2) w_q x n,
   vn = v_rel . n (> 0: separating), v_t = v_rel - vn n.

   Laws (bead type i, core node type j: the nearer node of the segment):
     hooke/stiffness  Fn = kn delta - gamman_abs vn;  kt, gammat_abs as given
     hertz            R_e = sqrt(R' R''), 1/R' = 1/r + 1/R_C, R'' = r (sphere on a
                      cylinder: the geometric mean of the principal relative radii,
                      Johnson, Contact Mechanics 1985, sec. 4.2; R_e -> r on a flat)
                      kn = 4/3 Y* sqrt(R_e delta), Fn = kn delta - gn vn (Hertz),
                      kt = 8 G* sqrt(R_e delta) (Mindlin),
                      gn = -2 sqrt(5/6) beta sqrt(2 Y* sqrt(R_e delta) m*),
                      gt = -2 sqrt(5/6) beta sqrt(kt m*), beta = ln e / sqrt(ln^2 e + pi^2)
                      (the damping LIGGGHTS 3.8's hertz model derives from restitution e),
                      Y* = 1 / ((1 - nu_i^2)/Y_i + (1 - nu_j^2)/Y_j),
                      G* = 1 / (2 (2 - nu_i)(1 + nu_i)/Y_i + 2 (2 - nu_j)(1 + nu_j)/Y_j),
                      m* = 1 / (1/m + (1 - s)^2/m_a + s^2/m_b): the mass the contact point
                      sees (a force at q moves the nodes by the lever rule).
   Tangential: history  xi += v_t dt (turned with n), F_t = -kt xi - gt v_t,
                        |F_t| <= mu |Fn| (on sliding xi is reset so that the spring
                        and dashpot give the capped force);
               no_history  F_t = -gt v_t, same cap.
   Forces and torques: bead F = Fn n + F_t, torque -(r - delta/2) n x F_t; core
   -F on the nodes by (1 - s, s), couple T = -(R_C - delta/2) n x F_t on the nodes
   by the same weights. Balance: sum of forces 0; moments about the origin
   x x F + (p - x) x F - q x F + T = (p - q) x F + T = (R_C - delta/2) n x F_t + T = 0.
   Power: F . v + tau_b . w - F . v_q + T . w_q = F . v_rel (the spins enter through
   the same weights as the torques), so damping and sliding only dissipate.

   Nearest segments: when a fix vacuum/membrane on the same core comes earlier in the
   deck, it has just found every one of its beads' nearest segment in this force
   evaluation (same polyline: both read atom->x in post_force); a bead of its group
   takes that (k, s, d^2) and is in contact when d < R_C + r, the same answer as the
   own query (exact minimum, ties to the lower index, same arithmetic). Its per-atom
   arrays are indexed by local atom index, valid within one force evaluation only: they
   are used only when stamped with this step, this neighbour build, this nlocal and
   this atom->x, and the fix order makes the membrane's post_force run first in every
   evaluation (setup included). Other beads query this fix's own grid.

   Parallel design (as fix vacuum/membrane): the few core nodes' positions,
   velocities and spins are summed onto every rank each step (one
   MPI_Allreduce of 10 n doubles); each rank computes its owned beads, adds
   the reactions per node, one MPI_Allreduce sums them and each node's owner
   adds them. A bead's history travels with it (pack/unpack_exchange). */

#include "fix_core_contact.h"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "atom.h"
#include "comm.h"
#include "timestep_check.h"
#include "domain.h"
#include "error.h"
#include "fix_property_global.h"
#include "fix_vacuum_membrane.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
const char *STYLE = "Fix core/contact";
const int NHIST = 7;  // xi (3), normal (3), in contact (1)
const double SQRT_5_6 = 0.91287092917527685576;
// Fraction of the critical step of a hooke/stiffness contact a run may use (as the other fixes).
const double SAFETY = 0.5;
// Drift of the core polyline (fraction of the contact reach R_C + r_max) before its segments are binned again.
const double GRID_MARGIN = 0.25;

// for (int m = 0; m < 3; ++m), unrolled: GCC -O2 leaves such loops rolled, and the contact loop
// has a dozen of them (unrolled: ~15 % fewer instructions per contact, the same operations).
#define EACH_COMPONENT(m) _Pragma("GCC unroll 3") for (int m = 0; m < 3; ++m)

inline double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline void cross3(const double *a, const double *b, double *c) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

// Turn v (perpendicular to unit a) by the smallest rotation taking a to unit b:
// v' = c v + (a x b) x v + (a x b)((a x b) . v) / (1 + c), c = a . b (Rodrigues).
// Keeps |v| and gives v' . b = 0. Returns false when a and b are opposite (no unique rotation).
inline bool turn_with_normal(double *v, const double *a, const double *b) {
  const double c = dot3(a, b);
  if (c <= -1.0 + 1e-12) return false;
  double k[3], kv[3];
  cross3(a, b, k);
  cross3(k, v, kv);
  const double kdot = dot3(k, v) / (1.0 + c);
  EACH_COMPONENT(m) v[m] = c * v[m] + kv[m] + k[m] * kdot;
  return true;
}
}  // namespace

FixCoreContact::FixCoreContact(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), core_group(-1), core_bit(0), radius_c(-1.0), law(LAW_HOOKE), history(true),
      hist(NULL), setting_up(false), grid_built(false), grid_current(false), membrane(NULL), bead_rmax(0.0), bead_mmin(1e300), ntypes_mat(0), dissipated(0.0), diss_total(0.0), accum_summed(0) {
  char msg[512];
  bool have_radius = false;
  for (int iarg = 3; iarg < narg; iarg += 2) {
    const char *key = arg[iarg];
    if (iarg + 1 >= narg) {
      snprintf(msg, sizeof(msg), "%s: keyword '%s' needs a value", STYLE, key);
      error->all(FLERR, msg);
    }
    const char *value = arg[iarg + 1];
    if (strcmp(key, "core") == 0) {
      core_name = value;
      core_group = group->find(value);
      if (core_group < 0) {
        snprintf(msg, sizeof(msg), "%s: core group '%s' does not exist (define it before the fix)", STYLE, value);
        error->all(FLERR, msg);
      }
      core_bit = group->bitmask[core_group];
    } else if (strcmp(key, "radius") == 0) {
      radius_c = force->numeric(FLERR, value);
      have_radius = true;
      if (!(radius_c > 0.0)) {
        snprintf(msg, sizeof(msg), "%s: radius must be positive (core surface radius R_C, m), got %g", STYLE,
                 radius_c);
        error->all(FLERR, msg);
      }
    } else if (strcmp(key, "law") == 0) {
      if (strcmp(value, "hooke/stiffness") == 0) law = LAW_HOOKE;
      else if (strcmp(value, "hertz") == 0) law = LAW_HERTZ;
      else {
        snprintf(msg, sizeof(msg), "%s: law must be hooke/stiffness or hertz, got '%s'", STYLE, value);
        error->all(FLERR, msg);
      }
    } else if (strcmp(key, "tangential") == 0) {
      if (strcmp(value, "history") == 0) history = true;
      else if (strcmp(value, "no_history") == 0) history = false;
      else {
        snprintf(msg, sizeof(msg), "%s: tangential must be history or no_history, got '%s'", STYLE, value);
        error->all(FLERR, msg);
      }
    } else {
      snprintf(msg, sizeof(msg), "%s: unknown keyword '%s' (expected core, radius, law, tangential)", STYLE, key);
      error->all(FLERR, msg);
    }
  }
  if (core_group < 0) error->all(FLERR, "Fix core/contact: missing keyword 'core' (group of the core chain)");
  if (!have_radius) error->all(FLERR, "Fix core/contact: missing keyword 'radius' (core surface radius R_C, m)");
  if (core_group == igroup) error->all(FLERR, "Fix core/contact: the bead group and the core group must differ");
  if (!atom->sphere_flag) error->all(FLERR, "Fix core/contact: needs atom_style sphere");
  if (domain->dimension != 3) error->all(FLERR, "Fix core/contact: the core's surface is a 3-D tube (dimension 3)");

  scalar_flag = 1;
  vector_flag = 1;
  size_vector = 4;
  global_freq = 1;
  extscalar = 1;
  extvector = -1;
  extlist = new int[4];
  extlist[0] = 1;
  extlist[1] = 0;
  extlist[2] = extlist[3] = 1;

  grow_arrays(atom->nmax);
  atom->add_callback(0);
  for (int i = 0; i < atom->nmax; ++i)
    for (int m = 0; m < NHIST; ++m) hist[i][m] = 0.0;
  restart_global = restart_peratom = 1;  // springs and dissipated energy go into restart files
  atom->add_callback(1);
  for (int m = 0; m < 4; ++m) accum_local[m] = accum_total[m] = 0.0;
}

FixCoreContact::~FixCoreContact() {
  atom->delete_callback(id, 0);
  atom->delete_callback(id, 1);
  memory->destroy(hist);
}

int FixCoreContact::setmask() { return POST_FORCE; }

void FixCoreContact::init() {
  char msg[512];
  if (force->newton_pair)
    error->all(FLERR, "Fix core/contact: needs 'newton off' (it adds forces to owned atoms only)");
  if (!atom->tag_enable) error->all(FLERR, "Fix core/contact: atoms need IDs (atom_modify id yes)");
  if (!atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "Fix core/contact: needs per-atom mass, omega and torque (atom_style sphere)");
  if (domain->xperiodic || domain->yperiodic || domain->zperiodic)
    error->all(FLERR, "Fix core/contact: needs a non-periodic box (the core polyline is not unwrapped)");
  core_group = group->find(core_name.c_str());
  if (core_group < 0) {
    snprintf(msg, sizeof(msg), "%s: core group '%s' no longer exists", STYLE, core_name.c_str());
    error->all(FLERR, msg);
  }
  core_bit = group->bitmask[core_group];
  if (chain.empty()) build_chain();
  read_static();
  read_materials();
  pack_laws();
  check_fix_order();
  check_time_step();
  find_membrane();
}

// An earlier fix vacuum/membrane on the same core group: its nearest segments of the step serve
// this fix's beads that are also its beads (file comment). A later one runs after this fix: none.
void FixCoreContact::find_membrane() {
  membrane = NULL;
  for (int i = 0; i < modify->nfix && modify->fix[i] != this; ++i) {
    if (strcmp(modify->fix[i]->style, "vacuum/membrane") != 0) continue;
    FixVacuumMembrane *mem = static_cast<FixVacuumMembrane *>(modify->fix[i]);
    if (mem->core_group_index() == core_group) membrane = mem;
  }
  if (membrane) membrane->request_nearest();
}

// The core group's atom IDs, gathered and sorted: the chain order of fix chain/kelvinvoigt.
void FixCoreContact::build_chain() {
  char msg[512];
  std::vector<int> mine;
  for (int i = 0; i < atom->nlocal; ++i)
    if (atom->mask[i] & core_bit) mine.push_back(atom->tag[i]);
  int nmine = (int)mine.size();
  std::vector<int> counts(comm->nprocs), offsets(comm->nprocs, 0);
  MPI_Allgather(&nmine, 1, MPI_INT, &counts[0], 1, MPI_INT, world);
  int n = 0;
  for (int p = 0; p < comm->nprocs; ++p) {
    offsets[p] = n;
    n += counts[p];
  }
  if (n < 2) {
    snprintf(msg, sizeof(msg), "%s: core group '%s' has %d atoms, the core's axis needs at least 2", STYLE,
             core_name.c_str(), n);
    error->all(FLERR, msg);
  }
  chain.assign(n, 0);
  MPI_Allgatherv(nmine ? &mine[0] : NULL, nmine, MPI_INT, &chain[0], &counts[0], &offsets[0], MPI_INT, world);
  std::sort(chain.begin(), chain.end());
  core_x.assign(3 * n, 0.0);
  core_v.assign(3 * n, 0.0);
  core_w.assign(3 * n, 0.0);
  react.assign(6 * n, 0.0);
  react_total.assign(6 * n, 0.0);
}

// Per node: type and inverse mass; the groups must not share atoms nor types
// (a contact's materials are looked up by the pair of types); largest bead radius.
void FixCoreContact::read_static() {
  char msg[512];
  const int n = (int)chain.size(), nt = atom->ntypes;
  std::vector<double> mine(2 * n, 0.0), all(2 * n, 0.0);
  std::vector<int> tmine(2 * (nt + 1), 0), tall(2 * (nt + 1), 0);
  int both = 0, missing = 0;
  double rmax = 0.0, mmin = 1e300;
  for (int i = 0; i < atom->nlocal; ++i) {
    const int mk = atom->mask[i];
    if ((mk & core_bit) && (mk & groupbit)) ++both;
    if (mk & groupbit) {
      tmine[atom->type[i]] = 1;
      rmax = std::max(rmax, atom->radius[i]);
      mmin = std::min(mmin, atom->rmass[i]);
    }
    if (mk & core_bit) {
      tmine[nt + 1 + atom->type[i]] = 1;
      const int k = (int)(std::lower_bound(chain.begin(), chain.end(), atom->tag[i]) - chain.begin());
      if (k >= n || chain[k] != atom->tag[i]) {
        ++missing;
        continue;
      }
      mine[k] = atom->type[i];
      mine[n + k] = 1.0 / atom->rmass[i];
    }
  }
  int counts[2] = {both, missing}, counts_all[2];
  MPI_Allreduce(counts, counts_all, 2, MPI_INT, MPI_SUM, world);
  if (counts_all[0]) {
    snprintf(msg, sizeof(msg), "%s: %d atoms are in both the bead group '%s' and the core group '%s'", STYLE,
             counts_all[0], group->names[igroup], core_name.c_str());
    error->all(FLERR, msg);
  }
  if (counts_all[1]) {
    snprintf(msg, sizeof(msg), "%s: core group '%s' changed since the first run (%d atoms joined it)", STYLE,
             core_name.c_str(), counts_all[1]);
    error->all(FLERR, msg);
  }
  MPI_Allreduce(&tmine[0], &tall[0], 2 * (nt + 1), MPI_INT, MPI_MAX, world);
  for (int t = 1; t <= nt; ++t)
    if (tall[t] && tall[nt + 1 + t]) {
      snprintf(msg, sizeof(msg),
               "%s: atom type %d is both a bead type (group '%s') and a core type (group '%s'): the contact's "
               "materials are looked up by type, give the core its own type",
               STYLE, t, group->names[igroup], core_name.c_str());
      error->all(FLERR, msg);
    }
  MPI_Allreduce(&mine[0], &all[0], 2 * n, MPI_DOUBLE, MPI_SUM, world);
  core_type.assign(n, 0);
  core_inv_mass.assign(n, 0.0);
  for (int k = 0; k < n; ++k) {
    core_type[k] = (int)all[k];
    core_inv_mass[k] = all[n + k];
  }
  MPI_Allreduce(&rmax, &bead_rmax, 1, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(&mmin, &bead_mmin, 1, MPI_DOUBLE, MPI_MIN, world);
  bead_type_present.assign(tall.begin(), tall.begin() + nt + 1);
  core_type_present.assign(tall.begin() + nt + 1, tall.end());
}

// hooke/stiffness: the stiffest bead-core contact's critical step (lightest bead on the
// lightest node, where the contact sees the node's own mass), refused above SAFETY of it
// as the other fixes refuse theirs. Hertz stiffens with the overlap: no fixed limit, not checked.
void FixCoreContact::check_time_step() {
  if (law != LAW_HOOKE || bead_mmin >= 1e300) return;
  double inv_mcore = 0.0;
  for (size_t k = 0; k < core_inv_mass.size(); ++k) inv_mcore = std::max(inv_mcore, core_inv_mass[k]);
  const double meff = 1.0 / (1.0 / bead_mmin + inv_mcore);
  const int w = ntypes_mat + 1;
  double kmax = 0.0, cmax = 0.0;
  for (int ti = 1; ti < w; ++ti)
    for (int tj = 1; tj < w; ++tj)
      if (bead_type_present[ti] && core_type_present[tj]) {
        kmax = std::max(kmax, m_kn[ti * w + tj]);
        cmax = std::max(cmax, m_gn[ti * w + tj]);
      }
  if (kmax <= 0.0) return;
  const jamrod::SpringMode mode = jamrod::spring_mode(kmax, cmax, meff);
  char what[512];
  snprintf(what, sizeof(what), "the stiffest bead-core contact (kn = %g N/m, m* = %g kg, damping ratio %g)", kmax,
           meff, mode.zeta);
  jamrod::refuse_time_step(error, STYLE, update->dt, SAFETY, mode.dt_crit, what, "a softer bead-core kn");
}

// The pair's property/global entries, per (bead type, core type).
void FixCoreContact::read_materials() {
  char msg[512];
  const int nt = atom->ntypes, w = nt + 1;
  ntypes_mat = nt;
  const bool hooke = law == LAW_HOOKE;
  const char *law_name = hooke ? "hooke/stiffness" : "hertz";
  const char *needed = hooke ? "kn, kt, gamman_abs, gammat_abs, coefficientFriction"
                             : "youngsModulus, poissonsRatio, coefficientRestitution, coefficientFriction";
  const char *pair_names[5] = {"kn", "kt", "gamman_abs", "gammat_abs", "coefficientFriction"};
  const char *hertz_pairs[2] = {"coefficientRestitution", "coefficientFriction"};
  const char *hertz_types[2] = {"youngsModulus", "poissonsRatio"};
  std::vector<double> *pair_targets[5] = {&m_kn, &m_kt, &m_gn, &m_gt, &m_mu};
  std::vector<double> rest, Y, nu;
  std::vector<double> *hertz_pair_targets[2] = {&rest, &m_mu};
  std::vector<double> *hertz_type_targets[2] = {&Y, &nu};

  const int npairs = hooke ? 5 : 2;
  for (int p = 0; p < npairs; ++p) {
    const char *name = hooke ? pair_names[p] : hertz_pairs[p];
    std::vector<double> &target = hooke ? *pair_targets[p] : *hertz_pair_targets[p];
    FixPropertyGlobal *prop = static_cast<FixPropertyGlobal *>(
        modify->find_fix_property(name, "property/global", "peratomtypepair", 0, 0, STYLE, false));
    if (!prop) {
      snprintf(msg, sizeof(msg), "%s: no 'fix property/global %s peratomtypepair' found (law %s reads %s)", STYLE,
               name, law_name, needed);
      error->all(FLERR, msg);
    }
    if (prop->size_array_rows < nt || prop->size_array_cols < nt) {
      snprintf(msg, sizeof(msg), "%s: property %s has %d x %d values, %d atom types need %d x %d", STYLE, name,
               prop->size_array_rows, prop->size_array_cols, nt, nt, nt);
      error->all(FLERR, msg);
    }
    target.assign(w * w, 0.0);
    for (int i = 1; i <= nt; ++i)
      for (int j = 1; j <= nt; ++j) target[i * w + j] = prop->compute_array(i - 1, j - 1);
  }
  if (hooke) {
    for (int k = 0; k < w * w; ++k) {  // stiffnesses are in pressure units in LIGGGHTS: as the pair converts
      m_kn[k] /= force->nktv2p;
      m_kt[k] /= force->nktv2p;
    }
    return;
  }
  for (int p = 0; p < 2; ++p) {
    FixPropertyGlobal *prop = static_cast<FixPropertyGlobal *>(
        modify->find_fix_property(hertz_types[p], "property/global", "peratomtype", 0, 0, STYLE, false));
    if (!prop) {
      snprintf(msg, sizeof(msg), "%s: no 'fix property/global %s peratomtype' found (law hertz reads %s)", STYLE,
               hertz_types[p], needed);
      error->all(FLERR, msg);
    }
    if (prop->size_vector < nt) {
      snprintf(msg, sizeof(msg), "%s: property %s has %d values, %d atom types need %d", STYLE, hertz_types[p],
               prop->size_vector, nt, nt);
      error->all(FLERR, msg);
    }
    hertz_type_targets[p]->assign(w, 0.0);
    for (int i = 1; i <= nt; ++i) (*hertz_type_targets[p])[i] = prop->compute_vector(i - 1);
  }
  // Values a contact between the groups can use must be physical (named: type, property, value).
  for (int t = 1; t <= nt; ++t) {
    if (!bead_type_present[t] && !core_type_present[t]) continue;
    if (!(Y[t] > 0.0) || !(nu[t] > -1.0 && nu[t] < 0.5 + 1e-12)) {
      snprintf(msg, sizeof(msg), "%s: atom type %d has youngsModulus %g Pa and poissonsRatio %g: need Y > 0, "
               "-1 < nu <= 0.5", STYLE, t, Y[t], nu[t]);
      error->all(FLERR, msg);
    }
  }
  for (int i = 1; i <= nt; ++i)
    for (int j = 1; j <= nt; ++j)
      if (bead_type_present[i] && core_type_present[j]) {
        const double e = rest[i * w + j], mu = m_mu[i * w + j];
        if (!(e > 0.0 && e <= 1.0) || !(mu >= 0.0)) {
          snprintf(msg, sizeof(msg), "%s: types %d-%d have coefficientRestitution %g and coefficientFriction %g: "
                   "need 0 < e <= 1, mu >= 0", STYLE, i, j, e, mu);
          error->all(FLERR, msg);
        }
      }
  m_Y.assign(w * w, 0.0);
  m_G.assign(w * w, 0.0);
  m_beta.assign(w * w, 0.0);
  for (int i = 1; i <= nt; ++i)
    for (int j = 1; j <= nt; ++j) {
      const int k = i * w + j;
      const double e = rest[k];
      if (Y[i] > 0.0 && Y[j] > 0.0) {
        m_Y[k] = 1.0 / ((1.0 - nu[i] * nu[i]) / Y[i] + (1.0 - nu[j] * nu[j]) / Y[j]) / force->nktv2p;
        m_G[k] = 1.0 / (2.0 * (2.0 - nu[i]) * (1.0 + nu[i]) / Y[i] + 2.0 * (2.0 - nu[j]) * (1.0 + nu[j]) / Y[j]) /
                 force->nktv2p;
      }
      const double le = e > 0.0 ? std::log(std::min(e, 1.0)) : -1e300;
      m_beta[k] = e > 0.0 ? le / std::sqrt(le * le + M_PI * M_PI) : -1.0;
    }
}

// The materials per type pair as the contact loop reads them: PAIR_SIZE values per pair (the
// law's own; the other law's stay 0).
void FixCoreContact::pack_laws() {
  const int npair = (ntypes_mat + 1) * (ntypes_mat + 1);
  const std::vector<double> *from[PAIR_SIZE] = {&m_kn, &m_kt, &m_gn, &m_gt, &m_mu, &m_Y, &m_G, &m_beta};
  m_law.assign(PAIR_SIZE * npair, 0.0);
  for (int c = 0; c < PAIR_SIZE; ++c)
    if ((int)from[c]->size() == npair)
      for (int p = 0; p < npair; ++p) m_law[PAIR_SIZE * p + c] = (*from[c])[p];
}

// This fix adds torques to the core nodes; fix chain/kelvinvoigt's sections turn
// the node torques into bending force pairs in its own post_force, so it must run later.
void FixCoreContact::check_fix_order() {
  char msg[512];
  for (int i = 0; i < modify->nfix; ++i) {
    Fix *other = modify->fix[i];
    if (other == this) return;
    if (strcmp(other->style, "chain/kelvinvoigt") != 0) continue;
    int mine = 0, shared = 0;
    for (int j = 0; j < atom->nlocal; ++j)
      mine += ((atom->mask[j] & core_bit) && (atom->mask[j] & other->groupbit)) ? 1 : 0;
    MPI_Allreduce(&mine, &shared, 1, MPI_INT, MPI_SUM, world);
    if (!shared) continue;
    snprintf(msg, sizeof(msg),
             "%s: fix %s (chain/kelvinvoigt) on the core comes before fix %s: its sections would miss the torques "
             "this fix adds to the core nodes: define fix %s before fix %s",
             STYLE, other->id, id, id, other->id);
    error->all(FLERR, msg);
  }
}

// The pair style must not also push beads off the node spheres: no bead-core pair
// in its neighbour list (neigh_modify exclude type / group). Checked on the list
// of the first setup: pairs within the neighbour cutoff.
void FixCoreContact::check_pair_exclusion() {
  Pair *pair = force->pair;
  if (!pair || !pair->list) return;
  NeighList *list = pair->list;
  const int *mask = atom->mask;
  int bad = 0, bead_type = 0, core_type_seen = 0;
  for (int ii = 0; ii < list->inum; ++ii) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < list->numneigh[i]; ++jj) {
      const int j = jlist[jj] & NEIGHMASK;
      const bool ib = mask[i] & groupbit, ic = mask[i] & core_bit, jb = mask[j] & groupbit, jc = mask[j] & core_bit;
      if ((ib && jc) || (ic && jb)) {
        ++bad;
        bead_type = ib ? atom->type[i] : atom->type[j];
        core_type_seen = ic ? atom->type[i] : atom->type[j];
      }
    }
  }
  int local[3] = {bad, bead_type, core_type_seen}, total[3];
  MPI_Allreduce(local, total, 3, MPI_INT, MPI_MAX, world);
  if (total[0]) {
    char msg[512];
    snprintf(msg, sizeof(msg),
             "%s: the pair style also sees bead-core pairs (bead type %d, core type %d): beads would touch the "
             "node spheres too; exclude them with 'neigh_modify exclude type %d %d' or 'neigh_modify exclude "
             "group %s %s'",
             STYLE, total[1], total[2], total[2], total[1], core_name.c_str(), group->names[igroup]);
    error->all(FLERR, msg);
  }
}

void FixCoreContact::setup(int vflag) {
  grid_built = false;  // atoms may have been moved between runs
  check_pair_exclusion();
  setting_up = true;
  post_force(vflag);
  setting_up = false;
}

// Positions, velocities and spins of every core node on every rank (owners contribute, one sum;
// on one rank every node is its own: copied). Each rank finds its own nodes through the atom
// map (O(n); it holds the owned copy of an ID), else by a scan of its owned atoms.
void FixCoreContact::gather_core() {
  const int n = (int)chain.size();
  double **x = atom->x, **v = atom->v, **omega = atom->omega;
  const int *mask = atom->mask;
  core_local.assign(n, -1);
  if (atom->map_style) {
    for (int k = 0; k < n; ++k) {
      const int i = atom->map(chain[k]);
      if (i >= 0 && i < atom->nlocal && (mask[i] & core_bit)) core_local[k] = i;
    }
  } else {
    for (int i = 0; i < atom->nlocal; ++i) {
      if (!(mask[i] & core_bit)) continue;
      const int k = (int)(std::lower_bound(chain.begin(), chain.end(), atom->tag[i]) - chain.begin());
      if (k < n && chain[k] == atom->tag[i]) core_local[k] = i;  // else counted as missing below
    }
  }
  grid_current = false;
  if (comm->nprocs == 1) {
    for (int k = 0; k < n; ++k) {
      const int i = core_local[k];
      if (i < 0) {
        core_lost(k, 0.0);
        continue;
      }
      for (int m = 0; m < 3; ++m) {
        core_x[3 * k + m] = x[i][m];
        core_v[3 * k + m] = v[i][m];
        core_w[3 * k + m] = omega[i][m];
      }
    }
    return;
  }
  gather_mine.assign(10 * n, 0.0);
  gather_all.resize(10 * n);
  for (int k = 0; k < n; ++k) {
    const int i = core_local[k];
    if (i < 0) continue;
    for (int m = 0; m < 3; ++m) {
      gather_mine[3 * k + m] = x[i][m];
      gather_mine[3 * n + 3 * k + m] = v[i][m];
      gather_mine[6 * n + 3 * k + m] = omega[i][m];
    }
    gather_mine[9 * n + k] = 1.0;
  }
  MPI_Allreduce(&gather_mine[0], &gather_all[0], 10 * n, MPI_DOUBLE, MPI_SUM, world);
  for (int k = 0; k < n; ++k)
    if (gather_all[9 * n + k] != 1.0) core_lost(k, gather_all[9 * n + k]);
  std::copy(gather_all.begin(), gather_all.begin() + 3 * n, core_x.begin());
  std::copy(gather_all.begin() + 3 * n, gather_all.begin() + 6 * n, core_v.begin());
  std::copy(gather_all.begin() + 6 * n, gather_all.begin() + 9 * n, core_w.begin());
}

// A core node no rank owns (owners 0) or several do: the axis is broken.
void FixCoreContact::core_lost(int k, double owners) {
  char msg[256];
  snprintf(msg, sizeof(msg), "%s: core atom ID %d is %s", STYLE, chain[k],
           owners == 0.0 ? "lost (the core's axis is broken)" : "owned twice");
  error->all(FLERR, msg);
}

// The own grid at this step's core_x, for the beads the membrane's result does not serve.
// Binning the segments costs ~30x refreshing them: bin with a margin and again only once
// the polyline has drifted by more than it (segment_grid.h, refresh(); the 1e-9 keeps the
// bound strict against the cell arithmetic's round-off).
void FixCoreContact::update_grid() {
  const double reach = radius_c + bead_rmax;
  if (!grid_built || grid.refresh(&core_x[0]) > (GRID_MARGIN - 1e-9) * reach) {
    grid.build(&core_x[0], (int)chain.size(), (1.0 + GRID_MARGIN) * reach);
    grid_built = true;
  }
  grid_current = true;
}

void FixCoreContact::post_force(int) {
  gather_core();
  const int n = (int)chain.size();
  std::fill(react.begin(), react.end(), 0.0);
  // Set-up forces leave the springs as they are (whatever update->setupflag says: fix
  // restart/verlet lowers it for the pair's history, whose restart copy predates the step's
  // growth; this fix's copy is written after it).
  const bool grow = !setting_up && !update->setupflag;
  const bool hooke = law == LAW_HOOKE;
  if (hooke && history) grow ? touch_beads<true, true, true>() : touch_beads<true, true, false>();
  else if (hooke) grow ? touch_beads<true, false, true>() : touch_beads<true, false, false>();
  else if (history) grow ? touch_beads<false, true, true>() : touch_beads<false, true, false>();
  else grow ? touch_beads<false, false, true>() : touch_beads<false, false, false>();

  if (comm->nprocs == 1) react_total.swap(react);  // this rank's sums are the totals (react: zeroed next step)
  else MPI_Allreduce(&react[0], &react_total[0], 6 * n, MPI_DOUBLE, MPI_SUM, world);
  double **f = atom->f, **torque = atom->torque;
  for (int k = 0; k < n; ++k) {  // this step's owners (gather_core)
    const int i = core_local[k];
    if (i < 0) continue;
    for (int m = 0; m < 3; ++m) {
      f[i][m] += react_total[6 * k + m];
      torque[i][m] += react_total[6 * k + 3 + m];
    }
  }
  accum_summed = 0;
}

// Every owned bead's contact with the core surface: forces and torques on the bead, reactions per
// node into react, the step's sums into accum_local and dissipated. One copy per law (HOOKE:
// hooke/stiffness, else hertz), tangential model (HISTORY) and GROW (springs advanced: a step,
// not a set-up): the flags are fixed for a run, and a loop without their branches keeps more of
// the contact's values in registers (5 % fewer instructions). GCC's basic-block (SLP) vectoriser
// packs pairs of the x, y, z components here and pays for it in shuffles and spills: measured
// (callgrind, the membrane probe), the loop takes a third more instructions with it than without.
// Same operations either way (no reassociation).
template <bool HOOKE, bool HISTORY, bool GROW>
#if defined(__GNUC__) && !defined(__clang__)
__attribute__((optimize("no-tree-slp-vectorize")))
#endif
void FixCoreContact::touch_beads() {
  double **x = atom->x, **v = atom->v, **f = atom->f, **omega = atom->omega, **torque = atom->torque;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *mask = atom->mask, *type = atom->type;
  const int nlocal = atom->nlocal, w = ntypes_mat + 1;
  const bool update_history = GROW;
  const double dt = update->dt;
  double energy = 0.0, contacts = 0.0, max_ratio = 0.0, fn_sum = 0.0, diss = 0.0;
  // the membrane's nearest segments of this very evaluation (file comment), or none
  const FixVacuumMembrane::NearestOfStep *shared = membrane ? membrane->nearest_of_step() : NULL;
  if (shared && !shared->valid_for(update->ntimestep, neighbor->ncalls, nlocal, atom->x)) shared = NULL;
  const int shared_bit = shared ? membrane->groupbit : 0;
  const int *sh_k = shared ? shared->k.data() : NULL;
  const double *sh_t = shared ? shared->t.data() : NULL, *sh_d2 = shared ? shared->d2.data() : NULL;
  const double *sh_d = shared ? shared->d.data() : NULL, *sh_dx = shared ? shared->dx.data() : NULL;
  // the step's invariants in locals (the force stores could alias members)
  const double rc = radius_c;
  const double *cx = core_x.data(), *cvel = core_v.data(), *cspin = core_w.data(), *cinvm = core_inv_mass.data();
  const int *ctype = core_type.data();
  const double *law_of = m_law.data();
  double *rx = react.data();
  const bool hooke = HOOKE, with_history = HISTORY;
  const int groupbit_ = groupbit;

  for (int i = 0; i < nlocal; ++i) {
    if (!(mask[i] & groupbit_)) continue;
    double *h = hist[i];
    const double *xi = x[i], *vi = v[i], *oi = omega[i];
    double *fi = f[i], *tqi = torque[i];
    const double r = radius[i];
    int k;
    double s;
    const double reach = rc + r;
    double d2, d;  // d2 -1: farther than R_C + r from every segment
    double nrm[3];
    if (mask[i] & shared_bit) {  // the membrane's d and x - q: the same operations on the same numbers
      k = sh_k[i];
      s = sh_t[i];
      d2 = sh_d2[i] < reach * reach ? sh_d2[i] : -1.0;
      if (d2 <= 0.0) {
        for (int m = 0; m < NHIST; ++m) h[m] = 0.0;  // out of contact: the spring is released
        continue;
      }
      d = sh_d[i];
      const double inv_d = 1.0 / d;
      EACH_COMPONENT(m) nrm[m] = sh_dx[3 * i + m] * inv_d;
    } else {
      if (!grid_current) update_grid();
      d2 = grid.nearest_within(xi, reach, k, s);
      if (d2 <= 0.0) {
        for (int m = 0; m < NHIST; ++m) h[m] = 0.0;  // out of contact: the spring is released
        continue;
      }
      d = std::sqrt(d2);
      const double *xa = cx + 3 * k, *xb = xa + 3;
      const double inv_d = 1.0 / d;
      EACH_COMPONENT(m) nrm[m] = (xi[m] - (xa[m] + s * (xb[m] - xa[m]))) * inv_d;
    }
    const double delta = reach - d;
    const double wa = 1.0 - s, wb = s;
    const double cb = r - 0.5 * delta, cc = rc - 0.5 * delta;  // lever arms of bead and core
    double vq[3], wq[3], wbn[3], wqn[3], vrel[3];
    EACH_COMPONENT(m) {
      vq[m] = wa * cvel[3 * k + m] + wb * cvel[3 * k + 3 + m];
      wq[m] = wa * cspin[3 * k + m] + wb * cspin[3 * k + 3 + m];
    }
    cross3(oi, nrm, wbn);
    cross3(wq, nrm, wqn);
    EACH_COMPONENT(m) vrel[m] = vi[m] - vq[m] - cb * wbn[m] - cc * wqn[m];
    const double vn = dot3(vrel, nrm);
    double vt[3];
    EACH_COMPONENT(m) vt[m] = vrel[m] - vn * nrm[m];

    const int ti = type[i], tj = ctype[s < 0.5 ? k : k + 1];
    const double *pair = law_of + PAIR_SIZE * (ti * w + tj);
    double kn, kt, gn, gt, un;
    const double mu = pair[PAIR_MU];
    if (hooke) {
      kn = pair[PAIR_KN];
      kt = pair[PAIR_KT];
      gn = pair[PAIR_GN];
      gt = pair[PAIR_GT];
      un = 0.5 * kn * delta * delta;
    } else {
      const double r1 = r * rc / (r + rc);  // 1/R' = 1/r + 1/R_C; R'' = r
      const double sq = std::sqrt(std::sqrt(r1 * r) * delta);  // sqrt(R_e delta)
      const double inv_mq = wa * wa * cinvm[k] + wb * wb * cinvm[k + 1];
      const double meff = 1.0 / (1.0 / rmass[i] + inv_mq);
      kn = 4.0 / 3.0 * pair[PAIR_Y] * sq;
      kt = 8.0 * pair[PAIR_G] * sq;
      const double Sn = 2.0 * pair[PAIR_Y] * sq;
      gn = -2.0 * SQRT_5_6 * pair[PAIR_BETA] * std::sqrt(Sn * meff);
      gt = -2.0 * SQRT_5_6 * pair[PAIR_BETA] * std::sqrt(kt * meff);
      un = 0.4 * kn * delta * delta;  // integral of 4/3 Y* sqrt(R_e) delta^1.5 = 8/15 Y* sqrt(R_e) delta^2.5
    }
    const double Fn = kn * delta - gn * vn;
    const double cap = mu * std::fabs(Fn);
    double Ft[3] = {0.0, 0.0, 0.0};
    double ut = 0.0, dut = 0.0;
    if (with_history) {
      double xi[3] = {h[0], h[1], h[2]};
      if (h[6] == 0.0 || !turn_with_normal(xi, &h[3], nrm)) xi[0] = xi[1] = xi[2] = 0.0;
      const double xin = dot3(xi, nrm);  // round-off only: keep xi in the tangent plane
      EACH_COMPONENT(m) xi[m] -= xin * nrm[m];
      const double u_old = 0.5 * kt * dot3(xi, xi);
      if (update_history)
        EACH_COMPONENT(m) xi[m] += vt[m] * dt;
      EACH_COMPONENT(m) Ft[m] = -kt * xi[m] - gt * vt[m];
      const double ftmag = std::sqrt(dot3(Ft, Ft));
      if (ftmag > cap) {
        const double scale = ftmag > 0.0 ? cap / ftmag : 0.0;
        EACH_COMPONENT(m) {
          Ft[m] *= scale;
          xi[m] = kt > 0.0 ? -(Ft[m] + gt * vt[m]) / kt : 0.0;  // the spring that, with the dashpot, gives the cap
        }
      }
      ut = 0.5 * kt * dot3(xi, xi);
      dut = ut - u_old;
      if (update_history) {
        EACH_COMPONENT(m) {
          h[m] = xi[m];
          h[3 + m] = nrm[m];
        }
        h[6] = 1.0;
      }
    } else {
      EACH_COMPONENT(m) Ft[m] = -gt * vt[m];
      const double ftmag = std::sqrt(dot3(Ft, Ft));
      if (ftmag > cap) {
        const double scale = ftmag > 0.0 ? cap / ftmag : 0.0;
        EACH_COMPONENT(m) Ft[m] *= scale;
      }
    }

    // bead: F and -(r - delta/2) n x F_t; core: -F by the lever rule, -(R_C - delta/2) n x F_t by the same weights
    double nxft[3];
    cross3(nrm, Ft, nxft);
    double *ra = rx + 6 * k, *rb = rx + 6 * (k + 1);
    EACH_COMPONENT(m) {
      const double F = Fn * nrm[m] + Ft[m];
      fi[m] += F;
      tqi[m] -= cb * nxft[m];
      ra[m] -= wa * F;
      rb[m] -= wb * F;
      ra[3 + m] -= wa * cc * nxft[m];
      rb[3 + m] -= wb * cc * nxft[m];
    }
    if (update_history) diss += dt * (gn * vn * vn - dot3(Ft, vt)) - dut;
    energy += un + ut;
    contacts += 1.0;
    fn_sum += Fn;
    max_ratio = std::max(max_ratio, delta / r);
  }

  dissipated += diss;
  accum_local[0] = energy;
  accum_local[1] = contacts;
  accum_local[2] = max_ratio;
  accum_local[3] = fn_sum;
}

double FixCoreContact::compute_scalar() { return compute_vector(-1); }

// index -1: elastic energy; 0: contacts; 1: max delta / r; 2: dissipated energy; 3: normal force sum.
double FixCoreContact::compute_vector(int idx) {
  if (!accum_summed) {
    double sums[4] = {accum_local[0], accum_local[1], accum_local[3], dissipated}, out[4];
    MPI_Allreduce(sums, out, 4, MPI_DOUBLE, MPI_SUM, world);
    MPI_Allreduce(&accum_local[2], &accum_total[2], 1, MPI_DOUBLE, MPI_MAX, world);
    accum_total[0] = out[0];
    accum_total[1] = out[1];
    accum_total[3] = out[2];
    diss_total = out[3];
    accum_summed = 1;
  }
  switch (idx) {
    case -1: return accum_total[0];
    case 0: return accum_total[1];
    case 1: return accum_total[2];
    case 2: return diss_total;
    default: return accum_total[3];
  }
}

void FixCoreContact::grow_arrays(int nmax) { memory->grow(hist, nmax, NHIST, "core/contact:hist"); }

void FixCoreContact::copy_arrays(int i, int j, int) {
  for (int m = 0; m < NHIST; ++m) hist[j][m] = hist[i][m];
}

int FixCoreContact::pack_exchange(int i, double *buf) {
  for (int m = 0; m < NHIST; ++m) buf[m] = hist[i][m];
  return NHIST;
}

int FixCoreContact::unpack_exchange(int nlocal, double *buf) {
  for (int m = 0; m < NHIST; ++m) hist[nlocal][m] = buf[m];
  return NHIST;
}

double FixCoreContact::memory_usage() { return (double)NHIST * atom->nmax * sizeof(double); }

// Restart files: every bead's spring (xi, its normal, in contact) and the dissipated energy, so a
// resumed run continues the contacts as they were. A restart written at the end of step S holds
// the springs after step S's growth; the set-up of the resumed run evaluates them without growing
// them (the set-up never does), which with fix restart/verlet's half-step velocities repeats
// step S's force. Global: [0] dissipated energy (J, all ranks summed).
void FixCoreContact::write_restart(FILE *fp) {
  double total = 0.0;
  MPI_Allreduce(&dissipated, &total, 1, MPI_DOUBLE, MPI_SUM, world);
  if (comm->me == 0) {
    const int size = (int)sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(&total, sizeof(double), 1, fp);
  }
}

void FixCoreContact::restart(char *buf) {
  double total;
  memcpy(&total, buf, sizeof(double));
  dissipated = comm->me == 0 ? total : 0.0;  // per-rank accumulators are summed for output
}

int FixCoreContact::pack_restart(int i, double *buf) {
  buf[0] = NHIST + 1;  // values of this fix, the count included (LIGGGHTS skips by it)
  for (int m = 0; m < NHIST; ++m) buf[1 + m] = hist[i][m];
  return NHIST + 1;
}

void FixCoreContact::unpack_restart(int nlocal, int nth) {
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; ++k) m += static_cast<int>(extra[nlocal][m]);
  for (int j = 0; j < NHIST; ++j) hist[nlocal][j] = extra[nlocal][m + 1 + j];
}

int FixCoreContact::size_restart(int) { return NHIST + 1; }

int FixCoreContact::maxsize_restart() { return NHIST + 1; }
