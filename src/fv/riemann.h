/* riemann.h -- the point-wise flux interface of the finite-volume solver (docs/numerics.md
 * "Fluxes", docs/hacking.md "A Riemann solver").
 *
 * One face, two sides. Each side brings its face value (fv_face: per phase the reconstructed depth
 * and the normal and tangential velocity; the total free surface, the bed and the pore-pressure
 * ratio) and the hydrostatic reconstruction turns the pair into starred depths (fv_hydrostatic).
 * A Riemann solver is one point-wise function of a single signature (fv_riemann_fn): from the
 * wave-speed bounds SL <= SR of the face and the two sides' conserved pair (h, q = h u) and
 * physical fluxes (q, q u + g Pi) of one phase it returns the numerical mass and normal-momentum
 * fluxes. fv_face_flux wraps it, the same for every solver: the bounds, the zero flux between two
 * dry sides, the upwinded tangential momentum and tracer, the hydrostatic-reconstruction pressure
 * corrections g (Pi(h) - Pi(h*)) and the face part of the non-conservative coupling of two phases.
 *
 * Everything here is inline: the fused row kernel of fv.c instantiates it per phase count and
 * flux with the choice made outside its vectorised loops. */
#ifndef RUNOUT_FV_RIEMANN_H
#define RUNOUT_FV_RIEMANN_H

#include "params.h"

/* Phases at most: 0 the mixture (one-phase runs) or the solid, 1 the pore water. */
#define FV_NPH 2

/* The small loops over phases, sides and neighbours inside the kernels are unrolled completely
 * (GCC does not at -O2), so that their arrays live in registers. */
#define FV_UNROLL _Pragma("GCC unroll 9")

/* The face value of one side of a cell: per phase depth, normal and tangential velocity (h[1] = 0
 * in one-phase runs); the total free surface e, the bed z (surface - depths) and the pore-pressure
 * ratio p of phase 0. */
typedef struct {
  double h[FV_NPH], un[FV_NPH], ut[FV_NPH];
  double e, z, p;
} fv_face;

/* Quantities of a face flux: per phase mass, normal momentum as the low cell (A) and the high cell
 * (B) sees it (they differ by the non-conservative terms), tangential momentum; tracer of phase 0. */
enum { FV_FH = 0, FV_FNA = 2, FV_FNB = 4, FV_FT = 6, FV_FP = 8, FV_NF = 9 };

/* The point-wise Riemann solver: from the wave-speed bounds SL <= SR and, on each side, the depth h,
 * the discharge q = h u and the normal-momentum flux f = q u + g Pi of one phase, the numerical
 * mass flux *fh and normal-momentum flux *fn. Consistency: fh = q, fn = f when the two sides agree. */
typedef void fv_riemann_fn(double SL, double SR, double hL, double hR, double qL, double qR, double fL,
                           double fR, double *fh, double *fn);

#include "fv/riemann_hll.h"
#include "fv/riemann_rusanov.h"

/* Depth-integrated pressures divided by g (the phase momentum fluxes carry g Pi):
 * phase 0: h0^2 / 2 + (1 - r) h0 h1 / 2; phase 1: h1^2 / 2. One phase: h0^2 / 2. */
static inline double fv_Pi(int nph, double r, int a, double h0, double h1)
{
  if (nph == 1) return 0.5 * h0 * h0;
  return a == 0 ? 0.5 * h0 * (h0 + (1.0 - r) * h1) : 0.5 * h1 * h1;
}

/* Hydrostatic reconstruction at a face (Audusse et al. 2004; two layers as in Bouchut and Morales de
 * Luna 2008, the solid below): the bed z* = max(z_L, z_R); h0* = max(0, z + h0 - z*); the water on
 * top, h1* = max(0, e - z* - h0*), e the total free surface. One phase: h* = max(0, e - z*) (the
 * surface itself, not z + h, keeps water at rest exact to the last bit). On a horizontal bed nothing
 * changes, and the coupling terms then keep the mixture momentum exactly. */
static inline void fv_hydrostatic(int nph, const fv_face *L, const fv_face *R, double *hsL, double *hsR)
{
  const double zs = L->z > R->z ? L->z : R->z;
  if (nph == 2) {
    const double l0 = L->z + L->h[0] - zs, r0 = R->z + R->h[0] - zs;
    hsL[0] = 0.0 > l0 ? 0.0 : l0;
    hsR[0] = 0.0 > r0 ? 0.0 : r0;
    const double l1 = L->e - zs - hsL[0], r1 = R->e - zs - hsR[0];
    hsL[1] = 0.0 > l1 ? 0.0 : l1;
    hsR[1] = 0.0 > r1 ? 0.0 : r1;
  } else {
    const double l0 = L->e - zs, r0 = R->e - zs;
    hsL[0] = 0.0 > l0 ? 0.0 : l0;
    hsR[0] = 0.0 > r0 ? 0.0 : r0;
    hsL[1] = hsR[1] = 0.0;
  }
}

/* Total starred depth of a side. */
static inline double fv_hsum(int nph, const double *hs) { return nph == 2 ? 0.0 + hs[0] + hs[1] : 0.0 + hs[0]; }

/* Wave-speed bounds of a face from the starred depths and the celerities cL = sqrt(g H*_L), cR: one
 * pair for all phases (the mixture celerity bounds the coupled waves), from the extreme normal
 * velocities of the phases present on each side; u -+ 2c on a dry side. */
static inline __attribute__((always_inline)) void
fv_wave_speeds(int nph, const fv_face *L, const double *hsL, double cL, const fv_face *R, const double *hsR,
               double cR, double *SLo, double *SRo)
{
  const double HL = fv_hsum(nph, hsL), HR = fv_hsum(nph, hsR);
  double uminL = hsL[0] > 0.0 ? L->un[0] : 0.0, umaxL = uminL;
  double uminR = hsR[0] > 0.0 ? R->un[0] : 0.0, umaxR = uminR;
  if (nph == 2) {
    const int wl = hsL[0] > 0.0, wr = hsR[0] > 0.0;
    const double a = L->un[1], b = R->un[1];
    const double mnL = wl ? (uminL < a ? uminL : a) : a, mxL = wl ? (umaxL > a ? umaxL : a) : a;
    const double mnR = wr ? (uminR < b ? uminR : b) : b, mxR = wr ? (umaxR > b ? umaxR : b) : b;
    uminL = hsL[1] > 0.0 ? mnL : uminL;
    umaxL = hsL[1] > 0.0 ? mxL : umaxL;
    uminR = hsR[1] > 0.0 ? mnR : uminR;
    umaxR = hsR[1] > 0.0 ? mxR : umaxR;
  }
  const int dryL = HL <= 0.0, dryR = HR <= 0.0;
  const double sl1 = uminL - cL, sl2 = uminR - cR, sr1 = umaxL + cL, sr2 = umaxR + cR;
  const double SLw = sl1 < sl2 ? sl1 : sl2, SRw = sr1 > sr2 ? sr1 : sr2;
  *SLo = dryL ? uminR - 2.0 * cR : dryR ? sl1 : SLw;
  *SRo = dryL ? sr2 : dryR ? umaxL + 2.0 * cL : SRw;
}

/* Fluxes through a face (F[FV_NF], indices above) from the face values L, R, their starred depths
 * hsL, hsR and the celerities cL, cR, with the Riemann solver `flux` (a constant where the caller is
 * instantiated per flux). g: the gravity of the pressure (the physical fluxes and the coupling
 * terms; cL, cR are sqrt(g H*)); gb: the gravity of the bed term, whose face part the
 * hydrostatic-reconstruction corrections gb (Pi(h) - Pi(h*)) are. The two are equal except in the
 * bed-normal frame (docs/model.md "Frames"). Branch-free. */
static inline __attribute__((always_inline)) void
fv_face_flux(const fv_flux_kind flux, int nph, double r, double g, double gb, const fv_face *L, const double *hsL,
             double cL, const fv_face *R, const double *hsR, double cR, double *F)
{
  const double HL = fv_hsum(nph, hsL), HR = fv_hsum(nph, hsR);
  double SL, SR;
  fv_wave_speeds(nph, L, hsL, cL, R, hsR, cR, &SL, &SR);
  const int none = HL <= 0.0 && HR <= 0.0;
  FV_UNROLL
  for (int a = 0; a < nph; ++a) {
    const double hL = hsL[a], hR = hsR[a];
    const double uL = L->un[a], uR = R->un[a];
    const double qL = hL * uL, qR = hR * uR;
    const double fL = qL * uL + g * fv_Pi(nph, r, a, hsL[0], hsL[1]);
    const double fR = qR * uR + g * fv_Pi(nph, r, a, hsR[0], hsR[1]);
    double fhm, fnm;
    if (flux == FLUX_RUSANOV) fv_riemann_rusanov(SL, SR, hL, hR, qL, qR, fL, fR, &fhm, &fnm);
    else fv_riemann_hll(SL, SR, hL, hR, qL, qR, fL, fR, &fhm, &fnm);
    const int zero = none || (hL <= 0.0 && hR <= 0.0);
    const double fh = zero ? 0.0 : fhm;
    const double fn = zero ? 0.0 : fnm;
    const double tL = fh * L->ut[a], tR = fh * R->ut[a];
    F[FV_FH + a] = fh;
    F[FV_FT + a] = fh > 0.0 ? tL : tR;
    F[FV_FNA + a] = fn + gb * (fv_Pi(nph, r, a, L->h[0], L->h[1]) - fv_Pi(nph, r, a, hsL[0], hsL[1]));
    F[FV_FNB + a] = fn + gb * (fv_Pi(nph, r, a, R->h[0], R->h[1]) - fv_Pi(nph, r, a, hsR[0], hsR[1]));
    if (a == 0) {
      const double pL = fh * L->p, pR = fh * R->p;
      F[FV_FP] = fh > 0.0 ? pL : pR;
    }
  }
  if (nph == 2) {
    /* non-conservative coupling terms r g h0 d(h1) (solid) and g h1 d(h0) (water), centred on the
     * linear path (Pares 2006) across the jumps of the face values, half to each side; their sum,
     * weighted by the densities, is the jump of rho_w g h0 h1: the mixture momentum is conserved */
    const double N0 = r * g * 0.5 * (hsL[0] + hsR[0]) * (R->h[1] - L->h[1]);
    const double N1 = g * 0.5 * (hsL[1] + hsR[1]) * (R->h[0] - L->h[0]);
    F[FV_FNA + 0] += 0.5 * N0;
    F[FV_FNB + 0] -= 0.5 * N0;
    F[FV_FNA + 1] += 0.5 * N1;
    F[FV_FNB + 1] -= 0.5 * N1;
  } else {
    F[FV_FH + 1] = F[FV_FNA + 1] = F[FV_FNB + 1] = F[FV_FT + 1] = 0.0;
  }
}

#endif
