/* consol_bench.c -- consolidation benchmark driver (not a test): Terzaghi's layer (docs/consolidation.md,
 * REFERENCES.md 3) through the C API of src/common/consol.h, for run.py to compare with the exact series.
 *
 * One layer of height h (m) with a drained top, an impermeable base and a uniform initial excess pore
 * pressure u0 (Pa), no sources (dh/dt = dn/dt = 0), c_v (m^2/s); T_v = c_v t / h^2. The layer is advanced
 * the way a propagation solver does it: one consol call per solver time step dt (s), from t = 0 to
 * T_v = tmax, by
 *   cosine_u0      the single cosine mode started from p_b = u0 (what the solvers do for a uniform start);
 *   cosine_fourier the same mode started from its Fourier amplitude (4 / pi) u0;
 *   ftcs, cvode    ncol identical finite-difference columns of nz points (initial profile u0 at every
 *                  node but the drained top, which is 0), integrator FTCS or CVODE BDF + KLU.
 * Prints CSV to stdout, one header line, then
 *   p,METHOD,NZ,NCOL,DT,T_V,BASE,MEAN,,,,          every `every` steps: base and depth mean over u0
 *   cost,METHOD,NZ,NCOL,DT,TMAX,,,CALLS,WALL,US,WORK  wall time of the whole run (s), microseconds per
 *                                                  column and call, work (FTCS substeps per column or
 *                                                  CVODE steps, per call); CVODE: the sum of the timed
 *                                                  calls of the sampled run; FTCS and the cosine mode:
 *                                                  the best of FTCS_REPS whole runs (calls too short to
 *                                                  time one by one)
 * (NZ is 1 for the cosine mode.) Columns of the cost line: calls, wall_s, us_per_column_call, work_per_call.
 *
 *   consol_bench [--nz 11,21,41,81] [--ncol 100] [--dt 0.1] [--cv 0.01] [--h 1] [--u0 1e4]
 *                [--tmax 1.5] [--every 10] [--rtol 1e-6] [--atol 1e-3] [--methods cosine,ftcs,cvode]
 */
#include "config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "consol.h"

/* timed repetitions of the cheap methods (FTCS runs, cosine runs): the best is reported */
#define FTCS_REPS 5

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct {
  double dt, cv, h, u0, tmax, rtol, atol;
  long ncol, every;
} opts;

static long nsteps(const opts *o) { return lround(o->tmax * o->h * o->h / o->cv / o->dt); }

static double tv_of(const opts *o, long k) { return o->cv * (double)k * o->dt / (o->h * o->h); }

static void run_cosine(const opts *o, int fourier)
{
  const char *name = fourier ? "cosine_fourier" : "cosine_u0";
  const double beta = consol_beta(o->cv, o->h);
  const long n = nsteps(o);
  /* the sampled run */
  double pb = fourier ? 4.0 / M_PI * o->u0 : o->u0;
  printf("p,%s,1,1,%.17g,0,%.17g,%.17g,,,,\n", name, o->dt, pb / o->u0, pb / o->u0 * 2.0 / M_PI);
  for (long k = 1; k <= n; ++k) {
    pb = consol_cosine_step(pb, beta, 0.0, o->dt);
    if (k % o->every == 0)
      printf("p,%s,1,1,%.17g,%.17g,%.17g,%.17g,,,,\n", name, o->dt, tv_of(o, k), pb / o->u0,
             pb / o->u0 * 2.0 / M_PI); /* depth mean of p_b cos(pi zeta / 2) */
  }
  /* the timed run: ncol modes per call, as a solver loops over its cells */
  double *p = malloc((size_t)o->ncol * sizeof *p);
  if (!p) exit(1);
  for (long c = 0; c < o->ncol; ++c) p[c] = pb;
  double wall = 0.0;
  for (int rep = 0; rep < FTCS_REPS; ++rep) {
    for (long c = 0; c < o->ncol; ++c) p[c] = fourier ? 4.0 / M_PI * o->u0 : o->u0;
    double t0 = now();
    for (long k = 1; k <= n; ++k)
      for (long c = 0; c < o->ncol; ++c) p[c] = consol_cosine_step(p[c], consol_beta(o->cv, o->h), 0.0, o->dt);
    double w = now() - t0;
    if (rep == 0 || w < wall) wall = w;
  }
  volatile double sink = p[0];
  (void)sink;
  free(p);
  printf("cost,%s,1,%ld,%.17g,%.17g,,,%ld,%.6g,%.6g,1\n", name, o->ncol, o->dt, o->tmax, n, wall,
         1e6 * wall / ((double)n * (double)o->ncol));
}

static int run_fd(const opts *o, consol_integrator integ, long nz)
{
  const char *name = integ == CONSOL_FTCS ? "ftcs" : "cvode";
  consol_columns *cols = NULL;
  ro_status s = consol_columns_alloc(&cols, o->ncol, nz, integ, o->rtol, o->atol);
  if (s != RO_OK) {
    fprintf(stderr, "consol_bench: %s nz = %ld: allocation failed (%s)\n", name, nz, ro_strstatus(s));
    return 1;
  }
  consol_input *in = calloc((size_t)o->ncol, sizeof *in);
  if (!in) exit(1);
  for (long c = 0; c < o->ncol; ++c) {
    in[c] = (consol_input){.h = o->h, .active = 1};
    double *p = consol_column(cols, c);
    for (long k = 0; k < nz; ++k) p[k] = k < nz - 1 ? o->u0 : 0.0;
  }
  double base, mean;
  consol_column_base_mean(cols, 0, &base, &mean);
  printf("p,%s,%ld,%ld,%.17g,0,%.17g,%.17g,,,,\n", name, nz, o->ncol, o->dt, base / o->u0, mean / o->u0);
  const long n = nsteps(o);
  double wall = 0.0, work = 0.0;
  for (long k = 1; k <= n; ++k) {
    consol_stats st;
    double t0 = now();
    s = consol_columns_advance(cols, in, o->cv, o->dt, &st);
    wall += now() - t0;
    if (s != RO_OK) {
      fprintf(stderr, "consol_bench: %s nz = %ld: advance failed at step %ld (%s)\n", name, nz, k,
              ro_strstatus(s));
      consol_columns_free(cols);
      free(in);
      return 1;
    }
    work += integ == CONSOL_FTCS ? (double)st.ftcs_substeps / (double)o->ncol : (double)st.cvode_steps;
    if (k % o->every == 0) {
      consol_column_base_mean(cols, 0, &base, &mean);
      printf("p,%s,%ld,%ld,%.17g,%.17g,%.17g,%.17g,,,,\n", name, nz, o->ncol, o->dt, tv_of(o, k),
             base / o->u0, mean / o->u0);
    }
  }
  if (integ == CONSOL_FTCS) {
    /* FTCS calls take well under a microsecond per column: time whole runs from the initial profile
     * instead of single calls, best of FTCS_REPS */
    for (int rep = 0; rep < FTCS_REPS; ++rep) {
      for (long c = 0; c < o->ncol; ++c) {
        double *p = consol_column(cols, c);
        for (long k = 0; k < nz; ++k) p[k] = k < nz - 1 ? o->u0 : 0.0;
      }
      double t0 = now();
      for (long k = 1; k <= n; ++k)
        if (consol_columns_advance(cols, in, o->cv, o->dt, NULL) != RO_OK) exit(1);
      double w = now() - t0;
      if (rep == 0 || w < wall) wall = w;
    }
  }
  printf("cost,%s,%ld,%ld,%.17g,%.17g,,,%ld,%.6g,%.6g,%.6g\n", name, nz, o->ncol, o->dt, o->tmax, n, wall,
         1e6 * wall / ((double)n * (double)o->ncol), work / (double)n);
  consol_columns_free(cols);
  free(in);
  return 0;
}

/* Untimed warm-up of both integrators (first-touch page faults, library initialisation), so that the
 * first timed configuration is not charged for them. */
static void warm_up(const opts *o)
{
  for (int integ = 0; integ < 2; ++integ) {
    consol_columns *cols = NULL;
    if (consol_columns_alloc(&cols, o->ncol, 21, integ ? CONSOL_CVODE : CONSOL_FTCS, o->rtol, o->atol) != RO_OK)
      return;
    consol_input *in = calloc((size_t)o->ncol, sizeof *in);
    if (!in) exit(1);
    for (long c = 0; c < o->ncol; ++c) {
      in[c] = (consol_input){.h = o->h, .active = 1};
      double *p = consol_column(cols, c);
      for (long k = 0; k < 21; ++k) p[k] = k < 20 ? o->u0 : 0.0;
    }
    for (int k = 0; k < 50; ++k)
      if (consol_columns_advance(cols, in, o->cv, o->dt, NULL) != RO_OK) break;
    consol_columns_free(cols);
    free(in);
  }
}

static int usage(void)
{
  fprintf(stderr, "usage: consol_bench [--nz 11,21,41,81] [--ncol N] [--dt S] [--cv M2S] [--h M] [--u0 PA]\n"
                  "                    [--tmax TV] [--every K] [--rtol R] [--atol PA] [--methods cosine,ftcs,cvode]\n");
  return 2;
}

int main(int argc, char **argv)
{
  opts o = {.dt = 0.1, .cv = 0.01, .h = 1.0, .u0 = 1e4, .tmax = 1.5, .rtol = 1e-6, .atol = 1e-3,
            .ncol = 100, .every = 10};
  char nzs[256] = "11,21,41,81", methods[256] = "cosine,ftcs,cvode";
  for (int i = 1; i < argc; ++i) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!v) return usage();
    if (!strcmp(a, "--nz")) snprintf(nzs, sizeof nzs, "%s", v);
    else if (!strcmp(a, "--methods")) snprintf(methods, sizeof methods, "%s", v);
    else if (!strcmp(a, "--ncol")) o.ncol = atol(v);
    else if (!strcmp(a, "--every")) o.every = atol(v);
    else if (!strcmp(a, "--dt")) o.dt = atof(v);
    else if (!strcmp(a, "--cv")) o.cv = atof(v);
    else if (!strcmp(a, "--h")) o.h = atof(v);
    else if (!strcmp(a, "--u0")) o.u0 = atof(v);
    else if (!strcmp(a, "--tmax")) o.tmax = atof(v);
    else if (!strcmp(a, "--rtol")) o.rtol = atof(v);
    else if (!strcmp(a, "--atol")) o.atol = atof(v);
    else return usage();
    ++i;
  }
  if (o.ncol < 1 || o.every < 1 || !(o.dt > 0) || !(o.cv > 0) || !(o.h > 0) || !(o.u0 > 0) || !(o.tmax > 0))
    return usage();
  printf("record,method,nz,ncol,dt_s,T_v,base_over_u0,mean_over_u0,calls,wall_s,us_per_column_call,work_per_call\n");
  int rc = 0;
  warm_up(&o);
  if (strstr(methods, "cosine")) {
    run_cosine(&o, 0);
    run_cosine(&o, 1);
  }
  for (int pass = 0; pass < 2; ++pass) {
    const char *m = pass ? "cvode" : "ftcs";
    if (!strstr(methods, m)) continue;
    char buf[256];
    snprintf(buf, sizeof buf, "%s", nzs);
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
      long nz = atol(tok);
      if (nz < 3) return usage();
      rc |= run_fd(&o, pass ? CONSOL_CVODE : CONSOL_FTCS, nz);
      fflush(stdout);
    }
  }
  return rc;
}
