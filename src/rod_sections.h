// Core nodes as the rod's cross-sections (fix chain/kelvinvoigt `sections yes`).
//
// A contact on the rod's surface exerts a couple C = r x f about the centreline.
// An Euler-Bernoulli rod (sections stay normal to the tangent, no rotary inertia)
// has no rotational degree of freedom of its own: a couple perpendicular to an
// edge turns the edge, i.e. it is the force pair (-g on a, +g on b) with
//   g = (C x t) / l,   t = (x_b - x_a) / l,      moment l t x g = C - t (t.C).
// The twist part t (t.C) is not carried: the core is torsionally rigid and its
// clamp takes it. The dual kinematics: the section at a node spins with the
// edges' rotation rate w_e = (e x de/dt) / l^2 (perpendicular to e), so the
// contact sees the surface velocity v + w x r of a bending rod. With the same
// weights on both sides (a node's couple split equally over its edges, its spin
// the equal-weight mean of their rates) the couple's power C.w equals the power
// of the force pairs, sum g.(v_b - v_a): the transfer neither makes nor loses
// energy (tests/test_core_sections.py checks it on a run).
//
// Pure kernels, no LIGGGHTS includes (see rod_kernels.h for conventions).
#ifndef JAMROD_ROD_SECTIONS_H
#define JAMROD_ROD_SECTIONS_H

#include "rod_kernels.h"

namespace jamrod {

// One edge a-b: the force pair of the couple C on it (adds -g to fa, +g to fb,
// g = (C x e) / |e|^2 = (C x t) / l) and its rotation rate w = (e x de/dt) / |e|^2.
inline void section_edge(const double *xa, const double *xb, const double *va, const double *vb, const double *C,
                         double *fa, double *fb, double *w) {
  double e[3], de[3], g[3];
  sub3(xb, xa, e);
  sub3(vb, va, de);
  const double inv_l2 = 1.0 / dot3(e, e);
  cross3(C, e, g);
  cross3(e, de, w);
  for (int m = 0; m < 3; ++m) {
    fa[m] -= g[m] * inv_l2;
    fb[m] += g[m] * inv_l2;
    w[m] *= inv_l2;
  }
}

// Share of node k's couple (and weight of each edge in its spin): a chain of n
// nodes has edges k-1 and k at interior node k, one edge at either end.
inline double node_edge_weight(int k, int n) { return (k == 0 || k == n - 1) ? 1.0 : 0.5; }

}  // namespace jamrod

#endif
