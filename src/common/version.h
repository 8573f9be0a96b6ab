/* version.h -- version, configure flags and library versions, compiled in. */
#ifndef RUNOUT_VERSION_H
#define RUNOUT_VERSION_H

#include <stdio.h>

const char *ro_version(void);          /* package version, e.g. "0.1.0" */
const char *ro_git_describe(void);     /* git describe at autoreconf time */
const char *ro_configure_args(void);   /* configure arguments */
/* "runout 0.1.0 (git abc123); configure: ...": for the `source` attribute of output files. */
const char *ro_version_string(void);
/* Print version, configure flags, library versions (runout --version). */
void ro_print_versions(FILE *out);

#endif
