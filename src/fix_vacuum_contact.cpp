/* fix vacuum/contact: vacuum-scaled normal stiffness of granular contacts.

   Physics (docs/model.md, "Contacts", "Vacuum level"): a contact involving the
   group has normal stiffness k(v) = kbase (1 + gain v), a linear dashpot, and
   a viscous tangential force capped by Coulomb friction on the FULL (scaled)
   normal force -- the cap is what makes jamming stiffen.

   How: LIGGGHTS 3.8 cannot take new contact models against Debian's headers,
   so `pair gran model hooke/stiffness tangential no_history` computes every
   contact with kn = kbase and this fix, in post_force, adds the exact
   difference between the scaled and the base contact law for each contact
   that involves the group:
     normal      dF_n = kbase gain v_ij delta           (along n, on i; minus on j)
     tangential  dF_t = -(g_full - g_base) v_tr,  g = min(gamma_t, mu |F_n| / |v_tr|)
     torques     -c_i n x dF_t on i, -c_j n x dF_t on j  (c = r - delta/2, as the pair)
   with the pair's own kinematics (surface_model_default.h, tangential_model_
   no_history.h of LIGGGHTS 3.8), so pair + fix equals the scaled law to
   round-off and Newton's third law holds pair by pair.

   Levels: zone 0 is the default level; zone z >= 1 is the z-th `region`
   keyword (the last matching region wins). Each owned group atom carries its
   zone (decided once at the first setup for `tag static`, every step for
   `tag dynamic`); its level is the zone's value, which may be a variable.
   Ghost atoms receive levels by forward communication. */

#include "fix_vacuum_contact.h"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_args.h"
#include "fix_common.h"
#include "fix_property_global.h"
#include "force.h"
#include "input.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neigh_request.h"
#include "neighbor.h"
#include "pair_gran.h"
#include "restart_blob.h"
#include "region.h"
#include "timestep_check.h"
#include "update.h"
#include "variable.h"
#include "vacuum_zones.h"
#include "vec3.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
const char *STYLE = "Fix vacuum/contact";
// Default fraction of the critical time step a run may use. The critical step
// is that of one isolated contact; a bead with z contacts vibrates up to
// ~sqrt(z) faster, so half the single-contact limit leaves room for a few.
const double DEFAULT_SAFETY = 0.5;
const double NO_LEVEL = 0.0;  // a new atom's zone and level
const int RESTART_VERSION = 1;  // [0] zones assigned
}  // namespace

FixVacuumContact::FixVacuumContact(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), kbase(-1.0), gain(-1.0), safety(DEFAULT_SAFETY), refuse(true), mix(MIX_MAX),
      zones(lmp, STYLE), zones_assigned(false), levels_vary(false), levels_stale(1), pairs_stale(1),
      zone(lmp, "zone", 1, &NO_LEVEL, true, false), level(lmp, "level", 1, &NO_LEVEL, false, true), list(NULL),
      kn(NULL), gamman(NULL), gammat(NULL), mu(NULL), ntypes_props(0), outputs_summed(0) {
  parse(narg, arg);
  if (!atom->sphere_flag) error->all(FLERR, "Fix vacuum/contact: needs atom_style sphere");

  const int extensive[3] = {1, 0, 0};
  jamrod::set_global_outputs(this, 1, 3, extensive);
  peratom_flag = 1;
  size_peratom_cols = 0;
  peratom_freq = 1;
  restart_global = 1;  // whether the zones were assigned; the zones: their fix property/atom
  levels_local.sum = 0.0;
  levels_local.count = 0;
  contacts_local.energy = contacts_local.contacts = contacts_local.max_overlap = 0.0;
  outputs.energy = outputs.contacts = outputs.mean_level = outputs.max_overlap = 0.0;
}

void FixVacuumContact::parse(int narg, char **arg) {
  jamrod::FixArgs args(lmp, STYLE, narg, arg);
  while (args.more()) {
    if (const int used = zones.parse(narg, arg, args.position())) {  // level, region REG level V, tag
      args.skip(used);
    } else if (args.is("kbase")) {
      kbase = args.non_negative("base normal stiffness, N/m");
    } else if (args.is("gain")) {
      gain = args.non_negative("dimensionless vacuum gain");
    } else if (args.is("safety")) {
      safety = args.fraction("fraction of the critical time step");
    } else if (args.is("mix")) {
      const int m = args.choice("max", "mean", "min");
      mix = m == 0 ? MIX_MAX : m == 1 ? MIX_MEAN : MIX_MIN;
    } else if (args.is("check")) {
      // check no: stability experiments only (tests/test_stability.py) -- the
      // critical step is still computed and written to the log, not enforced.
      refuse = args.choice("yes", "no") == 0;
    } else {
      args.unknown("kbase, gain, level, region, mix, tag, safety, check");
    }
  }
  args.require(kbase >= 0.0, "kbase", "base normal stiffness, N/m");
  args.require(gain >= 0.0, "gain", "dimensionless vacuum gain");
  args.require(zones.has_default(), "level", "default vacuum level, 0..1");
}

FixVacuumContact::~FixVacuumContact() {
  memory->destroy(kn);
  memory->destroy(gamman);
  memory->destroy(gammat);
  memory->destroy(mu);
}

int FixVacuumContact::setmask() { return POST_FORCE; }

void FixVacuumContact::post_create() { jamrod::PerAtomState::attach(this, &zone, &level); }

void FixVacuumContact::pre_delete(bool unfixflag) { jamrod::PerAtomState::detach(unfixflag, &zone, &level); }

void FixVacuumContact::init() {
  if (force->newton_pair)
    error->all(FLERR, "Fix vacuum/contact: needs 'newton off' (it adds forces to owned atoms only)");
  if (!comm->ghost_velocity)
    error->all(FLERR, "Fix vacuum/contact: needs ghost velocities ('communicate single vel yes')");
  PairGran *pair = force->pair ? dynamic_cast<PairGran *>(force->pair) : NULL;
  if (!pair)
    error->all(FLERR, "Fix vacuum/contact: needs pair_style gran model hooke/stiffness tangential no_history "
                      "absolute_damping on");
  if (!pair->contact_match("normal", "hooke/stiffness") || !pair->contact_match("tangential", "no_history") ||
      !pair->contact_match("cohesion", "off") || !pair->contact_match("rolling_friction", "off"))
    error->all(FLERR, "Fix vacuum/contact: the pair must be 'pair_style gran model hooke/stiffness tangential "
                      "no_history' (no cohesion, no rolling friction) with absolute_damping on");
  zones.init();
  read_pair_properties();
  check_stability();
  levels_vary = zones.varies();
  levels_stale = 1;
  pairs_stale = 1;

  jamrod::request_granular_list(neighbor, this);
}

void FixVacuumContact::init_list(int, NeighList *ptr) { list = ptr; }

// The neighbour pairs that involve the group, flattened once per re-neighbouring:
// the per-step loop then streams over them without the list's per-atom indirection.
void FixVacuumContact::refresh_pairs() {
  if (neighbor->ago != 0 && !pairs_stale) return;
  pairs.clear();
  const int *mask = atom->mask;
  const int inum = list->inum;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  for (int ii = 0; ii < inum; ++ii) {
    const int i = ilist[ii];
    const bool in_i = mask[i] & groupbit;
    const int *jlist = firstneigh[i];
    for (int jj = 0; jj < numneigh[i]; ++jj) {
      const int j = jlist[jj] & NEIGHMASK;
      if (in_i || (mask[j] & groupbit)) {
        const PairRef pr = {i, j};
        pairs.push_back(pr);
      }
    }
  }
  pairs_stale = 0;
}

// The pair's coefficients, per type pair, read from the same property/global
// fixes the pair reads: one source of truth. kn must equal kbase wherever a
// group type is involved (else the "base" contact would not be k(0)).
void FixVacuumContact::read_pair_properties() {
  char msg[512];
  const int nt = atom->ntypes;
  const char *names[4] = {"kn", "gamman_abs", "gammat_abs", "coefficientFriction"};
  double ***targets[4] = {&kn, &gamman, &gammat, &mu};
  for (int p = 0; p < 4; ++p) {
    FixPropertyGlobal *prop = static_cast<FixPropertyGlobal *>(
        modify->find_fix_property(names[p], "property/global", "peratomtypepair", 0, 0, STYLE, false));
    if (!prop) {
      snprintf(msg, sizeof(msg),
               "%s: no 'fix property/global %s peratomtypepair' found (hooke/stiffness with absolute_damping on "
               "reads kn, kt, gamman_abs, gammat_abs, coefficientFriction)",
               STYLE, names[p]);
      error->all(FLERR, msg);
    }
    if (prop->size_array_rows < nt || prop->size_array_cols < nt) {
      snprintf(msg, sizeof(msg), "%s: property %s has %d x %d values, %d atom types need %d x %d", STYLE,
               names[p], prop->size_array_rows, prop->size_array_cols, nt, nt, nt);
      error->all(FLERR, msg);
    }
    memory->destroy(*targets[p]);
    memory->create(*targets[p], nt + 1, nt + 1, "vacuum/contact:property");
    for (int i = 1; i <= nt; ++i)
      for (int j = 1; j <= nt; ++j) (*targets[p])[i][j] = prop->compute_array(i - 1, j - 1);
  }
  ntypes_props = nt;
  // kn is in pressure units in LIGGGHTS; convert like the pair does.
  for (int i = 1; i <= nt; ++i)
    for (int j = 1; j <= nt; ++j) kn[i][j] /= force->nktv2p;

  // Types the group holds, and types any atom holds: kn is checked (and the
  // damping for the stability limit taken) over contacts that can exist, so
  // a wall-only material type may have its own stiffness.
  std::vector<int> mine(2 * (nt + 1), 0), seen(2 * (nt + 1), 0);
  for (int i = 0; i < atom->nlocal; ++i) {
    mine[atom->type[i]] = 1;
    if (atom->mask[i] & groupbit) mine[nt + 1 + atom->type[i]] = 1;
  }
  MPI_Allreduce(&mine[0], &seen[0], 2 * (nt + 1), MPI_INT, MPI_MAX, world);
  type_present.assign(seen.begin(), seen.begin() + nt + 1);
  group_type.assign(seen.begin() + nt + 1, seen.end());
  for (int ti = 1; ti <= nt; ++ti) {
    if (!group_type[ti]) continue;
    for (int tj = 1; tj <= nt; ++tj)
      if (type_present[tj] && std::fabs(kn[ti][tj] - kbase) > 1e-12 * std::max(kbase, 1.0)) {
        snprintf(msg, sizeof(msg),
                 "%s: kbase is %g N/m but the pair's kn for types %d-%d is %g: set kn of the group's types to "
                 "kbase (one source of truth)",
                 STYLE, kbase, ti, tj, kn[ti][tj]);
        error->all(FLERR, msg);
      }
  }
}

// Critical time step of the stiffest contact (docs/model.md, "Critical time step"):
// the spring k(v_max) with the largest dashpot c on m* of the two lightest group atoms.
// A level given by a variable may reach 1 during the run: it counts as 1.
void FixVacuumContact::check_stability() {
  const double vmax = zones.max_level();
  const double kmax = kbase * (1.0 + gain * vmax);
  if (kmax <= 0.0 || !atom->rmass_flag) return;

  // The two lightest masses of the group (all ranks).
  double two[2] = {1e300, 1e300};
  for (int i = 0; i < atom->nlocal; ++i) {
    if (!(atom->mask[i] & groupbit)) continue;
    const double m = atom->rmass[i];
    if (m < two[0]) { two[1] = two[0]; two[0] = m; }
    else if (m < two[1]) two[1] = m;
  }
  std::vector<double> all(2 * comm->nprocs);
  MPI_Allgather(two, 2, MPI_DOUBLE, &all[0], 2, MPI_DOUBLE, world);
  std::sort(all.begin(), all.end());
  if (all[0] >= 1e300) return;  // empty group: nothing to scale
  // A lone group atom meets something else: at worst an equal partner.
  const double m1 = all[0], m2 = all[1] < 1e300 ? all[1] : all[0];
  const double meff = m1 * m2 / (m1 + m2);

  double cmax = 0.0;
  for (int i = 1; i <= ntypes_props; ++i)
    for (int j = 1; j <= ntypes_props; ++j)
      if (group_type[i] && type_present[j]) cmax = std::max(cmax, gamman[i][j]);
  const jamrod::SpringMode mode = jamrod::spring_mode(kmax, cmax, meff);
  char msg[512];
  if (!refuse) {
    snprintf(msg, sizeof(msg),
             "%s: check no: critical step %g s of the stiffest contact (k = %g N/m at level %g, m* = %g kg, "
             "damping ratio %g), time step %g s = %g of it, not refused\n",
             STYLE, mode.dt_crit, kmax, vmax, meff, mode.zeta, update->dt, update->dt / mode.dt_crit);
    if (comm->me == 0) {
      if (screen) fputs(msg, screen);
      if (logfile) fputs(msg, logfile);
    }
    return;
  }
  snprintf(msg, sizeof(msg), "the stiffest contact (k = %g N/m at level %g, m* = %g kg, damping ratio %g)", kmax,
           vmax, meff, mode.zeta);
  jamrod::refuse_time_step(error, STYLE, update->dt, safety, mode.dt_crit, msg, "raise 'safety'");
}

void FixVacuumContact::setup(int vflag) {
  if (!zones_assigned) {
    zones.assign(zone.vector(), groupbit);
    zones_assigned = true;
  }
  post_force(vflag);
}

void FixVacuumContact::update_levels() {
  zones.evaluate();
  if (zones.dynamic()) zones.prematch();

  const int nlocal = atom->nlocal;
  int *mask = atom->mask;
  double *zone_of = zone.vector(), *level_of = level.vector();
  double sum = 0.0;
  int count = 0;
  for (int i = 0; i < nlocal; ++i) {
    if (!(mask[i] & groupbit)) { level_of[i] = 0.0; continue; }
    if (zones.dynamic()) zone_of[i] = zones.zone_of(atom->x[i]);
    level_of[i] = zones.level((int)zone_of[i]);
    sum += level_of[i];
    ++count;
  }
  levels_local.sum = sum;
  levels_local.count = count;
  level.forward_comm();
}

// Level of a contact between two group atoms, by the `mix` rule.
inline double FixVacuumContact::mixed(double li, double lj) const {
  if (mix == MIX_MAX) return std::max(li, lj);
  if (mix == MIX_MIN) return std::min(li, lj);
  return 0.5 * (li + lj);
}

// One step: this step's levels, the pairs touching the group, then each contact's
// correction to the scaled law with its share of the outputs.
void FixVacuumContact::post_force(int) {
  refresh_levels();
  vector_atom = level.vector();  // the per-atom output (the state's array moves when atoms' arrays grow)
  refresh_pairs();
  contacts_local = correct_contacts();
  outputs_summed = 0;
}

// Levels change only through a variable, dynamic tagging, or atoms moving
// between ranks (then ghosts need fresh copies): otherwise they are reused.
void FixVacuumContact::refresh_levels() {
  if (!levels_vary && neighbor->ago != 0 && !levels_stale) return;
  update_levels();
  levels_stale = 0;
}

namespace {
// Tangential correction of one contact (file comment): with the tangential velocity v_tr
// at the contact point and the viscous coefficient gt capped by friction,
// g = min(gamma_t, mu |F_n| / |v_tr|) for the base and the full normal force,
// dF_t = -(g_full - g_base) v_tr. Returns false when both are gamma_t (no correction).
// g is written as the pair writes it (no division at |v_tr| = 0).
inline bool friction_correction(const double *vtr, double gt, double xmu, double fn_base, double fn_full,
                                double *dft) {
  const double vrel = std::sqrt(jamrod::dot3(vtr, vtr));
  const double cap_base = xmu * std::fabs(fn_base), cap_full = xmu * std::fabs(fn_full);
  const double gt_vrel = gt * vrel;
  if (!(cap_base < gt_vrel || cap_full < gt_vrel)) return false;
  const double g_base = cap_base < gt_vrel ? cap_base / vrel : gt;
  const double g_full = cap_full < gt_vrel ? cap_full / vrel : gt;
  const double dg = g_full - g_base;
  for (int m = 0; m < 3; ++m) dft[m] = -dg * vtr[m];
  return true;
}
}  // namespace

// Every contact of a pair touching the group: pair + fix = the scaled law (file comment).
// Forces and torques go to owned atoms (newton off); returns this rank's tally.
FixVacuumContact::ContactTally FixVacuumContact::correct_contacts() {
  // Per-atom arrays are contiguous (memory->create): flat indexing saves a
  // pointer load per neighbour in this loop, which visits every pair the pair
  // style visits.
  const double *x = atom->x[0], *v = atom->v[0], *omega = atom->omega[0];
  double *f = atom->f[0], *torque = atom->torque[0];
  const double *radius = atom->radius;
  const int *type = atom->type, *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double *level_of = level.vector();
  const double dk_per_level = kbase * gain;
  ContactTally tally = {0.0, 0.0, 0.0};

  const int npairs = (int)pairs.size();
  for (int p = 0; p < npairs; ++p) {
    const int i = pairs[p].i, j = pairs[p].j;
    double d[3];
    jamrod::sub3(&x[3 * i], &x[3 * j], d);
    const double rsq = jamrod::dot3(d, d);
    const double radi = radius[i];
    const double radsum = radi + radius[j];
    if (rsq >= radsum * radsum) continue;
    const bool in_i = mask[i] & groupbit, in_j = mask[j] & groupbit;
    const int ti = type[i];
    const double *kn_i = kn[ti], *gn_i = gamman[ti], *gt_i = gammat[ti], *mu_i = mu[ti];

    // Pair kinematics exactly as LIGGGHTS' default surface model: n from j to i,
    // v_r = v_i - v_j, overlap delta = r_i + r_j - |d|, lever arms c = r - delta/2.
    const double r = std::sqrt(rsq), rinv = 1.0 / r;
    const double en[3] = {d[0] * rinv, d[1] * rinv, d[2] * rinv};
    const double deltan = radsum - r;
    double vr[3];
    jamrod::sub3(&v[3 * i], &v[3 * j], vr);
    const double vn = jamrod::dot3(vr, en);
    const int tj = type[j];
    const double vij = !in_j ? level_of[i] : !in_i ? level_of[j] : mixed(level_of[i], level_of[j]);
    const double dk = dk_per_level * vij;

    // Normal: the scaled spring's extra force dk delta along n.
    const double fn_base = kn_i[tj] * deltan - gn_i[tj] * vn;
    const double dfn = dk * deltan;
    const double fn_full = fn_base + dfn;
    double df[3] = {dfn * en[0], dfn * en[1], dfn * en[2]};

    // Tangential: the friction cap on the full normal force, and its torques -c n x dF_t.
    const double cri = radi - 0.5 * deltan, crj = radius[j] - 0.5 * deltan;
    const double gt = gt_i[tj], xmu = mu_i[tj];
    if (gt > 0.0 && xmu > 0.0 && dk > 0.0) {
      const double wr[3] = {(cri * omega[3 * i] + crj * omega[3 * j]) * rinv,
                            (cri * omega[3 * i + 1] + crj * omega[3 * j + 1]) * rinv,
                            (cri * omega[3 * i + 2] + crj * omega[3 * j + 2]) * rinv};
      double wxd[3];
      jamrod::cross3(wr, d, wxd);
      const double vtr[3] = {vr[0] - vn * en[0] - wxd[0], vr[1] - vn * en[1] - wxd[1],
                             vr[2] - vn * en[2] - wxd[2]};
      double dft[3];
      if (friction_correction(vtr, gt, xmu, fn_base, fn_full, dft)) {
        double tor[3];
        jamrod::cross3(en, dft, tor);
        for (int m = 0; m < 3; ++m) {
          df[m] += dft[m];
          torque[3 * i + m] -= cri * tor[m];
        }
        if (j < nlocal)
          for (int m = 0; m < 3; ++m) torque[3 * j + m] -= crj * tor[m];
      }
    }
    for (int m = 0; m < 3; ++m) f[3 * i + m] += df[m];
    if (j < nlocal)
      for (int m = 0; m < 3; ++m) f[3 * j + m] -= df[m];

    // A pair with a ghost partner is seen by both ranks (newton off): count it half.
    const double w = j < nlocal ? 1.0 : 0.5;
    tally.energy += w * 0.5 * (kn_i[tj] + dk) * deltan * deltan;
    tally.contacts += w;
    const double rmin = std::min(radi, radius[j]);
    if (deltan > tally.max_overlap * rmin) tally.max_overlap = deltan / rmin;
  }
  return tally;
}

double FixVacuumContact::compute_scalar() { return compute_vector(-1); }

// index -1: energy; 0: contacts; 1: mean level; 2: max overlap ratio.
double FixVacuumContact::compute_vector(int n) {
  if (!outputs_summed) {
    double sums[2] = {contacts_local.energy, contacts_local.contacts}, out[2];
    MPI_Allreduce(sums, out, 2, MPI_DOUBLE, MPI_SUM, world);
    outputs.energy = out[0];
    outputs.contacts = out[1];
    double lsum = levels_local.sum, ltot = 0.0;
    int cnt = levels_local.count, ctot = 0;
    MPI_Allreduce(&lsum, &ltot, 1, MPI_DOUBLE, MPI_SUM, world);
    MPI_Allreduce(&cnt, &ctot, 1, MPI_INT, MPI_SUM, world);
    outputs.mean_level = ctot ? ltot / ctot : 0.0;
    MPI_Allreduce(&contacts_local.max_overlap, &outputs.max_overlap, 1, MPI_DOUBLE, MPI_MAX, world);
    outputs_summed = 1;
  }
  if (n < 0) return outputs.energy;
  if (n == 0) return outputs.contacts;
  if (n == 1) return outputs.mean_level;
  return outputs.max_overlap;
}

// Restart files: `tag static` decides each atom's zone once, at the first setup, from where it
// is then; a run resumed from a restart file must keep those zones, not decide them again
// from the positions at the restart. Global blob: whether they were assigned; per atom: the zone
// (its fix property/atom).
void FixVacuumContact::write_restart(FILE *fp) {
  jamrod::RestartWriter blob(RESTART_VERSION);
  blob.add(zones_assigned ? 1.0 : 0.0);
  blob.write(fp, comm->me);
}

void FixVacuumContact::restart(char *buf) {
  jamrod::RestartReader blob(error, STYLE, buf, RESTART_VERSION, 1);
  zones_assigned = blob.next_flag();
}
