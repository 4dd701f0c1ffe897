/* auvcas_batch.c: batched Monte Carlo missions around the generated cl_step (auvcas).
 * The step metrics follow auvcas/metrics.py; see auvcas_batch.h.
 *
 * Runs go in groups of AUVCAS_LANES through cl_step4 (auvcas_vstep.c, auvcas.codegen.vector_step):
 * the step of four runs at once on vector registers.  Each lane evaluates the
 * instructions of cl_step on its own run's inputs; a lane whose run has stopped (diverged)
 * or that has no run (the last group of a call) is fed a live lane's inputs and its
 * outputs are dropped.  Which runs share a group depends only on their position in the
 * call, so results do not depend on the number of workers. */
#include <math.h>
#include <stdlib.h>

#include "auvcas_batch.h"
#include "auvcas_cl.h"
#include "auvcas_config.h"
#include "auvcas_loop.h"
#include "auvcas_trig.h"
#include "auvcas_work.h"

#define AUVCAS_LANES 4

/* The step of AUVCAS_LANES runs (generated auvcas_vstep.c). */
int cl_step4(const double *const *in, double *const *out);

long long auvcas_batch_nmetrics(void) { return AUVCAS_NMETRICS; }

/* Neumaier-compensated running sum (matches numpy's pairwise sums to ~1e-15 relative). */
typedef struct {
  double s, c;
} ksum;

static void ksum_add(ksum *a, double v) {
  double t = a->s + v;
  if (fabs(a->s) >= fabs(v))
    a->c += (a->s - t) + v;
  else
    a->c += (v - t) + a->s;
  a->s = t;
}

static double ksum_value(const ksum *a) { return a->s + a->c; }

/* ksum_add on a (sum, compensation) pair stored in an output buffer. */
static void ksum_add_pair(double *sc, double v) {
  ksum a;
  a.s = sc[0];
  a.c = sc[1];
  ksum_add(&a, v);
  sc[0] = a.s;
  sc[1] = a.c;
}


/* What every run of a call shares. */
typedef struct {
  long long n, nx, npc, npp, nosc, n_seg, decim, n_dec;
  const double *t, *dt, *z_ref, *U, *seg_target, *seg_band, *seg_dir;
  const long long *seg_first, *seg_last, *seg_dwell;
} grid;

/* One run in progress: its buffers, oscillators and online metrics. */
typedef struct {
  long long bad, seg;
  const double *pc, *pp;
  double *m, *zo, *seg_vals, limit;
  long long *seg_out;
  double *xa, *xb, trig[AUVCAS_TRIG_PER_OSC * AUVCAS_MAX_OSC], delta, theta_d;
  auvcas_osc osc;
  ksum iae, energy, tv, sat;
  double max_err, max_theta, prev_err, prev_d2, prev_delta;
} run_state;

/* Set up run r with state buffers xa, xb (nx entries each); 2 on bad oscillators. */
static int run_init(run_state *s, const grid *g, long long r, const double *X0,
                    const double *pc, const double *pp, const double *limit, double *z_out,
                    double *metrics, long long *seg_out, double *seg_vals, double *xa,
                    double *xb) {
  double freq[3 * AUVCAS_MAX_OSC];
  long long i, j;
  s->pc = pc + r * g->npc;
  s->pp = pp + r * g->npp;
  s->m = metrics + r * AUVCAS_NMETRICS;
  s->zo = z_out ? z_out + r * g->n_dec : NULL;
  s->seg_out = seg_out + r * g->n_seg;
  s->seg_vals = seg_vals + r * g->n_seg * 6;
  s->limit = limit[r];
  s->xa = xa;
  s->xb = xb;
  s->bad = -1;
  s->seg = 0;
  for (j = 0; j < g->n_seg; ++j) {
    s->seg_out[j] = -1;
    s->seg_vals[6 * j] = -INFINITY;
    s->seg_vals[6 * j + 1] = NAN;
    s->seg_vals[6 * j + 2] = s->seg_vals[6 * j + 3] = 0.0;
    s->seg_vals[6 * j + 4] = s->seg_vals[6 * j + 5] = 0.0;
  }
  if (s->zo)
    for (i = 0; i < g->n_dec; ++i) s->zo[i] = NAN;
  if (auvcas_signals(s->pp, freq) ||
      auvcas_osc_init(&s->osc, freq, freq + AUVCAS_MAX_OSC, freq + 2 * AUVCAS_MAX_OSC, g->nosc))
    return 2;
  s->iae.s = s->iae.c = s->energy.s = s->energy.c = 0;
  s->tv.s = s->tv.c = s->sat.s = s->sat.c = 0;
  s->max_err = s->max_theta = 0;
  s->prev_err = s->prev_d2 = s->prev_delta = 0;
  for (i = 0; i < g->nx; ++i) s->xa[i] = X0[r * g->nx + i];
  if (auvcas_diverged(s->xa, g->nx)) s->bad = 0;
  return 0;
}

/* Metrics of sample k (state x, stern angle delta). */
static void acc_sample(run_state *a, const grid *g, long long k, const double *x,
                       double delta) {
  double z = x[3], err = fabs(z - g->z_ref[k]), d2 = delta * delta, h, e, de;
  double prev = a->prev_delta;
  if (err > a->max_err) a->max_err = err;
  if (fabs(x[2]) > a->max_theta) a->max_theta = fabs(x[2]);
  if (k > 0) {
    h = g->t[k] - g->t[k - 1];
    ksum_add(&a->iae, h * (err + a->prev_err) / 2.0);
    ksum_add(&a->energy, h * (d2 + a->prev_d2) / 2.0);
    ksum_add(&a->tv, fabs(delta - a->prev_delta));
  }
  if (k < g->n && fabs(delta) >= a->limit) ksum_add(&a->sat, g->t[k + 1] - g->t[k]);
  a->prev_err = err;
  a->prev_d2 = d2;
  a->prev_delta = delta;
  while (a->seg < g->n_seg && k > g->seg_last[a->seg]) ++a->seg;
  if (a->seg < g->n_seg && k >= g->seg_first[a->seg]) {
    long long j = a->seg;
    e = z - g->seg_target[j];
    if (fabs(e) > g->seg_band[j]) a->seg_out[j] = k;
    de = g->seg_dir[j] * e;
    if (de > a->seg_vals[6 * j]) a->seg_vals[6 * j] = de;
    if (k == g->seg_last[j]) a->seg_vals[6 * j + 1] = e;
    if (k > g->seg_dwell[j]) ksum_add_pair(a->seg_vals + 6 * j + 2, fabs(delta - prev));
    if (k >= g->seg_dwell[j] && k < g->n && fabs(delta) >= a->limit)
      ksum_add_pair(a->seg_vals + 6 * j + 4, g->t[k + 1] - g->t[k]);
  }
}

/* After step k wrote xb and delta: metrics of sample k, divergence, swap the buffers. */
static void run_advance(run_state *s, const grid *g, long long k) {
  double *tmp;
  if (!isfinite(s->delta)) {
    s->bad = k;
    return;
  }
  acc_sample(s, g, k, s->xa, s->delta);
  if (s->zo && k % g->decim == 0) s->zo[k / g->decim] = s->xa[3];
  if (auvcas_diverged(s->xb, g->nx)) {
    s->bad = k + 1;
    return;
  }
  tmp = s->xa;
  s->xa = s->xb;
  s->xb = tmp;
}

/* Step k of the group's live runs (cl_step4); 1 if the generated function failed.
 * scratch: AUVCAS_LANES (nx + 2) doubles for the outputs of lanes without a live run. */
static int group_step(run_state *s, long long live, const grid *g, long long k,
                      double *scratch) {
  const double *in[8 * AUVCAS_LANES];
  double *out[3 * AUVCAS_LANES];
  long long l, j, src = -1;
  for (j = 0; j < live; ++j) {
    if (s[j].bad >= 0) continue;
    auvcas_osc_step(&s[j].osc, k, g->t, g->dt, s[j].trig);
    if (src < 0) src = j;
  }
  if (src < 0) return 0;
  for (l = 0; l < AUVCAS_LANES; ++l) {
    run_state *r = (l < live && s[l].bad < 0) ? &s[l] : &s[src];
    double *sc = scratch + l * (g->nx + 2);
    int own = r == &s[l];
    in[0 * AUVCAS_LANES + l] = r->xa;
    in[1 * AUVCAS_LANES + l] = g->t + k;
    in[2 * AUVCAS_LANES + l] = g->dt + k;
    in[3 * AUVCAS_LANES + l] = g->z_ref + k;
    in[4 * AUVCAS_LANES + l] = g->U + 2 * k;
    in[5 * AUVCAS_LANES + l] = r->pc;
    in[6 * AUVCAS_LANES + l] = r->pp;
    in[7 * AUVCAS_LANES + l] = r->trig;
    out[0 * AUVCAS_LANES + l] = own ? r->xb : sc;
    out[1 * AUVCAS_LANES + l] = own ? &r->delta : sc + g->nx;
    out[2 * AUVCAS_LANES + l] = own ? &r->theta_d : sc + g->nx + 1;
  }
  if (cl_step4(in, out)) return 1;
  for (j = 0; j < live; ++j)
    if (s[j].bad < 0) run_advance(&s[j], g, k);
  return 0;
}

/* The last sample n of a run that did not diverge, and its metrics row. */
static int run_finish(run_state *s, const grid *g, auvcas_work *wk) {
  long long i, n = g->n;
  double t_end = g->t[n];
  if (s->bad < 0) {
    wk->arg[0] = &t_end;
    wk->arg[1] = s->xa;
    wk->arg[2] = g->z_ref + n;
    wk->arg[3] = g->U + 2 * n;
    wk->arg[4] = s->pc;
    wk->arg[5] = s->pp;
    wk->res[0] = &s->delta;
    wk->res[1] = &s->theta_d;
    if (cl_output(wk->arg, wk->res, wk->iw, wk->w, 0)) return 1;
    if (!isfinite(s->delta)) {
      s->bad = n;
    } else {
      acc_sample(s, g, n, s->xa, s->delta);
      if (s->zo && n % g->decim == 0) s->zo[n / g->decim] = s->xa[3];
    }
  }
  if (s->bad >= 0) {
    for (i = 0; i < AUVCAS_NMETRICS; ++i) s->m[i] = NAN;
  } else {
    s->m[AUVCAS_M_IAE] = ksum_value(&s->iae);
    s->m[AUVCAS_M_ENERGY] = ksum_value(&s->energy);
    s->m[AUVCAS_M_TV] = ksum_value(&s->tv);
    s->m[AUVCAS_M_MAX_ERR] = s->max_err;
    s->m[AUVCAS_M_SAT_TIME] = ksum_value(&s->sat);
    s->m[AUVCAS_M_MAX_THETA] = s->max_theta;
  }
  return 0;
}

int auvcas_batch(long long n_runs, const double *X0, const double *pc, const double *pp,
                 const double *limit, long long n, const double *t, const double *dt,
                 const double *z_ref, const double *U, long long n_seg,
                 const long long *seg_first, const long long *seg_last,
                 const double *seg_target, const double *seg_band, const double *seg_dir,
                 const long long *seg_dwell, long long decim, double *z_out, double *metrics,
                 long long *seg_out, double *seg_vals, long long *bad) {
  auvcas_work wk;
  double *buf = NULL, *scratch;
  long long r, k, j, live, any, nx = auvcas_nx();
  run_state st[AUVCAS_LANES];
  grid g;
  int rc;
  if (auvcas_nosc() > AUVCAS_MAX_OSC) return 2;
  g.n = n;
  g.nx = nx;
  g.npc = auvcas_npc();
  g.npp = auvcas_npp();
  g.nosc = auvcas_nosc();
  g.n_seg = n_seg;
  g.decim = decim;
  g.n_dec = decim > 0 ? n / decim + 1 : 0;
  g.t = t;
  g.dt = dt;
  g.z_ref = z_ref;
  g.U = U;
  g.seg_first = seg_first;
  g.seg_last = seg_last;
  g.seg_target = seg_target;
  g.seg_band = seg_band;
  g.seg_dir = seg_dir;
  g.seg_dwell = seg_dwell;
  rc = auvcas_cl_work(&wk);
  /* per lane: two state buffers, and the scratch outputs (nx + 2) */
  buf = malloc(sizeof(*buf) * (size_t)(AUVCAS_LANES * (3 * nx + 2)));
  if (rc || !buf) {
    rc = 2;
    goto done;
  }
  scratch = buf + 2 * AUVCAS_LANES * nx;
  for (r = 0; r < n_runs && rc == 0; r += AUVCAS_LANES) {
    live = n_runs - r < AUVCAS_LANES ? n_runs - r : AUVCAS_LANES;
    for (j = 0; j < live; ++j)
      if (run_init(&st[j], &g, r + j, X0, pc, pp, limit, z_out, metrics, seg_out, seg_vals,
                   buf + 2 * j * nx, buf + (2 * j + 1) * nx)) {
        rc = 2;
        goto done;
      }
    for (k = 0; k < n && rc == 0; ++k) {
      for (any = 0, j = 0; j < live; ++j) any |= st[j].bad < 0;
      if (!any) break;
      rc = group_step(st, live, &g, k, scratch);
    }
    for (j = 0; j < live && rc == 0; ++j) {
      rc = run_finish(&st[j], &g, &wk);
      bad[r + j] = st[j].bad;
    }
  }
done:
  auvcas_work_free(&wk);
  free(buf);
  return rc;
}
