/* auvcas_loop.c: fixed-step closed-loop mission around the generated cl_step (auvcas).
 * AUVCAS_DIVERGED comes from the generated auvcas_config.h. */
#include <math.h>
#include <stdlib.h>

#include "auvcas_cl.h"
#include "auvcas_config.h"
#include "auvcas_loop.h"

/* cl_step's sin t, cos t: computed afresh every AUVCAS_TRIG_ANCHOR steps (and whenever dt
 * changes), in between rotated by dt from the previous step (angle addition: 4 multiplies
 * instead of a sincos, -1.2 ms per 600-s mission).  Rounding drift over 64 rotations is
 * ~1e-14; the rotated value belongs to t[k-1] + dt[k-1], which differs from the stored t[k]
 * by its own rounding (<= ~1e-13 s at 600 s), so sin t is off by at most ~1e-13. */
#define AUVCAS_TRIG_ANCHOR 64

long long auvcas_nx(void) { return (long long)cl_step_sparsity_in(0)[0]; }
long long auvcas_npc(void) { return (long long)cl_step_sparsity_in(5)[0]; }
long long auvcas_npp(void) { return (long long)cl_step_sparsity_in(6)[0]; }

static casadi_int imax(casadi_int a, casadi_int b) { return a > b ? a : b; }

/* 1 if some entry of x[0..nx) is NaN or has magnitude >= AUVCAS_DIVERGED. */
static int diverged(const double *x, long long nx) {
  long long i;
  for (i = 0; i < nx; ++i)
    if (!(fabs(x[i]) < AUVCAS_DIVERGED)) return 1;
  return 0;
}

int auvcas_mission(const double *X0, const double *t, const double *dt, const double *z_step,
                   const double *U, double t_end, double z_end, long long n, const double *pc,
                   const double *pp, double *X, double *delta, double *theta_d,
                   long long *bad) {
  casadi_int sz_arg, sz_res, sz_iw, sz_w, a2, r2, i2, w2;
  const casadi_real **arg;
  casadi_real **res;
  casadi_int *iw;
  casadi_real *w;
  long long k, i, nx = auvcas_nx();
  /* cl_step's trig input: sin t, cos t (see AUVCAS_TRIG_ANCHOR), sin(dt/2), cos(dt/2); the
   * dt parts are recomputed only when the step length changes (all steps but possibly the
   * last have the same) */
  double trig[4], dt_trig = NAN, dt_rot = NAN, sin_rot = 0, cos_rot = 1, s0;
  int rc = 0;
  *bad = -1;
  cl_step_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  cl_output_work(&a2, &r2, &i2, &w2);
  sz_arg = imax(imax(sz_arg, a2), 8);
  sz_res = imax(imax(sz_res, r2), 3);
  sz_iw = imax(imax(sz_iw, i2), 1);
  sz_w = imax(imax(sz_w, w2), 1);
  arg = malloc(sizeof(*arg) * (size_t)sz_arg);
  res = malloc(sizeof(*res) * (size_t)sz_res);
  iw = malloc(sizeof(*iw) * (size_t)sz_iw);
  w = malloc(sizeof(*w) * (size_t)sz_w);
  if (!arg || !res || !iw || !w) {
    rc = 2;
    goto done;
  }
  for (i = 0; i < nx; ++i) X[i] = X0[i];
  if (diverged(X, nx)) {
    *bad = 0;
    rc = 3;
    goto done;
  }
  for (k = 0; k < n; ++k) {
    if (k % AUVCAS_TRIG_ANCHOR == 0 || !(dt[k - 1] == dt_rot)) {
      trig[0] = sin(t[k]);
      trig[1] = cos(t[k]);
    } else {
      /* sin, cos of t[k] = t[k-1] + dt[k-1] by angle addition from the previous step */
      s0 = trig[0];
      trig[0] = s0 * cos_rot + trig[1] * sin_rot;
      trig[1] = trig[1] * cos_rot - s0 * sin_rot;
    }
    if (!(dt[k] == dt_trig)) {
      dt_trig = dt[k];
      trig[2] = sin(dt_trig / 2);
      trig[3] = cos(dt_trig / 2);
    }
    if (!(dt[k] == dt_rot)) {
      dt_rot = dt[k];
      sin_rot = sin(dt_rot);
      cos_rot = cos(dt_rot);
    }
    arg[0] = X + k * nx;
    arg[1] = t + k;
    arg[2] = dt + k;
    arg[3] = z_step + k;
    arg[4] = U + 2 * k;
    arg[5] = pc;
    arg[6] = pp;
    arg[7] = trig;
    res[0] = X + (k + 1) * nx;
    res[1] = delta + k;
    res[2] = theta_d + k;
    if (cl_step(arg, res, iw, w, 0)) {
      rc = 1;
      goto done;
    }
    /* checked here, in the loop, so that no second pass over the result is needed */
    if (!isfinite(delta[k]) || diverged(X + (k + 1) * nx, nx)) {
      *bad = isfinite(delta[k]) ? k + 1 : k;
      rc = 3;
      goto done;
    }
  }
  arg[0] = &t_end;
  arg[1] = X + n * nx;
  arg[2] = &z_end;
  arg[3] = U + 2 * n;
  arg[4] = pc;
  arg[5] = pp;
  res[0] = delta + n;
  res[1] = theta_d + n;
  if (cl_output(arg, res, iw, w, 0)) {
    rc = 1;
  } else if (!isfinite(delta[n])) {
    *bad = n;
    rc = 3;
  }
done:
  free(arg);
  free(res);
  free(iw);
  free(w);
  return rc;
}
