/* run.c -- one run of a case (see run.h): check the case and build its terrain and release
 * (check_case, the one place a case is refused), then time-step the solver of [solver] method
 * (finite volumes or SPH, through one small table of functions) and hand snapshots to the output
 * module. */
#include "run.h"

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "caseio.h"
#include "check.h"
#include "erosion.h"
#include "log.h"
#include "output.h"
#include "release.h"
#include "solver.h"
#include "terrain.h"

static volatile sig_atomic_t run__interrupted = 0;

static void run__on_signal(int sig)
{
  (void)sig;
  run__interrupted = 1;
}

/* After a snapshot: the node data of a solver that has nodes. */
static ro_status run__nodes(const ro_solver *sv, void *s, output_file *of)
{
  if (!sv->nodes) return RO_OK;
  output_nodes nd;
  sv->nodes(s, &nd);
  return output_write_nodes(of, &nd);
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

/* Write the snapshot of the solver's state at its current time (fields, diagnostics, nodes). */
static ro_status run__snapshot(const ro_solver *sv, void *sol, output_file *of, output_frame *fr, output_diag *d)
{
  sv->diag(sol, d);
  ro_status st = output_write(of, sv->time(sol), fr, d);
  return st == RO_OK ? run__nodes(sv, sol, of) : st;
}

/* The time loop from the written first snapshot to t_end (or the stop speed, an interruption, an
 * unstable step: the file keeps the last good snapshot); *vmax the largest max_speed of the
 * snapshots; *wall0 the wall time at its start. */
static ro_status run__loop(const ro_case *c, const ro_solver *sv, void *sol, output_file *of, const char *out,
                           double *vmax, double *wall0)
{
  output_frame fr;
  output_diag d;
  sv->frame(sol, &fr);
  ro_status st = run__snapshot(sv, sol, of, &fr, &d);
  *vmax = d.max_speed;
  const double t_end = c->solver.t_end, every = c->output.interval;
  long n_out = 1;
  double last_draw = 0.0;
  *wall0 = ro_wall_time();
  int written_now = 1;
  while (st == RO_OK && sv->time(sol) < t_end * (1.0 - 1e-12)) {
    double t_next = fmin(t_end, (double)n_out * every);
    double dt;
    st = sv->step(sol, t_next - sv->time(sol), &dt);
    if (st != RO_OK) break; /* the file keeps the last good snapshot */
    written_now = 0;
    sv->frame(sol, &fr);
    output_track_maxima(of, &fr);
    double now = ro_wall_time() - *wall0;
    if (sv->time(sol) >= t_next * (1.0 - 1e-12)) {
      st = run__snapshot(sv, sol, of, &fr, &d);
      if (d.max_speed > *vmax) *vmax = d.max_speed;
      written_now = 1;
      ++n_out;
      if (st == RO_OK && c->solver.stop_speed > 0.0 && d.max_speed < c->solver.stop_speed) {
        ro_info("runout: the mass came to rest (max speed %.3g m/s < stop_speed) at t = %.3f s\n",
                d.max_speed, sv->time(sol));
        break;
      }
    }
    if (now - last_draw > 0.25) {
      ro_progress(sv->time(sol), t_end, sv->steps(sol), dt, now);
      last_draw = now;
    }
    if (run__interrupted) {
      if (!written_now) st = run__snapshot(sv, sol, of, &fr, &d);
      if (st == RO_OK)
        st = ro_error(RO_EINTERRUPT, "interrupted at t = %.3f s; %s holds the state at that time", sv->time(sol),
                      out);
      break;
    }
  }
  ro_progress_done();
  return st;
}

ro_status run_case(const ro_case *c, const char *out_path, run_summary *sum)
{
  memset(sum, 0, sizeof *sum);
  terrain t = {0};
  release r = {0};
  ro_status st = check_case(c, &t, &r); /* what it refuses, `runout check` refuses */
  if (st != RO_OK) return st;

  const ro_solver *sv = ro_solver_of(c->solver.method);
  void *sol = NULL;
  output_file *of = NULL;
  char csv[RO_PATH_MAX];

  st = sv->create(&sol, c, &t, &r);
  if (st != RO_OK) goto done;
  if (sv->describe) sv->describe(sol, &r);

  snprintf(sum->output, sizeof sum->output, "%s", out_path ? out_path : c->output.file);
  run__csv_path(c, sum->output, csv, sizeof csv);
  output_meta meta = {
      .title = c->output.title[0] ? c->output.title : NULL,
      .solver = sv->name,
      .frame = ro_frame_name(ro_frame_of(&c->solver)),
      .case_text = c->text ? c->text : "",
      .case_path = c->path,
      .two_phase = c->solver.phases == 2,
      .rho = sv->density(sol),
      .deflate = c->output.deflate,
      .n_nodes = sv->node_capacity ? sv->node_capacity(sol) : 0,
  };
  st = output_open(&of, sum->output, csv, &t, &meta);
  if (st != RO_OK) goto done;

  void (*old_int)(int) = signal(SIGINT, run__on_signal);
  void (*old_term)(int) = signal(SIGTERM, run__on_signal);
  run__interrupted = 0;
  double vmax = 0.0, wall0 = 0.0;
  st = run__loop(c, sv, sol, of, sum->output, &vmax, &wall0);
  signal(SIGINT, old_int);
  signal(SIGTERM, old_term);

  output_diag d;
  sv->diag(sol, &d);
  sum->steps = sv->steps(sol);
  sum->redone = sv->redone ? sv->redone(sol) : 0;
  sum->volume_clipped = d.volume_clipped;
  sum->wall = ro_wall_time() - wall0;
  sum->t_final = sv->time(sol);
  sum->mass_error = d.mass_error;
  sum->runout = sv->runout(sol);
  sum->max_speed = fmax(vmax, d.max_speed);
  {
    ro_status cst = output_close(of);
    of = NULL;
    if (st == RO_OK) st = cst;
  }

done:
  if (of) output_close(of);
  if (sol) sv->destroy(sol);
  release_clean(&r);
  terrain_clean(&t);
  return st;
}
