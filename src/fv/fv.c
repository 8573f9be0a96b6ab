/* fv.c -- finite-volume shallow-flow solver (see fv.h and docs/numerics.md).
 *
 * Unknowns per cell (vertical depth frame, horizontal coordinates): H, HU, HV and HP, where P is the
 * relative basal excess pore pressure carried with the mass. The momentum equations are
 *   d(HU)/dt + div(HU U) + d(g_c H^2 / 2)/dx = -g_c H dz/dx + (H^2 / 2) dg_c/dx - T_x / rho
 * with g_c = g cos^2(theta) when the slope correction is on (g otherwise), and T the horizontal
 * projection of the basal stress of rheology.c (docs/model.md). */
#include "fv.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <stdio.h>

#include "erosion.h"
#include "rheology.h"

#define FV_G 9.81
#define FV_HALO 2
/* A depth-averaged speed above this is taken as a sign of instability (m/s). */
#define FV_MAX_SPEED 1000.0
#define FV_MAX_SPEED_TEXT "1000"

struct fv_solver {
  /* parameters */
  ptrdiff_t nx, ny, W;       /* W = nx + 2 * halo: padded row length */
  double dx, dy;
  double cfl, dt_max, h_dry, h_front, u_stop;
  int order;
  limiter_kind limiter;
  int slope_correction;
  rheo_params rheo;
  int has_yield;             /* the law has a yield stress: static friction lock on */
  double rho_s, rho_w, n, rho; /* grains, fluid, porosity, mixture density */
  double x0, y0;
  /* geometry (padded) */
  unsigned char *kind;       /* TERRAIN_* per cell; ghosts take the boundary kind */
  double *z, *zx, *zy, *gc, *cth;
  /* state (padded) and the step-start copy */
  double *h, *hu, *hv, *hp;
  double *h0, *hu0, *hv0, *hp0;
  double *nh, *nhu, *nhv, *nhp; /* stage results */
  double *tdef;              /* friction time deferred to the second half-step (s) */
  /* primitives of wet cells, per stage: velocities, pore-pressure ratio, free surface z + H */
  double *pu, *pv, *pp, *pe;
  /* limited slopes (differences per cell) */
  double *sxh, *sxe, *sxu, *sxv, *sxp, *syh, *sye, *syu, *syv, *syp;
  /* face fluxes: x-faces (i-1/2, j) at padded index of cell (i, j); y-faces (i, j-1/2) likewise */
  double *fxh, *fxuL, *fxuR, *fxv, *fxp;
  double *fyh, *fyvL, *fyvR, *fyu, *fyp;
  unsigned char *held;       /* cells held at rest by friction in the current stage */
  /* active rows */
  ptrdiff_t *lo, *hi;        /* per row j: update range [lo, hi] (hi < lo: inactive) */
  ptrdiff_t *wlo, *whi;      /* per row: wet range */
  double *row_sum;           /* per-row partial sums (deterministic reductions) */
  double *row_sum2;
  /* bookkeeping */
  double t;
  long steps;
  double cell_updates;       /* cells touched by the steps so far (active region, each stage pair) */
  double volume0, outflow, clipped;
  double x_top, y_top;       /* highest release cell */
  /* erosion (seed 003; Hungr's law through src/common/erosion) */
  erosion_params erosion;
  terrain bed;               /* private copy of the bed (z, kind) that erosion lowers */
  double *erodible;          /* erodible depth left per cell (compact), or NULL */
  double eroded;             /* eroded volume so far (m^3) */
  /* compact output buffers */
  double *out_h, *out_u, *out_v, *out_p;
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

/* HLL flux normal to a face for states (h, un, ut, p) on both sides, gravity g at the face.
 * Tangential momentum and the pore-pressure tracer are upwinded with the mass flux. */
static inline void fv__hll(double g, double hL, double uL, double tL, double pL, double hR, double uR,
                           double tR, double pR, double *Fh, double *Fn, double *Ft, double *Fp)
{
  if (hL <= 0.0 && hR <= 0.0) {
    *Fh = *Fn = *Ft = *Fp = 0.0;
    return;
  }
  double cL = sqrt(g * hL), cR = sqrt(g * hR);
  double SL, SR;
  if (hL <= 0.0) {
    SL = uR - 2.0 * cR;
    SR = uR + cR;
  } else if (hR <= 0.0) {
    SL = uL - cL;
    SR = uL + 2.0 * cL;
  } else {
    SL = fv__min(uL - cL, uR - cR);
    SR = fv__max(uL + cL, uR + cR);
  }
  double qL = hL * uL, qR = hR * uR;
  double fL = qL * uL + 0.5 * g * hL * hL, fR = qR * uR + 0.5 * g * hR * hR;
  double fh, fn;
  if (SL >= 0.0) {
    fh = qL; fn = fL;
  } else if (SR <= 0.0) {
    fh = qR; fn = fR;
  } else {
    double inv = 1.0 / (SR - SL);
    fh = (SR * qL - SL * qR + SL * SR * (hR - hL)) * inv;
    fn = (SR * fL - SL * fR + SL * SR * (qR - qL)) * inv;
  }
  *Fh = fh;
  *Fn = fn;
  *Ft = fh > 0.0 ? fh * tL : fh * tR;
  *Fp = fh > 0.0 ? fh * pL : fh * pR;
}

static void fv__free_all(fv_solver *s)
{
  if (!s) return;
  double **arrs[] = {&s->nh, &s->nhu, &s->nhv, &s->nhp, &s->tdef, &s->pu, &s->pv, &s->pp, &s->pe, &s->z, &s->zx, &s->zy, &s->gc, &s->cth, &s->h, &s->hu, &s->hv, &s->hp, &s->h0,
                     &s->hu0, &s->hv0, &s->hp0, &s->sxh, &s->sxe, &s->sxu, &s->sxv, &s->sxp, &s->syh,
                     &s->sye, &s->syu, &s->syv, &s->syp, &s->fxh, &s->fxuL, &s->fxuR, &s->fxv,
                     &s->fxp, &s->fyh, &s->fyvL, &s->fyvR, &s->fyu, &s->fyp, &s->row_sum,
                     &s->row_sum2, &s->out_h, &s->out_u, &s->out_v, &s->out_p};
  for (size_t k = 0; k < sizeof arrs / sizeof arrs[0]; ++k) free(*arrs[k]);
  free(s->kind);
  free(s->held);
  free(s->erodible);
  free(s->bed.z);
  free(s->bed.kind);
  free(s->lo);
  free(s->hi);
  free(s->wlo);
  free(s->whi);
  free(s);
}

void fv_free(fv_solver *s) { fv__free_all(s); }

double fv_time(const fv_solver *s) { return s->t; }
double fv_cell_updates(const fv_solver *s) { return s->cell_updates; }
double fv_eroded_volume(const fv_solver *s) { return s->eroded; }
long fv_steps(const fv_solver *s) { return s->steps; }
double fv_density(const fv_solver *s) { return s->rho; }

/* ---------------------------------------------------------------- set-up */

ro_status fv_create(fv_solver **out, const ro_case *c, const terrain *t, const release *r)
{
  *out = NULL;
  if (c->solver.phases != 1)
    return ro_error(RO_EUNSUPPORTED, "[solver] phases = %d: the finite-volume solver of this version "
                    "solves the one-phase mixture only (phases = 1)", c->solver.phases);
  ro_status st = rheo_check(&c->rheology);
  if (st != RO_OK) return st;

  fv_solver *s = calloc(1, sizeof *s);
  if (!s) return ro_error(RO_ENOMEM, "fv: out of memory");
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
  s->rheo = c->rheology;
  switch (s->rheo.law) {
  case RHEO_COULOMB:
  case RHEO_VOELLMY:
  case RHEO_PERZYNA: s->has_yield = s->rheo.tan_phi > 0.0; break;
  case RHEO_BINGHAM: s->has_yield = s->rheo.tau_y > 0.0; break;
  default: s->has_yield = 0;
  }
  s->rho_s = c->material.rho_s;
  s->rho_w = c->material.rho_w;
  s->n = r->porosity;
  s->rho = (1.0 - s->n) * s->rho_s + s->n * s->rho_w;

  ptrdiff_t np = s->W * (s->ny + 2 * FV_HALO);
  ptrdiff_t nc = s->nx * s->ny;
  double **padded[] = {&s->nh, &s->nhu, &s->nhv, &s->nhp, &s->tdef, &s->pu, &s->pv, &s->pp, &s->pe, &s->z, &s->zx, &s->zy, &s->gc, &s->cth, &s->h, &s->hu, &s->hv, &s->hp,
                       &s->h0, &s->hu0, &s->hv0, &s->hp0, &s->sxh, &s->sxe, &s->sxu, &s->sxv,
                       &s->sxp, &s->syh, &s->sye, &s->syu, &s->syv, &s->syp, &s->fxh, &s->fxuL,
                       &s->fxuR, &s->fxv, &s->fxp, &s->fyh, &s->fyvL, &s->fyvR, &s->fyu, &s->fyp};
  for (size_t k = 0; k < sizeof padded / sizeof padded[0]; ++k) {
    *padded[k] = calloc((size_t)np, sizeof(double));
    if (!*padded[k]) goto fail_mem;
  }
  double **compact[] = {&s->out_h, &s->out_u, &s->out_v, &s->out_p};
  for (size_t k = 0; k < sizeof compact / sizeof compact[0]; ++k) {
    *compact[k] = calloc((size_t)nc, sizeof(double));
    if (!*compact[k]) goto fail_mem;
  }
  s->kind = malloc((size_t)np);
  s->held = calloc((size_t)np, 1);
  s->lo = calloc((size_t)s->ny, sizeof(ptrdiff_t));
  s->hi = calloc((size_t)s->ny, sizeof(ptrdiff_t));
  s->wlo = calloc((size_t)s->ny, sizeof(ptrdiff_t));
  s->whi = calloc((size_t)s->ny, sizeof(ptrdiff_t));
  s->row_sum = calloc((size_t)s->ny + 1, sizeof(double));
  s->row_sum2 = calloc((size_t)s->ny + 1, sizeof(double));
  if (!s->kind || !s->held || !s->lo || !s->hi || !s->wlo || !s->whi || !s->row_sum || !s->row_sum2)
    goto fail_mem;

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
      s->h[p] = d;
      s->hp[p] = d * r->pore_pressure;
      if (d > hmax) hmax = d;
      if (d > 0.0 && t->z[k] + d > ztop) {
        ztop = t->z[k] + d;
        s->x_top = ro_grid_xc(&t->grid, i);
        s->y_top = ro_grid_yc(&t->grid, j);
      }
    }
  /* Depth that counts as "reached" for the front and the runout: 1 % of the largest release depth. */
  s->h_front = fv__max(s->h_dry, 0.01 * hmax);
  double v0 = 0.0;
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = 0; i < s->nx; ++i) v0 += s->h[fv__P(s, i, j)];
  s->volume0 = v0 * s->dx * s->dy;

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
    const double *hr = s->h + fv__P(s, 0, j);
    for (ptrdiff_t i = 0; i < s->nx; ++i)
      if (hr[i] > s->h_dry) {
        a = i;
        break;
      }
    for (ptrdiff_t i = s->nx - 1; i >= a; --i)
      if (hr[i] > s->h_dry) {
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

/* Primitives of the wet cells of the active region, then their limited slopes. Dry cells have zero
 * velocity and slopes; a dry neighbour enters the slopes with u = v = 0, e = z + H, P = the cell's. */
static void fv__slopes(fv_solver *s)
{
  const limiter_kind lim = s->limiter;
  const ptrdiff_t W = s->W;
  const double hdry = s->h_dry;
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      ptrdiff_t p = fv__P(s, i, j);
      double h = s->h[p];
      s->pe[p] = h + s->z[p];
      if (h > hdry) {
        double ih = 1.0 / h;
        s->pu[p] = s->hu[p] * ih;
        s->pv[p] = s->hv[p] * ih;
        s->pp[p] = s->hp[p] * ih;
      } else {
        s->pu[p] = s->pv[p] = s->pp[p] = 0.0;
      }
    }
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      ptrdiff_t p = fv__P(s, i, j);
      double h = s->h[p];
      if (s->order < 2 || h <= hdry || s->kind[p] != TERRAIN_INSIDE) {
        s->sxh[p] = s->sxe[p] = s->sxu[p] = s->sxv[p] = s->sxp[p] = 0.0;
        s->syh[p] = s->sye[p] = s->syu[p] = s->syv[p] = s->syp[p] = 0.0;
        continue;
      }
      const double u = s->pu[p], v = s->pv[p], pr = s->pp[p], e = s->pe[p];
      const ptrdiff_t nb[4] = {p - 1, p + 1, p - W, p + W};
      double dh[4], de[4], du[4], dv[4], dp[4];
      for (int q = 0; q < 4; ++q) {
        const ptrdiff_t k = nb[q];
        const double sign = (q & 1) ? 1.0 : -1.0; /* backward: cell - left; forward: right - cell */
        if (s->kind[k] != TERRAIN_INSIDE) {
          dh[q] = de[q] = du[q] = dv[q] = dp[q] = 0.0;
          continue;
        }
        const double hk = s->h[k];
        const int wet = hk > hdry;
        dh[q] = sign * (hk - h);
        de[q] = sign * ((wet ? s->pe[k] : hk + s->z[k]) - e);
        du[q] = sign * ((wet ? s->pu[k] : 0.0) - u);
        dv[q] = sign * ((wet ? s->pv[k] : 0.0) - v);
        dp[q] = sign * ((wet ? s->pp[k] : pr) - pr);
      }
      s->sxh[p] = fv__limit(lim, dh[0], dh[1]);
      s->sxe[p] = fv__limit(lim, de[0], de[1]);
      s->sxu[p] = fv__limit(lim, du[0], du[1]);
      s->sxv[p] = fv__limit(lim, dv[0], dv[1]);
      s->sxp[p] = fv__limit(lim, dp[0], dp[1]);
      s->syh[p] = fv__limit(lim, dh[2], dh[3]);
      s->sye[p] = fv__limit(lim, de[2], de[3]);
      s->syu[p] = fv__limit(lim, du[2], du[3]);
      s->syv[p] = fv__limit(lim, dv[2], dv[3]);
      s->syp[p] = fv__limit(lim, dp[2], dp[3]);
    }
  }
}

/* Face values of cell p on the side sgn (-1 west/south, +1 east/north) of direction d (0 x, 1 y):
 * depth, free-surface elevation, velocities, pore-pressure ratio. */
typedef struct {
  double h, e, u, v, p;
} fv__face;

static inline fv__face fv__face_value(const fv_solver *s, ptrdiff_t p, int d, double sgn)
{
  fv__face f;
  const double h = s->h[p];
  if (h <= s->h_dry) {
    f.h = h > 0.0 ? h : 0.0;
    f.e = s->z[p] + f.h;
    f.u = f.v = 0.0;
    f.p = 0.0;
    return f;
  }
  const double half = 0.5 * sgn;
  if (d == 0) {
    f.h = h + half * s->sxh[p];
    f.e = s->pe[p] + half * s->sxe[p];
    f.u = s->pu[p] + half * s->sxu[p];
    f.v = s->pv[p] + half * s->sxv[p];
    f.p = s->pp[p] + half * s->sxp[p];
  } else {
    f.h = h + half * s->syh[p];
    f.e = s->pe[p] + half * s->sye[p];
    f.u = s->pu[p] + half * s->syu[p];
    f.v = s->pv[p] + half * s->syv[p];
    f.p = s->pp[p] + half * s->syp[p];
  }
  if (f.h < 0.0) f.h = 0.0;
  return f;
}

/* ---------------------------------------------------------------- fluxes */

/* Flux through the face between cells a (low side) and b (high side) in direction d.
 * Writes: mass Fh, normal momentum as seen by a (FnA) and by b (FnB) including the hydrostatic
 * reconstruction corrections, tangential momentum Ft, tracer Fp; returns the outflow (mass flux
 * leaving through an open face, positive out of the domain, per unit face length). */
static inline double fv__face_flux(const fv_solver *s, ptrdiff_t a, ptrdiff_t b, int d, double *Fh,
                                   double *FnA, double *FnB, double *Ft, double *Fp)
{
  unsigned char ka = s->kind[a], kb = s->kind[b];
  *Fh = *FnA = *FnB = *Ft = *Fp = 0.0;
  if (ka != TERRAIN_INSIDE && kb != TERRAIN_INSIDE) return 0.0;
  if (ka == TERRAIN_INSIDE && kb == TERRAIN_INSIDE) {
    /* nothing moves between two dry cells (a film thinner than h_dry is at rest) */
    if (s->h[a] <= s->h_dry && s->h[b] <= s->h_dry) return 0.0;
    fv__face L = fv__face_value(s, a, d, 1.0), R = fv__face_value(s, b, d, -1.0);
    double g = 0.5 * (s->gc[a] + s->gc[b]);
    double zL = L.e - L.h, zR = R.e - R.h, zf = fv__max(zL, zR);
    double hL = fv__max(0.0, L.e - zf), hR = fv__max(0.0, R.e - zf);
    double unL = d == 0 ? L.u : L.v, utL = d == 0 ? L.v : L.u;
    double unR = d == 0 ? R.u : R.v, utR = d == 0 ? R.v : R.u;
    double fn;
    fv__hll(g, hL, unL, utL, L.p, hR, unR, utR, R.p, Fh, &fn, Ft, Fp);
    *FnA = fn + 0.5 * g * (L.h * L.h - hL * hL);
    *FnB = fn + 0.5 * g * (R.h * R.h - hR * hR);
    return 0.0;
  }
  /* one side is a wall or open boundary: the inside cell sees a mirrored or transmitted state */
  int inside_low = (ka == TERRAIN_INSIDE);
  ptrdiff_t c = inside_low ? a : b;
  unsigned char other = inside_low ? kb : ka;
  fv__face F = fv__face_value(s, c, d, inside_low ? 1.0 : -1.0);
  double g = s->gc[c];
  double un = d == 0 ? F.u : F.v, ut = d == 0 ? F.v : F.u;
  double sg = inside_low ? 1.0 : -1.0; /* outward normal sign */
  double fh, fn, ft, fp;
  if (other == TERRAIN_WALL) {
    /* reflective wall: mirror state, no mass through the face */
    if (inside_low)
      fv__hll(g, F.h, un, ut, F.p, F.h, -un, ut, F.p, &fh, &fn, &ft, &fp);
    else
      fv__hll(g, F.h, -un, ut, F.p, F.h, un, ut, F.p, &fh, &fn, &ft, &fp);
    *FnA = *FnB = fn;
    return 0.0;
  }
  /* open: outgoing-only transmissive state (normal velocity never pointing into the domain) */
  double uo = sg * un > 0.0 ? un : 0.0;
  if (inside_low)
    fv__hll(g, F.h, un, ut, F.p, F.h, uo, ut, F.p, &fh, &fn, &ft, &fp);
  else
    fv__hll(g, F.h, uo, ut, F.p, F.h, un, ut, F.p, &fh, &fn, &ft, &fp);
  *Fh = fh;
  *FnA = *FnB = fn;
  *Ft = ft;
  *Fp = fp;
  return sg * fh;
}

/* All face fluxes of the active region; returns the outflow volume rate (m^3/s). Each face is
 * computed by exactly one loop iteration, so the result does not depend on the thread count. */
static double fv__fluxes(fv_solver *s)
{
  const ptrdiff_t W = s->W;
  /* x-faces: row j, faces i-1/2 for the cells lo..hi of the row */
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    double out = 0.0;
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j] + 1; ++i) {
      ptrdiff_t p = fv__P(s, i, j);
      out += s->dy * fv__face_flux(s, p - 1, p, 0, &s->fxh[p], &s->fxuL[p], &s->fxuR[p], &s->fxv[p],
                                   &s->fxp[p]);
    }
    s->row_sum[j] = out;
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
    double out = 0.0;
    for (ptrdiff_t i = a; i <= b; ++i) {
      ptrdiff_t p = fv__P(s, i, jf);
      out += s->dx * fv__face_flux(s, p - W, p, 1, &s->fyh[p], &s->fyvL[p], &s->fyvR[p], &s->fyu[p],
                                   &s->fyp[p]);
    }
    s->row_sum2[jf] = out;
  }
  double out = 0.0;
  for (ptrdiff_t j = 0; j < s->ny; ++j) out += s->row_sum[j];
  for (ptrdiff_t jf = 0; jf <= s->ny; ++jf) out += s->row_sum2[jf];
  return out;
}

/* ---------------------------------------------------------------- basal stress */

/* Bed-tangent speed |v| for the horizontal velocity (U, V) in cell p (U, V and their projection
 * on the bed gradient when the slope correction is on). */
static inline double fv__bed_speed(const fv_solver *s, ptrdiff_t p, double U, double V)
{
  double w = s->slope_correction ? U * s->zx[p] + V * s->zy[p] : 0.0;
  return sqrt(U * U + V * V + w * w);
}

static inline double fv__pratio(const fv_solver *s, ptrdiff_t p)
{
  double r = s->hp[p] / s->h[p];
  return r < 0.0 ? 0.0 : (r > 1.0 ? 1.0 : r);
}

/* Implicit basal stress over dt on the momentum (hu, hv) of cell p with depth h: returns the
 * factor (0..1) by which the momentum is scaled. */
static inline double fv__friction_factor(const fv_solver *s, ptrdiff_t p, double h, double hu,
                                         double hv, double dt)
{
  if (h <= s->h_dry) return 0.0;
  double U = hu / h, V = hv / h;
  double Uh = hypot(U, V);
  if (Uh == 0.0) return 1.0;
  double f = 1.0;
  if (s->slope_correction) {
    double w = (U * s->zx[p] + V * s->zy[p]) / Uh;
    f = sqrt(1.0 + w * w);
  }
  double cth = s->cth[p];
  double hn = h * cth;
  rheo_point pt = {hn, s->rho, 0.0, FV_G * cth};
  pt.sigma_eff = rheo_sigma_eff(s->rho_s, s->rho_w, s->n, pt.g_n, hn, fv__pratio(s, p));
  double vs = f * Uh;
  double vn = rheo_implicit_speed(&s->rheo, &pt, vs, dt, s->rho * hn);
  return vn / vs;
}

/* Basal stress over dt/2 at both ends of the step (Strang splitting). A cell that is at rest, or
 * comes to rest, in the first half-step has friction left over: static friction only takes what
 * holds the mass, and once the hyperbolic step sets it moving, kinetic friction acts for the rest
 * of the step. The unused time is deferred to the second half-step, so a mass starting from rest
 * feels the basal stress for the whole step (exact for constant deceleration). */
static void fv__friction(fv_solver *s, double dt, int second)
{
  if (s->rheo.law == RHEO_NONE) return;
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      ptrdiff_t p = fv__P(s, i, j);
      double h = s->h[p];
      if (!second) s->tdef[p] = 0.0;
      if (h <= s->h_dry) continue;
      double tf = second ? dt + s->tdef[p] : dt;
      if (!second && s->hu[p] == 0.0 && s->hv[p] == 0.0) {
        s->tdef[p] = dt; /* at rest: nothing to take yet */
        continue;
      }
      double fac = fv__friction_factor(s, p, h, s->hu[p], s->hv[p], tf);
      if (!second && fac == 0.0 && s->has_yield) {
        /* time the yield stress needed to stop the cell (exact for Coulomb) */
        double hn = h * s->cth[p];
        rheo_point pt = {hn, s->rho, 0.0, FV_G * s->cth[p]};
        pt.sigma_eff = rheo_sigma_eff(s->rho_s, s->rho_w, s->n, pt.g_n, hn, fv__pratio(s, p));
        double ty = rheo_tau_yield(&s->rheo, &pt);
        double v = fv__bed_speed(s, p, s->hu[p] / h, s->hv[p] / h);
        double ts = ty > 0.0 ? v * s->rho * hn / ty : 0.0;
        s->tdef[p] = ts < dt ? dt - ts : 0.0;
      }
      s->hu[p] *= fac;
      s->hv[p] *= fac;
    }
}

/* ---------------------------------------------------------------- cell update */

/* Faces of a cell, as bits of the mask that fv__rates skips. */
enum { FV_WEST = 1, FV_EAST = 2, FV_SOUTH = 4, FV_NORTH = 8 };

/* Explicit rates of cell p from the face fluxes and the well-balanced bed source terms; the faces
 * in `skip` carry nothing (static friction lock). */
static inline void fv__rates(const fv_solver *s, ptrdiff_t p, unsigned skip, double *rh, double *ru,
                             double *rv, double *rp)
{
  const ptrdiff_t W = s->W;
  const double idx = 1.0 / s->dx, idy = 1.0 / s->dy;
  double wh = 0, wp = 0, wu = 0, wv = 0, eh = 0, ep = 0, eu = 0, ev = 0;
  double sh = 0, sp = 0, su = 0, sv = 0, nh = 0, np = 0, nu = 0, nv = 0;
  if (!(skip & FV_WEST)) { wh = s->fxh[p]; wp = s->fxp[p]; wu = s->fxuR[p]; wv = s->fxv[p]; }
  if (!(skip & FV_EAST)) { eh = s->fxh[p + 1]; ep = s->fxp[p + 1]; eu = s->fxuL[p + 1]; ev = s->fxv[p + 1]; }
  if (!(skip & FV_SOUTH)) { sh = s->fyh[p]; sp = s->fyp[p]; sv = s->fyvR[p]; su = s->fyu[p]; }
  if (!(skip & FV_NORTH)) { nh = s->fyh[p + W]; np = s->fyp[p + W]; nv = s->fyvL[p + W]; nu = s->fyu[p + W]; }
  double dh = -(eh - wh) * idx - (nh - sh) * idy;
  double dp = -(ep - wp) * idx - (np - sp) * idy;
  double du = -(eu - wu) * idx - (nu - su) * idy;
  double dv = -(ev - wv) * idx - (nv - sv) * idy;
  double h = s->h[p];
  if (h > s->h_dry && s->order >= 2) {
    /* centred bed source of the second-order hydrostatic reconstruction, with the face gravities
     * (the terms cancel the face corrections exactly for water at rest) */
    double hW = fv__max(0.0, h - 0.5 * s->sxh[p]), hE = fv__max(0.0, h + 0.5 * s->sxh[p]);
    double zW = (h + s->z[p] - 0.5 * s->sxe[p]) - (h - 0.5 * s->sxh[p]);
    double zE = (h + s->z[p] + 0.5 * s->sxe[p]) - (h + 0.5 * s->sxh[p]);
    double gW = s->kind[p - 1] == TERRAIN_INSIDE ? 0.5 * (s->gc[p - 1] + s->gc[p]) : s->gc[p];
    double gE = s->kind[p + 1] == TERRAIN_INSIDE ? 0.5 * (s->gc[p + 1] + s->gc[p]) : s->gc[p];
    du += (-0.5 * (gW + gE) * 0.5 * (hW + hE) * (zE - zW) + 0.25 * (gE - gW) * (hE * hE + hW * hW)) * idx;
    double hS = fv__max(0.0, h - 0.5 * s->syh[p]), hN = fv__max(0.0, h + 0.5 * s->syh[p]);
    double zS = (h + s->z[p] - 0.5 * s->sye[p]) - (h - 0.5 * s->syh[p]);
    double zN = (h + s->z[p] + 0.5 * s->sye[p]) - (h + 0.5 * s->syh[p]);
    double gS = s->kind[p - W] == TERRAIN_INSIDE ? 0.5 * (s->gc[p - W] + s->gc[p]) : s->gc[p];
    double gN = s->kind[p + W] == TERRAIN_INSIDE ? 0.5 * (s->gc[p + W] + s->gc[p]) : s->gc[p];
    dv += (-0.5 * (gS + gN) * 0.5 * (hS + hN) * (zN - zS) + 0.25 * (gN - gS) * (hN * hN + hS * hS)) * idy;
  } else if (h > s->h_dry) {
    /* first order: only the variable-gravity term remains (face values equal the cell value) */
    double gW = s->kind[p - 1] == TERRAIN_INSIDE ? 0.5 * (s->gc[p - 1] + s->gc[p]) : s->gc[p];
    double gE = s->kind[p + 1] == TERRAIN_INSIDE ? 0.5 * (s->gc[p + 1] + s->gc[p]) : s->gc[p];
    double gS = s->kind[p - W] == TERRAIN_INSIDE ? 0.5 * (s->gc[p - W] + s->gc[p]) : s->gc[p];
    double gN = s->kind[p + W] == TERRAIN_INSIDE ? 0.5 * (s->gc[p + W] + s->gc[p]) : s->gc[p];
    du += 0.5 * (gE - gW) * h * h * idx;
    dv += 0.5 * (gN - gS) * h * h * idy;
  }
  *rh = dh;
  *ru = du;
  *rv = dv;
  *rp = dp;
}

/* A face whose both sides are held at rest, or held and dry, carries nothing: the numerical
 * diffusion of the flux must not move a mass that friction holds (static friction lock). */
static inline int fv__locked(const fv_solver *s, ptrdiff_t a, ptrdiff_t b)
{
  int ha = s->held[a], hb = s->held[b];
  if (!ha && !hb) return 0;
  int oka = ha || (s->kind[a] == TERRAIN_INSIDE && s->h[a] <= s->h_dry);
  int okb = hb || (s->kind[b] == TERRAIN_INSIDE && s->h[b] <= s->h_dry);
  return oka && okb;
}

/* One explicit stage U <- U + dt L(U) on the active region, with the static friction lock.
 * Returns the clipped (negative round-off) volume in m of depth summed over cells. */
static double fv__stage(fv_solver *s, double dt)
{
  const ptrdiff_t W = s->W;
  const int lock = s->has_yield;
  /* pass 1: cells at rest that friction holds over this stage */
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      ptrdiff_t p = fv__P(s, i, j);
      s->held[p] = 0;
      if (!lock || s->kind[p] != TERRAIN_INSIDE) continue;
      double h = s->h[p];
      if (h <= s->h_dry || s->hu[p] != 0.0 || s->hv[p] != 0.0) continue;
      double rh, ru, rv, rp;
      fv__rates(s, p, 0u, &rh, &ru, &rv, &rp);
      s->held[p] = fv__friction_factor(s, p, h, dt * ru, dt * rv, dt) == 0.0;
    }
  /* pass 2: new state into the n* buffers */
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    double clip = 0.0;
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      ptrdiff_t p = fv__P(s, i, j);
      if (s->kind[p] != TERRAIN_INSIDE) continue;
      double rh, ru, rv, rp;
      unsigned skip = 0u;
      if (lock) {
        skip |= fv__locked(s, p - 1, p) ? FV_WEST : 0u;
        skip |= fv__locked(s, p, p + 1) ? FV_EAST : 0u;
        skip |= fv__locked(s, p - W, p) ? FV_SOUTH : 0u;
        skip |= fv__locked(s, p, p + W) ? FV_NORTH : 0u;
      }
      fv__rates(s, p, skip, &rh, &ru, &rv, &rp);
      double hn = s->h[p] + dt * rh;
      double hun = s->hu[p] + dt * ru, hvn = s->hv[p] + dt * rv, hpn = s->hp[p] + dt * rp;
      if (s->held[p]) hun = hvn = 0.0;
      if (hn < 0.0) { clip -= hn; hn = 0.0; }
      if (hn <= s->h_dry) hun = hvn = 0.0;
      if (hpn < 0.0) hpn = 0.0;
      s->nh[p] = hn;
      s->nhu[p] = hun;
      s->nhv[p] = hvn;
      s->nhp[p] = hpn;
    }
    s->row_sum[j] = clip;
  }
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      ptrdiff_t p = fv__P(s, i, j);
      if (s->kind[p] != TERRAIN_INSIDE) continue;
      s->h[p] = s->nh[p];
      s->hu[p] = s->nhu[p];
      s->hv[p] = s->nhv[p];
      s->hp[p] = s->nhp[p];
    }
  double clip = 0.0;
  for (ptrdiff_t j = 0; j < s->ny; ++j) clip += s->row_sum[j];
  return clip;
}

/* ---------------------------------------------------------------- time step */


static void fv__copy(fv_solver *s, double *dh, double *du, double *dv, double *dp, const double *sh,
                     const double *su, const double *sv, const double *sp)
{
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    if (s->hi[j] < s->lo[j]) continue;
    ptrdiff_t a = fv__P(s, s->lo[j], j), n = s->hi[j] - s->lo[j] + 1;
    memcpy(dh + a, sh + a, (size_t)n * sizeof(double));
    memcpy(du + a, su + a, (size_t)n * sizeof(double));
    memcpy(dv + a, sv + a, (size_t)n * sizeof(double));
    memcpy(dp + a, sp + a, (size_t)n * sizeof(double));
  }
}

/* Erosion over dt (Hungr's law, src/common/erosion): the bed under a moving cell is lowered by the
 * eroded thickness dz, which joins the mass at rest: H grows by dz, the momentum HU is unchanged and
 * the free surface z + H stays where it was. The relative pore pressure of the mass is kept. Then the
 * bed gradients (and g cos^2 theta) of the touched region are recomputed. */
static void fv__erosion(fv_solver *s, double dt)
{
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j) {
    double sum = 0.0;
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      ptrdiff_t p = fv__P(s, i, j), k = j * s->nx + i;
      double h = s->h[p];
      if (s->kind[p] != TERRAIN_INSIDE || h <= s->h_dry) continue;
      double v[2] = {s->hu[p] / h, s->hv[p] / h}, hn = h;
      double dz = erosion_step1(&s->erosion, dt, fv__bed_speed(s, p, v[0], v[1]), &s->erodible[k], &hn, v);
      if (!(dz > 0.0)) continue;
      s->hp[p] *= hn / h;
      s->h[p] = hn;
      s->z[p] -= dz;
      s->bed.z[k] -= dz;
      sum += dz;
    }
    s->row_sum[j] = sum;
  }
  double dz = 0.0;
  for (ptrdiff_t j = 0; j < s->ny; ++j) dz += s->row_sum[j];
  if (dz == 0.0) return;
  s->eroded += dz * s->dx * s->dy;
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j] > 0 ? s->lo[j] - 1 : 0; i <= s->hi[j] + 1 && i < s->nx; ++i) {
      ptrdiff_t p = fv__P(s, i, j);
      double gx, gy;
      terrain_cell_gradient(&s->bed, i, j, &gx, &gy);
      s->zx[p] = gx;
      s->zy[p] = gy;
      double q = s->slope_correction ? 1.0 + gx * gx + gy * gy : 1.0;
      s->gc[p] = FV_G / q;
      s->cth[p] = 1.0 / sqrt(q);
    }
}

ro_status fv_step(fv_solver *s, double dt_limit, double *dt_taken)
{
  fv__ranges(s);
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    if (s->hi[j] >= s->lo[j]) s->cell_updates += (double)(s->hi[j] - s->lo[j] + 1);
  /* CFL time step over the wet cells (deterministic: max is order-independent) */
  double rate = 0.0;
#pragma omp parallel for schedule(static) reduction(max : rate)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->wlo[j]; i <= s->whi[j]; ++i) {
      ptrdiff_t p = fv__P(s, i, j);
      double h = s->h[p];
      if (h <= s->h_dry) continue;
      double c = sqrt(s->gc[p] * h);
      double r = (fabs(s->hu[p] / h) + c) / s->dx + (fabs(s->hv[p] / h) + c) / s->dy;
      if (r > rate) rate = r;
    }
  double dt = rate > 0.0 ? s->cfl / rate : s->dt_max;
  if (dt > s->dt_max) dt = s->dt_max;
  if (dt > dt_limit) dt = dt_limit;

  /* Strang splitting: erosion and basal stress over dt/2, hyperbolic step over dt, basal stress and
   * erosion over dt/2 */
  if (s->erodible) fv__erosion(s, 0.5 * dt);
  fv__friction(s, 0.5 * dt, 0);
  double out, clip;
  if (s->order >= 2) {
    fv__copy(s, s->h0, s->hu0, s->hv0, s->hp0, s->h, s->hu, s->hv, s->hp);
    fv__slopes(s);
    out = fv__fluxes(s);
    clip = fv__stage(s, dt);
    fv__slopes(s);
    out += fv__fluxes(s);
    clip += fv__stage(s, dt);
    out *= 0.5;
#pragma omp parallel for schedule(static)
    for (ptrdiff_t j = 0; j < s->ny; ++j)
      for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
        ptrdiff_t p = fv__P(s, i, j);
        if (s->kind[p] != TERRAIN_INSIDE) continue;
        s->h[p] = 0.5 * (s->h0[p] + s->h[p]);
        s->hu[p] = 0.5 * (s->hu0[p] + s->hu[p]);
        s->hv[p] = 0.5 * (s->hv0[p] + s->hv[p]);
        s->hp[p] = 0.5 * (s->hp0[p] + s->hp[p]);
        if (s->h[p] <= s->h_dry) s->hu[p] = s->hv[p] = 0.0;
      }
  } else {
    fv__slopes(s);
    out = fv__fluxes(s);
    clip = fv__stage(s, dt);
  }
  fv__friction(s, 0.5 * dt, 1);
  if (s->erodible) fv__erosion(s, 0.5 * dt);
  s->outflow += out * dt;
  s->clipped += clip * s->dx * s->dy;
  s->t += dt;
  s->steps++;
  *dt_taken = dt;

  /* no NaN or runaway leaves a step unnoticed */
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = s->lo[j]; i <= s->hi[j]; ++i) {
      ptrdiff_t p = fv__P(s, i, j);
      double h = s->h[p];
      int bad = !isfinite(h) || !isfinite(s->hu[p]) || !isfinite(s->hv[p]);
      if (!bad && h > s->h_dry &&
          s->hu[p] * s->hu[p] + s->hv[p] * s->hv[p] > FV_MAX_SPEED * FV_MAX_SPEED * h * h)
        bad = 2;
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
  const double wsub = (1.0 - s->n) * (s->rho_s - s->rho_w) * FV_G; /* submerged unit weight */
#pragma omp parallel for schedule(static)
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = 0; i < s->nx; ++i) {
      ptrdiff_t p = fv__P(s, i, j), k = j * s->nx + i;
      double h = s->h[p];
      int wet = h > s->h_dry;
      s->out_h[k] = h;
      s->out_u[k] = wet ? s->hu[p] / h : 0.0;
      s->out_v[k] = wet ? s->hv[p] / h : 0.0;
      s->out_p[k] = wet ? fv__pratio(s, p) * wsub * h * s->cth[p] * s->cth[p] : 0.0;
    }
  memset(fr, 0, sizeof *fr);
  fr->depth = s->out_h;
  fr->velocity_x = s->out_u;
  fr->velocity_y = s->out_v;
  fr->pore_pressure_base = s->out_p;
}

void fv_diag(const fv_solver *s, output_diag *d)
{
  double vol = 0.0, ke = 0.0, hs = 0.0, hsum = 0.0, vmax = 0.0, front = -INFINITY;
  /* serial in row order: deterministic sums whatever the thread count */
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = 0; i < s->nx; ++i) {
      ptrdiff_t p = fv__P(s, i, j);
      double h = s->h[p];
      if (s->kind[p] != TERRAIN_INSIDE || h <= 0.0) continue;
      vol += h;
      if (h <= s->h_dry) continue;
      double sp = fv__bed_speed(s, p, s->hu[p] / h, s->hv[p] / h);
      ke += 0.5 * h * sp * sp;
      if (sp > s->u_stop) {
        hs += h * sp;
        hsum += h;
      }
      if (sp > vmax) vmax = sp;
      if (h > s->h_front) {
        double x = s->x0 + ((double)i + 0.5) * s->dx;
        if (x > front) front = x;
      }
    }
  double a = s->dx * s->dy;
  memset(d, 0, sizeof *d);
  d->volume = vol * a;
  d->volume_solid = (1.0 - s->n) * d->volume;
  d->volume_fluid = s->n * d->volume;
  d->mass_error = s->volume0 > 0.0 ? (d->volume - (s->volume0 - s->outflow + s->eroded)) / s->volume0 : 0.0;
  d->kinetic_energy = s->rho * ke * a;
  d->front_position = isfinite(front) ? front : 0.0;
  d->mean_speed = hsum > 0.0 ? hs / hsum : 0.0;
  d->max_speed = vmax;
}

double fv_runout(const fv_solver *s)
{
  double best = 0.0;
  for (ptrdiff_t j = 0; j < s->ny; ++j)
    for (ptrdiff_t i = 0; i < s->nx; ++i) {
      ptrdiff_t p = fv__P(s, i, j);
      if (s->kind[p] != TERRAIN_INSIDE || s->h[p] <= s->h_front) continue;
      double r = hypot(s->x0 + ((double)i + 0.5) * s->dx - s->x_top, s->y0 + ((double)j + 0.5) * s->dy - s->y_top);
      if (r > best) best = r;
    }
  return best;
}
