/* release.h -- the initial mass: vertical depth per cell from a raster or a shape (box, ellipse,
 * parabolic cap), with its initial porosity and relative basal excess pore pressure. */
#ifndef RUNOUT_RELEASE_H
#define RUNOUT_RELEASE_H

#include "params.h"
#include "status.h"
#include "terrain.h"

typedef struct {
  double *depth;          /* initial vertical depth (m) per cell of the terrain grid; 0 on walls */
  double porosity;        /* initial porosity (-) */
  double *porosity_cell;  /* per-cell initial porosity (-), or NULL for the uniform `porosity` */
  double pore_pressure;   /* initial relative basal excess pore pressure (-) */
  double volume;          /* total initial volume (m^3) */
} release;

/* Build the release a case describes on the terrain's grid (reads the raster, if any). */
ro_status release_build(release *r, const ro_case *c, const terrain *t);

/* Free what the release owns. */
void release_clean(release *r);

#endif
