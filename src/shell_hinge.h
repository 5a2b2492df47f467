// Discrete-shell bending: one dihedral-angle hinge per interior edge of a triangle mesh
// (docs/skin.md, "Bending: dihedral hinges"). Pure kernels, no LIGGGHTS includes.
//
// A hinge is the edge a-b shared by triangle 1 = (a, b, c) and triangle 2 = (b, a, d): both
// listed in the mesh's own orientation (the bag's: (x2 - x1) x (x3 - x1) points out), so the edge
// runs a -> b in triangle 1 and b -> a in triangle 2, and c, d are the wings.
//
// Energy (Grinspun, Hirani, Desbrun and Schroeder, "Discrete Shells", SCA 2003, with the weight
// fixed by docs/skin.md so that a cylinder stores the plate's D kappa^2 / 2 per unit area):
//   E = (k / 2) (theta - theta0)^2,  k = D |e0|^2 / (A1_0 + A2_0),  D = E_m t^3 / (12 (1 - nu^2)),
// e0, A1_0, A2_0 the edge and the two triangles' areas in the reference (stress-free) shape,
// theta0 its dihedral angle there. Forces are -dE/dx, ADDED to the output arrays.
#ifndef JAMROD_SHELL_HINGE_H
#define JAMROD_SHELL_HINGE_H

#include <cmath>

#include "vec3.h"

namespace jamrod {

// Plate bending modulus D = E t^3 / (12 (1 - nu^2)) (N m).
inline double plate_bending_modulus(double youngs, double thickness, double poisson) {
  return youngs * thickness * thickness * thickness / (12.0 * (1.0 - poisson * poisson));
}

// Angle difference wrapped into (-pi, pi]: a hinge turned through a full fold is not 2 pi away.
inline double wrap_angle(double a) {
  const double pi = 3.14159265358979323846;
  while (a > pi) a -= 2.0 * pi;
  while (a <= -pi) a += 2.0 * pi;
  return a;
}

// The signed dihedral angle and its exact gradient.
//   n1 = (b - a) x (c - a), n2 = (a - b) x (d - b) (the triangles' normals, their lengths twice the
//   areas), e = b - a:  theta = atan2((n1 x n2) . e / |e|, n1 . n2) in (-pi, pi],
// zero when flat, positive where the surface bulges toward the normals' side (a ridge seen from
// the side the normals point to), robust at any angle (no acos).
// Gradient (Bridson, Marino and Fedkiw, SCA 2003; Tamstorf and Grinspun, "Discrete bending forces
// and their Jacobians", Graph. Models 2013): a wing moving by dx along its triangle's normal turns
// that triangle about the edge by dx / h (h = |n| / |e| its height over the edge), so
//   g_c = -|e| n1 / |n1|^2,  g_d = -|e| n2 / |n2|^2,
// and the edge nodes take what keeps the angle unchanged under translation and rotation:
//   g_a = -(1 - s_c) g_c - (1 - s_d) g_d,  g_b = -s_c g_c - s_d g_d,
// s_w = (w - a) . e / |e|^2 the position of wing w's foot along the edge. Exact, not linearised.
struct DihedralGradient {
  double theta;
  double ga[3], gb[3], gc[3], gd[3];
};

// False (and nothing else set) when an edge or a triangle has collapsed: the angle is undefined.
// A triangle counts as collapsed when |n|^2 < 1e-24 |e|^4 (height below 1e-12 of the edge).
inline bool dihedral_gradient(const double *xa, const double *xb, const double *xc, const double *xd,
                              DihedralGradient &g) {
  double e[3], ac[3], bd[3], ab[3], n1[3], n2[3], m[3];
  sub3(xb, xa, e);
  sub3(xc, xa, ac);
  sub3(xa, xb, ab);
  sub3(xd, xb, bd);
  cross3(e, ac, n1);
  cross3(ab, bd, n2);
  const double ee = dot3(e, e), nn1 = dot3(n1, n1), nn2 = dot3(n2, n2);
  const double floor = 1e-24 * ee * ee;
  if (!(ee > 0.0) || !(nn1 > floor) || !(nn2 > floor)) return false;
  const double le = std::sqrt(ee);
  cross3(n1, n2, m);
  g.theta = std::atan2(dot3(m, e) / le, dot3(n1, n2));
  double ad[3];
  sub3(xd, xa, ad);
  const double sc = dot3(ac, e) / ee, sd = dot3(ad, e) / ee;
  const double kc = -le / nn1, kd = -le / nn2;
  for (int k = 0; k < 3; ++k) {
    g.gc[k] = kc * n1[k];
    g.gd[k] = kd * n2[k];
    g.ga[k] = -(1.0 - sc) * g.gc[k] - (1.0 - sd) * g.gd[k];
    g.gb[k] = -sc * g.gc[k] - sd * g.gd[k];
  }
  return true;
}

// The dihedral angle alone (same convention as dihedral_gradient); 0 for a collapsed hinge.
inline double dihedral_angle(const double *xa, const double *xb, const double *xc, const double *xd) {
  DihedralGradient g;
  return dihedral_gradient(xa, xb, xc, xd, g) ? g.theta : 0.0;
}

// A hinge's reference: its rest angle and stiffness k = D |e0|^2 / (A1_0 + A2_0) (N m).
struct HingeRest {
  double theta0;
  double stiffness;
};

// From the reference (stress-free, possibly curved) positions; false for a collapsed hinge.
inline bool hinge_rest(const double *xa, const double *xb, const double *xc, const double *xd, double bending_modulus,
                       HingeRest &rest) {
  DihedralGradient g;
  if (!dihedral_gradient(xa, xb, xc, xd, g)) return false;
  double e[3], ac[3], ad[3], n1[3], n2[3];
  sub3(xb, xa, e);
  sub3(xc, xa, ac);
  sub3(xd, xa, ad);
  cross3(e, ac, n1);
  cross3(e, ad, n2);
  const double twice_areas = std::sqrt(dot3(n1, n1)) + std::sqrt(dot3(n2, n2));
  rest.theta0 = g.theta;
  rest.stiffness = bending_modulus * 2.0 * dot3(e, e) / twice_areas;
  return true;
}

// Energy (k/2) wrap(theta - theta0)^2 of one hinge, its forces -dE/dx added to fa..fd.
// A collapsed hinge (dihedral_gradient false) adds nothing and returns 0: its triangles'
// membrane energy resists the collapse.
inline double hinge_bending(const HingeRest &rest, const double *xa, const double *xb, const double *xc,
                            const double *xd, double *fa, double *fb, double *fc, double *fd) {
  DihedralGradient g;
  if (!dihedral_gradient(xa, xb, xc, xd, g)) return 0.0;
  const double dtheta = wrap_angle(g.theta - rest.theta0);
  const double s = -rest.stiffness * dtheta;  // -dE/dtheta
  for (int k = 0; k < 3; ++k) {
    fa[k] += s * g.ga[k];
    fb[k] += s * g.gb[k];
    fc[k] += s * g.gc[k];
    fd[k] += s * g.gd[k];
  }
  return 0.5 * rest.stiffness * dtheta * dtheta;
}

}  // namespace jamrod

#endif
