/* auvcas_vmath.h: four-lane vector types and math for the generated cl_step4 (auvcas).
 *
 * Included by auvcas_vstep.c (auvcas.codegen.vector_step) when the compiler has GCC vector
 * extensions.  One vector holds one value of each of four runs; masks are lanes of -1/0
 * (what vector comparisons give).  Header-only, no globals. */
#ifndef AUVCAS_VMATH_H
#define AUVCAS_VMATH_H

#include <math.h>

typedef double auvcas_v4 __attribute__((vector_size(4 * sizeof(double))));
typedef long long auvcas_v4i __attribute__((vector_size(4 * sizeof(long long))));

/* |x|: clear the sign bits; a mask m as 1.0/0.0; m ? a : b, bitwise */
#define AUVCAS_ABS_MASK                                                                  \
  ((auvcas_v4i){0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL,        \
                0x7fffffffffffffffLL})
#define AUVCAS_ONE_BITS                                                                  \
  ((auvcas_v4i){0x3ff0000000000000LL, 0x3ff0000000000000LL, 0x3ff0000000000000LL,        \
                0x3ff0000000000000LL})
#define AUVCAS_TRUTH(m) ((auvcas_v4)((auvcas_v4i)(m) & AUVCAS_ONE_BITS))
#define AUVCAS_SELECT(m, a, b) \
  ((auvcas_v4)(((auvcas_v4i)(m) & (auvcas_v4i)(a)) | (~(auvcas_v4i)(m) & (auvcas_v4i)(b))))
#define AUVCAS_V4_ABS(x) ((auvcas_v4)((auvcas_v4i)(x) & AUVCAS_ABS_MASK))

/* The helpers take pointers: no vector crosses a call boundary, so a build without AVX
 * has no ABI warning (-Wpsabi). */

/* Vector sin and cos of four lanes at once (auvcas_v4_sincos).  Reduction (Cody-Waite):
 * k = nearest integer to |x| 2/pi, r = |x| - k pi/2 with pi/2 in three doubles,
 * the first two of 33 significant bits (k P1, k P2 exact for |k| < 2^20); on
 * |r| <= pi/4 Taylor polynomials to r^17 (sin) and r^16 (cos), truncation
 * < 1e-19; the quadrant and the sign of x select and negate, bitwise.  <= 1 ulp for
 * |x| <= 30 and <= 2 ulp to 1e5 against mpmath (tests/codegen/test_vector_step.py); lanes with
 * |x| >= 1e5, NaN or infinities make the whole vector go to libm.  The split of pi/2
 * and the coefficients 1/n! were computed for auvcas with mpmath (300 bits). */
static inline __attribute__((always_inline)) void auvcas_v4_sincos(const auvcas_v4 *xp, auvcas_v4 *s, auvcas_v4 *c) {
  const auvcas_v4 x = *xp;
  const auvcas_v4i big = (auvcas_v4i)(AUVCAS_V4_ABS(x) < 1e5) == 0;
  auvcas_v4 a, k, r, z, ps, pc, sr, cr, so, co;
  auvcas_v4i q, q1, q2, q3, neg;
  int l;
  if (big[0] | big[1] | big[2] | big[3]) {
    for (l = 0; l < 4; ++l) {
      (*s)[l] = sin(x[l]);
      (*c)[l] = cos(x[l]);
    }
    return;
  }
  a = AUVCAS_V4_ABS(x);
  k = (a * 0.6366197723675814 + 6755399441055744.0) - 6755399441055744.0;
  r = ((a - k * 1.5707963267341256) - k * 6.077100506303966e-11) - k * 2.0222662487959506e-21;
  z = r * r;
  ps = -0.16666666666666666 + z * (0.008333333333333333 + z * (-0.0001984126984126984 +
       z * (2.7557319223985893e-06 + z * (-2.505210838544172e-08 + z * (1.6059043836821613e-10 +
       z * (-7.647163731819816e-13 + z * 2.8114572543455206e-15))))));
  pc = -0.5 + z * (0.041666666666666664 + z * (-0.001388888888888889 +
       z * (2.48015873015873e-05 + z * (-2.755731922398589e-07 + z * (2.08767569878681e-09 +
       z * (-1.1470745597729725e-11 + z * 4.779477332387385e-14))))));
  sr = r + r * z * ps;
  cr = 1.0 + z * pc;
  q = __builtin_convertvector(k, auvcas_v4i) & 3;
  q1 = (q & 1) != 0;
  q2 = (q & 2) != 0;
  q3 = ((q + 1) & 2) != 0;
  neg = (auvcas_v4i)x < 0; /* the sign bit: -0 counts as negative */
  so = AUVCAS_SELECT(q1, cr, sr);
  co = AUVCAS_SELECT(q1, sr, cr);
  so = AUVCAS_SELECT(q2 ^ neg, -so, so);
  *s = so;
  *c = AUVCAS_SELECT(q3, -co, co);
}

/* Vector tanh (auvcas_v4_tanh), as the scalar auvcas_tanh of auvcas_fastmath.h:
 * sign(x) (1 - t) / (1 + t), t = exp(-2|x|), with the exponential on the vectors:
 * y = max(-2|x|, -708) (beyond, t < 1e-307 and the quotient is 1 either way),
 * k = nearest integer to y / ln 2, r = y - k ln2_hi - k ln2_lo (ln 2 split at
 * 42 bits: k ln2_hi exact for |k| <= 1024), Taylor to r^13 (truncation
 * < 5e-18 on |r| <= ln 2 / 2), times 2^k built from its exponent bits.  Absolute
 * error <= 3e-16 like the scalar one (tests/codegen/test_vector_step.py); a NaN lane sends the whole
 * vector to the scalar tanh.  ln 2 split and 1/n! computed for auvcas with mpmath. */
static inline __attribute__((always_inline)) void auvcas_v4_tanh(const auvcas_v4 *xp, auvcas_v4 *out) {
  const auvcas_v4 x = *xp;
  const auvcas_v4i nan = x != x;
  const auvcas_v4 lim = {-708.0, -708.0, -708.0, -708.0};
  auvcas_v4 y, k, r, p, t, q;
  auvcas_v4i bits;
  int l;
  if (nan[0] | nan[1] | nan[2] | nan[3]) {
    for (l = 0; l < 4; ++l) q[l] = tanh(x[l]);
    *out = q;
    return;
  }
  y = -2.0 * AUVCAS_V4_ABS(x);
  y = AUVCAS_SELECT(y < lim, lim, y);
  k = (y * 1.4426950408889634 + 6755399441055744.0) - 6755399441055744.0;
  r = (y - k * 0.6931471805598903) - k * 5.497923018708371e-14;
  p = 1.0 + r * (1.0 + r * (0.5 + r * (0.16666666666666666 + r * (0.041666666666666664 +
      r * (0.008333333333333333 + r * (0.001388888888888889 + r * (0.0001984126984126984 +
      r * (2.48015873015873e-05 + r * (2.7557319223985893e-06 + r * (2.755731922398589e-07 +
      r * (2.505210838544172e-08 + r * (2.08767569878681e-09 +
      r * 1.6059043836821613e-10))))))))))));
  bits = (__builtin_convertvector(k, auvcas_v4i) + 1023) << 52;
  t = p * (auvcas_v4)bits;
  q = (1.0 - t) / (1.0 + t);
  *out = (auvcas_v4)((auvcas_v4i)q | ((auvcas_v4i)x & ~AUVCAS_ABS_MASK));
}

/* Vector atan (auvcas_v4_atan), used by cl_step4 only when the generated file asks for it
 * (AUVCAS_WANT_LIBMVEC, auvcas.codegen.vector_step) and the build found glibc's libmvec
 * (AUVCAS_HAVE_LIBMVEC, set by auvcas.codegen.compiler after a compile-and-link probe):
 * _ZGVdN4v_atan, the 4-lane AVX2 atan of glibc >= 2.35, documented to <= 4 ulp; it is not
 * bit-equal to libm's atan (about a quarter of the values differ by 1-2 ulp), which is why
 * it is opt-in.  Otherwise libm's atan lane by lane, as without the request. */
#if defined(AUVCAS_HAVE_LIBMVEC) && defined(__AVX2__)
auvcas_v4 _ZGVdN4v_atan(auvcas_v4 x);
static inline __attribute__((always_inline)) void auvcas_v4_atan(const auvcas_v4 *xp,
                                                                 auvcas_v4 *out) {
  *out = _ZGVdN4v_atan(*xp);
}
#else
static inline __attribute__((always_inline)) void auvcas_v4_atan(const auvcas_v4 *xp,
                                                                 auvcas_v4 *out) {
  int l;
  for (l = 0; l < 4; ++l) (*out)[l] = atan((*xp)[l]);
}
#endif

#endif
