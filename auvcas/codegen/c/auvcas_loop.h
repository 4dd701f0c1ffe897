/* auvcas_loop.h: fixed-step closed-loop mission around the generated cl_step (auvcas). */
#ifndef AUVCAS_LOOP_H
#define AUVCAS_LOOP_H

/* Run n RK4 steps of cl_step from X0.
 *   t, dt, z_step: n entries (step start [s], step length [s], held depth command [m]);
 *   U: 2n+1 surge speeds [m/s]: U[2k] = U(t[k]), U[2k+1] = U(t[k] + dt[k]/2),
 *      U[2k+2] = U(t[k] + dt[k]) (the RK4 stage times; the speed is a runtime input);
 *   t_end, z_end: time and command of the last sample;
 *   (cl_step's trig input is computed here from pp's oscillator frequencies, see
 *   auvcas_trig.h);
 *   pc, pp: the controller and plant parameter vectors (auvcas layouts "hinf"/"foftsmc"
 *      and "plant": vehicle coefficients are runtime parameters).
 * X receives (n+1) x nx states row-major, delta and theta_d n+1 samples.
 * Returns 0 on success, 1 if a generated function failed, 2 if out of memory, 3 if the run
 * diverged: then *bad is the first sample k with a state entry not below AUVCAS_DIVERGED in
 * magnitude (or NaN) or a non-finite delta[k], and the samples after it are not written. */
int auvcas_mission(const double *X0, const double *t, const double *dt, const double *z_step,
                   const double *U, double t_end, double z_end, long long n, const double *pc,
                   const double *pp, double *X, double *delta, double *theta_d,
                   long long *bad);

/* Number of closed-loop states nx (plant + controller). */
long long auvcas_nx(void);

/* Lengths of the parameter vectors pc and pp the library was generated for. */
long long auvcas_npc(void);
long long auvcas_npp(void);

/* Number of signal oscillators (the length of cl_signals' outputs, <= AUVCAS_MAX_OSC). */
long long auvcas_nosc(void);

/* The signals of a plant parameter vector pp (generated cl_signals): frequencies [rad/s]
 * in out[0..), phases [rad] in out[AUVCAS_MAX_OSC..), amplitudes in out[2 AUVCAS_MAX_OSC..)
 * (out has 3 AUVCAS_MAX_OSC entries).  Returns 0 on success. */
int auvcas_signals(const double *pp, double *out);

/* Allocate the work arrays of cl_step and cl_output (auvcas_work.h); 0 on success, 2 if out
 * of memory.  Free them with auvcas_work_free in both cases. */
struct auvcas_work_s;
int auvcas_cl_work(struct auvcas_work_s *wk);

#endif
