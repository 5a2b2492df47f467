// Keyword parsing for the fixes: see fix_args.h for the message formats.
#include "fix_args.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "error.h"
#include "force.h"
#include "group.h"

namespace jamrod {

FixArgs::FixArgs(LAMMPS_NS::LAMMPS *lmp, const char *style_, int narg_, char **arg_, int first)
    : Pointers(lmp), style(style_), narg(narg_), arg(arg_), pos(first) {}

bool FixArgs::is(const char *k) const { return pos < narg && strcmp(arg[pos], k) == 0; }

void FixArgs::fail(const char *what) const {
  const std::string msg = style + ": " + what;
  error->all(FLERR, msg.c_str());
}

const char *FixArgs::value_word() const {
  if (pos + 1 >= narg) {
    char msg[512];
    snprintf(msg, sizeof(msg), "keyword '%s' needs a value", arg[pos]);
    fail(msg);
  }
  return arg[pos + 1];
}

// The whole word must be a finite number (force->numeric alone would read "1x" as 1 or stop
// with a message that names no keyword).
double FixArgs::checked_number(const char *keyword, const char *word) const {
  char *end = NULL;
  const double x = strtod(word, &end);
  if (end == word || *end != '\0' || !std::isfinite(x)) {
    char msg[512];
    snprintf(msg, sizeof(msg), "keyword '%s' needs a number, got '%s'", keyword, word);
    fail(msg);
  }
  return force->numeric(FLERR, word);
}

void FixArgs::out_of_range(const char *keyword, const char *bound, const char *unit, const char *word) const {
  char msg[512];
  if (unit && unit[0]) snprintf(msg, sizeof(msg), "keyword '%s' must be %s (%s), got %s", keyword, bound, unit, word);
  else snprintf(msg, sizeof(msg), "keyword '%s' must be %s, got %s", keyword, bound, word);
  fail(msg);
}

const char *FixArgs::text() {
  const char *word = value_word();
  pos += 2;
  return word;
}

double FixArgs::number() {
  const char *keyword = arg[pos], *word = value_word();
  const double x = checked_number(keyword, word);
  pos += 2;
  return x;
}

double FixArgs::positive(const char *unit) {
  const char *keyword = arg[pos], *word = value_word();
  const double x = checked_number(keyword, word);
  if (!(x > 0.0)) out_of_range(keyword, "> 0", unit, word);
  pos += 2;
  return x;
}

double FixArgs::non_negative(const char *unit) {
  const char *keyword = arg[pos], *word = value_word();
  const double x = checked_number(keyword, word);
  if (!(x >= 0.0)) out_of_range(keyword, ">= 0", unit, word);
  pos += 2;
  return x;
}

double FixArgs::within(double lo, double hi, const char *what, bool include_hi) {
  const char *keyword = arg[pos], *word = value_word();
  const double x = checked_number(keyword, word);
  if (!(x >= lo && (include_hi ? x <= hi : x < hi))) {
    char bound[96];
    snprintf(bound, sizeof(bound), "in [%g, %g%c", lo, hi, include_hi ? ']' : ')');
    out_of_range(keyword, bound, what, word);
  }
  pos += 2;
  return x;
}

double FixArgs::fraction(const char *what) {
  const char *keyword = arg[pos], *word = value_word();
  const double x = checked_number(keyword, word);
  if (!(x > 0.0 && x <= 1.0)) out_of_range(keyword, "in (0, 1]", what, word);
  pos += 2;
  return x;
}

int FixArgs::integer_at_least(int lo, const char *what) {
  const char *keyword = arg[pos], *word = value_word();
  char *end = NULL;
  const long x = strtol(word, &end, 10);
  if (end == word || *end != '\0' || x < lo || x > 2000000000L) {
    char bound[64];
    snprintf(bound, sizeof(bound), "an integer >= %d", lo);
    out_of_range(keyword, bound, what, word);
  }
  pos += 2;
  return force->inumeric(FLERR, word);
}

int FixArgs::choice(const char *a, const char *b, const char *c) {
  const char *keyword = arg[pos], *word = value_word();
  const char *words[3] = {a, b, c};
  for (int k = 0; k < 3 && words[k]; ++k)
    if (strcmp(word, words[k]) == 0) {
      pos += 2;
      return k;
    }
  char msg[512];
  if (c) snprintf(msg, sizeof(msg), "keyword '%s' must be %s, %s or %s, got '%s'", keyword, a, b, c, word);
  else snprintf(msg, sizeof(msg), "keyword '%s' must be %s or %s, got '%s'", keyword, a, b, word);
  fail(msg);
  return -1;
}

int FixArgs::group_index(const char *role) {
  const char *keyword = arg[pos], *word = value_word();
  const int g = group->find(word);
  if (g < 0) {
    char msg[512];
    snprintf(msg, sizeof(msg), "keyword '%s': %s group '%s' does not exist (define it before the fix)", keyword, role,
             word);
    fail(msg);
  }
  pos += 2;
  return g;
}

void FixArgs::numbers(int n, double *out) {
  const char *keyword = arg[pos];
  if (pos + n >= narg) {
    char msg[512];
    snprintf(msg, sizeof(msg), "keyword '%s' needs %d values", keyword, n);
    fail(msg);
  }
  for (int k = 0; k < n; ++k) out[k] = checked_number(keyword, arg[pos + 1 + k]);
  pos += 1 + n;
}

void FixArgs::unknown(const char *expected) const {
  char msg[512];
  snprintf(msg, sizeof(msg), "unknown keyword '%s' (expected %s)", arg[pos], expected);
  fail(msg);
}

void FixArgs::require(bool given, const char *keyword, const char *what) const {
  if (given) return;
  char msg[512];
  snprintf(msg, sizeof(msg), "missing keyword '%s' (%s)", keyword, what);
  fail(msg);
}

}  // namespace jamrod
