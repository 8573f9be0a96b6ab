/* rheology.h -- basal shear stress laws, point-wise and solver-independent.
 *
 * Each law gives the magnitude of the basal shear stress tau_b (Pa) opposing the motion, for a
 * slope-normal thickness h (m), a bed-tangent speed v (m/s) and a basal effective normal stress
 * sigma_eff (Pa; total normal stress minus basal pore pressure). The stress acts against the velocity.
 * rheo_implicit_speed() applies a law over a time step, exactly or implicitly: it can bring a flow to
 * rest in one step and never reverses it. Seed equations are cited at each law (docs/model.md). */
#ifndef RUNOUT_RHEOLOGY_H
#define RUNOUT_RHEOLOGY_H

#include "params.h"
#include "status.h"

/* Point state the laws see. */
typedef struct {
  double h;          /* slope-normal thickness (m) */
  double rho;        /* density of the sheared material (kg/m^3) */
  double sigma_eff;  /* basal effective normal stress (Pa), >= 0 */
  double g_n;        /* gravity component normal to the bed, g cos(theta) (m/s^2) */
} rheo_point;

/* Basal shear stress magnitude (Pa) at bed-tangent speed v >= 0. tau(0) is the yield stress
 * (the largest resisting stress a mass at rest can mobilise). */
double rheo_tau(const rheo_params *p, const rheo_point *s, double v);

/* Whether the law, with these parameters, has a yield stress that can hold a mass at rest
 * (Coulomb, Voellmy, Perzyna with tan_phi > 0; Bingham with tau_y > 0). */
int rheo_has_yield(const rheo_params *p);

/* Yield part only (the stress at v -> 0+). */
double rheo_tau_yield(const rheo_params *p, const rheo_point *s);

/* Speed after the basal stress alone has acted over dt on a mass m_area (kg/m^2, rho h) moving at
 * v_star: the solution of m_area dv/dt = -tau(v) from v_star, exact for Coulomb, Voellmy, Manning,
 * Newtonian and Perzyna with N = 1, and backward Euler (v = v_star - dt tau(v) / m_area) for
 * Bingham and Perzyna with N != 1. Returns 0 <= v_new <= v_star: the stress can bring the flow to
 * rest within the step and never reverses it; stable for any dt. */
double rheo_implicit_speed(const rheo_params *p, const rheo_point *s, double v_star, double dt,
                           double m_area);

/* The frame of the solvers (vertical depth, horizontal velocity; docs/model.md): the bed-tangent speed
 * of the horizontal velocity (U, V) on a bed of gradient (zx, zy), sqrt(U^2 + V^2 + (U zx + V zy)^2),
 * or |(U, V)| when project = 0 (no slope correction). */
double rheo_bed_speed(double U, double V, double zx, double zy, int project);

/* The factor (0..1) by which the basal stress of the point s scales the horizontal momentum of a
 * column over dt: its bed-tangent speed relaxed by rheo_implicit_speed, m_area being the mass per unit
 * bed area (mass per horizontal area times cos(theta)). 1 for a column at rest. Both solvers call
 * this, so the basal stress acts the same way in both. */
double rheo_horizontal_factor(const rheo_params *p, const rheo_point *s, double U, double V, double zx,
                              double zy, int project, double m_area, double dt);

/* Effective normal stress at the base of a layer of slope-normal thickness h with relative basal
 * excess pore pressure p_rel, for the mixture of grains rho_s and fluid rho_w with porosity n
 * (seed 001 Eq. 5): sigma' = (1 - p_rel) (1 - n) (rho_s - rho_w) g_n h. rho_w = 0 is a dry
 * material. Returns >= 0. */
double rheo_sigma_eff(double rho_s, double rho_w, double n, double g_n, double h, double p_rel);

/* Effective normal stress at the base of a layer over a permeable drainage screen: the total basal
 * pore pressure is zero there (seed 001, Fig. 11: the hydrostatic part cancels the excess), so the
 * whole weight is carried by the grains: sigma' = ((1 - n) rho_s + n rho_w) g_n h. */
double rheo_sigma_eff_screen(double rho_s, double rho_w, double n, double g_n, double h);

/* Check parameter ranges of the selected law; message names the key and the allowed range. */
ro_status rheo_check(const rheo_params *p);

/* Name of a law as written in case files. */
const char *rheo_name(rheo_kind k);

#endif
