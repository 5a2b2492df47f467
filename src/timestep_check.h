// The fixes' explicit time-step check: a damped spring mode's critical step, and the refusal above it.
#ifndef JAMROD_TIMESTEP_CHECK_H
#define JAMROD_TIMESTEP_CHECK_H

#include <cmath>
#include <cstdio>

#include "critical_step.h"
#include "error.h"
#include "run_status.h"

namespace jamrod {

// One spring k (N/m) with dashpot c (N s/m) on mass m (kg): omega = sqrt(k / m) (rad/s),
// zeta = c / (2 sqrt(k m)), and dt_crit = critical_time_step(omega, zeta) (s)
// (docs/model.md, "Critical time step").
struct SpringMode {
  double omega, zeta, dt_crit;
};

inline SpringMode spring_mode(double k, double c, double m) {
  SpringMode mode;
  mode.omega = std::sqrt(k / m);
  mode.zeta = c / (2.0 * std::sqrt(k * m));
  mode.dt_crit = critical_time_step(mode.omega, mode.zeta);
  return mode;
}

// Stops the run (error->all, status refused) when dt > safety x dt_crit, with
//   "<style>: time step DT s exceeds S x the critical step DTC s of <mode>: use dt <= X s or <remedy>"
// `mode` names the limiting mode and its parameters, `remedy` the other way out.
inline void refuse_time_step(LAMMPS_NS::Error *error, const char *style, double dt, double safety, double dt_crit,
                             const char *mode, const char *remedy) {
  if (!(dt > safety * dt_crit)) return;
  char msg[1024];  // room for a 512-character mode text
  snprintf(msg, sizeof(msg),
           JAMROD_STATUS_REFUSED "%s: time step %g s exceeds %g x the critical step %g s of %s: use dt <= %g s or %s",
           style, dt, safety, dt_crit, mode, safety * dt_crit, remedy);
  error->all(FLERR, msg);
}

}  // namespace jamrod

#endif
