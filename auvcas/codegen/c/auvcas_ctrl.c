/* auvcas_ctrl.c: the embeddable discrete-time H-infinity depth controller (see the header). */
#include "auvcas_ctrl.h"

#include <math.h>
#include <stddef.h>

long auvcas_ctrl_params_size(void) { return (long)sizeof(auvcas_ctrl_params); }

int auvcas_ctrl_init(auvcas_ctrl_state *s, const auvcas_ctrl_params *p) {
  if (s == NULL || p == NULL || !(p->rate_hz > 0.0)) return -1;
  s->p = *p;
  s->k = 0;
  s->t = 0.0;
  s->theta_d = 0.0;
  return 0;
}

/* The state features phi(x, U) of the heave and pitch right-hand sides (auvcas.model.dynamics.features). */
static void features(double U, double w, double q, double theta, double phi[AUVCAS_NF]) {
  phi[0] = cos(theta);
  phi[1] = sin(theta);
  phi[2] = U * w;
  phi[3] = U * q;
  phi[4] = w * fabs(w);
  phi[5] = q * fabs(q);
  phi[6] = q * q;
  phi[7] = w * q;
}

/* K(U), the same operations in the same order as auvcas.control.scheduled_hinf.scheduled_law:
 * U clamped to the table, h_i = max(0, min((U - U_{i-1}) / (U_i - U_{i-1}),
 * (U_{i+1} - U) / (U_{i+1} - U_i))) (one side only at the ends), K = sum_i h_i K_i. */
int auvcas_ctrl_gain(const auvcas_ctrl_params *p, double surge, double K[3]) {
  const double *g;
  double Uc, h, r;
  int i, j;
  if (p == NULL || K == NULL) return -1;
  g = p->sched_U;
  Uc = surge > g[0] ? surge : g[0];
  Uc = Uc < g[AUVCAS_CTRL_NSCHED - 1] ? Uc : g[AUVCAS_CTRL_NSCHED - 1];
  for (i = 0; i < AUVCAS_CTRL_NSCHED; ++i) {
    h = 1.0; /* a one-row table */
    if (i > 0) h = (Uc - g[i - 1]) / (g[i] - g[i - 1]);
    if (i < AUVCAS_CTRL_NSCHED - 1) {
      r = (g[i + 1] - Uc) / (g[i + 1] - g[i]);
      h = (i > 0 && h < r) ? h : r;
    }
    h = h > 0.0 ? h : 0.0;
    for (j = 0; j < 3; ++j) K[j] = i == 0 ? h * p->sched_K[0][j] : K[j] + h * p->sched_K[i][j];
  }
  return 0;
}

int auvcas_ctrl_step(auvcas_ctrl_state *s, const auvcas_ctrl_meas *m, double z_ref,
                     double surge, double *delta_cmd) {
  const auvcas_ctrl_params *p;
  double U, w, q, th, phi[AUVCAS_NF], acc, theta_d, cancel, u, lim, K[3];
  int j;
  if (s == NULL || m == NULL || delta_cmd == NULL) return -1;
  p = &s->p;
  U = surge;
  w = m->w;
  q = m->q;
  th = m->theta;
  /* guidance, Eq. 15 */
  theta_d = p->theta_I * tanh(p->K_z * (m->z - z_ref)) + atan(w / U);
  /* B+ f(x), f = F(x) - A x of the controller model at U (auvcas.control.base):
   * (cf . phi - g0 . x - U g1_theta theta) / U^2 */
  features(U, w, q, th, phi);
  acc = 0.0;
  for (j = 0; j < AUVCAS_NF; ++j) acc += p->cf[j] * phi[j];
  cancel = (acc - (p->g0[0] * w + p->g0[1] * q + p->g0[2] * th) - U * p->g1_theta * th) / (U * U);
  /* u = K(U) e - B+ f, e = (w, q, theta - theta_D) (Eqs. 9-10) */
  auvcas_ctrl_gain(p, U, K);
  u = K[0] * (w - p->e0[0]) + K[1] * (q - p->e0[1]) + K[2] * (th - theta_d - p->e0[2]) -
      cancel + p->c_off;
  s->k += 1;
  s->t = (double)(s->k - 1) / p->rate_hz;
  s->theta_d = theta_d;
  if (!(fabs(u) < HUGE_VAL)) { /* NaN or infinite */
    *delta_cmd = NAN;
    return 1;
  }
  lim = p->stern_limit;
  *delta_cmd = u > lim ? lim : (u < -lim ? -lim : u);
  return 0;
}
