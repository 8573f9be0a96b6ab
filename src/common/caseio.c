/* caseio.c -- placeholder until the module lands. */
#include "caseio.h"
