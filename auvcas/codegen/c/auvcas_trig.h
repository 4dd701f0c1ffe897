/* auvcas_trig.h: the trig input of the generated cl_step, computed incrementally (auvcas).
 *
 * cl_step's last input holds, for each signal y_i(t) = A_i sin(f_i t + phi_i) of the
 * scenario (omega(t) and the diagonal entries of Delta(t); frequency, phase and amplitude
 * from the generated cl_signals), 6 entries: A_i sin(f_i t + phi_i), A_i cos(f_i t + phi_i),
 * sin(f_i dt/2), cos(f_i dt/2), sin(f_i dt), cos(f_i dt).
 *
 * The quadrature pair is computed afresh every AUVCAS_TRIG_ANCHOR steps (and whenever dt
 * changes), in between rotated by f_i dt from the previous step (angle addition: 4
 * multiplies instead of a sincos).  Rounding drift over 64 rotations is ~1e-14; the rotated
 * value belongs to t[k-1] + dt[k-1], which differs from the stored t[k] by its own rounding
 * (<= ~1e-13 s at 600 s), so y_i is off by at most ~1e-13 f A.  An anchor with f_i = 1,
 * phi_i = 0, A_i = 1 is sin(t[k]) exactly.  Header-only (static functions), no globals: thread-safe. */
#ifndef AUVCAS_TRIG_H
#define AUVCAS_TRIG_H

#include <math.h>

#define AUVCAS_TRIG_ANCHOR 64
/* Most oscillators a closed loop may have (cl_signals' output length). */
#define AUVCAS_MAX_OSC 8
/* Entries of the trig input per oscillator. */
#define AUVCAS_TRIG_PER_OSC 6

typedef struct {
  long long n;                 /* number of oscillators */
  double f[AUVCAS_MAX_OSC];    /* frequencies [rad/s] */
  double ph[AUVCAS_MAX_OSC];   /* phases [rad] */
  double a[AUVCAS_MAX_OSC];    /* amplitudes */
  double rs[AUVCAS_MAX_OSC];   /* sin(f dt_rot) */
  double rc[AUVCAS_MAX_OSC];   /* cos(f dt_rot) */
  double dt_trig, dt_rot;      /* dt of the half-step and of the rotation entries */
} auvcas_osc;

/* Set up n oscillators (frequencies f, phases ph, amplitudes a); returns 1 if n is out of
 * range. */
static inline int auvcas_osc_init(auvcas_osc *o, const double *f, const double *ph,
                                  const double *a, long long n) {
  long long i;
  if (n < 0 || n > AUVCAS_MAX_OSC) return 1;
  o->n = n;
  for (i = 0; i < n; ++i) {
    o->f[i] = f[i];
    o->ph[i] = ph[i];
    o->a[i] = a[i];
    o->rs[i] = 0;
    o->rc[i] = 1;
  }
  o->dt_trig = NAN;
  o->dt_rot = NAN;
  return 0;
}

/* Fill trig (AUVCAS_TRIG_PER_OSC n entries) for step k of a grid with step starts t and lengths dt. */
static inline void auvcas_osc_step(auvcas_osc *o, long long k, const double *t, const double *dt,
                            double *trig) {
  long long i;
  double s0, *g;
  int anchor = k % AUVCAS_TRIG_ANCHOR == 0 || !(dt[k - 1] == o->dt_rot);
  for (i = 0; i < o->n; ++i) {
    g = trig + AUVCAS_TRIG_PER_OSC * i;
    if (anchor) {
      g[0] = o->a[i] * sin(o->f[i] * t[k] + o->ph[i]);
      g[1] = o->a[i] * cos(o->f[i] * t[k] + o->ph[i]);
    } else {
      /* the pair at f t[k] = f (t[k-1] + dt[k-1]) by angle addition from the last step */
      s0 = g[0];
      g[0] = s0 * o->rc[i] + g[1] * o->rs[i];
      g[1] = g[1] * o->rc[i] - s0 * o->rs[i];
    }
  }
  if (!(dt[k] == o->dt_trig)) {
    o->dt_trig = dt[k];
    for (i = 0; i < o->n; ++i) {
      trig[AUVCAS_TRIG_PER_OSC * i + 2] = sin(o->f[i] * dt[k] / 2);
      trig[AUVCAS_TRIG_PER_OSC * i + 3] = cos(o->f[i] * dt[k] / 2);
    }
  }
  if (!(dt[k] == o->dt_rot)) {
    o->dt_rot = dt[k];
    for (i = 0; i < o->n; ++i) {
      o->rs[i] = sin(o->f[i] * dt[k]);
      o->rc[i] = cos(o->f[i] * dt[k]);
      trig[AUVCAS_TRIG_PER_OSC * i + 4] = o->rs[i];
      trig[AUVCAS_TRIG_PER_OSC * i + 5] = o->rc[i];
    }
  }
}

#endif
