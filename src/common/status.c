/* status.c -- status codes and the error handler (see status.h). */
#include "status.h"

#include <stdio.h>

static const char *const ro__status_text[] = {
#define RO__TEXT(name, msg) msg,
    RO_STATUS_LIST(RO__TEXT)
#undef RO__TEXT
};

static _Thread_local char ro__message[2048];

static void ro__default_handler(ro_status s, const char *message) { (void)s; (void)message; }

static ro_error_handler ro__handler = ro__default_handler;

const char *ro_strstatus(ro_status s)
{
  if ((int)s < 0 || s >= RO_STATUS_COUNT) return "unknown status";
  return ro__status_text[s];
}

int ro_exit_code(ro_status s)
{
  switch (s) {
  case RO_OK: return 0;
  case RO_EINPUT:
  case RO_EUNSUPPORTED: return 2;
  default: return 1;
  }
}

ro_status ro_error(ro_status s, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(ro__message, sizeof ro__message, fmt, ap);
  va_end(ap);
  ro__handler(s, ro__message);
  return s;
}

ro_error_handler ro_set_error_handler(ro_error_handler h)
{
  ro_error_handler old = ro__handler;
  ro__handler = h ? h : ro__default_handler;
  return old;
}

const char *ro_last_error(void) { return ro__message; }

void ro_clear_error(void) { ro__message[0] = '\0'; }
