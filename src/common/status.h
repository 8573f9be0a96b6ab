/* status.h -- status codes, error messages and the hookable error handler.
 *
 * Every library function of runout returns an ro_status. One X-macro list generates the enum
 * and the messages. A function that fails calls ro_error() with a precise message; the default
 * handler stores it (ro_last_error()) so the CLI can print it; tests may install their own
 * handler to intercept errors (one breakpoint in ro_error catches every error). */
#ifndef RUNOUT_STATUS_H
#define RUNOUT_STATUS_H

#include <stdarg.h>

#define RO_STATUS_LIST(X)                                                      \
  X(RO_OK, "success")                                                          \
  X(RO_EINPUT, "bad input")                                                    \
  X(RO_EIO, "input/output error")                                              \
  X(RO_ENOMEM, "out of memory")                                                \
  X(RO_EUNSTABLE, "the run became unstable")                                   \
  X(RO_ESOLVER, "numerical solver failure")                                    \
  X(RO_EUNSUPPORTED, "not supported by this build or version")                 \
  X(RO_EINTERRUPT, "interrupted")

typedef enum {
#define RO__ENUM(name, msg) name,
  RO_STATUS_LIST(RO__ENUM)
#undef RO__ENUM
  RO_STATUS_COUNT
} ro_status;

/* Text of a status code. */
const char *ro_strstatus(ro_status s);

/* Exit code for the CLI: 0 ok, 2 bad input, 1 failure during the run. */
int ro_exit_code(ro_status s);

/* Report an error: formats the message, calls the handler, returns s (so `return ro_error(...)`). */
ro_status ro_error(ro_status s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* The handler type; the default one stores the message for ro_last_error(). */
typedef void (*ro_error_handler)(ro_status s, const char *message);
ro_error_handler ro_set_error_handler(ro_error_handler h);

/* Last message stored by the default handler ("" if none). Thread-local. */
const char *ro_last_error(void);
void ro_clear_error(void);

#endif
