// Pure kernels of the core's mechanics: no LIGGGHTS includes, so they can be
// read (and checked) against MODEL.md and postproc/geometry.py on their own.
//
// Conventions: e = x_b - x_a and f = x_c - x_b are the edges at interior node b;
// forces are -dE/dx (or -dR/dv for Rayleigh damping) and are ADDED to the
// output arrays.
#ifndef JAMROD_ROD_KERNELS_H
#define JAMROD_ROD_KERNELS_H

#include <cmath>

namespace jamrod {

inline double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline void cross3(const double *a, const double *b, double *c) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}
inline void sub3(const double *a, const double *b, double *c) {
  c[0] = a[0] - b[0];
  c[1] = a[1] - b[1];
  c[2] = a[2] - b[2];
}

// Kelvin-Voigt axial bond between a and b (MODEL.md "Core"):
//   l = |x_b - x_a|, t = (x_b - x_a)/l, strain rate (v_b - v_a).t,
//   f = k (l - l0) + c (v_b - v_a).t;  force on a: +f t, on b: -f t.
// A stretched bond pulls a toward b; the dashpot only ever removes energy
// (its power is -c ((v_b - v_a).t)^2). Returns the spring energy k (l-l0)^2 / 2.
inline double kelvin_voigt_bond(const double *xa, const double *xb, const double *va, const double *vb,
                                double k, double c, double l0, double *fa, double *fb) {
  double d[3], dv[3];
  sub3(xb, xa, d);
  sub3(vb, va, dv);
  const double l = std::sqrt(dot3(d, d));
  const double stretch = l - l0;
  const double rate = dot3(dv, d) / l;
  const double f = k * stretch + c * rate;
  for (int m = 0; m < 3; ++m) {
    const double fm = f * d[m] / l;
    fa[m] += fm;
    fb[m] -= fm;
  }
  return 0.5 * k * stretch * stretch;
}

// Discrete-elastic-rod curvature binormal at node b (Bergou et al., ACM TOG 2008, eq. 1):
//   (kappa b) = 2 e x f / chi,  chi = |e||f| + e.f,  |kappa b| = 2 tan(phi/2).
// Also returns chi and the gradients of chi, g_e = |f| e/|e| + f and g_f = |e| f/|f| + e.
struct Binormal {
  double e[3], f[3], kb[3], ge[3], gf[3], chi;
};

inline void binormal(const double *xa, const double *xb, const double *xc, Binormal &B) {
  sub3(xb, xa, B.e);
  sub3(xc, xb, B.f);
  const double le = std::sqrt(dot3(B.e, B.e));
  const double lf = std::sqrt(dot3(B.f, B.f));
  B.chi = le * lf + dot3(B.e, B.f);
  double c[3];
  cross3(B.e, B.f, c);
  for (int m = 0; m < 3; ++m) {
    B.kb[m] = 2.0 * c[m] / B.chi;
    B.ge[m] = lf * B.e[m] / le + B.f[m];
    B.gf[m] = le * B.f[m] / lf + B.e[m];
  }
}

// Transposed Jacobians of kb applied to w: with d kb = J_e de + J_f df,
//   J_e de = (2 de x f - kb (g_e.de)) / chi   ->  J_e^T w = (2 f x w - g_e (kb.w)) / chi
//   J_f df = (2 e x df - kb (g_f.df)) / chi   ->  J_f^T w = (2 w x e - g_f (kb.w)) / chi
inline void binormal_jacobian_t(const Binormal &B, const double *w, double *out_e, double *out_f) {
  double fw[3], we[3];
  cross3(B.f, w, fw);
  cross3(w, B.e, we);
  const double kbw = dot3(B.kb, w);
  for (int m = 0; m < 3; ++m) {
    out_e[m] = (2.0 * fw[m] - B.ge[m] * kbw) / B.chi;
    out_f[m] = (2.0 * we[m] - B.gf[m] * kbw) / B.chi;
  }
}

// Distributes s * (dQ/de, dQ/df) as forces -dQ/dx on the three nodes:
// dx_a = -de, dx_b = de - df, dx_c = df.
inline void scatter_edge_gradient(double s, const double *ge, const double *gf, double *fa, double *fb,
                                  double *fc) {
  for (int m = 0; m < 3; ++m) {
    fa[m] += s * ge[m];
    fb[m] -= s * (ge[m] - gf[m]);
    fc[m] -= s * gf[m];
  }
}

// Bending energy of node b, E = EI |kb|^2 / lsum, lsum = |e_bar| + |f_bar| (rest lengths),
// and its exact forces: dE/de = (2 EI / lsum) J_e^T kb, dE/df = (2 EI / lsum) J_f^T kb.
// Same formula as postproc/geometry.py bend_energy_per_node. Returns E.
inline double der_bending(const Binormal &B, double EI, double lsum, double *fa, double *fb, double *fc) {
  double ge[3], gf[3];
  binormal_jacobian_t(B, B.kb, ge, gf);
  scatter_edge_gradient(2.0 * EI / lsum, ge, gf, fa, fb, fc);
  return EI * dot3(B.kb, B.kb) / lsum;
}

// Bending damping from the Rayleigh function R = (c / lsum) |d(kb)/dt|^2:
// forces -dR/dv, dissipated power 2R >= 0. Units of c: N m^2 s.
inline void der_bending_damping(const Binormal &B, const double *va, const double *vb, const double *vc,
                                double c, double lsum, double *fa, double *fb, double *fc) {
  double de[3], df[3], t1[3], t2[3], kbdot[3];
  sub3(vb, va, de);
  sub3(vc, vb, df);
  cross3(de, B.f, t1);
  cross3(B.e, df, t2);
  const double dchi = dot3(B.ge, de) + dot3(B.gf, df);
  for (int m = 0; m < 3; ++m) kbdot[m] = (2.0 * (t1[m] + t2[m]) - B.kb[m] * dchi) / B.chi;
  double ge[3], gf[3];
  binormal_jacobian_t(B, kbdot, ge, gf);
  scatter_edge_gradient(2.0 * c / lsum, ge, gf, fa, fb, fc);
}

}  // namespace jamrod

#endif
