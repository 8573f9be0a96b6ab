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
