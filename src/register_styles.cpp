// The one access workaround of the project.
//
// LIGGGHTS 3.8 has no plugin loader: fix styles are looked up in
// Modify::fix_map, a private std::map filled at construction from the
// style_fix.h list compiled into libliggghts. Debian ships the library
// without our styles, so the launcher inserts them into that map before
// the input script is read. The map is private and has no accessor; we
// widen access for this one translation unit only. Nothing else in the
// project touches Modify's internals.
#include <map>
#include <string>

#define private public
#include "modify.h"
#undef private

#include "lammps.h"
#include "register_styles.h"
#include "fix_guard_blowup.h"
#include "fix_chain_kelvinvoigt.h"
#include "fix_core_contact.h"
#include "fix_damping_local.h"
#include "fix_load_cycle.h"
#include "fix_vacuum_contact.h"
#include "fix_vacuum_membrane.h"
#include "fix_membrane_bag.h"
#include "fix_restart_verlet.h"
#include "fix_settle_stop.h"
#include "integrate_styles.h"
#include "verlet_settle.h"

namespace {
template <typename T>
LAMMPS_NS::Fix *create_fix(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg) {
  return new T(lmp, narg, arg);
}
template <typename T>
LAMMPS_NS::Integrate *create_integrate(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg) {
  return new T(lmp, narg, arg);
}
}  // namespace

namespace jamrod {

void register_styles(LAMMPS_NS::LAMMPS *lmp) {
  std::map<std::string, LAMMPS_NS::Modify::FixCreator> &fixes = *lmp->modify->fix_map;
  fixes["chain/kelvinvoigt"] = &create_fix<LAMMPS_NS::FixChainKelvinVoigt>;
  fixes["vacuum/contact"] = &create_fix<LAMMPS_NS::FixVacuumContact>;
  fixes["vacuum/membrane"] = &create_fix<LAMMPS_NS::FixVacuumMembrane>;
  fixes["membrane/bag"] = &create_fix<LAMMPS_NS::FixMembraneBag>;
  fixes["core/contact"] = &create_fix<LAMMPS_NS::FixCoreContact>;
  fixes["damping/local"] = &create_fix<LAMMPS_NS::FixDampingLocal>;
  fixes["load/cycle"] = &create_fix<LAMMPS_NS::FixLoadCycle>;
  fixes["restart/verlet"] = &create_fix<LAMMPS_NS::FixRestartVerlet>;
  fixes["guard/blowup"] = &create_fix<LAMMPS_NS::FixGuardBlowup>;
  fixes["settle/stop"] = &create_fix<LAMMPS_NS::FixSettleStop>;
  // run styles: no map in LIGGGHTS 3.8, see integrate_styles.h
  jamrod::add_integrate_style("verlet/settle", &create_integrate<LAMMPS_NS::VerletSettle>);
}

}  // namespace jamrod
