/* neighbours.c -- cell-linked list for the SPH neighbour search (see neighbours.h). */
#include <math.h>

#include "neighbours.h"

#include <stdlib.h>
#include <string.h>

ro_status sph_neigh_init(sph_neigh *nb, ptrdiff_t cap_nodes, ptrdiff_t cap_bins)
{
  memset(nb, 0, sizeof *nb);
  if (cap_nodes < 1) cap_nodes = 1;
  if (cap_bins < 1) cap_bins = 1;
  nb->cap_nodes = cap_nodes;
  nb->cap_bins = cap_bins;
  nb->start = calloc((size_t)cap_bins + 1, sizeof *nb->start);
  nb->id = malloc((size_t)cap_nodes * sizeof *nb->id);
  nb->key = malloc((size_t)cap_nodes * sizeof *nb->key);
  nb->x = malloc((size_t)cap_nodes * sizeof *nb->x);
  nb->y = malloc((size_t)cap_nodes * sizeof *nb->y);
  if (!nb->start || !nb->id || !nb->key || !nb->x || !nb->y) {
    sph_neigh_clean(nb);
    return ro_error(RO_ENOMEM, "sph: out of memory for the neighbour bins (%td nodes, %td bins)",
                    cap_nodes, cap_bins);
  }
  nb->nbx = nb->nby = 1;
  nb->size = nb->inv_size = 1.0;
  return RO_OK;
}

void sph_neigh_clean(sph_neigh *nb)
{
  if (!nb) return;
  free(nb->start);
  free(nb->id);
  free(nb->key);
  free(nb->x);
  free(nb->y);
  memset(nb, 0, sizeof *nb);
}

double sph_neigh_build(sph_neigh *nb, ptrdiff_t n, const ptrdiff_t *ids, const double *x,
                       const double *y, double size, double xlo, double ylo, double xhi, double yhi)
{
  double wx = xhi > xlo ? xhi - xlo : 0.0, wy = yhi > ylo ? yhi - ylo : 0.0;
  if (!(size > 0.0) || !isfinite(size)) size = fmax(fmax(wx, wy), 1.0);
  if (!isfinite(wx) || !isfinite(wy)) wx = wy = 0.0;
  /* enough bins for the box within the capacity */
  for (;;) {
    double fx = floor(wx / size) + 1.0, fy = floor(wy / size) + 1.0;
    if (fx * fy <= (double)nb->cap_bins) {
      nb->nbx = (ptrdiff_t)fx;
      nb->nby = (ptrdiff_t)fy;
      break;
    }
    size *= 1.25;
  }
  nb->size = size;
  nb->inv_size = 1.0 / size;
  nb->x0 = isfinite(xlo) ? xlo : 0.0;
  nb->y0 = isfinite(ylo) ? ylo : 0.0;
  nb->n = n;
  const ptrdiff_t nbins = nb->nbx * nb->nby;
  ptrdiff_t *restrict key = nb->key, *restrict start = nb->start;

#pragma omp parallel for schedule(static) if (n > 4096)
  for (ptrdiff_t k = 0; k < n; ++k) {
    ptrdiff_t i = ids[k];
    key[k] = sph_neigh_by(nb, y[i]) * nb->nbx + sph_neigh_bx(nb, x[i]);
  }
  /* counting sort: counts, exclusive prefix sums, stable scatter (start[] ends one bin ahead and
   * is shifted back) */
  memset(start, 0, ((size_t)nbins + 1) * sizeof *start);
  for (ptrdiff_t k = 0; k < n; ++k) start[key[k] + 1]++;
  for (ptrdiff_t b = 0; b < nbins; ++b) start[b + 1] += start[b];
  for (ptrdiff_t k = 0; k < n; ++k) {
    ptrdiff_t p = start[key[k]]++, i = ids[k];
    nb->id[p] = i;
    nb->x[p] = x[i];
    nb->y[p] = y[i];
  }
  for (ptrdiff_t b = nbins; b > 0; --b) start[b] = start[b - 1];
  start[0] = 0;
  return size;
}

ptrdiff_t sph_neigh_query(const sph_neigh *nb, double px, double py, double r, ptrdiff_t *out,
                          ptrdiff_t max)
{
  ptrdiff_t bx0, bx1, by0, by1, m = 0;
  const double r2 = r * r;
  sph_neigh_range(nb, px, py, r, &bx0, &bx1, &by0, &by1);
  for (ptrdiff_t by = by0; by <= by1; ++by)
    for (ptrdiff_t bx = bx0; bx <= bx1; ++bx) {
      ptrdiff_t b = by * nb->nbx + bx;
      for (ptrdiff_t p = nb->start[b]; p < nb->start[b + 1]; ++p) {
        double dx = nb->x[p] - px, dy = nb->y[p] - py;
        if (dx * dx + dy * dy < r2) {
          if (m < max) out[m] = p;
          ++m;
        }
      }
    }
  return m;
}
