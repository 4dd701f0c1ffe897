/* auvcas_work.h: what the hand-written C loops share (auvcas): the divergence test and the
 * work arrays of a generated CasADi function.  Include it after the generated header (which
 * defines casadi_int and casadi_real) and auvcas_config.h (AUVCAS_DIVERGED).  Header-only,
 * no globals. */
#ifndef AUVCAS_WORK_H
#define AUVCAS_WORK_H

#include <math.h>
#include <stdlib.h>

/* 1 if some entry of x[0..nx) is NaN or has magnitude >= AUVCAS_DIVERGED. */
static inline int auvcas_diverged(const double *x, long long nx) {
  long long i;
  for (i = 0; i < nx; ++i)
    if (!(fabs(x[i]) < AUVCAS_DIVERGED)) return 1;
  return 0;
}

/* The argument, result and work arrays of generated functions. */
typedef struct auvcas_work_s {
  const casadi_real **arg;
  casadi_real **res;
  casadi_int *iw;
  casadi_real *w;
} auvcas_work;

static inline casadi_int auvcas_work_max(casadi_int a, casadi_int b) { return a > b ? a : b; }

/* Allocate arrays of at least the given sizes (and of at least 1 entry each); 0 on success,
 * 2 if out of memory.  Call auvcas_work_free in both cases. */
static inline int auvcas_work_alloc(auvcas_work *k, casadi_int n_arg, casadi_int n_res,
                                    casadi_int n_iw, casadi_int n_w) {
  k->arg = malloc(sizeof(*k->arg) * (size_t)auvcas_work_max(n_arg, 1));
  k->res = malloc(sizeof(*k->res) * (size_t)auvcas_work_max(n_res, 1));
  k->iw = malloc(sizeof(*k->iw) * (size_t)auvcas_work_max(n_iw, 1));
  k->w = malloc(sizeof(*k->w) * (size_t)auvcas_work_max(n_w, 1));
  return (k->arg && k->res && k->iw && k->w) ? 0 : 2;
}

static inline void auvcas_work_free(auvcas_work *k) {
  free(k->arg);
  free(k->res);
  free(k->iw);
  free(k->w);
}

#endif
