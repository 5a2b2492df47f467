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

   Laws (bead type i, core node type j: the nearer node of the segment; the kernels of
   contact_laws.h, materials from contact_materials.h):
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
   deck (a jamrod::NearestSegmentSource, nearest_segments.h), it has just found every one of its beads' nearest segment in this force
   evaluation (same polyline: both read atom->x in post_force); a bead of its group
   takes that (k, s, d^2) and is in contact when d < R_C + r, the same answer as the
   own query (exact minimum, ties to the lower index, same arithmetic). Its per-atom
   arrays are indexed by local atom index, valid within one force evaluation only: they
   are used only when stamped with this step, this neighbour build, this nlocal and
   this atom->x, and the fix order makes the membrane's post_force run first in every
   evaluation (setup included). Other beads query this fix's own grid.

   Parallel design (as fix vacuum/membrane): the few core nodes' positions,
   velocities and spins are summed onto every rank each step (CoreChain,
   chain_gather.h); each rank computes its owned beads, adds the reactions per
   node, one MPI_Allreduce sums them and each node's owner adds them. A bead's
   spring travels with it: it lives in a fix property/atom (per_atom_state.h). */

#include "fix_core_contact.h"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "atom.h"
#include "comm.h"
#include "contact_laws.h"
#include "domain.h"
#include "error.h"
#include "fix_args.h"
#include "fix_common.h"
#include "force.h"
#include "group.h"
#include "modify.h"
#include "nearest_segments.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"
#include "restart_blob.h"
#include "timestep_check.h"
#include "update.h"
#include "vec3.h"

using namespace LAMMPS_NS;
using namespace FixConst;
using jamrod::cross3;
using jamrod::dot3;

namespace {
const char *STYLE = "Fix core/contact";
// per bead: spring xi (3), the normal it lies in (3), in contact (1); all 0 for a new bead
const int NHIST = 7, XI = 0, NORMAL = 3, TOUCHING = 6;
const double NO_SPRING[NHIST] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
const int RESTART_VERSION = 1;  // [0] dissipated energy (J, all ranks summed)
// Fraction of the critical step of a hooke/stiffness contact a run may use (as the other fixes).
const double SAFETY = 0.5;
// Drift of the core polyline (fraction of the contact reach R_C + r_max) before its segments are binned again.
const double GRID_MARGIN = 0.25;
}  // namespace

// The step's core state and shared nearest segments, in locals the contact loop keeps in
// registers (the force stores could alias members).
struct FixCoreContact::StepData {
  double **x;                          // the atoms' positions, radii and masks
  const double *radius;
  const int *mask;
  const double *cx, *cv, *cw, *cinvm;  // per node: position, velocity, spin, 1 / mass
  const int *ctype;                    // per node: atom type
  const jamrod::ContactMaterial *mat;  // per (bead type, core type)
  int width;                           // material index ti * width + tj
  double rc, dt;
  int shared_bit;                      // beads the membrane's nearest segments serve (0: none)
  const int *sh_k;
  const double *sh_t, *sh_d2, *sh_d, *sh_dx;
};

// A bead's contact with the capsule surface (file comment): nearest segment k at parameter s,
// unit normal n, lever arms of bead (r - delta/2) and core (R_C - delta/2), tangential relative
// velocity, and the law's geometry (delta, vn, R_e, m*).
struct FixCoreContact::Capsule {
  int k;
  double s, nrm[3], cb, cc, vt[3];
  jamrod::ContactGeometry geom;
};

FixCoreContact::FixCoreContact(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), core_group(-1), core_bit(0), radius_c(-1.0), law(jamrod::LAW_HOOKE), history(true),
      springs(lmp, "springs", NHIST, NO_SPRING, true, false), setting_up(false), core(lmp, STYLE, "the core's axis"),
      grid_built(false), grid_current(false), membrane(NULL), bead_rmax(0.0), bead_mmin(1e300),
      materials(lmp, STYLE), dissipated(0.0), diss_total(0.0), accum_summed(0) {
  parse(narg, arg);
  if (core_group == igroup) error->all(FLERR, "Fix core/contact: the bead group and the core group must differ");
  if (!atom->sphere_flag) error->all(FLERR, "Fix core/contact: needs atom_style sphere");
  if (domain->dimension != 3)
    error->all(FLERR, "Fix core/contact: the core's surface is a 3-D tube: needs dimension 3, the deck has 2");

  const int extensive[4] = {1, 0, 1, 1};
  jamrod::set_global_outputs(this, 1, 4, extensive);
  restart_global = 1;  // the dissipated energy; the springs: their fix property/atom
  for (int m = 0; m < 4; ++m) accum_local[m] = accum_total[m] = 0.0;
}

void FixCoreContact::parse(int narg, char **arg) {
  jamrod::FixArgs args(lmp, STYLE, narg, arg);
  bool have_radius = false;
  while (args.more()) {
    if (args.is("core")) {
      core_group = args.group_index("core");
      core_name = group->names[core_group];
      core_bit = group->bitmask[core_group];
    } else if (args.is("radius")) {
      radius_c = args.positive("core surface radius R_C, m");
      have_radius = true;
    } else if (args.is("law")) {
      law = args.choice("hooke/stiffness", "hertz") == 0 ? jamrod::LAW_HOOKE : jamrod::LAW_HERTZ;
    } else if (args.is("tangential")) {
      history = args.choice("history", "no_history") == 0;
    } else {
      args.unknown("core, radius, law, tangential");
    }
  }
  args.require(core_group >= 0, "core", "group of the core chain");
  args.require(have_radius, "radius", "core surface radius R_C, m");
}

int FixCoreContact::setmask() { return POST_FORCE; }

void FixCoreContact::post_create() { jamrod::PerAtomState::attach(this, &springs, NULL); }

void FixCoreContact::pre_delete(bool unfixflag) { jamrod::PerAtomState::detach(unfixflag, &springs, NULL); }

void FixCoreContact::init() {
  if (force->newton_pair)
    error->all(FLERR, "Fix core/contact: needs 'newton off' (it adds forces to owned atoms only), the deck has "
                      "newton on");
  if (!atom->tag_enable) error->all(FLERR, "Fix core/contact: atoms need IDs (atom_modify id yes)");
  if (!atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "Fix core/contact: needs per-atom mass, omega and torque (atom_style sphere)");
  if (domain->xperiodic || domain->yperiodic || domain->zperiodic)
    error->all(FLERR, "Fix core/contact: needs a non-periodic box (the core polyline is not unwrapped): a periodic "
                      "boundary is given");
  core_group = core.find_group(core_name.c_str());
  core_bit = group->bitmask[core_group];
  if (core.empty()) {
    core.build(core_bit, core_name.c_str(), 2);
    react.assign(6 * core.size(), 0.0);
    react_total.assign(6 * core.size(), 0.0);
  }
  read_static();
  materials.read(law, bead_type_present, core_type_present);
  check_fix_order();
  check_time_step();
  find_membrane();
}

// An earlier fix publishing the nearest segments of the same core group: they serve this fix's
// beads that are also its beads (file comment). A later one runs after this fix: none.
void FixCoreContact::find_membrane() {
  membrane = NULL;
  for (int i = 0; i < modify->nfix && modify->fix[i] != this; ++i) {
    jamrod::NearestSegmentSource *source = dynamic_cast<jamrod::NearestSegmentSource *>(modify->fix[i]);
    if (source && source->nearest_core_group() == core_group) membrane = source;
  }
  if (membrane) membrane->request_nearest();
}

// The groups must not share atoms (counted on this rank: both) and the core group must be the
// chain of the first run (missing: core atoms not in it).
void FixCoreContact::check_groups_apart(int both, int missing) {
  char msg[512];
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
}

// Per node: type and inverse mass; the groups must not share atoms nor types
// (a contact's materials are looked up by the pair of types); largest bead radius.
void FixCoreContact::read_static() {
  char msg[512];
  const int n = core.size(), nt = atom->ntypes;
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
      const int k = core.index_of(atom->tag[i]);
      if (k < 0) {
        ++missing;
        continue;
      }
      mine[k] = atom->type[i];
      mine[n + k] = 1.0 / atom->rmass[i];
    }
  }
  check_groups_apart(both, missing);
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
  if (law != jamrod::LAW_HOOKE || bead_mmin >= 1e300) return;
  double inv_mcore = 0.0;
  for (size_t k = 0; k < core_inv_mass.size(); ++k) inv_mcore = std::max(inv_mcore, core_inv_mass[k]);
  const double meff = 1.0 / (1.0 / bead_mmin + inv_mcore);
  const int w = materials.stride();
  double kmax = 0.0, cmax = 0.0;
  for (int ti = 1; ti < w; ++ti)
    for (int tj = 1; tj < w; ++tj)
      if (bead_type_present[ti] && core_type_present[tj]) {
        kmax = std::max(kmax, materials.of(ti, tj).kn);
        cmax = std::max(cmax, materials.of(ti, tj).gn);
      }
  if (kmax <= 0.0) return;
  const jamrod::SpringMode mode = jamrod::spring_mode(kmax, cmax, meff);
  char what[512];
  snprintf(what, sizeof(what), "the stiffest bead-core contact (kn = %g N/m, m* = %g kg, damping ratio %g)", kmax,
           meff, mode.zeta);
  jamrod::refuse_time_step(error, STYLE, update->dt, SAFETY, mode.dt_crit, what, "a softer bead-core kn");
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
  core.relocate();
  check_pair_exclusion();
  setting_up = true;
  post_force(vflag);
  setting_up = false;
}

// The own grid at this step's core positions, for the beads the membrane's result does not serve.
// Binning the segments costs ~30x refreshing them: bin with a margin and again only once
// the polyline has drifted by more than it (segment_grid.h, refresh(); the 1e-9 keeps the
// bound strict against the cell arithmetic's round-off).
void FixCoreContact::update_grid() {
  const double reach = radius_c + bead_rmax;
  if (!grid_built || grid.refresh(&core.x[0]) > (GRID_MARGIN - 1e-9) * reach) {
    grid.build(&core.x[0], core.size(), (1.0 + GRID_MARGIN) * reach);
    grid_built = true;
  }
  grid_current = true;
}

void FixCoreContact::post_force(int) {
  core.gather(true);
  grid_current = false;
  const int n = core.size();
  std::fill(react.begin(), react.end(), 0.0);
  // Set-up forces leave the springs as they are (whatever update->setupflag says: fix
  // restart/verlet lowers it for the pair's history, whose restart copy predates the step's
  // growth; this fix's copy is written after it).
  const bool grow = !setting_up && !update->setupflag;
  const bool hooke = law == jamrod::LAW_HOOKE;
  if (hooke && history) grow ? touch_beads<true, true, true>() : touch_beads<true, true, false>();
  else if (hooke) grow ? touch_beads<true, false, true>() : touch_beads<true, false, false>();
  else if (history) grow ? touch_beads<false, true, true>() : touch_beads<false, true, false>();
  else grow ? touch_beads<false, false, true>() : touch_beads<false, false, false>();

  if (comm->nprocs == 1) react_total.swap(react);  // this rank's sums are the totals (react: zeroed next step)
  else MPI_Allreduce(&react[0], &react_total[0], 6 * n, MPI_DOUBLE, MPI_SUM, world);
  double **f = atom->f, **torque = atom->torque;
  for (int k = 0; k < n; ++k) {  // this step's owners (core.gather)
    const int i = core.local[k];
    if (i < 0) continue;
    for (int m = 0; m < 3; ++m) {
      f[i][m] += react_total[6 * k + m];
      torque[i][m] += react_total[6 * k + 3 + m];
    }
  }
  accum_summed = 0;
}

// Bead i's nearest point of the core polyline and its contact with the capsule surface (file
// comment): false when it is farther than R_C + r from every segment. The membrane's d and
// x - q where it serves the bead (the same operations on the same numbers), else this fix's grid.
JAMROD_KERNEL bool FixCoreContact::find_contact(int i, const StepData &sd, Capsule &c) {
  const double *xi = sd.x[i];
  const double r = sd.radius[i];
  const double reach = sd.rc + r;
  double d2, d;
  if (sd.mask[i] & sd.shared_bit) {
    c.k = sd.sh_k[i];
    c.s = sd.sh_t[i];
    d2 = sd.sh_d2[i] < reach * reach ? sd.sh_d2[i] : -1.0;
    if (d2 <= 0.0) return false;
    d = sd.sh_d[i];
    const double inv_d = 1.0 / d;
    JAMROD_EACH_COMPONENT(m) c.nrm[m] = sd.sh_dx[3 * i + m] * inv_d;
  } else {
    if (!grid_current) update_grid();
    d2 = grid.nearest_within(xi, reach, c.k, c.s);
    if (d2 <= 0.0) return false;
    d = std::sqrt(d2);
    const double *xa = sd.cx + 3 * c.k, *xb = xa + 3;
    const double inv_d = 1.0 / d;
    JAMROD_EACH_COMPONENT(m) c.nrm[m] = (xi[m] - (xa[m] + c.s * (xb[m] - xa[m]))) * inv_d;
  }
  c.geom.delta = reach - d;
  c.cb = r - 0.5 * c.geom.delta;
  c.cc = sd.rc - 0.5 * c.geom.delta;
  return true;
}

namespace {
// Relative velocity at the contact point p (bead minus core surface, file comment):
// v_rel = v - v_q - (r - delta/2) w x n - (R_C - delta/2) w_q x n, split into vn and vt.
// The core's velocity and spin at q: the lever-rule blend of its nodes' (1 - s, s).
JAMROD_KERNEL void contact_motion(const double *vi, const double *oi, const double *cvel, const double *cspin,
                           FixCoreContact::Capsule &c) {
  const int k = c.k;
  const double wa = 1.0 - c.s, wb = c.s;
  double vq[3], wq[3], wbn[3], wqn[3], vrel[3];
  JAMROD_EACH_COMPONENT(m) {
    vq[m] = wa * cvel[3 * k + m] + wb * cvel[3 * k + 3 + m];
    wq[m] = wa * cspin[3 * k + m] + wb * cspin[3 * k + 3 + m];
  }
  cross3(oi, c.nrm, wbn);
  cross3(wq, c.nrm, wqn);
  JAMROD_EACH_COMPONENT(m) vrel[m] = vi[m] - vq[m] - c.cb * wbn[m] - c.cc * wqn[m];
  c.geom.vn = dot3(vrel, c.nrm);
  JAMROD_EACH_COMPONENT(m) c.vt[m] = vrel[m] - c.geom.vn * c.nrm[m];
}

// Hertz-Mindlin's effective radius and mass of a bead (radius r, mass m) on the capsule (file
// comment): R_e = sqrt(R' R''), 1/R' = 1/r + 1/R_C, R'' = r; m* = 1 / (1/m + (1 - s)^2/m_a + s^2/m_b).
JAMROD_KERNEL void hertz_geometry(double r, double rc, double m, const double *cinvm, FixCoreContact::Capsule &c) {
  const double wa = 1.0 - c.s, wb = c.s;
  const double r1 = r * rc / (r + rc);
  c.geom.r_eff = std::sqrt(r1 * r);
  const double inv_mq = wa * wa * cinvm[c.k] + wb * wb * cinvm[c.k + 1];
  c.geom.m_eff = 1.0 / (1.0 / m + inv_mq);
}

// Bead: F = Fn n + F_t and the torque -(r - delta/2) n x F_t; core: -F on the segment's nodes by
// the lever rule, the couple -(R_C - delta/2) n x F_t by the same weights (into react).
JAMROD_KERNEL void apply_contact(double Fn, const double *Ft, const FixCoreContact::Capsule &c, double *fi, double *tqi,
                          double *react) {
  const double wa = 1.0 - c.s, wb = c.s;
  double nxft[3];
  cross3(c.nrm, Ft, nxft);
  double *ra = react + 6 * c.k, *rb = react + 6 * (c.k + 1);
  JAMROD_EACH_COMPONENT(m) {
    const double F = Fn * c.nrm[m] + Ft[m];
    fi[m] += F;
    tqi[m] -= c.cb * nxft[m];
    ra[m] -= wa * F;
    rb[m] -= wb * F;
    ra[3 + m] -= wa * c.cc * nxft[m];
    rb[3 + m] -= wb * c.cc * nxft[m];
  }
}
}  // namespace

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
  double **v = atom->v, **f = atom->f, **omega = atom->omega, **torque = atom->torque;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *mask = atom->mask, *type = atom->type;
  const int nlocal = atom->nlocal;
  double **spring = springs.array();
  double energy = 0.0, contacts = 0.0, max_ratio = 0.0, fn_sum = 0.0, diss = 0.0;
  // the membrane's nearest segments of this very evaluation (file comment), or none
  const jamrod::NearestOfStep *shared = membrane ? membrane->nearest_of_step() : NULL;
  if (shared && !shared->valid_for(update->ntimestep, neighbor->ncalls, nlocal, atom->x)) shared = NULL;
  const StepData sd = {atom->x, radius, mask, core.x.data(), core.v.data(), core.w.data(), core_inv_mass.data(), core_type.data(),
                       materials.data(), materials.stride(), radius_c, update->dt,
                       shared ? membrane->nearest_bead_bit() : 0, shared ? shared->k.data() : NULL,
                       shared ? shared->t.data() : NULL, shared ? shared->d2.data() : NULL,
                       shared ? shared->d.data() : NULL, shared ? shared->dx.data() : NULL};
  double *rx = react.data();
  const int groupbit_ = groupbit;

  for (int i = 0; i < nlocal; ++i) {
    if (!(mask[i] & groupbit_)) continue;
    double *h = spring[i];
    Capsule c;
    if (!find_contact(i, sd, c)) {
      for (int m = 0; m < NHIST; ++m) h[m] = 0.0;  // out of contact: the spring is released
      continue;
    }
    contact_motion(v[i], omega[i], sd.cv, sd.cw, c);
    const jamrod::ContactMaterial &mat = sd.mat[type[i] * sd.width + sd.ctype[c.s < 0.5 ? c.k : c.k + 1]];
    if (!HOOKE) hertz_geometry(radius[i], sd.rc, rmass[i], sd.cinvm, c);
    const jamrod::ContactCoefficients law_now =
        HOOKE ? jamrod::hooke_law(mat, c.geom.delta) : jamrod::hertz_mindlin_law(mat, c.geom);
    const double Fn = jamrod::normal_force(law_now, c.geom);
    const double cap = jamrod::coulomb_limit(mat.mu, Fn);
    double Ft[3], ut = 0.0, dut = 0.0;
    if (HISTORY) {
      double xi[3] = {h[XI], h[XI + 1], h[XI + 2]};
      jamrod::carry_spring(xi, &h[NORMAL], h[TOUCHING] != 0.0, c.nrm);
      const jamrod::SpringEnergy u = jamrod::tangential_spring(xi, c.vt, law_now.kt, law_now.gt, cap, sd.dt, GROW, Ft);
      ut = u.now;
      dut = u.change;
      if (GROW) {
        JAMROD_EACH_COMPONENT(m) {
          h[XI + m] = xi[m];
          h[NORMAL + m] = c.nrm[m];
        }
        h[TOUCHING] = 1.0;
      }
    } else {
      jamrod::tangential_viscous(c.vt, law_now.gt, cap, Ft);
    }
    apply_contact(Fn, Ft, c, f[i], torque[i], rx);
    if (GROW) diss += sd.dt * (law_now.gn * c.geom.vn * c.geom.vn - dot3(Ft, c.vt)) - dut;
    energy += law_now.normal_energy + ut;
    contacts += 1.0;
    fn_sum += Fn;
    max_ratio = std::max(max_ratio, c.geom.delta / radius[i]);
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

// Restart files: every bead's spring (its fix property/atom) and the dissipated energy, so a
// resumed run continues the contacts as they were. A restart written at the end of step S holds
// the springs after step S's growth; the set-up of the resumed run evaluates them without growing
// them (the set-up never does), which with fix restart/verlet's half-step velocities repeats
// step S's force. Global blob: the dissipated energy (J, all ranks summed).
void FixCoreContact::write_restart(FILE *fp) {
  double total = 0.0;
  MPI_Allreduce(&dissipated, &total, 1, MPI_DOUBLE, MPI_SUM, world);
  jamrod::RestartWriter blob(RESTART_VERSION);
  blob.add(total);
  blob.write(fp, comm->me);
}

void FixCoreContact::restart(char *buf) {
  jamrod::RestartReader blob(error, STYLE, buf, RESTART_VERSION, 1);
  const double total = blob.next();
  dissipated = comm->me == 0 ? total : 0.0;  // per-rank accumulators are summed for output
}
