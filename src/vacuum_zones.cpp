#include "vacuum_zones.h"

#include <algorithm>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "input.h"
#include "region.h"
#include "update.h"
#include "variable.h"

namespace jamrod {

// Tolerance of a level variable's value around [0, 1] (absolute): round-off of the deck's formula.
static const double LEVEL_ROUNDOFF = 1e-12;

VacuumZones::VacuumZones(LAMMPS_NS::LAMMPS *lmp, const char *style_)
    : Pointers(lmp), style(style_), have_default(false), dynamic_tag(false) {
  sources.resize(1);
  values.assign(1, 0.0);
}

VacuumZones::Source VacuumZones::parse_level(const char *text, const char *where) {
  Source s;
  s.text = text;
  s.value = 0.0;
  s.ivar = -1;
  if (strncmp(text, "v_", 2) == 0) {
    s.variable = text + 2;
    return s;  // resolved in init(), range-checked every step
  }
  char *end = NULL;
  const double x = strtod(text, &end);
  if (end == text || *end != '\0' || !(x >= 0.0 && x <= 1.0)) {
    char msg[512];
    snprintf(msg, sizeof(msg), "%s: keyword 'level'%s must be in [0, 1] (a vacuum level, or v_name), got %s",
             style.c_str(), where, text);
    error->all(FLERR, msg);
  }
  s.value = force->numeric(FLERR, text);
  return s;
}

int VacuumZones::parse(int narg, char **arg, int iarg) {
  char msg[512];
  const char *key = arg[iarg];
  if (strcmp(key, "level") == 0 || strcmp(key, "tag") == 0) {
    if (iarg + 1 >= narg) {
      snprintf(msg, sizeof(msg), "%s: keyword '%s' needs a value", style.c_str(), key);
      error->all(FLERR, msg);
    }
    const char *value = arg[iarg + 1];
    if (key[0] == 'l') {
      sources[0] = parse_level(value, "");
      have_default = true;
    } else if (strcmp(value, "static") == 0) {
      dynamic_tag = false;
    } else if (strcmp(value, "dynamic") == 0) {
      dynamic_tag = true;
    } else {
      snprintf(msg, sizeof(msg), "%s: keyword 'tag' must be static or dynamic, got '%s'", style.c_str(), value);
      error->all(FLERR, msg);
    }
    return 2;
  }
  if (strcmp(key, "region") != 0) return 0;
  if (iarg + 3 >= narg) {
    snprintf(msg, sizeof(msg), "%s: keyword 'region' needs a region ID, 'level' and a value", style.c_str());
    error->all(FLERR, msg);
  }
  const int ir = domain->find_region(arg[iarg + 1]);
  if (ir < 0) {
    snprintf(msg, sizeof(msg), "%s: region '%s' does not exist (define it before the fix)", style.c_str(),
             arg[iarg + 1]);
    error->all(FLERR, msg);
  }
  if (strcmp(arg[iarg + 2], "level") != 0) {
    snprintf(msg, sizeof(msg), "%s: expected 'level' after 'region %s', got '%s'", style.c_str(), arg[iarg + 1],
             arg[iarg + 2]);
    error->all(FLERR, msg);
  }
  char where[128];
  snprintf(where, sizeof(where), " of region %s", arg[iarg + 1]);
  sources.push_back(parse_level(arg[iarg + 3], where));
  iregion.push_back(ir);
  values.assign(sources.size(), 0.0);
  return 4;
}

void VacuumZones::init() {
  char msg[512];
  for (size_t z = 0; z < sources.size(); ++z) {
    Source &s = sources[z];
    if (s.variable.empty()) continue;
    s.ivar = input->variable->find(const_cast<char *>(s.variable.c_str()));
    if (s.ivar < 0) {
      snprintf(msg, sizeof(msg), "%s: variable '%s' (level %s) does not exist", style.c_str(),
               s.variable.c_str(), s.text.c_str());
      error->all(FLERR, msg);
    }
    if (!input->variable->equalstyle(s.ivar)) {
      snprintf(msg, sizeof(msg), "%s: variable '%s' must be equal-style", style.c_str(), s.variable.c_str());
      error->all(FLERR, msg);
    }
  }
}

bool VacuumZones::varies() const {
  if (dynamic_tag) return true;
  for (size_t z = 0; z < sources.size(); ++z)
    if (!sources[z].variable.empty()) return true;
  return false;
}

double VacuumZones::max_level() const {
  double vmax = 0.0;
  for (size_t z = 0; z < sources.size(); ++z) {
    const double v = sources[z].variable.empty() ? sources[z].value : 1.0;
    if (v > vmax) vmax = v;
  }
  return vmax;
}

void VacuumZones::evaluate() {
  for (size_t z = 0; z < sources.size(); ++z) {
    const Source &s = sources[z];
    if (s.variable.empty()) {
      values[z] = s.value;
      continue;
    }
    const double v = input->variable->compute_equal(s.ivar);
    // A formula's round-off (a clamped ramp evaluates to 1 + 2e-16) is not a user error:
    // within LEVEL_ROUNDOFF of [0, 1] the level is clamped, beyond it the run stops.
    if (!(v >= -LEVEL_ROUNDOFF && v <= 1.0 + LEVEL_ROUNDOFF)) {
      char msg[512];
      snprintf(msg, sizeof(msg), "%s: variable '%s' gives level %.10g at step " BIGINT_FORMAT ", outside [0, 1]",
               style.c_str(), s.variable.c_str(), v, update->ntimestep);
      error->all(FLERR, msg);
    }
    values[z] = std::min(1.0, std::max(0.0, v));
  }
}

void VacuumZones::prematch() {
  for (size_t z = 0; z < iregion.size(); ++z) domain->regions[iregion[z]]->prematch();
}

int VacuumZones::zone_of(double *x) const {
  for (int z = (int)iregion.size(); z >= 1; --z)
    if (domain->regions[iregion[z - 1]]->match(x)) return z;
  return 0;
}

void VacuumZones::assign(double *zone, int groupbit) const {
  for (int i = 0; i < atom->nlocal; ++i) zone[i] = (atom->mask[i] & groupbit) ? zone_of(atom->x[i]) : 0;
}

}  // namespace jamrod
