/* fix membrane/bag: a sealed elastic bag of constant-strain triangles under follower pressure.

   The model (fix_membrane_bag.h) in its parts: the skin's plane-stress St Venant-Kirchhoff
   triangles (skin_kernels.h, with their source), the vacuum's follower pressure per triangle and
   zone (bag_pressure.h), the rigid tip cap and discs and their transfer to the core
   (bag_bodies.h), the mesh file (bag_mesh.h); the outputs and the restart state in
   fix_membrane_bag_output.cpp.

   Parallel design (as fix chain/kelvinvoigt): every rank computes each triangle with an owned
   node (ghost copies give the others) and adds forces to owned nodes only; the triangle
   lists are rebuilt when the neighbour lists are. Energies and statistics are counted by the
   owner of the first node. The rigid bodies' sums are one MPI_Allreduce of 12 doubles per body
   per step; the core's nodes are gathered onto every rank (CoreChain) before the bodies are
   placed. */

#include "fix_membrane_bag.h"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "atom.h"
#include "bag_pressure.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_args.h"
#include "fix_common.h"
#include "force.h"
#include "group.h"
#include "modify.h"
#include "neighbor.h"
#include "run_status.h"
#include "skin_kernels.h"
#include "update.h"
#include "vec3.h"

using namespace LAMMPS_NS;
using namespace FixConst;
using jamrod::cross3;
using jamrod::dot3;
using jamrod::sub3;

namespace {
const char *STYLE = "Fix membrane/bag";
// Edges may stretch before a triangle loses a ghost node: 1.5x the longest edge is generous
// for a membrane straining by percents (as fix chain/kelvinvoigt's margin for its bonds).
const double GHOST_STRETCH_MARGIN = 1.5;
}  // namespace

FixMembraneBag::FixMembraneBag(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), zones(NULL), youngs(-1.0), thick(-1.0), poisson(-1.0), pressure(0.0), lam(0.0),
      mu(0.0), core_group(-1), core_bit(0), cap_mode(CAP_NONE), bodies(lmp, STYLE), ref_set(false), ref_xmin(0.0),
      ref_xmax(0.0), ref_len(0.0), cur_len(0.0), built_step(-1), energy_local(0.0), energy_sampled(false),
      stats_sampled(false), out_axial(0.0), out_press(0.0), out_disc(0.0), out_energy(0.0), out_strain(0.0),
      out_summed(0), work_committed(0.0), work_local(0.0), power_local(0.0), pend_local(0.0), power_restart(0.0),
      have_power_restart(false) {
  zones = new jamrod::VacuumZones(lmp, STYLE);
  for (int k = 0; k < 3; ++k) out_stat[k] = 0.0;
  const int tip_choice = parse(narg, arg);
  if (tip_choice == 0 && core_group < 0)
    error->all(FLERR, "Fix membrane/bag: tip_cap core needs keyword 'core' (group of the core chain)");
  if (core_group == igroup) error->all(FLERR, "Fix membrane/bag: the bag group and the core group must differ");
  if (domain->dimension != 3) error->all(FLERR, "Fix membrane/bag: needs dimension 3");
  jamrod::plane_stress_lame(youngs, poisson, lam, mu);

  read_mesh();
  choose_cap(tip_choice);
  const Tri none = {0, 0, {0.0, 0.0, 0.0, 0.0}, 0.0, {0, 0}, 0, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}};
  tris.assign(mesh.tris.size(), none);
  for (size_t e = 0; e < tris.size(); ++e) {
    tris[e].septum = mesh.tris[e].septum;
    tris[e].elastic = mesh.tris[e].elastic;
  }

  const int extensive[8] = {1, 1, 1, 1, 0, 0, 0, 1};
  jamrod::set_global_outputs(this, 1, 8, extensive);
  restart_global = 1;
  // The free cap is integrated here, but the flag stays 0: LIGGGHTS would count the skin nodes of
  // GROUP as integrated twice; check_integrators() refuses other integrators on cap and base nodes.
  time_integrate = 0;
}

FixMembraneBag::~FixMembraneBag() { delete zones; }

// The keywords; returns the tip_cap choice (-1 unset, 0 core, 1 free).
int FixMembraneBag::parse(int narg, char **arg) {
  jamrod::FixArgs args(lmp, STYLE, narg, arg);
  int tip_choice = -1;
  bool have_pressure = false;
  while (args.more()) {
    if (const int used = zones->parse(narg, arg, args.position())) {  // level, region REG level V, tag
      args.skip(used);
    } else if (args.is("mesh")) {
      mesh_file = args.text();
    } else if (args.is("youngs")) {
      youngs = args.positive("skin Young's modulus, Pa");
    } else if (args.is("thickness")) {
      thick = args.positive("skin thickness, m");
    } else if (args.is("poisson")) {
      poisson = args.within(0.0, 0.5, "skin Poisson ratio");
    } else if (args.is("pressure")) {
      pressure = args.number();
      have_pressure = true;
    } else if (args.is("core")) {
      core_group = args.group_index("core");
      core_name = group->names[core_group];
      core_bit = group->bitmask[core_group];
    } else if (args.is("tip_cap")) {
      tip_choice = args.choice("core", "free");
    } else {
      args.unknown("mesh, youngs, thickness, poisson, pressure, level, region, tag, core, tip_cap");
    }
  }
  args.require(!mesh_file.empty(), "mesh", "mesh file");
  args.require(youngs > 0.0, "youngs", "skin Young's modulus, Pa");
  args.require(thick > 0.0, "thickness", "skin thickness, m");
  args.require(poisson >= 0.0, "poisson", "skin Poisson ratio");
  args.require(have_pressure, "pressure", "vacuum pressure at level 1, Pa");
  args.require(zones->has_default(), "level", "default vacuum level in [0, 1] or v_name");
  return tip_choice;
}

// The tip cap's mode (a mesh with cap nodes needs the core or tip_cap free, tip_cap free needs cap
// nodes) and the bodies.
void FixMembraneBag::choose_cap(int tip_choice) {
  char msg[1024];
  if (mesh.cap_body >= 0) {
    if (tip_choice == 1) cap_mode = CAP_FREE;
    else if (core_group >= 0) cap_mode = CAP_CORE;
    else {
      int n = 0;
      for (size_t k = 0; k < mesh.carried_body.size(); ++k) n += mesh.carried_body[k] == mesh.cap_body;
      snprintf(msg, sizeof(msg),
               "%s: mesh %s has %d cap nodes but neither 'core CORE_GROUP' (cap on the core's tip) nor "
               "'tip_cap free' is given", STYLE, mesh_file.c_str(), n);
      error->all(FLERR, msg);
    }
  } else if (tip_choice == 1) {
    snprintf(msg, sizeof(msg), "%s: keyword 'tip_cap free' is given but mesh %s has no cap nodes (role 'cap'): "
             "there is no cap to move; drop the keyword or give the tip's nodes role cap", STYLE, mesh_file.c_str());
    error->all(FLERR, msg);
  }
  bodies.create(mesh, cap_mode == CAP_CORE);
  for (size_t b = 0; b < bodies.list.size(); ++b)
    if (bodies.list[b].key > 0 && core_group < 0) {
      snprintf(msg, sizeof(msg), "%s: mesh %s:%d: a node of role 'disc %d' needs keyword 'core CORE_GROUP' (the "
               "disc is carried by core node %d)", STYLE, mesh_file.c_str(), bodies.list[b].line, bodies.list[b].key,
               bodies.list[b].key);
      error->all(FLERR, msg);
    }
}

int FixMembraneBag::setmask() {
  int mask = POST_FORCE | END_OF_STEP;
  if (bodies.any_on_core) mask |= POST_INTEGRATE;
  if (cap_mode == CAP_FREE) mask |= INITIAL_INTEGRATE | FINAL_INTEGRATE;
  return mask;
}

void FixMembraneBag::mesh_error(int line, const char *what) {
  char msg[1024];
  if (line > 0) snprintf(msg, sizeof(msg), "%s: mesh %s:%d: %s", STYLE, mesh_file.c_str(), line, what);
  else snprintf(msg, sizeof(msg), "%s: mesh %s: %s", STYLE, mesh_file.c_str(), what);
  error->all(FLERR, msg);
}

// Every rank reads the (small) file itself, so every rank reaches the same error.
void FixMembraneBag::read_mesh() {
  jamrod::BagMeshError failure;
  if (!jamrod::read_bag_mesh(mesh_file, mesh, failure)) mesh_error(failure.line, failure.what.c_str());
}

// Positions of every mesh node (4 per node: x and an owner count), summed from their owners.
// Checks that every node exists, once, in GROUP, and that GROUP holds no other atom.
void FixMembraneBag::gather_reference(std::vector<double> &pos) {
  const int n = (int)mesh.node_tag.size();
  std::vector<double> mine(4 * n, 0.0);
  pos.assign(4 * n, 0.0);
  int stray = -1, outside = 0, not_in_group = 0;
  for (int i = 0; i < atom->nlocal; ++i) {
    const int t = atom->tag[i];
    const int k = (t >= 0 && t < (int)mesh.node_of_tag.size()) ? mesh.node_of_tag[t] : -1;
    if (k < 0 && (atom->mask[i] & groupbit)) {
      stray = t;
      ++outside;
    }
    if (k >= 0 && !(atom->mask[i] & groupbit)) not_in_group = std::max(not_in_group, t);
    if (k < 0) continue;
    for (int m = 0; m < 3; ++m) mine[4 * k + m] = atom->x[i][m];
    mine[4 * k + 3] += 1.0;
  }
  MPI_Allreduce(&mine[0], &pos[0], 4 * n, MPI_DOUBLE, MPI_SUM, world);
  check_nodes(pos, stray, outside, not_in_group);
}

// The gathered nodes: each in GROUP, GROUP's atoms all nodes, each node one atom (an ID the data
// file lacks, or one two ranks own, is named with its mesh line).
void FixMembraneBag::check_nodes(const std::vector<double> &pos, int stray, int outside, int not_in_group) {
  char msg[1024];
  int local[3] = {outside, stray, not_in_group}, total[3];
  MPI_Allreduce(&local[0], &total[0], 1, MPI_INT, MPI_SUM, world);
  MPI_Allreduce(&local[1], &total[1], 2, MPI_INT, MPI_MAX, world);
  if (total[2]) {
    snprintf(msg, sizeof(msg), "%s: mesh %s:%d: node %d is not in group %s", STYLE, mesh_file.c_str(),
             mesh.node_line[mesh.node_of_tag[total[2]]], total[2], group->names[igroup]);
    error->all(FLERR, msg);
  }
  if (total[0]) {
    snprintf(msg, sizeof(msg), "%s: %d atoms of group %s are not mesh nodes (e.g. atom %d): list them in %s",
             STYLE, total[0], group->names[igroup], total[1], mesh_file.c_str());
    error->all(FLERR, msg);
  }
  for (size_t k = 0; k < mesh.node_tag.size(); ++k)
    if (pos[4 * k + 3] != 1.0) {
      snprintf(msg, sizeof(msg), "%s: mesh %s:%d: mesh node %d %s", STYLE, mesh_file.c_str(), mesh.node_line[k],
               mesh.node_tag[k], pos[4 * k + 3] == 0.0 ? "does not exist (no atom has that ID in the data file)"
                                                       : "is owned twice (two atoms have that ID)");
      error->all(FLERR, msg);
    }
}

// Reference shapes, static zones, the x-range, the bodies' frames and the carried nodes' offsets.
void FixMembraneBag::set_reference(const std::vector<double> &pos) {
  char msg[1024];
  zones->prematch();
  ref_xmin = 1e300;
  ref_xmax = -1e300;
  for (size_t k = 0; k < mesh.node_tag.size(); ++k) {
    ref_xmin = std::min(ref_xmin, pos[4 * k]);
    ref_xmax = std::max(ref_xmax, pos[4 * k]);
  }
  double volume = 0.0;
  for (size_t e = 0; e < tris.size(); ++e) {
    const jamrod::BagTriangle &mt = mesh.tris[e];
    Tri &tr = tris[e];
    const double *X[3];
    for (int m = 0; m < 3; ++m) X[m] = &pos[4 * mesh.node_of_tag[mt.tag[m]]];
    jamrod::SkinShape s;
    if (!jamrod::skin_shape(X[0], X[1], X[2], s)) {
      snprintf(msg, sizeof(msg), "%s: mesh %s:%d: triangle %d (%d %d %d) has zero area at the reference (its nodes "
               "are in a line or coincide)", STYLE, mesh_file.c_str(), mt.line, mt.index, mt.tag[0], mt.tag[1],
               mt.tag[2]);
      error->all(FLERR, msg);
    }
    for (int m = 0; m < 4; ++m) tr.dinv[m] = s.dinv[m];
    tr.area0 = s.area0;
    jamrod::triangle_zones(*zones, mt.septum, s.centroid, s.n0, s.twice_area, tr.zone);
    if (!mt.septum) volume += dot3(X[0], s.cross) / 6.0;
    double e2[3], e3[3];
    sub3(X[2], X[0], e2);
    sub3(X[2], X[1], e3);
    ref_len = std::max(ref_len, std::max(s.len1, std::max(std::sqrt(dot3(e2, e2)), std::sqrt(dot3(e3, e3)))));
  }
  if (!(volume > 0.0)) {
    snprintf(msg, sizeof(msg), "%s: mesh %s encloses the volume %g m^3 <= 0: its triangles face inward; order each "
             "triangle so (x2 - x1) x (x3 - x1) points out of the bag", STYLE, mesh_file.c_str(), volume);
    error->all(FLERR, msg);
  }
  bodies.set_reference(mesh, pos, cap_offset);
  ref_set = true;
}

// Each triangle's carried nodes and its energy as a quadratic form in its edges' Gram entries
// (skin_kernels.h, gram_form).
void FixMembraneBag::set_gram_forms() {
  for (size_t e = 0; e < tris.size(); ++e) {
    Tri &tr = tris[e];
    tr.carried = 0;
    for (int m = 0; m < 3; ++m)
      if (mesh.carried_of_tag[mesh.tris[e].tag[m]] >= 0) tr.carried |= 1 << m;
    jamrod::gram_form(tr.dinv, tr.area0, thick, lam, mu, tr.gram0, tr.hess);
  }
}

void FixMembraneBag::init() {
  if (!atom->tag_enable || atom->map_style == 0)
    error->all(FLERR, "Fix membrane/bag: atoms need IDs and a map (atom_modify map array)");
  if (domain->xperiodic || domain->yperiodic || domain->zperiodic)
    error->all(FLERR, "Fix membrane/bag: needs a non-periodic box (triangles are not unwrapped)");
  zones->init();
  if (bodies.any_on_core) bodies.resolve(core_name.c_str(), mesh_file);
  std::vector<double> pos;
  gather_reference(pos);
  if (!ref_set) set_reference(pos);
  set_gram_forms();
  cur_len = 0.0;
  for (size_t e = 0; e < tris.size(); ++e)
    for (int m = 0; m < 3; ++m) {
      double d[3];
      const int *tag = mesh.tris[e].tag;
      sub3(&pos[4 * mesh.node_of_tag[tag[(m + 1) % 3]]], &pos[4 * mesh.node_of_tag[tag[m]]], d);
      cur_len = std::max(cur_len, std::sqrt(dot3(d, d)));
    }
  check_integrators();
}

// Cap and base nodes are moved (or held) by this fix alone.
void FixMembraneBag::check_integrators() {
  char msg[1024];
  for (int f = 0; f < modify->nfix; ++f) {
    Fix *other = modify->fix[f];
    if (other == this || !other->time_integrate) continue;
    int local[3] = {0, 0, 0}, total[3];
    for (int i = 0; i < atom->nlocal; ++i) {
      if (!(atom->mask[i] & other->groupbit)) continue;
      const int t = atom->tag[i];
      const int k = (t < (int)mesh.node_of_tag.size()) ? mesh.node_of_tag[t] : -1;
      if (k < 0) continue;
      ++local[mesh.node_role[k]];
    }
    MPI_Allreduce(local, total, 3, MPI_INT, MPI_SUM, world);
    // a rolling skin node would turn the beads' friction into its own spin
    if (total[jamrod::BAG_SKIN] && strcmp(other->style, "nve/sphere") == 0 && comm->me == 0) {
      snprintf(msg, sizeof(msg),
               "%s: fix %s (nve/sphere) spins %d skin nodes: the beads' friction on the skin turns them; "
               "integrate the skin with fix nve (translation only)", STYLE, other->id, total[jamrod::BAG_SKIN]);
      error->warning(FLERR, msg);
    }
    total[0] = total[jamrod::BAG_CARRIED];
    total[1] = total[jamrod::BAG_BASE];
    if (total[0] || total[1]) {
      snprintf(msg, sizeof(msg),
               "%s: fix %s (%s) integrates %d cap and %d base nodes of mesh %s: this fix moves the cap and holds "
               "the base; integrate only the skin nodes", STYLE, other->id, other->style, total[0], total[1],
               mesh_file.c_str());
      error->all(FLERR, msg);
    }
  }
}

// Ghost shell: the longest edge with a stretch margin. LIGGGHTS 3.8's border test for spheres
// (Comm::decide, atom radii, orthogonal box) takes atoms within half the ghost cutoff plus
// their radius of a face, so there the request is doubled (as fix chain/kelvinvoigt).
double FixMembraneBag::extend_cut_ghost() {
  const double need = GHOST_STRETCH_MARGIN * std::max(ref_len, cur_len);
  const bool halved_by_border_test = domain->triclinic == 0 && atom->radius != NULL;
  return halved_by_border_test ? 2.0 * need : need;
}

// A triangle with an owned node whose other node this rank does not hold: the node was lost or
// the triangle outgrew the ghost shell. Collective (every rank rebuilds at the same step):
// `tri` this rank's first such triangle (-1 none), `tag` its missing node.
void FixMembraneBag::lost_node(int tri, int tag) {
  char msg[1024];
  int local[2] = {tri, tri < 0 ? -1 : comm->me}, total[2];
  MPI_Allreduce(local, total, 2, MPI_INT, MPI_MAX, world);
  if (total[0] < 0) return;
  int tag_local = tri == total[0] ? tag : -1, tag_total;
  MPI_Allreduce(&tag_local, &tag_total, 1, MPI_INT, MPI_MAX, world);
  const jamrod::BagTriangle &mt = mesh.tris[total[0]];
  snprintf(msg, sizeof(msg),
           JAMROD_STATUS_FAILED
           "%s: triangle %d %d %d (mesh %s:%d): node %d is neither owned nor a ghost on a rank that owns "
           "another of its nodes: it left the box (lost), or the triangle stretched beyond the ghost cutoff, "
           "which must reach the longest edge (%g m at set-up, %g m requested with margin; `communicate single "
           "cutoff C` raises it)",
           STYLE, mt.tag[0], mt.tag[1], mt.tag[2], mesh_file.c_str(), mt.line, tag_total, std::max(ref_len, cur_len),
           extend_cut_ghost());
  error->all(FLERR, msg);
}

// Triangles with an owned node, their local atoms; owned carried and base nodes.
void FixMembraneBag::build_local() {
  const int nlocal = atom->nlocal;
  local_tri.clear();
  local_idx.clear();
  local_owned.clear();
  local_cap.clear();
  local_base.clear();
  local_nodes.clear();
  const int tagmax = atom->map_tag_max;
  int missing = -1, missing_tag = -1;
  for (size_t e = 0; e < tris.size(); ++e) {
    const jamrod::BagTriangle &mt = mesh.tris[e];
    int idx[3];
    bool owned = false;
    for (int m = 0; m < 3; ++m) {
      idx[m] = mt.tag[m] <= tagmax ? atom->map(mt.tag[m]) : -1;
      if (idx[m] >= 0 && idx[m] < nlocal) owned = true;
    }
    if (!owned) continue;
    if (idx[0] < 0 || idx[1] < 0 || idx[2] < 0) {
      if (missing < 0) {
        missing = (int)e;
        missing_tag = idx[0] < 0 ? mt.tag[0] : (idx[1] < 0 ? mt.tag[1] : mt.tag[2]);
      }
      continue;
    }
    local_tri.push_back((int)e);
    for (int m = 0; m < 3; ++m) local_idx.push_back(idx[m]);
    local_owned.push_back((unsigned char)((idx[0] < nlocal) | (idx[1] < nlocal) << 1 | (idx[2] < nlocal) << 2));
  }
  lost_node(missing, missing_tag);
  for (int i = 0; i < nlocal; ++i) {
    const int t = atom->tag[i];
    const int k = t < (int)mesh.node_of_tag.size() ? mesh.node_of_tag[t] : -1;
    if (k < 0) continue;
    local_nodes.push_back(i);
    if (mesh.node_role[k] == jamrod::BAG_CARRIED) local_cap.push_back(i);
    if (mesh.node_role[k] == jamrod::BAG_BASE) local_base.push_back(i);
  }
  built_step = neighbor->lastcall;
}

void FixMembraneBag::setup(int vflag) {
  build_local();
  // the previous run's pressure work, closed at its last step (trapezoid end)
  if (comm->me != 0) work_committed = 0.0;
  double part = work_committed + work_local - pend_local, total = 0.0;
  MPI_Allreduce(&part, &total, 1, MPI_DOUBLE, MPI_SUM, world);
  work_committed = comm->me == 0 ? total : 0.0;
  work_local = pend_local = 0.0;
  if (bodies.any_on_core) {
    bodies.relocate();  // the set-up sorted the atoms
    bodies.gather();
  }
  if (cap_mode == CAP_FREE) bodies.start_free_cap(local_cap, mesh);
  post_force(vflag);
  double p = power_at_step(), pg = 0.0;
  MPI_Allreduce(&p, &pg, 1, MPI_DOUBLE, MPI_SUM, world);
  if (have_power_restart) {
    pg = power_restart;  // full-step velocities of the restart's step (the set-up may see half-step ones)
    have_power_restart = false;
  }
  // the trapezoid's first half step, left open (pend) until the next step closes it: a run 0 adds nothing
  if (comm->me == 0) work_committed += 0.5 * update->dt * pg;
  pend_local = comm->me == 0 ? 0.5 * update->dt * pg : 0.0;
  power_local = p;
  out_summed = 0;
}

void FixMembraneBag::initial_integrate(int) { bodies.kick_free_cap(local_cap, mesh, true); }

void FixMembraneBag::final_integrate() { bodies.kick_free_cap(local_cap, mesh, false); }

void FixMembraneBag::post_integrate() {
  bodies.gather();
  bodies.place(local_cap, mesh, cap_offset);
}

// The skin's elastic forces and the follower pressure on every local triangle (owned nodes only),
// the pressure force per owned node into fpress, the skin's pull on each body's nodes into
// body_sums. Compiled at -O3 (its vectoriser cost model and unrolling): measured with callgrind on
// the 30 mm bag, 14 % fewer instructions than at the build's -O2, the same trajectories bit for
// bit (no reassociation or contraction either way: x86-64 without -march has no FMA).
#if defined(__GNUC__) && !defined(__clang__)
__attribute__((optimize("O3")))
#endif
void FixMembraneBag::stretch_and_press() {
  double **x = atom->x, **f = atom->f;
  const double *skin_coef_ = skin_coef.data();
  const bool moving_zones = zones->dynamic();
  for (size_t j = 0; j < local_tri.size(); ++j) {
    const Tri &tr = tris[local_tri[j]];
    const int *idx = &local_idx[3 * j];
    const double *x1 = x[idx[0]], *x2 = x[idx[1]], *x3 = x[idx[2]];
    double e1[3], e2[3], cr[3];
    sub3(x2, x1, e1);
    sub3(x3, x1, e2);
    cross3(e1, e2, cr);
    // g1 = dW/de1, g2 = dW/de2; node 2 feels -g1, node 3 -g2, node 1 g1 + g2
    double g1[3] = {0.0, 0.0, 0.0}, g2[3] = {0.0, 0.0, 0.0};
    if (tr.elastic) jamrod::skin_gradients(tr.gram0, tr.hess, e1, e2, g1, g2);
    // follower pressure: f = coef A n = coef cr / 2, a third on each node
    double coef;
    if (moving_zones) coef = jamrod::moving_pressure_coef(*zones, pressure, tr.septum, x1, x2, x3, cr);
    else coef = jamrod::static_pressure_coef(*zones, pressure, tr.septum, tr.zone, skin_coef_);
    const double fp[3] = {coef * cr[0], coef * cr[1], coef * cr[2]};
    const double fe[3][3] = {{g1[0] + g2[0], g1[1] + g2[1], g1[2] + g2[2]}, {-g1[0], -g1[1], -g1[2]},
                             {-g2[0], -g2[1], -g2[2]}};
    const unsigned owned = local_owned[j];
    for (int k = 0; k < 3; ++k) {
      if (!(owned & (1u << k))) continue;
      const int i = idx[k];
      double *fi = f[i], *pi = &fpress[3 * i];
      fi[0] += fe[k][0] + fp[0];
      fi[1] += fe[k][1] + fp[1];
      fi[2] += fe[k][2] + fp[2];
      pi[0] += fp[0];
      pi[1] += fp[1];
      pi[2] += fp[2];
    }
    if (tr.carried) {  // a triangle at a cap or disc: the skin's pull on the body's nodes, summed per body
      const int *tag = mesh.tris[local_tri[j]].tag;
      for (int k = 0; k < 3; ++k) {
        if (!(owned & tr.carried & (1u << k))) continue;
        double *elastic_sum = &body_sums[jamrod::BODY_SUMS * mesh.carried_body[mesh.carried_of_tag[tag[k]]] + 9];
        for (int m = 0; m < 3; ++m) elastic_sum[m] += fe[k][m];
      }
    }
  }
}

void FixMembraneBag::post_force(int) {
  if (neighbor->lastcall != built_step) build_local();
  zones->evaluate();
  if (zones->dynamic()) zones->prematch();
  double **f = atom->f;
  const int nlocal = atom->nlocal;
  // only the bag's nodes carry a pressure force: their entries are the ones set, summed and read
  if (fpress.size() < 3 * (size_t)nlocal) fpress.resize(3 * (size_t)nlocal);
  for (const int i : local_nodes) fpress[3 * i] = fpress[3 * i + 1] = fpress[3 * i + 2] = 0.0;
  const int nzones = zones->size();
  skin_coef.resize(nzones);
  for (int z = 0; z < nzones; ++z) skin_coef[z] = -pressure * zones->level(z) / 6.0;  // (1/3)(1/2)
  const int nb = (int)bodies.list.size();
  body_sums.assign(jamrod::BODY_SUMS * nb, 0.0);
  body_totals.assign(jamrod::BODY_SUMS * nb, 0.0);

  stretch_and_press();
  for (size_t j = 0; j < local_base.size(); ++j)
    for (int m = 0; m < 3; ++m) f[local_base[j]][m] = 0.0;
  if (nb) {
    bodies.collect(local_cap, mesh, fpress, &body_sums[0]);
    MPI_Allreduce(&body_sums[0], &body_totals[0], jamrod::BODY_SUMS * nb, MPI_DOUBLE, MPI_SUM, world);
  }
  bodies.transfer(body_totals.data(), out_axial, out_press, out_disc);
  out_summed = 0;
  energy_sampled = false;
  stats_sampled = false;
}
