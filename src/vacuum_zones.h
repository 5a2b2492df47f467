// Vacuum levels by zone, shared by fix vacuum/contact and fix vacuum/membrane.
//
// Zone 0 carries the default `level V`; zone z >= 1 the z-th `region REG level V`
// keyword (for an atom inside several regions the last one wins). V is a number
// in [0, 1] or v_name, an equal-style variable evaluated every step and
// range-checked. `tag static` assigns an atom's zone once (the fix stores it per
// atom); `tag dynamic` re-assigns it every step from the current position.
#ifndef JAMROD_VACUUM_ZONES_H
#define JAMROD_VACUUM_ZONES_H

#include <string>
#include <vector>

#include "pointers.h"

namespace jamrod {

class VacuumZones : protected LAMMPS_NS::Pointers {
 public:
  // `style` prefixes every error message, e.g. "Fix vacuum/contact".
  VacuumZones(LAMMPS_NS::LAMMPS *lmp, const char *style);

  // Consumes `level V`, `region REG level V` or `tag static|dynamic` at arg[iarg]:
  // returns the number of words used, 0 when arg[iarg] is another keyword.
  int parse(int narg, char **arg, int iarg);
  bool has_default() const { return have_default; }

  void init();                        // resolve the variables (they exist by now)
  bool varies() const;                // a variable level or dynamic tagging
  bool dynamic() const { return dynamic_tag; }
  double max_level() const;           // a variable level counts as 1
  void evaluate();                    // this step's level of every zone
  void prematch();                    // before zone_of() on moving regions
  int zone_of(double *x) const;       // zone of a position
  void assign(double *zone, int groupbit) const;  // zone of every owned group atom (others: 0)
  double level(int zone) const { return values[zone]; }
  int size() const { return (int)sources.size(); }

 private:
  struct Source {
    std::string text;      // as written, for messages
    double value;          // constant level
    std::string variable;  // or an equal-style variable
    int ivar;
  };
  std::string style;
  bool have_default, dynamic_tag;
  std::vector<Source> sources;  // [0] default, [z] region z-1
  std::vector<int> iregion;
  std::vector<double> values;

  Source parse_level(const char *text, const char *where);
};

}  // namespace jamrod

#endif
