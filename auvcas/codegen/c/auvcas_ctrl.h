/* auvcas_ctrl.h: the embeddable discrete-time depth controller of auvcas (C99).
 *
 * The H-infinity law of the paper (Eqs. 9-10) with the Theorem-1 guidance (Eq. 15),
 * evaluated once per control period on the sampled measurement:
 *   theta_D = theta_I tanh(K_z (z - z_ref)) + atan(w / U)
 *   e       = (w, q, theta - theta_D)
 *   delta   = sat(K(U) (e - e0) - B+ (F(x) - A x) + c_off)   (e0 = 0, c_off = 0: the paper)
 * K(U) is read from the gain table at the measured surge speed (auvcas_ctrl_gain); a
 * fixed-gain build has a one-row table.
 * with F the controller model's (w, q, theta) drift and A, B its Jacobians at the design
 * point and the measured surge speed U, taken as A(U) = A0 + U A1, B(U)+ = Bp2 / U^2:
 *   B+ (F(x) - A x) = (cf . phi(x, U) - g0 . x - U g1_theta theta) / U^2,
 *   phi = (cos theta, sin theta, U w, U q, w|w|, q|q|, q^2, w q)
 * with cf = Bp2 A_x and the U w, U q columns of Bp2 A1 folded in (auvcas.control.base,
 * auvcas.model.dynamics.features).  No malloc, no mutable globals, fixed sizes; libm: tanh, atan,
 * sin, cos, fabs only.
 * AUVCAS_NV (the vehicle coefficient count), AUVCAS_NF (the feature count) and the table
 * size AUVCAS_CTRL_NSCHED (>= 1) come from the generated auvcas_ctrl_config.h.
 */
#ifndef AUVCAS_CTRL_H
#define AUVCAS_CTRL_H

#include "auvcas_ctrl_config.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Every number of the controller (auvcas.control.hinf.HINF_LAYOUT, plus the rate). */
typedef struct {
  double theta_I;          /* maximum approach angle [rad] */
  double K_z;              /* guidance gain [1/m] */
  double stern_limit;      /* stern-plane saturation [rad] */
  double vehicle[AUVCAS_NV]; /* the controller's vehicle (VEHICLE_LAYOUT): the struct mirrors
                             * CONTEXT_LAYOUT; the law reads the packed cf, g0, g1_theta */
  double cf[AUVCAS_NF];    /* cancellation: feature coefficients of B+ (F - A x) U^2 */
  double g0[3];            /* cancellation: its remaining linear part ... */
  double g1_theta;         /* ... and U-proportional theta term */
  double e0[3];            /* regulation about a trim: e0 = (w0, q0, 0) (0 about the origin) */
  double c_off;            /* ... and the constant c_off = delta0 + B+ f(x0) [rad] */
  /* gain K(U) = (k_w, k_q, k_theta): a table of AUVCAS_CTRL_NSCHED speeds, K linear in U
   * between them and clamped at the ends (auvcas.control.scheduled_hinf); a fixed gain is one row */
  double sched_U[AUVCAS_CTRL_NSCHED];    /* surge speeds [m/s], strictly increasing */
  double sched_K[AUVCAS_CTRL_NSCHED][3]; /* the gain at each speed */
  double rate_hz;          /* control rate f_s [Hz] */
} auvcas_ctrl_params;

/* Sampled measurement. */
typedef struct {
  double w;     /* heave velocity [m/s] */
  double q;     /* pitch rate [rad/s] */
  double theta; /* pitch [rad] */
  double z;     /* depth [m, positive down] */
} auvcas_ctrl_meas;

/* Controller state (the H-inf law is static: the parameters, the sample count and the last
 * desired pitch). */
typedef struct {
  auvcas_ctrl_params p;
  long k;         /* samples taken */
  double t;       /* time of the last sample [s] */
  double theta_d; /* desired pitch of the last sample [rad] */
} auvcas_ctrl_state;

/* The parameters auvcas generated for this build (auvcas_ctrl_table.c, a const table). */
extern const auvcas_ctrl_params auvcas_ctrl_default;

/* Copy the parameters into the state and reset it.  Returns 0, or -1 if a pointer is null
 * or the rate is not positive. */
int auvcas_ctrl_init(auvcas_ctrl_state *s, const auvcas_ctrl_params *p);

/* One control period: the stern command [rad] for measurement m, depth command z_ref [m]
 * and surge speed surge [m/s] (> 0).  Returns 0; -1 on a null pointer; 1 if the command is
 * not finite (then *delta_cmd is NaN: the loop is broken, do not clip it). */
int auvcas_ctrl_step(auvcas_ctrl_state *s, const auvcas_ctrl_meas *m, double z_ref,
                     double surge, double *delta_cmd);

/* The gain K(U) [rad per unit of e] at surge speed surge [m/s]: piecewise-linear in U
 * between the table speeds (hat-function weights, exact at the speeds), clamped to the
 * first and last rows outside [sched_U[0], sched_U[n-1]].  Returns 0, or -1 on a null
 * pointer. */
int auvcas_ctrl_gain(const auvcas_ctrl_params *p, double surge, double K[3]);

/* sizeof(auvcas_ctrl_params), for bindings that mirror the struct. */
long auvcas_ctrl_params_size(void);

#ifdef __cplusplus
}
#endif
#endif
