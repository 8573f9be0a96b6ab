/* stiff.h -- the stiff point sources of both solvers over one (sub)step: drag between the phases and
 * the basal stress on the solid, solved together and implicitly, so the time step is set by the CFL
 * condition alone however strong the drag (V_T = 7e-6 m/s) or the friction.
 *
 * The backward-Euler system for a column of solid (mass per horizontal area m_s, horizontal velocity
 * v_s) and water (m_w, v_w), drag coefficient per horizontal area a' = C H (drag.h) and basal stress T
 * (rheology.h) over tau:
 *   m_s (v_s - v_s*) = tau [a' (v_w - v_s) - T(v_s)],   m_w (v_w - v_w*) = -tau a' (v_w - v_s)
 * reduces to the solid carrying the part mu = a m_w / (m_w + a), a = tau a', of the water: it moves with
 * momentum P = m_s v_s* + mu v_w* and mass M = m_s + mu under the basal stress (rheo_horizontal_factor
 * over tau: exact or implicit, stops and never reverses), and the water follows,
 * v_w = (m_w v_w* + a v_s) / (m_w + a). Without basal stress the mixture momentum is kept exactly.
 * Backward Euler (not the exact free relaxation of drag_relax) gives the right forced equilibrium:
 * with strong drag the water's velocity relative to a solid held at rest is the Darcy seepage velocity
 * (docs/numerics.md). One phase: m_w = 0. */
#ifndef RUNOUT_STIFF_H
#define RUNOUT_STIFF_H

#include "rheology.h"

typedef struct {
  double m_s, m_w;  /* masses per horizontal area of solid and water (kg/m^2); m_w = 0: no water */
  double c_h;       /* drag per horizontal area a' = C H (N s/m^3); 0: no drag */
  double zx, zy;    /* bed gradient */
  double cth;       /* cos(theta) of the bed */
  int project;      /* slope correction of the bed speed (rheo_bed_speed) */
} stiff_point;

/* Drag and the basal stress of law p at the basal point b (NULL or p->law == RHEO_NONE: no basal
 * stress) over tau on the horizontal velocities v_s and v_w (m/s, 2 components each), in place.
 * force_rest holds the solid at rest (static lock): the water then relaxes towards it. Returns 1 if
 * the solid ends at rest. */
int stiff_solve(const rheo_params *p, const rheo_point *b, const stiff_point *c, double tau, double v_s[2],
                double v_w[2], int force_rest);

#endif
