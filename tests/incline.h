/* incline.h -- what the FV and SPH tests of granular flow on a rough incline share (docs/model.md
 * "Frames"): the case, and the measures against the exact solutions of the bed-normal
 * (Savage-Hutter) equations, theta = 35 deg, Coulomb delta = 20 deg, dry material, distance s along
 * the bed and bed-normal thickness h: the dam break of Mangeney et al. (2000), reservoir s in [8, 24]
 * at t = 2 s, and the parabolic cap of Savage and Hutter (1989), centre 15, half-length 10, peak 1 m
 * at t = 3 s. The grid is horizontal: x = s cos(theta), H = h / cos(theta); 48 m of slope, walls. */
#ifndef RUNOUT_TEST_INCLINE_H
#define RUNOUT_TEST_INCLINE_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "exact.h"

#define INC_G 9.81
#define INC_THETA (35.0 * M_PI / 180.0)
#define INC_DELTA (20.0 * M_PI / 180.0)
#define INC_LEN 48.0

typedef struct {
  double l1;        /* L1 error of h (m^2) over s >= 20 (dam break: clear of the reservoir's back) */
  double l1_smooth; /* cap: over |xi| < 0.8 L, away from its fronts */
  double front, front_exact; /* largest s where h = 1 % of the initial peak (linear between centres) */
  double peak, peak_exact;
} incline_result;

static inline double incline_t_end(int cap) { return cap ? 3.0 : 2.0; }

/* Where the front's advance is measured from: the dam, the cap's initial front. */
static inline double incline_s_ref(int cap) { return cap ? 25.0 : 24.0; }

static inline void incline_case(char *text, size_t size, int cap, int nx, int ny, const char *method,
                                const char *frame)
{
  const double ct = cos(INC_THETA), dx = INC_LEN * ct / nx;
  char rel[256];
  if (cap)
    snprintf(rel, sizeof rel, "type = cap\nxc = %.17g\nrx = %.17g\nyc = 0\nry = 1e9\ndepth = 1\n", 15.0 * ct, 10.0 * ct);
  else snprintf(rel, sizeof rel, "type = box\nx_min = %.17g\nx_max = %.17g\ny_min = -1\ny_max = 1e6\ndepth = 1\n", 8.0 * ct, 24.0 * ct);
  snprintf(text, size,
           "[terrain]\ntype = plane\nslope_deg = 35\nnx = %d\nny = %d\ndx = %.17g\nz0 = 40\nboundary = wall\n"
           "[release]\n%sdepth_normal = yes\nporosity = 0\n[material]\nrho_s = 2000\nrho_w = 0\n"
           "[rheology]\nlaw = coulomb\ntan_phi = %.17g\n[solver]\nmethod = %s\nframe = %s\nh_dry = 1e-8\n",
           nx, ny, dx, rel, tan(INC_DELTA), method, frame);
}

/* The measures of the vertical depths H[0..nx) of one grid row at t_end. */
static inline incline_result incline_measure(int cap, int nx, const double *H)
{
  const double ct = cos(INC_THETA), ds = INC_LEN / nx, t = incline_t_end(cap);
  const double a = INC_G * (sin(INC_THETA) - ct * tan(INC_DELTA)), gp = INC_G * ct;
  incline_result res = {0};
  double hprev = 0.0, L = 0.0, hh, u;
  if (cap) exact_cap(0.0, t, 15.0, 1.0, 10.0, INC_THETA, INC_DELTA, INC_G, &hh, &u, &L);
  const double centre = 15.0 + 0.5 * a * t * t;
  for (int i = 0; i < nx; ++i) {
    const double s = (i + 0.5) * ds, h = H[i] * ct;
    double he;
    if (cap) exact_cap(s, t, 15.0, 1.0, 10.0, INC_THETA, INC_DELTA, INC_G, &he, &u, &hh);
    else exact_mangeney(s, t, 24.0, 1.0, INC_THETA, INC_DELTA, INC_G, &he, &u);
    if (cap || s >= 20.0) res.l1 += fabs(h - he) * ds;
    if (cap && fabs(s - centre) < 0.8 * L) res.l1_smooth += fabs(h - he) * ds;
    if (h > res.peak) res.peak = h;
    if (i > 0 && hprev > 0.01 && h <= 0.01) res.front = s - ds + (hprev - 0.01) / (hprev - h) * ds;
    hprev = h;
  }
  if (cap) {
    res.peak_exact = 10.0 / L;
    res.front_exact = centre + L * sqrt(1.0 - 0.01 * L / 10.0);
  } else {
    res.peak_exact = 1.0;
    /* h = (2 c0 - xi / t)^2 / (9 g') = 0.01: xi = t (2 c0 - 0.3 sqrt(g')) */
    res.front_exact = 24.0 + 0.5 * a * t * t + t * (2.0 * sqrt(gp) - 0.3 * sqrt(gp));
  }
  return res;
}

static inline void incline_print(const char *what, int cap, int nx, const incline_result *r)
{
  const double s_ref = incline_s_ref(cap);
  print_message("%s %s nx = %3d: L1 %.4e m, front %.3f m (exact %.3f, %+.2f %% of the advance), peak %.4f m "
                "(exact %.4f, %+.2f %%)\n", cap ? "cap" : "dam break", what, nx, r->l1, r->front, r->front_exact,
                100 * (r->front - r->front_exact) / (r->front_exact - s_ref), r->peak, r->peak_exact,
                100 * (r->peak - r->peak_exact) / r->peak_exact);
}

#endif
