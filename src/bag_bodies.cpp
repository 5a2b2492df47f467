// The bag's rigid bodies: see bag_bodies.h for the model and the transfer to the core.
#include "bag_bodies.h"

#include <mpi.h>

#include <cmath>
#include <cstdio>

#include "atom.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "run_status.h"
#include "update.h"
#include "vec3.h"

namespace jamrod {

BagBodies::BagBodies(LAMMPS_NS::LAMMPS *lmp, const char *style_)
    : Pointers(lmp), cap(-1), any_on_core(false), cap_mass(0.0), cap_started(false), style(style_),
      core(lmp, style_, "a carried body's frame") {
  for (int m = 0; m < 3; ++m) cap_v[m] = cap_force[m] = 0.0;
}

void BagBodies::create(const BagMesh &mesh, bool cap_on_core) {
  list.assign(mesh.body_key.size(), BagBody());
  cap = mesh.cap_body;
  any_on_core = false;
  for (size_t b = 0; b < list.size(); ++b) {
    BagBody &bd = list[b];
    bd.key = mesh.body_key[b];
    bd.line = mesh.body_line[b];
    bd.on_core = (int)b != cap || cap_on_core;
    bd.carrier = bd.before = bd.after = -1;
    for (int a = 0; a < 3; ++a) {
      bd.place[a] = -1;
      bd.t0[a] = 0.0;
      for (int m = 0; m < 3; ++m) bd.x[a][m] = bd.v[a][m] = 0.0;
    }
    if (bd.on_core) any_on_core = true;
  }
}

void BagBodies::resolve(const char *core_name, const std::string &mesh_file) {
  char msg[1024];
  core.build(group->bitmask[core.find_group(core_name)], core_name, 2);
  const std::vector<int> &chain = core.ids;
  const int nc = core.size();
  for (size_t b = 0; b < list.size(); ++b) {
    BagBody &bd = list[b];
    if (!bd.on_core) continue;
    const int j = bd.key == -1 ? nc - 1 : core.index_of(bd.key);
    if (j < 0) {
      snprintf(msg, sizeof(msg), "%s: mesh %s:%d: disc %d: atom %d is not in the core group '%s' (atoms %d..%d)",
               style.c_str(), mesh_file.c_str(), bd.line, bd.key, bd.key, core_name, chain.front(), chain.back());
      error->all(FLERR, msg);
    }
    if (j == 0) {
      snprintf(msg, sizeof(msg), "%s: mesh %s:%d: disc %d: atom %d is the core's first atom; a disc's frame needs "
               "a node before it (a disc at the clamp is a held `base`)", style.c_str(), mesh_file.c_str(), bd.line,
               bd.key, bd.key);
      error->all(FLERR, msg);
    }
    const int after = j + 1 < nc ? j + 1 : j;
    bd.place[0] = j;
    bd.place[1] = j - 1;
    bd.place[2] = after;
    bd.carrier = chain[j];
    bd.before = chain[j - 1];
    bd.after = chain[after];
  }
}

void BagBodies::gather() {
  core.gather(false);
  for (size_t b = 0; b < list.size(); ++b) {
    BagBody &bd = list[b];
    if (!bd.on_core) continue;
    for (int a = 0; a < 3; ++a)
      for (int m = 0; m < 3; ++m) {
        bd.x[a][m] = core.x[3 * bd.place[a] + m];
        bd.v[a][m] = core.v[3 * bd.place[a] + m];
      }
  }
}

void BagBodies::set_reference(const BagMesh &mesh, const std::vector<double> &pos, std::vector<double> &offset) {
  char msg[512];
  core.relocate();  // at init: the atoms may have moved since the last locate
  if (any_on_core) gather();
  for (size_t b = 0; b < list.size(); ++b) {
    BagBody &bd = list[b];
    if (!bd.on_core) continue;
    double d[3];
    sub3(bd.x[2], bd.x[1], d);
    const double l = std::sqrt(dot3(d, d));
    if (!(l > 0.0)) {
      snprintf(msg, sizeof(msg), "%s: core atoms %d and %d (the frame of the body on core atom %d) coincide",
               style.c_str(), bd.before, bd.after, bd.carrier);
      error->all(FLERR, msg);
    }
    for (int m = 0; m < 3; ++m) bd.t0[m] = d[m] / l;
  }
  offset.assign(3 * mesh.carried_body.size(), 0.0);
  for (size_t k = 0; k < mesh.node_tag.size(); ++k) {
    if (mesh.node_role[k] != BAG_CARRIED) continue;
    const int c = mesh.carried_of_tag[mesh.node_tag[k]];
    const BagBody &bd = list[mesh.carried_body[c]];
    if (!bd.on_core) continue;
    for (int m = 0; m < 3; ++m) offset[3 * c + m] = pos[4 * k + m] - bd.x[0][m];
  }
}

// Q (row major 3x3) taking the body's t0 to its current direction t = (x_after - x_before)/l, the
// angular velocity w of that rotation, t and l (bag_bodies.h).
void BagBodies::frame(const BagBody &bd, double *q, double *w, double *t, double &len) const {
  double d[3], dv[3];
  sub3(bd.x[2], bd.x[1], d);
  sub3(bd.v[2], bd.v[1], dv);
  len = std::sqrt(dot3(d, d));
  for (int m = 0; m < 3; ++m) t[m] = d[m] / len;
  const double *t0 = bd.t0;
  const double c = dot3(t0, t);
  if (c <= -1.0 + 1e-12) {
    char msg[256];
    snprintf(msg, sizeof(msg), JAMROD_STATUS_UNSTABLE "%s: the core's frame at atom %d has turned over (t . t0 = %g)",
             style.c_str(), bd.carrier, c);
    error->all(FLERR, msg);
  }
  double k[3];
  cross3(t0, t, k);
  const double s = 1.0 / (1.0 + c);
  q[0] = c + k[0] * k[0] * s;
  q[1] = -k[2] + k[0] * k[1] * s;
  q[2] = k[1] + k[0] * k[2] * s;
  q[3] = k[2] + k[1] * k[0] * s;
  q[4] = c + k[1] * k[1] * s;
  q[5] = -k[0] + k[1] * k[2] * s;
  q[6] = -k[1] + k[2] * k[0] * s;
  q[7] = k[0] + k[2] * k[1] * s;
  q[8] = c + k[2] * k[2] * s;
  // dt/dt = (dv - t (t . dv))/l; w = t x dt/dt + t ((t x t0) . dt/dt)/(1 + c)
  double tdot[3], txt0[3];
  const double tv = dot3(t, dv);
  for (int m = 0; m < 3; ++m) tdot[m] = (dv[m] - t[m] * tv) / len;
  cross3(t, tdot, w);
  cross3(t, t0, txt0);
  const double wa = dot3(txt0, tdot) * s;
  for (int m = 0; m < 3; ++m) w[m] += wa * t[m];
}

// Every owned node of a core-carried body at x_K + Q d, v_K + w x (Q d), spinning with w.
void BagBodies::place(const std::vector<int> &local_carried, const BagMesh &mesh, const std::vector<double> &offset) {
  const int nb = (int)list.size();
  std::vector<double> qs(9 * nb), ws(3 * nb);
  for (int b = 0; b < nb; ++b) {
    if (!list[b].on_core) continue;
    double t[3], len;
    frame(list[b], &qs[9 * b], &ws[3 * b], t, len);
  }
  double **x = atom->x, **v = atom->v, **omega = atom->omega;
  for (size_t j = 0; j < local_carried.size(); ++j) {
    const int i = local_carried[j];
    const int c = mesh.carried_of_tag[atom->tag[i]], b = mesh.carried_body[c];
    const BagBody &bd = list[b];
    if (!bd.on_core) continue;
    const double *d = &offset[3 * c], *q = &qs[9 * b], *w = &ws[3 * b];
    double r[3], wr[3];
    for (int m = 0; m < 3; ++m) r[m] = q[3 * m] * d[0] + q[3 * m + 1] * d[1] + q[3 * m + 2] * d[2];
    cross3(w, r, wr);
    for (int m = 0; m < 3; ++m) {
      x[i][m] = bd.x[0][m] + r[m];
      v[i][m] = bd.v[0][m] + wr[m];
      if (omega) omega[i][m] = w[m];  // the node spheres turn with the body: contacts see its surface speed
    }
  }
}

void BagBodies::collect(const std::vector<int> &local_carried, const BagMesh &mesh, const std::vector<double> &fpress,
                        double *sums) {
  double **x = atom->x, **f = atom->f, **torque = atom->torque;
  for (size_t j = 0; j < local_carried.size(); ++j) {
    const int i = local_carried[j];
    const int b = mesh.carried_body[mesh.carried_of_tag[atom->tag[i]]];
    double *sum = &sums[BODY_SUMS * b];
    double r[3] = {0.0, 0.0, 0.0}, rxf[3];
    if (list[b].on_core) sub3(x[i], list[b].x[0], r);
    cross3(r, f[i], rxf);
    for (int m = 0; m < 3; ++m) {
      sum[m] += f[i][m];
      sum[3 + m] += rxf[m] + (torque ? torque[i][m] : 0.0);
      sum[6 + m] += fpress[3 * i + m];
      f[i][m] = 0.0;
      if (torque) torque[i][m] = 0.0;
    }
  }
}

void BagBodies::transfer(const double *all, double &cap_axial, double &cap_pressure, double &disc_pressure) {
  double **f = atom->f;
  const int nlocal = atom->nlocal;
  disc_pressure = 0.0;
  for (size_t b = 0; b < list.size(); ++b) {
    const BagBody &bd = list[b];
    const double *sum = &all[BODY_SUMS * b];
    double t[3] = {1.0, 0.0, 0.0};
    if (bd.on_core) {
      double len, q[9], w[3];
      frame(bd, q, w, t, len);
      // F on the carrier; the pair f = (M_perp x t)/l on the node after it, -f on the node before; M's
      // axial part dropped. At the tip the node after is the carrier itself.
      const double ma = dot3(&sum[3], t);
      double mperp[3], fc[3];
      for (int m = 0; m < 3; ++m) mperp[m] = sum[3 + m] - ma * t[m];
      cross3(mperp, t, fc);
      for (int m = 0; m < 3; ++m) fc[m] /= len;
      const int ik = atom->map(bd.carrier), ia = atom->map(bd.after), ib = atom->map(bd.before);
      if (ik >= 0 && ik < nlocal)
        for (int m = 0; m < 3; ++m) f[ik][m] += sum[m];
      if (ia >= 0 && ia < nlocal)
        for (int m = 0; m < 3; ++m) f[ia][m] += fc[m];
      if (ib >= 0 && ib < nlocal)
        for (int m = 0; m < 3; ++m) f[ib][m] -= fc[m];
    } else {
      for (int m = 0; m < 3; ++m) cap_force[m] = sum[m];
    }
    if ((int)b == cap) {
      double contact[3];
      for (int m = 0; m < 3; ++m) contact[m] = sum[m] - sum[6 + m] - sum[9 + m];
      cap_axial = -dot3(t, contact);
      cap_pressure = dot3(t, &sum[6]);
    } else {
      disc_pressure += dot3(t, &sum[6]);
    }
  }
}

void BagBodies::start_free_cap(const std::vector<int> &local_carried, const BagMesh &mesh) {
  double mine[4] = {0.0, 0.0, 0.0, 0.0}, all[4];
  for (size_t j = 0; j < local_carried.size(); ++j) {
    const int i = local_carried[j];
    if (mesh.carried_body[mesh.carried_of_tag[atom->tag[i]]] != cap) continue;
    const double m = atom->rmass ? atom->rmass[i] : atom->mass[atom->type[i]];
    mine[0] += m;
    for (int k = 0; k < 3; ++k) mine[1 + k] += m * atom->v[i][k];
  }
  MPI_Allreduce(mine, all, 4, MPI_DOUBLE, MPI_SUM, world);
  cap_mass = all[0];
  if (!cap_started) {  // the cap's momentum at the start; restart files carry it afterwards
    for (int k = 0; k < 3; ++k) cap_v[k] = all[1 + k] / cap_mass;
    cap_started = true;
  }
  for (size_t j = 0; j < local_carried.size(); ++j)
    if (mesh.carried_body[mesh.carried_of_tag[atom->tag[local_carried[j]]]] == cap)
      for (int k = 0; k < 3; ++k) atom->v[local_carried[j]][k] = cap_v[k];
}

// Velocity Verlet of the free cap: a half kick from the summed force, then (drift) the move by
// dt, its nodes' velocities the cap's.
void BagBodies::kick_free_cap(const std::vector<int> &local_carried, const BagMesh &mesh, bool drift) {
  const double dtf = 0.5 * update->dt * force->ftm2v, dt = update->dt;
  for (int k = 0; k < 3; ++k) cap_v[k] += dtf * cap_force[k] / cap_mass;
  double **x = atom->x, **v = atom->v;
  for (size_t j = 0; j < local_carried.size(); ++j) {
    const int i = local_carried[j];
    if (mesh.carried_body[mesh.carried_of_tag[atom->tag[i]]] != cap) continue;
    for (int k = 0; k < 3; ++k) {
      if (drift) x[i][k] += dt * cap_v[k];
      v[i][k] = cap_v[k];
    }
  }
}

}  // namespace jamrod
