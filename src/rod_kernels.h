// Pure kernels of the core's mechanics: no LIGGGHTS includes, so they can be
// read (and checked) against docs/model.md and postproc/geometry.py on their own.
//
// Conventions: e = x_b - x_a and f = x_c - x_b are the edges at interior node b;
// forces are -dE/dx (or -dR/dv for Rayleigh damping) and are ADDED to the
// output arrays.
#ifndef JAMROD_ROD_KERNELS_H
#define JAMROD_ROD_KERNELS_H

#include <cmath>

#include "vec3.h"

namespace jamrod {

// Kelvin-Voigt axial bond between a and b (docs/model.md, "Core: Kelvin-Voigt bonds"):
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
// Also returns 1/chi and the gradients of chi, g_e = |f| e/|e| + f and g_f = |e| f/|f| + e.
struct Binormal {
  double e[3], f[3], kb[3], ge[3], gf[3], inv_chi;
};

inline void binormal(const double *xa, const double *xb, const double *xc, Binormal &B) {
  sub3(xb, xa, B.e);
  sub3(xc, xb, B.f);
  const double le = std::sqrt(dot3(B.e, B.e));
  const double lf = std::sqrt(dot3(B.f, B.f));
  B.inv_chi = 1.0 / (le * lf + dot3(B.e, B.f));
  const double lf_le = lf / le, le_lf = le / lf;
  double c[3];
  cross3(B.e, B.f, c);
  for (int m = 0; m < 3; ++m) {
    B.kb[m] = 2.0 * c[m] * B.inv_chi;
    B.ge[m] = lf_le * B.e[m] + B.f[m];
    B.gf[m] = le_lf * B.f[m] + B.e[m];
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
    out_e[m] = (2.0 * fw[m] - B.ge[m] * kbw) * B.inv_chi;
    out_f[m] = (2.0 * we[m] - B.gf[m] * kbw) * B.inv_chi;
  }
}

// Rate of change of kb from the node velocities: J_e (v_b - v_a) + J_f (v_c - v_b).
inline void binormal_rate(const Binormal &B, const double *va, const double *vb, const double *vc, double *kbdot) {
  double de[3], df[3], t1[3], t2[3];
  sub3(vb, va, de);
  sub3(vc, vb, df);
  cross3(de, B.f, t1);
  cross3(B.e, df, t2);
  const double dchi = dot3(B.ge, de) + dot3(B.gf, df);
  for (int m = 0; m < 3; ++m) kbdot[m] = (2.0 * (t1[m] + t2[m]) - B.kb[m] * dchi) * B.inv_chi;
}

// Bending of node b, energy E = EI |kb|^2 / lsum (lsum = |e_bar| + |f_bar|, rest
// lengths; same formula as postproc/geometry.py bend_energy_per_node), with
// optional damping from the Rayleigh function R = (c / lsum) |d(kb)/dt|^2
// (c in N m^2 s; dissipated power 2R >= 0). Both forces are J^T applied to a
// multiple of a curvature vector,
//   -dE/dx from (2 EI / lsum) kb,   -dR/dv from (2 c / lsum) d(kb)/dt,
// so they share one application of J^T. Returns E.
inline double der_bending(const Binormal &B, double EI, double c, double lsum, const double *va,
                          const double *vb, const double *vc, double *fa, double *fb, double *fc) {
  double w[3];
  const double se = 2.0 * EI / lsum;
  for (int m = 0; m < 3; ++m) w[m] = se * B.kb[m];
  if (c > 0.0) {
    double kbdot[3];
    binormal_rate(B, va, vb, vc, kbdot);
    const double sc = 2.0 * c / lsum;
    for (int m = 0; m < 3; ++m) w[m] += sc * kbdot[m];
  }
  double ge[3], gf[3];
  binormal_jacobian_t(B, w, ge, gf);
  // dQ/de, dQ/df -> forces -dQ/dx with dx_a = -de, dx_b = de - df, dx_c = df.
  for (int m = 0; m < 3; ++m) {
    fa[m] += ge[m];
    fb[m] -= ge[m] - gf[m];
    fc[m] -= gf[m];
  }
  return EI * dot3(B.kb, B.kb) / lsum;
}

}  // namespace jamrod

#endif
