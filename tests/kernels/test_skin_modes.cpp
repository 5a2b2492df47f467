// The skin's fastest mode with bending added (docs/skin.md, "Time step"); run by
// tests/test_skin_kernels.py.
//
// The bag's cylinder (R = 10 mm, n = round(2 pi R / a) nodes a ring, bands sqrt(3)/2 a, the triangles
// of jamrod/case/bag_mesh.py) of the 0.3 mm latex skin (E 1.4 MPa, 930 kg/m^3), its end rings held
// (the caps), node masses rho t times a third of the adjacent triangles' area (as the data file
// writes them). Stiffness at the stress-free reference: neo-Hookean triangles, hinges, or both,
// applied matrix-free by central differences of the kernels' forces; the largest eigenvalue of
// M^-1/2 K M^-1/2 by power iteration (its Rayleigh quotient, a lower bound converging from below).
// References: the flat equilateral lattice's fastest modes, membrane (8/sqrt 3) E t / (1 - nu^2) with
// nu = 1/2 (docs/bag.md, "Time step") and bending 24 sqrt(3) D / a^2 (test_shell_hinge), each over an
// interior node's mass rho t (sqrt 3 / 2) a^2; and Weyl's inequalities for K = K_m + K_b (both
// positive semi-definite): max(l_m, l_b) <= l <= l_m + l_b.
#include <string>

#include "kernel_check.h"
#include "shell_hinge.h"
#include "skin_law.h"

using namespace jamrod;
using kcheck::Mesh;

namespace {

const double PI = 3.14159265358979323846;
const double R = 0.01, YOUNGS = 1.4e6, THICK = 3e-4, RHO = 930.0;

struct Skin {
  Mesh ref;
  std::vector<NeoHookeanForm> tri;
  std::vector<kcheck::Hinge> hinges;
  std::vector<HingeRest> rest;
  std::vector<double> mass;
  std::vector<char> free;  // per node: not on an end ring
};

Skin skin_of(double a, int rings) {
  Skin s;
  const int n = (int)std::lround(2.0 * PI * R / a);
  s.ref = kcheck::bag_cylinder(n, rings, R, a * std::sqrt(3.0) / 2.0);
  const double mu = neo_hookean_shear_modulus(YOUNGS), D = plate_bending_modulus(YOUNGS, THICK, 0.5);
  for (int t = 0; t < s.ref.triangles(); ++t) {
    CstShape shape = CstShape();
    cst_shape(s.ref.at(s.ref.tri[3 * t]), s.ref.at(s.ref.tri[3 * t + 1]), s.ref.at(s.ref.tri[3 * t + 2]), shape);
    NeoHookeanForm f;
    neo_hookean_form(shape, mu, THICK, f);
    s.tri.push_back(f);
  }
  kcheck::hinges_of(s.ref, s.hinges);
  for (const kcheck::Hinge &h : s.hinges) {
    HingeRest r;
    hinge_rest(s.ref.at(h.a), s.ref.at(h.b), s.ref.at(h.c), s.ref.at(h.d), D, r);
    s.rest.push_back(r);
  }
  s.mass = kcheck::lumped_areas(s.ref);
  for (double &m : s.mass) m *= RHO * THICK;
  s.free.assign(s.ref.nodes(), 1);
  for (int j = 0; j < n; ++j) s.free[j] = s.free[(rings - 1) * n + j] = 0;
  return s;
}

// Forces of the membrane (parts & 1) and of the hinges (parts & 2) at positions x.
void forces(const Skin &s, const std::vector<double> &x, int parts, std::vector<double> &f) {
  f.assign(x.size(), 0.0);
  if (parts & 1)
    for (int t = 0; t < s.ref.triangles(); ++t) {
      const int *v = &s.ref.tri[3 * t];
      neo_hookean_triangle(s.tri[t], &x[3 * v[0]], &x[3 * v[1]], &x[3 * v[2]], &f[3 * v[0]], &f[3 * v[1]], &f[3 * v[2]]);
    }
  if (parts & 2)
    for (size_t k = 0; k < s.hinges.size(); ++k) {
      const kcheck::Hinge &h = s.hinges[k];
      hinge_bending(s.rest[k], &x[3 * h.a], &x[3 * h.b], &x[3 * h.c], &x[3 * h.d], &f[3 * h.a], &f[3 * h.b],
                    &f[3 * h.c], &f[3 * h.d]);
    }
}

// Largest omega^2 of the held skin: power iteration on y = M^-1/2 K M^-1/2 u over the free nodes, K u
// from central differences of the forces over moves of 1e-7 a (the forces are smooth: error ~1e-14).
double largest_omega2(const Skin &s, int parts, double a, int iterations) {
  const int n = s.ref.nodes();
  std::vector<double> u(3 * n, 0.0), y(3 * n), xp, xm, fp, fm;
  kcheck::Random rnd(3);
  for (int i = 0; i < n; ++i)
    for (int m = 0; m < 3; ++m) u[3 * i + m] = s.free[i] ? rnd() : 0.0;
  double lambda = 0.0;
  for (int it = 0; it < iterations; ++it) {
    double un = 0.0;
    for (double v : u) un += v * v;
    un = std::sqrt(un);
    const double eps = 1e-7 * a;
    xp = s.ref.x;
    xm = s.ref.x;
    for (int i = 0; i < n; ++i)
      for (int m = 0; m < 3; ++m) {
        const double d = eps * u[3 * i + m] / un / std::sqrt(s.mass[i]);
        xp[3 * i + m] += d;
        xm[3 * i + m] -= d;
      }
    forces(s, xp, parts, fp);
    forces(s, xm, parts, fm);
    double uy = 0.0;
    for (int i = 0; i < n; ++i)
      for (int m = 0; m < 3; ++m) {
        const int k = 3 * i + m;
        y[k] = s.free[i] ? -(fp[k] - fm[k]) / (2.0 * eps) * un / std::sqrt(s.mass[i]) : 0.0;
        uy += u[k] * y[k];
      }
    lambda = uy / (un * un);
    double yn = 0.0;
    for (double v : y) yn += v * v;
    yn = std::sqrt(yn);
    for (size_t k = 0; k < u.size(); ++k) u[k] = y[k] / yn;
  }
  return lambda;
}

}  // namespace

int main() {
  const double spacings[3] = {1e-3, 0.5e-3, 0.25e-3};
  const char *names[3] = {"1mm", "0.5mm", "0.25mm"};
  for (int k = 0; k < 3; ++k) {
    const double a = spacings[k];
    const Skin s = skin_of(a, 25);
    const int iterations = 800;
    const double lm = largest_omega2(s, 1, a, iterations), lb = largest_omega2(s, 2, a, iterations);
    const double l = largest_omega2(s, 3, a, iterations);
    const double m_node = RHO * THICK * std::sqrt(3.0) / 2.0 * a * a;
    const double want_m = 8.0 / std::sqrt(3.0) * YOUNGS * THICK / 0.75 / m_node;
    const double want_b = 24.0 * std::sqrt(3.0) * plate_bending_modulus(YOUNGS, THICK, 0.5) / (a * a) / m_node;
    const std::string n(names[k]);
    kcheck::value(("modes_dt_membrane_" + n).c_str(), 2.0 / std::sqrt(lm));
    kcheck::value(("modes_dt_bending_" + n).c_str(), 2.0 / std::sqrt(lb));
    kcheck::value(("modes_dt_skin_" + n).c_str(), 2.0 / std::sqrt(l));
    // 23 free rings approach the infinite lattice from below (7 rings: -3 % and -8 %; 15: -0.4 % and
    // -1.3 %); the triangles' chords and their a/R curvature move it by less; the lattice's fastest
    // bending mode fits 63 and 126 nodes a ring, not 251 (-0.9 %): 2 %
    kcheck::check(("modes_membrane_" + n).c_str(), std::fabs(lm / want_m - 1.0), 0.02);
    kcheck::check(("modes_bending_" + n).c_str(), std::fabs(lb / want_b - 1.0), 0.02);
    // Weyl's bounds, to the power iteration's convergence from below (2e-5 from 800 to 1500 steps)
    kcheck::check(("modes_weyl_lower_" + n).c_str(), kcheck::positive_part(kcheck::worst(lm, lb) / l - 1.0), 1e-3);
    kcheck::check(("modes_weyl_upper_" + n).c_str(), kcheck::positive_part(l / (lm + lb) - 1.0), 1e-3);
  }
  return kcheck::exit_status();
}
