/* erosion.h -- bed entrainment (Hungr's law), point-wise and solver-independent.
 *
 * Hungr's law (cited in seed 003 Sect. 3.2, its Table 2 "erosion coefficient"): the bed is lowered at
 * the rate e_R = E_s h |v| (m/s), E_s = p->e_s (1/m). Within a step the eroded bed joins the flow at
 * rest: in the two-phase model (seed 000 and seed 001 Eq. 1) (1 - n_b) e_R goes to the solid and
 * n_b e_R to the water, n_b = p->bed_porosity; the -rho v n e_R terms of the momentum equations
 * (seed 000, seed 001 Eq. 2) leave the momentum of each phase unchanged, so its velocity falls by the
 * mass ratio. The caller owns the bed elevation z and the erodible depth left at each point (`left`,
 * initialised to p->max_depth or to a raster value) and lowers both by the returned thickness.
 *
 * Depth frame: h, the returned thickness and `left` are all in the caller's frame (the vertical
 * depth of the FV solver or the slope-normal thickness); speed is the bed-tangent speed. The growth
 * factor exp(E_s |v| dt) is the same in both frames. docs/drag-erosion.md has the details.
 *
 * Mass bookkeeping: the bulk volume eroded at a cell in a step is dz times its plan area
 * (vertical frame), of which (1 - n_b) dz is grain volume and n_b dz water; summed over cells and
 * steps it equals the growth of the flow volume sum(h) area to round-off. */
#ifndef RUNOUT_EROSION_H
#define RUNOUT_EROSION_H

#include "params.h"
#include "status.h"

/* Erosion rate e_R = E_s h |speed| (m/s of bed lowering); 0 for EROSION_NONE or h <= 0. */
double erosion_rate(const erosion_params *p, double h, double speed);

/* Bed thickness eroded over dt (m) under a flow of depth h moving at |speed|: E_s h |speed| dt,
 * limited by the erodible depth left: 0 <= dz <= left, and dz == left exactly when the limit is
 * reached. This is exact for the entrainment alone: the eroded material joins at rest with the
 * momentum h v conserved, so h |v| (and the rate) stays constant while the layer grows.
 * 0 for EROSION_NONE, h <= 0, speed = 0, E_s = 0, dt <= 0 or left <= 0. */
double erosion_depth(const erosion_params *p, double h, double speed, double dt, double left);

/* Split of an eroded thickness dz into the solid and water depth increments by the bed porosity:
 * *dh_s = (1 - n_b) dz, *dh_w = n_b dz. */
void erosion_split(const erosion_params *p, double dz, double *dh_s, double *dh_w);

/* Adds a layer dh >= 0 of material at rest to a phase (or the mixture) of depth *h moving at v, in
 * place: *h becomes *h + dh and v is scaled by h_old / h_new, so that the momentum h v (times the
 * phase density) is unchanged. A phase of depth 0 receives the layer at rest (v = 0). */
void erosion_entrain(double *h, double dh, double v[2]);

/* One-phase (mixture) erosion over dt: dz = erosion_depth(p, *h, speed, dt, *left), then
 * erosion_entrain(h, dz, v) and *left -= dz (0 exactly at the limit, never below).
 * Returns dz: lower the bed elevation by it. The mixture keeps its density: the bed is taken to have
 * the flow's porosity, bed_porosity is not used. speed: |v| on the bed (bed-tangent). */
double erosion_step1(const erosion_params *p, double dt, double speed, double *left, double *h,
                     double v[2]);

/* Two-phase erosion over dt: dz = erosion_depth(p, *h_s + *h_w, speed, dt, *left), split by the bed
 * porosity and entrained into each phase (erosion_entrain: each phase momentum unchanged),
 * *left -= dz. Returns dz. speed: the bed-tangent speed that drives the erosion (the solid
 * skeleton's, seed 003 Eqs. 1-2: see docs/drag-erosion.md). */
double erosion_step2(const erosion_params *p, double dt, double speed, double *left, double *h_s,
                     double *h_w, double v_s[2], double v_w[2]);

/* Check parameter ranges of the selected law (the case-file ranges of docs/case-file.md [erosion]);
 * the message names the key and the allowed range. */
ro_status erosion_check(const erosion_params *p);

/* Name of a law as written in case files. */
const char *erosion_name(erosion_kind k);

#endif
