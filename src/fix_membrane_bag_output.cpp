// fix membrane/bag: its outputs (fix_membrane_bag.h, "Global scalar ... Vector") and its restart state.
#include "fix_membrane_bag.h"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "neighbor.h"
#include "restart_blob.h"
#include "skin_kernels.h"
#include "update.h"
#include "vacuum_zones.h"
#include "vec3.h"

using namespace LAMMPS_NS;
using jamrod::dot3;
using jamrod::sub3;

namespace {
const char *STYLE = "Fix membrane/bag";
// The blob's layout (write_restart): 5 head values, TRI_VALUES per triangle, the rest.
const int RESTART_VERSION = 3;
const int RESTART_HEAD = 5;  // triangles, carried nodes, tag checksum, free-cap mode, bodies
const int TRI_VALUES = 7;    // Dm^-1 (4), A0, zone (2)
}  // namespace

// Sum of f_pressure . v over the owned bag nodes (forces of this step's post_force; atoms migrate
// only at a re-neighbouring, after which post_force, or an earlier read of the outputs, rebuilds
// local_nodes before any power is summed).
double FixMembraneBag::power_at_step() const {
  double **v = atom->v;
  double p = 0.0;
  for (const int i : local_nodes) p += dot3(&fpress[3 * i], v[i]);
  return p;
}

void FixMembraneBag::end_of_step() {
  power_local = power_at_step();
  const double dt = update->dt;
  work_local += dt * power_local;
  pend_local = 0.5 * dt * power_local;  // trapezoid: the last step counts half until the next one
  out_summed = 0;
}

// The skin's elastic energy on the owned triangles (first node owned), W = d.w / 2 (gram_work), for
// this step's positions: on demand (thermo steps), not every step.
void FixMembraneBag::sample_energy() {
  double **x = atom->x;
  double energy = 0.0;
  for (size_t j = 0; j < local_tri.size(); ++j) {
    const Tri &tr = tris[local_tri[j]];
    const int *idx = &local_idx[3 * j];
    if (!mesh.tris[local_tri[j]].elastic || !(local_owned[j] & 1u)) continue;  // counted by the rank owning node 1
    double e1[3], e2[3];
    sub3(x[idx[1]], x[idx[0]], e1);
    sub3(x[idx[2]], x[idx[0]], e2);
    energy += jamrod::skin_energy(tr.gram0, tr.hess, e1, e2);
  }
  energy_local = energy;
  energy_sampled = true;
}

// Stress and strain statistics of the owned skin triangles ([5]-[7]), on demand: the positions
// are those of this step's force (final_integrate changes only velocities).
void FixMembraneBag::sample_stresses() {
  double **x = atom->x;
  const double third = (ref_xmax - ref_xmin) / 3.0, mid_lo = ref_xmin + third, mid_hi = ref_xmax - third;
  const double e33_per_trE = -poisson / (1.0 - poisson);
  double s_theta = 0.0, s_x = 0.0, n_mid = 0.0, max_strain = 0.0;
  for (size_t j = 0; j < local_tri.size(); ++j) {
    const Tri &tr = tris[local_tri[j]];
    const jamrod::BagTriangle &mt = mesh.tris[local_tri[j]];
    const int *idx = &local_idx[3 * j];
    if (!mt.elastic || !(local_owned[j] & 1u)) continue;  // counted by the rank owning node 1
    const double *x1 = x[idx[0]], *x2 = x[idx[1]], *x3 = x[idx[2]];
    double e1[3], e2[3];
    sub3(x2, x1, e1);
    sub3(x3, x1, e2);
    jamrod::Strain st;
    jamrod::strain_of(tr.dinv, e1, e2, lam, mu, st);
    max_strain = std::max(max_strain, jamrod::largest_strain(st));
    double c[3];
    for (int m = 0; m < 3; ++m) c[m] = (x1[m] + x2[m] + x3[m]) / 3.0;
    const double r = std::sqrt(c[1] * c[1] + c[2] * c[2]);
    if (mt.septum || c[0] < mid_lo || c[0] > mid_hi || !(r > 0.0)) continue;
    // sigma along e_theta = (0, -z, y)/r and e_x: F^T e_theta and F^T e_x
    const double scale = jamrod::cauchy_scale(st, e1, e2, tr.area0, e33_per_trE);
    const double et[3] = {0.0, -c[2] / r, c[1] / r};
    s_theta += jamrod::cauchy_along(st, dot3(st.F0, et), dot3(st.F1, et), scale);
    s_x += jamrod::cauchy_along(st, st.F0[0], st.F1[0], scale);
    n_mid += 1.0;
  }
  double sums[3] = {s_theta, s_x, n_mid}, all[3];
  MPI_Allreduce(sums, all, 3, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&max_strain, &out_strain, 1, MPI_DOUBLE, MPI_MAX, world);
  out_stat[0] = all[2] > 0.0 ? all[0] / all[2] : 0.0;
  out_stat[1] = all[2] > 0.0 ? all[1] / all[2] : 0.0;
  stats_sampled = true;
}

double FixMembraneBag::compute_scalar() { return compute_vector(-1); }

// index -1: elastic energy; 0..7: vector [1]..[8] (fix_membrane_bag.h).
double FixMembraneBag::compute_vector(int idx) {
  // A read before this step's post_force (a variable evaluated by an earlier fix) may follow a
  // re-neighbouring: the triangles' local indices are rebuilt first (collective, as this call is).
  if (neighbor->lastcall != built_step) build_local();
  if (!out_summed) {
    if (!energy_sampled) sample_energy();
    double sums[2] = {energy_local, (comm->me == 0 ? work_committed : 0.0) + work_local - pend_local}, all[2];
    MPI_Allreduce(sums, all, 2, MPI_DOUBLE, MPI_SUM, world);
    out_energy = all[0];
    out_stat[2] = all[1];
    out_summed = 1;
  }
  if (idx >= 4 && !stats_sampled) sample_stresses();  // collective: every rank asks for the same entry
  switch (idx) {
    case -1: return out_energy;
    case 0: return out_axial;
    case 1: return out_press;
    case 2: return out_stat[2];
    case 3: return (double)mesh.nelastic;
    case 4: return out_stat[0];
    case 5: return out_stat[1];
    case 6: return out_strain;
    default: return out_disc;
  }
}

// The blob's count of values for this fix's mesh.
int FixMembraneBag::restart_count() const {
  return RESTART_HEAD + TRI_VALUES * (int)tris.size() + 3 + 4 * (int)bodies.list.size() +
         3 * (int)mesh.carried_body.size() + 2 + 4;
}

// Restart blob (restart_blob.h) after its head: triangles M, carried nodes, tag checksum, cap
// mode, bodies B; then 7 per triangle (Dm^-1, A0, zones), x-range (2), longest reference edge, per
// body its key and t0 (4), offsets (3 per carried node), pressure work (J), full-step pressure
// power (W), free-cap velocity (3), free cap started.
void FixMembraneBag::write_restart(FILE *fp) {
  double part[2] = {(comm->me == 0 ? work_committed : 0.0) + work_local - pend_local, power_local}, all[2];
  MPI_Allreduce(part, all, 2, MPI_DOUBLE, MPI_SUM, world);
  jamrod::RestartWriter blob(RESTART_VERSION);
  blob.add((double)tris.size());
  blob.add((double)mesh.carried_body.size());
  blob.add(mesh.checksum);
  blob.add((double)cap_mode);
  blob.add((double)bodies.list.size());
  for (size_t e = 0; e < tris.size(); ++e) {
    blob.add(tris[e].dinv, 4);
    blob.add(tris[e].area0);
    blob.add((double)tris[e].zone[0]);
    blob.add((double)tris[e].zone[1]);
  }
  blob.add(ref_xmin);
  blob.add(ref_xmax);
  blob.add(ref_len);
  for (size_t b = 0; b < bodies.list.size(); ++b) {
    blob.add((double)bodies.list[b].key);
    blob.add(bodies.list[b].t0, 3);
  }
  const int ncarried = (int)mesh.carried_body.size();
  for (int k = 0; k < 3 * ncarried; ++k) blob.add(k < (int)cap_offset.size() ? cap_offset[k] : 0.0);
  blob.add(all[0]);
  blob.add(all[1]);
  blob.add(bodies.cap_v, 3);
  blob.add(bodies.cap_started ? 1.0 : 0.0);
  blob.write(fp, comm->me);
}

void FixMembraneBag::restart(char *buf) {
  char msg[768];
  jamrod::RestartReader blob(error, STYLE, buf, RESTART_VERSION, -1);
  const int ntris = blob.next_int(), ncarried = blob.next_int();
  const double checksum = blob.next();
  const int mode = blob.next_int(), nbodies = blob.next_int();
  if (ntris != (int)tris.size() || ncarried != (int)mesh.carried_body.size() || checksum != mesh.checksum ||
      mode != (int)cap_mode || nbodies != (int)bodies.list.size()) {
    snprintf(msg, sizeof(msg),
             "%s: the restart file's bag (%d triangles, %d carried nodes, %d rigid bodies, cap mode %d) is not mesh "
             "%s (%d triangles, %d carried nodes, %d rigid bodies, cap mode %d, or its triangles differ)", STYLE,
             ntris, ncarried, nbodies, mode, mesh_file.c_str(), (int)tris.size(), (int)mesh.carried_body.size(),
             (int)bodies.list.size(), (int)cap_mode);
    error->all(FLERR, msg);
  }
  blob.expect(restart_count(), "7 per triangle, 4 per rigid body, 3 per carried node and 14 more");
  for (size_t e = 0; e < tris.size(); ++e) {
    for (int m = 0; m < 4; ++m) tris[e].dinv[m] = blob.next();
    tris[e].area0 = blob.next();
    tris[e].zone[0] = blob.next_int();
    tris[e].zone[1] = blob.next_int();
    if (tris[e].zone[0] >= zones->size() || tris[e].zone[1] >= zones->size()) {
      snprintf(msg, sizeof(msg), "%s: the restart file's triangle zones need %d region keywords, %d given", STYLE,
               std::max(tris[e].zone[0], tris[e].zone[1]), zones->size() - 1);
      error->all(FLERR, msg);
    }
  }
  ref_xmin = blob.next();
  ref_xmax = blob.next();
  ref_len = blob.next();
  for (size_t b = 0; b < bodies.list.size(); ++b) {
    const int key = blob.next_int();
    if (key != bodies.list[b].key) {
      snprintf(msg, sizeof(msg), "%s: the restart file's rigid body %d is carried by %s %d, mesh %s's by %s %d",
               STYLE, (int)b + 1, key < 0 ? "the tip, key" : "disc", key, mesh_file.c_str(),
               bodies.list[b].key < 0 ? "the tip, key" : "disc", bodies.list[b].key);
      error->all(FLERR, msg);
    }
    for (int m = 0; m < 3; ++m) bodies.list[b].t0[m] = blob.next();
  }
  cap_offset.assign(3 * mesh.carried_body.size(), 0.0);
  for (size_t k = 0; k < cap_offset.size(); ++k) cap_offset[k] = blob.next();
  const double work = blob.next();
  work_committed = comm->me == 0 ? work : 0.0;
  power_restart = blob.next();
  have_power_restart = true;
  for (int m = 0; m < 3; ++m) bodies.cap_v[m] = blob.next();
  bodies.cap_started = blob.next_flag();
  work_local = pend_local = 0.0;
  ref_set = true;
}
