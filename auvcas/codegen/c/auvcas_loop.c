/* auvcas_loop.c: fixed-step closed-loop mission around the generated cl_step (auvcas).
 * AUVCAS_DIVERGED comes from the generated auvcas_config.h. */
#include <math.h>
#include <stdlib.h>

#include "auvcas_cl.h"
#include "auvcas_config.h"
#include "auvcas_loop.h"
#include "auvcas_trig.h"
#include "auvcas_work.h"

long long auvcas_nx(void) { return (long long)cl_step_sparsity_in(0)[0]; }
long long auvcas_npc(void) { return (long long)cl_step_sparsity_in(5)[0]; }
long long auvcas_npp(void) { return (long long)cl_step_sparsity_in(6)[0]; }
long long auvcas_nosc(void) { return (long long)cl_signals_sparsity_out(0)[0]; }

int auvcas_signals(const double *pp, double *out) {
  const casadi_real *arg[1];
  casadi_real *res[3];
  casadi_int iw[16];
  casadi_real w[16];
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  cl_signals_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  if (sz_arg > 1 || sz_res > 3 || sz_iw > 16 || sz_w > 16 || auvcas_nosc() > AUVCAS_MAX_OSC)
    return 2;
  arg[0] = pp;
  res[0] = out;
  res[1] = out + AUVCAS_MAX_OSC;
  res[2] = out + 2 * AUVCAS_MAX_OSC;
  return cl_signals(arg, res, iw, w, 0) ? 1 : 0;
}


int auvcas_cl_work(struct auvcas_work_s *wk) {
  casadi_int sz_arg, sz_res, sz_iw, sz_w, a2, r2, i2, w2;
  cl_step_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  cl_output_work(&a2, &r2, &i2, &w2);
  return auvcas_work_alloc(wk, auvcas_work_max(auvcas_work_max(sz_arg, a2), 8),
                           auvcas_work_max(auvcas_work_max(sz_res, r2), 3),
                           auvcas_work_max(sz_iw, i2), auvcas_work_max(sz_w, w2));
}

int auvcas_mission(const double *X0, const double *t, const double *dt, const double *z_step,
                   const double *U, double t_end, double z_end, long long n, const double *pc,
                   const double *pp, double *X, double *delta, double *theta_d,
                   long long *bad) {
  auvcas_work wk;
  const casadi_real **arg;
  casadi_real **res;
  casadi_int *iw;
  casadi_real *w;
  long long k, i, nx = auvcas_nx();
  /* cl_step's trig input (auvcas_trig.h) and the oscillator frequencies of this run */
  double trig[AUVCAS_TRIG_PER_OSC * AUVCAS_MAX_OSC], freq[3 * AUVCAS_MAX_OSC];
  auvcas_osc osc;
  int rc = 0;
  *bad = -1;
  if (auvcas_nosc() > AUVCAS_MAX_OSC || auvcas_signals(pp, freq) ||
      auvcas_osc_init(&osc, freq, freq + AUVCAS_MAX_OSC, freq + 2 * AUVCAS_MAX_OSC, auvcas_nosc()))
    return 2;
  rc = auvcas_cl_work(&wk);
  arg = wk.arg;
  res = wk.res;
  iw = wk.iw;
  w = wk.w;
  if (rc) goto done;
  for (i = 0; i < nx; ++i) X[i] = X0[i];
  if (auvcas_diverged(X, nx)) {
    *bad = 0;
    rc = 3;
    goto done;
  }
  for (k = 0; k < n; ++k) {
    auvcas_osc_step(&osc, k, t, dt, trig);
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
    if (!isfinite(delta[k]) || auvcas_diverged(X + (k + 1) * nx, nx)) {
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
  auvcas_work_free(&wk);
  return rc;
}
