/* neighbours.h -- cell-linked list (bins) for the SPH neighbour search.
 *
 * Square bins of side `size` over a box; the nodes are sorted into them by a stable counting sort
 * into arrays allocated once (sph_neigh_init), so a rebuild never allocates. Entry p (0 <= p < n)
 * is node id[p] at (x[p], y[p]); the entries of bin (bx, by) are start[b] .. start[b + 1] - 1 with
 * b = by * nbx + bx, in the order the nodes were given. Positions outside the box go to the edge
 * bins: the clamped bin index is a contraction, so every point within distance r of (px, py) lies in
 * the bins at most ceil(r / size) away from the bin of (px, py) in each direction. */
#ifndef RUNOUT_SPH_NEIGHBOURS_H
#define RUNOUT_SPH_NEIGHBOURS_H

#include <math.h>
#include <stddef.h>

#include "status.h"

typedef struct {
  double x0, y0;          /* lower-left corner of bin (0, 0) (m) */
  double size, inv_size;  /* bin side (m) and its inverse */
  ptrdiff_t nbx, nby;     /* bins along x and y */
  ptrdiff_t cap_bins, cap_nodes;
  ptrdiff_t n;            /* entries */
  ptrdiff_t *start;       /* cap_bins + 1 */
  ptrdiff_t *id;          /* cap_nodes: node of each entry */
  ptrdiff_t *key;         /* cap_nodes: scratch, bin of each input node */
  double *x, *y;          /* cap_nodes: position of each entry */
} sph_neigh;

/* Allocate for at most cap_nodes nodes and cap_bins bins. */
ro_status sph_neigh_init(sph_neigh *nb, ptrdiff_t cap_nodes, ptrdiff_t cap_bins);
void sph_neigh_clean(sph_neigh *nb);

/* Sort the n nodes ids[0..n-1], at (x[ids[k]], y[ids[k]]), into bins of side at least `size` over
 * the box [xlo, xhi] x [ylo, yhi]; the side is enlarged when the box would need more bins than the
 * capacity. Returns the side used. Deterministic for any thread count. */
double sph_neigh_build(sph_neigh *nb, ptrdiff_t n, const ptrdiff_t *ids, const double *x,
                       const double *y, double size, double xlo, double ylo, double xhi, double yhi);

/* Bin coordinates of a point (clamped to the bin grid; NaN goes to bin 0). */
static inline ptrdiff_t sph_neigh_bx(const sph_neigh *nb, double x)
{
  double f = (x - nb->x0) * nb->inv_size;
  if (!(f >= 0.0)) return 0;
  if (f >= (double)(nb->nbx - 1)) return nb->nbx - 1;
  return (ptrdiff_t)f;
}

static inline ptrdiff_t sph_neigh_by(const sph_neigh *nb, double y)
{
  double f = (y - nb->y0) * nb->inv_size;
  if (!(f >= 0.0)) return 0;
  if (f >= (double)(nb->nby - 1)) return nb->nby - 1;
  return (ptrdiff_t)f;
}

/* Bins to scan around (px, py) for every entry within distance r: [*bx0, *bx1] x [*by0, *by1]. */
static inline void sph_neigh_range(const sph_neigh *nb, double px, double py, double r,
                                   ptrdiff_t *bx0, ptrdiff_t *bx1, ptrdiff_t *by0, ptrdiff_t *by1)
{
  ptrdiff_t k = (ptrdiff_t)ceil(r * nb->inv_size);
  if (k < 1) k = 1;
  ptrdiff_t bx = sph_neigh_bx(nb, px), by = sph_neigh_by(nb, py);
  *bx0 = bx - k < 0 ? 0 : bx - k;
  *bx1 = bx + k > nb->nbx - 1 ? nb->nbx - 1 : bx + k;
  *by0 = by - k < 0 ? 0 : by - k;
  *by1 = by + k > nb->nby - 1 ? nb->nby - 1 : by + k;
}

/* Entries p with |(x[p], y[p]) - (px, py)| < r, in bin order, into out[0..max-1]; returns how many
 * there are (which may exceed max). The solver's loops scan the same bins inline. */
ptrdiff_t sph_neigh_query(const sph_neigh *nb, double px, double py, double r, ptrdiff_t *out,
                          ptrdiff_t max);

#endif
