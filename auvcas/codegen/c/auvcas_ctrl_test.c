/* auvcas_ctrl_test.c: self-check of the controller against vectors auvcas wrote.
 *
 * vectors.csv: a header line, then rows  w,q,theta,z,z_ref,surge,delta_cmd  (delta_cmd from
 * auvcas's sampled-data controller, 17 significant digits).  Every row is one control
 * period of a fresh-from-init controller sequence; the command must agree to 1e-12 rad.
 * Exit status 0 if all agree, 1 otherwise (prints the worst row).
 */
#include <stdio.h>
#include <stdlib.h>
#include <math.h>

#include "auvcas_ctrl.h"

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : "vectors.csv";
  FILE *fp = fopen(path, "r");
  char line[1024];
  auvcas_ctrl_state s;
  auvcas_ctrl_meas m;
  double z_ref, surge, want, got, err, worst = 0.0;
  long n = 0, worst_row = -1;
  int c;
  if (fp == NULL) {
    fprintf(stderr, "cannot open %s\n", path);
    return 2;
  }
  if (fgets(line, sizeof line, fp) == NULL || auvcas_ctrl_init(&s, &auvcas_ctrl_default) != 0) {
    fprintf(stderr, "bad vectors file or parameters\n");
    fclose(fp);
    return 2;
  }
  while (fscanf(fp, "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &m.w, &m.q, &m.theta, &m.z, &z_ref, &surge,
                &want) == 7) {
    c = auvcas_ctrl_step(&s, &m, z_ref, surge, &got);
    err = c == 0 ? fabs(got - want) : HUGE_VAL;
    if (err > worst || c != 0) {
      worst = err;
      worst_row = n;
    }
    ++n;
  }
  fclose(fp);
  printf("%ld vectors, max |delta_c - delta_py| = %.3g rad (row %ld)\n", n, worst, worst_row);
  if (n == 0 || !(worst <= 1e-12)) {
    printf("FAIL (tolerance 1e-12 rad)\n");
    return 1;
  }
  printf("PASS (tolerance 1e-12 rad)\n");
  return 0;
}
