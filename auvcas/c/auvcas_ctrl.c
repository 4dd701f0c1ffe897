/* auvcas_ctrl.c: the embeddable discrete-time H-infinity depth controller (see the header). */
#include "auvcas_ctrl.h"

#include <math.h>
#include <stddef.h>

#define V(i) (p->vehicle[(i)])

long auvcas_ctrl_params_size(void) { return (long)sizeof(auvcas_ctrl_params); }

int auvcas_ctrl_init(auvcas_ctrl_state *s, const auvcas_ctrl_params *p) {
  if (s == NULL || p == NULL || !(p->rate_hz > 0.0)) return -1;
  s->p = *p;
  s->k = 0;
  s->t = 0.0;
  s->theta_d = 0.0;
  return 0;
}

/* Heave and pitch right-hand sides (auvcas.model, Eqs. 2 and 4 generalised) at delta = 0. */
static void rows(const auvcas_ctrl_params *p, double U, double w, double q, double theta,
                 double *f_w, double *f_q) {
  *f_w = V(AUVCAS_V_HS_W) * cos(theta) + V(AUVCAS_V_Z_UW) * U * w +
         V(AUVCAS_V_Z_UQ_M) * U * q + V(AUVCAS_V_Z_WW) * w * fabs(w) +
         V(AUVCAS_V_Z_QQ) * q * fabs(q) + V(AUVCAS_V_Z_Q2) * q * q;
  *f_q = V(AUVCAS_V_HS_Q_SIN) * sin(theta) + V(AUVCAS_V_M_UW) * U * w +
         V(AUVCAS_V_M_UQ_M) * U * q + V(AUVCAS_V_HS_Q_COS) * cos(theta) +
         V(AUVCAS_V_M_WW) * w * fabs(w) + V(AUVCAS_V_M_QQ) * q * fabs(q) +
         V(AUVCAS_V_M_WQ) * w * q;
}

int auvcas_ctrl_step(auvcas_ctrl_state *s, const auvcas_ctrl_meas *m, double z_ref,
                     double surge, double *delta_cmd) {
  const auvcas_ctrl_params *p;
  double U, w, q, th, w0, q0, th0, fw, fq, F0, F1;
  double dw[3], dq[3], A0[3], A1[3], B0, B1, U2, theta_d, e0, e1, e2, f0, f1, u, lim;
  const double *Mi;
  int i;
  if (s == NULL || m == NULL || delta_cmd == NULL) return -1;
  p = &s->p;
  Mi = &p->vehicle[AUVCAS_V_MINV]; /* row-major 2x2 */
  U = surge;
  w = m->w;
  q = m->q;
  th = m->theta;
  /* guidance, Eq. 15 */
  theta_d = p->theta_I * tanh(p->K_z * (m->z - z_ref)) + atan(w / U);
  /* drift F(x) of the controller model */
  rows(p, U, w, q, th, &fw, &fq);
  F0 = Mi[0] * fw + Mi[1] * fq;
  F1 = Mi[2] * fw + Mi[3] * fq;
  /* Jacobian rows at the design point (d(x|x|)/dx = 2|x|) */
  w0 = p->point[0];
  q0 = p->point[1];
  th0 = p->point[2];
  dw[0] = V(AUVCAS_V_Z_UW) * U + V(AUVCAS_V_Z_WW) * 2.0 * fabs(w0);
  dw[1] = V(AUVCAS_V_Z_UQ_M) * U + V(AUVCAS_V_Z_QQ) * 2.0 * fabs(q0) + V(AUVCAS_V_Z_Q2) * 2.0 * q0;
  dw[2] = -V(AUVCAS_V_HS_W) * sin(th0);
  dq[0] = V(AUVCAS_V_M_UW) * U + V(AUVCAS_V_M_WW) * 2.0 * fabs(w0) + V(AUVCAS_V_M_WQ) * q0;
  dq[1] = V(AUVCAS_V_M_UQ_M) * U + V(AUVCAS_V_M_QQ) * 2.0 * fabs(q0) + V(AUVCAS_V_M_WQ) * w0;
  dq[2] = V(AUVCAS_V_HS_Q_SIN) * cos(th0) - V(AUVCAS_V_HS_Q_COS) * sin(th0);
  for (i = 0; i < 3; ++i) {
    A0[i] = Mi[0] * dw[i] + Mi[1] * dq[i];
    A1[i] = Mi[2] * dw[i] + Mi[3] * dq[i];
  }
  U2 = U * U;
  B0 = (Mi[0] * V(AUVCAS_V_Z_UUDS) + Mi[1] * V(AUVCAS_V_M_UUDS)) * U2;
  B1 = (Mi[2] * V(AUVCAS_V_Z_UUDS) + Mi[3] * V(AUVCAS_V_M_UUDS)) * U2;
  /* f = F(x) - A x; its theta row is q - q = 0 */
  f0 = F0 - (A0[0] * w + A0[1] * q + A0[2] * th);
  f1 = F1 - (A1[0] * w + A1[1] * q + A1[2] * th);
  e0 = w;
  e1 = q;
  e2 = th - theta_d;
  /* u = K e - B+ f, B+ = B^T / (B^T B) (Remark 5) */
  u = p->K[0] * e0 + p->K[1] * e1 + p->K[2] * e2 - (B0 * f0 + B1 * f1) / (B0 * B0 + B1 * B1);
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
