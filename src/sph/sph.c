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
 * over dt for the rest with the static friction lock in every stage, basal stress over dt/2.
 * Two phases (set 0 solid, set 1 fluid; docs/sph.md "Two phases"): each set's own depth, the other
 * set's depth at a node with the mean kernel, the pressure of each phase and the coupling terms of
 * docs/model.md as antisymmetric pair forces, RK4 for those, then drag and basal stress implicit over
 * dt by stiff_solve on pair parcels (conservative), then the positions by the trapezoidal rule.
 * Consolidation at the solid nodes (consol.c), erosion into the nodes (erosion.c). Walls
 * reflect nodes and act through mirror images in every kernel sum; open edges and open cells remove
 * nodes. Every loop over nodes or cells is a gather: each iteration writes only its own node or
 * cell, and every sum is taken in an order fixed by the node numbering, so the result does not
 * depend on the thread count. */
#include "sph.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "basal.h"
#include "consol.h"
#include "diag.h"
#include "drag.h"
#include "erosion.h"
#include "kernel.h"
#include "neighbours.h"
#include "sph_check.h"
#include "rheology.h"
#include "stiff.h"

/* The smoothing length of a node never exceeds this multiple of its lattice value kappa * spacing
 * (a node that flies off alone would otherwise double its l every few steps). */
#define SPH_L_CAP 10.0
/* kappa of the one-dimensional length rule l >= kappa_1 (m / H) / d_nn (sph__lengths): the support
 * reaches past 2 kappa_1 ~ 2 spacings along a direction in which the nodes have moved apart; must
 * exceed 0.68 (the value of l H s / m for a line of nodes at spacing s, cubic kernel) */
#define SPH_KAPPA_1D 1.05
/* At most this many nodes may have a support larger than the bins; they are found through a list
 * that every gather scans (see sph__lengths). */
#define SPH_MAX_LARGE 16
/* Images of images in a channel: at most this many periods of the channel on each side. */
#define SPH_MAX_IMAGES 8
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
  double kappa, spacing, cfl, dt_max, h_dry, u_stop;
  double kappa1;              /* kappa of the one-dimensional length rule, min(kappa, SPH_KAPPA_1D) */
  int slope_correction, has_yield;
  int curved;                 /* 0: the bed's curvature is exactly zero in every cell (a plane), so
                               * grad(g_c) = 0 without sampling it (terrain_sample is bilinear in
                               * the cell values: zero at every centre is zero everywhere) */
  rheo_params rheo;
  double rho_s, rho_w, n, rho;
  /* two phases: set 0 solid, set 1 fluid (docs/sph.md "Two phases") */
  int two;                    /* 1 in two-phase runs */
  double r_ws;                /* rho_w / rho_s */
  drag_params drag;
  unsigned char *nset;        /* set of each node (0 in one-phase runs) */
  double *Hx;                 /* depth of the other set at the node (kernel sum with images) */
  double *dch, *bh, *brho, *bsig, *bgn; /* solid nodes: drag C H, basal point of the column */
  double *nu, *nv;            /* new velocities of the drag step */
  double vol0[2], out_set[2]; /* initial volume and outflow of each set */
  double scale_w;             /* volume scale of the fluid set */
  double *lS;                 /* the lengths of the last end-of-step sum (the drag step's bins) */
  /* consolidation (docs/sph.md): the basal excess pressure carried by each solid node */
  consol_params consol;
  double cv;                  /* consolidation coefficient (m^2/s) */
  double *pb;                 /* basal excess pore pressure of the node's column (Pa) */
  double *hn0, *hs0;          /* column thickness H cos(theta) and own depth at the step start */
  consol_columns *cols;       /* fd model: one column per solid node (node k: column k) */
  consol_input *cin;
  ptrdiff_t n_solid;          /* solid nodes (numbered 0 .. n_solid - 1) */
  unsigned char *screen;      /* drainage screens per cell (copy of the terrain's), or NULL */
  /* erosion (Hungr's law through src/common/erosion.c; docs/sph.md) */
  erosion_params erosion;
  double *erodible;           /* erodible depth left per cell (m), or NULL: no erosion */
  double *ero_gain;           /* per node: the volume erosion adds in a step (m^3) */
  double *ero_dz, *ero_f;     /* per cell: thickness eroded in this step, bulk volume per gridded
                               * volume of each set (two values per cell) */
  double eroded[2];           /* bulk volume eroded into each set (m^3) */
  double bin_halfS, l_maxS;   /* and its bin reach */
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
  double *dnn;                /* distance to the nearest other node of the set in the last depth sum
                               * (0: none within the support) */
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
  unsigned char *eset;        /* set of the entry */
  double *eh, *ex, *eP;       /* two phases, RK4 stage: own depth, other set's depth, P / h^2 */
  ptrdiff_t n_large;
  ptrdiff_t large[SPH_MAX_LARGE], large_bx[SPH_MAX_LARGE], large_by[SPH_MAX_LARGE];
  /* gridded output */
  double *out_h, *out_u, *out_v, *out_p;
  double *out_hs, *out_hw, *out_n, *out_us, *out_vs, *out_uw, *out_vw; /* two phases */
  ptrdiff_t gi0, gi1, gj0, gj1; /* cells gridded last time (empty when gi1 < gi0) */
  int grid_valid;
  /* bookkeeping */
  double t;
  long steps;
  double volume0, outflow, scale;
  diag_origin origin;         /* highest release cell, front threshold */
  double node_steps, rhs_evals, pairs;
  long fallbacks;             /* reflections that had to put a node back (diagnostic) */
};

/* ---------------------------------------------------------------- small helpers */

static inline double sph__max(double a, double b) { return a > b ? a : b; }
static inline double sph__min(double a, double b) { return a < b ? a : b; }

/* r^2 inside the support 2 l: the one test that the gridding's two passes must share. */
static inline int sph__inside(double r2, double l) { return r2 < 4.0 * l * l; }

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
  const basal_bed bb = basal_bed_at(b.zx, b.zy, s->slope_correction);
  b.gc = bb.gc;
  b.cth = bb.cth;
  b.gcx = b.gcy = 0.0;
  if (s->slope_correction && s->curved) {
    terrain_point tp; /* the curvature, for grad(g_c) = -2 g grad(z) . hess(z) / q^2 */
    terrain_sample(&s->bed, x, y, &tp);
    const double c = -2.0 * RO_G / (bb.q * bb.q);
    b.gcx = c * (b.zx * tp.kxx + b.zy * tp.kxy);
    b.gcy = c * (b.zx * tp.kxy + b.zy * tp.kyy);
  }
  return b;
}

/* Bed-tangent speed for the horizontal velocity (U, V) on a bed of gradient (zx, zy) (rheology.h). */
static inline double sph__bed_speed(const sph_solver *s, double zx, double zy, double U, double V)
{
  return rheo_bed_speed(U, V, zx, zy, s->slope_correction);
}

/* Whether node i is over a drainage screen (its cell at the start of the step), where the total
 * basal pore pressure is zero and the grains carry the whole weight (basal_point). */
static inline int sph__on_screen(const sph_solver *s, ptrdiff_t i) { return s->screen && s->screen[s->cell[i]]; }

/* The basal point of one-phase node i of depth h on a bed of cos(theta) cth. */
static inline rheo_point sph__basal(const sph_solver *s, ptrdiff_t i, double h, double cth)
{
  return basal_point(s->rho_s, s->rho_w, s->n, s->rho, cth, h * cth, s->P[i], sph__on_screen(s, i));
}

/* Implicit basal stress over dt on the horizontal velocity (U, V) of one-phase node i of depth h on
 * a bed (zx, zy, cth): the factor (0..1) by which the velocity is scaled, through
 * rheo_horizontal_factor as in the FV solver. */
static inline double sph__friction_factor(const sph_solver *s, ptrdiff_t i, double h, double zx, double zy,
                                          double cth, double U, double V, double dt)
{
  if (h <= s->h_dry) return 0.0;
  const rheo_point pt = sph__basal(s, i, h, cth);
  return rheo_horizontal_factor(&s->rheo, &pt, U, V, zx, zy, s->slope_correction, s->rho * pt.h, dt);
}

/* Submerged unit weight (1 - n)(rho_s - rho_w) g cos(theta) of the column of solid (or mixture)
 * node i (Pa per m of slope-normal thickness), n its porosity: the fluid depth at the node over the
 * column's in two phases, the release porosity in one phase. */
static inline double sph__wsub(const sph_solver *s, ptrdiff_t i)
{
  const double H = s->H[i] + s->Hx[i];
  const double n = s->two ? (H > 0.0 ? s->Hx[i] / H : 0.0) : s->n;
  return basal_wsub(s->rho_s, s->rho_w, n, s->cth[i]);
}

/* The effective overburden (Pa) at the base of the column of solid (or mixture) node i: the basal
 * excess pore pressure of the ratio P = 1. */
static inline double sph__overburden(const sph_solver *s, ptrdiff_t i)
{
  return basal_overburden(sph__wsub(s, i), (s->H[i] + s->Hx[i]) * s->cth[i]);
}

/* The same for the gridded column of cell k: depth H of porosity n. */
static inline double sph__cell_overburden(const sph_solver *s, ptrdiff_t k, double n, double H)
{
  return basal_overburden(basal_wsub(s->rho_s, s->rho_w, n, s->cell_cth[k]), H * s->cell_cth[k]);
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
double sph_eroded_volume(const sph_solver *s) { return s->eroded[0] + s->eroded[1]; }
const double *sph_bed(const sph_solver *s) { return s->bed.z; }
double sph_node_steps(const sph_solver *s) { return s->node_steps; }
double sph_rhs_evals(const sph_solver *s) { return s->rhs_evals; }
double sph_pair_interactions(const sph_solver *s) { return s->pairs; }

static void sph__free_all(sph_solver *s)
{
  if (!s) return;
  double **arrs[] = {&s->wall_w, &s->wall_e, &s->wall_s, &s->wall_n, &s->cell_cth, &s->cell_zx,
                     &s->cell_zy, &s->x, &s->y, &s->u, &s->v, &s->m, &s->P, &s->l, &s->H, &s->dl,
                     &s->dnn, &s->gc, &s->zx, &s->zy, &s->cth, &s->tdef, &s->x0, &s->y0, &s->u0, &s->v0,
                     &s->xs, &s->ys, &s->us, &s->vs, &s->kx, &s->ky, &s->ku, &s->kv, &s->ax, &s->ay,
                     &s->hs, &s->set, &s->out_pp, &s->em, &s->el, &s->eil, &s->eg, &s->ezx, &s->ezy,
                     &s->egx, &s->egy, &s->ecth, &s->eS, &s->out_h, &s->out_u, &s->out_v,
                     &s->out_p, &s->Hx, &s->dch, &s->bh, &s->brho, &s->bsig, &s->bgn,
                     &s->nu, &s->nv, &s->ero_gain, &s->eh, &s->ex, &s->eP, &s->out_hs, &s->out_hw, &s->out_n,
                     &s->out_us, &s->out_vs, &s->out_uw, &s->out_vw, &s->lS,
                     &s->pb, &s->hn0, &s->hs0};
  for (size_t k = 0; k < sizeof arrs / sizeof arrs[0]; ++k) free(*arrs[k]);
  consol_columns_free(s->cols);
  free(s->cin);
  free(s->screen);
  free(s->erodible);
  free(s->ero_dz);
  free(s->ero_f);
  free(s->nset);
  free(s->eset);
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
 * others; those few are the large-node list.
 *
 * One-dimensional floor. In a one-dimensional expansion (a dam break in a strip) the nodes move
 * apart along one direction only; l = kappa sqrt(m / H) grows like the square root of the stretch,
 * the spacing along the stretch like the stretch itself, and past a stretch of about 4 kappa^2 a
 * node keeps only the nodes of its own line across the flow: there l^2 H(l) grows linearly with l
 * (l H = 0.68 m / s for the cubic) and the root of F settles at l = 2.5 s (kappa 1.3), with no
 * neighbour along the expansion, so the pressure gradient that drives the front vanishes and the
 * front nodes coast (docs/sph.md: the Ritter front node stalled at H = 0.276 h_l for every node
 * spacing). The floor is the standard length rule of one dimension, l = eta m_1 / rho_1 (Monaghan
 * 2005, Price 2012) with the node's line density rho_1 = H d_nn (d_nn the distance to its nearest
 * node, the spacing across the expansion) and eta = kappa_1: l is the larger of the two roots,
 * F1(l) = l H(l) - kappa_1 m / d_nn = 0 by one Newton step as well (F1' = sum_J m_J (-G_IJ) r^2 - H).
 * In a lattice or an isotropic spreading d_nn = sqrt(m / H) and the floor (kappa_1 < kappa) is
 * inactive. */
static void sph__lengths(sph_solver *s)
{
  const double cap = SPH_L_CAP * s->kappa * s->spacing;
  const double k2 = s->kappa * s->kappa;
  double lmax = 0.0;
#pragma omp parallel for schedule(static) reduction(max : lmax) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    const double l0 = s->l[i], H = s->H[i], m = s->m[i];
    const double k1s = s->dnn[i] > 0.0 ? s->kappa1 / s->dnn[i] : 0.0;
    const double F = l0 * l0 * H - k2 * m, D = l0 * s->dl[i];
    const double F1 = l0 * H - k1s * m, D1 = s->dl[i] - H;
    const int ok2 = fabs(F) <= SPH_L_TOL * k2 * m, ok1 = k1s > 0.0 && fabs(F1) <= SPH_L_TOL * k1s * m;
    if ((ok2 && (k1s == 0.0 || F1 >= 0.0)) || (ok1 && F >= 0.0)) {
      if (l0 > lmax) lmax = l0;
      continue;
    }
    double l = D > 0.0 ? l0 - F / D : (F < 0.0 ? SPH_L_STEP * l0 : l0 / SPH_L_STEP);
    if (k1s > 0.0) {
      double l1 = D1 > 0.0 ? l0 - F1 / D1 : (F1 < 0.0 ? SPH_L_STEP * l0 : l0 / SPH_L_STEP);
      if (l1 > l) l = l1;
    }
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
      s->eset[p] = s->nset[i];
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

/* Kinds of kernel sum. One phase: SPH_D1 the depth (end of a step), SPH_F1 the depth and the
 * pressure force together (an RK4 stage; P / H^2 = g_c / 2 needs no depth). Two phases (the
 * pressure coefficients P / h^2 of the solid need both depths at both ends of a pair, so a stage
 * takes two sums): SPH_D2 the own-set depth and the other set's depth at the node, SPH_F2 the
 * pressure and coupling forces from the depths of the SPH_D2 sum. SPH_DRAG: the drag parcels of
 * sph__drag (over the same pairs, mirror images included, as SPH_D2's other-set depth). */
enum { SPH_D1 = 0, SPH_F1 = 1, SPH_D2 = 2, SPH_F2 = 3, SPH_DRAG = 4 };

/* Sums of one gather: own-set depth, pressure force, d(l^2 H)/dl / l, the other set's depth with
 * and without mirror images, pairs. */
typedef struct {
  double h, fx, fy, dl, hx, r2n;
  long pairs;
} sph__acc;

/* What the gathering node brings to its pairs. */
typedef struct {
  double li, ili, gi, Pi, kc; /* length, 1/length, g_c, P/h^2 (SPH_F2), coupling factor (SPH_F2) */
  int si;                     /* set */
  ptrdiff_t id;               /* node (SPH_DRAG) */
  double tau, Si;             /* SPH_DRAG: time of the implicit step, the other set's depth */
} sph__who;

static void sph__parcel(const sph_solver *s, ptrdiff_t i, ptrdiff_t k, double tau, double vs[2],
                        double vw[2]);

/* Contribution of entry q at offset (dx, dy) = P - x_q (P the gathering point: the node or one of
 * its mirror images; fsx, fsy = -1 flip the offset back to the node's frame for a mirror image). */
SPH__HOT void sph__pair(const sph_solver *s, const sph_kernel *K, ptrdiff_t q, double dx,
                        double dy, double r2, const sph__who *w, double fsx, double fsy, int mode,
                        sph__acc *a)
{
  const double li = w->li;
  const double lj = s->el[q];
  const double lm = lj > li ? lj : li;
  if (!sph__inside(r2, lm)) return;
  if (mode == SPH_DRAG && s->eset[q] == w->si) return;
  const double r = sqrt(r2);
  double Wi = 0.0, Gi = 0.0, Wj = 0.0, Gj = 0.0;
  if (sph__inside(r2, li)) sph_kernel_wg_inv(K, r, w->ili, &Wi, &Gi);
  a->pairs++;
  if (mode == SPH_D1) {
    a->h += s->em[q] * Wi;
    a->dl -= s->em[q] * Gi * r2;
    if (r2 > 0.0 && r2 < a->r2n) a->r2n = r2;
    return;
  }
  const int same = mode == SPH_F1 || s->eset[q] == w->si;
  if (mode == SPH_D2 && same) {
    a->h += s->em[q] * Wi;
    a->dl -= s->em[q] * Gi * r2;
    if (r2 > 0.0 && r2 < a->r2n) a->r2n = r2;
    return;
  }
  if (lj == li) {
    Wj = Wi;
    Gj = Gi;
  } else if (sph__inside(r2, lj)) {
    sph_kernel_wg_inv(K, r, s->eil[q], &Wj, &Gj);
  }
  if (mode == SPH_D2) {
    /* the other set's depth with the mean kernel W_IK = (W(r, l_I) + W(r, l_K)) / 2 */
    a->hx += s->em[q] * (0.5 * (Wi + Wj));
    return;
  }
  if (mode == SPH_DRAG) {
    /* the parcel of this pair (an image's velocity mirrored); its share of the node: phi_IK =
     * m_K W_IK / S_I for a solid node, psi_KI = m_I W_IK / S_K for a fluid node */
    const double f = s->em[q] * (0.5 * (Wi + Wj)) / w->Si;
    const ptrdiff_t j = s->nb.id[q];
    double vs[2], vw[2];
    if (w->si == 0) {
      vs[0] = s->u[w->id];
      vs[1] = s->v[w->id];
      vw[0] = fsx * s->u[j];
      vw[1] = fsy * s->v[j];
      sph__parcel(s, w->id, j, w->tau, vs, vw);
      a->fx += f * vs[0];
      a->fy += f * vs[1];
    } else {
      vs[0] = fsx * s->u[j];
      vs[1] = fsy * s->v[j];
      vw[0] = s->u[w->id];
      vw[1] = s->v[w->id];
      sph__parcel(s, j, w->id, w->tau, vs, vw);
      a->fx += f * vw[0];
      a->fy += f * vw[1];
    }
    return;
  }
  double c;
  if (mode == SPH_F1) {
    /* -m_J (P_I / H_I^2 + P_J / H_J^2) gradW_IJ, P / H^2 = g_c / 2, gradW_IJ = (G_i + G_j) / 2 d */
    a->h += s->em[q] * Wi;
    c = s->em[q] * 0.25 * (w->gi + s->eg[q]) * (Gi + Gj);
  } else if (same) {
    /* seed 001 Eq. 14, first sum: -m_J (P_I / h_I^2 + P_J / h_J^2) gradW_IJ */
    c = s->em[q] * (w->Pi + s->eP[q]) * (0.5 * (Gi + Gj));
  } else {
    /* coupling through the other set's depth: solid -r g_c grad(h_w), fluid -g_c grad(h_s)
     * (docs/model.md), -kc m_K g_IK gradW_IK with the pair's mean g_c; antisymmetric in mass:
     * rho_s m_I r = rho_w m_I, so the pair's forces cancel */
    c = s->em[q] * w->kc * (0.5 * (w->gi + s->eg[q])) * (0.5 * (Gi + Gj));
  }
  a->fx -= c * fsx * dx;
  a->fy -= c * fsy * dy;
}

/* Gather around the point (px, py) with support 2 li: entries in the bins within max(2 li,
 * 2 bin_half) (which hold every pair with a normal node), then the large entries outside those
 * bins. Entries on the wrong side of an active mirror
 * line (sx (x_q - lx) < 0, likewise y) are skipped: they lie behind the wall. */
SPH__HOT void sph__scan(const sph_solver *s, const sph_kernel *K, double px, double py,
                        const sph__who *w, double fsx, double fsy, double lx, double sx, double ly,
                        double sy, int mode, sph__acc *a)
{
  const sph_neigh *nb = &s->nb;
  ptrdiff_t bx0, bx1, by0, by1;
  sph_neigh_range(nb, px, py, sph__max(2.0 * w->li, 2.0 * s->bin_half), &bx0, &bx1, &by0, &by1);
  for (ptrdiff_t by = by0; by <= by1; ++by) {
    const ptrdiff_t *st = nb->start + by * nb->nbx;
    for (ptrdiff_t q = st[bx0]; q < st[bx1 + 1]; ++q) {
      double dx = px - nb->x[q], dy = py - nb->y[q];
      double r2 = dx * dx + dy * dy;
      if (sx != 0.0 && sx * (nb->x[q] - lx) < 0.0) continue;
      if (sy != 0.0 && sy * (nb->y[q] - ly) < 0.0) continue;
      sph__pair(s, K, q, dx, dy, r2, w, fsx, fsy, mode, a);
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
    sph__pair(s, K, q, dx, dy, dx * dx + dy * dy, w, fsx, fsy, mode, a);
  }
}

/* Images of a coordinate p across the active mirror lines of one axis (ls, ss: position and side
 * of the fluid; n of them): the identity first (with the own scan's constraint cl, cs), then with one
 * line its mirror image; with two lines a < b (a channel of width W = b - a) the whole group they
 * generate, p + 2kW and 2a - p + 2kW (images of images: a strip narrower than two supports is then
 * still a symmetric channel), as far as they lie within reach of the channel, at most SPH_MAX_IMAGES
 * periods on each side. Each image carries the line it lies behind (the constraint of its scan) and
 * the sign of the flip (-1 for a reflection, +1 for a translation). */
typedef struct {
  double q, l, sd, fs;
} sph__img;

static inline int sph__images(double p, const double *ls, const double *ss, int n, double reach,
                              double cl, double cs, sph__img *out)
{
  int m = 0;
  out[m++] = (sph__img){p, cl, cs, 1.0};
  if (n == 1) {
    out[m++] = (sph__img){2.0 * ls[0] - p, ls[0], ss[0], -1.0};
  } else if (n == 2) {
    const double lo = ls[0], hi = ls[1], W = hi - lo;
    for (int k = -SPH_MAX_IMAGES; k <= SPH_MAX_IMAGES; ++k) {
      const double qr = 2.0 * lo - p + 2.0 * k * W, qt = p + 2.0 * k * W;
      if (qr < lo ? lo - qr < reach : qr - hi < reach)
        out[m++] = qr < lo ? (sph__img){qr, lo, ss[0], -1.0} : (sph__img){qr, hi, ss[1], -1.0};
      if (k != 0 && (qt < lo ? lo - qt < reach : qt - hi < reach))
        out[m++] = qt < lo ? (sph__img){qt, lo, ss[0], 1.0} : (sph__img){qt, hi, ss[1], 1.0};
    }
  }
  return m;
}

/* The whole gather of entry p: the node itself and its mirror images across the wall faces near
 * it (the nearest wall face west, east, south and north of its DEM cell along the cell's row and
 * column, when closer than the largest support), single and corner (x and y) images, and in a
 * channel narrower than two supports the images of images (sph__images). */
SPH__HOT sph__acc sph__gather(const sph_solver *s, const sph_kernel *K, ptrdiff_t p, int mode,
                              double tau)
{
  const sph_neigh *nb = &s->nb;
  const double px = nb->x[p], py = nb->y[p];
  sph__who w = {s->el[p], s->eil[p], s->eg[p], 0.0, 0.0, 0, 0, 0.0, 0.0};
  if (mode == SPH_D2 || mode == SPH_F2 || mode == SPH_DRAG) {
    w.si = s->eset[p];
    w.kc = w.si == 0 ? s->r_ws : 1.0;
    if (mode == SPH_F2) w.Pi = s->eP[p];
    w.id = nb->id[p];
    w.tau = tau;
    w.Si = s->Hx[w.id];
  }
  const ptrdiff_t c = s->cell[nb->id[p]];
  const double reach = 2.0 * s->l_max;
  sph__acc a = {0.0, 0.0, 0.0, 0.0, 0.0, INFINITY, 0};
  /* active mirror lines: position, side of the fluid (+1: fluid at larger coordinate) */
  double lxs[2], sxs[2], lys[2], sys[2];
  int nxl = 0, nyl = 0;
  if (px - s->wall_w[c] < reach) { lxs[nxl] = s->wall_w[c]; sxs[nxl++] = 1.0; }
  if (s->wall_e[c] - px < reach) { lxs[nxl] = s->wall_e[c]; sxs[nxl++] = -1.0; }
  if (py - s->wall_s[c] < reach) { lys[nyl] = s->wall_s[c]; sys[nyl++] = 1.0; }
  if (s->wall_n[c] - py < reach) { lys[nyl] = s->wall_n[c]; sys[nyl++] = -1.0; }
  if (nxl == 0 && nyl == 0) {
    sph__scan(s, K, px, py, &w, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, mode, &a);
    return a;
  }
  /* the node's own scan skips nodes behind its nearest walls (one constraint per axis) */
  double clx = nxl ? lxs[0] : 0.0, csx = nxl ? sxs[0] : 0.0;
  double cly = nyl ? lys[0] : 0.0, csy = nyl ? sys[0] : 0.0;
  sph__scan(s, K, px, py, &w, 1.0, 1.0, clx, csx, cly, csy, mode, &a);
  sph__img ix_[2 * (2 * SPH_MAX_IMAGES + 1)], iy_[2 * (2 * SPH_MAX_IMAGES + 1)];
  const int mx = sph__images(px, lxs, sxs, nxl, reach, clx, csx, ix_);
  const int my = sph__images(py, lys, sys, nyl, reach, cly, csy, iy_);
  for (int ix = 0; ix < mx; ++ix)
    for (int iy = 0; iy < my; ++iy) {
      if (ix == 0 && iy == 0) continue;
      sph__scan(s, K, ix_[ix].q, iy_[iy].q, &w, ix_[ix].fs, iy_[iy].fs, ix_[ix].l, ix_[ix].sd,
                iy_[iy].l, iy_[iy].sd, mode, &a);
    }
  return a;
}

/* P_I / h_I^2 of the symmetric pressure sum: fluid g_c / 2; solid (g_c / 2)(1 + (1 - r) h_w / h_s),
 * the solid's own pressure g_c h_s^2 / 2 + (1 - r) g_c h_s h_w / 2 of docs/model.md over h_s^2. */
static inline double sph__pcoef(const sph_solver *s, int set, double g, double h, double hx)
{
  if (set != 0 || !(h > 0.0)) return 0.5 * g;
  return 0.5 * g * (1.0 + (1.0 - s->r_ws) * hx / h);
}

/* Kernel sums of every entry (mode above). SPH_D1 / SPH_D2 at the end of a step: depth (and the
 * other set's depths) stored at the node with the bed at the node; SPH_D2 with dt > 0 is an RK4
 * stage: depths and P / h^2 per entry, for the SPH_F2 sum. SPH_F1 / SPH_F2: stage depth hs and
 * acceleration (ax, ay) of the node with the static friction lock over dt. */
SPH__HOT void sph__sums_k(sph_solver *s, const sph_kernel *K, int mode, int stage, double dt)
{
  const sph_neigh *nb = &s->nb;
  long pairs = 0;
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : pairs) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t p = 0; p < nb->n; ++p) {
    const ptrdiff_t i = nb->id[p];
    sph__acc a = sph__gather(s, K, p, mode, 0.0);
    pairs += a.pairs;
    if (mode == SPH_D1 || mode == SPH_D2) {
      if (stage) {
        s->eh[p] = a.h;
        s->ex[p] = a.hx;
        s->eP[p] = sph__pcoef(s, s->eset[p], s->eg[p], a.h, a.hx);
        continue;
      }
      s->H[i] = a.h;
      s->dl[i] = a.dl;
      s->dnn[i] = a.r2n < INFINITY ? sqrt(a.r2n) : 0.0;
      s->Hx[i] = a.hx;
      s->gc[i] = s->eg[p];
      s->zx[i] = s->ezx[p];
      s->zy[i] = s->ezy[p];
      s->cth[i] = s->ecth[p];
      continue;
    }
    const double h = mode == SPH_F2 ? s->eh[p] : a.h, hx = mode == SPH_F2 ? s->ex[p] : 0.0;
    (void)dt;
    /* -g_c grad(H) (pressure sum and variable-gravity term, H = h_s + h_w in two phases: see
     * docs/sph.md) - g_c grad(z_b) */
    double ax = a.fx + 0.5 * (h + hx) * s->egx[p] - s->eg[p] * s->ezx[p];
    double ay = a.fy + 0.5 * (h + hx) * s->egy[p] - s->eg[p] * s->ezy[p];
    /* one phase: static friction lock. Two phases: none in the stages; the implicit drag and
     * basal stress step holds the solid with the water's push included, and the trapezoidal
     * position update keeps a held node where it is (sph__drag_step) */
    if (mode == SPH_F1 && s->has_yield && s->us[i] == 0.0 && s->vs[i] == 0.0 &&
        sph__friction_factor(s, i, h, s->ezx[p], s->ezy[p], s->ecth[p], dt * ax, dt * ay, dt) == 0.0)
      ax = ay = 0.0; /* at rest and held by the yield stress over this stage */
    s->hs[i] = h;
    s->ax[i] = ax;
    s->ay[i] = ay;
  }
  s->pairs += (double)pairs;
}

/* One instantiation per kernel table and kind of sum, so that both are constants inside. Stage
 * sums (want_force): one-phase SPH_F1; two-phase SPH_D2 then SPH_F2. End of a step: SPH_D1 or
 * SPH_D2 into the node arrays. */
#define SPH__SUMS(KK)                                                                              \
  do {                                                                                             \
    const sph_kernel *K_ = &sph_kernel_table[KK];                                                  \
    if (!s->two && want_force) sph__sums_k(s, K_, SPH_F1, 1, dt);                                  \
    else if (!s->two) sph__sums_k(s, K_, SPH_D1, 0, dt);                                           \
    else if (want_force) {                                                                         \
      sph__sums_k(s, K_, SPH_D2, 1, dt);                                                           \
      sph__sums_k(s, K_, SPH_F2, 1, dt);                                                           \
    } else sph__sums_k(s, K_, SPH_D2, 0, dt);                                                      \
  } while (0)

static void sph__sums(sph_solver *s, int want_force, double dt)
{
  if (s->kernel_kind == SPH_KERNEL_WENDLAND) SPH__SUMS(1);
  else SPH__SUMS(0);
}

/* Bins, bed and depth at the current positions. */
static void sph__settle(sph_solver *s)
{
  sph__bin(s, s->x, s->y);
  sph__sums(s, 0, 0.0);
  s->grid_valid = 0;
  if (s->two) { /* what the next drag step rebuilds its bins with */
    memcpy(s->lS, s->l, (size_t)s->N * sizeof *s->l);
    s->bin_halfS = s->bin_half;
    s->l_maxS = s->l_max;
  }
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
  /* check_case (src/check.c) refused what cannot run: the kernel is known, the lattice has nodes */
  ro_status st = RO_OK;
  const double cv = consol_case_cv(c, r->porosity);
  const int two = c->solver.phases == 2;
  const ro_grid *g = &t->grid;
  sph_lattice lat; /* x0 + (a + 1/2) sp, y0 + (b + 1/2) sp over the grid */
  sph_lattice_count(c, t, r, &lat);
  const double sp = lat.spacing, Lx = (double)g->nx * g->dx, Ly = (double)g->ny * g->dy;
  const ptrdiff_t na = (ptrdiff_t)lat.na, nbl = (ptrdiff_t)lat.nb, N = lat.nodes;
  if (N == 0) /* check_case refuses such a case with the key and its line */
    return ro_error(RO_EINPUT, "sph: [sph] spacing = %g m: no node of the lattice on a released cell", sp);

  sph_solver *s = calloc(1, sizeof *s);
  if (!s) return ro_error(RO_ENOMEM, "sph: out of memory");
  s->kernel_kind = c->sph.kernel;
  s->kappa = c->sph.kappa;
  s->kappa1 = sph__min(s->kappa, SPH_KAPPA_1D);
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
  s->rho = basal_mixture_density(s->rho_s, s->rho_w, s->n);
  s->two = two;
  s->r_ws = two ? s->rho_w / s->rho_s : 0.0;
  s->drag = c->drag;
  if (!two) s->drag.law = DRAG_NONE;
  s->consol = c->consolidation;
  s->cv = cv;
  s->N = N;
  s->n_act = N;
  s->gi1 = s->gj1 = -1;

  /* terrain copy */
  const ptrdiff_t nc = ro_grid_size(g);
  if (!terrain_copy_bed(&s->bed, t)) goto fail_mem;
  double **cells[] = {&s->wall_w, &s->wall_e, &s->wall_s, &s->wall_n, &s->cell_cth,
                      &s->cell_zx, &s->cell_zy, &s->out_h, &s->out_u, &s->out_v, &s->out_p,
                      &s->out_hs, &s->out_hw, &s->out_n, &s->out_us, &s->out_vs, &s->out_uw,
                      &s->out_vw};
  for (size_t k = 0; k < sizeof cells / sizeof cells[0]; ++k)
    if (!(*cells[k] = calloc((size_t)nc, sizeof(double)))) goto fail_mem;
  double **nodes[] = {&s->x, &s->y, &s->u, &s->v, &s->m, &s->P, &s->l, &s->H, &s->dl,
                      &s->dnn, &s->gc, &s->zx, &s->zy, &s->cth, &s->tdef, &s->x0, &s->y0, &s->u0, &s->v0,
                      &s->xs, &s->ys, &s->us, &s->vs, &s->kx, &s->ky, &s->ku, &s->kv, &s->ax,
                      &s->ay, &s->hs, &s->set, &s->out_pp, &s->em, &s->el, &s->eil, &s->eg,
                      &s->ezx, &s->ezy, &s->egx, &s->egy, &s->ecth, &s->eS, &s->Hx,
                      &s->dch, &s->bh, &s->brho, &s->bsig, &s->bgn, &s->nu, &s->nv, &s->ero_gain, &s->eh,
                      &s->ex, &s->eP, &s->lS, &s->pb, &s->hn0, &s->hs0};
  for (size_t k = 0; k < sizeof nodes / sizeof nodes[0]; ++k)
    if (!(*nodes[k] = calloc((size_t)N, sizeof(double)))) goto fail_mem;
  s->act = malloc((size_t)N * sizeof *s->act);
  s->cell = malloc((size_t)N * sizeof *s->cell);
  s->active = malloc((size_t)N);
  s->nset = calloc((size_t)N, 1);
  s->eset = calloc((size_t)N, 1);
  if (!s->act || !s->cell || !s->active || !s->nset || !s->eset) goto fail_mem;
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
  for (ptrdiff_t j = 0; j < g->ny; ++j)
    for (ptrdiff_t i = 0; i < g->nx; ++i) {
      ptrdiff_t k = ro_grid_index(g, i, j);
      double gx, gy;
      terrain_cell_gradient(t, i, j, &gx, &gy);
      s->cell_zx[k] = gx;
      s->cell_zy[k] = gy;
      s->cell_cth[k] = basal_bed_at(gx, gy, s->slope_correction).cth;
    }
  s->origin = diag_release_origin(t, r, s->h_dry);
  s->curved = c->erosion.law != EROSION_NONE; /* erosion reshapes the bed */
  for (ptrdiff_t k = 0; k < nc && !s->curved; ++k) {
    terrain_point tp;
    terrain_sample(t, ro_grid_xc(g, k % g->nx), ro_grid_yc(g, k / g->nx), &tp);
    s->curved = tp.kxx != 0.0 || tp.kxy != 0.0 || tp.kyy != 0.0;
  }

  /* nodes: volume depth * sp^2 with the depth sampled bilinearly, then scaled to the release.
   * Two phases: at each lattice point a solid node of volume (1 - n) depth sp^2 and a fluid node of
   * volume n depth sp^2 (n the release porosity of the point's cell), solid nodes first; each set
   * is scaled to its own release volume sum_c (1 - n_c) d_c dx dy, sum_c n_c d_c dx dy. */
  const double pr = sph__min(1.0, sph__max(0.0, r->pore_pressure));
  double vset[2] = {0.0, 0.0}; /* release volume of each set */
  if (two) {
    for (ptrdiff_t k = 0; k < nc; ++k)
      if (t->kind[k] == TERRAIN_INSIDE && r->depth[k] > 0.0) {
        const double n_c = r->porosity_cell ? r->porosity_cell[k] : r->porosity;
        vset[0] += (1.0 - n_c) * r->depth[k];
        vset[1] += n_c * r->depth[k];
      }
    vset[0] *= g->dx * g->dy;
    vset[1] *= g->dx * g->dy;
  } else {
    vset[0] = r->volume;
  }
  ptrdiff_t n = 0;
  double vsum[2] = {0.0, 0.0};
  for (int set = 0; set <= two; ++set)
    for (ptrdiff_t b = 0; b < nbl; ++b)
      for (ptrdiff_t a = 0; a < na; ++a) {
        double x = g->x0 + ((double)a + 0.5) * sp, y = g->y0 + ((double)b + 0.5) * sp;
        ptrdiff_t i = sph_cell_col(g, x), j = sph_cell_row(g, y);
        if (i < 0 || j < 0 || i >= g->nx || j >= g->ny) continue;
        ptrdiff_t k = j * g->nx + i;
        if (t->kind[k] != TERRAIN_INSIDE || !(r->depth[k] > 0.0)) continue;
        double frac = 1.0;
        if (two) {
          const double n_c = r->porosity_cell ? r->porosity_cell[k] : r->porosity;
          frac = set == 0 ? 1.0 - n_c : n_c;
          if (!(frac > 0.0)) continue;
        }
        s->x[n] = x;
        s->y[n] = y;
        s->m[n] = frac * sph__bilinear(g, r->depth, x, y) * sp * sp;
        s->P[n] = set == 0 ? pr : 0.0;
        s->l[n] = s->kappa * sp;
        s->cell[n] = k;
        s->act[n] = n;
        s->active[n] = 1;
        s->nset[n] = (unsigned char)set;
        s->set[n] = (double)set;
        vsum[set] += s->m[n];
        ++n;
      }
  for (int set = 0; set <= two; ++set) {
    const double sc = vsum[set] > 0.0 ? vset[set] / vsum[set] : 1.0;
    if (set == 0) s->scale = sc;
    else s->scale_w = sc;
    double v0 = 0.0;
    ptrdiff_t kmax = -1;
    for (ptrdiff_t k = 0; k < N; ++k) {
      if (s->nset[k] != set) continue;
      s->m[k] *= sc;
      v0 += s->m[k];
      if (kmax < 0 || s->m[k] > s->m[kmax]) kmax = k;
    }
    /* the rounding of the scaled volumes goes to the largest node (a relative change ~1e-16) */
    if (kmax >= 0) s->m[kmax] += vset[set] - v0;
    v0 = 0.0;
    for (ptrdiff_t k = 0; k < N; ++k)
      if (s->nset[k] == set) v0 += s->m[k];
    s->vol0[set] = v0;
  }
  s->volume0 = s->vol0[0] + s->vol0[1];

  /* depth and smoothing length consistent with each other */
  s->l_max = s->kappa * sp;
  s->bin_half = s->l_max;
  if (t->screen) {
    if (!(s->screen = malloc((size_t)nc))) goto fail_mem;
    memcpy(s->screen, t->screen, (size_t)nc);
  }
  s->erosion = c->erosion;
  if (s->erosion.law != EROSION_NONE && t->erodible) { /* check_case refused erosion without it */
    s->erodible = malloc((size_t)nc * sizeof(double));
    s->ero_dz = calloc((size_t)nc, sizeof(double));
    s->ero_f = calloc(2 * (size_t)nc, sizeof(double));
    if (!s->erodible || !s->ero_dz || !s->ero_f) goto fail_mem;
    memcpy(s->erodible, t->erodible, (size_t)nc * sizeof(double));
  }
  sph__settle(s);
  for (int it = 0; it < SPH_INIT_ITERATIONS; ++it) {
    sph__lengths(s);
    sph__settle(s);
  }
  s->n_solid = 0;
  for (ptrdiff_t k = 0; k < N; ++k) s->n_solid += s->nset[k] == 0;
  if (s->consol.model != CONSOL_NONE) {
    /* carried as the basal excess pressure: P times the submerged weight of the node's column
     * (fv.c's initial value), and the fd columns in the first mode cos(pi zeta / 2) (seed 001
     * Eq. 19), drained at the base over a screen */
    for (ptrdiff_t k = 0; k < s->n_solid; ++k)
      s->pb[k] = s->P[k] * sph__overburden(s, k);
    if (s->consol.model == CONSOL_FD) {
      st = consol_columns_alloc(&s->cols, s->n_solid, c->consolidation.nz,
                                c->consolidation.integrator, c->consolidation.rtol,
                                c->consolidation.atol);
      if (st != RO_OK) {
        sph__free_all(s);
        return st;
      }
      if (!(s->cin = calloc((size_t)s->n_solid, sizeof *s->cin))) goto fail_mem;
      const ptrdiff_t nz = c->consolidation.nz;
      for (ptrdiff_t k = 0; k < s->n_solid; ++k) {
        double *col = consol_column(s->cols, k);
        basal_first_mode(col, nz, s->pb[k]);
        if (s->screen && s->screen[s->cell[k]]) col[0] = s->pb[k] = 0.0;
      }
    }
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
    double fac = sph__friction_factor(s, i, h, s->zx[i], s->zy[i], s->cth[i], s->u[i], s->v[i], tf);
    if (!second && fac == 0.0 && s->has_yield) {
      /* the time the yield stress needed to stop the node */
      const rheo_point pt = sph__basal(s, i, h, s->cth[i]);
      const double vb = sph__bed_speed(s, s->zx[i], s->zy[i], s->u[i], s->v[i]);
      s->tdef[i] = basal_unused_time(dt, vb, s->rho, pt.h, rheo_tau_yield(&s->rheo, &pt));
    }
    s->u[i] *= fac;
    s->v[i] *= fac;
  }
}

/* ---------------------------------------------------------------- consolidation */

/* Consolidation over dt at the end of a step (src/common/consol; docs/sph.md): the basal excess
 * pressure of each solid (or mixture) node's column with the source rho'_d g_n Dh/Dt, Dh/Dt the
 * column's thickness change following the node at constant porosity,
 *   Dh/Dt = h_mid ln(H_s(t + dt) / H_s(t)) / dt   (H_s the node's own kernel-sum depth: -h div v),
 * h_mid the mean of the slope-normal column thickness at both ends. The node is the material point:
 * nothing is transported between nodes. Cosine mode: closed form (seed 001 Eqs. 15-25); fd: the
 * node's column by consol_columns_advance, drained base over a screen. Then P = p_b / (rho'_d g_n h),
 * clamped to [0, 1], for the basal stress (fv.c's ratio). */
static ro_status sph__consolidation(sph_solver *s, double dt)
{
  const int fd = s->consol.model == CONSOL_FD;
#pragma omp parallel for schedule(static) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    const ptrdiff_t i = s->act[k];
    if (i >= s->n_solid) continue;
    const double hn1 = (s->H[i] + s->Hx[i]) * s->cth[i], hm = 0.5 * (s->hn0[i] + hn1);
    const int wet = s->H[i] > s->h_dry && s->hs0[i] > s->h_dry;
    if (fd) s->cin[i].active = wet;
    if (!wet) continue;
    const double w = sph__wsub(s, i), dhdt = dt > 0.0 ? hm * log(s->H[i] / s->hs0[i]) / dt : 0.0;
    if (fd) {
      const double n = s->two ? s->Hx[i] / (s->H[i] + s->Hx[i]) : s->n;
      s->cin[i] = (consol_input){.h = hm, .dhdt = dhdt, .dndt = 0.0, .rho_g = w,
                                 .em = s->consol.e_m / (1.0 - n), .cv = 0.0,
                                 .drained_base = s->screen ? s->screen[s->cell[i]] : 0, .active = 1};
    } else {
      s->pb[i] = consol_cosine_step(s->pb[i], consol_beta(s->cv, hm), w * dhdt, dt);
    }
  }
  if (fd) {
    /* nodes that left the domain keep their columns, inactive */
    for (ptrdiff_t i = 0; i < s->n_solid; ++i)
      if (!s->active[i]) s->cin[i].active = 0;
    ro_status st = consol_columns_advance(s->cols, s->cin, s->cv, dt, NULL);
    if (st != RO_OK) return st;
  }
#pragma omp parallel for schedule(static) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    const ptrdiff_t i = s->act[k];
    if (i >= s->n_solid) continue;
    if (fd && s->cin[i].active) s->pb[i] = consol_column(s->cols, i)[0];
    s->P[i] = basal_ratio(s->pb[i], sph__overburden(s, i));
  }
  return RO_OK;
}

/* ---------------------------------------------------------------- drag (two phases) */

/* Drag between the sets and the basal stress on the solid, implicit over tau (docs/sph.md "Drag").
 * Every pair (I solid, K fluid) within the mean kernel W_IK = (W(r, l_I) + W(r, l_K)) / 2 (mirror
 * images included, as in the kernel sums) is a parcel: the fraction phi_IK = m_K W_IK / S_I of
 * solid node I (S_I = sum_K m_K W_IK, the fluid depth at I of the end-of-step sum) and the
 * fraction psi_KI = m_I W_IK / S_K of fluid node K (S_K = sum_I m_I W_IK, the solid depth at K).
 * Per unit area of its solid part the parcel holds rho_s h_s of solid and rho_w h_s S_I / S_K of
 * fluid (the ratio of its two masses); stiff_solve (src/common/stiff.c, fv.c's point solve)
 * advances it over tau with the drag C H of node I and the basal stress of node I's column, the
 * backward-Euler system of stiff.h. The parcel keeps its momentum (up to the basal stress on its
 * solid), and each node takes the mass-weighted mean of its parcels: v_I = sum_K phi_IK v_s,IK,
 * v_K = sum_I psi_KI v_w,IK. Both sides evaluate a parcel with the same numbers (this function,
 * not inlined, on the same inputs), so the momentum the sets exchange cancels to round-off; with a
 * mirror image the partner's velocity is mirrored, and the wall takes part as it does in the
 * pressure. vs, vw: the solid's and the fluid's velocities in, the parcel's velocities out. */
static __attribute__((noinline)) void sph__parcel(const sph_solver *s, ptrdiff_t i, ptrdiff_t k,
                                                  double tau, double vs[2], double vw[2])
{
  if (s->H[i] <= s->h_dry) { /* a dry solid node is at rest (as a dry FV cell) */
    vs[0] = vs[1] = 0.0;
    return;
  }
  stiff_point c = {.m_s = s->rho_s * s->H[i], .zx = s->zx[i], .zy = s->zy[i], .cth = s->cth[i],
                   .project = s->slope_correction};
  /* k < 0: no fluid, the basal stress alone (also when a wall's mirror lines hide the pair from
   * one of its ends, so that the partner's other-set depth holds no pair) */
  if (k >= 0 && s->Hx[k] > 0.0) {
    c.m_w = s->rho_w * s->H[i] * (s->Hx[i] / s->Hx[k]);
    c.c_h = s->dch[i];
  }
  rheo_point b = {s->bh[i], s->brho[i], s->bsig[i], s->bgn[i]};
  stiff_solve(&s->rheo, s->rheo.law != RHEO_NONE ? &b : NULL, &c, tau, vs, vw, 0);
}

/* The new velocity of entry p: the mean of its parcels (a solid node alone takes the basal stress
 * alone; a fluid node without solid keeps its velocity). */
SPH__HOT void sph__drag_node(const sph_solver *s, const sph_kernel *K, ptrdiff_t p, double tau,
                             double out[2])
{
  const ptrdiff_t i = s->nb.id[p];
  if (!(s->Hx[i] > 0.0)) {
    double vs[2] = {s->u[i], s->v[i]}, vw[2] = {0.0, 0.0};
    if (s->eset[p] == 0) sph__parcel(s, i, -1, tau, vs, vw);
    out[0] = vs[0];
    out[1] = vs[1];
    return;
  }
  sph__acc a = sph__gather(s, K, p, SPH_DRAG, tau);
  out[0] = a.fx;
  out[1] = a.fy;
}

SPH__HOT void sph__drag_k(sph_solver *s, const sph_kernel *K, double tau)
{
  const sph_neigh *nb = &s->nb;
  /* per solid node: drag per unit area C H and the basal point of its column */
#pragma omp parallel for schedule(static) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    const ptrdiff_t i = s->act[k];
    if (s->nset[i] != 0) continue;
    const double hs = s->H[i], hw = s->Hx[i], H = hs + hw;
    const double n = H > 0.0 ? hw / H : 0.0, Hn = H * s->cth[i];
    s->dch[i] = s->drag.law != DRAG_NONE && hw > 0.0
                    ? drag_coefficient(&s->drag, s->rho_s, s->rho_w, n) * H : 0.0;
    const rheo_point b = basal_point(s->rho_s, s->rho_w, n, basal_mixture_density(s->rho_s, s->rho_w, n),
                                     s->cth[i], Hn, s->P[i], sph__on_screen(s, i));
    s->bh[i] = b.h;
    s->brho[i] = b.rho;
    s->bgn[i] = b.g_n;
    s->bsig[i] = b.sigma_eff;
  }
#pragma omp parallel for schedule(dynamic, 256) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t p = 0; p < nb->n; ++p) {
    double o[2];
    sph__drag_node(s, K, p, tau, o);
    s->nu[nb->id[p]] = o[0];
    s->nv[nb->id[p]] = o[1];
  }
#pragma omp parallel for schedule(static) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    const ptrdiff_t i = s->act[k];
    s->u[i] = s->nu[i];
    s->v[i] = s->nv[i];
  }
}

/* Two phases: drag and basal stress over tau on the bins, lengths and depths of the last
 * end-of-step sum (the positions have not moved since). Nothing to do without drag or basal
 * stress. */
static void sph__drag(sph_solver *s, double tau)
{
  if (s->drag.law == DRAG_NONE && s->rheo.law == RHEO_NONE) return;
  if (s->kernel_kind == SPH_KERNEL_WENDLAND) sph__drag_k(s, &sph_kernel_table[1], tau);
  else sph__drag_k(s, &sph_kernel_table[0], tau);
}

/* Two phases, after the RK4 step: the explicit velocity v* = the RK4 velocity (u, v) goes through
 * the implicit drag and basal stress over the whole dt on the configuration at the start of the
 * step (the bins, lengths and depths of the last end-of-step sum, rebuilt as they were, so that
 * the parcel weights sum to one), v^{n+1} = I_dt(v*), and the nodes move with the trapezoidal rule
 * x^{n+1} = x^n + dt (v^n + v^{n+1}) / 2. Backward Euler over dt gives the forced equilibrium of a
 * stiff drag exactly (Darcy seepage through a solid held by friction), and the positions follow
 * the velocities the drag leaves: moving the nodes with the free RK4 velocities would let the
 * water drift by a dt^2 / 2 per step (g sin(theta) dt / 2 instead of the seepage velocity). A solid
 * node held at rest (v^n = v^{n+1} = 0) does not move at all. */
static void sph__drag_step(sph_solver *s, double dt)
{
  double *lnew = s->l;
  const double bh = s->bin_half, lm = s->l_max;
  s->l = s->lS;
  s->bin_half = s->bin_halfS;
  s->l_max = s->l_maxS;
  sph__bin(s, s->x0, s->y0);
  sph__drag(s, dt);
  s->l = lnew;
  s->bin_half = bh;
  s->l_max = lm;
  const double h2 = 0.5 * dt;
#pragma omp parallel for schedule(static) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    s->x[i] = s->x0[i] + h2 * (s->u0[i] + s->u[i]);
    s->y[i] = s->y0[i] + h2 * (s->v0[i] + s->v[i]);
  }
}

/* ---------------------------------------------------------------- time step */

static int sph__erosion(sph_solver *s, double dt);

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
    ptrdiff_t in = sph_cell_col(g, s->x[i]), jn = sph_cell_row(g, s->y[i]);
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
      in = sph_cell_col(g, s->x[i]);
      jn = sph_cell_row(g, s->y[i]);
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
    else {
      s->outflow += s->m[i];
      s->out_set[s->nset[i]] += s->m[i];
    }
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
    double r = (hypot(s->u[i], s->v[i]) + sqrt(s->gc[i] * (s->H[i] + s->Hx[i]))) / s->l[i];
    if (r > rate) rate = r;
  }
  double dt = rate > 0.0 ? s->cfl / rate : s->dt_max;
  if (!(dt <= s->dt_max)) dt = s->dt_max;
  if (dt > dt_limit) dt = dt_limit;
  s->node_steps += (double)s->n_act;
  s->rhs_evals += 4.0 * (double)s->n_act;

  /* one phase: Strang splitting, basal stress dt/2, RK4 over dt, basal stress dt/2; two phases:
   * RK4 over dt for the explicit velocity, then drag and basal stress implicit over dt, then the
   * positions (sph__drag_step; docs/sph.md) */
  /* erosion by Strang splitting around the step (as fv.c): dt/2 here, dt/2 at the end; it grows
   * node volumes, so the depths (and the drag normalisers) are summed again */
  if (s->erodible && sph__erosion(s, 0.5 * dt)) sph__settle(s);
  if (s->consol.model != CONSOL_NONE)
    for (ptrdiff_t k = 0; k < s->n_act; ++k) {
      const ptrdiff_t i = s->act[k];
      s->hn0[i] = (s->H[i] + s->Hx[i]) * s->cth[i];
      s->hs0[i] = s->H[i];
    }
  if (!s->two) sph__friction(s, 0.5 * dt, 0);
  sph__rk4(s, dt);
  if (s->two) sph__drag_step(s, dt);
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
  if (s->erodible && s->n_act > 0 && sph__erosion(s, 0.5 * dt)) sph__settle(s);
  if (s->consol.model != CONSOL_NONE) {
    ro_status cst = sph__consolidation(s, dt);
    if (cst != RO_OK) return cst;
  }
  if (!s->two) sph__friction(s, 0.5 * dt, 1);

  /* no NaN or runaway leaves a step unnoticed */
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    const diag_state bad = isfinite(s->H[i]) ? diag_check_state(1.0, s->u[i], s->v[i], 1) : DIAG_STATE_NONFINITE;
    if (bad)
      return ro_error(RO_EUNSTABLE,
                      "sph: the solution became unstable at t = %.6g s (step %ld, dt = %.3g s) at "
                      "node %td at x = %.3f m, y = %.3f m: %s",
                      s->t, s->steps, dt, i, s->x[i], s->y[i],
                      diag_state_text(bad));
  }
  return RO_OK;
}

/* ---------------------------------------------------------------- gridding and output */

/* Weight of entry p on the cell centre (xc, yc): W(x_c - x_I, l_I) plus the kernel of the node's
 * mirror images across the wall faces within its support (the same mirror lines as the kernel
 * sums; in a channel narrower than two supports the images of images of sph__images), so that a
 * wall folds the kernel back instead of truncating it; 0 beyond the support or behind one of those
 * walls (the node itself is the nearest of its images to any inside point). Both passes of the gridding call this one function, so the weights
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
  const int x2 = x - s->wall_w[c] < reach && s->wall_e[c] - x < reach;
  const int y2 = y - s->wall_s[c] < reach && s->wall_n[c] - y < reach;
  if (x2 || y2) { /* a channel narrower than two supports: the images of images as in the sums */
    const double lsx[2] = {s->wall_w[c], s->wall_e[c]}, lsy[2] = {s->wall_s[c], s->wall_n[c]};
    const double one[2] = {1.0, -1.0};
    sph__img ix_[2 * (2 * SPH_MAX_IMAGES + 1)], iy_[2 * (2 * SPH_MAX_IMAGES + 1)];
    const int mx = x2 ? sph__images(x, lsx, one, 2, reach, 0.0, 0.0, ix_)
                      : sph__images(x, &lx, one, hx, reach, 0.0, 0.0, ix_);
    const int my = y2 ? sph__images(y, lsy, one, 2, reach, 0.0, 0.0, iy_)
                      : sph__images(y, &ly, one, hy, reach, 0.0, 0.0, iy_);
    double w = 0.0;
    for (int ix = 0; ix < mx; ++ix)
      for (int iy = 0; iy < my; ++iy) {
        const double ex = xc - ix_[ix].q, ey = yc - iy_[iy].q, e2 = ex * ex + ey * ey;
        if (sph__inside(e2, l)) {
          sph_kernel_wg(K, sqrt(e2), l, &W, &G);
          w += W;
        }
      }
    return w;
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
      if (s->two)
        s->out_hs[k] = s->out_hw[k] = s->out_n[k] = s->out_us[k] = s->out_vs[k] = s->out_uw[k] =
            s->out_vw[k] = 0.0;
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
  ptrdiff_t ci0 = sph_cell_col(g, xlo - reach), ci1 = sph_cell_col(g, xhi + reach);
  ptrdiff_t cj0 = sph_cell_row(g, ylo - reach), cj1 = sph_cell_row(g, yhi + reach);
  if (ci0 < 0) ci0 = 0;
  if (cj0 < 0) cj0 = 0;
  if (ci1 > nx - 1) ci1 = nx - 1;
  if (cj1 > g->ny - 1) cj1 = g->ny - 1;
  const double R = sph__max(2.0 * s->bin_half, 0.5 * hypot(g->dx, g->dy));
  const double cell_area = g->dx * g->dy;
  const int consol = s->consol.model != CONSOL_NONE; /* grid the carried pressure itself */
#pragma omp parallel for schedule(dynamic, 4) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t j = cj0; j <= cj1; ++j) {
    const double yc = ro_grid_yc(g, j);
    for (ptrdiff_t i = ci0; i <= ci1; ++i) {
      const ptrdiff_t k = j * nx + i;
      if (s->bed.kind[k] != TERRAIN_INSIDE) continue;
      const double xc = ro_grid_xc(g, i);
      double vol = 0.0, mu = 0.0, mv = 0.0, mp = 0.0;
      double vw = 0.0, mwu = 0.0, mwv = 0.0; /* two phases: the fluid set's part */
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
            if (s->eset[q]) {
              vw += wq;
              mwu += wq * s->u[id];
              mwv += wq * s->v[id];
              continue;
            }
            vol += wq;
            mu += wq * s->u[id];
            mv += wq * s->v[id];
            mp += wq * (consol ? s->pb[id] : s->P[id]);
          }
        }
      }
      if (!s->two) {
        const double h = vol / cell_area;
        s->out_h[k] = h;
        if (vol > 0.0) {
          s->out_u[k] = mu / vol;
          s->out_v[k] = mv / vol;
          s->out_p[k] = consol ? mp / vol : (mp / vol) * sph__cell_overburden(s, k, s->n, h);
        }
        continue;
      }
      /* two phases: each set's depth and velocity; the mass-weighted mixture velocity; porosity
       * h_w / H; the basal excess pore pressure of the solid's P with the cell's porosity */
      const double hs = vol / cell_area, hw = vw / cell_area, H = hs + hw;
      s->out_h[k] = H;
      s->out_hs[k] = hs;
      s->out_hw[k] = hw;
      if (vol > 0.0) {
        s->out_us[k] = mu / vol;
        s->out_vs[k] = mv / vol;
      }
      if (vw > 0.0) {
        s->out_uw[k] = mwu / vw;
        s->out_vw[k] = mwv / vw;
      }
      if (H > 0.0) {
        const double ms = s->rho_s * vol, mw = s->rho_w * vw, n = hw / H;
        s->out_n[k] = n;
        s->out_u[k] = (s->rho_s * mu + s->rho_w * mwu) / (ms + mw);
        s->out_v[k] = (s->rho_s * mv + s->rho_w * mwv) / (ms + mw);
        if (vol > 0.0)
          s->out_p[k] = consol ? mp / vol : (mp / vol) * sph__cell_overburden(s, k, n, H);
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

/* Erosion over dt (half a step, at both ends of a step; Hungr's law, src/common/erosion.c;
 * docs/sph.md): on the
 * gridded flow, each cell erodes dz = erosion_depth(E_s, H, |v|, dt, left) (H the gridded vertical
 * depth, |v| the bed-tangent speed of the gridded velocity, the solid's in two phases, as fv.c),
 * the bed and the erodible depth are lowered by dz, and the bulk volume dz dx dy joins the nodes
 * that make up the cell, in proportion to their share of its gridded volume (the gridding's own
 * weights): node I grows by m_I sum_c (w_cI / S_I) f_c, f_c = dz / h_c, so the nodes take exactly
 * what the cells lost (round-off). Two phases: (1 - n_b) dz to the solid set and n_b dz to the fluid
 * set by their own gridded depths (where a cell holds no fluid its share goes to the solid). The
 * eroded material joins at rest: each node keeps its momentum (erosion_entrain). Returns 1 if
 * anything was eroded. */
static int sph__erosion(sph_solver *s, double dt)
{
  sph__grid(s);
  const ro_grid *g = &s->bed.grid;
  const ptrdiff_t nx = g->nx;
  if (s->gi1 < s->gi0) return 0;
#pragma omp parallel for schedule(static) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t j = s->gj0; j <= s->gj1; ++j)
    for (ptrdiff_t i = s->gi0; i <= s->gi1; ++i) {
      const ptrdiff_t k = j * nx + i;
      s->ero_dz[k] = s->ero_f[2 * k] = s->ero_f[2 * k + 1] = 0.0;
      if (s->bed.kind[k] != TERRAIN_INSIDE || !(s->out_h[k] > s->h_dry)) continue;
      const double U = s->two ? s->out_us[k] : s->out_u[k], V = s->two ? s->out_vs[k] : s->out_v[k];
      const double speed = rheo_bed_speed(U, V, s->cell_zx[k], s->cell_zy[k], s->slope_correction);
      const double dz = erosion_depth(&s->erosion, s->out_h[k], speed, dt, s->erodible[k]);
      if (!(dz > 0.0)) continue;
      s->erodible[k] = dz == s->erodible[k] ? 0.0 : s->erodible[k] - dz;
      s->bed.z[k] -= dz;
      s->ero_dz[k] = dz;
      if (!s->two) {
        s->ero_f[2 * k] = dz / s->out_h[k];
        continue;
      }
      double dhs, dhw;
      erosion_split(&s->erosion, dz, &dhs, &dhw);
      if (s->out_hw[k] > 0.0 && s->out_hs[k] > 0.0) {
        s->ero_f[2 * k] = dhs / s->out_hs[k];
        s->ero_f[2 * k + 1] = dhw / s->out_hw[k];
      } else if (s->out_hs[k] > 0.0) {
        s->ero_f[2 * k] = dz / s->out_hs[k];
      } else {
        s->ero_f[2 * k + 1] = dz / s->out_hw[k];
      }
    }
  /* each node's share, gathered over the cells of its support (the gridding's weights) */
  const sph_neigh *nb = &s->nb;
  const sph_kernel *K = &sph_kernel_table[s->kernel_kind == SPH_KERNEL_WENDLAND ? 1 : 0];
#pragma omp parallel for schedule(dynamic, 256) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t p = 0; p < nb->n; ++p) {
    const ptrdiff_t id = nb->id[p], set = s->eset[p];
    double f = 0.0;
    if (s->eS[p] > 0.0) {
      const double x = nb->x[p], y = nb->y[p], l = s->el[p];
      ptrdiff_t i0 = (ptrdiff_t)floor((x - 2.0 * l - g->x0) / g->dx - 0.5);
      ptrdiff_t i1 = (ptrdiff_t)ceil((x + 2.0 * l - g->x0) / g->dx - 0.5);
      ptrdiff_t j0 = (ptrdiff_t)floor((y - 2.0 * l - g->y0) / g->dy - 0.5);
      ptrdiff_t j1 = (ptrdiff_t)ceil((y + 2.0 * l - g->y0) / g->dy - 0.5);
      if (i0 < s->gi0) i0 = s->gi0;
      if (j0 < s->gj0) j0 = s->gj0;
      if (i1 > s->gi1) i1 = s->gi1;
      if (j1 > s->gj1) j1 = s->gj1;
      for (ptrdiff_t j = j0; j <= j1; ++j)
        for (ptrdiff_t i = i0; i <= i1; ++i) {
          const ptrdiff_t k = j * nx + i;
          const double fc = s->ero_f[2 * k + set];
          if (fc == 0.0 || s->bed.kind[k] != TERRAIN_INSIDE) continue;
          f += sph__grid_weight(s, K, p, ro_grid_xc(g, i), ro_grid_yc(g, j)) / s->eS[p] * fc;
        }
    } else {
      const ptrdiff_t k = s->cell[id], ci = k % nx, cj = k / nx; /* all to its own cell */
      if (ci >= s->gi0 && ci <= s->gi1 && cj >= s->gj0 && cj <= s->gj1) f = s->ero_f[2 * k + set];
    }
    s->ero_gain[id] = f * s->m[id];
  }
  double gain[2] = {0.0, 0.0};
  for (ptrdiff_t k = 0; k < s->n_act; ++k) { /* serial: a deterministic sum */
    const ptrdiff_t i = s->act[k];
    const double dm = s->ero_gain[i];
    if (!(dm > 0.0)) continue;
    const double m1 = s->m[i] + dm, r = s->m[i] / m1;
    s->u[i] *= r; /* the momentum m v is kept (erosion_entrain) */
    s->v[i] *= r;
    if (s->consol.model != CONSOL_NONE) s->hs0[i] /= r; /* growth is not compression */
    s->m[i] = m1;
    gain[s->nset[i]] += dm;
  }
  s->eroded[0] += gain[0];
  s->eroded[1] += gain[1];
  if (gain[0] == 0.0 && gain[1] == 0.0) return 0;
  for (ptrdiff_t p = 0; p < nb->n; ++p) s->em[p] = s->m[nb->id[p]];
  /* bed gradients of the region (and one cell around it) from the lowered bed */
  const ptrdiff_t a0 = s->gi0 > 0 ? s->gi0 - 1 : 0, a1 = s->gi1 < nx - 1 ? s->gi1 + 1 : nx - 1;
  const ptrdiff_t b0 = s->gj0 > 0 ? s->gj0 - 1 : 0, b1 = s->gj1 < g->ny - 1 ? s->gj1 + 1 : g->ny - 1;
  for (ptrdiff_t j = b0; j <= b1; ++j)
    for (ptrdiff_t i = a0; i <= a1; ++i) {
      const ptrdiff_t k = j * nx + i;
      double gx, gy;
      terrain_cell_gradient(&s->bed, i, j, &gx, &gy);
      s->cell_zx[k] = gx;
      s->cell_zy[k] = gy;
      s->cell_cth[k] = basal_bed_at(gx, gy, s->slope_correction).cth;
    }
  s->grid_valid = 0;
  return 1;
}

void sph_frame(sph_solver *s, output_frame *fr)
{
  sph__grid(s);
  memset(fr, 0, sizeof *fr);
  fr->depth = s->out_h;
  fr->velocity_x = s->out_u;
  fr->velocity_y = s->out_v;
  fr->pore_pressure_base = s->out_p;
  if (s->two) {
    fr->depth_solid = s->out_hs;
    fr->depth_fluid = s->out_hw;
    fr->porosity = s->out_n;
    fr->velocity_solid_x = s->out_us;
    fr->velocity_solid_y = s->out_vs;
    fr->velocity_fluid_x = s->out_uw;
    fr->velocity_fluid_y = s->out_vw;
  }
}

void sph_nodes(sph_solver *s, output_nodes *nd)
{
#pragma omp parallel for schedule(static) if (s->n_act > SPH_OMP_MIN)
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    if (s->consol.model != CONSOL_NONE) {
      s->out_pp[i] = s->nset[i] == 0 ? s->pb[i] : 0.0; /* the carried basal excess pressure */
    } else if (s->nset[i] == 0) { /* the mixture's or the solid's column (the fluid's depth at it) */
      s->out_pp[i] = s->P[i] * sph__overburden(s, i);
    } else {
      s->out_pp[i] = 0.0; /* fluid nodes carry no excess pore pressure of their own */
    }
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

/* The cells gridded last time, as a box for the diagnostics of diag.h. */
static diag_box sph__gridded(const sph_solver *s) { return (diag_box){s->gi0, s->gi1, s->gj0, s->gj1}; }

void sph_diag(sph_solver *s, output_diag *d)
{
  sph__grid(s);
  double vol = 0.0, ke = 0.0, hs = 0.0, hsum = 0.0, vmax = 0.0;
  double vset[2] = {0.0, 0.0};
  /* serial in node order: deterministic sums whatever the thread count */
  for (ptrdiff_t k = 0; k < s->n_act; ++k) {
    ptrdiff_t i = s->act[k];
    double m = s->m[i];
    vol += m;
    vset[s->nset[i]] += m;
    double sp = sph__bed_speed(s, s->zx[i], s->zy[i], s->u[i], s->v[i]);
    ke += 0.5 * m * sp * sp * (!s->two ? s->rho : s->nset[i] ? s->rho_w : s->rho_s);
    if (sp > s->u_stop) {
      hs += m * sp;
      hsum += m;
    }
    if (s->H[i] > s->h_dry && sp > vmax) vmax = sp;
  }
  memset(d, 0, sizeof *d);
  d->volume = vol;
  if (!s->two) {
    d->volume_solid = (1.0 - s->n) * vol;
    d->volume_fluid = s->n * vol;
    d->mass_error = diag_mass_error(vol, s->volume0, s->outflow, s->eroded[0]);
  } else {
    d->volume_solid = vset[0];
    d->volume_fluid = vset[1];
    d->mass_error = diag_mass_error_worst(2, vset, s->vol0, s->out_set, s->eroded);
  }
  d->kinetic_energy = ke;
  d->front_position = diag_front(&s->bed.grid, s->out_h, s->origin.h_front, sph__gridded(s));
  d->mean_speed = hsum > 0.0 ? hs / hsum : 0.0;
  d->max_speed = vmax;
  d->volume_outflow = s->outflow;
  d->volume_eroded = s->eroded[0] + s->eroded[1];
  d->volume_clipped = 0.0; /* node volumes are never clipped */
}

double sph_runout(sph_solver *s)
{
  sph__grid(s);
  return diag_runout(&s->bed.grid, s->out_h, s->origin.h_front, s->origin.x_top, s->origin.y_top,
                     sph__gridded(s));
}
