/* fv_throughput.c -- finite-volume throughput benchmark (not a test): cell updates per second
 * (one full second-order time step of one cell) on
 *   wet:      a fully wet 1000 x 1000 grid (a Gaussian hump of water on a 1 m deep lake, frictionless),
 *   dambreak: a dam break on a plane running out onto a flat, where most cells stay dry (Voellmy),
 * each one-phase and two-phase (solid + water with Anderson drag), with the thread count of
 * OMP_NUM_THREADS / --threads. Prints the build (compiler, configure arguments, instruction set)
 * and one line per case: cell-steps/s over the active cells (the figure of merit: one full
 * second-order time step of one cell of the active region) and over the whole grid.
 *   fv_throughput [--threads N] [--n N] [--steps S] [--case wet|dambreak|all] [--phases 1|2|all] */
#include "config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "caseio.h"
#include "fv/fv.h"
#include "log.h"
#include "release.h"
#include "terrain.h"

static int run(const char *name, const char *text, int steps, int gaussian)
{
  ro_case c;
  terrain t = {0};
  release r = {0};
  fv_solver *fv = NULL;
  if (caseio_load_string(&c, text, name) || terrain_build(&t, &c) || release_build(&r, &c, &t)) {
    fprintf(stderr, "fv_throughput: %s\n", ro_last_error());
    return 1;
  }
  if (gaussian) { /* 1 m lake plus a 0.5 m Gaussian hump of 20 cells radius in the middle */
    const ro_grid *g = &t.grid;
    double xc = g->x0 + 0.5 * g->nx * g->dx, yc = g->y0 + 0.5 * g->ny * g->dy, w = 20.0 * g->dx;
    for (ptrdiff_t j = 0; j < g->ny; ++j)
      for (ptrdiff_t i = 0; i < g->nx; ++i) {
        double dx = ro_grid_xc(g, i) - xc, dy = ro_grid_yc(g, j) - yc;
        r.depth[ro_grid_index(g, i, j)] = 1.0 + 0.5 * exp(-(dx * dx + dy * dy) / (w * w));
      }
  }
  if (fv_create(&fv, &c, &t, &r)) {
    fprintf(stderr, "fv_throughput: %s\n", ro_last_error());
    return 1;
  }
  double dt;
  fv_step(fv, 1e9, &dt); /* warm-up step, not timed */
  double u0 = fv_cell_updates(fv), w0 = ro_wall_time();
  for (int k = 0; k < steps; ++k)
    if (fv_step(fv, 1e9, &dt)) {
      fprintf(stderr, "fv_throughput: %s\n", ro_last_error());
      return 1;
    }
  double wall = ro_wall_time() - w0, upd = fv_cell_updates(fv) - u0;
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  printf("%-12s grid %5td x %-5td threads %d  steps %4d  wall %7.3f s  active cells/step %9.0f  "
         "%.3e cell-steps/s  (%.3e grid cells x steps/s)\n",
         name, t.grid.nx, t.grid.ny, threads, steps, wall, upd / steps, upd / wall,
         (double)t.grid.nx * (double)t.grid.ny * steps / wall);
  fv_free(fv);
  release_clean(&r);
  terrain_clean(&t);
  caseio_clean(&c);
  return 0;
}

/* The build as far as the program can tell: the compiler, the configure arguments (CFLAGS given
 * there; none: the default -g -O2) and the vector instruction set the compiler targeted. */
static void print_build(void)
{
  const char *isa =
#if defined(__AVX512F__)
      "AVX-512";
#elif defined(__AVX2__)
      "AVX2";
#elif defined(__AVX__)
      "AVX";
#elif defined(__SSE2__)
      "SSE2";
#else
      "scalar";
#endif
  const char *args = RUNOUT_CONFIGURE_ARGS;
#ifdef __VERSION__
  const char *cc = __VERSION__;
#else
  const char *cc = "unknown";
#endif
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  printf("fv_throughput: compiler %s, configure arguments: %s, vector ISA %s, %s, threads %d\n", cc,
         args[0] ? args : "(none: default CFLAGS -g -O2)", isa,
#ifdef __FMA__
         "FMA",
#else
         "no FMA",
#endif
         threads);
}

int main(int argc, char **argv)
{
  int n = 1000, steps = 50;
  const char *which = "all", *phases = "all";
  for (int a = 1; a < argc; ++a) {
    if (!strcmp(argv[a], "--threads") && a + 1 < argc) {
#ifdef _OPENMP
      omp_set_num_threads(atoi(argv[++a]));
#else
      ++a;
#endif
    } else if (!strcmp(argv[a], "--n") && a + 1 < argc) n = atoi(argv[++a]);
    else if (!strcmp(argv[a], "--steps") && a + 1 < argc) steps = atoi(argv[++a]);
    else if (!strcmp(argv[a], "--case") && a + 1 < argc) which = argv[++a];
    else if (!strcmp(argv[a], "--phases") && a + 1 < argc) phases = argv[++a];
    else {
      fprintf(stderr, "usage: fv_throughput [--threads N] [--n N] [--steps S] [--case wet|dambreak|all] "
                      "[--phases 1|2|all]\n");
      return 2;
    }
  }
  char text[2048];
  int st = 0;
  static const char *two = "[solver]\nphases = 2\n[drag]\nlaw = anderson\nv_t = 1e-3\n";
  print_build();
  for (int ph = 1; ph <= 2; ++ph) {
    if (strcmp(phases, "all") && atoi(phases) != ph) continue;
    if (!strcmp(which, "all") || !strcmp(which, "wet")) {
      snprintf(text, sizeof text,
               "[terrain]\ntype = plane\nslope_deg = 0\nnx = %d\nny = %d\ndx = 1\n"
               "[release]\ntype = box\nx_min = -1\nx_max = 1e9\ny_min = -1\ny_max = 1e9\ndepth = 1\n"
               "[rheology]\nlaw = none\n%s", n, n, ph == 2 ? two : "");
      st |= run(ph == 2 ? "wet-2ph" : "wet", text, steps, 1);
    }
    if (!strcmp(which, "all") || !strcmp(which, "dambreak")) {
      snprintf(text, sizeof text,
               "[terrain]\ntype = plane_flat\nslope_deg = 20\nslope_length = %g\nnx = %d\nny = %d\ndx = 1\n"
               "z0 = 500\n[release]\ntype = box\nx_min = 20\nx_max = 120\ny_min = %g\ny_max = %g\n"
               "depth = 5\n[rheology]\nlaw = voellmy\ntan_phi = 0.2\nxi = 500\n%s",
               0.6 * n, n, n, 0.45 * n, 0.55 * n, ph == 2 ? two : "");
      st |= run(ph == 2 ? "dambreak-2ph" : "dambreak", text, 4 * steps, 0);
    }
  }
  return st;
}
