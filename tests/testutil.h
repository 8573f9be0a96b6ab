/* testutil.h -- shared helpers of the cmocka test programs.
 * cmocka 1.1.5 has no double-precision assert: assert_close() compares |a - b| <= atol + rtol |b|
 * and prints both values when it fails. */
#ifndef RUNOUT_TESTUTIL_H
#define RUNOUT_TESTUTIL_H

#include <math.h>
#include <string.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <cmocka.h>

static inline int ro_test_close(double a, double b, double rtol, double atol, const char *ea,
                                const char *eb, const char *file, int line)
{
  double err = fabs(a - b);
  if (!(err <= atol + rtol * fabs(b))) {
    print_error("%s:%d: %s = %.12g, %s = %.12g, |diff| = %.3e > atol %.1e + rtol %.1e\n", file, line,
                ea, a, eb, b, err, atol, rtol);
    return 0;
  }
  return 1;
}

#define assert_close(a, b, rtol, atol)                                                            \
  do {                                                                                            \
    if (!ro_test_close((a), (b), (rtol), (atol), #a, #b, __FILE__, __LINE__)) fail();             \
  } while (0)

#endif
