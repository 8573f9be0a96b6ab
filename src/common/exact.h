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

/* Granular dam break on a rough incline (Mangeney et al. 2000): the bed-normal (Savage-Hutter)
 * equations with Coulomb friction delta < theta, slope coordinate s along the bed, bed-normal depth h0
 * upslope of the dam at s0 (an unbounded reservoir), dry below; h bed-normal, u along the slope. */
void exact_mangeney(double s, double t, double s0, double h0, double theta, double delta, double g, double *h,
                    double *u);

/* Parabolic cap on a rough incline (Savage and Hutter 1989, the similarity solution with K = 1): at
 * t = 0 h = hc (1 - ((s - sc) / L0)^2), at rest; the cap spreads as h = hc L0 / L (1 - xi^2 / L^2)
 * about its centre, which moves with the acceleration a = g (sin(theta) - cos(theta) tan(delta)).
 * Valid while the whole cap moves downslope: a > 2 g cos(theta) hc / L0. h, u as exact_mangeney; *L
 * the half-length L(t). */
void exact_cap(double s, double t, double sc, double hc, double L0, double theta, double delta, double g, double *h,
               double *u, double *L);

#endif
