/* log.h -- messages on stderr and the progress line. */
#ifndef RUNOUT_LOG_H
#define RUNOUT_LOG_H

#include <stdio.h>

typedef enum { RO_LOG_QUIET = 0, RO_LOG_NORMAL = 1, RO_LOG_VERBOSE = 2 } ro_log_level;

void ro_log_set_level(ro_log_level level);
ro_log_level ro_log_get_level(void);

/* Informational message (suppressed by -q). */
void ro_info(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* Warning (always printed, prefixed "runout: warning: "). */
void ro_warn(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* Progress line on stderr, only when stderr is a terminal and not quiet; redrawn in place.
 * t, t_end: simulated time (s); steps; dt (s); wall: elapsed wall time (s). */
void ro_progress(double t, double t_end, long steps, double dt, double wall);
/* Ends the progress line (newline) if one was drawn. */
void ro_progress_done(void);

/* Monotonic wall-clock time in seconds. */
double ro_wall_time(void);

#endif
