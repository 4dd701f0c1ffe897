/* auvcas_period.c: one control period of the sampled-data loop around the generated
 * plant_step (auvcas).  AUVCAS_DIVERGED comes from the generated auvcas_config.h. */
#include <math.h>
#include <stdlib.h>

#include "auvcas_config.h"
#include "auvcas_period.h"
#include "auvcas_plant.h"
#include "auvcas_work.h"

long long auvcas_period_nx(void) { return (long long)plant_step_sparsity_in(0)[0]; }
long long auvcas_period_npp(void) { return (long long)plant_step_sparsity_in(5)[0]; }
long long auvcas_period_ntrig(void) { return (long long)plant_step_sparsity_in(6)[0]; }

int auvcas_period(const double *t, const double *dt, double u, const double *U,
                  const double *pp, const double *trig, long long m, double *X,
                  long long *bad) {
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  auvcas_work wk;
  const casadi_real **arg;
  casadi_real **res;
  long long k, nx = auvcas_period_nx(), nt = auvcas_period_ntrig();
  int rc = 0;
  *bad = -1;
  plant_step_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  rc = auvcas_work_alloc(&wk, auvcas_work_max(sz_arg, 7), sz_res, sz_iw, sz_w);
  arg = wk.arg;
  res = wk.res;
  if (rc) goto done;
  for (k = 0; k < m; ++k) {
    arg[0] = X + k * nx;
    arg[1] = t + k;
    arg[2] = dt + k;
    arg[3] = &u;
    arg[4] = U + 3 * k;
    arg[5] = pp;
    arg[6] = trig + k * nt;
    res[0] = X + (k + 1) * nx;
    if (plant_step(arg, res, wk.iw, wk.w, 0)) {
      rc = 1;
      goto done;
    }
    if (auvcas_diverged(X + (k + 1) * nx, nx)) {
      *bad = k + 1;
      rc = 3;
      goto done;
    }
  }
done:
  auvcas_work_free(&wk);
  return rc;
}
