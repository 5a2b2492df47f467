/* fix membrane/bag: a sealed elastic bag of constant-strain triangles under follower pressure.

   Elasticity (St Venant-Kirchhoff in plane stress; e.g. Bonet & Wood, Nonlinear Continuum
   Mechanics for Finite Element Analysis, 2nd ed. 2008, ch. 6 and sec. 9.4 for the
   constant-strain triangle). Reference edges X2 - X1, X3 - X1 written in the triangle's own
   orthonormal plane basis (a along X2 - X1, b = n0 x a) give the 2x2 shape Dm; with the current
   edges Ds = [x2 - x1, x3 - x1] (3x2), F = Ds Dm^-1 maps the reference plane into space.
     C = F^T F, E = (C - I)/2, S = lambda tr(E) I + 2 mu E (2nd Piola-Kirchhoff),
     W = A0 T (lambda/2 (tr E)^2 + mu E:E),  dW/dF = A0 T F S,
     dW/dDs = A0 T F S Dm^-T: its columns are -f2 and -f3; f1 = -f2 - f3.
   W depends on x only through C, so it is invariant under rigid rotations exactly, for any
   rotation size. lambda = E NU/(1 - NU^2), mu = E/(2 (1 + NU)) are the plane-stress Lame
   constants: they are the 3-D SVK law with S33 = 0 condensed out (exact, S is linear in E),
   which also gives the thickness strain E33 = -NU/(1 - NU) tr E used for the Cauchy stress.

   Pressure: f = -P v A n = -P v (x2 - x1) x (x3 - x1)/2 per triangle, 1/3 per node. On a closed
   surface sum A n = 0, so a uniform level gives no net force.

   Cap on the core (tip_cap core): positions follow the last core segment by the smallest
   rotation Q (Rodrigues, Q = c I + [k]x + k k^T/(1 + c), k = t0 x t, c = t0 . t). The cap's
   summed force F and moment M (about the tip node) go to the core as F on the tip node plus
   the force pair f = (M_perp x t)/l on the tip node, -f on the node before: the pair's moment
   about the tip is (-l t) x (-f) = t x (M_perp x t) = M_perp, its net force 0, so the core
   receives the cap's force and its bending moment exactly.

   Discs on the core (role disc K): the same rigid-body rule with node K as the origin and the
   centred tangent t = (x_{K+1} - x_{K-1})/l, l = |x_{K+1} - x_{K-1}|: F on K, f = (M_perp x t)/l
   on K+1 and -f on K-1. Moment about K: (x_{K+1} - x_K) x f + (x_{K-1} - x_K) x (-f)
   = (x_{K+1} - x_{K-1}) x f = t x (M_perp x t) = M_perp; net force F + f - f = F. At the tip
   (K+1 absent) the pair sits on K and K-1: the cap's rule. Each body is one origin and frame, so
   a disc's transfer is exact for any shape of the core.

   Parallel design (as fix chain/kelvinvoigt): every rank computes each triangle with an owned
   node (ghost copies give the others) and adds forces to owned nodes only; the triangle
   lists are rebuilt when the neighbour lists are. Energies and statistics are counted by the
   owner of the first node. The rigid bodies' sums are one MPI_Allreduce of 12 doubles per body
   per step; each body's carrier and its two neighbours are summed onto every rank (21 doubles per
   body) before the bodies are placed. */

#include "fix_membrane_bag.h"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "atom.h"
#include "chain_gather.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "modify.h"
#include "neighbor.h"
#include "run_status.h"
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
// A septum's chambers are sampled this fraction of sqrt(2 A) off its plane (A its area).
const double SEPTUM_OFFSET = 0.01;
const double RESTART_VERSION = 2.0;
const int RESTART_HEAD = 7;   // version, triangles, carried nodes, tag checksum, free-cap mode, count of doubles, bodies
const int TRI_VALUES = 7;     // Dm^-1 (4), A0, zone (2)

// Deformation of a constant-strain triangle: F = [e1 e2] Dm^-1 (columns F0, F1), Green strain E,
// 2nd Piola-Kirchhoff stress S (plane-stress SVK).
struct Strain {
  double F0[3], F1[3];
  double E00, E11, E01, trE;
  double S00, S11, S01;
};

inline void strain_of(const double *D, const double *e1, const double *e2, double lam, double mu, Strain &s) {
  for (int m = 0; m < 3; ++m) {
    s.F0[m] = e1[m] * D[0] + e2[m] * D[2];
    s.F1[m] = e1[m] * D[1] + e2[m] * D[3];
  }
  s.E00 = 0.5 * (dot3(s.F0, s.F0) - 1.0);
  s.E11 = 0.5 * (dot3(s.F1, s.F1) - 1.0);
  s.E01 = 0.5 * dot3(s.F0, s.F1);
  s.trE = s.E00 + s.E11;
  s.S00 = lam * s.trE + 2.0 * mu * s.E00;
  s.S11 = lam * s.trE + 2.0 * mu * s.E11;
  s.S01 = 2.0 * mu * s.E01;
}

// The skin's energy as a quadratic form in the edges' Gram entries (docs/bag.md, set_gram_forms):
// d = (e1.e1, e1.e2, e2.e2) - gram0, w = K d (K symmetric, six entries K00 K01 K02 K11 K12 K22);
// W = d.w / 2, dW/de1 = 2 w0 e1 + w1 e2, dW/de2 = w1 e1 + 2 w2 e2.
inline void gram_work(const double *gram0, const double *K, const double *e1, const double *e2, double *d,
                      double *w) {
  d[0] = dot3(e1, e1) - gram0[0];
  d[1] = dot3(e1, e2) - gram0[1];
  d[2] = dot3(e2, e2) - gram0[2];
  w[0] = K[0] * d[0] + K[1] * d[1] + K[2] * d[2];
  w[1] = K[1] * d[0] + K[3] * d[1] + K[4] * d[2];
  w[2] = K[2] * d[0] + K[4] * d[1] + K[5] * d[2];
}

bool parse_int(const std::string &s, int &v) {
  char *end = NULL;
  const long x = strtol(s.c_str(), &end, 10);
  if (end == s.c_str() || *end != '\0') return false;
  v = (int)x;
  return true;
}
}  // namespace

FixMembraneBag::FixMembraneBag(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), zones(NULL), youngs(-1.0), thick(-1.0), poisson(-1.0), pressure(0.0), lam(0.0),
      mu(0.0), core_group(-1), core_bit(0), cap_mode(CAP_NONE), cap_body(-1), any_core_body(false),
      ncap(0), nskin_tri(0), tag_checksum(0.0), ref_set(false), ref_xmin(0.0), ref_xmax(0.0), ref_len(0.0), cur_len(0.0),
      cap_mass(0.0), cap_started(false), built_step(-1), energy_local(0.0), energy_sampled(false), stats_sampled(false), out_axial(0.0),
      out_press(0.0), out_disc(0.0), out_energy(0.0),
      out_strain(0.0), out_summed(0), work_committed(0.0), work_local(0.0), power_local(0.0), pend_local(0.0), power_restart(0.0),
      have_power_restart(false) {
  char msg[1024];
  zones = new jamrod::VacuumZones(lmp, STYLE);
  bool have[5] = {false, false, false, false, false};  // mesh youngs thickness poisson pressure
  int tip_choice = -1;                                  // -1 unset, 0 core, 1 free
  for (int k = 0; k < 3; ++k) cap_v[k] = cap_force[k] = 0.0;
  for (int k = 0; k < 3; ++k) out_stat[k] = 0.0;
  int iarg = 3;
  while (iarg < narg) {
    const int used = zones->parse(narg, arg, iarg);
    if (used) {
      iarg += used;
      continue;
    }
    const char *key = arg[iarg];
    if (iarg + 1 >= narg) {
      snprintf(msg, sizeof(msg), "%s: keyword '%s' needs a value", STYLE, key);
      error->all(FLERR, msg);
    }
    const char *value = arg[iarg + 1];
    if (strcmp(key, "mesh") == 0) {
      mesh_file = value;
      have[0] = true;
    } else if (strcmp(key, "youngs") == 0) {
      youngs = force->numeric(FLERR, value);
      have[1] = true;
      if (!(youngs > 0.0)) {
        snprintf(msg, sizeof(msg), "%s: youngs must be positive (skin Young's modulus, Pa), got %s", STYLE, value);
        error->all(FLERR, msg);
      }
    } else if (strcmp(key, "thickness") == 0) {
      thick = force->numeric(FLERR, value);
      have[2] = true;
      if (!(thick > 0.0)) {
        snprintf(msg, sizeof(msg), "%s: thickness must be positive (skin thickness, m), got %s", STYLE, value);
        error->all(FLERR, msg);
      }
    } else if (strcmp(key, "poisson") == 0) {
      poisson = force->numeric(FLERR, value);
      have[3] = true;
      if (!(poisson >= 0.0 && poisson <= 0.5)) {
        snprintf(msg, sizeof(msg), "%s: poisson must be in [0, 0.5] (skin Poisson ratio), got %s", STYLE, value);
        error->all(FLERR, msg);
      }
    } else if (strcmp(key, "pressure") == 0) {
      pressure = force->numeric(FLERR, value);
      have[4] = true;
    } else if (strcmp(key, "core") == 0) {
      core_name = value;
      core_group = group->find(value);
      if (core_group < 0) {
        snprintf(msg, sizeof(msg), "%s: core group '%s' does not exist (define it before the fix)", STYLE, value);
        error->all(FLERR, msg);
      }
      core_bit = group->bitmask[core_group];
    } else if (strcmp(key, "tip_cap") == 0) {
      if (strcmp(value, "core") == 0) tip_choice = 0;
      else if (strcmp(value, "free") == 0) tip_choice = 1;
      else {
        snprintf(msg, sizeof(msg), "%s: tip_cap must be core or free, got '%s'", STYLE, value);
        error->all(FLERR, msg);
      }
    } else {
      snprintf(msg, sizeof(msg),
               "%s: unknown keyword '%s' (expected mesh, youngs, thickness, poisson, pressure, level, region, tag, "
               "core, tip_cap)", STYLE, key);
      error->all(FLERR, msg);
    }
    iarg += 2;
  }
  const char *names[5] = {"mesh (mesh file)", "youngs (Pa)", "thickness (m)", "poisson (-)", "pressure (Pa)"};
  for (int k = 0; k < 5; ++k)
    if (!have[k]) {
      snprintf(msg, sizeof(msg), "%s: missing keyword %s", STYLE, names[k]);
      error->all(FLERR, msg);
    }
  if (!zones->has_default())
    error->all(FLERR, "Fix membrane/bag: missing keyword 'level' (default vacuum level in [0, 1] or v_name)");
  if (tip_choice == 0 && core_group < 0)
    error->all(FLERR, "Fix membrane/bag: tip_cap core needs keyword 'core' (group of the core chain)");
  if (core_group == igroup) error->all(FLERR, "Fix membrane/bag: the bag group and the core group must differ");
  if (domain->dimension != 3) error->all(FLERR, "Fix membrane/bag: needs dimension 3");
  lam = youngs * poisson / (1.0 - poisson * poisson);
  mu = youngs / (2.0 * (1.0 + poisson));

  read_mesh();
  if (cap_body >= 0) {
    if (tip_choice == 1) cap_mode = CAP_FREE;
    else if (core_group >= 0) cap_mode = CAP_CORE;
    else {
      int n = 0;
      for (size_t k = 0; k < carried_body.size(); ++k) n += carried_body[k] == cap_body;
      snprintf(msg, sizeof(msg),
               "%s: mesh %s has %d cap nodes but neither 'core CORE_GROUP' (cap on the core's tip) nor "
               "'tip_cap free' is given", STYLE, mesh_file.c_str(), n);
      error->all(FLERR, msg);
    }
  }
  for (size_t b = 0; b < bodies.size(); ++b) {
    bodies[b].on_core = (int)b != cap_body || cap_mode == CAP_CORE;
    if (bodies[b].key > 0 && core_group < 0) {
      snprintf(msg, sizeof(msg), "%s: mesh %s:%d: a node of role 'disc %d' needs keyword 'core CORE_GROUP' (the "
               "disc is carried by core node %d)", STYLE, mesh_file.c_str(), bodies[b].line, bodies[b].key,
               bodies[b].key);
      error->all(FLERR, msg);
    }
    if (bodies[b].on_core) any_core_body = true;
  }

  scalar_flag = 1;
  vector_flag = 1;
  size_vector = 8;
  global_freq = 1;
  extscalar = 1;
  extvector = -1;
  extlist = new int[8];
  extlist[0] = extlist[1] = extlist[2] = extlist[3] = extlist[7] = 1;
  extlist[4] = extlist[5] = extlist[6] = 0;
  restart_global = 1;
  // The free cap is integrated here, but the flag stays 0: LIGGGHTS would count the skin nodes of
  // GROUP as integrated twice; check_integrators() refuses other integrators on cap and base nodes.
  time_integrate = 0;
}

FixMembraneBag::~FixMembraneBag() { delete zones; }

int FixMembraneBag::setmask() {
  int mask = POST_FORCE | END_OF_STEP;
  if (any_core_body) mask |= POST_INTEGRATE;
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
  std::ifstream in(mesh_file.c_str());
  if (!in) mesh_error(0, "cannot open the file");
  char what[768];
  int nnodes = -1, ntris = -1, section = 0;  // 0 header, 1 Nodes, 2 Triangles
  int line_no = 0;
  std::string raw;
  std::vector<int> tags, roles, lines, keys_in;
  while (std::getline(in, raw)) {
    ++line_no;
    const size_t hash = raw.find('#');
    std::string text = hash == std::string::npos ? raw : raw.substr(0, hash);
    std::istringstream ss(text);
    std::vector<std::string> w;
    std::string word;
    while (ss >> word) w.push_back(word);
    if (w.empty()) continue;
    if (w.size() == 1 && w[0] == "Nodes") {
      if (section != 0 || nnodes < 0 || ntris < 0) mesh_error(line_no, "'Nodes' needs the 'nodes N' and 'triangles M' lines before it");
      section = 1;
      continue;
    }
    if (w.size() == 1 && w[0] == "Triangles") {
      if (section != 1) mesh_error(line_no, "'Triangles' must follow the Nodes section");
      if ((int)tags.size() != nnodes) {
        snprintf(what, sizeof(what), "the Nodes section has %d lines, the header says nodes %d", (int)tags.size(), nnodes);
        mesh_error(line_no, what);
      }
      section = 2;
      continue;
    }
    if (section == 0) {
      int n = 0;
      if (w.size() != 2 || (w[0] != "nodes" && w[0] != "triangles") || !parse_int(w[1], n) || n < 1) {
        snprintf(what, sizeof(what), "expected 'nodes N' or 'triangles M' (N, M >= 1), got '%s'", text.c_str());
        mesh_error(line_no, what);
      }
      if (w[0] == "nodes") nnodes = n;
      else ntris = n;
    } else if (section == 1) {
      int tag = 0, key = 0;
      const bool disc = w.size() == 3 && w[1] == "disc";
      if (!(w.size() == 2 || disc) || !parse_int(w[0], tag) || tag < 1 ||
          (!disc && w[1] != "skin" && w[1] != "base" && w[1] != "cap") || (disc && (!parse_int(w[2], key) || key < 1))) {
        snprintf(what, sizeof(what), "expected 'TAG ROLE' (TAG >= 1, ROLE skin, base, cap or disc K with K >= 1 a core "
                 "atom ID), got '%s'", text.c_str());
        mesh_error(line_no, what);
      }
      if ((int)tags.size() >= nnodes) {
        snprintf(what, sizeof(what), "more node lines than nodes %d", nnodes);
        mesh_error(line_no, what);
      }
      tags.push_back(tag);
      roles.push_back(w[1] == "skin" ? SKIN : (w[1] == "base" ? BASE : CAP));
      keys_in.push_back(disc ? key : (w[1] == "cap" ? -1 : 0));
      lines.push_back(line_no);
    } else {
      Tri tr;
      if (w.size() != 4 || !parse_int(w[0], tr.tag[0]) || !parse_int(w[1], tr.tag[1]) ||
          !parse_int(w[2], tr.tag[2]) || (w[3] != "skin" && w[3] != "septum")) {
        snprintf(what, sizeof(what), "expected 'T1 T2 T3 KIND' (atom IDs, KIND skin or septum), got '%s'", text.c_str());
        mesh_error(line_no, what);
      }
      if ((int)tris.size() >= ntris) {
        snprintf(what, sizeof(what), "more triangle lines than triangles %d", ntris);
        mesh_error(line_no, what);
      }
      tr.septum = w[3] == "septum";
      tr.line = line_no;
      tr.elastic = 0;
      for (int m = 0; m < 4; ++m) tr.dinv[m] = 0.0;
      tr.area0 = 0.0;
      tr.zone[0] = tr.zone[1] = 0;
      tris.push_back(tr);
    }
  }
  if (section != 2) mesh_error(0, "no 'Triangles' section");
  if ((int)tris.size() != ntris) {
    snprintf(what, sizeof(what), "the Triangles section has %d lines, the header says triangles %d", (int)tris.size(), ntris);
    mesh_error(0, what);
  }
  // nodes: sorted tags, roles, no repeats
  std::vector<int> order(tags.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = (int)k;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return tags[a] < tags[b]; });
  node_tag.resize(tags.size());
  node_role.resize(tags.size());
  node_line.resize(tags.size());
  node_key.resize(tags.size());
  for (size_t k = 0; k < order.size(); ++k) {
    node_tag[k] = tags[order[k]];
    node_role[k] = roles[order[k]];
    node_line[k] = lines[order[k]];
    node_key[k] = keys_in[order[k]];
    if (k > 0 && node_tag[k] == node_tag[k - 1]) {
      snprintf(what, sizeof(what), "node %d is listed twice (line %d and line %d)", node_tag[k], node_line[k - 1],
               node_line[k]);
      mesh_error(node_line[k], what);
    }
  }
  const int maxtag = node_tag.back();
  node_of_tag.assign(maxtag + 1, -1);
  cap_of_tag.assign(maxtag + 1, -1);
  ncap = 0;
  // rigid bodies: the cap (key -1) first, then one per disc key, ascending
  std::vector<int> body_keys;
  for (size_t k = 0; k < node_tag.size(); ++k)
    if (node_role[k] == CAP) body_keys.push_back(node_key[k]);
  std::sort(body_keys.begin(), body_keys.end());
  body_keys.erase(std::unique(body_keys.begin(), body_keys.end()), body_keys.end());
  bodies.assign(body_keys.size(), Body());
  for (size_t b = 0; b < bodies.size(); ++b) {
    Body &bd = bodies[b];
    bd.key = body_keys[b];
    bd.line = 0;
    bd.on_core = false;
    bd.carrier = bd.before = bd.after = -1;
    for (int m = 0; m < 3; ++m) bd.t0[m] = 0.0;
    for (int a = 0; a < 3; ++a)
      for (int m = 0; m < 3; ++m) bd.x[a][m] = bd.v[a][m] = 0.0;
    if (bd.key == -1) cap_body = (int)b;
  }
  carried_body.clear();
  for (size_t k = 0; k < node_tag.size(); ++k) {
    node_of_tag[node_tag[k]] = (int)k;
    if (node_role[k] != CAP) continue;
    cap_of_tag[node_tag[k]] = ncap++;
    const int b = (int)(std::lower_bound(body_keys.begin(), body_keys.end(), node_key[k]) - body_keys.begin());
    carried_body.push_back(b);
    if (bodies[b].line == 0 || node_line[k] < bodies[b].line) bodies[b].line = node_line[k];
  }
  // triangles: known tags, three different nodes, no repeats
  std::vector<std::pair<long long, int> > keys;  // sorted tag triple -> triangle
  const long long base = (long long)maxtag + 1;
  nskin_tri = 0;
  // FNV-1a over the triangles' tags in file order and their kinds (a reordered or edited mesh
  // changes it), kept to 52 bits so the restart file's double holds it exactly
  unsigned long long hash = 1469598103934665603ULL;
  for (size_t e = 0; e < tris.size(); ++e) {
    Tri &tr = tris[e];
    for (int m = 0; m < 3; ++m) {
      const int t = tr.tag[m];
      if (t < 1 || t > maxtag || node_of_tag[t] < 0) {
        snprintf(what, sizeof(what), "triangle node %d is not in the Nodes section", t);
        mesh_error(tr.line, what);
      }
      if (node_role[node_of_tag[t]] == SKIN) tr.elastic = 1;  // either kind: all-rigid triangles store nothing
    }
    if (tr.tag[0] == tr.tag[1] || tr.tag[1] == tr.tag[2] || tr.tag[0] == tr.tag[2]) {
      snprintf(what, sizeof(what), "triangle %d %d %d repeats a node", tr.tag[0], tr.tag[1], tr.tag[2]);
      mesh_error(tr.line, what);
    }
    nskin_tri += tr.elastic;
    int s[3] = {tr.tag[0], tr.tag[1], tr.tag[2]};
    std::sort(s, s + 3);
    keys.push_back(std::make_pair(((long long)s[0] * base + s[1]) * base + s[2], (int)e));
    const unsigned long long words[4] = {(unsigned long long)tr.tag[0], (unsigned long long)tr.tag[1],
                                         (unsigned long long)tr.tag[2], (unsigned long long)tr.septum};
    for (int m = 0; m < 4; ++m) {
      hash ^= words[m];
      hash *= 1099511628211ULL;
    }
  }
  tag_checksum = (double)(hash & ((1ULL << 52) - 1));
  std::sort(keys.begin(), keys.end());
  for (size_t k = 1; k < keys.size(); ++k)
    if (keys[k].first == keys[k - 1].first) {
      const int a = std::min(keys[k].second, keys[k - 1].second), b = std::max(keys[k].second, keys[k - 1].second);
      snprintf(what, sizeof(what), "triangle %d %d %d repeats the triangle of line %d", tris[b].tag[0], tris[b].tag[1],
               tris[b].tag[2], tris[a].line);
      mesh_error(tris[b].line, what);
    }
  check_closed();
}

// Skin triangles: every edge in exactly two, traversed in opposite directions (a closed,
// consistently oriented surface). Septum triangles: an edge in one septum triangle lies on the
// skin (the disc's rim), an edge in two is traversed oppositely.
void FixMembraneBag::check_closed() {
  char what[768];
  struct Edge {
    long long key;
    int tri, dir;
    bool operator<(const Edge &o) const { return key < o.key || (key == o.key && tri < o.tri); }
  };
  const long long base = (long long)node_of_tag.size();
  std::vector<Edge> skin, septum;
  for (size_t e = 0; e < tris.size(); ++e)
    for (int m = 0; m < 3; ++m) {
      const int a = tris[e].tag[m], b = tris[e].tag[(m + 1) % 3];
      Edge ed = {(long long)std::min(a, b) * base + std::max(a, b), (int)e, a < b ? 1 : -1};
      (tris[e].septum ? septum : skin).push_back(ed);
    }
  std::sort(skin.begin(), skin.end());
  std::sort(septum.begin(), septum.end());
  for (int pass = 0; pass < 2; ++pass) {
    const std::vector<Edge> &list = pass ? septum : skin;
    for (size_t k = 0; k < list.size();) {
      size_t j = k;
      while (j < list.size() && list[j].key == list[k].key) ++j;
      const int count = (int)(j - k);
      const int a = (int)(list[k].key / base), b = (int)(list[k].key % base);
      const Tri &t1 = tris[list[k].tri];
      if (pass == 0 && count == 1) {
        snprintf(what, sizeof(what),
                 "caps that do not close: edge %d-%d belongs to one skin triangle only (%d %d %d at line %d); every "
                 "edge must be shared by exactly two", a, b, t1.tag[0], t1.tag[1], t1.tag[2], t1.line);
        mesh_error(t1.line, what);
      }
      if (pass == 1 && count == 1) {
        const Edge probe = {list[k].key, -1, 0};
        const std::vector<Edge>::const_iterator it = std::lower_bound(skin.begin(), skin.end(), probe);
        if (it == skin.end() || it->key != list[k].key) {
          snprintf(what, sizeof(what),
                   "caps that do not close: septum edge %d-%d (triangle %d %d %d) is neither shared with another "
                   "septum triangle nor on the skin", a, b, t1.tag[0], t1.tag[1], t1.tag[2]);
          mesh_error(t1.line, what);
        }
      }
      if (count > 2) {
        snprintf(what, sizeof(what), "edge %d-%d belongs to %d %s triangles (lines %d, %d, %d...): the surface "
                 "must be a closed 2-manifold", a, b, count, pass ? "septum" : "skin", t1.line,
                 tris[list[k + 1].tri].line, tris[list[k + 2].tri].line);
        mesh_error(t1.line, what);
      }
      if (count == 2 && list[k].dir == list[k + 1].dir) {
        const Tri &t2 = tris[list[k + 1].tri];
        snprintf(what, sizeof(what),
                 "triangles %d %d %d (line %d) and %d %d %d (line %d) traverse their shared edge %d-%d in the same "
                 "direction: order every triangle so (x2 - x1) x (x3 - x1) points out", t1.tag[0], t1.tag[1],
                 t1.tag[2], t1.line, t2.tag[0], t2.tag[1], t2.tag[2], t2.line, a, b);
        mesh_error(t2.line, what);
      }
      k = j;
    }
  }
}

// Positions of every mesh node (4 per node: x and an owner count) and, appended, of each core-carried
// body's carrier, the node before and the node after it, summed from their owners. Checks that every
// node exists, once, in GROUP.
void FixMembraneBag::gather_reference(std::vector<double> &pos) {
  char msg[1024];
  const int n = (int)node_tag.size();
  std::vector<int> extra_tag;
  for (size_t b = 0; b < bodies.size(); ++b)
    if (bodies[b].on_core) {
      extra_tag.push_back(bodies[b].carrier);
      extra_tag.push_back(bodies[b].before);
      extra_tag.push_back(bodies[b].after);
    }
  const int extra = (int)extra_tag.size();
  std::vector<double> mine(4 * (n + extra), 0.0);
  pos.assign(4 * (n + extra), 0.0);
  int stray = -1, outside = 0, not_in_group = 0;
  for (int i = 0; i < atom->nlocal; ++i) {
    const int t = atom->tag[i];
    const int k = (t >= 0 && t < (int)node_of_tag.size()) ? node_of_tag[t] : -1;
    if (k < 0 && (atom->mask[i] & groupbit)) {
      stray = t;
      ++outside;
    }
    if (k >= 0 && !(atom->mask[i] & groupbit)) not_in_group = std::max(not_in_group, t);
    if (k < 0) continue;
    for (int m = 0; m < 3; ++m) mine[4 * k + m] = atom->x[i][m];
    mine[4 * k + 3] += 1.0;
  }
  for (int j = 0; j < extra; ++j) {
    const int i = atom->map(extra_tag[j]);
    if (i < 0 || i >= atom->nlocal) continue;
    for (int m = 0; m < 3; ++m) mine[4 * (n + j) + m] = atom->x[i][m];
    mine[4 * (n + j) + 3] += 1.0;
  }
  int local[3] = {outside, stray, not_in_group}, total[3];
  MPI_Allreduce(&local[0], &total[0], 1, MPI_INT, MPI_SUM, world);
  MPI_Allreduce(&local[1], &total[1], 2, MPI_INT, MPI_MAX, world);
  if (total[2]) {
    snprintf(msg, sizeof(msg), "%s: mesh %s:%d: node %d is not in group %s", STYLE, mesh_file.c_str(),
             node_line[node_of_tag[total[2]]], total[2], group->names[igroup]);
    error->all(FLERR, msg);
  }
  if (total[0]) {
    snprintf(msg, sizeof(msg), "%s: %d atoms of group %s are not mesh nodes (e.g. atom %d): list them in %s",
             STYLE, total[0], group->names[igroup], total[1], mesh_file.c_str());
    error->all(FLERR, msg);
  }
  MPI_Allreduce(&mine[0], &pos[0], 4 * (n + extra), MPI_DOUBLE, MPI_SUM, world);
  for (int k = 0; k < n + extra; ++k)
    if (pos[4 * k + 3] != 1.0) {
      const int t = k < n ? node_tag[k] : extra_tag[k - n];
      snprintf(msg, sizeof(msg), "%s: %s %d %s", STYLE, k < n ? "mesh node" : "core atom", t,
               pos[4 * k + 3] == 0.0 ? "does not exist (atom IDs as in the data file)" : "is owned twice");
      error->all(FLERR, msg);
    }
}

int FixMembraneBag::tri_zone(const double *c) const {
  double p[3] = {c[0], c[1], c[2]};
  return zones->zone_of(p);
}

// Reference shapes, static zones, the x-range, the tip frame and the cap offsets.
void FixMembraneBag::set_reference(const std::vector<double> &pos) {
  char msg[1024];
  zones->prematch();
  ref_xmin = 1e300;
  ref_xmax = -1e300;
  for (size_t k = 0; k < node_tag.size(); ++k) {
    ref_xmin = std::min(ref_xmin, pos[4 * k]);
    ref_xmax = std::max(ref_xmax, pos[4 * k]);
  }
  double volume = 0.0;
  for (size_t e = 0; e < tris.size(); ++e) {
    Tri &tr = tris[e];
    const double *X[3];
    for (int m = 0; m < 3; ++m) X[m] = &pos[4 * node_of_tag[tr.tag[m]]];
    double e1[3], e2[3], cr[3], c[3];
    sub3(X[1], X[0], e1);
    sub3(X[2], X[0], e2);
    cross3(e1, e2, cr);
    const double l1 = std::sqrt(dot3(e1, e1)), twice_area = std::sqrt(dot3(cr, cr));
    if (!(twice_area > 1e-12 * l1 * l1) || !(l1 > 0.0)) {
      snprintf(msg, sizeof(msg), "%s: mesh %s:%d: triangle %d %d %d has no area at the reference", STYLE,
               mesh_file.c_str(), tr.line, tr.tag[0], tr.tag[1], tr.tag[2]);
      error->all(FLERR, msg);
    }
    // plane basis a = e1/|e1|, b = n0 x a; Dm = [[|e1|, e2.a], [0, e2.b]]
    double a[3], n0[3], b[3];
    for (int m = 0; m < 3; ++m) {
      a[m] = e1[m] / l1;
      n0[m] = cr[m] / twice_area;
    }
    cross3(n0, a, b);
    const double d11 = l1, d12 = dot3(e2, a), d22 = dot3(e2, b);
    tr.dinv[0] = 1.0 / d11;
    tr.dinv[1] = -d12 / (d11 * d22);
    tr.dinv[2] = 0.0;
    tr.dinv[3] = 1.0 / d22;
    tr.area0 = 0.5 * twice_area;
    for (int m = 0; m < 3; ++m) c[m] = (X[0][m] + X[1][m] + X[2][m]) / 3.0;
    if (tr.septum) {
      const double off = SEPTUM_OFFSET * std::sqrt(twice_area);
      double po[3], pi[3];
      for (int m = 0; m < 3; ++m) {
        po[m] = c[m] + off * n0[m];
        pi[m] = c[m] - off * n0[m];
      }
      tr.zone[0] = tri_zone(po);
      tr.zone[1] = tri_zone(pi);
    } else {
      tr.zone[0] = tri_zone(c);
      tr.zone[1] = 0;
      volume += dot3(X[0], cr) / 6.0;
    }
    double e3[3];
    sub3(X[2], X[1], e3);
    ref_len = std::max(ref_len, std::max(l1, std::max(std::sqrt(dot3(e2, e2)), std::sqrt(dot3(e3, e3)))));
  }
  if (!(volume > 0.0)) {
    snprintf(msg, sizeof(msg), "%s: mesh %s encloses the volume %g m^3 <= 0: its triangles point in; order each "
             "so (x2 - x1) x (x3 - x1) points out of the bag", STYLE, mesh_file.c_str(), volume);
    error->all(FLERR, msg);
  }
  // each core-carried body: t0 from its carrier's neighbours, its nodes' offsets from the carrier
  const int n = (int)node_tag.size();
  std::vector<int> slot(bodies.size(), -1);
  for (size_t b = 0, j = 0; b < bodies.size(); ++b) {
    if (!bodies[b].on_core) continue;
    slot[b] = n + 3 * (int)j++;
    const double *xb = &pos[4 * (slot[b] + 1)], *xa = &pos[4 * (slot[b] + 2)];
    double d[3];
    sub3(xa, xb, d);
    const double l = std::sqrt(dot3(d, d));
    if (!(l > 0.0)) {
      snprintf(msg, sizeof(msg), "%s: core atoms %d and %d (the frame of the body on core atom %d) coincide", STYLE,
               bodies[b].before, bodies[b].after, bodies[b].carrier);
      error->all(FLERR, msg);
    }
    for (int m = 0; m < 3; ++m) bodies[b].t0[m] = d[m] / l;
  }
  cap_offset.assign(3 * ncap, 0.0);
  for (int k = 0; k < n; ++k) {
    if (node_role[k] != CAP) continue;
    const int c = cap_of_tag[node_tag[k]], b = carried_body[c];
    if (slot[b] < 0) continue;
    for (int m = 0; m < 3; ++m) cap_offset[3 * c + m] = pos[4 * k + m] - pos[4 * slot[b] + m];
  }
  ref_set = true;
}

// The elastic energy of a constant-strain triangle as a quadratic form in the Gram entries
// g = (e1.e1, e1.e2, e2.e2) of its current edges e1 = x2 - x1, e2 = x3 - x1. The Green strain
// E = (A^T G A - I) / 2, A = Dm^-1 and G = [[g0, g1], [g1, g2]], is affine in g and zero at the
// reference g_ref = (Dm^T Dm entries), so E = sum_a (g_a - g_ref_a) M_a with M_0 = r0 r0^T / 2,
// M_1 = (r0 r1^T + r1 r0^T) / 2, M_2 = r1 r1^T / 2 (r0, r1 the rows of A), and the plane-stress
// St Venant-Kirchhoff energy A0 t (lambda (tr E)^2 / 2 + mu E:E) is W = d^T K d / 2, d = g - g_ref,
// K_ab = A0 t (lambda tr M_a tr M_b + 2 mu M_a : M_b): the same W and forces as F S Dm^-T, with
// neither F nor S formed in the step.
void FixMembraneBag::set_gram_forms() {
  for (size_t e = 0; e < tris.size(); ++e) {
    Tri &tr = tris[e];
    tr.carried = 0;
    for (int m = 0; m < 3; ++m)
      if (cap_of_tag[tr.tag[m]] >= 0) tr.carried |= 1 << m;
    const double *A = tr.dinv;
    const double r0[2] = {A[0], A[1]}, r1[2] = {A[2], A[3]};
    double M[3][2][2];
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) {
        M[0][i][j] = 0.5 * r0[i] * r0[j];
        M[1][i][j] = 0.5 * (r0[i] * r1[j] + r1[i] * r0[j]);
        M[2][i][j] = 0.5 * r1[i] * r1[j];
      }
    // Dm = A^-1 (upper triangular, set_reference): its columns are the reference edges in the plane
    const double det = A[0] * A[3] - A[1] * A[2];
    const double dm[4] = {A[3] / det, -A[1] / det, -A[2] / det, A[0] / det};
    tr.gram0[0] = dm[0] * dm[0] + dm[2] * dm[2];
    tr.gram0[1] = dm[0] * dm[1] + dm[2] * dm[3];
    tr.gram0[2] = dm[1] * dm[1] + dm[3] * dm[3];
    const double vol0 = tr.area0 * thick;
    double tr_m[3];
    for (int a = 0; a < 3; ++a) tr_m[a] = M[a][0][0] + M[a][1][1];
    int k = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = a; b < 3; ++b) {
        double mm = 0.0;
        for (int i = 0; i < 2; ++i)
          for (int j = 0; j < 2; ++j) mm += M[a][i][j] * M[b][i][j];
        tr.hess[k++] = vol0 * (lam * tr_m[a] * tr_m[b] + 2.0 * mu * mm);
      }
  }
}

void FixMembraneBag::init() {
  if (!atom->tag_enable || atom->map_style == 0)
    error->all(FLERR, "Fix membrane/bag: atoms need IDs and a map (atom_modify map array)");
  if (domain->xperiodic || domain->yperiodic || domain->zperiodic)
    error->all(FLERR, "Fix membrane/bag: needs a non-periodic box (triangles are not unwrapped)");
  zones->init();
  if (any_core_body) resolve_bodies();
  std::vector<double> pos;
  gather_reference(pos);
  if (!ref_set) set_reference(pos);
  set_gram_forms();
  cur_len = 0.0;
  for (size_t e = 0; e < tris.size(); ++e)
    for (int m = 0; m < 3; ++m) {
      double d[3];
      sub3(&pos[4 * node_of_tag[tris[e].tag[(m + 1) % 3]]], &pos[4 * node_of_tag[tris[e].tag[m]]], d);
      cur_len = std::max(cur_len, std::sqrt(dot3(d, d)));
    }
  check_integrators();
}

// Each core-carried body's carrier and neighbours in the core chain (ascending IDs).
void FixMembraneBag::resolve_bodies() {
  char msg[1024];
  core_group = group->find(core_name.c_str());
  if (core_group < 0) {
    snprintf(msg, sizeof(msg), "%s: core group '%s' no longer exists", STYLE, core_name.c_str());
    error->all(FLERR, msg);
  }
  core_bit = group->bitmask[core_group];
  const std::vector<int> chain = jamrod::gather_chain_ids(world, atom->mask, atom->tag, atom->nlocal, core_bit);
  const int nc = (int)chain.size();
  if (nc < 2) {
    snprintf(msg, sizeof(msg), "%s: core group '%s' has %d atoms, a carried body's frame needs 2", STYLE,
             core_name.c_str(), nc);
    error->all(FLERR, msg);
  }
  for (size_t b = 0; b < bodies.size(); ++b) {
    Body &bd = bodies[b];
    if (!bd.on_core) continue;
    const int j = bd.key == -1 ? nc - 1 : jamrod::chain_index(chain, bd.key);
    if (j < 0) {
      snprintf(msg, sizeof(msg), "%s: mesh %s:%d: disc %d: atom %d is not in the core group '%s' (atoms %d..%d)",
               STYLE, mesh_file.c_str(), bd.line, bd.key, bd.key, core_name.c_str(), chain.front(), chain.back());
      error->all(FLERR, msg);
    }
    if (j == 0) {
      snprintf(msg, sizeof(msg), "%s: mesh %s:%d: disc %d: atom %d is the core's first atom; a disc's frame needs "
               "a node before it (a disc at the clamp is a held `base`)", STYLE, mesh_file.c_str(), bd.line, bd.key,
               bd.key);
      error->all(FLERR, msg);
    }
    bd.carrier = chain[j];
    bd.before = chain[j - 1];
    bd.after = j + 1 < nc ? chain[j + 1] : chain[j];
  }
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
      const int k = (t < (int)node_of_tag.size()) ? node_of_tag[t] : -1;
      if (k < 0) continue;
      ++local[node_role[k]];
    }
    MPI_Allreduce(local, total, 3, MPI_INT, MPI_SUM, world);
    // a rolling skin node would turn the beads' friction into its own spin
    if (total[SKIN] && strcmp(other->style, "nve/sphere") == 0 && comm->me == 0) {
      snprintf(msg, sizeof(msg),
               "%s: fix %s (nve/sphere) spins %d skin nodes: the beads' friction on the skin turns them; "
               "integrate the skin with fix nve (translation only)", STYLE, other->id, total[SKIN]);
      error->warning(FLERR, msg);
    }
    total[0] = total[CAP];
    total[1] = total[BASE];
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

// Triangles with an owned node, their local atoms; owned cap and base nodes.
void FixMembraneBag::build_local() {
  char msg[1024];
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
    const Tri &tr = tris[e];
    int idx[3];
    bool owned = false;
    for (int m = 0; m < 3; ++m) {
      idx[m] = tr.tag[m] <= tagmax ? atom->map(tr.tag[m]) : -1;
      if (idx[m] >= 0 && idx[m] < nlocal) owned = true;
    }
    if (!owned) continue;
    if (idx[0] < 0 || idx[1] < 0 || idx[2] < 0) {
      if (missing < 0) {
        missing = (int)e;
        missing_tag = idx[0] < 0 ? tr.tag[0] : (idx[1] < 0 ? tr.tag[1] : tr.tag[2]);
      }
      continue;
    }
    local_tri.push_back((int)e);
    for (int m = 0; m < 3; ++m) local_idx.push_back(idx[m]);
    local_owned.push_back((unsigned char)((idx[0] < nlocal) | (idx[1] < nlocal) << 1 | (idx[2] < nlocal) << 2));
  }
  // collective (every rank rebuilds at the same step): the first triangle a rank cannot complete
  int local[2] = {missing < 0 ? -1 : missing, missing < 0 ? -1 : comm->me}, total[2];
  MPI_Allreduce(local, total, 2, MPI_INT, MPI_MAX, world);
  if (total[0] >= 0) {
    int tag_local = missing == total[0] ? missing_tag : -1, tag_total;
    MPI_Allreduce(&tag_local, &tag_total, 1, MPI_INT, MPI_MAX, world);
    const Tri &tr = tris[total[0]];
    snprintf(msg, sizeof(msg),
             JAMROD_STATUS_FAILED
             "%s: triangle %d %d %d (mesh %s:%d): node %d is neither owned nor a ghost on a rank that owns "
             "another of its nodes: it left the box (lost), or the triangle stretched beyond the ghost cutoff, "
             "which must reach the longest edge (%g m at set-up, %g m requested with margin; `communicate single "
             "cutoff C` raises it)",
             STYLE, tr.tag[0], tr.tag[1], tr.tag[2], mesh_file.c_str(), tr.line, tag_total,
             std::max(ref_len, cur_len), extend_cut_ghost());
    error->all(FLERR, msg);
  }
  for (int i = 0; i < nlocal; ++i) {
    const int t = atom->tag[i];
    const int k = t < (int)node_of_tag.size() ? node_of_tag[t] : -1;
    if (k < 0) continue;
    local_nodes.push_back(i);
    if (node_role[k] == CAP) local_cap.push_back(i);
    if (node_role[k] == BASE) local_base.push_back(i);
  }
  built_step = neighbor->lastcall;
}

// Each core-carried body's carrier, the node before and the node after it, on every rank.
void FixMembraneBag::gather_bodies() {
  char msg[512];
  const int nb = (int)bodies.size(), per = 21;  // 3 atoms x (x, v) + 3 owner counts
  std::vector<double> mine(per * nb, 0.0), all(per * nb, 0.0);
  for (int b = 0; b < nb; ++b) {
    if (!bodies[b].on_core) continue;
    const int tags[3] = {bodies[b].carrier, bodies[b].before, bodies[b].after};
    for (int a = 0; a < 3; ++a) {
      const int i = atom->map(tags[a]);
      if (i < 0 || i >= atom->nlocal) continue;
      for (int m = 0; m < 3; ++m) {
        mine[per * b + 6 * a + m] = atom->x[i][m];
        mine[per * b + 6 * a + 3 + m] = atom->v[i][m];
      }
      mine[per * b + 18 + a] = 1.0;
    }
  }
  if (nb) MPI_Allreduce(&mine[0], &all[0], per * nb, MPI_DOUBLE, MPI_SUM, world);
  for (int b = 0; b < nb; ++b) {
    Body &bd = bodies[b];
    if (!bd.on_core) continue;
    const int tags[3] = {bd.carrier, bd.before, bd.after};
    for (int a = 0; a < 3; ++a) {
      const double c = all[per * b + 18 + a];
      if (c != 1.0) {
        snprintf(msg, sizeof(msg), JAMROD_STATUS_FAILED "%s: core atom %d is %s", STYLE, tags[a],
                 c == 0.0 ? "lost" : "owned twice");
        error->all(FLERR, msg);
      }
      for (int m = 0; m < 3; ++m) {
        bd.x[a][m] = all[per * b + 6 * a + m];
        bd.v[a][m] = all[per * b + 6 * a + 3 + m];
      }
    }
  }
}

// Q (row major 3x3) taking the body's t0 to its current direction t = (x_after - x_before)/l, the
// angular velocity w of that rotation, t and l.
void FixMembraneBag::body_frame(const Body &bd, double *q, double *w, double *t, double &len) {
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
             STYLE, bd.carrier, c);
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
void FixMembraneBag::place_cap() {
  const int nb = (int)bodies.size();
  std::vector<double> qs(9 * nb), ws(3 * nb);
  for (int b = 0; b < nb; ++b) {
    if (!bodies[b].on_core) continue;
    double t[3], len;
    body_frame(bodies[b], &qs[9 * b], &ws[3 * b], t, len);
  }
  double **x = atom->x, **v = atom->v, **omega = atom->omega;
  for (size_t j = 0; j < local_cap.size(); ++j) {
    const int i = local_cap[j];
    const int c = cap_of_tag[atom->tag[i]], b = carried_body[c];
    const Body &bd = bodies[b];
    if (!bd.on_core) continue;
    const double *d = &cap_offset[3 * c], *q = &qs[9 * b], *w = &ws[3 * b];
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

void FixMembraneBag::setup(int vflag) {
  build_local();
  // the previous run's pressure work, closed at its last step (trapezoid end)
  if (comm->me != 0) work_committed = 0.0;
  double part = work_committed + work_local - pend_local, total = 0.0;
  MPI_Allreduce(&part, &total, 1, MPI_DOUBLE, MPI_SUM, world);
  work_committed = comm->me == 0 ? total : 0.0;
  work_local = pend_local = 0.0;
  if (any_core_body) gather_bodies();
  if (cap_mode == CAP_FREE) {
    double mine[4] = {0.0, 0.0, 0.0, 0.0}, all[4];
    for (size_t j = 0; j < local_cap.size(); ++j) {
      const int i = local_cap[j];
      if (carried_body[cap_of_tag[atom->tag[i]]] != cap_body) continue;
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
    for (size_t j = 0; j < local_cap.size(); ++j)
      if (carried_body[cap_of_tag[atom->tag[local_cap[j]]]] == cap_body)
        for (int k = 0; k < 3; ++k) atom->v[local_cap[j]][k] = cap_v[k];
  }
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

// Sum of f_pressure . v over the owned bag nodes (forces of this step's post_force; atoms migrate
// only at a re-neighbouring, after which post_force, or an earlier read of the outputs, rebuilds
// local_nodes before any power is summed).
double FixMembraneBag::power_at_step() const {
  double **v = atom->v;
  double p = 0.0;
  for (const int i : local_nodes) p += dot3(&fpress[3 * i], v[i]);
  return p;
}

void FixMembraneBag::initial_integrate(int) {
  const double dtf = 0.5 * update->dt * force->ftm2v, dt = update->dt;
  for (int k = 0; k < 3; ++k) cap_v[k] += dtf * cap_force[k] / cap_mass;
  double **x = atom->x, **v = atom->v;
  for (size_t j = 0; j < local_cap.size(); ++j) {
    const int i = local_cap[j];
    if (carried_body[cap_of_tag[atom->tag[i]]] != cap_body) continue;
    for (int k = 0; k < 3; ++k) {
      x[i][k] += dt * cap_v[k];
      v[i][k] = cap_v[k];
    }
  }
}

void FixMembraneBag::final_integrate() {
  const double dtf = 0.5 * update->dt * force->ftm2v;
  for (int k = 0; k < 3; ++k) cap_v[k] += dtf * cap_force[k] / cap_mass;
  for (size_t j = 0; j < local_cap.size(); ++j)
    if (carried_body[cap_of_tag[atom->tag[local_cap[j]]]] == cap_body)
      for (int k = 0; k < 3; ++k) atom->v[local_cap[j]][k] = cap_v[k];
}

void FixMembraneBag::post_integrate() {
  gather_bodies();
  place_cap();
}

// The level on a triangle under `tag dynamic`: its zone from the centroid c (a septum's: the difference
// between the points just off its plane along the unit normal n, the chambers' two sides).
double FixMembraneBag::tri_level_moving(const Tri &tr, const double *c, const double *n, double area) const {
  if (!tr.septum) return zones->level(tri_zone(c));
  const double off = SEPTUM_OFFSET * std::sqrt(2.0 * area);
  double po[3], pi[3];
  for (int m = 0; m < 3; ++m) {
    po[m] = c[m] + off * n[m];
    pi[m] = c[m] - off * n[m];
  }
  return zones->level(tri_zone(po)) - zones->level(tri_zone(pi));
}

// The triangle loop compiled at -O3 (its vectoriser cost model and unrolling): measured with callgrind on
// the 30 mm bag, 14 % fewer instructions than at the build's -O2, the same trajectories bit for bit
// (no reassociation or contraction either way: x86-64 without -march has no FMA).
#if defined(__GNUC__) && !defined(__clang__)
__attribute__((optimize("O3")))
#endif
void FixMembraneBag::post_force(int) {
  if (neighbor->lastcall != built_step) build_local();
  zones->evaluate();
  if (zones->dynamic()) zones->prematch();
  double **x = atom->x, **f = atom->f;
  const int nlocal = atom->nlocal;
  // only the bag's nodes carry a pressure force: their entries are the ones set, summed and read
  if (fpress.size() < 3 * (size_t)nlocal) fpress.resize(3 * (size_t)nlocal);
  for (const int i : local_nodes) fpress[3 * i] = fpress[3 * i + 1] = fpress[3 * i + 2] = 0.0;
  const int nzones = zones->size();
  skin_coef.resize(nzones);
  for (int z = 0; z < nzones; ++z) skin_coef[z] = -pressure * zones->level(z) / 6.0;  // (1/3)(1/2)
  const int nb = (int)bodies.size();
  // per body: [0..2] total force, [3..5] moment about its carrier (the free cap: about the origin,
  // unused), [6..8] pressure, [9..11] the skin's elastic force; contact = total - pressure - elastic
  std::vector<double> mine(12 * nb, 0.0), all(12 * nb, 0.0);

  const bool moving_zones = zones->dynamic();
  for (size_t j = 0; j < local_tri.size(); ++j) {
    const Tri &tr = tris[local_tri[j]];
    const int *idx = &local_idx[3 * j];
    const double *x1 = x[idx[0]], *x2 = x[idx[1]], *x3 = x[idx[2]];
    double e1[3], e2[3], cr[3];
    sub3(x2, x1, e1);
    sub3(x3, x1, e2);
    cross3(e1, e2, cr);
    // g1 = dW/de1, g2 = dW/de2 (gram_work); node 2 feels -g1, node 3 -g2, node 1 g1 + g2
    double g1[3] = {0.0, 0.0, 0.0}, g2[3] = {0.0, 0.0, 0.0};
    if (tr.elastic) {
      double d[3], w[3];
      gram_work(tr.gram0, tr.hess, e1, e2, d, w);
      for (int m = 0; m < 3; ++m) {
        g1[m] = 2.0 * w[0] * e1[m] + w[1] * e2[m];
        g2[m] = w[1] * e1[m] + 2.0 * w[2] * e2[m];
      }
    }
    // follower pressure: f = coef A n = coef cr / 2, a third on each node
    double coef;
    if (moving_zones) {
      const double twice_area = std::sqrt(dot3(cr, cr));
      double c[3], nrm[3];
      for (int m = 0; m < 3; ++m) {
        c[m] = (x1[m] + x2[m] + x3[m]) / 3.0;
        nrm[m] = twice_area > 0.0 ? cr[m] / twice_area : 0.0;
      }
      const double v = tri_level_moving(tr, c, nrm, 0.5 * twice_area);
      coef = (tr.septum ? pressure * v : -pressure * v) / 6.0;
    } else if (tr.septum) {  // static tagging: a septum's level is the difference across it
      coef = pressure * (zones->level(tr.zone[0]) - zones->level(tr.zone[1])) / 6.0;
    } else {
      coef = skin_coef[tr.zone[0]];
    }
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
      for (int k = 0; k < 3; ++k) {
        if (!(owned & tr.carried & (1u << k))) continue;
        double *elastic_sum = &mine[12 * carried_body[cap_of_tag[tr.tag[k]]] + 9];
        for (int m = 0; m < 3; ++m) elastic_sum[m] += fe[k][m];
      }
    }
  }

  for (size_t j = 0; j < local_base.size(); ++j)
    for (int m = 0; m < 3; ++m) f[local_base[j]][m] = 0.0;

  if (nb) {
    double **torque = atom->torque;
    for (size_t j = 0; j < local_cap.size(); ++j) {
      const int i = local_cap[j];
      const int b = carried_body[cap_of_tag[atom->tag[i]]];
      double *sum = &mine[12 * b];
      double r[3] = {0.0, 0.0, 0.0}, rxf[3];
      if (bodies[b].on_core) sub3(x[i], bodies[b].x[0], r);
      cross3(r, f[i], rxf);
      for (int m = 0; m < 3; ++m) {
        sum[m] += f[i][m];
        sum[3 + m] += rxf[m] + (torque ? torque[i][m] : 0.0);
        sum[6 + m] += fpress[3 * i + m];
        f[i][m] = 0.0;
        if (torque) torque[i][m] = 0.0;
      }
    }
    MPI_Allreduce(&mine[0], &all[0], 12 * nb, MPI_DOUBLE, MPI_SUM, world);
  }
  out_disc = 0.0;
  for (int b = 0; b < nb; ++b) {
    const Body &bd = bodies[b];
    const double *sum = &all[12 * b];
    double t[3] = {1.0, 0.0, 0.0};
    if (bd.on_core) {
      double len, q[9], w[3];
      body_frame(bd, q, w, t, len);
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
    if (b == cap_body) {
      double contact[3];
      for (int m = 0; m < 3; ++m) contact[m] = sum[m] - sum[6 + m] - sum[9 + m];
      out_axial = -dot3(t, contact);
      out_press = dot3(t, &sum[6]);
    } else {
      out_disc += dot3(t, &sum[6]);
    }
  }
  out_summed = 0;
  energy_sampled = false;
  stats_sampled = false;
}

// The skin's elastic energy on the owned triangles (first node owned), W = d.w / 2 (gram_work), for
// this step's positions: on demand (thermo steps), not every step.
void FixMembraneBag::sample_energy() {
  double **x = atom->x;
  double energy = 0.0;
  for (size_t j = 0; j < local_tri.size(); ++j) {
    const Tri &tr = tris[local_tri[j]];
    const int *idx = &local_idx[3 * j];
    if (!tr.elastic || !(local_owned[j] & 1u)) continue;  // counted by the rank owning node 1
    const double *x1 = x[idx[0]], *x2 = x[idx[1]], *x3 = x[idx[2]];
    double e1[3], e2[3];
    sub3(x2, x1, e1);
    sub3(x3, x1, e2);
    double d[3], w[3];
    gram_work(tr.gram0, tr.hess, e1, e2, d, w);
    energy += 0.5 * (w[0] * d[0] + w[1] * d[1] + w[2] * d[2]);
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
    const int *idx = &local_idx[3 * j];
    if (!tr.elastic || !(local_owned[j] & 1u)) continue;  // counted by the rank owning node 1
    const double *x1 = x[idx[0]], *x2 = x[idx[1]], *x3 = x[idx[2]];
    double e1[3], e2[3], cr[3];
    sub3(x2, x1, e1);
    sub3(x3, x1, e2);
    Strain st;
    strain_of(tr.dinv, e1, e2, lam, mu, st);
    const double disc = std::sqrt(0.25 * (st.E00 - st.E11) * (st.E00 - st.E11) + st.E01 * st.E01);
    max_strain = std::max(max_strain, std::max(std::fabs(0.5 * st.trE + disc), std::fabs(0.5 * st.trE - disc)));
    double c[3];
    for (int m = 0; m < 3; ++m) c[m] = (x1[m] + x2[m] + x3[m]) / 3.0;
    const double r = std::sqrt(c[1] * c[1] + c[2] * c[2]);
    if (tr.septum || c[0] < mid_lo || c[0] > mid_hi || !(r > 0.0)) continue;
    // sigma = F S F^T / (J lambda3); components along e_theta = (0, -z, y)/r and e_x
    cross3(e1, e2, cr);
    const double J = 0.5 * std::sqrt(dot3(cr, cr)) / tr.area0;
    const double lambda3 = std::sqrt(std::max(1e-12, 1.0 + 2.0 * e33_per_trE * st.trE));
    const double et[3] = {0.0, -c[2] / r, c[1] / r};
    const double a0 = dot3(st.F0, et), a1 = dot3(st.F1, et);  // F^T e_theta
    const double b0 = st.F0[0], b1 = st.F1[0];               // F^T e_x
    const double scale = 1.0 / (J * lambda3);
    s_theta += scale * (a0 * (st.S00 * a0 + st.S01 * a1) + a1 * (st.S01 * a0 + st.S11 * a1));
    s_x += scale * (b0 * (st.S00 * b0 + st.S01 * b1) + b1 * (st.S01 * b0 + st.S11 * b1));
    n_mid += 1.0;
  }
  double sums[3] = {s_theta, s_x, n_mid}, all[3];
  MPI_Allreduce(sums, all, 3, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&max_strain, &out_strain, 1, MPI_DOUBLE, MPI_MAX, world);
  out_stat[0] = all[2] > 0.0 ? all[0] / all[2] : 0.0;
  out_stat[1] = all[2] > 0.0 ? all[1] / all[2] : 0.0;
  stats_sampled = true;
}

void FixMembraneBag::end_of_step() {
  power_local = power_at_step();
  const double dt = update->dt;
  work_local += dt * power_local;
  pend_local = 0.5 * dt * power_local;  // trapezoid: the last step counts half until the next one
  out_summed = 0;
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
    case 3: return (double)nskin_tri;
    case 4: return out_stat[0];
    case 5: return out_stat[1];
    case 6: return out_strain;
    default: return out_disc;
  }
}

// Restart layout (doubles): version, triangles M, carried nodes, tag checksum, cap mode, count,
// bodies B; then 7 per triangle (Dm^-1, A0, zones), x-range (2), longest reference edge, per body
// its key and t0 (4), offsets (3 per carried node), pressure work (J), full-step pressure power (W),
// free-cap velocity (3), free cap started.
void FixMembraneBag::write_restart(FILE *fp) {
  double part[2] = {(comm->me == 0 ? work_committed : 0.0) + work_local - pend_local, power_local}, all[2];
  MPI_Allreduce(part, all, 2, MPI_DOUBLE, MPI_SUM, world);
  if (comm->me != 0) return;
  std::vector<double> list;
  const int count = RESTART_HEAD + TRI_VALUES * (int)tris.size() + 3 + 4 * (int)bodies.size() + 3 * ncap + 2 + 4;
  list.reserve(count);
  list.push_back(RESTART_VERSION);
  list.push_back((double)tris.size());
  list.push_back((double)ncap);
  list.push_back(tag_checksum);
  list.push_back((double)cap_mode);
  list.push_back((double)count);
  list.push_back((double)bodies.size());
  for (size_t e = 0; e < tris.size(); ++e) {
    for (int m = 0; m < 4; ++m) list.push_back(tris[e].dinv[m]);
    list.push_back(tris[e].area0);
    list.push_back((double)tris[e].zone[0]);
    list.push_back((double)tris[e].zone[1]);
  }
  list.push_back(ref_xmin);
  list.push_back(ref_xmax);
  list.push_back(ref_len);
  for (size_t b = 0; b < bodies.size(); ++b) {
    list.push_back((double)bodies[b].key);
    for (int m = 0; m < 3; ++m) list.push_back(bodies[b].t0[m]);
  }
  for (int k = 0; k < 3 * ncap; ++k) list.push_back(k < (int)cap_offset.size() ? cap_offset[k] : 0.0);
  list.push_back(all[0]);
  list.push_back(all[1]);
  for (int m = 0; m < 3; ++m) list.push_back(cap_v[m]);
  list.push_back(cap_started ? 1.0 : 0.0);
  const int size = count * (int)sizeof(double);
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(&list[0], sizeof(double), count, fp);
}

void FixMembraneBag::restart(char *buf) {
  char msg[512];
  const double *list = reinterpret_cast<const double *>(buf);
  const int count = RESTART_HEAD + TRI_VALUES * (int)tris.size() + 3 + 4 * (int)bodies.size() + 3 * ncap + 2 + 4;
  if (list[0] != RESTART_VERSION) {
    snprintf(msg, sizeof(msg), "%s: the restart file holds another version of this fix's state", STYLE);
    error->all(FLERR, msg);
  }
  if ((int)list[1] != (int)tris.size() || (int)list[2] != ncap || list[3] != tag_checksum ||
      (int)list[4] != (int)cap_mode || (int)list[6] != (int)bodies.size() || (int)list[5] != count) {
    snprintf(msg, sizeof(msg),
             "%s: the restart file's bag (%d triangles, %d carried nodes, %d rigid bodies, cap mode %d) is not mesh "
             "%s (%d triangles, %d carried nodes, %d rigid bodies, cap mode %d, or its triangles differ)", STYLE,
             (int)list[1], (int)list[2], (int)list[6], (int)list[4], mesh_file.c_str(), (int)tris.size(), ncap,
             (int)bodies.size(), (int)cap_mode);
    error->all(FLERR, msg);
  }
  int p = RESTART_HEAD;
  for (size_t e = 0; e < tris.size(); ++e) {
    for (int m = 0; m < 4; ++m) tris[e].dinv[m] = list[p++];
    tris[e].area0 = list[p++];
    tris[e].zone[0] = (int)list[p++];
    tris[e].zone[1] = (int)list[p++];
    if (tris[e].zone[0] >= zones->size() || tris[e].zone[1] >= zones->size()) {
      snprintf(msg, sizeof(msg), "%s: the restart file's triangle zones need %d region keywords, %d given", STYLE,
               std::max(tris[e].zone[0], tris[e].zone[1]), zones->size() - 1);
      error->all(FLERR, msg);
    }
  }
  ref_xmin = list[p++];
  ref_xmax = list[p++];
  ref_len = list[p++];
  for (size_t b = 0; b < bodies.size(); ++b) {
    if ((int)list[p] != bodies[b].key) {
      snprintf(msg, sizeof(msg), "%s: the restart file's rigid body %d is carried by %s %d, mesh %s's by %s %d", STYLE,
               (int)b + 1, list[p] < 0 ? "the tip, key" : "disc", (int)list[p], mesh_file.c_str(),
               bodies[b].key < 0 ? "the tip, key" : "disc", bodies[b].key);
      error->all(FLERR, msg);
    }
    ++p;
    for (int m = 0; m < 3; ++m) bodies[b].t0[m] = list[p++];
  }
  cap_offset.assign(3 * ncap, 0.0);
  for (int k = 0; k < 3 * ncap; ++k) cap_offset[k] = list[p++];
  work_committed = comm->me == 0 ? list[p] : 0.0;
  ++p;
  power_restart = list[p++];
  have_power_restart = true;
  for (int m = 0; m < 3; ++m) cap_v[m] = list[p++];
  cap_started = list[p++] != 0.0;
  work_local = pend_local = 0.0;
  ref_set = true;
}
