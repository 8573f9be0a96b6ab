/* sim.h -- what the solver tests share: loading a case text with its terrain and release (asserting
 * success and printing the library's message otherwise), and releasing them. Each solver's test
 * wraps these with its own create/step/free. */
#ifndef RUNOUT_TEST_SIM_H
#define RUNOUT_TEST_SIM_H

#include "testutil.h"

#include "caseio.h"
#include "release.h"
#include "terrain.h"

static inline void sim_load(ro_case *c, terrain *t, release *r, const char *text)
{
  memset(c, 0, sizeof *c);
  memset(t, 0, sizeof *t);
  memset(r, 0, sizeof *r);
  ro_status st = caseio_load_string(c, text, "<test>");
  if (st != RO_OK) print_error("case: %s\n", ro_last_error());
  assert_int_equal(st, RO_OK);
  st = terrain_build(t, c);
  if (st != RO_OK) print_error("terrain: %s\n", ro_last_error());
  assert_int_equal(st, RO_OK);
  st = release_build(r, c, t);
  if (st != RO_OK) print_error("release: %s\n", ro_last_error());
  assert_int_equal(st, RO_OK);
}

static inline void sim_unload(ro_case *c, terrain *t, release *r)
{
  release_clean(r);
  terrain_clean(t);
  caseio_clean(c);
}

#endif
