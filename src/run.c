/* run.c -- one run of a case (see run.h): build terrain and release, check that this version can
 * run the case, then time-step the solver and hand snapshots to the output module. */
#include "run.h"

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "caseio.h"
#include "fv/fv.h"
#include "log.h"
#include "output.h"
#include "release.h"
#include "terrain.h"

static volatile sig_atomic_t run__interrupted = 0;

static void run__on_signal(int sig)
{
  (void)sig;
  run__interrupted = 1;
}

ro_status run_check_supported(const ro_case *c)
{
  if (c->solver.method == SOLVER_SPH)
    return ro_error(RO_EUNSUPPORTED, "%s: [solver] method = sph: the SPH node-set solver is not part of "
                    "this version yet; use method = fv", c->path);
  if (c->solver.phases != 1)
    return ro_error(RO_EUNSUPPORTED, "%s: [solver] phases = %d: two-phase runs are not part of this "
                    "version yet; use phases = 1 (mixture)", c->path, c->solver.phases);
  if (c->drag.law != DRAG_NONE)
    return ro_error(RO_EINPUT, "%s: [drag] law is set but drag acts between two phases; a one-phase "
                    "run needs law = none", c->path);
  if (c->consolidation.model != CONSOL_NONE)
    return ro_error(RO_EUNSUPPORTED, "%s: [consolidation] model: consolidation of the basal pore "
                    "pressure is not part of this version yet; use model = none (the relative pore "
                    "pressure is then carried unchanged with the mass)", c->path);
  if (c->erosion.law != EROSION_NONE && !(c->erosion.max_depth > 0.0))
    return ro_error(RO_EINPUT, "%s: [erosion] law = hungr with max_depth = 0: nothing can be eroded; "
                    "set [erosion] max_depth > 0 m", c->path);
  int screens = c->screens.file[0] || strspn(c->screens.rectangles, " \t;") != strlen(c->screens.rectangles);
  if (screens)
    return ro_error(RO_EUNSUPPORTED, "%s: [screens]: drainage screens act through the fd consolidation "
                    "columns, which the solvers of this version do not run yet", c->path);
  return RO_OK;
}

/* CSV path: the case's [output] csv, or the netCDF path with .csv instead of .nc. */
static void run__csv_path(const ro_case *c, const char *nc, char *out, size_t n)
{
  if (c->output.csv[0]) {
    snprintf(out, n, "%s", c->output.csv);
    return;
  }
  size_t len = strlen(nc);
  if (len > 3 && strcmp(nc + len - 3, ".nc") == 0) len -= 3;
  if (len + 5 > n) len = n - 5;
  memcpy(out, nc, len);
  memcpy(out + len, ".csv", 5);
}

ro_status run_case(const ro_case *c, const char *out_path, run_summary *sum)
{
  memset(sum, 0, sizeof *sum);
  ro_status st = run_check_supported(c);
  if (st != RO_OK) return st;

  terrain t = {0};
  release r = {0};
  fv_solver *fv = NULL;
  output_file *of = NULL;
  char csv[RO_PATH_MAX];

  st = terrain_build(&t, c);
  if (st != RO_OK) goto done;
  st = release_build(&r, c, &t);
  if (st != RO_OK) goto done;
  st = fv_create(&fv, c, &t, &r);
  if (st != RO_OK) goto done;

  snprintf(sum->output, sizeof sum->output, "%s", out_path ? out_path : c->output.file);
  run__csv_path(c, sum->output, csv, sizeof csv);
  output_meta meta = {
      .title = c->output.title[0] ? c->output.title : NULL,
      .solver = "fv",
      .case_text = c->text ? c->text : "",
      .case_path = c->path,
      .two_phase = 0,
      .rho = fv_density(fv),
      .deflate = c->output.deflate,
  };
  st = output_open(&of, sum->output, csv, &t, &meta);
  if (st != RO_OK) goto done;

  void (*old_int)(int) = signal(SIGINT, run__on_signal);
  void (*old_term)(int) = signal(SIGTERM, run__on_signal);
  run__interrupted = 0;

  output_frame fr;
  output_diag d;
  fv_frame(fv, &fr);
  fv_diag(fv, &d);
  st = output_write(of, 0.0, &fr, &d);
  double vmax = d.max_speed;
  const double t_end = c->solver.t_end, every = c->output.interval;
  long n_out = 1;
  double wall0 = ro_wall_time(), last_draw = 0.0;
  int written_now = 1;
  while (st == RO_OK && fv_time(fv) < t_end * (1.0 - 1e-12)) {
    double t_next = fmin(t_end, (double)n_out * every);
    double dt;
    st = fv_step(fv, t_next - fv_time(fv), &dt);
    if (st != RO_OK) break; /* the file keeps the last good snapshot */
    written_now = 0;
    fv_frame(fv, &fr);
    output_track_maxima(of, &fr);
    double now = ro_wall_time() - wall0;
    if (fv_time(fv) >= t_next * (1.0 - 1e-12)) {
      fv_diag(fv, &d);
      if (d.max_speed > vmax) vmax = d.max_speed;
      st = output_write(of, fv_time(fv), &fr, &d);
      written_now = 1;
      ++n_out;
      if (st == RO_OK && c->solver.stop_speed > 0.0 && d.max_speed < c->solver.stop_speed) {
        ro_info("runout: the mass came to rest (max speed %.3g m/s < stop_speed) at t = %.3f s\n",
                d.max_speed, fv_time(fv));
        break;
      }
    }
    if (now - last_draw > 0.25) {
      ro_progress(fv_time(fv), t_end, fv_steps(fv), dt, now);
      last_draw = now;
    }
    if (run__interrupted) {
      if (!written_now) {
        fv_diag(fv, &d);
        st = output_write(of, fv_time(fv), &fr, &d);
      }
      if (st == RO_OK)
        st = ro_error(RO_EINTERRUPT, "interrupted at t = %.3f s; %s holds the state at that time",
                      fv_time(fv), sum->output);
      break;
    }
  }
  ro_progress_done();
  signal(SIGINT, old_int);
  signal(SIGTERM, old_term);

  fv_diag(fv, &d);
  sum->steps = fv_steps(fv);
  sum->wall = ro_wall_time() - wall0;
  sum->t_final = fv_time(fv);
  sum->mass_error = d.mass_error;
  sum->runout = fv_runout(fv);
  sum->max_speed = fmax(vmax, d.max_speed);
  {
    ro_status cst = output_close(of);
    of = NULL;
    if (st == RO_OK) st = cst;
  }

done:
  if (of) output_close(of);
  fv_free(fv);
  release_clean(&r);
  terrain_clean(&t);
  return st;
}
