// The vacuum's follower pressure on the bag's triangles (fix membrane/bag).
//
// A skin triangle of level v takes f = -P v A n = -P v (x2 - x1) x (x3 - x1) / 2, a third on each
// node (A its current area, n its current unit outward normal): P v > 0 presses the skin inward.
// On a closed surface sum A n = 0, so a uniform level gives no net force. A septum triangle (an
// internal disc between two chambers) takes f = P (v_out - v_in) A n, v_out / v_in the levels of
// the zones at centroid +/- SEPTUM_OFFSET sqrt(2 A) n. A triangle's zone is its centroid's, found
// at the reference (`tag static`) or every step (`tag dynamic`).
#ifndef JAMROD_BAG_PRESSURE_H
#define JAMROD_BAG_PRESSURE_H

#include <cmath>

#include "vacuum_zones.h"
#include "vec3.h"

namespace jamrod {

// A septum's chambers are sampled this fraction of sqrt(2 A) off its plane (A its area).
const double SEPTUM_OFFSET = 0.01;

inline int zone_at(const VacuumZones &zones, const double *c) {
  double p[3] = {c[0], c[1], c[2]};
  return zones.zone_of(p);
}

// The zones of a triangle with centroid c, unit normal n and twice its area: a skin triangle's
// (zone[0]; zone[1] = 0), a septum's outer and inner sides (zone[0], zone[1]).
inline void triangle_zones(const VacuumZones &zones, bool septum, const double *c, const double *n,
                           double twice_area, int *zone) {
  if (!septum) {
    zone[0] = zone_at(zones, c);
    zone[1] = 0;
    return;
  }
  const double off = SEPTUM_OFFSET * std::sqrt(twice_area);
  double po[3], pi[3];
  for (int m = 0; m < 3; ++m) {
    po[m] = c[m] + off * n[m];
    pi[m] = c[m] - off * n[m];
  }
  zone[0] = zone_at(zones, po);
  zone[1] = zone_at(zones, pi);
}

// The level on a triangle under `tag dynamic`: its zone from the centroid c (a septum's: the
// difference between the points just off its plane along the unit normal n, the chambers' sides).
inline double moving_level(const VacuumZones &zones, bool septum, const double *c, const double *n, double area) {
  if (!septum) return zones.level(zone_at(zones, c));
  const double off = SEPTUM_OFFSET * std::sqrt(2.0 * area);
  double po[3], pi[3];
  for (int m = 0; m < 3; ++m) {
    po[m] = c[m] + off * n[m];
    pi[m] = c[m] - off * n[m];
  }
  return zones.level(zone_at(zones, po)) - zones.level(zone_at(zones, pi));
}

// The pressure factor under `tag dynamic`: each node of a triangle with nodes x1 x2 x3 and
// edge cross product cr = (x2 - x1) x (x3 - x1) takes coef cr (a third of the force).
JAMROD_KERNEL double moving_pressure_coef(const VacuumZones &zones, double pressure, bool septum, const double *x1,
                                   const double *x2, const double *x3, const double *cr) {
  const double twice_area = std::sqrt(dot3(cr, cr));
  double c[3], nrm[3];
  for (int m = 0; m < 3; ++m) {
    c[m] = (x1[m] + x2[m] + x3[m]) / 3.0;
    nrm[m] = twice_area > 0.0 ? cr[m] / twice_area : 0.0;
  }
  const double v = moving_level(zones, septum, c, nrm, 0.5 * twice_area);
  return (septum ? pressure * v : -pressure * v) / 6.0;
}

// The same under `tag static`, from the zones found at the reference: a septum's level is the
// difference across it; a skin triangle's factor is the step's skin_coef of its zone,
// -P v / 6 ((1/3)(1/2)).
JAMROD_KERNEL double static_pressure_coef(const VacuumZones &zones, double pressure, bool septum, const int *zone,
                                   const double *skin_coef) {
  if (septum) return pressure * (zones.level(zone[0]) - zones.level(zone[1])) / 6.0;
  return skin_coef[zone[0]];
}

}  // namespace jamrod

#endif
