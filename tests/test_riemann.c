/* test_riemann.c -- the point-wise flux interface of the FV solver (src/fv/riemann.h) for every
 * Riemann solver, one and two phases: consistency F(U, U) = f(U), symmetry under reflection,
 * positivity of the hydrostatic reconstruction and of a first-order update, lake at rest. */
#include <gsl/gsl_rng.h>

#include "testutil.h"

#include "fv/riemann.h"

#define G 9.81
#define N_RANDOM 2000

static const fv_flux_kind fluxes[] = {FLUX_HLL, FLUX_RUSANOV};
static const char *const flux_name[] = {"hll", "rusanov"};

/* A random face value: depths in [0, 2] m (a quarter of them dry), velocities in [-3, 3] m/s, on a
 * bed z; e = z + depths. */
static fv_face random_face(gsl_rng *rng, int nph, double z)
{
  fv_face f;
  memset(&f, 0, sizeof f);
  for (int a = 0; a < nph; ++a) {
    f.h[a] = gsl_rng_uniform(rng) < 0.25 ? 0.0 : 2.0 * gsl_rng_uniform(rng);
    f.un[a] = f.h[a] > 0.0 ? 6.0 * gsl_rng_uniform(rng) - 3.0 : 0.0;
    f.ut[a] = f.h[a] > 0.0 ? 6.0 * gsl_rng_uniform(rng) - 3.0 : 0.0;
  }
  f.z = z;
  f.e = z + f.h[0] + f.h[1];
  f.p = gsl_rng_uniform(rng);
  return f;
}

/* The face flux of L | R from the face values alone (starred depths and celerities as fv.c). */
static void flux_of(fv_flux_kind k, int nph, double r, const fv_face *L, const fv_face *R, double *F)
{
  double hsL[FV_NPH], hsR[FV_NPH];
  fv_hydrostatic(nph, L, R, hsL, hsR);
  const double cL = sqrt(G * fv_hsum(nph, hsL)), cR = sqrt(G * fv_hsum(nph, hsR));
  if (nph == 1) fv_face_flux(k, 1, r, G, G, L, hsL, cL, R, hsR, cR, F); /* constant phase counts, as fv.c */
  else fv_face_flux(k, 2, r, G, G, L, hsL, cL, R, hsR, cR, F);
}

/* F(U, U) = f(U): the physical flux, per phase mass h u, normal momentum h u^2 + g Pi(h) on both
 * sides, tangential momentum h u u_t, tracer h u p. */
static void t_consistency(void **state)
{
  (void)state;
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 11);
  for (size_t kf = 0; kf < 2; ++kf)
    for (int nph = 1; nph <= 2; ++nph)
      for (int n = 0; n < N_RANDOM; ++n) {
        const double r = nph == 2 ? 0.5 : 0.0;
        fv_face U = random_face(rng, nph, 3.0 * gsl_rng_uniform(rng));
        double F[FV_NF];
        flux_of(fluxes[kf], nph, r, &U, &U, F);
        for (int a = 0; a < nph; ++a) {
          const double q = U.h[a] * U.un[a], f = q * U.un[a] + G * fv_Pi(nph, r, a, U.h[0], U.h[1]);
          const double scale = 1.0 + fabs(f);
          assert_close(F[FV_FH + a], q, 1e-13, 1e-13);
          assert_close(F[FV_FNA + a], f, 1e-13, 1e-13 * scale);
          assert_close(F[FV_FNB + a], f, 1e-13, 1e-13 * scale);
          assert_close(F[FV_FT + a], q * U.ut[a], 1e-13, 1e-13);
        }
        assert_close(F[FV_FP], U.h[0] * U.un[0] * U.p, 1e-13, 1e-13);
      }
  gsl_rng_free(rng);
}

/* One phase, both sides wet, flat bed: the fluxes against the textbook formulas with the bounds of
 * Davis, SL = min(u_L - c_L, u_R - c_R), SR = max(u_L + c_L, u_R + c_R) (Toro 2009, Eqs. 10.21,
 * 10.48 and 10.56), computed here independently of riemann.h. */
static void t_textbook(void **state)
{
  (void)state;
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 16);
  for (size_t kf = 0; kf < 2; ++kf)
    for (int n = 0; n < N_RANDOM; ++n) {
      fv_face L, R;
      memset(&L, 0, sizeof L);
      memset(&R, 0, sizeof R);
      L.h[0] = 0.05 + gsl_rng_uniform(rng);
      R.h[0] = 0.05 + gsl_rng_uniform(rng);
      L.un[0] = 8.0 * gsl_rng_uniform(rng) - 4.0;
      R.un[0] = 8.0 * gsl_rng_uniform(rng) - 4.0;
      L.e = L.h[0];
      R.e = R.h[0];
      double F[FV_NF];
      flux_of(fluxes[kf], 1, 0.0, &L, &R, F);
      const double hl = L.h[0], hr = R.h[0], ul = L.un[0], ur = R.un[0];
      const double cl = sqrt(G * hl), cr = sqrt(G * hr);
      const double sl = fmin(ul - cl, ur - cr), sr = fmax(ul + cl, ur + cr);
      const double U[2][2] = {{hl, hl * ul}, {hr, hr * ur}};
      const double Fx[2][2] = {{hl * ul, hl * ul * ul + 0.5 * G * hl * hl}, {hr * ur, hr * ur * ur + 0.5 * G * hr * hr}};
      double ref[2];
      for (int c = 0; c < 2; ++c) {
        if (fluxes[kf] == FLUX_RUSANOV) {
          const double S = fmax(fabs(sl), fabs(sr));
          ref[c] = 0.5 * (Fx[0][c] + Fx[1][c]) - 0.5 * S * (U[1][c] - U[0][c]);
        } else if (sl >= 0.0) {
          ref[c] = Fx[0][c];
        } else if (sr <= 0.0) {
          ref[c] = Fx[1][c];
        } else {
          ref[c] = (sr * Fx[0][c] - sl * Fx[1][c] + sl * sr * (U[1][c] - U[0][c])) / (sr - sl);
        }
      }
      assert_close(F[FV_FH], ref[0], 1e-12, 1e-13);
      assert_close(F[FV_FNA], ref[1], 1e-12, 1e-13);
      assert_close(F[FV_FNB], ref[1], 1e-12, 1e-13);
    }
  gsl_rng_free(rng);
}

/* Reflection x -> -x: the face of L | R is the face of R' | L' with the normal velocities negated.
 * Mass, tangential momentum and tracer fluxes change sign; the normal-momentum flux each cell sees
 * is the one its mirror saw (FNA <-> FNB). */
static void t_reflection(void **state)
{
  (void)state;
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 12);
  for (size_t kf = 0; kf < 2; ++kf)
    for (int nph = 1; nph <= 2; ++nph)
      for (int n = 0; n < N_RANDOM; ++n) {
        const double r = nph == 2 ? 0.4 : 0.0;
        fv_face L = random_face(rng, nph, gsl_rng_uniform(rng)), R = random_face(rng, nph, gsl_rng_uniform(rng));
        fv_face Lm = R, Rm = L;
        for (int a = 0; a < FV_NPH; ++a) {
          Lm.un[a] = -R.un[a];
          Rm.un[a] = -L.un[a];
        }
        double F[FV_NF], M[FV_NF];
        flux_of(fluxes[kf], nph, r, &L, &R, F);
        flux_of(fluxes[kf], nph, r, &Lm, &Rm, M);
        for (int a = 0; a < nph; ++a) {
          const double sc = 1e-13 * (1.0 + fabs(F[FV_FNA + a]) + fabs(F[FV_FNB + a]));
          assert_close(M[FV_FH + a], -F[FV_FH + a], 0.0, 1e-13 * (1.0 + fabs(F[FV_FH + a])));
          assert_close(M[FV_FNA + a], F[FV_FNB + a], 0.0, sc);
          assert_close(M[FV_FNB + a], F[FV_FNA + a], 0.0, sc);
          assert_close(M[FV_FT + a], -F[FV_FT + a], 0.0, 1e-13 * (1.0 + fabs(F[FV_FT + a])));
        }
        assert_close(M[FV_FP], -F[FV_FP], 0.0, 1e-13 * (1.0 + fabs(F[FV_FP])));
      }
  gsl_rng_free(rng);
}

/* The starred depths are never negative and never above the face depths, whatever the beds. */
static void t_reconstruction_positive(void **state)
{
  (void)state;
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 13);
  for (int nph = 1; nph <= 2; ++nph)
    for (int n = 0; n < N_RANDOM; ++n) {
      fv_face L = random_face(rng, nph, 4.0 * gsl_rng_uniform(rng) - 2.0);
      fv_face R = random_face(rng, nph, 4.0 * gsl_rng_uniform(rng) - 2.0);
      double hsL[FV_NPH], hsR[FV_NPH];
      fv_hydrostatic(nph, &L, &R, hsL, hsR);
      for (int a = 0; a < nph; ++a) {
        assert_true(hsL[a] >= 0.0 && hsR[a] >= 0.0);
        assert_true(hsL[a] <= L.h[a] * (1 + 1e-15) + 1e-15 && hsR[a] <= R.h[a] * (1 + 1e-15) + 1e-15);
      }
      assert_true(fv_hsum(nph, hsL) <= L.h[0] + L.h[1] + 1e-14);
    }
  gsl_rng_free(rng);
}

/* A first-order update of a random 1-D state on a flat bed between walls, dt from the largest wave
 * speed at Courant number 1/2: the depths stay non-negative for 200 steps and the mass is kept to
 * round-off. */
static void t_update_positive(void **state)
{
  (void)state;
  enum { NC = 64 };
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 14);
  for (size_t kf = 0; kf < 2; ++kf) {
    double h[NC], q[NC], F[NC + 1][FV_NF], m0 = 0.0;
    for (int i = 0; i < NC; ++i) {
      h[i] = gsl_rng_uniform(rng) < 0.3 ? 0.0 : gsl_rng_uniform(rng);
      q[i] = h[i] > 0.0 ? h[i] * (4.0 * gsl_rng_uniform(rng) - 2.0) : 0.0;
      m0 += h[i];
    }
    const double dx = 0.1;
    double hmin = 0.0;
    for (int step = 0; step < 200; ++step) {
      double smax = 1e-12;
      for (int i = 0; i < NC; ++i) {
        const double u = h[i] > 1e-12 ? q[i] / h[i] : 0.0, s = fabs(u) + sqrt(G * h[i]);
        if (s > smax) smax = s;
      }
      const double dt = 0.5 * dx / smax;
      for (int i = 0; i <= NC; ++i) {
        fv_face L, R;
        memset(&L, 0, sizeof L);
        memset(&R, 0, sizeof R);
        const int a = i - 1, b = i; /* cells on each side; walls at the ends (mirror states) */
        const int ia = a < 0 ? b : a, ib = b >= NC ? a : b;
        L.h[0] = h[ia];
        L.un[0] = h[ia] > 1e-12 ? q[ia] / h[ia] : 0.0;
        R.h[0] = h[ib];
        R.un[0] = h[ib] > 1e-12 ? q[ib] / h[ib] : 0.0;
        if (a < 0) L.un[0] = -R.un[0];
        if (b >= NC) R.un[0] = -L.un[0];
        L.e = L.h[0];
        R.e = R.h[0];
        flux_of(fluxes[kf], 1, 0.0, &L, &R, F[i]);
        if (a < 0 || b >= NC) F[i][FV_FH] = 0.0; /* walls: no mass through */
      }
      for (int i = 0; i < NC; ++i) {
        h[i] -= dt / dx * (F[i + 1][FV_FH] - F[i][FV_FH]);
        q[i] -= dt / dx * (F[i + 1][FV_FNA] - F[i][FV_FNB]);
        if (h[i] < hmin) hmin = h[i];
        if (h[i] <= 1e-12) q[i] = 0.0;
      }
    }
    double m = 0.0;
    for (int i = 0; i < NC; ++i) m += h[i];
    print_message("%s: smallest depth over 200 first-order steps %.3e m, mass change %.2e\n", flux_name[kf],
                  hmin, (m - m0) / m0);
    assert_true(hmin >= -1e-15);
    assert_close(m, m0, 1e-13, 0.0);
  }
  gsl_rng_free(rng);
}

/* Water at rest over a step of the bed: no mass flux, and each side's normal-momentum flux is the
 * hydrostatic pressure of its own face depth, g h^2 / 2 (what the cell's in-cell terms balance). Two
 * phases at rest with flat solid and water surfaces: no mass flux of either phase. */
static void t_lake_at_rest(void **state)
{
  (void)state;
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 15);
  for (size_t kf = 0; kf < 2; ++kf)
    for (int n = 0; n < N_RANDOM; ++n) {
      const double e = 2.0, zL = 3.0 * gsl_rng_uniform(rng), zR = 3.0 * gsl_rng_uniform(rng);
      fv_face L, R;
      memset(&L, 0, sizeof L);
      memset(&R, 0, sizeof R);
      L.z = zL;
      R.z = zR;
      L.h[0] = e > zL ? e - zL : 0.0;
      R.h[0] = e > zR ? e - zR : 0.0;
      L.e = zL + L.h[0];
      R.e = zR + R.h[0];
      double F[FV_NF];
      flux_of(fluxes[kf], 1, 0.0, &L, &R, F);
      assert_true(F[FV_FH] == 0.0);
      assert_close(F[FV_FNA], 0.5 * G * L.h[0] * L.h[0], 1e-14, 1e-14);
      assert_close(F[FV_FNB], 0.5 * G * R.h[0] * R.h[0], 1e-14, 1e-14);
      /* two phases: the solid fills the bed up to a flat surface s, the water stands on it to e */
      const double s = 3.2, e2 = 4.0;
      fv_face L2, R2;
      memset(&L2, 0, sizeof L2);
      memset(&R2, 0, sizeof R2);
      L2.z = zL;
      R2.z = zR;
      L2.h[0] = s - zL;
      R2.h[0] = s - zR;
      L2.h[1] = R2.h[1] = e2 - s;
      L2.e = R2.e = e2;
      flux_of(fluxes[kf], 2, 0.5, &L2, &R2, F);
      assert_true(F[FV_FH] == 0.0 && F[FV_FH + 1] == 0.0);
    }
  gsl_rng_free(rng);
}

int main(void)
{
  ro_test_fp_traps(0);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(t_consistency),
      cmocka_unit_test(t_textbook),
      cmocka_unit_test(t_reflection),
      cmocka_unit_test(t_reconstruction_positive),
      cmocka_unit_test(t_update_positive),
      cmocka_unit_test(t_lake_at_rest),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
