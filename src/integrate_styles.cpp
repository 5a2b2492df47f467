// The launcher's Update::new_integrate: see integrate_styles.h for why and how.
#include "integrate_styles.h"

#include <dlfcn.h>

#include <cstdio>
#include <map>
#include <string>

#include "error.h"
#include "lammps.h"
#include "update.h"

namespace {

std::map<std::string, jamrod::IntegrateCreator> &styles() {
  static std::map<std::string, jamrod::IntegrateCreator> map;
  return map;
}

// The library's Update::new_integrate(char *, int, char **, char *, int &), by its mangled name.
typedef void (*LibraryNewIntegrate)(LAMMPS_NS::Update *, char *, int, char **, char *, int &);
const char *LIBRARY_SYMBOL = "_ZN9LAMMPS_NS6Update13new_integrateEPciPS1_S1_Ri";

}  // namespace

namespace jamrod {

void add_integrate_style(const char *name, IntegrateCreator creator) { styles()[name] = creator; }

}  // namespace jamrod

void LAMMPS_NS::Update::new_integrate(char *style, int narg, char **arg, char *suffix, int &sflag) {
  std::map<std::string, jamrod::IntegrateCreator>::const_iterator it = styles().find(style);
  if (it != styles().end()) {
    sflag = 0;
    integrate = it->second(lmp, narg, arg);
    return;
  }
  static LibraryNewIntegrate library = (LibraryNewIntegrate)dlsym(RTLD_NEXT, LIBRARY_SYMBOL);
  if (!library) {
    char msg[256];
    snprintf(msg, sizeof(msg), "jamrod launcher: run style '%s': libliggghts' %s not found (%s)", style,
             LIBRARY_SYMBOL, dlerror());
    error->all(FLERR, msg);
  }
  library(this, style, narg, arg, suffix, sflag);
}
