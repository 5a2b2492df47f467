// In-plane elasticity of the skin's constant-strain triangles (docs/skin.md, "Membrane laws"):
// plane-stress St Venant-Kirchhoff (as fix membrane/bag today) and incompressible neo-Hookean.
// Pure kernels, no LIGGGHTS includes.
//
// Both laws see a triangle only through the Gram entries g = (e1.e1, e1.e2, e2.e2) of its current
// edges e1 = x2 - x1, e2 = x3 - x1: with A = Dm^-1 (Dm the reference edges in the triangle's own
// plane) the right Cauchy-Green tensor is C = F^T F = A^T G A, G = [[g0, g1], [g1, g2]], so
//   tr C = tr(G0^-1 G),  det C = det G / det G0   (A A^T = (Dm^T Dm)^-1 = G0^-1).
// A law gives its energy W(g) and w = dW/dg; the forces follow from the edges alone,
//   dW/de1 = 2 w0 e1 + w1 e2,  dW/de2 = w1 e1 + 2 w2 e2,
// on node 2 and node 3 with a minus sign and their sum on node 1 (add_gram_forces). W depends on
// x through the Gram entries only, so a rigid motion of any size stores nothing.
#ifndef JAMROD_SKIN_LAW_H
#define JAMROD_SKIN_LAW_H

#include <algorithm>
#include <cmath>

#include "vec3.h"

namespace jamrod {

// Reference shape of a constant-strain triangle, formed as fix membrane/bag forms it: plane basis
// a = E1/|E1|, b = n0 x a, Dm = [[|E1|, E2.a], [0, E2.b]] (E1 = X2 - X1, E2 = X3 - X1).
struct CstShape {
  double dinv[4];   // Dm^-1, row major
  double area0;     // A0 (m^2)
  double gram0[3];  // reference Gram entries, from Dm rebuilt from Dm^-1 (the fix's round-off)
  double ginv0[3];  // G0^-1 = A A^T: entries P00, P01, P11
};

// False when the triangle has no area at the reference (the fix's test: |E1 x E2| <= 1e-12 |E1|^2).
inline bool cst_shape(const double *X1, const double *X2, const double *X3, CstShape &s) {
  double e1[3], e2[3], cr[3];
  sub3(X2, X1, e1);
  sub3(X3, X1, e2);
  cross3(e1, e2, cr);
  const double l1 = std::sqrt(dot3(e1, e1)), twice_area = std::sqrt(dot3(cr, cr));
  if (!(twice_area > 1e-12 * l1 * l1) || !(l1 > 0.0)) return false;
  double a[3], n0[3], b[3];
  for (int m = 0; m < 3; ++m) {
    a[m] = e1[m] / l1;
    n0[m] = cr[m] / twice_area;
  }
  cross3(n0, a, b);
  const double d11 = l1, d12 = dot3(e2, a), d22 = dot3(e2, b);
  double *A = s.dinv;
  A[0] = 1.0 / d11;
  A[1] = -d12 / (d11 * d22);
  A[2] = 0.0;
  A[3] = 1.0 / d22;
  s.area0 = 0.5 * twice_area;
  const double det = A[0] * A[3] - A[1] * A[2];
  const double dm[4] = {A[3] / det, -A[1] / det, -A[2] / det, A[0] / det};
  s.gram0[0] = dm[0] * dm[0] + dm[2] * dm[2];
  s.gram0[1] = dm[0] * dm[1] + dm[2] * dm[3];
  s.gram0[2] = dm[1] * dm[1] + dm[3] * dm[3];
  s.ginv0[0] = A[0] * A[0] + A[1] * A[1];
  s.ginv0[1] = A[0] * A[2] + A[1] * A[3];
  s.ginv0[2] = A[2] * A[2] + A[3] * A[3];
  return true;
}

inline void gram_entries(const double *e1, const double *e2, double *g) {
  g[0] = dot3(e1, e1);
  g[1] = dot3(e1, e2);
  g[2] = dot3(e2, e2);
}

// Forces -dW/dx from w = dW/dg, added to f1, f2, f3 (see the header comment).
inline void add_gram_forces(const double *w, const double *e1, const double *e2, double *f1, double *f2, double *f3) {
  for (int m = 0; m < 3; ++m) {
    const double g1 = 2.0 * w[0] * e1[m] + w[1] * e2[m];
    const double g2 = w[1] * e1[m] + 2.0 * w[2] * e2[m];
    f1[m] += g1 + g2;
    f2[m] -= g1;
    f3[m] -= g2;
  }
}

// ---- St Venant-Kirchhoff in plane stress (Bonet and Wood, Nonlinear Continuum Mechanics for
// Finite Element Analysis, 2nd ed. 2008, ch. 6): E = (C - I)/2, W = A0 t (lam (tr E)^2 / 2 + mu E:E),
// lam = E_m nu / (1 - nu^2), mu = E_m / (2 (1 + nu)) (the 3-D law with S33 = 0 condensed out).
inline void svk_plane_stress_lame(double youngs, double poisson, double &lam, double &mu) {
  lam = youngs * poisson / (1.0 - poisson * poisson);
  mu = youngs / (2.0 * (1.0 + poisson));
}

// E is affine in g and zero at gram0: E = sum_a d_a M_a, d = g - gram0, M_0 = r0 r0^T / 2,
// M_1 = (r0 r1^T + r1 r0^T) / 2, M_2 = r1 r1^T / 2 (r0, r1 the rows of Dm^-1), so W = d^T K d / 2
// with K_ab = A0 t (lam tr M_a tr M_b + 2 mu M_a : M_b): six numbers per triangle, as the fix.
struct SvkForm {
  double gram0[3];
  double hess[6];  // K00 K01 K02 K11 K12 K22
};

inline void svk_form(const CstShape &s, double lam, double mu, double thickness, SvkForm &f) {
  const double *A = s.dinv;
  const double r0[2] = {A[0], A[1]}, r1[2] = {A[2], A[3]};
  double M[3][2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      M[0][i][j] = 0.5 * r0[i] * r0[j];
      M[1][i][j] = 0.5 * (r0[i] * r1[j] + r1[i] * r0[j]);
      M[2][i][j] = 0.5 * r1[i] * r1[j];
    }
  for (int m = 0; m < 3; ++m) f.gram0[m] = s.gram0[m];
  const double vol0 = s.area0 * thickness;
  double tr_m[3];
  for (int a = 0; a < 3; ++a) tr_m[a] = M[a][0][0] + M[a][1][1];
  int k = 0;
  for (int a = 0; a < 3; ++a)
    for (int b = a; b < 3; ++b) {
      double mm = 0.0;
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) mm += M[a][i][j] * M[b][i][j];
      f.hess[k++] = vol0 * (lam * tr_m[a] * tr_m[b] + 2.0 * mu * mm);
    }
}

// Energy W(g) and w = dW/dg = K d.
inline double svk_gram(const SvkForm &f, const double *g, double *w) {
  const double *K = f.hess;
  const double d[3] = {g[0] - f.gram0[0], g[1] - f.gram0[1], g[2] - f.gram0[2]};
  w[0] = K[0] * d[0] + K[1] * d[1] + K[2] * d[2];
  w[1] = K[1] * d[0] + K[3] * d[1] + K[4] * d[2];
  w[2] = K[2] * d[0] + K[4] * d[1] + K[5] * d[2];
  return 0.5 * (w[0] * d[0] + w[1] * d[1] + w[2] * d[2]);
}

// ---- Incompressible neo-Hookean in plane stress (Treloar, The Physics of Rubber Elasticity,
// 3rd ed. 1975, ch. 4; Ogden, Non-linear Elastic Deformations, 1984, sec. 7.2). Per reference volume
// W = mu/2 (l1^2 + l2^2 + l3^2 - 3) with l3 = 1/(l1 l2) (volume kept), the free faces unloaded:
//   W = A0 t0 mu/2 (tr C + 1/det C - 3),  t = t0/(l1 l2) = t0 sqrt(det G0 / det G),  mu = E_m/3,
// the small-strain limit being linear plane stress with nu = 1/2.
// Cauchy stress along a principal stretch: sigma_i = mu (l_i^2 - 1/(l1 l2)^2).
inline double neo_hookean_shear_modulus(double youngs) { return youngs / 3.0; }

struct NeoHookeanForm {
  double gram0[3];
  double ginv0[3];  // P = G0^-1: P00, P01, P11
  double det0;      // det G0 = (2 A0)^2
  double coef;      // A0 t0 mu / 2 (J)
};

inline void neo_hookean_form(const CstShape &s, double mu, double thickness, NeoHookeanForm &f) {
  for (int m = 0; m < 3; ++m) {
    f.gram0[m] = s.gram0[m];
    f.ginv0[m] = s.ginv0[m];
  }
  f.det0 = s.gram0[0] * s.gram0[2] - s.gram0[1] * s.gram0[1];
  f.coef = 0.5 * s.area0 * thickness * mu;
}

// Energy and w = dW/dg, formed from d = g - gram0 so that the O(1) parts cancel before rounding:
//   tr C - 2 = tr(P d),  1/det C - 1 = -(det G - det G0)/det G,
//   det G - det G0 = d0 gram0_2 + gram0_0 d2 + d0 d2 - 2 gram0_1 d1 - d1^2;
//   w = coef [(P00, 2 P01, P11) - det G0/det G^2 (g2, -2 g1, g0)].
// A collapsed triangle (det G = 0) has infinite energy: the law is a barrier against it.
inline double neo_hookean_gram(const NeoHookeanForm &f, const double *g, double *w) {
  const double *P = f.ginv0, *g0 = f.gram0;
  const double d[3] = {g[0] - g0[0], g[1] - g0[1], g[2] - g0[2]};
  const double ddet = d[0] * g0[2] + g0[0] * d[2] + d[0] * d[2] - 2.0 * g0[1] * d[1] - d[1] * d[1];
  const double detg = f.det0 + ddet;
  const double trpd = P[0] * d[0] + 2.0 * P[1] * d[1] + P[2] * d[2];
  const double r = f.det0 / (detg * detg);
  w[0] = f.coef * (P[0] - r * g[2]);
  w[1] = f.coef * (2.0 * P[1] + 2.0 * r * g[1]);
  w[2] = f.coef * (P[2] - r * g[0]);
  return f.coef * (trpd - ddet / detg);
}

// Current thickness t0 / (l1 l2) of a neo-Hookean triangle with Gram entries g.
inline double neo_hookean_thickness(const NeoHookeanForm &f, double thickness0, const double *g) {
  return thickness0 * std::sqrt(f.det0 / (g[0] * g[2] - g[1] * g[1]));
}

// ---- One triangle: energy, forces -dW/dx added to f1, f2, f3.
inline double svk_triangle(const SvkForm &form, const double *x1, const double *x2, const double *x3, double *f1,
                           double *f2, double *f3) {
  double e1[3], e2[3], g[3], w[3];
  sub3(x2, x1, e1);
  sub3(x3, x1, e2);
  gram_entries(e1, e2, g);
  const double energy = svk_gram(form, g, w);
  add_gram_forces(w, e1, e2, f1, f2, f3);
  return energy;
}

inline double neo_hookean_triangle(const NeoHookeanForm &form, const double *x1, const double *x2, const double *x3,
                                   double *f1, double *f2, double *f3) {
  double e1[3], e2[3], g[3], w[3];
  sub3(x2, x1, e1);
  sub3(x3, x1, e2);
  gram_entries(e1, e2, g);
  const double energy = neo_hookean_gram(form, g, w);
  add_gram_forces(w, e1, e2, f1, f2, f3);
  return energy;
}

// ---- Cauchy stress (Pa) in space, 3x3 (zero along the triangle's normal), for the outputs.
// Neo-Hookean: sigma = mu (F F^T - l3^2 (I - n n^T)), F F^T = sum_ab P_ab e_a e_b^T, l3^2 = det G0/det G.
inline void neo_hookean_cauchy(const NeoHookeanForm &f, double mu, const double *e1, const double *e2,
                               double sigma[3][3]) {
  double g[3], n[3];
  gram_entries(e1, e2, g);
  cross3(e1, e2, n);
  const double ln = std::sqrt(dot3(n, n));
  for (int m = 0; m < 3; ++m) n[m] /= ln;
  const double l3sq = f.det0 / (g[0] * g[2] - g[1] * g[1]);
  const double *P = f.ginv0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double ffT = P[0] * e1[i] * e1[j] + P[1] * (e1[i] * e2[j] + e2[i] * e1[j]) + P[2] * e2[i] * e2[j];
      sigma[i][j] = mu * (ffT - l3sq * ((i == j ? 1.0 : 0.0) - n[i] * n[j]));
    }
}

// St Venant-Kirchhoff: sigma = F S F^T / (J l3), J = A/A0, l3 = sqrt(1 - (lam/mu) tr E) the thickness
// stretch of plane stress (E33 = -nu/(1 - nu) tr E), as the bag fix's stress output.
inline void svk_cauchy(const CstShape &s, double lam, double mu, const double *e1, const double *e2,
                       double sigma[3][3]) {
  const double *D = s.dinv;
  double F0[3], F1[3], cr[3];
  for (int m = 0; m < 3; ++m) {
    F0[m] = e1[m] * D[0] + e2[m] * D[2];
    F1[m] = e1[m] * D[1] + e2[m] * D[3];
  }
  const double E00 = 0.5 * (dot3(F0, F0) - 1.0), E11 = 0.5 * (dot3(F1, F1) - 1.0), E01 = 0.5 * dot3(F0, F1);
  const double trE = E00 + E11;
  const double S00 = lam * trE + 2.0 * mu * E00, S11 = lam * trE + 2.0 * mu * E11, S01 = 2.0 * mu * E01;
  cross3(e1, e2, cr);
  const double J = 0.5 * std::sqrt(dot3(cr, cr)) / s.area0;
  const double l3 = std::sqrt(std::max(1e-12, 1.0 - lam / mu * trE));
  const double scale = 1.0 / (J * l3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      sigma[i][j] = scale * (F0[i] * (S00 * F0[j] + S01 * F1[j]) + F1[i] * (S01 * F0[j] + S11 * F1[j]));
}

}  // namespace jamrod

#endif
