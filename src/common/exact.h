/* exact.h -- exact solutions used by the verification tests and the benchmarks
 * (REFERENCES.md; SWASHES, Delestre et al. 2013). Lengths in m, times in s. */
#ifndef RUNOUT_EXACT_H
#define RUNOUT_EXACT_H

#include "status.h"

/* Ritter dry-bed dam break: dam at x0, depth hl on the left, dry right (SWASHES 4.1.2). */
void exact_ritter(double x, double t, double x0, double hl, double g, double *h, double *u);

/* Stoker wet-bed dam break (SWASHES 4.1.1). exact_stoker_cm solves the middle-state celerity c_m of
 * -8 g hr c^2 (sqrt(g hl) - c)^2 + (c^2 - g hr)^2 (c^2 + g hr) = 0 on (sqrt(g hr), sqrt(g hl)). */
ro_status exact_stoker_cm(double hl, double hr, double g, double *cm);
void exact_stoker(double x, double t, double x0, double hl, double hr, double cm, double g, double *h,
                  double *u);

/* Voellmy slab of slope-normal thickness h on an infinite slope theta (rad), from rest
 * (REFERENCES.md 2): speed u(t) and distance s(t) along the slope. Requires tan(theta) > mu. */
void exact_voellmy_slab(double t, double theta, double mu, double xi, double h, double g, double *u,
                        double *s);

#endif
