/* auvcas_batch.h: many fixed-step missions per call, metrics computed online (auvcas). */
#ifndef AUVCAS_BATCH_H
#define AUVCAS_BATCH_H

/* Entries of one run's row of `metrics`, in this order. */
#define AUVCAS_M_IAE 0       /* trapezoid of |z - z_ref| over t [m s] */
#define AUVCAS_M_ENERGY 1    /* trapezoid of delta^2 over t [rad^2 s] */
#define AUVCAS_M_TV 2        /* sum |delta[k+1] - delta[k]| [rad] */
#define AUVCAS_M_MAX_ERR 3   /* max |z - z_ref| over the samples [m] */
#define AUVCAS_M_SAT_TIME 4  /* sum of (t[k+1] - t[k]) over k < n with |delta[k]| >= limit [s] */
#define AUVCAS_M_MAX_THETA 5 /* max |theta| over the samples [rad] */
#define AUVCAS_NMETRICS 6

/* Run n_runs missions of n RK4 steps of cl_step on one time grid, without storing states.
 *   X0 (n_runs x nx), pc (n_runs x npc), pp (n_runs x npp): each run's initial state and
 *      parameter vectors, row-major;
 *   limit (n_runs): stern limit [rad] of each run, for AUVCAS_M_SAT_TIME;
 *   t (n+1): sample times [s]; dt (n): step lengths [s] (t[k] + dt[k] is t[k+1] up to
 *      rounding, as in auvcas_mission); z_ref (n+1): depth command held over step k and at
 *      the last sample [m]; U (2n+1): surge speeds at the RK4 stage times [m/s];
 *   n_seg depth steps of the schedule, step j on samples seg_first[j]..seg_last[j]
 *      (inclusive, increasing, disjoint), target depth seg_target[j] [m], settling band
 *      seg_band[j] [m] and direction seg_dir[j] (+1 down, -1 up, 0 no step); its dwell
 *      (the samples a settled step stays in its band) on samples seg_dwell[j]..seg_last[j];
 *   decim, z_out: if z_out is not NULL, depth z of every decim-th sample (k = 0, decim,
 *      ...; n/decim + 1 per run) [m], NaN after a divergence.
 * Outputs per run r:
 *   metrics[r * AUVCAS_NMETRICS + m] (above); NaN for a diverged run;
 *   seg_out[r * n_seg + j]: last sample of step j with |z - seg_target| > seg_band, or -1;
 *   seg_vals[(r * n_seg + j) * 6 + 0]: max of seg_dir (z - seg_target) over step j [m],
 *   seg_vals[(r * n_seg + j) * 6 + 1]: z - seg_target at seg_last[j] [m],
 *   seg_vals[(r * n_seg + j) * 6 + 2, 3]: sum and compensation of |delta[k] - delta[k-1]|
 *      over seg_dwell[j] < k <= seg_last[j] [rad],
 *   seg_vals[(r * n_seg + j) * 6 + 4, 5]: sum and compensation of t[k+1] - t[k] over
 *      seg_dwell[j] <= k <= seg_last[j], k < n, with |delta[k]| >= limit [s];
 *   bad[r]: -1, or the first sample at which the run diverged (a state entry NaN or not
 *      below AUVCAS_DIVERGED in magnitude, or a non-finite delta), as in auvcas_mission.
 * No allocation per step or per run; no globals (thread-safe; ctypes releases the GIL).
 * Returns 0 on success, 1 if a generated function failed, 2 if out of memory or the
 * closed loop has too many signal oscillators. */
int auvcas_batch(long long n_runs, const double *X0, const double *pc, const double *pp,
                 const double *limit, long long n, const double *t, const double *dt,
                 const double *z_ref, const double *U, long long n_seg,
                 const long long *seg_first, const long long *seg_last,
                 const double *seg_target, const double *seg_band, const double *seg_dir,
                 const long long *seg_dwell, long long decim, double *z_out, double *metrics,
                 long long *seg_out, double *seg_vals, long long *bad);

/* Number of entries of a run's row of metrics (AUVCAS_NMETRICS). */
long long auvcas_batch_nmetrics(void);

#endif
