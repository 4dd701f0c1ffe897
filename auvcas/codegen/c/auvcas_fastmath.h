/* auvcas_fastmath.h: a faster tanh, and inline fmax/fmin, for the generated closed loop (auvcas).
 *
 * Included by the generated auvcas_cl.c right after <math.h> (auvcas.codegen.mission_lib).  glibc's
 * tanh goes through expm1 and took a quarter of a mission's time (perf: __expm1_fma 16 %,
 * __tanh 8 %); tanh(x) = sign(x) (1 - t) / (1 + t) with t = exp(-2 |x|) costs one exp.
 * Absolute error <= ~3e-16 everywhere (t carries exp's <= 1 ulp; 1 - t is exact by
 * Sterbenz for t >= 1/2), so the relative error grows for |x| << 1 while the value stays
 * within 3e-16 of tanh(x); exact at 0, +/-1 at +/-inf, NaN for NaN, -0 for -0
 * (tests/campaign/test_montecarlo.py::test_fast_tanh).  The guidance uses it as
 * theta_I tanh(K_z (z - z_D)), i.e. to ~3e-17 rad. */
#ifndef AUVCAS_FASTMATH_H
#define AUVCAS_FASTMATH_H

#include <math.h>

static inline double auvcas_tanh(double x) {
  double t = exp(-2.0 * fabs(x));
  return copysign((1.0 - t) / (1.0 + t), x);
}

#define tanh(x) auvcas_tanh(x)

/* fmax/fmin with C99's NaN rule (a NaN argument loses to a number), inline: without
 * -ffinite-math-only gcc calls libm through the PLT for them (4 + 4 calls per RK4 step in
 * the saturation; perf: ~2 % of a mission).  Signed zeros may come out either way, as C99
 * allows. */
static inline double auvcas_fmax(double x, double y) { return (x > y || y != y) ? x : y; }
static inline double auvcas_fmin(double x, double y) { return (x < y || y != y) ? x : y; }

#define fmax(x, y) auvcas_fmax(x, y)
#define fmin(x, y) auvcas_fmin(x, y)

#endif
