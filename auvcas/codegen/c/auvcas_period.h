/* auvcas_period.h: one control period of the sampled-data loop around the generated
 * plant_step (auvcas). */
#ifndef AUVCAS_PERIOD_H
#define AUVCAS_PERIOD_H

/* Run m RK4 steps of plant_step with the stern command u [rad] held (zero-order hold).
 *   t, dt: m entries (step start [s], step length [s]);
 *   U: m x 3 surge speeds [m/s], row-major: U[3k], U[3k+1], U[3k+2] = U(t[k]),
 *      U(t[k] + dt[k]/2), U(t[k] + dt[k]) (the RK4 stage times);
 *   pp: the plant parameter vector (auvcas layout "plant", then "actuator" for the
 *      servo variant: every vehicle coefficient and signal is a runtime input);
 *   trig: m x auvcas_period_ntrig() values, row-major: the signal trig of each step
 *      (auvcas.sim.simulation.step_trig).
 * X holds (m+1) x nx states row-major: X[0..nx) is read (the state at t[0]), rows 1..m are
 * written.  Returns 0 on success, 1 if plant_step failed, 2 if out of memory, 3 if the run
 * diverged: then *bad is the first row k (1..m) with an entry not below AUVCAS_DIVERGED
 * in magnitude (or NaN), and the rows after it are not written; else *bad is -1. */
int auvcas_period(const double *t, const double *dt, double u, const double *U,
                  const double *pp, const double *trig, long long m, double *X,
                  long long *bad);

/* Length of the plant state nx (4, or 5 with the stern servo's fin angle). */
long long auvcas_period_nx(void);

/* Lengths of the plant parameter vector pp and of one step's trig row. */
long long auvcas_period_npp(void);
long long auvcas_period_ntrig(void);

#endif
