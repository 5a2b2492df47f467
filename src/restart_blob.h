// One versioned restart blob for a fix's global state, written and read the same way by every fix.
//
// Layout (doubles): a tag that marks this project's blobs, the fix's layout version, the count of
// values that follow, the values. Written by rank 0 in LIGGGHTS' global restart format (the size
// in bytes, then the doubles); read back on every rank. A blob of another layout (an older build,
// another version of the fix) or of another size than the fix expects stops the run with
//   Fix STYLE: the restart file's state of this fix is layout version V, this build reads version W: ...
//   Fix STYLE: the restart file holds N values of this fix's state, this fix expects M (...)
// instead of reading values into the wrong places.
#ifndef JAMROD_RESTART_BLOB_H
#define JAMROD_RESTART_BLOB_H

#include <cstdio>
#include <string>
#include <vector>

#include "error.h"

namespace jamrod {

// "jamrod" as a number (exact in a double): the first value of every blob of this project.
const double RESTART_BLOB_TAG = 116873213357924.0;

class RestartWriter {
 public:
  explicit RestartWriter(int version) {
    values.push_back(RESTART_BLOB_TAG);
    values.push_back((double)version);
    values.push_back(0.0);
  }
  void add(double x) { values.push_back(x); }
  void add(const double *x, int n) { values.insert(values.end(), x, x + n); }
  void add(const std::vector<double> &x) { values.insert(values.end(), x.begin(), x.end()); }
  // Rank 0 writes (LIGGGHTS hands the other ranks no file).
  void write(FILE *fp, int me) {
    if (me != 0) return;
    values[2] = (double)(values.size() - 3);
    const int size = (int)(values.size() * sizeof(double));
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(&values[0], sizeof(double), values.size(), fp);
  }

 private:
  std::vector<double> values;
};

class RestartReader {
 public:
  // Checks the tag and the version; `expected` values must follow (-1: any count, checked by the
  // caller with count()).
  RestartReader(LAMMPS_NS::Error *error_, const char *style_, const char *buf, int version, int expected)
      : error(error_), style(style_), data(reinterpret_cast<const double *>(buf)), pos(3), n(0) {
    char msg[640];
    if (data[0] != RESTART_BLOB_TAG) {
      snprintf(msg, sizeof(msg), "%s: the restart file's state of this fix is not in this build's layout (no "
               "layout version): resume with the build that wrote it, or start the run afresh", style.c_str());
      error->all(FLERR, msg);
    }
    if (data[1] != (double)version) {
      snprintf(msg, sizeof(msg), "%s: the restart file's state of this fix is layout version %g, this build reads "
               "version %d: resume with the build that wrote it, or start the run afresh", style.c_str(), data[1],
               version);
      error->all(FLERR, msg);
    }
    n = (int)data[2];
    if (expected >= 0) expect(expected, "");
  }

  int count() const { return n; }
  // The size check: `what` says what sets the count (e.g. "3 per triangle of the mesh").
  void expect(int expected, const char *what) const {
    if (n == expected) return;
    char msg[640];
    snprintf(msg, sizeof(msg), "%s: the restart file holds %d values of this fix's state, this fix expects %d%s%s%s",
             style.c_str(), n, expected, what[0] ? " (" : "", what, what[0] ? ")" : "");
    error->all(FLERR, msg);
  }
  double next() {
    if (pos >= n + 3) {
      char msg[320];
      snprintf(msg, sizeof(msg), "%s: the restart file's state of this fix ends after %d values", style.c_str(), n);
      error->all(FLERR, msg);
    }
    return data[pos++];
  }
  int next_int() { return (int)next(); }
  bool next_flag() { return next() != 0.0; }

 private:
  LAMMPS_NS::Error *error;
  std::string style;
  const double *data;
  int pos, n;
};

}  // namespace jamrod

#endif
