/* mission.c: an auvcas mission as a standalone program (template of auvcas.export.mission).
 * The run's numbers -- step count and length, initial state, controller and plant
 * parameter vectors, speed-profile knots and depth command -- are in the generated
 * mission_data.h.  Prints the final state "w q theta z" (m/s, rad/s, rad, m) on its last
 * line.  Exit status 0; 3 when the run diverged or left the envelope |theta| <=
 * MAX_PITCH_RAD, |z - z_ref| <= MAX_DEPTH_ERROR_M (auvcas's "unbounded", said on stderr);
 * 1 or 2 on a failure. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "auvcas_loop.h"
#include "mission_data.h"

/* surge speed U(t): piecewise-linear through the knots, constant outside (auvcas.SpeedProfile) */
static double speed_at(double t) {
  int i;
  if (t <= U_TIMES[0]) return U_SPEEDS[0];
  for (i = 1; i < N_KNOTS; ++i)
    if (t < U_TIMES[i])
      return U_SPEEDS[i - 1] + (U_SPEEDS[i] - U_SPEEDS[i - 1]) * (t - U_TIMES[i - 1]) /
                                   (U_TIMES[i] - U_TIMES[i - 1]);
  return U_SPEEDS[N_KNOTS - 1];
}

static double depth_at(double t) {
  int i, idx = 0;
  for (i = 0; i < N_SEG; ++i)
    if (TIMES[i] <= t) idx = i;
  return DEPTHS[idx];
}

int main(void) {
  long long k, nx = auvcas_nx();
  double *t = malloc(sizeof(double) * (size_t)N_STEPS);
  double *dt = malloc(sizeof(double) * (size_t)N_STEPS);
  double *zs = malloc(sizeof(double) * (size_t)N_STEPS);
  double *U = malloc(sizeof(double) * (size_t)(2 * N_STEPS + 1));
  double *X = malloc(sizeof(double) * (size_t)((N_STEPS + 1) * nx));
  double *delta = malloc(sizeof(double) * (size_t)(N_STEPS + 1));
  double *theta_d = malloc(sizeof(double) * (size_t)(N_STEPS + 1));
  double t_end = (double)N_STEPS * DT;
  long long bad;
  int rc, status = 0;
  if (!t || !dt || !zs || !U || !X || !delta || !theta_d) return 2;
  for (k = 0; k < N_STEPS; ++k) {
    t[k] = (double)k * DT;
    dt[k] = DT;
    zs[k] = depth_at(t[k] + SNAP * DT);
    U[2 * k] = speed_at(t[k]);
    U[2 * k + 1] = speed_at(t[k] + DT / 2);
  }
  U[2 * N_STEPS] = speed_at(t_end);
  rc = auvcas_mission(X0, t, dt, zs, U, t_end, depth_at(t_end + SNAP * DT), N_STEPS, PC, PP, X,
                      delta, theta_d, &bad);
  if (rc == 3) {
    fprintf(stderr, "auvcas mission: diverged at t = %.6g s (sample %lld)\n",
            (double)bad * DT, bad);
    return 3;
  }
  if (rc) {
    fprintf(stderr, "mission failed (%d, sample %lld)\n", rc, bad);
    return 1;
  }
  for (k = 0; k <= N_STEPS; ++k) {
    double tk = k < N_STEPS ? t[k] : t_end;
    double zr = k < N_STEPS ? zs[k] : depth_at(t_end + SNAP * DT);
    if (fabs(X[k * nx + 2]) > MAX_PITCH_RAD) {
      fprintf(stderr, "auvcas mission: unbounded: pitch exceeds 90 deg in magnitude at "
              "t = %.2f s\n", tk);
      status = 3;
      break;
    }
    if (fabs(X[k * nx + 3] - zr) > MAX_DEPTH_ERROR_M) {
      fprintf(stderr, "auvcas mission: unbounded: depth error exceeds %g m at t = %.2f s\n",
              MAX_DEPTH_ERROR_M, tk);
      status = 3;
      break;
    }
  }
  printf("auvcas %s mission: %lld steps, t_end = %.17g s, final delta = %.17g rad\n",
         MISSION_NAME, N_STEPS, t_end, delta[N_STEPS]);
  printf("w q theta z\n");
  printf("%.17g %.17g %.17g %.17g\n", X[N_STEPS * nx], X[N_STEPS * nx + 1],
         X[N_STEPS * nx + 2], X[N_STEPS * nx + 3]);
  free(t);
  free(dt);
  free(zs);
  free(U);
  free(X);
  free(delta);
  free(theta_d);
  return status;
}
