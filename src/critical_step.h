// Stability limit of explicit time integration, shared by the fixes' time-step checks.
#ifndef JAMROD_CRITICAL_STEP_H
#define JAMROD_CRITICAL_STEP_H

#include <cmath>

namespace jamrod {

// Velocity Verlet (as LIGGGHTS integrates) with the dashpot evaluated at the
// half-step velocity is stable for dt omega < 2 (sqrt(1 + zeta^2) - zeta)
// (docs/model.md, "Critical time step"): omega the highest undamped frequency (rad/s),
// zeta its damping ratio. zeta = 0 gives the familiar 2 / omega.
inline double critical_time_step(double omega, double zeta) {
  return 2.0 * (std::sqrt(1.0 + zeta * zeta) - zeta) / omega;
}

}  // namespace jamrod

#endif
