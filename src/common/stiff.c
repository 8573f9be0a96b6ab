/* stiff.c -- drag and basal stress together, backward Euler (stiff.h). */
#include "stiff.h"

#include <math.h>

int stiff_solve(const rheo_params *p, const rheo_point *b, const stiff_point *c, double tau, double v_s[2],
                double v_w[2], int force_rest)
{
  const double ms = c->m_s, mw = c->m_w;
  const double a = mw > 0.0 && c->c_h > 0.0 ? tau * c->c_h : 0.0;
  const int locked = isinf(a); /* infinite drag: the phases move as one */
  const double mu = locked ? mw : (a > 0.0 ? a * mw / (mw + a) : 0.0);
  const double M = ms + mu;
  const double Px = ms * v_s[0] + mu * v_w[0], Py = ms * v_s[1] + mu * v_w[1];
  double fac = 1.0;
  if (force_rest)
    fac = 0.0;
  else if (b && p->law != RHEO_NONE)
    fac = rheo_horizontal_factor(p, b, Px / M, Py / M, c->zx, c->zy, c->project, M * c->cth, tau);
  v_s[0] = fac * Px / M;
  v_s[1] = fac * Py / M;
  if (locked) {
    v_w[0] = v_s[0];
    v_w[1] = v_s[1];
  } else if (mw > 0.0) {
    v_w[0] = (mw * v_w[0] + a * v_s[0]) / (mw + a);
    v_w[1] = (mw * v_w[1] + a * v_s[1]) / (mw + a);
  }
  return fac == 0.0;
}
