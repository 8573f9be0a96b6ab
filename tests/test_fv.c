/* test_fv.c -- verification of the finite-volume solver against exact solutions and invariants:
 * Ritter and Stoker dam breaks (L1 error and observed order, REFERENCES.md 1), lake at rest over an
 * immersed and an emerged bump and in a bowl with the slope correction (to round-off), a static mass
 * below its friction angle (exactly at rest), the Voellmy slab (REFERENCES.md 2), mass conservation
 * with wet/dry fronts and open boundaries, and independence of the thread count. */
#include "testutil.h"

#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include <gsl/gsl_fit.h>

#include "caseio.h"
#include "exact.h"
#include "fv/fv.h"
#include "release.h"
#include "terrain.h"
#include "sim.h"
#include "incline.h"

#define G 9.81

typedef struct {
  ro_case c;
  terrain t;
  release r;
  fv_solver *fv;
} sim;

static void sim_open(sim *s, const char *text)
{
  memset(s, 0, sizeof *s);
  sim_load(&s->c, &s->t, &s->r, text);
}

/* Replace the release depths by a free-surface level: depth = max(0, level - z). */
static void sim_level(sim *s, double level)
{
  ptrdiff_t n = ro_grid_size(&s->t.grid);
  for (ptrdiff_t k = 0; k < n; ++k)
    s->r.depth[k] = s->t.kind[k] == TERRAIN_INSIDE && level > s->t.z[k] ? level - s->t.z[k] : 0.0;
}

static void sim_start(sim *s)
{
  ro_status st = fv_create(&s->fv, &s->c, &s->t, &s->r);
  if (st != RO_OK) print_error("fv_create: %s\n", ro_last_error());
  assert_int_equal(st, RO_OK);
}

static void sim_run(sim *s, double t_end)
{
  while (fv_time(s->fv) < t_end * (1 - 1e-14)) {
    double dt;
    ro_status st = fv_step(s->fv, t_end - fv_time(s->fv), &dt);
    if (st != RO_OK) print_error("fv_step: %s\n", ro_last_error());
    assert_int_equal(st, RO_OK);
  }
}

static void sim_close(sim *s)
{
  fv_free(s->fv);
  sim_unload(&s->c, &s->t, &s->r);
}

/* ------------------------------------------------------------------ dam breaks */

static const char *dambreak_case =
    "[terrain]\ntype = plane\nslope_deg = 0\nnx = %d\nny = 1\ndx = %.17g\nboundary = wall\n"
    "[release]\ntype = box\nx_min = -1\nx_max = 5\ny_min = -1\ny_max = 1e6\ndepth = 0.005\n"
    "[rheology]\nlaw = none\n"
    "[solver]\nt_end = 6\ncfl = 0.45\nh_dry = 1e-10\norder = %d\nlimiter = %s\n"
    "slope_correction = false\nflux = %s\n";

/* L1 depth error (m) at T = 6 s over the 10 m channel; hr = 0 is Ritter, else Stoker. */
static double dambreak_flux_l1(int nx, double hr, int order, const char *limiter, const char *flux)
{
  char text[1024];
  snprintf(text, sizeof text, dambreak_case, nx, 10.0 / nx, order, limiter, flux);
  sim s;
  sim_open(&s, text);
  double cm = 0.0;
  if (hr > 0.0) {
    for (ptrdiff_t i = 0; i < nx; ++i)
      if (s.r.depth[i] == 0.0) s.r.depth[i] = hr;
    assert_int_equal(exact_stoker_cm(0.005, hr, G, &cm), RO_OK);
  }
  sim_start(&s);
  sim_run(&s, 6.0);
  output_frame fr;
  fv_frame(s.fv, &fr);
  double err = 0.0, dx = 10.0 / nx;
  for (ptrdiff_t i = 0; i < nx; ++i) {
    double x = (i + 0.5) * dx, h, u;
    if (hr > 0.0)
      exact_stoker(x, 6.0, 5.0, 0.005, hr, cm, G, &h, &u);
    else
      exact_ritter(x, 6.0, 5.0, 0.005, G, &h, &u);
    err += fabs(fr.depth[i] - h) * dx;
  }
  sim_close(&s);
  return err / 10.0;
}

static double dambreak_l1(int nx, double hr, int order, const char *limiter)
{
  return dambreak_flux_l1(nx, hr, order, limiter, "hll");
}

static double fit_order(const double *n, const double *e, int m)
{
  double lx[8], ly[8], c0, c1, c00, c01, c11, sumsq;
  for (int k = 0; k < m; ++k) {
    lx[k] = log(10.0 / n[k]);
    ly[k] = log(e[k]);
  }
  gsl_fit_linear(lx, 1, ly, 1, (size_t)m, &c0, &c1, &c00, &c01, &c11, &sumsq);
  return c1;
}

static void t_ritter(void **state)
{
  (void)state;
  const double n[3] = {100, 200, 400};
  double e[3];
  for (int k = 0; k < 3; ++k) {
    e[k] = dambreak_l1((int)n[k], 0.0, 2, "vanleer");
    print_message("Ritter nx = %4.0f: L1 depth error %.4e m (%.3f %% of h_l)\n", n[k], e[k],
                  100 * e[k] / 0.005);
  }
  double p = fit_order(n, e, 3);
  print_message("Ritter observed order %.3f\n", p);
  assert_true(e[1] < 2.0e-5); /* 0.4 % of h_l at dx = 5 cm */
  assert_true(p > 0.8);
}

static void t_stoker(void **state)
{
  (void)state;
  const double n[3] = {100, 200, 400};
  double e[3];
  for (int k = 0; k < 3; ++k) {
    e[k] = dambreak_l1((int)n[k], 0.001, 2, "vanleer");
    print_message("Stoker nx = %4.0f: L1 depth error %.4e m (%.3f %% of h_l)\n", n[k], e[k],
                  100 * e[k] / 0.005);
  }
  double p = fit_order(n, e, 3);
  print_message("Stoker observed order %.3f\n", p);
  assert_true(e[1] < 2.0e-5);
  assert_true(p > 0.8);
}

/* The Rusanov flux ([solver] flux = rusanov) on the same dam breaks: converges to Ritter and Stoker
 * at first order or better, with errors of the size of HLL's (more diffusion at the wave fronts). */
static void t_dambreak_rusanov(void **state)
{
  (void)state;
  const double n[3] = {100, 200, 400};
  for (int kind = 0; kind < 2; ++kind) {
    const double hr = kind ? 0.001 : 0.0;
    double e[3];
    for (int k = 0; k < 3; ++k) {
      e[k] = dambreak_flux_l1((int)n[k], hr, 2, "vanleer", "rusanov");
      print_message("%s rusanov nx = %4.0f: L1 depth error %.4e m\n", kind ? "Stoker" : "Ritter", n[k], e[k]);
    }
    const double p = fit_order(n, e, 3);
    print_message("%s rusanov observed order %.3f\n", kind ? "Stoker" : "Ritter", p);
    assert_true(e[1] < 3.0e-5);
    assert_true(p > 0.8);
  }
}

/* Stoker constants of REFERENCES.md 1 (exact solution module). */
static void t_stoker_constants(void **state)
{
  (void)state;
  double cm;
  assert_int_equal(exact_stoker_cm(0.005, 0.001, G, &cm), RO_OK);
  assert_close(cm, 0.1578324867, 1e-9, 0.0);
  double hm = cm * cm / G, um = 2 * (sqrt(G * 0.005) - cm);
  assert_close(hm, 0.00253936, 2e-6, 0.0);
  assert_close(um, 0.12727972, 1e-7, 0.0);
  assert_close(hm * um / (hm - 0.001), 0.20996340, 1e-7, 0.0);
  double h, u;
  exact_ritter(5.0, 3.0, 5.0, 0.005, G, &h, &u); /* at the dam: 4 h_l / 9, 2 c_l / 3 */
  assert_close(h, 4 * 0.005 / 9, 1e-14, 0.0);
  assert_close(u, 0.147648, 1e-5, 0.0);
}

/* ------------------------------------------------------------------ lake at rest */

static void lake(const char *terrain_text, double level, int nx, int ny, double t_end)
{
  char text[2048];
  snprintf(text, sizeof text,
           "%s\nnx = %d\nny = %d\n"
           "[release]\ntype = box\nx_min = -1e6\nx_max = 1e6\ny_min = -1e6\ny_max = 1e6\ndepth = 1\n"
           "[rheology]\nlaw = none\n[solver]\nh_dry = 1e-12\n",
           terrain_text, nx, ny);
  sim s;
  sim_open(&s, text);
  sim_level(&s, level);
  sim_start(&s);
  sim_run(&s, t_end);
  output_frame fr;
  fv_frame(s.fv, &fr);
  double umax = 0.0, emax = 0.0;
  for (ptrdiff_t k = 0; k < (ptrdiff_t)nx * ny; ++k) {
    umax = fmax(umax, hypot(fr.velocity_x[k], fr.velocity_y[k]));
    if (fr.depth[k] > 0.0) emax = fmax(emax, fabs(fr.depth[k] + s.t.z[k] - level));
    else assert_true(s.t.z[k] >= level - 1e-15);
  }
  print_message("lake at rest (level %.2f m): max |u| = %.2e m/s, max |eta - level| = %.2e m after "
                "%ld steps\n", level, umax, emax, fv_steps(s.fv));
  assert_true(umax < 1e-13);
  assert_true(emax < 1e-14);
  sim_close(&s);
}

static void t_lake_immersed(void **state)
{
  (void)state;
  lake("[terrain]\ntype = bump\ndx = 0.25\nbump_height = 0.2\nbump_a = 0.05\nbump_x = 10", 0.5,
       100, 1, 20.0);
}

static void t_lake_emerged(void **state)
{
  (void)state;
  lake("[terrain]\ntype = bump\ndx = 0.25\nbump_height = 0.2\nbump_a = 0.05\nbump_x = 10", 0.1, 100, 1,
       20.0);
}

/* 2-D bowl with the slope correction: g cos^2(theta) varies from cell to cell. */
static void t_lake_bowl_slope_correction(void **state)
{
  (void)state;
  lake("[solver]\nslope_correction = true\n[terrain]\ntype = bowl\ndx = 1\nbowl_curvature = 0.02\nz0 = 0",
       8.0, 60, 50, 10.0);
}

/* ------------------------------------------------------------------ friction */

static const char *pile_case =
    "[terrain]\ntype = plane\nslope_deg = %g\nnx = 80\nny = 60\ndx = 1\nz0 = 100\n"
    "[release]\ntype = cap\nxc = 40\nyc = 30\nrx = 15\nry = 12\ndepth = 1.5\nporosity = 0.4\n"
    "pore_pressure = 0\n"
    "[material]\nrho_s = 2000\nrho_w = 0\n"
    "[rheology]\nlaw = coulomb\ntan_phi = %.17g\n";

/* A mass below its friction angle stays exactly at rest: no creep, no numerical diffusion. */
static void t_static_mass(void **state)
{
  (void)state;
  char text[1024];
  snprintf(text, sizeof text, pile_case, 20.0, tan(30.0 * M_PI / 180.0));
  sim s;
  sim_open(&s, text);
  sim_start(&s);
  output_frame fr;
  fv_frame(s.fv, &fr);
  ptrdiff_t n = ro_grid_size(&s.t.grid);
  double *h0 = malloc((size_t)n * sizeof *h0);
  memcpy(h0, fr.depth, (size_t)n * sizeof *h0);
  sim_run(&s, 20.0);
  fv_frame(s.fv, &fr);
  double dh = 0.0, umax = 0.0;
  for (ptrdiff_t k = 0; k < n; ++k) {
    dh = fmax(dh, fabs(fr.depth[k] - h0[k]));
    umax = fmax(umax, hypot(fr.velocity_x[k], fr.velocity_y[k]));
  }
  print_message("static mass on 20 deg, phi = 30 deg: max |h - h0| = %.3e m, max |u| = %.3e m/s "
                "after %ld steps\n", dh, umax, fv_steps(s.fv));
  assert_true(dh == 0.0);
  assert_true(umax == 0.0);
  free(h0);
  sim_close(&s);

  /* the same mass above its friction angle moves: the test can fail */
  snprintf(text, sizeof text, pile_case, 35.0, tan(30.0 * M_PI / 180.0));
  sim_open(&s, text);
  sim_start(&s);
  sim_run(&s, 2.0);
  output_diag d;
  fv_diag(s.fv, &d);
  print_message("same mass on 35 deg: max speed %.3f m/s at 2 s\n", d.max_speed);
  assert_true(d.max_speed > 1.0);
  sim_close(&s);
}

/* Voellmy slab of slope-normal thickness 2 m on a 30 degree plane (REFERENCES.md 2): the speed in
 * the uniform middle of a long slab follows u_inf tanh(t / tau). */
static void t_voellmy_slab(void **state)
{
  (void)state;
  const double th = 30.0 * M_PI / 180.0, hn = 2.0;
  char text[1024];
  snprintf(text, sizeof text,
           "[terrain]\ntype = plane\nslope_deg = 30\nnx = 1600\nny = 3\ndx = 1\nz0 = 1000\n"
           "boundary = open\n"
           "[release]\ntype = box\nx_min = 0\nx_max = 1600\ny_min = -1\ny_max = 10\ndepth = %.17g\n"
           "porosity = 0\n[material]\nrho_s = 2000\nrho_w = 0\n"
           "[rheology]\nlaw = voellmy\ntan_phi = 0.2\nxi = 500\n[solver]\nslope_correction = true\n",
           hn / cos(th));
  sim s;
  sim_open(&s, text);
  sim_start(&s);
  const double times[3] = {5.0, 10.0, 20.0};
  for (int q = 0; q < 3; ++q) {
    sim_run(&s, times[q]);
    output_frame fr;
    fv_frame(s.fv, &fr);
    ptrdiff_t k = 1 * 1600 + 800; /* middle row, middle of the slab */
    double U = fr.velocity_x[k];
    double v = U / cos(th); /* bed-tangent speed along the fall line */
    double ue, se;
    exact_voellmy_slab(times[q], th, 0.2, 500.0, hn, G, &ue, &se);
    print_message("Voellmy slab t = %4.1f s: speed %.5f m/s, exact %.5f m/s (%.2e rel.)\n", times[q], v,
                  ue, (v - ue) / ue);
    assert_close(v, ue, 1e-4, 0.0);
  }
  double ue, se;
  exact_voellmy_slab(5.0, th, 0.2, 500.0, hn, G, &ue, &se);
  assert_close(ue, 12.83066, 1e-6, 0.0); /* REFERENCES.md 2 numbers */
  exact_voellmy_slab(10.0, th, 0.2, 500.0, hn, G, &ue, &se);
  assert_close(se, 113.0134, 1e-6, 0.0);
  sim_close(&s);
}

/* ------------------------------------------------------------------ granular flows on an incline */

/* One run of the incline cases of incline.h with FV on one row. */
static incline_result incline_run(int cap, int nx, const char *frame)
{
  char text[1024];
  incline_case(text, sizeof text, cap, nx, 1, "fv", frame);
  sim s;
  sim_open(&s, text);
  sim_start(&s);
  sim_run(&s, incline_t_end(cap));
  output_frame fr;
  fv_frame(s.fv, &fr);
  const incline_result r = incline_measure(cap, nx, fr.depth);
  sim_close(&s);
  return r;
}

/* Mangeney's dam break and the Savage-Hutter cap (incline.h) with frame = bed_normal: front advance
 * and peak within 1 % at the finest grid, the L1 error falling with dx at order > 0.8, and on the
 * cap's smooth part at order > 1; the projected frame, run beside them, misses the front's advance
 * by more than 5 % (its pressure is 1/cos^2(theta) = 1.49 times too large). */
static void t_incline_exact(void **state)
{
  (void)state;
  const double n[3] = {200, 400, 800};
  for (int cap = 0; cap < 2; ++cap) {
    double e[3], es[3];
    incline_result r[3];
    for (int k = 0; k < 3; ++k) {
      r[k] = incline_run(cap, (int)n[k], "bed_normal");
      incline_print("bed_normal", cap, (int)n[k], &r[k]);
      e[k] = r[k].l1;
      es[k] = r[k].l1_smooth;
    }
    const double p = fit_order(n, e, 3), s_ref = incline_s_ref(cap);
    print_message("%s bed_normal: observed order %.2f\n", cap ? "cap" : "dam break", p);
    assert_true(e[1] < e[0] && e[2] < e[1]);
    assert_true(p > 0.8);
    if (cap) { /* second order on the smooth part */
      const double ps = fit_order(n, es, 3);
      print_message("cap bed_normal: L1 on |xi| < 0.8 L %.3e, %.3e, %.3e m, observed order %.2f\n", es[0], es[1],
                    es[2], ps);
      assert_true(ps > 1.0);
    }
    assert_close(r[2].front - s_ref, r[2].front_exact - s_ref, 0.01, 0.0);
    assert_close(r[2].peak, r[2].peak_exact, 0.01, 0.0);
    const incline_result q = incline_run(cap, 800, "projected");
    incline_print("projected ", cap, 800, &q);
    assert_true(fabs(q.front - q.front_exact) > 0.05 * (q.front_exact - s_ref));
  }
}

/* ------------------------------------------------------------------ erosion */

/* Frictionless slab on a 30 degree plane eroding its bed (Hungr, E_s): with the entrained mass
 * joining at rest, dh/dt = E_s h v and d(h v)/dt = g sin(theta) h give h = h0 cosh(w t),
 * v = (w / E_s) tanh(w t), w = sqrt(E_s g sin(theta)) in the uniform middle of a long slab; the
 * mass balance includes the eroded volume to round-off. */
static void t_erosion_slab(void **state)
{
  (void)state;
  const double th = 30.0 * M_PI / 180.0, hn = 2.0, es = 0.01;
  char text[1024];
  snprintf(text, sizeof text,
           "[terrain]\ntype = plane\nslope_deg = 30\nnx = 1200\nny = 3\ndx = 1\nz0 = 1000\n"
           "boundary = open\n"
           "[release]\ntype = box\nx_min = 0\nx_max = 1200\ny_min = -1\ny_max = 10\ndepth = %.17g\n"
           "porosity = 0\n[material]\nrho_s = 2000\nrho_w = 0\n[rheology]\nlaw = none\n"
           "[erosion]\nlaw = hungr\ne_s = %g\nmax_depth = 10\n",
           hn / cos(th), es);
  sim s;
  sim_open(&s, text);
  sim_start(&s);
  const double w = sqrt(es * G * sin(th));
  const double times[2] = {2.0, 5.0};
  for (int q = 0; q < 2; ++q) {
    sim_run(&s, times[q]);
    output_frame fr;
    fv_frame(s.fv, &fr);
    ptrdiff_t k = 1200 + 600;
    double H = fr.depth[k], v = fr.velocity_x[k] / cos(th);
    double He = hn / cos(th) * cosh(w * times[q]), ve = w / es * tanh(w * times[q]);
    print_message("eroding slab t = %.1f s: depth %.5f m (exact %.5f, %.2e rel.), speed %.4f m/s (exact "
                  "%.4f, %.2e rel.)\n", times[q], H, He, (H - He) / He, v, ve, (v - ve) / ve);
    assert_close(H, He, 1e-4, 0.0);
    assert_close(v, ve, 1e-4, 0.0);
  }
  output_diag d;
  fv_diag(s.fv, &d);
  print_message("eroded %.3f m^3, relative mass error %.3e\n", fv_eroded_volume(s.fv), d.mass_error);
  assert_true(fv_eroded_volume(s.fv) > 0.5 * s.r.volume);
  /* round-off: the volume is a sum over 3600 cells, so its own error is up to ~3600 eps relative
   * (4e-13); measured 1.5e-13 at 5 s (and 1.2e-13 at 4 s before the open edge stopped admitting mass) */
  assert_true(fabs(d.mass_error) < 5e-13);
  sim_close(&s);
}

/* ------------------------------------------------------------------ two phases */

/* Mean of field f over the cells whose centres lie in [a, b] (1-D runs along x). */
static double window_mean(const sim *s, const double *f, double a, double b)
{
  double sum = 0.0;
  int n = 0;
  for (ptrdiff_t i = 0; i < s->t.grid.nx; ++i) {
    double x = ro_grid_xc(&s->t.grid, i);
    if (x >= a && x <= b) {
      sum += f[i];
      ++n;
    }
  }
  return n ? sum / n : NAN;
}

static const char *riemann_case =
    "[terrain]\ntype = plane\nslope_deg = 0\nnx = 1000\nny = 1\ndx = 0.02\nx0 = -10\nboundary = wall\n"
    "[release]\ntype = box\nx_min = -11\nx_max = 11\ny_min = -1\ny_max = 1e6\ndepth = 1\n"
    "[material]\nrho_s = 2000\nrho_w = 1000\n[rheology]\nlaw = none\n"
    "[drag]\nlaw = anderson\nv_t = 1e-9\nm = 1\n"
    "[solver]\nphases = 2\nslope_correction = false\nh_dry = 1e-10\n";

/* Strong drag (V_T -> 0), tan(phi) = 0, no excess pore pressure: the phases move together and the
 * mixture is shallow water with an advected density (REFERENCES.md 4). Star states within 1 %. */
static void riemann(double hl, double hr, const double win[4], double hls, double hrs, double us)
{
  sim s;
  sim_open(&s, riemann_case);
  ptrdiff_t n = ro_grid_size(&s.t.grid);
  s.r.porosity_cell = malloc((size_t)n * sizeof(double));
  for (ptrdiff_t i = 0; i < n; ++i) {
    int left = ro_grid_xc(&s.t.grid, i) < 0.0;
    s.r.porosity_cell[i] = left ? 0.69 : 0.39;
    s.r.depth[i] = left ? hl : hr;
  }
  sim_start(&s);
  output_diag d0;
  fv_diag(s.fv, &d0);
  sim_run(&s, 1.0);
  output_frame fr;
  fv_frame(s.fv, &fr);
  double hL = window_mean(&s, fr.depth, win[0], win[1]), hR = window_mean(&s, fr.depth, win[2], win[3]);
  double uL = window_mean(&s, fr.velocity_x, win[0], win[1]), uR = window_mean(&s, fr.velocity_x, win[2], win[3]);
  double slip = 0.0;
  for (ptrdiff_t i = 0; i < n; ++i)
    if (fr.depth_solid[i] > 1e-6 && fr.depth_fluid[i] > 1e-6)
      slip = fmax(slip, fabs(fr.velocity_solid_x[i] - fr.velocity_fluid_x[i]));
  output_diag d;
  fv_diag(s.fv, &d);
  print_message("strong drag h_L = %g, h_R = %g at 1 s: h_L* %.5f (exact %.6f, %+.2e), h_R* %.5f (exact %.6f, "
                "%+.2e), u* %.5f / %.5f (exact %.6f), max slip %.1e m/s, mass error %.1e\n",
                hl, hr, hL, hls, (hL - hls) / hls, hR, hrs, (hR - hrs) / hrs, uL, uR, us, slip,
                d.mass_error);
  /* REFERENCES.md 4 asks for 1 %; measured about 1e-5 at dx = 2 cm */
  assert_close(hL, hls, 1e-3, 0.0);
  assert_close(hR, hrs, 1e-3, 0.0);
  assert_close(uL, us, 1e-3, 0.0);
  assert_close(uR, us, 1e-3, 0.0);
  assert_true(slip < 1e-6);
  assert_true(fabs(d.mass_error) < 1e-13);
  sim_close(&s);
}

static void t_two_phase_strong_drag(void **state)
{
  (void)state;
  /* left shock -3.25445 m/s, contact u* = -0.161448, right rarefaction 2.88992 .. 3.13209 m/s */
  const double wa[4] = {-2.8, -0.6, 0.3, 2.5};
  riemann(1.0, 1.0, wa, 1.052198, 0.949118, -0.161448);
  /* left rarefaction -4.42945 .. -2.76745 m/s, contact u* = 1.108, right shock 4.01605 m/s */
  const double wb[4] = {-2.4, 0.7, 1.5, 3.6};
  riemann(2.0, 1.0, wb, 1.530998, 1.381012, 1.108000);
}

/* Zero drag, the solid held by friction (tan(phi) = 19, seed 000's limit case): the water runs off a
 * uniform solid layer as the Ritter dam break; the solid does not move at all. */
static double two_phase_ritter_l1(int nx)
{
  char text[1024];
  snprintf(text, sizeof text,
           "[terrain]\ntype = plane\nslope_deg = 0\nnx = %d\nny = 1\ndx = %.17g\nboundary = wall\n"
           "[release]\ntype = box\nx_min = -1\nx_max = 20\ny_min = -1\ny_max = 1e6\ndepth = 1\n"
           "[material]\nrho_s = 2000\nrho_w = 1000\n[rheology]\nlaw = coulomb\ntan_phi = 19\n"
           "[solver]\nphases = 2\nslope_correction = false\nh_dry = 1e-10\nt_end = 6\n",
           nx, 10.0 / nx);
  sim s;
  sim_open(&s, text);
  s.r.porosity_cell = malloc((size_t)nx * sizeof(double));
  const double hs = 0.01;
  for (ptrdiff_t i = 0; i < nx; ++i) {
    double hw = ro_grid_xc(&s.t.grid, i) < 5.0 ? 0.005 : 0.0;
    s.r.depth[i] = hs + hw;
    s.r.porosity_cell[i] = hw / (hs + hw);
  }
  sim_start(&s);
  sim_run(&s, 6.0);
  output_frame fr;
  fv_frame(s.fv, &fr);
  double err = 0.0, dx = 10.0 / nx, ds = 0.0, us = 0.0;
  for (ptrdiff_t i = 0; i < nx; ++i) {
    double h, u;
    exact_ritter((i + 0.5) * dx, 6.0, 5.0, 0.005, G, &h, &u);
    err += fabs(fr.depth_fluid[i] - h) * dx;
    ds = fmax(ds, fabs(fr.depth_solid[i] - hs));
    us = fmax(us, fabs(fr.velocity_solid_x[i]));
  }
  err /= 10.0;
  print_message("zero drag, solid held, nx %d: water L1 error %.3e m against Ritter; solid: max |h_s - h_s0| "
                "%.1e m, max |u_s| %.1e m/s\n", nx, err, ds, us);
  assert_true(ds < 1e-15 && us == 0.0);
  sim_close(&s);
  return err;
}

static void t_two_phase_ritter(void **state)
{
  (void)state;
  const double n[3] = {100, 200, 400};
  double e[3];
  for (int k = 0; k < 3; ++k) e[k] = two_phase_ritter_l1((int)n[k]);
  double p = fit_order(n, e, 3);
  print_message("zero drag: observed order %.3f (the wave-speed bound of the coupled system uses the total "
                "depth, so the water is resolved with more diffusion than alone)\n", p);
  assert_true(e[1] < 2.0e-5); /* one-phase solver: 8.2e-6 */
  assert_true(p > 0.8);
}

static const char *saturated_case =
    "[terrain]\ntype = plane\nslope_deg = %g\nnx = 200\nny = 3\ndx = 1\nz0 = 100\nboundary = open\n"
    "[release]\ntype = box\nx_min = -1\nx_max = 1e6\ny_min = -1\ny_max = 1e6\ndepth = 2\nporosity = 0.4\n"
    "[material]\nrho_s = 2000\nrho_w = 1000\n[rheology]\nlaw = coulomb\ntan_phi = 1\n"
    "[drag]\nlaw = darcy\nconductivity = 1e-3\n[solver]\nphases = 2\n";

/* A saturated mass on a slope below its drained effective friction angle (tan = 0.375 here,
 * REFERENCES.md 2) stays at rest while its water seeps downhill at the Darcy velocity
 * k sin(theta) cos(theta) / n; above that angle it moves. */
static void t_two_phase_saturated_slope(void **state)
{
  (void)state;
  char text[1024];
  const double th = 15.0 * M_PI / 180.0;
  snprintf(text, sizeof text, saturated_case, 15.0);
  sim s;
  sim_open(&s, text);
  sim_start(&s);
  sim_run(&s, 20.0);
  output_frame fr;
  fv_frame(s.fv, &fr);
  double ds = 0.0, us = 0.0;
  for (ptrdiff_t k = 0; k < 600; ++k) {
    ds = fmax(ds, fabs(fr.depth_solid[k] - 1.2));
    us = fmax(us, hypot(fr.velocity_solid_x[k], fr.velocity_solid_y[k]));
  }
  double uw = fr.velocity_fluid_x[200 + 100], ue = 1e-3 * sin(th) * cos(th) / 0.4;
  print_message("saturated mass on 15 deg (drained friction 20.6 deg): solid max |dh_s| %.1e m, max |u_s| "
                "%.1e m/s; seepage %.4e m/s (Darcy %.4e, %+.1e)\n", ds, us, uw, ue, (uw - ue) / ue);
  assert_true(ds == 0.0 && us == 0.0);
  assert_close(uw, ue, 1e-3, 0.0);
  sim_close(&s);

  snprintf(text, sizeof text, saturated_case, 25.0);
  sim_open(&s, text);
  sim_start(&s);
  sim_run(&s, 2.0);
  fv_frame(s.fv, &fr);
  print_message("on 25 deg: solid speed %.3f m/s at 2 s\n", fr.velocity_solid_x[300]);
  assert_true(fr.velocity_solid_x[300] > 0.5);
  sim_close(&s);
}

/* Both phases' masses to round-off over a long two-phase run with wet/dry fronts and drag. */
static void t_two_phase_conservation(void **state)
{
  (void)state;
  sim s;
  sim_open(&s, "[terrain]\ntype = plane_flat\nslope_deg = 25\nslope_length = 60\nnx = 150\nny = 60\n"
               "dx = 1\nz0 = 50\nboundary = wall\n"
               "[release]\ntype = ellipse\nxc = 15\nyc = 30\nrx = 10\nry = 8\ndepth = 3\nporosity = 0.5\n"
               "pore_pressure = 0.5\n[material]\nrho_s = 2000\nrho_w = 1000\n"
               "[rheology]\nlaw = voellmy\ntan_phi = 0.4\nxi = 400\n"
               "[drag]\nlaw = anderson\nv_t = 1e-2\nm = 1\n[solver]\nphases = 2\n");
  sim_start(&s);
  double vs0 = fv_phase_volume(s.fv, 0), vw0 = fv_phase_volume(s.fv, 1);
  sim_run(&s, 30.0);
  double vs = fv_phase_volume(s.fv, 0), vw = fv_phase_volume(s.fv, 1);
  output_diag d;
  fv_diag(s.fv, &d);
  print_message("two phases, 30 s, %ld steps: solid %.3e, water %.3e relative mass change; front %.1f m\n",
                fv_steps(s.fv), (vs - vs0) / vs0, (vw - vw0) / vw0, d.front_position);
  assert_true(fabs(vs - vs0) < 1e-13 * vs0);
  assert_true(fabs(vw - vw0) < 1e-13 * vw0);
  assert_true(fabs(d.mass_error) < 1e-13);
  assert_true(d.front_position > 40.0); /* it did move */
  sim_close(&s);
}

/* ------------------------------------------------------------------ consolidation */

/* A uniform layer at rest with an initial excess pore pressure consolidates by the single cosine mode
 * (seed 001 Eqs. 23-25): dp_b = dp_b0 exp(-beta t), beta = c_v pi^2 / (4 h^2), in every cell; one phase
 * with a given c_v, two phases with c_v = k_v k_w from the Darcy permeability (seed 001 Eqs. 7-8). */
static void consolidating_layer(int phases, const char *extra, double cv, double t_end)
{
  char text[1024];
  snprintf(text, sizeof text,
           "[terrain]\ntype = plane\nslope_deg = 0\nnx = 20\nny = 10\ndx = 1\nboundary = wall\n"
           "[release]\ntype = box\nx_min = -1\nx_max = 100\ny_min = -1\ny_max = 100\ndepth = 2\n"
           "porosity = 0.4\npore_pressure = 0.8\n[material]\nrho_s = 2000\nrho_w = 1000\n"
           "[rheology]\nlaw = coulomb\ntan_phi = 0.5\n[consolidation]\nmodel = cosine\n"
           "[solver]\nphases = %d\ndt_max = 0.05\n%s",
           phases, extra);
  sim s;
  sim_open(&s, text);
  sim_start(&s);
  sim_run(&s, t_end);
  output_frame fr;
  fv_frame(s.fv, &fr);
  const double p0 = 0.8 * 0.6 * 1000.0 * G * 2.0; /* P (1 - n)(rho_s - rho_w) g h */
  const double beta = cv * M_PI * M_PI / 16.0, pe = p0 * exp(-beta * t_end);
  double worst = 0.0;
  for (ptrdiff_t k = 0; k < 200; ++k) worst = fmax(worst, fabs(fr.pore_pressure_base[k] - pe));
  print_message("consolidating layer, %d phase(s), c_v = %.4g m^2/s: p_b %.6g Pa after %.3g s (exact %.6g, "
                "max error %.1e relative)\n", phases, cv, fr.pore_pressure_base[105], t_end, pe, worst / pe);
  assert_true(worst < 1e-10 * pe);
  sim_close(&s);
}

/* FD columns (seed 001 Eq. 26) in every cell, started in the first mode cos(pi zeta / 2): at rest the
 * mode decays as the single cosine mode does, to the column's discretisation error; over a drainage
 * screen the base is drained and the basal excess pressure is zero. */
static void t_consolidation_fd(void **state)
{
  (void)state;
  const char *integ[2] = {"ftcs", "cvode"};
  for (int q = 0; q < 2; ++q) {
    char extra[256];
    snprintf(extra, sizeof extra, "[consolidation]\nmodel = fd\ncv = 0.01\nnz = 41\nintegrator = %s\n"
             "rtol = 1e-8\natol = 1e-6\n", integ[q]);
    char text[1024];
    snprintf(text, sizeof text,
             "[terrain]\ntype = plane\nslope_deg = 0\nnx = 20\nny = 10\ndx = 1\nboundary = wall\n"
             "[release]\ntype = box\nx_min = -1\nx_max = 100\ny_min = -1\ny_max = 100\ndepth = 2\n"
             "porosity = 0.4\npore_pressure = 0.8\n[material]\nrho_s = 2000\nrho_w = 1000\n"
             "[rheology]\nlaw = coulomb\ntan_phi = 0.5\n[screens]\nrectangles = 0 5 0 10\n"
             "[solver]\ndt_max = 0.5\n%s", extra);
    sim s;
    sim_open(&s, text);
    sim_start(&s);
    sim_run(&s, 100.0);
    output_frame fr;
    fv_frame(s.fv, &fr);
    const double p0 = 0.8 * 0.6 * 1000.0 * G * 2.0, pe = p0 * exp(-0.01 * M_PI * M_PI / 16.0 * 100.0);
    double worst = 0.0, screen = 0.0;
    for (ptrdiff_t j = 0; j < 10; ++j)
      for (ptrdiff_t i = 0; i < 20; ++i) {
        double pb = fr.pore_pressure_base[j * 20 + i];
        if (i < 5) screen = fmax(screen, fabs(pb));
        else if (i >= 7) worst = fmax(worst, fabs(pb - pe)); /* away from the screen's edge */
      }
    print_message("fd columns (%s, nz 41): p_b %.6g Pa after 100 s (first mode %.6g, max error %.1e "
                  "relative); on the screen max |p_b| = %.1e Pa\n", integ[q], fr.pore_pressure_base[15],
                  pe, worst / pe, screen);
    assert_true(worst < 1e-3 * pe);
    assert_true(screen == 0.0);
    sim_close(&s);
  }
}

static void t_consolidation_cosine(void **state)
{
  (void)state;
  consolidating_layer(1, "[consolidation]\ncv = 0.01\n", 0.01, 100.0);
  /* c_v = k_v kbar / (rho_w g): 8e8 Pa x 1e-4 m/s / (1000 x 9.81) */
  consolidating_layer(2, "[drag]\nlaw = darcy\nconductivity = 1e-4\n[consolidation]\nk_v = 8e8\n",
                      8e8 * 1e-4 / (1000.0 * G), 0.5);
}

/* A nearly liquefied mass (P = 0.9) spreading down a 25 degree plane onto the flat with FD columns: the
 * basal excess pore pressure never exceeds the effective overburden (1 - n)(rho_s - rho_w) g H cos^2
 * (seed 001 Eq. 5 with sigma' >= 0; bounded here by cos = 1), although columns of different thickness
 * are mixed at every face (consol_liquefaction_cap) and the spreading front thins. */
static void t_liquefaction_bound(void **state)
{
  (void)state;
  const char *text =
      "[terrain]\ntype = plane_flat\nslope_deg = 25\nslope_length = 40\nnx = 100\nny = 40\ndx = 1\n"
      "z0 = 30\nboundary = wall\n"
      "[release]\ntype = ellipse\nxc = 12\nyc = 20\nrx = 8\nry = 6\ndepth = 3\nporosity = 0.4\n"
      "pore_pressure = 0.9\n[material]\nrho_s = 2000\nrho_w = 1000\n"
      "[rheology]\nlaw = coulomb\ntan_phi = 0.5\n"
      "[consolidation]\nmodel = fd\ncv = 1e-4\nnz = 11\n";
  sim s;
  sim_open(&s, text);
  sim_start(&s);
  double worst = 0.0;
  for (int f = 1; f <= 10; ++f) {
    sim_run(&s, (double)f);
    output_frame fr;
    fv_frame(s.fv, &fr);
    for (ptrdiff_t k = 0; k < 100 * 40; ++k)
      if (fr.depth[k] > 1e-3)
        worst = fmax(worst, fr.pore_pressure_base[k] / (0.6 * 1000.0 * G * fr.depth[k]));
  }
  output_diag d;
  fv_diag(s.fv, &d);
  print_message("liquefaction bound: largest p_b / (rho'_d g H) over 10 s %.6f, mass error %.1e"
                "\n", worst, d.mass_error);
  assert_true(worst <= 1.0 + 1e-12);
  assert_true(worst > 0.5); /* the pressure is there and near the bound */
  sim_close(&s);
}

/* ------------------------------------------------------------------ conservation, threads */

static const char *spread_case =
    "[terrain]\ntype = plane_flat\nslope_deg = 25\nslope_length = 60\nnx = 150\nny = 60\ndx = 1\n"
    "z0 = 50\nboundary = %s\n"
    "[release]\ntype = ellipse\nxc = 15\nyc = 30\nrx = 10\nry = 8\ndepth = 3\npore_pressure = 0.5\n"
    "[rheology]\nlaw = voellmy\ntan_phi = 0.2\nxi = 400\n";

static void t_mass_conservation(void **state)
{
  (void)state;
  char text[1024];
  snprintf(text, sizeof text, spread_case, "wall");
  sim s;
  sim_open(&s, text);
  sim_start(&s);
  sim_run(&s, 40.0);
  output_diag d;
  fv_diag(s.fv, &d);
  print_message("walls: volume %.10f m^3 after %ld steps, relative mass error %.3e\n", d.volume,
                fv_steps(s.fv), d.mass_error);
  assert_true(fabs(d.mass_error) < 1e-13);
  sim_close(&s);

  /* open boundaries: what leaves is booked as outflow */
  snprintf(text, sizeof text, spread_case, "open");
  sim_open(&s, text);
  s.c.rheology.tan_phi = 0.05;
  sim_start(&s);
  sim_run(&s, 40.0);
  fv_diag(s.fv, &d);
  print_message("open: volume %.6f of %.6f m^3 left, relative mass error %.3e\n", d.volume,
                s.r.volume, d.mass_error);
  assert_true(d.volume < 0.9 * s.r.volume); /* mass did leave */
  assert_true(fabs(d.mass_error) < 1e-13);
  sim_close(&s);
}

static void t_thread_independence(void **state)
{
  (void)state;
#ifdef _OPENMP
  char text[1024];
  snprintf(text, sizeof text, spread_case, "wall");
  double *res[2] = {NULL, NULL};
  ptrdiff_t n = 0;
  for (int q = 0; q < 2; ++q) {
    omp_set_num_threads(q + 1);
    sim s;
    sim_open(&s, text);
    sim_start(&s);
    sim_run(&s, 10.0);
    output_frame fr;
    fv_frame(s.fv, &fr);
    n = ro_grid_size(&s.t.grid);
    res[q] = malloc(3 * (size_t)n * sizeof(double));
    memcpy(res[q], fr.depth, (size_t)n * sizeof(double));
    memcpy(res[q] + n, fr.velocity_x, (size_t)n * sizeof(double));
    memcpy(res[q] + 2 * n, fr.velocity_y, (size_t)n * sizeof(double));
    sim_close(&s);
  }
  assert_int_equal(memcmp(res[0], res[1], 3 * (size_t)n * sizeof(double)), 0);
  free(res[0]);
  free(res[1]);
  omp_set_num_threads(2);
#else
  skip();
#endif
}

int main(void)
{
  ro_test_fp_traps(0);
  if (getenv("RO_TEST_ONLY")) cmocka_set_test_filter(getenv("RO_TEST_ONLY")); /* docs/hacking.md */
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(t_stoker_constants),
      cmocka_unit_test(t_ritter),
      cmocka_unit_test(t_stoker),
      cmocka_unit_test(t_dambreak_rusanov),
      cmocka_unit_test(t_lake_immersed),
      cmocka_unit_test(t_lake_emerged),
      cmocka_unit_test(t_lake_bowl_slope_correction),
      cmocka_unit_test(t_static_mass),
      cmocka_unit_test(t_voellmy_slab),
      cmocka_unit_test(t_erosion_slab),
      cmocka_unit_test(t_incline_exact),
      cmocka_unit_test(t_mass_conservation),
      cmocka_unit_test(t_consolidation_cosine),
      cmocka_unit_test(t_consolidation_fd),
      cmocka_unit_test(t_liquefaction_bound),
      cmocka_unit_test(t_two_phase_strong_drag),
      cmocka_unit_test(t_two_phase_ritter),
      cmocka_unit_test(t_two_phase_saturated_slope),
      cmocka_unit_test(t_two_phase_conservation),
      cmocka_unit_test(t_thread_independence),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
