// build/liggghts-jamrod: Debian's LIGGGHTS 3.8.0 with the jamrod fix styles.
// Same command line as `liggghts` (-in, -var NAME VALUE, -log, -screen, ...).
// Exit code: 0 on success; LIGGGHTS errors (error->all/one) exit non-zero
// from inside the library.
#include <mpi.h>
#include <cstdio>
#include <cstring>

#include "lammps.h"
#include "input.h"
#include "register_styles.h"
#include "universe.h"

// LIGGGHTS 3.8's Error::all and Error::one append, at random (time-seeded, 1 run in 5), a
// "comment from the off" or "tip of the day" through a pointer into a destroyed std::string
// (error_special.h: generate_message returns msg.c_str() of a local): garbage bytes, or a read
// of freed memory, after the error line in the log. It only does so when the version string
// contains "PUBLIC"; lower-casing those letters in place (the buffer is the Universe's own)
// switches it off. The version is otherwise only printed and compared by read_restart (a
// restart written by plain `liggghts` then gets a version-mismatch warning).
static void silence_error_jokes(LAMMPS_NS::LAMMPS &lmp) {
  char *tag = std::strstr(lmp.universe->version, "PUBLIC");
  if (tag)
    for (int i = 0; i < 6; ++i) tag[i] = (char)(tag[i] - 'A' + 'a');
}

// LIGGGHTS' Error::one (e.g. read_data's "Cannot open file") prints its message and calls MPI_Abort,
// which ends the process without flushing stdio: the message and the log's last lines were lost.
// This MPI_Abort (the MPI profiling interface: the library's calls resolve to it) flushes them first.
extern "C" int MPI_Abort(MPI_Comm comm, int errorcode) {
  std::fflush(NULL);
  return PMPI_Abort(comm, errorcode);
}

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  {
    LAMMPS_NS::LAMMPS lmp(argc, argv, MPI_COMM_WORLD);
    jamrod::register_styles(&lmp);
    silence_error_jokes(lmp);
    lmp.input->file();
  }
  MPI_Finalize();
  return 0;
}
