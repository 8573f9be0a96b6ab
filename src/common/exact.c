/* exact.c -- exact solutions (see exact.h). */
#include "exact.h"

#include <math.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_roots.h>

void exact_ritter(double x, double t, double x0, double hl, double g, double *h, double *u)
{
  double cl = sqrt(g * hl);
  if (t <= 0.0) {
    *h = x <= x0 ? hl : 0.0;
    *u = 0.0;
    return;
  }
  double xi = (x - x0) / t;
  if (xi <= -cl) {
    *h = hl; *u = 0.0;
  } else if (xi < 2.0 * cl) {
    double a = 2.0 * cl - xi;
    *h = a * a / (9.0 * g);
    *u = 2.0 / 3.0 * (xi + cl);
  } else {
    *h = 0.0; *u = 0.0;
  }
}

typedef struct { double hl, hr, g; } exact__stoker_par;

static double exact__stoker_f(double c, void *vp)
{
  const exact__stoker_par *p = vp;
  double a = sqrt(p->g * p->hl) - c, b = c * c - p->g * p->hr;
  return -8.0 * p->g * p->hr * c * c * a * a + b * b * (c * c + p->g * p->hr);
}

ro_status exact_stoker_cm(double hl, double hr, double g, double *cm)
{
  if (!(hl > hr && hr > 0.0)) return ro_error(RO_EINPUT, "Stoker: need hl > hr > 0 (hl = %g, hr = %g)", hl, hr);
  exact__stoker_par par = {hl, hr, g};
  gsl_function F = {exact__stoker_f, &par};
  gsl_root_fsolver *s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
  if (!s) return ro_error(RO_ENOMEM, "Stoker: cannot allocate the root solver");
  /* The root lies strictly between the two celerities; f changes sign there. */
  double lo = sqrt(g * hr) * (1.0 + 1e-12), hi = sqrt(g * hl) * (1.0 - 1e-12);
  gsl_error_handler_t *old = gsl_set_error_handler_off();
  int st = gsl_root_fsolver_set(s, &F, lo, hi);
  for (int it = 0; st == GSL_SUCCESS && it < 200; ++it) {
    st = gsl_root_fsolver_iterate(s);
    if (st != GSL_SUCCESS) break;
    lo = gsl_root_fsolver_x_lower(s);
    hi = gsl_root_fsolver_x_upper(s);
    if (gsl_root_test_interval(lo, hi, 0.0, 1e-15) == GSL_SUCCESS) break;
  }
  gsl_set_error_handler(old);
  *cm = gsl_root_fsolver_root(s);
  gsl_root_fsolver_free(s);
  if (st != GSL_SUCCESS) return ro_error(RO_ESOLVER, "Stoker: root finding failed (%s)", gsl_strerror(st));
  return RO_OK;
}

void exact_stoker(double x, double t, double x0, double hl, double hr, double cm, double g, double *h,
                  double *u)
{
  double cl = sqrt(g * hl);
  double hm = cm * cm / g, um = 2.0 * (cl - cm);
  double sh = hm * um / (hm - hr); /* shock speed from mass conservation */
  if (t <= 0.0) {
    *h = x <= x0 ? hl : hr;
    *u = 0.0;
    return;
  }
  double xi = (x - x0) / t;
  if (xi <= -cl) {
    *h = hl; *u = 0.0;
  } else if (xi <= um - cm) {
    double a = 2.0 * cl - xi;
    *h = a * a / (9.0 * g);
    *u = 2.0 / 3.0 * (xi + cl);
  } else if (xi < sh) {
    *h = hm; *u = um;
  } else {
    *h = hr; *u = 0.0;
  }
}

void exact_voellmy_slab(double t, double theta, double mu, double xi, double h, double g, double *u,
                        double *s)
{
  double d = sin(theta) - mu * cos(theta);
  double a = g * d;
  double uinf = sqrt(xi * h * d);
  double tau = uinf / a;
  *u = uinf * tanh(t / tau);
  *s = uinf * tau * log(cosh(t / tau));
}

/* Granular dam break on a rough incline (Mangeney, Heinrich and Roche 2000, Pure Appl. Geophys.
 * 157:1081-1096): the bed-normal Savage-Hutter equations with Coulomb friction tan(delta) and K = 1,
 * while the flow moves downslope everywhere. With a = g (sin(theta) - cos(theta) tan(delta)) and
 * g' = g cos(theta), in the frame xi = s - s0 - a t^2 / 2 that moves with the constant acceleration
 * the equations are those of shallow water with gravity g', so the solution is Ritter's there and
 * the velocity is Ritter's plus a t. */
void exact_mangeney(double s, double t, double s0, double h0, double theta, double delta, double g, double *h,
                    double *u)
{
  const double a = g * (sin(theta) - cos(theta) * tan(delta)), gp = g * cos(theta);
  double w;
  exact_ritter(s - 0.5 * a * t * t, t, s0, h0, gp, h, &w);
  *u = *h > 0.0 || t <= 0.0 ? w + a * t : 0.0;
}

/* The spreading of the parabolic cap of the 1-D shallow-water equations with gravity g', h = A / L
 * (1 - xi^2 / L^2), u = xi L' / L, L'' = 2 g' A / L^2, from rest at L0: t(lambda) for lambda = L / L0
 * (the closed-form integral of dL / sqrt(4 g' A (1/L0 - 1/L))). */
static double exact__cap_time(double lambda, double L0, double A, double gp)
{
  return sqrt(L0 * L0 * L0 / (4.0 * gp * A)) * (sqrt(lambda * (lambda - 1.0)) + acosh(sqrt(lambda)));
}

void exact_cap(double s, double t, double sc, double hc, double L0, double theta, double delta, double g, double *h,
               double *u, double *L)
{
  const double a = g * (sin(theta) - cos(theta) * tan(delta)), gp = g * cos(theta), A = hc * L0;
  /* t(lambda) increases from 0 at lambda = 1: bracket and bisect to round-off */
  double lo = 1.0, hi = 2.0;
  while (exact__cap_time(hi, L0, A, gp) < t) hi *= 2.0;
  for (int k = 0; k < 200 && hi - lo > 1e-15 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (exact__cap_time(mid, L0, A, gp) < t) lo = mid;
    else hi = mid;
  }
  const double len = L0 * 0.5 * (lo + hi);
  const double xi = s - sc - 0.5 * a * t * t, r = xi / len;
  const double Ldot = len > L0 ? sqrt(4.0 * gp * A * (1.0 / L0 - 1.0 / len)) : 0.0;
  *L = len;
  *h = fabs(r) < 1.0 ? A / len * (1.0 - r * r) : 0.0;
  *u = fabs(r) < 1.0 ? a * t + xi * Ldot / len : 0.0;
}
