/* sph.c -- depth-integrated SPH node-set solver (see sph.h and docs/sph.md).
 *
 * Nodes carry a fictitious volume m (m^3), a position (x, y), the horizontal depth-averaged
 * velocity (u, v) and the relative basal excess pore pressure P. Their vertical depth is the kernel
 * sum H_I = sum_J m_J W(x_I - x_J, l_I) and the smoothing length follows it, l_I = kappa
 * sqrt(m_I / H_I), updated once per step (one Newton step) from the depth of the previous step. The
 * bed at a node is the bilinear interpolation of the cell elevations (terrain_sample: elevation and
 * curvature) and of the central-difference cell gradients (as fv.c). The momentum equation is the
 * one of docs/model.md in Lagrangian form,
 *   dv/dt = -g_c grad(H) - g_c grad(z_b) - T / (rho H),
 * with the pressure gradient in the symmetric form of seed 001 Eq. 14,
 *   -sum_J m_J (P_I / H_I^2 + P_J / H_J^2) gradW_IJ,  P = g_c H^2 / 2, so P / H^2 = g_c / 2,
 * gradW_IJ the mean of the kernel gradients with l_I and l_J (antisymmetric: momentum is conserved
 * pair by pair), plus (H_I / 2) grad(g_c) so that the sum is -g_c grad(H) also where g_c varies.
 * Time: basal stress over dt/2 (rheo_implicit_speed, with the deferred friction time of fv.c), RK4
 * over dt for the rest with the static friction lock in every stage, basal stress over dt/2. Walls
 * reflect nodes and act through mirror images in every kernel sum; open edges and open cells remove
 * nodes. Every loop over nodes or cells is a gather: each iteration writes only its own node or
 * cell, and every sum is taken in an order fixed by the node numbering, so the result does not
 * depend on the thread count. */
#include "sph.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kernel.h"
#include "neighbours.h"
#include "rheology.h"

#define SPH_G 9.81
/* A node speed above this is taken as a sign of instability (m/s). */
#define SPH_MAX_SPEED 1000.0
#define SPH_MAX_SPEED_TEXT "1000"
/* The smoothing length of a node never exceeds this multiple of its lattice value kappa * spacing
 * (a node that flies off alone would otherwise double its l every few steps). */
#define SPH_L_CAP 10.0
/* At most this many nodes may have a support larger than the bins; they are found through a list
 * that every gather scans (see sph__lengths). */
#define SPH_MAX_LARGE 16
/* Newton steps on l^2 H(l) = kappa^2 m at set-up (one per time step afterwards). */
#define SPH_INIT_ITERATIONS 6
/* |l^2 H - kappa^2 m| below this fraction of kappa^2 m counts as converged: l is kept as it is (so
 * that a mass at rest keeps its lengths, and its gridded depth, to the last bit). */
#define SPH_L_TOL 1e-12
/* The smoothing length changes by at most this factor (or its inverse) in one update. */
#define SPH_L_STEP 1.5
/* Bins are never smaller than this fraction of the lattice support 2 kappa spacing. */
#define SPH_BIN_FLOOR 0.25
/* Bins are this fraction of the support they serve (2 rings of bins around a node: fewer
 * candidates per pair than one ring of support-sized bins). */
#define SPH_BIN_RINGS 2

/* Loops over fewer active nodes than this run on one thread (the fork costs more than the work). */
#define SPH_OMP_MIN 1000

/* The gathers are inlined down to the kernel evaluator, so that each kernel table is a constant
 * there and its polynomial loops unroll. */
#define SPH__HOT static inline __attribute__((always_inline))

struct sph_solver {
  /* parameters */
  sph_kernel_kind kernel_kind;
  double kappa, spacing, cfl, dt_max, h_dry, h_front, u_stop;
  int slope_correction, has_yield;
  rheo_params rheo;
  double rho_s, rho_w, n, rho, wsub;
  /* terrain: private copy, mirror lines and cos(theta) per cell */
  terrain bed;
  double *wall_w, *wall_e, *wall_s, *wall_n; /* x (or y) of the nearest wall face on each side */
  double *cell_cth;
  double *cell_zx, *cell_zy;  /* central-difference bed gradient per cell (terrain_cell_gradient) */
  /* nodes (structure of arrays over the N nodes created; node k keeps number k) */
  ptrdiff_t N, n_act;
  ptrdiff_t *act;             /* active nodes in increasing order */
  unsigned char *active;
  ptrdiff_t *cell;            /* DEM cell of the node at the start of the step */
  double *x, *y, *u, *v;      /* state */
  double *m, *P, *l, *H;      /* volume, pore-pressure ratio, smoothing length, depth */
  double *dl;                 /* sum_J m_J (-G_IJ) r_IJ^2 of the last depth sum: d(l^2 H)/dl / l */
  double *gc, *zx, *zy, *cth; /* bed at the node */
  double *tdef;               /* friction time deferred to the second half-step (s) */
  double *x0, *y0, *u0, *v0;  /* start of the step */
  double *xs, *ys, *us, *vs;  /* RK4 stage state */
  double *kx, *ky, *ku, *kv;  /* weighted sums of the stage derivatives */
  double *ax, *ay, *hs;       /* stage acceleration and depth */
  double *set, *out_pp;       /* node output: set number, basal pore pressure (Pa) */
  /* neighbour bins and per-entry (bin-ordered) node data */
  sph_neigh nb;
  double bin_floor, l_max;
  double bin_half;            /* supports up to 2 bin_half are found through the bins; nodes with a
                               * longer support are on the large-node list */
  double *em, *el, *eil, *eg, *ezx, *ezy, *egx, *egy, *ecth, *eS;
  ptrdiff_t n_large;
  ptrdiff_t large[SPH_MAX_LARGE], large_bx[SPH_MAX_LARGE], large_by[SPH_MAX_LARGE];
  /* gridded output */
  double *out_h, *out_u, *out_v, *out_p;
  ptrdiff_t gi0, gi1, gj0, gj1; /* cells gridded last time (empty when gi1 < gi0) */
  int grid_valid;
  /* bookkeeping */
  double t;
  long steps;
  double volume0, outflow, scale;
  double x_top, y_top;
  double node_steps, rhs_evals, pairs;
  long fallbacks;             /* reflections that had to put a node back (diagnostic) */
};

/* ---------------------------------------------------------------- small helpers */

static inline double sph__max(double a, double b) { return a > b ? a : b; }
static inline double sph__min(double a, double b) { return a < b ? a : b; }

/* r^2 inside the support 2 l: the one test that the gridding's two passes must share. */
static inline int sph__inside(double r2, double l) { return r2 < 4.0 * l * l; }

/* Column / row of the DEM cell holding coordinate x (or y); -1 or n outside (also for NaN). */
static inline ptrdiff_t sph__col(const ro_grid *g, double x)
{
  double f = floor((x - g->x0) / g->dx);
  if (!(f >= 0.0)) return -1;
  if (f >= (double)g->nx) return g->nx;
  return (ptrdiff_t)f;
}

static inline ptrdiff_t sph__row(const ro_grid *g, double y)
{
  double f = floor((y - g->y0) / g->dy);
  if (!(f >= 0.0)) return -1;
  if (f >= (double)g->ny) return g->ny;
  return (ptrdiff_t)f;
}

/* Kind of cell (i, j); outside the grid the kind of the outer boundary. */
static inline int sph__kind(const sph_solver *s, ptrdiff_t i, ptrdiff_t j)
{
  const ro_grid *g = &s->bed.grid;
  if (i < 0 || j < 0 || i >= g->nx || j >= g->ny)
    return s->bed.boundary == BOUNDARY_WALL ? TERRAIN_WALL : TERRAIN_OPEN;
  return s->bed.kind[j * g->nx + i];
}

/* Bilinear sample of a cell-centred field at (x, y), clamped to the grid (as terrain_sample). */
static inline double sph__bilinear(const ro_grid *g, const double *f, double x, double y)
{
  ptrdiff_t i = 0, j = 0;
  double fx = 0.0, fy = 0.0;
  if (g->nx > 1) {
    double q = (x - g->x0) / g->dx - 0.5;
    if (!(q > 0.0)) q = 0.0;
    if (q > (double)(g->nx - 1)) q = (double)(g->nx - 1);
    i = (ptrdiff_t)q;
    if (i > g->nx - 2) i = g->nx - 2;
    fx = q - (double)i;
  }
  if (g->ny > 1) {
    double q = (y - g->y0) / g->dy - 0.5;
    if (!(q > 0.0)) q = 0.0;
    if (q > (double)(g->ny - 1)) q = (double)(g->ny - 1);
    j = (ptrdiff_t)q;
    if (j > g->ny - 2) j = g->ny - 2;
    fy = q - (double)j;
  }
  ptrdiff_t i1 = g->nx > 1 ? i + 1 : i, j1 = g->ny > 1 ? j + 1 : j;
  double f00 = f[j * g->nx + i], f10 = f[j * g->nx + i1];
  double f01 = f[j1 * g->nx + i], f11 = f[j1 * g->nx + i1];
  return (1.0 - fy) * ((1.0 - fx) * f00 + fx * f10) + fy * ((1.0 - fx) * f01 + fx * f11);
}

/* Bed at a point: g_c, gradient, cos(theta), grad(g_c) (docs/model.md: g_c = g cos^2(theta) =
 * g / (1 + |grad z|^2) with the slope correction, g otherwise). The gradient is the bilinear
 * interpolation of the central-difference cell gradients: continuous, and equal to fv.c's gradient
 * at cell centres. (terrain_sample's own gradient, the slope of the bilinear interpolant, is
 * constant between cell-centre lines and one-sided on them, where the lattice nodes start: on a
 * bowl z = a r^2 it is off by a dx.) The curvature for grad(g_c) comes from terrain_sample. */
typedef struct {
  double gc, zx, zy, cth, gcx, gcy;
} sph__bedpt;

static inline sph__bedpt sph__bed_at(const sph_solver *s, double x, double y)
{
  sph__bedpt b;
  b.zx = sph__bilinear(&s->bed.grid, s->cell_zx, x, y);
  b.zy = sph__bilinear(&s->bed.grid, s->cell_zy, x, y);
  if (s->slope_correction) {
    terrain_point tp; /* the curvature, for grad(g_c) */
    terrain_sample(&s->bed, x, y, &tp);
    double q = 1.0 + b.zx * b.zx + b.zy * b.zy;
    b.gc = SPH_G / q;
    b.cth = 1.0 / sqrt(q);
    double c = -2.0 * SPH_G / (q * q);
    b.gcx = c * (b.zx * tp.kxx + b.zy * tp.kxy);
    b.gcy = c * (b.zx * tp.kxy + b.zy * tp.kyy);
  } else {
    b.gc = SPH_G;
    b.cth = 1.0;
    b.gcx = b.gcy = 0.0;
  }
  return b;
}

/* Bed-tangent speed for the horizontal velocity (U, V) on a bed of gradient (zx, zy) (rheology.h). */
static inline double sph__bed_speed(const sph_solver *s, double zx, double zy, double U, double V)
{
  return rheo_bed_speed(U, V, zx, zy, s->slope_correction);
}

/* Implicit basal stress over dt on the horizontal velocity (U, V) of a node of depth h with the
 * pore-pressure ratio p on a bed (zx, zy, cth): the factor (0..1) by which the velocity is scaled,
 * through rheo_horizontal_factor as in the FV solver. */
static inline double sph__friction_factor(const sph_solver *s, double h, double zx, double zy,
                                          double cth, double p, double U, double V, double dt)
{
  if (h <= s->h_dry) return 0.0;
  double hn = h * cth;
  rheo_point pt = {hn, s->rho, 0.0, SPH_G * cth};
  pt.sigma_eff = rheo_sigma_eff(s->rho_s, s->rho_w, s->n, pt.g_n, hn, p);
  return rheo_horizontal_factor(&s->rheo, &pt, U, V, zx, zy, s->slope_correction, s->rho * hn, dt);
}

/* ---------------------------------------------------------------- accessors */

double sph_time(const sph_solver *s) { return s->t; }
long sph_steps(const sph_solver *s) { return s->steps; }
double sph_density(const sph_solver *s) { return s->rho; }
ptrdiff_t sph_node_count(const sph_solver *s) { return s->n_act; }
ptrdiff_t sph_node_capacity(const sph_solver *s) { return s->N; }
double sph_spacing(const sph_solver *s) { return s->spacing; }
const double *sph_smoothing_lengths(const sph_solver *s) { return s->l; }
double sph_volume_scale(const sph_solver *s) { return s->scale; }
double sph_outflow(const sph_solver *s) { return s->outflow; }
double sph_node_steps(const sph_solver *s) { return s->node_steps; }
double sph_rhs_evals(const sph_solver *s) { return s->rhs_evals; }
double sph_pair_interactions(const sph_solver *s) { return s->pairs; }

static void sph__free_all(sph_solver *s)
{
  if (!s) return;
  double **arrs[] = {&s->wall_w, &s->wall_e, &s->wall_s, &s->wall_n, &s->cell_cth, &s->cell_zx,
                     &s->cell_zy, &s->x, &s->y, &s->u, &s->v, &s->m, &s->P, &s->l, &s->H, &s->dl,
                     &s->gc, &s->zx, &s->zy, &s->cth, &s->tdef, &s->x0, &s->y0, &s->u0, &s->v0,
                     &s->xs, &s->ys, &s->us, &s->vs, &s->kx, &s->ky, &s->ku, &s->kv, &s->ax, &s->ay,
                     &s->hs, &s->set, &s->out_pp, &s->em, &s->el, &s->eil, &s->eg, &s->ezx, &s->ezy,
                     &s->egx, &s->egy, &s->ecth, &s->eS, &s->out_h, &s->out_u, &s->out_v,
                     &s->out_p};
  for (size_t k = 0; k < sizeof arrs / sizeof arrs[0]; ++k) free(*arrs[k]);
  free(s->act);
  free(s->active);
  free(s->cell);
  free(s->bed.z);
  free(s->bed.kind);
  sph_neigh_clean(&s->nb);
  free(s);
}

void sph_free(sph_solver *s) { sph__free_all(s); }

/* ---------------------------------------------------------------- neighbours and kernel sums */

/* Smoothing lengths from the depth of the last kernel sum: l solves l^2 H(l) = kappa^2 m, i.e.
 * l = kappa sqrt(m / H). F(l) = l^2 H(l) - kappa^2 m is increasing in l (l^2 W(r, l) =
 * norm w(r / l) grows with l), so the root is unique; one Newton step per time step, from the
 * lengths and depths of the last sum, tracks it (F' = l sum_J m_J (-G_IJ) r_IJ^2). The plain update
 * l <- kappa sqrt(m / H(l)) has the same fixed point, but it oscillates with period two at the rim
 * of a mass, where the map's derivative is below -1. A step changes l by at most the factor
 * SPH_L_STEP, and l never exceeds its cap. Then the reach of the bins: the smallest threshold T
 * (from the mean l upwards in steps of 2^(1/4)) that at most SPH_MAX_LARGE nodes exceed, so that a
 * few nodes with a long support (an isolated front node) do not blow up the bins of all the
 * others; those few are the large-node list. */
static void sph__lengths(sph_solver *s)
{
  const double cap = SPH_L_CAP * s->kappa * s->spacing;
  double lmax = 0.0;
#pragma omp parallel for schedule(static) reduction(max : lmax) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    const double l0 = s->l[i], F = l0 * l0 * s->H[i] - s->kappa * s->kappa * s->m[i];
    const double D = l0 * s->dl[i];
    if (fabs(F) <= SPH_L_TOL * s->kappa * s->kappa * s->m[i]) {
      if (l0 > lmax) lmax = l0;
      continue;
    }
    double l = D > 0.0 ? l0 - F / D : (F < 0.0 ? SPH_L_STEP * l0 : l0 / SPH_L_STEP);
    if (!(l <= SPH_L_STEP * l0)) l = SPH_L_STEP * l0; /* also NaN */
    if (l < l0 / SPH_L_STEP) l = l0 / SPH_L_STEP;
    if (l > cap) l = cap;
    s->l[i] = l;
    if (l > lmax) lmax = l;
  }
  /* the mean serially, so that the bins do not depend on the thread count */
  double mean = 0.0;
  for (ptrdiff_t k = 0; k < s->n_act; ++k) mean += s->l[s->act[k]];
  mean = s->n_act > 0 ? mean / (double)s->n_act : lmax;
  enum { NT = 16 };
  long cnt[NT] = {0};
  double thr[NT];
  for (int q = 0; q < NT; ++q) thr[q] = mean * pow(2.0, 0.25 * q);
#pragma omp parallel for schedule(static) reduction(+ : cnt[:NT]) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    double l = s->l[s->act[k]];
    for (int q = 0; q < NT; ++q) cnt[q] += l > thr[q];
  }
  double T = lmax;
  for (int q = 0; q < NT; ++q)
    if (cnt[q] <= SPH_MAX_LARGE) {
      T = sph__min(thr[q], lmax);
      break;
    }
  s->l_max = lmax;
  s->bin_half = T;
}

/* Bin the active nodes at (X, Y), gather the per-entry node data (volume, smoothing length and the
 * bed at the entry's position) and list the nodes whose support exceeds the bins. */
static void sph__bin(sph_solver *s, const double *X, const double *Y)
{
  const ro_grid *g = &s->bed.grid;
  double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
#pragma omp parallel for schedule(static) reduction(min : xlo, ylo) reduction(max : xhi, yhi) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    if (X[i] < xlo) xlo = X[i];
    if (X[i] > xhi) xhi = X[i];
    if (Y[i] < ylo) ylo = Y[i];
    if (Y[i] > yhi) yhi = Y[i];
  }
  double size = sph__max(2.0 * s->bin_half / SPH_BIN_RINGS, s->bin_floor);
  /* the box of the bins stays within the grid and one bin around it */
  xlo = sph__max(xlo, g->x0 - size);
  ylo = sph__max(ylo, g->y0 - size);
  xhi = sph__min(xhi, g->x0 + (double)g->nx * g->dx + size);
  yhi = sph__min(yhi, g->y0 + (double)g->ny * g->dy + size);
  if (!(xlo <= xhi)) xlo = xhi = g->x0;
  if (!(ylo <= yhi)) ylo = yhi = g->y0;
  for (;;) {
    size = sph_neigh_build(&s->nb, s->n_act, s->act, X, Y, size, xlo, ylo, xhi, yhi);
    const sph_neigh *nb = &s->nb;
#pragma omp parallel for schedule(static) if (s->n_act > SPH_OMP_MIN)
    for (ptrdiff_t p = 0; p < nb->n; ++p) {
      ptrdiff_t i = nb->id[p];
      sph__bedpt b = sph__bed_at(s, nb->x[p], nb->y[p]);
      s->em[p] = s->m[i];
      s->el[p] = s->l[i];
      s->eil[p] = 1.0 / s->l[i];
      s->eg[p] = b.gc;
      s->ezx[p] = b.zx;
      s->ezy[p] = b.zy;
      s->ecth[p] = b.cth;
      s->egx[p] = b.gcx;
      s->egy[p] = b.gcy;
    }
    /* large-node list in entry order (deterministic) */
    s->n_large = 0;
    int overflow = 0;
    for (ptrdiff_t p = 0; p < nb->n; ++p)
      if (s->el[p] > s->bin_half) {
        if (s->n_large == SPH_MAX_LARGE) {
          overflow = 1;
          break;
        }
        s->large[s->n_large] = p;
        s->large_bx[s->n_large] = sph_neigh_bx(nb, nb->x[p]);
        s->large_by[s->n_large] = sph_neigh_by(nb, nb->y[p]);
        s->n_large++;
      }
    if (!overflow) break;
    s->bin_half = s->l_max; /* cannot happen with the thresholds of sph__lengths; be safe */
    size = sph__max(2.0 * s->bin_half / SPH_BIN_RINGS, s->bin_floor);
  }
}

/* Sums of one gather: depth, pressure force, pairs. */
typedef struct {
  double h, fx, fy, dl;
  long pairs;
} sph__acc;

/* Contribution of entry q at offset (dx, dy) = P - x_q (P the gathering point: the node or one of
 * its mirror images; fsx, fsy = -1 flip the offset back to the node's frame for a mirror image). */
SPH__HOT void sph__pair(const sph_solver *s, const sph_kernel *K, ptrdiff_t q, double dx,
                             double dy, double r2, double li, double ili, double gi, double fsx,
                             double fsy, int want_force, sph__acc *a)
{
  const double lj = s->el[q];
  const double lm = lj > li ? lj : li;
  if (!sph__inside(r2, lm)) return;
  const double r = sqrt(r2);
  double Wi = 0.0, Gi = 0.0, Wj, Gj;
  if (sph__inside(r2, li)) sph_kernel_wg_inv(K, r, ili, &Wi, &Gi);
  a->h += s->em[q] * Wi;
  a->pairs++;
  if (!want_force) {
    a->dl -= s->em[q] * Gi * r2;
    return;
  }
  if (lj == li) Gj = Gi;
  else if (sph__inside(r2, lj)) sph_kernel_wg_inv(K, r, s->eil[q], &Wj, &Gj);
  else Gj = 0.0;
  /* -m_J (P_I / H_I^2 + P_J / H_J^2) gradW_IJ, P / H^2 = g_c / 2, gradW_IJ = (G_i + G_j) / 2 d */
  const double c = s->em[q] * 0.25 * (gi + s->eg[q]) * (Gi + Gj);
  a->fx -= c * fsx * dx;
  a->fy -= c * fsy * dy;
}

/* Gather around the point (px, py) with support 2 li: entries in the bins within max(2 li,
 * 2 bin_half) (which hold every pair with a normal node), then the large entries outside those
 * bins. Entries on the wrong side of an active mirror
 * line (sx (x_q - lx) < 0, likewise y) are skipped: they lie behind the wall. */
SPH__HOT void sph__scan(const sph_solver *s, const sph_kernel *K, double px, double py,
                             double li, double gi, double fsx, double fsy, double lx, double sx,
                             double ly, double sy, int want_force, sph__acc *a)
{
  const double ili = 1.0 / li;
  const sph_neigh *nb = &s->nb;
  ptrdiff_t bx0, bx1, by0, by1;
  sph_neigh_range(nb, px, py, sph__max(2.0 * li, 2.0 * s->bin_half), &bx0, &bx1, &by0, &by1);
  for (ptrdiff_t by = by0; by <= by1; ++by) {
    const ptrdiff_t *st = nb->start + by * nb->nbx;
    for (ptrdiff_t q = st[bx0]; q < st[bx1 + 1]; ++q) {
      double dx = px - nb->x[q], dy = py - nb->y[q];
      double r2 = dx * dx + dy * dy;
      if (sx != 0.0 && sx * (nb->x[q] - lx) < 0.0) continue;
      if (sy != 0.0 && sy * (nb->y[q] - ly) < 0.0) continue;
      sph__pair(s, K, q, dx, dy, r2, li, ili, gi, fsx, fsy, want_force, a);
    }
  }
  for (ptrdiff_t k = 0; k < s->n_large; ++k) {
    if (s->large_bx[k] >= bx0 && s->large_bx[k] <= bx1 && s->large_by[k] >= by0 &&
        s->large_by[k] <= by1)
      continue; /* already seen in the bins */
    ptrdiff_t q = s->large[k];
    double dx = px - nb->x[q], dy = py - nb->y[q];
    if (sx != 0.0 && sx * (nb->x[q] - lx) < 0.0) continue;
    if (sy != 0.0 && sy * (nb->y[q] - ly) < 0.0) continue;
    sph__pair(s, K, q, dx, dy, dx * dx + dy * dy, li, ili, gi, fsx, fsy, want_force, a);
  }
}

/* The whole gather of entry p: the node itself and its mirror images across the wall faces near
 * it (the nearest wall face west, east, south and north of its DEM cell along the cell's row and
 * column, when closer than the largest support), single and corner (x and y) images. */
SPH__HOT sph__acc sph__gather(const sph_solver *s, const sph_kernel *K, ptrdiff_t p, int want_force)
{
  const sph_neigh *nb = &s->nb;
  const double px = nb->x[p], py = nb->y[p], li = s->el[p], gi = s->eg[p];
  const ptrdiff_t c = s->cell[nb->id[p]];
  const double reach = 2.0 * s->l_max;
  sph__acc a = {0.0, 0.0, 0.0, 0.0, 0};
  /* active mirror lines: position, side of the fluid (+1: fluid at larger coordinate) */
  double lxs[2], sxs[2], lys[2], sys[2];
  int nxl = 0, nyl = 0;
  if (px - s->wall_w[c] < reach) { lxs[nxl] = s->wall_w[c]; sxs[nxl++] = 1.0; }
  if (s->wall_e[c] - px < reach) { lxs[nxl] = s->wall_e[c]; sxs[nxl++] = -1.0; }
  if (py - s->wall_s[c] < reach) { lys[nyl] = s->wall_s[c]; sys[nyl++] = 1.0; }
  if (s->wall_n[c] - py < reach) { lys[nyl] = s->wall_n[c]; sys[nyl++] = -1.0; }
  if (nxl == 0 && nyl == 0) {
    sph__scan(s, K, px, py, li, gi, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, want_force, &a);
    return a;
  }
  /* the node's own scan skips nodes behind its nearest walls (one constraint per axis) */
  double clx = nxl ? lxs[0] : 0.0, csx = nxl ? sxs[0] : 0.0;
  double cly = nyl ? lys[0] : 0.0, csy = nyl ? sys[0] : 0.0;
  sph__scan(s, K, px, py, li, gi, 1.0, 1.0, clx, csx, cly, csy, want_force, &a);
  for (int ix = -1; ix < nxl; ++ix)
    for (int iy = -1; iy < nyl; ++iy) {
      if (ix < 0 && iy < 0) continue;
      double qx = ix >= 0 ? 2.0 * lxs[ix] - px : px, qy = iy >= 0 ? 2.0 * lys[iy] - py : py;
      sph__scan(s, K, qx, qy, li, gi, ix >= 0 ? -1.0 : 1.0, iy >= 0 ? -1.0 : 1.0,
                ix >= 0 ? lxs[ix] : clx, ix >= 0 ? sxs[ix] : csx, iy >= 0 ? lys[iy] : cly,
                iy >= 0 ? sys[iy] : csy, want_force, &a);
    }
  return a;
}

/* Kernel sums of every entry. want_force = 0: depth only, stored as the node's depth H together
 * with the bed at the node (end of a step). want_force = 1: an RK4 stage: stage depth hs and
 * acceleration (ax, ay) of the node with the static friction lock over dt. */
SPH__HOT void sph__sums_k(sph_solver *s, const sph_kernel *K, int want_force, double dt)
{
  const sph_neigh *nb = &s->nb;
  long pairs = 0;
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : pairs) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t p = 0; p < nb->n; ++p) {
    const ptrdiff_t i = nb->id[p];
    sph__acc a = sph__gather(s, K, p, want_force);
    pairs += a.pairs;
    if (!want_force) {
      s->H[i] = a.h;
      s->dl[i] = a.dl;
      s->gc[i] = s->eg[p];
      s->zx[i] = s->ezx[p];
      s->zy[i] = s->ezy[p];
      s->cth[i] = s->ecth[p];
      continue;
    }
    /* -g_c grad(H) (pressure sum and variable-gravity term) - g_c grad(z_b) */
    double ax = a.fx + 0.5 * a.h * s->egx[p] - s->eg[p] * s->ezx[p];
    double ay = a.fy + 0.5 * a.h * s->egy[p] - s->eg[p] * s->ezy[p];
    if (s->has_yield && s->us[i] == 0.0 && s->vs[i] == 0.0 &&
        sph__friction_factor(s, a.h, s->ezx[p], s->ezy[p], s->ecth[p], s->P[i], dt * ax, dt * ay,
                             dt) == 0.0)
      ax = ay = 0.0; /* at rest and held by the yield stress over this stage */
    s->hs[i] = a.h;
    s->ax[i] = ax;
    s->ay[i] = ay;
  }
  s->pairs += (double)pairs;
}

static void sph__sums(sph_solver *s, int want_force, double dt)
{
  /* one instantiation per kernel table and kind of sum, so that both are constants inside */
  const int wendland = s->kernel_kind == SPH_KERNEL_WENDLAND;
  if (wendland && want_force) sph__sums_k(s, &sph_kernel_table[1], 1, dt);
  else if (wendland) sph__sums_k(s, &sph_kernel_table[1], 0, dt);
  else if (want_force) sph__sums_k(s, &sph_kernel_table[0], 1, dt);
  else sph__sums_k(s, &sph_kernel_table[0], 0, dt);
}

/* Bins, bed and depth at the current positions. */
static void sph__settle(sph_solver *s)
{
  sph__bin(s, s->x, s->y);
  sph__sums(s, 0, 0.0);
  s->grid_valid = 0;
}

/* ---------------------------------------------------------------- set-up */

/* Mirror lines per cell: the nearest wall face along the cell's row (west, east) and column (south,
 * north), the grid edge when it is a wall; none (+-infinity) beyond an open cell or an open edge. */
static void sph__wall_lines(sph_solver *s)
{
  const ro_grid *g = &s->bed.grid;
  const int wall_edge = s->bed.boundary == BOUNDARY_WALL;
  for (ptrdiff_t j = 0; j < g->ny; ++j) {
    double last = wall_edge ? g->x0 : -INFINITY;
    for (ptrdiff_t i = 0; i < g->nx; ++i) {
      ptrdiff_t k = j * g->nx + i;
      if (s->bed.kind[k] == TERRAIN_WALL) last = g->x0 + (double)(i + 1) * g->dx;
      else if (s->bed.kind[k] == TERRAIN_OPEN) last = -INFINITY;
      s->wall_w[k] = s->bed.kind[k] == TERRAIN_INSIDE ? last : -INFINITY;
    }
    last = wall_edge ? g->x0 + (double)g->nx * g->dx : INFINITY;
    for (ptrdiff_t i = g->nx - 1; i >= 0; --i) {
      ptrdiff_t k = j * g->nx + i;
      if (s->bed.kind[k] == TERRAIN_WALL) last = g->x0 + (double)i * g->dx;
      else if (s->bed.kind[k] == TERRAIN_OPEN) last = INFINITY;
      s->wall_e[k] = s->bed.kind[k] == TERRAIN_INSIDE ? last : INFINITY;
    }
  }
  for (ptrdiff_t i = 0; i < g->nx; ++i) {
    double last = wall_edge ? g->y0 : -INFINITY;
    for (ptrdiff_t j = 0; j < g->ny; ++j) {
      ptrdiff_t k = j * g->nx + i;
      if (s->bed.kind[k] == TERRAIN_WALL) last = g->y0 + (double)(j + 1) * g->dy;
      else if (s->bed.kind[k] == TERRAIN_OPEN) last = -INFINITY;
      s->wall_s[k] = s->bed.kind[k] == TERRAIN_INSIDE ? last : -INFINITY;
    }
    last = wall_edge ? g->y0 + (double)g->ny * g->dy : INFINITY;
    for (ptrdiff_t j = g->ny - 1; j >= 0; --j) {
      ptrdiff_t k = j * g->nx + i;
      if (s->bed.kind[k] == TERRAIN_WALL) last = g->y0 + (double)j * g->dy;
      else if (s->bed.kind[k] == TERRAIN_OPEN) last = INFINITY;
      s->wall_n[k] = s->bed.kind[k] == TERRAIN_INSIDE ? last : INFINITY;
    }
  }
}

ro_status sph_create(sph_solver **out, const ro_case *c, const terrain *t, const release *r)
{
  *out = NULL;
  if (c->solver.phases != 1)
    return ro_error(RO_EUNSUPPORTED, "[solver] phases = %d: the SPH solver of this version solves "
                    "the one-phase mixture only (phases = 1)", c->solver.phases);
  ro_status st = rheo_check(&c->rheology);
  if (st != RO_OK) return st;
  const sph_kernel *K = sph_kernel_get(c->sph.kernel);
  if (!K) return ro_error(RO_EINPUT, "[sph] kernel: unknown kernel %d", (int)c->sph.kernel);
  const ro_grid *g = &t->grid;
  const double sp = c->sph.spacing > 0.0 ? c->sph.spacing : sph__min(g->dx, g->dy);
  if (!(sp > 0.0) || !isfinite(sp))
    return ro_error(RO_EINPUT, "[sph] spacing = %g: the lattice spacing must be positive", sp);
  if (!(c->sph.kappa > 0.0))
    return ro_error(RO_EINPUT, "[sph] kappa = %g: must be positive", c->sph.kappa);

  /* lattice x0 + (a + 1/2) sp, y0 + (b + 1/2) sp over the grid */
  const double Lx = (double)g->nx * g->dx, Ly = (double)g->ny * g->dy;
  const double fa = ceil(Lx / sp - 0.5), fb = ceil(Ly / sp - 0.5);
  if (fa * fb > 1e9)
    return ro_error(RO_EINPUT, "[sph] spacing = %g m: a lattice of %.3g x %.3g points over the %g x "
                    "%g m grid is too fine (at most 1e9 points)", sp, fa, fb, Lx, Ly);
  const ptrdiff_t na = (ptrdiff_t)fa, nbl = (ptrdiff_t)fb;
  ptrdiff_t N = 0;
  for (ptrdiff_t b = 0; b < nbl; ++b)
    for (ptrdiff_t a = 0; a < na; ++a) {
      ptrdiff_t i = sph__col(g, g->x0 + ((double)a + 0.5) * sp);
      ptrdiff_t j = sph__row(g, g->y0 + ((double)b + 0.5) * sp);
      if (i < 0 || j < 0 || i >= g->nx || j >= g->ny) continue;
      ptrdiff_t k = j * g->nx + i;
      if (t->kind[k] == TERRAIN_INSIDE && r->depth[k] > 0.0) ++N;
    }
  if (N == 0)
    return ro_error(RO_EINPUT, "[sph] spacing = %g m: no node of the lattice falls on a released "
                    "cell; make the spacing smaller", sp);

  sph_solver *s = calloc(1, sizeof *s);
  if (!s) return ro_error(RO_ENOMEM, "sph: out of memory");
  s->kernel_kind = c->sph.kernel;
  s->kappa = c->sph.kappa;
  s->spacing = sp;
  s->cfl = c->solver.cfl;
  s->dt_max = c->solver.dt_max;
  s->h_dry = c->solver.h_dry;
  s->u_stop = c->solver.u_stop;
  s->slope_correction = c->solver.slope_correction;
  s->rheo = c->rheology;
  s->has_yield = rheo_has_yield(&s->rheo);
  s->rho_s = c->material.rho_s;
  s->rho_w = c->material.rho_w;
  s->n = r->porosity;
  s->rho = (1.0 - s->n) * s->rho_s + s->n * s->rho_w;
  s->wsub = (1.0 - s->n) * (s->rho_s - s->rho_w) * SPH_G;
  s->N = N;
  s->n_act = N;
  s->gi1 = s->gj1 = -1;

  /* terrain copy */
  const ptrdiff_t nc = ro_grid_size(g);
  s->bed.grid = *g;
  s->bed.boundary = t->boundary;
  s->bed.z = malloc((size_t)nc * sizeof(double));
  s->bed.kind = malloc((size_t)nc);
  if (!s->bed.z || !s->bed.kind) goto fail_mem;
  memcpy(s->bed.z, t->z, (size_t)nc * sizeof(double));
  memcpy(s->bed.kind, t->kind, (size_t)nc);
  double **cells[] = {&s->wall_w, &s->wall_e, &s->wall_s, &s->wall_n, &s->cell_cth,
                      &s->cell_zx, &s->cell_zy, &s->out_h, &s->out_u, &s->out_v, &s->out_p};
  for (size_t k = 0; k < sizeof cells / sizeof cells[0]; ++k)
    if (!(*cells[k] = calloc((size_t)nc, sizeof(double)))) goto fail_mem;
  double **nodes[] = {&s->x, &s->y, &s->u, &s->v, &s->m, &s->P, &s->l, &s->H, &s->dl,
                      &s->gc, &s->zx, &s->zy, &s->cth, &s->tdef, &s->x0, &s->y0, &s->u0, &s->v0,
                      &s->xs, &s->ys, &s->us, &s->vs, &s->kx, &s->ky, &s->ku, &s->kv, &s->ax,
                      &s->ay, &s->hs, &s->set, &s->out_pp, &s->em, &s->el, &s->eil, &s->eg,
                      &s->ezx, &s->ezy, &s->egx, &s->egy, &s->ecth, &s->eS};
  for (size_t k = 0; k < sizeof nodes / sizeof nodes[0]; ++k)
    if (!(*nodes[k] = calloc((size_t)N, sizeof(double)))) goto fail_mem;
  s->act = malloc((size_t)N * sizeof *s->act);
  s->cell = malloc((size_t)N * sizeof *s->cell);
  s->active = malloc((size_t)N);
  if (!s->act || !s->cell || !s->active) goto fail_mem;
  {
    /* bins: never smaller than a fraction of the lattice support, at most 4 per node */
    s->bin_floor = SPH_BIN_FLOOR * 2.0 * s->kappa * sp;
    double fx = ceil((Lx + 2.0 * s->bin_floor) / s->bin_floor) + 3.0;
    double fy = ceil((Ly + 2.0 * s->bin_floor) / s->bin_floor) + 3.0;
    double cap = sph__min(fx * fy, 4.0 * (double)N + 4096.0);
    if (sph_neigh_init(&s->nb, N, (ptrdiff_t)cap) != RO_OK) {
      sph__free_all(s);
      return RO_ENOMEM;
    }
  }

  /* per-cell geometry */
  sph__wall_lines(s);
  double hmax = 0.0, ztop = -INFINITY;
  for (ptrdiff_t j = 0; j < g->ny; ++j)
    for (ptrdiff_t i = 0; i < g->nx; ++i) {
      ptrdiff_t k = ro_grid_index(g, i, j);
      double gx, gy;
      terrain_cell_gradient(t, i, j, &gx, &gy);
      s->cell_zx[k] = gx;
      s->cell_zy[k] = gy;
      s->cell_cth[k] = s->slope_correction ? 1.0 / sqrt(1.0 + gx * gx + gy * gy) : 1.0;
      double d = t->kind[k] == TERRAIN_INSIDE ? r->depth[k] : 0.0;
      if (d > hmax) hmax = d;
      if (d > 0.0 && t->z[k] + d > ztop) {
        ztop = t->z[k] + d;
        s->x_top = ro_grid_xc(g, i);
        s->y_top = ro_grid_yc(g, j);
      }
    }
  s->h_front = sph__max(s->h_dry, 0.01 * hmax);

  /* nodes: volume depth * sp^2 with the depth sampled bilinearly, then scaled to the release */
  const double pr = sph__min(1.0, sph__max(0.0, r->pore_pressure));
  ptrdiff_t n = 0;
  double vsum = 0.0;
  for (ptrdiff_t b = 0; b < nbl; ++b)
    for (ptrdiff_t a = 0; a < na; ++a) {
      double x = g->x0 + ((double)a + 0.5) * sp, y = g->y0 + ((double)b + 0.5) * sp;
      ptrdiff_t i = sph__col(g, x), j = sph__row(g, y);
      if (i < 0 || j < 0 || i >= g->nx || j >= g->ny) continue;
      ptrdiff_t k = j * g->nx + i;
      if (t->kind[k] != TERRAIN_INSIDE || !(r->depth[k] > 0.0)) continue;
      s->x[n] = x;
      s->y[n] = y;
      s->m[n] = sph__bilinear(g, r->depth, x, y) * sp * sp;
      s->P[n] = pr;
      s->l[n] = s->kappa * sp;
      s->cell[n] = k;
      s->act[n] = n;
      s->active[n] = 1;
      vsum += s->m[n];
      ++n;
    }
  s->scale = vsum > 0.0 ? r->volume / vsum : 1.0;
  double v0 = 0.0;
  ptrdiff_t kmax = 0;
  for (ptrdiff_t k = 0; k < N; ++k) {
    s->m[k] *= s->scale;
    v0 += s->m[k];
    if (s->m[k] > s->m[kmax]) kmax = k;
  }
  /* the rounding of the scaled volumes goes to the largest node (a relative change ~1e-16) */
  s->m[kmax] += r->volume - v0;
  v0 = 0.0;
  for (ptrdiff_t k = 0; k < N; ++k) v0 += s->m[k];
  s->volume0 = v0;

  /* depth and smoothing length consistent with each other */
  s->l_max = s->kappa * sp;
  s->bin_half = s->l_max;
  sph__settle(s);
  for (int it = 0; it < SPH_INIT_ITERATIONS; ++it) {
    sph__lengths(s);
    sph__settle(s);
  }
  *out = s;
  return RO_OK;

fail_mem:
  sph__free_all(s);
  return ro_error(RO_ENOMEM, "sph: out of memory for %td nodes on a %td x %td grid", N, g->nx,
                  g->ny);
}

/* ---------------------------------------------------------------- basal stress */

/* Basal stress over dt/2 at both ends of the step (Strang splitting), with the deferred friction
 * time of fv__friction: a node at rest, or stopped by the first half-step, keeps the unused time for
 * the second half-step, so a mass starting from rest feels the stress for the whole step. A node
 * thinner than h_dry is dry and stops (sph__friction_factor returns 0), as a dry FV cell. */
static void sph__friction(sph_solver *s, double dt, int second)
{
  if (s->rheo.law == RHEO_NONE) return;
#pragma omp parallel for schedule(static) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    double h = s->H[i];
    if (!second) s->tdef[i] = 0.0;
    double tf = second ? dt + s->tdef[i] : dt;
    if (!second && s->u[i] == 0.0 && s->v[i] == 0.0) {
      s->tdef[i] = dt; /* at rest: nothing to take yet */
      continue;
    }
    double fac = sph__friction_factor(s, h, s->zx[i], s->zy[i], s->cth[i], s->P[i], s->u[i],
                                      s->v[i], tf);
    if (!second && fac == 0.0 && s->has_yield) {
      /* time the yield stress needed to stop the node (exact for Coulomb) */
      double hn = h * s->cth[i];
      rheo_point pt = {hn, s->rho, 0.0, SPH_G * s->cth[i]};
      pt.sigma_eff = rheo_sigma_eff(s->rho_s, s->rho_w, s->n, pt.g_n, hn, s->P[i]);
      double ty = rheo_tau_yield(&s->rheo, &pt);
      double vb = sph__bed_speed(s, s->zx[i], s->zy[i], s->u[i], s->v[i]);
      double ts = ty > 0.0 ? vb * s->rho * hn / ty : 0.0;
      s->tdef[i] = ts < dt ? dt - ts : 0.0;
    }
    s->u[i] *= fac;
    s->v[i] *= fac;
  }
}

/* ---------------------------------------------------------------- time step */

/* Classical RK4 over dt for dx/dt = v, dv/dt = a(x) (+ the lock, which sees the stage velocity). */
static void sph__rk4(sph_solver *s, double dt)
{
  static const double w[4] = {1.0, 2.0, 2.0, 1.0}, cn[3] = {0.5, 0.5, 1.0};
#pragma omp parallel for schedule(static) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    s->x0[i] = s->xs[i] = s->x[i];
    s->y0[i] = s->ys[i] = s->y[i];
    s->u0[i] = s->us[i] = s->u[i];
    s->v0[i] = s->vs[i] = s->v[i];
  }
  for (int q = 0; q < 4; ++q) {
    sph__bin(s, s->xs, s->ys);
    sph__sums(s, 1, dt);
#pragma omp parallel for schedule(static) if (s->n_act > SPH_OMP_MIN)
    for (ptrdiff_t k = 0; k < s->n_act; ++k) {
      ptrdiff_t i = s->act[k];
      double kx = s->us[i], ky = s->vs[i], ku = s->ax[i], kv = s->ay[i];
      if (q == 0) {
        s->kx[i] = kx;
        s->ky[i] = ky;
        s->ku[i] = ku;
        s->kv[i] = kv;
      } else {
        s->kx[i] += w[q] * kx;
        s->ky[i] += w[q] * ky;
        s->ku[i] += w[q] * ku;
        s->kv[i] += w[q] * kv;
      }
      if (q < 3) {
        double h = cn[q] * dt;
        s->xs[i] = s->x0[i] + h * kx;
        s->ys[i] = s->y0[i] + h * ky;
        s->us[i] = s->u0[i] + h * ku;
        s->vs[i] = s->v0[i] + h * kv;
      }
    }
  }
  const double h6 = dt / 6.0;
#pragma omp parallel for schedule(static) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    s->x[i] = s->x0[i] + h6 * s->kx[i];
    s->y[i] = s->y0[i] + h6 * s->ky[i];
    s->u[i] = s->u0[i] + h6 * s->ku[i];
    s->v[i] = s->v0[i] + h6 * s->kv[i];
  }
}

/* Walls and open boundaries after a step: a node that entered a wall cell (or crossed a walled grid
 * edge) is mirrored back across the face it crossed and its normal velocity reversed; a node in an
 * open cell or beyond an open edge leaves the domain and its volume is booked as outflow. */
static void sph__boundaries(sph_solver *s)
{
  const ro_grid *g = &s->bed.grid;
  long fb = 0;
#pragma omp parallel for schedule(static) reduction(+ : fb) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    ptrdiff_t io = s->cell[i] % g->nx, jo = s->cell[i] / g->nx;
    ptrdiff_t in = sph__col(g, s->x[i]), jn = sph__row(g, s->y[i]);
    int kind = sph__kind(s, in, jn);
    if (kind == TERRAIN_WALL) {
      int rx = in != io && sph__kind(s, in, jo) == TERRAIN_WALL;
      int ry = jn != jo && sph__kind(s, io, jn) == TERRAIN_WALL;
      if (!rx && !ry) { /* through a corner: both */
        rx = in != io;
        ry = jn != jo;
      }
      if (rx) {
        double face = g->x0 + (double)(in > io ? in : in + 1) * g->dx;
        s->x[i] = 2.0 * face - s->x[i];
        s->u[i] = -s->u[i];
      }
      if (ry) {
        double face = g->y0 + (double)(jn > jo ? jn : jn + 1) * g->dy;
        s->y[i] = 2.0 * face - s->y[i];
        s->v[i] = -s->v[i];
      }
      in = sph__col(g, s->x[i]);
      jn = sph__row(g, s->y[i]);
      kind = sph__kind(s, in, jn);
      if (kind == TERRAIN_WALL) { /* still in a wall: back to the start of the step, at rest */
        s->x[i] = s->x0[i];
        s->y[i] = s->y0[i];
        s->u[i] = s->v[i] = 0.0;
        in = io;
        jn = jo;
        kind = TERRAIN_INSIDE;
        fb++;
      }
    }
    if (kind == TERRAIN_INSIDE) s->cell[i] = jn * g->nx + in;
    else s->active[i] = 0;
  }
  s->fallbacks += fb;
  /* remove the nodes that left, in node order (deterministic outflow sum) */
  ptrdiff_t m = 0;
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    if (s->active[i]) s->act[m++] = i;
    else s->outflow += s->m[i];
  }
  s->n_act = m;
}

ro_status sph_step(sph_solver *s, double dt_limit, double *dt_taken)
{
  *dt_taken = 0.0;
  if (s->n_act == 0) { /* everything has left: time passes */
    double dt = sph__min(s->dt_max, dt_limit);
    s->t += dt;
    s->steps++;
    *dt_taken = dt;
    return RO_OK;
  }
  /* smoothing lengths from the depth of the previous step, then the CFL step */
  sph__lengths(s);
  double rate = 0.0;
#pragma omp parallel for schedule(static) reduction(max : rate) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    double r = (hypot(s->u[i], s->v[i]) + sqrt(s->gc[i] * s->H[i])) / s->l[i];
    if (r > rate) rate = r;
  }
  double dt = rate > 0.0 ? s->cfl / rate : s->dt_max;
  if (!(dt <= s->dt_max)) dt = s->dt_max;
  if (dt > dt_limit) dt = dt_limit;
  s->node_steps += (double)s->n_act;
  s->rhs_evals += 4.0 * (double)s->n_act;

  /* Strang splitting: basal stress dt/2, RK4 over dt, basal stress dt/2 */
  sph__friction(s, 0.5 * dt, 0);
  sph__rk4(s, dt);
  s->t += dt;
  s->steps++;
  *dt_taken = dt;
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    if (!isfinite(s->x[i]) || !isfinite(s->y[i]) || !isfinite(s->u[i]) || !isfinite(s->v[i]))
      return ro_error(RO_EUNSTABLE,
                      "sph: the solution became unstable at t = %.6g s (step %ld, dt = %.3g s) at "
                      "node %td, which started the step at x = %.3f m, y = %.3f m: non-finite state",
                      s->t, s->steps, dt, i, s->x0[i], s->y0[i]);
  }
  sph__boundaries(s);
  if (s->n_act > 0) sph__settle(s);
  s->grid_valid = 0;
  sph__friction(s, 0.5 * dt, 1);

  /* no NaN or runaway leaves a step unnoticed */
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    int bad = !isfinite(s->H[i]) || !isfinite(s->u[i]) || !isfinite(s->v[i]);
    if (!bad && s->u[i] * s->u[i] + s->v[i] * s->v[i] > SPH_MAX_SPEED * SPH_MAX_SPEED) bad = 2;
    if (bad)
      return ro_error(RO_EUNSTABLE,
                      "sph: the solution became unstable at t = %.6g s (step %ld, dt = %.3g s) at "
                      "node %td at x = %.3f m, y = %.3f m: %s",
                      s->t, s->steps, dt, i, s->x[i], s->y[i],
                      bad == 2 ? "speed above " SPH_MAX_SPEED_TEXT " m/s" : "non-finite state");
  }
  return RO_OK;
}

/* ---------------------------------------------------------------- gridding and output */

/* Weight of entry p on the cell centre (xc, yc): W(x_c - x_I, l_I) plus the kernel of the node's
 * mirror images across the wall faces within its support (the same mirror lines as the kernel
 * sums), so that a wall folds the kernel back instead of truncating it; 0 beyond the support or
 * behind one of those walls. Both passes of the gridding call this one function, so the weights
 * they sum are the same numbers. */
SPH__HOT double sph__grid_weight(const sph_solver *s, const sph_kernel *K, ptrdiff_t p,
                                      double xc, double yc)
{
  const sph_neigh *nb = &s->nb;
  const double x = nb->x[p], y = nb->y[p], l = s->el[p];
  double dx = xc - x, dy = yc - y, r2 = dx * dx + dy * dy, W, G;
  if (!sph__inside(r2, l)) return 0.0;
  const ptrdiff_t c = s->cell[nb->id[p]];
  const double reach = 2.0 * l;
  double lx = 0.0, ly = 0.0;
  int hx = 0, hy = 0;
  if (x - s->wall_w[c] < reach) {
    if (xc < s->wall_w[c]) return 0.0;
    lx = s->wall_w[c];
    hx = 1;
  }
  if (s->wall_e[c] - x < reach) {
    if (xc > s->wall_e[c]) return 0.0;
    if (!hx || s->wall_e[c] - x < x - lx) lx = s->wall_e[c];
    hx = 1;
  }
  if (y - s->wall_s[c] < reach) {
    if (yc < s->wall_s[c]) return 0.0;
    ly = s->wall_s[c];
    hy = 1;
  }
  if (s->wall_n[c] - y < reach) {
    if (yc > s->wall_n[c]) return 0.0;
    if (!hy || s->wall_n[c] - y < y - ly) ly = s->wall_n[c];
    hy = 1;
  }
  sph_kernel_wg(K, sqrt(r2), l, &W, &G);
  double w = W;
  if (hx) { /* image across the x line (the nearer one when a cell row has both) */
    double ex = xc - (2.0 * lx - x), e2 = ex * ex + dy * dy;
    if (sph__inside(e2, l)) {
      sph_kernel_wg(K, sqrt(e2), l, &W, &G);
      w += W;
    }
  }
  if (hy) {
    double ey = yc - (2.0 * ly - y), e2 = dx * dx + ey * ey;
    if (sph__inside(e2, l)) {
      sph_kernel_wg(K, sqrt(e2), l, &W, &G);
      w += W;
    }
  }
  if (hx && hy) {
    double ex = xc - (2.0 * lx - x), ey = yc - (2.0 * ly - y), e2 = ex * ex + ey * ey;
    if (sph__inside(e2, l)) {
      sph_kernel_wg(K, sqrt(e2), l, &W, &G);
      w += W;
    }
  }
  return w;
}

/* Each node's volume onto the cell centres within its support, weights W(x_c - x_I, l_I) (with
 * the mirror images of sph__grid_weight) normalised over the node's inside cells (a node whose
 * support holds no cell centre gives its volume to its own cell), so the cells hold exactly the
 * node volumes; velocity and pore pressure are volume-weighted means. Two gathers: per node the
 * weight sum, per cell the contributions. */
SPH__HOT void sph__grid_k(sph_solver *s, const sph_kernel *K)
{
  const ro_grid *g = &s->bed.grid;
  const sph_neigh *nb = &s->nb;
  const ptrdiff_t nx = g->nx;
  /* clear the region of the last gridding */
  for (ptrdiff_t j = s->gj0; j <= s->gj1; ++j)
    for (ptrdiff_t i = s->gi0; i <= s->gi1; ++i) {
      ptrdiff_t k = j * nx + i;
      s->out_h[k] = s->out_u[k] = s->out_v[k] = s->out_p[k] = 0.0;
    }
  s->gi0 = s->gj0 = 0;
  s->gi1 = s->gj1 = -1;
  if (s->n_act == 0) return;
  double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY, lmax = 0.0;
#pragma omp parallel for schedule(static) reduction(min : xlo, ylo) reduction(max : xhi, yhi, lmax) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t p = 0; p < nb->n; ++p) {
    const double x = nb->x[p], y = nb->y[p], l = s->el[p];
    if (x < xlo) xlo = x;
    if (x > xhi) xhi = x;
    if (y < ylo) ylo = y;
    if (y > yhi) yhi = y;
    if (l > lmax) lmax = l;
    /* weight sum over the inside cell centres within the support */
    ptrdiff_t i0 = (ptrdiff_t)floor((x - 2.0 * l - g->x0) / g->dx - 0.5);
    ptrdiff_t i1 = (ptrdiff_t)ceil((x + 2.0 * l - g->x0) / g->dx - 0.5);
    ptrdiff_t j0 = (ptrdiff_t)floor((y - 2.0 * l - g->y0) / g->dy - 0.5);
    ptrdiff_t j1 = (ptrdiff_t)ceil((y + 2.0 * l - g->y0) / g->dy - 0.5);
    if (i0 < 0) i0 = 0;
    if (j0 < 0) j0 = 0;
    if (i1 > nx - 1) i1 = nx - 1;
    if (j1 > g->ny - 1) j1 = g->ny - 1;
    double S = 0.0;
    for (ptrdiff_t j = j0; j <= j1; ++j)
      for (ptrdiff_t i = i0; i <= i1; ++i)
        if (s->bed.kind[j * nx + i] == TERRAIN_INSIDE)
          S += sph__grid_weight(s, K, p, ro_grid_xc(g, i), ro_grid_yc(g, j));
    s->eS[p] = S;
  }
  const double reach = 2.0 * lmax + sph__max(g->dx, g->dy);
  ptrdiff_t ci0 = sph__col(g, xlo - reach), ci1 = sph__col(g, xhi + reach);
  ptrdiff_t cj0 = sph__row(g, ylo - reach), cj1 = sph__row(g, yhi + reach);
  if (ci0 < 0) ci0 = 0;
  if (cj0 < 0) cj0 = 0;
  if (ci1 > nx - 1) ci1 = nx - 1;
  if (cj1 > g->ny - 1) cj1 = g->ny - 1;
  const double R = sph__max(2.0 * s->bin_half, 0.5 * hypot(g->dx, g->dy));
  const double cell_area = g->dx * g->dy;
#pragma omp parallel for schedule(dynamic, 4) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t j = cj0; j <= cj1; ++j) {
    const double yc = ro_grid_yc(g, j);
    for (ptrdiff_t i = ci0; i <= ci1; ++i) {
      const ptrdiff_t k = j * nx + i;
      if (s->bed.kind[k] != TERRAIN_INSIDE) continue;
      const double xc = ro_grid_xc(g, i);
      double vol = 0.0, mu = 0.0, mv = 0.0, mp = 0.0;
      ptrdiff_t bx0, bx1, by0, by1;
      sph_neigh_range(nb, xc, yc, R, &bx0, &bx1, &by0, &by1);
      for (int pass = 0; pass < 2; ++pass) {
        /* pass 0: the bins around the cell; pass 1: large nodes outside them */
        ptrdiff_t nq = pass == 0 ? (by1 - by0 + 1) : s->n_large;
        for (ptrdiff_t r = 0; r < nq; ++r) {
          ptrdiff_t qa, qb;
          if (pass == 0) {
            const ptrdiff_t *st = nb->start + (by0 + r) * nb->nbx;
            qa = st[bx0];
            qb = st[bx1 + 1];
          } else {
            if (s->large_bx[r] >= bx0 && s->large_bx[r] <= bx1 && s->large_by[r] >= by0 &&
                s->large_by[r] <= by1)
              continue;
            qa = s->large[r];
            qb = qa + 1;
          }
          for (ptrdiff_t q = qa; q < qb; ++q) {
            const ptrdiff_t id = nb->id[q];
            double wq;
            if (s->eS[q] > 0.0) {
              double W = sph__grid_weight(s, K, q, xc, yc);
              if (W == 0.0) continue;
              wq = s->em[q] * (W / s->eS[q]);
            } else {
              if (s->cell[id] != k) continue;
              wq = s->em[q];
            }
            vol += wq;
            mu += wq * s->u[id];
            mv += wq * s->v[id];
            mp += wq * s->P[id];
          }
        }
      }
      const double h = vol / cell_area;
      s->out_h[k] = h;
      if (vol > 0.0) {
        s->out_u[k] = mu / vol;
        s->out_v[k] = mv / vol;
        s->out_p[k] = (mp / vol) * s->wsub * h * s->cell_cth[k] * s->cell_cth[k];
      }
    }
  }
  s->gi0 = ci0;
  s->gi1 = ci1;
  s->gj0 = cj0;
  s->gj1 = cj1;
}

static void sph__grid(sph_solver *s)
{
  if (s->grid_valid) return;
  switch (s->kernel_kind) {
  case SPH_KERNEL_WENDLAND: sph__grid_k(s, &sph_kernel_table[1]); break;
  case SPH_KERNEL_CUBIC:
  default: sph__grid_k(s, &sph_kernel_table[0]); break;
  }
  s->grid_valid = 1;
}

void sph_frame(sph_solver *s, output_frame *fr)
{
  sph__grid(s);
  memset(fr, 0, sizeof *fr);
  fr->depth = s->out_h;
  fr->velocity_x = s->out_u;
  fr->velocity_y = s->out_v;
  fr->pore_pressure_base = s->out_p;
}

void sph_nodes(sph_solver *s, output_nodes *nd)
{
#pragma omp parallel for schedule(static) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    s->out_pp[i] = s->P[i] * s->wsub * s->H[i] * s->cth[i] * s->cth[i];
  }
  memset(nd, 0, sizeof *nd);
  nd->n = s->N;
  nd->active = s->active;
  nd->x = s->x;
  nd->y = s->y;
  nd->velocity_x = s->u;
  nd->velocity_y = s->v;
  nd->depth = s->H;
  nd->pore_pressure = s->out_pp;
  nd->set = s->set;
  nd->volume = s->m;
}

void sph_diag(sph_solver *s, output_diag *d)
{
  sph__grid(s);
  double vol = 0.0, ke = 0.0, hs = 0.0, hsum = 0.0, vmax = 0.0, front = -INFINITY;
  /* serial in node order: deterministic sums whatever the thread count */
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    double m = s->m[i];
    vol += m;
    double sp = sph__bed_speed(s, s->zx[i], s->zy[i], s->u[i], s->v[i]);
    ke += 0.5 * m * sp * sp;
    if (sp > s->u_stop) {
      hs += m * sp;
      hsum += m;
    }
    if (s->H[i] > s->h_dry && sp > vmax) vmax = sp;
  }
  const ro_grid *g = &s->bed.grid;
  for (ptrdiff_t j = s->gj0; j <= s->gj1; ++j)
    for (ptrdiff_t i = s->gi0; i <= s->gi1; ++i)
      if (s->out_h[j * g->nx + i] > s->h_front) {
        double x = ro_grid_xc(g, i);
        if (x > front) front = x;
      }
  memset(d, 0, sizeof *d);
  d->volume = vol;
  d->volume_solid = (1.0 - s->n) * vol;
  d->volume_fluid = s->n * vol;
  d->mass_error = s->volume0 > 0.0 ? (vol - (s->volume0 - s->outflow)) / s->volume0 : 0.0;
  d->kinetic_energy = s->rho * ke;
  d->front_position = isfinite(front) ? front : 0.0;
  d->mean_speed = hsum > 0.0 ? hs / hsum : 0.0;
  d->max_speed = vmax;
}

double sph_runout(sph_solver *s)
{
  sph__grid(s);
  const ro_grid *g = &s->bed.grid;
  double best = 0.0;
  for (ptrdiff_t j = s->gj0; j <= s->gj1; ++j)
    for (ptrdiff_t i = s->gi0; i <= s->gi1; ++i) {
      if (s->out_h[j * g->nx + i] <= s->h_front) continue;
      double r = hypot(ro_grid_xc(g, i) - s->x_top, ro_grid_yc(g, j) - s->y_top);
      if (r > best) best = r;
    }
  return best;
}
