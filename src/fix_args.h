// Keyword parsing for the fixes: one cursor over `fix ID GROUP STYLE KEY VALUE ...` and one error format.
//
// Every message starts with the fix's style and names the keyword and the value as written:
//   Fix STYLE: keyword 'K' needs a value
//   Fix STYLE: keyword 'K' needs a number, got 'V'
//   Fix STYLE: keyword 'K' must be > 0 (UNIT), got V          (>= 0, in [LO, HI], an integer >= N alike)
//   Fix STYLE: keyword 'K' must be A or B, got 'V'            (A, B or C for three words)
//   Fix STYLE: keyword 'K': ROLE group 'G' does not exist (define it before the fix)
//   Fix STYLE: unknown keyword 'K' (expected A, B, ...)
//   Fix STYLE: missing keyword 'K' (WHAT)
// Numbers are checked (the whole word a finite number) and then converted by force->numeric or
// force->inumeric, LIGGGHTS' own conversions.
#ifndef JAMROD_FIX_ARGS_H
#define JAMROD_FIX_ARGS_H

#include <string>

#include "pointers.h"

namespace jamrod {

class FixArgs : protected LAMMPS_NS::Pointers {
 public:
  // `style` as it starts every message, e.g. "Fix core/contact"; the keywords from arg[first].
  FixArgs(LAMMPS_NS::LAMMPS *lmp, const char *style, int narg, char **arg, int first = 3);

  bool more() const { return pos < narg; }
  const char *key() const { return arg[pos]; }
  bool is(const char *k) const;
  // For parsers of their own (VacuumZones::parse): the cursor, and a skip of the words they used.
  int position() const { return pos; }
  void skip(int words) { pos += words; }

  // The keyword at the cursor and its value (both consumed), checked.
  const char *text();
  double number();
  double positive(const char *unit);
  double non_negative(const char *unit);
  double within(double lo, double hi, const char *what, bool include_hi = true);  // [lo, hi] or [lo, hi)
  double fraction(const char *what);  // in (0, 1]
  int integer_at_least(int lo, const char *what);
  // The index of the value among the words (two or three), e.g. choice("yes", "no") == 0 for yes.
  int choice(const char *a, const char *b, const char *c = NULL);
  int group_index(const char *role);  // an existing group's index; role names it ("core")
  // A keyword followed by `n` numbers (e.g. `dir X Y Z`): all consumed, the numbers into out.
  void numbers(int n, double *out);

  // Errors (error->all on every rank, the message as the file comment says).
  void unknown(const char *expected) const;
  void require(bool given, const char *keyword, const char *what) const;
  void fail(const char *what) const;  // "Fix STYLE: " + what

 private:
  std::string style;
  int narg;
  char **arg;
  int pos;

  const char *value_word() const;  // arg[pos + 1], or the "needs a value" error
  double checked_number(const char *keyword, const char *word) const;
  void out_of_range(const char *keyword, const char *bound, const char *unit, const char *word) const;
};

}  // namespace jamrod

#endif
