// A bead (sphere) against the skin's surface: the triangulated mid-surface thickened by t/2
// (docs/skin.md, "Beads on the skin's surface"). Geometry only, no force law; pure kernels, no
// LIGGGHTS includes.
//
// The skin is the set of points within t/2 of its mid-surface (the union of its facets), so a
// bead of radius r centred at c overlaps it by delta = r + t/2 - dist(c, mid-surface). The distance
// to the union is the smallest distance to a facet: one contact per bead-skin pair, at the nearest
// point q of the nearest facet, whatever the number of facets the bead spans (nearest_facet). On a
// flat sheet q, delta and the normal n = (c - q)/|c - q| are continuous across edges and vertices.
//
// The skin receives the force at q, spread by q's barycentric weights w_i (the linear shape
// functions of the facet): node i takes -w_i F. The bead takes F and the torque (q - c) x F, so
// the pair's force and moment balance exactly, and the relative velocity the law sees is that of
// the same point: v_rel = v_b + omega_b x (q - c) - sum_i w_i v_i (the forces' power is F . v_rel).
#ifndef JAMROD_SKIN_CONTACT_H
#define JAMROD_SKIN_CONTACT_H

#include <cmath>

#include "vec3.h"

namespace jamrod {

// Which part of the facet holds the nearest point (a, b, c its nodes in order).
enum FacetFeature { FACET_FACE = 0, FACET_EDGE_AB, FACET_EDGE_BC, FACET_EDGE_CA, FACET_VERTEX_A, FACET_VERTEX_B,
                    FACET_VERTEX_C };

struct ClosestPoint {
  double q[3];      // nearest point of the triangle
  double w[3];      // its barycentric weights on a, b, c (q = w0 a + w1 b + w2 c, sum 1, each in [0, 1])
  double dist2;     // |p - q|^2
  int feature;      // FacetFeature
};

inline void closest_from_weights(const double *p, const double *a, const double *b, const double *c, double wa, double wb,
                        double wc, int feature, ClosestPoint &cp) {
  cp.w[0] = wa;
  cp.w[1] = wb;
  cp.w[2] = wc;
  for (int m = 0; m < 3; ++m) cp.q[m] = wa * a[m] + wb * b[m] + wc * c[m];
  double d[3];
  sub3(p, cp.q, d);
  cp.dist2 = dot3(d, d);
  cp.feature = feature;
}

// Nearest point of triangle abc to p by its Voronoi regions (Ericson, Real-Time Collision Detection,
// 2005, sec. 5.1.5): the vertex regions, then the edge regions, else the face, each decided by dot
// products of the edges with p's offsets (no square root, no division in the tests).
inline void closest_point_on_triangle(const double *p, const double *a, const double *b, const double *c,
                                      ClosestPoint &cp) {
  double ab[3], ac[3], ap[3], bp[3], cpv[3];
  sub3(b, a, ab);
  sub3(c, a, ac);
  sub3(p, a, ap);
  const double d1 = dot3(ab, ap), d2 = dot3(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return closest_from_weights(p, a, b, c, 1.0, 0.0, 0.0, FACET_VERTEX_A, cp);
  sub3(p, b, bp);
  const double d3 = dot3(ab, bp), d4 = dot3(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return closest_from_weights(p, a, b, c, 0.0, 1.0, 0.0, FACET_VERTEX_B, cp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double v = d1 / (d1 - d3);
    return closest_from_weights(p, a, b, c, 1.0 - v, v, 0.0, FACET_EDGE_AB, cp);
  }
  sub3(p, c, cpv);
  const double d5 = dot3(ab, cpv), d6 = dot3(ac, cpv);
  if (d6 >= 0.0 && d5 <= d6) return closest_from_weights(p, a, b, c, 0.0, 0.0, 1.0, FACET_VERTEX_C, cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double w = d2 / (d2 - d6);
    return closest_from_weights(p, a, b, c, 1.0 - w, 0.0, w, FACET_EDGE_CA, cp);
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return closest_from_weights(p, a, b, c, 0.0, 1.0 - w, w, FACET_EDGE_BC, cp);
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  closest_from_weights(p, a, b, c, 1.0 - v - w, v, w, FACET_FACE, cp);
}

// The one contact of a bead centred at p with the skin: the nearest of n candidate facets, facet k's
// nodes x[idx[3k]], x[idx[3k+1]], x[idx[3k+2]] (x: positions by local index, as LIGGGHTS' atom->x).
// Equal distances go to the smaller key[k] (a global facet number), so the choice does not depend
// on the candidates' order or on which rank makes it. Returns the chosen k (-1 when n = 0); cp is
// its nearest point. The candidates must include every facet within r + t/2 of p (all others are
// farther and cannot be the nearest in contact).
inline int nearest_facet(const double *p, double *const *x, const int *idx, const int *key, int n, ClosestPoint &cp) {
  int best = -1;
  ClosestPoint trial;
  for (int k = 0; k < n; ++k) {
    closest_point_on_triangle(p, x[idx[3 * k]], x[idx[3 * k + 1]], x[idx[3 * k + 2]], trial);
    if (best < 0 || trial.dist2 < cp.dist2 || (trial.dist2 == cp.dist2 && key[k] < key[best])) {
      best = k;
      cp = trial;
    }
  }
  return best;
}

// What a contact law consumes (SI units).
struct SkinContact {
  double overlap;    // delta = r + t/2 - |c - q| (m); in contact when > 0
  double normal[3];  // unit, from the skin toward the bead's centre, (c - q)/|c - q|
  double point[3];   // q: the mid-surface point where the skin receives the force
  double weight[3];  // q's barycentric weights on the facet's nodes
  double arm[3];     // q - c, the bead's lever arm (its torque is arm x F)
  double radius;     // effective radius for Hertz: the bead's radius r (a sphere on a locally flat sheet)
  double v_rel[3];   // bead's velocity at q minus the skin's there (m/s; skin_contact_velocity)
  int feature;       // FacetFeature of q
  int side;          // sign of (c - q) . ((b - a) x (c - a)): +1 on the side the facet's normal points to
};

// Contact geometry of a bead (centre p, radius r) with facet abc whose nearest point is cp, the
// skin of thickness 2 half_thickness. A bead centred on the mid-surface (|c - q| = 0, never in a
// physical run: the overlap would be r + t/2) takes the facet's unit normal. v_rel is zeroed.
// Returns true when the bead overlaps the skin.
inline bool skin_contact(const double *p, double radius, double half_thickness, const double *a, const double *b,
                         const double *c, const ClosestPoint &cp, SkinContact &sc) {
  double d[3], ab[3], ac[3], nf[3];
  sub3(p, cp.q, d);
  sub3(b, a, ab);
  sub3(c, a, ac);
  cross3(ab, ac, nf);
  const double dist = std::sqrt(cp.dist2);
  const double side = dot3(d, nf);
  sc.side = side > 0.0 ? 1 : (side < 0.0 ? -1 : 0);
  if (dist > 0.0) {
    for (int m = 0; m < 3; ++m) sc.normal[m] = d[m] / dist;
  } else {
    const double ln = std::sqrt(dot3(nf, nf));
    for (int m = 0; m < 3; ++m) sc.normal[m] = nf[m] / ln;
  }
  for (int m = 0; m < 3; ++m) {
    sc.point[m] = cp.q[m];
    sc.weight[m] = cp.w[m];
    sc.arm[m] = -d[m];
    sc.v_rel[m] = 0.0;
  }
  sc.overlap = radius + half_thickness - dist;
  sc.radius = radius;
  sc.feature = cp.feature;
  return sc.overlap > 0.0;
}

// v_rel = v_b + omega_b x (q - c) - (w_a v_a + w_b v_b + w_c v_c): the normal part is -d(delta)/dt,
// the tangential part the slip rate of the point where the forces act.
inline void skin_contact_velocity(SkinContact &sc, const double *v_bead, const double *omega_bead, const double *va,
                                  const double *vb, const double *vc) {
  double spin[3];
  cross3(omega_bead, sc.arm, spin);
  const double *w = sc.weight;
  for (int m = 0; m < 3; ++m) sc.v_rel[m] = v_bead[m] + spin[m] - (w[0] * va[m] + w[1] * vb[m] + w[2] * vc[m]);
}

// Effective mass (kg) of the contact, for a law's dashpots: the bead against the skin's point q.
// A force f at q spread by the weights accelerates q by sum_i w_i (w_i f / m_i), so q's inverse mass
// is sum_i w_i^2 / m_i (a node's mass at a vertex, three times it at an equal-mass face's centre:
// continuous across edges as the weights are), and m* = 1 / (1/m_b + sum_i w_i^2 / m_i).
inline double skin_contact_mass(const SkinContact &sc, double m_bead, double ma, double mb, double mc) {
  const double *w = sc.weight;
  return 1.0 / (1.0 / m_bead + w[0] * w[0] / ma + w[1] * w[1] / mb + w[2] * w[2] / mc);
}

// The contact force F on the bead (from the law) acting at q: the bead's torque arm x F added to
// torque_bead, -w_i F added to the facet's nodes. Sum of forces F - sum w_i F = 0; moments about
// the origin c x F + (q - c) x F - sum w_i x_i x F = q x F - q x F = 0 (sum w_i x_i = q).
inline void spread_skin_reaction(const SkinContact &sc, const double *force_on_bead, double *torque_bead,
                                 double *fa, double *fb, double *fc) {
  double t[3];
  cross3(sc.arm, force_on_bead, t);
  for (int m = 0; m < 3; ++m) {
    torque_bead[m] += t[m];
    fa[m] -= sc.weight[0] * force_on_bead[m];
    fb[m] -= sc.weight[1] * force_on_bead[m];
    fc[m] -= sc.weight[2] * force_on_bead[m];
  }
}

}  // namespace jamrod

#endif
