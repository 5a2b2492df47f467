// Checks of src/skin_contact.h (docs/skin.md, "Beads on the skin's surface"); run by
// tests/test_skin_kernels.py.
// References: an independent nearest point (projection onto the plane, else the nearest of the three
// clamped segment projections); the flat sheet's exact distance; Lipschitz bounds of the distance to
// a set; the polygon's closed-form roughness; conservation of force, moment and power; central
// differences in time.
#include <cstring>

#include "kernel_check.h"
#include "skin_contact.h"

using namespace jamrod;
using kcheck::Mesh;

namespace {

const double PI = 3.14159265358979323846;
const double A = 1e-3, BEAD = 1e-3, HALF_T = 1.5e-4;  // node spacing, bead radius, half the 0.3 mm skin

// Nearest point of segment pq to x.
void segment_nearest(const double *x, const double *p, const double *q, double *out) {
  double d[3], px[3];
  sub3(q, p, d);
  sub3(x, p, px);
  const double s = std::max(0.0, std::min(1.0, dot3(px, d) / dot3(d, d)));
  for (int m = 0; m < 3; ++m) out[m] = p[m] + s * d[m];
}

// Independent nearest point: the plane's foot if inside (barycentrics by areas), else the nearest of
// the three edges' clamped projections.
void nearest_independent(const double *x, const double *a, const double *b, const double *c, double *out) {
  double ab[3], ac[3], n[3], ax[3];
  sub3(b, a, ab);
  sub3(c, a, ac);
  cross3(ab, ac, n);
  sub3(x, a, ax);
  const double nn = dot3(n, n), h = dot3(ax, n) / nn;
  double foot[3];
  for (int m = 0; m < 3; ++m) foot[m] = x[m] - h * n[m];
  const double *v[3] = {a, b, c};
  bool inside = true;
  for (int k = 0; k < 3; ++k) {
    double e[3], f[3], cr[3];
    sub3(v[(k + 1) % 3], v[k], e);
    sub3(foot, v[k], f);
    cross3(e, f, cr);
    inside = inside && dot3(cr, n) >= 0.0;
  }
  if (inside) {
    for (int m = 0; m < 3; ++m) out[m] = foot[m];
    return;
  }
  double best = 1e300;
  for (int k = 0; k < 3; ++k) {
    double q[3] = {0, 0, 0};
    segment_nearest(x, v[k], v[(k + 1) % 3], q);
    const double d = kcheck::dist3(x, q);
    if (d < best) {
      best = d;
      for (int m = 0; m < 3; ++m) out[m] = q[m];
    }
  }
}

// Random triangles (skinny and obtuse among them) and points all around them, in and off the plane:
// the nearest point against the independent one (round-off of positions of size 1e-3: 1e-12 of it),
// the weights reproducing q, summing to 1 and in [0, 1].
void check_closest_point(kcheck::Random &rnd) {
  double err = 0.0, werr = 0.0;
  int features[7] = {0};
  for (int trial = 0; trial < 20000; ++trial) {
    double a[3], b[3], c[3], x[3];
    rnd.vec(a, A);
    rnd.vec(b, A);
    rnd.vec(c, A);
    if (trial % 3 == 0) c[2] = a[2] + 0.01 * (c[2] - a[2]);  // some nearly in-plane points
    rnd.vec(x, 2.0 * A);
    ClosestPoint cp;
    closest_point_on_triangle(x, a, b, c, cp);
    double q[3] = {0, 0, 0};
    nearest_independent(x, a, b, c, q);
    err = kcheck::worst(err, kcheck::dist3(q, cp.q) / A);
    double s = 0.0, back[3];
    for (int m = 0; m < 3; ++m) back[m] = cp.w[0] * a[m] + cp.w[1] * b[m] + cp.w[2] * c[m];
    for (int k = 0; k < 3; ++k) {
      s += cp.w[k];
      werr = kcheck::worst(werr, kcheck::worst(-cp.w[k], cp.w[k] - 1.0));
    }
    werr = kcheck::worst(werr, kcheck::worst(std::fabs(s - 1.0), kcheck::dist3(back, cp.q) / A));
    features[cp.feature] += 1;
  }
  kcheck::check("contact_nearest_point_independent", err, 1e-12);
  kcheck::check("contact_weights", werr, 1e-14);
  int missing = 0;
  for (int k = 0; k < 7; ++k) missing += features[k] == 0;
  kcheck::check("contact_every_feature_seen", missing, 0.0);
}

// The candidates: every facet of the mesh (the whole surface).
struct Surface {
  Mesh mesh;
  std::vector<double *> x;
  std::vector<int> key;
  explicit Surface(const Mesh &m) : mesh(m) {
    for (int i = 0; i < mesh.nodes(); ++i) x.push_back(&mesh.x[3 * i]);
    for (int t = 0; t < mesh.triangles(); ++t) key.push_back(t);
  }
  // one contact: the nearest facet's geometry; its facet index in `facet`
  SkinContact contact(const double *p, double radius, int &facet) const {
    ClosestPoint cp;
    facet = nearest_facet(p, &x[0], &mesh.tri[0], &key[0], mesh.triangles(), cp);
    const int *v = &mesh.tri[3 * facet];
    SkinContact sc;
    skin_contact(p, radius, HALF_T, mesh.at(v[0]), mesh.at(v[1]), mesh.at(v[2]), cp, sc);
    return sc;
  }
  // the weights as a field over all nodes
  std::vector<double> node_weights(const SkinContact &sc, int facet) const {
    std::vector<double> w(mesh.nodes(), 0.0);
    for (int k = 0; k < 3; ++k) w[mesh.tri[3 * facet + k]] += sc.weight[k];
    return w;
  }
};

// A bead at the same height over a face's centroid, an edge's midpoint, a vertex and an arbitrary
// point of a flat equilateral sheet: the same overlap and normal +z (round-off of centimetre
// coordinates: 1e-12 of the bead radius, 1e-12 in the normal).
void check_flat_sites() {
  const Surface s(kcheck::staggered_sheet(12, 12, A, A * std::sqrt(3.0) / 2.0));
  const double delta0 = 5e-5, z = BEAD + HALF_T - delta0;
  const double *v0 = s.mesh.at(5 * 12 + 5), *v1 = s.mesh.at(5 * 12 + 6), *v2 = s.mesh.at(6 * 12 + 5);
  double sites[4][3];
  for (int m = 0; m < 3; ++m) {
    sites[0][m] = (v0[m] + v1[m] + v2[m]) / 3.0;
    sites[1][m] = 0.5 * (v0[m] + v1[m]);
    sites[2][m] = v0[m];
    sites[3][m] = v0[m] + 0.37 * (v1[m] - v0[m]) + 0.21 * (v2[m] - v0[m]);
  }
  double derr = 0.0, nerr = 0.0;
  for (int k = 0; k < 4; ++k) {
    sites[k][2] = z;
    int facet;
    const SkinContact sc = s.contact(sites[k], BEAD, facet);
    derr = kcheck::worst(derr, std::fabs(sc.overlap - delta0) / BEAD);
    const double up[3] = {0, 0, 1};
    nerr = kcheck::worst(nerr, kcheck::dist3(sc.normal, up));
  }
  kcheck::check("contact_flat_same_overlap", derr, 1e-12);
  kcheck::check("contact_flat_normal", nerr, 1e-12);
}

// Drag along a path (n samples from p0 to p1): the largest changes between neighbouring samples of
// the overlap, the normal and the node weights, each over the step; the features visited.
struct Drag {
  double ddelta, dnormal, dweight, min_dist;
  int seen[7];
};

Drag drag(const Surface &s, const double *p0, const double *p1, int n) {
  Drag d = {0.0, 0.0, 0.0, 1e300, {0}};
  SkinContact prev = SkinContact();
  std::vector<double> wprev;
  for (int k = 0; k <= n; ++k) {
    double p[3];
    for (int m = 0; m < 3; ++m) p[m] = p0[m] + (p1[m] - p0[m]) * k / n;
    int facet;
    const SkinContact sc = s.contact(p, BEAD, facet);
    const std::vector<double> w = s.node_weights(sc, facet);
    d.seen[sc.feature] += 1;
    d.min_dist = std::min(d.min_dist, BEAD + HALF_T - sc.overlap);
    if (k > 0) {
      d.ddelta = kcheck::worst(d.ddelta, std::fabs(sc.overlap - prev.overlap));
      d.dnormal = kcheck::worst(d.dnormal, kcheck::dist3(sc.normal, prev.normal));
      for (size_t i = 0; i < w.size(); ++i) d.dweight = kcheck::worst(d.dweight, std::fabs(w[i] - wprev[i]));
    }
    prev = sc;
    wprev = w;
  }
  const double step = kcheck::dist3(p0, p1) / n;
  d.ddelta /= step;
  d.dnormal /= step;
  d.dweight /= step;
  return d;
}

// Over the flat sheet through a vertex and along an edge: overlap and normal constant (round-off);
// the weights Lipschitz with the facet's inverse height 2/(sqrt 3 a) (a facet switch would jump by
// O(1)). Past the sheet's free edge: the overlap 1-Lipschitz, the normal 1/dist-Lipschitz (the
// distance to a convex set), no jump.
void check_flat_drag() {
  const Surface s(kcheck::staggered_sheet(12, 12, A, A * std::sqrt(3.0) / 2.0));
  const double z = BEAD + HALF_T - 5e-5;
  const double *v = s.mesh.at(5 * 12 + 5), *u = s.mesh.at(5 * 12 + 6);
  const double p0[3] = {v[0] - 2.3 * A, v[1] - 1.1 * A, z}, p1[3] = {v[0] + 2.3 * A, v[1] + 1.1 * A, z};
  const Drag across = drag(s, p0, p1, 4600);  // one sample lands on the vertex (k = 2300)
  const double q0[3] = {v[0], v[1], z}, q1[3] = {u[0], u[1], z};
  const Drag along = drag(s, q0, q1, 1000);  // along the edge v-u
  const double inv_height = 2.0 / (std::sqrt(3.0) * A);
  kcheck::check("contact_drag_overlap", kcheck::worst(across.ddelta, along.ddelta) * A / BEAD, 1e-9);
  kcheck::check("contact_drag_normal", kcheck::worst(across.dnormal, along.dnormal) * A, 1e-9);
  kcheck::check("contact_drag_weights", kcheck::worst(across.dweight, along.dweight) / inv_height, 1.0 + 1e-9);
  const int edges = across.seen[FACET_EDGE_AB] + across.seen[FACET_EDGE_BC] + across.seen[FACET_EDGE_CA] +
                    along.seen[FACET_EDGE_AB] + along.seen[FACET_EDGE_BC] + along.seen[FACET_EDGE_CA];
  const int vertices = across.seen[FACET_VERTEX_A] + across.seen[FACET_VERTEX_B] + across.seen[FACET_VERTEX_C];
  kcheck::check("contact_drag_crossed_edge_and_vertex", (edges > 0 ? 0 : 1) + (vertices > 0 ? 0 : 1), 0.0);
  const double *corner = s.mesh.at(0);
  const double r0[3] = {corner[0] + 3 * A, corner[1] + 2 * A, z}, r1[3] = {corner[0] - 1.5 * A, corner[1] - 0.8 * A, z};
  const Drag off = drag(s, r0, r1, 5000);
  kcheck::check("contact_off_edge_overlap", off.ddelta, 1.0 + 1e-9);
  kcheck::check("contact_off_edge_normal", off.dnormal * off.min_dist, 1.0 + 1e-6);
}

// Two strips folded along x = 0 by the dihedral angle theta (each flat sheet turned by theta/2). A bead
// on the convex side swept across the ridge: the nearest point moves face - edge - face and the normal
// turns continuously (1/dist-Lipschitz). On the concave side (a valley) swept across it: the overlap
// stays continuous (1-Lipschitz: a distance), the normal jumps at the bisector by exactly the angle
// between the facets' normals, 2 sin(theta/2) in length.
Mesh folded(double theta) {
  Mesh m = kcheck::rect_sheet(7, 5, A, A);
  for (int i = 0; i < m.nodes(); ++i) {
    const double x = m.x[3 * i] - 3 * A;
    m.x[3 * i] = std::fabs(x) * std::cos(0.5 * theta) * (x < 0 ? -1.0 : 1.0);
    m.x[3 * i + 2] = -std::fabs(x) * std::sin(0.5 * theta);
  }
  return m;
}

void check_fold() {
  const double theta = 0.2;
  const Surface s(folded(theta));
  const double z = BEAD + HALF_T - 5e-5, y = 2.1 * A;
  const double c0[3] = {-1.5 * A, y, z}, c1[3] = {1.5 * A, y, z};
  const Drag ridge = drag(s, c0, c1, 3000);
  kcheck::check("contact_ridge_normal_continuous", ridge.dnormal * ridge.min_dist, 1.0 + 1e-6);
  kcheck::check("contact_ridge_overlap_continuous", ridge.ddelta, 1.0 + 1e-9);
  const double v0[3] = {-1.5 * A, y, -z}, v1[3] = {1.5 * A, y, -z};  // below: the valley side
  const Drag valley = drag(s, v0, v1, 3001);
  const double step = 3.0 * A / 3001;
  kcheck::check("contact_valley_overlap_continuous", valley.ddelta, 1.0 + 1e-9);
  kcheck::value("contact_valley_normal_jump", valley.dnormal * step);
  kcheck::check("contact_valley_normal_jump", std::fabs(valley.dnormal * step - 2.0 * std::sin(0.5 * theta)), 1e-9);
}

}  // namespace

#include "test_skin_contact_balance.h"

int main() {
  kcheck::Random rnd(4242);
  check_closest_point(rnd);
  check_flat_sites();
  check_flat_drag();
  check_fold();
  check_one_contact(rnd);
  check_polygon_roughness();
  check_bag_roughness();
  check_balance(rnd);
  check_rates(rnd);
  return kcheck::exit_status();
}
