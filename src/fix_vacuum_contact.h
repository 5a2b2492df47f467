#ifdef FIX_CLASS
FixStyle(vacuum/contact,FixVacuumContact)
#else
#ifndef LMP_FIX_VACUUM_CONTACT_H
#define LMP_FIX_VACUUM_CONTACT_H
#include "fix.h"
namespace LAMMPS_NS {
class FixVacuumContact : public Fix {
 public:
  FixVacuumContact(class LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg) {}
  int setmask() { return 0; }
};
}
#endif
#endif
