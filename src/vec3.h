// Vector algebra on double[3]: the one definition the fixes and kernels share (pure C++).
#ifndef JAMROD_VEC3_H
#define JAMROD_VEC3_H

// for (int m = 0; m < 3; ++m), unrolled: GCC -O2 leaves such loops rolled, and the contact loops
// have a dozen of them (unrolled: ~15 % fewer instructions per contact, the same operations).
#define JAMROD_EACH_COMPONENT(m) _Pragma("GCC unroll 3") for (int m = 0; m < 3; ++m)

// A kernel called from a contact loop compiled with options of its own (an optimize attribute):
// GCC inlines a plain inline function only into callers with its options, so the kernels ask for it.
#if defined(__GNUC__)
#define JAMROD_KERNEL inline __attribute__((always_inline))
#else
#define JAMROD_KERNEL inline
#endif

namespace jamrod {

inline double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// c = a x b (c must not alias a or b).
inline void cross3(const double *a, const double *b, double *c) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

// c = a - b.
inline void sub3(const double *a, const double *b, double *c) {
  c[0] = a[0] - b[0];
  c[1] = a[1] - b[1];
  c[2] = a[2] - b[2];
}

// Lever-rule blend c = (1 - t) a + t b: the value at the point of parameter t on segment a-b.
inline void blend3(const double *a, const double *b, double t, double *c) {
  for (int m = 0; m < 3; ++m) c[m] = (1.0 - t) * a[m] + t * b[m];
}

}  // namespace jamrod

#endif
