// Pure kernels of the bag's skin (fix membrane/bag): constant-strain triangles, St Venant-Kirchhoff
// in plane stress, and the follower pressure on a triangle. No LIGGGHTS includes.
//
// Elasticity (Bonet & Wood, Nonlinear Continuum Mechanics for Finite Element Analysis, 2nd ed.
// 2008, ch. 6 and sec. 9.4 for the constant-strain triangle). Reference edges X2 - X1, X3 - X1
// written in the triangle's own orthonormal plane basis (a along X2 - X1, b = n0 x a) give the
// 2x2 shape Dm; with the current edges Ds = [x2 - x1, x3 - x1] (3x2), F = Ds Dm^-1 maps the
// reference plane into space.
//   C = F^T F, E = (C - I)/2, S = lambda tr(E) I + 2 mu E (2nd Piola-Kirchhoff),
//   W = A0 T (lambda/2 (tr E)^2 + mu E:E),  dW/dF = A0 T F S,
//   dW/dDs = A0 T F S Dm^-T: its columns are -f2 and -f3; f1 = -f2 - f3.
// W depends on x only through C, so it is invariant under rigid rotations exactly, for any
// rotation size. In the step W is written as a quadratic form in the edges' Gram entries
// (gram_form), with the same W and forces and neither F nor S formed.
#ifndef JAMROD_SKIN_KERNELS_H
#define JAMROD_SKIN_KERNELS_H

#include <algorithm>
#include <cmath>

#include "vec3.h"

namespace jamrod {

// Plane-stress Lame constants (Bonet & Wood 2008, sec. 9.4): the 3-D St Venant-Kirchhoff law
// with S33 = 0 condensed out (exact: S is linear in E), lambda = E nu / (1 - nu^2),
// mu = E / (2 (1 + nu)). The same condensation gives the thickness strain
// E33 = -nu / (1 - nu) tr E (skin_cauchy).
inline void plane_stress_lame(double youngs, double poisson, double &lam, double &mu) {
  lam = youngs * poisson / (1.0 - poisson * poisson);
  mu = youngs / (2.0 * (1.0 + poisson));
}

// The reference shape of triangle X1 X2 X3 (its edges e1 = X2 - X1, e2 = X3 - X1): Dm^-1 (row
// major, Dm = [[|e1|, e2.a], [0, e2.b]] in the plane basis a = e1/|e1|, b = n0 x a), the area
// A0, the unit normal n0, the centroid, e1 x e2 and |e1|. False when it has no area
// (|e1 x e2| <= 1e-12 |e1|^2).
struct SkinShape {
  double dinv[4], area0, n0[3], centroid[3], twice_area, cross[3], len1;
};

inline bool skin_shape(const double *X1, const double *X2, const double *X3, SkinShape &s) {
  double e1[3], e2[3], cr[3];
  sub3(X2, X1, e1);
  sub3(X3, X1, e2);
  cross3(e1, e2, cr);
  const double l1 = std::sqrt(dot3(e1, e1)), twice_area = std::sqrt(dot3(cr, cr));
  if (!(twice_area > 1e-12 * l1 * l1) || !(l1 > 0.0)) return false;
  double a[3], b[3];
  for (int m = 0; m < 3; ++m) {
    a[m] = e1[m] / l1;
    s.n0[m] = cr[m] / twice_area;
  }
  cross3(s.n0, a, b);
  const double d11 = l1, d12 = dot3(e2, a), d22 = dot3(e2, b);
  s.dinv[0] = 1.0 / d11;
  s.dinv[1] = -d12 / (d11 * d22);
  s.dinv[2] = 0.0;
  s.dinv[3] = 1.0 / d22;
  s.area0 = 0.5 * twice_area;
  s.twice_area = twice_area;
  s.len1 = l1;
  for (int m = 0; m < 3; ++m) s.cross[m] = cr[m];
  for (int m = 0; m < 3; ++m) s.centroid[m] = (X1[m] + X2[m] + X3[m]) / 3.0;
  return true;
}

// The elastic energy of a constant-strain triangle as a quadratic form in the Gram entries
// g = (e1.e1, e1.e2, e2.e2) of its current edges. The Green strain E = (A^T G A - I) / 2,
// A = Dm^-1 and G = [[g0, g1], [g1, g2]], is affine in g and zero at the reference g_ref (Dm^T Dm's
// entries), so E = sum_a (g_a - g_ref_a) M_a with M_0 = r0 r0^T / 2, M_1 = (r0 r1^T + r1 r0^T) / 2,
// M_2 = r1 r1^T / 2 (r0, r1 the rows of A), and W = A0 t (lambda (tr E)^2 / 2 + mu E:E) is
// W = d^T K d / 2, d = g - g_ref, K_ab = A0 t (lambda tr M_a tr M_b + 2 mu M_a : M_b).
// Out: gram0 = g_ref (3), hess = K's six entries K00 K01 K02 K11 K12 K22.
inline void gram_form(const double *A, double area0, double thick, double lam, double mu, double *gram0,
                      double *hess) {
  const double r0[2] = {A[0], A[1]}, r1[2] = {A[2], A[3]};
  double M[3][2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      M[0][i][j] = 0.5 * r0[i] * r0[j];
      M[1][i][j] = 0.5 * (r0[i] * r1[j] + r1[i] * r0[j]);
      M[2][i][j] = 0.5 * r1[i] * r1[j];
    }
  // Dm = A^-1 (upper triangular, skin_shape): its columns are the reference edges in the plane
  const double det = A[0] * A[3] - A[1] * A[2];
  const double dm[4] = {A[3] / det, -A[1] / det, -A[2] / det, A[0] / det};
  gram0[0] = dm[0] * dm[0] + dm[2] * dm[2];
  gram0[1] = dm[0] * dm[1] + dm[2] * dm[3];
  gram0[2] = dm[1] * dm[1] + dm[3] * dm[3];
  const double vol0 = area0 * thick;
  double tr_m[3];
  for (int a = 0; a < 3; ++a) tr_m[a] = M[a][0][0] + M[a][1][1];
  int k = 0;
  for (int a = 0; a < 3; ++a)
    for (int b = a; b < 3; ++b) {
      double mm = 0.0;
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) mm += M[a][i][j] * M[b][i][j];
      hess[k++] = vol0 * (lam * tr_m[a] * tr_m[b] + 2.0 * mu * mm);
    }
}

// d = (e1.e1, e1.e2, e2.e2) - gram0, w = K d: W = d.w / 2 (gram_form).
JAMROD_KERNEL void gram_work(const double *gram0, const double *K, const double *e1, const double *e2, double *d,
                      double *w) {
  d[0] = dot3(e1, e1) - gram0[0];
  d[1] = dot3(e1, e2) - gram0[1];
  d[2] = dot3(e2, e2) - gram0[2];
  w[0] = K[0] * d[0] + K[1] * d[1] + K[2] * d[2];
  w[1] = K[1] * d[0] + K[3] * d[1] + K[4] * d[2];
  w[2] = K[2] * d[0] + K[4] * d[1] + K[5] * d[2];
}

// The energy's edge gradients g1 = dW/de1 = 2 w0 e1 + w1 e2, g2 = dW/de2 = w1 e1 + 2 w2 e2: the
// nodal forces -dW/dx are g1 + g2 on node 1, -g1 on node 2, -g2 on node 3.
JAMROD_KERNEL void skin_gradients(const double *gram0, const double *K, const double *e1, const double *e2, double *g1,
                           double *g2) {
  double d[3], w[3];
  gram_work(gram0, K, e1, e2, d, w);
  for (int m = 0; m < 3; ++m) {
    g1[m] = 2.0 * w[0] * e1[m] + w[1] * e2[m];
    g2[m] = w[1] * e1[m] + 2.0 * w[2] * e2[m];
  }
}

JAMROD_KERNEL double skin_energy(const double *gram0, const double *K, const double *e1, const double *e2) {
  double d[3], w[3];
  gram_work(gram0, K, e1, e2, d, w);
  return 0.5 * (w[0] * d[0] + w[1] * d[1] + w[2] * d[2]);
}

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

// The largest |eigenvalue| of the Green strain.
inline double largest_strain(const Strain &st) {
  const double disc = std::sqrt(0.25 * (st.E00 - st.E11) * (st.E00 - st.E11) + st.E01 * st.E01);
  return std::max(std::fabs(0.5 * st.trE + disc), std::fabs(0.5 * st.trE - disc));
}

// The Cauchy stress sigma = F S F^T / (J lambda3) along a unit u, u . sigma u, from F^T u = (a0, a1):
// scale = 1 / (J lambda3) (cauchy_scale).
inline double cauchy_along(const Strain &st, double a0, double a1, double scale) {
  return scale * (a0 * (st.S00 * a0 + st.S01 * a1) + a1 * (st.S01 * a0 + st.S11 * a1));
}

// 1 / (J lambda3): J = A / A0 the area ratio (e1, e2 the current edges), lambda3 = sqrt(1 + 2 E33)
// the thickness stretch of plane stress, E33 = e33_per_trE tr E, e33_per_trE = -nu / (1 - nu).
inline double cauchy_scale(const Strain &st, const double *e1, const double *e2, double area0, double e33_per_trE) {
  double cr[3];
  cross3(e1, e2, cr);
  const double J = 0.5 * std::sqrt(dot3(cr, cr)) / area0;
  const double lambda3 = std::sqrt(std::max(1e-12, 1.0 + 2.0 * e33_per_trE * st.trE));
  return 1.0 / (J * lambda3);
}

}  // namespace jamrod

#endif
