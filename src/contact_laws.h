// Granular contact laws as pure kernels, apart from any geometry (as LAMMPS' GRANULAR sub-models
// keep the normal, damping and tangential laws apart from the pair/wall geometry that feeds
// them). No LIGGGHTS includes: fix core/contact (bead on the core's capsule surface) and the
// bag's skin contact (bead on a triangle) both call them.
//
// A caller finds a contact's geometry (overlap, unit normal, relative velocity at the contact
// point split into normal and tangential parts, effective radius and mass) and the pair's
// materials; the kernels return spring and dashpot coefficients, the normal force and the capped
// tangential force. Conventions: the normal n points from the other body to the bead; vn > 0 is
// separating; forces are on the bead (the caller applies the reaction); SI units throughout.
// Every formula is written in the operation order the fixes' trajectories were pinned with.
#ifndef JAMROD_CONTACT_LAWS_H
#define JAMROD_CONTACT_LAWS_H

#include <algorithm>
#include <cmath>

#include "vec3.h"

namespace jamrod {

// sqrt(5/6): the Hertz-Mindlin damping prefactor of Tsuji et al. (Powder Technol. 71, 1992),
// as LIGGGHTS 3.8's hertz model writes it.
const double SQRT_5_6 = 0.91287092917527685576;

// The geometry a law needs, found by the caller (contact_laws.h knows no bodies).
struct ContactGeometry {
  double delta;  // overlap (m), > 0 in contact
  double vn;     // normal relative velocity (m/s), > 0 separating
  double r_eff;  // effective radius R_e (m; Hertz-Mindlin only)
  double m_eff;  // effective mass m* (kg; Hertz-Mindlin only)
};

// A pair's materials as the laws read them (the other law's entries are unused).
struct ContactMaterial {
  double kn, kt, gn, gt;  // hooke/stiffness: springs (N/m) and dashpots (N s/m), given
  double Y, G, beta;      // hertz: Y*, G* (Pa) and beta of the restitution (restitution_beta)
  double mu;              // Coulomb friction coefficient (-)
};

// One contact's law at its current overlap: springs (N/m), dashpots (N s/m) and the normal
// spring's elastic energy (J).
struct ContactCoefficients {
  double kn, kt, gn, gt, normal_energy;
};

// Effective modulus of two elastic bodies (Hertz; Johnson, Contact Mechanics 1985, eq. 4.22):
// 1/Y* = (1 - nu_i^2)/Y_i + (1 - nu_j^2)/Y_j.
inline double effective_youngs(double Yi, double nui, double Yj, double nuj) {
  return 1.0 / ((1.0 - nui * nui) / Yi + (1.0 - nuj * nuj) / Yj);
}

// Effective shear modulus (Mindlin 1949; as LIGGGHTS 3.8's hertz model):
// 1/G* = 2 (2 - nu_i)(1 + nu_i)/Y_i + 2 (2 - nu_j)(1 + nu_j)/Y_j.
inline double effective_shear(double Yi, double nui, double Yj, double nuj) {
  return 1.0 / (2.0 * (2.0 - nui) * (1.0 + nui) / Yi + 2.0 * (2.0 - nuj) * (1.0 + nuj) / Yj);
}

// Restitution to damping (Tsuji et al. 1992; Antypov & Elliott, EPL 94, 2011, for Hertz):
// beta = ln e / sqrt(ln^2 e + pi^2), in (-1, 0]; e = 1 gives 0 (no damping). e <= 0 gives -1.
inline double restitution_beta(double e) {
  const double le = e > 0.0 ? std::log(std::min(e, 1.0)) : -1e300;
  return e > 0.0 ? le / std::sqrt(le * le + M_PI * M_PI) : -1.0;
}

// hooke/stiffness (Cundall & Strack, Geotechnique 29, 1979): constant kn, kt, gn, gt;
// normal spring energy kn delta^2 / 2.
JAMROD_KERNEL ContactCoefficients hooke_law(const ContactMaterial &m, double delta) {
  ContactCoefficients c;
  c.kn = m.kn;
  c.kt = m.kt;
  c.gn = m.gn;
  c.gt = m.gt;
  c.normal_energy = 0.5 * c.kn * delta * delta;
  return c;
}

// Hertz normal spring kn = 4/3 Y* sqrt(R_e delta) (Hertz 1882; Johnson 1985, sec. 4.2),
// Mindlin tangential spring kt = 8 G* sqrt(R_e delta) (Mindlin, J. Appl. Mech. 16, 1949),
// dashpots gn = -2 sqrt(5/6) beta sqrt(S_n m*), S_n = 2 Y* sqrt(R_e delta), and
// gt = -2 sqrt(5/6) beta sqrt(kt m*) (Tsuji et al. 1992; LIGGGHTS 3.8's hertz model), so a
// normal impact rebounds with the restitution e that set beta. Normal spring energy: the
// integral of 4/3 Y* sqrt(R_e) delta^1.5, 8/15 Y* sqrt(R_e) delta^2.5 = 2/5 kn delta^2.
JAMROD_KERNEL ContactCoefficients hertz_mindlin_law(const ContactMaterial &m, const ContactGeometry &g) {
  ContactCoefficients c;
  const double sq = std::sqrt(g.r_eff * g.delta);  // sqrt(R_e delta)
  c.kn = 4.0 / 3.0 * m.Y * sq;
  c.kt = 8.0 * m.G * sq;
  const double Sn = 2.0 * m.Y * sq;
  c.gn = -2.0 * SQRT_5_6 * m.beta * std::sqrt(Sn * g.m_eff);
  c.gt = -2.0 * SQRT_5_6 * m.beta * std::sqrt(c.kt * g.m_eff);
  c.normal_energy = 0.4 * c.kn * g.delta * g.delta;
  return c;
}

// Normal force on the bead along n: spring and dashpot, Fn = kn delta - gn vn (> 0 pushes apart).
JAMROD_KERNEL double normal_force(const ContactCoefficients &c, const ContactGeometry &g) {
  return c.kn * g.delta - c.gn * g.vn;
}

// Coulomb's bound on the tangential force: mu |Fn|.
JAMROD_KERNEL double coulomb_limit(double mu, double Fn) { return mu * std::fabs(Fn); }

// Coulomb cap |Ft| <= cap on a tangential force (in place); true when it slides (the cap bound).
JAMROD_KERNEL bool coulomb_cap(double *Ft, double cap) {
  const double ftmag = std::sqrt(dot3(Ft, Ft));
  if (!(ftmag > cap)) return false;
  const double scale = ftmag > 0.0 ? cap / ftmag : 0.0;
  JAMROD_EACH_COMPONENT(m) Ft[m] *= scale;
  return true;
}

// Turn v (perpendicular to unit a) by the smallest rotation taking a to unit b (Rodrigues):
// v' = c v + (a x b) x v + (a x b)((a x b) . v) / (1 + c), c = a . b; keeps |v|, v' . b = 0.
// False when a and b are opposite (no unique rotation).
JAMROD_KERNEL bool turn_with_normal(double *v, const double *a, const double *b) {
  const double c = dot3(a, b);
  if (c <= -1.0 + 1e-12) return false;
  double k[3], kv[3];
  cross3(a, b, k);
  cross3(k, v, kv);
  const double kdot = dot3(k, v) / (1.0 + c);
  JAMROD_EACH_COMPONENT(m) v[m] = c * v[m] + kv[m] + k[m] * kdot;
  return true;
}

// A stored tangential spring xi carried to the contact's current normal n: turned from the
// normal it was stored with (n_stored) and projected into the tangent plane (round-off); zero
// when the contact is new (in_contact false) or its normal flipped.
JAMROD_KERNEL void carry_spring(double *xi, const double *n_stored, bool in_contact, const double *n) {
  if (!in_contact || !turn_with_normal(xi, n_stored, n)) xi[0] = xi[1] = xi[2] = 0.0;
  const double xin = dot3(xi, n);
  JAMROD_EACH_COMPONENT(m) xi[m] -= xin * n[m];
}

// The tangential spring's energy change over the step and its energy now (J).
struct SpringEnergy {
  double now, change;
};

// Tangential spring with history and Coulomb friction (Cundall & Strack 1979; Mindlin's kt
// under hertz): with `grow` (a step, not a set-up) the spring stretches by the sliding
// xi += vt dt; Ft = -kt xi - gt vt, capped at |Ft| <= cap (mu |Fn|); when it slides the spring
// is reset to the one that, with the dashpot, gives the capped force: xi = -(Ft + gt vt) / kt.
JAMROD_KERNEL SpringEnergy tangential_spring(double *xi, const double *vt, double kt, double gt, double cap, double dt,
                                      bool grow, double *Ft) {
  SpringEnergy u;
  const double u_old = 0.5 * kt * dot3(xi, xi);
  if (grow)
    JAMROD_EACH_COMPONENT(m) xi[m] += vt[m] * dt;
  JAMROD_EACH_COMPONENT(m) Ft[m] = -kt * xi[m] - gt * vt[m];
  if (coulomb_cap(Ft, cap))
    JAMROD_EACH_COMPONENT(m) xi[m] = kt > 0.0 ? -(Ft[m] + gt * vt[m]) / kt : 0.0;
  u.now = 0.5 * kt * dot3(xi, xi);
  u.change = u.now - u_old;
  return u;
}

// Viscous tangential force without history, capped the same way: Ft = -gt vt, |Ft| <= cap.
JAMROD_KERNEL void tangential_viscous(const double *vt, double gt, double cap, double *Ft) {
  JAMROD_EACH_COMPONENT(m) Ft[m] = -gt * vt[m];
  coulomb_cap(Ft, cap);
}

}  // namespace jamrod

#endif
