/* fv.c -- finite-volume shallow-flow solver, one phase (mixture) or two phases (solid + water);
 * see fv.h, docs/model.md (the equations) and docs/numerics.md (the scheme).
 *
 * Phase 0 is the mixture (one-phase runs) or the solid skeleton (two-phase runs), phase 1 the pore
 * water. Per cell and phase: depth h_a, momentum h_a u_a, h_a v_a (vertical depth, horizontal
 * velocity); phase 0 also carries h_0 P, P the relative basal excess pore pressure. With
 * r = rho_w / rho_s (0 in one-phase runs), g_c = g cos^2(theta) (docs/model.md):
 *   solid:  d(h0 u0)/dt + div(h0 u0 u0) + grad(g_c h0^2/2 + (1-r) g_c h0 h1/2)
 *             = -g_c h0 grad(z) - r g_c h0 grad(h1) + (variable-g_c terms) + (R - T0) / rho_s
 *   water:  d(h1 u1)/dt + div(h1 u1 u1) + grad(g_c h1^2/2) = -g_c h1 grad(z + h0) + ... - R / rho_w
 * with the drag R and the basal stress T0 applied by Strang splitting. */
#include "fv.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "consol.h"
#include "drag.h"
#include "erosion.h"
#include "rheology.h"
#include "stiff.h"

#define FV_G 9.81
#define FV_HALO 2
/* A depth-averaged speed above this is taken as a sign of instability (m/s). */
#define FV_MAX_SPEED 1000.0
#define FV_MAX_SPEED_TEXT "1000"
#define FV_NPH 2

struct fv_solver {
  /* parameters */
  ptrdiff_t nx, ny, W;       /* W = nx + 2 * halo: padded row length */
  double dx, dy;
  double cfl, dt_max, h_dry, h_front, u_stop;
  int order;
  limiter_kind limiter;
  int slope_correction;
  int nph;                   /* 1: mixture; 2: solid (phase 0) and water (phase 1) */
  rheo_params rheo;
  int has_yield;             /* the law has a yield stress: static friction lock on (phase 0) */
  drag_params drag;
  consol_params consol;      /* model: none (P carried as a ratio), cosine or fd (dp_b carried) */
  double cv;                 /* consolidation coefficient (m^2/s) */
  consol_columns *cols;      /* fd model: one column per cell (compact index), carried with phase 0 */
  consol_input *cin;         /* fd model: per-column inputs of an advance */
  ptrdiff_t nz;              /* fd model: points per column */
  double *colp0, *colpn;     /* fd model: column values at the step start / of the new stage */
  unsigned char *screen;     /* drainage screens (compact), or NULL */
  double rho_s, rho_w, n0, rho; /* grains, fluid, release porosity, release mixture density */
  double rho_ph[FV_NPH];     /* density of each phase's momentum: rho (one phase) or rho_s, rho_w */
  double r;                  /* rho_w / rho_s in two-phase runs, 0 in one-phase runs */
  double x0, y0;
  /* geometry (padded) */
  unsigned char *kind;       /* TERRAIN_* per cell; ghosts take the boundary kind */
  double *z, *zx, *zy, *gc, *cth;
  /* state (padded) per phase; the step-start copy; the stage results. hp is h0 P (ratio, consolidation
   * none) or h0 dp_b (Pa m, cosine model): a quantity of phase 0, transported with its mass flux */
  double *h[FV_NPH], *hu[FV_NPH], *hv[FV_NPH], *hp;
  double *h0[FV_NPH], *hu0[FV_NPH], *hv0[FV_NPH], *hp0;
  double *nh[FV_NPH], *nhu[FV_NPH], *nhv[FV_NPH], *nhp;
  double *tdef;              /* one phase: friction time deferred to the second half-step (s) */
  /* primitives of wet phases, per stage; pe = z + h0 + h1, the total free surface */
  double *pu[FV_NPH], *pv[FV_NPH], *pp, *pe;
  /* limited slopes (differences per cell): depths, surface, velocities, pore-pressure ratio */
  double *sxh[FV_NPH], *sxu[FV_NPH], *sxv[FV_NPH], *sxe, *sxp;
  double *srcu[FV_NPH], *srcv[FV_NPH]; /* in-cell terms of the momentum rates, per stage */
  double *syh[FV_NPH], *syu[FV_NPH], *syv[FV_NPH], *sye, *syp;
  /* face fluxes per phase: x-faces (i-1/2, j) at the padded index of cell (i, j); y-faces likewise.
   * fxuL / fxuR: normal momentum as the low / high side cell sees it. */
  double *fxh[FV_NPH], *fxuL[FV_NPH], *fxuR[FV_NPH], *fxv[FV_NPH], *fxp;
  double *fyh[FV_NPH], *fyvL[FV_NPH], *fyvR[FV_NPH], *fyu[FV_NPH], *fyp;
  unsigned char *held;       /* cells whose phase 0 friction holds at rest in the current stage */
  /* active rows */
  ptrdiff_t *lo, *hi;        /* per row j: update range [lo, hi] (hi < lo: inactive) */
  ptrdiff_t *wlo, *whi;      /* per row: wet range */
  double *row_sum;           /* per-row partial sums (deterministic reductions) */
  double *row_sum2;
  /* bookkeeping, per phase */
  double t;
  long steps;
  double cell_updates;       /* cells touched by the steps so far (the active region of each step) */
  double volume0[FV_NPH], outflow[FV_NPH], eroded[FV_NPH];
  double clipped;
  double x_top, y_top;       /* highest release cell */
  /* erosion (seed 003; Hungr's law through src/common/erosion) */
  erosion_params erosion;
  terrain bed;               /* private copy of the bed (z, kind) that erosion lowers */
  double *erodible;          /* erodible depth left per cell (compact), or NULL */
  /* compact output buffers */
  double *out_h, *out_u, *out_v, *out_p;
  double *out_hs, *out_hw, *out_n, *out_us, *out_vs, *out_uw, *out_vw;
};

/* ---------------------------------------------------------------- small helpers */

static inline ptrdiff_t fv__P(const fv_solver *s, ptrdiff_t i, ptrdiff_t j)
{
  return (j + FV_HALO) * s->W + (i + FV_HALO);
}

static inline double fv__max(double a, double b) { return a > b ? a : b; }
static inline double fv__min(double a, double b) { return a < b ? a : b; }

static inline double fv__minmod(double a, double b)
{
  if (a * b <= 0.0) return 0.0;
  return fabs(a) < fabs(b) ? a : b;
}

static inline double fv__limit(limiter_kind k, double a, double b)
{
  if (a * b <= 0.0) return 0.0;
  switch (k) {
  case LIMITER_MINMOD: return fabs(a) < fabs(b) ? a : b;
  case LIMITER_VANLEER: return 2.0 * a * b / (a + b);
  case LIMITER_MC: return fv__minmod(0.5 * (a + b), 2.0 * fv__minmod(a, b));
  }
  return 0.0;
}

/* Total depth of cell p. */
static inline double fv__htot(const fv_solver *s, ptrdiff_t p)
{
  return s->nph == 2 ? s->h[0][p] + s->h[1][p] : s->h[0][p];
}

/* Depth-integrated pressures divided by g (the phase momentum fluxes carry g Pi):
 * phase 0: h0^2 / 2 + (1 - r) h0 h1 / 2; phase 1: h1^2 / 2. */
static inline double fv__Pi(const fv_solver *s, int a, double h0, double h1)
{
  return a == 0 ? 0.5 * h0 * (h0 + (1.0 - s->r) * h1) : 0.5 * h1 * h1;
}

static void fv__free_all(fv_solver *s)
{
  if (!s) return;
  for (int a = 0; a < FV_NPH; ++a) {
    double *arrs[] = {s->h[a],    s->hu[a],   s->hv[a],   s->h0[a],  s->hu0[a],  s->hv0[a],
                      s->nh[a],   s->nhu[a],  s->nhv[a],  s->pu[a],  s->pv[a],   s->sxh[a],
                      s->sxu[a],  s->sxv[a],  s->syh[a],  s->syu[a], s->syv[a],  s->fxh[a],
                      s->fxuL[a], s->fxuR[a], s->fxv[a],  s->fyh[a], s->fyvL[a], s->fyvR[a],
                      s->fyu[a],  s->srcu[a], s->srcv[a]};
    for (size_t k = 0; k < sizeof arrs / sizeof arrs[0]; ++k) free(arrs[k]);
  }
  double *arrs[] = {s->hp,      s->hp0,     s->nhp,    s->tdef,   s->pp,     s->pe,
                    s->sxe,     s->sxp,     s->sye,    s->syp,    s->fxp,    s->fyp,
                    s->z,       s->zx,      s->zy,     s->gc,     s->cth,    s->row_sum,
                    s->row_sum2, s->out_h,  s->out_u,  s->out_v,  s->out_p,  s->out_hs,
                    s->out_hw,  s->out_n,   s->out_us, s->out_vs, s->out_uw, s->out_vw,
                    s->erodible, s->bed.z};
  for (size_t k = 0; k < sizeof arrs / sizeof arrs[0]; ++k) free(arrs[k]);
  free(s->kind);
  free(s->held);
  free(s->bed.kind);
  consol_columns_free(s->cols);
  free(s->cin);
  free(s->colp0);
  free(s->colpn);
  free(s->screen);
  free(s->lo);
  free(s->hi);
  free(s->wlo);
  free(s->whi);
  free(s);
}

void fv_free(fv_solver *s) { fv__free_all(s); }

double fv_time(const fv_solver *s) { return s->t; }
double fv_cell_updates(const fv_solver *s) { return s->cell_updates; }
double fv_eroded_volume(const fv_solver *s) { return s->eroded[0] + s->eroded[1]; }
long fv_steps(const fv_solver *s) { return s->steps; }
double fv_density(const fv_solver *s) { return s->rho; }
int fv_phases(const fv_solver *s) { return s->nph; }

/* ---------------------------------------------------------------- set-up */

static int fv__alloc(double **p, ptrdiff_t n)
{
  *p = calloc((size_t)n, sizeof(double));
  return *p != NULL;
}

ro_status fv_create(fv_solver **out, const ro_case *c, const terrain *t, const release *r)
{
  *out = NULL;
  if (c->solver.phases != 1 && c->solver.phases != 2)
    return ro_error(RO_EINPUT, "[solver] phases = %d: allowed 1 or 2", c->solver.phases);
  ro_status st = rheo_check(&c->rheology);
  if (st != RO_OK) return st;
  if (c->solver.phases == 2) {
    if (!(c->material.rho_w > 0.0) || !(c->material.rho_s > c->material.rho_w))
      return ro_error(RO_EINPUT, "[material] rho_s = %g, rho_w = %g: a two-phase run needs "
                      "rho_s > rho_w > 0", c->material.rho_s, c->material.rho_w);
    if (c->drag.law != DRAG_NONE && (st = drag_check(&c->drag)) != RO_OK) return st;
  }

  double cv = c->consolidation.cv;
  if (c->consolidation.model != CONSOL_NONE && !(cv > 0.0)) {
    /* c_v = k_v k_w (seed 001 Eq. 7) with the permeability of the drag law at the release porosity */
    if (c->drag.law == DRAG_NONE)
      return ro_error(RO_EINPUT, "[consolidation] cv = 0 asks for c_v = k_v k_w, but [drag] law = none "
                      "gives no permeability k_w: set cv > 0 or a drag law");
    cv = consol_cv(c->consolidation.k_v,
                   drag_permeability(&c->drag, c->material.rho_s, c->material.rho_w, r->porosity));
  }

  fv_solver *s = calloc(1, sizeof *s);
  if (!s) return ro_error(RO_ENOMEM, "fv: out of memory");
  s->consol = c->consolidation;
  s->cv = cv;
  s->nx = t->grid.nx;
  s->ny = t->grid.ny;
  s->W = s->nx + 2 * FV_HALO;
  s->dx = t->grid.dx;
  s->dy = t->grid.dy;
  s->x0 = t->grid.x0;
  s->y0 = t->grid.y0;
  s->cfl = c->solver.cfl;
  s->dt_max = c->solver.dt_max;
  s->h_dry = c->solver.h_dry;
  s->u_stop = c->solver.u_stop;
  s->order = c->solver.order;
  s->limiter = c->solver.limiter;
  s->slope_correction = c->solver.slope_correction;
  s->nph = (int)c->solver.phases;
  s->rheo = c->rheology;
  s->has_yield = rheo_has_yield(&s->rheo);
  s->drag = c->drag;
  s->rho_s = c->material.rho_s;
  s->rho_w = c->material.rho_w;
  s->n0 = r->porosity;
  s->rho = (1.0 - s->n0) * s->rho_s + s->n0 * s->rho_w;
  if (s->nph == 2) {
    s->r = s->rho_w / s->rho_s;
    s->rho_ph[0] = s->rho_s;
    s->rho_ph[1] = s->rho_w;
  } else {
    s->r = 0.0;
    s->rho_ph[0] = s->rho;
  }

  const ptrdiff_t np = s->W * (s->ny + 2 * FV_HALO), nc = s->nx * s->ny;
  int ok = 1;
  for (int a = 0; a < s->nph; ++a) {
    double **arrs[] = {&s->h[a],    &s->hu[a],   &s->hv[a],   &s->h0[a],  &s->hu0[a],  &s->hv0[a],
                       &s->nh[a],   &s->nhu[a],  &s->nhv[a],  &s->pu[a],  &s->pv[a],   &s->sxh[a],
                       &s->sxu[a],  &s->sxv[a],  &s->syh[a],  &s->syu[a], &s->syv[a],  &s->fxh[a],
                       &s->fxuL[a], &s->fxuR[a], &s->fxv[a],  &s->fyh[a], &s->fyvL[a], &s->fyvR[a],
                       &s->fyu[a],  &s->srcu[a], &s->srcv[a]};
    for (size_t k = 0; k < sizeof arrs / sizeof arrs[0]; ++k) ok = ok && fv__alloc(arrs[k], np);
  }
  {
    double **arrs[] = {&s->hp,  &s->hp0, &s->nhp, &s->tdef, &s->pp, &s->pe, &s->sxe, &s->sxp,
                       &s->sye, &s->syp, &s->fxp, &s->fyp,  &s->z,  &s->zx, &s->zy,  &s->gc,
                       &s->cth};
    for (size_t k = 0; k < sizeof arrs / sizeof arrs[0]; ++k) ok = ok && fv__alloc(arrs[k], np);
    double **cmp[] = {&s->out_h, &s->out_u, &s->out_v, &s->out_p};
    for (size_t k = 0; k < sizeof cmp / sizeof cmp[0]; ++k) ok = ok && fv__alloc(cmp[k], nc);
    if (s->nph == 2) {
      double **cmp2[] = {&s->out_hs, &s->out_hw, &s->out_n, &s->out_us, &s->out_vs, &s->out_uw, &s->out_vw};
      for (size_t k = 0; k < sizeof cmp2 / sizeof cmp2[0]; ++k) ok = ok && fv__alloc(cmp2[k], nc);
    }
    ok = ok && fv__alloc(&s->row_sum, s->ny + 1) && fv__alloc(&s->row_sum2, s->ny + 1);
  }
  s->kind = malloc((size_t)np);
  s->held = calloc((size_t)np, 1);
  s->lo = calloc((size_t)s->ny, sizeof(ptrdiff_t));
  s->hi = calloc((size_t)s->ny, sizeof(ptrdiff_t));
  s->wlo = calloc((size_t)s->ny, sizeof(ptrdiff_t));
  s->whi = calloc((size_t)s->ny, sizeof(ptrdiff_t));
  if (!ok || !s->kind || !s->held || !s->lo || !s->hi || !s->wlo || !s->whi) goto fail_mem;

  /* geometry: ghosts are walls or open per the outer boundary */
  memset(s->kind, t->boundary == BOUNDARY_OPEN ? TERRAIN_OPEN : TERRAIN_WALL, (size_t)np);
  double hmax = 0.0, ztop = -INFINITY;
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = 0; i < s->nx; ++i) {
      ptrdiff_t k = ro_grid_index(&t->grid, i, j), p = fv__P(s, i, j);
      s->kind[p] = t->kind[k];
      s->z[p] = t->z[k];
      double gx = 0.0, gy = 0.0;
      terrain_cell_gradient(t, i, j, &gx, &gy);
      s->zx[p] = gx;
      s->zy[p] = gy;
      double q = s->slope_correction ? 1.0 + gx * gx + gy * gy : 1.0;
      s->gc[p] = FV_G / q;
      s->cth[p] = 1.0 / sqrt(q);
      double d = (t->kind[k] == TERRAIN_INSIDE) ? r->depth[k] : 0.0;
      if (s->nph == 2) {
        const double n = r->porosity_cell ? r->porosity_cell[k] : r->porosity;
        s->h[0][p] = (1.0 - n) * d;
        s->h[1][p] = n * d;
      } else {
        s->h[0][p] = d;
      }
      s->hp[p] = s->h[0][p] * r->pore_pressure;
      if (s->consol.model != CONSOL_NONE) {
        /* carried as the basal excess pressure: P times the submerged weight of the column */
        const double n = s->nph == 2 ? (d > 0.0 ? s->h[1][p] / d : 0.0) : s->n0;
        const double ct = s->cth[p];
        s->hp[p] *= (1.0 - n) * (s->rho_s - s->rho_w) * FV_G * ct * d * ct;
      }
      if (d > hmax) hmax = d;
      if (d > 0.0 && t->z[k] + d > ztop) {
        ztop = t->z[k] + d;
        s->x_top = ro_grid_xc(&t->grid, i);
        s->y_top = ro_grid_yc(&t->grid, j);
      }
    }
  /* Depth that counts as "reached" for the front and the runout: 1 % of the largest release depth. */
  s->h_front = fv__max(s->h_dry, 0.01 * hmax);
  for (int a = 0; a < s->nph; ++a) {
    double v0 = 0.0;
    for (ptrdiff_t j = 0; j < s->ny; ++j)
      for (ptrdiff_t i = 0; i < s->nx; ++i) v0 += s->h[a][fv__P(s, i, j)];
    s->volume0[a] = v0 * s->dx * s->dy;
  }

  s->erosion = c->erosion;
  if (s->erosion.law != EROSION_NONE) {
    if (!t->erodible) {
      fv__free_all(s);
      return ro_error(RO_EINPUT, "[erosion] law = %s: the terrain has no erodible depth",
                      erosion_name(s->erosion.law));
    }
    s->bed.grid = t->grid;
    s->bed.boundary = t->boundary;
    s->bed.z = malloc((size_t)nc * sizeof(double));
    s->bed.kind = malloc((size_t)nc);
    s->erodible = malloc((size_t)nc * sizeof(double));
    if (!s->bed.z || !s->bed.kind || !s->erodible) goto fail_mem;
    memcpy(s->bed.z, t->z, (size_t)nc * sizeof(double));
    memcpy(s->bed.kind, t->kind, (size_t)nc);
    memcpy(s->erodible, t->erodible, (size_t)nc * sizeof(double));
  }
  if (t->screen) {
    s->screen = malloc((size_t)nc);
    if (!s->screen) goto fail_mem;
    memcpy(s->screen, t->screen, (size_t)nc);
  }
  if (s->consol.model == CONSOL_FD) {
    s->nz = c->consolidation.nz;
    st = consol_columns_alloc(&s->cols, nc, s->nz, c->consolidation.integrator, c->consolidation.rtol,
                              c->consolidation.atol);
    if (st != RO_OK) {
      fv__free_all(s);
      return st;
    }
    s->cin = calloc((size_t)nc, sizeof *s->cin);
    s->colp0 = calloc((size_t)(nc * s->nz), sizeof(double));
    s->colpn = calloc((size_t)(nc * s->nz), sizeof(double));
    if (!s->cin || !s->colp0 || !s->colpn) goto fail_mem;
    /* initial profiles: the basal value times the first mode cos(pi zeta / 2) (seed 001 Eq. 19) */
    for (ptrdiff_t j = 0; j < s->ny; ++j)
      for (ptrdiff_t i = 0; i < s->nx; ++i) {
        const ptrdiff_t p = fv__P(s, i, j), k = j * s->nx + i;
        double *col = consol_column(s->cols, k);
        const double pb = s->h[0][p] > 0.0 ? s->hp[p] / s->h[0][p] : 0.0;
        for (ptrdiff_t q = 0; q < s->nz; ++q) col[q] = pb * cos(0.5 * M_PI * (double)q / (double)(s->nz - 1));
        if (s->screen && s->screen[k]) col[0] = 0.0;
      }
  }
  *out = s;
  return RO_OK;

fail_mem:
  fv__free_all(s);
  return ro_error(RO_ENOMEM, "fv: out of memory for a %td x %td grid", t->grid.nx, t->grid.ny);
}

/* ---------------------------------------------------------------- active region */

/* Rows and column ranges that can change in the next step: wet cells widened by 3 cells in both
 * directions (a front moves at most one cell per stage under the CFL condition). */
static void fv__ranges(fv_solver *s)
{
  const ptrdiff_t m = 3;
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    ptrdiff_t a = s->nx, b = -1;
    for (ptrdiff_t i = 0; i < s->nx; ++i)
      if (fv__htot(s, fv__P(s, i, j)) > s->h_dry) {
        a = i;
        break;
      }
    for (ptrdiff_t i = s->nx - 1; i >= a; --i)
      if (fv__htot(s, fv__P(s, i, j)) > s->h_dry) {
        b = i;
        break;
      }
    s->wlo[j] = a;
    s->whi[j] = b;
  }
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    ptrdiff_t a = s->nx, b = -1;
    for (ptrdiff_t jj = j - m; jj <= j + m; ++jj) {
      if (jj < 0 || jj >= s->ny || s->whi[jj] < s->wlo[jj]) continue;
      if (s->wlo[jj] < a) a = s->wlo[jj];
      if (s->whi[jj] > b) b = s->whi[jj];
    }
    if (b >= a) {
      a -= m;
      b += m;
      if (a < 0) a = 0;
      if (b > s->nx - 1) b = s->nx - 1;
    }
    s->lo[j] = a;
    s->hi[j] = b;
  }
}

/* ---------------------------------------------------------------- reconstruction */

/* Primitives of the wet phases of the active region, then the limited slopes of the depths, the
 * total free surface, the velocities and the pore-pressure ratio. A dry phase has zero velocity and
 * slopes; a dry neighbour enters with zero velocity. Walls and open cells give zero slopes. */
static void fv__slopes(fv_solver *s)
{
  const limiter_kind lim = s->limiter;
  const ptrdiff_t W = s->W;
  const double hdry = s->h_dry;
  const int nph = s->nph;
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      ptrdiff_t p = fv__P(s, i, j);
      s->pe[p] = s->z[p] + fv__htot(s, p);
      for (int a = 0; a < nph; ++a) {
        double h = s->h[a][p];
        if (h > hdry) {
          double ih = 1.0 / h;
          s->pu[a][p] = s->hu[a][p] * ih;
          s->pv[a][p] = s->hv[a][p] * ih;
        } else {
          s->pu[a][p] = s->pv[a][p] = 0.0;
        }
      }
      s->pp[p] = s->h[0][p] > hdry ? s->hp[p] / s->h[0][p] : 0.0;
    }
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      const ptrdiff_t p = fv__P(s, i, j);
      const double H = fv__htot(s, p);
      const int flat = s->order < 2 || H <= hdry || s->kind[p] != TERRAIN_INSIDE;
      const ptrdiff_t nb[4] = {p - 1, p + 1, p - W, p + W};
      int in[4];
      for (int q = 0; q < 4; ++q) in[q] = !flat && s->kind[nb[q]] == TERRAIN_INSIDE;
      /* free surface */
      {
        double d[4];
        for (int q = 0; q < 4; ++q)
          d[q] = in[q] ? ((q & 1) ? 1.0 : -1.0) * (s->z[nb[q]] + fv__htot(s, nb[q]) - s->pe[p]) : 0.0;
        s->sxe[p] = flat ? 0.0 : fv__limit(lim, d[0], d[1]);
        s->sye[p] = flat ? 0.0 : fv__limit(lim, d[2], d[3]);
      }
      s->sxp[p] = s->syp[p] = 0.0;
      for (int a = 0; a < nph; ++a) {
        const double h = s->h[a][p];
        if (flat || h <= hdry) {
          /* a dry phase keeps its (tiny) depth flat */
          s->sxh[a][p] = s->sxu[a][p] = s->sxv[a][p] = 0.0;
          s->syh[a][p] = s->syu[a][p] = s->syv[a][p] = 0.0;
          continue;
        }
        const double u = s->pu[a][p], v = s->pv[a][p];
        double dh[4], du[4], dv[4];
        for (int q = 0; q < 4; ++q) {
          const ptrdiff_t k = nb[q];
          const double sign = (q & 1) ? 1.0 : -1.0; /* backward: cell - left; forward: right - cell */
          if (!in[q]) {
            dh[q] = du[q] = dv[q] = 0.0;
            continue;
          }
          const double hk = s->h[a][k];
          const int wet = hk > hdry;
          dh[q] = sign * (hk - h);
          du[q] = sign * ((wet ? s->pu[a][k] : 0.0) - u);
          dv[q] = sign * ((wet ? s->pv[a][k] : 0.0) - v);
        }
        s->sxh[a][p] = fv__limit(lim, dh[0], dh[1]);
        s->sxu[a][p] = fv__limit(lim, du[0], du[1]);
        s->sxv[a][p] = fv__limit(lim, dv[0], dv[1]);
        s->syh[a][p] = fv__limit(lim, dh[2], dh[3]);
        s->syu[a][p] = fv__limit(lim, du[2], du[3]);
        s->syv[a][p] = fv__limit(lim, dv[2], dv[3]);
        if (a == 0) {
          const double pr = s->pp[p];
          double dp[4];
          for (int q = 0; q < 4; ++q) {
            const ptrdiff_t k = nb[q];
            dp[q] = in[q] && s->h[0][k] > hdry ? ((q & 1) ? 1.0 : -1.0) * (s->pp[k] - pr) : 0.0;
          }
          s->sxp[p] = fv__limit(lim, dp[0], dp[1]);
          s->syp[p] = fv__limit(lim, dp[2], dp[3]);
        }
      }
    }
  }
}

/* Face values of cell p on the side sgn (-1 west/south, +1 east/north) of direction d (0 x, 1 y):
 * per phase depth, normal and tangential velocity; the bed z = (surface - depths) at the face;
 * the pore-pressure ratio of phase 0. */
typedef struct {
  double h[FV_NPH], un[FV_NPH], ut[FV_NPH]; /* h[1] = 0 in one-phase runs */
  double e, z, p;                           /* total free surface, bed, pore-pressure ratio */
} fv__face;

static inline void fv__face_value(const fv_solver *s, ptrdiff_t p, int d, double sgn, fv__face *f)
{
  const double half = 0.5 * sgn;
  const int nph = s->nph;
  double *const *sh = d == 0 ? s->sxh : s->syh;
  double *const *su = d == 0 ? s->sxu : s->syu;
  double *const *sv = d == 0 ? s->sxv : s->syv;
  const double se = d == 0 ? s->sxe[p] : s->sye[p];
  double e = s->z[p], hsum = 0.0;
  f->h[1] = f->un[1] = f->ut[1] = 0.0;
  for (int a = 0; a < nph; ++a) {
    const double h = s->h[a][p];
    e += h;
    if (h <= s->h_dry) {
      f->h[a] = h > 0.0 ? h : 0.0;
      f->un[a] = f->ut[a] = 0.0;
    } else {
      f->h[a] = fv__max(0.0, h + half * sh[a][p]);
      const double u = s->pu[a][p] + half * su[a][p], v = s->pv[a][p] + half * sv[a][p];
      f->un[a] = d == 0 ? u : v;
      f->ut[a] = d == 0 ? v : u;
    }
    hsum += f->h[a];
  }
  f->e = e + half * se;
  f->z = f->e - hsum;
  f->p = s->h[0][p] > s->h_dry ? s->pp[p] + half * (d == 0 ? s->sxp[p] : s->syp[p]) : 0.0;
}

/* The in-cell terms of cell p per phase (centred terms of the second-order hydrostatic
 * reconstruction with the face gravities, which cancel the face corrections exactly for water at
 * rest; the variable-gravity terms; the in-cell part of the non-conservative coupling over the
 * reconstructed profiles), into srcu/srcv. Once per stage, after the slopes. */
static void fv__cell_terms(fv_solver *s)
{
  const ptrdiff_t W = s->W;
  const double idx = 1.0 / s->dx, idy = 1.0 / s->dy;
  const int nph = s->nph;
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      const ptrdiff_t p = fv__P(s, i, j);
      for (int a = 0; a < nph; ++a) s->srcu[a][p] = s->srcv[a][p] = 0.0;
      if (s->kind[p] != TERRAIN_INSIDE || fv__htot(s, p) <= s->h_dry) continue;
      const double gW = s->kind[p - 1] == TERRAIN_INSIDE ? 0.5 * (s->gc[p - 1] + s->gc[p]) : s->gc[p];
      const double gE = s->kind[p + 1] == TERRAIN_INSIDE ? 0.5 * (s->gc[p + 1] + s->gc[p]) : s->gc[p];
      const double gS = s->kind[p - W] == TERRAIN_INSIDE ? 0.5 * (s->gc[p - W] + s->gc[p]) : s->gc[p];
      const double gN = s->kind[p + W] == TERRAIN_INSIDE ? 0.5 * (s->gc[p + W] + s->gc[p]) : s->gc[p];
      if (s->order < 2) {
        /* first order: only the variable-gravity term remains (face values equal the cell value) */
        for (int a = 0; a < nph; ++a) {
          if (s->h[a][p] <= s->h_dry) continue;
          const double P = fv__Pi(s, a, s->h[0][p], nph == 2 ? s->h[1][p] : 0.0);
          s->srcu[a][p] = (gE - gW) * P * idx;
          s->srcv[a][p] = (gN - gS) * P * idy;
        }
        continue;
      }
      fv__face fW, fE, fS, fN;
      fv__face_value(s, p, 0, -1.0, &fW);
      fv__face_value(s, p, 0, 1.0, &fE);
      fv__face_value(s, p, 1, -1.0, &fS);
      fv__face_value(s, p, 1, 1.0, &fN);
      for (int a = 0; a < nph; ++a) {
        if (s->h[a][p] <= s->h_dry) continue;
        const double PW = fv__Pi(s, a, fW.h[0], fW.h[1]), PE = fv__Pi(s, a, fE.h[0], fE.h[1]);
        const double PS = fv__Pi(s, a, fS.h[0], fS.h[1]), PN = fv__Pi(s, a, fN.h[0], fN.h[1]);
        double du = (-0.5 * (gW + gE) * 0.5 * (fW.h[a] + fE.h[a]) * (fE.z - fW.z) + 0.5 * (gE - gW) * (PE + PW)) * idx;
        double dv = (-0.5 * (gS + gN) * 0.5 * (fS.h[a] + fN.h[a]) * (fN.z - fS.z) + 0.5 * (gN - gS) * (PN + PS)) * idy;
        if (nph == 2) {
          const int o = 1 - a;                 /* the other phase */
          const double c = a == 0 ? s->r : 1.0; /* r g h0 d(h1) for the solid, g h1 d(h0) for the water */
          du -= c * 0.5 * (gW + gE) * 0.5 * (fW.h[a] + fE.h[a]) * (fE.h[o] - fW.h[o]) * idx;
          dv -= c * 0.5 * (gS + gN) * 0.5 * (fS.h[a] + fN.h[a]) * (fN.h[o] - fS.h[o]) * idy;
        }
        s->srcu[a][p] = du;
        s->srcv[a][p] = dv;
      }
    }
}

/* ---------------------------------------------------------------- fluxes */

/* Fluxes of all phases between the face states L and R (already hydrostatically reconstructed:
 * starred depths hs_L, hs_R) with one pair of wave-speed bounds for all phases (the mixture
 * celerity bounds the coupled waves). Outputs per phase: mass, normal momentum (physical flux
 * with the pressures g Pi of the starred states), tangential momentum; tracer of phase 0. */
static inline void fv__hll(const fv_solver *s, double g, const fv__face *L, const double *hsL,
                           const fv__face *R, const double *hsR, double *Fh, double *Fn, double *Ft,
                           double *Fp)
{
  const int nph = s->nph;
  double HL = 0.0, HR = 0.0, uminL = 0.0, umaxL = 0.0, uminR = 0.0, umaxR = 0.0;
  int firstL = 1, firstR = 1;
  for (int a = 0; a < nph; ++a) {
    HL += hsL[a];
    HR += hsR[a];
    if (hsL[a] > 0.0) {
      uminL = firstL ? L->un[a] : fv__min(uminL, L->un[a]);
      umaxL = firstL ? L->un[a] : fv__max(umaxL, L->un[a]);
      firstL = 0;
    }
    if (hsR[a] > 0.0) {
      uminR = firstR ? R->un[a] : fv__min(uminR, R->un[a]);
      umaxR = firstR ? R->un[a] : fv__max(umaxR, R->un[a]);
      firstR = 0;
    }
  }
  Fh[0] = Fn[0] = Ft[0] = Fh[1] = Fn[1] = Ft[1] = 0.0; /* arrays of FV_NPH; no memset call */
  *Fp = 0.0;
  if (HL <= 0.0 && HR <= 0.0) return;
  const double cL = sqrt(g * HL), cR = sqrt(g * HR);
  double SL, SR;
  if (HL <= 0.0) {
    SL = uminR - 2.0 * cR;
    SR = umaxR + cR;
  } else if (HR <= 0.0) {
    SL = uminL - cL;
    SR = umaxL + 2.0 * cL;
  } else {
    SL = fv__min(uminL - cL, uminR - cR);
    SR = fv__max(umaxL + cL, umaxR + cR);
  }
  const double inv = SR > SL ? 1.0 / (SR - SL) : 0.0;
  for (int a = 0; a < nph; ++a) {
    const double hL = hsL[a], hR = hsR[a];
    if (hL <= 0.0 && hR <= 0.0) continue;
    const double uL = L->un[a], uR = R->un[a];
    const double qL = hL * uL, qR = hR * uR;
    const double fL = qL * uL + g * fv__Pi(s, a, hsL[0], hsL[1]);
    const double fR = qR * uR + g * fv__Pi(s, a, hsR[0], hsR[1]);
    double fh, fn;
    if (SL >= 0.0) {
      fh = qL; fn = fL;
    } else if (SR <= 0.0) {
      fh = qR; fn = fR;
    } else {
      fh = (SR * qL - SL * qR + SL * SR * (hR - hL)) * inv;
      fn = (SR * fL - SL * fR + SL * SR * (qR - qL)) * inv;
    }
    Fh[a] = fh;
    Fn[a] = fn;
    Ft[a] = fh > 0.0 ? fh * L->ut[a] : fh * R->ut[a];
    if (a == 0) *Fp = fh > 0.0 ? fh * L->p : fh * R->p;
  }
}

/* Hydrostatic reconstruction at a face (Audusse et al. 2004; two layers as in Bouchut and Morales de
 * Luna 2008, the solid below): the bed z* = max(z_L, z_R); h0* = max(0, z + h0 - z*); the water on
 * top, h1* = max(0, e - z* - h0*), e the total free surface. On a horizontal bed nothing changes,
 * and the coupling terms then keep the mixture momentum exactly. */
static inline void fv__hydrostatic(const fv_solver *s, const fv__face *L, const fv__face *R, double *hsL,
                                   double *hsR)
{
  const double zs = fv__max(L->z, R->z);
  if (s->nph == 2) {
    hsL[0] = fv__max(0.0, L->z + L->h[0] - zs);
    hsR[0] = fv__max(0.0, R->z + R->h[0] - zs);
    hsL[1] = fv__max(0.0, L->e - zs - hsL[0]);
    hsR[1] = fv__max(0.0, R->e - zs - hsR[0]);
  } else {
    /* the surface itself (not z + h) keeps water at rest exact to the last bit */
    hsL[0] = fv__max(0.0, L->e - zs);
    hsR[0] = fv__max(0.0, R->e - zs);
  }
}

/* Flux through the face between cells a (low side) and b (high side) in direction d, for every
 * phase: mass Fh, normal momentum as seen by a (FnA) and by b (FnB) including the hydrostatic
 * reconstruction corrections g (Pi(h) - Pi(h*)) and the face part of the non-conservative coupling
 * r g h0 d(h1) (half to each side), tangential momentum Ft, tracer Fp (phase 0). Writes the outflow
 * per phase (mass flux leaving through an open face, per unit face length) into out[]. */
static inline void fv__face_flux(const fv_solver *s, ptrdiff_t a, ptrdiff_t b, int d, double *Fh,
                                 double *FnA, double *FnB, double *Ft, double *Fp, double *out)
{
  const int nph = s->nph;
  const unsigned char ka = s->kind[a], kb = s->kind[b];
  Fh[0] = FnA[0] = FnB[0] = Ft[0] = out[0] = 0.0; /* arrays of FV_NPH; no memset call */
  Fh[1] = FnA[1] = FnB[1] = Ft[1] = out[1] = 0.0;
  *Fp = 0.0;
  if (ka != TERRAIN_INSIDE && kb != TERRAIN_INSIDE) return;
  fv__face L, R;
  double g, sg = 0.0;
  int wall = 0;
  if (ka == TERRAIN_INSIDE && kb == TERRAIN_INSIDE) {
    /* nothing moves between two dry cells (a film thinner than h_dry is at rest) */
    if (fv__htot(s, a) <= s->h_dry && fv__htot(s, b) <= s->h_dry) return;
    fv__face_value(s, a, d, 1.0, &L);
    fv__face_value(s, b, d, -1.0, &R);
    g = 0.5 * (s->gc[a] + s->gc[b]);
  } else {
    /* one side is a wall (mirror state) or an open boundary (outgoing-only transmissive state) */
    const int inside_low = ka == TERRAIN_INSIDE;
    const ptrdiff_t c = inside_low ? a : b;
    const unsigned char other = inside_low ? kb : ka;
    fv__face F, M;
    fv__face_value(s, c, d, inside_low ? 1.0 : -1.0, &F);
    M = F;
    sg = inside_low ? 1.0 : -1.0; /* outward normal sign */
    wall = other == TERRAIN_WALL;
    for (int q = 0; q < nph; ++q) M.un[q] = wall ? -F.un[q] : (sg * F.un[q] > 0.0 ? F.un[q] : 0.0);
    L = inside_low ? F : M;
    R = inside_low ? M : F;
    g = s->gc[c];
  }
  double hsL[FV_NPH] = {0.0, 0.0}, hsR[FV_NPH] = {0.0, 0.0}, fn[FV_NPH];
  fv__hydrostatic(s, &L, &R, hsL, hsR);
  fv__hll(s, g, &L, hsL, &R, hsR, Fh, fn, Ft, Fp);
  for (int q = 0; q < nph; ++q) {
    FnA[q] = fn[q] + g * (fv__Pi(s, q, L.h[0], L.h[1]) - fv__Pi(s, q, hsL[0], hsL[1]));
    FnB[q] = fn[q] + g * (fv__Pi(s, q, R.h[0], R.h[1]) - fv__Pi(s, q, hsR[0], hsR[1]));
  }
  if (nph == 2) {
    /* non-conservative coupling terms r g h0 d(h1) (solid) and g h1 d(h0) (water), centred on the
     * linear path (Pares 2006) across the jumps of the face values, half to each side; their sum,
     * weighted by the densities, is the jump of rho_w g h0 h1: the mixture momentum is conserved */
    const double N0 = s->r * g * 0.5 * (hsL[0] + hsR[0]) * (R.h[1] - L.h[1]);
    const double N1 = g * 0.5 * (hsL[1] + hsR[1]) * (R.h[0] - L.h[0]);
    FnA[0] += 0.5 * N0;
    FnB[0] -= 0.5 * N0;
    FnA[1] += 0.5 * N1;
    FnB[1] -= 0.5 * N1;
  }
  if (wall) {
    for (int q = 0; q < nph; ++q) Fh[q] = Ft[q] = 0.0;
    *Fp = 0.0;
  } else if (sg != 0.0) {
    for (int q = 0; q < nph; ++q) out[q] = sg * Fh[q];
  }
}

/* All face fluxes of the active region; adds the outflow volume rate (m^3/s) per phase to out[].
 * Each face is computed by exactly one loop iteration, so the result does not depend on the thread
 * count. */
static void fv__fluxes(fv_solver *s, double *out)
{
  const ptrdiff_t W = s->W;
  const int nph = s->nph;
  double tot[FV_NPH] = {0.0, 0.0};
  /* x-faces: row j, faces i-1/2 for the cells lo..hi of the row */
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    double o[FV_NPH] = {0.0, 0.0};
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j] + 1; ++i) {
      const ptrdiff_t p = fv__P(s, i, j);
      double Fh[FV_NPH], FnA[FV_NPH], FnB[FV_NPH], Ft[FV_NPH], Fp, of[FV_NPH];
      fv__face_flux(s, p - 1, p, 0, Fh, FnA, FnB, Ft, &Fp, of);
      for (int q = 0; q < nph; ++q) {
        s->fxh[q][p] = Fh[q];
        s->fxuL[q][p] = FnA[q];
        s->fxuR[q][p] = FnB[q];
        s->fxv[q][p] = Ft[q];
        o[q] += s->dy * of[q];
      }
      s->fxp[p] = Fp;
    }
    s->row_sum[j] = o[0];
    s->row_sum2[j] = o[1];
  }
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    tot[0] += s->row_sum[j];
    tot[1] += s->row_sum2[j];
  }
  /* y-faces: face row jf lies between cell rows jf-1 and jf; it serves both rows' ranges */
#pragma omp parallel for schedule(static)
  for (ptrdiff_t jf = 0; jf <= s->ny; ++jf) {
    ptrdiff_t a = s->nx, b = -1;
    if (jf > 0 && s->hi[jf - 1] >= s->lo[jf - 1]) { a = s->lo[jf - 1]; b = s->hi[jf - 1]; }
    if (jf < s->ny && s->hi[jf] >= s->lo[jf]) {
      if (s->lo[jf] < a) a = s->lo[jf];
      if (s->hi[jf] > b) b = s->hi[jf];
    }
    double o[FV_NPH] = {0.0, 0.0};
    for (ptrdiff_t i = a; i <= b; ++i) {
      const ptrdiff_t p = fv__P(s, i, jf);
      double Fh[FV_NPH], FnA[FV_NPH], FnB[FV_NPH], Ft[FV_NPH], Fp, of[FV_NPH];
      fv__face_flux(s, p - W, p, 1, Fh, FnA, FnB, Ft, &Fp, of);
      for (int q = 0; q < nph; ++q) {
        s->fyh[q][p] = Fh[q];
        s->fyvL[q][p] = FnA[q];
        s->fyvR[q][p] = FnB[q];
        s->fyu[q][p] = Ft[q];
        o[q] += s->dx * of[q];
      }
      s->fyp[p] = Fp;
    }
    s->row_sum[jf] = o[0];
    s->row_sum2[jf] = o[1];
  }
  for (ptrdiff_t jf = 0; jf <= s->ny; ++jf) {
    tot[0] += s->row_sum[jf];
    tot[1] += s->row_sum2[jf];
  }
  for (int q = 0; q < nph; ++q) out[q] += tot[q];
}

/* ---------------------------------------------------------------- basal stress and drag */

/* Bed-tangent speed |v| for the horizontal velocity (U, V) in cell p (rheology.h). */
static inline double fv__bed_speed(const fv_solver *s, ptrdiff_t p, double U, double V)
{
  return rheo_bed_speed(U, V, s->zx[p], s->zy[p], s->slope_correction);
}

/* Submerged unit weight of the column of cell p, (1 - n)(rho_s - rho_w) g cos(theta) (Pa/m of
 * slope-normal thickness), and the column's slope-normal thickness. */
static inline double fv__wsub(const fv_solver *s, ptrdiff_t p, double *Hn)
{
  const double h0 = s->h[0][p], H = s->nph == 2 ? h0 + s->h[1][p] : h0;
  const double n = s->nph == 2 ? (H > 0.0 ? s->h[1][p] / H : 0.0) : s->n0;
  *Hn = H * s->cth[p];
  return (1.0 - n) * (s->rho_s - s->rho_w) * FV_G * s->cth[p];
}

/* Relative basal excess pore pressure of cell p (0..1): the carried ratio, or the carried pressure
 * over the submerged weight of the column (cosine model). */
static inline double fv__pratio(const fv_solver *s, ptrdiff_t p)
{
  double r = s->hp[p] / s->h[0][p];
  if (s->consol.model != CONSOL_NONE) {
    double Hn, w = fv__wsub(s, p, &Hn);
    r = w * Hn > 0.0 ? r / (w * Hn) : 0.0;
  }
  return r < 0.0 ? 0.0 : (r > 1.0 ? 1.0 : r);
}

/* The basal point of cell p as the rheology sees it. One phase: the mixture of porosity n0 and
 * density rho over its thickness. Two phases: the column of solid and water (porosity h1/H) whose
 * basal effective stress acts on the solid. */
static inline void fv__basal(const fv_solver *s, ptrdiff_t p, rheo_point *pt)
{
  const double cth = s->cth[p], h0 = s->h[0][p];
  double Hn, n, rho;
  if (s->nph == 2) {
    const double H = h0 + s->h[1][p];
    Hn = H * cth;
    n = s->h[1][p] / H;
    rho = (1.0 - n) * s->rho_s + n * s->rho_w;
  } else {
    Hn = h0 * cth;
    n = s->n0;
    rho = s->rho;
  }
  pt->h = Hn;
  pt->rho = rho;
  pt->g_n = FV_G * cth;
  if (s->screen && s->screen[(p / s->W - FV_HALO) * s->nx + (p % s->W - FV_HALO)])
    pt->sigma_eff = rheo_sigma_eff_screen(s->rho_s, s->rho_w, n, pt->g_n, Hn); /* drained base */
  else
    pt->sigma_eff = rheo_sigma_eff(s->rho_s, s->rho_w, n, pt->g_n, Hn, fv__pratio(s, p));
}

/* The stiff sources of cell p, implicit over tau (stiff_solve of src/common/stiff.c): drag between the
 * phases and the basal stress on phase 0, on the momenta (q0x, q0y) and, in two-phase runs,
 * (q1x, q1y), in place. force_rest: the solid is held (static lock). Returns 1 if phase 0 ends at rest. */
static inline int fv__implicit(const fv_solver *s, ptrdiff_t p, double tau, double *q0x, double *q0y,
                               double *q1x, double *q1y, int force_rest)
{
  const double h0 = s->h[0][p];
  const int two = s->nph == 2;
  const double h1 = two ? s->h[1][p] : 0.0;
  if (h0 <= s->h_dry) {
    *q0x = *q0y = 0.0;
    return 1;
  }
  const int water = two && h1 > s->h_dry;
  stiff_point c = {.m_s = s->rho_ph[0] * h0, .zx = s->zx[p], .zy = s->zy[p], .cth = s->cth[p],
                   .project = s->slope_correction};
  double vs[2] = {*q0x / h0, *q0y / h0}, vw[2] = {0.0, 0.0};
  if (water) {
    vw[0] = *q1x / h1;
    vw[1] = *q1y / h1;
    c.m_w = s->rho_w * h1;
    if (s->drag.law != DRAG_NONE) {
      const double H = h0 + h1;
      c.c_h = drag_coefficient(&s->drag, s->rho_s, s->rho_w, h1 / H) * H;
    }
  }
  rheo_point pt;
  const rheo_point *b = NULL;
  if (!force_rest && s->rheo.law != RHEO_NONE) {
    fv__basal(s, p, &pt);
    b = &pt;
  }
  const int stopped = stiff_solve(&s->rheo, b, &c, tau, vs, vw, force_rest);
  *q0x = h0 * vs[0];
  *q0y = h0 * vs[1];
  if (water) {
    *q1x = h1 * vw[0];
    *q1y = h1 * vw[1];
  }
  return stopped;
}

/* One phase: basal stress over dt/2 at both ends of the step (Strang splitting), exact or implicit
 * per rheo_implicit_speed. A cell that is at rest, or comes to rest, in the first half-step has
 * friction left over: static friction only takes what holds the mass, and once the hyperbolic step
 * sets it moving, kinetic friction acts for the rest of the step. The unused time is deferred to the
 * second half-step, so a mass starting from rest feels the basal stress for the whole step (exact
 * for constant deceleration). This keeps the splitting second order (docs/numerics.md). */
static void fv__friction(fv_solver *s, double dt, int second)
{
  if (s->rheo.law == RHEO_NONE) return;
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      const ptrdiff_t p = fv__P(s, i, j);
      const double h0 = s->h[0][p];
      if (!second) s->tdef[p] = 0.0;
      if (h0 <= s->h_dry) continue;
      if (!second && s->hu[0][p] == 0.0 && s->hv[0][p] == 0.0) {
        s->tdef[p] = dt; /* at rest: nothing to take yet */
        continue;
      }
      const double v = fv__bed_speed(s, p, s->hu[0][p] / h0, s->hv[0][p] / h0);
      const double tf = second ? dt + s->tdef[p] : dt;
      const int stopped = fv__implicit(s, p, tf, &s->hu[0][p], &s->hv[0][p], NULL, NULL, 0);
      if (!second && stopped && s->has_yield) {
        /* time the yield stress needed to stop the cell (exact for Coulomb) */
        rheo_point pt;
        fv__basal(s, p, &pt);
        const double ty = rheo_tau_yield(&s->rheo, &pt);
        const double ts = ty > 0.0 ? v * s->rho * pt.h / ty : 0.0; /* mass per bed area rho h cos */
        s->tdef[p] = ts < dt ? dt - ts : 0.0;
      }
    }
}

/* ---------------------------------------------------------------- cell update */

/* Faces of a cell, as bits of the mask that fv__rates skips for phase 0. */
enum { FV_WEST = 1, FV_EAST = 2, FV_SOUTH = 4, FV_NORTH = 8 };

/* Explicit rates of cell p, phase a, from the face fluxes and the in-cell terms of fv__cell_terms;
 * the faces in `skip` carry nothing for phase 0 (static friction lock). */
static inline void fv__rates(const fv_solver *s, ptrdiff_t p, int a, unsigned skip, double *rh,
                             double *ru, double *rv, double *rp)
{
  const ptrdiff_t W = s->W;
  const double idx = 1.0 / s->dx, idy = 1.0 / s->dy;
  if (a != 0) skip = 0u;
  double wh = 0, wu = 0, wv = 0, eh = 0, eu = 0, ev = 0;
  double sh = 0, su = 0, sv = 0, nh = 0, nu = 0, nv = 0;
  double wp = 0, ep = 0, sp = 0, np = 0;
  if (!(skip & FV_WEST)) { wh = s->fxh[a][p]; wu = s->fxuR[a][p]; wv = s->fxv[a][p]; wp = s->fxp[p]; }
  if (!(skip & FV_EAST)) { eh = s->fxh[a][p + 1]; eu = s->fxuL[a][p + 1]; ev = s->fxv[a][p + 1]; ep = s->fxp[p + 1]; }
  if (!(skip & FV_SOUTH)) { sh = s->fyh[a][p]; sv = s->fyvR[a][p]; su = s->fyu[a][p]; sp = s->fyp[p]; }
  if (!(skip & FV_NORTH)) { nh = s->fyh[a][p + W]; nv = s->fyvL[a][p + W]; nu = s->fyu[a][p + W]; np = s->fyp[p + W]; }
  double dh = -(eh - wh) * idx - (nh - sh) * idy;
  double du = -(eu - wu) * idx - (nu - su) * idy;
  double dv = -(ev - wv) * idx - (nv - sv) * idy;
  if (rp) *rp = -(ep - wp) * idx - (np - sp) * idy;
  du += s->srcu[a][p];
  dv += s->srcv[a][p];
  *rh = dh;
  *ru = du;
  *rv = dv;
}

/* A face whose both sides are held at rest, or held and without solid, carries no phase-0 flux:
 * the numerical diffusion of the flux must not move a mass that friction holds (static friction
 * lock). */
static inline int fv__locked(const fv_solver *s, ptrdiff_t a, ptrdiff_t b)
{
  const int ha = s->held[a], hb = s->held[b];
  if (!ha && !hb) return 0;
  const int oka = ha || (s->kind[a] == TERRAIN_INSIDE && s->h[0][a] <= s->h_dry);
  const int okb = hb || (s->kind[b] == TERRAIN_INSIDE && s->h[0][b] <= s->h_dry);
  return oka && okb;
}

static void fv__columns_transport(fv_solver *s, double dt, double alpha);

/* One stage of the IMEX SSP-RK2 scheme on the active region (docs/numerics.md):
 *   U <- I_tau( alpha U0 + (1 - alpha) (U + dt L(U)) ),
 * L the explicit fluxes and bed terms, I_tau the implicit drag and basal stress over
 * tau = (1 - alpha) dt (fv__implicit; in one-phase runs the basal stress is Strang-split around the
 * step instead, and I_tau only holds the held cells), U0 the step-start state. A cell whose
 * phase 0 is at rest (in U, and in U0 when alpha > 0) and stays at rest under I_tau is held: its
 * phase-0 faces to other held or solid-free cells carry nothing (static friction lock). Returns the
 * clipped (negative round-off) depth summed over cells and phases. */
static double fv__stage(fv_solver *s, double dt, double alpha)
{
  const ptrdiff_t W = s->W;
  const int lock = s->has_yield;
  const int nph = s->nph;
  const double beta = 1.0 - alpha, tau = beta * dt;
  /* pass 1: cells whose phase 0 is at rest and held over this stage */
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      const ptrdiff_t p = fv__P(s, i, j);
      s->held[p] = 0;
      if (!lock || s->kind[p] != TERRAIN_INSIDE) continue;
      if (s->h[0][p] <= s->h_dry || s->hu[0][p] != 0.0 || s->hv[0][p] != 0.0) continue;
      if (alpha > 0.0 && (s->hu0[0][p] != 0.0 || s->hv0[0][p] != 0.0)) continue;
      double q[2][2] = {{0.0, 0.0}, {0.0, 0.0}};
      for (int k = 0; k < nph; ++k) {
        double rh, ru, rv;
        fv__rates(s, p, k, 0u, &rh, &ru, &rv, NULL);
        q[k][0] = alpha * s->hu0[k][p] + beta * (s->hu[k][p] + dt * ru);
        q[k][1] = alpha * s->hv0[k][p] + beta * (s->hv[k][p] + dt * rv);
      }
      s->held[p] = (unsigned char)fv__implicit(s, p, tau, &q[0][0], &q[0][1], &q[1][0], &q[1][1], 0);
    }
  /* pass 2: new state into the n* buffers */
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    double clip = 0.0;
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      const ptrdiff_t p = fv__P(s, i, j);
      if (s->kind[p] != TERRAIN_INSIDE) continue;
      unsigned skip = 0u;
      if (lock) {
        skip |= fv__locked(s, p - 1, p) ? FV_WEST : 0u;
        skip |= fv__locked(s, p, p + 1) ? FV_EAST : 0u;
        skip |= fv__locked(s, p - W, p) ? FV_SOUTH : 0u;
        skip |= fv__locked(s, p, p + W) ? FV_NORTH : 0u;
      }
      for (int k = 0; k < nph; ++k) {
        double rh, ru, rv, rp = 0.0;
        fv__rates(s, p, k, skip, &rh, &ru, &rv, k == 0 ? &rp : NULL);
        double hn = alpha * s->h0[k][p] + beta * (s->h[k][p] + dt * rh);
        if (hn < 0.0) {
          clip -= hn;
          hn = 0.0;
        }
        s->nh[k][p] = hn;
        s->nhu[k][p] = alpha * s->hu0[k][p] + beta * (s->hu[k][p] + dt * ru);
        s->nhv[k][p] = alpha * s->hv0[k][p] + beta * (s->hv[k][p] + dt * rv);
        if (k == 0) {
          double hpn = alpha * s->hp0[p] + beta * (s->hp[p] + dt * rp);
          s->nhp[p] = hpn < 0.0 ? 0.0 : hpn;
        }
      }
    }
    s->row_sum[j] = clip;
  }
  if (s->cols) fv__columns_transport(s, dt, alpha);
  /* the new state, then the implicit sources on it (they read the new depths) */
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      const ptrdiff_t p = fv__P(s, i, j);
      if (s->kind[p] != TERRAIN_INSIDE) continue;
      for (int k = 0; k < nph; ++k) {
        s->h[k][p] = s->nh[k][p];
        s->hu[k][p] = s->nhu[k][p];
        s->hv[k][p] = s->nhv[k][p];
      }
      s->hp[p] = s->nhp[p];
      if (nph == 2)
        fv__implicit(s, p, tau, &s->hu[0][p], &s->hv[0][p], &s->hu[1][p], &s->hv[1][p], s->held[p]);
      else if (s->held[p])
        s->hu[0][p] = s->hv[0][p] = 0.0; /* one phase: the basal stress is Strang-split (fv_step) */
      for (int k = 0; k < nph; ++k)
        if (s->h[k][p] <= s->h_dry) s->hu[k][p] = s->hv[k][p] = 0.0;
    }
  double clip = 0.0;
  for (ptrdiff_t j = 0; j < s->ny; ++j) clip += s->row_sum[j];
  return clip;
}

/* ---------------------------------------------------------------- time step */

static void fv__copy_rows(const fv_solver *s, double *dst, const double *src)
{
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    if (s->hi[j] < s->lo[j]) continue;
    ptrdiff_t a = fv__P(s, s->lo[j], j), n = s->hi[j] - s->lo[j] + 1;
    memcpy(dst + a, src + a, (size_t)n * sizeof(double));
  }
}

/* Erosion over dt (Hungr's law, src/common/erosion): the bed under a moving cell is lowered by the
 * eroded thickness dz, which joins the mass at rest: depths grow by dz (split by the bed porosity
 * between solid and water in two-phase runs), momenta are unchanged and the free surface z + H
 * stays where it was. The relative pore pressure of the mass is kept. Then the bed gradients (and
 * g cos^2 theta) of the touched region are recomputed. The speed that erodes is phase 0's. */
static void fv__erosion(fv_solver *s, double dt)
{
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    double sum0 = 0.0, sum1 = 0.0;
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      const ptrdiff_t p = fv__P(s, i, j), k = j * s->nx + i;
      const double h0 = s->h[0][p];
      if (s->kind[p] != TERRAIN_INSIDE || h0 <= s->h_dry) continue;
      double vs[2] = {s->hu[0][p] / h0, s->hv[0][p] / h0};
      const double speed = fv__bed_speed(s, p, vs[0], vs[1]);
      double dz, d0, d1 = 0.0;
      if (s->nph == 2) {
        double hs = h0, hw = s->h[1][p];
        double vw[2] = {hw > 0.0 ? s->hu[1][p] / hw : 0.0, hw > 0.0 ? s->hv[1][p] / hw : 0.0};
        dz = erosion_step2(&s->erosion, dt, speed, &s->erodible[k], &hs, &hw, vs, vw);
        if (!(dz > 0.0)) continue;
        d0 = hs - h0;
        d1 = hw - s->h[1][p];
        s->h[1][p] = hw;
      } else {
        double hn = h0;
        dz = erosion_step1(&s->erosion, dt, speed, &s->erodible[k], &hn, vs);
        if (!(dz > 0.0)) continue;
        d0 = hn - h0;
      }
      s->hp[p] *= (h0 + d0) / h0;
      s->h[0][p] = h0 + d0;
      s->z[p] -= dz;
      s->bed.z[k] -= dz;
      sum0 += d0;
      sum1 += d1;
    }
    s->row_sum[j] = sum0;
    s->row_sum2[j] = sum1;
  }
  double e0 = 0.0, e1 = 0.0;
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    e0 += s->row_sum[j];
    e1 += s->row_sum2[j];
  }
  if (e0 == 0.0 && e1 == 0.0) return;
  s->eroded[0] += e0 * s->dx * s->dy;
  s->eroded[1] += e1 * s->dx * s->dy;
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j] > 0 ? s->lo[j] - 1 : 0; i <= s->hi[j] + 1 && i < s->nx; ++i) {
      const ptrdiff_t p = fv__P(s, i, j);
      double gx, gy;
      terrain_cell_gradient(&s->bed, i, j, &gx, &gy);
      s->zx[p] = gx;
      s->zy[p] = gy;
      const double q = s->slope_correction ? 1.0 + gx * gx + gy * gy : 1.0;
      s->gc[p] = FV_G / q;
      s->cth[p] = 1.0 / sqrt(q);
    }
}

/* Material rate of the thickness of the column of cell p following the solid at constant porosity:
 * Dh/Dt = -h div(u_s), div by central differences of the phase-0 velocity (one-sided next to dry,
 * wall or open cells). Returns div(u_s) (1/s). */
static inline double fv__div_us(const fv_solver *s, ptrdiff_t p)
{
  const ptrdiff_t W = s->W;
  const double h0 = s->h[0][p];
  double div = 0.0;
  const ptrdiff_t nb[4] = {p - 1, p + 1, p - W, p + W};
  const double dd[2] = {s->dx, s->dy};
  for (int d = 0; d < 2; ++d) {
    const ptrdiff_t m = nb[2 * d], q = nb[2 * d + 1];
    const double *hq = d == 0 ? s->hu[0] : s->hv[0];
    const double uc = hq[p] / h0;
    const int okm = s->kind[m] == TERRAIN_INSIDE && s->h[0][m] > s->h_dry;
    const int okq = s->kind[q] == TERRAIN_INSIDE && s->h[0][q] > s->h_dry;
    const double um = okm ? hq[m] / s->h[0][m] : uc, uq = okq ? hq[q] / s->h[0][q] : uc;
    const double span = (okm ? dd[d] : 0.0) + (okq ? dd[d] : 0.0);
    if (span > 0.0) div += (uq - um) / span;
  }
  return div;
}

/* Consolidation over dt (src/common/consol): the basal excess pressure dp_b of each wet cell with
 * the source rho'_d g_n Dh/Dt of the column's thickness change following the solid.
 *  - cosine (seed 001 Eqs. 15-25): closed form with beta = c_v pi^2 / (4 h^2);
 *  - fd (seed 001 Eq. 26): the cell's column (carried with the solid between source steps) by
 *    consol_columns_advance, drained base on screens; dp_b is the column's basal value. */
static ro_status fv__consolidation(fv_solver *s, double dt)
{
  const int fd = s->consol.model == CONSOL_FD;
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = 0; i < s->nx; ++i) {
      const ptrdiff_t p = fv__P(s, i, j), k = j * s->nx + i;
      const double h0 = s->h[0][p];
      const int wet = s->kind[p] == TERRAIN_INSIDE && h0 > s->h_dry && i >= s->lo[j] && i <= s->hi[j];
      if (fd) s->cin[k].active = wet;
      if (!wet) continue;
      double Hn;
      const double w = fv__wsub(s, p, &Hn);
      const double dhdt = -Hn * fv__div_us(s, p);
      if (fd) {
        const double n = s->nph == 2 ? s->h[1][p] / (h0 + s->h[1][p]) : s->n0;
        s->cin[k] = (consol_input){.h = Hn, .dhdt = dhdt, .dndt = 0.0, .rho_g = w,
                                   .em = s->consol.e_m / (1.0 - n), .cv = 0.0,
                                   .drained_base = s->screen ? s->screen[k] : 0, .active = 1};
      } else {
        const double dp = s->hp[p] / h0;
        s->hp[p] = h0 * consol_cosine_step(dp, consol_beta(s->cv, Hn), w * dhdt, dt);
      }
    }
  if (!fd) return RO_OK;
  ro_status st = consol_columns_advance(s->cols, s->cin, s->cv, dt, NULL);
  if (st != RO_OK) return st;
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      const ptrdiff_t p = fv__P(s, i, j), k = j * s->nx + i;
      if (s->cin[k].active) s->hp[p] = s->h[0][p] * consol_column(s->cols, k)[0];
    }
  return RO_OK;
}

/* fd model: carry the columns with the phase-0 mass fluxes of the stage (first-order upwind, each
 * column value a quantity of the solid like h0 dp_b), into colpn, then into the column set:
 *   h0' p' = alpha h0(U0) p(U0) + (1 - alpha) (h0 p + dt (fluxes)). Locked faces carry nothing. */
static void fv__columns_transport(fv_solver *s, double dt, double alpha)
{
  const ptrdiff_t W = s->W, nx = s->nx, nz = s->nz;
  const double beta = 1.0 - alpha, idx = 1.0 / s->dx, idy = 1.0 / s->dy;
  const int lock = s->has_yield;
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      const ptrdiff_t p = fv__P(s, i, j), k = j * nx + i;
      double *out = s->colpn + k * nz;
      const double *own = consol_column_const(s->cols, k);
      const double hn = s->nh[0][p];
      if (s->kind[p] != TERRAIN_INSIDE || hn <= s->h_dry) {
        for (ptrdiff_t q = 0; q < nz; ++q) out[q] = own[q];
        continue;
      }
      /* faces: flux into the cell (+) and the cell the flow comes from */
      const double F[4] = {s->fxh[0][p] * idx, -s->fxh[0][p + 1] * idx, s->fyh[0][p] * idy,
                           -s->fyh[0][p + W] * idy};
      const ptrdiff_t nbp[4] = {p - 1, p + 1, p - W, p + W}, nbk[4] = {k - 1, k + 1, k - nx, k + nx};
      const double *src[4];
      double f[4];
      for (int e = 0; e < 4; ++e) {
        const int locked = lock && (e == 0 ? fv__locked(s, p - 1, p) : e == 1 ? fv__locked(s, p, p + 1)
                                   : e == 2 ? fv__locked(s, p - W, p) : fv__locked(s, p, p + W));
        f[e] = locked ? 0.0 : F[e];
        src[e] = f[e] > 0.0 && s->kind[nbp[e]] == TERRAIN_INSIDE ? consol_column_const(s->cols, nbk[e]) : own;
      }
      const double *old = s->colp0 + k * nz;
      const double h00 = alpha > 0.0 ? s->h0[0][p] : 0.0, h0 = s->h[0][p];
      for (ptrdiff_t q = 0; q < nz; ++q) {
        double r = 0.0;
        for (int e = 0; e < 4; ++e) r += f[e] * src[e][q];
        out[q] = (alpha * h00 * old[q] + beta * (h0 * own[q] + dt * r)) / hn;
      }
    }
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      const ptrdiff_t k = j * nx + i;
      memcpy(consol_column(s->cols, k), s->colpn + k * nz, (size_t)nz * sizeof(double));
    }
}

ro_status fv_step(fv_solver *s, double dt_limit, double *dt_taken)
{
  const int nph = s->nph;
  fv__ranges(s);
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    if (s->hi[j] >= s->lo[j]) s->cell_updates += (double)(s->hi[j] - s->lo[j] + 1);
  /* CFL time step over the wet cells (deterministic: max is order-independent) */
  double rate = 0.0;
#pragma omp parallel for schedule(static) reduction(max : rate)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->wlo[j]; i <= s->whi[j]; ++i) {
      const ptrdiff_t p = fv__P(s, i, j);
      const double H = fv__htot(s, p);
      if (H <= s->h_dry) continue;
      const double c = sqrt(s->gc[p] * H);
      for (int a = 0; a < nph; ++a) {
        const double h = s->h[a][p];
        if (h <= s->h_dry) continue;
        const double r = (fabs(s->hu[a][p] / h) + c) / s->dx + (fabs(s->hv[a][p] / h) + c) / s->dy;
        if (r > rate) rate = r;
      }
    }
  double dt = rate > 0.0 ? s->cfl / rate : s->dt_max;
  if (dt > s->dt_max) dt = s->dt_max;
  if (dt > dt_limit) dt = dt_limit;

  /* erosion (and in one-phase runs the basal stress) by Strang splitting around the SSP-RK2 step */
  if (s->erodible) fv__erosion(s, 0.5 * dt);
  ro_status cst = RO_OK;
  if (s->consol.model != CONSOL_NONE && (cst = fv__consolidation(s, 0.5 * dt)) != RO_OK) return cst;
  if (nph == 1) fv__friction(s, 0.5 * dt, 0);
  double out[FV_NPH] = {0.0, 0.0}, clip;
  if (s->order >= 2) {
    for (int a = 0; a < nph; ++a) {
      fv__copy_rows(s, s->h0[a], s->h[a]);
      fv__copy_rows(s, s->hu0[a], s->hu[a]);
      fv__copy_rows(s, s->hv0[a], s->hv[a]);
    }
    fv__copy_rows(s, s->hp0, s->hp);
    if (s->cols)
      for (ptrdiff_t j = 0; j < s->ny; ++j)
        if (s->hi[j] >= s->lo[j])
          memcpy(s->colp0 + (j * s->nx + s->lo[j]) * s->nz, consol_column(s->cols, j * s->nx + s->lo[j]),
                 (size_t)((s->hi[j] - s->lo[j] + 1) * s->nz) * sizeof(double));
    double o1[FV_NPH] = {0.0, 0.0}, o2[FV_NPH] = {0.0, 0.0};
    fv__slopes(s);
    fv__cell_terms(s);
    fv__fluxes(s, o1);
    clip = fv__stage(s, dt, 0.0);
    fv__slopes(s);
    fv__cell_terms(s);
    fv__fluxes(s, o2);
    clip += fv__stage(s, dt, 0.5);
    for (int a = 0; a < nph; ++a) out[a] = 0.5 * (o1[a] + o2[a]);
  } else {
    fv__slopes(s);
    fv__cell_terms(s);
    fv__fluxes(s, out);
    clip = fv__stage(s, dt, 0.0);
  }
  if (nph == 1) fv__friction(s, 0.5 * dt, 1);
  if (s->consol.model != CONSOL_NONE && (cst = fv__consolidation(s, 0.5 * dt)) != RO_OK) return cst;
  if (s->erodible) fv__erosion(s, 0.5 * dt);
  for (int a = 0; a < nph; ++a) s->outflow[a] += out[a] * dt;
  s->clipped += clip * s->dx * s->dy;
  s->t += dt;
  s->steps++;
  *dt_taken = dt;

  /* no NaN or runaway leaves a step unnoticed */
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      const ptrdiff_t p = fv__P(s, i, j);
      int bad = 0;
      for (int a = 0; a < nph && !bad; ++a) {
        const double h = s->h[a][p], qu = s->hu[a][p], qv = s->hv[a][p];
        bad = !isfinite(h) || !isfinite(qu) || !isfinite(qv);
        if (!bad && h > s->h_dry && qu * qu + qv * qv > FV_MAX_SPEED * FV_MAX_SPEED * h * h) bad = 2;
      }
      if (bad)
        return ro_error(RO_EUNSTABLE,
                        "fv: the solution became unstable at t = %.6g s (step %ld, dt = %.3g s) in "
                        "cell (%td, %td) at x = %.3f m, y = %.3f m: %s",
                        s->t, s->steps, dt, i, j, s->x0 + ((double)i + 0.5) * s->dx,
                        s->y0 + ((double)j + 0.5) * s->dy,
                        bad == 2 ? "speed above " FV_MAX_SPEED_TEXT " m/s" : "non-finite state");
    }
  return RO_OK;
}

/* ---------------------------------------------------------------- output */

void fv_frame(fv_solver *s, output_frame *fr)
{
  const int two = s->nph == 2;
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = 0; i < s->nx; ++i) {
      const ptrdiff_t p = fv__P(s, i, j), k = j * s->nx + i;
      const double h0 = s->h[0][p], h1 = two ? s->h[1][p] : 0.0, H = h0 + h1;
      const int w0 = h0 > s->h_dry, w1 = two && h1 > s->h_dry;
      const double u0 = w0 ? s->hu[0][p] / h0 : 0.0, v0 = w0 ? s->hv[0][p] / h0 : 0.0;
      const double u1 = w1 ? s->hu[1][p] / h1 : 0.0, v1 = w1 ? s->hv[1][p] / h1 : 0.0;
      s->out_h[k] = H;
      /* basal excess pore pressure: the carried pressure (cosine model) or P times the submerged
       * weight of the column, (1 - n)(rho_s - rho_w) g cos(theta) h cos(theta) */
      double Hn;
      const double wsub = fv__wsub(s, p, &Hn);
      s->out_p[k] = !w0 ? 0.0 : s->consol.model != CONSOL_NONE ? s->hp[p] / h0 : fv__pratio(s, p) * wsub * Hn;
      if (!two) {
        s->out_u[k] = u0;
        s->out_v[k] = v0;
        continue;
      }
      /* the flow's velocity: mass-weighted mixture velocity */
      const double m0 = s->rho_s * h0, m1 = s->rho_w * h1, m = m0 + m1;
      s->out_u[k] = m > 0.0 && H > s->h_dry ? (m0 * u0 + m1 * u1) / m : 0.0;
      s->out_v[k] = m > 0.0 && H > s->h_dry ? (m0 * v0 + m1 * v1) / m : 0.0;
      s->out_hs[k] = h0;
      s->out_hw[k] = h1;
      s->out_n[k] = H > s->h_dry ? h1 / H : 0.0;
      s->out_us[k] = u0;
      s->out_vs[k] = v0;
      s->out_uw[k] = u1;
      s->out_vw[k] = v1;
    }
  memset(fr, 0, sizeof *fr);
  fr->depth = s->out_h;
  fr->velocity_x = s->out_u;
  fr->velocity_y = s->out_v;
  fr->pore_pressure_base = s->out_p;
  if (two) {
    fr->depth_solid = s->out_hs;
    fr->depth_fluid = s->out_hw;
    fr->porosity = s->out_n;
    fr->velocity_solid_x = s->out_us;
    fr->velocity_solid_y = s->out_vs;
    fr->velocity_fluid_x = s->out_uw;
    fr->velocity_fluid_y = s->out_vw;
  }
}

void fv_diag(const fv_solver *s, output_diag *d)
{
  double vol[FV_NPH] = {0.0, 0.0}, ke = 0.0, hs = 0.0, hsum = 0.0, vmax = 0.0, front = -INFINITY;
  /* serial in row order: deterministic sums whatever the thread count */
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = 0; i < s->nx; ++i) {
      const ptrdiff_t p = fv__P(s, i, j);
      if (s->kind[p] != TERRAIN_INSIDE) continue;
      double H = 0.0;
      for (int a = 0; a < s->nph; ++a) {
        const double h = s->h[a][p];
        if (h <= 0.0) continue;
        vol[a] += h;
        H += h;
        if (h <= s->h_dry) continue;
        const double sp = fv__bed_speed(s, p, s->hu[a][p] / h, s->hv[a][p] / h);
        ke += 0.5 * s->rho_ph[a] * h * sp * sp;
        if (sp > s->u_stop) {
          hs += h * sp;
          hsum += h;
        }
        if (sp > vmax) vmax = sp;
      }
      if (H > s->h_front) {
        const double x = s->x0 + ((double)i + 0.5) * s->dx;
        if (x > front) front = x;
      }
    }
  const double area = s->dx * s->dy;
  memset(d, 0, sizeof *d);
  if (s->nph == 2) {
    d->volume_solid = vol[0] * area;
    d->volume_fluid = vol[1] * area;
    d->volume = d->volume_solid + d->volume_fluid;
    /* the larger of the two phases' relative mass balance errors */
    double worst = 0.0;
    for (int a = 0; a < 2; ++a) {
      const double v = a ? d->volume_fluid : d->volume_solid;
      const double e = s->volume0[a] > 0.0
                           ? (v - (s->volume0[a] - s->outflow[a] + s->eroded[a])) / s->volume0[a]
                           : 0.0;
      if (fabs(e) > fabs(worst)) worst = e;
    }
    d->mass_error = worst;
  } else {
    d->volume = vol[0] * area;
    d->volume_solid = (1.0 - s->n0) * d->volume;
    d->volume_fluid = s->n0 * d->volume;
    d->mass_error = s->volume0[0] > 0.0
                        ? (d->volume - (s->volume0[0] - s->outflow[0] + s->eroded[0])) / s->volume0[0]
                        : 0.0;
  }
  d->kinetic_energy = ke * area;
  d->front_position = isfinite(front) ? front : 0.0;
  d->mean_speed = hsum > 0.0 ? hs / hsum : 0.0;
  d->max_speed = vmax;
}

double fv_runout(const fv_solver *s)
{
  double best = 0.0;
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = 0; i < s->nx; ++i) {
      const ptrdiff_t p = fv__P(s, i, j);
      if (s->kind[p] != TERRAIN_INSIDE || fv__htot(s, p) <= s->h_front) continue;
      const double r = hypot(s->x0 + ((double)i + 0.5) * s->dx - s->x_top,
                             s->y0 + ((double)j + 0.5) * s->dy - s->y_top);
      if (r > best) best = r;
    }
  return best;
}

double fv_phase_volume(const fv_solver *s, int a)
{
  if (a < 0 || a >= s->nph) return 0.0;
  double v = 0.0;
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = 0; i < s->nx; ++i) {
      const ptrdiff_t p = fv__P(s, i, j);
      if (s->kind[p] == TERRAIN_INSIDE) v += s->h[a][p];
    }
  return v * s->dx * s->dy;
}
